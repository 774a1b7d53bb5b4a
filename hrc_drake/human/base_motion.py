"""Motion-aware prediction of the human base: the measured velocity and an acceleration limit.

The base models of :mod:`hrc_drake.human.occupancy` let a standing person reach full
walking speed at once. With the base velocity v0 measured to within e_v and the
horizontal acceleration at most ``a_max``, the velocity's component along any unit
horizontal u changes at most at ``a_max`` and never exceeds ``|v| <= v_max``, so the
displacement along u by time t is at most

    h_u(t) = integral over [0, t] of min(u.v0 + e_v + a_max s, v_max) ds

(:func:`hrc_drake.human.sweep.displacement_bound`). Every slice's walk is capped by it
per grid direction (:func:`hrc_drake.human.sweep.motion_walk_caps`): both it and the
base model's bound contain the true displacements, so the smaller of the two supports
at each grid normal does, and the enclosing vertices need only that.

Limits (beyond-the-paper.md, item 6, frame differences over 0.1 s of public clips):
pelvis ground speed at most 2.07 m/s (a playground clip with running), horizontal
pelvis acceleration at most 12 m/s^2, from standstill at most 0.78 m in 0.6 s. The
defaults are those maxima; the bound uses the larger of ``speed_limit`` and the
model's ``v_max`` (also 2.07 m/s by default), and a
configured limit below the measured maxima is an error: a lower limit is a safety
defect, not a tuning choice. At 12 m/s^2 and 2.07 m/s a person standing still
(e_v = 0) can be 1.06 m away after 0.6 s (>= 0.78 m measured), 0.43 m after 0.3 s.

Velocity error (:func:`estimate_base_velocity`): with the base's horizontal position
known to within e_p(t) (the live source takes the tracked pelvis keypoint, which lies
on the base's vertical axis, and the tracker's stated error bound,
``LivePoseConfig.pelvis_error``), a backward difference over a window D estimates
v(t0) to within

    |v(t0) - vhat| <= (e_p(t0) + e_p(t0 - D)) / D + a_max D / 2

(the positions' errors, plus how far the mean velocity over the window can be from
the velocity at its end). For a constant e_p it is least at D = 2 sqrt(e_p / a_max),
``2 sqrt(e_p a_max)``: 0.69 m/s for 1 cm, 0.98 m/s for 2 cm at 12 m/s^2. Every
window of the history gives a sound bound; the estimator keeps the smallest.
"""

import math
from dataclasses import dataclass

import numpy as np

PELVIS_SPEED_MAX = 2.07
"""m/s: the largest pelvis ground speed on public clips (beyond-the-paper.md item 6)."""
PELVIS_ACCELERATION_MAX = 12.0
"""m/s^2: the largest horizontal pelvis acceleration on public clips (item 6)."""


@dataclass
class MotionAwareConfig:
    """Motion-aware prediction of the base (module docstring).

    - ``enabled``: cap the base's walk by the measured velocity where a pose
      source measures it (``HumanConfigurations.base_velocity_errors`` finite); off by
      default (measured: README, "Motion-aware prediction").
    - ``acceleration_limit`` (m/s^2): the base's horizontal acceleration, at least
      :data:`PELVIS_ACCELERATION_MAX` (12, beyond-the-paper.md item 6).
    - ``speed_limit`` (m/s): the base's ground speed, at least
      :data:`PELVIS_SPEED_MAX` (2.07, item 6); the model's ``v_max`` where larger.
    """

    enabled: bool = False
    acceleration_limit: float = PELVIS_ACCELERATION_MAX
    speed_limit: float = PELVIS_SPEED_MAX

    def validate(self, prefix: str = "scenario.human.motion_aware") -> None:
        if not isinstance(self.enabled, bool):
            raise ValueError(f"{prefix}.enabled must be true or false, got {self.enabled!r}")
        for name, floor in (("acceleration_limit", PELVIS_ACCELERATION_MAX),
                            ("speed_limit", PELVIS_SPEED_MAX)):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value)):
                raise ValueError(f"{prefix}.{name} must be a finite number, got {value!r}")
            if value < floor:
                raise ValueError(
                    f"{prefix}.{name} must be >= {floor} (the largest measured on real "
                    f"people, beyond-the-paper.md item 6), got {value!r}")


@dataclass(frozen=True)
class BaseMotion:
    """One body's measured base velocity (world, m/s), its error bound and the limits."""

    velocity: tuple
    error: float
    acceleration_limit: float = PELVIS_ACCELERATION_MAX
    speed_limit: float = PELVIS_SPEED_MAX

    def kernel_array(self, model_speed: float) -> np.ndarray:
        """``[vx, vy, e_v, a_max, v_max]`` for :func:`sweep.motion_walk_caps`; v_max is the
        larger of the speed limit and ``model_speed`` (each bound must hold on its own)."""
        vx, vy = (float(v) for v in self.velocity)
        values = np.array([vx, vy, float(self.error), float(self.acceleration_limit),
                           max(float(self.speed_limit), float(model_speed))])
        if not (np.isfinite(values[[0, 1, 3, 4]]).all() and values[2] >= 0.0
                and values[3] > 0.0 and not np.isnan(values[2])):
            raise ValueError(f"bad base motion {self!r}")
        return values


UNKNOWN_MOTION = np.array([0.0, 0.0, np.inf, PELVIS_ACCELERATION_MAX, PELVIS_SPEED_MAX])
"""The kernel's input for a body whose velocity is not measured: no cap."""


def velocity_error_bound(error_now: float, error_then: float, window: float,
                         acceleration_limit: float) -> float:
    """Bound (m/s) on ``|v(t0) - (x(t0) - x(t0 - window)) / window|`` (module docstring)."""
    return (error_now + error_then) / window + 0.5 * acceleration_limit * window


def best_window(position_error: float, acceleration_limit: float) -> float:
    """The window (s) that minimises :func:`velocity_error_bound` for a constant error."""
    return 2.0 * math.sqrt(position_error / acceleration_limit)


def estimate_base_velocity(times, positions, errors, acceleration_limit: float):
    """The base velocity at ``times[-1]`` and its error bound: ``(v (2,), e_v)``.

    ``times`` (n,) increasing (s), ``positions`` (n, 2) the horizontal base
    positions (m) and ``errors`` (n,) bounds on their errors (m). Every backward
    difference to an earlier sample is a sound estimate
    (:func:`velocity_error_bound`); the one with the smallest bound is returned.
    Fewer than two samples: ``(zeros, inf)``, unknown.
    """
    times = np.asarray(times, dtype=float)
    positions = np.asarray(positions, dtype=float).reshape(-1, 2)
    errors = np.asarray(errors, dtype=float)
    if times.size < 2:
        return np.zeros(2), math.inf
    windows = times[-1] - times[:-1]
    usable = windows > 0.0
    if not usable.any():
        return np.zeros(2), math.inf
    bounds = np.where(usable, (errors[-1] + errors[:-1]) / np.where(usable, windows, 1.0)
                      + 0.5 * acceleration_limit * windows, np.inf)
    best = int(np.argmin(bounds))
    velocity = (positions[-1] - positions[best]) / windows[best]
    return velocity, float(bounds[best])
