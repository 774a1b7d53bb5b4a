"""``hrc-drake run deploy.yaml``: the real-time runner of a cell.

It builds the same Diagram as the simulation (``hrc_drake.station``), with
the live skeleton input in place of the scripted worker and the IRC5 link in
place of the simulated robot, and steps it at wall-clock rate, one control
period at a time. It logs like the simulation (``log.csv``, the Fig. 9 plots,
``summary.json``) and adds the cycle-time statistics and deadline misses.

Real time (``hrc_drake.realtime``): one BLAS/OpenMP thread (set by ``hrc_drake.cli``
before numpy loads); perception off the control step: the live pose source fits and the
occupancy predictor predicts in their own threads, handing their newest result over
through slots that never block (``LiveHumanPoseSource(background=True)``,
``BackgroundOccupancyPredictor``), computing between steps and woken by nothing in a
step (``STEP_GATE``); the log streamed to ``log.csv`` as it is sampled; the garbage
collector run between steps, not inside them; optionally the loop's thread under the
real-time scheduler (``hardware.realtime_priority``).

Fail-safe exits: on SIGINT (or SIGTERM) and on any exception the IRC5 link
sends 0 before it closes; an exception exits with status 1. What the
controller does when this process dies without a word is its own watchdog's
job (``hrc_drake/irc5/rapid``).
"""

import argparse
import json
import math
import signal
import sys
import threading
import time
import traceback
from array import array
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import PortDataType

from hrc_drake.human.poses import CONFIGURATION_SIZE, HumanConfigurations
from hrc_drake.paths import model_file
from hrc_drake.plots import paper_threshold, plot_scaling_distance, plot_tcp_speed
from hrc_drake.realtime import (
    STEP_GATE,
    SWITCH_INTERVAL,
    collect_garbage,
    gc_outside_steps,
    realtime_priority,
)
from hrc_drake.scenario import Scenario, load_scenario
from hrc_drake.simulation import summarize
from hrc_drake.station import StationHandles, build_diagram, make_hardware
from hrc_drake.systems.run_logger import write_log_csv

DEFAULT_DEPLOYMENT = "scenarios/deploy_loopback.yaml"


def load_deployment(filename=None) -> Scenario:
    """The deployment file (default: the shipped loopback one), validated: a scenario with
    a ``hardware`` block (``hrc_drake.scenario.HardwareConfig``), usually ``based_on`` the
    scenario file of the cell. Its ``control_period`` is the PC's (the override needs
    recomputing only as often as it is sent); ``duration`` 0 runs until SIGINT."""
    filename = Path(filename) if filename is not None else model_file(DEFAULT_DEPLOYMENT)
    if not filename.is_file():
        raise FileNotFoundError(f"no deployment file {filename}")
    scenario = load_scenario(filename)
    if scenario.hardware is None:
        raise ValueError(
            f"{filename}: a deployment file needs a hardware block (skeleton, irc5); "
            "models/scenarios/deploy_loopback.yaml shows one")
    if scenario.safety.law == "none":
        raise ValueError(
            f"{filename}: safety.law 'none' runs the robot at full speed whatever the "
            "humans do; it is a reference for `hrc-drake compare` only, and `hrc-drake run` "
            "refuses it. Choose occupancy, ssm or zone."
        )
    return scenario


@dataclass
class CycleStats:
    """Wall-clock cost of the control steps, and the steps that finished late."""

    compute: np.ndarray
    lateness: np.ndarray
    period: float

    @property
    def deadline_misses(self) -> int:
        return int(np.count_nonzero(self.lateness > 0.0))

    def as_dict(self) -> dict:
        if self.compute.size == 0:
            return {"cycles": 0, "deadline_misses": 0}
        micro = self.compute * 1e6
        return {
            "cycles": int(self.compute.size),
            "period_us": round(self.period * 1e6, 1),
            "compute_p50_us": round(float(np.percentile(micro, 50)), 1),
            "compute_p99_us": round(float(np.percentile(micro, 99)), 1),
            "compute_max_us": round(float(micro.max()), 1),
            "deadline_misses": self.deadline_misses,
            "worst_lateness_ms": round(float(max(self.lateness.max(), 0.0)) * 1e3, 2),
        }


