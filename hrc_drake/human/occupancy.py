"""Predicted occupancy of the human within a horizon, as convex polytopes (paper Sec. IV-C).

For every limb, from the limb up its kinematic chain: each revolute DOF is
swept over its reachable interval (eq. 17 limited by (15)-(16), see
:mod:`hrc_drake.human.limits`), then the heading over ``theta -/+
omega_max * T`` about the vertical axis through the base, and last the base
translation, a Minkowski sum with a convex set that contains the base's
reachable positions. The result contains every point the limb can occupy at
any time in ``[0, T]`` (paper-notes.md: the paper's sector is not
conservative; the default base model is).

How (all steps conservative, none calls qhull except where noted; the loops
run compiled, :mod:`hrc_drake.human.sweep`):

- arm limbs that move are swept as the capsule around the axis of their box
  (two points and a radius that contains the box, :func:`_limb_cores`): the
  radius commutes with every rotation, so it is added once, at the end;
- body DOFs: limbs whose chains share a joint at the same depth (both arm
  limbs of a side at the shoulder, the upper body at the torso) are swept at
  the same level. A small set is swept by arc samples, each point's arc
  inside its circumscribed polygon (:func:`geometry.arc_samples`); a set
  whose samples would exceed ``SweepSettings.sample_up_to`` points gets its
  exact swept supports on a fixed direction mesh instead, and is replaced by
  those supports' enclosing vertices (the meeting points of the support
  planes, one per mesh triangle: conservative whatever the set's shape);
- heading and walk: support functions on a ring grid of directions about
  the vertical, in the heading frame. The turn is a sliding window maximum
  along each ring, the walk adds the exact support of the base's sector, and
  the grid holds the azimuths of every straight edge's normal, so the
  enclosing vertices are exact for the body's boxes. An edge whose normals
  cross a mesh triangle (a tilted edge) still makes its triangle's vertex
  overshoot, by up to a good part of the edge; a limb whose vertices lie
  more than ``SweepSettings.exact_above`` outside a neighbouring plane gets
  the fixed-normal polytope exactly from qhull instead (about 1 ms a limb).

Base models (each a convex set that contains the exact reachable set):

- ``"unicycle"`` (default): the paper's model (18)-(19), ``0 <= v <= v_max``,
  ``|omega| <= omega_max``, bounded soundly: the convex hull of the sector of
  radius ``v_max T`` and half-angle ``min(omega_max T, pi)`` about ``theta``.
- ``"omnidirectional"``: a disk of radius ``v_max T`` (a person who steps
  back or aside; ISO 13855's view).
- ``"paper"``: the paper's sector of total angle ``omega_max T``. NOT
  conservative (a turn on the spot, then a walk leaves it); for comparison.
"""

import functools
import itertools
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import HalfspaceIntersection, QhullError

from hrc_drake.human.geometry import (
    circumscribed_arc,
    convex_hull,
    direction_mesh,
    minkowski_sum_planar,
    ring_mesh_topology,
)
from hrc_drake.human.limits import THETA, check_configuration
from hrc_drake.human.model import HumanModel
from hrc_drake.human.polytope import Polytope
from hrc_drake.human.sweep import azimuth_grid, ring_prediction, sweep_chain

BASE_MODELS = ("unicycle", "omnidirectional", "paper")


