"""The SpeedScaling LeafSystem with the paper's rows (keep_out): ports, discrete state,
hysteresis, rise limit, fail safe. The default plane rows: tests/test_speed_scaling_plane.py."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from hrc_drake.human.polytope import Occupancy, Polytope
from hrc_drake.safety import SafetyConfig
from hrc_drake.systems.speed_scaling import SpeedScaling

PERIOD = 0.004


def paper(**fields) -> SafetyConfig:
    """The paper's rows (11)-(14) with its semantics."""
    return SafetyConfig(rows="paper", semantics="keep_out", **fields)


class FakeKinematics:
    """Two vertical segments that translate with joints 1-3 (x, y, z), as SegmentKinematics."""

    names = ("lower", "upper")
    clearance = np.array([0.05, 0.05])
    num_positions = 6

    def __init__(self):
        self.calls = 0

    def evaluate(self, q):
        self.calls += 1
        offset = np.asarray(q)[:3]
        r_a = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.5]]) + offset
        J = np.zeros((2, 3, 6))
        J[:, :, :3] = np.eye(3)
        return r_a, r_a + [0.0, 0.0, 0.5], J, J.copy()


def box(x0, x1):
    vertices = np.array([[x, y, z] for x in (x0, x1) for y in (-0.2, 0.2) for z in (0.2, 0.6)])
    return Polytope("box", vertices)


def make(config=None, static=(), kinematics=None):
    config = config or paper(max_rise_rate=0.0, solver="closed_form")
    system = SpeedScaling(kinematics or FakeKinematics(), config, PERIOD, static)
    context = system.CreateDefaultContext()
    return system, context


def fix(system, context, polytopes=(), valid=True, v=(1.0, 0, 0, 0, 0, 0), q=None,
        horizon=0.5):
    occupancy = Occupancy(polytopes=tuple(polytopes), horizon=horizon, valid=valid)
    system.GetInputPort("occupancy").FixValue(context, occupancy)
    system.GetInputPort("q").FixValue(context, np.zeros(6) if q is None else np.asarray(q))
    system.GetInputPort("v_nominal").FixValue(context, np.asarray(v, dtype=float))
    return occupancy


def step(system, context):
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    return outputs(system, context)


def outputs(system, context):
    return (system.GetOutputPort("commanded_override").Eval(context)[0],
            system.GetOutputPort("min_distance").Eval(context)[0],
            tuple(system.GetOutputPort("binding").Eval(context)))


def test_ports_and_initial_state():
    system, context = make()
    assert [system.get_input_port(i).get_name() for i in range(5)] == \
        ["occupancy", "q", "v_nominal", "tau", "controller_state"]
    assert [system.get_output_port(i).get_name() for i in range(3)] == \
        ["commanded_override", "min_distance", "binding"]
    assert outputs(system, context) == (0.0, 0.0, (-1.0, -1.0, -1.0))  # starts stopped


def test_nobody_there_releases_to_one():
    system, context = make()
    fix(system, context)
    delta, distance, binding = step(system, context)
    assert delta == 1.0 and distance == np.inf and binding == (-1.0, -1.0, -1.0)


def test_near_box_limits_delta_and_names_the_binding_pair():
    system, context = make()
    fix(system, context, [box(5.0, 6.0), box(0.6, 0.9)])
    delta, distance, binding = step(system, context)
    expected = (0.6 - 0.05) ** 2 / (0.5 * 0.9)  # nearest 0.6 m, farthest vertex 0.9 m
    assert delta == pytest.approx(expected, abs=1e-9)
    assert distance == pytest.approx(0.55, abs=1e-9)
    assert binding[1] == 1.0


def test_hysteresis_holds_until_the_threshold_then_releases():
    system, context = make()  # threshold 0.15 m
    fix(system, context, [box(0.03, 0.5)])  # within the clearance: stop
    assert step(system, context)[0] == 0.0
    fix(system, context, [box(0.15, 0.5)])  # free distance 0.10 < 0.15: held at 0
    delta, distance, _ = step(system, context)
    assert delta == 0.0 and distance == pytest.approx(0.10, abs=1e-9)
    fix(system, context, [box(0.25, 0.6)])  # free distance 0.20 > 0.15: released
    delta, _, _ = step(system, context)
    assert delta == pytest.approx((0.25 - 0.05) ** 2 / (0.5 * 0.6), abs=1e-9)


def test_rise_rate_limits_the_resumption():
    config = paper(max_rise_rate=2.0, solver="clp")
    system, context = make(config)
    fix(system, context)
    values = [step(system, context)[0] for _ in range(3)]
    np.testing.assert_allclose(values, [0.008, 0.016, 0.024])
    fix(system, context, [box(0.03, 0.5)])
    assert step(system, context)[0] == 0.0  # drops at once


def test_static_obstacles_are_appended():
    table = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-0.4, -0.3)])
    system, context = make(static=[table])
    fix(system, context, [box(5.0, 6.0)], v=(0, 0, -1.0, 0, 0, 0))  # moving down
    delta, distance, binding = step(system, context)
    assert binding == (0.0, 1.0, -1.0)  # polytope 1: the table, after the occupancy's one
    assert distance == pytest.approx(0.25, abs=1e-9)
    with pytest.raises(ValueError, match="static_obstacles"):
        SpeedScaling(FakeKinematics(), paper(), PERIOD, [np.full((1, 3), np.nan)])


