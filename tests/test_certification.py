"""The speed scaling's certificate (plane rows): sound against the motion it certifies, and
in a closed loop with admissible humans, the braking model and the path.

Soundness is checked by brute force: the motion a certified command leads to (the
controller's delay line, the command, then 0) is replayed period by period along the
path, sampled finely, against the obstacles of the slice each instant falls in.
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hrc_drake.human import HumanModel
from hrc_drake.human.motion import MotionSegment, admissible_motion
from hrc_drake.human.polytope import Polytope
from hrc_drake.human.poses import HumanConfigurations
from hrc_drake.robot.braking import (
    BOUND_ROUNDING,
    BrakingConfig,
    StopProfile,
    committed_overrides,
    step_override,
)
from hrc_drake.robot.irb140 import make_irb140_plant
from hrc_drake.robot.path import load_path_config, make_path
from hrc_drake.robot.path_sweep import PathSweepTable
from hrc_drake.robot.segments import SegmentKinematics, load_segments
from hrc_drake.safety.certification import STATIC, MotionCertifier, SlicedObstacles
from hrc_drake.safety.gjk import segment_hull_distance
from hrc_drake.safety.separation import (
    certify_motion,
    certify_step,
    command_bounds,
    nearest_free_distance,
    step_constraints,
)
from hrc_drake.systems.occupancy_predictor import OccupancyPredictor

PERIOD = 0.004
BRAKING = BrakingConfig()
PENDING = BRAKING.delay_steps(PERIOD)
MARGIN = 0.05
KINEMATICS = SegmentKinematics(make_irb140_plant(), load_segments(), MARGIN)
PATH = make_path(load_path_config())
REACH = (PENDING + 3 + np.ceil(BRAKING.stop_time / PERIOD)) * PERIOD
TABLE = PathSweepTable(KINEMATICS, PATH, PERIOD, REACH)
M = len(KINEMATICS.names)


def ends_at(tau: float) -> np.ndarray:
    r_a, r_b, _, _ = KINEMATICS.evaluate(PATH.value(tau % PATH.end_time()).ravel())
    return np.concatenate((r_a, r_b))


def replay(tau, applied, pending, command, delta, steps=200):
    """(times, path parameters) at the start of every period of the certified motion, and
    the override applied in each."""
    overrides = [applied]
    for target in [*pending, command, delta] + [0.0] * steps:
        overrides.append(step_override(overrides[-1], target, PERIOD, BRAKING))
    overrides = np.array(overrides[:steps])
    taus = tau + PERIOD * np.concatenate([[0.0], np.cumsum(overrides)])
    return taus, overrides


def clearance_between(tau_a, tau_b, polytopes, clearance, samples=4):
    """Smallest free distance of the capsules along the path between two parameters."""
    worst = np.inf
    for tau in np.linspace(tau_a, tau_b, samples):
        ends = ends_at(tau)
        for vertices in polytopes:
            for i in range(M):
                d = segment_hull_distance(ends[i], ends[M + i], vertices)
                worst = min(worst, d - clearance[i])
    return worst


def random_polytope(rng, centre, size):
    return centre + rng.uniform(-size, size, (12, 3))


def polytope_near_tool(ends, direction, distance, rng):
    """(centre, vertices) of a random 0.1 m polytope ``distance`` from the tool's segment
    end along ``direction`` (x where it is ~0)."""
    norm = np.linalg.norm(direction)
    direction = direction / norm if norm > 1e-6 else np.array([1.0, 0.0, 0.0])
    centre = ends[M - 1] + direction * distance
    return centre, random_polytope(rng, centre, 0.1)


@st.composite
def certificate_cases(draw):
    tau = draw(st.floats(0.0, 8.0, exclude_max=True))
    applied = draw(st.sampled_from([0.0, 1.0]) | st.floats(0.0, 1.0))
    steady = draw(st.booleans())
    pending = [applied] * PENDING if steady else draw(
        st.lists(st.floats(0.0, 1.0), min_size=PENDING, max_size=PENDING))
    command = draw(st.floats(0.0, 1.0))
    slices = draw(st.integers(1, 6))
    spacing = draw(st.floats(0.03, 0.15))
    offset = draw(st.floats(-0.05, 0.05))
    semantics = draw(st.sampled_from(["stop_before_contact", "keep_out"]))
    seed = draw(st.integers(0, 2**31))  # vertex noise only; placement is drawn below
    direction = np.array(draw(st.tuples(*[st.floats(-1.0, 1.0)] * 3)))
    distance = draw(st.floats(0.15, 1.2))
    growth = draw(st.floats(0.0, 0.3))
    return (tau, applied, pending, command, slices, spacing, offset, semantics, seed,
            direction, distance, growth)


@settings(deadline=None, max_examples=60, suppress_health_check=[HealthCheck.too_slow])
@given(case=certificate_cases(), foreign=st.booleans())
def test_certified_motion_stays_clear_of_each_slice_while_it_moves(case, foreign):
    """``foreign``: the certifier first certifies against other polytopes, so the planes it
    remembers (and tries first) belong to other sets: any direction must stay sound."""
    (tau, applied, pending, command, slices, spacing, offset, semantics, seed, direction,
     distance, growth) = case
    rng = np.random.default_rng(seed)
    ends = ends_at(tau)
    centre, base = polytope_near_tool(ends, direction, distance, rng)
    times = offset + spacing * np.arange(1, slices + 1)
    layers = [(t, [base + (base - centre) * growth * k]) for k, t in enumerate(times)]
    fence = np.array([[-1.2, -1.5, 0.0], [-1.2, 1.5, 0.0], [-1.2, 0.0, 1.8], [-1.25, 0, 0.9]])
    certifier = MotionCertifier(TABLE, KINEMATICS.clearance, BRAKING, PERIOD, semantics)
    obstacles = SlicedObstacles(layers, [fence])
    if foreign:
        elsewhere = ends[M - 1] + rng.normal(size=3) * 0.5
        others = [(t, [random_polytope(rng, elsewhere, 0.2)]) for t, _ in layers]
        certifier.certify(0.0, tau, ends, applied, pending, command,
                          SlicedObstacles(others, [fence + rng.normal(size=3)]))
    result = certifier.certify(0.0, tau, ends, applied, pending, command, obstacles)
    assert 0.0 <= result.delta <= 1.0
    if result.status != "ok":
        assert result.delta == 0.0
        return
    taus, overrides = replay(tau, applied, pending, command, result.delta)
    for step, override in enumerate(overrides):
        if override <= 0.0:
            continue
        start, end = step * PERIOD, (step + 1) * PERIOD
        assert end <= times[-1] + PERIOD or semantics == "keep_out" and end <= times[-1] + (
            PERIOD), "moving after the last slice"
        if semantics == "keep_out":
            current = [layers[-1][1][0]]
        else:  # every slice whose interval the period overlaps
            current = [v for k, (t, (v,)) in enumerate(layers)
                       if t > start and (k == 0 or layers[k - 1][0] < end)]
        worst = clearance_between(taus[step], taus[step + 1], current + [fence],
                                  KINEMATICS.clearance)
        assert worst >= -1e-9, (step, worst)


@settings(deadline=None, max_examples=40, suppress_health_check=[HealthCheck.too_slow])
@given(case=certificate_cases(), steps=st.integers(1, 40))
def test_the_steps_after_a_certified_one_certify_its_continuation(case, steps):
    """Recursive feasibility on one occupancy: following a certified command, each later
    step certifies at least the stop it committed to (never "no certified motion"), also
    when the command sat exactly on its bound (rounding at that boundary was a bug)."""
    (tau, applied, pending, command, slices, spacing, offset, _, seed, direction,
     distance, growth) = case
    rng = np.random.default_rng(seed)
    ends = ends_at(tau)
    centre, base = polytope_near_tool(ends, direction, distance, rng)
    times = 0.45 + offset + spacing * np.arange(1, slices + 1)
    obstacles = SlicedObstacles([(t, [base + (base - centre) * growth * k])
                                 for k, t in enumerate(times)])
    certifier = MotionCertifier(TABLE, KINEMATICS.clearance, BRAKING, PERIOD)
    pending = list(pending)
    first = certifier.certify(0.0, tau, ends, applied, pending, command, obstacles)
    if first.status != "ok":
        return  # nothing certified to continue
    delta = first.delta
    for step in range(1, steps + 1):
        tau += PERIOD * applied
        applied = step_override(applied, pending[0], PERIOD, BRAKING)
        pending, command = pending[1:] + [command], delta
        result = certifier.certify(step * PERIOD, tau, ends_at(tau), applied, pending,
                                   command, obstacles)
        assert not result.status.startswith("no certified motion"), (step, result)
        delta = result.delta


def test_from_full_speed_the_continuation_of_a_tight_stop_stays_certified():
    """From full speed the ramp's progress is a whole number of table samples, so a tight
    command's stop ends exactly on a sample: rounding there turned the next step's
    continuation into "nothing certified" (7 of these 81 approaches before the fix)."""
    tau = 3.8
    ends = ends_at(tau)
    ahead = ends_at(tau + 0.05)[2 * M - 1] - ends[2 * M - 1]
    ahead /= np.linalg.norm(ahead)
    certifier = MotionCertifier(TABLE, KINEMATICS.clearance, BRAKING, PERIOD)
    noise = np.random.default_rng(0).uniform(-0.05, 0.05, (8, 3))
    followed = 0
    for distance in np.linspace(0.2, 1.0, 81):
        box = ends[2 * M - 1] + distance * ahead + noise
        obstacles = SlicedObstacles([(0.09 * k, [box]) for k in range(1, 7)])
        t, applied, pending, command = tau, 1.0, [1.0] * PENDING, 1.0
        result = certifier.certify(0.0, t, ends, applied, pending, command, obstacles)
        if result.status != "ok":
            continue
        followed += 1
        for step in range(1, 60):
            t += PERIOD * applied
            applied = step_override(applied, pending[0], PERIOD, BRAKING)
            pending, command = pending[1:] + [command], result.delta
            result = certifier.certify(step * PERIOD, t, ends_at(t), applied, pending,
                                       command, obstacles)
            assert not result.status.startswith("no certified motion"), (distance, step)
    assert followed > 40


def test_a_near_obstacle_slows_the_robot_and_a_far_one_does_not():
    tau = 3.8  # between the rack and the box: the tool moves ~0.5 m/s
    ends = ends_at(tau)
    certifier = MotionCertifier(TABLE, KINEMATICS.clearance, BRAKING, PERIOD)
    pending = [1.0] * PENDING

    ahead = ends_at(tau + 0.05)[2 * M - 1] - ends[2 * M - 1]  # where the tool is going
    ahead /= np.linalg.norm(ahead)

    def delta_with(distance):
        box = ends[2 * M - 1] + distance * ahead + np.random.default_rng(0).uniform(
            -0.05, 0.05, (8, 3))
        layers = [(0.1 * k, [box]) for k in range(1, 7)]
        return certifier.certify(0.0, tau, ends, 1.0, pending, 1.0,
                                 SlicedObstacles(layers)).delta

    far, near = delta_with(3.0), delta_with(0.25)
    assert far == 1.0
    assert near < 1.0


def test_nothing_certified_gives_zero_with_a_reason():
    tau = 2.0
    ends = ends_at(tau)
    certifier = MotionCertifier(TABLE, KINEMATICS.clearance, BRAKING, PERIOD)
    touching = ends[M - 1] + np.random.default_rng(1).uniform(-0.02, 0.02, (8, 3))
    result = certifier.certify(0.0, tau, ends, 1.0, [1.0] * PENDING, 1.0,
                               SlicedObstacles([(0.5, [touching])]))
    assert result.delta == 0.0
    assert result.status.startswith("no certified motion")
    at_rest = certifier.certify(0.0, tau, ends, 0.0, [0.0] * PENDING, 0.0,
                                SlicedObstacles([(0.5, [touching])]))
    assert at_rest.delta == 0.0


def test_sliced_obstacles_stack_each_slice_then_the_cell():
    rng = np.random.default_rng(5)
    layers = [(0.1 * (k + 1), [Polytope(f"limb{j}", rng.normal(size=(4 + j, 3)))
                               for j in range(3)]) for k in range(4)]
    fence = [np.zeros((8, 3)), [1.0, 2.0, 3.0]]  # an array and a point given as a list
    stacked = SlicedObstacles(layers, fence, whole=2)
    assert stacked.count == 4 * 3 + 2 and stacked.per_slice == 3 and stacked.whole == 2
    np.testing.assert_array_equal(stacked.group, [0] * 3 + [1] * 3 + [2] * 3 + [3] * 3
                                  + [STATIC] * 2)
    np.testing.assert_array_equal(stacked.index, [0, 1, 2] * 4 + [3, 4])
    assert stacked.ranges[1] == (3, 6) and stacked.ranges[STATIC] == (12, 14)
    np.testing.assert_array_equal(stacked.slice_ranges[0], [0, 3, 6, 9])
    for i, vertices in enumerate([p.vertices for _, layer in layers for p in layer]
                                 + [fence[0], np.array([fence[1]])]):
        begin = stacked.starts[i]
        np.testing.assert_array_equal(stacked.vertices[begin:begin + stacked.sizes[i]],
                                      vertices)
        np.testing.assert_array_equal(stacked.low[i], vertices.min(axis=0))
        np.testing.assert_array_equal(stacked.high[i], vertices.max(axis=0))
    empty = SlicedObstacles([(0.1, []), (0.2, [])])
    assert empty.count == 0 and empty.times.size == 0 and empty.ranges[STATIC] == (0, 0)


def test_sliced_obstacles_name_a_bad_polytope():
    good = np.zeros((4, 3))
    with pytest.raises(ValueError, match=r"slice 1\[0\]"):
        SlicedObstacles([(0.1, [good]), (0.2, [np.zeros((4, 2))])])
    with pytest.raises(ValueError, match=r"slice -1\[1\]"):
        SlicedObstacles([(0.1, [good])], [good, np.zeros((0, 3))])
    with pytest.raises(ValueError, match="same polytopes"):
        SlicedObstacles([(0.1, [good]), (0.2, [good, good])])
    with pytest.raises(ValueError, match="must increase"):
        SlicedObstacles([(0.2, [good]), (0.1, [good])])


def test_non_finite_input_fails_safe():
    ends = ends_at(1.0)
    certifier = MotionCertifier(TABLE, KINEMATICS.clearance, BRAKING, PERIOD)
    obstacles = SlicedObstacles([(0.5, [np.full((4, 3), 5.0)])])
    bad = ends.copy()
    bad[0, 0] = np.nan
    assert certifier.certify(0.0, 1.0, bad, 1.0, [1.0] * PENDING, 1.0, obstacles).delta == 0.0
    assert certifier.certify(0.0, np.inf, ends, 1.0, [1.0] * PENDING, 1.0,
                             obstacles).delta == 0.0
    nan_vertices = SlicedObstacles([(0.5, [np.full((4, 3), np.nan)])])
    assert certifier.certify(0.0, 1.0, ends, 1.0, [1.0] * PENDING, 1.0,
                             nan_vertices).delta == 0.0


def test_the_clp_program_and_the_closed_form_agree():
    rng = np.random.default_rng(3)
    certifiers = [MotionCertifier(TABLE, KINEMATICS.clearance, BRAKING, PERIOD, solver=s)
                  for s in ("clp", "closed_form")]
    for _ in range(40):
        tau = rng.uniform(0, 8)
        ends = ends_at(tau)
        box = ends[M - 1] + rng.uniform(0.2, 0.8) * rng.normal(size=3) + rng.uniform(
            -0.1, 0.1, (8, 3))
        obstacles = SlicedObstacles([(0.08 * k, [box * (1 + 0.02 * k)]) for k in range(1, 7)])
        state = (rng.uniform(), list(rng.uniform(size=PENDING)), rng.uniform())
        clp, closed = (c.certify(0.0, tau, ends, *state, obstacles).delta for c in certifiers)
        assert clp == pytest.approx(closed, abs=1e-9)


def test_one_step_kernel_agrees_with_its_parts():
    """`certify_step` (the step in one compiled call) gives the rows, the upper command and
    the distance that the stop profile, the constraints and the scan give one by one."""
    rng = np.random.default_rng(11)
    plan = BrakingConfig(BRAKING.latency, 0.6, BRAKING.resume_time)
    for case in range(60):
        tau = rng.uniform(0.0, PATH.end_time())
        ends = ends_at(tau)
        ahead = ends_at(tau + 0.1)[M - 1] - ends[M - 1]  # where the tool is going
        distance = rng.uniform(0.1, 0.7)
        slices = [(PERIOD * (10 + 25 * k) + rng.uniform(0.0, 0.001),
                   [polytope_near_tool(ends, ahead, distance - 0.05 * k, rng)[1],
                    random_polytope(rng, rng.normal(size=3) * 2.0, 0.2)]) for k in range(6)]
        static = [random_polytope(rng, np.array([0.0, 0.9, 0.3]), 0.1)] if case % 2 else []
        obstacles = SlicedObstacles(slices, static)
        applied, command = rng.uniform(size=2)
        pending = rng.uniform(size=PENDING) if case % 3 else np.zeros(PENDING)
        stop = plan if case % 4 == 0 else BRAKING
        rise = np.inf if case % 5 else 0.008
        keep_out = case % 7 == 0
        now = rng.uniform(0.0, 0.004)
        offset = TABLE.offset(tau)
        first = int(np.floor(offset / TABLE.spacing))
        clearance = np.asarray(KINEMATICS.clearance, dtype=float)
        pairs = [np.full((M, obstacles.count), -1.0), np.zeros((M, obstacles.count, 4)),
                 np.full((M, obstacles.count, 4), np.nan)]
        twin = [a.copy() for a in pairs]
        memory, twin_memory = np.zeros((M, obstacles.count, 3)), np.zeros((M, obstacles.count, 3))
        size = obstacles.times.size + 2
        rows, upper, nearest = certify_step(
            ends, clearance, TABLE.samples, first, TABLE.window_size, TABLE.pad, TABLE.spacing,
            offset, obstacles.vertices, obstacles.starts, obstacles.sizes, obstacles.low,
            obstacles.high, obstacles.times, now, keep_out, *obstacles.slice_ranges,
            *obstacles.ranges[STATIC], *obstacles.distance_ranges, applied, pending, command,
            PERIOD, PERIOD / BRAKING.stop_time, PERIOD / BRAKING.resume_time,
            PERIOD / stop.stop_time, PERIOD / stop.resume_time, rise, BOUND_ROUNDING,
            np.empty(size), np.empty(size, dtype=np.int64), np.empty(size, dtype=np.int64),
            *pairs[:2], memory, pairs[2])
        profile = StopProfile(committed_overrides(applied, pending, command, PERIOD, BRAKING),
                              PERIOD, stop)
        expected_upper = min(1.0, max(min(max(command, 0.0), 1.0), profile.lo) + rise)
        constraints = step_constraints(obstacles.times, now, PERIOD, keep_out,
                                       *obstacles.slice_ranges, *obstacles.ranges[STATIC],
                                       profile.max_steps)
        bounds = np.empty(constraints[0].size)
        segment, polytope = (np.empty(bounds.size, dtype=np.int64) for _ in range(2))
        certify_motion(ends, clearance, TABLE.samples, first, TABLE.window_size, TABLE.pad,
                       TABLE.spacing, offset, obstacles.vertices, obstacles.starts,
                       obstacles.sizes, obstacles.low, obstacles.high, *constraints,
                       profile.committed, profile.cumulative, PERIOD, profile.down,
                       profile.final_override(expected_upper), bounds, segment, polytope,
                       *twin[:2], twin_memory, twin[2])
        expected_rows = [profile.command_bound(b) for b in bounds]
        begin, end = obstacles.distance_ranges
        expected_nearest = min(nearest_free_distance(
            ends, clearance, obstacles.vertices, obstacles.starts, obstacles.sizes,
            obstacles.low, obstacles.high, b, e, twin[0]) for b, e in zip(begin, end, strict=True))
        assert upper == expected_upper
        np.testing.assert_array_equal(rows, expected_rows)
        assert nearest == expected_nearest
        np.testing.assert_array_equal(pairs[0], twin[0])


def test_command_bounds_are_the_stop_profiles():
    rng = np.random.default_rng(12)
    for _ in range(100):
        profile = StopProfile(committed_overrides(rng.uniform(), rng.uniform(size=PENDING),
                                                  rng.uniform(), PERIOD, BRAKING),
                              PERIOD, BRAKING)
        bounds = np.concatenate([
            rng.uniform(profile.lo - 0.02, profile.hi + 0.02, 20),
            [profile.lo, profile.hi, profile.lo - 0.5 * BOUND_ROUNDING,
             profile.lo - 2.0 * BOUND_ROUNDING, np.inf, -np.inf]])
        rows = np.empty(bounds.size)
        command_bounds(bounds, profile.lo, profile.hi, BOUND_ROUNDING, rows)
        np.testing.assert_array_equal(rows, [profile.command_bound(b) for b in bounds])


def test_stop_profile_matches_the_controller_period_by_period():
    rng = np.random.default_rng(4)
    for _ in range(200):
        applied, command, delta = rng.uniform(size=3)
        pending = rng.uniform(size=PENDING)
        profile = StopProfile(committed_overrides(applied, pending, command, PERIOD, BRAKING),
                              PERIOD, BRAKING)
        _, overrides = replay(0.0, applied, pending, command, delta, steps=150)
        x = profile.final_override(delta)
        for end in (0, 10, PENDING + 1, PENDING + 5, 100, 149):
            assert profile.progress(end, x) == pytest.approx(PERIOD * overrides[:end + 1].sum(),
                                                             abs=1e-12)
        moving = np.flatnonzero(overrides > 1e-12)
        last = moving[-1] if moving.size else -1
        assert last <= profile.last_moving_step(x) <= last + 1


def test_largest_override_is_the_supremum_of_the_allowed_overrides():
    rng = np.random.default_rng(5)
    grid = np.linspace(0.0, 1.0, 401)
    for _ in range(100):
        profile = StopProfile(committed_overrides(rng.uniform(), rng.uniform(size=PENDING),
                                                  rng.uniform(), PERIOD, BRAKING),
                              PERIOD, BRAKING)
        start = int(rng.integers(0, 110))
        end = int(rng.integers(start, 140))
        budget = rng.uniform(0.0, 0.3)
        x_max = profile.largest_override(start, end, budget)
        allowed = [profile.last_moving_step(x) < start or profile.progress(end, x) <= budget
                   for x in grid]
        for x, ok in zip(grid, allowed, strict=True):
            assert ok == (x <= x_max) or abs(x - x_max) < 1e-6


# --- closed loop: admissible humans, the predictor, the certificate, the braking model ---


MODEL = HumanModel()
PREDICTORS = {}


def predictor(base_model: str, sensor_period: float, slices: int,
              stop_horizon: float = 0.5) -> OccupancyPredictor:
    """The predictor over ``stop_horizon`` (s) after each update: Ts, or the braking's
    motion as `station.stop_horizon` gives plane rows."""
    key = (base_model, sensor_period, slices, stop_horizon)
    if key not in PREDICTORS:
        PREDICTORS[key] = OccupancyPredictor(MODEL, stop_horizon, sensor_period, base_model,
                                             slices=slices)
    return PREDICTORS[key]


def sliced(occupancy) -> SlicedObstacles:
    """An occupancy's slices for the certificate."""
    return SlicedObstacles([(s.time, s.polytopes) for s in occupancy.slices])


