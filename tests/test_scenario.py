import copy

import numpy as np
import pytest

from hrc_drake.paths import model_file
from hrc_drake.robot.path import load_path_config
from hrc_drake.scenario import (
    BoxObstacle,
    HardwareConfig,
    HumanWaypoint,
    Scenario,
    load_scenario,
)


@pytest.fixture(scope="module")
def case_study():
    return load_scenario()


def test_case_study_loads_and_validates(case_study):
    assert case_study.name == "case_study"
    assert case_study.control_period == 0.004
    assert case_study.irc5.enabled is False
    assert 40.0 <= case_study.duration <= 60.0
    assert [h.name for h in case_study.humans] == ["worker"]
    assert case_study.output_path().as_posix() == "outputs/case_study"


def test_case_study_path_is_the_robot_helpers_path(case_study):
    reference = load_path_config()
    assert case_study.path.waypoints_deg == reference.waypoints_deg
    assert case_study.path.times == reference.times
    assert case_study.path.cycle_time == reference.cycle_time


def test_waypoint_angles_are_degrees_in_the_file():
    waypoint = HumanWaypoint(time=0.0, p=[1.0, 2.0, 180.0, 90.0] + [10.0] * 8)
    p = waypoint.configuration()
    np.testing.assert_allclose(p[:2], [1.0, 2.0])
    np.testing.assert_allclose(p[2:4], [np.pi, np.pi / 2])
    np.testing.assert_allclose(p[4:], np.radians(10.0))


def test_script_interpolates_between_waypoints(case_study):
    motion = case_study.humans[0].motion()
    times = motion.times
    middle = 0.5 * (times[1] + times[2])
    np.testing.assert_allclose(
        motion(middle), 0.5 * (motion.configurations[1] + motion.configurations[2])
    )


