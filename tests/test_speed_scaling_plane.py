"""The SpeedScaling LeafSystem with the default plane rows: the certificate's inputs (the
path parameter, the controller's delay line), slices, hysteresis from rest, fail safe."""

import numpy as np
import pytest

from hrc_drake.human.polytope import Occupancy, OccupancySlice, Polytope
from hrc_drake.robot.braking import BrakingConfig
from hrc_drake.robot.irb140 import make_irb140_plant
from hrc_drake.robot.path import load_path_config, make_path
from hrc_drake.robot.segments import SegmentKinematics, load_segments
from hrc_drake.safety import SafetyConfig
from hrc_drake.systems.speed_scaling import SpeedScaling

PERIOD = 0.004
BRAKING = BrakingConfig()
PENDING = BRAKING.delay_steps(PERIOD)
KINEMATICS = SegmentKinematics(make_irb140_plant(), load_segments(), margin=0.05)
PATH = make_path(load_path_config())
SYSTEM = SpeedScaling(KINEMATICS, SafetyConfig(solver="closed_form"), PERIOD, (), PATH, BRAKING)
TAU = 3.8  # between the rack and the box: the arm moves fast


def tool_end(tau):
    _, r_b, _, _ = KINEMATICS.evaluate(PATH.value(tau).ravel())
    return r_b[-1]


def ahead(distance):
    """A small box ``distance`` m ahead of the tool, where the path takes it."""
    direction = tool_end(TAU + 0.05) - tool_end(TAU)
    centre = tool_end(TAU) + distance * direction / np.linalg.norm(direction)
    corners = np.array(np.meshgrid(*[[-0.03, 0.03]] * 3, indexing="ij")).reshape(3, -1).T
    return Polytope("forearm_right", centre + corners, human=0)


def fix(context, polytopes=(), applied=1.0, command=None, slices=6, tau=TAU, valid=True,
        approach=None, system=SYSTEM):
    """Inputs at ``tau`` with the controller at ``applied`` (its delay line full of it).
    ``approach`` (distance m, speed m/s): instead of ``polytopes``, a box ahead of the tool
    that comes closer at that speed from slice to slice (a person walking in)."""
    times = 0.09 * (np.arange(slices) + 1)
    if approach is None:
        layers = tuple(OccupancySlice(t, tuple(polytopes)) for t in times)
    else:
        distance, speed = approach
        layers = tuple(OccupancySlice(t, (ahead(distance - speed * t),)) for t in times)
    occupancy = Occupancy(layers[-1].polytopes if layers else (), 0.55, valid, layers)
    system.GetInputPort("occupancy").FixValue(context, occupancy)
    system.GetInputPort("q").FixValue(context, PATH.value(tau).ravel())
    system.GetInputPort("v_nominal").FixValue(context, PATH.derivative().value(tau).ravel())
    system.GetInputPort("tau").FixValue(context, [tau])
    system.GetInputPort("controller_state").FixValue(context, np.full(1 + PENDING, applied))
    state = context.get_mutable_discrete_state_vector()
    state.SetAtIndex(0, applied if command is None else command)
    state.SetAtIndex(2, float(applied == 0.0))


def step(context, system=SYSTEM):
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    return (system.GetOutputPort("commanded_override").Eval(context)[0],
            system.GetOutputPort("min_distance").Eval(context)[0],
            tuple(system.GetOutputPort("binding").Eval(context)))


def test_ports_and_initial_state():
    assert [SYSTEM.get_input_port(i).get_name() for i in range(5)] == [
        "occupancy", "q", "v_nominal", "tau", "controller_state"]
    assert SYSTEM.GetInputPort("controller_state").size() == 1 + PENDING
    context = SYSTEM.CreateDefaultContext()
    assert SYSTEM.GetOutputPort("commanded_override").Eval(context)[0] == 0.0  # starts stopped


def test_an_empty_cell_rises_from_rest_at_the_rise_rate_and_runs_at_one():
    context = SYSTEM.CreateDefaultContext()
    fix(context, applied=0.0)
    delta, distance, binding = step(context)
    assert delta == pytest.approx(2.0 * PERIOD)  # max_rise_rate 2 /s from rest
    assert distance == np.inf and binding == (-1.0, -1.0, -1.0)
    fix(context, applied=1.0)
    assert step(context)[0] == 1.0


