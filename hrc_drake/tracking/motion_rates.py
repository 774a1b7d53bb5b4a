"""How fast recorded people moved, measured from their keypoints, against the model's limits.

The human model's rate limits are safety parameters: none may be below what real people do
(beyond-the-paper.md item 6). These functions measure a recording (canonical keypoint
names, ``hrc_drake.tracking.FORMAT.md``) the way item 6 does, as differences over a window
of about 0.1 s, and take each figure's largest over the recording:

- ``pelvis_speed`` (m/s): the pelvis keypoint's horizontal displacement over the window;
  bounds ``v_max``;
- ``heading_rate`` (rad/s): the yaw of the line between the hips; the model turns the hips
  with its heading, so it bounds ``omega_max``;
- ``trunk_lean_rate`` (rad/s): the angle of pelvis (the hips' midpoint) to neck from the
  vertical; bounds ``rho_rate_max``;
- ``humerus_swing`` (rad/s): the angle the shoulder-to-elbow direction turns; the model
  swings the humerus at the faster of ``alpha_rate_max[0:2]`` in any direction (its reachable
  intervals widen a1 and a3 by what that needs, ``hrc_drake.human.limits.shoulder_reach``),
  so it bounds that;
- ``humerus_spin`` (rad/s): the humerus's rotation about itself, seen from the forearm
  where the elbow is bent (included angle under 150 deg), in the world frame (so it holds any
  trunk turn too: an upper bound for ``alpha_rate_max[2]``);
- ``elbow_rate`` (rad/s): the elbow's included angle; bounds ``alpha_rate_max[3]``;
- ``wrist_speed`` (m/s): the wrist keypoint's displacement; no single limit bounds it (item
  6's maximum is 6.2 m/s), reported for comparison.

No fit is involved, so no angle convention either (a fit's a1..a3 jump near the arm's
singular poses). A figure needs its keypoints in both frames of a window; where they never
are, it is NaN ("not measured"). ``hrc-drake rates`` prints the figures of any clip.
"""

from dataclasses import astuple, dataclass, fields

import numpy as np
from scipy.spatial.transform import Rotation

from hrc_drake.human.limits import HumanLimits

WINDOW = 0.1
"""s: the window of beyond-the-paper.md item 6 (frame differences over 0.1 s)."""
BENT_ELBOW = np.radians(150.0)
"""The largest included elbow angle at which the forearm shows the humerus's spin."""
SIDES = ("left", "right")


@dataclass(frozen=True)
class MotionRates:
    """The largest of each figure over a recording (module docstring); NaN: not measured."""

    pelvis_speed: float
    heading_rate: float
    trunk_lean_rate: float
    humerus_swing: float
    humerus_spin: float
    elbow_rate: float
    wrist_speed: float

    def largest(self, other: "MotionRates") -> "MotionRates":
        """The larger of each figure of ``self`` and ``other`` (NaN only where both are)."""
        return MotionRates(*np.fmax(astuple(self), astuple(other)))


def _track(frames, name: str) -> np.ndarray:
    """(n, 3) positions of keypoint ``name`` per frame, NaN where a frame lacks it."""
    return np.array([frame.get(name, (np.nan, np.nan, np.nan)) for frame in frames], dtype=float)


