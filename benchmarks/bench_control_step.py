"""Timing of one control step of the speed scaling: segment Jacobians, distances, LP.

First the certificate of the default rows ("plane", `MotionCertifier`): every slice of a
time-resolved occupancy (``--slices K``), in a closed loop with the braking model (the
controller's delay line and ramp follow the certified commands), then the paper's rows.

For 1, 2, 4 and 8 humans around the IRB 140 on its case-study path, with Clp and with
the closed form. The human polytopes are `hrc_drake.human.predict_occupancy` (horizon
0.6 s); they are prepared once per occupancy update (`PreparedObstacles`, timed apart:
that runs at the sensor rate, ~30 Hz), the step itself at the control rate. Consecutive
steps on one occupancy carry their distance bounds (`SpeedScalingSolver`); "first step on
an occupancy" is a step without them, as right after an occupancy update (two prepared
copies of the polytopes, alternated). Wall-clock
percentiles depend on the machine's load (printed); the CPU time of the thread is less
affected by other processes.

``--sweep '{"heading_max_arc": 0.1745}'`` times the plane rows again on the same workers
with their occupancy predicted under other `SweepSettings` (its polytopes' vertex count
is what the step's distances scale with).

Run: .venv/bin/python benchmarks/bench_control_step.py   (prints p50/p99 in microseconds)
"""

import argparse
import json
import os
import time

import numpy as np

from hrc_drake.human import SweepSettings
from hrc_drake.robot.braking import BrakingConfig, step_override
from hrc_drake.robot.irb140 import make_irb140_plant
from hrc_drake.robot.path import load_path_config, make_path
from hrc_drake.robot.path_sweep import PathSweepTable
from hrc_drake.robot.segments import SegmentKinematics, load_segments
from hrc_drake.safety import SOLVERS, PreparedObstacles, SafetyConfig, SpeedScalingSolver
from hrc_drake.safety.certification import MotionCertifier, SlicedObstacles
from hrc_drake.safety.lp import ClpScalingLp

STEPS = 2000
TS = 0.5


def humans(count: int, rng) -> list:
    """Polytopes of ``count`` workers 3.2-4.2 m from the base, facing it: with a 0.6 s
    horizon their predicted occupancy then reaches near the robot (delta between 0 and 1)."""
    from hrc_drake.human import HumanModel, predict_occupancy

    model = HumanModel()
    polytopes = []
    for k in range(count):
        bearing = -1.2 + 2.4 * k / max(count - 1, 1)
        radius = rng.uniform(3.2, 4.2)
        p = np.zeros(12)
        p[:3] = radius * np.cos(bearing), radius * np.sin(bearing), bearing + np.pi
        p[7], p[11] = np.pi, np.pi  # elbows straight, arms hanging
        p[4:6] = rng.uniform(0.0, 1.0, size=2)  # right arm raised a little
        polytopes += predict_occupancy(model, p, 0.6, human=k)
    return polytopes


def sliced_humans(count: int, slices: int, rng, distance=(1.8, 2.6), plan=0.0, more=3,
                  settings=None):
    """Slices of ``count`` workers ``distance`` m from the base, facing it, measured 0.05 s
    ago: slice k covers (0.5 + 1/30) k / K s ahead (the predictor's spacing), then ``more``
    slices out to ``plan`` s longer (a planned slow-down's)."""
    from hrc_drake.human import HumanModel, predict_occupancies

    model = HumanModel()
    configurations = []
    for k in range(count):
        bearing = -1.2 + 2.4 * k / max(count - 1, 1)
        radius = rng.uniform(*distance)
        p = np.zeros(12)
        p[:3] = radius * np.cos(bearing), radius * np.sin(bearing), bearing + np.pi
        p[7], p[11] = np.pi, np.pi
        p[4:6] = rng.uniform(0.0, 1.0, size=2)
        configurations.append(p)
    ahead = (TS + 1 / 30) * np.arange(1, slices + 1) / slices
    if plan > 0.0:
        ahead = np.r_[ahead, ahead[-1] + plan * np.arange(1, more + 1) / more]
    return [(offset, predict_occupancies(model, configurations, 0.05 + offset,
                                         settings=settings))
            for offset in ahead]


def bench_certificate(kinematics, path, slices: int, rng, slow_down: float = 0.0,
                      settings=None) -> None:
    """The plane rows' certificate in a closed loop with the braking model (and with a
    planned slow-down of ``slow_down`` s: a second certificate each step)."""
    period, braking = 0.004, BrakingConfig()
    pending_count = braking.delay_steps(period)
    longest = max(braking.stop_time, slow_down)
    reach = (pending_count + 3 + np.ceil(longest / period)) * period
    start = time.perf_counter()
    table = PathSweepTable(kinematics, path, period, reach)
    plan = f", planned slow-down {slow_down} s" if slow_down else ""
    print(f"plane rows, {slices} slices{plan}: path table built in "
          f"{(time.perf_counter() - start) * 1e3:.0f} ms")
    for count in (1, 2, 4):
        sliced = sliced_humans(count, slices, rng,
                               plan=max(slow_down - braking.stop_time, 0.0), settings=settings)
        start = time.perf_counter()
        obstacles = SlicedObstacles(sliced)
        stack = (time.perf_counter() - start) * 1e3
        vertices = sum(len(q.vertices) for _, p in sliced for q in p)
        print(f"{count} human(s): {sum(len(p) for _, p in sliced)} polytopes ({vertices} "
              f"vertices) in {slices} slices, stacked once per occupancy update in "
              f"{stack:.2f} ms")
        for solver in SOLVERS:
            certifier = MotionCertifier(table, kinematics.clearance, braking, period,
                                        solver=solver, slow_down_time=slow_down)
            tau, applied, command = 0.0, 1.0, 1.0
            pending = np.ones(pending_count)
            samples, deltas = [], []
            for step in range(STEPS):
                now = (step % 8) * period  # eight steps per occupancy update, as at 30 Hz
                begin = time.perf_counter()
                r_a, r_b, _, _ = kinematics.evaluate(path.value(tau).ravel())
                result = certifier.command(now, tau, np.concatenate((r_a, r_b)), applied,
                                           pending, command, obstacles, False, 0.15,
                                           2.0 * period)
                samples.append(time.perf_counter() - begin)
                deltas.append(result.delta)
                tau = (tau + applied * period) % path.end_time()
                applied = step_override(applied, pending[0] if pending.size else command,
                                        period, braking)
                pending = np.append(pending[1:], command)
                command = result.delta if applied > 0.0 or result.delta > 0.0 else 0.4
            print(f"  {solver:<12} one step {percentiles(samples)}   "
                  f"delta min/mean {min(deltas):.3f}/{np.mean(deltas):.3f}")


