"""Joint limits, rate limits and reachable intervals of the human model (paper Sec. IV-A).

The coupled arm limits are the paper's (15a)-(15d) and the torso limit (16),
written in degrees there and evaluated here exactly as printed (the functions
convert radians to degrees and back):

    (15a)  -9 <= a1 <= 160
    (15b)  -43 + a1/3 <= a2 <= 153 - a1/6
    (15c)  -90 + 7 a1/9 - a2/9 + 2 a1 a2/810 <= a3 <= 60 + 4 a1/9 - 5 a2/9 + 5 a1 a2/810
    (15d)  20 <= a4 <= 180
    (16)   -30 <= rho <= 90

The meaning of each angle (which axis, which sign) is fixed by
:mod:`hrc_drake.human.model`.

Reachable intervals (eq. 17, with the note in paper-notes.md): each DOF moves
at most ``rate * horizon`` either way, limited by its joint limits; a coupled
bound is taken at its most permissive value over the intervals of the DOFs it
depends on, so the box of intervals contains every configuration reachable
within the horizon. A measured value outside the limits (a noisy fit) stays
inside its interval: the limits never cut the measured body away.
"""

import math
from dataclasses import dataclass, field

import numpy as np

from hrc_drake.human.poses import CONFIGURATION_SIZE

# Indices into p = [x, y, theta, rho, a1..a4 right, a1..a4 left].
X, Y, THETA, RHO = 0, 1, 2, 3
RIGHT_ARM = slice(4, 8)
LEFT_ARM = slice(8, 12)
ARM_OFFSETS = {"right": 4, "left": 8}

RHO_LIMITS_DEG = (-30.0, 90.0)
ALPHA1_LIMITS_DEG = (-9.0, 160.0)
ALPHA4_LIMITS_DEG = (20.0, 180.0)


def _degrees_in(value):
    """Python numbers stay floats (10x faster than numpy scalars); anything else an array."""
    return float(value) if isinstance(value, int | float) else np.asarray(value, dtype=float)


def alpha2_bounds_deg(alpha1_deg):
    """(15b): bounds on a2 for a given a1 (degrees in, degrees out)."""
    alpha1_deg = _degrees_in(alpha1_deg)
    return -43.0 + alpha1_deg / 3.0, 153.0 - alpha1_deg / 6.0


def alpha3_bounds_deg(alpha1_deg, alpha2_deg):
    """(15c): bounds on a3 for given a1, a2 (degrees in, degrees out)."""
    a1 = _degrees_in(alpha1_deg)
    a2 = _degrees_in(alpha2_deg)
    lower = -90.0 + 7.0 * a1 / 9.0 - a2 / 9.0 + 2.0 * a1 * a2 / 810.0
    upper = 60.0 + 4.0 * a1 / 9.0 - 5.0 * a2 / 9.0 + 5.0 * a1 * a2 / 810.0
    return lower, upper


