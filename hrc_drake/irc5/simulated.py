"""A simulated IRC5 controller on a TCP socket, speaking ``PROTOCOL.md`` exactly.

It is what the tests, the notebooks and the loopback demo talk to in place of
the real cell: it runs the programmed path under the received speed override
with the same braking model as the simulation (``hrc_drake.robot.braking``),
answers each accepted command with its joints, and enforces the same rules as
the RAPID modules in ``rapid/``:

- one client at a time; a second connection is closed at once;
- a malformed or out-of-sequence command is counted, forces the override to 0
  and closes the connection (the RAPID side does the same: with fixed-width
  reads, closing is how it re-synchronises);
- no valid command within ``watchdog`` seconds, or no client, forces 0.

It runs in one background thread (a ``selectors`` loop ticking every
``period``), stops by itself after ``duration`` seconds and on :meth:`stop`,
and can write a CSV log of every tick.
"""


import argparse
import collections
import csv
import selectors
import signal
import socket
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hrc_drake.irc5.protocol import (
    STATE_ACK_VALID,
    STATE_WATCHDOG,
    JointReport,
    LineSplitter,
    ProtocolError,
    decode_override,
    encode_joint_report,
    seq_is_newer,
    seq_next,
)
from hrc_drake.robot.braking import BrakingConfig, step_override
from hrc_drake.robot.path import cycle_of

#: A client that does not read its replies is dropped once this much is queued.
_MAX_OUTBOX = 4096
#: At most this many ticks are caught up after a stall; beyond, time is skipped.
_MAX_CATCH_UP = 50

LOG_COLUMNS = (
    "time",
    "received_override",
    "applied_override",
    "tau",
    *(f"q{i}" for i in range(1, 7)),
    "watchdog",
    "connected",
)


@dataclass
class SimulatedIrc5Config:
    """How the simulated controller listens, ticks and brakes.

    ``watchdog``: longest gap between valid commands before the override is
    forced to 0 (the RAPID modules' ``HRC_WATCHDOG``). ``duration``: wall-clock
    seconds after which the server stops by itself.
    """

    host: str = "127.0.0.1"
    port: int = 0
    period: float = 0.004
    watchdog: float = 0.2
    duration: float = 600.0
    braking: BrakingConfig = field(default_factory=BrakingConfig)

    def validate(self, prefix: str = "irc5_sim") -> None:
        if not 0 <= self.port <= 65535:
            raise ValueError(f"{prefix}.port must be in [0, 65535], got {self.port}")
        for name in ("period", "watchdog", "duration"):
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0.0:
                raise ValueError(f"{prefix}.{name} must be a finite number > 0, got {value!r}")
        if self.watchdog < self.period:
            raise ValueError(
                f"{prefix}.watchdog must be >= {prefix}.period, got {self.watchdog} < {self.period}"
            )
        self.braking.validate(f"{prefix}.braking")


@dataclass(frozen=True)
class SimulatedIrc5Status:
    """A consistent snapshot of the controller, for tests and monitoring."""

    time: float
    connected: bool
    received_override: float
    applied_override: float
    tau: float
    q: np.ndarray
    watchdog: bool
    accepted: int
    rejected: int
    connections: int
    refused: int
    last_seq: int | None
    last_command: float | None  # the last accepted command (fraction), kept after a disconnect


