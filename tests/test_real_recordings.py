"""The live input on real people: CMU motion capture shipped in models/recordings/real."""

import numpy as np
import pytest
from scipy.spatial import ConvexHull

import hrc_drake.human.fit as fit_module
from hrc_drake.human import (
    BodyCalibration,
    HumanLimits,
    HumanModel,
    fit_keypoints,
    predict_occupancy,
)
from hrc_drake.human.base_motion import BaseMotion
from hrc_drake.human.bodies import ModelCache
from hrc_drake.human.fit import IGNORED_KEYPOINTS
from hrc_drake.human.limits import PAPER_ARM_LIMITS, RECORDED_ARM_LIMITS, arm_violation_deg
from hrc_drake.human.occupancy import predict_occupancy_slices
from hrc_drake.systems.live_pose_source import LiveHumanPoseSource, LivePoseConfig, _Tracks
from hrc_drake.tracking.arm_poses import unconstrained_arm_poses
from hrc_drake.tracking.frames import SkeletonFrame
from hrc_drake.tracking.motion_rates import exceeded, measure_rates
from hrc_drake.tracking.real_recordings import REAL_RECORDINGS, real_recording

CLIPS = sorted(REAL_RECORDINGS)
HORIZON = 0.6
"""Stopping time 0.5 s plus latency and period, as the predictor uses it."""


def _calibrated(recording, noise=0.0, seed=0, max_uncertainty=0.05):
    rng = np.random.default_rng(seed)
    calibration = BodyCalibration(min_frames=10, max_uncertainty=max_uncertainty)
    for keypoints in recording.frames:
        calibration = calibration.add(
            {name: point + rng.normal(0.0, noise, 3) for name, point in keypoints.items()}
        )
    body = calibration.estimate()
    assert body is not None, "calibration did not converge"
    return body


@pytest.mark.parametrize("name", CLIPS)
@pytest.mark.parametrize("noise", [0.0, 0.01])
def test_calibration_over_approximates_the_clips_own_bones(name, noise):
    """With 1 cm of noise on the sweep's 30 frames the calibration does not converge at the
    default ``max_uncertainty`` (5 cm): its skeleton's humeri differ by 4 cm (0.305 and
    0.345 m), which one length for both arms carries as uncertainty, and the noise adds
    1 cm (a live run keeps the fallback body: safe). The gate is raised to 6 cm here to
    check the over-approximation itself."""
    recording = real_recording(name)
    body = _calibrated(recording, noise, max_uncertainty=0.06 if noise else 0.05)
    bones = {
        "upper_arm": [recording.bone_length(j) for j in ("LeftForeArm", "RightForeArm")],
        "forearm": [recording.bone_length(j) for j in ("LeftHand", "RightHand")],
    }
    offsets = {joint.name: joint.offset for joint in recording.motion.joints}
    bones["shoulder_width"] = [
        float(np.linalg.norm(offsets["LeftArm"] - offsets["RightArm"])) * 0.0254 / 0.45
    ]
    for part, lengths in bones.items():
        estimate, uncertainty = body.lengths[part]
        assert estimate + uncertainty >= max(lengths) - 1e-3, (part, estimate, lengths)
        assert abs(estimate - max(lengths)) < 0.01 + 3 * noise, (part, estimate, lengths)
    d = body.dimensions
    assert d.upper_arm_length + body.uncertainty >= max(bones["upper_arm"]) - 1e-3
    assert d.forearm_length + body.uncertainty >= max(bones["forearm"]) - 1e-3


