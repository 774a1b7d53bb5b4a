"""Arcs, hulls and direction meshes of the occupancy sweep (paper Sec. IV-C, Fig. 6).

The sweep itself runs compiled in :mod:`hrc_drake.human.sweep`; here are the
pieces it is built from and the exact hulls for the prediction at horizon 0.
Arcs are bounded by circumscribed polygons (paper-notes.md: sub-arcs, since
one triangle only bounds an arc under 180 deg and is loose well before that),
so a swept set's hull always CONTAINS the exact one.
"""

import functools
import itertools
from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError

FLAT_TOLERANCE = 1e-12
"""Relative singular value below which a point set counts as flat (or a line)."""


def rotate_about_axis(points: np.ndarray, axis: int, angle: float) -> np.ndarray:
    """Points (n, 3) rotated by ``angle`` about coordinate axis 0, 1 or 2 (through the origin)."""
    i, j = (axis + 1) % 3, (axis + 2) % 3
    c, s = np.cos(angle), np.sin(angle)
    rotated = points.copy()
    rotated[:, i] = c * points[:, i] - s * points[:, j]
    rotated[:, j] = s * points[:, i] + c * points[:, j]
    return rotated


def arc_samples(lower: float, upper: float, max_arc: float) -> tuple[np.ndarray, np.ndarray]:
    """Angles and radial scales of a polygon that circumscribes an arc over [lower, upper].

    The range (capped at a full turn) is split into k equal sub-arcs of at
    most ``max_arc`` (one for a tiny range); the samples are the two arc ends
    (scale 1) and between them the k tangent intersections, on each sub-arc's
    bisector at scale ``1 / cos(delta / 2)``. The arc lies in the hull of
    these k + 2 points: each sub-arc lies in the triangle of its ends and its
    tangent intersection, and an inner sub-arc end lies on the segment joining
    the two tangent intersections beside it (both are on its tangent line).
    A zero-width range gives a single sample. The compiled sweep
    (:mod:`hrc_drake.human.sweep`) uses the same samples.
    """
    if not 0.0 < max_arc < np.pi:
        raise ValueError(f"max_arc must be in (0, pi), got {max_arc!r}")
    width = min(upper - lower, 2.0 * np.pi)
    if width <= 0.0:
        return np.array([lower]), np.ones(1)
    count = max(1, int(np.ceil(width / max_arc - 1e-12)))
    delta = width / count
    angles = lower + delta * np.concatenate([[0.0], np.arange(count) + 0.5, [count]])
    scales = np.ones(count + 2)
    scales[1:-1] = 1.0 / np.cos(0.5 * delta)
    return angles, scales


def circumscribed_arc(radius: float, lower: float, upper: float, max_arc: float) -> np.ndarray:
    """Planar points (m, 2) whose hull contains the arc of ``radius`` over [lower, upper]."""
    angles, scales = arc_samples(lower, upper, max_arc)
    return radius * scales[:, None] * np.column_stack([np.cos(angles), np.sin(angles)])


