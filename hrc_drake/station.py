"""The whole Diagram of a run, built from a scenario by one function.

``build_diagram(scenario, meshcat=None, hardware=None)`` wires (cf.
``MakeHardwareStation`` in R. Tedrake's *manipulation* package)::

    pose source --measured_configurations--> OccupancyPredictor --occupancy--> SpeedScaling
    (or the speed law of scenario.safety.law, hrc_drake.systems.speed_laws: ssm and zone
     read measured_configurations, none reads nothing; the occupancy is predicted for
     every law, for the log and the replay)
    SpeedScaling --commanded_override--> ControllerResponse
    ControllerResponse --applied_override--> TimeScaledTrajectorySource
    TimeScaledTrajectorySource --q, v_nominal--> SpeedScaling
    TimeScaledTrajectorySource --q--> MultibodyPositionToGeometryPose --> SceneGraph
    commanded_override --> Irc5Output   (when irc5.enabled, or given in hardware)
    Irc5Output --reported_tau, reported_tau_is_new--> TimeScaledTrajectorySource
    everything --> RunLogger

In simulation the pose source plays the scenario's scripted humans and the
controller model moves the robot. In a cell (``hardware``, used by the
real-time runner) a live pose source replaces the script, the ``Irc5Output``
sends the command to the real controller, and its ``reported_tau`` keeps the PC's
copy of the path parameter on the robot's real progress (wired the same way when a
simulation talks to a simulated IRC5, ``irc5.enabled``); the controller model
stays in between as the PC's estimate of the override between replies.
"""

from dataclasses import dataclass

from pydrake.geometry import Meshcat, MeshcatVisualizer, SceneGraph
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.rendering import MultibodyPositionToGeometryPose

from hrc_drake.robot.irb140 import add_irb140
from hrc_drake.robot.path import make_path
from hrc_drake.robot.segments import SegmentKinematics, load_segments
from hrc_drake.scenario import Scenario
from hrc_drake.systems.background_occupancy import BackgroundOccupancyPredictor
from hrc_drake.systems.controller_response import ControllerResponse
from hrc_drake.systems.human_pose_source import ScriptedHumanPoseSource
from hrc_drake.systems.occupancy_predictor import OccupancyPredictor
from hrc_drake.systems.run_logger import RunLogger
from hrc_drake.systems.speed_laws import connect_speed_law, make_speed_law
from hrc_drake.systems.trajectory_source import TimeScaledTrajectorySource
from hrc_drake.visualization import HumanOccupancyVisualizer, draw_polytopes


@dataclass
class Hardware:
    """The systems of a real cell, used by ``build_diagram`` instead of the simulated ones.

    ``pose_source``: any system with an abstract ``measured_configurations`` output
    (``HumanConfigurations``), e.g. ``LiveHumanPoseSource``; it replaces the scripted
    humans. ``irc5_output``: a system with a ``commanded_override`` input and
    ``reported_tau`` and ``reported_tau_is_new`` outputs (``Irc5Output``); it replaces the
    one the scenario's ``irc5`` block would create; either one's ``reported_tau`` drives
    the trajectory source. Either may be ``None`` to keep the simulated part.
    ``background_perception``: predict the occupancy in a worker thread
    (``BackgroundOccupancyPredictor``), for a diagram run at wall-clock rate.
    """

    pose_source: LeafSystem | None = None
    irc5_output: LeafSystem | None = None
    background_perception: bool = False

    def close(self) -> None:
        """Send 0 and close the IRC5 link, stop the pose source's thread and close its
        receiver (each if it has one; idempotent). A runner calls it on every exit path."""
        if self.irc5_output is not None and hasattr(self.irc5_output, "close"):
            self.irc5_output.close()
        if self.pose_source is not None:
            if hasattr(self.pose_source, "close"):
                self.pose_source.close()
            receiver = getattr(self.pose_source, "receiver", None)
            if receiver is not None and hasattr(receiver, "close"):
                receiver.close()


def make_hardware(scenario: Scenario, path=None) -> Hardware:
    """The live systems of ``scenario.hardware`` (a validated deployment): a
    ``LiveHumanPoseSource`` on a UDP receiver, fitting in its own thread, the
    ``Irc5Output`` to the controller on ``path`` (default: made from ``scenario.path``), and
    the occupancy predicted in the background. Close it with ``Hardware.close``."""
    from hrc_drake.systems.irc5_output import Irc5Output
    from hrc_drake.systems.live_pose_source import make_live_pose_source

    config = scenario.hardware
    if config is None:
        raise ValueError(f"scenario {scenario.name!r} has no hardware block")
    path = path if path is not None else make_path(scenario.path, "scenario.path")
    pose_source = make_live_pose_source(
        config.skeleton, scenario.human_model(), scenario.sensor.period, background=True,
        acceleration_limit=scenario.human.motion_aware.acceleration_limit)
    try:
        irc5_output = Irc5Output(config.irc5, path, config.irc5_period)
    except Exception:
        Hardware(pose_source=pose_source).close()
        raise
    return Hardware(pose_source, irc5_output, background_perception=True)


