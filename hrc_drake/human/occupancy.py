"""Predicted occupancy of the human within a horizon, as convex polytopes (paper Sec. IV-C).

For every limb, from the limb up its kinematic chain: each revolute DOF is
swept over its reachable interval (eq. 17 limited by (15)-(16), see
:mod:`hrc_drake.human.limits`), then the heading, and last the base
translation. The result contains every point the limb can occupy at any time
in ``[0, T]`` (paper-notes.md: the paper's sector is not conservative; the
default base model is). :func:`predict_occupancy_slices` gives it at K
horizons at once (issue 12's time slices), sharing one ring grid.

How (all steps conservative; the loops run compiled, :mod:`hrc_drake.human.sweep`):

- joints below the torso: point sets, each arc inside its circumscribed polygon
  (sub-arcs short enough for ``SweepSettings.arc_tolerance``); a set whose samples
  would exceed ``sample_up_to`` points is swept exactly along the normals of a
  direction mesh and replaced by the vertices of its fixed-normal polytope,
  fitted by edge flips (:func:`sweep.fitted_vertices`; any triangulation of the
  normals gives an enclosing polytope, the flips make it the exact one). A box
  turned widely about its own axis (the upper arm's humeral rotation) becomes the
  octagonal prism round it. Arm limbs are their boxes (or, ``arm_cores``, the
  capsule around them: fewer points, looser);
- a ball about the shoulder bounds each arm limb whatever the pruning lost
  (rotations about the joint centre keep it);
- the torso joint: exact swept supports on the ring grid (no arc samples);
- heading and walk: support functions on one ring grid of directions about the
  vertical for all slices. For the unicycle the final heading is cut into parts,
  each with the walk it allows (:func:`sweep.walk_support`: the exact support of
  the positions reachable ending at such a heading), so a body turned far round
  is not also walked the whole radius the other way; the enclosing vertices of the
  grid's triangles make the polytope, fitted by flips where a limb's supports kink
  inside a triangle if ``fit_above`` says so.

Base models (each a convex set that contains the exact reachable set):

- ``"unicycle"`` (default): the paper's model (18)-(19), ``0 <= v <= v_max``,
  ``|omega| <= omega_max``: the heading within ``omega_max T`` and the walk
  coupled to the final heading as above (at most the convex hull of the sector of
  radius ``v_max T`` and half-angle ``min(omega_max T, pi)`` about ``theta``).
- ``"omnidirectional"``: a disk of radius ``v_max T`` (a person who steps
  back or aside; ISO 13855's view), any heading within ``omega_max T``.
- ``"paper"``: the paper's sector of total angle ``omega_max T``. NOT
  conservative (a turn on the spot, then a walk leaves it); for comparison.

With a measured base velocity (``motion``, :class:`~hrc_drake.human.base_motion.BaseMotion`)
each slice's walk is also capped per grid direction by what the acceleration limit
allows from that velocity (:mod:`hrc_drake.human.base_motion`).
"""

import functools
import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from hrc_drake.human.base_motion import UNKNOWN_MOTION, BaseMotion
from hrc_drake.human.geometry import (
    circumscribed_arc,
    convex_hull,
    direction_mesh,
    ring_directions,
    ring_mesh_adjacency,
    ring_mesh_topology,
)
from hrc_drake.human.limits import check_configuration
from hrc_drake.human.model import HumanModel
from hrc_drake.human.polytope import Polytope
from hrc_drake.human.sweep import predict_slices

BASE_MODELS = ("unicycle", "omnidirectional", "paper")


