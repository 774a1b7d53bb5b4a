"""Safety constraints (paper Sec. II-III) and the speed-scaling LP (Sec. V).

- `segment_polytope_distance`: exact distance between a link segment and a convex hull.
- `speed_scaling`: the largest safe speed scaling delta of one control step.
- `SpeedScalingSolver` + `PreparedObstacles`: the same, for the control loop (build once,
  prepare the polytopes once per occupancy update).
- `apply_hysteresis`, `rise_limit`: Sec. V hysteresis and smooth resumption.
- `SafetyConfig`.
"""

from hrc_drake.safety.config import SafetyConfig
from hrc_drake.safety.distance import PreparedObstacles, segment_polytope_distance
from hrc_drake.safety.lp import SOLVERS, solve_closed_form, solve_scaling_lp
from hrc_drake.safety.scaling import (
    ScalingResult,
    SpeedScalingSolver,
    apply_hysteresis,
    prepare_obstacles,
    rise_limit,
    speed_scaling,
)

__all__ = [
    "SOLVERS",
    "PreparedObstacles",
    "SafetyConfig",
    "ScalingResult",
    "SpeedScalingSolver",
    "apply_hysteresis",
    "prepare_obstacles",
    "rise_limit",
    "segment_polytope_distance",
    "solve_closed_form",
    "solve_scaling_lp",
    "speed_scaling",
]