def _angle_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle (rad) between the rows of ``a`` and ``b``; NaN where one has no length."""
    with np.errstate(invalid="ignore", divide="ignore"):
        cosine = np.sum(a * b, axis=-1) / (np.linalg.norm(a, axis=-1)
                                           * np.linalg.norm(b, axis=-1))
    return np.arccos(np.clip(cosine, -1.0, 1.0))


def _largest(values: np.ndarray) -> float:
    values = values[np.isfinite(values)]
    return float(values.max()) if values.size else float("nan")


def _spin(axis: np.ndarray, across: np.ndarray, first: np.ndarray, last: np.ndarray,
          elapsed: np.ndarray, usable: np.ndarray) -> np.ndarray:
    """Rate (rad/s) at which the frame (axis, across) turns about its mean axis between the
    frame pairs (first, last) where ``usable``; NaN elsewhere."""
    spins = np.full(first.size, np.nan)
    if not usable.any():
        return spins
    frames = np.stack([axis, across, np.cross(axis, across)], axis=2)  # columns: world
    i, j = first[usable], last[usable]
    relative = frames[j] @ np.transpose(frames[i], (0, 2, 1))
    turn = Rotation.from_matrix(relative).as_rotvec()
    mean_axis = axis[i] + axis[j]
    mean_axis /= np.linalg.norm(mean_axis, axis=1, keepdims=True)
    spins[usable] = np.abs(np.sum(turn * mean_axis, axis=1)) / elapsed[usable]
    return spins


def measure_rates(times, frames, window: float = WINDOW) -> MotionRates:
    """The largest rates of one recording: ``times`` (n,) increasing (s), ``frames`` n dicts
    of canonical keypoint name -> (3,) world position (m, z up). Each figure is a difference
    between frames ``window`` apart (the nearest whole number of frames at the median frame
    time, at least one), divided by their actual time difference. Raises ValueError on bad
    times or a window the recording is too short for."""
    times = np.asarray(times, dtype=float)
    if times.ndim != 1 or times.size != len(frames) or times.size < 2:
        raise ValueError(f"need one time per frame and at least 2 frames, got {times.shape} "
                         f"times for {len(frames)} frames")
    if not (np.all(np.isfinite(times)) and np.all(np.diff(times) > 0.0)):
        raise ValueError("frame times must be finite and increasing")
    if not (np.isfinite(window) and window > 0.0):
        raise ValueError(f"window must be > 0 s, got {window!r}")
    step = max(1, int(round(window / float(np.median(np.diff(times))))))
    if step >= times.size:
        raise ValueError(f"a {window} s window needs more than the recording's "
                         f"{times.size} frames")
    first, last = np.arange(times.size - step), np.arange(step, times.size)
    elapsed = times[last] - times[first]

    def rate(values: np.ndarray) -> float:
        return _largest(np.abs(values[last] - values[first]) / elapsed)

    pelvis = _track(frames, "pelvis")
    pelvis_speed = _largest(np.linalg.norm(pelvis[last, :2] - pelvis[first, :2], axis=1) / elapsed)
    hip_left, hip_right = _track(frames, "hip_left"), _track(frames, "hip_right")
    across = hip_left - hip_right
    heading = np.arctan2(across[:, 0], -across[:, 1])
    finite = np.isfinite(heading)
    heading[finite] = np.unwrap(heading[finite])
    up = _track(frames, "neck") - 0.5 * (hip_left + hip_right)
    lean = np.arctan2(np.hypot(up[:, 0], up[:, 1]), up[:, 2])
    swing, spin, elbow, wrist_speed = [], [], [], []
    for side in SIDES:
        shoulder, elbow_point, wrist = (_track(frames, f"{joint}_{side}")
                                        for joint in ("shoulder", "elbow", "wrist"))
        humerus, forearm = elbow_point - shoulder, wrist - elbow_point
        swing.append(_largest(_angle_between(humerus[last], humerus[first]) / elapsed))
        included = _angle_between(-humerus, forearm)
        elbow.append(rate(included))
        wrist_speed.append(_largest(np.linalg.norm(wrist[last] - wrist[first], axis=1) / elapsed))
        with np.errstate(invalid="ignore", divide="ignore"):  # a straight arm: NaN, unmeasured
            axis = humerus / np.linalg.norm(humerus, axis=1, keepdims=True)
            normal = forearm - np.sum(forearm * axis, axis=1, keepdims=True) * axis
            normal /= np.linalg.norm(normal, axis=1, keepdims=True)
        measurable = np.isfinite(normal).all(axis=1) & (np.nan_to_num(included, nan=np.pi)
                                                         < BENT_ELBOW)
        spin.append(_largest(_spin(axis, normal, first, last, elapsed,
                                   measurable[first] & measurable[last])))
    return MotionRates(pelvis_speed, rate(heading), rate(lean), _largest(np.array(swing)),
                       _largest(np.array(spin)), _largest(np.array(elbow)),
                       _largest(np.array(wrist_speed)))


def model_limits(limits: HumanLimits) -> MotionRates:
    """What the model allows for each figure (NaN for the wrist: no single limit bounds it)."""
    a1, a2, a3, a4 = (float(value) for value in limits.alpha_rate_max)
    return MotionRates(float(limits.v_max), float(limits.omega_max), float(limits.rho_rate_max),
                       max(a1, a2), a3, a4, float("nan"))


def exceeded(measured: MotionRates, limits: HumanLimits) -> list[str]:
    """The figures that ``measured`` has above the model's ``limits``: each a safety defect of
    the limits for the people recorded (module docstring)."""
    allowed = model_limits(limits)
    return [item.name for item in fields(MotionRates)
            if getattr(measured, item.name) > getattr(allowed, item.name)]


COLUMNS = (("pelvis_speed", "pelvis m/s"), ("heading_rate", "heading"), ("trunk_lean_rate", "lean"),
           ("humerus_swing", "humerus swing"), ("humerus_spin", "humerus spin"),
           ("elbow_rate", "elbow"), ("wrist_speed", "wrist m/s"))


def _row(label: str, rates: MotionRates) -> str:
    cells = ["-" if np.isnan(getattr(rates, name)) else f"{getattr(rates, name):.2f}"
             for name, _ in COLUMNS]
    return "| " + " | ".join([label, *cells]) + " |"


def add_arguments(parser) -> None:
    parser.add_argument("files", nargs="*", help="clips: .bvh, .jsonl recordings, or .amc "
                        "motions of the --asf skeleton (none: the shipped CMU clips)")
    parser.add_argument("--asf", default="", help="the ASF skeleton of the .amc files")
    parser.add_argument("--scenario", default="", help="take the model's limits from this "
                        "scenario's human.limits (default: HumanLimits())")
    parser.add_argument("--bvh-scale", type=float, default=0.01,
                        help="metres per BVH length unit (0.01: centimetres; CMU's BVH "
                        "conversion: 0.0254 / 0.45); speeds depend on it, angles do not")
    parser.add_argument("--window", type=float, default=WINDOW,
                        help="difference window (s), item 6's 0.1 by default")


def _clips(args) -> list[tuple[str, np.ndarray, list]]:
    """(name, frame times, keypoint frames) of each clip the arguments name."""
    from pathlib import Path

    from hrc_drake.tracking.bvh import bvh_keypoints, read_bvh
    from hrc_drake.tracking.clip import ClipConfig, clip_keypoints
    from hrc_drake.tracking.real_recordings import REAL_RECORDINGS, real_recording

    if not args.files:  # the shipped CMU clips, in their own units
        clips = []
        for name in sorted(REAL_RECORDINGS):
            recording = real_recording(name)
            clips.append((name, np.arange(len(recording.frames)) * recording.frame_time,
                          recording.frames))
        return clips
    clips = []
    for file in args.files:
        path = Path(file).resolve()
        suffix = path.suffix.lower()
        if suffix == ".bvh":
            motion = read_bvh(path)
            frames = bvh_keypoints(motion, scale=args.bvh_scale)
            clips.append((path.name, np.arange(len(frames)) * motion.frame_time, frames))
        elif suffix == ".amc":
            if not args.asf:
                raise ValueError(f"{file}: an .amc motion needs its skeleton (--asf)")
            config = ClipConfig(file=str(Path(args.asf).resolve()), amc=str(path))
            clips.append((path.name, *clip_keypoints(config)))
        elif suffix == ".jsonl":
            clips.append((path.name, *clip_keypoints(ClipConfig(file=str(path)))))
        else:
            raise ValueError(f"{file}: not a .bvh, .jsonl or .amc clip")
    return clips


def main(args) -> int:
    """Print each clip's largest rates against the model's limits; 1 if any is above them."""
    import sys

    limits, source = HumanLimits(), "HumanLimits() defaults"
    try:
        if args.scenario:
            from hrc_drake.scenario import load_scenario

            limits, source = load_scenario(args.scenario).human.limits, args.scenario
        clips = _clips(args)
        measured = [(name, measure_rates(times, frames, args.window))
                    for name, times, frames in clips]
    except (OSError, ValueError) as error:
        print(f"hrc-drake rates: {error}", file=sys.stderr)
        return 2
    print(f"largest rates over {args.window} s windows (rad/s unless marked), against the "
          f"model's limits ({source}):\n")
    print("| clip | " + " | ".join(title for _, title in COLUMNS) + " |")
    print("|---" * (len(COLUMNS) + 1) + "|")
    largest = measured[0][1]
    for name, rates in measured:
        print(_row(name, rates))
        largest = largest.largest(rates)
    if len(measured) > 1:
        print(_row("largest", largest))
    print(_row("model limit", model_limits(limits)))
    above = exceeded(largest, limits)
    if above:
        print(f"\nABOVE THE MODEL'S LIMITS: {', '.join(above)}. These people moved faster than "
              "the model allows: raise those limits (a limit below real motion is a safety "
              "defect).")
        return 1
    print("\nEvery measured rate is within the model's limits.")
    return 0