class StopRequest:
    """Set by SIGINT/SIGTERM (or a caller) to end the run after the current step."""

    def __init__(self):
        self._event = threading.Event()
        self.reason = ""

    def set(self, reason: str) -> None:
        self.reason = self.reason or reason
        self._event.set()

    def is_set(self) -> bool:
        return self._event.is_set()


def run_realtime(simulator: Simulator, period: float, duration: float, stop: StopRequest,
                 clock=time.perf_counter, sleep=time.sleep) -> CycleStats:
    """Advance ``simulator`` one ``period`` at a time, paced to the wall clock.

    Step ``k`` computes the Diagram up to ``k * period`` and must be done by
    wall time ``start + k * period``; a step that finishes later is a deadline
    miss (its lateness is logged). The schedule does not slip to catch up: a
    late runner stays late in its log, where it can be seen. Background
    threads keep out of each step (``STEP_GATE``); the garbage collector runs
    after a step, before the sleep (``collect_garbage``), not inside one. The
    statistics take 16 bytes a step.
    """
    compute, lateness = array("d"), array("d")
    k = 0
    with gc_outside_steps():  # first: its one full collection takes ~0.1 s
        start = clock()
        try:
            while not stop.is_set() and (duration <= 0.0 or k * period < duration - 1e-9):
                k += 1
                deadline = start + k * period  # when step k + 1 begins
                # The gate's clock is perf_counter (a test's clock announces nothing).
                with STEP_GATE.stepping(deadline if clock is time.perf_counter else math.inf):
                    begin = clock()
                    simulator.AdvanceTo(k * period)
                    end = clock()
                compute.append(end - begin)
                lateness.append(end - deadline)
                collect_garbage()
                now = clock()
                if now < deadline:
                    sleep(deadline - now)
        finally:
            STEP_GATE.next_step_at(math.inf)  # no step due: background threads run freely
    return CycleStats(np.array(compute), np.array(lateness), period)


def warm_worker(model) -> np.ndarray:
    """A worker 1.2 m in front of the robot's base, facing it, arms hanging: close enough
    that the certificate scans the path against every limb."""
    p = np.zeros(CONFIGURATION_SIZE)
    p[:3] = [1.2, 0.0, np.pi]
    p[[7, 11]] = np.pi  # elbows straight
    if not model.is_admissible(p):
        raise ValueError("the warm-up worker is outside the human model's limits")
    return p


def warm_frames(model, worker: np.ndarray) -> list[dict]:
    """Keypoints of ``worker`` as a tracker reports them: off the model by up to 2 cm (the
    fit iterates, damped), then the same with the right wrist jumped 0.3 m (an outlier
    left out of a second fit)."""
    exact = model.keypoints(worker)
    offsets = 0.02 * np.sin(np.arange(3 * len(exact))).reshape(-1, 3)
    noisy = {name: position + offset for (name, position), offset
             in zip(exact.items(), offsets, strict=True)}
    jumped = dict(noisy, wrist_right=noisy["wrist_right"] + [0.0, 0.3, 0.0])
    return [noisy, noisy, jumped]


