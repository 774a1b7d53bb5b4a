"""``hrc-drake simulate``: run a scenario and write its log, plots, replay and summary.

With no arguments it runs the shipped case study
(``models/scenarios/case_study.yaml``) and writes to ``outputs/case_study/``:

- ``log.csv``: one row per control period (``hrc_drake.systems.run_logger``);
- ``fig9_scaling_distance.png``, ``fig9_tcp_speed.png``: the plots of Fig. 9;
- ``replay.html``: the run in a self-contained Meshcat page (no server needed);
- ``summary.txt`` / ``summary.json``: cycles, time at full speed, time stopped,
  minimum distance.
"""

import argparse
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat, MeshcatParams
from pydrake.systems.analysis import Simulator

from hrc_drake.human.limbs import limb_vertices_many
from hrc_drake.plots import paper_threshold, plot_scaling_distance, plot_tcp_speed
from hrc_drake.replay import write_replay_html
from hrc_drake.robot.segments import SegmentKinematics, load_segments
from hrc_drake.safety.clearance import capsule_clearances
from hrc_drake.scenario import Scenario, load_scenario
from hrc_drake.station import build_diagram
from hrc_drake.systems.run_logger import write_log_csv

FULL_SPEED = 0.999
"""Applied delta at or above which the robot counts as at full speed."""
STILL_SPEED = 1e-6
"""TCP speed (m/s) below which the robot counts as stopped."""


@dataclass
class RunResult:
    """What a run produced: the log arrays, the occupancy snapshots, the summary and the
    Diagram's Graphviz source (``diagram_dot``: its systems and their connected ports)."""

    log: dict
    snapshots: list
    summary: dict
    wall_time: float
    diagram_dot: str = ""


#: A joint moving less than this (rad) in a control period does not move.
STILL = 1e-12


def robot_moving(log: dict) -> np.ndarray:
    """Per log row: the joints moved in the period before it or move in the one after it (a
    robot that has just stopped against a person has hit them)."""
    q = log["q"]
    step = np.any(np.abs(np.diff(q, axis=0)) > STILL, axis=1)  # row k -> k + 1
    moving = np.zeros(len(q), dtype=bool)
    moving[:-1] |= step
    moving[1:] |= step
    return moving


def true_body_clearances(log: dict, model, kinematics) -> np.ndarray:
    """Per log row (every control period), the smallest free distance (m) from a robot
    segment's capsule to any human's TRUE body: ``dist(segment, limb box) - radius`` over
    every segment and limb (``model.limb_vertices`` of the logged true configurations); 0 or
    less is contact. ``inf`` in every row when nobody's truth was logged."""
    count = len(log["time"])
    humans = log["human_configurations"]  # (n, k, 12)
    if count == 0 or humans.shape[1] == 0:
        return np.full(count, np.inf)
    ends = [kinematics.evaluate(q)[:2] for q in log["q"]]
    r_a = np.array([a for a, _ in ends])
    r_b = np.array([b for _, b in ends])
    limbs = limb_vertices_many(model, humans.reshape(-1, humans.shape[2]))
    bodies = limbs.reshape(count, -1, limbs.shape[2], 3)  # every human's limbs in one row
    return capsule_clearances(r_a, r_b, kinematics.radii, bodies)


def body_clearance(log: dict, model, kinematics) -> float:
    """Smallest free distance (m) from a robot capsule to a human's true body over the run
    (``true_body_clearances``, every control period)."""
    clearances = true_body_clearances(log, model, kinematics)
    return float(clearances.min()) if clearances.size else float("inf")


def summarize(log: dict, period: float) -> dict:
    """The summary figures of a run log (times in s, distance in m).

    ``minimum_distance`` is what the speed scaling saw: the free distance to
    the predicted occupancy and the cell (0 while the worker is close).
    """
    distance = log["min_distance"]
    finite = distance[np.isfinite(distance)]
    return {
        "duration": float(log["time"][-1] + period) if len(log["time"]) else 0.0,
        "cycles_completed": int(log["cycle"][-1]) if len(log["cycle"]) else 0,
        "time_at_full_speed": float(np.count_nonzero(log["delta_applied"] >= FULL_SPEED) * period),
        "time_stopped": float(np.count_nonzero(log["tcp_speed"] < STILL_SPEED) * period),
        "minimum_distance": float(finite.min()) if finite.size else float("inf"),
    }


def run_scenario(
    scenario: Scenario,
    meshcat: Meshcat | None = None,
    progress: bool = False,
    realtime_rate: float = 0.0,
) -> RunResult:
    """Simulate ``scenario`` for ``scenario.duration`` seconds."""
    diagram, handles = build_diagram(scenario, meshcat=meshcat)
    simulator = Simulator(diagram)
    simulator.set_target_realtime_rate(realtime_rate)
    if handles.visualizer is not None:
        handles.visualizer.StartRecording()
    simulator.Initialize()
    start = time.perf_counter()
    duration = scenario.duration
    steps = max(1, int(np.ceil(duration / 0.5)))
    for k in range(1, steps + 1):
        simulator.AdvanceTo(min(duration, k * duration / steps))
        if progress:
            _progress(k / steps, simulator.get_context().get_time(), time.perf_counter() - start)
    if progress:
        print(file=sys.stderr)
    if handles.visualizer is not None:
        handles.visualizer.StopRecording()
        handles.visualizer.PublishRecording()
    log = handles.logger.log(simulator.get_context())
    # The Diagram's own plant; margin 0: the capsules themselves against the true bodies.
    kinematics = SegmentKinematics(
        handles.plant, load_segments(scenario.robot.segments_path()), 0.0
    )
    summary = summarize(log, scenario.control_period)
    moving = robot_moving(log)
    clearances = true_body_clearances(log, scenario.human_model(), kinematics)
    # Contact with a robot at rest is allowed under stop_before_contact (ISO/TS 15066
    # 5.5.4); with a moving one never.
    summary["minimum_clearance_moving"] = float(clearances[moving].min(initial=np.inf))
    summary["minimum_clearance_at_rest"] = float(clearances[~moving].min(initial=np.inf))
    return RunResult(
        log=log,
        snapshots=list(handles.logger.snapshots(simulator.get_context())),
        summary=summary,
        wall_time=time.perf_counter() - start,
        diagram_dot=diagram.GetGraphvizString(max_depth=1),
    )


