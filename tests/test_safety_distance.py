"""Exactness of the segment-polytope distance (our compiled GJK) against an independent
reference: the nearest point of the Minkowski difference found by enumerating all of its
faces of up to four points (Caratheodory)."""

from itertools import combinations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import hrc_drake.safety.distance as distance_module
from hrc_drake.human.polytope import Polytope
from hrc_drake.safety import PreparedObstacles, segment_polytope_distance
from hrc_drake.safety.gjk import segment_hull_distance

EXACT = 1e-9


def reference_distance(r_a, r_b, vertices) -> float:
    """Norm of the point of conv(V - {r_a, r_b}) nearest the origin, by brute force."""
    points = np.unique(np.concatenate([vertices - r_a, vertices - r_b]), axis=0)
    best = min(float(np.linalg.norm(p)) for p in points)
    for size in (2, 3, 4):
        for subset in combinations(points, size):
            base, edges = subset[0], np.array([p - subset[0] for p in subset[1:]]).T
            mu = np.linalg.lstsq(edges, -base, rcond=None)[0]
            if np.all(mu >= -1e-12) and mu.sum() <= 1.0 + 1e-12:
                best = min(best, float(np.linalg.norm(base + edges @ mu)))
    return best


def random_case(seed: int, shape: str):
    rng = np.random.default_rng(seed)
    count = {"point": 1, "segment": 3, "flat": 6, "solid": 7}[shape]
    vertices = rng.normal(size=(count, 3)) * rng.uniform(0.05, 0.5)
    if shape == "segment":
        vertices = np.outer(rng.uniform(-1, 1, size=count), rng.normal(size=3)) * 0.3
    elif shape == "flat":
        vertices[:, 2] = 0.1
    vertices += rng.normal(size=3) * 0.2
    r_a = rng.normal(size=3) * 0.4
    r_b = r_a + (rng.normal(size=3) * 0.4 if rng.uniform() > 0.2 else 0.0)
    return r_a, r_b, vertices


@settings(deadline=None, max_examples=60)
@given(seed=st.integers(0, 2**32 - 1),
       shape=st.sampled_from(["point", "segment", "flat", "solid"]))
def test_matches_the_reference(seed, shape):
    r_a, r_b, vertices = random_case(seed, shape)
    expected = reference_distance(r_a, r_b, vertices)
    assert segment_polytope_distance(r_a, r_b, vertices) == pytest.approx(expected, abs=EXACT)


UNIT_CUBE = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)


