"""A stop zone around the robot, as a laser-scanner protective field would give (ISO 13855).

The robot stops (delta 0) while any tracked keypoint is within ``R`` of the robot base's
vertical axis, and runs at full speed (delta 1) once every keypoint is outside; the
controller's braking model does the rest. The distance of ISO 13855:2010 eq. (1),
``S = K T + C``, with the robot's reach added because the zone is measured from the base, not
from the hazard's edge, gives the default

    R = reach + v_h T + C = 0.81 + 1.6 * 0.5 + 0.85 = 2.46 m

for the IRB 140's 0.81 m reach (ABB), ISO 13855's walking speed K = 1.6 m/s, the overall
stopping time T (the scenario's ``safety.stopping_time``: braking latency and ramp plus the
tracker's delay) and the reach-through intrusion distance C = 0.85 m (ISO 13855 6.2.3).
"""

from dataclasses import dataclass

import numpy as np

from hrc_drake.safety.ssm import DEFAULT_HUMAN_SPEED, DEFAULT_INTRUSION_DISTANCE

IRB140_REACH = 0.81
"""The IRB 140's reach (m): ABB's product specification, 810 mm (facts.md)."""


@dataclass
class ZoneConfig:
    """The stop zone. ``radius`` (m): unset (null) gives the ISO 13855 default
    ``reach + human_speed * stopping_time + intrusion_distance`` (module docstring); a value
    is used as given (e.g. the radius of the scanner field you configured).
    ``reach`` (m, the robot's, from its base axis), ``human_speed`` (K = v_h, m/s, ISO 13855),
    ``intrusion_distance`` (C, m, ISO 13855 reach-through)."""

    radius: float | None = None
    reach: float = IRB140_REACH
    human_speed: float = DEFAULT_HUMAN_SPEED
    intrusion_distance: float = DEFAULT_INTRUSION_DISTANCE

    def validate(self, prefix: str = "safety.zone") -> None:
        for name in ("radius", "reach", "human_speed", "intrusion_distance"):
            value = getattr(self, name)
            if name == "radius" and value is None:
                continue
            if not isinstance(value, (int, float)) or not np.isfinite(value) or value < 0.0:
                raise ValueError(f"{prefix}.{name} must be a finite number >= 0, got {value!r}")

    def zone_radius(self, stopping_time: float) -> float:
        """R (m) for the overall stopping time T = ``stopping_time`` (s)."""
        if self.radius is not None:
            return float(self.radius)
        return float(self.reach + self.human_speed * stopping_time + self.intrusion_distance)


def zone_speed_scaling(keypoints, axis_xy, radius: float) -> tuple[float, float]:
    """``(delta, margin)``: delta 0 if any keypoint (k, 3) lies within ``radius`` of the
    vertical axis through ``axis_xy``, else 1; ``margin`` = the nearest keypoint's horizontal
    distance to the axis less ``radius``, floored at 0 (m; inf with no keypoint). Any
    non-finite keypoint gives (0, 0)."""
    keypoints = np.asarray(keypoints, dtype=float).reshape(-1, 3)
    if keypoints.shape[0] == 0:
        return 1.0, float("inf")
    if not np.all(np.isfinite(keypoints)):
        return 0.0, 0.0
    nearest = float(np.min(np.hypot(keypoints[:, 0] - axis_xy[0], keypoints[:, 1] - axis_xy[1])))
    inside = nearest <= radius
    return (0.0 if inside else 1.0), max(nearest - radius, 0.0)
