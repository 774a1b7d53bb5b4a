"""Timing of the run log's row in the control step, streamed to ``log.csv`` as a runner does.

``RunLogger.stream_to`` (the runner's log): every 4 ms period one row is published inside the
runner's step gate (``STEP_GATE.stepping``, the next step announced) at the runner's switch
interval; between the steps the log's writer thread formats and writes. One sample is one
``ForcedPublish`` (the signals read, the TCP speed, the row handed over).
The figures depend on the machine's load. Run:
    .venv/bin/python benchmarks/bench_run_log.py [--rows 5000]
"""

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from hrc_drake.human import Occupancy
from hrc_drake.human.polytope import Polytope
from hrc_drake.realtime import STEP_GATE, SWITCH_INTERVAL
from hrc_drake.robot.irb140 import make_irb140_plant
from hrc_drake.robot.segments import SegmentKinematics, load_segments
from hrc_drake.systems.run_logger import RunLogger, read_log_csv

PERIOD = 0.004


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=5000)
    rows = parser.parse_args().rows
    logger = RunLogger(SegmentKinematics(make_irb140_plant(), load_segments(), 0.05), PERIOD,
                       ("worker",), ("fence",))
    context = logger.CreateDefaultContext()
    signals = {"commanded_override": [0.5], "applied_override": [0.25], "min_distance": [0.7],
               "binding": [1, 0, 2], "q": [0.1, 0.2, 0.3, 0.0, 1.0, 0.0],
               "v": [1.0, 0, 0, 0, 0, 0], "tau": [1.5], "cycles": [2.0],
               "occupancy": Occupancy((Polytope("forearm_left", np.eye(3), human=0),), 0.6),
               "true_configurations": np.arange(12.0)}
    for name, value in signals.items():
        logger.GetInputPort(name).FixValue(context, value)
    with tempfile.TemporaryDirectory() as folder:
        path = logger.stream_to(Path(folder) / "log.csv")
        interval = sys.getswitchinterval()
        sys.setswitchinterval(SWITCH_INTERVAL)
        times = np.empty(rows)
        try:
            for k in range(rows):
                context.SetTime(PERIOD * k)
                begin = time.perf_counter()
                with STEP_GATE.stepping(begin + PERIOD):
                    logger.ForcedPublish(context)
                times[k] = time.perf_counter() - begin
                time.sleep(max(begin + PERIOD - time.perf_counter(), 0.0))
        finally:
            STEP_GATE.next_step_at(math.inf)
            sys.setswitchinterval(interval)
        logger.close_stream()
        written = len(read_log_csv(path)["time"])
    times = times[rows // 20:] * 1e6  # past the first 5 %: allocation, first writes
    print(f"log row in the step: p50 {np.percentile(times, 50):.1f} us, "
          f"p99 {np.percentile(times, 99):.1f} us, max {times.max():.1f} us "
          f"({written} rows written)")


if __name__ == "__main__":
    main()