def _flat_hull(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact hull of a flat (or collinear, or single-point) set: vertices and fan faces."""
    centre = points.mean(axis=0)
    _, singular, axes = np.linalg.svd(points - centre, full_matrices=False)
    scale = max(singular[0], np.finfo(float).tiny)
    if singular.size < 2 or singular[1] <= FLAT_TOLERANCE * scale:
        along = (points - centre) @ axes[0]
        ends = np.unique([np.argmin(along), np.argmax(along)])
        return points[ends], np.zeros((0, 3), dtype=np.int64)
    planar = (points - centre) @ axes[:2].T
    ring = ConvexHull(planar).vertices  # counter-clockwise in 2D
    faces = np.column_stack(
        [
            np.zeros(ring.size - 2, dtype=np.int64),
            np.arange(1, ring.size - 1),
            np.arange(2, ring.size),
        ]
    )
    return points[ring], faces


def is_flat(points: np.ndarray) -> bool:
    """Whether the points span less than three dimensions (relative to their extent)."""
    if points.shape[0] < 4:
        return True
    centred = points - points.mean(axis=0)
    singular = np.linalg.svd(centred, compute_uv=False)
    return bool(singular[2] <= FLAT_TOLERANCE * max(singular[0], np.finfo(float).tiny))


def convex_hull(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Hull vertices (k, 3) and outward-oriented triangle faces (f, 3) indexing them.

    Flat sets (a polygon, a segment, a point) get an exact lower-dimensional
    hull instead of qhull's joggle (which moves points, so it may cut the set);
    if qhull still fails, every distinct point is kept (conservative) and no
    faces are returned.
    """
    points = np.asarray(points, dtype=float)
    if is_flat(points):
        return _flat_hull(points)
    try:
        hull = ConvexHull(points)
    except QhullError:
        return np.unique(points, axis=0), np.zeros((0, 3), dtype=np.int64)
    index = np.full(points.shape[0], -1, dtype=np.int64)
    index[hull.vertices] = np.arange(hull.vertices.size)
    faces = index[hull.simplices]
    vertices = points[hull.vertices]
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    inward = np.einsum("ij,ij->i", np.cross(b - a, c - a), hull.equations[:, :3]) < 0.0
    faces[inward] = faces[inward][:, ::-1]
    return vertices, faces


def sphere_directions(subdivisions: int = 1) -> np.ndarray:
    """Unit directions (k, 3): icosahedron vertices, each face split ``subdivisions`` times.

    0 gives 12 directions, 1 gives 42, 2 gives 162; symmetric under x -> -x.
    """
    phi = (1.0 + np.sqrt(5.0)) / 2.0
    base = np.array(
        [
            [-1, phi, 0],
            [1, phi, 0],
            [-1, -phi, 0],
            [1, -phi, 0],
            [0, -1, phi],
            [0, 1, phi],
            [0, -1, -phi],
            [0, 1, -phi],
            [phi, 0, -1],
            [phi, 0, 1],
            [-phi, 0, -1],
            [-phi, 0, 1],
        ],
        dtype=float,
    )
    directions = base / np.linalg.norm(base, axis=1, keepdims=True)
    for _ in range(subdivisions):
        faces = ConvexHull(directions).simplices
        edges = np.unique(np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1), axis=0)
        middles = directions[edges[:, 0]] + directions[edges[:, 1]]
        middles /= np.linalg.norm(middles, axis=1, keepdims=True)
        directions = np.vstack([directions, middles])
    return directions


@dataclass(frozen=True)
class DirectionMesh:
    """Unit normals (k, 3) and their triangulation of the sphere, for the sweep's pruning.

    ``triangles`` (t, 3) index ``directions``, outward (positive triple
    product); ``inverses`` (t, 3, 3) are the inverses of each triangle's three
    normals (as rows), which give the t enclosing vertices
    (:func:`sweep.enclosing_vertex_set`); ``across`` and ``edges`` are the
    triangles' :func:`triangle_adjacency`, for :func:`sweep.fitted_vertices`.
    """

    directions: np.ndarray
    triangles: np.ndarray
    inverses: np.ndarray
    across: np.ndarray
    edges: np.ndarray


