import copy

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import LeafSystem

from hrc_drake.human.poses import HumanConfigurations
from hrc_drake.scenario import HumanWaypoint, load_scenario
from hrc_drake.simulation import run_scenario
from hrc_drake.station import Hardware, build_diagram, stop_horizon


@pytest.fixture(scope="module")
def scenario():
    return load_scenario()


def test_simulation_diagram_has_every_system(scenario):
    diagram, handles = build_diagram(scenario)
    names = {system.get_name() for system in diagram.GetSystems()}
    for name in (
        "pose_source",
        "occupancy_predictor",
        "speed_law",
        "controller_response",
        "trajectory_source",
        "robot_pose",
        "scene_graph",
        "run_logger",
    ):
        assert name in names
    assert "irc5_output" not in names  # irc5.enabled is false in the case study
    assert handles.plant.num_positions() == 6
    # The certificate reads the controller's delay line and the path parameter.
    connections = {
        (sink.get_name(), sink.get_input_port(i).get_name()):
            (source.get_name(), source.get_output_port(o).get_name())
        for (sink, i), (source, o) in diagram.connection_map().items()}
    assert connections[("speed_law", "controller_state")] == (
        "controller_response", "controller_state")
    assert connections[("speed_law", "tau")] == ("trajectory_source", "tau")


def test_the_scenario_sweep_settings_reach_the_predictor(scenario):
    """Another sweep in the scenario is the one the Diagram predicts with: its polytopes
    differ from the default's on the same poses (the forearm's at short horizons)."""
    other = copy.deepcopy(scenario)
    other.human.sweep.sample_up_to = 150
    vertices = []
    for each in (scenario, other):
        diagram, _ = build_diagram(each)
        context = diagram.CreateDefaultContext()
        source = diagram.GetSubsystemByName("pose_source")
        poses = source.GetOutputPort("measured_configurations").Eval(
            source.GetMyContextFromRoot(context))
        occupancy = diagram.GetSubsystemByName("occupancy_predictor").predict(poses, 0.1)
        assert occupancy.valid
        vertices.append([polytope.vertices for polytope in occupancy.slices[0].polytopes])
    assert len(vertices[0]) == len(vertices[1]) > 0
    assert any(a.shape != b.shape or not np.allclose(a, b)
               for a, b in zip(*vertices, strict=True))


@pytest.mark.parametrize("law", ["occupancy", "ssm", "zone"])
def test_one_robot_plant_per_diagram(scenario, law, monkeypatch):
    """The SceneGraph's plant is the only IRB 140 built: the speed law, the logger and the
    zone's base axis read it."""
    import copy

    import hrc_drake.robot.irb140
    import hrc_drake.station

    loaded = []
    for module in (hrc_drake.robot.irb140, hrc_drake.station):
        original = module.add_irb140
        monkeypatch.setattr(module, "add_irb140",
                            lambda plant, *a, f=original: loaded.append(plant) or f(plant, *a))
    chosen = copy.deepcopy(scenario)
    chosen.safety.law = law
    _, handles = build_diagram(chosen)
    assert loaded == [handles.plant]
    assert handles.kinematics.plant is handles.plant
    assert handles.logger.kinematics is handles.kinematics


class EmptyCell(LeafSystem):
    """A stand-in live pose source: nobody in view, always valid."""

    def __init__(self):
        super().__init__()
        self.DeclareAbstractOutputPort(
            "measured_configurations",
            lambda: AbstractValue.Make(HumanConfigurations()),
            lambda context, output: output.set_value(HumanConfigurations()),
        )


class RecordingLink(LeafSystem):
    """A stand-in IRC5 output: records the command, asks tau to jump once to 2 s."""

    def __init__(self, period):
        super().__init__()
        self.DeclareVectorInputPort("commanded_override", 1)
        self.DeclareVectorOutputPort(
            "reported_tau", 1, lambda context, output: output.SetFromVector([2.0]))
        self.DeclareAbstractOutputPort(
            "reported_tau_is_new", lambda: AbstractValue.Make(False),
            lambda context, output: output.set_value(0.5 <= context.get_time() < 0.52))
        self.DeclarePeriodicPublishEvent(period, 0.0, self._record)
        self.commands = []

    def _record(self, context):
        self.commands.append(self.get_input_port(0).Eval(context)[0])