def body_clearance(ends, p) -> float:
    worst = np.inf
    for vertices in MODEL.limb_vertices(p).values():
        for i in range(M):
            d = segment_hull_distance(ends[i], ends[M + i], vertices)
            worst = min(worst, d - KINEMATICS.radii[i])
    return worst


@st.composite
def closed_loop_cases(draw):
    base_model = draw(st.sampled_from(["unicycle", "omnidirectional"]))
    distance = draw(st.floats(1.0, 3.5))
    bearing = draw(st.floats(-1.4, 1.4))
    p0 = np.zeros(12)
    p0[:2] = distance * np.cos(bearing), distance * np.sin(bearing)
    p0[2] = bearing + np.pi + draw(st.floats(-0.6, 0.6))
    p0[[7, 11]] = np.pi
    p0[[4, 5, 8, 9]] = draw(st.tuples(*[st.floats(0.0, 0.8)] * 4))
    fraction = st.sampled_from([-1.0, 1.0]) | st.floats(-1.0, 1.0)
    segments = draw(st.lists(st.builds(
        MotionSegment, duration=st.floats(0.1, 0.8),
        rates=st.lists(fraction, min_size=10, max_size=10),
        speed=st.sampled_from([0.0, 1.0]) | st.floats(0.0, 1.0),
        bearing=st.floats(-np.pi, np.pi)), min_size=1, max_size=4))
    tau = draw(st.floats(0.0, 8.0, exclude_max=True))
    rate = draw(st.sampled_from([15.0, 30.0, 60.0]))
    latency = draw(st.floats(0.0, 0.1))
    slices = draw(st.integers(1, 8))
    semantics = draw(st.sampled_from(["stop_before_contact", "keep_out"]))
    stop_horizon = draw(st.sampled_from([0.5, BRAKING.motion_time(PERIOD)]))
    return base_model, p0, segments, tau, rate, latency, slices, semantics, stop_horizon


