"""``hrc-drake compare``: every scenario under every speed law, side by side.

    hrc-drake compare [FILES or FOLDERS] [--laws occupancy ssm zone none] [--output DIR]
                      [--duration S] [--jobs N] [--readme README.md]

With no files it runs the suite, ``models/scenarios/suite/``. Each (scenario, law) is one
run in its own process (``--jobs``, default one per core): the task is the scenario file's
path and the law's name, and the process builds its own Diagram, so nothing of Drake crosses
a process boundary. Writes to ``outputs/compare/``:

- ``table.md``, ``table.csv``: a row per scenario and law (``RunMetrics``), and the suite's
  totals per law;
- ``delta_<scenario>.png``: the commanded delta of every law over time, with the nearest
  worker's distance from the robot base;
- ``progress.png``: one bar chart of progress;
- ``runs/<scenario>__<law>.csv``: per control period, time, delta commanded and applied,
  clearance to the true body, whether the robot moves, the nearest worker's distance.

``--readme README.md`` also puts the table into the README between its compare-table markers:
``hrc-drake compare --output docs/compare --readme README.md`` regenerates what the README shows.

Every metric is measured against the workers' TRUE bodies (the configuration at that instant,
not the delayed sensor pose), every control period.
"""

import argparse
import copy
import csv
import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from hrc_drake.paths import model_file
from hrc_drake.safety.config import LAWS

DEFAULT_SUITE = "scenarios/suite"
DEFAULT_OUTPUT = Path("outputs") / "compare"
FULL_SPEED = 0.999
"""Applied delta at or above which the robot counts as at full speed (as ``simulate``)."""
EPISODE_GAP = 1.0
"""Slow-downs (delta < 1) less than this many seconds apart count as one approach."""
BRIEF_RESTART = 0.1
"""s: a restart whose command is back at 0 within this (the default controller latency, so
the controller has not yet applied it) is stop and go, not a resumption of the work."""
LAW_COLOURS = {"occupancy": "tab:blue", "ssm": "tab:orange", "zone": "tab:green",
               "none": "tab:gray"}


@dataclass
class RunMetrics:
    """What one (scenario, law) run did. Times in s, distances in m.

    ``progress``: path cycles completed + tau / cycle time at the end. ``time_at_full_speed``:
    applied delta >= 0.999. ``time_stopped``: the robot's joints do not move. Clearance: the
    smallest ``dist(capsule segment, limb box) - radius`` to a worker's true body, while the
    robot moves and while it is at rest (inf if it never does). Contact: clearance <= 0;
    "moving" at a control period = the joints moved in the period before it or move in the
    one after it (a robot that has just stopped against a person has hit them).
    ``approaches``: per slow-down, the nearest worker's distance from the robot base's axis
    when the commanded delta first drops below 1, and when it first reaches 0 (None if it
    does not). ``restarts``: how often the commanded delta left 0 after a stop (the start-up
    not counted); ``brief_restarts``: those back at 0 within ``BRIEF_RESTART`` (stop and go).
    """

    scenario: str
    law: str
    duration: float
    progress: float
    time_at_full_speed: float
    time_stopped: float
    min_clearance_moving: float
    min_clearance_at_rest: float
    contact_moving_time: float
    contact_at_rest_time: float
    approaches: list = field(default_factory=list)
    restarts: int = 0
    brief_restarts: int = 0
    wall_time: float = 0.0

    @property
    def contact_moving(self) -> bool:
        return self.contact_moving_time > 0.0

    @property
    def contact_at_rest(self) -> bool:
        return self.contact_at_rest_time > 0.0


def scenario_files(paths) -> list[Path]:
    """The scenario files named (files, or every ``*.yaml`` in a folder, sorted)."""
    paths = [Path(p) for p in paths] or [model_file(DEFAULT_SUITE)]
    files = []
    for path in paths:
        if path.is_dir():
            found = sorted(path.glob("*.yaml"))
            if not found:
                raise FileNotFoundError(f"no scenario files (*.yaml) in {path}")
            files += found
        elif path.is_file():
            files.append(path)
        else:
            raise FileNotFoundError(f"no scenario file or folder {path}")
    return files


