"""Campaign throughput: runs per minute on a LocalCluster of 1 and of 2 worker processes.

    python benchmarks/bench_campaign.py [--draws 6] [--duration 4] [--workers 1 2]

The same tasks (draws of ``models/campaigns/case_study.yaml`` under its laws) run on each
cluster size. Every worker first runs one warm-up task (loading the compiled kernels from
numba's cache), not timed; then all tasks are timed from submission to the last result.
Prints runs per minute, the speed-up over one worker, each run's wall time (p50, p99) and
its CPU time in the worker process (p50): on a machine shared with other jobs, wall time
above CPU time is time the worker waited for a core.
"""

import argparse
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from hrc_drake.campaign.runner import dask_client, execute, make_tasks  # noqa: E402
from hrc_drake.campaign.spec import load_campaign  # noqa: E402
from hrc_drake.paths import model_file  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--draws", type=int, default=6)
    parser.add_argument("--duration", type=float, default=4.0, help="simulated s per draw")
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    args = parser.parse_args()
    spec = load_campaign(model_file("campaigns/case_study.yaml"))
    spec.draws, spec.duration = args.draws, args.duration
    spec.validate()
    tasks = make_tasks(spec)
    print(f"{len(tasks)} runs ({args.draws} draws x {spec.laws}) of {spec.duration:g} s "
          f"simulated; {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}")
    baseline = None
    for workers in args.workers:
        with dask_client(workers=workers) as client:
            execute(tasks[:workers], client)  # warm-up: one task per worker
            start = time.perf_counter()
            rows = execute(tasks, client)
            wall = time.perf_counter() - start
        errors = sum(row["status"] != "ok" for row in rows)
        per_run = np.array([row["wall_time"] for row in rows if "wall_time" in row])
        cpu = np.array([row["cpu_time"] for row in rows if "cpu_time" in row])
        rate = 60.0 * len(rows) / wall
        baseline = baseline or rate
        print(f"{workers} worker(s): {len(rows)} runs in {wall:6.1f} s = {rate:5.1f} runs/min "
              f"(x{rate / baseline:.2f}); per run p50 {np.percentile(per_run, 50):.1f} s, "
              f"p99 {np.percentile(per_run, 99):.1f} s, CPU p50 {np.percentile(cpu, 50):.1f} s; "
              f"{errors} errors; load average "
              f"{os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
