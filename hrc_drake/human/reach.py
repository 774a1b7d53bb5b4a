"""Extreme reachable poses: lower bounds on the support of the true reachable set.

The occupancy (:mod:`hrc_drake.human.occupancy`) is an OUTER bound of every
place a limb can reach within a horizon. To say how loose it is, and to test
it against the motions that matter most (several joints at their ends at
once), we need the reverse: poses that are certainly reachable and reach as
far as possible along each direction. Random samples rarely put five joints
at their extremes together, so here each direction's support is maximised
over the motions themselves, by coordinate ascent from the best of many
sampled motions.

A motion is a point ``u`` of the unit cube, mapped so that every ``u`` is
admissible and reachable within the horizon by construction:

- rho and each arm move on a straight line in joint space from the measured
  ``p`` to the target, at constant rates within their limits; a1 and a4 in
  their intervals, a2 within (15b) at the target's a1, a3 within (15c) at the
  target's (a1, a2) (the model's arm limits, ``limits.arm``), each also within
  its rate reach; a target whose (15c) interval is empty, or whose line leaves
  (15c) on the way (:func:`_line_stays_in_15c`), is refused;
- or (each arm's fifth parameter above 1/2) the humerus swings and spins
  as a real one does: a constant angular velocity in the upper arm's frame, its
  swing across the humerus (bearing and size: the first two parameters) at most
  the faster of the a1, a2 rates, its spin about it (the third) at most a3's,
  the elbow on a straight line as above; refused if, at points along the way at
  most :data:`SWING_STEP` of rotation apart, the arm is outside its limits (read on
  the branch of the shoulder's angles the motion follows; between two points it
  may pass a limit, by a few degrees where the angles move faster than the
  rotation) or within :data:`POLE_GAP` of a2 = +-90 deg, where that branch is
  ill-defined. Near forward horizontal this reaches what no straight line in
  (a1, a2, a3) within the rates does (:func:`hrc_drake.human.limits.shoulder_reach`);
- the base (``unicycle``): three pieces of constant ``0 <= v <= v_max``,
  ``|omega| <= omega_max`` whose durations add up to the horizon, integrated
  exactly (turn on the spot, arcs, straight walks); ``omnidirectional``: a
  straight walk to any point of the disk of radius ``v_max T`` while turning
  by at most ``omega_max T``.

People may rest at any time, so a pose reachable at the horizon is reachable
by it: the bound covers the whole interval ``[0, horizon]``.
"""

import warnings
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from hrc_drake.human.limits import (
    ARM_OFFSETS,
    RHO,
    arm_violations_deg,
    check_configuration,
)
from hrc_drake.human.model import HumanModel

BASE_PARAMETERS = {"unicycle": 8, "omnidirectional": 3}
"""Parameters of the base motion per base model (see the module docstring)."""

SWING_STEP = np.radians(5.0)
"""The largest rotation between two points of a swing at which its arm is checked."""
POLE_GAP = np.radians(5.0)
"""How near a2 = +-90 deg (the shoulder's singular pose) a swing may come: near it a1 and
a3 move by up to about ``SWING_STEP / sin(POLE_GAP)`` (1 rad) between two checked points,
well under the pi between the two branches of the angles, so the reading follows one."""

_ARM_PARAMETERS = 5  # a1..a4, then straight line (<= 1/2) or swing
_BODY_PARAMETERS = 1 + 2 * _ARM_PARAMETERS  # rho, then both arms


def limb_vertices_batch(model: HumanModel, limb: str, configurations: np.ndarray) -> np.ndarray:
    """World vertices (n, 8, 3) of ``limb``'s box at each of ``configurations`` (n, 12)."""
    q = np.asarray(configurations, dtype=float)
    points = np.broadcast_to(model.local_limbs[limb], (q.shape[0],) + model.local_limbs[limb].shape)
    points = points.copy()
    for joint in model.chains[model.limb_frames[limb]]:
        _rotate_batch(points, joint.axis, joint.sign * q[:, joint.dof] + joint.angle_offset)
        points += np.asarray(joint.offset)
    _rotate_batch(points, 2, q[:, 2])
    points[:, :, 0] += q[:, None, 0]
    points[:, :, 1] += q[:, None, 1]
    return points


