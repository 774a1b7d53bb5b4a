"""Time the occupancy prediction (one horizon, or K slices) and measure how tight it is.

Run: .venv/bin/python benchmarks/bench_occupancy.py [--repeats N] [--horizon T] [--slices K]
           [--sweep JSON] [--tightness N] [--configurations C]

Without ``--slices``: one prediction at ``--horizon`` for one human, then 1, 2, 4, 8 humans.
With ``--slices K``: one update with K slices at horizons T/K, 2T/K, ..., T (each human's
horizons shifted by its own measurement age, 0-40 ms), for 1, 2 and 4 humans. Prints
p50/p99 of wall time and of CPU time (``time.process_time``: on a shared machine the
steadier figure), and the vertex counts (they set the cost of the speed scaling).

``--tightness N``: for C random configurations (``--configurations``, default 6) at
horizons 0.1, 0.2, 0.3, 0.45 and 0.6 s, how far each limb's polytope reaches past the
true reachable set, per direction (200 directions) averaged, and the largest. The
reference is a lower bound of the true set's support in each direction: the best of N
sampled motions, then improved by coordinate ascent over the motion
(:mod:`hrc_drake.human.reach`: every pose admissible and reached within the horizon
by construction, coupled limits (15b)-(15c), the unicycle's turn and walk and the
path's staying inside (15c) included). So the figures bound the looseness from above.
``--sweep '{"arm_cores": false}'`` passes SweepSettings fields; ``--arm-limits paper``
the paper's arm limits (15) instead of the recorded ones (the same configurations).
"""

import argparse
import json
import os
import time

import numpy as np
from scipy.spatial import ConvexHull

from hrc_drake.human import (
    HumanModel,
    SweepSettings,
    predict_occupancies,
    predict_occupancy,
    predict_occupancy_slices,
    predict_occupancy_slices_batch,
)
from hrc_drake.human.geometry import lattice_directions
from hrc_drake.human.limits import ARM_LIMITS, PAPER_ARM_LIMITS, HumanLimits, project_arm_deg
from hrc_drake.human.reach import MotionSpace, support_lower_bounds

TIGHTNESS_HORIZONS = (0.1, 0.2, 0.3, 0.45, 0.6)


def random_configurations(count: int, rng: np.random.Generator) -> np.ndarray:
    """Configurations spread over a 4 m x 4 m cell, inside the paper's arm limits (so inside
    every set of arm limits: the same configurations for each)."""
    configurations = np.zeros((count, 12))
    configurations[:, :2] = rng.uniform(-2, 2, (count, 2))
    configurations[:, 2] = rng.uniform(-np.pi, np.pi, count)
    configurations[:, 3] = np.radians(rng.uniform(-30, 90, count))
    for offset in (4, 8):
        raw = rng.uniform([-9, -50, -100, 20], [160, 160, 120, 180], (count, 4))
        configurations[:, offset : offset + 4] = np.radians(
            [project_arm_deg(r, PAPER_ARM_LIMITS) for r in raw])
    return configurations


def overshoot(model, p, horizon, polytopes, base_model, samples, directions, rng) -> dict:
    """Per limb, (mean, largest) over directions of its polytope's support past the reference.

    Raises AssertionError if a reference pose reaches outside a polytope: that would be
    a containment failure (or a wrong reference), never a tightness figure.
    """
    space = MotionSpace(model, p, horizon, base_model)
    result = {}
    for polytope in polytopes:
        reached, _ = support_lower_bounds(space, polytope.limb, directions, samples, rng=rng)
        excess = (polytope.vertices @ directions.T).max(axis=0) - reached
        if excess.min() < -1e-9:
            raise AssertionError(f"{polytope.limb}: a reachable pose outside its polytope "
                                 f"by {-excess.min():.3g} m at horizon {horizon}")
        result[polytope.limb] = (excess.mean(), excess.max())
    return result


def percentiles_ms(samples) -> str:
    p50, p99 = np.percentile(np.asarray(samples) * 1e3, [50, 99])
    return f"p50 {p50:7.3f} ms  p99 {p99:7.3f} ms"


def timed(function, *args, **kwargs):
    start, cpu_start = time.perf_counter(), time.process_time()
    result = function(*args, **kwargs)
    return result, time.perf_counter() - start, time.process_time() - cpu_start


