"""The speed laws as systems: one factory, the same outputs, wired by build_diagram, fail safe."""

import copy
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from hrc_drake import runner
from hrc_drake.human.model import HumanModel
from hrc_drake.human.poses import HumanConfigurations
from hrc_drake.robot.braking import BrakingConfig
from hrc_drake.robot.irb140 import make_irb140_plant
from hrc_drake.robot.segments import SegmentKinematics, load_segments
from hrc_drake.safety import SafetyConfig
from hrc_drake.safety.ssm import SsmConfig, ssm_speed_scaling
from hrc_drake.scenario import load_scenario
from hrc_drake.station import build_diagram
from hrc_drake.systems.full_speed import FullSpeed
from hrc_drake.systems.speed_laws import LAWS, make_speed_law, robot_base_axis
from hrc_drake.systems.speed_scaling import SpeedScaling
from hrc_drake.systems.ssm_speed_scaling import SsmSpeedScaling
from hrc_drake.systems.zone_speed_scaling import ZoneSpeedScaling

OUTPUTS = ["commanded_override", "min_distance", "binding"]
INPUTS = {
    "occupancy": ["occupancy", "q", "v_nominal", "tau", "controller_state"],
    "ssm": ["measured_configurations", "q", "v_nominal"],
    "zone": ["measured_configurations"],
    "none": [],
}
CLASSES = {"occupancy": SpeedScaling, "ssm": SsmSpeedScaling, "zone": ZoneSpeedScaling,
           "none": FullSpeed}


@pytest.fixture(scope="module")
def scenario():
    return load_scenario()


@pytest.fixture(scope="module")
def kinematics(scenario):
    return SegmentKinematics(make_irb140_plant(), load_segments(), scenario.safety.margin)


def ports(system, kind):
    count = getattr(system, f"num_{kind}_ports")()
    getter = getattr(system, f"get_{kind}_port")
    return [getter(i).get_name() for i in range(count)]


@pytest.mark.parametrize("law", LAWS)
def test_factory_gives_each_law_with_speed_scalings_outputs(scenario, kinematics, law):
    chosen = copy.deepcopy(scenario)
    chosen.safety.law = law
    system = make_speed_law(chosen, kinematics, chosen.human_model())
    assert type(system) is CLASSES[law]
    assert ports(system, "output") == OUTPUTS
    assert ports(system, "input") == INPUTS[law]


def test_zone_radius_and_axis_come_from_the_scenario(scenario, kinematics):
    chosen = copy.deepcopy(scenario)
    chosen.safety.law = "zone"
    assert np.allclose(robot_base_axis(), [0.0, 0.0])
    assert math.isclose(make_speed_law(chosen, kinematics, chosen.human_model()).radius, 2.46)
    chosen.safety.zone.radius = 3.1
    assert make_speed_law(chosen, kinematics, chosen.human_model()).radius == 3.1


def test_unknown_law_is_refused_naming_the_field():
    with pytest.raises(ValueError, match=r"safety\.law must be one of"):
        SafetyConfig(law="fast").validate("safety")
    with pytest.raises(ValueError, match=r"safety\.ssm\.intrusion_distance"):
        config = SafetyConfig()
        config.ssm.intrusion_distance = -1.0
        config.validate("safety")


@pytest.mark.parametrize("law", ["ssm", "zone", "none"])
def test_build_diagram_wires_every_law_and_the_robot_moves(scenario, law):
    chosen = copy.deepcopy(scenario)
    chosen.safety.law = law
    diagram, handles = build_diagram(chosen)
    simulator = Simulator(diagram)
    simulator.Initialize()
    simulator.AdvanceTo(2.0)
    log = handles.logger.log(simulator.get_context())
    # The worker waits at the door (6 m): every law lets the robot run.
    assert log["delta_commanded"][-1] == 1.0
    assert log["tau"][-1] > 0.5


def test_full_speed_outputs():
    system = FullSpeed()
    context = system.CreateDefaultContext()
    assert system.GetOutputPort("commanded_override").Eval(context)[0] == 1.0
    assert system.GetOutputPort("min_distance").Eval(context)[0] == math.inf
    assert list(system.GetOutputPort("binding").Eval(context)) == [-1.0, -1.0, -1.0]


def make_ssm(kinematics):
    system = SsmSpeedScaling(kinematics, HumanModel(), SafetyConfig(law="ssm"), BrakingConfig(),
                             0.004)
    return system, system.CreateDefaultContext()


def ssm_step(system, context, poses, t=1.0, q=None, v=None):
    context.SetTime(t)
    system.GetInputPort("measured_configurations").FixValue(context, poses)
    system.GetInputPort("q").FixValue(context, np.zeros(6) if q is None else q)
    system.GetInputPort("v_nominal").FixValue(context, np.full(6, 0.5) if v is None else v)
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    return (system.GetOutputPort("commanded_override").Eval(context)[0],
            system.GetOutputPort("min_distance").Eval(context)[0],
            list(system.GetOutputPort("binding").Eval(context)))