def _rotate_batch(points: np.ndarray, axis: int, angles: np.ndarray) -> None:
    """Rotate each batch row of ``points`` (n, m, 3) about ``axis`` by its angle (n,), in place."""
    i, j = (axis + 1) % 3, (axis + 2) % 3
    c, s = np.cos(angles)[:, None], np.sin(angles)[:, None]
    pi, pj = points[:, :, i].copy(), points[:, :, j]
    points[:, :, i] = c * pi - s * pj
    points[:, :, j] = s * pi + c * pj


def _shoulder_angles(euler: np.ndarray, mirror: float, previous: np.ndarray) -> np.ndarray:
    """(a1, a2, a3) (n, 3) of shoulder rotations given as intrinsic XYZ angles ``euler``
    (n, 3) (the model's ``Rx(-m a1) Ry(-a2) Rz(m a3)``) on the branch nearest ``previous``
    (n, 3), unwrapped: read at small steps, a motion stays on its branch."""
    x, y, z = euler.T
    first = np.column_stack([-mirror * x, -y, mirror * z])
    second = np.column_stack([first[:, 0] + np.pi, np.pi - first[:, 1], first[:, 2] + np.pi])
    branches = [previous + (b - previous + np.pi) % (2.0 * np.pi) - np.pi for b in (first, second)]
    nearer = np.abs(branches[0] - previous).sum(axis=1) <= np.abs(branches[1] - previous).sum(
        axis=1)
    return np.where(nearer[:, None], branches[0], branches[1])


def _pole_distance(initial: Rotation, turn: np.ndarray) -> np.ndarray:
    """The least angle (n,) between the humerus and the torso's forward axis (either way)
    along each swing: the shoulder turning from ``initial`` at a constant body-frame rate by
    rotation vectors ``turn`` (n, 3). Exact: the humerus turns about one fixed axis ``k``,
    so its forward component is ``A cos t + B sin t + C`` over the turned angle t."""
    humerus = initial.apply([0.0, 0.0, -1.0])
    angle = np.linalg.norm(turn, axis=1)
    axis = initial.apply(turn / np.where(angle > 0.0, angle, 1.0)[:, None])
    along = axis[:, 0] * (axis @ humerus)
    cosine, sine = humerus[0] - along, np.cross(axis, humerus)[:, 0]
    turned = [np.zeros_like(angle), angle]
    for peak in (np.arctan2(sine, cosine), np.arctan2(-sine, -cosine)):
        peak = np.mod(peak, 2.0 * np.pi)
        turned.append(np.where(peak <= angle, peak, 0.0))
    forward = np.max([np.abs(cosine * np.cos(t) + sine * np.sin(t) + along) for t in turned],
                     axis=0)
    return np.arccos(np.clip(forward, -1.0, 1.0))


def _quadratic_minimum(m0, mh, m1):
    """The minimum over t in [0, 1] of the quadratics (n,) through m0, mh, m1 at 0, 1/2, 1."""
    c = 2.0 * (m0 + m1 - 2.0 * mh)
    b = m1 - m0 - c
    with np.errstate(divide="ignore", invalid="ignore"):
        vertex = np.where(c > 0.0, np.clip(-b / (2.0 * c), 0.0, 1.0), 0.0)
    inner = m0 + b * vertex + c * vertex**2
    return np.minimum(np.minimum(m0, m1), inner)


