"""Exact distance between a robot link segment and a convex polytope.

The distance between the segment ``[r_a, r_b]`` and the convex hull of a vertex
set ``V`` is the norm of the point of the Minkowski difference
``conv(V) - [r_a, r_b]`` nearest to the origin (0 when they touch or overlap).
Our own GJK computes it (:mod:`hrc_drake.safety.gjk`, compiled): exact, robust
on flat and degenerate sets, about 10 us a query over a few hundred vertices,
and nothing to build per polytope (coal's GJK, used before, needed a convex
hull per polytope for its vertex graph: 2 ms each, per occupancy update).

`PreparedObstacles` stacks the polytopes of one occupancy update once (they
change at the sensor rate, ~30 Hz, while the control step runs at 250-1000 Hz):
vertices, bounding boxes and outer k-DOPs for the cheap bounds.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hrc_drake.safety.gjk import segment_hull_distance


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


def segment_polytope_distance(r_a, r_b, vertices) -> float:
    """Euclidean distance (m) between the segment [r_a, r_b] and the convex hull of
    ``vertices`` ((k, 3) array, or an object with ``.vertices``); 0 when they touch or
    overlap. ``r_a == r_b`` is a point."""
    r_a = _check_point(r_a, "r_a")
    r_b = _check_point(r_b, "r_b")
    points = as_vertices(vertices, "vertices")
    if not (np.all(np.isfinite(points)) and np.all(np.isfinite(r_a))
            and np.all(np.isfinite(r_b))):
        raise ValueError("segment_polytope_distance: non-finite input")
    return float(segment_hull_distance(r_a, r_b, points))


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

    def __init__(self, polytopes: Sequence = ()):
        self.sources = tuple(polytopes)
        arrays = [np.ascontiguousarray(as_vertices(p, f"polytopes[{i}]"))
                  for i, p in enumerate(self.sources)]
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

    def __len__(self) -> int:
        return self.count

    def distances(self, r_a, r_b) -> np.ndarray:
        """(m, P) exact distances of m segments [r_a, r_b] to every polytope (all pairs; the
        speed scaling itself computes only the pairs its bounds cannot settle)."""
        r_a, r_b = np.asarray(r_a, dtype=float), np.asarray(r_b, dtype=float)
        if r_a.ndim != 2 or r_a.shape[1] != 3 or r_b.shape != r_a.shape:
            raise ValueError(f"r_a, r_b must have shape (m, 3), got {r_a.shape}, {r_b.shape}")
        if not (self.finite and np.all(np.isfinite(r_a)) and np.all(np.isfinite(r_b))):
            raise ValueError("distances: non-finite input")
        ends = np.stack([r_a, r_b], axis=1)
        return np.array([[self.distance(ends[i], j) for j in range(self.count)]
                         for i in range(len(r_a))]).reshape(len(r_a), self.count)

    def distance(self, ends: np.ndarray, polytope: int) -> float:
        """Exact distance between the segment ``ends`` ([r_a, r_b], (2, 3)) and one polytope."""
        return segment_hull_distance(ends[0], ends[1], self.vertex_arrays[polytope])
