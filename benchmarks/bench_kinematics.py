"""Timing of the robot side per control step: segment kinematics and the trajectory source.

Run: .venv/bin/python benchmarks/bench_kinematics.py   (prints p50/p99 in microseconds)
"""

import time

import numpy as np

from hrc_drake.robot.irb140 import JOINT_LOWER, JOINT_UPPER, make_irb140_plant
from hrc_drake.robot.path import load_path_config, make_path
from hrc_drake.robot.segments import SegmentKinematics, load_segments
from hrc_drake.systems.trajectory_source import TimeScaledTrajectorySource


def measure(name, function, arguments):
    for argument in arguments[:100]:
        function(argument)
    samples = []
    for argument in arguments:
        start = time.perf_counter()
        function(argument)
        samples.append(time.perf_counter() - start)
    p50, p99 = np.percentile(samples, [50, 99]) * 1e6
    print(f"{name:<48} p50 {p50:7.1f} us   p99 {p99:7.1f} us   (n = {len(samples)})")


def main():
    rng = np.random.default_rng(0)
    configurations = list(rng.uniform(JOINT_LOWER, JOINT_UPPER, size=(5000, 6)))
    kinematics = SegmentKinematics(make_irb140_plant(), load_segments(), margin=0.05)
    measure(
        f"SegmentKinematics.evaluate ({len(kinematics.names)} segments)",
        kinematics.evaluate,
        configurations,
    )
    # The MultibodyPlant path, kept for joints the compiled chain does not read.
    measure("  through the MultibodyPlant instead", kinematics._evaluate_plant, configurations)
    measure("SegmentKinematics.tcp_position", kinematics.tcp_position, configurations)

    path = make_path(load_path_config())
    source = TimeScaledTrajectorySource(path, 0.004)
    context = source.CreateDefaultContext()
    port = source.GetInputPort("applied_override")
    outputs = [source.GetOutputPort(n) for n in ("q", "v", "v_nominal", "tau")]

    def step(delta):
        port.FixValue(context, [delta])
        context.SetDiscreteState(source.EvalUniquePeriodicDiscreteUpdate(context).value())
        for output in outputs:
            output.Eval(context)

    measure("TimeScaledTrajectorySource update + 4 outputs", step, list(rng.uniform(0, 1, 5000)))
    measure(
        "make_path (spline + limit checks)", lambda _: make_path(load_path_config()), [None] * 200
    )


if __name__ == "__main__":
    main()
