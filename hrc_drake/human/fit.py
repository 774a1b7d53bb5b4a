"""Fit the human model's configuration ``p`` to skeleton keypoints.

``fit_configuration(model, keypoints)`` takes Azure Kinect keypoints (lower
case names -> world positions, m, z up) and returns the admissible
configuration whose model keypoints are closest, with the RMS keypoint error.

How: the torso first (x, y, theta, rho) from the pelvis, hips, spine, neck,
head, clavicles and shoulders, by least squares from a closed-form start;
then the arms (the torso held fixed) from their elbows, wrists, hands and
hand tips. The arm's four angles are searched in coordinates that follow
the coupled limits (15a)-(15d): ``u in [0, 1]^4`` with ``a1`` between its
bounds, ``a2`` between its bounds at that ``a1``, ``a3`` between its bounds
at ``(a1, a2)``, and ``a4`` between its bounds. Every candidate is therefore
admissible, and the fit is the best admissible one rather than an
unconstrained one clamped afterwards. ``rho`` is bounded by (16) the same way.
Tracking (``initial``: the previous fit) refines both arms from it in one
least squares; an arm it does not explain is refined from the two
closed-form solutions (elbow and forearm directions); a cold fit (no
``initial``) also tries the best few of a coarse grid. The legs' keypoints
(knees, ankles, feet) are neither fitted nor counted: the model's legs do not
walk (the lower body's polytope covers a stride), so the residual is the
upper body's. A keypoint that jumps (``outlier_error``) is left out of a
second fit, and its error still reported.

Cost: the kinematics is written out in closed form for the torso (one
chain for every keypoint off the forearms) and for an arm in its shoulder
frame (the keypoints moved there once per fit), vectorised over the
Levenberg-Marquardt stencil, whose trial step and finite-difference
Jacobian are one batched evaluation. One fit spends at most
``FIT_EVALUATIONS`` such evaluations in all: a hard bound on the work. Both
chains are checked against the model's own (``HumanModel.chains``,
``HumanModel.local_keypoints``) when built, so they are the model's geometry.
"""

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numba import njit

