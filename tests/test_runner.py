"""The real-time runner: configuration, pacing, fail-safe exits, and a loopback cell.

The loopback tests run a simulated IRC5 in this process, ``hrc-drake run`` (or its
``main``) against it, and stream skeleton frames over UDP on 127.0.0.1.
"""

import argparse
import csv
import json
import math
import os
import signal
import socket
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from hrc_drake import runner
from hrc_drake.cell_processes import stream_worker
from hrc_drake.irc5.simulated import SimulatedIrc5, SimulatedIrc5Config
from hrc_drake.paths import model_file
from hrc_drake.robot.path import make_path
from hrc_drake.scenario import load_scenario
from hrc_drake.systems.run_logger import read_log_csv
from hrc_drake.tracking.frames import encode_heartbeat

RECORDING = model_file("recordings/worker_swap.jsonl")


# -- configuration -------------------------------------------------------------------------


def test_shipped_deployment_is_the_case_study_plus_hardware():
    scenario = runner.load_deployment()
    case_study = load_scenario()
    assert scenario.hardware.skeleton.receiver.host == "127.0.0.1"
    assert scenario.hardware.irc5.port == 1025
    assert scenario.control_period == 0.02 and scenario.duration == 0.0
    assert scenario.humans == []  # tracked, not scripted
    # Everything else is the case study's (based_on).
    for name in ("name", "robot", "path", "safety", "braking", "human", "sensor",
                 "static_obstacles"):
        assert getattr(scenario, name) == getattr(case_study, name), name


def test_bad_values_name_the_field(tmp_path):
    case_study = model_file("scenarios/case_study.yaml")
    bad = tmp_path / "deploy.yaml"
    bad.write_text(f"based_on: {case_study}\nhardware: {{irc5_period: -1}}\n")
    with pytest.raises(ValueError, match="scenario.hardware.irc5_period"):
        runner.load_deployment(bad)
    bad.write_text(f"based_on: {case_study}\nhardware: {{skeleton: {{poses: {{timeout: 0}}}}}}\n")
    with pytest.raises(ValueError, match="scenario.hardware.skeleton.poses.timeout"):
        runner.load_deployment(bad)
    bad.write_text(f"based_on: {case_study}\nhardware: {{realtime_priority: 120}}\n")
    with pytest.raises(ValueError, match="scenario.hardware.realtime_priority"):
        runner.load_deployment(bad)
    unknown = tmp_path / "unknown.yaml"
    unknown.write_text(f"based_on: {case_study}\nhardware: {{irc6: {{}}}}\n")
    with pytest.raises(RuntimeError, match="irc6"):
        runner.load_deployment(unknown)
    simulation_only = tmp_path / "simulation.yaml"
    simulation_only.write_text(f"based_on: {case_study}\n")
    with pytest.raises(ValueError, match="needs a hardware block"):
        runner.load_deployment(simulation_only)


def test_missing_file_is_a_clear_error(capsys):
    args = argparse.Namespace(
        deployment="no/such/deploy.yaml", duration=None, output=None,
        skeleton_port=None, irc5_port=None, realtime_priority=None,
    )
    assert runner.main(args) == 2
    assert "no deployment file" in capsys.readouterr().err


# -- pacing --------------------------------------------------------------------------------


class FakeClock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now

    def sleep(self, seconds):
        assert seconds > 0.0
        self.now += seconds


class FakeSimulator:
    """Advancing costs `cost(k)` seconds of the fake clock."""

    def __init__(self, clock, cost):
        self.clock, self.cost, self.steps = clock, cost, []

    def AdvanceTo(self, t):
        self.steps.append(t)
        self.clock.now += self.cost(len(self.steps))


def test_run_realtime_paces_to_the_wall_clock_and_counts_late_steps():
    clock = FakeClock()
    slow_steps = {5, 6}
    simulator = FakeSimulator(clock, lambda k: 0.025 if k in slow_steps else 0.001)
    stats = runner.run_realtime(simulator, 0.01, 0.1, runner.StopRequest(), clock, clock.sleep)
    assert simulator.steps == pytest.approx(np.arange(1, 11) * 0.01)
    assert stats.compute.size == 10
    # Step 5 ends at 0.04 + 0.025 = 0.065 > 0.05 and step 6 at 0.09 > 0.06; steps 7-9
    # start late and catch up 9 ms each; step 10 is on time again.
    assert stats.deadline_misses == 5
    assert stats.lateness[-1] < 0.0
    assert stats.as_dict()["compute_p50_us"] == pytest.approx(1000.0)
    assert clock.now == pytest.approx(0.1)


def test_run_realtime_stops_on_request():
    clock = FakeClock()
    stop = runner.StopRequest()
    simulator = FakeSimulator(clock, lambda k: (k == 3 and stop.set("SIGINT")) or 0.0)
    stats = runner.run_realtime(simulator, 0.01, 0.0, stop, clock, clock.sleep)
    assert len(simulator.steps) == 3 and stats.compute.size == 3
    assert stop.reason == "SIGINT"


