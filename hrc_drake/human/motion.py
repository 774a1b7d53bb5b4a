"""Admissible human motions: what the model says a person can do, for tests and campaigns.

A motion is built from segments of piecewise-constant inputs, each a fraction of the
model's limits: joint rates (torso and arms, within (15)-(16): an arm that the coupled
limits would push faster than its rates allow holds still), the heading rate, and the
walking speed with its direction (for ``unicycle`` the heading itself; for
``omnidirectional`` any bearing). Integrated at ``dt`` it is a `PiecewiseLinearMotion`
whose every interval respects the rates, so it lies inside what the occupancy of that
base model must contain (the unicycle walks along the heading it had at the start of
each interval: within ``omega_max t`` of the heading at time 0).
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


def admissible_motion(model: HumanModel, p0, segments: Sequence[MotionSegment],
                      base_model: str = "unicycle", dt: float = 0.02,
                      start_time: float = 0.0) -> PiecewiseLinearMotion:
    """The motion from the admissible configuration ``p0`` (12,) through ``segments``."""
    p = np.asarray(p0, dtype=float).copy()
    if not model.is_admissible(p):
        raise ValueError("admissible_motion: p0 is outside the model's joint limits")
    if base_model not in ("unicycle", "omnidirectional"):
        raise ValueError(f"base_model must be unicycle or omnidirectional, got {base_model!r}")
    limits = model.limits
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
                clamped = np.radians(project_arm_deg(np.degrees(q[arm])))
                moved = np.all(np.abs(clamped - p[arm]) <= rates[arm] * dt + 1e-12)
                q[arm] = clamped if moved else p[arm]
            direction = p[2] + (segment.bearing if base_model == "omnidirectional" else 0.0)
            q[0] += limits.v_max * segment.speed * dt * np.cos(direction)
            q[1] += limits.v_max * segment.speed * dt * np.sin(direction)
            p, t = q, t + dt
            times.append(t)
            configurations.append(p.copy())
    return PiecewiseLinearMotion(times, np.array(configurations))