@dataclass
class HumanLimits:
    """Rate limits of the human model (m/s, rad/s).

    Defaults and their sources:

    - ``v_max = 1.6`` m/s: walking speed of ISO 13855 (K = 1600 mm/s) and the
      human speed ISO/TS 15066 assumes when it is not monitored.
    - ``omega_max = 4.0`` rad/s (229 deg/s): heading rate; a brisk turn on the
      spot by 180 deg takes about 0.8 s. No standard gives a figure; raise it
      for a livelier site.
    - ``rho_rate_max = 2.5`` rad/s (143 deg/s): fast trunk flexion.
    - ``alpha_rate_max = [3.5, 3.5, 3.5, 4.0]`` rad/s for a1..a4 (both arms).
      Check against ISO 13855's hand speed of 2.0 m/s: a1 or a2 alone, with the
      arm straight, moves the hand keypoint (0.81 m from the shoulder with the
      default dimensions) at 3.5 * 0.81 = 2.8 m/s and the fingertip at
      3.5 * 0.92 = 3.2 m/s, relative to the body; with walking added the hand
      moves faster still. ``hand_speed_bound`` in the tests checks this.
    """

    v_max: float = 1.6
    omega_max: float = 4.0
    rho_rate_max: float = 2.5
    alpha_rate_max: list[float] = field(default_factory=lambda: [3.5, 3.5, 3.5, 4.0])

    def validate(self, prefix: str = "human.limits") -> None:
        for name in ("v_max", "omega_max", "rho_rate_max"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not np.isfinite(value) or value < 0.0:
                raise ValueError(f"{prefix}.{name} must be a finite number >= 0, got {value!r}")
        rates = np.asarray(self.alpha_rate_max, dtype=float)
        if rates.shape != (4,) or not np.all(np.isfinite(rates)) or np.any(rates < 0.0):
            raise ValueError(
                f"{prefix}.alpha_rate_max must be 4 finite numbers >= 0, "
                f"got {self.alpha_rate_max!r}"
            )

    def rates(self) -> np.ndarray:
        """Maximum rate of every entry of p (12,): v_max for x and y."""
        alpha = np.asarray(self.alpha_rate_max, dtype=float)
        return np.concatenate(
            [[self.v_max, self.v_max, self.omega_max, self.rho_rate_max], alpha, alpha]
        )


def check_configuration(p) -> np.ndarray:
    """``p`` as a float (12,) array; a clear ValueError for a wrong shape or NaN."""
    array = np.asarray(p, dtype=float)
    if array.shape != (CONFIGURATION_SIZE,):
        raise ValueError(
            f"human configuration p must have shape ({CONFIGURATION_SIZE},), got {array.shape}"
        )
    if not np.all(np.isfinite(array)):
        raise ValueError(f"human configuration p must be finite, got {array.tolist()}")
    return array


def arm_violation_deg(alpha_deg: np.ndarray) -> float:
    """How far (degrees) one arm's (4,) angles lie outside (15a)-(15d); 0 if inside."""
    a1, a2, a3, a4 = alpha_deg
    lo2, hi2 = alpha2_bounds_deg(a1)
    lo3, hi3 = alpha3_bounds_deg(a1, a2)
    return float(
        max(
            ALPHA1_LIMITS_DEG[0] - a1,
            a1 - ALPHA1_LIMITS_DEG[1],
            lo2 - a2,
            a2 - hi2,
            lo3 - a3,
            a3 - hi3,
            ALPHA4_LIMITS_DEG[0] - a4,
            a4 - ALPHA4_LIMITS_DEG[1],
            0.0,
        )
    )


def is_admissible(p, tolerance: float = 1e-9) -> bool:
    """Whether ``p`` satisfies (15a)-(15d) for both arms and (16), within ``tolerance`` (rad)."""
    p = check_configuration(p)
    tolerance_deg = np.degrees(tolerance)
    rho_deg = np.degrees(p[RHO])
    if rho_deg < RHO_LIMITS_DEG[0] - tolerance_deg or rho_deg > RHO_LIMITS_DEG[1] + tolerance_deg:
        return False
    return all(
        arm_violation_deg(np.degrees(p[offset : offset + 4])) <= tolerance_deg
        for offset in ARM_OFFSETS.values()
    )


def project_arm_deg(alpha_deg: np.ndarray) -> np.ndarray:
    """Clamp one arm into (15a)-(15d) in dependency order (a1, then a2 given a1, ...).

    The coupled region is not a box, so this is a clamp along each DOF given
    the ones before it, not a Euclidean projection: every output is
    admissible (the bounds of (15b) and (15c) never cross inside (15a)).
    """
    a1 = np.clip(alpha_deg[0], *ALPHA1_LIMITS_DEG)
    a2 = np.clip(alpha_deg[1], *alpha2_bounds_deg(a1))
    a3 = np.clip(alpha_deg[2], *alpha3_bounds_deg(a1, a2))
    a4 = np.clip(alpha_deg[3], *ALPHA4_LIMITS_DEG)
    return np.array([a1, a2, a3, a4])


def project_to_limits(p) -> np.ndarray:
    """An admissible configuration near ``p``: rho and each arm clamped into the limits."""
    p = check_configuration(p).copy()
    p[RHO] = np.radians(np.clip(np.degrees(p[RHO]), *RHO_LIMITS_DEG))
    for offset in ARM_OFFSETS.values():
        p[offset : offset + 4] = np.radians(project_arm_deg(np.degrees(p[offset : offset + 4])))
    return p


def _bounded_interval(value, reach, lower, upper):
    """[value -/+ reach] within [lower, upper], always containing ``value``."""
    low = min(max(value - reach, lower), value)
    high = max(min(value + reach, upper), value)
    return low, high


def _arm_intervals(alpha: list, reach: list) -> list:
    """Intervals (4 pairs) of one arm, radians; the coupled bounds evaluated in degrees.

    Plain floats: this runs per body per update, and numpy scalars cost 10x more.
    """
    rad, deg = math.radians, math.degrees
    a1 = _bounded_interval(alpha[0], reach[0], *map(rad, ALPHA1_LIMITS_DEG))
    # (15b) is linear in a1: its loosest bounds over [a1] are at the ends.
    bounds2 = [alpha2_bounds_deg(deg(a)) for a in a1]
    a2 = _bounded_interval(alpha[1], reach[1], rad(min(b[0] for b in bounds2)),
                           rad(max(b[1] for b in bounds2)))
    # (15c) is bilinear in (a1, a2): its extremes over the box are at the corners.
    bounds3 = [alpha3_bounds_deg(deg(x), deg(y)) for x in a1 for y in a2]
    a3 = _bounded_interval(alpha[2], reach[2], rad(min(b[0] for b in bounds3)),
                           rad(max(b[1] for b in bounds3)))
    a4 = _bounded_interval(alpha[3], reach[3], *map(rad, ALPHA4_LIMITS_DEG))
    return [a1, a2, a3, a4]


def reachable_intervals(p, horizon: float, limits: HumanLimits) -> np.ndarray:
    """Per-DOF intervals (12, 2) reachable within ``horizon`` (eq. 17), in radians/metres.

    Rows x and y are ``p -/+ v_max * horizon`` (the base polygon is what the
    occupancy uses for the position); theta is unlimited; rho and the arms are
    limited by (15)-(16) conservatively (module docstring). Every interval
    contains the measured value.
    """
    p = check_configuration(p)
    if not np.isfinite(horizon) or horizon < 0.0:
        raise ValueError(f"horizon must be a finite number >= 0, got {horizon!r}")
    reach = (limits.rates() * horizon).tolist()
    values = p.tolist()
    rows = [(v - r, v + r) for v, r in zip(values[:3], reach[:3], strict=True)]
    rows.append(_bounded_interval(values[RHO], reach[RHO], *map(math.radians, RHO_LIMITS_DEG)))
    for offset in ARM_OFFSETS.values():
        arm = slice(offset, offset + 4)
        rows.extend(_arm_intervals(values[arm], reach[arm]))
    intervals = np.array(rows)
    return intervals