def standing(x, measured):
    p = np.zeros(12)
    p[0], p[2], p[7], p[11] = x, np.pi, np.pi, np.pi
    return HumanConfigurations(p[None], np.array([measured]))


def test_ssm_system_is_the_maths_on_the_models_keypoints(kinematics):
    system, context = make_ssm(kinematics)
    poses = standing(2.0, 0.95)
    delta, distance, binding = ssm_step(system, context, poses)
    model = HumanModel()
    keypoints = np.array(list(model.keypoints(poses.configurations[0]).values()))
    # T_r = the braking latency (25 periods of 4 ms) + the age (0.05 s) + one period.
    reaction = np.full(len(keypoints), 0.1 + 0.05 + 0.004)
    r_a, r_b, J_a, J_b = kinematics.evaluate(np.zeros(6))
    expected = ssm_speed_scaling(r_a, r_b, J_a, J_b, kinematics.radii, np.full(6, 0.5),
                                 keypoints, reaction, 0.3, SafetyConfig().ssm)
    assert 0.0 < expected.delta < 1.0
    assert math.isclose(delta, expected.delta, rel_tol=1e-9)
    assert math.isclose(distance, expected.min_distance, rel_tol=1e-9)
    assert binding == [expected.binding[0], -1.0, -1.0]


def test_ssm_system_fails_safe(kinematics):
    system, context = make_ssm(kinematics)
    assert ssm_step(system, context, standing(6.0, 0.95))[0] == 1.0
    assert ssm_step(system, context, HumanConfigurations.invalid())[0] == 0.0
    assert ssm_step(system, context, standing(6.0, 1.5))[0] == 0.0  # from the future
    assert ssm_step(system, context, standing(6.0, 0.95), q=np.full(6, np.nan))[0] == 0.0
    assert ssm_step(system, context, HumanConfigurations())[0] == 1.0  # nobody in the cell
    unconnected = make_ssm(kinematics)
    unconnected[1].SetDiscreteState(unconnected[0].EvalUniquePeriodicDiscreteUpdate(
        unconnected[1]))
    assert unconnected[0].GetOutputPort("commanded_override").Eval(unconnected[1])[0] == 0.0


def test_ssm_restart_delay_holds_a_stopped_robot_until_the_later_separation_holds(
        kinematics):
    """``ssm.restart_delay``: after a stop, delta stays 0 while S_p holds now but not with each
    T_r longer by the delay; a moving robot takes the law's delta as before; off (0, the
    default) it restarts at once."""
    model = HumanModel()
    r_a, r_b, J_a, J_b = kinematics.evaluate(np.zeros(6))

    def deltas(x):
        p = standing(x, 0.95).configurations[0]
        keypoints = np.array(list(model.keypoints(p).values()))
        reaction = np.full(len(keypoints), 0.1 + 0.05 + 0.004)
        return [ssm_speed_scaling(r_a, r_b, J_a, J_b, kinematics.radii, np.full(6, 0.5),
                                  keypoints, reaction + extra, 0.3, SafetyConfig().ssm).delta
                for extra in (0.0, 0.1)]

    held = next(x for x in np.arange(1.0, 3.0, 0.01) if deltas(x)[0] > 0.0)
    assert deltas(held)[1] == 0.0  # within v_h * 0.1 s = 0.16 m of the boundary
    free = next(x for x in np.arange(held, 3.0, 0.01) if deltas(x)[1] > 0.0)
    config = SafetyConfig(law="ssm", ssm=SsmConfig(restart_delay=0.1))
    system = SsmSpeedScaling(kinematics, model, config, BrakingConfig(), 0.004)
    context = system.CreateDefaultContext()  # starts stopped (delta 0)
    assert ssm_step(system, context, standing(held, 0.95))[0] == 0.0
    assert ssm_step(system, context, standing(free, 0.95))[0] > 0.0  # restarts
    moving = ssm_step(system, context, standing(held, 0.95))[0]
    assert math.isclose(moving, deltas(held)[0], rel_tol=1e-9)  # moving: no hysteresis
    plain, plain_context = make_ssm(kinematics)
    assert math.isclose(ssm_step(plain, plain_context, standing(held, 0.95))[0],
                        deltas(held)[0], rel_tol=1e-9)


def test_run_refuses_the_none_law(tmp_path):
    scenario_text = load_scenario_text().replace("safety: {}", "safety: {law: none}")
    (tmp_path / "cell.yaml").write_text(scenario_text)
    (tmp_path / "deploy.yaml").write_text("based_on: cell.yaml\nhardware: {}\n")
    with pytest.raises(ValueError, match="hrc-drake run` refuses it"):
        runner.load_deployment(tmp_path / "deploy.yaml")
    (tmp_path / "cell.yaml").write_text(scenario_text.replace("law: none", "law: ssm"))
    scenario = runner.load_deployment(tmp_path / "deploy.yaml")
    assert scenario.safety.law == "ssm"


def load_scenario_text():
    from hrc_drake.paths import model_file

    text = model_file("scenarios/case_study.yaml").read_text()
    assert "safety: {}" in text
    return text.replace("segments_file: irb140/segments.yaml",
                        f"segments_file: {model_file('irb140/segments.yaml')}")