def _dual_faces(directions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Outward triangles over the mesh triangles around each direction (fans, in cyclic order)."""
    e1, e2 = plane_bases(directions)
    centroids = directions[triangles].mean(axis=1)
    faces = []
    for index, normal in enumerate(directions):
        ring = np.flatnonzero((triangles == index).any(axis=1))
        offsets = centroids[ring] - normal
        ring = ring[np.argsort(np.arctan2(offsets @ e2[index], offsets @ e1[index]))]
        faces.extend((ring[0], a, b) for a, b in itertools.pairwise(ring[1:]))
    return np.array(faces, dtype=np.int64)


def _triangle_neighbours(triangles: np.ndarray) -> np.ndarray:
    """Per triangle (t, 3): the far corner of each triangle sharing one of its edges."""
    far = {}  # edge (sorted corners) -> {triangle: its corner off that edge}
    for index, corners in enumerate(triangles.tolist()):
        for k in range(3):
            edge = tuple(sorted((corners[k], corners[(k + 1) % 3])))
            far.setdefault(edge, {})[index] = corners[(k + 2) % 3]
    neighbours = []
    for index, corners in enumerate(triangles.tolist()):
        row = []
        for k in range(3):
            sides = far[tuple(sorted((corners[k], corners[(k + 1) % 3])))]
            row.append(next(c for t, c in sides.items() if t != index))
        neighbours.append(row)
    return np.array(neighbours, dtype=np.int64)


def _read_only(mesh: "DirectionMesh") -> "DirectionMesh":
    for array in (mesh.directions, mesh.triangles, mesh.inverses, mesh.across, mesh.edges):
        array.setflags(write=False)
    return mesh


def lattice_directions(count: int) -> np.ndarray:
    """``count`` unit directions spread evenly over the sphere (a Fibonacci lattice)."""
    index = np.arange(count) + 0.5
    z = 1.0 - 2.0 * index / count
    ring = np.sqrt(1.0 - z * z)
    angle = np.pi * (1.0 + np.sqrt(5.0)) * index
    return np.column_stack([ring * np.cos(angle), ring * np.sin(angle), z])


@functools.cache
def direction_mesh(normals: int) -> DirectionMesh:
    """The :class:`DirectionMesh` of ``normals`` even directions (cached, read-only arrays).

    12, 42, 162 and 642 are the icosahedron and its subdivisions
    (:func:`sphere_directions`), other counts a Fibonacci lattice.
    """
    icosahedral = {12: 0, 42: 1, 162: 2, 642: 3}
    if normals in icosahedral:
        directions = sphere_directions(icosahedral[normals])
    else:
        directions = lattice_directions(normals)
    triangles = ConvexHull(directions).simplices.astype(np.int64)
    a, b, c = (directions[triangles[:, k]] for k in range(3))
    inward = np.einsum("ij,ij->i", a, np.cross(b, c)) < 0.0
    triangles[inward] = triangles[inward][:, ::-1]
    inverses = np.linalg.inv(directions[triangles])
    across, edges = triangle_adjacency(triangles)
    return _read_only(DirectionMesh(directions, triangles, inverses, across, edges))


def ring_directions(azimuths: np.ndarray, elevations: np.ndarray) -> np.ndarray:
    """Unit directions (2 + e * a, 3): the poles -z, +z, then ring by ring (low to high)."""
    c, s = np.cos(elevations)[:, None], np.sin(elevations)[:, None]
    rings = np.stack(
        [c * np.cos(azimuths), c * np.sin(azimuths), np.broadcast_to(s, (s.size, azimuths.size))],
        axis=-1,
    ).reshape(-1, 3)
    return np.vstack([[[0.0, 0.0, -1.0], [0.0, 0.0, 1.0]], rings])


@functools.cache
def ring_mesh_topology(
    azimuth_count: int, elevation_count: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Triangles, dual faces and triangle neighbours of a ring grid (:func:`ring_directions`).

    Consecutive rings are joined by two triangles per azimuth step, the
    lowest and highest rings by fans to the poles; the combinatorics do not
    depend on where the azimuths and elevations lie, only on their counts.
    ``faces`` (f, 3) index the t enclosing vertices as outward triangles (the
    faces of the fixed-normal polytope when its combinatorics are the mesh's,
    which holds for round sets; for drawing); ``neighbours`` (t, 3) index, per
    triangle, the far corner of each triangle beside it: the planes its
    enclosing vertex is checked against (:func:`sweep.enclosing_excess`).
    """
    a, e = azimuth_count, elevation_count
    ring = 2 + np.arange(e)[:, None] * a + np.arange(a)[None, :]
    nxt = np.roll(ring, -1, axis=1)
    triangles = [
        np.column_stack([np.zeros(a, dtype=np.int64), nxt[0], ring[0]]),
        np.column_stack([np.ones(a, dtype=np.int64), ring[-1], nxt[-1]]),
    ]
    for j in range(e - 1):
        triangles.append(np.column_stack([ring[j], nxt[j], nxt[j + 1]]))
        triangles.append(np.column_stack([ring[j], nxt[j + 1], ring[j + 1]]))
    triangles = np.vstack(triangles).astype(np.int64)
    uniform = ring_directions(
        np.arange(a) * 2.0 * np.pi / a, np.linspace(-np.pi / 2, np.pi / 2, e + 2)[1:-1]
    )
    faces = _dual_faces(uniform, triangles)
    neighbours = _triangle_neighbours(triangles)
    for array in (triangles, faces, neighbours):
        array.setflags(write=False)
    return triangles, faces, neighbours


def triangle_adjacency(triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per outward triangle and edge k (corner k to k + 1): the triangle across it and that
    edge's index there, both (t, 3); read-only. Each edge must border two triangles."""
    corner = {}
    for index, corners in enumerate(triangles.tolist()):
        for k in range(3):
            corner[(corners[k], corners[(k + 1) % 3])] = (index, k)
    across = np.empty(triangles.shape, dtype=np.int64)
    edges = np.empty(triangles.shape, dtype=np.int64)
    for index, corners in enumerate(triangles.tolist()):
        for k in range(3):
            across[index, k], edges[index, k] = corner[(corners[(k + 1) % 3], corners[k])]
    for array in (across, edges):
        array.setflags(write=False)
    return across, edges


@functools.cache
def ring_mesh_adjacency(azimuth_count: int, elevation_count: int):
    """:func:`triangle_adjacency` of :func:`ring_mesh_topology`'s triangles (cached)."""
    return triangle_adjacency(ring_mesh_topology(azimuth_count, elevation_count)[0])


def plane_bases(directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Orthonormal (e1, e2) in each plane, with e1 x e2 = the plane's normal."""
    helper = np.where(np.abs(directions[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    e1 = np.cross(directions, helper)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    return e1, np.cross(directions, e1)