def test_unknown_keys_are_rejected(tmp_path):
    text = model_file("scenarios/case_study.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("control_period: 0.004", "control_period: 0.004\ncontrol_perod: 1"))
    with pytest.raises(RuntimeError, match="control_perod"):
        load_scenario(bad)


def test_bad_value_in_a_file_names_the_field(tmp_path):
    text = model_file("scenarios/case_study.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("  rate: 30.0", "  rate: -30.0"))
    with pytest.raises(ValueError, match=r"scenario\.sensor\.rate"):
        load_scenario(bad)


@pytest.mark.parametrize(
    "edit, field",
    [
        (lambda s: setattr(s.safety, "stopping_time", -1.0), r"scenario\.safety\.stopping_time"),
        (lambda s: setattr(s, "control_period", 0.0), r"scenario\.control_period"),
        (lambda s: setattr(s.sensor, "latency", -0.1), r"scenario\.sensor\.latency"),
        (lambda s: setattr(s.human, "base_model", "teleport"), r"scenario\.human\.base_model"),
        (lambda s: setattr(s.braking, "stop_time", 5.0), r"scenario\.braking"),
        (lambda s: setattr(s, "duration", 0.0), r"scenario\.duration"),
        (lambda s: setattr(s.irc5, "port", 0), r"scenario\.irc5\.port"),
        (lambda s: setattr(s.humans[0].waypoints[1], "time", -5.0), r"humans\[0\]\.waypoints\[1\]"),
        (lambda s: setattr(s.humans[0].waypoints[0], "p", [0.0] * 11), r"waypoints\[0\]\.p"),
        (
            lambda s: s.static_obstacles.append(BoxObstacle("wall", [0, 0, 0], [1, 0, 1])),
            r"static_obstacles\[3\]\.size",
        ),
    ],
)
def test_validate_names_the_field(case_study, edit, field):
    scenario = copy.deepcopy(case_study)
    edit(scenario)
    with pytest.raises(ValueError, match=field):
        scenario.validate()


def _with_waypoints(case_study, *waypoints):
    scenario = copy.deepcopy(case_study)
    scenario.humans[0].waypoints = [HumanWaypoint(t, list(p)) for t, p in waypoints]
    return scenario


STANDING = [0.0, 0.0, 0.0, 0.0, 0, 0, 0, 170, 0, 0, 0, 170]


def test_script_faster_than_the_model_is_refused(case_study):
    fast = list(STANDING)
    fast[0] = 2.5  # 2.5 m in 1 s: above v_max = 2.07 m/s
    scenario = _with_waypoints(case_study, (0.0, STANDING), (1.0, fast))
    with pytest.raises(ValueError, match="v_max"):
        scenario.validate()
    bend = list(STANDING)
    bend[3] = 90.0  # 90 deg of torso flexion in 0.2 s: above rho_rate_max
    scenario = _with_waypoints(case_study, (0.0, STANDING), (0.2, bend))
    with pytest.raises(ValueError, match="p\\[3\\]"):
        scenario.validate()


def test_script_outside_the_joint_limits_is_refused(case_study):
    bad = list(STANDING)
    bad[3] = 100.0  # rho above 90 deg, (16)
    scenario = _with_waypoints(case_study, (0.0, STANDING), (5.0, bad))
    with pytest.raises(ValueError, match="joint limits"):
        scenario.validate()


def test_unicycle_must_walk_forwards(case_study):
    sideways = list(STANDING)
    sideways[1] = 1.0  # along +y while facing +x
    scenario = _with_waypoints(case_study, (0.0, STANDING), (2.0, sideways))
    with pytest.raises(ValueError, match="forwards"):
        scenario.validate()
    scenario.human.base_model = "omnidirectional"
    scenario.validate()


def test_case_study_script_is_within_the_model(case_study):
    """The shipped script's rates, checked independently of validate()."""
    model_rates = case_study.human.limits
    rates = case_study.humans[0].motion().rates()
    assert np.all(np.hypot(rates[:, 0], rates[:, 1]) <= model_rates.v_max)
    assert np.all(np.abs(rates[:, 2]) <= model_rates.omega_max)
    assert np.all(np.abs(rates[:, 3]) <= model_rates.rho_rate_max)


def test_box_obstacle_polytope():
    box = BoxObstacle("table", [1.0, 0.0, 0.5], [2.0, 1.0, 1.0])
    polytope = box.polytope()
    assert polytope.human is None and polytope.limb == "table"
    np.testing.assert_allclose(polytope.vertices.min(axis=0), [0.0, -0.5, 0.0])
    np.testing.assert_allclose(polytope.vertices.max(axis=0), [2.0, 0.5, 1.0])
    assert polytope.faces.shape == (12, 3)


def test_default_scenario_object_validates_without_humans():
    scenario = Scenario(path=load_path_config())
    scenario.validate()


def test_motion_aware_prediction_is_off_by_default_and_its_limits_are_checked(tmp_path):
    scenario = load_scenario()
    assert scenario.human.motion_aware.enabled is False
    assert scenario.human.motion_aware.acceleration_limit == 12.0
    text = model_file("scenarios/case_study.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("\nhuman:\n", "\nhuman:\n  motion_aware: {enabled: true, "
                                "acceleration_limit: 6.0}\n", 1))
    with pytest.raises(ValueError, match=r"scenario\.human\.motion_aware\.acceleration_limit"):
        load_scenario(bad)
    good = tmp_path / "good.yaml"
    good.write_text(text.replace("\nhuman:\n", "\nhuman:\n  motion_aware: {enabled: true}\n", 1))
    assert load_scenario(good).human.motion_aware.enabled is True


def test_occupancy_sweep_settings_load_from_the_scenario_and_are_checked(tmp_path):
    assert load_scenario().human.sweep.sample_up_to == 600
    text = model_file("scenarios/case_study.yaml").read_text()
    good = tmp_path / "good.yaml"
    good.write_text(text.replace("\nhuman:\n", "\nhuman:\n  sweep: {sample_up_to: 150}\n", 1))
    assert load_scenario(good).human.sweep.sample_up_to == 150
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("\nhuman:\n", "\nhuman:\n  sweep: {pruning_normals: 4}\n", 1))
    with pytest.raises(ValueError, match=r"scenario\.human\.sweep\.pruning_normals"):
        load_scenario(bad)


def test_based_on_starts_from_the_other_file_and_replaces_what_is_given(tmp_path):
    base = tmp_path / "cell.yaml"
    base.write_text(model_file("scenarios/case_study.yaml").read_text().replace(
        "segments_file: irb140/segments.yaml",
        f"segments_file: {model_file('irb140/segments.yaml')}"))
    (tmp_path / "variant.yaml").write_text(
        "based_on: cell.yaml\nname: variant\nsafety: {margin: 0.08}\nhumans: []\n")
    variant, case_study = load_scenario(tmp_path / "variant.yaml"), load_scenario()
    assert variant.name == "variant" and variant.humans == []
    assert variant.safety.margin == 0.08  # replaced, key by key ...
    assert variant.safety.stopping_time == case_study.safety.stopping_time  # ... the rest kept
    assert variant.path == case_study.path and variant.hardware is None
    (tmp_path / "loop.yaml").write_text("based_on: loop.yaml\n")
    with pytest.raises(ValueError, match="already in the chain"):
        load_scenario(tmp_path / "loop.yaml")
    (tmp_path / "dangling.yaml").write_text("based_on: nowhere.yaml\n")
    with pytest.raises(FileNotFoundError, match="based_on: no scenario file"):
        load_scenario(tmp_path / "dangling.yaml")


def test_duration_zero_only_with_hardware(case_study):
    scenario = copy.deepcopy(case_study)
    scenario.duration = 0.0
    with pytest.raises(ValueError, match="scenario.duration must be > 0"):
        scenario.validate()
    scenario.hardware = HardwareConfig()
    scenario.validate()  # a deployment runs until Ctrl-C