@pytest.mark.parametrize("name", CLIPS)
def test_the_calibrated_fit_explains_real_keypoints(name, monkeypatch):
    recording = real_recording(name)
    body = _calibrated(recording)
    model = HumanModel(body.dimensions, keypoint_positions=body.keypoint_positions)
    previous, residuals = None, []
    for keypoints in recording.frames:
        fit = fit_keypoints(model, keypoints, previous, outlier_error=0.15)
        assert model.is_admissible(fit.configuration)
        previous = fit.configuration
        residuals.append(fit.residual)
    assert max(residuals) < 0.06
    assert np.median(residuals) <= 0.04
    # What is left is the model's, not the tracker's: a cold search with no bound on its
    # work (every seed of the grid) does no better.
    monkeypatch.setattr(fit_module, "FIT_EVALUATIONS", 100_000)
    searched = [fit_keypoints(model, keypoints, None, 0.15).residual
                for keypoints in recording.frames]
    assert np.median(residuals) <= np.median(searched) + 1e-3


@pytest.mark.parametrize("name", CLIPS)
def test_the_arm_limits_contain_every_recorded_arm_pose(name):
    """The arms fitted without limits lie inside the recorded limits (the default) in every
    frame; the reach's lie far outside the paper's (15c) read with the model's sign, the
    sweep's (arms across the trunk) past (15a)'s -9 deg."""
    recording = real_recording(name)
    for arm in (RECORDED_ARM_LIMITS, PAPER_ARM_LIMITS):
        poses = unconstrained_arm_poses(recording, arm)
        assert len(poses) == 2 * len(recording.frames)
        assert np.median([pose.residual for pose in poses]) < 0.02
        excess = max(arm_violation_deg(pose.alpha_deg, arm) for pose in poses)
        if arm is RECORDED_ARM_LIMITS or name in ("turn", "walk"):
            assert excess == 0.0
        else:
            assert excess > {"reach": 100.0, "sweep": 5.0}[name]


def _run_live(recording, config, perturb=None):
    """The live source on the clip's frames (tracks, poses per frame)."""
    source = LiveHumanPoseSource(None, HumanModel(), 1.0 / 30.0, config, clock=lambda: 0.0)
    tracks, out = _Tracks(), []
    for k, keypoints in enumerate(recording.frames):
        keypoints = dict(keypoints) if perturb is None else perturb(k, dict(keypoints))
        names = tuple(keypoints)
        positions = np.array([keypoints[name] for name in names])
        frame = SkeletonFrame(k * recording.frame_time, 1, names, positions,
                              np.ones(len(names)), received=0.0)
        now = k * recording.frame_time
        tracks = source.step(tracks, [frame], now)
        out.append(source.poses(tracks, now))
    return tracks, out


def _slack(points, polytopes) -> float:
    """Smallest distance (m) of ``points`` (n, 3) inside the union of ``polytopes``
    (negative: one is outside them all)."""
    planes = [ConvexHull(polytope.vertices).equations for polytope in polytopes]
    inside = np.max([-np.max(points @ eq[:, :3].T + eq[:, 3], axis=1) for eq in planes], axis=0)
    return float(inside.min())


def _worst_slack(recording, poses_per_frame, cache):
    """Smallest distance (m) inside the predicted occupancy of any recorded upper-body
    keypoint over the next HORIZON (negative: outside)."""
    steps = int(round(HORIZON / recording.frame_time))
    worst = np.inf
    for k in range(len(recording.frames) - steps):
        poses = poses_per_frame[k]
        model = cache.model(poses.bodies[0], poses.margins[0])
        points = np.array([point for frame in recording.frames[k : k + steps + 1]
                           for name, point in frame.items() if name not in IGNORED_KEYPOINTS])
        polytopes = predict_occupancy(model, poses.configurations[0], HORIZON)
        worst = min(worst, _slack(points, polytopes))
    return worst


@pytest.mark.parametrize("name", CLIPS)
def test_live_input_accepts_real_frames_and_its_prediction_contains_them(name):
    recording = real_recording(name)
    tracks, poses = _run_live(recording, LivePoseConfig(calibration_frames=10))
    assert tracks.fit_rejected <= 0.01 * len(recording.frames)
    assert all(p.valid for p in poses)
    assert poses[0].bodies[0] is None and poses[-1].bodies[0] is not None  # fallback, then own
    assert _worst_slack(recording, poses, ModelCache(HumanModel())) > 0.0