def single_horizon(model, args, settings, rng) -> None:
    pool = random_configurations(args.repeats, rng)
    predict_occupancy(model, pool[0], args.horizon, args.base_model, settings=settings)
    times, cpu_times, counts = [], [], []
    for p in pool:
        polytopes, wall, cpu = timed(predict_occupancy, model, p, args.horizon,
                                     args.base_model, settings=settings)
        times.append(wall)
        cpu_times.append(cpu)
        counts.append([len(q.vertices) for q in polytopes])
    counts = np.array(counts)
    print(f"one prediction, one human, horizon {args.horizon} s, {args.base_model}:")
    print(f"  wall {percentiles_ms(times)}  ({args.repeats} configurations)")
    print(f"  cpu  {percentiles_ms(cpu_times)}")
    print("  vertices per limb (mean / max): " + ", ".join(
        f"{limb} {counts[:, i].mean():.0f}/{counts[:, i].max()}"
        for i, limb in enumerate(model.local_limbs)))
    for humans in (1, 2, 4, 8):
        repeats = max(10, args.repeats // humans)
        times, cpu_times = [], []
        for _ in range(repeats):
            configurations = random_configurations(humans, rng)
            polytopes, wall, cpu = timed(predict_occupancies, model, configurations,
                                         args.horizon, args.base_model, settings=settings)
            times.append(wall)
            cpu_times.append(cpu)
        print(f"{humans} human(s): wall {percentiles_ms(times)}  cpu {percentiles_ms(cpu_times)}"
              f"  polytopes {len(polytopes)}  ({repeats} runs)")


def sliced(model, args, settings, rng) -> None:
    horizons = args.horizon * np.arange(1, args.slices + 1) / args.slices
    pool = random_configurations(args.repeats, rng)
    predict_occupancy_slices(model, pool[0], horizons, args.base_model, settings=settings)
    print(f"one update, {args.slices} slices at {np.round(horizons, 3).tolist()} s, "
          f"{args.base_model}:")
    for humans in (1, 2, 4):
        repeats = max(10, args.repeats // humans)
        times, cpu_times, vertices = [], [], []
        for _ in range(repeats):
            configurations = random_configurations(humans, rng)
            ages = rng.uniform(0.0, 0.04, (humans, 1))  # each measurement's own age
            slices, wall, cpu = timed(predict_occupancy_slices_batch, model, configurations,
                                      horizons[None, :] + ages, args.base_model,
                                      settings=settings)
            times.append(wall)
            cpu_times.append(cpu)
            vertices.append(np.mean([len(q.vertices) for polytopes in slices
                                     for q in polytopes]))
        print(f"{humans} human(s): wall {percentiles_ms(times)}  cpu {percentiles_ms(cpu_times)}"
              f"  {len(slices)} x {len(slices[0])} polytopes, {np.mean(vertices):.0f} vertices "
              f"each  ({repeats} runs)")


def tightness(model, args, settings, rng) -> None:
    directions = lattice_directions(200)
    pool = random_configurations(args.configurations, rng)
    print(f"overshoot past the reachable set ({args.tightness} sampled motions, then coordinate "
          f"ascent, per direction; mean / largest over 200 directions, m, averaged over "
          f"{args.configurations} configurations; {args.base_model}; arm limits "
          f"{model.limits.arm_limits}):")
    print(f"  {'limb':<16} " + "  ".join(f"{t:>11.2f} s" for t in TIGHTNESS_HORIZONS))
    table, volumes = {}, {}
    for horizon in TIGHTNESS_HORIZONS:
        figures = [
            overshoot(model, p, horizon,
                      predict_occupancy(model, p, horizon, args.base_model, settings=settings),
                      args.base_model, args.tightness, directions, rng)
            for p in pool
        ]
        for limb in model.local_limbs:
            table[limb, horizon] = np.mean([f[limb] for f in figures], axis=0)
        for p in pool:
            for polytope in predict_occupancy(model, p, horizon, args.base_model,
                                              settings=settings):
                volumes.setdefault((polytope.limb, horizon), []).append(
                    ConvexHull(polytope.vertices).volume)
    for limb in model.local_limbs:
        print(f"  {limb:<16} " + "  ".join(
            f"{table[limb, t][0]:.3f} / {table[limb, t][1]:.3f}" for t in TIGHTNESS_HORIZONS))
    print("mean volume of each limb's polytope (m^3) over the same configurations:")
    for limb in model.local_limbs:
        print(f"  {limb:<16} " + "  ".join(
            f"{np.mean(volumes[limb, t]):13.4f}" for t in TIGHTNESS_HORIZONS))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=200)
    parser.add_argument("--horizon", type=float, default=0.6, help="s (Ts + age + period)")
    parser.add_argument("--base-model", default="unicycle")
    parser.add_argument("--sweep", default="{}", help="SweepSettings fields as JSON")
    parser.add_argument("--slices", type=int, default=0, metavar="K",
                        help="time one update with K slices in (0, horizon]")
    parser.add_argument("--tightness", type=int, default=0, metavar="N",
                        help="measure each limb's overshoot, the reference seeded by N motions")
    parser.add_argument("--configurations", type=int, default=6, metavar="C",
                        help="configurations for --tightness")
    parser.add_argument("--arm-limits", default="recorded", choices=sorted(ARM_LIMITS),
                        help="the model's arm limits (human.limits.arm_limits)")
    args = parser.parse_args()
    settings = SweepSettings(**json.loads(args.sweep))
    model = HumanModel(limits=HumanLimits(arm_limits=args.arm_limits))
    rng = np.random.default_rng(0)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"(load average {load:.1f} on {os.cpu_count()} cores)")
    if args.slices:
        sliced(model, args, settings, rng)
    else:
        single_horizon(model, args, settings, rng)
    if args.tightness:
        tightness(model, args, settings, rng)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
