"""Timing of the comparison's per-period work: one SSM step, and the true-body clearance.

SSM: one control step of ``ssm_speed_scaling`` (the IRB 140's segments at a path sample,
every keypoint of 1, 2, 4 and 8 workers), the segment kinematics included, as
``SsmSpeedScaling`` runs it at 250 Hz. The keypoints themselves change at the sensor rate and
are computed once per measurement (timed apart).

Clearance: the smallest capsule-to-limb-box clearance of one log row, every segment against
every limb of one worker: the per-pair Python loop the simulation used before (every 25th
row) against ``true_body_clearances`` (every row, batched limbs, compiled GJK), in one run.

Run: OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_speed_laws.py
"""

import os
import time

import numpy as np

from hrc_drake.human.model import HumanModel
from hrc_drake.robot.irb140 import make_irb140_plant
from hrc_drake.robot.path import load_path_config, make_path
from hrc_drake.robot.segments import SegmentKinematics, load_segments
from hrc_drake.safety import segment_polytope_distance
from hrc_drake.safety.ssm import SsmConfig, ssm_speed_scaling
from hrc_drake.simulation import true_body_clearances

STEPS = 2000


def percentiles(samples) -> str:
    p50, p99 = np.percentile(samples, [50, 99]) * 1e6
    return f"p50 {p50:8.1f} us   p99 {p99:8.1f} us"


def workers(count: int, rng) -> np.ndarray:
    configurations = np.zeros((count, 12))
    for k in range(count):
        bearing = -1.2 + 2.4 * k / max(count - 1, 1)
        radius = rng.uniform(1.5, 3.0)
        configurations[k, :3] = radius * np.cos(bearing), radius * np.sin(bearing), bearing + np.pi
        configurations[k, [7, 11]] = np.pi
        configurations[k, 4:6] = rng.uniform(0.0, 1.0, size=2)
    return configurations


def bench_ssm(kinematics, path, rng) -> None:
    model = HumanModel()
    velocity = path.derivative()
    times = rng.uniform(path.start_time(), path.end_time(), STEPS)
    for count in (1, 2, 4, 8):
        configurations = workers(count, rng)
        start = time.perf_counter()
        keypoints = np.concatenate([np.array(list(model.keypoints(p).values()))
                                    for p in configurations])
        keypoint_time = time.perf_counter() - start
        reaction = np.full(len(keypoints), 0.154)
        samples, deltas = [], []
        for t in times:
            q, v = path.value(t).ravel(), velocity.value(t).ravel()
            begin = time.perf_counter()
            r_a, r_b, J_a, J_b = kinematics.evaluate(q)
            result = ssm_speed_scaling(r_a, r_b, J_a, J_b, kinematics.radii, v, keypoints,
                                       reaction, 0.3, SsmConfig())
            samples.append(time.perf_counter() - begin)
            deltas.append(result.delta)
        print(f"ssm step, {count} worker(s), {len(keypoints):3d} keypoints: "
              f"{percentiles(samples)}   (keypoints once per measurement "
              f"{keypoint_time * 1e6:.0f} us; delta median {np.median(deltas):.2f})")


def bench_clearance(kinematics, path, rng) -> None:
    model = HumanModel()
    rows = 2500
    times = np.linspace(path.start_time(), path.end_time(), rows)
    walker = workers(1, rng)[0]
    humans = np.repeat(walker[None, None, :], rows, axis=0)
    humans[:, 0, 0] += np.linspace(0.0, -1.0, rows)  # walks 1 m towards the robot
    log = {"time": times, "q": np.array([path.value(t).ravel() for t in times]),
           "human_configurations": humans}
    true_body_clearances(log, model, kinematics)  # compile and load once
    old = []
    for row in range(0, rows, 10):
        begin = time.perf_counter()
        r_a, r_b, _, _ = kinematics.evaluate(log["q"][row])
        closest = np.inf
        for vertices in model.limb_vertices(humans[row, 0]).values():
            for i, radius in enumerate(kinematics.radii):
                closest = min(closest,
                              segment_polytope_distance(r_a[i], r_b[i], vertices) - radius)
        old.append(time.perf_counter() - begin)
    batches = []
    for _ in range(5):
        begin = time.perf_counter()
        true_body_clearances(log, model, kinematics)
        batches.append((time.perf_counter() - begin) / rows)
    print(f"clearance of one row, per-pair loop (before): {percentiles(old)}")
    print(f"clearance of one row, batched + compiled (now): {percentiles(batches)}"
          f"   (batches of {rows} rows, 5 runs)")


def main() -> None:
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores "
          f"(OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset')})")
    kinematics = SegmentKinematics(make_irb140_plant(), load_segments(), margin=0.0)
    path = make_path(load_path_config())
    rng = np.random.default_rng(0)
    bench_ssm(kinematics, path, rng)
    bench_clearance(kinematics, path, rng)


if __name__ == "__main__":
    main()
