"""The compiled sweep kernels: each step contains the exact set it bounds (paper Sec. IV-C)."""

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull, HalfspaceIntersection

from hrc_drake.human import HumanModel
from hrc_drake.human.geometry import (
    direction_mesh,
    ring_directions,
    ring_mesh_adjacency,
    ring_mesh_topology,
    rotate_about_axis,
    sphere_directions,
    triangle_adjacency,
)
from hrc_drake.human.limits import HumanLimits, reachable_intervals
from hrc_drake.human.reach import arc_displacement
from hrc_drake.human.sweep import (
    _prism,
    _sampled_sweep,
    axis_columns,
    distinct_vertices,
    enclosing_excess,
    enclosing_vertex_set,
    exact_swept_support,
    fitted_faces,
    fitted_vertices,
    reachable_intervals_batch,
    ring_output,
    sweep_chain,
    swept_distance,
    walk_support,
)

# Rounding of supports of points a few metres out (measured up to 3e-9 m over 6000 random
# sets and meshes): 10 nm is far below any distance that matters and far above rounding.
TOLERANCE = 1e-8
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


@settings(deadline=None, max_examples=60)
@given(
    seed=st.integers(0, 2**32 - 1),
    axis=st.sampled_from([0, 1, 2]),
    width=st.sampled_from([0.0, 0.2, 1.0, 2.5, 3.2, 2 * np.pi, 9.0]),
    moved=st.booleans(),
)
def test_swept_distance_is_the_farthest_turned_and_moved_point(seed, axis, width, moved):
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(int(rng.integers(1, 12)), 3))
    offset = rng.normal(size=3) if moved else np.zeros(3)
    lower = rng.uniform(-4, 4)
    distance = swept_distance(points, len(points), axis, lower, lower + width, offset)
    dense = np.linalg.norm(densely_rotated(points, axis, lower, lower + width) + offset,
                           axis=1).max()
    assert dense - TOLERANCE <= distance <= dense + 1e-5  # never short, and exact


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


def random_set(rng, shape):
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
    return points + rng.uniform(-3, 3, 3)


@settings(deadline=None, max_examples=30)
@given(
    seed=st.integers(0, 2**32 - 1),
    shape=st.sampled_from(["cloud", "box", "flat", "segment", "point"]),
    normals=st.sampled_from([12, 42, 100, 162]),
)
def test_enclosing_vertices_contain_any_set(seed, shape, normals):
    """Sublinearity: the hull of the planes' meeting points contains the set, whatever its shape."""
    rng = np.random.default_rng(seed)
    points = random_set(rng, shape)
    mesh = direction_mesh(normals)
    vertices = np.empty((len(mesh.triangles), 3))
    enclosing_vertex_set(supports(points, mesh.directions), mesh.triangles, mesh.inverses,
                         vertices)
    # Containment along many directions the mesh does not have.
    probe = rng.normal(size=(500, 3))
    assert np.all(supports(points, probe) <= supports(vertices, probe) + TOLERANCE)


GRID = np.radians(np.arange(0, 360, 15.0)), np.radians([-50.0, -15.0, 15.0, 50.0])


def ring_run(points, radius, azimuths, elevations, turn=0.0, walk=0.0, sector=np.pi,
             coupled=False, fit_above=np.inf, turn_cell=0.785, walk_caps=None):
    """:func:`ring_output` for one set (no torso joint, no reach ball): vertices and faces."""
    triangles, mesh_faces, neighbours = ring_mesh_topology(azimuths.size, elevations.size)
    across, edges = ring_mesh_adjacency(azimuths.size, elevations.size)
    directions = ring_directions(azimuths, elevations)
    points = np.asarray(points, dtype=float)[None]
    size = len(triangles)
    vertices = np.empty((1, size, 3))
    faces = np.empty((1, 2 * size, 3), dtype=np.int64)
    counts, drawn = np.empty(1, dtype=np.int64), np.empty(1, dtype=np.int64)
    zero = np.zeros(1)
    walk_caps = np.full(azimuths.size, np.inf) if walk_caps is None else walk_caps
    ring_output(points, np.array([points.shape[1]]), np.array([radius]), np.zeros(1, bool), 1,
                zero, zero, np.zeros((1, 3)), np.zeros((1, 3)), np.full(1, np.inf), azimuths,
                elevations, directions, turn, walk, sector, coupled, turn_cell, walk_caps,
                triangles,
                np.linalg.inv(directions[triangles]), mesh_faces, neighbours, across, edges,
                fit_above, np.zeros(1, bool), np.empty((1, size, 3), np.int64),
                np.empty((1, size, 3), np.int64), np.empty((1, size, 3), np.int64),
                np.empty((1, size), bool), vertices, faces, counts, drawn)
    face_rows = mesh_faces if drawn[0] < 0 else faces[0, : drawn[0]]
    return vertices[0, : counts[0]], face_rows