def test_a_jumping_joint_is_covered_and_a_missing_one_is_not_needed():
    recording = real_recording("turn")
    jump = np.array([0.0, 0.4, 0.3])

    def perturb(k, keypoints):
        if k == 20:
            keypoints["wrist_left"] = keypoints["wrist_left"] + jump
        if k % 3 == 0:
            keypoints.pop("spine_chest")
            keypoints.pop("head")
        return keypoints

    tracks, poses = _run_live(recording, LivePoseConfig(calibration_frames=10), perturb)
    assert tracks.fit_rejected == 0
    assert poses[20].margins[0] > 0.2  # grown by the jump left in the fit
    model = ModelCache(HumanModel()).model(poses[20].bodies[0], poses[20].margins[0])
    jumped = recording.frames[20]["wrist_left"] + jump
    planes = [ConvexHull(polytope.vertices).equations
              for polytope in predict_occupancy(model, poses[20].configurations[0], 0.0)]
    assert any(np.all(eq[:, :3] @ jumped + eq[:, 3] <= 1e-9) for eq in planes)
    assert _worst_slack(recording, poses, ModelCache(HumanModel())) > 0.0


BONES = tuple((f"{a}_{side}", f"{b}_{side}") for side in ("left", "right")
              for a, b in (("clavicle", "shoulder"), ("shoulder", "elbow"), ("elbow", "wrist"),
                           ("hip", "knee"), ("knee", "ankle"), ("ankle", "foot"))) + (
    ("pelvis", "spine_navel"), ("spine_navel", "spine_chest"), ("spine_chest", "neck"),
    ("neck", "head"), ("neck", "clavicle_left"), ("neck", "clavicle_right"))
"""The clips' skeleton between its keypoints (canonical names): a bone between two joints of
the prediction may still leave it between them."""


ALONG_BONES = np.linspace(0.0, 1.0, 6)[:, None]


def _skeleton_points(frames):
    """Points of every keypoint and along every bone (``ALONG_BONES``) of ``frames`` (n, 3)."""
    along = ALONG_BONES
    points = [point for frame in frames for point in frame.values()]
    points += [point for frame in frames for a, b in BONES if a in frame and b in frame
               for point in frame[a] + along * (frame[b] - frame[a])]
    return np.array(points)


MOCAP_PELVIS_ERROR = 0.002
"""m: the clips' pelvis (the BVH root's channels) is rounded to 0.01 CMU unit, 0.56 mm per
axis, 0.8 mm horizontally (models/recordings/real/README.md); as much again is allowed for
the capture itself (CMU states no accuracy), as in benchmarks/bench_motion.py."""
SLICE_HORIZONS = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])


