"""The speed scaling out to an IRC5, and the robot's real position back in."""

from __future__ import annotations

import math
import time
import weakref
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from hrc_drake.irc5.client import Irc5Client, Irc5ClientConfig
from hrc_drake.realtime import LatestSlot
from hrc_drake.robot.path import cycle_of
from hrc_drake.robot.projection import PathProjector

# Discrete state layout. _NEW_REPLY: 1.0 or 0.0; _REPLY_TIME: diagram time of the exchange
# that brought the newest reply; _COMMAND: the override (fraction) the next exchange sends;
# _REPLIES: replies copied so far.
_CONNECTED, _REPLY_AGE, _APPLIED, _PATH_ERROR = 0, 1, 2, 3
_Q = slice(4, 10)
_NEW_REPLY, _TAU, _REPLY_TIME, _COMMAND, _REPLIES = 10, 11, 12, 13, 14
_STATE_SIZE = 15


@dataclass(frozen=True)
class _Exchange:
    """What one exchange with the controller left (the client's state, copied)."""

    clock: float  # time.monotonic() at the end of the exchange
    connected: bool
    reply_age: float  # s, at `clock`
    applied: float  # override as last reported (fraction)
    replies: int  # replies received so far
    joints_deg: np.ndarray | None  # of the newest reply