def approach_distances(time_s, delta, distance) -> list:
    """Per slow-down: (distance when delta first drops below 1, distance when it first
    reaches 0 or None). A slow-down starts where delta falls below 1 after being 1 (not the
    law's start-up), and lasts until delta has been back at 1 for ``EPISODE_GAP``."""
    below = delta < 1.0
    episodes, start, last_below = [], None, None
    for k in range(1, len(delta)):
        if below[k] and start is None and not below[k - 1]:
            start = k
        if below[k] and start is not None:
            last_below = k
        if start is not None and not below[k] and time_s[k] - time_s[last_below] >= EPISODE_GAP:
            episodes.append((start, last_below))
            start = None
    if start is not None:
        episodes.append((start, last_below))
    result = []
    for first, end in episodes:
        zero = np.flatnonzero(delta[first:end + 1] <= 0.0)
        at_zero = float(distance[first + zero[0]]) if zero.size else None
        result.append((float(distance[first]), at_zero))
    return result


def restart_counts(time_s, delta) -> tuple[int, int]:
    """(restarts, brief ones): how often ``delta`` leaves 0 after having been above it (a
    stop, then a restart; the start-up is not one), and how many of those are back at 0
    within ``BRIEF_RESTART`` s (stop and go: a motion too short to be of use)."""
    time_s, delta = np.asarray(time_s, dtype=float), np.asarray(delta, dtype=float)
    stopped = delta <= 0.0
    leaves = np.flatnonzero(stopped[:-1] & ~stopped[1:]) + 1
    if leaves.size and not np.any(~stopped[:leaves[0]]):
        leaves = leaves[1:]  # the start-up
    stops = np.flatnonzero(~stopped[:-1] & stopped[1:]) + 1  # the first rows back at 0
    following = np.searchsorted(stops, leaves)
    has_stop = following < stops.size
    back = time_s[stops[following[has_stop]]] - time_s[leaves[has_stop]]
    return int(leaves.size), int(np.count_nonzero(back < BRIEF_RESTART))


def worker_distances(log: dict, axis_xy) -> np.ndarray:
    """Per row, the nearest worker's horizontal distance (m) from the robot base's axis."""
    humans = log["human_configurations"]
    if humans.shape[1] == 0:
        return np.full(len(log["time"]), np.inf)
    return np.hypot(humans[:, :, 0] - axis_xy[0], humans[:, :, 1] - axis_xy[1]).min(axis=1)


def measure(log: dict, scenario, law: str, clearance: np.ndarray, distance: np.ndarray,
            wall_time: float = 0.0) -> RunMetrics:
    """``RunMetrics`` of a run log, its per-row clearance to the true bodies and the nearest
    worker's distance."""
    from hrc_drake.simulation import robot_moving

    period = scenario.control_period
    moving = robot_moving(log)
    contact = clearance <= 0.0
    cycle_time = scenario.path.cycle_time

    def smallest(mask):
        return float(clearance[mask].min()) if np.any(mask) else float("inf")

    restarts, brief = restart_counts(log["time"], log["delta_commanded"])

    return RunMetrics(
        scenario=scenario.name,
        law=law,
        duration=float(log["time"][-1] - log["time"][0]),
        progress=float(log["cycle"][-1] + log["tau"][-1] / cycle_time),
        time_at_full_speed=float(np.count_nonzero(log["delta_applied"] >= FULL_SPEED) * period),
        time_stopped=float(np.count_nonzero(~moving) * period),
        min_clearance_moving=smallest(moving),
        min_clearance_at_rest=smallest(~moving),
        contact_moving_time=float(np.count_nonzero(contact & moving) * period),
        contact_at_rest_time=float(np.count_nonzero(contact & ~moving) * period),
        approaches=approach_distances(log["time"], log["delta_commanded"], distance),
        restarts=restarts,
        brief_restarts=brief,
        wall_time=wall_time,
    )


def run_case(task: tuple) -> tuple[RunMetrics, dict]:
    """One run (in a worker process): ``task = (scenario file, law, duration or None,
    runs folder or None)``. Returns the metrics and the series the plots need."""
    from pydrake.systems.analysis import Simulator

    from hrc_drake.robot.irb140 import make_irb140_plant
    from hrc_drake.robot.segments import SegmentKinematics, load_segments
    from hrc_drake.scenario import load_scenario
    from hrc_drake.simulation import robot_moving, true_body_clearances
    from hrc_drake.station import build_diagram
    from hrc_drake.systems.speed_laws import robot_base_axis

    filename, law, duration, runs = task
    start = time.perf_counter()
    scenario = copy.deepcopy(load_scenario(filename))
    scenario.safety.law = law
    if duration is not None:
        scenario.duration = float(duration)
    scenario.irc5.enabled = False
    scenario.validate()
    diagram, handles = build_diagram(scenario)
    simulator = Simulator(diagram)
    simulator.Initialize()
    simulator.AdvanceTo(scenario.duration)
    log = handles.logger.log(simulator.get_context())
    kinematics = SegmentKinematics(
        make_irb140_plant(), load_segments(scenario.robot.segments_path()), 0.0
    )
    clearance = true_body_clearances(log, scenario.human_model(), kinematics)
    distance = worker_distances(log, robot_base_axis())
    metrics = measure(log, scenario, law, clearance, distance, time.perf_counter() - start)
    series = {"time": log["time"], "delta": log["delta_commanded"], "distance": distance}
    if runs is not None:
        _write_run_csv(Path(runs) / f"{scenario.name}__{law}.csv", log, clearance,
                       robot_moving(log), distance)
    return metrics, series