def _line_stays_in_15c(start_deg: np.ndarray, end_deg: np.ndarray, arm) -> np.ndarray:
    """Whether the straight lines (n, 3) of (a1, a2, a3) keep ``arm``'s a3 bounds all the way.

    Each printed bound is bilinear, so its margin is quadratic along the line: exact.
    With either sign of a3 (``arm.rotation_either_sign``) a bound is the larger of two
    such bounds, and a line is kept where one of them holds all the way: sufficient,
    so a valid line may be refused, and the support stays a lower bound.
    """
    (l0, l1, l2, l3), (h0, h1, h2, h3) = arm.alpha3_low, arm.alpha3_high
    values = []
    for t in (0.0, 0.5, 1.0):
        a = start_deg + t * (end_deg - start_deg)
        a1, a2, a3 = a[:, 0], a[:, 1], a[:, 2]
        low = l0 + l1 * a1 + l2 * a2 + l3 * a1 * a2
        high = h0 + h1 * a1 + h2 * a2 + h3 * a1 * a2
        values.append((a3, low, high))

    def holds(margin_of):
        return _quadratic_minimum(*(margin_of(*v) for v in values)) >= -1e-7

    if not arm.rotation_either_sign:
        return holds(lambda a3, low, high: a3 - low) & holds(lambda a3, low, high: high - a3)
    # |a3| <= max(high, -low), one reading at a time
    above = holds(lambda a3, low, high: a3 + high) | holds(lambda a3, low, high: a3 - low)
    below = holds(lambda a3, low, high: high - a3) | holds(lambda a3, low, high: -low - a3)
    return above & below


