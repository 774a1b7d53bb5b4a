"""The safety constraint rows of the paper, eq. (11)-(14), vectorised.

For a link segment [r_a, r_b] with end-point Jacobians J_a, J_b and an obstacle
point v, the requirement "the link can stop before it reaches v" becomes two
linear rows in the joint velocity (eq. 11):

    Ts (v - r_a)^T J_a qdot                          <= d
    Ts [(v - r_a)^T J_b - (r_b - r_a)^T J_a] qdot    <= d,
    d = max(0, dist(segment, obstacle) - clearance)^2   (m^2; the notes: d is squared)

The rows are linear in v, so for a convex polytope its vertices cover every
point of it (eq. 14). Point obstacles (one vertex) and static obstacles of the
cell go through the same code. ``qdot`` is the nominal path velocity.

With the velocity scaled by delta every row reads ``a delta <= d`` with
``a = Ts E qdot``. For one segment-polytope pair all rows share ``d``, so only the
largest coefficient of each row type can bind: `polytope_coefficients` keeps those
two (an exact reduction, paper-notes Sec. II-III); `coefficient_upper_bounds` bounds
them for every polytope at once from its bounding box, so that the vertices are only
visited for the polytopes whose rows may bind.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np


def endpoint_velocities(J_a: np.ndarray, J_b: np.ndarray,
                        qdot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Velocities (m, 3) of the segment end points for joint velocity ``qdot``."""
    return np.einsum("mkn,n->mk", J_a, qdot), np.einsum("mkn,n->mk", J_b, qdot)


def constraint_matrix(r_a: np.ndarray, r_b: np.ndarray, J_a: np.ndarray, J_b: np.ndarray,
                      vertices: np.ndarray) -> np.ndarray:
    """E of eq. (11) for every segment and vertex: (m, k, 2, n), without the Ts factor."""
    rel = vertices[None, :, :] - r_a[:, None, :]  # (m, k, 3)
    first = np.einsum("mkc,mcn->mkn", rel, J_a)
    second = np.einsum("mkc,mcn->mkn", rel, J_b) - np.einsum("mc,mcn->mn", r_b - r_a, J_a)[
        :, None, :]
    return np.stack([first, second], axis=2)


def vertex_coefficients(r_a: np.ndarray, r_b: np.ndarray, v_a: np.ndarray, v_b: np.ndarray,
                        vertices: np.ndarray, Ts: float) -> np.ndarray:
    """Row coefficients ``a = Ts E qdot`` for every segment and vertex: (2, m, k).

    Uses the end-point velocities (`endpoint_velocities`) so the cost is two (m, 3) x
    (3, k) products."""
    dot_a = np.einsum("mc,mc->m", r_a, v_a)
    first = v_a @ vertices.T - dot_a[:, None]
    second = (v_b @ vertices.T - (np.einsum("mc,mc->m", r_a, v_b)
                                  + np.einsum("mc,mc->m", r_b - r_a, v_a))[:, None])
    return Ts * np.stack([first, second])


@lru_cache(maxsize=16)
def offset_selection(m: int) -> np.ndarray:
    """The (2m, 4m^2) matrix that maps the flattened Gram matrix ``ends @ velocities.T`` of
    the stacked end points ``[r_a; r_b]`` and velocities ``[v_a; v_b]`` to the vertex-free
    parts of the rows: ``r_a . v_a`` (first type) and ``r_a . v_b + (r_b - r_a) . v_a``
    (second type), per segment. One product instead of six small array operations."""
    selection = np.zeros((2 * m, 2 * m, 2 * m))
    for i in range(m):
        selection[i, i, i] = 1.0
        selection[m + i, i, m + i] = 1.0
        selection[m + i, m + i, i] = 1.0
        selection[m + i, i, i] = -1.0
    selection = selection.reshape(2 * m, -1)
    selection.flags.writeable = False
    return selection


def row_offsets(ends: np.ndarray, velocities: np.ndarray) -> np.ndarray:
    """The vertex-free parts (2m,) of the rows of every segment (`offset_selection`), for
    ``ends = [r_a; r_b]`` and ``velocities = Ts [v_a; v_b]`` (each (2m, 3))."""
    return offset_selection(len(ends) // 2).dot(ends.dot(velocities.T).ravel())


def polytope_coefficients(velocities: np.ndarray, vertices_t: np.ndarray,
                          offsets: np.ndarray) -> np.ndarray:
    """The largest coefficient of each row type of every segment with one polytope: (2m,),
    the first type in 0..m-1, the second in m..2m-1. ``velocities`` (2m, 3) are
    ``Ts [v_a; v_b]`` (the rows' ``Ts`` folded in), ``vertices_t`` (3, k) the polytope's
    vertices, ``offsets`` from `row_offsets`. Same rows as `vertex_coefficients`, reduced
    before the offsets are subtracted (they do not depend on the vertex)."""
    return np.maximum.reduce(velocities.dot(vertices_t), axis=1) - offsets


def coefficient_upper_bounds(velocities: np.ndarray, boxes_t: np.ndarray,
                             offsets: np.ndarray) -> np.ndarray:
    """Upper bounds (2m, P) on `polytope_coefficients` for all P polytopes at once, from
    their bounding boxes ``boxes_t`` (6, P): centres over half-widths (rounding slack
    included, `PreparedObstacles.boxes_t`). Over a box, ``u . v`` peaks at
    ``u . centre + |u| . half``."""
    return np.concatenate((velocities, np.abs(velocities)), axis=1).dot(boxes_t) - offsets[
        :, None]


def right_hand_side(distance, clearance) -> np.ndarray:
    """d = max(0, distance - clearance)^2 (m^2)."""
    return np.square(np.maximum(0.0, np.asarray(distance) - np.asarray(clearance)))
