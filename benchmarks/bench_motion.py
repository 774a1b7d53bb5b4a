"""Motion-aware base prediction: its velocity error, soundness and gain, measured.

    OPENBLAS_NUM_THREADS=1 python benchmarks/bench_motion.py [--clips walk turn reach]

1. On each real clip (``models/recordings/real``, CMU motion capture at 30 Hz) the live
   pose source fits every frame and estimates the base velocity and its error bound
   e_v. Printed: the fit's pelvis error, e_v, and the estimate's real error against the
   clip's own pelvis velocity (central difference of the recorded pelvis, 1 frame each
   way: the same stream, so this checks the acceleration term, not the capture), which
   must stay below e_v. The pelvis error is MOCAP_ERROR.
2. Containment: from every frame, every recorded upper-body keypoint of the next
   0.1-0.6 s inside the occupancy slice of that horizon, motion-aware off and on;
   the smallest distance inside (m, negative: outside) per horizon.
3. Gain on the clips: mean horizontal reach of the occupancy from the pelvis, and its
   volume (sum over limbs), off and on, per horizon.
4. Gain on a body standing (facing +x), walking towards +x and walking away (facing and
   walking -x) at 1.2 m/s, for the clips' median e_v and for e_v = 0: how far the
   occupancy reaches along +x (towards a robot there).

5. Per joint angle: the fitted angles' apparent rates and accelerations (1-frame
   differences) on each clip, against the model's rate limits: how noisy a per-joint
   velocity from the fit would be.

``--timing N``: instead, one update of 8 slices in (0, 0.6] s for one human, off and on
interleaved over N random configurations (p50 / p99 wall time).
"""

import argparse
import time

import numpy as np
from scipy.spatial import ConvexHull

from hrc_drake.human import HumanModel
from hrc_drake.human.base_motion import BaseMotion
from hrc_drake.human.bodies import ModelCache
from hrc_drake.human.fit import IGNORED_KEYPOINTS
from hrc_drake.human.occupancy import predict_occupancy_slices
from hrc_drake.systems.live_pose_source import LiveHumanPoseSource, LivePoseConfig, _Tracks
from hrc_drake.tracking.frames import SkeletonFrame
from hrc_drake.tracking.real_recordings import REAL_RECORDINGS, real_recording

HORIZONS = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
MOCAP_ERROR = 0.002
"""m: the clips' pelvis (the BVH root's position channels) is rounded to 0.01 CMU unit, 0.56 mm
per axis (0.8 mm horizontally, models/recordings/real/README.md); 2 mm allows as much again
for the optical capture itself (an assumption: CMU states no accuracy)."""


def live_poses(recording):
    """The live source's poses after each frame of the clip (as tests/test_real_recordings)."""
    source = LiveHumanPoseSource(None, HumanModel(), recording.frame_time,
                                 LivePoseConfig(calibration_frames=10, pelvis_error=MOCAP_ERROR),
                                 clock=lambda: 0.0)
    tracks, out = _Tracks(), []
    for k, keypoints in enumerate(recording.frames):
        names = tuple(keypoints)
        frame = SkeletonFrame(k * recording.frame_time, 1, names,
                              np.array([keypoints[n] for n in names]), np.ones(len(names)),
                              received=0.0)
        tracks = source.step(tracks, [frame], k * recording.frame_time)
        out.append(source.poses(tracks, k * recording.frame_time))
    return out


def velocity_errors(recording, poses):
    """Per frame with both neighbours: (e_v, |v_ref - vhat|, |v_ref|, pelvis error)."""
    pelvis = np.array([frame["pelvis"][:2] for frame in recording.frames])
    dt = recording.frame_time
    rows = []
    for k in range(1, len(pelvis) - 1):
        error = poses[k].base_velocity_errors[0]
        if not np.isfinite(error):
            continue
        reference = (pelvis[k + 1] - pelvis[k - 1]) / (2.0 * dt)
        rows.append((error, np.linalg.norm(reference - poses[k].base_velocities[0]),
                     np.linalg.norm(reference)))
    return np.array(rows)


def _planes(polytopes):
    return [ConvexHull(polytope.vertices).equations for polytope in polytopes]


def _volume(polytopes):
    return sum(ConvexHull(polytope.vertices).volume for polytope in polytopes)


def containment_and_gain(recording, poses, cache):
    """Per horizon, off and on: worst slack (m), mean reach from the pelvis (m), mean volume."""
    dt = recording.frame_time
    steps = np.rint(HORIZONS / dt).astype(int)
    stats = {mode: {"slack": np.full(HORIZONS.size, np.inf), "reach": [], "volume": []}
             for mode in ("off", "on")}
    for k in range(len(recording.frames) - steps[-1]):
        pose = poses[k]
        model = cache.model(pose.bodies[0], pose.margins[0])
        p = pose.configurations[0]
        error = pose.base_velocity_errors[0]
        motions = {"off": None,
                   "on": BaseMotion(tuple(pose.base_velocities[0]), float(error))
                   if np.isfinite(error) else None}
        for mode, motion in motions.items():
            slices = predict_occupancy_slices(model, p, HORIZONS, motion=motion)
            stats[mode]["reach"].append([
                max(np.hypot(*(polytope.vertices[:, :2] - p[:2]).T).max()
                    for polytope in polytopes) for polytopes in slices])
            stats[mode]["volume"].append([_volume(polytopes) for polytopes in slices])
            for i, polytopes in enumerate(slices):
                points = np.array([point for frame in recording.frames[k : k + steps[i] + 1]
                                   for name, point in frame.items()
                                   if name not in IGNORED_KEYPOINTS])
                inside = np.max([-np.max(points @ eq[:, :3].T + eq[:, 3], axis=1)
                                 for eq in _planes(polytopes)], axis=0)
                stats[mode]["slack"][i] = min(stats[mode]["slack"][i], float(inside.min()))
    return stats


