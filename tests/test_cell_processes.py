"""The loopback cell's controller and tracker in child processes (hrc_drake.cell_processes),
and ``hrc-drake loopback`` run with them: the runner's process holds only its own threads."""

import csv
import json
import multiprocessing
import os
import signal
import socket
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from hrc_drake import loopback
from hrc_drake.cell_processes import ControllerProcess, TrackerProcess
from hrc_drake.irc5.protocol import (
    LineSplitter,
    OverrideCommand,
    decode_joint_report,
    encode_override,
)
from hrc_drake.irc5.simulated import SimulatedIrc5Config
from hrc_drake.paths import model_file
from hrc_drake.robot.path import PathConfig
from hrc_drake.runner import load_deployment
from hrc_drake.systems.run_logger import read_log_csv
from hrc_drake.tracking.udp import read_recording


def pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def wait_until(predicate, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.05)
    return predicate()


def test_the_controller_process_serves_the_protocol_and_writes_its_log(tmp_path):
    scenario = load_deployment()
    config = SimulatedIrc5Config(port=0, braking=scenario.braking, duration=30.0)
    log = tmp_path / "irc5.csv"
    with ControllerProcess(scenario.path, config, log_path=log) as controller:
        assert controller.pid != os.getpid() and pid_alive(controller.pid)
        with socket.create_connection(("127.0.0.1", controller.port), timeout=5.0) as peer:
            peer.sendall(encode_override(OverrideCommand(seq=1, percent=50.0)))
            splitter, lines = LineSplitter(), []
            while not lines:
                lines = splitter.feed(peer.recv(4096))
            time.sleep(0.1)  # connected for some 25 ticks, within the watchdog
        reply = decode_joint_report(lines[0])
        assert reply.ack_seq == 1
        pid = controller.pid
    assert not pid_alive(pid) or wait_until(lambda: not pid_alive(pid), 2.0)
    with open(log, newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert rows and max(float(row["received_override"]) for row in rows) == 0.5


def test_a_controller_that_cannot_start_raises_its_reason():
    scenario = load_deployment()
    path = scenario.path  # played 100 times faster than the axes can follow: make_path refuses
    unreachable = PathConfig(path.waypoints_deg, [t / 100.0 for t in path.times],
                             path.cycle_time / 100.0)
    config = SimulatedIrc5Config(port=0, braking=scenario.braking, duration=30.0)
    with pytest.raises(RuntimeError, match="did not start: .*too fast"):
        ControllerProcess(unreachable, config).start()


ORPHAN = r"""
import sys, time
from hrc_drake.cell_processes import ControllerProcess
from hrc_drake.irc5.simulated import SimulatedIrc5Config
from hrc_drake.runner import load_deployment

scenario = load_deployment()
controller = ControllerProcess(scenario.path, SimulatedIrc5Config(port=0, duration=60.0))
controller.start()
print(controller.pid, flush=True)
time.sleep(60)
"""


def test_a_controller_whose_parent_died_stops_by_itself():
    parent = subprocess.Popen([sys.executable, "-c", ORPHAN], stdout=subprocess.PIPE,
                              text=True)
    try:
        child = int(parent.stdout.readline())
        assert pid_alive(child)
    finally:
        parent.send_signal(signal.SIGKILL)
        parent.wait(timeout=10)
    assert wait_until(lambda: not pid_alive(child), 5.0), "the controller outlived its parent"


def test_the_tracker_process_streams_only_after_go(tmp_path):
    recording = tmp_path / "short.jsonl"
    recording.write_text("\n".join(read_recording(
        model_file(loopback.RECORDING))[:15]) + "\n")
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as receiver:
        receiver.bind(("127.0.0.1", 0))
        receiver.settimeout(0.5)
        with TrackerProcess(receiver.getsockname()[1], recording, empty_cell=0.2) as tracker:
            time.sleep(1.0)  # started, waiting
            with pytest.raises(TimeoutError):
                receiver.recv(65536)
            tracker.go()
            received = []
            receiver.settimeout(10.0)
            while len(received) < 6 + 15:
                received.append(json.loads(receiver.recv(65536)))
    assert [m.get("body") for m in received[6:]] == [
        json.loads(line).get("body") for line in recording.read_text().splitlines()]


def test_the_tracker_process_stops_within_a_frame_when_asked(tmp_path):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as receiver:
        receiver.bind(("127.0.0.1", 0))
        receiver.settimeout(10.0)
        tracker = TrackerProcess(receiver.getsockname()[1], model_file(loopback.RECORDING),
                                 repeat=True).start()
        tracker.go()
        receiver.recv(65536)  # streaming: a 19.5 s recording, looped
        begin = time.monotonic()
        tracker.stop(timeout=2.0)
        assert time.monotonic() - begin < 1.0
        assert tracker._process.exitcode == 0  # returned by itself, not terminated


@pytest.mark.slow
def test_loopback_runs_the_controller_and_the_tracker_in_their_own_processes(
        tmp_path, monkeypatch):
    recording = tmp_path / "short.jsonl"
    recording.write_text("\n".join(read_recording(
        model_file(loopback.RECORDING))[:150]) + "\n")  # 5 s of the worker
    real, seen = loopback.run_deployment, {}

    def run_deployment(scenario, stop, **options):
        on_start = options["on_start"]

        def started():
            seen["threads"] = [thread.name for thread in threading.enumerate()]
            seen["children"] = sorted(p.name for p in multiprocessing.active_children())
            on_start()
        return real(scenario, stop, **dict(options, on_start=started))

    monkeypatch.setattr(loopback, "run_deployment", run_deployment)
    result = loopback.run_loopback(tmp_path / "out", recording)
    assert seen["children"] == ["SimulatedIrc5", "tracker"]
    assert "SimulatedIrc5" not in seen["threads"]
    assert multiprocessing.active_children() == []  # both stopped on return
    out = tmp_path / "out"
    pc = read_log_csv(out / "log.csv")
    with open(out / "irc5.csv", newline="") as handle:
        rows = [row for row in csv.DictReader(handle) if row["connected"] == "1"]
    assert rows, "the runner never connected to the controller"
    received = np.unique(np.round([100.0 * float(r["received_override"]) for r in rows], 1))
    commanded = np.round(100.0 * pc["delta_commanded"], 1)
    assert np.all(np.min(np.abs(received[:, None] - commanded[None, :]), axis=1) <= 0.051)
    assert received.max() >= 99.9  # the empty cell's heartbeats arrived: the robot ran
    summary = json.loads((out / "summary.json").read_text())
    assert summary["cycles"] == result["summary"]["cycles"] == len(pc["time"]) - 1  # + t = 0