@dataclass
class StationHandles:
    """The systems of a built diagram, for connecting, logging and inspection."""

    scenario: Scenario
    path: object
    plant: MultibodyPlant
    scene_graph: SceneGraph
    kinematics: SegmentKinematics
    pose_source: LeafSystem
    predictor: OccupancyPredictor
    speed_law: LeafSystem
    response: ControllerResponse
    trajectory_source: TimeScaledTrajectorySource
    logger: RunLogger
    irc5_output: LeafSystem | None = None
    visualizer: MeshcatVisualizer | None = None
    human_visualizer: HumanOccupancyVisualizer | None = None


def stop_horizon(scenario: Scenario) -> float:
    """How long (s) after a control step the occupancy's slices must reach, the predictor's
    stopping time: the occupancy law's own (`SafetyConfig.stop_horizon`, which its
    `SpeedScaling` checks; a shorter horizon would only stop the robot, and slices beyond
    it would constrain a robot already at rest), else ``safety.stopping_time``."""
    safety = scenario.safety
    if safety.law == "occupancy":
        return safety.stop_horizon(scenario.braking, scenario.control_period)
    return safety.stopping_time


def plan_slices(scenario: Scenario) -> dict:
    """The occupancy slices a planned slow-down needs (``safety.slow_down_time``), as the
    predictor's keyword arguments: out to the stop horizon lengthened by how much longer
    the planned descent is than the controller's stop (the same margin over the motion)."""
    safety = scenario.safety
    if not (safety.law == "occupancy" and safety.slow_down_time > 0.0):
        return {}
    longer = safety.slow_down_time - scenario.braking.stop_time
    return {"plan_horizon": stop_horizon(scenario) + max(longer, 0.0),
            "plan_slices": safety.slow_down_slices}


def make_irc5_output(scenario: Scenario, path) -> LeafSystem:
    """The ``Irc5Output`` for ``scenario.irc5`` (imported only when the link is on)."""
    from hrc_drake.irc5.client import Irc5ClientConfig
    from hrc_drake.systems.irc5_output import Irc5Output

    config = Irc5ClientConfig(host=scenario.irc5.host, port=scenario.irc5.port)
    return Irc5Output(config, path, scenario.irc5.period)