def test_ring_vertices_of_a_box_aligned_with_the_grid_are_the_box():
    box = np.array(np.meshgrid([-1, 1], [-0.5, 0.5], [-2, 2])).reshape(3, -1).T + [0.3, 0, 1]
    vertices, _ = ring_run(box, 0.0, np.radians(np.arange(0, 360, 10.0)),
                           np.radians([-60.0, -30.0, 0.0, 30.0, 60.0]))
    equations = ConvexHull(box).equations
    assert (vertices @ equations[:, :3].T + equations[:, 3]).max() <= 1e-9  # exact: the box


def unicycle_motion(rng, turn, radius, pieces=4):
    """A random admissible unicycle motion in the heading frame (omega_max = 1, v_max = r / T).

    Piecewise-constant turn rate in [-1, 1] and speed in [0, radius / turn] over turned
    angle budget ``turn`` (time T = turn): returns its position and final heading.
    """
    splits = np.sort(rng.uniform(0.0, turn, pieces - 1))
    durations = np.diff(np.concatenate([[0.0], splits, [turn]]))
    kind = rng.integers(3)
    x = y = heading = 0.0
    for index, duration in enumerate(durations):
        if kind == 0:  # bang-bang
            rate, speed = rng.choice([-1.0, 1.0]), rng.choice([0.0, 1.0]) * radius / turn
        elif kind == 1:  # turn, then go
            rate = rng.choice([-1.0, 1.0]) if index < pieces // 2 else 0.0
            speed = 0.0 if index < pieces // 2 else radius / turn
        else:
            rate, speed = rng.uniform(-1, 1), rng.uniform(0, 1) * radius / turn
        dx, dy = arc_displacement(np.array([heading]), np.array([speed]), np.array([rate]),
                                  np.array([duration]))
        x, y, heading = x + dx[0], y + dy[0], heading + rate * duration
    return np.array([x, y]), heading


@settings(deadline=None, max_examples=40)
@given(seed=st.integers(0, 2**32 - 1), turn=st.sampled_from([1e-3, 0.3, 1.2, 2.9, 4.5]))
def test_walk_support_bounds_every_unicycle_motion_with_its_final_heading(seed, turn):
    rng = np.random.default_rng(seed)
    radius = rng.uniform(0.1, 1.5)
    low = rng.uniform(-turn, turn)
    high = min(turn, low + rng.uniform(0.0, 1.0))
    for _ in range(200):
        position, heading = unicycle_motion(rng, turn, radius)
        if not low <= heading <= high:
            continue
        for azimuth in np.linspace(-np.pi, np.pi, 13):
            along = position @ [np.cos(azimuth), np.sin(azimuth)]
            assert along <= walk_support(low, high, azimuth, turn, radius) + 1e-9


def brute_walk(low, high, azimuth, turn, radius, steps=2000):
    """The integral of walk_support's docstring, by sampling each window densely."""
    s = (np.arange(steps) + 0.5) * turn / steps
    window_low = np.maximum(-s, low - (turn - s))
    window_high = np.minimum(s, high + (turn - s))
    best = [max(0.0, np.cos(np.linspace(a, b, 721) - azimuth).max())
            for a, b in zip(window_low, window_high, strict=True)]
    return radius / turn * np.sum(best) * turn / steps


@pytest.mark.parametrize("low, high, azimuth, turn", [
    (0.0, 0.0, 0.3, 1.0), (-1.0, 1.0, 2.5, 1.0), (-2.4, -2.0, 1.0, 2.4), (0.5, 2.0, -2.9, 2.4),
    (-4.0, -3.5, 0.2, 4.5), (1.0, 4.5, 3.1, 4.5), (-0.1, 0.1, -1.6, 0.2),
])
def test_walk_support_is_the_exact_integral(low, high, azimuth, turn):
    exact = walk_support(low, high, azimuth, turn, 0.96)
    assert exact == pytest.approx(brute_walk(low, high, azimuth, turn, 0.96), abs=2e-3)
    # Never above the sector's support, reached with the whole range of final headings.
    distance = abs(np.mod(azimuth + np.pi, 2 * np.pi) - np.pi) - min(turn, np.pi)
    sector = 0.96 if distance <= 0 else 0.96 * max(np.cos(min(distance, np.pi)), 0.0)
    assert exact <= sector + 1e-9
    # With every final heading allowed it is at least what turning first, then walking, reaches
    # (the sector of the docstring is an outer bound: a turn takes time).
    whole = walk_support(-turn, turn, azimuth, turn, 0.96)
    bearing = abs(np.mod(azimuth + np.pi, 2 * np.pi) - np.pi)
    assert whole >= 0.96 * max(np.cos(bearing), 0.0) - 1e-12
    if bearing <= turn:
        assert whole >= 0.96 * (1.0 - bearing / turn) - 1e-12