def _write_run_csv(path: Path, log: dict, clearance, moving, distance) -> None:
    columns = {
        "time": log["time"],
        "delta_commanded": log["delta_commanded"],
        "delta_applied": log["delta_applied"],
        "clearance_true_body": clearance,
        "moving": moving.astype(int),
        "worker_distance": distance,
    }
    with path.open("w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(columns)
        for row in zip(*columns.values(), strict=True):
            writer.writerow([f"{x:.6g}" for x in row])


def run_all(files, laws, duration=None, jobs=None, runs_dir=None, progress=True):
    """Every (file, law) run, in ``jobs`` processes (1: in this process). Returns
    ``(metrics, series)``: metrics in (file, law) order, series keyed by (scenario, law)."""
    tasks = [(str(f), law, duration, None if runs_dir is None else str(runs_dir))
             for f in files for law in laws]
    jobs = max(1, min(jobs or os.cpu_count() or 1, len(tasks)))
    results, start = {}, time.perf_counter()
    if progress:
        _progress(0, len(tasks), "", start)
    if jobs == 1:
        for task in tasks:
            results[task[:2]] = run_case(task)
            if progress:
                _progress(len(results), len(tasks), _label(results[task[:2]][0]), start)
    else:
        # One BLAS thread per process: the processes already fill the cores.
        os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(jobs, mp_context=context) as pool:
            futures = {pool.submit(run_case, task): task[:2] for task in tasks}
            for future in as_completed(futures):
                results[futures[future]] = future.result()
                if progress:
                    _progress(len(results), len(tasks), _label(results[futures[future]][0]),
                              start)
    if progress:
        print(file=sys.stderr)
    metrics = [results[task[:2]][0] for task in tasks]
    series = {(m.scenario, m.law): results[task[:2]][1] for m, task in zip(metrics, tasks,
                                                                            strict=True)}
    return metrics, series


def _label(metrics: RunMetrics) -> str:
    return f"{metrics.scenario} / {metrics.law} ({metrics.wall_time:.0f} s)"


def _progress(done: int, total: int, label: str, start: float) -> None:
    width = 30
    filled = int(round(done / total * width))
    bar = "#" * filled + "-" * (width - filled)
    print(f"\r[{bar}] {done}/{total} runs  {time.perf_counter() - start:6.1f} s  {label:<48}",
          end="", file=sys.stderr, flush=True)


# --- the table --------------------------------------------------------------------------

HEADER = ("scenario", "law", "progress (cycles)", "progress / ssm", "full speed (s)",
          "stopped (s)", "min clearance moving (m)", "min clearance at rest (m)",
          "contact moving", "contact at rest", "approaches: distance at delta < 1 / = 0 (m)",
          f"restarts (back at 0 within {BRIEF_RESTART:g} s)")


def _distance(value: float) -> str:
    return "-" if not np.isfinite(value) else f"{value:.3f}"


def _contact(seconds: float) -> str:
    return f"yes, {seconds:.2f} s" if seconds > 0.0 else "no"


def _approaches(approaches) -> str:
    if not approaches:
        return "-"
    return "; ".join(f"{first:.2f} / {'-' if zero is None else f'{zero:.2f}'}"
                     for first, zero in approaches)


def table_rows(metrics: list[RunMetrics]) -> list[list[str]]:
    ssm = {m.scenario: m.progress for m in metrics if m.law == "ssm"}
    rows = []
    for m in metrics:
        ratio = f"{m.progress / ssm[m.scenario]:.2f}" if ssm.get(m.scenario) else "-"
        rows.append([m.scenario, m.law, f"{m.progress:.3f}", ratio, f"{m.time_at_full_speed:.2f}",
                     f"{m.time_stopped:.2f}", _distance(m.min_clearance_moving),
                     _distance(m.min_clearance_at_rest), _contact(m.contact_moving_time),
                     _contact(m.contact_at_rest_time), _approaches(m.approaches),
                     f"{m.restarts} ({m.brief_restarts})"])
    return rows


def totals(metrics: list[RunMetrics]) -> list[list[str]]:
    """Per law: total progress, its ratio to ssm's, time stopped, runs with moving contact,
    restarts (brief ones)."""
    laws = list(dict.fromkeys(m.law for m in metrics))
    total = {law: sum(m.progress for m in metrics if m.law == law) for law in laws}
    rows = []
    for law in laws:
        runs = [m for m in metrics if m.law == law]
        ratio = f"{total[law] / total['ssm']:.2f}" if total.get("ssm") else "-"
        rows.append([law, f"{total[law]:.3f}", ratio,
                     f"{sum(m.time_stopped for m in runs):.1f}",
                     f"{sum(m.contact_moving for m in runs)} of {len(runs)}",
                     f"{sum(m.restarts for m in runs)} "
                     f"({sum(m.brief_restarts for m in runs)})"])
    return rows


def _markdown(header, rows) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(row) + " |" for row in rows]