class Irc5Output(LeafSystem):
    """Sends ``commanded_override`` to the controller at ``period``; reports the link and the
    robot.

    The network I/O is a periodic publish event: it sends ``100 * delta`` (0 if not
    finite or outside [0, 1]) through a non-blocking
    :class:`~hrc_drake.irc5.client.Irc5Client`, which reconnects with backoff, reads the
    replies that have arrived and leaves a copy of the link's state in a slot. The
    periodic discrete update only copies what has arrived into state (and projects a new
    reply's joints onto the path), and latches the ``commanded_override`` input as the command
    the next exchange sends: the command computed in one period goes out in the next
    step, as the controller model (``ControllerResponse``) assumes. Run the diagram at
    wall-clock rate: the link, the controller and its watchdog live in real time, and an
    exchange's wall-clock time is mapped onto the diagram clock at the update (its age on
    ``time.monotonic``).

    ``reported_tau_is_new`` (a bool) is True in the period after a new reply, and
    ``reported_tau`` is then the reported joints projected onto ``path`` (searched near the
    previous projection first, near ``initial_tau`` for the first reply, default the path
    start: a path that comes back the way it went is ambiguous without a hint), carried
    forward at the reported override since the update, so a consumer stepping faster than
    ``period`` (``TimeScaledTrajectorySource``) follows the controller smoothly. Otherwise
    ``reported_tau_is_new`` is False and ``reported_tau`` the last projection, also when the joints
    are farther than the projector's tolerance from the path (the robot is not on its
    programmed path: do not re-synchronise on it).

    ``link_state`` = [connected (0/1), reply_age (s; inf before the first
    reply), applied_override (fraction 0-1 as last reported), path_error (rad,
    distance of the reported joints from the path)]; ``measured_q`` (rad; NaN
    before the first reply).

    :meth:`close` sends 0 first and closes the link; it also runs on leaving a
    ``with`` block and at interpreter exit. A runner must call it on every
    exit path (SIGINT, exceptions).

    .. pydrake_system::

        name: Irc5Output
        input_ports:
        - commanded_override
        output_ports:
        - link_state
        - measured_q
        - reported_tau
        - reported_tau_is_new
    """

    def __init__(
        self,
        client_config: Irc5ClientConfig,
        path,
        period: float,
        projector: PathProjector | None = None,
        initial_tau: float | None = None,
    ):
        LeafSystem.__init__(self)
        if not (math.isfinite(period) and period > 0.0):
            raise ValueError(f"irc5.period must be > 0, got {period!r}")
        cycle_of(path)  # a cyclic 6-joint path, or a clear error before connecting
        self._client = Irc5Client(client_config)
        self._projector = projector or PathProjector(path)
        self._finalizer = weakref.finalize(self, self._client.close)
        self._arrived = LatestSlot()  # the newest _Exchange
        self.period = period

        initial = np.zeros(_STATE_SIZE)
        initial[_REPLY_AGE] = np.inf
        initial[_PATH_ERROR] = np.nan
        initial[_Q] = np.nan
        initial[_TAU] = path.start_time() if initial_tau is None else float(initial_tau)
        self._state = self.DeclareDiscreteState(BasicVector(initial))
        self.DeclareVectorInputPort("commanded_override", 1)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclarePeriodicPublishEvent(period, 0.0, self._exchange)
        ticket = {self.xd_ticket()}
        self.DeclareVectorOutputPort(
            "link_state", 4, self._copy(slice(_CONNECTED, _PATH_ERROR + 1)), ticket
        )
        self.DeclareVectorOutputPort("measured_q", 6, self._copy(_Q), ticket)
        self.DeclareVectorOutputPort(
            "reported_tau", 1, self._calc_reported_tau, {self.xd_ticket(), self.time_ticket()}
        )
        self.DeclareAbstractOutputPort(
            "reported_tau_is_new", lambda: AbstractValue.Make(False),
            lambda context, output: output.set_value(bool(
                context.get_discrete_state(self._state).GetAtIndex(_NEW_REPLY) > 0.5)),
            {self.xd_ticket()})

    @property
    def client(self) -> Irc5Client:
        return self._client

    def close(self) -> None:
        """Send 0 and close the link (idempotent)."""
        self._finalizer()

    def __enter__(self) -> Irc5Output:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _copy(self, index):
        def calc(context, output):
            output.SetFromVector(context.get_discrete_state(self._state).value()[index])

        return calc

    def _calc_reported_tau(self, context, output) -> None:
        """The projected tau, carried forward at the reported override since the update."""
        x = context.get_discrete_state(self._state).value()
        tau = x[_TAU]
        if x[_NEW_REPLY] > 0.5:
            elapsed = max(context.get_time() - x[_REPLY_TIME], 0.0)
            tau = self._projector.wrap(tau + x[_APPLIED] * elapsed)
        output.SetFromVector([tau])

    def _exchange(self, context) -> None:
        """The publish event: send the latched command, read the replies, leave a copy."""
        if not self._finalizer.alive:
            return
        command = context.get_discrete_state(self._state).GetAtIndex(_COMMAND)
        link = self._client.update(100.0 * command if math.isfinite(command) else 0.0)
        joints = None if link.joints_deg is None else np.array(link.joints_deg, dtype=float)
        self._arrived.put(_Exchange(time.monotonic(), bool(link.connected), link.reply_age,
                                    link.applied_percent / 100.0, link.replies, joints))

    def _update(self, context, discrete_state) -> None:
        """Copy what the last exchange brought into state; latch the next command."""
        x = discrete_state.get_mutable_vector(self._state).get_mutable_value()
        now = context.get_time()
        x[_NEW_REPLY] = 0.0
        delta = float(self.get_input_port().Eval(context)[0])
        x[_COMMAND] = delta if math.isfinite(delta) else 0.0
        exchange = self._arrived.get()
        if not self._finalizer.alive or exchange is None:
            x[_CONNECTED] = 0.0
            return
        since = max(time.monotonic() - exchange.clock, 0.0)  # wall s since the exchange
        x[_CONNECTED] = float(exchange.connected)
        x[_REPLY_AGE] = exchange.reply_age + since
        if exchange.replies <= x[_REPLIES] or exchange.joints_deg is None:
            x[_APPLIED] = exchange.applied
            return
        # A new reply: where the robot should have been at the exchange, as the hint.
        exchanged_at = now - since
        hint = self._projector.wrap(x[_TAU] + x[_APPLIED] * (exchanged_at - x[_REPLY_TIME]))
        x[_REPLIES] = exchange.replies
        x[_APPLIED] = exchange.applied
        q = np.radians(exchange.joints_deg)
        x[_Q] = q
        projection = self._projector.project(q, hint)
        x[_PATH_ERROR] = projection.distance
        x[_REPLY_TIME] = exchanged_at
        if projection.distance <= self._projector.tolerance:
            x[_NEW_REPLY] = 1.0
            x[_TAU] = projection.tau