def test_prepared_obstacles_are_rebuilt_only_for_a_new_occupancy():
    """A cache entry of the Context, on the occupancy input: the same object over the
    steps of one occupancy, a new one for the next, one per Context."""
    system, context = make()
    fix(system, context, [box(0.6, 0.9)])
    step(system, context)
    entry = system._prepared
    assert system.get_cache_entry(entry.cache_index()).description() == "prepared obstacles"
    prepared = entry.Eval(context)
    step(system, context)
    assert entry.Eval(context) is prepared
    other = system.CreateDefaultContext()
    fix(system, other, [box(0.6, 0.9)])
    assert entry.Eval(other) is not prepared
    fix(system, context, [box(0.7, 0.9)])
    step(system, context)
    assert entry.Eval(context) is not prepared


@pytest.mark.parametrize(
    "case", ["invalid occupancy", "unconnected", "nan q", "nan v", "exception", "wrong type",
             "short horizon"])
def test_failures_give_zero_and_set_the_flag(case):
    kinematics = FakeKinematics()
    system, context = make(kinematics=kinematics)
    fix(system, context)
    assert step(system, context)[0] == 1.0  # running before the failure
    if case == "invalid occupancy":
        system.GetInputPort("occupancy").FixValue(context, Occupancy.invalid())
    elif case == "unconnected":
        context = system.CreateDefaultContext()
        system.GetInputPort("q").FixValue(context, np.zeros(6))
        system.GetInputPort("v_nominal").FixValue(context, np.zeros(6))
    elif case == "nan q":
        system.GetInputPort("q").FixValue(context, np.full(6, np.nan))
    elif case == "nan v":
        system.GetInputPort("v_nominal").FixValue(context, np.r_[np.nan, np.zeros(5)])
    elif case == "exception":
        kinematics.evaluate = lambda q: (_ for _ in ()).throw(RuntimeError("plant gone"))
    elif case == "wrong type":
        system.GetInputPort("occupancy").FixValue(context, "not an occupancy")
    elif case == "short horizon":  # predicted over 0.3 s, the robot needs 0.5 s to stop
        fix(system, context, [box(5.0, 6.0)], horizon=0.3)
    delta, distance, binding = step(system, context)
    assert delta == 0.0 and binding == (-1.0, -1.0, -1.0)
    state = context.get_discrete_state_vector().get_value()
    assert state[2] == 1.0  # stopped flag set


def test_runs_in_a_simulator():
    system, context = make(paper())
    simulator = Simulator(system)
    fix(system, simulator.get_mutable_context(), [box(0.6, 0.9)])
    simulator.AdvanceTo(0.1)  # rising at 2 /s from the initial stop
    output = system.GetOutputPort("commanded_override")
    assert output.Eval(simulator.get_context())[0] == pytest.approx(0.2, abs=1e-9)
    simulator.AdvanceTo(0.5)  # up to the LP's value
    assert output.Eval(simulator.get_context())[0] == pytest.approx(
        (0.6 - 0.05) ** 2 / (0.5 * 0.9), abs=1e-9)


def test_invalid_arguments_are_refused():
    with pytest.raises(ValueError, match="period"):
        SpeedScaling(FakeKinematics(), paper(), 0.0)
    with pytest.raises(ValueError, match="safety.stopping_time"):
        SpeedScaling(FakeKinematics(), paper(stopping_time=-1.0), PERIOD)


def test_with_the_irb140_segments():
    from hrc_drake.robot.irb140 import make_irb140_plant
    from hrc_drake.robot.segments import SegmentKinematics, load_segments

    kinematics = SegmentKinematics(make_irb140_plant(), load_segments(), margin=0.05)
    system, context = make(paper(max_rise_rate=0.0), kinematics=kinematics)
    q = np.radians([0.0, 30.0, -10.0, 0.0, 70.0, 0.0])
    v = np.radians([60.0, 0, 0, 0, 0, 0])  # axis 1 turning: the arm sweeps sideways
    fix(system, context, [box(3.0, 3.5)], v=v, q=q)
    assert step(system, context)[0] == 1.0
    r_a, r_b, _, _ = kinematics.evaluate(q)
    on_the_forearm = Polytope("hand", 0.5 * (r_a[1] + r_b[1]) + np.eye(3) * 0.05)
    fix(system, context, [on_the_forearm], v=v, q=q)
    delta, distance, binding = step(system, context)
    assert delta == 0.0 and distance == 0.0


@pytest.mark.parametrize("field, value", [("stopping_time", 0.0), ("margin", -0.1),
                                          ("hysteresis_threshold", np.nan),
                                          ("restart_delay", -0.1), ("restart_delay", np.inf),
                                          ("restart_delay", 0.5),  # = stopping_time
                                          ("max_rise_rate", -1.0), ("solver", "osqp")])
def test_config_validation_names_the_field(field, value):
    config = SafetyConfig(**{field: value})
    with pytest.raises(ValueError, match=f"safety.{field}"):
        config.validate()
