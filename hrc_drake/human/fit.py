"""Fit the human model's configuration ``p`` to skeleton keypoints.

``fit_configuration(model, keypoints)`` takes Azure Kinect keypoints (lower
case names -> world positions, m, z up) and returns the admissible
configuration whose model keypoints are closest, with the RMS keypoint error.

How: the torso first (x, y, theta, rho) from the pelvis, hips, spine, neck,
head, clavicles and shoulders, by least squares from a closed-form start;
then the arms (the torso held fixed) from their elbows, wrists, hands and
hand tips. The arm's four angles are searched in coordinates that follow
the model's coupled arm limits (``model.limits.arm``, of the form of
(15a)-(15d)): ``u in [0, 1]^4`` with ``a1`` between its
bounds, ``a2`` between its bounds at that ``a1``, ``a3`` between its bounds
at ``(a1, a2)``, and ``a4`` between its bounds. Every candidate is therefore
admissible, and the fit is the best admissible one rather than an
unconstrained one clamped afterwards. ``rho`` is bounded by (16) the same way.
Tracking (``initial``: the previous fit) refines both arms from it in one
least squares; an arm it does not explain, or explains poorly with a
shoulder angle held at a limit (:func:`_needs_search`), is refined from the
two closed-form solutions (elbow and forearm directions); a cold fit (no
``initial``) also tries the best few of a coarse grid. The legs' keypoints
(knees, ankles, feet) are neither fitted nor counted: the model's legs do not
walk (the lower body's polytope covers a stride), so the residual is the
upper body's. A keypoint that jumps (``outlier_error``) is left out of a
second fit, and its error still reported.

Cost: the kinematics is written out in closed form for the torso (one
chain for every keypoint off the forearms) and for an arm in its shoulder
frame (the keypoints moved there once per fit), compiled and vectorised over
the Levenberg-Marquardt stencil, whose trial step and finite-difference
Jacobian are one batched evaluation. One fit spends at most
``FIT_EVALUATIONS`` such evaluations in all: a hard bound on the work.

The job is split in three: the chains and the limit coordinates are in
:mod:`hrc_drake.human.fit_kinematics` (checked against the model's own when
built), the bounded least squares in :mod:`hrc_drake.human.least_squares`, and
this module holds the fit itself: seeds, searches, outliers and the public API.
"""

import math
from dataclasses import dataclass

import numpy as np

# The redundant aliases re-export the names this module's users import from it.
from hrc_drake.human.fit_kinematics import (
    _arm_chain,
    _neutral_configuration,
    _torso_chain,
    _torso_points,
    _torso_rotation,
    _unit_to_angles,
    arm_unit_from_angles,
)
from hrc_drake.human.fit_kinematics import arm_angles_from_unit as arm_angles_from_unit
from hrc_drake.human.least_squares import LSQ_EVALUATIONS as LSQ_EVALUATIONS
from hrc_drake.human.least_squares import LSQ_RELATIVE_DECREASE as LSQ_RELATIVE_DECREASE
from hrc_drake.human.least_squares import LSQ_TOLERANCE as LSQ_TOLERANCE
from hrc_drake.human.least_squares import _Budget, _least_squares_box
from hrc_drake.human.limits import (
    ARM_OFFSETS,
    RHO,
    RHO_LIMITS_DEG,
    THETA,
    ArmLimits,
)
from hrc_drake.human.poses import CONFIGURATION_SIZE

TORSO_KEYPOINTS = (
    "pelvis",
    "hip_left",
    "hip_right",
    "spine_navel",
    "spine_chest",
    "neck",
    "head",
    "clavicle_left",
    "clavicle_right",
    "shoulder_left",
    "shoulder_right",
)


ARM_KEYPOINTS = ("elbow", "wrist", "hand", "handtip")


IGNORED_KEYPOINTS = tuple(
    f"{part}_{side}" for part in ("knee", "ankle", "foot") for side in ARM_OFFSETS
)
"""Leg keypoints the model has no DOF for: not fitted, not in the residual."""


MINIMUM_KEYPOINTS = ("shoulder_left", "shoulder_right")
"""Also needed: ``pelvis`` or both hips."""


SHOULDERS = tuple(f"shoulder_{side}" for side in ARM_OFFSETS)


