"""Time the skeleton fit: p50/p99 cold (no previous fit) and warm (tracking at 30 Hz).

Run: .venv/bin/python benchmarks/bench_fit.py [--repeats N] [--noise M] [--real]
Warm fits start from the previous frame's fit, as LiveHumanPoseSource does; the
keypoints follow a random admissible motion sampled at 30 Hz, with Gaussian noise.
``--real``: the real recordings instead (models/recordings/real, 30 Hz), fitted
with each clip's calibrated body, the hand-written solver beside
``scipy.optimize.least_squares`` (trf, the same bounds and residuals) on the same frames.
Each fit is timed in CPU time of this process (``time.process_time``, what the
fit costs, whatever else the machine runs) and in wall time.
"""

import argparse
import os
import time

import numpy as np
from scipy.optimize import least_squares

from hrc_drake.human import BodyCalibration
from hrc_drake.human import fit as fit_module
from hrc_drake.human.fit import arm_angles_from_unit, fit_configuration, fit_keypoints
from hrc_drake.human.model import HumanModel
from hrc_drake.tracking.real_recordings import REAL_RECORDINGS, real_recording


def percentiles_ms(samples) -> str:
    cpu, wall = np.asarray(samples).T * 1e3
    cpu50, cpu99, cpu_max = np.percentile(cpu, [50, 99, 100])
    wall50, wall99 = np.percentile(wall, [50, 99])
    return (
        f"CPU p50 {cpu50:6.3f} ms  p99 {cpu99:6.3f} ms  max {cpu_max:6.3f} ms | "
        f"wall p50 {wall50:6.3f} ms  p99 {wall99:6.3f} ms"
    )


def timed(function, *args):
    """``function(*args)`` and its (CPU, wall) time in seconds."""
    cpu, wall = time.process_time(), time.perf_counter()
    result = function(*args)
    return result, (time.process_time() - cpu, time.perf_counter() - wall)


def random_configuration(rng: np.random.Generator) -> np.ndarray:
    p = np.zeros(12)
    p[:2] = rng.uniform(-2, 2, 2)
    p[2] = rng.uniform(-np.pi, np.pi)
    p[3] = np.radians(rng.uniform(-30, 90))
    for offset in (4, 8):
        p[offset : offset + 4] = arm_angles_from_unit(rng.uniform(0, 1, 4))[0]
    return p


def _scipy_box(residuals, x0, lower, upper, budget):
    """``fit._least_squares_box`` done by scipy (trf, 2-point Jacobian): the comparison."""
    lower = np.broadcast_to(np.asarray(lower, float), np.shape(x0))
    upper = np.broadcast_to(np.asarray(upper, float), np.shape(x0))
    x0 = np.clip(np.asarray(x0, float), np.nextafter(lower, upper), np.nextafter(upper, lower))
    result = least_squares(lambda x: residuals(x[None])[0], x0, bounds=(lower, upper),
                           method="trf", xtol=fit_module.LSQ_TOLERANCE,
                           ftol=fit_module.LSQ_RELATIVE_DECREASE,
                           max_nfev=fit_module.LSQ_EVALUATIONS * (np.size(x0) + 1))
    budget.spend(1)
    return result.x, result.fun


def real(repeats: int) -> int:
    """The real recordings: calibrated fit, hand-written solver and scipy on the same frames."""
    hand_written = fit_module._least_squares_box
    for name in sorted(REAL_RECORDINGS):
        recording = real_recording(name)
        calibration = BodyCalibration(min_frames=10)
        for keypoints in recording.frames:
            calibration = calibration.add(keypoints)
        body = calibration.estimate()
        model = HumanModel(body.dimensions, keypoint_positions=body.keypoint_positions)
        for solver_name, solver in (("hand-written", hand_written), ("scipy trf  ", _scipy_box)):
            fit_module._least_squares_box = solver
            try:
                warm, residuals = [], []
                for _ in range(repeats):
                    previous = None
                    for keypoints in recording.frames:
                        result, elapsed = timed(fit_keypoints, model, keypoints, previous, 0.15)
                        if previous is not None:
                            warm.append(elapsed)
                        previous = result.configuration
                        residuals.append(result.residual)
            finally:
                fit_module._least_squares_box = hand_written
            print(f"{name} ({len(recording.frames)} frames x {repeats}), {solver_name}: "
                  f"tracked {percentiles_ms(warm)} | residual p50 "
                  f"{np.median(residuals) * 1e3:.1f} mm, max {np.max(residuals) * 1e3:.1f} mm")
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=200)
    parser.add_argument("--noise", type=float, default=0.01, help="keypoint noise (m, 1 sigma)")
    parser.add_argument("--real", action="store_true", help="the real recordings (see above)")
    args = parser.parse_args()
    if args.real:
        return real(max(1, args.repeats // 40))
    model = HumanModel()
    rng = np.random.default_rng(0)

    def noisy(p):
        return {
            name: value + rng.normal(0.0, args.noise, 3)
            for name, value in model.keypoints(p).items()
        }

    cold, residuals = [], []
    for _ in range(args.repeats):
        keypoints = noisy(random_configuration(rng))
        (_, residual), elapsed = timed(fit_configuration, model, keypoints)
        cold.append(elapsed)
        residuals.append(residual)

    # Tracking: a smooth motion between random admissible poses, one fit per 1/30 s.
    warm = []
    previous = None
    a, b = random_configuration(rng), random_configuration(rng)
    b[:3] = a[:3] + [0.5, 0.0, 0.5]
    for k in range(args.repeats):
        s = 0.5 - 0.5 * np.cos(np.pi * k / args.repeats)
        keypoints = noisy(a + s * (b - a))
        (previous, _), elapsed = timed(fit_configuration, model, keypoints, previous)
        if k > 0:
            warm.append(elapsed)

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"fit_configuration, noise {args.noise} m, load average {load:.1f}:")
    print(f"  cold (no previous fit) {percentiles_ms(cold)}")
    print(f"  warm (30 Hz tracking)  {percentiles_ms(warm)}")
    print(f"  residual p50 {np.median(residuals) * 1e3:.1f} mm")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
