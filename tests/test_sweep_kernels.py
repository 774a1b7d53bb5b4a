"""The compiled sweep kernels: each step contains the exact set it bounds (paper Sec. IV-C)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from hrc_drake.human.geometry import (
    direction_mesh,
    ring_directions,
    ring_mesh_topology,
    rotate_about_axis,
    sphere_directions,
)
from hrc_drake.human.sweep import (
    _sampled_sweep,
    axis_columns,
    azimuth_grid,
    enclosing_excess,
    enclosing_vertex_set,
    exact_swept_support,
    ring_prediction,
)

TOLERANCE = 1e-9
PROBES = sphere_directions(3)


def supports(points, directions):
    return (points @ directions.T).max(axis=0)


def densely_rotated(points, axis, lower, upper, steps=2001):
    angles = np.linspace(lower, lower + min(upper - lower, 2 * np.pi), steps)
    return np.concatenate([rotate_about_axis(points, axis, angle) for angle in angles])


def exact_support(points, axis, lower, upper, directions):
    out = np.empty(len(directions))
    columns = axis_columns(directions, axis)
    exact_swept_support(points, len(points), axis, lower, upper, columns, out)
    return out


@settings(deadline=None, max_examples=60)
@given(
    seed=st.integers(0, 2**32 - 1),
    axis=st.sampled_from([0, 1, 2]),
    width=st.sampled_from([0.0, 1e-9, 0.2, 1.0, 2.5, 3.2, 6.0, 2 * np.pi, 9.0]),
)
def test_exact_swept_support_is_exact(seed, axis, width):
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(int(rng.integers(1, 12)), 3))
    lower = rng.uniform(-4, 4)
    directions = PROBES
    support = exact_support(points, axis, lower, lower + width, directions)
    dense = supports(densely_rotated(points, axis, lower, lower + width), directions)
    assert np.all(support >= dense - TOLERANCE)  # never below the swept set
    assert np.all(support <= dense + 1e-5)  # and no looser than the dense samples' gaps


@pytest.mark.parametrize("width", [0.0, 1e-15, 0.3, 1.0, 2.0, 3.5, 2 * np.pi, 9.0])
def test_sampled_sweep_contains_every_arc(width):
    rng = np.random.default_rng(1)
    points = rng.normal(size=(6, 3))
    out = np.empty((6 * 40, 3))
    capped = min(width, 2 * np.pi)
    sub_arcs = 0 if width == 0.0 else max(1, int(np.ceil(capped / np.radians(45) - 1e-12)))
    count = _sampled_sweep(points, 6, 1, -0.4, capped, sub_arcs, out)
    assert count == 6 * (sub_arcs + 2 if sub_arcs else 1)
    swept = out[:count]
    dense = densely_rotated(points, 1, -0.4, -0.4 + width, steps=301)
    assert np.all(supports(dense, PROBES) <= supports(swept, PROBES) + TOLERANCE)
    if width == 0.0:
        np.testing.assert_allclose(swept, rotate_about_axis(points, 1, -0.4), atol=1e-15)


@settings(deadline=None, max_examples=30)
@given(
    seed=st.integers(0, 2**32 - 1),
    shape=st.sampled_from(["cloud", "box", "flat", "segment", "point"]),
    subdivisions=st.sampled_from([0, 1, 2]),
)
def test_enclosing_vertices_contain_any_set(seed, shape, subdivisions):
    """Sublinearity: the hull of the planes' meeting points contains the set, whatever its shape."""
    rng = np.random.default_rng(seed)
    if shape == "cloud":
        points = rng.normal(size=(200, 3)) * rng.uniform(0.1, 2.0, 3)
    elif shape == "box":
        corners = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T
        rotation = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        points = (corners * rng.uniform(0.05, 1.0, 3)) @ rotation
    elif shape == "flat":
        points = np.column_stack([rng.normal(size=(30, 2)), np.full(30, 0.3)])
    elif shape == "segment":
        points = np.outer(rng.uniform(-1, 1, 10), rng.normal(size=3))
    else:
        points = rng.normal(size=(1, 3))
    points = points + rng.uniform(-3, 3, 3)
    mesh = direction_mesh(subdivisions)
    vertices = np.empty((len(mesh.triangles), 3))
    enclosing_vertex_set(supports(points, mesh.directions), mesh.triangles, mesh.inverses,
                         vertices)
    # Containment along many directions the mesh does not have.
    probe = rng.normal(size=(500, 3))
    assert np.all(supports(points, probe) <= supports(vertices, probe) + TOLERANCE)


def ring_run(points, radius, azimuths, elevations, turn=0.0, walk=0.0, sector=np.pi):
    triangles, _, neighbours = ring_mesh_topology(azimuths.size, elevations.size)
    points = np.asarray(points, dtype=float)[None]
    directions = np.empty((2 + azimuths.size * elevations.size, 3))
    support = np.empty((1, len(directions)))
    vertices = np.empty((1, len(triangles), 3))
    excess = np.empty(1)
    smallest = ring_prediction(points, np.array([points.shape[1]]), np.array([radius]),
                               azimuths, elevations, turn, walk, sector, triangles, neighbours,
                               directions, support, vertices, excess)
    return smallest, directions, support[0], vertices[0], excess[0]


