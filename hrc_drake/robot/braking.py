"""How the controller's speed override follows the commanded one.

The scaling LP assumes that a robot moving at ``delta * qdot_nominal`` can
stop within the stopping time ``Ts``. A real IRC5 does not apply a new
override at once: it answers after a latency (``SpeedRefresh`` runs from a
timer TRAP, on the order of 100 ms) and then ramps. This module is that
response, used by the simulated robot in the Diagram and by the simulated
IRC5 alike, so both move as the real cell would.

Model: the command is delayed by ``latency``, then the applied override moves
towards it at most at ``1 / stop_time`` per second downwards and at
``1 / resume_time`` per second upwards. From full speed the robot is stopped
``latency + stop_time`` after the command drops to 0; ``check_within`` makes
sure that is no longer than ``Ts``.
"""

from dataclasses import dataclass

import numpy as np

from hrc_drake.robot.ramp import (
    ramp_committed,
    ramp_largest_override,
    ramp_last_moving,
    ramp_progress,
)

#: How far below the slowest reachable override a bound may fall by rounding alone
#: (`StopProfile.command_bound`); the overrides are of order 1.
BOUND_ROUNDING = 1e-9


@dataclass
class BrakingConfig:
    """The controller's response to a new speed override.

    Defaults: 0.1 s latency (a 100 ms ``SpeedRefresh`` timer, the coarse
    response ABB documents) and a 0.3 s ramp to stop, so a stop completes
    0.4 s after the command, within the default ``Ts`` of 0.5 s.
    """

    latency: float = 0.1
    stop_time: float = 0.3
    resume_time: float = 0.5

    def validate(self, prefix: str = "braking") -> None:
        for name in ("latency", "stop_time", "resume_time"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0.0:
                raise ValueError(f"{prefix}.{name} must be a finite number >= 0, got {value!r}")
        if self.stop_time <= 0.0 or self.resume_time <= 0.0:
            raise ValueError(f"{prefix}.stop_time and {prefix}.resume_time must be > 0")

    def time_to_stop(self) -> float:
        """Worst-case time from a command of 0 to standstill, from full speed."""
        return self.latency + self.stop_time

    def check_within(self, stopping_time: float, prefix: str = "braking") -> None:
        """Refuse a response slower than the stopping time the LP assumes."""
        self.validate(prefix)
        if self.time_to_stop() > stopping_time + 1e-12:
            raise ValueError(
                f"{prefix}: latency + stop_time = {self.time_to_stop():.3f} s exceeds the "
                f"stopping time Ts = {stopping_time:.3f} s the speed scaling assumes; "
                "raise Ts or make the controller respond faster"
            )

    def motion_time(self, period: float) -> float:
        """How long (s) the robot may still move after a control step at ``period``: the
        period now, the delay line, the command the controller reads now, the new command's
        own period, then the ramp from full speed (`StopProfile`), each a whole number of
        periods, counted as the certificate counts them (`ramp_last_moving`). The
        occupancy's slices must reach this far past every step that uses them (the
        certificate asks for rest by the last slice)."""
        committed = np.ones(self.delay_steps(period) + 2)
        return (ramp_last_moving(committed, 1.0, period / self.stop_time) + 1) * period

    def delay_steps(self, period: float) -> int:
        """The latency as a whole number of control periods (rounded up: never faster)."""
        return int(np.ceil(self.latency / period - 1e-9))


def step_override(applied: float, command: float, period: float, config: BrakingConfig) -> float:
    """One control period of the applied override moving towards ``command``.

    ``command`` is the already delayed command. A non-finite command is taken
    as 0: on any doubt the robot brakes.
    """
    target = float(command) if np.isfinite(command) else 0.0
    target = min(max(target, 0.0), 1.0)
    down = period / config.stop_time
    up = period / config.resume_time
    return float(np.clip(target, applied - down, applied + up))


def committed_overrides(applied: float, pending, command: float, period: float,
                        config: BrakingConfig) -> np.ndarray:
    """The applied overrides no new command can change any more: (n + 2,) for a delay of
    ``n`` periods.

    ``applied`` is the override applied in the current period, ``pending`` the ``n``
    commands waiting in the controller's delay line (oldest first) and ``command`` the one
    the controller reads this period (it joins the line now). Entry ``i`` is the override
    applied ``i`` periods from now; a command given now acts from entry ``n + 2`` on
    (`StopProfile`). The same steps as `step_override`."""
    pending = np.ascontiguousarray(pending, dtype=float).reshape(-1)
    return ramp_committed(float(applied), pending, float(command), period / config.stop_time,
                          period / config.resume_time)


class StopProfile:
    """The robot's motion from now if it is commanded ``delta`` once, then 0 (a stop).

    The controller applies, ``i`` periods from now, the override ``a_i``: the
    `committed_overrides` for ``i <= n + 1``, then ``x = clip(delta, lo, hi)`` (one
    ramp step from ``a_{n+1}``: ``lo = max(0, a_{n+1} - down)``, ``hi = min(1, a_{n+1}
    + up)``) and then the ramp to 0: ``a_{n+2+r} = max(0, x - r * down)``, ``down =
    period / stop_time``. The path parameter advances by ``period * a_i`` in period ``i``.
    Everything below is monotone in ``x``, hence in ``delta``: a larger command never
    moves the robot less or stops it sooner. That is what lets a bound on ``delta`` be
    found per constraint (`largest_override`), never assuming that a new command acts at
    once. The arithmetic is compiled (`ramp_*`) for the certificate's kernel.
    """

    def __init__(self, committed: np.ndarray, period: float, config: BrakingConfig):
        self.committed = np.ascontiguousarray(committed, dtype=float)
        self.period = float(period)
        self.down = self.period / config.stop_time
        last = self.committed[-1]
        self.lo = max(0.0, last - self.down)
        self.hi = min(1.0, last + self.period / config.resume_time)
        self.free_step = self.committed.size  # n + 2: the first period the command sets
        self.cumulative = np.cumsum(self.committed) * self.period
        #: Periods until standstill at the largest override: the motion ends before this.
        self.max_steps = self.free_step + int(np.ceil(1.0 / self.down)) + 2

    def final_override(self, delta: float) -> float:
        """``x``: the override the command ``delta`` becomes in its period."""
        return min(max(float(delta), self.lo), self.hi)

    def last_moving_step(self, x: float) -> int:
        """The last period (from now) in which the robot moves, or -1 if it never does."""
        return ramp_last_moving(self.committed, float(x), self.down)

    def progress(self, end_step: int, x: float) -> float:
        """Path-parameter progress over periods ``0..end_step`` (s of path time)."""
        return ramp_progress(self.cumulative, int(end_step), float(x), self.down, self.period)

    def largest_override(self, start_step: int, end_step: int, budget: float) -> float:
        """The largest ``x`` for which the robot is at rest from period ``start_step`` on, or
        advances at most ``budget`` over periods ``0..end_step``; ``-inf`` if none (not even
        the stop the committed overrides lead to)."""
        return ramp_largest_override(self.committed, self.cumulative, int(start_step),
                                     int(end_step), float(budget), self.down, self.period)

    def command_bound(self, x_max: float) -> float:
        """The largest command ``delta`` whose ``x`` is at most ``x_max``: ``inf`` when every
        command is, ``-inf`` when none is.

        A bound within `BOUND_ROUNDING` below ``lo`` is ``lo``: when the step before
        certified exactly its bound, continuing its stop lands on this step's bound, and
        rounding must not turn the continuation of a certified stop into "nothing
        certified" (the certificate's budget keeps a margin for it, ``_STRICT``)."""
        if x_max >= self.hi:
            return np.inf
        if x_max >= self.lo:
            return x_max
        return self.lo if x_max >= self.lo - BOUND_ROUNDING else -np.inf
