"""Exact distance between a robot link segment and a convex polytope.

The distance between the segment ``[r_a, r_b]`` and the convex hull of a vertex
set ``V`` is the norm of the point of the Minkowski difference
``conv(V) - [r_a, r_b]`` nearest to the origin (0 when they touch or overlap).
Two exact backends compute it:

- ``coal`` (the collision library Pinocchio uses): its GJK on two vertex-only
  convex shapes, about 2 us a query from Python. Used whenever it imports.
- a numpy GJK, here, with a closest-point sub-step that enumerates the faces
  of the current simplex (exact, robust on flat and degenerate sets, slower:
  about 0.1-0.3 ms a query). Used when ``coal`` is not installed.

`PreparedObstacles` stacks the polytopes of one occupancy update once (they
change at the sensor rate, ~30 Hz, while the control step runs at 250-1000 Hz):
vertices, bounding spheres and the backend's shape objects.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from itertools import combinations

import numpy as np

try:  # pragma: no cover - which branch runs depends on the environment
    import coal as _coal
except ImportError:  # pragma: no cover
    _coal = None

#: The backend used by default: "coal" when it imports, else "numpy".
DEFAULT_BACKEND = "coal" if _coal is not None else "numpy"
BACKENDS = ("coal", "numpy") if _coal is not None else ("numpy",)

def _sphere_directions(count: int) -> np.ndarray:
    """``count`` unit vectors spread evenly over the sphere (Fibonacci lattice)."""
    k = np.arange(count) + 0.5
    z = 1.0 - 2.0 * k / count
    angle = np.pi * (1.0 + 5.0**0.5) * k
    radius = np.sqrt(1.0 - z * z)
    return np.stack([radius * np.cos(angle), radius * np.sin(angle), z], axis=1)


#: Fixed axes of the outer k-DOP bound of each polytope (`PreparedObstacles.support`).
DIRECTIONS = _sphere_directions(96)
DIRECTIONS_T = np.ascontiguousarray(DIRECTIONS.T)
DIRECTIONS.flags.writeable = DIRECTIONS_T.flags.writeable = False

# Below this distance (m) two sets are taken as touching.
_TOUCH = 1e-12
_GJK_MAX_ITERATIONS = 128


def as_vertices(polytope, name: str = "polytope") -> np.ndarray:
    """The (k, 3) float vertex array of a polytope given as an array or an object with
    ``.vertices``; k >= 1. Non-finite values are kept (the caller decides to fail safe)."""
    vertices = getattr(polytope, "vertices", polytope)
    array = np.asarray(vertices, dtype=float)
    if array.ndim == 1 and array.shape == (3,):
        array = array.reshape(1, 3)
    if array.ndim != 2 or array.shape[1] != 3 or array.shape[0] < 1:
        raise ValueError(f"{name} must have vertices of shape (k, 3) with k >= 1, "
                         f"got shape {array.shape}")
    return array


def _check_point(value, name: str) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.shape != (3,):
        raise ValueError(f"{name} must have shape (3,), got {array.shape}")
    return array


# ----------------------------------------------------------------------------- numpy GJK
def _dot(u, v) -> float:
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def _sub(u, v) -> tuple:
    return (u[0] - v[0], u[1] - v[1], u[2] - v[2])


def _cross(u, v) -> tuple:
    return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])


_WEIGHT_TOLERANCE = 1e-12


def _face_minimiser(subset: tuple) -> tuple | None:
    """The point of the affine hull of ``subset`` (2-4 points) nearest the origin, when it
    lies in their convex hull (barycentric weights >= 0); None otherwise or when the points
    are affinely dependent (a smaller face then holds the answer)."""
    tol = _WEIGHT_TOLERANCE
    a = subset[0]
    if len(subset) == 2:
        e = _sub(subset[1], a)
        ee = _dot(e, e)
        if ee <= 0.0:
            return None
        t = -_dot(a, e) / ee
        if t < -tol or t > 1.0 + tol:
            return None
        return (a[0] + t * e[0], a[1] + t * e[1], a[2] + t * e[2])
    if len(subset) == 3:
        e1, e2 = _sub(subset[1], a), _sub(subset[2], a)
        g11, g12, g22 = _dot(e1, e1), _dot(e1, e2), _dot(e2, e2)
        det = g11 * g22 - g12 * g12
        if det <= 1e-14 * g11 * g22 or det <= 0.0:
            return None
        b1, b2 = -_dot(a, e1), -_dot(a, e2)
        m1 = (b1 * g22 - b2 * g12) / det
        m2 = (g11 * b2 - g12 * b1) / det
        if m1 < -tol or m2 < -tol or m1 + m2 > 1.0 + tol:
            return None
        return tuple(a[k] + m1 * e1[k] + m2 * e2[k] for k in range(3))
    e1, e2, e3 = _sub(subset[1], a), _sub(subset[2], a), _sub(subset[3], a)
    c23 = _cross(e2, e3)
    det = _dot(e1, c23)
    scale = (_dot(e1, e1) * _dot(e2, e2) * _dot(e3, e3)) ** 0.5
    if abs(det) <= 1e-12 * scale:
        return None
    minus_a = (-a[0], -a[1], -a[2])
    m1 = _dot(minus_a, c23) / det
    m2 = _dot(e1, _cross(minus_a, e3)) / det
    m3 = _dot(e1, _cross(e2, minus_a)) / det
    if min(m1, m2, m3) < -tol or m1 + m2 + m3 > 1.0 + tol:
        return None
    return (0.0, 0.0, 0.0)  # the origin is inside the tetrahedron


def _closest_point_of_simplex(points: list) -> tuple[tuple, list]:
    """The point of conv(points) (at most 4, 3-tuples) nearest the origin, and the smallest
    subset whose hull holds it. Enumerates the faces: the nearest point is the affine-hull
    minimiser of the face whose relative interior holds it."""
    best, best_norm, best_subset = points[0], np.inf, points[:1]
    for size in range(1, len(points) + 1):
        for subset in combinations(points, size):
            candidate = subset[0] if size == 1 else _face_minimiser(subset)
            if candidate is None:
                continue
            norm = _dot(candidate, candidate)
            if norm < best_norm:
                best, best_norm, best_subset = candidate, norm, list(subset)
        if best_norm <= _TOUCH**2:
            break
    return best, best_subset


def _gjk_distance_numpy(r_a: np.ndarray, r_b: np.ndarray, vertices: np.ndarray) -> float:
    """GJK on D = conv(vertices) - [r_a, r_b]: distance of the origin to D."""
    ends = np.stack([r_a, r_b])

    def support(direction):  # the point of D minimising direction . w
        d = np.array(direction)
        w = vertices[np.argmin(vertices @ d)] - ends[np.argmax(ends @ d)]
        return (float(w[0]), float(w[1]), float(w[2]))

    x = tuple(float(c) for c in vertices[0] - r_a)
    simplex = [x]  # x is a point of D: the norm then falls at every step
    previous = np.inf
    lower = 0.0
    for _ in range(_GJK_MAX_ITERATIONS):
        xx = _dot(x, x)
        if xx <= _TOUCH**2:
            return 0.0
        w = support(x)
        lower = _dot(x, w)  # x . w / |x| is a lower bound on the distance
        if xx - lower <= 1e-15 * xx:  # converged: |x| and the lower bound agree
            return xx**0.5
        if w in simplex or xx >= previous:  # stalled (rounding): the bound is safe
            return max(0.0, lower) / xx**0.5
        previous = xx
        simplex.append(w)
        x, simplex = _closest_point_of_simplex(simplex)
    return max(0.0, lower) / _dot(x, x) ** 0.5


# ----------------------------------------------------------------------------- coal
# coal's GJK looks up support points by hill climbing over the shape's vertex graph when a
# convex has more than this many vertices: such a shape needs its hull triangles.
_COAL_BRUTE_FORCE_LIMIT = 32


def _coal_convex(points: np.ndarray, faces: np.ndarray | None = None):
    vector = _coal.StdVec_Vec3s()
    vector.extend(list(np.array(points, dtype=float)))
    triangles = _coal.StdVec_Triangle()
    if faces is not None:
        triangles.extend([_coal.Triangle(a, b, c) for a, b, c in np.asarray(faces).tolist()])
    return _coal.Convex(vector, triangles)


def _coal_polytope(vertices: np.ndarray) -> object | None:
    """A coal shape for the hull of ``vertices``, or None when it cannot have one.

    Above coal's brute-force limit its GJK climbs the shape's vertex graph, which must
    be the convex hull's: a polytope's own ``faces`` are for drawing and may triangulate
    interior points, so the hull is computed here (once per polytope and occupancy).
    """
    if len(vertices) <= _COAL_BRUTE_FORCE_LIMIT:
        return _coal_convex(vertices)
    points = _coal.StdVec_Vec3s()
    points.extend(list(np.array(vertices, dtype=float)))
    try:
        return _coal.Convex.convexHull(points, False, None)  # coal's own qhull: 2x faster
    except Exception:  # a coal built without qhull, or a degenerate set: try scipy's
        pass
    try:
        from scipy.spatial import ConvexHull

        hull = ConvexHull(vertices)
    except Exception:  # flat or degenerate: no triangles; the numpy GJK handles it
        return None
    index = np.full(len(vertices), -1, dtype=np.int64)
    index[hull.vertices] = np.arange(len(hull.vertices))
    return _coal_convex(vertices[hull.vertices], index[hull.simplices])


class _CoalSegments:
    """One two-point coal shape per robot segment, moved by writing its points in place
    (``Convex.points()`` is a view of coal's own storage): no allocation per step."""

    def __init__(self, count: int):
        self.shapes = [_coal_convex(np.zeros((2, 3))) for _ in range(count)]
        self.views = [shape.points() for shape in self.shapes]
        self.request = _coal.DistanceRequest()
        self.identity = _coal.Transform3s()

    def claim(self, index: int, ends: np.ndarray, convex, result) -> tuple[float, np.ndarray]:
        """coal's distance between segment ``index`` at ``ends`` ([r_a, r_b], (2, 3)) and
        ``convex``, and its unit direction from the segment to the polytope. ``result`` must
        be used with this one polytope only: coal keeps a support-vertex hint in it."""
        self.views[index][:] = ends
        result.clear()  # a result keeps the smallest distance it has seen
        value = _coal.distance(self.shapes[index], self.identity, convex, self.identity,
                               self.request, result)
        return value, result.normal


def _certified_distance(claim: float, normal: np.ndarray, ends: np.ndarray,
                        vertices: np.ndarray) -> float | None:
    """Check a claimed distance: the separation of the segment ``ends`` and ``vertices``
    along ``normal`` is a lower bound on the true distance (separating axis); accept the
    claim when that bound meets it (to 1e-10). Returns the bound (never above the truth) or
    None. Costs one product with the vertices; the rest is plain floats."""
    if claim <= _TOUCH:
        return 0.0  # overlap or contact: 0 is never unsafe
    nx, ny, nz = normal.tolist()
    norm = math.sqrt(nx * nx + ny * ny + nz * nz)
    if not norm > 0.0:  # no direction, or NaN
        return None
    (ax, ay, az), (bx, by, bz) = ends.tolist()
    along = vertices.dot(normal)
    bound = (float(along[along.argmin()])
             - max(ax * nx + ay * ny + az * nz, bx * nx + by * ny + bz * nz)) / norm
    return max(bound, 0.0) if abs(bound - claim) <= 1e-10 * max(1.0, claim) else None


def segment_polytope_distance(r_a, r_b, vertices, backend: str | None = None) -> float:
    """Euclidean distance (m) between the segment [r_a, r_b] and the convex hull of
    ``vertices`` ((k, 3) array, or an object with ``.vertices``); 0 when they touch or
    overlap. ``r_a == r_b`` is a point. ``backend``: "coal" or "numpy" (default: coal
    when installed)."""
    r_a = _check_point(r_a, "r_a")
    r_b = _check_point(r_b, "r_b")
    points = as_vertices(vertices, "vertices")
    if not (np.all(np.isfinite(points)) and np.all(np.isfinite(r_a))
            and np.all(np.isfinite(r_b))):
        raise ValueError("segment_polytope_distance: non-finite input")
    backend = DEFAULT_BACKEND if backend is None else backend
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if backend == "numpy":
        return _gjk_distance_numpy(r_a, r_b, points)
    return PreparedObstacles([points], "coal").distance(_CoalSegments(1), 0, 0,
                                                       np.stack([r_a, r_b]))


# ----------------------------------------------------------------------------- prepared
def _boxes_t(arrays: list[np.ndarray]) -> np.ndarray:
    """Centres over half-widths (6, P) of the polytopes' bounding boxes. The half-widths
    grow by 1e-12 of the box's extent from the origin (and 1e-300), far above the rounding
    of a vertex product, so the box bound never falls below a computed vertex product."""
    low = np.array([a.min(axis=0) for a in arrays])
    high = np.array([a.max(axis=0) for a in arrays])
    centre, half = (low + high) / 2.0, (high - low) / 2.0
    half += 1e-12 * (np.abs(centre) + half).sum(axis=1, keepdims=True) + 1e-300
    return np.ascontiguousarray(np.concatenate([centre, half], axis=1).T)


class PreparedObstacles:
    """The polytopes of one occupancy update, stacked once for every control step.

    ``vertices`` (N, 3) all vertices (``vertices_t`` its transpose, ``vertex_blocks_t``
    each polytope's part of it), ``starts`` (P,) where each polytope's vertices begin,
    ``boxes_t`` (6, P) the bounding boxes' centres over half-widths (rounding slack
    included: ``u . centre + |u| . half`` is at least the largest ``u . v`` as computed),
    ``support`` (P, K) the support function of each
    polytope along the fixed ``DIRECTIONS`` (an outer k-DOP, for cheap distance lower
    bounds), ``finite`` whether every vertex is finite (a non-finite polytope makes the
    speed scaling 0), ``sources`` the objects given (for labels).
    """

    def __init__(self, polytopes: Sequence = (), backend: str | None = None):
        self.backend = DEFAULT_BACKEND if backend is None else backend
        if self.backend not in BACKENDS:
            raise ValueError(f"backend must be one of {BACKENDS}, got {self.backend!r}")
        self.sources = tuple(polytopes)
        arrays = [as_vertices(p, f"polytopes[{i}]") for i, p in enumerate(self.sources)]
        self.count = len(arrays)
        self.vertex_arrays = arrays
        self.vertices = np.concatenate(arrays) if arrays else np.zeros((0, 3))
        self.vertices_t = np.ascontiguousarray(self.vertices.T)  # (3, N), for the row products
        sizes = np.array([len(a) for a in arrays], dtype=np.int64)
        self.starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        self.finite = bool(np.all(np.isfinite(self.vertices)))
        ends = np.cumsum(sizes).tolist()
        self.vertex_blocks_t = [np.ascontiguousarray(self.vertices_t[:, end - size:end])
                                for end, size in zip(ends, sizes.tolist(), strict=True)]
        self.boxes_t = _boxes_t(arrays) if arrays and self.finite else np.zeros((6, self.count))
        # Reduced along the contiguous axis: 10x faster than over rows for 10^4 vertices.
        self.support = (
            np.ascontiguousarray(
                np.maximum.reduceat(DIRECTIONS @ self.vertices_t, self.starts, axis=1).T)
            if arrays and self.finite else np.zeros((self.count, len(DIRECTIONS))))
        # coal shapes are built on first use: pruning leaves most polytopes without one.
        self._coal_shapes: dict[int, object] = {}
        self._coal_results: dict[int, object] = {}  # by segment * count + polytope
        self._use_coal = self.backend == "coal" and self.finite
        #: How often a coal answer failed its check and the numpy GJK answered instead.
        self.uncertified = 0

    def __len__(self) -> int:
        return self.count

    def make_segment_pool(self, segment_count: int):
        """Per-segment scratch shapes for `distance` (coal backend), else None."""
        return _CoalSegments(segment_count) if self.backend == "coal" else None

    def distances(self, r_a, r_b) -> np.ndarray:
        """(m, P) exact distances of m segments [r_a, r_b] to every polytope (all pairs; the
        speed scaling itself computes only the pairs its bounds cannot settle)."""
        r_a, r_b = np.asarray(r_a, dtype=float), np.asarray(r_b, dtype=float)
        if r_a.ndim != 2 or r_a.shape[1] != 3 or r_b.shape != r_a.shape:
            raise ValueError(f"r_a, r_b must have shape (m, 3), got {r_a.shape}, {r_b.shape}")
        if not (self.finite and np.all(np.isfinite(r_a)) and np.all(np.isfinite(r_b))):
            raise ValueError("distances: non-finite input")
        pool = self.make_segment_pool(len(r_a))
        ends = np.stack([r_a, r_b], axis=1)
        return np.array([[self.distance(pool, i, j, ends[i]) for j in range(self.count)]
                         for i in range(len(r_a))]).reshape(len(r_a), self.count)

    def distance(self, pool, segment: int, polytope: int, ends: np.ndarray) -> float:
        """Exact distance between segment ``segment`` at ``ends`` ([r_a, r_b], (2, 3)) and
        one polytope.

        With coal, its answer is checked (`_certified_distance`); an answer that fails the
        check is replaced by the numpy GJK's."""
        vertices = self.vertex_arrays[polytope]
        shape = None
        if self._use_coal and pool is not None:
            shape = self._coal_shapes.get(polytope, False)
            if shape is False:
                shape = self._coal_shapes[polytope] = _coal_polytope(vertices)
        if shape is not None:
            key = segment * self.count + polytope
            result = self._coal_results.get(key)
            if result is None:
                result = self._coal_results[key] = _coal.DistanceResult()
            claim, normal = pool.claim(segment, ends, shape, result)
            certified = _certified_distance(claim, normal, ends, vertices)
            if certified is not None:
                return certified
            self.uncertified += 1
        return _gjk_distance_numpy(ends[0], ends[1], vertices)