def test_ring_vertices_of_a_box_aligned_with_the_grid_are_the_box():
    azimuths = np.radians(np.arange(0, 360, 10.0))
    elevations = np.radians([-60.0, -30.0, 0.0, 30.0, 60.0])
    box = np.array(np.meshgrid([-1, 1], [-0.5, 0.5], [-2, 2])).reshape(3, -1).T + [0.3, 0, 1]
    smallest, directions, _, vertices, excess = ring_run(box, 0.0, azimuths, elevations)
    np.testing.assert_allclose(directions, ring_directions(azimuths, elevations), atol=1e-15)
    assert smallest > 0.0 and abs(excess) <= 1e-9
    equations = ConvexHull(box).equations
    assert (vertices @ equations[:, :3].T + equations[:, 3]).max() <= 1e-9  # exact: the box
    # A grid whose triangles fold (an azimuth gap past pi) is reported.
    assert ring_run(box, 0.0, np.radians([0.0, 10.0, 200.0]), np.radians([0.0]))[0] <= 1e-9


@settings(deadline=None, max_examples=40)
@given(
    seed=st.integers(0, 2**32 - 1),
    turn=st.sampled_from([0.0, 0.3, 1.2, 2.9, np.pi, 5.0]),
    sector=st.sampled_from([0.0, 0.5, 2.0, np.pi]),
)
def test_ring_prediction_contains_the_turned_and_walked_set(seed, turn, sector):
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(int(rng.integers(1, 20)), 3)) * [0.4, 0.3, 0.8] + [0.5, 0, 1]
    radius, walk = rng.uniform(0, 0.2), rng.uniform(0, 1.0)
    azimuths = azimuth_grid(min(turn, np.pi), sector, 36)
    smallest, _, _, vertices, _ = ring_run(points, radius, azimuths,
                                           np.radians([-50.0, -15.0, 15.0, 50.0]), turn, walk,
                                           sector)
    assert smallest > 0.0
    ball = rng.normal(size=(64, 3))
    ball = radius * ball / np.linalg.norm(ball, axis=1, keepdims=True)
    body = (points[:, None, :] + ball[None]).reshape(-1, 3)
    equations = ConvexHull(vertices).equations
    for angle in np.linspace(-min(turn, np.pi), min(turn, np.pi), 25):
        heading = rotate_about_axis(body, 2, angle)
        for bearing in np.linspace(-min(sector, np.pi), min(sector, np.pi), 7):
            moved = heading + walk * np.array([np.cos(bearing), np.sin(bearing), 0.0])
            assert (moved @ equations[:, :3].T + equations[:, 3]).max() <= TOLERANCE


GRID = np.radians(np.arange(0, 360, 10.0)), np.radians([-50.0, -15.0, 15.0, 50.0])


def test_ring_grid_faces_close_a_round_polytope():
    _, _, _, vertices, _ = ring_run(np.zeros((1, 3)), 0.3, *GRID)  # a ball
    faces = ring_mesh_topology(GRID[0].size, GRID[1].size)[1]
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    volume = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0
    assert volume == pytest.approx(ConvexHull(vertices).volume, rel=1e-3)


def test_enclosing_excess_matches_its_definition():
    rng = np.random.default_rng(3)
    triangles, _, neighbours = ring_mesh_topology(GRID[0].size, GRID[1].size)
    directions = ring_directions(*GRID)
    vertices = rng.normal(size=(2, len(triangles), 3))
    support = rng.normal(size=(2, len(directions)))
    out = np.empty(2)
    enclosing_excess(vertices, support, directions, neighbours, out)
    heights = np.einsum("ltc,twc->ltw", vertices, directions[neighbours])
    np.testing.assert_allclose(out, (heights - support[:, neighbours]).max(axis=(1, 2)))
    # A ball has the mesh's combinatorics: no vertex beyond a neighbouring plane.
    assert ring_run(np.zeros((1, 3)), 0.3, *GRID)[4] <= 1e-9


@pytest.mark.parametrize("turn, sector", [(0.0, 0.0), (0.4, 1.0), (2.0, np.pi), (np.pi, 0.3)])
def test_azimuth_grid_holds_every_kink(turn, sector):
    grid = azimuth_grid(turn, sector, 144)
    assert grid.size >= 144 and np.all(np.diff(grid) > 0) and 0 <= grid[0] and grid[-1] < 2 * np.pi
    kinks = [k * np.pi / 2 for k in range(4)]
    if turn < np.pi:
        kinks += [k * np.pi / 2 + s * turn for k in range(4) for s in (-1, 1)]
    if sector < np.pi:
        kinks += [np.pi / 2 + sector, np.pi / 2 - sector]
    for kink in np.mod(kinks, 2 * np.pi):
        distance = np.abs(np.mod(grid - kink + np.pi, 2 * np.pi) - np.pi).min()
        assert distance <= 1e-6
    assert np.diff(np.append(grid, grid[0] + 2 * np.pi)).max() <= np.radians(10.0) + 1e-9
