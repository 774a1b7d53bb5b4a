"""The real recordings' arm poses against the coupled arm limits (15a)-(15d).

Run: .venv/bin/python benchmarks/bench_arm_limits.py
Per clip (models/recordings/real) and per set of arm limits (``paper``,
``recorded``): for each bound of (15), the largest excess (deg) of the arms fitted
without limits (:mod:`hrc_drake.tracking.arm_poses`) and in how many arm-frames it
is more than 0.5 deg; the arm keypoints' RMS error of that fit (median, p95, max) and
the angle it subtends at the elbow, the fit's angular uncertainty.
"""

import numpy as np

from hrc_drake.human.limits import ARM_LIMITS, arm_violations_deg
from hrc_drake.tracking.arm_poses import BOUNDS, calibrated_model, unconstrained_arm_poses
from hrc_drake.tracking.real_recordings import REAL_RECORDINGS, real_recording


def main() -> int:
    residuals, angles = [], []
    for name in sorted(REAL_RECORDINGS):
        recording = real_recording(name)
        upper_arm = calibrated_model(recording).dimensions.upper_arm_length
        for limits_name in ("paper", "recorded"):
            arm = ARM_LIMITS[limits_name]
            poses = unconstrained_arm_poses(recording, arm)
            excess = np.array([arm_violations_deg(pose.alpha_deg, arm) for pose in poses])
            rms = np.array([pose.residual for pose in poses])
            if limits_name == "paper":
                residuals.extend(rms.tolist())
                angles.extend(np.degrees(np.arctan2(rms, upper_arm)).tolist())
            print(f"{name} ({len(recording.frames)} frames, {len(poses)} arm-frames), "
                  f"{limits_name}: arm RMS error without limits p50 {np.median(rms) * 1e3:.1f} "
                  f"mm, p95 {np.percentile(rms, 95) * 1e3:.1f}, max {rms.max() * 1e3:.1f}")
            for i, bound in enumerate(BOUNDS):
                worst = excess[:, i].max()
                if worst > 0.0:
                    print(f"  {bound:9s} outside by up to {worst:6.1f} deg in "
                          f"{int(np.sum(excess[:, i] > 0.5))} arm-frames")
            if np.all(excess <= 0.0):
                nearest = int(np.argmax(excess.max(axis=0)))
                print(f"  every arm-frame inside, {-excess.max():.1f} deg from the nearest "
                      f"bound ({BOUNDS[nearest]})")
    print(f"all clips: arm RMS error without limits p50 {np.median(residuals) * 1e3:.1f} mm, "
          f"p95 {np.percentile(residuals, 95) * 1e3:.1f} mm; at the elbow that is "
          f"{np.median(angles):.1f} deg (p50), {np.percentile(angles, 95):.1f} deg (p95), "
          f"{np.max(angles):.1f} deg (max)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