@settings(deadline=None, max_examples=30)
@given(
    seed=st.integers(0, 2**32 - 1),
    turn=st.sampled_from([0.0, 0.3, 1.2, 2.9, np.pi, 5.0]),
    coupled=st.booleans(),
    fit_above=st.sampled_from([np.inf, 0.0]),
)
def test_ring_output_contains_the_turned_and_walked_set(seed, turn, coupled, fit_above):
    """Every body pose a unicycle reaches (coupled) or the disk of walks (not) lies inside."""
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(int(rng.integers(1, 20)), 3)) * [0.4, 0.3, 0.8] + [0.5, 0, 1]
    radius, walk = rng.uniform(0, 0.2), rng.uniform(0, 1.0)
    vertices, _ = ring_run(points, radius, *GRID, turn, walk, np.pi, coupled, fit_above)
    ball = rng.normal(size=(64, 3))
    ball = radius * ball / np.linalg.norm(ball, axis=1, keepdims=True)
    body = (points[:, None, :] + ball[None]).reshape(-1, 3)
    equations = ConvexHull(vertices).equations
    for _ in range(60):
        if coupled and turn > 0.0:
            position, heading = unicycle_motion(rng, turn, walk)
        else:
            heading = rng.uniform(-turn, turn)
            position = walk * np.sqrt(rng.uniform()) * np.array(
                [np.cos(b := rng.uniform(-np.pi, np.pi)), np.sin(b)])
        moved = rotate_about_axis(body, 2, heading) + [*position, 0.0]
        assert (moved @ equations[:, :3].T + equations[:, 3]).max() <= TOLERANCE


def test_ring_grid_faces_close_a_round_polytope():
    vertices, faces = ring_run(np.zeros((1, 3)), 0.3, *GRID)  # a ball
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


def fit(directions, support, triangles):
    across, edges = triangle_adjacency(triangles)
    size = len(triangles)
    tris, adj, edg = triangles.copy(), across.copy(), edges.copy()
    alive = np.ones(size, dtype=bool)
    vertices, out = np.empty((size, 3)), np.empty((size, 3))
    rows = np.empty(size, dtype=np.int64)
    fitted_vertices(directions, support, tris, adj, edg, alive, vertices)
    count = distinct_vertices(tris, adj, alive, vertices, out, rows)
    faces = fitted_faces(tris, adj, alive, rows, len(directions))
    return out[:count], faces, (tris, adj, edg, alive)


@settings(deadline=None, max_examples=40)
@given(
    seed=st.integers(0, 2**32 - 1),
    shape=st.sampled_from(["cloud", "box", "flat", "segment", "point"]),
    mesh=st.sampled_from(["ring", 42, 100, 162]),
)
@example(seed=8786, shape="box", mesh=100)  # its drawn faces' volume 1.2e-4 short of the hull's
def test_fitted_vertices_contain_any_set_and_are_the_fixed_normal_polytope(seed, shape, mesh):
    rng = np.random.default_rng(seed)
    points = random_set(rng, shape)
    if mesh == "ring":
        directions, triangles = ring_directions(*GRID), ring_mesh_topology(*map(len, GRID))[0]
    else:
        directions, triangles = direction_mesh(mesh).directions, direction_mesh(mesh).triangles
    support = supports(points, directions)
    vertices, faces, state = fit(directions, support, np.array(triangles))
    probe = rng.normal(size=(500, 3))
    assert np.all(supports(points, probe) <= supports(vertices, probe) + TOLERANCE)
    assert len(faces) == 0 or (faces.min() >= 0 and faces.max() < len(vertices))
    if shape in ("cloud", "box"):  # full-dimensional: compare with qhull's exact polytope
        exact = HalfspaceIntersection(np.column_stack([directions, -support - 1e-9]),
                                      points.mean(axis=0)).intersections
        # Exact unless a flip the triple-product floor forbids is left (then a few mm out).
        gap = supports(vertices, probe) - supports(exact, probe)
        assert gap.max() <= 0.01 * np.abs(points).max() and gap.mean() <= 1e-3
        a, b, c = (vertices[faces[:, k]] for k in range(3))
        volume = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0
        # The faces are for drawing; a left flip leaves them off convex, by up to 1.2e-4 of
        # the volume in the draws seen (seed 8786: a box, the 100-direction mesh).
        assert volume == pytest.approx(ConvexHull(vertices).volume, rel=1e-3)
    # Warm: from this triangulation, another set's supports still give a polytope around it.
    other = random_set(rng, "cloud")
    tris, adj, edg, alive = state
    warm = np.empty((len(triangles), 3))
    fitted_vertices(directions, supports(other, directions), tris, adj, edg, alive, warm)
    assert np.all(supports(other, probe) <= supports(warm[alive], probe) + TOLERANCE)


