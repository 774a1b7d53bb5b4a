"""Play a fixed joint path at a variable speed: the robot side of trajectory scaling.

The path ``x(tau)`` never changes; only the rate of its parameter does. Every
control period ``h`` the applied speed scaling ``delta`` (the input, clamped to
[0, 1]) advances the path parameter: ``tau <- tau + delta * h``. ``delta = 1``
plays the path at programmed speed, ``delta = 0`` holds the robot where it is.
"""

import logging
import math

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem
from pydrake.trajectories import PiecewisePolynomial

_log = logging.getLogger(__name__)

# Discrete state layout.
_TAU, _CYCLES, _DELTA, _CLAMPED = range(4)


def clamp_override(value: float) -> tuple[float, bool]:
    """``(delta, clamped)``: ``value`` limited to [0, 1]; anything not finite counts as 0."""
    value = float(value)
    if not math.isfinite(value):
        return 0.0, True
    delta = min(max(value, 0.0), 1.0)
    return delta, delta != value


class TimeScaledTrajectorySource(LeafSystem):
    """Outputs a joint trajectory's position and velocity at a speed-scaled path parameter.

    .. pydrake_system::

        name: TimeScaledTrajectorySource
        input_ports:
        - applied_override
        - reported_tau (optional)
        - reported_tau_is_new (optional)
        output_ports:
        - q
        - v
        - v_nominal
        - tau
        - cycles
        - played_override
        - override_clamped

    Discrete state ``[tau, cycles, delta, clamped]``, updated every ``period``
    (the first update at t = 0, so tau = delta * t for a constant delta):
    ``delta`` is the input clamped to [0, 1] (NaN or inf count as 0: fail safe),
    ``tau <- tau + delta * period``, and ``clamped`` is 1.0 when the input had to
    be clamped (a warning is logged the first time). For a ``cyclic`` path tau
    wraps into ``[start_time, end_time)`` and ``cycles`` counts the completed
    cycles, so the unwrapped progress is ``cycles * period_of_path + tau``. A
    non-cyclic path stops at its end.

    ``reported_tau`` (a tau) and ``reported_tau_is_new`` (a bool; both optional, used only when
    both are connected): while ``reported_tau_is_new`` is True the update sets tau to
    ``reported_tau`` (wrapped) instead of advancing it, e.g. to follow the progress a real
    controller reports (``Irc5Output``). A non-finite ``reported_tau`` holds tau where it is.

    Every output depends on the state only (no direct feedthrough), so the speed
    scaling can be computed from ``q`` and ``v_nominal`` and fed back:
    ``q = x(tau)``, ``v_nominal = x'(tau)`` (the direction of motion even when
    stopped), ``v = x'(tau) * delta`` with the ``delta`` applied over the last
    period (the one that brought tau here), ``played_override = delta``.
    """

    def __init__(
        self,
        trajectory: PiecewisePolynomial,
        period: float,
        cyclic: bool = True,
        initial_tau: float = 0.0,
    ):
        super().__init__()
        if not math.isfinite(period) or period <= 0.0:
            raise ValueError(f"period must be > 0, got {period!r}")
        if trajectory.cols() != 1:
            raise ValueError(f"trajectory must be a column vector, has {trajectory.cols()} columns")
        if not math.isfinite(initial_tau):
            raise ValueError(f"initial_tau must be finite, got {initial_tau!r}")
        self._trajectory = trajectory
        self._velocity = trajectory.derivative(1)
        self._period = float(period)
        self._cyclic = bool(cyclic)
        self._start = trajectory.start_time()
        self._duration = trajectory.end_time() - self._start
        if self._duration <= 0.0:
            raise ValueError("trajectory must last longer than 0 s")
        self._warned = False
        size = trajectory.rows()

        tau, cycles = self._wrap(float(initial_tau), 0.0)
        self.DeclareDiscreteState(BasicVector([tau, cycles, 0.0, 0.0]))
        self._override = self.DeclareVectorInputPort("applied_override", 1)
        self._reported_tau = self.DeclareVectorInputPort("reported_tau", 1)
        self._reported_tau_is_new = self.DeclareAbstractInputPort("reported_tau_is_new",
                                                              AbstractValue.Make(False))
        from_state = {self.xd_ticket()}
        self.DeclareVectorOutputPort("q", size, self._calc_q, from_state)
        self.DeclareVectorOutputPort("v", size, self._calc_v, from_state)
        self.DeclareVectorOutputPort("v_nominal", size, self._calc_v_nominal, from_state)
        for name, index in (
            ("tau", _TAU),
            ("cycles", _CYCLES),
            ("played_override", _DELTA),
            ("override_clamped", _CLAMPED),
        ):
            self.DeclareVectorOutputPort(
                name,
                1,
                lambda context, output, i=index: self._calc_entry(context, output, i),
                from_state,
            )
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)

    @property
    def period(self) -> float:
        return self._period

    def _wrap(self, tau: float, cycles: float) -> tuple[float, float]:
        if not self._cyclic:
            return min(max(tau, self._start), self._start + self._duration), cycles
        turns = math.floor((tau - self._start) / self._duration)
        tau -= turns * self._duration
        if tau >= self._start + self._duration:  # rounding at the wrap
            tau, turns = self._start, turns + 1
        return tau, cycles + turns

    def _update(self, context, discrete_state) -> None:
        state = context.get_discrete_state_vector().value()
        delta, clamped = clamp_override(self._override.Eval(context)[0])
        if clamped and not self._warned:
            self._warned = True
            _log.warning(
                "applied_override input %r is outside [0, 1] or not finite; clamped to %g "
                "(reported on the override_clamped output; warned once)",
                self._override.Eval(context)[0],
                delta,
            )
        tau = state[_TAU] + delta * self._period
        if (self._reported_tau.HasValue(context) and self._reported_tau_is_new.HasValue(context)
                and self._reported_tau_is_new.Eval(context) is True):
            synced = self._reported_tau.Eval(context)[0]
            if math.isfinite(synced):
                tau = synced
            else:
                tau, delta = state[_TAU], 0.0
        tau, cycles = self._wrap(tau, state[_CYCLES])
        discrete_state.get_mutable_vector().SetFromVector([tau, cycles, delta, float(clamped)])

    def _calc_q(self, context, output) -> None:
        tau = context.get_discrete_state_vector().GetAtIndex(_TAU)
        output.SetFromVector(self._trajectory.value(tau)[:, 0])

    def _calc_v_nominal(self, context, output) -> None:
        tau = context.get_discrete_state_vector().GetAtIndex(_TAU)
        output.SetFromVector(self._velocity.value(tau)[:, 0])

    def _calc_v(self, context, output) -> None:
        state = context.get_discrete_state_vector().value()
        output.SetFromVector(self._velocity.value(state[_TAU])[:, 0] * state[_DELTA])

    def _calc_entry(self, context, output, index: int) -> None:
        output.SetAtIndex(0, context.get_discrete_state_vector().GetAtIndex(index))