class SimulatedIrc5:
    """The simulated controller. Use as a context manager, or ``start()``/``stop()``.

    ``path`` is the programmed joint path (a cyclic ``PiecewisePolynomial``,
    period = its duration); the robot starts at ``initial_tau`` (default: the
    start of the path) with the override at 0.
    """

    def __init__(
        self,
        path,
        config: SimulatedIrc5Config | None = None,
        log_path: str | Path | None = None,
        initial_tau: float | None = None,
    ):
        self.config = config or SimulatedIrc5Config()
        self.config.validate()
        self._t0, self._cycle = cycle_of(path)
        self._path = path
        self._log_path = Path(log_path) if log_path is not None else None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        # Set when the loop has closed everything. Waiting on it rather than on
        # Thread.join: a join interrupted by Ctrl-C can return early afterwards.
        self._done = threading.Event()
        self._thread: threading.Thread | None = None
        self._listener: socket.socket | None = None
        self._client: socket.socket | None = None
        self._selector = selectors.DefaultSelector()
        self._splitter = LineSplitter()
        self._outbox = bytearray()

        tau0 = self._t0 if initial_tau is None else float(initial_tau)
        self._tau = self._wrap(tau0)
        self._q = self._eval(self._tau)
        self._received = 0.0
        self._applied = 0.0
        self._delay = collections.deque([0.0] * self.config.braking.delay_steps(self.config.period))
        self._last_valid_time = -np.inf
        self._last_seq: int | None = None
        self._last_command: float | None = None
        self._reply_seq = 0
        self._watchdog = True
        self._sim_time = 0.0
        self._accepted = 0
        self._rejected = 0
        self._connections = 0
        self._refused = 0

    # -- lifecycle ---------------------------------------------------------------------------

    def start(self) -> "SimulatedIrc5":
        if self._thread is not None:
            raise RuntimeError("SimulatedIrc5 already started")
        listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        listener.bind((self.config.host, self.config.port))
        listener.listen(2)
        listener.setblocking(False)
        self._listener = listener
        self._selector.register(listener, selectors.EVENT_READ)
        self._thread = threading.Thread(target=self._run, name="SimulatedIrc5", daemon=True)
        self._thread.start()
        return self

    @property
    def port(self) -> int:
        if self._listener is None:
            raise RuntimeError("SimulatedIrc5 not started")
        return self._listener.getsockname()[1]

    @property
    def address(self) -> tuple[str, int]:
        return (self.config.host, self.port)

    @property
    def running(self) -> bool:
        return self._thread is not None and not self._done.is_set()

    def stop(self, timeout: float = 2.0) -> None:
        """Stop the loop, close every socket and the log (bounded by ``timeout``)."""
        self._stop.set()
        if self._thread is not None:
            self._done.wait(timeout)

    def wait(self, timeout: float | None = None) -> bool:
        """Block until the server stopped (by itself or on request); True if it did."""
        if self._thread is None:
            return True
        return self._done.wait(timeout)

    def __enter__(self) -> "SimulatedIrc5":
        return self.start() if self._thread is None else self

    def __exit__(self, *exc) -> None:
        self.stop()

    def status(self) -> SimulatedIrc5Status:
        with self._lock:
            return SimulatedIrc5Status(
                time=self._sim_time,
                connected=self._client is not None,
                received_override=self._received,
                applied_override=self._applied,
                tau=self._tau,
                q=self._q.copy(),
                watchdog=self._watchdog,
                accepted=self._accepted,
                rejected=self._rejected,
                connections=self._connections,
                refused=self._refused,
                last_seq=self._last_seq,
                last_command=self._last_command,
            )

    # -- the loop ----------------------------------------------------------------------------

    def _run(self) -> None:
        period = self.config.period
        start = time.monotonic()
        deadline = start + self.config.duration
        next_tick = start + period
        log_file = open(self._log_path, "w", newline="") if self._log_path else None
        writer = csv.writer(log_file) if log_file else None
        if writer:
            writer.writerow(LOG_COLUMNS)
        try:
            while not self._stop.is_set():
                now = time.monotonic()
                if now >= deadline:
                    break
                for key, _ in self._selector.select(max(0.0, min(next_tick, deadline) - now)):
                    if key.fileobj is self._listener:
                        self._accept()
                    else:
                        self._receive(time.monotonic() - start)
                self._flush()
                now = time.monotonic()
                ticks = 0
                while now >= next_tick:
                    row = self._tick(next_tick - start)
                    if writer:
                        writer.writerow(row)
                    next_tick += period
                    ticks += 1
                    if ticks >= _MAX_CATCH_UP:
                        next_tick = now + period
                        break
        finally:
            self._drop_client()
            self._selector.unregister(self._listener)
            self._listener.close()
            self._selector.close()
            if log_file:
                log_file.close()
            self._done.set()

    def _accept(self) -> None:
        try:
            conn, _ = self._listener.accept()
        except BlockingIOError:
            return
        if self._client is not None:
            conn.close()
            with self._lock:
                self._refused += 1
            return
        conn.setblocking(False)
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._selector.register(conn, selectors.EVENT_READ)
        self._splitter = LineSplitter()
        self._outbox.clear()
        with self._lock:
            self._client = conn
            self._connections += 1
            self._received = 0.0
            self._last_seq = None
            self._last_valid_time = -np.inf

    def _drop_client(self) -> None:
        """Close the client connection; the override goes to 0 at once."""
        if self._client is None:
            return
        client = self._client
        with self._lock:  # state first: whoever sees the socket close sees 0
            self._client = None
            self._received = 0.0
        self._selector.unregister(client)
        client.close()
        self._outbox.clear()

    def _receive(self, now: float) -> None:
        try:
            data = self._client.recv(4096)
        except BlockingIOError:
            return
        except OSError:
            data = b""
        if not data:
            self._drop_client()
            return
        for item in self._splitter.feed(data):
            try:
                if isinstance(item, ProtocolError):
                    raise item
                command = decode_override(item)
                if self._last_seq is not None and not seq_is_newer(command.seq, self._last_seq):
                    raise ProtocolError(f"sequence {command.seq} does not follow {self._last_seq}")
            except ProtocolError:
                with self._lock:
                    self._rejected += 1
                    self._received = 0.0
                self._drop_client()
                return
            with self._lock:
                self._accepted += 1
                self._received = command.percent / 100.0
                self._last_command = self._received
                self._last_seq = command.seq
                self._last_valid_time = now
                self._watchdog = False
                reply = self._reply()
            self._outbox += reply

    def _reply(self) -> bytes:
        """The JNT line for the current state (called with the lock held)."""
        self._reply_seq = seq_next(self._reply_seq)
        state = (STATE_ACK_VALID if self._last_seq is not None else 0) | (
            STATE_WATCHDOG if self._watchdog else 0
        )
        return encode_joint_report(
            JointReport(
                seq=self._reply_seq,
                ack_seq=self._last_seq if self._last_seq is not None else 0,
                applied_percent=100.0 * self._applied,
                state=state,
                joints_deg=tuple(np.degrees(self._q)),
            )
        )

    def _flush(self) -> None:
        if self._client is None or not self._outbox:
            return
        if len(self._outbox) > _MAX_OUTBOX:
            self._drop_client()
            return
        try:
            sent = self._client.send(self._outbox)
        except BlockingIOError:
            return
        except OSError:
            self._drop_client()
            return
        del self._outbox[:sent]

    def _tick(self, now: float) -> list:
        """One controller period: watchdog, latency, ramp, then advance along the path."""
        period = self.config.period
        with self._lock:
            stale = now - self._last_valid_time > self.config.watchdog
            self._watchdog = self._client is None or stale
            command = 0.0 if self._watchdog else self._received
            self._delay.append(command)
            delayed = self._delay.popleft()
            self._applied = step_override(self._applied, delayed, period, self.config.braking)
            self._tau = self._wrap(self._tau + self._applied * period)
            self._q = self._eval(self._tau)
            self._sim_time = now
            return [
                f"{now:.4f}",
                f"{command:.4f}",
                f"{self._applied:.4f}",
                f"{self._tau:.5f}",
                *(f"{v:.6f}" for v in self._q),
                int(self._watchdog),
                int(self._client is not None),
            ]

    def _wrap(self, tau: float) -> float:
        return self._t0 + (tau - self._t0) % self._cycle

    def _eval(self, tau: float) -> np.ndarray:
        return np.asarray(self._path.value(tau), dtype=float).reshape(6)