@settings(deadline=None, max_examples=40)
@given(seed=st.integers(0, 2**32 - 1), outside=st.booleans(),
       arm_limits=st.sampled_from(["recorded", "paper"]))
def test_reachable_intervals_batch_is_the_model_s(seed, outside, arm_limits):
    rng = np.random.default_rng(seed)
    p = rng.normal(size=12)
    p[4:] = np.radians(rng.uniform(-20, 190, 8)) if outside else np.radians(
        rng.uniform([-9, -30, -40, 30] * 2, [150, 120, 40, 180] * 2))
    horizons = np.sort(rng.uniform(0, 1.5, 5))
    model = HumanModel(limits=HumanLimits(arm_limits=arm_limits))
    out = np.empty((5, 12, 2))
    reachable_intervals_batch(p, horizons, model.limits.rates(), model.limits.arm.kernel_arrays(),
                              out)
    for k, horizon in enumerate(horizons):
        np.testing.assert_array_equal(out[k], reachable_intervals(p, horizon, model.limits))


@settings(deadline=None, max_examples=30)
@given(seed=st.integers(0, 2**32 - 1), width=st.sampled_from([0.3, 1.6, 3.0, 6.3]))
def test_prism_holds_every_turn(seed, width):
    rng = np.random.default_rng(seed)
    box = np.array(np.meshgrid([-1, 1], [-1, 1], [-0.4, 0.1])).reshape(3, -1).T * [0.06, 0.06, 1]
    out = np.empty((16, 3))
    assert _prism(box, 8, 2, out)
    turned = np.concatenate([rotate_about_axis(box, 2, a) for a in rng.uniform(0, width, 50)])
    assert np.all(supports(turned, PROBES) <= supports(out, PROBES) + TOLERANCE)
    assert not _prism(rng.normal(size=(5, 3)), 5, 2, out)  # more than two heights


@settings(deadline=None, max_examples=25)
@given(seed=st.integers(0, 2**32 - 1), fit_pruning=st.booleans(),
       sample_up_to=st.sampled_from([8, 40, 150, 600]))
def test_sweep_chain_contains_the_chain_and_its_reach_ball(seed, fit_pruning, sample_up_to):
    """A forearm box through elbow and shoulder: every pose inside the points' hull and the ball."""
    rng = np.random.default_rng(seed)
    model = HumanModel()
    chain = model.chains["forearm_right"][:-1]  # below the torso joint
    box = model.local_limbs["forearm_right"]
    levels = len(chain)
    active = np.ones((levels, 1), dtype=bool)
    axes = np.array([joint.axis for joint in chain])
    dofs = np.array([[joint.dof] for joint in chain])
    signs = np.array([[joint.sign] for joint in chain])
    angle_offsets = np.array([[joint.angle_offset] for joint in chain])
    offsets = np.array([[joint.offset] for joint in chain], dtype=float)
    centre = rng.uniform(-0.5, 1.5, 12)
    widths = rng.uniform(0.0, 2.5, 12)
    mesh = direction_mesh(42)
    points = np.empty((1, max(sample_up_to, 80, 8), 3))
    centres, reaches = np.empty((1, 3)), np.empty(1)
    size = len(mesh.triangles)
    warm = np.zeros((1, levels), dtype=bool)
    state = [np.empty((1, levels, size, 3), dtype=np.int64) for _ in range(3)]
    alive = np.empty((1, levels, size), dtype=bool)
    for grow in (0.5, 1.0):  # a slice, then a wider one from its warm triangulations
        intervals = np.column_stack([centre, centre + grow * widths])
        points[0, :8] = box
        counts = np.array([8])
        sweep_chain(points, counts, active, axes, dofs, signs, angle_offsets, offsets,
                    intervals, levels, np.radians(60.0), 0.01, sample_up_to, mesh.directions,
                    mesh.triangles, mesh.inverses, mesh.across, mesh.edges, fit_pruning, warm,
                    *state, alive, centres, reaches)
    hull = points[0, : counts[0]]
    for _ in range(40):
        p = np.zeros(12)
        p[:] = rng.uniform(intervals[:, 0], intervals[:, 1])
        if rng.uniform() < 0.5:
            p = np.where(rng.uniform(size=12) < 0.5, intervals[:, 0], intervals[:, 1])
        pose = box.copy()
        for joint in chain:
            pose = rotate_about_axis(pose, joint.axis, joint.sign * p[joint.dof]
                                     + joint.angle_offset) + joint.offset
        assert np.all(supports(pose, PROBES) <= supports(hull, PROBES) + TOLERANCE)
        assert np.linalg.norm(pose - centres[0], axis=1).max() <= reaches[0] + TOLERANCE