def warm_up(handles: StationHandles) -> float:
    """Run the compiled kernels of the run once, before its first real-time step; seconds.

    numba compiles a kernel at its first call (about 85 s in all on a fresh checkout) or
    loads it from its cache: in the real-time loop that would be spent in the first
    control steps and in the perception threads (poses timing out, the override 0). So a
    representative worker (``warm_worker``) goes through what a frame goes through: the
    pose source's fit (``warm_frames``: cold, warm-started, with an outlier; if the source
    has ``warm_up``), the occupancy predictor, and one update of the speed law on a
    scratch context at the path's start with that occupancy; then the logger's TCP
    Jacobian. Nothing the Diagram's Context holds is changed. Measured on the loopback
    cell, after the constructors' own warm-ups: 0.06-0.09 s with numba's cache, 3.8-7.4 s
    on an empty one.
    """
    begin = time.perf_counter()
    scenario, path = handles.scenario, handles.path
    model = scenario.human_model()
    worker = warm_worker(model)
    poses = HumanConfigurations(worker[None], np.zeros(1))
    if hasattr(handles.pose_source, "warm_up"):
        poses = handles.pose_source.warm_up(warm_frames(model, worker))
        if not (poses.valid and len(poses.ids) == 1):
            raise RuntimeError("warm-up: the pose source did not fit the warm-up worker")
    occupancy = handles.predictor.predict(poses, 0.0)
    if not (occupancy.valid and occupancy.polytopes):
        raise RuntimeError("warm-up: no occupancy predicted for the warm-up worker")
    tau = path.start_time()
    q = path.value(tau)[:, 0]
    inputs = {"occupancy": occupancy, "measured_configurations": poses, "q": q,
              "v_nominal": path.EvalDerivative(tau, 1)[:, 0], "tau": [tau]}
    law = handles.speed_law
    scratch = law.CreateDefaultContext()
    for i in range(law.num_input_ports()):
        port = law.get_input_port(i)
        value = inputs.get(port.get_name(), np.zeros(port.size()))  # controller_state: at rest
        port.FixValue(scratch, AbstractValue.Make(value) if port.get_data_type()
                      == PortDataType.kAbstractValued else value)
    law.EvalUniquePeriodicDiscreteUpdate(scratch)
    handles.kinematics.tcp_jacobian(q)
    return time.perf_counter() - begin


def _percentiles(name: str, seconds) -> dict:
    micro = np.asarray(seconds, dtype=float) * 1e6
    if micro.size == 0:
        return {}
    return {f"{name}_p50_us": round(float(np.percentile(micro, 50)), 1),
            f"{name}_p99_us": round(float(np.percentile(micro, 99)), 1),
            f"{name}_max_us": round(float(micro.max()), 1)}


def run_deployment(scenario: Scenario, stop: StopRequest, announce=print,
                   log_path: Path | None = None, on_start=None) -> dict:
    """Run the cell of ``scenario`` (a deployment: ``load_deployment``) until its
    ``duration`` or ``stop``; returns the summary.

    ``log_path``: stream the log there as it is sampled (bounded memory; the result's
    ``log`` is read back from it). ``on_start()``: called once the Diagram is built and
    warmed up, just before the first real-time step (a loopback's tracker starts then).
    The hardware (the IRC5 link, the pose source's thread and its receiver) and the
    predictor's thread are closed on every exit path, the link sending 0 first.
    """
    handles = None
    hardware = make_hardware(scenario)
    switch_interval = sys.getswitchinterval()
    try:
        # Measured on the 2-core VM with an empty numba cache: 118-140 s under load.
        announce("building the cell (a first run compiles the numba kernels: 1-2 min)",
                 flush=True)
        diagram, handles = build_diagram(scenario, hardware=hardware)
        if log_path is not None:
            Path(log_path).parent.mkdir(parents=True, exist_ok=True)
            handles.logger.stream_to(log_path)
        host, port = hardware.pose_source.receiver.address
        irc5 = scenario.hardware.irc5
        announce(f"skeleton input: udp://{host}:{port}", flush=True)
        announce(f"IRC5: tcp://{irc5.host}:{irc5.port}", flush=True)
        seconds = warm_up(handles)
        announce(f"warm-up (compiled kernels loaded): {seconds:.2f} s", flush=True)
        simulator = Simulator(diagram)
        simulator.Initialize()
        sys.setswitchinterval(SWITCH_INTERVAL)
        if on_start is not None:
            on_start()
        with realtime_priority(scenario.hardware.realtime_priority):  # this thread only
            stats = run_realtime(simulator, scenario.control_period, scenario.duration, stop)
        log = handles.logger.log(simulator.get_context())
    finally:
        sys.setswitchinterval(switch_interval)
        hardware.close()
        if handles is not None:
            handles.predictor.close()
            handles.logger.close_stream()
    summary = summarize(log, scenario.control_period)
    summary.update(stats.as_dict())
    # Wall time (the pass's latency, with its waits for the control step) and CPU time (the
    # pass's own work): in a 30-minute soak, fit p50 21.7 ms wall for 0.5 ms of work.
    summary.update(_percentiles("fit", hardware.pose_source.compute_times))
    summary.update(_percentiles("fit_cpu", hardware.pose_source.cpu_times))
    summary.update(_percentiles("prediction", handles.predictor.compute_times))
    summary.update(_percentiles("prediction_cpu", handles.predictor.cpu_times))
    summary["late_predictions"] = handles.predictor.late_updates
    summary["stopped_by"] = stop.reason or "duration"
    return {"summary": summary, "log": log, "log_path": log_path}