def write_tables(metrics: list[RunMetrics], output: Path, wall_time: float) -> tuple[Path, Path]:
    md, csv_path = output / "table.md", output / "table.csv"
    lines = _markdown(HEADER, table_rows(metrics))
    lines += ["", "Suite totals:", ""]
    lines += _markdown(("law", "progress (cycles)", "progress / ssm", "stopped (s)",
                        "runs with contact while moving",
                        f"restarts (back at 0 within {BRIEF_RESTART:g} s)"),
                       totals(metrics))
    simulated = sum(m.duration for m in metrics)
    lines += ["", f"{len(metrics)} runs, {simulated:.0f} s simulated, wall time "
              f"{wall_time:.0f} s ({os.cpu_count()} cores)."]
    md.write_text("\n".join(lines) + "\n")
    with csv_path.open("w", newline="") as stream:
        writer = csv.writer(stream)
        fields = [k for k in asdict(metrics[0]) if k != "approaches"] if metrics else []
        writer.writerow(fields + ["contact_moving", "contact_at_rest", "approaches"])
        for m in metrics:
            row = asdict(m)
            writer.writerow([row[k] for k in fields]
                            + [int(m.contact_moving), int(m.contact_at_rest),
                               _approaches(m.approaches)])
    return md, csv_path


# --- the plots --------------------------------------------------------------------------

def plot_deltas(scenario: str, series: dict, laws, path: Path) -> Path:
    """Commanded delta of every law over time, and the nearest worker's distance."""
    figure = Figure(figsize=(10, 4.0), dpi=110)
    axis = figure.subplots()
    for law in laws:
        data = series[(scenario, law)]
        reference = law == "none"  # underneath, so the laws it would hide stay visible
        axis.plot(data["time"], data["delta"], color=LAW_COLOURS.get(law), label=law,
                  linewidth=1.0 if reference else 1.4, linestyle="--" if reference else "-",
                  zorder=1 if reference else 2)
    axis.set_ylim(-0.05, 1.1)
    axis.set_xlabel("time (s)")
    axis.set_ylabel("commanded delta")
    distance_axis = axis.twinx()
    reference = series[(scenario, laws[0])]
    distance_axis.plot(reference["time"], reference["distance"], color="black", alpha=0.4,
                       linestyle=":", label="nearest worker's distance from the base (m)")
    distance_axis.set_ylabel("distance from the base (m)")
    distance_axis.set_ylim(bottom=0.0)
    lines, labels = axis.get_legend_handles_labels()
    more = distance_axis.get_legend_handles_labels()
    figure.legend(lines + more[0], labels + more[1], loc="lower center", ncol=len(laws) + 1,
                  fontsize=8, frameon=False)
    axis.set_title(f"{scenario}: commanded speed scaling of each law")
    axis.grid(alpha=0.3)
    figure.tight_layout(rect=(0, 0.07, 1, 1))
    figure.savefig(path)
    return path