# -- hrc-drake irc5-sim ----------------------------------------------------------------------


def add_arguments(parser: argparse.ArgumentParser) -> None:
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument(
        "--scenario", type=Path, help="scenario yaml: runs its path, with its braking and irc5.port"
    )
    source.add_argument(
        "--path", type=Path, help="a yaml file with a 'path:' PathConfig (waypoints, cycle time)"
    )
    parser.add_argument("--host", default="127.0.0.1", help="address to bind (default loopback)")
    parser.add_argument(
        "--port", type=int, help="TCP port (default: the scenario's irc5.port, else any free port)"
    )
    parser.add_argument("--period", type=float, default=0.004, help="controller period, s")
    parser.add_argument("--watchdog", type=float, default=0.2, help="watchdog time, s")
    parser.add_argument("--duration", type=float, default=600.0, help="stop after this, s")
    parser.add_argument("--latency", type=float, help="override latency, s (default: scenario)")
    parser.add_argument("--stop-time", type=float, help="ramp time 100%% -> 0, s")
    parser.add_argument("--resume-time", type=float, help="ramp time 0 -> 100%%, s")
    parser.add_argument("--log", type=Path, help="CSV log of every controller tick")


def _load(args: argparse.Namespace):
    """The path, the braking model and the port, from a scenario or a path file."""
    from hrc_drake.robot.path import load_path_config, make_path

    if args.scenario is not None:
        from hrc_drake.scenario import load_scenario

        scenario = load_scenario(args.scenario)
        path_config, braking, port = scenario.path, scenario.braking, scenario.irc5.port
    else:
        path_config = load_path_config(args.path)
        braking, port = BrakingConfig(), 0
    braking = BrakingConfig(
        latency=braking.latency if args.latency is None else args.latency,
        stop_time=braking.stop_time if args.stop_time is None else args.stop_time,
        resume_time=braking.resume_time if args.resume_time is None else args.resume_time,
    )
    return make_path(path_config), braking, port if args.port is None else args.port


def main(args: argparse.Namespace) -> int:
    try:
        path, braking, port = _load(args)
        config = SimulatedIrc5Config(
            host=args.host,
            port=port,
            period=args.period,
            watchdog=args.watchdog,
            duration=args.duration,
            braking=braking,
        )
        config.validate()
        server = SimulatedIrc5(path, config, log_path=args.log).start()
    except (ValueError, OSError, RuntimeError) as error:
        print(f"hrc-drake irc5-sim: {error}", file=sys.stderr)
        return 2
    host, port = server.address
    print(f"irc5-sim: listening on {host}:{port} for {config.duration:g} s", flush=True)
    # Ctrl-C and SIGTERM set a flag that the short waits look at. A KeyboardInterrupt raised
    # inside Event.wait can leave the event's lock held, and the stop's own wait on it then
    # never returns: the CLI test's SIGINT hung it until the test's timeout in full
    # test-suite runs (three in a row), never when run alone.
    requested = []
    handlers = {sig: signal.signal(sig, lambda number, _: requested.append(number))
                for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        while not requested and not server.wait(0.2):
            pass
    finally:
        for sig, handler in handlers.items():
            signal.signal(sig, handler)
        server.stop()
    status = server.status()
    print(
        f"irc5-sim: stopped; {status.connections} connections, {status.accepted} commands "
        f"accepted, {status.rejected} rejected",
        flush=True,
    )
    return 0