def test_hardware_replaces_the_simulated_parts(scenario):
    link = RecordingLink(scenario.control_period)
    diagram, handles = build_diagram(
        scenario, hardware=Hardware(pose_source=EmptyCell(), irc5_output=link)
    )
    assert handles.pose_source.get_name() == "pose_source"
    assert handles.irc5_output is link
    simulator = Simulator(diagram)
    simulator.AdvanceTo(1.0)
    assert len(link.commands) > 100
    assert link.commands[-1] == 1.0  # an empty cell: full speed commanded
    context = handles.trajectory_source.GetMyContextFromRoot(simulator.get_context())
    tau = handles.trajectory_source.GetOutputPort("tau").Eval(context)[0]
    assert tau > 2.0  # re-synchronised to 2 s at t = 0.5, then advanced
    assert handles.logger.log(simulator.get_context())["human_configurations"].shape[1] == 0


def test_meshcat_gets_robot_humans_and_cell(scenario, meshcat):
    diagram, handles = build_diagram(scenario, meshcat=meshcat)
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.1)
    assert meshcat.HasPath("hrc/cell")
    assert meshcat.HasPath("hrc/humans/0/thorax")
    assert meshcat.HasPath("hrc/occupancy")
    assert handles.visualizer is not None
    assert np.isfinite(handles.logger.log(simulator.get_context())["tcp_speed"]).all()


def test_irc5_enabled_sends_delta_to_a_simulated_controller(scenario):
    import copy

    from hrc_drake.irc5.simulated import SimulatedIrc5, SimulatedIrc5Config
    from hrc_drake.robot.path import make_path

    config = SimulatedIrc5Config(braking=scenario.braking, watchdog=0.5, duration=30.0)
    with SimulatedIrc5(make_path(scenario.path), config) as controller:
        enabled = copy.deepcopy(scenario)
        enabled.irc5.enabled = True
        enabled.irc5.port = controller.port
        diagram, handles = build_diagram(enabled)
        assert handles.irc5_output is not None
        # The controller's progress drives the PC's tau, as in a cell (wired the same way).
        connections = {
            (sink.get_name(), sink.get_input_port(i).get_name()):
                (source.get_name(), source.get_output_port(o).get_name())
            for (sink, i), (source, o) in diagram.connection_map().items()}
        for name in ("reported_tau", "reported_tau_is_new"):
            assert connections[("trajectory_source", name)] == ("irc5_output", name)
        simulator = Simulator(diagram)
        simulator.set_target_realtime_rate(1.0)  # the controller runs on the wall clock
        simulator.AdvanceTo(1.5)
        status = controller.status()
        assert status.accepted > 10
        # The worker is at the door: full speed commanded, and applied by the controller.
        assert status.last_command == pytest.approx(1.0)
        assert status.applied_override > 0.5


def _far_worker(scenario, duration=2.0):
    """The case study with its worker standing 6 m from the robot, for ``duration`` s."""
    far = copy.deepcopy(scenario)
    far.duration = duration
    standing = [6.0, -0.35, 180, 0, 0, 0, 0, 170, 0, 0, 0, 170]
    far.humans = far.humans[:1]
    far.humans[0].waypoints = [HumanWaypoint(0.0, standing), HumanWaypoint(duration, standing)]
    return far


def _commanded(scenario):
    return run_scenario(scenario).log["delta_commanded"]


def test_the_slices_reach_just_past_the_certified_stop(scenario, monkeypatch):
    """With plane rows the slices reach the braking's motion (`stop_horizon`) past every
    step: a worker far away leaves the robot at full speed at every step once it has risen
    (the certificate asks for rest by the last slice, so every phase of the prediction's
    grid must let a stop from full speed end in time); a horizon one control period
    shorter leaves some step short of it."""
    far = _far_worker(scenario)
    horizon = stop_horizon(far)
    assert horizon == pytest.approx(far.braking.motion_time(far.control_period))
    assert horizon < far.safety.stopping_time  # the braking's 0.412 s, not Ts's 0.5 s
    risen = int(1.0 / far.control_period)  # the rise limit and the delay: 0.6 s at most
    assert np.all(_commanded(far)[risen:] == 1.0)
    shorter = horizon - far.control_period
    monkeypatch.setattr("hrc_drake.station.stop_horizon", lambda _: shorter)
    assert np.any(_commanded(far)[risen:] < 1.0)