@dataclass
class SweepSettings:
    """How finely arcs are bounded, when point sets are pruned, the output directions.

    ``max_arc`` (rad) bounds each sub-arc of a body-joint sweep (the polygon
    circumscribing an arc overshoots it by ``r (1 / cos(max_arc / 2) - 1)``:
    3.5 % at 30 deg); ``base_max_arc`` the same for :func:`base_polygon`
    (used for the exact output at horizon 0). A limb's point set whose arc
    samples would exceed ``sample_up_to`` points is swept exactly and replaced
    by the enclosing vertices on the icosahedron's vertices subdivided
    ``direction_subdivisions`` times (1: 42 normals, 80 vertices); the
    point buffers hold ``max(sample_up_to, vertices)`` points, so a large
    ``sample_up_to`` costs memory and time. The output polytope has the normals of a
    ring grid: azimuth steps of at most ``heading_max_arc`` (rad) on rings at
    ``elevations`` (degrees) plus the poles; its vertex count is twice the
    number of normals minus 4 (288 with the defaults; rings at
    +/- 15 deg fit the sloping sides of the legs, and measured tighter than
    rings at 0, +/- 30 and +/- 60 deg). A limb whose vertices
    lie more than ``exact_above`` (m) outside a neighbouring plane gets the
    exact polytope with those normals instead (qhull: fewer vertices, no
    faces, about 1 ms). The output is exact (the hull of the
    body) while the base polygon times the points has at most
    ``exact_up_to`` points and the heading cannot turn, so at horizon 0 the
    prediction is the body itself.
    """

    max_arc: float = float(np.radians(30.0))
    heading_max_arc: float = float(np.radians(10.0))
    elevations: list[float] = field(default_factory=lambda: [-50.0, -15.0, 15.0, 50.0])
    base_max_arc: float = float(np.radians(20.0))
    sample_up_to: int = 96
    exact_up_to: int = 64
    direction_subdivisions: int = 1
    exact_above: float = 0.1

    def validate(self, prefix: str = "occupancy.sweep") -> None:
        for name in ("max_arc", "heading_max_arc", "base_max_arc"):
            value = getattr(self, name)
            if not 0.0 < value < np.pi:
                raise ValueError(f"{prefix}.{name} must be in (0, pi), got {value!r}")
        if not self.exact_above >= 0.0:
            raise ValueError(f"{prefix}.exact_above must be >= 0, got {self.exact_above!r}")
        for name in ("sample_up_to", "exact_up_to"):
            if getattr(self, name) < 8:
                raise ValueError(f"{prefix}.{name} must be >= 8, got {getattr(self, name)!r}")
        if self.direction_subdivisions not in (0, 1, 2):
            raise ValueError(
                f"{prefix}.direction_subdivisions must be 0, 1 or 2, "
                f"got {self.direction_subdivisions!r}"
            )
        elevations = self.elevations
        if (
            not isinstance(elevations, list | tuple)
            or not elevations
            or not all(isinstance(e, int | float) and abs(e) < 90.0 for e in elevations)
            or any(b <= a for a, b in itertools.pairwise(elevations))
        ):
            raise ValueError(
                f"{prefix}.elevations must be increasing degrees in (-90, 90), "
                f"got {self.elevations!r}"
            )


def base_polygon(
    base_model: str,
    heading: float,
    radius: float,
    omega_max: float,
    horizon: float,
    max_arc: float,
) -> np.ndarray:
    """Planar points (m, 2) whose hull contains the base's reachable displacements."""
    if base_model == "omnidirectional":
        half_angle = np.pi
    elif base_model == "unicycle":
        half_angle = min(omega_max * horizon, np.pi)
    elif base_model == "paper":
        half_angle = min(0.5 * omega_max * horizon, np.pi)
    else:
        raise ValueError(f"base_model must be one of {BASE_MODELS}, got {base_model!r}")
    if radius <= 0.0:
        return np.zeros((1, 2))
    arc = circumscribed_arc(radius, heading - half_angle, heading + half_angle, max_arc)
    return arc if half_angle >= np.pi else np.vstack([np.zeros((1, 2)), arc])


def _check_horizon(horizon) -> float:
    value = float(horizon)
    if not np.isfinite(value) or value < 0.0:
        raise ValueError(f"horizon must be a finite number >= 0, got {horizon!r}")
    return value


def predict_occupancy(
    model: HumanModel,
    p,
    horizon: float,
    base_model: str = "unicycle",
    human=None,
    settings: SweepSettings | None = None,
) -> list[Polytope]:
    """One polytope per limb (``model`` limb order) that contains it over ``[0, horizon]``.

    ``p`` is the measured configuration (12,); a configuration outside the
    joint limits is kept inside the prediction. ``human`` labels the polytopes.
    Raises ValueError for a wrong shape, NaN, a negative horizon or an
    unknown base model.

    The vertices contain the hull's vertices and may include points inside
    it (the safety code needs only a vertex set whose hull is the polytope);
    ``faces`` index them for drawing.
    """
    p = check_configuration(p)
    horizon = _check_horizon(horizon)
    if base_model not in BASE_MODELS:
        raise ValueError(f"base_model must be one of {BASE_MODELS}, got {base_model!r}")
    settings = settings if settings is not None else SweepSettings()
    settings.validate()
    limits = model.limits
    intervals = model.reachable_intervals(p, horizon)
    names, points, counts, radii = _sweep_body(model, intervals, settings)
    heading = p[THETA]
    turn = 0.5 * float(intervals[THETA, 1] - intervals[THETA, 0])
    shift = np.array([p[0], p[1], 0.0])
    if turn <= 0.0 and not radii.any():
        polygon = base_polygon(base_model, heading, limits.v_max * horizon, limits.omega_max,
                               horizon, settings.base_max_arc)
        if counts.max() * polygon.shape[0] <= settings.exact_up_to:
            polytopes = []
            for name, limb_points, count in zip(names, points, counts, strict=True):
                walked = minkowski_sum_planar(_rotate_z(limb_points[:count], heading), polygon)
                vertices, faces = convex_hull(walked + shift)
                polytopes.append(Polytope(limb=name, vertices=vertices, faces=faces, human=human))
            return polytopes
    sector = _sector_half_angle(base_model, limits.omega_max * horizon)
    vertices, faces = _turn_and_walk(
        points, counts, radii, turn, limits.v_max * horizon, sector, settings
    )
    return [
        Polytope(limb=name, vertices=_rotate_z(limb_vertices, heading) + shift, faces=limb_faces,
                 human=human)
        for name, limb_vertices, limb_faces in zip(names, vertices, faces, strict=True)
    ]


