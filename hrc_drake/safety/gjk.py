"""Exact distance between a segment and the convex hull of points: GJK, compiled.

The distance between the segment ``[r_a, r_b]`` and ``conv(V)`` is the norm of
the point of the Minkowski difference ``D = conv(V) - [r_a, r_b]`` nearest the
origin (0 when they touch or overlap). GJK walks simplices of ``D``: each step
takes the support point of ``D`` against the current nearest point ``x`` and
replaces the simplex by the smallest face of (simplex + that point) holding the
new nearest point, found by enumerating the faces (exact, and robust on flat and
degenerate sets). ``x`` is a point of ``D``, so ``|x|`` bounds the distance from
above and ``x . w / |x|`` from below; the answer is returned when they meet, and
the lower bound (never above the truth) whenever rounding stalls the walk.

Compiled by numba: a query over a few hundred vertices takes microseconds and
needs no shape built per polytope.
"""

import numpy as np
from numba import njit

#: Below this distance (m) two sets are taken as touching.
TOUCH = 1e-12
MAX_ITERATIONS = 128
_WEIGHT_TOLERANCE = 1e-12


def _combinations() -> np.ndarray:
    """Every non-empty subset of 1-4 simplex points, by size then lexicographically (as
    itertools.combinations), padded with -1: (4, 15, 4), and their sizes (15,)."""
    from itertools import combinations

    table = np.full((4, 15, 4), -1, dtype=np.int64)
    for count in range(1, 5):
        subsets = [c for size in range(1, count + 1) for c in combinations(range(count), size)]
        for row, subset in enumerate(subsets):
            table[count - 1, row, : len(subset)] = subset
    return table


_SUBSETS = _combinations()


@njit(cache=True)
def _dot(u, v) -> float:
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


@njit(cache=True)
def _sub(u, v):
    return (u[0] - v[0], u[1] - v[1], u[2] - v[2])


@njit(cache=True)
def _cross(u, v):
    return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])


@njit(cache=True)
def _face_minimiser(p, subset, size):
    """The point of the affine hull of ``p[subset[:size]]`` (2-4 points, tuples) nearest the
    origin, and whether it lies in their convex hull (barycentric weights >= 0; False too
    when the points are affinely dependent: a smaller face then holds it)."""
    tol = _WEIGHT_TOLERANCE
    a = p[subset[0]]
    if size == 2:
        e = _sub(p[subset[1]], a)
        ee = _dot(e, e)
        if ee <= 0.0:
            return a, False
        t = -_dot(a, e) / ee
        found = -tol <= t <= 1.0 + tol
        return (a[0] + t * e[0], a[1] + t * e[1], a[2] + t * e[2]), found
    if size == 3:
        e1, e2 = _sub(p[subset[1]], a), _sub(p[subset[2]], a)
        g11, g12, g22 = _dot(e1, e1), _dot(e1, e2), _dot(e2, e2)
        det = g11 * g22 - g12 * g12
        if det <= 1e-14 * g11 * g22 or det <= 0.0:
            return a, False
        b1, b2 = -_dot(a, e1), -_dot(a, e2)
        m1 = (b1 * g22 - b2 * g12) / det
        m2 = (g11 * b2 - g12 * b1) / det
        found = m1 >= -tol and m2 >= -tol and m1 + m2 <= 1.0 + tol
        return (a[0] + m1 * e1[0] + m2 * e2[0], a[1] + m1 * e1[1] + m2 * e2[1],
                a[2] + m1 * e1[2] + m2 * e2[2]), found
    e1, e2, e3 = _sub(p[subset[1]], a), _sub(p[subset[2]], a), _sub(p[subset[3]], a)
    c23 = _cross(e2, e3)
    det = _dot(e1, c23)
    scale = (_dot(e1, e1) * _dot(e2, e2) * _dot(e3, e3)) ** 0.5
    if abs(det) <= 1e-12 * scale:
        return a, False
    minus_a = (-a[0], -a[1], -a[2])
    m1 = _dot(minus_a, c23) / det
    m2 = _dot(e1, _cross(minus_a, e3)) / det
    m3 = _dot(e1, _cross(e2, minus_a)) / det
    found = min(m1, m2, m3) >= -tol and m1 + m2 + m3 <= 1.0 + tol
    return (0.0, 0.0, 0.0), found  # the origin is inside the tetrahedron