# -- loopback cell -------------------------------------------------------------------------


@pytest.fixture
def controller(tmp_path):
    scenario = runner.load_deployment()
    # The controller outlives a cold start: with numba's cache empty and the machine
    # loaded, building the runner's Diagram took 140 s, and a 120 s controller had
    # already stopped when the loop began.
    config = SimulatedIrc5Config(port=0, braking=scenario.braking, duration=600.0)
    with SimulatedIrc5(make_path(scenario.path), config, log_path=tmp_path / "irc5.csv") as sim:
        yield sim


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def start_runner(tmp_path, controller, duration, skeleton_port):
    command = [
        sys.executable, "-m", "hrc_drake.cli", "run",
        "--duration", str(duration), "--output", str(tmp_path / "pc"),
        "--skeleton-port", str(skeleton_port), "--irc5-port", str(controller.port),
    ]
    process = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        env=dict(os.environ, PYTHONUNBUFFERED="1"),
    )
    # Wait until it listens for skeletons and has loaded its kernels: the loop starts
    # then (on an empty numba cache the warm-up took 10 s, under load).
    for line in process.stdout:
        if line.startswith("warm-up"):
            return process
    process.wait(timeout=10)
    raise AssertionError("hrc-drake run did not start")


def send_heartbeats(port, seconds, rate=30.0, done=None):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sender:
        start = time.monotonic()
        while time.monotonic() - start < seconds and not (done and done.is_set()):
            sender.sendto(encode_heartbeat(time.time()).encode(), ("127.0.0.1", port))
            time.sleep(1.0 / rate)


def read_irc5_log(path):
    with open(path, newline="") as handle:
        rows = list(csv.DictReader(handle))
    return {key: np.array([float(row[key]) for row in rows]) for key in rows[0]}


@pytest.mark.slow
def test_loopback_cell_stops_for_the_worker_and_applies_the_computed_override(
    tmp_path, controller
):
    port = free_udp_port()
    process = start_runner(tmp_path, controller, duration=25.0, skeleton_port=port)
    # The tracker: 2 s of an empty cell, then the recorded worker walking in, swapping the
    # box and going back to the door (19.5 s); then it goes silent.
    stream_worker(port, RECORDING)
    output, _ = process.communicate(timeout=60)
    assert process.returncode == 0, output
    controller.stop()

    pc = read_log_csv(tmp_path / "pc" / "log.csv")
    irc5 = read_irc5_log(tmp_path / "irc5.csv")
    commanded = np.round(100.0 * pc["delta_commanded"], 1)
    received = irc5["received_override"][irc5["connected"] > 0.5] * 100.0
    # Every override the controller acted on is one the PC computed (to the 0.1 % wire unit).
    distinct = np.unique(np.round(received, 1))
    assert np.all(np.min(np.abs(distinct[:, None] - commanded[None, :]), axis=1) <= 0.051)
    assert distinct.max() >= 99.9  # the robot ran at full speed in the empty cell ...
    # ... and stood still for the worker: the controller's path parameter stopped moving.
    tau = irc5["tau"]
    dt = np.median(np.diff(irc5["time"]))
    window = int(round(1.0 / dt))
    still = np.abs(tau[window:] - tau[:-window]) < 1e-9
    assert still.any(), "the robot never stood still for a whole second"
    # ... and resumed at full speed once the worker was back at the door.
    after_stop = irc5["received_override"][window + int(np.argmax(still)):]
    assert after_stop.max() >= 0.999
    # Once the tracker went silent the PC stopped the robot: delta 0 at the end.
    assert pc["delta_commanded"][-1] == 0.0
    assert irc5["received_override"][-1] == 0.0
    summary = json.loads((tmp_path / "pc" / "summary.json").read_text())
    assert "deadline_misses" in summary and "compute_p99_us" in summary
    for name in ("fit", "prediction"):  # each pass's work within its wall time
        assert 0.0 < summary[f"{name}_cpu_p50_us"] <= summary[f"{name}_p50_us"] + 100.0


@pytest.mark.slow
def test_sigint_sends_zero_and_exits_cleanly(tmp_path, controller):
    port = free_udp_port()
    process = start_runner(tmp_path, controller, duration=0.0, skeleton_port=port)
    send_heartbeats(port, 3.0)  # an empty cell: the robot runs
    assert controller.status().received_override > 0.5
    beats = threading.Thread(target=send_heartbeats, args=(port, 2.0), daemon=True)
    beats.start()
    process.send_signal(signal.SIGINT)
    output, _ = process.communicate(timeout=30)
    assert process.returncode == 0, output
    assert "stopped by SIGINT" in output
    assert controller.status().last_command == 0.0


