"""The speed scaling out to an IRC5, and the robot's real position back in."""

from __future__ import annotations

import math
import weakref

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from hrc_drake.irc5.client import Irc5Client, Irc5ClientConfig
from hrc_drake.robot.path import cycle_of
from hrc_drake.robot.projection import PathProjector

# Discrete state layout.
_CONNECTED, _REPLY_AGE, _APPLIED, _PATH_ERROR = 0, 1, 2, 3
_Q = slice(4, 10)
_NEW_REPLY, _TAU, _UPDATE_TIME = 10, 11, 12  # _NEW_REPLY: 1.0 or 0.0
_STATE_SIZE = 13


class Irc5Output(LeafSystem):
    """Sends ``speed_scaling`` to the controller at ``period``; reports the link and the robot.

    Each periodic update sends ``100 * delta`` (0 if not finite or outside
    [0, 1]) through a non-blocking :class:`~hrc_drake.irc5.client.Irc5Client`,
    which reconnects with backoff, and stores what the controller answered.
    Run the diagram at wall-clock rate: the link, the controller and its
    watchdog live in real time.

    ``tau_sync_is_new`` (a bool) is True in the period after a new reply, and
    ``tau_sync`` is then the reported joints projected onto ``path`` (searched near the
    previous projection first, near ``initial_tau`` for the first reply, default the path
    start: a path that comes back the way it went is ambiguous without a hint), carried
    forward at the reported override since the update, so a consumer stepping faster than
    ``period`` (``TimeScaledTrajectorySource``) follows the controller smoothly. Otherwise
    ``tau_sync_is_new`` is False and ``tau_sync`` the last projection, also when the joints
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
        - speed_scaling
        output_ports:
        - link_state
        - measured_q
        - tau_sync
        - tau_sync_is_new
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
        self.period = period

        initial = np.zeros(_STATE_SIZE)
        initial[_REPLY_AGE] = np.inf
        initial[_PATH_ERROR] = np.nan
        initial[_Q] = np.nan
        initial[_TAU] = path.start_time() if initial_tau is None else float(initial_tau)
        self._state = self.DeclareDiscreteState(BasicVector(initial))
        self.DeclareVectorInputPort("speed_scaling", 1)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        ticket = {self.xd_ticket()}
        self.DeclareVectorOutputPort(
            "link_state", 4, self._copy(slice(_CONNECTED, _PATH_ERROR + 1)), ticket
        )
        self.DeclareVectorOutputPort("measured_q", 6, self._copy(_Q), ticket)
        self.DeclareVectorOutputPort(
            "tau_sync", 1, self._calc_tau_sync, {self.xd_ticket(), self.time_ticket()}
        )
        self.DeclareAbstractOutputPort(
            "tau_sync_is_new", lambda: AbstractValue.Make(False),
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

    def _calc_tau_sync(self, context, output) -> None:
        """The projected tau, carried forward at the reported override since the update."""
        x = context.get_discrete_state(self._state).value()
        tau = x[_TAU]
        if x[_NEW_REPLY] > 0.5:
            elapsed = max(context.get_time() - x[_UPDATE_TIME], 0.0)
            tau = self._projector.wrap(tau + x[_APPLIED] * elapsed)
        output.SetFromVector([tau])

    def _update(self, context, discrete_state) -> None:
        x = discrete_state.get_mutable_vector(self._state).get_mutable_value()
        # Where the robot should be by now: the hint for the projection.
        hint = self._projector.wrap(x[_TAU] + x[_APPLIED] * (context.get_time() - x[_UPDATE_TIME]))
        x[_NEW_REPLY] = 0.0
        x[_UPDATE_TIME] = context.get_time()
        if not self._finalizer.alive:
            x[_CONNECTED] = 0.0
            return
        delta = float(self.get_input_port().Eval(context)[0])
        link = self._client.update(100.0 * delta if math.isfinite(delta) else 0.0)
        x[_CONNECTED] = float(link.connected)
        x[_REPLY_AGE] = link.reply_age
        x[_APPLIED] = link.applied_percent / 100.0
        if not link.new_reply:
            return
        q = np.radians(link.joints_deg)
        x[_Q] = q
        projection = self._projector.project(q, hint)
        x[_PATH_ERROR] = projection.distance
        if projection.distance <= self._projector.tolerance:
            x[_NEW_REPLY] = 1.0
            x[_TAU] = projection.tau