@njit(cache=True)
def _closest_point_of_simplex(p, count):
    """The point of conv(p[:count]) (tuples) nearest the origin, and the smallest face
    holding it (as a row of the subset table)."""
    best_norm, best_row, best = np.inf, 0, p[0]
    previous_size = 1
    for row in range(2**count - 1):
        subset = _SUBSETS[count - 1, row]
        size = 0
        while size < 4 and subset[size] >= 0:
            size += 1
        if size > previous_size and best_norm <= TOUCH**2:
            break  # a face of the previous size already touches the origin
        previous_size = size
        if size == 1:
            candidate, found = p[subset[0]], True
        else:
            candidate, found = _face_minimiser(p, subset, size)
        if not found:
            continue
        norm = _dot(candidate, candidate)
        if norm < best_norm:
            best_norm, best_row, best = norm, row, candidate
    return best, best_row


@njit(cache=True)
def segment_hull_separation(r_a, r_b, vertices):
    """Distance (m) between the segment [r_a, r_b] and conv(vertices) ((k, 3), k >= 1), and
    the direction (3,) it was found along: the last GJK point ``x`` of ``conv(V) - S``.

    For every unit ``n = -x / |x|``, ``min over S of n . s - max over V of n . v`` is at
    least the returned distance, so ``n`` separates the sets (the separating-plane rows
    take any such ``n``). The direction is zero when the sets touch or overlap."""
    a = (r_a[0], r_a[1], r_a[2])
    b = (r_b[0], r_b[1], r_b[2])
    x = (vertices[0, 0] - a[0], vertices[0, 1] - a[1], vertices[0, 2] - a[2])
    zero = (0.0, 0.0, 0.0)
    p = [x, zero, zero, zero]  # the simplex: a point of D, so the norm falls at every step
    count = 1
    previous = np.inf
    lower = 0.0
    for _ in range(MAX_ITERATIONS):
        xx = _dot(x, x)
        if xx <= TOUCH**2:
            return 0.0, np.zeros(3)
        # The support point of D minimising x . w: the vertex lowest along x minus the
        # segment end highest along it.
        lowest, row = np.inf, 0
        for k in range(vertices.shape[0]):
            value = vertices[k, 0] * x[0] + vertices[k, 1] * x[1] + vertices[k, 2] * x[2]
            if value < lowest:
                lowest, row = value, k
        end = a if _dot(a, x) >= _dot(b, x) else b
        w = (vertices[row, 0] - end[0], vertices[row, 1] - end[1], vertices[row, 2] - end[2])
        lower = _dot(x, w)  # x . w / |x| is a lower bound on the distance
        if xx - lower <= 1e-15 * xx:  # converged: |x| and the lower bound agree
            return xx**0.5, np.array([x[0], x[1], x[2]])
        seen = xx >= previous  # stalled (rounding): the bound is safe
        for k in range(count):
            if p[k][0] == w[0] and p[k][1] == w[1] and p[k][2] == w[2]:
                seen = True
        if seen:
            return max(0.0, lower) / xx**0.5, np.array([x[0], x[1], x[2]])
        previous = xx
        p[count] = w
        x, face = _closest_point_of_simplex(p, count + 1)
        subset = _SUBSETS[count, face]
        kept = [p[subset[k]] for k in range(4) if subset[k] >= 0]
        count = len(kept)
        for k in range(count):
            p[k] = kept[k]
    return max(0.0, lower) / _dot(x, x) ** 0.5, np.array([x[0], x[1], x[2]])


@njit(cache=True)
def segment_hull_distance(r_a, r_b, vertices) -> float:
    """Distance (m) between the segment [r_a, r_b] and conv(vertices) ((k, 3), k >= 1)."""
    return segment_hull_separation(r_a, r_b, vertices)[0]
