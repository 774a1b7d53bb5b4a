"""Timing of the whole runner step: perception, occupancy, scaling, IRC5 output, logging.

The deployment Diagram of ``hrc-drake run`` (the shipped loopback cell,
``models/scenarios/deploy_loopback.yaml``) stepped at wall-clock rate by the runner's own
loop (``hrc_drake.runner.run_realtime``), against the simulated IRC5 on 127.0.0.1, with
the recorded worker (``models/recordings/worker_swap.jsonl``) streamed over UDP as
``hrc-drake loopback`` plays it (heartbeats first, then the recording, looped until the
run ends); the controller and the tracker in child processes, as in ``hrc-drake
loopback`` (``hrc_drake.cell_processes``). One sample is one ``Simulator.AdvanceTo`` of
one control period.

The figures depend on the machine's load: the 1-minute load average is printed before
and after. Run:
    .venv/bin/python benchmarks/bench_runner_step.py [--periods 2000] [--profile 40]
        [--realtime-priority 10]
"""

from hrc_drake.realtime import pin_threads

pin_threads()  # before numpy loads (hrc_drake.realtime)

import argparse  # noqa: E402
import cProfile  # noqa: E402
import inspect  # noqa: E402
import os  # noqa: E402
import pstats  # noqa: E402
import resource  # noqa: E402
import tempfile  # noqa: E402
import threading  # noqa: E402
import time  # noqa: E402
from array import array  # noqa: E402
from pathlib import Path  # noqa: E402
from time import thread_time  # noqa: E402

import numpy as np  # noqa: E402

from hrc_drake.cell_processes import ControllerProcess, TrackerProcess  # noqa: E402
from hrc_drake.irc5.simulated import SimulatedIrc5Config  # noqa: E402
from hrc_drake.loopback import RECORDING, free_udp_port  # noqa: E402
from hrc_drake.paths import model_file  # noqa: E402
from hrc_drake.runner import StopRequest, load_deployment, run_deployment  # noqa: E402

_STATS = []
_PROFILE = cProfile.Profile()
_STEP_CPU = array("d")


def _measured(simulator_type, profile: bool):
    """A ``Simulator`` whose ``AdvanceTo`` (the control step) records the CPU time this
    thread spent in it (the rest of its wall time it waited: for the interpreter lock, or
    for a core), and with ``profile`` is profiled (cProfile, this thread only)."""
    class MeasuredSimulator(simulator_type):
        def AdvanceTo(self, time):  # noqa: N802 - Drake's name
            begin = thread_time()
            if profile:
                _PROFILE.enable()
            try:
                return super().AdvanceTo(time)
            finally:
                if profile:
                    _PROFILE.disable()
                _STEP_CPU.append(thread_time() - begin)
    return MeasuredSimulator


def _recording_run_realtime(real):
    """``run_realtime`` that also keeps its statistics (the times of the late steps)."""
    def run_realtime(*args, **kwargs):
        stats = real(*args, **kwargs)
        _STATS.append(stats)
        return stats
    return run_realtime


def run(periods: int, priority: int = 0) -> dict:
    scenario = load_deployment()
    hardware = scenario.hardware
    hardware.realtime_priority = priority
    scenario.duration = periods * scenario.control_period
    controller = SimulatedIrc5Config(port=0, braking=scenario.braking,
                                     duration=scenario.duration + 600.0)
    hardware.skeleton.receiver.port = free_udp_port()
    with tempfile.TemporaryDirectory() as folder, ControllerProcess(
        scenario.path, controller, log_path=Path(folder) / "irc5.csv"
    ) as irc5, TrackerProcess(hardware.skeleton.receiver.port, model_file(RECORDING),
                              repeat=True) as tracker:
        hardware.irc5.port = irc5.port
        # The tracker starts with the real-time loop (after the build and the warm-up).
        options = {}
        if "log_path" in inspect.signature(run_deployment).parameters:
            options["log_path"] = Path(folder) / "log.csv"  # streamed, as `hrc-drake run` does
        return run_deployment(scenario, StopRequest(), announce=lambda *a, **k: 0,
                              on_start=tracker.go, **options)


