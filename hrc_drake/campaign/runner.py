"""Running a campaign on Dask distributed: every (draw, law) an independent task.

A task is plain data (``Task``: the draw's number, the law, what was drawn and the drawn
scenario as YAML text); ``run_task`` runs in a Dask worker, loads the scenario from the text,
builds its own Diagram, simulates it and returns a flat dict of metrics (``RESULT_FIELDS``).
Nothing of Drake crosses a process boundary. An exception in a task becomes an error row
(``status = error`` and the message), never a lost run; so does a task whose worker died.

Rows are appended to ``runs.csv`` in the output folder as they finish, so a campaign stopped
half-way resumes: a rerun skips every (draw, law) with an ``ok`` row and retries the errors.
The spec is kept next to the rows (``spec.yaml``); a rerun with a different spec in the same
folder is refused.
"""

from __future__ import annotations

import contextlib
import csv
import math
import os
import threading
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

from hrc_drake.campaign.spec import CampaignSpec, campaign_text

RESULTS_FILE = "runs.csv"
SPEC_FILE = "spec.yaml"
DRAW_FIELDS = ("draw", "law", "group", "beyond_limits", "factor", "scripted", "clips",
               "dropouts", "sensor_rate", "sensor_latency")
METRIC_FIELDS = ("duration", "progress", "time_at_full_speed", "time_stopped",
                 "min_clearance_moving", "min_clearance_at_rest", "contact_moving_time",
                 "contact_at_rest_time", "cycles_completed")
RESULT_FIELDS = DRAW_FIELDS + ("status", "error") + METRIC_FIELDS + ("wall_time", "cpu_time",
                                                                     "host")
"""The columns of ``runs.csv``, in order (``wall_time`` and ``cpu_time``: s the task took, on
the clock and in the worker process's CPU)."""
EXECUTIONS_FILE = "executions.csv"
EXECUTION_FIELDS = ("started_utc", "tasks", "workers", "wall_time")
"""One row per execution of the campaign into the folder (a resumed one adds a row)."""


@dataclass(frozen=True)
class Task:
    """One (draw, law) run as plain data: what is sent to a worker."""

    draw: int
    law: str
    group: str
    beyond_limits: bool
    factor: float
    scripted: int
    clips: int
    dropouts: int
    sensor_rate: float
    sensor_latency: float
    scenario_yaml: str


def make_tasks(spec: CampaignSpec, skip=frozenset()) -> list[Task]:
    """Every (draw, law) of ``spec`` not in ``skip``, drawn on the base scenario's cell."""
    from hrc_drake.campaign.draw import draw_scenario
    from hrc_drake.scenario import load_scenario

    base = load_scenario(spec.base_scenario_path())
    tasks = []
    for index in range(spec.draws):
        laws = [law for law in spec.laws if (index, law) not in skip]
        if not laws:
            continue
        drawn = draw_scenario(spec, base, index)
        for law in laws:
            tasks.append(Task(index, law, drawn.group, drawn.beyond_limits, drawn.factor,
                              drawn.scripted, drawn.clips, drawn.dropouts,
                              drawn.scenario.sensor.rate, drawn.scenario.sensor.latency,
                              drawn.yaml_for(law)))
    return tasks


def scenario_metrics(scenario) -> dict:
    """Simulate a validated scenario and measure it (``hrc_drake.compare.measure``, against
    the workers' true bodies every control period): ``METRIC_FIELDS``."""
    from pydrake.systems.analysis import Simulator

    from hrc_drake.compare import measure, worker_distances
    from hrc_drake.robot.segments import SegmentKinematics, load_segments
    from hrc_drake.simulation import true_body_clearances
    from hrc_drake.station import build_diagram
    from hrc_drake.systems.speed_laws import robot_base_axis

    diagram, handles = build_diagram(scenario)
    simulator = Simulator(diagram)
    simulator.Initialize()
    simulator.AdvanceTo(scenario.duration)
    log = handles.logger.log(simulator.get_context())
    # The Diagram's own plant; margin 0: the capsules themselves against the true bodies.
    kinematics = SegmentKinematics(handles.plant, load_segments(scenario.robot.segments_path()),
                                   0.0)
    clearance = true_body_clearances(log, scenario.human_model(), kinematics)
    metrics = measure(log, scenario, scenario.safety.law, clearance,
                      worker_distances(log, robot_base_axis()))
    row = {name: getattr(metrics, name) for name in METRIC_FIELDS[:-1]}
    row["cycles_completed"] = int(log["cycle"][-1]) if len(log["cycle"]) else 0
    return row