def test_an_obstacle_ahead_stops_the_robot_in_time_and_names_its_slice():
    context = SYSTEM.CreateDefaultContext()
    fix(context, [ahead(3.0)])
    assert step(context)[0] == 1.0
    # At full speed the delay line alone carries the tool ~5 cm: 0.2 m ahead is too close
    # for any command, so 0 (the stop certified before) with the slice that broke.
    fix(context, [ahead(0.2)])
    delta, distance, binding = step(context)
    assert delta == 0.0
    assert binding[0] == 3.0 and binding[1] == 0.0 and binding[2] >= 0.0
    assert 0.0 < distance < 0.2 - KINEMATICS.clearance[3]
    # At half speed the same obstacle leaves room: the robot goes on (rise-limited).
    fix(context, [ahead(0.2)], applied=0.5)
    assert step(context)[0] == pytest.approx(0.5 + 2.0 * PERIOD)


def restart(context, approach, applied=0.0, stopped=True, system=SYSTEM):
    """One step from a stop (command 0) with an approaching box; the command."""
    fix(context, applied=applied, command=0.0, approach=approach, system=system)
    context.get_mutable_discrete_state_vector().SetAtIndex(2, float(stopped))
    return step(context, system)[0]


# 0.9 m ahead, coming at 3 m/s: the slice a restart from rest meets (0.1-0.18 s) holds the
# box 0.36 m ahead, room for a creep; the next slice (0.27 s), 0.09 m, none.
TOO_SOON = (0.9, 3.0)


def test_after_a_stop_it_restarts_only_if_certified_one_slice_later():
    context = SYSTEM.CreateDefaultContext()
    assert restart(context, TOO_SOON, stopped=False) > 0.0  # the motion itself is certified
    assert restart(context, TOO_SOON) == 0.0  # but not had it begun restart_delay later
    assert context.get_discrete_state_vector().GetAtIndex(2) == 1.0
    assert restart(context, (TOO_SOON[0] + 0.5, TOO_SOON[1])) > 0.0  # room: released


def test_the_restart_delay_zero_turns_the_hysteresis_off():
    system = SpeedScaling(KINEMATICS, SafetyConfig(solver="closed_form", restart_delay=0.0),
                          PERIOD, (), PATH, BRAKING)
    assert restart(system.CreateDefaultContext(), TOO_SOON, system=system) > 0.0


def test_after_a_stop_it_waits_while_the_delay_line_still_moves_it():
    """A creep's own overrides still in the delay line do not release the hysteresis:
    released there, the robot restarted and stopped again every 0.1 s beside a worker."""
    context = SYSTEM.CreateDefaultContext()
    creep = 0.03
    assert restart(context, TOO_SOON, applied=creep, stopped=False) > 0.0
    assert restart(context, TOO_SOON, applied=creep) == 0.0


@pytest.mark.parametrize("case", ["no controller state", "nan tau", "invalid occupancy",
                                  "nan vertices", "short horizon"])
def test_failures_give_zero(case):
    context = SYSTEM.CreateDefaultContext()
    fix(context, [ahead(3.0)])
    assert step(context)[0] == 1.0
    if case == "no controller state":
        fresh = SYSTEM.CreateDefaultContext()
        for name in ("occupancy", "q", "v_nominal", "tau"):
            port = SYSTEM.GetInputPort(name)
            port.FixValue(fresh, port.Eval(context))
        fresh.get_mutable_discrete_state_vector().SetAtIndex(0, 1.0)
        context = fresh
    elif case == "nan tau":
        SYSTEM.GetInputPort("tau").FixValue(context, [np.nan])
    elif case == "invalid occupancy":
        fix(context, [ahead(3.0)], valid=False)
    elif case == "nan vertices":
        fix(context, [Polytope("head", np.full((4, 3), np.nan), human=0)])
    elif case == "short horizon":
        occupancy = SYSTEM.GetInputPort("occupancy").Eval(context)
        SYSTEM.GetInputPort("occupancy").FixValue(
            context, Occupancy(occupancy.polytopes, 0.3, True, occupancy.slices))
    delta, _, binding = step(context)
    assert delta == 0.0 and binding[:2] == (-1.0, -1.0)
    assert context.get_discrete_state_vector().GetAtIndex(2) == 1.0


def test_plane_rows_need_the_path_and_the_braking():
    with pytest.raises(ValueError, match="path and the braking"):
        SpeedScaling(KINEMATICS, SafetyConfig(), PERIOD)
    with pytest.raises(ValueError, match="semantics"):
        SafetyConfig(rows="paper").validate()