def _progress(fraction: float, sim_time: float, wall: float) -> None:
    width = 30
    filled = int(round(fraction * width))
    bar = "#" * filled + "-" * (width - filled)
    print(
        f"\r[{bar}] {fraction:5.1%}  t = {sim_time:5.1f} s  ({wall:4.1f} s)",
        end="",
        file=sys.stderr,
        flush=True,
    )


def write_outputs(scenario: Scenario, result: RunResult, output: Path) -> dict:
    """Write the log, plots, replay, summary and the Diagram (``diagram.dot``: render it
    with Graphviz, ``dot -Tsvg diagram.dot``) into ``output``; returns the paths."""
    output.mkdir(parents=True, exist_ok=True)
    paths = {
        "log": write_log_csv(output / "log.csv", result.log),
        "scaling_distance": plot_scaling_distance(
            result.log, output / "fig9_scaling_distance.png", paper_threshold(scenario)
        ),
        "tcp_speed": plot_tcp_speed(result.log, output / "fig9_tcp_speed.png"),
        "replay": write_replay_html(
            output / "replay.html",
            result.log,
            scenario.human_model(),
            result.snapshots,
            scenario.obstacle_polytopes(),
            scenario.replay_rate,
        ),
    }
    summary = dict(result.summary, scenario=scenario.name, wall_time=round(result.wall_time, 2))
    paths["summary_json"] = output / "summary.json"
    # JSON has no infinity: a distance to nothing at all is written as null.
    finite = {
        k: None if isinstance(v, float) and not np.isfinite(v) else v for k, v in summary.items()
    }
    paths["summary_json"].write_text(json.dumps(finite, indent=2) + "\n")
    paths["summary_txt"] = output / "summary.txt"
    paths["summary_txt"].write_text(summary_text(summary))
    if result.diagram_dot:
        paths["diagram"] = output / "diagram.dot"
        paths["diagram"].write_text(result.diagram_dot)
    return paths


def summary_text(summary: dict) -> str:
    return (
        f"scenario            {summary['scenario']}\n"
        f"simulated time      {summary['duration']:.2f} s\n"
        f"cycles completed    {summary['cycles_completed']}\n"
        f"time at full speed  {summary['time_at_full_speed']:.2f} s\n"
        f"time stopped        {summary['time_stopped']:.2f} s\n"
        f"minimum distance    {summary['minimum_distance']:.3f} m (to the prediction)\n"
        f"minimum clearance   {summary['minimum_clearance_moving']:.3f} m moving, "
        f"{summary['minimum_clearance_at_rest']:.3f} m at rest "
        "(robot capsules to the true body)\n"
        f"wall-clock time     {summary['wall_time']:.1f} s\n"
    )


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "scenario",
        nargs="?",
        default=None,
        help="scenario YAML file (default: the shipped case study)",
    )
    parser.add_argument("--output", default=None, help="output folder (default outputs/<name>/)")
    parser.add_argument("--duration", type=float, default=None, help="simulated seconds")
    parser.add_argument(
        "--meshcat",
        action="store_true",
        help="show the run live in Meshcat (on localhost; the URL is printed)",
    )


def main(args: argparse.Namespace) -> int:
    try:
        scenario = load_scenario(args.scenario)
        if args.duration is not None:
            scenario.duration = args.duration
            scenario.validate()
    except (ValueError, FileNotFoundError, RuntimeError) as error:
        print(f"hrc-drake simulate: {error}", file=sys.stderr)
        return 2
    output = Path(args.output) if args.output else scenario.output_path()
    meshcat = None
    if args.meshcat:
        meshcat = Meshcat(MeshcatParams(host="localhost", port=0))
        print(f"Meshcat: {meshcat.web_url()}", flush=True)
    result = run_scenario(
        scenario,
        meshcat=meshcat,
        progress=True,
        realtime_rate=1.0 if (args.meshcat or scenario.irc5.enabled) else 0.0,
    )
    paths = write_outputs(scenario, result, output)
    print(
        summary_text(dict(result.summary, scenario=scenario.name, wall_time=result.wall_time)),
        end="",
    )
    print(f"outputs in {output.resolve()}/:")
    for path in paths.values():
        print(f"  {Path(path).name}")
    if meshcat is not None and sys.stdin.isatty():
        input(f"The run is recorded in Meshcat at {meshcat.web_url()}; press Enter to exit. ")
    return 0