def plot_progress(metrics: list[RunMetrics], path: Path) -> Path:
    """Progress (cycles) per scenario, one bar per law."""
    scenarios = list(dict.fromkeys(m.scenario for m in metrics))
    laws = list(dict.fromkeys(m.law for m in metrics))
    value = {(m.scenario, m.law): m.progress for m in metrics}
    figure = Figure(figsize=(10, 4.2), dpi=110)
    axis = figure.subplots()
    width = 0.8 / len(laws)
    x = np.arange(len(scenarios))
    for i, law in enumerate(laws):
        axis.bar(x + (i - (len(laws) - 1) / 2) * width, [value[(s, law)] for s in scenarios],
                 width, label=law, color=LAW_COLOURS.get(law))
    axis.set_xticks(x, scenarios, rotation=20, ha="right", fontsize=8)
    axis.set_ylabel("progress (path cycles)")
    axis.set_title("Progress along the path per scenario and law")
    axis.legend(fontsize=8)
    axis.grid(alpha=0.3, axis="y")
    figure.tight_layout()
    figure.savefig(path)
    return path


def compare(paths=(), laws=LAWS, output: Path = DEFAULT_OUTPUT, duration=None, jobs=None,
            progress=True) -> tuple[list[RunMetrics], dict]:
    """Run and write everything (module docstring); returns the metrics and output paths."""
    unknown = [law for law in laws if law not in LAWS]
    if unknown:
        raise ValueError(f"unknown laws {unknown}; choose from {LAWS}")
    files = scenario_files(paths)
    from hrc_drake.scenario import load_scenario

    names = [load_scenario(f).name for f in files]  # fails early, with the file's error
    if len(set(names)) != len(names):
        raise ValueError(f"scenario names must be unique, got {names}")
    output = Path(output)
    (output / "runs").mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    metrics, series = run_all(files, list(laws), duration, jobs, output / "runs", progress)
    wall_time = time.perf_counter() - start
    paths = dict(zip(("table_md", "table_csv"), write_tables(metrics, output, wall_time),
                     strict=True))
    for name in names:
        paths[f"delta_{name}"] = plot_deltas(name, series, list(laws),
                                             output / f"delta_{name}.png")
    paths["progress"] = plot_progress(metrics, output / "progress.png")
    paths["wall_time"] = wall_time
    return metrics, paths


README_BEGIN = "<!-- compare-table: written by `hrc-drake compare --readme` -->"
README_END = "<!-- /compare-table -->"


def readme_parts(readme: Path) -> tuple[str, str]:
    """The README's text before and after its compare-table markers (they must be there)."""
    text = Path(readme).read_text()
    if text.count(README_BEGIN) != 1 or text.count(README_END) != 1:
        raise ValueError(f"{readme}: needs one {README_BEGIN!r} and one {README_END!r} line")
    head, rest = text.split(README_BEGIN)
    return head, rest.split(README_END)[1]


def update_readme(readme: Path, table_md: Path) -> None:
    """Put ``table_md`` between the README's compare-table markers."""
    head, tail = readme_parts(readme)
    Path(readme).write_text(f"{head}{README_BEGIN}\n{Path(table_md).read_text()}{README_END}"
                            f"{tail}")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenarios", nargs="*",
                        help="scenario files or folders (default: models/scenarios/suite/)")
    parser.add_argument("--laws", nargs="+", default=list(LAWS), choices=LAWS,
                        help="speed laws to run (default: all)")
    parser.add_argument("--output", default=str(DEFAULT_OUTPUT),
                        help="output folder (default outputs/compare/)")
    parser.add_argument("--duration", type=float, default=None,
                        help="simulated seconds of every scenario (default: each file's own)")
    parser.add_argument("--jobs", type=int, default=None,
                        help="parallel processes (default: one per core)")
    parser.add_argument("--readme", default=None,
                        help="also write the table into this README, between its "
                             "compare-table markers")


def main(args: argparse.Namespace) -> int:
    if args.duration is not None and not (np.isfinite(args.duration) and args.duration > 0):
        print(f"hrc-drake compare: --duration must be > 0, got {args.duration}", file=sys.stderr)
        return 2
    try:
        if args.readme:
            readme_parts(Path(args.readme))  # before the runs, not after them
        metrics, paths = compare(args.scenarios, args.laws, Path(args.output), args.duration,
                                 args.jobs)
    except (ValueError, FileNotFoundError, RuntimeError) as error:
        print(f"hrc-drake compare: {error}", file=sys.stderr)
        return 2
    if args.readme:
        update_readme(Path(args.readme), Path(paths["table_md"]))
    print(Path(paths["table_md"]).read_text(), end="")
    print(f"outputs in {Path(args.output).resolve()}/")
    return 0
