"""The planned slow-down (``safety.slow_down_time``): it only lowers the certified command,
follows its descent, and turns the switch into a slow-down when a worker approaches."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hrc_drake.human import HumanModel
from hrc_drake.human.poses import HumanConfigurations
from hrc_drake.robot.braking import BrakingConfig, step_override
from hrc_drake.robot.irb140 import make_irb140_plant
from hrc_drake.robot.path import load_path_config, make_path
from hrc_drake.robot.path_sweep import PathSweepTable
from hrc_drake.robot.segments import SegmentKinematics, load_segments
from hrc_drake.safety.certification import MotionCertifier, SlicedObstacles
from hrc_drake.safety.config import SafetyConfig
from hrc_drake.scenario import load_scenario
from hrc_drake.systems.occupancy_predictor import OccupancyPredictor

PERIOD = 0.004
BRAKING = BrakingConfig()
PENDING = BRAKING.delay_steps(PERIOD)
KINEMATICS = SegmentKinematics(make_irb140_plant(), load_segments(), 0.05)
PATH = make_path(load_path_config())
LONGEST = 1.5  # the longest slow-down drawn below (s)
TABLE = PathSweepTable(KINEMATICS, PATH, PERIOD,
                       (PENDING + 3 + np.ceil(LONGEST / PERIOD)) * PERIOD)
M = len(KINEMATICS.names)
HARD = MotionCertifier(TABLE, KINEMATICS.clearance, BRAKING, PERIOD)


def ends_at(tau: float) -> np.ndarray:
    r_a, r_b, _, _ = KINEMATICS.evaluate(PATH.value(tau % PATH.end_time()).ravel())
    return np.concatenate((r_a, r_b))


def approaching_box(ends, direction, distance, times, now, speed=1.6):
    """Slices of a 0.3 m box ``distance`` from the tool, growing at ``speed``."""
    centre = ends[2 * M - 1] + direction * distance
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    return SlicedObstacles([(t, [centre + corners * (0.15 + speed * (t - now))])
                            for t in times])


@st.composite
def plan_cases(draw):
    tau = draw(st.floats(0.0, 8.0, exclude_max=True))
    applied = draw(st.sampled_from([0.0, 1.0]) | st.floats(0.0, 1.0))
    pending = draw(st.lists(st.floats(0.0, 1.0), min_size=PENDING, max_size=PENDING))
    command = draw(st.floats(0.0, 1.0))
    slow_down = draw(st.floats(BRAKING.stop_time + 0.05, LONGEST))
    direction = np.array(draw(st.tuples(*[st.floats(-1.0, 1.0)] * 3))) + 1e-3
    distance = draw(st.floats(0.3, 3.0))
    count = draw(st.integers(1, 9))
    span = draw(st.floats(0.2, 1.5))
    return tau, applied, pending, command, slow_down, direction, distance, count, span


@settings(deadline=None, max_examples=60, suppress_health_check=[HealthCheck.too_slow])
@given(case=plan_cases())
def test_the_plan_only_lowers_the_certified_command_and_follows_its_descent(case):
    tau, applied, pending, command, slow_down, direction, distance, count, span = case
    ends = ends_at(tau)
    obstacles = approaching_box(ends, direction / np.linalg.norm(direction), distance,
                                span * np.arange(1, count + 1) / count, 0.0)
    planned = MotionCertifier(TABLE, KINEMATICS.clearance, BRAKING, PERIOD,
                              slow_down_time=slow_down)
    args = (0.0, tau, ends, applied, pending, command, obstacles, False, 0.1)
    hard = HARD.command(*args)
    result = planned.command(*args)
    assert 0.0 <= result.delta <= hard.delta  # never above the controller-stop certificate
    descent = command - PERIOD / slow_down
    assert result.delta >= min(hard.delta, descent) - 1e-12  # never below the plan's descent


def closed_loop(slow_down: float, speed: float = 1.2, steps: int = 1000) -> np.ndarray:
    """The commands while a box walks at ``speed`` towards the tool's path, starting 4 m
    away, and the slices grow at 1.6 m/s; the controller of
    the braking model."""
    certifier = MotionCertifier(TABLE, KINEMATICS.clearance, BRAKING, PERIOD,
                                slow_down_time=slow_down)
    tau, applied, line, command, stopped = 3.0, 1.0, [1.0] * PENDING, 1.0, False
    towards = np.array([1.0, -1.0, 0.0]) / np.sqrt(2.0)
    goal = np.array([0.45, -0.45, 0.6])  # in front of the robot, beside the path
    horizon = 0.5 + PERIOD + max(slow_down - BRAKING.stop_time, 0.0)
    commands = []
    for k in range(steps):
        now = k * PERIOD
        centre = goal + towards * max(4.0 - speed * now, 0.0)
        times = now + horizon * np.arange(1, 10) / 9
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)],
                           float)
        obstacles = SlicedObstacles([(t, [centre + corners * (0.3 + 1.6 * (t - now))])
                                     for t in times])
        result = certifier.command(now, tau, ends_at(tau), applied, line, command,
                                   obstacles, stopped, 0.1)
        line, due = [*line[1:], command], line[0]  # the controller reads the oldest
        applied = step_override(applied, due, PERIOD, BRAKING)
        tau += PERIOD * applied
        command, stopped = result.delta, result.delta <= 0.0
        commands.append(command)
    return np.array(commands)


def longest_slow_down(commands: np.ndarray) -> float:
    between = (commands > 1e-9) & (commands < 1.0 - 1e-9)
    longest = run = 0
    for inside in between:
        run = run + 1 if inside else 0
        longest = max(longest, run)
    return longest * PERIOD


def test_an_approaching_worker_meets_a_slow_down_not_a_switch():
    switch, planned = closed_loop(0.0), closed_loop(1.0)
    assert switch[-1] == planned[-1] == 0.0  # both stop for him in the end
    assert longest_slow_down(switch) < 0.7
    assert longest_slow_down(planned) >= 1.0
    steps = np.diff(planned)
    assert steps.min() >= -PERIOD / 1.0 - 1e-9 or planned[np.argmin(steps) + 1] == 0.0


def test_configuration_is_validated():
    with pytest.raises(ValueError, match="slow_down_time"):
        SafetyConfig(slow_down_time=-1.0).validate()
    with pytest.raises(ValueError, match="stop_before_contact"):
        SafetyConfig(slow_down_time=1.0, semantics="keep_out").validate()
    with pytest.raises(ValueError, match="slow_down_slices"):
        SafetyConfig(slow_down_time=1.0, slow_down_slices=0).validate()
    scenario = load_scenario()
    scenario.safety.slow_down_time = scenario.braking.stop_time
    with pytest.raises(ValueError, match="must exceed"):
        scenario.validate()
    with pytest.raises(ValueError, match="stop_time"):
        MotionCertifier(TABLE, KINEMATICS.clearance, BRAKING, PERIOD, slow_down_time=0.2)


def test_the_predictor_adds_plan_slices_after_the_stopping_horizon():
    model = HumanModel()
    predictor = OccupancyPredictor(model, 0.5, 0.04, slices=4, plan_horizon=1.2,
                                   plan_slices=3)
    p = np.zeros(12)
    p[:2] = 2.0, 0.5
    p[[7, 11]] = np.pi
    occupancy = predictor.predict(HumanConfigurations(configurations=p[None], times=(0.9,),
                                             ids=(0,)), 1.0)
    times = np.array([s.time for s in occupancy.slices])
    # On the clock's grids: multiples of 0.54 / 4 after 1 up to the first at or after
    # 1.54 (1.62), then multiples of 0.7 / 3 up to the first at or after 1.62 + 0.7.
    assert np.allclose(times, np.r_[0.135 * np.arange(8, 13), 0.7 / 3 * np.arange(7, 11)])
    assert occupancy.polytopes is occupancy.slices[4].polytopes  # the stopping horizon's
    reach = [max(float(np.linalg.norm(poly.vertices[:, :2] - p[:2], axis=1).max())
                 for poly in s.polytopes) for s in occupancy.slices]
    assert np.all(np.diff(reach) > 0.0)  # each later slice reaches farther
    with pytest.raises(ValueError, match="plan_horizon"):
        OccupancyPredictor(model, 0.5, 0.04, plan_horizon=0.5, plan_slices=2)


def test_the_station_predicts_the_plan_slices_the_scenario_asks_for():
    from pydrake.systems.analysis import Simulator

    from hrc_drake.station import build_diagram

    scenario = load_scenario()
    scenario.safety.slow_down_time = 0.6
    scenario.validate()
    diagram, handles = build_diagram(scenario)
    simulator = Simulator(diagram)
    simulator.Initialize()
    simulator.AdvanceTo(0.1)
    context = handles.predictor.GetMyContextFromRoot(simulator.get_context())
    occupancy = handles.predictor.GetOutputPort("occupancy").Eval(context)
    times = np.array([s.time for s in occupancy.slices]) - context.get_time()
    safety = scenario.safety
    whole = next(k for k, s in enumerate(occupancy.slices)
                 if s.polytopes is occupancy.polytopes)
    assert whole + 1 in (safety.slices, safety.slices + 1)  # on the grid: K or K + 1
    assert len(times) - whole - 1 in (safety.slow_down_slices, safety.slow_down_slices + 1)
    longer = 0.6 - scenario.braking.stop_time  # at least that far, on its grid
    assert times[whole] + longer - 1e-9 <= times[-1] < times[whole] + longer * (
        1 + 1 / safety.slow_down_slices)
    scaling = handles.speed_law.GetMyContextFromRoot(simulator.get_context())
    assert handles.speed_law.GetOutputPort("commanded_override").Eval(scaling)[0] > 0.0


def test_the_shipped_slow_down_variant_is_the_case_study_with_a_plan():
    from hrc_drake.paths import model_file

    variant = load_scenario(model_file("scenarios/case_study_slow_down.yaml"))
    case_study = load_scenario()
    assert variant.safety.slow_down_time == 0.6
    variant.safety.slow_down_time = 0.0
    variant.name, variant.based_on = case_study.name, case_study.based_on
    assert variant == case_study  # nothing else differs
