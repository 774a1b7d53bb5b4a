"""Time one occupancy prediction: p50/p99 for one human, and for 1, 2, 4, 8 humans.

Run: .venv/bin/python benchmarks/bench_occupancy.py [--repeats N] [--horizon T] [--sweep JSON]
           [--tightness N]
Prints the vertex counts of the polytopes too (they set the cost of the speed scaling), and
with ``--tightness N`` how far each limb's polytope reaches past N sampled reachable poses.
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


def overshoot(model, p, horizon, polytopes, rng, samples: int) -> dict:
    """Per limb, the mean and largest support of its polytope beyond sampled reachable poses.

    Poses: every DOF uniform in its reachable interval (a third of them at an end),
    the heading within the turn and the base within the unicycle's sector. Samples
    underestimate the reachable hull, so these figures bound the looseness from above.
    """
    intervals = model.reachable_intervals(p, horizon)
    directions = rng.normal(size=(400, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    turn = min(model.limits.omega_max * horizon, np.pi)
    reach = {limb: [] for limb in model.local_limbs}
    for _ in range(samples):
        u = rng.uniform(size=12)
        u = np.where(rng.uniform(size=12) < 1 / 3, np.round(u), u)
        q = intervals[:, 0] + u * (intervals[:, 1] - intervals[:, 0])
        radius = model.limits.v_max * horizon * np.sqrt(rng.uniform())
        bearing = p[2] + rng.uniform(-turn, turn)
        q[:2] = p[:2] + radius * np.array([np.cos(bearing), np.sin(bearing)])
        q[2] = p[2] + rng.uniform(-turn, turn)
        for limb, vertices in model.limb_vertices(q).items():
            reach[limb].append(vertices)
    result = {}
    for polytope in polytopes:
        sampled = (np.concatenate(reach[polytope.limb]) @ directions.T).max(axis=0)
        excess = (polytope.vertices @ directions.T).max(axis=0) - sampled
        result[polytope.limb] = (excess.mean(), excess.max())
    return result


def percentiles_ms(samples) -> str:
    p50, p99 = np.percentile(np.asarray(samples) * 1e3, [50, 99])
    return f"p50 {p50:7.3f} ms  p99 {p99:7.3f} ms"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=200)
    parser.add_argument("--horizon", type=float, default=0.6, help="s (Ts + age + period)")
    parser.add_argument("--base-model", default="unicycle")
    parser.add_argument("--sweep", default="{}", help="SweepSettings fields as JSON")
    parser.add_argument("--tightness", type=int, default=0, metavar="N",
                        help="also measure each limb's overshoot over N sampled poses")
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
    if args.tightness:
        figures = [
            overshoot(model, p, args.horizon,
                      predict_occupancy(model, p, args.horizon, args.base_model,
                                        settings=settings), rng, args.tightness)
            for p in pool[:10]
        ]
        print(f"overshoot past {args.tightness} sampled poses (mean / largest over directions, "
              "m, averaged over 10 configurations):")
        for limb in model.local_limbs:
            mean, largest = np.mean([f[limb] for f in figures], axis=0)
            print(f"  {limb:<16} {mean:.3f} / {largest:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