@pytest.mark.slow
@settings(deadline=None, max_examples=12, suppress_health_check=[HealthCheck.too_slow])
@given(case=closed_loop_cases())
def test_no_admissible_human_touches_the_moving_robot(case):
    """The Diagram's loop, period by period: the robot starts at rest; the step at ``now``
    reads the prediction made at the previous sensor update (``now - P``) from the sample
    delivered at the update before (``now - 2P``, measured ``latency`` earlier)."""
    base_model, p0, segments, tau, rate, latency, slices, semantics, stop_horizon = case
    motion = admissible_motion(MODEL, p0, segments, base_model)
    sensor_period = 1.0 / rate
    certifier = MotionCertifier(TABLE, KINEMATICS.clearance, BRAKING, PERIOD, semantics)
    prediction = predictor(base_model, sensor_period, slices, stop_horizon)
    applied, pending, command, stopped, obstacles = 0.0, [0.0] * PENDING, 0.0, True, None
    steps_per_update = int(round(sensor_period / PERIOD))
    for step in range(int(2.0 / PERIOD)):
        now = step * PERIOD
        if step % steps_per_update == 0:
            predicted = max(now - sensor_period, 0.0)
            measured = max(predicted - sensor_period, 0.0) - latency
            poses = HumanConfigurations(motion(measured)[None], np.array([measured]))
            obstacles = sliced(prediction.predict(poses, predicted))
        ends = ends_at(tau)
        result = certifier.command(now, tau, ends, applied, pending, command, obstacles,
                                   stopped, 0.1, 2.0 * PERIOD)
        if applied > 0.0:
            after = ends_at(tau + applied * PERIOD)
            for robot in (ends, after):
                for t in (now, now + PERIOD):
                    assert body_clearance(robot, motion(t)) > 0.0, (now, semantics)
        tau += applied * PERIOD
        applied = step_override(applied, pending[0], PERIOD, BRAKING)
        pending = pending[1:] + [command]
        command = result.delta
        stopped = command <= 0.0