@pytest.mark.parametrize("motion_aware", [False, True])
@pytest.mark.parametrize("name", CLIPS)
def test_the_prediction_contains_the_clips_at_every_slice_from_every_frame(name, motion_aware):
    """Every recorded keypoint of the next 0.1-0.6 s, and every point of the bones between
    them, stays in the slice of that horizon, the legs' too (the fit ignores them: the
    model has no leg joints, its lower body is one box), from every frame whose slice still
    lies within the clip: the short slices are
    checked to the clip's end too, where the reach clip's arms drop fastest (the humerus
    swinging at 9.1 rad/s over 0.1 s, the elbow at 5.9).
    With ``motion_aware`` the base velocity from the same stream (the live source's
    estimate) caps the walk, and the estimate's error against the clip's own pelvis
    velocity stays within its bound."""
    recording = real_recording(name)
    _, poses = _run_live(recording, LivePoseConfig(calibration_frames=10,
                                                   pelvis_error=MOCAP_PELVIS_ERROR))
    dt = recording.frame_time
    steps = np.rint(SLICE_HORIZONS / dt).astype(int)
    frames = len(recording.frames)
    pelvis = np.array([frame["pelvis"][:2] for frame in recording.frames])
    cache, worst, checked = ModelCache(HumanModel()), np.inf, set()
    for k in range(1, frames - steps[0]):
        pose = poses[k]
        motion = None
        if motion_aware:
            error = pose.base_velocity_errors[0]
            assert np.isfinite(error) and error < 0.4  # 2 frames: 0.32 m/s at 12 m/s^2
            reference = (pelvis[k + 1] - pelvis[k - 1]) / (2.0 * dt)
            assert np.linalg.norm(reference - pose.base_velocities[0]) <= error
            motion = BaseMotion(tuple(pose.base_velocities[0]), float(error))
        model = cache.model(pose.bodies[0], pose.margins[0])
        slices = predict_occupancy_slices(model, pose.configurations[0], SLICE_HORIZONS,
                                          motion=motion)
        for polytopes, last in zip(slices, steps, strict=True):
            if k + last >= frames:
                continue  # this slice's horizon runs past the clip
            worst = min(worst, _slack(_skeleton_points(recording.frames[k : k + last + 1]),
                                      polytopes))
            checked.add((k, last))
    assert (frames - 1 - steps[0], steps[0]) in checked  # the shortest slice, at the end
    assert len(checked) > 10 * SLICE_HORIZONS.size
    assert worst > 0.0


def test_a_calibrated_body_is_re_estimated_once_a_window_after_its_history_fills(monkeypatch):
    """The schedule counts every frame: by the history's length, which stops at
    ``calibration_history``, a body seen that long was re-estimated at every frame."""
    recording = real_recording("turn")
    tries = []
    estimate = BodyCalibration.estimate

    def counted(calibration):
        tries.append(calibration.frames_added)
        return estimate(calibration)

    monkeypatch.setattr(BodyCalibration, "estimate", counted)
    looped = type(recording)(**{**vars(recording),
                                "frames": [recording.frames[k % 30] for k in range(120)]})
    config = LivePoseConfig(calibration_frames=12, calibration_history=24)

    def unmeasurable(k, keypoints):  # after the 60th frame, five that give it nothing
        return {} if 60 <= k <= 64 else keypoints

    _, poses = _run_live(looped, config, unmeasurable)
    assert len(tries) == len(set(tries))  # a frame that adds nothing is no new try
    assert poses[40].bodies[0] is not None  # calibrated early, then only re-estimated
    uncalibrated = [count for count in tries if count < 40]
    assert all((count - 12) % 2 == 0 for count in uncalibrated)  # 12 // CALIBRATION_TRIES
    assert [count for count in tries if count >= 40] == [48, 60, 72, 84, 96, 108]
    assert BodyCalibration(max_frames=3).add(recording.frames[0]).add(
        recording.frames[1]).add(recording.frames[2]).add(recording.frames[3]).frames_added == 4


@pytest.mark.parametrize("name", CLIPS)
def test_the_default_rates_are_not_below_the_clips_own(name):
    """The default rates are at least what the recorded people did, over 0.1 s (as
    beyond-the-paper.md item 6 measures; `hrc_drake.tracking.motion_rates` says what each
    figure is and which limit bounds it)."""
    recording = real_recording(name)
    times = np.arange(len(recording.frames)) * recording.frame_time
    rates = measure_rates(times, recording.frames)
    limits = HumanModel().limits
    assert exceeded(rates, limits) == []
    if name == "turn":  # the fastest turn shipped: 5.38 rad/s, above the old 4.0
        assert rates.heading_rate > 4.0
    if name == "reach":  # the arms dropping: above the old 3.5 (swing, spin) and 4.0 (elbow)
        old = HumanLimits(alpha_rate_max=[3.5, 3.5, 3.5, 4.0])
        assert exceeded(rates, old) == ["humerus_swing", "humerus_spin", "elbow_rate"]