def build_diagram(
    scenario: Scenario, meshcat: Meshcat | None = None, hardware: Hardware | None = None
) -> tuple[Diagram, StationHandles]:
    """Build the run's Diagram (module docstring); ``scenario`` must be validated.

    ``meshcat``: draw the robot, the humans and the occupancy live.
    ``hardware``: the live systems of a cell (see ``Hardware``).
    """
    hardware = hardware or Hardware()
    builder = DiagramBuilder()
    period = scenario.control_period
    sensor_period = scenario.sensor.period
    path = make_path(scenario.path, "scenario.path")
    model = scenario.human_model()
    segments = load_segments(scenario.robot.segments_path())
    obstacles = scenario.obstacle_polytopes()

    if hardware.pose_source is not None:
        pose_source = builder.AddSystem(hardware.pose_source)
        human_names = ()
    else:
        pose_source = builder.AddSystem(
            ScriptedHumanPoseSource(
                [script.motion() for script in scenario.humans],
                sensor_period,
                scenario.sensor.latency,
                ids=tuple(range(len(scenario.humans))),
                dropouts=scenario.sensor.dropout_windows(),
            )
        )
        human_names = tuple(script.name for script in scenario.humans)
    pose_source.set_name("pose_source")

    predictor_type, background = OccupancyPredictor, {}
    if hardware.background_perception:  # a late prediction is sound under the certificate
        predictor_type = BackgroundOccupancyPredictor
        background = {"keep_late": scenario.safety.rows == "plane"}
    predictor = builder.AddNamedSystem(
        "occupancy_predictor",
        predictor_type(
            model,
            stop_horizon(scenario),
            sensor_period,
            scenario.human.base_model,
            settings=scenario.human.sweep,
            slices=scenario.safety.slices if scenario.safety.rows == "plane" else 1,
            **plan_slices(scenario),
            motion=scenario.human.motion_aware,
            **background,
        ),
    )
    builder.Connect(pose_source.GetOutputPort("measured_configurations"),
                    predictor.GetInputPort("measured_configurations"))

    # The one IRB 140 of the Diagram: posed from q for the SceneGraph, and read by every
    # system that needs the robot's kinematics (the speed law, the logger).
    scene_graph = builder.AddNamedSystem("scene_graph", SceneGraph())
    plant = MultibodyPlant(0.0)
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    add_irb140(plant)
    plant.Finalize()
    kinematics = SegmentKinematics(plant, segments, scenario.safety.margin)
    # The speed law of scenario.safety.law; every law has SpeedScaling's outputs.
    scaling = builder.AddNamedSystem(
        "speed_law", make_speed_law(scenario, kinematics, model, path)
    )
    response = builder.AddNamedSystem(
        "controller_response", ControllerResponse(scenario.braking, period)
    )
    source = builder.AddNamedSystem("trajectory_source", TimeScaledTrajectorySource(path, period))
    connect_speed_law(builder, scaling, {
        "occupancy": predictor.GetOutputPort("occupancy"),
        "measured_configurations": pose_source.GetOutputPort("measured_configurations"),
        "q": source.GetOutputPort("q"),
        "v_nominal": source.GetOutputPort("v_nominal"),
        "tau": source.GetOutputPort("tau"),
        "controller_state": response.GetOutputPort("controller_state"),
    })
    command = scaling.GetOutputPort("commanded_override")
    builder.Connect(command, response.GetInputPort("commanded_override"))
    builder.Connect(
        response.GetOutputPort("applied_override"), source.GetInputPort("applied_override")
    )

    irc5_output = hardware.irc5_output
    if irc5_output is None and scenario.irc5.enabled:
        irc5_output = make_irc5_output(scenario, path)
    if irc5_output is not None:
        builder.AddNamedSystem("irc5_output", irc5_output)
        builder.Connect(command, irc5_output.GetInputPort("commanded_override"))
        # The controller's reported progress keeps the PC's tau on the robot's, in a
        # simulation with a (simulated) IRC5 as in a cell.
        for name in ("reported_tau", "reported_tau_is_new"):
            builder.Connect(irc5_output.GetOutputPort(name), source.GetInputPort(name))

    # The robot for visualisation: the plant (no dynamics) posed from q.
    to_pose = builder.AddNamedSystem("robot_pose", MultibodyPositionToGeometryPose(plant))
    builder.Connect(source.GetOutputPort("q"), to_pose.get_input_port())
    builder.Connect(
        to_pose.get_output_port(), scene_graph.get_source_pose_port(plant.get_source_id())
    )

    logger = builder.AddNamedSystem(
        "run_logger",
        RunLogger(
            kinematics,
            period,
            human_names,
            tuple(obstacle.name for obstacle in scenario.static_obstacles),
            snapshot_period=1.0 / scenario.replay_rate,
        ),
    )
    builder.Connect(command, logger.GetInputPort("commanded_override"))
    builder.Connect(
        response.GetOutputPort("applied_override"),
        logger.GetInputPort("applied_override"),
    )
    for name in ("min_distance", "binding"):
        builder.Connect(scaling.GetOutputPort(name), logger.GetInputPort(name))
    for name in ("q", "v", "tau", "cycles"):
        builder.Connect(source.GetOutputPort(name), logger.GetInputPort(name))
    builder.Connect(predictor.GetOutputPort("occupancy"), logger.GetInputPort("occupancy"))
    if human_names:
        builder.Connect(
            pose_source.GetOutputPort("true_configurations"),
            logger.GetInputPort("true_configurations"),
        )

    visualizer = human_visualizer = None
    if meshcat is not None:
        visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat)
        human_visualizer = builder.AddNamedSystem(
            "human_visualizer", HumanOccupancyVisualizer(meshcat, model, sensor_period)
        )
        builder.Connect(
            pose_source.GetOutputPort("measured_configurations"),
            human_visualizer.GetInputPort("measured_configurations"),
        )
        builder.Connect(
            predictor.GetOutputPort("occupancy"), human_visualizer.GetInputPort("occupancy")
        )
        draw_polytopes(meshcat, "hrc/cell", obstacles)

    diagram = builder.Build()
    diagram.set_name(f"hrc_drake_{scenario.name}")
    handles = StationHandles(
        scenario=scenario,
        path=path,
        plant=plant,
        scene_graph=scene_graph,
        kinematics=kinematics,
        pose_source=pose_source,
        predictor=predictor,
        speed_law=scaling,
        response=response,
        trajectory_source=source,
        logger=logger,
        irc5_output=irc5_output,
        visualizer=visualizer,
        human_visualizer=human_visualizer,
    )
    return diagram, handles