def write_deployment_outputs(scenario: Scenario, result: dict, output: Path) -> list[Path]:
    output.mkdir(parents=True, exist_ok=True)
    log = result["log"]
    csv_path = output / "log.csv"
    streamed = result.get("log_path")
    if streamed is None or Path(streamed).resolve() != csv_path.resolve():
        write_log_csv(csv_path, log)
    paths = [csv_path]
    if len(log["time"]):
        paths.append(plot_scaling_distance(
            log, output / "fig9_scaling_distance.png", paper_threshold(scenario)))
        paths.append(plot_tcp_speed(log, output / "fig9_tcp_speed.png"))
    summary_path = output / "summary.json"
    summary_path.write_text(json.dumps(result["summary"], indent=2) + "\n")
    paths.append(summary_path)
    return paths


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("deployment", nargs="?", default=None,
                        help="deployment YAML (default: the shipped loopback cell)")
    parser.add_argument("--duration", type=float, default=None,
                        help="seconds to run (default: the file's; 0 = until Ctrl-C)")
    parser.add_argument("--output", default=None, help="output folder")
    parser.add_argument("--skeleton-port", type=int, default=None,
                        help="UDP port for the skeleton stream (0: any free port)")
    parser.add_argument("--irc5-port", type=int, default=None, help="the controller's TCP port")
    parser.add_argument("--realtime-priority", type=int, default=None, metavar="P",
                        help="SCHED_FIFO priority 1-99 of the control loop's thread (needs "
                             "CAP_SYS_NICE; 0: ordinary; default: the file's)")


def main(args: argparse.Namespace) -> int:
    try:
        scenario = load_deployment(args.deployment)
        if args.duration is not None:
            scenario.duration = args.duration
        if args.skeleton_port is not None:
            scenario.hardware.skeleton.receiver.port = args.skeleton_port
        if args.irc5_port is not None:
            scenario.hardware.irc5.port = args.irc5_port
        if args.realtime_priority is not None:
            scenario.hardware.realtime_priority = args.realtime_priority
        scenario.validate()
    except (ValueError, FileNotFoundError, RuntimeError) as error:
        print(f"hrc-drake run: {error}", file=sys.stderr)
        return 2
    output = Path(args.output or scenario.output_dir or f"outputs/deploy_{scenario.name}")
    stop = StopRequest()
    previous = {
        sig: signal.signal(sig, lambda number, _: stop.set(signal.Signals(number).name))
        for sig in (signal.SIGINT, signal.SIGTERM)
    }
    try:
        result = run_deployment(scenario, stop, log_path=output / "log.csv")
    except Exception:  # noqa: BLE001 - the link has sent 0; say what happened and fail
        traceback.print_exc()
        print("hrc-drake run: stopped by an exception; the override was set to 0",
              file=sys.stderr)
        return 1
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    paths = write_deployment_outputs(scenario, result, output)
    summary = result["summary"]
    print(
        f"ran {summary['duration']:.1f} s, stopped by {summary['stopped_by']}: "
        f"{summary['cycles']} cycles, compute p50 {summary.get('compute_p50_us', 0)} us, "
        f"p99 {summary.get('compute_p99_us', 0)} us, "
        f"{summary['deadline_misses']} deadline misses"
    )
    print(f"outputs in {output.resolve()}/: " + ", ".join(path.name for path in paths))
    return 0
