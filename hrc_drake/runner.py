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
``BackgroundOccupancyPredictor``), and computing between steps (``STEP_GATE``); the
log streamed to ``log.csv`` as it is sampled; the garbage collector run between steps,
not inside them.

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
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_load_typed
from pydrake.systems.analysis import Simulator

from hrc_drake.irc5.client import Irc5ClientConfig
from hrc_drake.paths import model_file
from hrc_drake.plots import paper_threshold, plot_scaling_distance, plot_tcp_speed
from hrc_drake.realtime import (
    STEP_GATE,
    SWITCH_INTERVAL,
    collect_garbage,
    gc_outside_steps,
)
from hrc_drake.robot.path import make_path
from hrc_drake.scenario import Scenario, load_scenario
from hrc_drake.simulation import summarize
from hrc_drake.station import Hardware, build_diagram
from hrc_drake.systems.irc5_output import Irc5Output
from hrc_drake.systems.live_pose_source import LiveInputConfig, make_live_pose_source
from hrc_drake.systems.run_logger import write_log_csv

DEFAULT_DEPLOYMENT = "scenarios/deploy_loopback.yaml"


@dataclass
class DeploymentConfig:
    """A cell: which scenario describes it, where the skeletons and the controller are.

    ``scenario`` (a path relative to this file, or absolute) gives the robot,
    path, safety, braking and human model settings; its scripted humans are
    not used. ``control_period`` replaces the scenario's: the PC needs to
    recompute the override only as often as it sends it (``irc5_period``);
    the controller applies it every 50 ms. ``duration`` 0 runs until SIGINT.
    ``output_dir`` empty writes to ``outputs/deploy_<scenario name>``.
    """

    scenario: str = "case_study.yaml"
    skeleton: LiveInputConfig = field(default_factory=LiveInputConfig)
    irc5: Irc5ClientConfig = field(default_factory=Irc5ClientConfig)
    irc5_period: float = 0.02
    control_period: float = 0.02
    duration: float = 0.0
    output_dir: str = ""

    def validate(self, prefix: str = "deployment") -> None:
        self.skeleton.validate(f"{prefix}.skeleton")
        self.irc5.validate(f"{prefix}.irc5")
        for name in ("irc5_period", "control_period"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0.0):
                raise ValueError(f"{prefix}.{name} must be > 0 (s), got {value!r}")
        if not (np.isfinite(self.duration) and self.duration >= 0.0):
            raise ValueError(f"{prefix}.duration must be >= 0 (s), got {self.duration!r}")


def load_deployment(filename=None) -> tuple[DeploymentConfig, Scenario]:
    """The deployment file (default: the shipped loopback one) and its validated scenario."""
    filename = Path(filename) if filename is not None else model_file(DEFAULT_DEPLOYMENT)
    if not filename.is_file():
        raise FileNotFoundError(f"no deployment file {filename}")
    config = yaml_load_typed(schema=DeploymentConfig, filename=str(filename))
    config.validate()
    scenario_file = Path(config.scenario)
    if not scenario_file.is_absolute():
        scenario_file = filename.parent / scenario_file
    scenario = load_scenario(scenario_file)
    if scenario.safety.law == "none":
        raise ValueError(
            f"{scenario_file}: safety.law 'none' runs the robot at full speed whatever the "
            "humans do; it is a reference for `hrc-drake compare` only, and `hrc-drake run` "
            "refuses it. Choose occupancy, ssm or zone."
        )
    scenario.control_period = config.control_period
    scenario.validate()
    return config, scenario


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
                with STEP_GATE.stepping():
                    begin = clock()
                    simulator.AdvanceTo(k * period)
                    end = clock()
                compute.append(end - begin)
                deadline = start + k * period
                lateness.append(end - deadline)
                if clock is time.perf_counter:  # the gate's clock (not a test's)
                    STEP_GATE.next_step_at(deadline)  # when step k + 1 begins
                collect_garbage()
                now = clock()
                if now < deadline:
                    sleep(deadline - now)
        finally:
            STEP_GATE.next_step_at(math.inf)  # no step due: background threads run freely
    return CycleStats(np.array(compute), np.array(lateness), period)


def _percentiles(name: str, seconds) -> dict:
    micro = np.asarray(seconds, dtype=float) * 1e6
    if micro.size == 0:
        return {}
    return {f"{name}_p50_us": round(float(np.percentile(micro, 50)), 1),
            f"{name}_p99_us": round(float(np.percentile(micro, 99)), 1),
            f"{name}_max_us": round(float(micro.max()), 1)}


def run_deployment(config: DeploymentConfig, scenario: Scenario, stop: StopRequest,
                   announce=print, log_path: Path | None = None) -> dict:
    """Run the cell until ``config.duration`` or ``stop``; returns the summary.

    ``log_path``: stream the log there as it is sampled (bounded memory; the result's
    ``log`` is read back from it). The IRC5 link, the perception threads and the
    skeleton receiver are closed on every exit path, the link sending 0 first.
    """
    path = make_path(scenario.path, "scenario.path")
    pose_source = make_live_pose_source(
        config.skeleton, scenario.human_model(), scenario.sensor.period, background=True,
        acceleration_limit=scenario.human.motion_aware.acceleration_limit,
    )
    irc5 = handles = None
    switch_interval = sys.getswitchinterval()
    try:
        irc5 = Irc5Output(config.irc5, path, config.irc5_period)
        diagram, handles = build_diagram(
            scenario, hardware=Hardware(pose_source=pose_source, irc5_output=irc5,
                                        background_perception=True)
        )
        if log_path is not None:
            Path(log_path).parent.mkdir(parents=True, exist_ok=True)
            handles.logger.stream_to(log_path)
        host, port = pose_source.receiver.address
        announce(f"skeleton input: udp://{host}:{port}", flush=True)
        announce(f"IRC5: tcp://{config.irc5.host}:{config.irc5.port}", flush=True)
        simulator = Simulator(diagram)
        simulator.Initialize()
        sys.setswitchinterval(SWITCH_INTERVAL)
        stats = run_realtime(simulator, scenario.control_period, config.duration, stop)
        log = handles.logger.log()
    finally:
        sys.setswitchinterval(switch_interval)
        if irc5 is not None:
            irc5.close()
        pose_source.close()
        if handles is not None:
            handles.predictor.close()
            handles.logger.close_stream()
        pose_source.receiver.close()
    summary = summarize(log, scenario.control_period)
    summary.update(stats.as_dict())
    summary.update(_percentiles("fit", pose_source.compute_times))
    summary.update(_percentiles("prediction", handles.predictor.compute_times))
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


def main(args: argparse.Namespace) -> int:
    try:
        config, scenario = load_deployment(args.deployment)
        if args.duration is not None:
            config.duration = args.duration
        if args.skeleton_port is not None:
            config.skeleton.receiver.port = args.skeleton_port
        if args.irc5_port is not None:
            config.irc5.port = args.irc5_port
        config.validate()
    except (ValueError, FileNotFoundError, RuntimeError) as error:
        print(f"hrc-drake run: {error}", file=sys.stderr)
        return 2
    output = Path(args.output or config.output_dir or f"outputs/deploy_{scenario.name}")
    stop = StopRequest()
    previous = {
        sig: signal.signal(sig, lambda number, _: stop.set(signal.Signals(number).name))
        for sig in (signal.SIGINT, signal.SIGTERM)
    }
    try:
        result = run_deployment(config, scenario, stop, log_path=output / "log.csv")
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