def _resident_mb() -> float:
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def sample_memory(samples: list, stop: threading.Event, every: float = 10.0) -> None:
    """Resident memory (MB) every ``every`` s, to see whether a long run keeps it flat."""
    while not stop.wait(every):
        samples.append((time.monotonic(), _resident_mb()))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--periods", type=int, default=2000)
    parser.add_argument("--profile", type=int, default=0, metavar="N",
                        help="profile the control steps (cProfile: slower steps, the same "
                             "calls) and print the N functions first in --sort")
    parser.add_argument("--sort", default="cumulative", help="pstats order (e.g. tottime)")
    parser.add_argument("--realtime-priority", type=int, default=0, metavar="P",
                        help="SCHED_FIFO priority of the control loop's thread (0: ordinary)")
    args = parser.parse_args()
    import hrc_drake.runner as runner

    runner.run_realtime = _recording_run_realtime(runner.run_realtime)
    runner.Simulator = _measured(runner.Simulator, bool(args.profile))
    load_before = os.getloadavg()[0]
    samples, sampled = [], threading.Event()
    sampler = threading.Thread(target=sample_memory, args=(samples, sampled), daemon=True)
    sampler.start()
    result = run(args.periods, args.realtime_priority)
    sampled.set()
    load_after = os.getloadavg()[0]
    s = result["summary"]
    print(f"load average (1 min): {load_before:.2f} before, {load_after:.2f} after; "
          f"BLAS threads {os.environ.get('OPENBLAS_NUM_THREADS')}; "
          f"real-time priority {args.realtime_priority}")
    print(f"runner step over {s['cycles']} periods of {s['period_us'] / 1e3:.0f} ms: "
          f"p50 {s['compute_p50_us'] / 1e3:.2f} ms, p99 {s['compute_p99_us'] / 1e3:.2f} ms, "
          f"max {s['compute_max_us'] / 1e3:.2f} ms; {s['deadline_misses']} deadline misses "
          f"(worst {s['worst_lateness_ms']} ms late)")
    if _STATS:
        stats = _STATS[-1]
        late = (stats.lateness > 0.0).nonzero()[0]
        print("  late steps at t = " + ", ".join(
            f"{(k + 1) * stats.period:.2f} s ({stats.lateness[k] * 1e3:.1f} ms late, "
            f"step {stats.compute[k] * 1e3:.1f} ms)" for k in late[:12]))
    if _STEP_CPU:
        cpu = np.array(_STEP_CPU) * 1e3
        print(f"  CPU time of the step (its thread): p50 {np.percentile(cpu, 50):.2f} ms, "
              f"p99 {np.percentile(cpu, 99):.2f} ms, max {cpu.max():.2f} ms")
    for name in ("fit", "prediction"):
        if f"{name}_p50_us" in s:
            print(f"  {name} (background thread): p50 {s[f'{name}_p50_us'] / 1e3:.2f} ms, "
                  f"p99 {s[f'{name}_p99_us'] / 1e3:.2f} ms, max {s[f'{name}_max_us'] / 1e3:.2f} ms")
    print(f"  robot stopped {s['time_stopped']:.1f} s of {s['duration']:.1f} s")
    if args.profile:
        print(f"profile of the {s['cycles']} control steps (s, this thread):")
        pstats.Stats(_PROFILE).sort_stats(args.sort).print_stats(args.profile)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(f"peak resident memory {peak:.0f} MB")
    if len(samples) >= 4:  # from 30 s in (the Diagram built, the worker seen) to the end
        begin = samples[0][0]
        steady = [(t - begin, mb) for t, mb in samples if t - begin >= 30.0]
        if steady:
            print(f"resident memory {steady[0][1]:.0f} MB at {steady[0][0]:.0f} s, "
                  f"{steady[-1][1]:.0f} MB at {steady[-1][0]:.0f} s "
                  f"(max {max(mb for _, mb in steady):.0f} MB)")


if __name__ == "__main__":
    main()