def follow_updates(case) -> list:
    """The loop of `test_no_admissible_human_touches_the_moving_robot` from full speed, with
    a prediction at every sensor update made at that update (measured ``latency`` earlier,
    or held at the first measurement: a tracker that stopped delivering); the steps (time,
    status) at which a step after a certified one certified nothing."""
    base_model, p0, segments, tau, rate, latency, held = case
    motion = admissible_motion(MODEL, p0, segments, base_model)
    sensor_period = 1.0 / rate
    certifier = MotionCertifier(TABLE, KINEMATICS.clearance, BRAKING, PERIOD)
    prediction = predictor(base_model, sensor_period, 6)
    applied, pending, command, stopped = 1.0, [1.0] * PENDING, 1.0, False
    certified, lost = False, []  # nothing certified before the first step
    steps_per_update = int(round(sensor_period / PERIOD))
    for step in range(int(1.5 / PERIOD)):
        now = step * PERIOD
        if step % steps_per_update == 0:
            measured = 0.0 if held else max(now - latency, 0.0)
            poses = HumanConfigurations(motion(measured)[None], np.array([measured]))
            obstacles = sliced(prediction.predict(poses, now))
        result = certifier.command(now, tau, ends_at(tau), applied, pending, command,
                                   obstacles, stopped, 0.1, 2.0 * PERIOD)
        if certified and result.status.startswith("no certified motion"):
            lost.append((round(now, 3), result.status))
        certified = result.status == "ok"
        tau += applied * PERIOD
        applied = step_override(applied, pending[0], PERIOD, BRAKING)
        pending = pending[1:] + [command]
        command = result.delta
        stopped = command <= 0.0
    return lost