def percentiles(samples) -> str:
    p50, p99 = np.percentile(samples, [50, 99]) * 1e6
    return f"p50 {p50:7.1f} us   p99 {p99:7.1f} us"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--slices", type=int, default=SafetyConfig().slices,
                        help="occupancy slices (plane rows; default: safety.slices)")
    parser.add_argument("--slow-down", type=float, default=0.0,
                        help="safety.slow_down_time (s; 0: off), timed beside the default")
    parser.add_argument("--sweep", default=None,
                        help="SweepSettings fields as JSON for the plane rows' occupancy, "
                             "timed beside the default (e.g. a finer ring grid)")
    args = parser.parse_args()
    load = os.getloadavg()[0]
    print(f"load average {load:.1f} on "
          f"{os.cpu_count()} cores (figures scale with it)")
    kinematics = SegmentKinematics(make_irb140_plant(), load_segments(), margin=0.05)
    path = make_path(load_path_config())
    velocity = path.derivative()
    times = np.linspace(0.0, path.end_time(), STEPS, endpoint=False)
    states = [(path.value(t).ravel(), velocity.value(t).ravel()) for t in times]
    rng = np.random.default_rng(0)
    m = len(kinematics.names)
    samples = []
    for q, _ in states:
        begin = time.perf_counter()
        kinematics.evaluate(q)
        samples.append(time.perf_counter() - begin)
    print(f"IRB 140: {m} segments; {STEPS} steps along the path; "
          f"Jacobians alone {percentiles(samples)}")
    bench_certificate(kinematics, path, args.slices, np.random.default_rng(1))
    if args.sweep:  # the same workers, their occupancy predicted with other settings
        print(f"occupancy settings {args.sweep}:")
        bench_certificate(kinematics, path, args.slices, np.random.default_rng(1),
                          settings=SweepSettings(**json.loads(args.sweep)))
    if args.slow_down:  # the same workers
        bench_certificate(kinematics, path, args.slices, np.random.default_rng(1),
                          args.slow_down)
    print("paper rows (keep_out, Ts at the commanded speed):")
    for count in (1, 2, 4, 8):
        polytopes = humans(count, rng)
        vertices = sum(len(p.vertices) for p in polytopes)
        start = time.perf_counter()
        prepared = PreparedObstacles(polytopes)
        prepare = (time.perf_counter() - start) * 1e3
        print(f"{count} human(s): {len(polytopes)} polytopes, {vertices} vertices; "
              f"prepared once per occupancy update in {prepare:.2f} ms")
        copies = [prepared, PreparedObstacles(polytopes)]
        for solver_name in SOLVERS:
            solver = SpeedScalingSolver(m, solver_name)
            samples, cpu, deltas, first = [], [], [], []
            for q, qdot in states:
                begin, begin_cpu = time.perf_counter(), time.thread_time()
                r_a, r_b, J_a, J_b = kinematics.evaluate(q)
                result = solver.solve(r_a, r_b, J_a, J_b, kinematics.clearance, qdot,
                                      prepared, TS)
                cpu.append(time.thread_time() - begin_cpu)
                samples.append(time.perf_counter() - begin)
                deltas.append(result.delta)
            for k, (q, qdot) in enumerate(states):
                begin = time.perf_counter()
                r_a, r_b, J_a, J_b = kinematics.evaluate(q)
                solver.solve(r_a, r_b, J_a, J_b, kinematics.clearance, qdot, copies[k % 2], TS)
                first.append(time.perf_counter() - begin)
            print(f"  {solver_name:<12} one step {percentiles(samples)}   "
                  f"(CPU time p50 {np.percentile(cpu, 50) * 1e6:6.1f} us)   "
                  f"delta min/mean {min(deltas):.3f}/{np.mean(deltas):.3f}")
            print(f"  {'':<12} first step on an occupancy {percentiles(first)}")

    # Clp: a program built once and updated, against one built every step.
    rows = 2 * m * 7
    a = rng.normal(size=rows)
    d = rng.uniform(0.0, 0.1, size=rows)
    program, updated, rebuilt = ClpScalingLp(), [], []
    for _ in range(STEPS // 2):
        begin = time.perf_counter()
        program.solve(a, d)
        updated.append(time.perf_counter() - begin)
        begin = time.perf_counter()
        ClpScalingLp().solve(a, d)
        rebuilt.append(time.perf_counter() - begin)
    print(f"Clp LP alone, {rows} rows ({program.rows} can bind): updated "
          f"{percentiles(updated)}; "
          f"rebuilt {percentiles(rebuilt)}")


if __name__ == "__main__":
    main()
