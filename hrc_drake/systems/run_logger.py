"""Logs a run at the control rate: the Fig. 9 signals, the robot and the humans.

``RunLogger`` samples its inputs every control period into arrays, kept per Context as
Drake's ``VectorLogSink`` keeps its log (a cache entry that nothing invalidates, written
by the publish event; ``VectorLogSink`` itself cannot hold the occupancy or the names of
what binds), and keeps the predicted occupancy every ``snapshot_period`` for the HTML
replay; or,
after ``stream_to(path)`` (the real-time runner), streams each row to ``log.csv`` and
keeps nothing in memory, so a run of any length uses the same memory. The step only
queues the row; a writer thread formats and writes it between control steps
(``CsvStream``), so no file write can stall the 20 ms loop.
``write_log_csv`` / ``read_log_csv`` store a log as ``log.csv``: enough to
replay the run against the humans' true bodies without the simulation.
"""

import csv
import threading
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from hrc_drake.human.polytope import Occupancy
from hrc_drake.human.poses import CONFIGURATION_SIZE
from hrc_drake.realtime import STEP_GATE

CONFIGURATION_FIELDS = (
    "x",
    "y",
    "theta",
    "rho",
    *(f"a{i}_right" for i in range(1, 5)),
    *(f"a{i}_left" for i in range(1, 5)),
)
"""Names of the 12 entries of a human configuration in the CSV (m, rad)."""

SCALAR_COLUMNS = (
    "time",
    "delta_commanded",
    "delta_applied",
    "min_distance",
    "tcp_speed",
    "tau",
    "cycle",
    "binding_slice",
)


class CsvStream:
    """``log.csv`` written by its own thread: :meth:`put` (the control step) only queues.

    A streamed run once stalled 15 ms in ``csv.writer.writerow`` inside the step (a
    traced loopback run): formatting a row costs 30 us at the median and its write can
    wait on the disk. The writer thread formats and writes the queued rows after each
    control step (``hrc_drake.realtime.STEP_GATE``; outside a runner it looks every
    ``poll`` s). Nothing is dropped: a write that fails, or a queue of more than
    ``max_backlog`` rows (the disk has stalled), makes the next :meth:`put` raise, which
    stops a runner's robot; :meth:`finish` writes what is left. Call :meth:`put` and
    :meth:`finish` from one thread.
    """

    def __init__(self, path: Path, header: Sequence[str], poll: float = 0.05,
                 max_backlog: int = 100_000):
        self.path = Path(path)
        self._file = self.path.open("w", newline="")
        self._writer = csv.writer(self._file)
        self._writer.writerow(header)
        self._rows = deque()
        self._poll, self._max_backlog = poll, max_backlog
        self._error: BaseException | None = None
        self._stopped = threading.Event()
        self._thread = threading.Thread(target=self._work, name="run log", daemon=True)
        self._thread.start()

    def put(self, row) -> None:
        """Queue ``row`` (``_csv_row``'s arguments; not changed afterwards); once
        finished, write it at once."""
        self._raise_failure()
        if self._stopped.is_set():
            self._writer.writerow(_csv_row(*row))
            return
        if len(self._rows) >= self._max_backlog:
            raise RuntimeError(f"the run log {self.path} is {len(self._rows)} rows behind the "
                               "control loop: its disk does not keep up")
        self._rows.append(row)

    def finish(self) -> None:
        """Stop the thread, write every queued row and flush (idempotent)."""
        self._stopped.set()
        STEP_GATE.wake_all()
        self._thread.join(timeout=10.0)
        if self._thread.is_alive():
            raise RuntimeError(f"the run log's writer is stuck writing {self.path}")
        self._raise_failure()
        self._write_queued()
        self._file.flush()

    def close(self) -> None:
        """:meth:`finish`, then close the file (also when finishing fails)."""
        try:
            self.finish()
        finally:
            self._file.close()

    def _raise_failure(self) -> None:
        if self._error is not None:
            raise RuntimeError(f"writing the run log {self.path} failed: "
                               f"{self._error!r}") from self._error

    def _write_queued(self) -> None:
        while self._rows:
            self._writer.writerow(_csv_row(*self._rows.popleft()))

    def _work(self) -> None:
        STEP_GATE.hold_off_steps()
        try:
            while not self._stopped.is_set():
                seen = STEP_GATE.steps_ended
                if not self._rows:
                    STEP_GATE.wait_step_end(self._poll, seen)  # the step does not wake us
                    continue
                STEP_GATE.wait_idle()
                self._write_queued()
        except BaseException as error:  # noqa: BLE001 - handed to the step by put()
            self._error = error