def synthetic_gain(errors):
    """Reach along +x (m) of a body facing +x: standing, walking +x and -x at 1.2 m/s."""
    model = HumanModel()
    facing = np.zeros(12)
    facing[[7, 11]] = np.pi  # arms hanging
    away = facing.copy()
    away[2] = np.pi  # facing -x

    def forward(p, motion, base_model):
        return np.array([max(polytope.vertices[:, 0].max() for polytope in polytopes)
                         for polytopes in predict_occupancy_slices(model, p, HORIZONS,
                                                                   base_model, motion=motion)])

    for label, p, vx, base_model in (
            ("standing, facing +x", facing, 0.0, "unicycle"),
            ("walking towards +x", facing, 1.2, "unicycle"),
            ("walking away (-x)", away, -1.2, "unicycle"),
            ("away, omnidirectional", away, -1.2, "omnidirectional")):
        today = forward(p, None, base_model)
        print(f"  {label:21s} base model alone: {np.round(today, 3)}")
        for error in errors:
            on = forward(p, BaseMotion((vx, 0.0), error), base_model)
            print(f"  {label:21s} e_v {error:.2f} m/s   : {np.round(on, 3)} "
                  f"(gain {np.round(today - on, 3)})")


def joint_rates(recording, poses):
    """Per angle (rho, then a1..a4 right and left): apparent rate and acceleration."""
    angles = np.unwrap(np.array([pose.configurations[0][3:] for pose in poses[10:]]), axis=0)
    dt = recording.frame_time
    rates = np.abs(np.diff(angles, axis=0)) / dt
    accelerations = np.abs(np.diff(angles, 2, axis=0)) / dt**2
    limits = HumanModel().limits.rates()[3:]
    print("  fitted angles (after calibration), rad/s and rad/s^2, per angle "
          "[rho, a1..a4 right, a1..a4 left]:")
    print(f"    rate p50 {np.round(np.median(rates, axis=0), 2)}")
    print(f"    rate max {np.round(rates.max(axis=0), 2)} (limits {np.round(limits, 1)})")
    print(f"    accel p50 {np.round(np.median(accelerations, axis=0), 0)}")
    print(f"    accel max {np.round(accelerations.max(axis=0), 0)}")


def timing(repeats):
    """p50 / p99 (ms) of one 8-slice update, motion-aware off and on, interleaved."""
    from bench_occupancy import random_configurations

    model = HumanModel()
    rng = np.random.default_rng(0)
    horizons = 0.6 * np.arange(1, 9) / 8
    pool = random_configurations(repeats, rng)
    velocities = rng.uniform(-1.5, 1.5, (repeats, 2))
    times = {"off": [], "on": []}
    for p, velocity in zip(pool, velocities, strict=True):
        for mode, motion in (("off", None), ("on", BaseMotion(tuple(velocity), 0.32))):
            start = time.perf_counter()
            predict_occupancy_slices(model, p, horizons, motion=motion)
            times[mode].append(time.perf_counter() - start)
    for mode, samples in times.items():
        p50, p99 = np.percentile(np.array(samples[1:]) * 1e3, [50, 99])
        print(f"8 slices, one human, motion-aware {mode:3s}: p50 {p50:.3f} ms  p99 {p99:.3f} ms")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clips", nargs="*", default=sorted(REAL_RECORDINGS))
    parser.add_argument("--timing", type=int, default=0, metavar="N")
    args = parser.parse_args()
    if args.timing:
        timing(args.timing)
        return
    cache = ModelCache(HumanModel())
    medians = []
    print(f"horizons (s): {HORIZONS}")
    for name in args.clips:
        recording = real_recording(name)
        poses = live_poses(recording)
        rows = velocity_errors(recording, poses)
        medians.append(np.median(rows[:, 0]))
        print(f"\n{name}: {len(recording.frames)} frames at {1 / recording.frame_time:.0f} Hz")
        print(f"  pelvis speed (reference) p50 {np.median(rows[:, 2]):.2f} max "
              f"{rows[:, 2].max():.2f} m/s")
        print(f"  e_v p50 {np.median(rows[:, 0]):.3f} min {rows[:, 0].min():.3f} max "
              f"{rows[:, 0].max():.3f} m/s; real error p50 {np.median(rows[:, 1]):.3f} max "
              f"{rows[:, 1].max():.3f} m/s; largest error / e_v "
              f"{np.max(rows[:, 1] / rows[:, 0]):.2f}")
        joint_rates(recording, poses)
        stats = containment_and_gain(recording, poses, cache)
        for mode in ("off", "on"):
            s = stats[mode]
            print(f"  {mode:3s} worst slack (m)  {np.round(s['slack'], 3)}")
            print(f"  {mode:3s} mean reach (m)   {np.round(np.mean(s['reach'], axis=0), 3)}")
            print(f"  {mode:3s} mean volume (m3) {np.round(np.mean(s['volume'], axis=0), 3)}")
    print("\nreach along +x (arms hanging), per horizon:")
    synthetic_gain([float(np.median(medians)), 0.0])


if __name__ == "__main__":
    main()