@dataclass
class SweepSettings:
    """How finely the sweep bounds arcs, prunes point sets and fits the output polytopes.

    Body joints below the torso: each sub-arc is at most ``max_arc`` (rad) and short
    enough that its circumscribing polygon overshoots the arc by at most
    ``arc_tolerance`` (m; ``r (1 / cos(delta / 2) - 1)`` at radius r from the axis).
    A limb whose arc samples would exceed ``sample_up_to`` points is swept exactly
    along ``pruning_normals`` even directions (42: the subdivided icosahedron, at
    most 80 vertices) and replaced by the vertices of that fixed-normal polytope
    (600: the forearm stays samples through the humeral rotation, which brings its mean
    overshoot at 0.2 s under 0.15 m, 0.129-0.133 against 0.147-0.152 with 150, for
    25-35 % more time an update, measured),
    fitted by flips if ``fit_pruning`` (else the enclosing vertices: 0.01-0.02 m
    looser on the arms, measured, and 20 % faster). Arm limbs are swept as their
    boxes, or as the capsule around them if ``arm_cores`` (two points instead of
    eight; 0.03-0.08 m looser, measured).

    The torso joint, the turn and the walk act on support functions on one ring
    grid for all slices: azimuth steps of at most ``heading_max_arc`` (rad; a
    multiple of 4 azimuths, so the body's own normals are on it) on rings at
    ``elevations`` (degrees) plus the poles: 2 + rings x azimuths normals, twice
    that less 4 vertices per limb (256 by default). 11.25 deg (32 azimuths) against
    15 deg (24), measured (``bench_occupancy.py --tightness 200``): every limb's mean
    overshoot lower at every horizon 0.1-0.6 s, the forearms' 0.136-0.155 -> 0.098-0.111
    m at 0.1 s and at most 0.115 m anywhere; one update of 13 slices 10-30 % more CPU
    (p50 2.95-3.08 against 3.22-4.03 ms, four alternations), the control step unchanged
    (``bench_control_step.py --sweep``); 10 deg (36) is tighter from 0.2 s on but costs
    20-60 % more. The unicycle's final heading is
    split into parts of at most ``turn_cell`` (rad), each with the walk it allows
    (45 deg: within 5 mm of 10 deg parts, measured). A limb whose enclosing
    vertices lie more than ``fit_above`` (m) outside a neighbouring plane (a kink
    of its supports inside a grid triangle, e.g. a box's tilted edge) gets the
    exact fixed-normal polytope by flips, the next slices from its last
    triangulation; off by default (inf): at most 0.01 m tighter, measured, for
    about 40 % more time.
    """

    max_arc: float = float(np.radians(60.0))
    arc_tolerance: float = 0.01
    sample_up_to: int = 600
    pruning_normals: int = 42
    fit_pruning: bool = True
    arm_cores: bool = False
    heading_max_arc: float = float(np.radians(11.25))
    elevations: list[float] = field(default_factory=lambda: [-50.0, -15.0, 15.0, 50.0])
    turn_cell: float = float(np.radians(45.0))
    fit_above: float = math.inf

    def validate(self, prefix: str = "occupancy.sweep") -> None:
        for name in ("max_arc", "heading_max_arc"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and 0.0 < value < np.pi):
                raise ValueError(f"{prefix}.{name} must be in (0, pi), got {value!r}")
        for name in ("arc_tolerance", "turn_cell"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and 0.0 < value < np.inf):
                raise ValueError(f"{prefix}.{name} must be a finite number > 0, got {value!r}")
        if not (isinstance(self.fit_above, int | float) and self.fit_above >= 0.0):
            raise ValueError(f"{prefix}.fit_above must be >= 0, got {self.fit_above!r}")
        if not isinstance(self.sample_up_to, int) or self.sample_up_to < 8:
            raise ValueError(f"{prefix}.sample_up_to must be an integer >= 8, "
                             f"got {self.sample_up_to!r}")
        if not isinstance(self.pruning_normals, int) or not 12 <= self.pruning_normals <= 642:
            raise ValueError(f"{prefix}.pruning_normals must be an integer in [12, 642], "
                             f"got {self.pruning_normals!r}")
        for name in ("fit_pruning", "arm_cores"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{prefix}.{name} must be true or false, "
                                 f"got {getattr(self, name)!r}")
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

    def key(self) -> tuple:
        """The values, hashable (for the caches of what they determine)."""
        return (self.max_arc, self.arc_tolerance, self.sample_up_to,
                self.pruning_normals, self.fit_pruning, self.arm_cores,
                self.heading_max_arc, tuple(self.elevations), self.turn_cell, self.fit_above)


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


def _check_horizons(horizons, rows: int) -> np.ndarray:
    """``horizons`` as a float (rows, K) array: finite, >= 0 and increasing along each row."""
    values = np.asarray(horizons, dtype=float)
    if values.ndim != 2 or values.shape[0] != rows or values.shape[1] == 0:
        raise ValueError(f"horizons must have shape ({rows}, K) with K >= 1, "
                         f"got {values.shape}")
    if values.size and not (values.min() >= 0.0 and values.max() < np.inf):  # NaN fails
        raise ValueError(f"every horizon must be a finite number >= 0, got {values.tolist()}")
    if not (values[:, 1:] > values[:, :-1]).all():
        raise ValueError(f"horizons must increase, got {values.tolist()}")
    return values