@dataclass
class _Memory:
    """The rows of one Context's log (``RunLogger``'s cache entry)."""

    rows: list = field(default_factory=list)
    q: list = field(default_factory=list)
    humans: list = field(default_factory=list)
    binding_segment: list = field(default_factory=list)
    binding_limb: list = field(default_factory=list)
    snapshots: list = field(default_factory=list)


class RunLogger(LeafSystem):
    """Samples the diagram's signals every ``period`` (a publish event; no state).

    ``kinematics`` (a ``SegmentKinematics``) gives the TCP speed ``|J_tcp v|``
    and the segment names; ``obstacle_names`` name the static obstacles the
    speed scaling sees after the occupancy's polytopes (binding index
    ``>= len(occupancy.polytopes)``; ``binding`` is [segment, polytope, slice]).
    ``cycles`` counts the completed path cycles (tau wraps at the end of each).
    ``human_names`` label ``true_configurations`` (``len(human_names) * 12``; empty when
    nobody's truth is known).

    .. pydrake_system::

        name: RunLogger
        input_ports:
        - commanded_override
        - applied_override
        - min_distance
        - binding
        - q
        - v
        - tau
        - cycles
        - occupancy
        - true_configurations
    """

    def __init__(
        self,
        kinematics,
        period: float,
        human_names: Sequence[str] = (),
        obstacle_names: Sequence[str] = (),
        snapshot_period: float = 0.2,
    ):
        super().__init__()
        self.kinematics = kinematics
        self.human_names = tuple(human_names)
        self._obstacle_names = tuple(obstacle_names)
        self._snapshot_period = snapshot_period
        n = kinematics.num_positions
        for name, size in (
            ("commanded_override", 1),
            ("applied_override", 1),
            ("min_distance", 1),
            ("binding", 3),
            ("q", n),
            ("v", n),
            ("tau", 1),
            ("cycles", 1),
        ):
            self.DeclareVectorInputPort(name, size)
        self.DeclareAbstractInputPort("occupancy", AbstractValue.Make(Occupancy()))
        self.DeclareVectorInputPort(
            "true_configurations", len(self.human_names) * CONFIGURATION_SIZE
        )
        self._ports = {
            self.get_input_port(i).get_name(): self.get_input_port(i)
            for i in range(self.num_input_ports())
        }  # looked up once: _record runs every control period
        self.DeclarePeriodicPublishEvent(period, 0.0, self._record)
        self.DeclareForcedPublishEvent(self._record)
        self._dof = n
        self._memory = self.DeclareCacheEntry(
            "run log", ValueProducer(allocate=lambda: AbstractValue.Make(_Memory()),
                                     calc=lambda context, value: None),
            {self.nothing_ticket()})

    def stream_to(self, path: Path) -> Path:
        """From now on stream each row to ``path`` (a ``log.csv``, header first,
        :class:`CsvStream`) instead of keeping it in the Context; no snapshots are kept.
        :meth:`log` reads the file back."""
        self.close_stream()
        self._stream = CsvStream(path, _header(self.human_names, self._dof))
        return self._stream.path

    def close_stream(self) -> None:
        """Write what is queued and close the streamed log (idempotent)."""
        stream, self._stream = getattr(self, "_stream", None), None
        if stream is not None:
            stream.close()

    def _memory_of(self, context) -> "_Memory":
        return self._memory.get_mutable_cache_entry_value(context).GetMutableValueOrThrow()

    def snapshots(self, root_context) -> list[tuple[float, tuple]]:
        """(time, polytopes) every ``snapshot_period`` logged in ``root_context`` (the
        Simulator's; none when streamed)."""
        return self._memory_of(self.GetMyContextFromRoot(root_context)).snapshots

    def _port(self, name, context):
        return self._ports[name].Eval(context)

    def _record(self, context):
        t = context.get_time()
        q = np.array(self._port("q", context))
        v = self._port("v", context)
        tau = self._port("tau", context)[0]
        tcp_speed = float(np.linalg.norm(self.kinematics.tcp_jacobian(q) @ v))
        occupancy = self._port("occupancy", context)
        segment, polytope, binding_slice = (
            int(round(x)) for x in self._port("binding", context))
        row = np.array(
            [
                t,
                self._port("commanded_override", context)[0],
                self._port("applied_override", context)[0],
                self._port("min_distance", context)[0],
                tcp_speed,
                tau,
                self._port("cycles", context)[0],
                binding_slice,
            ]
        )
        humans = (np.array(self._port("true_configurations", context)) if self.human_names
                  else np.zeros(0))
        segment_name = (
            self.kinematics.names[segment] if 0 <= segment < len(self.kinematics.names) else ""
        )
        limb_name = self._polytope_name(occupancy, polytope)
        if getattr(self, "_stream", None) is not None:
            self._stream.put((row, segment_name, limb_name, np.concatenate((q, humans))))
            return
        memory = self._memory_of(context)
        memory.rows.append(row)
        memory.q.append(q)
        if self.human_names:
            memory.humans.append(humans)
        memory.binding_segment.append(segment_name)
        memory.binding_limb.append(limb_name)
        if t + 1e-9 >= len(memory.snapshots) * self._snapshot_period:
            memory.snapshots.append((t, occupancy.polytopes if occupancy.valid else ()))

    def _polytope_name(self, occupancy, index: int) -> str:
        if index < 0:
            return ""
        polytopes = occupancy.polytopes
        if index < len(polytopes):
            polytope = polytopes[index]
            human = "" if polytope.human is None else f"{self._human_label(polytope.human)}:"
            return f"{human}{polytope.limb}"
        index -= len(polytopes)
        return self._obstacle_names[index] if index < len(self._obstacle_names) else ""

    def _human_label(self, human) -> str:
        if isinstance(human, int) and 0 <= human < len(self.human_names):
            return self.human_names[human]
        return str(human)

    def log(self, root_context) -> dict:
        """The log of ``root_context`` (the Simulator's) as arrays: the scalar columns, ``q``
        (n, 6), ``human_configurations`` (n, k, 12), ``binding_segment`` and
        ``binding_limb`` (n,) strings; when streamed, read back from the file
        (:meth:`stream_to`)."""
        if getattr(self, "_stream", None) is not None:
            self._stream.finish()
            log = read_log_csv(self._stream.path)
            log["human_names"] = self.human_names
            return log
        memory = self._memory_of(self.GetMyContextFromRoot(root_context))
        rows = np.array(memory.rows).reshape(-1, len(SCALAR_COLUMNS))
        log = {name: rows[:, i] for i, name in enumerate(SCALAR_COLUMNS)}
        log["q"] = np.array(memory.q).reshape(len(rows), self._dof)
        log["human_configurations"] = np.array(memory.humans).reshape(
            len(rows), len(self.human_names), CONFIGURATION_SIZE
        )
        log["binding_segment"] = np.array(memory.binding_segment, dtype=object)
        log["binding_limb"] = np.array(memory.binding_limb, dtype=object)
        log["human_names"] = self.human_names
        return log


