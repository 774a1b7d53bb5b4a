"""The speed scaling of one step: safe, maximal, exact against brute force, and fail safe."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import hrc_drake.safety.scaling as scaling_module
from hrc_drake.human.polytope import Polytope
from hrc_drake.safety import (
    SOLVERS,
    PreparedObstacles,
    SpeedScalingSolver,
    apply_hysteresis,
    rise_limit,
    segment_polytope_distance,
    speed_scaling,
)
from hrc_drake.safety.constraints import constraint_matrix, right_hand_side
from hrc_drake.safety.scaling import distance_lower_bounds

pytest.importorskip("coal")
from coal_reference import AGREE, coal_distance  # noqa: E402

TS = 0.5


def rigid_segments(rng, m=3, n=6):
    """Segments with end-point Jacobians of rigid links: v_b = v_a + w x (r_b - r_a)."""
    r_a = rng.normal(size=(m, 3)) * 0.3
    edge = rng.normal(size=(m, 3)) * 0.2
    J_a = rng.normal(size=(m, 3, n)) * 0.4
    J_w = rng.normal(size=(m, 3, n))
    J_b = J_a + np.cross(J_w, edge[:, :, None], axis=1)
    clearance = rng.uniform(0.0, 0.08, size=m)
    return r_a, r_a + edge, J_a, J_b, clearance, rng.normal(size=n)


def random_polytopes(rng, count=3, spread=0.6):
    return [rng.normal(size=(int(rng.integers(1, 9)), 3)) * rng.uniform(0.02, 0.2)
            + rng.normal(size=3) * spread for _ in range(count)]


def brute_force(r_a, r_b, J_a, J_b, clearance, qdot, polytopes, Ts=TS):
    """delta from every vertex row of eq. (11) and the exact distance of every pair, the
    distance from coal (``coal_reference``), independent of our GJK."""
    delta, free = 1.0, np.inf
    for vertices in polytopes:
        rows = Ts * constraint_matrix(r_a, r_b, J_a, J_b, vertices) @ qdot  # (m, k, 2)
        for i in range(len(r_a)):
            dist = coal_distance(r_a[i], r_b[i], vertices)
            free = min(free, dist - clearance[i])
            d = right_hand_side(dist, clearance[i])
            positive = rows[i][rows[i] > 0]
            if positive.size:
                delta = min(delta, float((d / positive).min()))
    return max(delta, 0.0), max(free, 0.0)


CASES = dict(deadline=None, max_examples=25)


@pytest.mark.parametrize("solver", SOLVERS)
@settings(**CASES)
@given(seed=st.integers(0, 2**32 - 1))
def test_matches_brute_force(solver, seed):
    rng = np.random.default_rng(seed)
    robot = rigid_segments(rng)
    polytopes = random_polytopes(rng)
    expected_delta, expected_free = brute_force(*robot, polytopes)
    result = speed_scaling(*robot, PreparedObstacles(polytopes), TS, solver=solver)
    assert result.status == "ok"
    # coal's distance is exact to AGREE: delta = d / row moves by AGREE / row with it.
    assert result.delta == pytest.approx(expected_delta, rel=1e-5, abs=AGREE)
    assert result.min_distance == pytest.approx(expected_free, abs=AGREE)
    assert (result.binding is None) == (result.delta >= 1.0)


def points_in_hull(rng, vertices, count=20):
    weights = rng.dirichlet(np.ones(len(vertices)), size=count)
    return np.concatenate([vertices, weights @ vertices])


@settings(**CASES)
@given(seed=st.integers(0, 2**32 - 1))
def test_delta_is_safe_and_maximal(seed):
    """Constraint (1) of the paper holds at sampled points of every segment against sampled
    points of every polytope; a slightly larger delta breaks one of the rows (11)."""
    rng = np.random.default_rng(seed)
    r_a, r_b, J_a, J_b, clearance, qdot = robot = rigid_segments(rng)
    polytopes = random_polytopes(rng, spread=0.5)
    delta = speed_scaling(*robot, polytopes, TS).delta
    v_a, v_b = J_a @ qdot, J_b @ qdot
    for s in np.linspace(0.0, 1.0, 11):
        r_s = r_a + s * (r_b - r_a)
        v_s = delta * (v_a + s * (v_b - v_a))
        for vertices in polytopes:
            offset = points_in_hull(rng, vertices)[None, :, :] - r_s[:, None, :]
            length = np.linalg.norm(offset, axis=2)
            approach = TS * np.einsum("mpc,mc->mp", offset, v_s) / np.maximum(length, 1e-300)
            allowed = np.maximum(0.0, length - clearance[:, None])
            assert np.all(approach <= allowed + 1e-9)
    if delta < 1.0:
        trial = max(delta * (1 + 1e-6), 1e-9)
        broken = False
        for vertices in polytopes:
            rows = TS * constraint_matrix(r_a, r_b, J_a, J_b, vertices) @ qdot
            for i in range(len(r_a)):
                d = right_hand_side(segment_polytope_distance(r_a[i], r_b[i], vertices),
                                    clearance[i])
                broken |= bool(np.any(rows[i] * trial > d))
        assert broken


def test_human_far_away_gives_one():
    rng = np.random.default_rng(1)
    robot = rigid_segments(rng)
    far = [rng.normal(size=(20, 3)) * 0.2 + [30.0, 0.0, 0.0]]
    for solver in SOLVERS:
        result = speed_scaling(*robot, far, TS, solver=solver)
        assert result.delta == 1.0 and result.binding is None and result.status == "ok"
        assert result.min_distance > 25.0


@settings(**CASES)
@given(seed=st.integers(0, 2**32 - 1))
def test_a_smaller_occupancy_never_lowers_delta(seed):
    """Moving away shrinks what the robot must avoid: a subset of the vertices (a smaller
    hull) or a dropped polytope never lowers delta."""
    rng = np.random.default_rng(seed)
    robot = rigid_segments(rng)
    polytopes = random_polytopes(rng, spread=0.4)
    before = speed_scaling(*robot, polytopes, TS, solver="closed_form").delta
    smaller = [v[: max(1, len(v) // 2)] for v in polytopes[1:]]
    assert speed_scaling(*robot, smaller, TS, solver="closed_form").delta >= before - 1e-12


def test_a_point_obstacle_moving_away_never_lowers_delta():
    """A segment moving towards a point: delta = (D - clearance)^2 / (Ts D |v|) grows with D."""
    r = np.array([[0.0, 0.0, 0.5]])
    J = np.zeros((1, 3, 6))
    J[0, :, :3] = np.eye(3)
    qdot = np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # 1 m/s along x
    deltas = []
    for gap in np.linspace(0.1, 2.0, 40):
        obstacle = [np.array([[gap, 0.0, 0.5]])]
        result = speed_scaling(r, r, J, J, [0.05], qdot, obstacle, TS)
        expected = min(1.0, max(0.0, gap - 0.05) ** 2 / (TS * gap))
        assert result.delta == pytest.approx(expected, abs=1e-9)
        deltas.append(result.delta)
    assert np.all(np.diff(deltas) >= 0.0) and deltas[-1] == 1.0


def translating_link(velocity):
    r_a = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    r_b = r_a + [0.0, 0.0, 0.5]
    J = np.zeros((2, 3, 6))
    J[:, :, :3] = np.eye(3)
    return r_a, r_b, J, J.copy(), np.array([0.05, 0.05]), np.r_[velocity, np.zeros(3)]


@pytest.mark.parametrize("solver", SOLVERS)
def test_contact_gives_zero(solver):
    box = np.array([[x, y, z] for x in (-0.1, 0.4) for y in (-0.2, 0.2) for z in (1.1, 1.3)])
    far = np.array([[5.0, 0.0, 0.0]])
    result = speed_scaling(*translating_link([1.0, 0.0, 0.0]), [far, box], TS, solver=solver)
    assert result.delta == 0.0 and result.min_distance == 0.0 and result.binding == (1, 1)
    # Inside the clearance band but not touching: 0 too.
    near = np.where(box == -0.1, 0.03, box)
    result = speed_scaling(*translating_link([1.0, 0.0, 0.0]), [near], TS, solver=solver)
    assert result.delta == 0.0 and result.min_distance == 0.0


def test_static_obstacle_and_polytope_objects_go_through_the_same_code():
    table = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-0.3, -0.2)])
    link = translating_link([0.0, 0.0, -1.0])  # moving down, towards the table
    as_arrays = speed_scaling(*link, [table], TS)
    as_objects = speed_scaling(*link, [Polytope("table", table)], TS)
    assert as_arrays == as_objects
    # d from the nearest point (0.2 m below end a); the coefficient from the row of end b
    # and the table's lowest vertices, 0.8 m below b (v = 1 m/s down).
    expected = (0.2 - 0.05) ** 2 / (TS * 0.8)
    assert as_arrays.delta == pytest.approx(expected, abs=1e-9)
    assert as_arrays.binding == (0, 0)


def test_prepared_solver_reuse_matches_one_shot():
    rng = np.random.default_rng(3)
    solvers = {name: SpeedScalingSolver(3, name) for name in SOLVERS}
    for _ in range(5):
        robot = rigid_segments(rng)
        polytopes = random_polytopes(rng)
        prepared = PreparedObstacles(polytopes)
        for name, solver in solvers.items():
            assert solver.solve(*robot, prepared, TS) == speed_scaling(*robot, polytopes, TS,
                                                                         solver=name)


def test_upper_bound_is_respected():
    robot = translating_link([1.0, 0.0, 0.0])
    far = [np.array([[20.0, 0.0, 0.0]])]
    assert speed_scaling(*robot, far, TS, upper=0.3).delta == pytest.approx(0.3)


def test_no_polytopes_gives_one():
    for solver in SOLVERS:
        result = speed_scaling(*translating_link([1.0, 0, 0]), [], TS, solver=solver)
        assert result.delta == 1.0 and result.min_distance == np.inf and result.binding is None


@pytest.mark.parametrize("index", range(6))
def test_non_finite_input_gives_zero(index):
    inputs = [np.array(x, dtype=float) for x in translating_link([1.0, 0.0, 0.0])]
    inputs[index].flat[0] = np.nan
    result = speed_scaling(*inputs, [np.array([[3.0, 0.0, 0.0]])], TS)
    assert result.delta == 0.0 and "non-finite" in result.status
    assert speed_scaling(*inputs, [], TS).delta == 0.0  # NaN wins over "nobody there"


def test_non_finite_vertices_or_ts_give_zero():
    link = translating_link([1.0, 0.0, 0.0])
    assert speed_scaling(*link, [np.array([[np.inf, 0.0, 0.0]])], TS).delta == 0.0
    assert speed_scaling(*link, [np.array([[3.0, 0.0, 0.0]])], np.nan).delta == 0.0


def test_bad_shapes_and_values_are_refused():
    r_a, r_b, J_a, J_b, clearance, qdot = translating_link([1.0, 0.0, 0.0])
    obstacle = [np.array([[3.0, 0.0, 0.0]])]
    with pytest.raises(ValueError, match="r_b"):
        speed_scaling(r_a, r_b[:1], J_a, J_b, clearance, qdot, obstacle, TS)
    with pytest.raises(ValueError, match="J_b"):
        speed_scaling(r_a, r_b, J_a, J_b[:, :, :5], clearance, qdot, obstacle, TS)
    with pytest.raises(ValueError, match="qdot"):
        speed_scaling(r_a, r_b, J_a, J_b, clearance, qdot[:5], obstacle, TS)
    with pytest.raises(ValueError, match="polytopes"):
        speed_scaling(r_a, r_b, J_a, J_b, clearance, qdot, [np.zeros((2, 2))], TS)
    with pytest.raises(ValueError, match="Ts"):
        speed_scaling(r_a, r_b, J_a, J_b, clearance, qdot, obstacle, 0.0)
    with pytest.raises(ValueError, match="clearance"):
        speed_scaling(r_a, r_b, J_a, J_b, -clearance, qdot, obstacle, TS)
    with pytest.raises(ValueError, match="solver"):
        speed_scaling(r_a, r_b, J_a, J_b, clearance, qdot, obstacle, TS, solver="osqp")


def test_an_exception_inside_gives_zero(monkeypatch):
    def broken(*_):
        raise RuntimeError("boom")

    monkeypatch.setattr(scaling_module, "row_offsets", broken)
    result = speed_scaling(*translating_link([1.0, 0.0, 0.0]), [np.ones((1, 3))], TS)
    assert result.delta == 0.0 and "boom" in result.status


def test_a_failing_lp_gives_zero(monkeypatch):
    from hrc_drake.safety.lp import ClpScalingLp, LpSolution

    def failing(self, bounds, upper=1.0):
        return LpSolution(0.0, None, "solver status infeasible")

    monkeypatch.setattr(ClpScalingLp, "solve_normalised", failing)
    result = speed_scaling(*translating_link([1.0, 0.0, 0.0]), [np.ones((1, 3)) * 2], TS)
    assert result.delta == 0.0 and "infeasible" in result.status


def test_hysteresis_holds_zero_until_the_threshold():
    stopped, delta = apply_hysteresis(False, 0.0, 0.01, 0.15)
    assert stopped and delta == 0.0
    assert apply_hysteresis(True, 0.8, 0.10, 0.15) == (True, 0.0)  # LP allows, still held
    assert apply_hysteresis(True, 0.8, 0.15, 0.15) == (True, 0.0)  # must exceed
    assert apply_hysteresis(True, 0.8, 0.16, 0.15) == (False, 0.8)  # released
    assert apply_hysteresis(False, 0.5, 0.01, 0.15) == (False, 0.5)  # running: no hold
    assert apply_hysteresis(True, 0.8, np.nan, 0.15) == (True, 0.0)
    assert apply_hysteresis(False, np.nan, 1.0, 0.15) == (True, 0.0)
    assert apply_hysteresis(True, 0.0, 1.0, 0.15) == (True, 0.0)  # released but LP says 0


def test_rise_limit():
    assert rise_limit(0.0, 2.0, 0.004) == pytest.approx(0.008)
    assert rise_limit(0.999, 2.0, 0.004) == 1.0
    assert rise_limit(0.3, 0.0, 0.004) == 1.0  # off
    assert rise_limit(np.nan, 2.0, 0.004) == pytest.approx(0.008)


@settings(**CASES)
@given(seed=st.integers(0, 2**32 - 1))
def test_distance_lower_bounds_are_lower_bounds(seed):
    rng = np.random.default_rng(seed)
    r_a, r_b, *_ = rigid_segments(rng)
    polytopes = random_polytopes(rng, count=4, spread=1.0)
    prepared = PreparedObstacles(polytopes)
    low = distance_lower_bounds(np.concatenate([r_a, r_b]), prepared)
    exact = prepared.distances(r_a, r_b)
    assert low.shape == exact.shape == (3, 4)
    assert np.all(low <= exact + 1e-12)


def test_distance_lower_bounds_are_tight_for_separated_shapes():
    segment = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.5]])
    cube = np.array([[x, y, z] for x in (1.0, 1.4) for y in (-0.2, 0.2) for z in (0.0, 0.4)])
    low = distance_lower_bounds(segment, PreparedObstacles([cube]))
    assert 0.94 <= low[0, 0] <= 1.0  # distance 1 within 6 %: the axes are 96


@pytest.fixture
def queried(monkeypatch) -> list:
    """The polytope of every exact distance query, in order."""
    polytopes, distance = [], PreparedObstacles.distance

    def counted(self, ends, polytope):
        polytopes.append(polytope)
        return distance(self, ends, polytope)

    monkeypatch.setattr(PreparedObstacles, "distance", counted)
    return polytopes


def test_only_pairs_that_can_matter_get_exact_distances(queried):
    """A far polytope next to a near one: its lower bound settles it, no exact query."""
    link = translating_link([1.0, 0.0, 0.0])
    near = np.array([[0.4, 0.0, z] for z in (0.0, 0.3)])
    far = np.array([[8.0, 0.0, z] for z in (0.0, 0.3)])
    for solver in SOLVERS:
        queried.clear()
        result = speed_scaling(*link, [far, near], TS, solver=solver)
        assert result.binding == (0, 1) and 0.0 < result.delta < 1.0
        assert set(queried) == {1}


def moving_robot(rng, steps, m=3, n=6):
    """Rigid segments moving a few mm per step, with occasional jumps."""
    r_a, r_b, J_a, J_b, clearance, qdot = rigid_segments(rng, m, n)
    for step in range(steps):
        jump = 0.3 if step % 17 == 16 else 0.004
        shift = rng.normal(size=(m, 3)) * jump
        r_a, r_b = r_a + shift, r_b + shift + rng.normal(size=(m, 3)) * jump * 0.1
        yield r_a, r_b, J_a, J_b, clearance, rng.normal(size=n)


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_bounds_carried_between_steps_change_nothing(solver, seed):
    """A solver reused step after step (carrying its distance bounds) answers exactly what
    a fresh one does, through small motions, jumps, new obstacles and a new clearance."""
    rng = np.random.default_rng(seed)
    reused = SpeedScalingSolver(3, solver)
    prepared = PreparedObstacles(random_polytopes(rng, count=5, spread=0.5))
    for step, robot in enumerate(moving_robot(rng, 120)):
        if step % 40 == 39:
            prepared = PreparedObstacles(random_polytopes(rng, count=5, spread=0.5))
        if step % 30 == 29:
            robot = (*robot[:4], robot[4] * 0.5, robot[5])
        got = reused.solve(*robot, prepared, TS)
        want = SpeedScalingSolver(3, solver).solve(*robot, prepared, TS)
        assert got.status == want.status == "ok"
        assert got.delta == pytest.approx(want.delta, abs=1e-12)
        assert got.min_distance == pytest.approx(want.min_distance, abs=1e-12)
        if 0.0 < want.delta < 1.0:
            assert got.binding == want.binding


def test_carried_bounds_save_exact_distances(queried):
    """Points at nearly one distance in several directions: the k-DOP bounds (a few % loose)
    cannot tell them apart, the last step's exact distances less 1 mm of motion can."""
    angles = np.linspace(0.0, 2 * np.pi, 8, endpoint=False)
    prepared = PreparedObstacles([[(1.0 + 0.004 * k) * np.cos(t), (1.0 + 0.004 * k) * np.sin(t),
                                   0.2] for k, t in enumerate(angles)])
    link = translating_link([0.0, 0.0, 1.0])
    steps = [(link[0] + [0.001 * k, 0, 0], link[1] + [0.001 * k, 0, 0], *link[2:])
             for k in range(10)]
    counts = []
    for fresh in (False, True):
        queried.clear()
        reused = SpeedScalingSolver(2, "closed_form")
        for robot in steps:
            (SpeedScalingSolver(2, "closed_form") if fresh else reused).solve(*robot, prepared,
                                                                              TS)
        counts.append(len(queried))
    assert counts[0] < counts[1] / 2


def test_only_polytopes_whose_rows_may_bind_have_their_vertices_visited(monkeypatch):
    visited = []
    exact = scaling_module.polytope_coefficients

    def counted(velocities, vertices_t, offsets):
        visited.append(vertices_t.shape[1])
        return exact(velocities, vertices_t, offsets)

    monkeypatch.setattr(scaling_module, "polytope_coefficients", counted)
    rng = np.random.default_rng(8)
    far = [rng.normal(size=(30, 3)) * 0.2 + [6.0 + k, 0.0, 0.0] for k in range(8)]
    near = rng.normal(size=(7, 3)) * 0.05 + [0.5, 0.0, 0.2]
    for solver in SOLVERS:
        visited.clear()
        result = speed_scaling(*translating_link([1.0, 0.0, 0.0]), [*far, near], TS,
                               solver=solver)
        assert 0.0 < result.delta < 1.0 and result.binding[1] == 8
        assert visited == [7]
