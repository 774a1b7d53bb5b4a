"""Time one occupancy prediction: p50/p99 for one human, and for 1, 2, 4, 8 humans.

Run: .venv/bin/python benchmarks/bench_occupancy.py [--repeats N] [--horizon T] [--sweep JSON]
Prints the vertex counts of the polytopes too (they set the cost of the speed scaling).
CPU time (``time.process_time``) is printed beside wall time: on a shared machine it
is the steadier figure. ``--sweep '{"sample_up_to": 200}'`` passes SweepSettings fields.
"""

import argparse
import json
import os
import time

import numpy as np

from hrc_drake.human import HumanModel, SweepSettings, predict_occupancies, predict_occupancy
from hrc_drake.human.limits import project_arm_deg


def random_configurations(count: int, rng: np.random.Generator) -> np.ndarray:
    """Admissible configurations spread over a 4 m x 4 m cell."""
    configurations = np.zeros((count, 12))
    configurations[:, :2] = rng.uniform(-2, 2, (count, 2))
    configurations[:, 2] = rng.uniform(-np.pi, np.pi, count)
    configurations[:, 3] = np.radians(rng.uniform(-30, 90, count))
    for offset in (4, 8):
        raw = rng.uniform([-9, -50, -100, 20], [160, 160, 120, 180], (count, 4))
        configurations[:, offset : offset + 4] = np.radians([project_arm_deg(r) for r in raw])
    return configurations


def percentiles_ms(samples) -> str:
    p50, p99 = np.percentile(np.asarray(samples) * 1e3, [50, 99])
    return f"p50 {p50:7.3f} ms  p99 {p99:7.3f} ms"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=200)
    parser.add_argument("--horizon", type=float, default=0.6, help="s (Ts + age + period)")
    parser.add_argument("--base-model", default="unicycle")
    parser.add_argument("--sweep", default="{}", help="SweepSettings fields as JSON")
    args = parser.parse_args()
    settings = SweepSettings(**json.loads(args.sweep))
    model = HumanModel()
    rng = np.random.default_rng(0)
    pool = random_configurations(args.repeats, rng)

    predict_occupancy(model, pool[0], args.horizon, args.base_model, settings=settings)  # caches
    times, cpu_times, counts = [], [], []
    for p in pool:
        start, cpu_start = time.perf_counter(), time.process_time()
        polytopes = predict_occupancy(model, p, args.horizon, args.base_model, settings=settings)
        times.append(time.perf_counter() - start)
        cpu_times.append(time.process_time() - cpu_start)
        counts.append([len(q.vertices) for q in polytopes])
    counts = np.array(counts)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"one prediction, one human, horizon {args.horizon} s, {args.base_model}:")
    print(f"  wall {percentiles_ms(times)}  ({args.repeats} configurations)")
    cores = os.cpu_count()
    print(f"  cpu  {percentiles_ms(cpu_times)}  (load average {load:.1f} on {cores} cores)")
    print(
        "  vertices per limb (mean / max): "
        + ", ".join(
            f"{limb} {counts[:, i].mean():.0f}/{counts[:, i].max()}"
            for i, limb in enumerate(model.local_limbs)
        )
    )
    print(f"  vertices per human (mean): {counts.sum(axis=1).mean():.0f}")
    for humans in (1, 2, 4, 8):
        repeats = max(10, args.repeats // humans)
        times, cpu_times, total = [], [], []
        for _ in range(repeats):
            configurations = random_configurations(humans, rng)
            start, cpu_start = time.perf_counter(), time.process_time()
            polytopes = predict_occupancies(
                model, configurations, args.horizon, args.base_model, settings=settings
            )
            times.append(time.perf_counter() - start)
            cpu_times.append(time.process_time() - cpu_start)
            total.append(sum(len(q.vertices) for q in polytopes))
        print(
            f"{humans} human(s): wall {percentiles_ms(times)}  cpu {percentiles_ms(cpu_times)}  "
            f"polytopes {len(polytopes)}, vertices {np.mean(total):.0f}  ({repeats} runs)"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