def run_task(task: Task) -> dict:
    """Run one task (in a Dask worker): the row of ``runs.csv``; an exception is an error
    row with its message."""
    import socket

    from pydrake.common.yaml import yaml_load_typed

    from hrc_drake.scenario import Scenario

    start, cpu = time.perf_counter(), time.process_time()
    row = {name: getattr(task, name) for name in DRAW_FIELDS}
    try:
        scenario = yaml_load_typed(schema=Scenario, data=task.scenario_yaml)
        scenario.validate()
        row.update(scenario_metrics(scenario), status="ok", error="")
    except Exception as error:  # a failed run is a result to report, not a lost one
        row.update(status="error", error=_error_text(error))
    row["wall_time"] = round(time.perf_counter() - start, 3)
    row["cpu_time"] = round(time.process_time() - cpu, 3)
    row["host"] = socket.gethostname()
    return row


def _error_text(error: BaseException) -> str:
    where = traceback.extract_tb(error.__traceback__)
    place = f" ({Path(where[-1].filename).name}:{where[-1].lineno})" if where else ""
    return f"{type(error).__name__}: {error}{place}".replace("\n", " ")[:400]


# --- the results file ---------------------------------------------------------------------

def _parse(name: str, text: str):
    if name in ("law", "group", "status", "error", "host"):
        return text
    if name == "beyond_limits":
        return text in ("True", "true", "1")
    if text == "":
        return math.nan
    if name in ("draw", "scripted", "clips", "dropouts", "cycles_completed"):
        return int(float(text))
    return float(text)


def read_results(path: Path) -> list[dict]:
    """The rows of a ``runs.csv`` (typed); empty if there is none yet."""
    path = Path(path)
    if not path.is_file():
        return []
    with path.open(newline="") as stream:
        reader = csv.DictReader(stream)
        if tuple(reader.fieldnames or ()) != RESULT_FIELDS:
            raise ValueError(f"{path}: not a campaign results file (columns "
                             f"{reader.fieldnames})")
        return [{name: _parse(name, row[name]) for name in RESULT_FIELDS} for row in reader]


def latest_rows(rows: list[dict]) -> dict:
    """The last row per (draw, law): a retried error is replaced by its rerun."""
    return {(row["draw"], row["law"]): row for row in rows}


class _ResultsWriter:
    """Appends rows to ``runs.csv`` as they arrive (from the collecting thread)."""

    def __init__(self, path: Path):
        new = not path.is_file()
        self._stream = path.open("a", newline="")
        self._writer = csv.DictWriter(self._stream, RESULT_FIELDS)
        if new:
            self._writer.writeheader()
        self._lock = threading.Lock()

    def write(self, row: dict) -> None:
        with self._lock:
            self._writer.writerow({name: row.get(name, "") for name in RESULT_FIELDS})
            self._stream.flush()

    def close(self) -> None:
        self._stream.close()


# --- the cluster --------------------------------------------------------------------------

@contextlib.contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None):
    """A Dask client: of the cluster at ``scheduler``, or of a ``LocalCluster`` with
    ``workers`` worker processes (default one per core), one thread each: a run is
    single-threaded Python and numpy, so a process per core fills the machine."""
    from dask.distributed import Client, LocalCluster

    if scheduler:
        with Client(scheduler) as client:
            yield client
        return
    from hrc_drake.realtime import THREAD_VARIABLES

    count = workers or os.cpu_count() or 1
    # One BLAS/OpenMP/numba thread per worker process (the spawned workers inherit it).
    for name in THREAD_VARIABLES:
        os.environ.setdefault(name, "1")
    with LocalCluster(n_workers=count, threads_per_worker=1, processes=True,
                      dashboard_address=":0", memory_limit=0) as cluster, \
            Client(cluster) as client:
        yield client