#: A person standing still whose tracker stopped delivering (the measurement held): (pose,
#: tau, sensor rate, latency). With slice times relative to each prediction each of these
#: lost the certified continuation at an update (at 0.38, 0.27 and 0.16 s).
HELD_STANDING = [
    ([3.1844, 1.4475, 3.2496, 0.0, 0.348, 0.7793, 0.0, 3.1416, 0.7181, 0.6754, 0.0, 3.1416],
     3.1392, 30.0, 0.0493),
    ([1.6335, 2.7965, 3.606, 0.0, 0.566, 0.001, 0.0, 3.1416, 0.4027, 0.3493, 0.0, 3.1416],
     1.626, 15.0, 0.0325),
    ([1.1801, -2.3194, 2.2721, 0.0, 0.5083, 0.3012, 0.0, 3.1416, 0.6388, 0.1552, 0.0, 3.1416],
     3.1237, 30.0, 0.0798),
]


@pytest.mark.slow
@pytest.mark.parametrize("pose, tau, rate, latency", HELD_STANDING)
def test_an_occupancy_update_keeps_the_certified_continuation(pose, tau, rate, latency):
    """Recursive feasibility across predictions: the step after a certified one certifies
    at least its stop, though a new prediction came in between. With slice times relative
    to each prediction (each update moved them a period later, each slice reaching
    further) these steps certified nothing: the "crash" from speed to 0 with no slow-down.
    (Drawn cases, hypothesis: relative times lost it in 10 of 60 draws of a person standing
    still, the grid in none of 120; but the grid is not enough for every draw: the fitted
    polytopes are not nested in time, a newer prediction of a shared time reached up to
    0.12 m past the older, and some draws, moving or standing, still lose it.)"""
    still = [MotionSegment(1.5, [0.0] * 10, 0.0, 0.0)]
    pose = np.array(pose)
    pose[[7, 11]] = np.pi  # elbows straight (rounded above)
    case = ("unicycle", pose, still, tau, rate, latency, True)
    assert follow_updates(case) == []


def test_stacked_vertices_are_in_c_order_whatever_the_polytopes_are():
    """The compiled certificate takes C-ordered vertices; polytopes that are all in Fortran
    order (a transposed array) stacked into Fortran order, and the kernel then loaded a
    second compiled version of itself inside a control step (a 36-47 ms stall)."""
    fortran = [np.asfortranarray(random_polytope(np.random.default_rng(k), np.zeros(3), 0.1))
               for k in range(3)]
    assert not fortran[0].flags.c_contiguous
    obstacles = SlicedObstacles([(0.1, fortran[:2]), (0.2, fortran[1:])])
    assert obstacles.vertices.flags.c_contiguous
    np.testing.assert_array_equal(obstacles.vertices, np.concatenate(fortran[:2] + fortran[1:]))