def _sector_half_angle(base_model: str, turn: float) -> float:
    """Half-angle of the base's sector about the heading (pi: a disk); see :func:`base_polygon`."""
    if base_model == "omnidirectional":
        return np.pi
    if base_model == "unicycle":
        return min(turn, np.pi)
    return min(0.5 * turn, np.pi)


def _rotate_z(points: np.ndarray, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return points @ np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def _turn_and_walk(points, counts, radii, turn, radius, sector, settings):
    """Vertices (L, t, 3) and faces in the heading frame: the sets swept by the turn, plus walking.

    Set ``l`` is the hull of ``points[l, :counts[l]]`` plus a ball of ``radii[l]``.

    Support functions on a ring grid about the vertical (:func:`sweep.ring_prediction`):
    the turn over ``[-turn, turn]``, the walk in the sector of ``radius`` and half-angle
    ``sector`` (a disk if ``sector >= pi``), and the enclosing vertices.
    """
    count = 4 * int(np.ceil(np.pi / (2.0 * settings.heading_max_arc)))
    elevations = np.radians(np.asarray(settings.elevations, dtype=float))
    azimuths = azimuth_grid(turn, sector, count)
    triangles, faces, neighbours = ring_mesh_topology(azimuths.size, elevations.size)
    directions = np.empty((2 + elevations.size * azimuths.size, 3))
    total = np.empty((len(points), directions.shape[0]))
    enclosing = np.empty((len(points), triangles.shape[0], 3))
    excess = np.empty(len(points))
    smallest = ring_prediction(points, counts, radii, azimuths, elevations, turn, radius, sector,
                               triangles, neighbours, directions, total, enclosing, excess)
    if smallest <= 1e-9:  # pragma: no cover - the grid's gaps are below pi / 2
        raise RuntimeError("degenerate ring grid")
    vertices, faces = list(enclosing), [faces] * len(enclosing)
    # An enclosing vertex outside a plane marks a kink inside a mesh triangle (module docstring):
    # those limbs get the exact fixed-normal polytope instead.
    no_faces = np.zeros((0, 3), dtype=np.int64)
    for row in np.flatnonzero(excess > settings.exact_above):
        interior = points[row, : counts[row]].mean(axis=0)
        polytope = _fixed_normal_polytope(directions, total[row], interior)
        if polytope is not None:
            vertices[row], faces[row] = polytope, no_faces
    return vertices, faces


def _fixed_normal_polytope(directions, support, interior) -> np.ndarray | None:
    """Vertices of ``{x : d . x <= h}`` (qhull), or None if qhull fails (a flat set)."""
    support = support + 1e-11 * (np.abs(support).max() + 1.0)
    try:
        halfspaces = np.column_stack([directions, -support])
        return HalfspaceIntersection(halfspaces, interior).intersections
    except QhullError:
        return None


def _limb_cores(model: HumanModel) -> dict:
    """Per limb on a chain of two or more joints: the two points and the radius it is swept as.

    The box is replaced by the capsule around its axis (through the middle of
    its cross-section, from end face to end face) with the radius of the
    cross-section's farthest corner: the capsule contains the box, and a
    radius commutes with every rotation and translation, so it is added to the
    supports once, at the end. Two points sweep four times cheaper than the
    box's eight, and the upper arm's axis does not move at all under the
    humeral rotation about it.
    """
    cores = {}
    for limb in model.local_limbs:
        if len(model.chains[model.limb_frames[limb]]) < 2:
            continue
        box = model.local_limbs[limb]
        centre = 0.5 * (box[:, :2].max(axis=0) + box[:, :2].min(axis=0))
        radius = float(np.hypot(*(box[:, :2] - centre).T).max())
        ends = np.array([[*centre, box[:, 2].min()], [*centre, box[:, 2].max()]])
        ends.setflags(write=False)
        cores[limb] = (ends, radius)
    return cores


@dataclass(frozen=True)
class _ChainPlan:
    """The joints of every limb as arrays for :func:`sweep.sweep_chain` (level v, limb l).

    Chains are aligned at their base end: a chain of n joints starts at level
    ``depth - n`` with its innermost joint, so chains that share outer joints
    (both arm limbs of a side the shoulder, the upper body the torso) meet
    them at the same level; ``active[v, l]`` says whether limb l has a joint
    at level v.
    """

    names: tuple
    active: np.ndarray
    axes: np.ndarray
    dofs: np.ndarray
    signs: np.ndarray
    angle_offsets: np.ndarray
    offsets: np.ndarray


@functools.cache
def _chain_plan(model: HumanModel) -> _ChainPlan:
    chains = {limb: model.chains[model.limb_frames[limb]] for limb in model.local_limbs}
    names = tuple(model.local_limbs)
    depth = max(len(chain) for chain in chains.values())
    shape = (depth, len(names))
    active = np.zeros(shape, dtype=np.bool_)
    axes = np.zeros(depth, dtype=np.int64)
    dofs = np.zeros(shape, dtype=np.int64)
    signs, angle_offsets = np.ones(shape), np.zeros(shape)
    offsets = np.zeros(shape + (3,))
    for level in range(depth):
        for row, limb in enumerate(names):
            chain = chains[limb]
            index = level - (depth - len(chain))  # innermost joint first
            if index < 0:
                continue
            joint = chain[index]
            if active[level].any() and axes[level] != joint.axis:  # pragma: no cover
                raise ValueError("limbs swept together must share the joint axis")
            active[level, row], axes[level], dofs[level, row] = True, joint.axis, joint.dof
            signs[level, row], angle_offsets[level, row] = joint.sign, joint.angle_offset
            offsets[level, row] = joint.offset
    return _ChainPlan(names, active, axes, dofs, signs, angle_offsets, offsets)


def _sweep_body(model: HumanModel, intervals: np.ndarray, settings: SweepSettings):
    """Limb names, point sets (L, capacity, 3) in the base frame swept over the body DOFs, their
    sizes (L,) and radii (L,).

    The limb polytope over the body DOFs is the hull of its points plus a ball of its
    radius: 0 for a limb swept as its box, the capsule's for an arm limb that moves
    (:func:`_limb_cores`); a limb whose joints all have zero range keeps its box, so at
    horizon 0 the prediction is the body itself.
    """
    plan = _chain_plan(model)
    cores = _limb_cores(model)
    mesh = direction_mesh(settings.direction_subdivisions)
    capacity = max(settings.sample_up_to, mesh.triangles.shape[0], 8)
    points = np.empty((len(plan.names), capacity, 3))
    counts = np.empty(len(plan.names), dtype=np.int64)
    radii = np.zeros(len(plan.names))
    moving = (intervals[plan.dofs, 1] > intervals[plan.dofs, 0]) & plan.active
    for row, limb in enumerate(plan.names):
        if limb in cores and moving[:, row].any():
            start, radii[row] = cores[limb]
        else:
            start = model.local_limbs[limb]
        points[row, : len(start)] = start
        counts[row] = len(start)
    sweep_chain(points, counts, plan.active, plan.axes, plan.dofs, plan.signs,
                plan.angle_offsets, plan.offsets, intervals, settings.max_arc,
                settings.sample_up_to, mesh.directions, mesh.triangles, mesh.inverses)
    return plan.names, points, counts, radii


def predict_occupancies(
    model: HumanModel,
    configurations,
    horizons,
    base_model: str = "unicycle",
    humans=None,
    settings: SweepSettings | None = None,
) -> list[Polytope]:
    """All limb polytopes of all humans: ``configurations`` (k, 12), one horizon each (k,).

    ``horizons`` may be a scalar (the same for all); ``humans`` (k labels)
    defaults to 0..k-1.
    """
    configurations = np.asarray(configurations, dtype=float)
    if configurations.ndim != 2:
        raise ValueError(f"configurations must have shape (k, 12), got {configurations.shape}")
    count = configurations.shape[0]
    horizons = np.asarray(horizons, dtype=float)
    if horizons.ndim > 1 or horizons.size not in (1, count):
        raise ValueError(
            f"horizons must be a scalar or have shape ({count},), got {horizons.shape}"
        )
    horizons = np.broadcast_to(horizons.reshape(-1), (count,)) if count else np.zeros(0)
    humans = tuple(range(count)) if humans is None else tuple(humans)
    if len(humans) != count:
        raise ValueError(f"humans must name all {count} configurations, got {len(humans)}")
    polytopes = []
    for p, horizon, human in zip(configurations, horizons, humans, strict=True):
        polytopes.extend(predict_occupancy(model, p, horizon, base_model, human, settings))
    return polytopes


def body_polytopes(model: HumanModel, p, human=None) -> list[Polytope]:
    """The limbs at ``p`` themselves, as polytopes (the prediction at horizon 0, exactly)."""
    polytopes = []
    for limb, box in model.limb_vertices(p).items():
        vertices, faces = convex_hull(box)
        polytopes.append(Polytope(limb=limb, vertices=vertices, faces=faces, human=human))
    return polytopes


__all__ = [
    "BASE_MODELS",
    "SweepSettings",
    "base_polygon",
    "body_polytopes",
    "predict_occupancies",
    "predict_occupancy",
]
