"""``hrc-drake demo``: the pick-and-place path of the IRB 140 in Meshcat, at a chosen speed.

The robot is drawn by ``MultibodyPositionToGeometryPose`` from the
``TimeScaledTrajectorySource`` (no dynamics: the plant only holds geometry), so
what you see is exactly the path the speed scaling acts on. ``--delta`` plays it
at a constant speed scaling; ``--scripted`` runs a profile that slows down,
stops, creeps at half speed and resumes, to show that the path never changes.
"""

import argparse
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_load_file
from pydrake.geometry import Box, Meshcat, MeshcatVisualizer, Rgba, SceneGraph
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource
from pydrake.systems.rendering import MultibodyPositionToGeometryPose
from pydrake.trajectories import PiecewisePolynomial

from hrc_drake.robot.irb140 import add_irb140
from hrc_drake.robot.path import CellLayout, load_cell_layout, load_path_config, make_path
from hrc_drake.systems.trajectory_source import TimeScaledTrajectorySource
from hrc_drake.visualization import start_meshcat

CONTROL_PERIOD = 0.004  # the IRC5's 4 ms interpolation cycle
# One period of the scripted speed scaling: (time s, delta), linear in between.
SCRIPT = ((0.0, 1.0), (4.0, 1.0), (5.0, 0.0), (7.0, 0.0), (8.0, 0.5), (10.0, 0.5), (11.0, 1.0))
SCRIPT_PERIOD = 12.0


def scripted_profile(duration: float) -> PiecewisePolynomial:
    """The scripted speed scaling, repeated every 12 s up to ``duration``."""
    times, values = [], []
    for start in np.arange(0.0, max(duration, SCRIPT_PERIOD) + SCRIPT_PERIOD, SCRIPT_PERIOD):
        for time, delta in SCRIPT:
            times.append(start + time)
            values.append(delta)
    return PiecewisePolynomial.FirstOrderHold(times, np.array([values]))


def draw_cell(meshcat: Meshcat, cell: CellLayout, prefix: str = "/cell") -> None:
    """The table, the CD rack and the box as Meshcat boxes (not part of the plant)."""
    table_top = cell.table_height
    table = [(-0.3, 0.9), (-0.7, 0.7)]  # x and y extent of the table top
    items = {
        "table": (
            [np.mean(table[0]), np.mean(table[1]), table_top - 0.02],
            [np.ptp(table[0]), np.ptp(table[1]), 0.04],
            Rgba(0.75, 0.7, 0.6, 1.0),
        ),
        "rack": (
            [*cell.rack_center[:2], cell.rack_center[2] + cell.rack_size[2] / 2],
            cell.rack_size,
            Rgba(0.35, 0.35, 0.4, 1.0),
        ),
        "box": (
            [*cell.box_center[:2], cell.box_center[2] + cell.box_size[2] / 2],
            cell.box_size,
            Rgba(0.2, 0.65, 0.3, 0.8),
        ),
    }
    for name, (center, size, rgba) in items.items():
        meshcat.SetObject(f"{prefix}/{name}", Box(*size), rgba)
        meshcat.SetTransform(f"{prefix}/{name}", RigidTransform(center))


def build_demo(meshcat: Meshcat, path_file: Path | None, delta: float | None, duration: float):
    """The demo diagram and its trajectory source; ``delta=None`` means the scripted profile."""
    builder = DiagramBuilder()
    scene_graph = builder.AddSystem(SceneGraph())
    plant = MultibodyPlant(time_step=0.0)
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    add_irb140(plant)
    plant.Finalize()

    trajectory = make_path(load_path_config(path_file))
    source = builder.AddSystem(TimeScaledTrajectorySource(trajectory, CONTROL_PERIOD))
    source.set_name("trajectory_source")
    if delta is None:
        scaling = builder.AddSystem(TrajectorySource(scripted_profile(duration)))
    else:
        scaling = builder.AddSystem(ConstantVectorSource([delta]))
    scaling.set_name("override")
    builder.Connect(scaling.get_output_port(), source.GetInputPort("applied_override"))

    to_pose = builder.AddSystem(MultibodyPositionToGeometryPose(plant))
    builder.Connect(source.GetOutputPort("q"), to_pose.get_input_port())
    builder.Connect(
        to_pose.get_output_port(), scene_graph.get_source_pose_port(plant.get_source_id())
    )
    MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat)
    if path_file is None or "cell" in yaml_load_file(str(path_file)):
        draw_cell(meshcat, load_cell_layout(path_file))
    return builder.Build(), source


def _unit_interval(text: str) -> float:
    value = float(text)
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"must be in [0, 1], got {text}")
    return value


def _positive(text: str) -> float:
    value = float(text)
    if not value > 0.0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return value


def _non_negative(text: str) -> float:
    value = float(text)
    if not value >= 0.0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text}")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    speed = parser.add_mutually_exclusive_group()
    speed.add_argument(
        "--delta", type=_unit_interval, default=1.0, help="constant speed scaling in [0, 1]"
    )
    speed.add_argument(
        "--scripted",
        action="store_true",
        help="scripted speed scaling: full, ramp to a stop, hold, half speed, full (12 s)",
    )
    parser.add_argument("--duration", type=_positive, default=24.0, help="simulated seconds")
    parser.add_argument(
        "--realtime-rate", type=_non_negative, default=1.0, help="0 runs as fast as possible"
    )
    parser.add_argument("--host", default="localhost", help="Meshcat host (default localhost)")
    parser.add_argument(
        "--port", type=int, default=None, help="Meshcat port (default: first free in 7000-7099)"
    )
    parser.add_argument(
        "--path", type=Path, default=None, help="path YAML (default: the case study)"
    )


def main(args: argparse.Namespace) -> int:
    # The process's Meshcat (`start_meshcat`): kept until exit, so no collection in another
    # thread can destroy it under the Diagram's reference cycles (Drake aborts then).
    meshcat = start_meshcat(args.host, args.port)
    print(f"Open the viewer at {meshcat.web_url()}", flush=True)
    delta = None if args.scripted else args.delta
    diagram, source = build_demo(meshcat, args.path, delta, args.duration)
    simulator = Simulator(diagram)
    simulator.set_target_realtime_rate(args.realtime_rate)
    simulator.AdvanceTo(args.duration)
    context = source.GetMyContextFromRoot(simulator.get_context())
    tau = source.GetOutputPort("tau").Eval(context)[0]
    cycles = source.GetOutputPort("cycles").Eval(context)[0]
    print(f"Played {args.duration:g} s: {cycles:.0f} full cycles, path parameter tau = {tau:.3f} s")
    return 0
