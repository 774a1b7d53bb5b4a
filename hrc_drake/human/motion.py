"""Admissible human motions: what the model says a person can do, for tests and campaigns.

A motion is built from segments of piecewise-constant inputs, each a fraction of the
model's limits: joint rates (torso and arms, within (15)-(16): an arm that the coupled
limits would push faster than its rates allow holds still), the heading rate, and the
walking speed with its direction (for ``unicycle`` the heading itself; for
``omnidirectional`` any bearing). Integrated at ``dt`` it is a `PiecewiseLinearMotion`
whose every interval respects the rates, so it lies inside what the occupancy of that
base model must contain (the unicycle walks along the heading it had at the start of
each interval: within ``omega_max t`` of the heading at time 0).

With an ``acceleration_limit`` the base also starts at ``initial_velocity`` and its
velocity (held over each interval) changes by at most ``acceleration_limit * dt``
from one interval to the next: the speed (unicycle: along the heading) is the
commanded one clipped to what that allows. So along any u, u.v on the interval
[k dt, (k + 1) dt] is at most u.v(0) + acceleration_limit k dt, inside what
:mod:`hrc_drake.human.base_motion` bounds.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hrc_drake.human.limits import RHO_LIMITS_DEG, project_arm_deg
from hrc_drake.human.model import HumanModel
from hrc_drake.systems.human_pose_source import PiecewiseLinearMotion


@dataclass(frozen=True)
class MotionSegment:
    """Inputs held for ``duration`` (s): ``rates`` (10,) fractions in [-1, 1] of the rate
    limits of theta, rho and the eight arm angles; ``speed`` in [0, 1] of ``v_max``;
    ``bearing`` (rad) of the walk relative to the heading (omnidirectional only)."""

    duration: float
    rates: Sequence[float]
    speed: float = 0.0
    bearing: float = 0.0


def _limited_speed(wanted, direction, previous, step, v_max) -> float:
    """The speed along ``direction`` (unit, 2) nearest ``wanted`` within ``step`` of the
    velocity ``previous`` (2,) and in [0, v_max]."""
    along = float(previous @ direction)
    off = float(np.linalg.norm(previous - along * direction))
    if off > step:
        raise ValueError("the heading turns faster than the acceleration limit allows")
    width = np.sqrt(step * step - off * off)
    return float(np.clip(wanted, max(along - width, 0.0), min(along + width, v_max)))


def admissible_motion(model: HumanModel, p0, segments: Sequence[MotionSegment],
                      base_model: str = "unicycle", dt: float = 0.02,
                      start_time: float = 0.0, acceleration_limit: float | None = None,
                      initial_velocity=None) -> PiecewiseLinearMotion:
    """The motion from the admissible configuration ``p0`` (12,) through ``segments``;
    ``acceleration_limit`` (m/s^2) and ``initial_velocity`` (2,) as the module says
    (unicycle: along the heading; it needs ``acceleration_limit >= omega_max v_max``)."""
    p = np.asarray(p0, dtype=float).copy()
    if not model.is_admissible(p):
        raise ValueError("admissible_motion: p0 is outside the model's joint limits")
    if base_model not in ("unicycle", "omnidirectional"):
        raise ValueError(f"base_model must be unicycle or omnidirectional, got {base_model!r}")
    limits = model.limits
    velocity = np.zeros(2) if initial_velocity is None else np.asarray(initial_velocity, float)
    if acceleration_limit is None and initial_velocity is not None:
        raise ValueError("initial_velocity needs an acceleration_limit")
    if acceleration_limit is not None:
        heading = np.array([np.cos(p[2]), np.sin(p[2])])
        if not (acceleration_limit > 0.0 and velocity.shape == (2,)
                and np.linalg.norm(velocity) <= limits.v_max + 1e-9):
            raise ValueError("bad acceleration_limit or initial_velocity")
        if base_model == "unicycle" and (
                abs(heading[0] * velocity[1] - heading[1] * velocity[0]) > 1e-9
                or heading @ velocity < -1e-9):
            raise ValueError("a unicycle's initial_velocity is along its heading")
    rates = limits.rates()
    rho_low, rho_high = np.radians(RHO_LIMITS_DEG)
    times, configurations = [start_time], [p.copy()]
    t = start_time
    for segment in segments:
        u = np.clip(np.asarray(segment.rates, dtype=float), -1.0, 1.0)
        if u.shape != (10,) or not 0.0 <= segment.speed <= 1.0 or segment.duration < 0.0:
            raise ValueError(f"bad motion segment {segment!r}")
        steps = int(np.ceil(segment.duration / dt))
        for _ in range(steps):
            q = p.copy()
            q[2:] += rates[2:] * u * dt
            q[3] = min(max(q[3], rho_low), rho_high)
            for offset in (4, 8):
                arm = slice(offset, offset + 4)
                clamped = np.radians(project_arm_deg(np.degrees(q[arm]), limits.arm))
                moved = np.all(np.abs(clamped - p[arm]) <= rates[arm] * dt + 1e-12)
                q[arm] = clamped if moved else p[arm]
            direction = p[2] + (segment.bearing if base_model == "omnidirectional" else 0.0)
            unit = np.array([np.cos(direction), np.sin(direction)])
            wanted = limits.v_max * segment.speed * unit
            if acceleration_limit is None:
                velocity = wanted
            elif len(times) > 1:  # the first interval moves at the initial velocity
                step_limit = acceleration_limit * dt
                if base_model == "omnidirectional":
                    change = wanted - velocity
                    size = np.linalg.norm(change)
                    velocity = velocity + change * min(1.0, step_limit / max(size, 1e-300))
                else:
                    velocity = unit * _limited_speed(limits.v_max * segment.speed, unit,
                                                     velocity, step_limit, limits.v_max)
            q[0] += velocity[0] * dt
            q[1] += velocity[1] * dt
            p, t = q, t + dt
            times.append(t)
            configurations.append(p.copy())
    return PiecewiseLinearMotion(times, np.array(configurations))