@pytest.mark.parametrize("extra", [0, 300])
@pytest.mark.parametrize(
    "r_a, r_b, expected",
    [
        ([1.3, 0.2, 0.5], [1.3, 0.8, 0.5], 0.3),  # parallel to a face
        ([1.0, 0.2, 0.5], [2.0, 0.2, 0.5], 0.0),  # touching a face with an end point
        ([1.5, -0.5, 0.5], [-0.5, 1.5, 0.5], 0.0),  # through the cube
        ([0.2, 0.3, 0.4], [0.6, 0.7, 0.8], 0.0),  # inside
        ([1.0, 1.0, 1.0], [1.0, 1.0, 1.0], 0.0),  # a point on a corner
        ([2.0, 2.0, 2.0], [2.0, 2.0, 2.0], np.sqrt(3.0)),  # a point off a corner
        ([2.0, -1.0, 0.5], [-1.0, 2.0, 0.5], 0.0),  # crosses an edge
        ([2.0, -1.0, 1.5], [-1.0, 2.0, 1.5], 0.5),  # passes over an edge
    ],
)
def test_known_distances_to_a_cube(extra, r_a, r_b, expected):
    """The unit cube, alone or with ``extra`` points inside it and on its faces (the same
    hull, many vertices: GJK's support search sees all of them)."""
    rng = np.random.default_rng(extra)
    inside = rng.uniform(0, 1, size=(extra, 3))
    inside[: extra // 2, rng.integers(0, 3)] = rng.integers(0, 2)  # half on one face
    vertices = np.concatenate([inside, UNIT_CUBE])
    assert segment_polytope_distance(r_a, r_b, vertices) == pytest.approx(expected, abs=EXACT)


def test_point_obstacle_and_zero_length_segment():
    assert segment_polytope_distance([0, 0, 0], [0, 0, 2], [[1.0, 0.0, 1.0]]) == \
        pytest.approx(1.0, abs=EXACT)
    assert segment_polytope_distance([0, 0, 0], [0, 0, 0], np.array([3.0, 4.0, 0.0])) == \
        pytest.approx(5.0, abs=EXACT)


@pytest.mark.parametrize(
    "r_a, r_b, vertices, message",
    [
        ([0, 0], [0, 0, 1], UNIT_CUBE, "r_a"),
        ([0, 0, 0], [0, 0, 1], np.zeros((0, 3)), "vertices"),
        ([0, 0, 0], [0, 0, 1], np.zeros((4, 2)), "vertices"),
        ([0, 0, np.nan], [0, 0, 1], UNIT_CUBE, "non-finite"),
        ([0, 0, 0], [0, 0, 1], np.full((8, 3), np.inf), "non-finite"),
    ],
)
def test_bad_input_is_refused(r_a, r_b, vertices, message):
    with pytest.raises(ValueError, match=message):
        segment_polytope_distance(r_a, r_b, vertices)


def test_prepared_obstacles_stack_and_bound():
    prepared = PreparedObstacles([UNIT_CUBE, Polytope("p", np.array([[5.0, 0, 0]]))])
    assert len(prepared) == 2 and prepared.finite
    np.testing.assert_array_equal(prepared.starts, [0, 8])
    # The support along each fixed direction bounds every vertex of its polytope.
    assert np.all(UNIT_CUBE @ distance_module.DIRECTIONS.T <= prepared.support[0] + 1e-15)
    assert not PreparedObstacles([[[0.0, np.nan, 0.0]]]).finite


def sphere_points(count, seed, centre):
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(count, 3))
    return centre + 0.3 * points / np.linalg.norm(points, axis=1, keepdims=True)


def test_a_round_hull_of_many_vertices_needs_several_iterations():
    """GJK on 8 and on 200 points of a sphere: the answers match the reference (8) and
    never exceed the distance to any vertex nor fall below the distance to the sphere."""
    rng = np.random.default_rng(4)
    few = sphere_points(8, 3, np.zeros(3))
    many = sphere_points(200, 5, np.zeros(3))
    for _ in range(5):
        r_a, r_b = rng.normal(size=3) * 0.5, rng.normal(size=3) * 0.5
        assert segment_hull_distance(r_a, r_b, few) == pytest.approx(
            reference_distance(r_a, r_b, few), abs=EXACT)
        a, b = r_a + [1.5, 0, 0], r_b + [1.5, 0, 0]
        distance = segment_hull_distance(a, b, many)
        t = np.linspace(0, 1, 2001)[:, None]
        segment = a + t * (b - a)
        to_sphere = np.linalg.norm(segment, axis=1).min() - 0.3
        nearest_vertex = np.linalg.norm(segment[:, None] - many[None], axis=2).min()
        assert to_sphere - 1e-3 <= distance <= nearest_vertex + EXACT


def test_all_pair_distances():
    rng = np.random.default_rng(9)
    polytopes = [rng.normal(size=(6, 3)) * 0.2 + rng.normal(size=3) for _ in range(3)]
    r_a, r_b = rng.normal(size=(2, 3)), rng.normal(size=(2, 3))
    table = PreparedObstacles(polytopes).distances(r_a, r_b)
    assert table.shape == (2, 3)
    for i in range(2):
        for j in range(3):
            assert table[i, j] == pytest.approx(
                reference_distance(r_a[i], r_b[i], polytopes[j]), abs=EXACT)
    assert PreparedObstacles([]).distances(r_a, r_b).shape == (2, 0)
    with pytest.raises(ValueError, match="non-finite"):
        PreparedObstacles(polytopes).distances(r_a * np.nan, r_b)