from hrc_drake.human.limits import (
    ALPHA1_LIMITS_DEG,
    ALPHA4_LIMITS_DEG,
    ARM_OFFSETS,
    RHO,
    RHO_LIMITS_DEG,
    THETA,
    alpha2_bounds_deg,
    alpha3_bounds_deg,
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
LSQ_EVALUATIONS = 40
"""Most batched residual evaluations of one least-squares refinement."""
FIT_EVALUATIONS = 160
"""Most batched residual evaluations of one whole fit (torso, arms, all seeds): a hard
bound on the work; a search that runs out keeps the best fit found so far."""
LSQ_STEP = 1e-7
"""Forward-difference step of the Jacobian."""
LSQ_EXACT_COST = 1e-24
"""A sum of squared errors (m^2) this small is exact: the refinement stops."""
LSQ_TOLERANCE = 1e-6
"""The refinement stops when a step moves no coordinate further than this..."""
LSQ_RELATIVE_DECREASE = 1e-3
"""... or lowers the cost by less than this fraction."""


class FitError(ValueError):
    """The keypoints do not determine a configuration (too few, or not finite)."""


def _grid_seeds(points_per_axis: int) -> np.ndarray:
    axis = np.linspace(0.0, 1.0, points_per_axis)
    return np.stack(np.meshgrid(axis, axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 4)


_ARM_SEEDS = _grid_seeds(ARM_GRID)


def _rotate(points: np.ndarray, axis: int, angle: np.ndarray) -> np.ndarray:
    """Points (N, k, 3) rotated about a coordinate axis by per-batch angles (N,)."""
    i, j = (axis + 1) % 3, (axis + 2) % 3
    c = np.cos(angle)[:, None]
    s = np.sin(angle)[:, None]
    rotated = points.copy()
    rotated[..., i] = c * points[..., i] - s * points[..., j]
    rotated[..., j] = s * points[..., i] + c * points[..., j]
    return rotated


def _check_joint(joint, axis: int, dof: int, sign: float, angle_offset: float = 0.0) -> None:
    if (joint.axis, joint.dof, joint.sign, joint.angle_offset) != (axis, dof, sign, angle_offset):
        raise ValueError(f"the fit's kinematics does not match the model's joint {joint}")


class _TorsoChain:
    """World positions of the keypoints off the forearms as a function of (x, y, theta, rho).

    A point of a frame carried by the torso (the shoulders too: their
    keypoint is the arm chain's origin, which the arm's angles do not move)
    is expressed once in the torso frame; the torso joint and the base pose
    are then applied per call in closed form.
    ``index[name]`` is the keypoint's row in the result.
    """

    def __init__(self, model):
        neutral = _neutral_configuration()
        self.index = {}
        local, on_torso, offsets = [], [], []
        for name, (frame, position) in model.local_keypoints.items():
            chain = model.chains[frame]
            if frame.startswith("forearm"):
                continue
            if any(joint.dof in range(4, CONFIGURATION_SIZE) for joint in chain[:-1]):
                if np.any(np.asarray(position)):
                    raise ValueError(f"keypoint {name!r} moves with an arm: not a torso keypoint")
            point = np.asarray(position, dtype=float)
            if chain:
                torso = chain[-1]
                _check_joint(torso, axis=1, dof=RHO, sign=1.0)
                for joint in chain[:-1]:
                    angle = np.array([joint.sign * neutral[joint.dof] + joint.angle_offset])
                    point = _rotate(point[None, None], joint.axis, angle)[0, 0] + joint.offset
                offsets.append(torso.offset)
            else:
                offsets.append((0.0, 0.0, 0.0))
            self.index[name] = len(local)
            local.append(point)
            on_torso.append(bool(chain))
        self.local = np.array(local)
        self.on_torso = np.array(on_torso, dtype=bool)
        self.offsets = np.array(offsets, dtype=float)

    def rows(self, names) -> np.ndarray:
        return np.array([self.index[name] for name in names], dtype=int)

    def __call__(self, q: np.ndarray, rows=None) -> np.ndarray:
        """Positions (N, k, 3) for torso coordinates q (N, 4) = (x, y, theta, rho), of the
        keypoints in ``rows`` (all when None)."""
        if rows is None:
            return _torso_points(q, self.local, self.on_torso, self.offsets)
        return _torso_points(q, self.local[rows], self.on_torso[rows], self.offsets[rows])


@njit(cache=True)
def _torso_points(q, local, on_torso, offsets):
    """:class:`_TorsoChain` compiled: ``Rz(theta) (Ry(rho) local + offset) + (x, y, 0)``
    for each q (N, 4), ``rho`` applied to the points on the torso (``on_torso`` 1) only."""
    out = np.empty((q.shape[0], local.shape[0], 3))
    for n in range(q.shape[0]):
        ct, st = np.cos(q[n, 2]), np.sin(q[n, 2])
        cr, sr = np.cos(q[n, 3]), np.sin(q[n, 3])
        for i in range(local.shape[0]):
            c, s = (cr, sr) if on_torso[i] else (1.0, 0.0)
            bx = c * local[i, 0] + s * local[i, 2] + offsets[i, 0]
            by = local[i, 1] + offsets[i, 1]
            out[n, i, 0] = ct * bx - st * by + q[n, 0]
            out[n, i, 1] = st * bx + ct * by + q[n, 1]
            out[n, i, 2] = c * local[i, 2] - s * local[i, 0] + offsets[i, 2]
    return out


class _ArmChain:
    """One arm's keypoints in its shoulder frame as a function of the arm's four angles.

    The shoulder frame is the torso frame moved to the shoulder joint and,
    for the left arm, mirrored in the sagittal plane (y -> -y), which turns
    the left arm's chain into the right arm's: ``Rx(-a1) Ry(-a2) Rz(a3)``
    then the elbow ``Ry(a4 - 180 deg)`` (see :mod:`hrc_drake.human.model`).
    The elbow and the arm's keypoints lie on the limbs' long axes, so a
    keypoint is ``elbow_z * E - z * F`` with ``E`` the upper arm's axis and
    ``F`` the forearm's direction, written out in closed form.
    """

    def __init__(self, model, side: str, names):
        offset = ARM_OFFSETS[side]
        mirror = 1.0 if side == "right" else -1.0
        rotation, flexion, abduction, _ = model.chains[f"upper_arm_{side}"]
        elbow = model.chains[f"forearm_{side}"][0]
        _check_joint(rotation, axis=2, dof=offset + 2, sign=mirror)
        _check_joint(flexion, axis=1, dof=offset + 1, sign=-1.0)
        _check_joint(abduction, axis=0, dof=offset, sign=-mirror)
        _check_joint(elbow, axis=1, dof=offset + 3, sign=1.0, angle_offset=-np.pi)
        if any(np.any(np.asarray(joint.offset)) for joint in (rotation, flexion)):
            raise ValueError("the fit's arm kinematics needs the shoulder's axes to intersect")
        if np.any(np.asarray(elbow.offset)[:2]):
            raise ValueError("the fit's arm kinematics needs the elbow on the upper arm's axis")
        self.mirror = np.array([1.0, mirror, 1.0])
        self.elbow_z = float(elbow.offset[2])
        axial = []
        for name in names:
            frame, position = model.local_keypoints[name]
            if frame != f"forearm_{side}" or np.any(np.asarray(position)[:2]):
                raise ValueError(f"arm keypoint {name!r} must lie on the forearm's axis")
            axial.append(position[2])
        self.axial = np.array(axial, dtype=float)

    def same_points(self, other: "_ArmChain") -> bool:
        """Whether ``other`` gives the same positions (the other arm, the same keypoints)."""
        return self.elbow_z == other.elbow_z and np.array_equal(self.axial, other.axial)

    def __call__(self, alpha: np.ndarray) -> np.ndarray:
        """Positions (N, k, 3) in the shoulder frame for arm angles alpha (4, N) (rad)."""
        return _arm_points(alpha, self.elbow_z, self.axial)


@njit(cache=True)
def _arm_points(alpha, elbow_z, axial):
    """:class:`_ArmChain` compiled: ``elbow_z * E - axial * F`` for each column of alpha."""
    out = np.empty((alpha.shape[1], axial.shape[0], 3))
    for n in range(alpha.shape[1]):
        c1, s1 = np.cos(alpha[0, n]), np.sin(alpha[0, n])
        c2, s2 = np.cos(alpha[1, n]), np.sin(alpha[1, n])
        c3, s3 = np.cos(alpha[2, n]), np.sin(alpha[2, n])
        c4, s4 = np.cos(alpha[3, n]), np.sin(alpha[3, n])
        upper = (-s2, s1 * c2, c1 * c2)  # Rx(-a1) Ry(-a2) e_z
        x, y, z = c3 * s4, s3 * s4, c4  # Rz(a3) (sin a4, 0, cos a4)
        x, z = c2 * x - s2 * z, s2 * x + c2 * z  # Ry(-a2)
        forearm = (x, c1 * y + s1 * z, c1 * z - s1 * y)  # Rx(-a1)
        for i in range(axial.shape[0]):
            for j in range(3):
                out[n, i, j] = elbow_z * upper[j] - axial[i] * forearm[j]
    return out


@lru_cache(maxsize=16)
def _torso_chain(model) -> _TorsoChain:
    return _TorsoChain(model)


@lru_cache(maxsize=64)
def _arm_chain(model, side: str, names: tuple) -> _ArmChain:
    return _ArmChain(model, side, names)


def _bilinear_bounds() -> np.ndarray:
    """The coupled bounds (15b)-(15c) as ``c0 + c1 a1 + c2 a2 + c3 a1 a2`` (degrees), rows
    low a2, high a2, low a3, high a3: taken from :mod:`hrc_drake.human.limits` at four corners
    and checked there on a grid, so the compiled coordinates below are the limits' own."""
    functions = (
        lambda a1, a2: alpha2_bounds_deg(a1)[0],
        lambda a1, a2: alpha2_bounds_deg(a1)[1],
        lambda a1, a2: alpha3_bounds_deg(a1, a2)[0],
        lambda a1, a2: alpha3_bounds_deg(a1, a2)[1],
    )
    coefficients = []
    grid = np.linspace(-200.0, 200.0, 9)
    a1, a2 = np.meshgrid(grid, grid)
    for bound in functions:
        f00, f10, f01, f11 = (float(bound(x, y)) for x, y in ((0, 0), (1, 0), (0, 1), (1, 1)))
        c = np.array([f00, f10 - f00, f01 - f00, f11 - f10 - f01 + f00])
        if not np.allclose(c[0] + c[1] * a1 + c[2] * a2 + c[3] * a1 * a2, bound(a1, a2), atol=1e-9):
            raise ValueError("the fit's limit coordinates need the bounds (15b)-(15c) bilinear")
        coefficients.append(c)
    return np.array(coefficients)


_ARM_BOUNDS = _bilinear_bounds()
_ARM_RANGES = np.array([ALPHA1_LIMITS_DEG, ALPHA4_LIMITS_DEG], dtype=float)


@njit(cache=True)
def _angles_from_unit(u, ranges, bounds):
    """Arm angles (4, N) in radians from limit coordinates u (N, 4), compiled (see
    :func:`_unit_to_angles`); ``ranges``: a1's and a4's limits; ``bounds``: the coupled
    ones, :func:`_bilinear_bounds`."""
    out = np.empty((4, u.shape[0]))
    for n in range(u.shape[0]):
        a1 = ranges[0, 0] + u[n, 0] * (ranges[0, 1] - ranges[0, 0])
        low = bounds[0, 0] + bounds[0, 1] * a1
        high = bounds[1, 0] + bounds[1, 1] * a1
        a2 = low + u[n, 1] * (high - low)
        low = bounds[2, 0] + bounds[2, 1] * a1 + bounds[2, 2] * a2 + bounds[2, 3] * a1 * a2
        high = bounds[3, 0] + bounds[3, 1] * a1 + bounds[3, 2] * a2 + bounds[3, 3] * a1 * a2
        a3 = low + u[n, 2] * (high - low)
        a4 = ranges[1, 0] + u[n, 3] * (ranges[1, 1] - ranges[1, 0])
        out[0, n] = np.radians(a1)
        out[1, n] = np.radians(a2)
        out[2, n] = np.radians(a3)
        out[3, n] = np.radians(a4)
    return out


def _unit_to_angles(u: np.ndarray) -> np.ndarray:
    """Arm angles (4, N) in radians from limit coordinates u (N, 4): a1 between its bounds,
    a2 between its bounds at that a1, a3 between its bounds at (a1, a2), a4 between its bounds."""
    return _angles_from_unit(np.ascontiguousarray(u, dtype=float), _ARM_RANGES, _ARM_BOUNDS)


def arm_angles_from_unit(u: np.ndarray) -> np.ndarray:
    """Arm angles (N, 4) in radians from limit coordinates u (N, 4) in [0, 1]."""
    return _unit_to_angles(np.atleast_2d(np.asarray(u, dtype=float))).T


def arm_unit_from_angles(alpha: np.ndarray) -> np.ndarray:
    """The inverse of :func:`arm_angles_from_unit` for one arm (4,), clipped into [0, 1]."""
    a1, a2, a3, a4 = (float(value) for value in np.degrees(alpha))

    def unit(value, low, high):
        return min(max((value - float(low)) / (float(high) - float(low)), 0.0), 1.0)

    u1 = unit(a1, *ALPHA1_LIMITS_DEG)
    a1 = ALPHA1_LIMITS_DEG[0] + u1 * (ALPHA1_LIMITS_DEG[1] - ALPHA1_LIMITS_DEG[0])
    lo2, hi2 = alpha2_bounds_deg(a1)
    u2 = unit(a2, lo2, hi2)
    a2 = float(lo2) + u2 * float(hi2 - lo2)
    u3 = unit(a3, *alpha3_bounds_deg(a1, a2))
    u4 = unit(a4, *ALPHA4_LIMITS_DEG)
    return np.array([u1, u2, u3, u4])


def _neutral_configuration() -> np.ndarray:
    """Arms hanging straight (a = 0, a4 = 180 deg), torso upright."""
    p = np.zeros(CONFIGURATION_SIZE)
    for offset in ARM_OFFSETS.values():
        p[offset + 3] = np.radians(ALPHA4_LIMITS_DEG[1])
    return p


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


class _Budget:
    """Residual evaluations left for one fit, shared by all its refinements."""

    def __init__(self, evaluations: int):
        self.left = evaluations

    def take(self) -> int:
        """The evaluations the next refinement may use (at least its starting point)."""
        return max(1, min(LSQ_EVALUATIONS, self.left))

    def spend(self, evaluations: int) -> None:
        self.left -= evaluations


@njit(cache=True)
def _stencil(x, upper, step):
    """``x`` and its forward-difference neighbours (n + 1, n), steps pointing into the box."""
    n = x.shape[0]
    h = np.empty(n)
    points = np.empty((n + 1, n))
    for i in range(n):
        h[i] = step if x[i] + step <= upper[i] else -step
    for k in range(n + 1):
        points[k] = x
    for i in range(n):
        points[i + 1, i] = x[i] + h[i]
    return points, h


@njit(cache=True)
def _linearise(values, h):
    """Residuals at the stencil's centre, their Jacobian and the sum of their squares."""
    m, n = values.shape[1], h.shape[0]
    r = values[0].copy()
    jacobian = np.empty((m, n))
    cost = 0.0
    for j in range(m):
        cost += r[j] * r[j]
        for i in range(n):
            jacobian[j, i] = (values[i + 1, j] - r[j]) / h[i]
    return r, jacobian, cost


@njit(cache=True)
def _normal_equations(jacobian, r, x, lower, upper):
    """Gradient and Gauss-Newton matrix, with the variables on a bound that the gradient
    pushes outwards held (a projected step would stall on them); whether all are held."""
    m, n = jacobian.shape
    gradient = np.zeros(n)
    normal = np.zeros((n, n))
    for i in range(n):
        for j in range(m):
            gradient[i] += jacobian[j, i] * r[j]
        for k in range(n):
            for j in range(m):
                normal[i, k] += jacobian[j, i] * jacobian[j, k]
    held = 0
    for i in range(n):
        if (x[i] <= lower[i] and gradient[i] > 0.0) or (x[i] >= upper[i] and gradient[i] < 0.0):
            held += 1
            gradient[i] = 0.0
            normal[i, :] = 0.0
            normal[:, i] = 0.0
            normal[i, i] = 1.0
    return gradient, normal, held == n


@njit(cache=True)
def _damped_step(normal, gradient, damping):
    """The Levenberg-Marquardt step (diagonal scaling) and the decrease it predicts."""
    n = gradient.shape[0]
    system = normal.copy()
    for i in range(n):
        system[i, i] += damping * (normal[i, i] + 1e-9)
    move = np.linalg.solve(system, gradient)
    predicted = 0.0
    for i in range(n):
        predicted += 2.0 * move[i] * gradient[i]
        for k in range(n):
            predicted -= move[i] * normal[i, k] * move[k]
    return move, predicted


def _least_squares_box(residuals, x0, lower, upper, budget: _Budget):
    """Levenberg-Marquardt on a box, projected; ``residuals`` maps (N, n) -> (N, m).

    Each evaluation is one batched call at a point and its forward-difference
    stencil (steps pointing into the box), so a trial step that is accepted
    already carries the Jacobian for the next one. Returns the solution and
    its residuals. It stops when the linear
    model predicts, or a step achieves, a relative decrease below
    ``LSQ_RELATIVE_DECREASE``, and when its share of ``budget`` is spent:
    the work is bounded. The arithmetic of a step is compiled (numba); the
    residuals are the caller's.
    """
    max_evaluations = budget.take()
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)

    def evaluate(x):
        points, h = _stencil(x, upper, LSQ_STEP)
        return _linearise(np.asarray(residuals(points), dtype=float), h)

    x = np.minimum(np.maximum(np.asarray(x0, dtype=float), lower), upper)
    r, jacobian, cost = evaluate(x)
    evaluations = 1
    damping = 1e-3
    while cost > LSQ_EXACT_COST and evaluations < max_evaluations:
        gradient, normal, held = _normal_equations(jacobian, r, x, lower, upper)
        if held:
            break
        improved = False
        while evaluations < max_evaluations:
            move, predicted = _damped_step(normal, gradient, damping)
            if predicted < LSQ_RELATIVE_DECREASE * cost:
                budget.spend(evaluations)
                return x, r
            candidate = np.minimum(np.maximum(x - move, lower), upper)
            candidate_r, candidate_jacobian, candidate_cost = evaluate(candidate)
            evaluations += 1
            if candidate_cost < cost:
                improved = True
                moved = np.max(np.abs(candidate - x))
                decrease = (cost - candidate_cost) / cost
                x, r, jacobian, cost = candidate, candidate_r, candidate_jacobian, candidate_cost
                damping = max(damping / 3.0, 1e-9)
                break
            damping *= 4.0
        if not improved or moved < LSQ_TOLERANCE or decrease < LSQ_RELATIVE_DECREASE:
            break
    budget.spend(evaluations)
    return x, r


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


def _arm_closed_form(upper: np.ndarray, forearm) -> list:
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
        seeds.append(_turn_into_limits(np.array([a1, a2, a3, a4])))
    return seeds


def _turn_into_limits(alpha: np.ndarray) -> np.ndarray:
    """``alpha`` (4,) with a1, a2, a3 moved by whole turns to lie in (or nearest) their bounds.

    The limits of a3 reach past 180 deg (up to 186 deg at a1 = 160 deg), so
    an angle wrapped into (-180, 180] deg can be the right pose outside them.
    """
    degrees = [math.degrees(math.atan2(math.sin(value), math.cos(value))) for value in alpha]

    def nearest(value, low, high):
        candidates = (value - 360.0, value, value + 360.0)
        return min(candidates, key=lambda c: max(low - c, 0.0) + max(c - high, 0.0))

    a1 = nearest(degrees[0], *ALPHA1_LIMITS_DEG)
    a2 = nearest(degrees[1], *alpha2_bounds_deg(a1))
    a3 = nearest(degrees[2], *alpha3_bounds_deg(a1, a2))
    return np.radians([a1, a2, a3, degrees[3]])


def _torso_rotation(theta: float, rho: float) -> np.ndarray:
    """The torso frame's orientation in the world, ``Rz(theta) Ry(rho)`` (3, 3)."""
    ct, st, cr, sr = np.cos(theta), np.sin(theta), np.cos(rho), np.sin(rho)
    return np.array([[ct * cr, -st, ct * sr], [st * cr, ct, st * sr], [-sr, 0.0, cr]])


class _ArmProblem:
    """One arm's keypoints moved into its shoulder frame, and their residuals."""

    def __init__(self, model, side: str, names: tuple, shoulder, torso_rotation, points):
        self.side = side
        self.names = names
        self.chain = _arm_chain(model, side, names)
        targets = (np.array([points[name] for name in names]) - shoulder) @ torso_rotation
        self.targets = targets * self.chain.mirror
        self.flat_targets = self.targets.ravel()

    def residuals(self, u_batch: np.ndarray) -> np.ndarray:
        """Residuals (N, 3k) for limit coordinates (N, 4)."""
        return self.chain(_unit_to_angles(u_batch)).reshape(len(u_batch), -1) - self.flat_targets


def _refine_arms(problems: list, starts: list, budget: _Budget) -> list:
    """Several arms refined together (one least squares, block by block): [(u, cost)]."""
    count = len(problems)
    sizes = np.cumsum([0] + [problem.flat_targets.size for problem in problems])
    chain = problems[0].chain
    if all(problem.chain.same_points(chain) for problem in problems):
        # The same keypoints on each arm: in their shoulder frames the arms
        # are one chain, evaluated for all arms at once.
        targets = np.concatenate([problem.flat_targets for problem in problems])

        def residuals(u_batch):
            angles = _unit_to_angles(u_batch.reshape(len(u_batch) * count, 4))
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
        for alpha in _arm_closed_form(targets[0], forearm):
            if best_u is not None and budget.left <= 0:
                break
            [(u, cost)] = _refine_arms([problem], [arm_unit_from_angles(alpha)], budget)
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
            arm_unit_from_angles(initial[ARM_OFFSETS[problem.side] :][:4]) for problem in problems
        ]
        fits = _refine_arms(problems, starts, budget)
    else:
        fits = [(None, np.inf)] * len(problems)
    p = p.copy()
    for problem, (u, arm_cost) in zip(problems, fits, strict=True):
        refit = ARM_REFIT_RMS if initial is None else ARM_TRACKED_REFIT_RMS
        if arm_cost > len(problem.names) * refit**2:
            u, arm_cost = _search_arm(problem, u, arm_cost, budget, grid=initial is None)
        offset = ARM_OFFSETS[problem.side]
        p[offset : offset + 4] = _unit_to_angles(u[None])[:, 0]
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
            start = arm_unit_from_angles(p[offset : offset + 4])
            [(u, cost)] = _refine_arms([problem], [start], budget)
            if cost > len(problem.names) * ARM_TRACKED_REFIT_RMS**2:
                u, cost = _search_arm(problem, u, cost, budget, grid=False)
            refit[offset : offset + 4] = _unit_to_angles(u[None])[:, 0]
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
