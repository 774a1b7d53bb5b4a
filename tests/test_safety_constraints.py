"""The rows of eq. (11)-(14): vectorised forms against the paper's formulas."""

import numpy as np
import pytest

from hrc_drake.safety.constraints import (
    coefficient_upper_bounds,
    constraint_matrix,
    endpoint_velocities,
    offset_selection,
    polytope_coefficients,
    right_hand_side,
    row_offsets,
    vertex_coefficients,
)


def random_link(seed, m=3, n=6):
    rng = np.random.default_rng(seed)
    r_a = rng.normal(size=(m, 3))
    edge = rng.normal(size=(m, 3)) * 0.3
    J_a = rng.normal(size=(m, 3, n))
    J_b = J_a + np.cross(rng.normal(size=(m, 3, n)), edge[:, :, None], axis=1)  # rigid
    return r_a, r_a + edge, J_a, J_b, rng.normal(size=n), rng.normal(size=(9, 3))


@pytest.mark.parametrize("seed", range(5))
def test_rows_match_eq_11(seed):
    r_a, r_b, J_a, J_b, qdot, vertices = random_link(seed)
    E = constraint_matrix(r_a, r_b, J_a, J_b, vertices)  # (m, k, 2, n)
    for i in range(len(r_a)):
        for k, v in enumerate(vertices):
            np.testing.assert_allclose(E[i, k, 0], (v - r_a[i]) @ J_a[i])
            np.testing.assert_allclose(E[i, k, 1],
                                       (v - r_a[i]) @ J_b[i] - (r_b[i] - r_a[i]) @ J_a[i])
    v_a, v_b = endpoint_velocities(J_a, J_b, qdot)
    rows = vertex_coefficients(r_a, r_b, v_a, v_b, vertices, 0.5)  # (2, m, k)
    np.testing.assert_allclose(rows, 0.5 * np.moveaxis(E @ qdot, 2, 0), atol=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_second_row_is_the_approach_of_end_b_for_a_rigid_link(seed):
    """(r - r_a).v_b - (r_b - r_a).v_a = (r - r_b).v_b when (v_b - v_a) is orthogonal to the
    link: the s^2 term eq. (4) drops is 0."""
    r_a, r_b, J_a, J_b, qdot, vertices = random_link(seed)
    v_a, v_b = endpoint_velocities(J_a, J_b, qdot)
    np.testing.assert_allclose(np.einsum("mc,mc->m", v_b - v_a, r_b - r_a), 0.0, atol=1e-12)
    rows = vertex_coefficients(r_a, r_b, v_a, v_b, vertices, 1.0)
    expected = np.einsum("mkc,mc->mk", vertices[None] - r_b[:, None], v_b)
    np.testing.assert_allclose(rows[1], expected, atol=1e-12)


def test_pair_reduction_keeps_the_largest_row_of_each_type():
    r_a, r_b, J_a, J_b, qdot, vertices = random_link(0)
    v_a, v_b = endpoint_velocities(J_a, J_b, qdot)
    ends, velocities = np.concatenate([r_a, r_b]), 0.5 * np.concatenate([v_a, v_b])
    offsets = row_offsets(ends, velocities)
    full = vertex_coefficients(r_a, r_b, v_a, v_b, vertices, 0.5)
    for begin, end in ((0, 2), (2, 7), (7, 9)):  # polytopes of 2, 5 and 2 vertices
        reduced = polytope_coefficients(velocities, vertices[begin:end].T, offsets)
        np.testing.assert_allclose(reduced.reshape(2, -1), full[:, :, begin:end].max(axis=2),
                                   atol=1e-12)


def test_box_bounds_are_upper_bounds_and_tight_for_a_point():
    from hrc_drake.safety import PreparedObstacles

    rng = np.random.default_rng(3)
    for _ in range(20):
        r_a, r_b, J_a, J_b, qdot, _ = random_link(int(rng.integers(1000)))
        polytopes = [rng.normal(size=(int(rng.integers(1, 12)), 3)) * 0.3 + rng.normal(size=3)
                     for _ in range(4)]
        prepared = PreparedObstacles(polytopes)
        v_a, v_b = endpoint_velocities(J_a, J_b, qdot)
        ends, velocities = np.concatenate([r_a, r_b]), 0.5 * np.concatenate([v_a, v_b])
        offsets = row_offsets(ends, velocities)
        upper = coefficient_upper_bounds(velocities, prepared.boxes_t, offsets)
        for j, block in enumerate(prepared.vertex_blocks_t):
            exact = polytope_coefficients(velocities, block, offsets)
            assert np.all(upper[:, j] >= exact)
            if block.shape[1] == 1:  # a point: its box is the point, up to the slack
                np.testing.assert_allclose(upper[:, j], exact, rtol=0, atol=1e-9)


@pytest.mark.parametrize("m", [1, 2, 5])
def test_offset_selection_gives_the_vertex_free_parts_of_the_rows(m):
    rng = np.random.default_rng(m)
    r_a, r_b, v_a, v_b = rng.normal(size=(4, m, 3))
    ends, velocities = np.concatenate([r_a, r_b]), np.concatenate([v_a, v_b])
    offsets = offset_selection(m) @ (ends @ velocities.T).ravel()
    np.testing.assert_allclose(offsets[:m], np.sum(r_a * v_a, axis=1), atol=1e-12)
    np.testing.assert_allclose(offsets[m:], np.sum(r_a * v_b + (r_b - r_a) * v_a, axis=1),
                               atol=1e-12)
    assert not offset_selection(m).flags.writeable


def test_right_hand_side_is_squared_free_distance():
    np.testing.assert_allclose(right_hand_side([0.5, 0.1, 0.0], 0.2), [0.09, 0.0, 0.0])
