"""``hrc-drake loopback``: a whole cell on this machine, in one command.

A simulated IRC5 (``hrc_drake.irc5.simulated``), the real-time runner
(``hrc_drake.runner``) and a tracker replaying a recorded worker over UDP
(``hrc_drake.tracking``), all on 127.0.0.1. The controller and the tracker run in
child processes of their own (``hrc_drake.cell_processes``), as on their own machines
in a real cell, so that only the runner's threads share its interpreter. It writes the
runner's outputs and the controller's log (``irc5.csv``) into one folder, so what the
PC computed and what the controller applied can be compared. The same three parts can
be started by hand, in three terminals (see the README).
"""

import argparse
import socket
from pathlib import Path

from hrc_drake.cell_processes import EMPTY_CELL, ControllerProcess, TrackerProcess
from hrc_drake.irc5.simulated import SimulatedIrc5Config
from hrc_drake.paths import model_file
from hrc_drake.runner import StopRequest, load_deployment, run_deployment, write_deployment_outputs
from hrc_drake.tracking.udp import read_recording

RECORDING = "recordings/worker_swap.jsonl"
BUILD_ALLOWANCE = 600.0
"""s the simulated controller waits, on top of the run, for the runner to build its Diagram
(numba compiles every kernel on a fresh checkout)."""


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def run_loopback(output: Path, recording=None, realtime_priority: int = 0) -> dict:
    """Run the loopback cell until the recording has played and the stream gone stale.

    Returns the runner's result (``summary``, ``log``) with ``irc5_log``, the
    controller's CSV (complete: its process has stopped). The tracker starts with the
    runner's first real-time step, after its Diagram is built and warmed up (minutes on
    a fresh checkout, where numba compiles every kernel: a tracker started on a fixed
    delay had played to the end by then). ``realtime_priority``: the control loop's
    (``hardware.realtime_priority``).
    """
    recording = Path(recording) if recording is not None else model_file(RECORDING)
    scenario = load_deployment()
    hardware = scenario.hardware
    hardware.realtime_priority = realtime_priority
    hardware.validate()
    output.mkdir(parents=True, exist_ok=True)
    played = EMPTY_CELL + len(read_recording(recording)) / 30.0
    controller_config = SimulatedIrc5Config(  # stopped on leaving the `with` block
        port=0, braking=scenario.braking, duration=BUILD_ALLOWANCE + played + 30.0
    )
    irc5_log = output / "irc5.csv"
    hardware.skeleton.receiver.port = free_udp_port()
    scenario.duration = played + 2.0
    with ControllerProcess(scenario.path, controller_config, log_path=irc5_log) as irc5, \
            TrackerProcess(hardware.skeleton.receiver.port, recording) as tracker:
        hardware.irc5.port = irc5.port
        result = run_deployment(scenario, StopRequest(), log_path=output / "log.csv",
                                on_start=tracker.go)
    write_deployment_outputs(scenario, result, output)
    return dict(result, irc5_log=irc5_log)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--output", default="outputs/loopback", help="output folder")
    parser.add_argument("--recording", default=None,
                        help="JSON-lines skeleton recording (default: the shipped worker)")
    parser.add_argument("--realtime-priority", type=int, default=0, metavar="P",
                        help="SCHED_FIFO priority 1-99 of the control loop's thread (needs "
                             "CAP_SYS_NICE; default 0: the ordinary scheduler)")


def main(args: argparse.Namespace) -> int:
    output = Path(args.output)
    result = run_loopback(output, args.recording, args.realtime_priority)
    s = result["summary"]
    print(
        f"ran {s['duration']:.1f} s: robot at full speed {s['time_at_full_speed']:.1f} s, "
        f"stopped {s['time_stopped']:.1f} s; control step p50 {s['compute_p50_us']} us, "
        f"p99 {s['compute_p99_us']} us, {s['deadline_misses']} deadline misses"
    )
    print(f"outputs in {output.resolve()}/: log.csv (PC), irc5.csv (controller), "
          "fig9_*.png, summary.json")
    return 0
