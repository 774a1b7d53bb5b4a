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

Two sets of arm limits (``HumanLimits.arm_limits``, :data:`ARM_LIMITS`):

- ``paper``: (15a)-(15d) as printed, a3 read with the model's sign (internal
  rotation positive).
- ``recorded`` (the default): (15) widened to contain the arm poses of real
  people (the shipped CMU recordings, ``models/recordings/real``), measured by
  ``benchmarks/bench_arm_limits.py`` (the arms fitted without limits, the
  torso from the calibrated fit). Walk and turn lie inside (15). In the reach
  (CMU 14_07: arms raised over the head, elbows bent) the humerus is rotated
  externally by 90-120 deg at a1 = 130-175 deg, where (15c) read with the
  model's sign demands internal rotation of +30..+150 deg: 34 of 74 arm-frames
  127 deg outside (15c), 20 up to 15 deg past (15a)'s 160 deg. Read with the
  opposite sign (external rotation positive) (15c) holds in every frame: the
  paper does not state the sign of a3 (its source [22] is not at hand), and
  the anatomy sides with the recording (an arm raised over the head rotates
  externally). So ``recorded`` takes (15c) with either sign, ``|a3| <= max(upper,
  -lower)`` of the printed bounds (the hull of both readings, which contains
  the paper's); with it, the reach still passes (15a) by up to 4.8 deg above
  160 and 3.9 below -9 and (15b)'s upper bound by 1.1 deg, and the sweep (CMU
  13_24: bent forward, both hands low in front of the body) passes
  (15a)'s -9 deg by up to 9.8 deg (20 of 60 arm-frames: the arms cross in
  front of the trunk), so those bounds are moved out by the largest excess
  plus :data:`RECORDED_MARGIN_DEG` (the fit's angular uncertainty). (15d) holds
  in every frame and is kept.
  The recorded limits contain the paper's, so whatever the paper admits stays
  admissible.

Reachable intervals (eq. 17, with the note in paper-notes.md): each DOF moves
at most ``rate * horizon`` either way, limited by its joint limits; a coupled
bound is taken at its most permissive value over the intervals of the DOFs it
depends on, so the box of intervals contains every configuration reachable
within the horizon. A measured value outside the limits (a noisy fit) stays
inside its interval: the limits never cut the measured body away. The shoulder's
a1 and a3 move further where the humerus is near horizontal forward
(:func:`shoulder_reach`): the arm rates are what real humeri swing and spin, in
any direction, and near that singular pose such a swing turns a1 and a3 faster
than any fixed rate.
"""

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numba import njit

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
    """(15b) as printed: bounds on a2 for a given a1 (degrees in, degrees out)."""
    alpha1_deg = _degrees_in(alpha1_deg)
    return -43.0 + alpha1_deg / 3.0, 153.0 - alpha1_deg / 6.0


def alpha3_bounds_deg(alpha1_deg, alpha2_deg):
    """(15c) as printed: bounds on a3 for given a1, a2 (degrees in, degrees out)."""
    a1 = _degrees_in(alpha1_deg)
    a2 = _degrees_in(alpha2_deg)
    lower = -90.0 + 7.0 * a1 / 9.0 - a2 / 9.0 + 2.0 * a1 * a2 / 810.0
    upper = 60.0 + 4.0 * a1 / 9.0 - 5.0 * a2 / 9.0 + 5.0 * a1 * a2 / 810.0
    return lower, upper



@dataclass(frozen=True)
class ArmLimits:
    """One set of coupled arm limits of the form of (15), degrees.

    ``alpha1``, ``alpha4``: (low, high); ``alpha2_low``/``alpha2_high``: ``(c0, c1)``,
    the bound ``c0 + c1 a1``; ``alpha3_low``/``alpha3_high``: ``(c0, c1, c2, c3)``, the
    bound ``c0 + c1 a1 + c2 a2 + c3 a1 a2``. ``rotation_either_sign``: a3 is bounded
    by ``|a3| <= max(high, -low)`` instead (both readings of a3's sign).
    """

    alpha1: tuple
    alpha2_low: tuple
    alpha2_high: tuple
    alpha3_low: tuple
    alpha3_high: tuple
    alpha4: tuple
    rotation_either_sign: bool = False

    def alpha2_bounds_deg(self, alpha1_deg):
        """Bounds on a2 for a given a1 (degrees in, degrees out)."""
        a1 = _degrees_in(alpha1_deg)
        return (self.alpha2_low[0] + self.alpha2_low[1] * a1,
                self.alpha2_high[0] + self.alpha2_high[1] * a1)

    def alpha3_bounds_deg(self, alpha1_deg, alpha2_deg):
        """Bounds on a3 for given a1, a2 (degrees in, degrees out)."""
        a1 = _degrees_in(alpha1_deg)
        a2 = _degrees_in(alpha2_deg)
        (l0, l1, l2, l3), (h0, h1, h2, h3) = self.alpha3_low, self.alpha3_high
        lower = l0 + l1 * a1 + l2 * a2 + l3 * a1 * a2
        upper = h0 + h1 * a1 + h2 * a2 + h3 * a1 * a2
        if self.rotation_either_sign:
            upper = np.maximum(upper, -lower) if isinstance(upper, np.ndarray) else max(
                upper, -lower)
            lower = -upper
        return lower, upper

    def kernel_arrays(self) -> np.ndarray:
        """The limits as one read-only (7, 4) array for compiled code (built once): rows
        a1 range, a4 range (low, high, 0, 0), low and high a2 (c0, c1, 0, 0), low and
        high a3 (c0..c3), then (either_sign, 0, 0, 0); :func:`rotation_bounds` reads it."""
        return self._kernel

    @cached_property
    def _kernel(self) -> np.ndarray:
        rows = [self.alpha1, self.alpha4, self.alpha2_low, self.alpha2_high, self.alpha3_low,
                self.alpha3_high, (float(self.rotation_either_sign),)]
        array = np.array([list(row) + [0.0] * (4 - len(row)) for row in rows], dtype=float)
        array.flags.writeable = False
        return array


@njit(cache=True)
def rotation_bounds(x, y, arm):
    """Compiled :meth:`ArmLimits.alpha3_bounds_deg` at (a1, a2) = (x, y) (deg) for the
    limits' :meth:`ArmLimits.kernel_arrays` ``arm``: the same arithmetic."""
    low = arm[4, 0] + arm[4, 1] * x + arm[4, 2] * y + arm[4, 3] * x * y
    high = arm[5, 0] + arm[5, 1] * x + arm[5, 2] * y + arm[5, 3] * x * y
    if arm[6, 0] > 0.0:
        high = max(high, -low)
        low = -high
    return low, high


SHOULDER_CELLS = 16
"""Cells of the grid on which :func:`shoulder_reach` bounds a3's travel from above."""


@njit(cache=True)
def shoulder_reach(alpha2, swing, spin):
    """How far a1 and a3 (rad) move while the humerus's direction turns by at most ``swing``
    and the humerus spins about itself by at most ``spin`` (rad), starting at a2 = ``alpha2``.

    Why: the shoulder's Euler angles are singular at a2 = +-90 deg (the arm horizontal,
    forward or back), where a1's axis lies along the humerus. There no a1 rate bounds a
    real swing, which is what the clips measure (``alpha_rate_max``), so the reachable
    intervals widen a1 and a3 by what such a swing needs. The humerus's direction is
    ``(sin a2, -cos a2 sin a1, -cos a2 cos a1)`` (a1 its longitude about the forward axis,
    latitude ``lat = asin |sin a2|``); its swing rate is ``hypot(a2', cos a2 a1')`` and its
    spin ``-(a1' sin a2 + a3')``. Within ``swing`` of its start the direction stays in a
    spherical cap, whose longitudes span exactly ``asin(sin swing / cos lat)`` either way,
    or every longitude (inf) if the cap holds the pole. a3 moves by at most ``spin`` plus the
    integral of ``|a1'| |sin a2|``: a longitude arc of at most ``sqrt(swing^2 - x^2)`` after
    ``x`` of latitude travel (Minkowski), times ``tan`` of the highest latitude reached
    ``lat + x``, maximised over x, bounded from above on :data:`SHOULDER_CELLS` cells (each
    cell's first factor at its start, its second at its end).
    """
    if swing <= 0.0:  # the arm keeps its direction, even at the pole
        return 0.0, spin
    latitude = np.arcsin(min(abs(np.sin(alpha2)), 1.0))
    if swing >= 0.5 * np.pi - latitude:
        return np.inf, np.inf
    along = np.arcsin(min(np.sin(swing) / np.cos(latitude), 1.0))
    twist = 0.0
    for cell in range(SHOULDER_CELLS):
        start = swing * cell / SHOULDER_CELLS
        end = swing * (cell + 1) / SHOULDER_CELLS
        twist = max(twist, np.sqrt(swing * swing - start * start) * np.tan(latitude + end))
    return along, spin + twist


RECORDED_MARGIN_DEG = 8.0
"""deg: the margin of the ``recorded`` arm limits past the measured poses, the fit's
angular uncertainty: the angle the arm keypoints' RMS error of the fit without limits
subtends at the elbow is 2.7 deg at the median and 7.5 deg at the 95th percentile
(9.1 at most) over the four clips' 280 arm-frames (``benchmarks/bench_arm_limits.py``);
the 95th percentile, rounded up."""


PAPER_ARM_LIMITS = ArmLimits(
    alpha1=ALPHA1_LIMITS_DEG,
    alpha2_low=(-43.0, 1.0 / 3.0),
    alpha2_high=(153.0, -1.0 / 6.0),
    alpha3_low=(-90.0, 7.0 / 9.0, -1.0 / 9.0, 2.0 / 810.0),
    alpha3_high=(60.0, 4.0 / 9.0, -5.0 / 9.0, 5.0 / 810.0),
    alpha4=ALPHA4_LIMITS_DEG,
)
"""(15a)-(15d) as printed."""


RECORDED_ARM_LIMITS = ArmLimits(
    alpha1=(-27.0, 173.0),
    alpha2_low=PAPER_ARM_LIMITS.alpha2_low,
    alpha2_high=(163.0, -1.0 / 6.0),
    alpha3_low=PAPER_ARM_LIMITS.alpha3_low,
    alpha3_high=PAPER_ARM_LIMITS.alpha3_high,
    alpha4=ALPHA4_LIMITS_DEG,
    rotation_either_sign=True,
)
"""(15) widened to contain the real recordings' arm poses (module docstring): (15a) by
the excess measured, 9.8 deg below (sweep) and 4.8 above (reach), plus
:data:`RECORDED_MARGIN_DEG` (rounded out to whole degrees), (15b)'s upper bound by 1.1 deg
(reach) plus the margin (rounded up), (15c) with either sign of a3 (the recorded poses
are 26 deg inside it at the closest, so no margin is added there); (15b)'s lower bound and
(15d), never reached, are the paper's."""


ARM_LIMITS = {"recorded": RECORDED_ARM_LIMITS, "paper": PAPER_ARM_LIMITS}
"""``HumanLimits.arm_limits`` -> the limits; ``recorded`` is the default."""


@dataclass
class HumanLimits:
    """Rate limits of the human model (m/s, rad/s).

    Defaults and their sources:

    - ``v_max = 2.07`` m/s: the largest pelvis ground speed measured on public
      motion clips (frame differences over 0.1 s; a playground clip with running;
      beyond-the-paper.md item 6, where the p99 is 1.4-1.9 m/s). ISO 13855's
      walking speed (K = 1600 mm/s), which ISO/TS 15066 assumes when the speed is
      not monitored, is below what real people reach, so it is no upper bound:
      a model limit below the measured maximum is a safety defect. The baselines
      (``hrc_drake.safety.ssm``, ``zone``) keep the standards' 1.6 m/s, as an
      integrator configures them.
    - ``omega_max = 5.4`` rad/s (309 deg/s): heading rate. No standard gives a
      figure. The fastest measured on real people here: the pelvis of the shipped
      CMU walking turn (``cmu_16_30_turn.bvh``, 90 deg in about 0.4 s) turned at
      5.38 rad/s over 0.1 s (5.53 frame to frame, 4.88 over 0.2 s; its shoulders
      4.12), and the model turns the hips with the heading, so it may not be
      slower. One clip is a floor, not a bound: raise it for a livelier site.
    - ``rho_rate_max = 2.5`` rad/s (143 deg/s): fast trunk flexion.
    - ``alpha_rate_max = [9.2, 9.2, 4.8, 5.9]`` rad/s for a1..a4 (both arms): the
      fastest the shipped CMU clips' arms moved over 0.1 s, straight from their keypoints
      (no fit, so no angle convention: `hrc_drake.tracking.motion_rates`, ``hrc-drake
      rates``). The humerus swung at 9.13 rad/s (``cmu_14_07_reach.bvh``, the arms
      dropping from over the head), which a1 and a2 must each reach, since with the arm
      hanging their axes are both across it and the model swings it at one's rate along
      each; the model swings the humerus at the faster of the two in any direction and
      spins it at a3's rate (:func:`shoulder_reach`: near forward horizontal, where a1's
      axis lies along the humerus, that moves a1 and a3 faster); the elbow's included
      angle changed at 5.86 rad/s (the same drop; the turn's right elbow 4.98); the
      humerus spun about itself at 4.73 rad/s where the elbow was bent (measured in the
      world, so it holds any trunk turn too: an upper bound for a3).
      Four clips are a floor, not a bound: measure your own people with ``hrc-drake
      rates``. Until session 10 they were [3.5, 3.5, 3.5, 4.0], from no source; the suite
      measured the same to 0.1 % (each slow-down starts bound by the last slice, where
      either sweeps most of an arm's range) and the occupancy update no slower. ISO
      13855's hand speed of 2.0 m/s: a1 or a2 alone, with the arm straight, moves the hand
      keypoint (0.81 m from the shoulder with the default dimensions) at 9.2 * 0.81 =
      7.5 m/s relative to the body
      (``test_default_rates_imply_iso_13855_hand_speed`` checks the 2.0).

    ``arm_limits``: which coupled arm limits bound the arms, ``recorded`` (the
    paper's widened to contain real people's arm poses) or ``paper`` ((15) as
    printed); module docstring.
    """

    v_max: float = 2.07
    omega_max: float = 5.4
    rho_rate_max: float = 2.5
    alpha_rate_max: list[float] = field(default_factory=lambda: [9.2, 9.2, 4.8, 5.9])
    arm_limits: str = "recorded"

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
        if self.arm_limits not in ARM_LIMITS:
            raise ValueError(
                f"{prefix}.arm_limits must be one of {sorted(ARM_LIMITS)}, got {self.arm_limits!r}"
            )

    @property
    def arm(self) -> ArmLimits:
        """The coupled arm limits ``arm_limits`` names."""
        return ARM_LIMITS[self.arm_limits]

    def rates(self) -> np.ndarray:
        """Maximum rate of every entry of p (12,): v_max for x and y."""
        alpha = np.asarray(self.alpha_rate_max, dtype=float)
        return np.concatenate(
            [[self.v_max, self.v_max, self.omega_max, self.rho_rate_max], alpha, alpha]
        )


def check_configuration(p) -> np.ndarray:
    """``p`` as a float (12,) array of its own; a clear ValueError for a wrong shape or NaN.

    Always a writable copy: numba compiles a kernel once per argument type, and a
    read-only ``p`` (a row of a frozen ``HumanConfigurations``) is another type, so the
    first live prediction after the predictor's warm-up (which passes a writable one)
    loaded another version of the sweep: a 73-90 ms stall with a warm cache."""
    array = np.array(p, dtype=float)
    if array.shape != (CONFIGURATION_SIZE,):
        raise ValueError(
            f"human configuration p must have shape ({CONFIGURATION_SIZE},), got {array.shape}"
        )
    if not np.all(np.isfinite(array)):
        raise ValueError(f"human configuration p must be finite, got {array.tolist()}")
    return array


def arm_violations_deg(alpha_deg, arm: ArmLimits = RECORDED_ARM_LIMITS) -> np.ndarray:
    """How far (degrees) an arm's (..., 4) angles lie below and above each bound, (..., 8):
    (15a) low, high, (15b) low, high, (15c) low, high, (15d) low, high; <= 0 inside."""
    a1, a2, a3, a4 = np.moveaxis(np.asarray(alpha_deg, dtype=float), -1, 0)
    lo2, hi2 = arm.alpha2_bounds_deg(a1)
    lo3, hi3 = arm.alpha3_bounds_deg(a1, a2)
    return np.stack([arm.alpha1[0] - a1, a1 - arm.alpha1[1], lo2 - a2, a2 - hi2, lo3 - a3,
                     a3 - hi3, arm.alpha4[0] - a4, a4 - arm.alpha4[1]], axis=-1)


def arm_violation_deg(alpha_deg, arm: ArmLimits = RECORDED_ARM_LIMITS) -> float:
    """How far (degrees) one arm's (4,) angles lie outside ``arm``; 0 if inside."""
    return max(float(np.max(arm_violations_deg(alpha_deg, arm))), 0.0)


def is_admissible(p, tolerance: float = 1e-9, arm: ArmLimits = RECORDED_ARM_LIMITS) -> bool:
    """Whether ``p`` satisfies the arm limits ``arm`` for both arms and (16), within
    ``tolerance`` (rad)."""
    p = check_configuration(p)
    tolerance_deg = np.degrees(tolerance)
    rho_deg = np.degrees(p[RHO])
    if rho_deg < RHO_LIMITS_DEG[0] - tolerance_deg or rho_deg > RHO_LIMITS_DEG[1] + tolerance_deg:
        return False
    return all(
        arm_violation_deg(np.degrees(p[offset : offset + 4]), arm) <= tolerance_deg
        for offset in ARM_OFFSETS.values()
    )


def project_arm_deg(alpha_deg: np.ndarray, arm: ArmLimits = RECORDED_ARM_LIMITS) -> np.ndarray:
    """Clamp one arm into ``arm`` in dependency order (a1, then a2 given a1, ...).

    The coupled region is not a box, so this is a clamp along each DOF given
    the ones before it, not a Euclidean projection: every output is
    admissible (the bounds of (15b) and (15c) never cross inside (15a)).
    """
    a1 = np.clip(alpha_deg[0], *arm.alpha1)
    a2 = np.clip(alpha_deg[1], *arm.alpha2_bounds_deg(a1))
    a3 = np.clip(alpha_deg[2], *arm.alpha3_bounds_deg(a1, a2))
    a4 = np.clip(alpha_deg[3], *arm.alpha4)
    return np.array([a1, a2, a3, a4])


def project_to_limits(p, arm: ArmLimits = RECORDED_ARM_LIMITS) -> np.ndarray:
    """An admissible configuration near ``p``: rho and each arm clamped into the limits."""
    p = check_configuration(p).copy()
    p[RHO] = np.radians(np.clip(np.degrees(p[RHO]), *RHO_LIMITS_DEG))
    for offset in ARM_OFFSETS.values():
        arm_deg = np.degrees(p[offset : offset + 4])
        p[offset : offset + 4] = np.radians(project_arm_deg(arm_deg, arm))
    return p


def _bounded_interval(value, reach, lower, upper):
    """[value -/+ reach] within [lower, upper], always containing ``value``."""
    low = min(max(value - reach, lower), value)
    high = max(min(value + reach, upper), value)
    return low, high


def _arm_intervals(alpha: list, reach: list, arm: ArmLimits) -> list:
    """Intervals (4 pairs) of one arm, radians; the coupled bounds evaluated in degrees.

    Plain floats: this runs per body per update, and numpy scalars cost 10x more.
    """
    rad, deg = math.radians, math.degrees
    swing = max(reach[0], reach[1])
    along, twist = shoulder_reach(alpha[1], swing, reach[2])
    a1 = _bounded_interval(alpha[0], along, *map(rad, arm.alpha1))
    # (15b) is linear in a1: its loosest bounds over [a1] are at the ends.
    bounds2 = [arm.alpha2_bounds_deg(deg(a)) for a in a1]
    a2 = _bounded_interval(alpha[1], swing, rad(min(b[0] for b in bounds2)),
                           rad(max(b[1] for b in bounds2)))
    # (15c) is bilinear in (a1, a2): its extremes over the box are at the corners (with
    # either sign of a3 too: the extremes of the larger of two bilinear bounds).
    bounds3 = [arm.alpha3_bounds_deg(deg(x), deg(y)) for x in a1 for y in a2]
    a3 = _bounded_interval(alpha[2], twist, rad(min(b[0] for b in bounds3)),
                           rad(max(b[1] for b in bounds3)))
    a4 = _bounded_interval(alpha[3], reach[3], *map(rad, arm.alpha4))
    return [a1, a2, a3, a4]


def reachable_intervals(p, horizon: float, limits: HumanLimits) -> np.ndarray:
    """Per-DOF intervals (12, 2) reachable within ``horizon`` (eq. 17), in radians/metres.

    Rows x and y are ``p -/+ v_max * horizon`` (the base polygon is what the
    occupancy uses for the position); theta is unlimited; rho and the arms are
    limited by ``limits.arm`` and (16) conservatively, a1 and a3 moving by
    :func:`shoulder_reach` (module docstring). Every interval contains the measured value.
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
        rows.extend(_arm_intervals(values[arm], reach[arm], limits.arm))
    intervals = np.array(rows)
    return intervals