def test_an_exception_sends_zero_and_exits_with_an_error(tmp_path, controller, monkeypatch):
    real = runner.run_realtime
    before_fault = []

    class UntilRunning:
        """Stops the real loop once the robot runs, or 60 s after the loop began (the
        build and the warm-up before it are not counted: on a loaded machine they took
        most of a fixed wait counted from the test's start)."""

        def __init__(self):
            self.deadline = time.monotonic() + 60.0

        def is_set(self):
            command = controller.status().last_command
            return ((command is not None and command > 0.5)
                    or time.monotonic() > self.deadline)

    def failing(simulator, period, duration, stop, *args):
        real(simulator, period, 0.0, UntilRunning())
        before_fault.append(controller.status().last_command)
        raise RuntimeError("injected fault")

    monkeypatch.setattr(runner, "run_realtime", failing)
    port = free_udp_port()
    done = threading.Event()
    beats = threading.Thread(target=send_heartbeats, args=(port, math.inf, 30.0, done),
                             daemon=True)
    beats.start()
    args = argparse.Namespace(
        deployment=None, duration=0.0, output=str(tmp_path / "pc"),
        skeleton_port=port, irc5_port=controller.port, realtime_priority=None,
    )
    try:
        assert runner.main(args) == 1
    finally:
        done.set()
    deadline = time.monotonic() + 2.0
    while controller.status().last_command != 0.0 and time.monotonic() < deadline:
        time.sleep(0.01)
    assert before_fault[0] > 0.5  # the robot was running when the fault struck
    assert controller.status().last_command == 0.0


# -- warm-up -------------------------------------------------------------------------------

WARM_UP_CHECK = r"""
import dataclasses, json, sys, time
import numba
import numpy as np
from pydrake.systems.analysis import Simulator
from hrc_drake import runner
from hrc_drake.paths import model_file
from hrc_drake.station import Hardware, build_diagram
from hrc_drake.systems.live_pose_source import LiveHumanPoseSource
from hrc_drake.tracking.frames import FrameValidator
from hrc_drake.tracking.udp import read_recording


def compiled():
    return {f"{name}.{attribute}": len(value.signatures)
            for name, module in list(sys.modules.items()) if name.startswith("hrc_drake")
            for attribute, value in vars(module).items()
            if isinstance(value, numba.core.registry.CPUDispatcher)}


class Recording:
    # Recorded frames of the worker nearest the robot, one per poll, stamped as received.
    def __init__(self, frames):
        self.frames, self.rejected = list(frames), 0

    def poll(self):
        if not self.frames:
            return []
        return [dataclasses.replace(self.frames.pop(0), received=time.monotonic())]


scenario = runner.load_deployment()
frames = []
for line in read_recording(model_file("recordings/worker_swap.jsonl")):
    try:
        frame = FrameValidator().parse(line)
    except ValueError:
        continue
    if frame.body >= 0:
        frames.append(frame)
pelvis = [np.linalg.norm(f.keypoints()["pelvis"][:2]) for f in frames]
nearest = int(np.argmin(pelvis))
start = max(nearest - 40, 0)
source = LiveHumanPoseSource(Recording(frames[start:start + 60]), scenario.human_model(),
                             scenario.sensor.period)
diagram, handles = build_diagram(scenario, hardware=Hardware(pose_source=source))
before = compiled()
seconds = runner.warm_up(handles)
warm = compiled()
simulator = Simulator(diagram)
simulator.AdvanceTo(2.0)
log = handles.logger.log(simulator.get_context())
print(json.dumps({"before": before, "warm": warm, "after": compiled(), "seconds": seconds,
                  "closest": float(min(pelvis)),
                  "binding": sorted(set(log["binding_limb"]) - {""})}))
"""


@pytest.mark.slow
def test_warm_up_compiles_every_kernel_the_run_calls():
    """In a fresh interpreter: after ``warm_up`` the Diagram run on recorded frames of the
    worker next to the robot (the fit with its calibration, the occupancy, the certificate)
    calls no kernel that was not compiled (or loaded) yet, and the fit's kernels were
    compiled by the warm-up itself, not by building the Diagram."""
    result = subprocess.run([sys.executable, "-c", WARM_UP_CHECK], capture_output=True,
                            text=True, timeout=600, env=dict(os.environ, OPENBLAS_NUM_THREADS="1"))
    assert result.returncode == 0, result.stderr
    figures = json.loads(result.stdout.strip().splitlines()[-1])
    assert figures["closest"] < 1.5  # the frames put the worker next to the robot
    assert figures["binding"]  # ... where the occupancy bound the command
    fit_kernels = [name for name in figures["warm"] if name.startswith(
        ("hrc_drake.human.least_squares", "hrc_drake.human.fit_kinematics"))]
    assert fit_kernels and all(figures["before"][name] == 0 for name in fit_kernels)
    assert any(figures["warm"][name] > 0 for name in fit_kernels)
    late = {name: (figures["warm"][name], count) for name, count in figures["after"].items()
            if count > figures["warm"].get(name, 0)}
    assert not late, f"compiled after the warm-up: {late}"