def predict_occupancy(
    model: HumanModel,
    p,
    horizon: float,
    base_model: str = "unicycle",
    human=None,
    settings: SweepSettings | None = None,
    motion: BaseMotion | None = None,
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
    value = float(horizon)
    if not np.isfinite(value) or value < 0.0:
        raise ValueError(f"horizon must be a finite number >= 0, got {horizon!r}")
    return predict_occupancy_slices(model, p, [value], base_model, human, settings, motion)[0]


def predict_occupancy_slices(
    model: HumanModel,
    p,
    horizons,
    base_model: str = "unicycle",
    human=None,
    settings: SweepSettings | None = None,
    motion: BaseMotion | None = None,
) -> list[list[Polytope]]:
    """The occupancy at each of K increasing ``horizons`` (s, >= 0): K lists of limb polytopes.

    ``result[k]`` holds one polytope per limb (``model`` limb order) that
    contains every point the limb can occupy at any time in ``[0,
    horizons[k]]``, as :func:`predict_occupancy` with that horizon would (each
    slice's fits start from the slice before: the same polytopes up to rounding,
    or a flip left). The slices share one ring grid (the same vertex and face
    counts for limbs with no output fit), and much of their work. ``motion``:
    the base's measured velocity (None: unknown, the base model alone). Raises
    ValueError as :func:`predict_occupancy`, and for horizons that do not
    increase.
    """
    horizons = np.asarray(horizons, dtype=float)
    if horizons.ndim != 1:
        raise ValueError(f"horizons must be a 1-d array, got shape {horizons.shape}")
    return predict_occupancy_slices_batch(model, np.asarray(p, dtype=float)[None],
                                          horizons[None], base_model, (human,), settings,
                                          (motion,))


def predict_occupancy_slices_batch(
    model: HumanModel,
    configurations,
    horizons,
    base_model: str = "unicycle",
    humans=None,
    settings: SweepSettings | None = None,
    motions=None,
) -> list[list[Polytope]]:
    """The slices of several bodies: ``configurations`` (h, 12), ``horizons`` (h, K).

    Each body's row of horizons increases (its measurement has its own age, the
    slices' times are common); ``result[k]`` lists the limb polytopes of every
    body at its k-th horizon, body after body (``humans`` labels them, default
    0..h-1; ``motions`` their :class:`BaseMotion` or None, default all None). Raises
    ValueError for wrong shapes, NaN, negative or non-increasing horizons, or an
    unknown base model.
    """
    configurations = np.asarray(configurations, dtype=float)
    if configurations.ndim != 2:
        raise ValueError(f"configurations must have shape (h, 12), got {configurations.shape}")
    count = configurations.shape[0]
    horizons = _check_horizons(horizons, count)
    humans = tuple(range(count)) if humans is None else tuple(humans)
    if len(humans) != count:
        raise ValueError(f"humans must name all {count} configurations, got {len(humans)}")
    if base_model not in BASE_MODELS:
        raise ValueError(f"base_model must be one of {BASE_MODELS}, got {base_model!r}")
    motions = (None,) * count if motions is None else tuple(motions)
    if len(motions) != count:
        raise ValueError(f"motions must give all {count} configurations, got {len(motions)}")
    settings = settings if settings is not None else SweepSettings()
    settings.validate()
    slices = [[] for _ in range(horizons.shape[1])]
    for p, row, human, motion in zip(configurations, horizons, humans, motions, strict=True):
        motion = (UNKNOWN_MOTION if motion is None
                  else motion.kernel_array(model.limits.v_max))
        for k, polytopes in enumerate(_predict_body(model, check_configuration(p), row,
                                                    base_model, human, settings, motion)):
            slices[k].extend(polytopes)
    return slices


def _predict_body(model, p, horizons, base_model, human, settings,
                  motion) -> list[list[Polytope]]:
    """:func:`predict_occupancy_slices` for one body, checked input."""
    kernel = _kernel_inputs(model, settings)
    moving = horizons > 0.0
    result = [None] * horizons.size
    for k in np.flatnonzero(~moving):
        result[k] = body_polytopes(model, p, human)
    if moving.any():
        times = horizons[moving]
        limbs, size = len(kernel.names), kernel.triangles.shape[0]
        vertices = np.empty((times.size, limbs, size, 3))
        faces = np.empty((times.size, limbs, 2 * size, 3), dtype=np.int64)
        vertex_counts = np.empty((times.size, limbs), dtype=np.int64)
        face_counts = np.empty((times.size, limbs), dtype=np.int64)
        predict_slices(
            p, times, model.limits.rates(), model.limits.arm.kernel_arrays(), kernel.boxes,
            kernel.cores, kernel.core_radii, kernel.has_core, kernel.active, kernel.axes,
            kernel.dofs, kernel.signs,
            kernel.angle_offsets, kernel.offsets, settings.max_arc, settings.arc_tolerance,
            settings.sample_up_to, kernel.capacity, kernel.mesh.directions,
            kernel.mesh.triangles, kernel.mesh.inverses, kernel.mesh.across, kernel.mesh.edges,
            settings.fit_pruning, kernel.azimuths, kernel.elevations, kernel.directions,
            BASE_MODELS.index(base_model), settings.turn_cell, kernel.triangles,
            kernel.inverses, kernel.mesh_faces, kernel.neighbours, kernel.across,
            kernel.edges, settings.fit_above, motion, vertices, faces, vertex_counts,
            face_counts)
        names, mesh_faces = kernel.names, kernel.mesh_faces
        # Positional arguments and views by iteration: this runs for every limb of every
        # slice at each update (keywords and fancy indexing cost twice as much).
        for k, slice_vertices, slice_faces, counts, drawn in zip(
                np.flatnonzero(moving).tolist(), vertices, faces, vertex_counts.tolist(),
                face_counts.tolist(), strict=True):
            result[k] = [
                Polytope(name, limb_vertices[:count],
                         mesh_faces if drawn_count < 0 else limb_faces[:drawn_count], human)
                for name, limb_vertices, limb_faces, count, drawn_count in zip(
                    names, slice_vertices, slice_faces, counts, drawn, strict=True)
            ]
    return result


@dataclass(frozen=True)
class _KernelInputs:
    """The model's and the settings' arrays :func:`sweep.predict_slices` takes (cached)."""

    names: tuple
    boxes: np.ndarray
    cores: np.ndarray
    core_radii: np.ndarray
    has_core: np.ndarray
    active: np.ndarray
    axes: np.ndarray
    dofs: np.ndarray
    signs: np.ndarray
    angle_offsets: np.ndarray
    offsets: np.ndarray
    capacity: int
    mesh: object
    azimuths: np.ndarray
    elevations: np.ndarray
    directions: np.ndarray
    triangles: np.ndarray
    inverses: np.ndarray
    mesh_faces: np.ndarray
    neighbours: np.ndarray
    across: np.ndarray
    edges: np.ndarray


def _kernel_inputs(model: HumanModel, settings: SweepSettings) -> _KernelInputs:
    return _cached_kernel_inputs(model, settings.key())


@functools.lru_cache(maxsize=32)
def _cached_kernel_inputs(model: HumanModel, key: tuple) -> _KernelInputs:
    settings = SweepSettings(*[list(v) if isinstance(v, tuple) else v for v in key])
    plan = _chain_plan(model)
    cores = _limb_cores(model) if settings.arm_cores else {}
    limbs = len(plan.names)
    boxes = np.array([model.local_limbs[name] for name in plan.names])
    core_points = np.zeros((limbs, 2, 3))
    core_radii = np.zeros(limbs)
    has_core = np.zeros(limbs, dtype=np.bool_)
    for row, name in enumerate(plan.names):
        if name in cores:
            core_points[row], core_radii[row] = cores[name]
            has_core[row] = True
    mesh = direction_mesh(settings.pruning_normals)
    azimuth_count = 4 * int(np.ceil(np.pi / (2.0 * settings.heading_max_arc)))
    elevations = np.radians(np.asarray(settings.elevations, dtype=float))
    triangles, mesh_faces, neighbours = ring_mesh_topology(azimuth_count, elevations.size)
    across, edges = ring_mesh_adjacency(azimuth_count, elevations.size)
    azimuths = np.arange(azimuth_count) * (2.0 * np.pi / azimuth_count)
    directions = ring_directions(azimuths, elevations)
    normals = directions[triangles]
    if not np.linalg.det(normals).min() > 1e-9:  # pragma: no cover - gaps below pi / 2
        raise ValueError("the ring grid folds: its azimuth and elevation steps are too wide")
    return _KernelInputs(
        plan.names, boxes, core_points, core_radii, has_core, plan.active, plan.axes, plan.dofs,
        plan.signs, plan.angle_offsets, plan.offsets,
        max(settings.sample_up_to, mesh.triangles.shape[0], 8), mesh, azimuths,
        elevations, directions, triangles, np.linalg.inv(normals), mesh_faces, neighbours,
        across, edges)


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


@functools.lru_cache(maxsize=32)  # bounded: a live run builds a model per calibration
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
    if count == 0:
        return []
    return predict_occupancy_slices_batch(model, configurations, horizons[:, None], base_model,
                                          humans, settings)[0]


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
    "predict_occupancy_slices",
    "predict_occupancy_slices_batch",
]