ARM_GRID = 5
"""Grid points per limit coordinate of the arm's seed search (5^4 seeds, bounds included)."""


ARM_SEEDS_REFINED = 4
"""The best seeds of the grid that are refined by least squares."""


ARM_EXACT_RMS = 1e-7
"""A fit this close (m) is taken as exact: no further seeds are tried."""


ARM_REFIT_RMS = 0.03
"""An arm fit worse than this (m) from the previous fit is tried from the closed-form
seeds, and worse than this from those, from the grid too."""


ARM_TRACKED_REFIT_RMS = 0.08
"""When tracking, an arm is searched again only if the previous fit leaves it worse than
this (m): a real arm is 2-4 cm off the model's (measured on the real recordings), a
wrong basin tens of centimetres."""


ARM_AT_BOUND = 1e-6
"""A limit coordinate this close to 0 or 1 holds its angle at a limit."""


FIT_EVALUATIONS = 160
"""Most batched residual evaluations of one whole fit (torso, arms, all seeds): a hard
bound on the work; a search that runs out keeps the best fit found so far."""


class FitError(ValueError):
    """The keypoints do not determine a configuration (too few, or not finite)."""


def _grid_seeds(points_per_axis: int) -> np.ndarray:
    axis = np.linspace(0.0, 1.0, points_per_axis)
    return np.stack(np.meshgrid(axis, axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 4)


_ARM_SEEDS = _grid_seeds(ARM_GRID)


def _check_keypoints(model, keypoints: dict) -> dict:
    """The keypoints the model defines, as float arrays; FitError naming a bad one."""
    if not isinstance(keypoints, dict):
        raise FitError(f"keypoints must be a dict of name -> (3,) position, got {type(keypoints)}")
    try:  # all at once when they are well formed, the usual case
        stacked = np.array(list(keypoints.values()), dtype=float)
    except (TypeError, ValueError):
        stacked = None
    if stacked is not None and stacked.shape == (len(keypoints), 3) and np.isfinite(stacked).all():
        return {
            name: point
            for name, point in zip(keypoints, stacked, strict=True)
            if name in model.local_keypoints and name not in IGNORED_KEYPOINTS
        }
    used = {}
    for name, position in keypoints.items():
        point = np.asarray(position, dtype=float)
        if point.shape != (3,):
            raise FitError(f"keypoint {name!r} must be a 3-vector, got shape {point.shape}")
        if not np.all(np.isfinite(point)):
            raise FitError(f"keypoint {name!r} is not finite: {point.tolist()}")
        if name in model.local_keypoints and name not in IGNORED_KEYPOINTS:
            used[name] = point
    return used


def _torso_start(model, points: dict, initial) -> np.ndarray:
    """x, y, theta, rho in closed form (or from ``initial`` when the torso is ill-posed)."""
    hips = ("hip_left" in points) and ("hip_right" in points)
    if "pelvis" in points:
        pivot = points["pelvis"]
    elif hips:
        pivot = 0.5 * (points["hip_left"] + points["hip_right"])
    else:
        raise FitError("need the pelvis or both hips to place the body")
    left = points["shoulder_left"] - points["shoulder_right"]
    if hips:
        left = left + points["hip_left"] - points["hip_right"]
    if np.hypot(left[0], left[1]) < 1e-6:
        if initial is None:
            raise FitError("shoulders and hips give no heading")
        theta = initial[THETA]
    else:
        theta = np.arctan2(-left[0], left[1])
    forward = np.array([np.cos(theta), np.sin(theta), 0.0])
    up = 0.5 * (points["shoulder_left"] + points["shoulder_right"]) - pivot
    rho = np.arctan2(up @ forward, up[2])
    return np.array([pivot[0], pivot[1], theta, rho])


def _fit_torso(model, points: dict, start: np.ndarray, budget: _Budget) -> np.ndarray:
    names = tuple(name for name in TORSO_KEYPOINTS if name in points)
    chain = _torso_chain(model)
    rows = chain.rows(names)
    local, on_torso, offsets = chain.local[rows], chain.on_torso[rows], chain.offsets[rows]
    targets = np.array([points[name] for name in names]).ravel()

    def residuals(q_batch):
        return _torso_points(q_batch, local, on_torso, offsets).reshape(len(q_batch), -1) - targets

    rho_low, rho_high = np.radians(RHO_LIMITS_DEG)
    lower = np.array([-np.inf, -np.inf, -np.inf, rho_low])
    upper = np.array([np.inf, np.inf, np.inf, rho_high])
    torso, _ = _least_squares_box(residuals, start, lower, upper, budget)
    torso[THETA] = (torso[THETA] + np.pi) % (2.0 * np.pi) - np.pi
    return torso


def _arm_closed_form(upper: np.ndarray, forearm, arm: ArmLimits) -> list:
    """Arm angles (both shoulder branches) from the upper arm and forearm directions.

    Directions in the shoulder frame of :class:`_ArmChain`, where the upper
    arm points along ``Rx(-a1) Ry(-a2) (0, 0, -1)`` and the forearm along
    ``Rx(-a1) Ry(-a2) Rz(a3) (sin a4, 0, cos a4)``: exact for exact keypoints,
    seeds for the least squares otherwise. Scalar arithmetic (``math``): it runs
    in the tracking loop, where numpy's per-call cost would dominate.
    """
    ux, uy, uz = (float(value) for value in upper)
    norm = math.sqrt(ux * ux + uy * uy + uz * uz)
    if norm < 1e-9:
        return []
    ux, uy, uz = ux / norm, uy / norm, uz / norm
    seeds = []
    flexion = math.asin(min(max(ux, -1.0), 1.0))
    for a2 in (flexion, math.pi - flexion):
        c2, s2 = math.cos(a2), math.sin(a2)
        a1 = math.atan2(-uy / c2, -uz / c2) if abs(c2) > 1e-9 else 0.0
        a3, a4 = 0.0, math.pi
        if forearm is not None and np.linalg.norm(forearm) > 1e-9:
            fx, fy, fz = (float(value) for value in forearm)
            c1, s1 = math.cos(a1), math.sin(a1)
            fy, fz = c1 * fy - s1 * fz, s1 * fy + c1 * fz  # Rx(a1)
            fx, fz = c2 * fx + s2 * fz, c2 * fz - s2 * fx  # Ry(a2)
            norm_local = math.sqrt(fx * fx + fy * fy + fz * fz)
            fx, fy, fz = fx / norm_local, fy / norm_local, fz / norm_local
            a4 = math.acos(min(max(fz, -1.0), 1.0))
            a3 = math.atan2(fy, fx) if math.hypot(fx, fy) > 1e-9 else 0.0
        seeds.append(_turn_into_limits(np.array([a1, a2, a3, a4]), arm))
    return seeds


def _turn_into_limits(alpha: np.ndarray, arm: ArmLimits) -> np.ndarray:
    """``alpha`` (4,) with a1, a2, a3 moved by whole turns to lie in (or nearest) their
    bounds in ``arm``.

    The limits of a3 reach past 180 deg (up to 186 deg at a1 = 160 deg), so
    an angle wrapped into (-180, 180] deg can be the right pose outside them.
    """
    degrees = [math.degrees(math.atan2(math.sin(value), math.cos(value))) for value in alpha]

    def nearest(value, low, high):
        candidates = (value - 360.0, value, value + 360.0)
        return min(candidates, key=lambda c: max(low - c, 0.0) + max(c - high, 0.0))

    a1 = nearest(degrees[0], *arm.alpha1)
    a2 = nearest(degrees[1], *arm.alpha2_bounds_deg(a1))
    a3 = nearest(degrees[2], *arm.alpha3_bounds_deg(a1, a2))
    return np.radians([a1, a2, a3, degrees[3]])


class _ArmProblem:
    """One arm's keypoints moved into its shoulder frame, and their residuals."""

    def __init__(self, model, side: str, names: tuple, shoulder, torso_rotation, points):
        self.side = side
        self.names = names
        self.arm = model.limits.arm
        self.chain = _arm_chain(model, side, names)
        targets = (np.array([points[name] for name in names]) - shoulder) @ torso_rotation
        self.targets = targets * self.chain.mirror
        self.flat_targets = self.targets.ravel()

    def residuals(self, u_batch: np.ndarray) -> np.ndarray:
        """Residuals (N, 3k) for limit coordinates (N, 4)."""
        angles = _unit_to_angles(u_batch, self.arm)
        return self.chain(angles).reshape(len(u_batch), -1) - self.flat_targets


def _refine_arms(problems: list, starts: list, budget: _Budget) -> list:
    """Several arms refined together (one least squares, block by block): [(u, cost)]."""
    count = len(problems)
    sizes = np.cumsum([0] + [problem.flat_targets.size for problem in problems])
    chain, arm = problems[0].chain, problems[0].arm
    if all(problem.chain.same_points(chain) for problem in problems):
        # The same keypoints on each arm: in their shoulder frames the arms
        # are one chain, evaluated for all arms at once.
        targets = np.concatenate([problem.flat_targets for problem in problems])

        def residuals(u_batch):
            angles = _unit_to_angles(u_batch.reshape(len(u_batch) * count, 4), arm)
            return chain(angles).reshape(len(u_batch), -1) - targets

    else:

        def residuals(u_batch):
            return np.hstack(
                [
                    problem.residuals(u_batch[:, 4 * i : 4 * i + 4])
                    for i, problem in enumerate(problems)
                ]
            )

    u, r = _least_squares_box(
        residuals, np.concatenate(starts), np.zeros(4 * count), np.ones(4 * count), budget
    )
    return [
        (u[4 * i : 4 * i + 4], float(np.sum(r[sizes[i] : sizes[i + 1]] ** 2))) for i in range(count)
    ]


def _search_arm(problem: _ArmProblem, best_u, best_cost: float, budget: _Budget, grid: bool):
    """An arm the previous fit does not explain: from the closed-form seeds, then a grid."""
    acceptable = len(problem.names) * ARM_REFIT_RMS**2
    exact = len(problem.names) * ARM_EXACT_RMS**2
    if problem.names[0].startswith("elbow"):
        targets = problem.targets
        forearm = targets[-1] - targets[0] if len(targets) > 1 else None
        for alpha in _arm_closed_form(targets[0], forearm, problem.arm):
            if best_u is not None and budget.left <= 0:
                break
            start = arm_unit_from_angles(alpha, problem.arm)
            [(u, cost)] = _refine_arms([problem], [start], budget)
            if cost < best_cost:
                best_u, best_cost = u, cost
            if best_cost < exact:
                break
    if grid and best_cost > acceptable and (best_u is None or budget.left > 0):
        # The arm's limits allow two branches for one elbow position, so the
        # seeds come from a grid over all four coordinates, best few refined.
        grid_cost = np.sum(problem.residuals(_ARM_SEEDS) ** 2, axis=1)
        budget.spend(1)
        for index in np.argsort(grid_cost)[:ARM_SEEDS_REFINED]:
            if best_u is not None and budget.left <= 0:
                break
            [(u, cost)] = _refine_arms([problem], [_ARM_SEEDS[index]], budget)
            if cost < best_cost:
                best_u, best_cost = u, cost
            if best_cost < exact:
                break
    return best_u, best_cost


def _needs_search(problem: _ArmProblem, u, cost: float, tracking: bool) -> bool:
    """Whether an arm fit is searched again from the closed-form seeds (and, cold, a grid).

    Cold: if it is worse than :data:`ARM_REFIT_RMS`. Tracking: if it is worse than
    :data:`ARM_TRACKED_REFIT_RMS`, or worse than :data:`ARM_REFIT_RMS` with a shoulder
    angle (a1, a2, a3) held at a limit: the previous fit's basin has run into a bound,
    and the pose may be the shoulder's other branch (measured on the real reach, where
    a tracked arm sat at a1's bound 1 cm worse than the other branch).
    """
    count = len(problem.names)
    if u is None or cost > count * (ARM_TRACKED_REFIT_RMS if tracking else ARM_REFIT_RMS) ** 2:
        return True
    if not tracking or cost <= count * ARM_REFIT_RMS**2:
        return False
    return bool(np.any(u[:3] <= ARM_AT_BOUND) or np.any(u[:3] >= 1.0 - ARM_AT_BOUND))


def _arm_problems(model, points: dict, p: np.ndarray) -> list:
    """The arms with keypoints, moved into their shoulder frames at the torso of ``p``."""
    torso_rotation = _torso_rotation(p[THETA], p[RHO])
    chain = _torso_chain(model)
    shoulders = chain(p[None, :4], chain.rows(SHOULDERS))[0]
    problems = []
    for side, shoulder in zip(ARM_OFFSETS, shoulders, strict=True):
        names = tuple(f"{part}_{side}" for part in ARM_KEYPOINTS if f"{part}_{side}" in points)
        if names:
            problems.append(_ArmProblem(model, side, names, shoulder, torso_rotation, points))
    return problems


def _fit_arms(model, points: dict, p: np.ndarray, initial, budget: _Budget) -> tuple:
    """Both arms' angles with the torso of ``p`` held fixed: p and the arms' problems.

    Seeds, each tried only while the fit is still poor: the previous fit
    (tracking; both arms in one least squares), the two closed-form
    branches, the best few of a grid. The keypoints are moved into each
    arm's shoulder frame once, so the least squares runs on the arm's own
    short chain. An arm without keypoints keeps its angles from ``p``.
    """
    problems = _arm_problems(model, points, p)
    if not problems:
        return p, problems
    if initial is not None:  # tracking: the previous fit is almost always the right basin
        starts = [
            arm_unit_from_angles(initial[ARM_OFFSETS[problem.side] :][:4], problem.arm)
            for problem in problems
        ]
        fits = _refine_arms(problems, starts, budget)
    else:
        fits = [(None, np.inf)] * len(problems)
    p = p.copy()
    for problem, (u, arm_cost) in zip(problems, fits, strict=True):
        if _needs_search(problem, u, arm_cost, tracking=initial is not None):
            u, arm_cost = _search_arm(problem, u, arm_cost, budget, grid=initial is None)
        offset = ARM_OFFSETS[problem.side]
        p[offset : offset + 4] = _unit_to_angles(u[None], problem.arm)[:, 0]
    return p, problems


@dataclass(frozen=True)
class FitResult:
    """A fit: the configuration, its RMS residual (m) over the keypoints fitted, and the
    error (m) of every upper-body keypoint given, the ``outliers`` (left out) included."""

    configuration: np.ndarray
    residual: float
    errors: dict
    outliers: tuple = ()

    @property
    def max_error(self) -> float:
        """The largest keypoint error (m): what the occupancy's margin must cover."""
        return max(self.errors.values(), default=0.0)


def _fit(model, points: dict, initial) -> tuple[np.ndarray, float, dict]:
    """The fit of ``points`` (checked, at least the minimum): p, its RMS residual and the
    error of each keypoint."""
    p = _neutral_configuration() if initial is None else initial.copy()
    budget = _Budget(FIT_EVALUATIONS)
    p[:4] = _fit_torso(model, points, _torso_start(model, points, initial), budget)
    p, problems = _fit_arms(model, points, p, initial, budget)
    # The arm angles come from the limit coordinates: admissible, so
    # projecting them again only rounds.
    p = model.project_to_limits(p)
    errors = _keypoint_errors(model, points, p, problems)
    residual = float(np.sqrt(np.mean(np.square(list(errors.values())))))
    return p, residual, errors


def _keypoint_errors(model, points: dict, p: np.ndarray, problems=None) -> dict:
    """Distance (m) between each given keypoint and the model's at ``p``; ``problems``: the
    arms' (:func:`_arm_problems`) at the torso of ``p``, when already built."""
    if problems is None:
        problems = _arm_problems(model, points, p)
    arm_names = {name for problem in problems for name in problem.names}
    body = [name for name in points if name not in arm_names]
    errors = {}
    if body:
        chain = _torso_chain(model)
        fitted = chain(p[None, :4], chain.rows(body))[0]
        targets = np.array([points[name] for name in body])
        errors.update(zip(body, np.linalg.norm(fitted - targets, axis=1).tolist(), strict=True))
    for problem in problems:
        offset = ARM_OFFSETS[problem.side]
        arm = problem.chain(p[offset : offset + 4].reshape(4, 1))[0] - problem.targets
        errors.update(zip(problem.names, np.linalg.norm(arm, axis=1).tolist(), strict=True))
    return errors


def _check_fit_inputs(model, keypoints: dict, initial):
    points = _check_keypoints(model, keypoints)
    missing = [name for name in MINIMUM_KEYPOINTS if name not in points]
    if missing:
        raise FitError(f"missing keypoints {missing}: cannot fit the torso")
    if initial is not None:
        initial = np.asarray(initial, dtype=float)
        if initial.shape != (CONFIGURATION_SIZE,) or not np.all(np.isfinite(initial)):
            raise FitError(f"initial must be a finite ({CONFIGURATION_SIZE},) configuration")
    return points, initial


def _refit_without(model, rest: dict, p: np.ndarray, left_out: str) -> tuple[np.ndarray, float]:
    """The fit of ``rest`` (the keypoints of ``p``'s fit but ``left_out``), warm from ``p``,
    and its RMS residual. An arm keypoint left out changes only its arm's least squares,
    so the torso and the other arm are kept from ``p``; any other is fitted again in full."""
    part, _, side = left_out.rpartition("_")
    if part not in ARM_KEYPOINTS or side not in ARM_OFFSETS:
        refit, residual, _ = _fit(model, rest, p)
        return refit, residual
    problems = _arm_problems(model, rest, p)
    refit = p.copy()
    budget = _Budget(FIT_EVALUATIONS)
    offset = ARM_OFFSETS[side]
    for problem in problems:
        if problem.side == side:
            start = arm_unit_from_angles(p[offset : offset + 4], problem.arm)
            [(u, cost)] = _refine_arms([problem], [start], budget)
            if _needs_search(problem, u, cost, tracking=True):
                u, cost = _search_arm(problem, u, cost, budget, grid=False)
            refit[offset : offset + 4] = _unit_to_angles(u[None], problem.arm)[:, 0]
    refit = model.project_to_limits(refit)
    errors = _keypoint_errors(model, rest, refit, problems)
    return refit, float(np.sqrt(np.mean(np.square(list(errors.values())))))


def fit_keypoints(model, keypoints: dict, initial=None, outlier_error=None) -> FitResult:
    """The fit of :func:`fit_configuration`, with each keypoint's error.

    ``outlier_error`` (m): if the worst keypoint's error exceeds it, that
    keypoint (not a shoulder or the pelvis) is left out and the rest fitted
    again, warm from the first fit; the second fit is kept if it explains the
    rest better. The errors are always those of every keypoint given, so an
    occupancy grown by :attr:`FitResult.max_error` still covers the jump.
    """
    points, initial = _check_fit_inputs(model, keypoints, initial)
    p, residual, errors = _fit(model, points, initial)
    if outlier_error is None or len(points) <= len(MINIMUM_KEYPOINTS) + 2:
        return FitResult(p, residual, errors)
    worst = max(errors, key=errors.get)
    if errors[worst] <= outlier_error or worst in MINIMUM_KEYPOINTS + ("pelvis",):
        return FitResult(p, residual, errors)
    rest = {name: point for name, point in points.items() if name != worst}
    if "pelvis" not in rest and not {"hip_left", "hip_right"} <= rest.keys():
        return FitResult(p, residual, errors)
    refit, refit_residual = _refit_without(model, rest, p, worst)
    before = np.sqrt(np.mean([errors[name] ** 2 for name in rest]))
    if refit_residual >= before:
        return FitResult(p, residual, errors)
    return FitResult(refit, refit_residual, _keypoint_errors(model, points, refit), (worst,))


def fit_configuration(model, keypoints: dict, initial=None) -> tuple[np.ndarray, float]:
    """The admissible configuration ``p`` (12,) best fitting ``keypoints``, and the residual.

    ``keypoints``: Azure Kinect joint names (lower case) -> (3,) world
    positions (m, z up); names the model does not define (nose, eyes, thumbs)
    and the legs' (knees, ankles, feet) are ignored, and missing ones are not
    fitted. At least ``shoulder_left``, ``shoulder_right`` and ``pelvis`` (or
    both hips) are needed, else :class:`FitError`. An arm without keypoints
    keeps its angles from ``initial`` (the previous fit, which also
    warm-starts the search) or hangs straight. The residual is the RMS
    distance (m) between the given upper-body keypoints and the model's at ``p``.
    """
    points, initial = _check_fit_inputs(model, keypoints, initial)
    p, residual, _ = _fit(model, points, initial)
    return p, residual