def _header(human_names: Sequence[str], dof: int) -> list[str]:
    header = list(SCALAR_COLUMNS) + ["binding_segment", "binding_limb"]
    header += [f"q{i + 1}" for i in range(dof)]
    for name in human_names:
        header += [f"{name}_{field}" for field in CONFIGURATION_FIELDS]
    return header


def _csv_row(scalars, binding_segment: str, binding_limb: str, tail) -> list[str]:
    """One ``log.csv`` row: the scalar columns, the binding names, q and the humans."""
    return ([f"{x:.9g}" for x in scalars] + [binding_segment, binding_limb]
            + [f"{x:.9g}" for x in tail])


def write_log_csv(path: Path, log: dict) -> Path:
    """Write ``log`` (from ``RunLogger.log``) to ``path``; columns in ``_header`` order."""
    names = log["human_names"]
    count = len(log["time"])
    numeric_head = np.column_stack([log[name] for name in SCALAR_COLUMNS])
    numeric_tail = np.column_stack([log["q"], log["human_configurations"].reshape(count, -1)])
    path = Path(path)
    with path.open("w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(_header(names, log["q"].shape[1]))
        for i in range(count):
            writer.writerow(_csv_row(numeric_head[i], log["binding_segment"][i],
                                     log["binding_limb"][i], numeric_tail[i]))
    return path


def read_log_csv(path: Path) -> dict:
    """Read a ``log.csv`` back into the arrays of ``RunLogger.log``."""
    with Path(path).open(newline="") as stream:
        reader = csv.reader(stream)
        header = next(reader)
        rows = list(reader)
    columns = {name: i for i, name in enumerate(header)}
    table = np.array(rows, dtype=object).reshape(len(rows), len(header))

    def numeric(names):
        return table[:, [columns[name] for name in names]].astype(float)

    log = {name: numeric([name])[:, 0] for name in SCALAR_COLUMNS}
    log["binding_segment"] = table[:, columns["binding_segment"]]
    log["binding_limb"] = table[:, columns["binding_limb"]]
    log["q"] = numeric([name for name in header if name[:1] == "q" and name[1:].isdigit()])
    suffix = f"_{CONFIGURATION_FIELDS[0]}"
    names = tuple(name[: -len(suffix)] for name in header if name.endswith(suffix))
    humans = [numeric([f"{h}_{field}" for field in CONFIGURATION_FIELDS]) for h in names]
    log["human_configurations"] = (
        np.stack(humans, axis=1) if humans else np.zeros((len(rows), 0, CONFIGURATION_SIZE))
    )
    log["human_names"] = names
    return log