def execute(tasks: list[Task], client, writer=None, progress: bool = False, task_function=None
            ) -> list[dict]:
    """Run ``tasks`` on ``client``'s cluster; every finished row goes to ``writer`` as it
    arrives. A task whose future fails (its worker died) is an error row too."""
    from dask.distributed import as_completed

    if not tasks:
        return []
    function = task_function or run_task
    futures = client.map(function, tasks, pure=False,
                         key=[f"run-{t.draw}-{t.law}-{time.time_ns()}" for t in tasks])
    task_of = {future.key: task for future, task in zip(futures, tasks, strict=True)}
    rows = []

    def collect():
        for future in as_completed(futures):
            try:
                row = future.result()
            except Exception as error:  # the worker, not the run, failed
                task = task_of[future.key]
                row = {name: getattr(task, name) for name in DRAW_FIELDS}
                row.update(status="error", error=_error_text(error))
            rows.append(row)
            if writer is not None:
                writer.write(row)

    collector = threading.Thread(target=collect, name="campaign-results", daemon=True)
    collector.start()
    if progress:
        from dask.distributed import progress as show_progress

        show_progress(futures, notebook=False, multi=False, interval="1s")
        print(flush=True)
    collector.join()
    return rows


def prepare_output(spec: CampaignSpec, output: Path) -> dict:
    """Create ``output``, keep the spec there (refusing another campaign's folder), and
    return the finished rows already in it, keyed by (draw, law)."""
    output.mkdir(parents=True, exist_ok=True)
    text = campaign_text(spec)
    kept = output / SPEC_FILE
    if kept.is_file() and kept.read_text() != text:
        raise ValueError(f"{output} holds another campaign's results ({kept} differs from this "
                         "spec); choose another --output")
    kept.write_text(text)
    return latest_rows(read_results(output / RESULTS_FILE))


def run_campaign(spec: CampaignSpec, output: Path, scheduler: str | None = None,
                 workers: int | None = None, progress: bool = False, client=None) -> dict:
    """Run every (draw, law) of ``spec`` not already finished in ``output``, on ``client``
    or on a cluster of its own (``dask_client(scheduler, workers)``); returns ``{"rows": all
    rows (latest per task), "ran": how many ran now, "wall_time": s, "workers": how many
    Dask workers ran them}``."""
    output = Path(output)
    done = {key: row for key, row in prepare_output(spec, output).items()
            if row["status"] == "ok"}
    tasks = make_tasks(spec, skip=frozenset(done))
    started = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    start = time.perf_counter()
    writer = _ResultsWriter(output / RESULTS_FILE)
    count = 0
    try:
        if tasks:
            with (contextlib.nullcontext(client) if client is not None
                  else dask_client(scheduler, workers)) as used:
                count = len(used.scheduler_info(n_workers=-1)["workers"])
                execute(tasks, used, writer, progress)
    finally:
        writer.close()
    wall_time = time.perf_counter() - start
    if tasks:
        _append_execution(output / EXECUTIONS_FILE, [started, len(tasks), count,
                                                      round(wall_time, 1)])
    rows = latest_rows(read_results(output / RESULTS_FILE))
    wanted = [(index, law) for index in range(spec.draws) for law in spec.laws]
    return {"rows": [rows[key] for key in wanted if key in rows], "ran": len(tasks),
            "wall_time": wall_time, "workers": count}


def _append_execution(path: Path, values: list) -> None:
    new = not path.is_file()
    with path.open("a", newline="") as stream:
        writer = csv.writer(stream)
        if new:
            writer.writerow(EXECUTION_FIELDS)
        writer.writerow(values)


def read_executions(output: Path) -> list[dict]:
    """The executions of the campaign in ``output`` (``EXECUTION_FIELDS``), oldest first."""
    path = Path(output) / EXECUTIONS_FILE
    if not path.is_file():
        return []
    with path.open(newline="") as stream:
        return [{"started_utc": row["started_utc"], "tasks": int(row["tasks"]),
                 "workers": int(row["workers"]), "wall_time": float(row["wall_time"])}
                for row in csv.DictReader(stream)]

