"""The stop zone: its ISO 13855 radius, the keypoint test, and the system's fail-safes."""

import math

import numpy as np

from hrc_drake.human.model import HumanModel
from hrc_drake.human.poses import HumanConfigurations
from hrc_drake.safety.zone import ZoneConfig, zone_speed_scaling
from hrc_drake.systems.zone_speed_scaling import ZoneSpeedScaling


def test_default_radius_is_reach_plus_walking_during_the_stop_plus_reach_through():
    # ISO 13855: S = K T + C, from the edge of the robot's reach: 0.81 + 1.6 * 0.5 + 0.85.
    assert math.isclose(ZoneConfig().zone_radius(0.5), 2.46, rel_tol=1e-12)
    assert math.isclose(ZoneConfig().zone_radius(0.4), 0.81 + 0.64 + 0.85, rel_tol=1e-12)
    assert ZoneConfig(radius=3.0).zone_radius(0.5) == 3.0


def test_any_keypoint_inside_stops_height_does_not_matter():
    axis = (0.0, 0.0)
    inside = np.array([[5.0, 0.0, 1.0], [2.0, 1.0, 0.1]])  # hypot(2, 1) = 2.236 < 2.46
    assert zone_speed_scaling(inside, axis, 2.46)[0] == 0.0
    outside = np.array([[5.0, 0.0, 1.0], [2.2, 1.2, 1.8]])  # hypot = 2.506
    delta, margin = zone_speed_scaling(outside, axis, 2.46)
    assert delta == 1.0 and math.isclose(margin, math.hypot(2.2, 1.2) - 2.46)
    # The axis is the robot base's, wherever that is.
    assert zone_speed_scaling(outside, (0.5, 0.5), 2.46)[0] == 0.0


def test_nobody_runs_and_bad_keypoints_stop():
    assert zone_speed_scaling(np.zeros((0, 3)), (0, 0), 2.46) == (1.0, math.inf)
    assert zone_speed_scaling(np.array([[np.nan, 9.0, 1.0]]), (0, 0), 2.46) == (0.0, 0.0)


def make_system(**kw):
    args = dict(radius=2.46, axis_xy=(0.0, 0.0), period=0.004, human_speed=1.6,
                covered_age=0.1)
    args.update(kw)
    system = ZoneSpeedScaling(HumanModel(), **args)
    return system, system.CreateDefaultContext()


def step(system, context, poses, t=1.0):
    context.SetTime(t)
    system.GetInputPort("measured_configurations").FixValue(context, poses)
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    return system.GetOutputPort("commanded_override").Eval(context)[0]


def standing(x, measured):
    p = np.zeros(12)
    p[0], p[2], p[7], p[11] = x, np.pi, np.pi, np.pi
    return HumanConfigurations(p[None], np.array([measured]))


def test_system_stops_inside_runs_outside_and_grows_with_a_stale_measurement():
    system, context = make_system()
    # The keypoints reach ~0.2 m in front of the pelvis (hands, feet): 3.0 m is clear.
    assert step(system, context, standing(3.0, 0.95)) == 1.0
    assert step(system, context, standing(2.4, 0.95)) == 0.0
    # Measured 0.6 s ago, 0.5 s more than R covers: the zone grows by 1.6 * 0.5 = 0.8 m.
    assert step(system, context, standing(3.0, 0.4)) == 0.0


def test_system_fails_safe():
    system, context = make_system()
    assert step(system, context, standing(4.0, 0.95)) == 1.0
    assert step(system, context, HumanConfigurations.invalid()) == 0.0
    assert step(system, context, standing(4.0, 0.95)) == 1.0
    assert step(system, context, standing(4.0, 1.5)) == 0.0  # a measurement from the future
    assert step(system, context, HumanConfigurations()) == 1.0  # an empty cell
    unconnected, fresh = make_system()
    fresh.SetDiscreteState(unconnected.EvalUniquePeriodicDiscreteUpdate(fresh))
    assert unconnected.GetOutputPort("commanded_override").Eval(fresh)[0] == 0.0