@dataclass(frozen=True)
class MotionSpace:
    """Admissible motions from ``p`` over ``[0, horizon]`` as the unit cube (module docstring).

    Parameters: rho, a1..a4 and the kind of motion for the right arm, then the left,
    then the base's
    (:data:`BASE_PARAMETERS`). :meth:`poses` maps a batch of points of the cube
    to the configurations reached at the horizon and whether each is valid.
    """

    model: HumanModel
    p: np.ndarray
    horizon: float
    base_model: str = "unicycle"

    @property
    def size(self) -> int:
        return _BODY_PARAMETERS + BASE_PARAMETERS[self.base_model]

    def limb_parameters(self, limb: str) -> np.ndarray:
        """Indices of the parameters that move ``limb``."""
        base = np.arange(_BODY_PARAMETERS, self.size)
        if limb == "lower_body":
            return base
        body = [0]
        for index, side in enumerate(ARM_OFFSETS):
            if limb.endswith(side):
                first = 1 + index * _ARM_PARAMETERS
                body += list(range(first, first + _ARM_PARAMETERS))
        return np.concatenate([body, base]).astype(np.int64)

    def kind_parameters(self) -> np.ndarray:
        """Indices of the arms' kind of motion (straight line or swing)."""
        return 1 + np.arange(len(ARM_OFFSETS)) * _ARM_PARAMETERS + _ARM_PARAMETERS - 1

    def poses(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Configurations (n, 12) reached at the horizon by motions ``u`` (n, size), valid (n,)."""
        u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
        p = check_configuration(self.p)
        reach = self.model.limits.rates() * self.horizon
        intervals = self.model.reachable_intervals(p, self.horizon)
        q = np.empty((u.shape[0], 12))
        valid = np.ones(u.shape[0], dtype=bool)
        q[:, RHO] = intervals[RHO, 0] + u[:, 0] * (intervals[RHO, 1] - intervals[RHO, 0])
        arm = self.model.limits.arm
        for index, (side, offset) in enumerate(ARM_OFFSETS.items()):
            column = 1 + index * _ARM_PARAMETERS
            start = np.degrees(p[offset : offset + 4])
            width = np.degrees(reach[offset : offset + 4])
            lo1 = max(start[0] - width[0], arm.alpha1[0])
            hi1 = min(start[0] + width[0], arm.alpha1[1])
            a1 = lo1 + u[:, column] * (hi1 - lo1)
            lo2, hi2 = arm.alpha2_bounds_deg(a1)
            lo2, hi2 = np.maximum(lo2, start[1] - width[1]), np.minimum(hi2, start[1] + width[1])
            a2 = lo2 + u[:, column + 1] * (hi2 - lo2)
            lo3, hi3 = arm.alpha3_bounds_deg(a1, a2)
            lo3, hi3 = np.maximum(lo3, start[2] - width[2]), np.minimum(hi3, start[2] + width[2])
            a3 = lo3 + u[:, column + 2] * (hi3 - lo3)
            lo4 = max(start[3] - width[3], arm.alpha4[0])
            hi4 = min(start[3] + width[3], arm.alpha4[1])
            a4 = lo4 + u[:, column + 3] * (hi4 - lo4)
            target = np.column_stack([a1, a2, a3, a4])
            line = (hi1 >= lo1) & (hi2 >= lo2) & (hi3 >= lo3) & (hi4 >= lo4)
            line &= _line_stays_in_15c(np.broadcast_to(start[:3], (u.shape[0], 3)),
                                       target[:, :3], arm)
            swinging = u[:, column + 4] > 0.5
            swung, kept = self._swing(side, u[swinging, column : column + 3], a4[swinging])
            target[swinging] = swung
            valid &= np.where(swinging, True, line)
            valid[swinging] &= kept
            q[:, offset : offset + 4] = np.radians(target)
        q[:, :3] = self._base(p, u[:, _BODY_PARAMETERS:])
        return q, valid

    def _swing(self, side: str, u: np.ndarray, a4_deg: np.ndarray):
        """The shoulder angles (n, 4) (deg) a swing ``u`` (n, 3) reaches, the elbow going to
        ``a4_deg`` (n,), and whether the arm stays within its limits (module docstring)."""
        offset, mirror = ARM_OFFSETS[side], 1.0 if side == "right" else -1.0
        rates, arm = self.model.limits.rates(), self.model.limits.arm
        start = check_configuration(self.p)[offset : offset + 4]
        swing = max(rates[offset], rates[offset + 1]) * self.horizon * u[:, 1]
        bearing = 2.0 * np.pi * u[:, 0]
        spin = rates[offset + 2] * self.horizon * (2.0 * u[:, 2] - 1.0)
        turn = np.column_stack([swing * np.cos(bearing), swing * np.sin(bearing), spin])
        initial = Rotation.from_euler(
            "XYZ", [-mirror * start[0], -start[1], mirror * start[2]])
        angles = np.broadcast_to(start[:3], (u.shape[0], 3))
        if u.shape[0] == 0:
            return np.empty((0, 4)), np.ones(0, dtype=bool)
        largest = np.hypot(max(rates[offset], rates[offset + 1]), rates[offset + 2]) * self.horizon
        checks = max(1, int(np.ceil(largest / SWING_STEP)))  # the same for every batch
        fractions = np.arange(1, checks + 1) / checks
        # every point of every swing in one call: scipy's batch, not a Python loop of them
        along = initial * Rotation.from_rotvec((fractions[:, None, None] * turn).reshape(-1, 3))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # gimbal lock: any split of a1/a3 serves
            euler = along.as_euler("XYZ").reshape(checks, u.shape[0], 3)
        kept = _pole_distance(initial, turn) >= POLE_GAP
        for fraction, read in zip(fractions, euler, strict=True):
            angles = _shoulder_angles(read, mirror, angles)
            elbow = start[3] + fraction * (np.radians(a4_deg) - start[3])
            arm_deg = np.degrees(np.column_stack([angles, elbow]))
            kept &= arm_violations_deg(arm_deg, arm).max(axis=1) <= 1e-7
        return np.degrees(np.column_stack([angles, np.radians(a4_deg)])), kept

    def _base(self, p: np.ndarray, u: np.ndarray) -> np.ndarray:
        limits, horizon = self.model.limits, self.horizon
        n = u.shape[0]
        if self.base_model == "omnidirectional":
            radius = limits.v_max * horizon * u[:, 0]
            bearing = 2.0 * np.pi * u[:, 1]
            heading = p[2] + (2.0 * u[:, 2] - 1.0) * limits.omega_max * horizon
            return np.column_stack(
                [p[0] + radius * np.cos(bearing), p[1] + radius * np.sin(bearing), heading]
            )
        first, second = np.minimum(u[:, 0], u[:, 1]), np.maximum(u[:, 0], u[:, 1])
        durations = horizon * np.column_stack([first, second - first, 1.0 - second])
        x, y, heading = np.full(n, p[0]), np.full(n, p[1]), np.full(n, p[2])
        for piece in range(3):
            speed = limits.v_max * u[:, 2 + 2 * piece]
            rate = limits.omega_max * (2.0 * u[:, 3 + 2 * piece] - 1.0)
            dx, dy = arc_displacement(heading, speed, rate, durations[:, piece])
            x, y, heading = x + dx, y + dy, heading + rate * durations[:, piece]
        return np.column_stack([x, y, heading])


def arc_displacement(heading, speed, rate, duration):
    """Exact planar displacement of a unicycle at constant ``speed`` and turn ``rate``."""
    turned = rate * duration
    half = 0.5 * turned
    with np.errstate(divide="ignore", invalid="ignore"):
        chord = np.where(np.abs(half) > 1e-9, np.sin(half) / np.where(half == 0, 1.0, half), 1.0)
    length = speed * duration * chord
    bearing = heading + half
    return length * np.cos(bearing), length * np.sin(bearing)


def support_lower_bounds(
    space: MotionSpace,
    limb: str,
    directions: np.ndarray,
    samples: int = 4000,
    sweeps: int = 10,
    starts: int = 2,
    rng: np.random.Generator | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Per direction (k, 3), the largest support of ``limb`` found over reachable motions.

    ``samples`` random motions (each parameter at an end of its range a third
    of the time; the arms move on straight lines in the first half, swing in the
    second) seed a coordinate ascent per direction from its ``starts`` best,
    ``sweeps`` rounds of trial steps halving from a quarter of each range (the
    kind of motion kept: a step across it changes what the others mean). Returns
    the supports (k,) and the motions (k, size) that reach them (all valid;
    :meth:`MotionSpace.poses` maps them to configurations).
    """
    rng = np.random.default_rng(0) if rng is None else rng
    directions = np.asarray(directions, dtype=float)
    free = space.limb_parameters(limb)

    def supports(u, rows):
        q, valid = space.poses(u)
        vertices = limb_vertices_batch(space.model, limb, q)
        values = np.einsum("nkc,nc->nk", vertices, directions[rows]).max(axis=1)
        return np.where(valid, values, -np.inf)

    seeds = np.full((samples, space.size), 0.5)
    draws = rng.uniform(size=(samples, free.size))
    ends = rng.uniform(size=draws.shape) < 1.0 / 3.0
    seeds[:, free] = np.where(ends, np.round(draws), draws)
    kinds = np.intersect1d(free, space.kind_parameters())
    seeds[:, kinds] = (np.arange(samples) >= samples // 2)[:, None]
    ascended = np.setdiff1d(free, kinds)
    q, valid = space.poses(seeds)
    vertices = limb_vertices_batch(space.model, limb, q)
    table = (vertices @ directions.T).max(axis=1)  # (samples, k)
    table[~valid] = -np.inf
    order = np.argsort(-table, axis=0)[:starts]  # (starts, k)
    best = np.full(directions.shape[0], -np.inf)
    best_u = np.zeros((directions.shape[0], space.size))
    rows = np.arange(directions.shape[0])
    for start in range(starts):
        u = seeds[order[start]].copy()
        value = table[order[start], rows]
        step = 0.25
        for _ in range(sweeps):
            for j in ascended:
                trials = [np.clip(u[:, j] + step, 0, 1), np.clip(u[:, j] - step, 0, 1),
                          np.zeros(len(rows)), np.ones(len(rows))]
                for trial in trials:
                    candidate = u.copy()
                    candidate[:, j] = trial
                    values = supports(candidate, rows)
                    better = values > value
                    u[better], value[better] = candidate[better], values[better]
            step *= 0.5
        improved = value > best
        best[improved], best_u[improved] = value[improved], u[improved]
    return best, best_u
