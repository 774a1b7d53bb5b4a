"""The other machines of a loopback cell, each in a child process of its own.

In a real cell the IRC5 and the tracker are other machines. ``hrc-drake loopback`` and
``benchmarks/bench_runner_step.py`` used to run the simulated IRC5 (a 4 ms tick loop) and
the tracker (a 30 Hz sender) as threads of the runner's process, where they took the
interpreter lock from the control step; here each runs in a child process (the ``spawn``
start method: a fresh interpreter, nothing of the parent's threads or locks inherited),
as they would on their own hardware. The children read the parent's environment (the
pinned BLAS threads, ``hrc_drake.realtime.pin_threads``) and ignore SIGINT: a Ctrl-C
reaches the runner, which sends 0 before the controller is stopped. Each also stops by
itself once its parent is gone.

This module imports only the standard library at its top, so a child loads what it needs
(the controller: the path and the simulated IRC5; the tracker: the UDP streamer) and not
the runner's Diagram.
"""

import multiprocessing
import multiprocessing.connection
import signal
import socket
import time
from pathlib import Path

SPAWN = multiprocessing.get_context("spawn")
EMPTY_CELL = 2.0
"""Seconds of heartbeats (an empty cell) before the recording starts."""
START_TIMEOUT = 120.0
"""s a child may take to start (a fresh interpreter importing Drake on a loaded machine)."""


def stream_worker(port: int, recording, empty_cell: float = EMPTY_CELL,
                  sleep=time.sleep) -> int:
    """The tracker: heartbeats for ``empty_cell`` s, then the recording (a JSON-lines file);
    frames sent. ``sleep``: how it waits between frames."""
    from hrc_drake.tracking.frames import encode_heartbeat
    from hrc_drake.tracking.udp import read_recording, stream_recording

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sender:
        beats = int(round(30.0 * empty_cell))
        for _ in range(beats):
            sender.sendto(encode_heartbeat(time.time()).encode(), ("127.0.0.1", port))
            sleep(1.0 / 30.0)
    return beats + stream_recording(read_recording(recording), port, sleep=sleep)


class _Stopped(Exception):
    """Raised by a child's sleep once it is asked to stop, or its parent is gone."""


def _sleep_until_stopped(stop):
    def sleep(seconds: float) -> None:
        if stop.wait(seconds) or _orphaned():
            raise _Stopped
    return sleep


def _orphaned() -> bool:
    parent = multiprocessing.parent_process()
    return parent is not None and not parent.is_alive()


def _serve_controller(path_config, config, log_path, connection, stop) -> None:
    """The child: a SimulatedIrc5 on ``config`` running ``path_config``'s path; sends its
    port (or the exception that kept it from starting), then serves until ``stop``, its
    own ``duration`` or its parent's death."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        from hrc_drake.irc5.simulated import SimulatedIrc5
        from hrc_drake.robot.path import make_path

        controller = SimulatedIrc5(make_path(path_config), config, log_path=log_path).start()
    except Exception as error:  # noqa: BLE001 - reported to the parent, which raises it
        connection.send(error)
        return
    with controller:
        connection.send(controller.port)
        while controller.running and not stop.wait(0.2) and not _orphaned():
            pass


def _stream_tracker(port, recording, empty_cell, repeat, go, stop) -> None:
    """The child: waits for ``go``, then streams (again and again with ``repeat``) until
    done, ``stop`` or its parent's death (checked between frames)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    while not go.wait(0.2):
        if stop.is_set() or _orphaned():
            return
    sleep = _sleep_until_stopped(stop)
    try:
        stream_worker(port, recording, empty_cell, sleep)
        while repeat:
            from hrc_drake.tracking.udp import read_recording, stream_recording

            stream_recording(read_recording(recording), port, sleep=sleep)
    except _Stopped:
        pass


class ControllerProcess:
    """The simulated IRC5 (``hrc_drake.irc5.simulated``) in a child process; a context
    manager. ``path_config``: the scenario's ``PathConfig`` (the child builds the path);
    ``config``: a ``SimulatedIrc5Config``; ``log_path``: its CSV log (written by the
    child, closed when it stops). Entering waits until it listens; ``port`` is its TCP
    port."""

    def __init__(self, path_config, config, log_path: str | Path | None = None):
        config.validate()
        self._receive, send = SPAWN.Pipe(duplex=False)
        self._stop = SPAWN.Event()
        self._process = SPAWN.Process(
            target=_serve_controller, name="SimulatedIrc5",
            args=(path_config, config, None if log_path is None else str(log_path), send,
                  self._stop), daemon=True)
        self._send = send
        self.port: int | None = None

    @property
    def pid(self) -> int | None:
        return self._process.pid

    def start(self) -> "ControllerProcess":
        self._process.start()
        self._send.close()  # the child's end: a child that dies closes the pipe
        try:
            ready = multiprocessing.connection.wait(
                [self._receive, self._process.sentinel], START_TIMEOUT)
            if self._receive not in ready:
                raise RuntimeError("the simulated IRC5's process did not start "
                                   f"(exit code {self._process.exitcode})")
            reply = self._receive.recv()
        except BaseException:
            self.stop()
            raise
        if isinstance(reply, BaseException):
            self.stop()
            raise RuntimeError(f"the simulated IRC5 did not start: {reply}") from reply
        self.port = int(reply)
        return self

    def stop(self, timeout: float = 5.0) -> None:
        """Stop the controller (its sockets and log closed), waiting up to ``timeout``."""
        self._stop.set()
        _end(self._process, timeout)
        self._receive.close()

    def __enter__(self) -> "ControllerProcess":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


def _end(process, timeout: float) -> None:
    """Wait up to ``timeout`` s for a started child asked to stop, then terminate it."""
    if process.pid is not None:
        process.join(timeout)
        if process.is_alive():
            process.terminate()
            process.join(1.0)


class TrackerProcess:
    """A tracker replaying ``recording`` over UDP to ``port`` in a child process, from
    :meth:`go` on (``stream_worker``: ``empty_cell`` s of heartbeats, then the recording;
    ``repeat``: the recording again until stopped). ``start`` early (a child takes a
    moment to start), ``go`` when the runner's loop begins; a context manager."""

    def __init__(self, port: int, recording, empty_cell: float = EMPTY_CELL,
                 repeat: bool = False):
        self._go, self._stop = SPAWN.Event(), SPAWN.Event()
        self._process = SPAWN.Process(
            target=_stream_tracker, name="tracker", daemon=True,
            args=(port, str(recording), empty_cell, repeat, self._go, self._stop))

    @property
    def pid(self) -> int | None:
        return self._process.pid

    def start(self) -> "TrackerProcess":
        self._process.start()
        return self

    def go(self) -> None:
        self._go.set()

    def stop(self, timeout: float = 5.0) -> None:
        """Stop streaming (within a frame), waiting up to ``timeout`` s, then end it."""
        self._stop.set()
        _end(self._process, timeout)

    def __enter__(self) -> "TrackerProcess":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()
