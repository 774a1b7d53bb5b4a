"""Per-person calibration: the body dimensions and keypoint placements of one tracked person.

Trackers and motion-capture rigs disagree on where "neck", "spine_chest",
"head", the clavicles and the hips are, and people are not all a 95th
percentile man. From the raw keypoints of a person's first frames (no fit
needed), :class:`BodyCalibration` measures, per frame:

- the torso frame: origin at the pelvis (the model's hip pivot), z towards the
  middle of the shoulders, y towards the left shoulder (orthogonalised);
- the pelvis height (the model's ``hip_height``; the floor is world z = 0),
  the pelvis-to-shoulders distance (``shoulder_height - hip_height``), the
  shoulder breadth, upper arm (shoulder-elbow) and forearm (elbow-wrist)
  lengths, and the wrist-hand / wrist-handtip distances when the tracker gives them;
- where each torso keypoint sits in the torso frame, and each hip keypoint in
  the heading frame on the floor (their model frames).

The estimate of each quantity is its median over the frames, its uncertainty
three standard errors of that median (from the robust standard deviation,
1.4826 x the median absolute deviation): the frame-to-frame noise itself shows
in each frame's fit error, which grows that frame's occupancy. An
arm length is the longer side's (one length serves both arms). Dimensions no
skeleton measures (limb radii, torso breadth and depth, hip breadth, head size,
stride) stay the 95th-percentile values; the head box keeps the 95th
percentile's height above the shoulders, raised if the head keypoint needs it.

Calibration has converged once ``min_frames`` frames are in and every length
of a rigid part is known to within ``max_uncertainty``; until then the 95th-percentile body is
the fallback (:class:`hrc_drake.systems.live_pose_source.LiveHumanPoseSource`
logs the switch). :attr:`CalibratedBody.uncertainty` is added to the
occupancy's margin, so the calibrated body plus its uncertainty
over-approximates the person.
"""

from dataclasses import dataclass, field, replace

import numpy as np

from hrc_drake.human.model import BodyDimensions

TORSO_PLACED = ("spine_navel", "spine_chest", "neck", "head", "clavicle_left", "clavicle_right")
"""Keypoints placed in the torso frame (relative to the hip pivot)."""
BASE_PLACED = ("hip_left", "hip_right")
"""Keypoints placed in the heading frame on the floor."""
LENGTHS = (
    "hip_height",
    "shoulder_offset",
    "shoulder_width",
    "upper_arm_left",
    "upper_arm_right",
    "forearm_left",
    "forearm_right",
    "hand_left",
    "hand_right",
    "handtip_left",
    "handtip_right",
)
"""Scalar measurements per frame (m); ``shoulder_offset`` is pelvis to mid-shoulders."""
RIGID = ("shoulder_offset", "shoulder_width", "upper_arm", "forearm", "hand", "handtip")
"""The lengths of rigid parts: their spread is measurement error, and decides convergence.
The pelvis height moves (a walking person bobs, a crouching one sinks): where the
pelvis is off the model's, the fit's keypoint error (the margin) covers it."""
ROBUST_SIGMA = 1.4826
"""Standard deviation per median absolute deviation of a normal distribution."""
MEDIAN_EFFICIENCY = 1.2533
"""The median's standard error is this (sqrt(pi / 2)) times the mean's, sigma / sqrt(n)."""
UNCERTAINTY_SIGMAS = 3.0
"""The uncertainty of an estimate is this many robust standard deviations."""

_FALLBACK = BodyDimensions()
HEAD_TOP_ABOVE_SHOULDERS = _FALLBACK.stature - _FALLBACK.shoulder_height
"""95th-percentile stature above the shoulder joints (0.375 m), kept for the head box."""
NECK_ABOVE_SHOULDERS = _FALLBACK.neck_height - _FALLBACK.shoulder_height
HEAD_TOP_ABOVE_HEAD_KEYPOINT = _FALLBACK.head_height
"""A head keypoint is somewhere on the head: the head's top is at most a 95th-percentile
head height (chin to vertex, 0.25 m) above it."""


@dataclass(frozen=True)
class CalibratedBody:
    """A calibrated person: dimensions, keypoint placements, uncertainty (m), frames used."""

    dimensions: BodyDimensions
    keypoint_positions: dict
    uncertainty: float
    frames: int
    lengths: dict = field(default_factory=dict)  # name -> (estimate, uncertainty)


def _unit(vector: np.ndarray) -> np.ndarray | None:
    norm = float(np.linalg.norm(vector))
    return vector / norm if norm > 1e-6 else None


def frame_measurements(keypoints: dict) -> dict | None:
    """One frame's measurements (name -> float or (3,)), or None without pelvis and shoulders."""
    points = {name: np.asarray(value, dtype=float) for name, value in keypoints.items()}
    if "pelvis" in points:
        pelvis = points["pelvis"]
    elif "hip_left" in points and "hip_right" in points:
        pelvis = 0.5 * (points["hip_left"] + points["hip_right"])
    else:
        return None
    if "shoulder_left" not in points or "shoulder_right" not in points:
        return None
    left = points["shoulder_left"] - points["shoulder_right"]
    up = 0.5 * (points["shoulder_left"] + points["shoulder_right"]) - pelvis
    z = _unit(up)
    y = None if z is None else _unit(left - (left @ z) * z)
    heading_y = _unit(np.array([left[0], left[1], 0.0]))
    if z is None or y is None or heading_y is None:
        return None
    torso = np.column_stack([np.cross(y, z), y, z])  # columns: torso axes in the world
    heading = np.column_stack([np.cross(heading_y, [0.0, 0.0, 1.0]), heading_y, [0, 0, 1.0]])
    values = {
        "hip_height": float(pelvis[2]),
        "shoulder_offset": float(np.linalg.norm(up)),
        "shoulder_width": float(np.linalg.norm(left)),
    }
    for side in ("left", "right"):
        chain = [f"shoulder_{side}", f"elbow_{side}", f"wrist_{side}"]
        for name, (a, b) in zip(("upper_arm", "forearm"), zip(chain, chain[1:], strict=False),
                                strict=True):
            if a in points and b in points:
                values[f"{name}_{side}"] = float(np.linalg.norm(points[b] - points[a]))
        for part in ("hand", "handtip"):
            if f"wrist_{side}" in points and f"{part}_{side}" in points:
                values[f"{part}_{side}"] = float(
                    np.linalg.norm(points[f"{part}_{side}"] - points[f"wrist_{side}"])
                )
    for name in TORSO_PLACED:
        if name in points:
            values[name] = (points[name] - pelvis) @ torso
    floor = np.array([pelvis[0], pelvis[1], 0.0])
    for name in BASE_PLACED:
        if name in points:
            values[name] = (points[name] - floor) @ heading
    return values


def _robust(samples: list) -> tuple[np.ndarray, np.ndarray]:
    """Median of samples (n,) or (n, 3) and its uncertainty: UNCERTAINTY_SIGMAS standard
    errors of the median (MEDIAN_EFFICIENCY robust sigmas over sqrt(n))."""
    values = np.asarray(samples, dtype=float)
    median = np.median(values, axis=0)
    sigma = ROBUST_SIGMA * np.median(np.abs(values - median), axis=0)
    return median, UNCERTAINTY_SIGMAS * MEDIAN_EFFICIENCY * sigma / np.sqrt(len(values))


@dataclass(frozen=True)
class BodyCalibration:
    """Accumulates one person's frame measurements (immutable: :meth:`add` returns a new one).

    ``min_frames`` frames and every length's uncertainty at most
    ``max_uncertainty`` (m) make it converge; at most ``max_frames`` recent
    frames are kept (refined while tracked). ``frames_added`` counts every frame
    measured, the dropped ones too (a schedule by ``len(samples)`` stalls at the cap).
    """

    min_frames: int = 30
    max_uncertainty: float = 0.05
    max_frames: int = 300
    samples: tuple = ()
    frames_added: int = 0

    def validate(self, prefix: str = "calibration") -> None:
        if not (isinstance(self.min_frames, int) and self.min_frames >= 3):
            raise ValueError(f"{prefix}.min_frames must be an integer >= 3, got {self.min_frames}")
        if not (isinstance(self.max_frames, int) and self.max_frames >= self.min_frames):
            raise ValueError(f"{prefix}.max_frames must be an integer >= min_frames")
        if not (np.isfinite(self.max_uncertainty) and self.max_uncertainty > 0.0):
            raise ValueError(f"{prefix}.max_uncertainty must be > 0, got {self.max_uncertainty!r}")

    def add(self, keypoints: dict) -> "BodyCalibration":
        """This calibration with one more frame (unchanged if the frame cannot be measured)."""
        values = frame_measurements(keypoints)
        if values is None:
            return self
        return replace(self, samples=(self.samples + (values,))[-self.max_frames :],
                       frames_added=self.frames_added + 1)

    def estimate(self) -> CalibratedBody | None:
        """The calibrated body, or None until converged."""
        if len(self.samples) < self.min_frames:
            return None
        lengths = {}
        for name in LENGTHS:
            values = [sample[name] for sample in self.samples if name in sample]
            if len(values) >= self.min_frames:
                estimate, uncertainty = _robust(values)
                lengths[name] = (float(estimate), float(uncertainty))
        required = ("hip_height", "shoulder_offset", "shoulder_width")
        if any(name not in lengths for name in required):
            return None
        for part in ("upper_arm", "forearm", "hand", "handtip"):
            sides = [lengths.pop(f"{part}_{side}") for side in ("left", "right")
                     if f"{part}_{side}" in lengths]
            if sides:
                # One length serves both arms: the longer side, its uncertainty
                # covering the shorter one too.
                longest = max(estimate for estimate, _ in sides)
                spread = max(uncertainty + longest - estimate for estimate, uncertainty in sides)
                lengths[part] = (longest, spread)
        rigid = [uncertainty for name, (_, uncertainty) in lengths.items() if name in RIGID]
        if max(rigid) > self.max_uncertainty:
            return None
        placements = {}
        for name in TORSO_PLACED + BASE_PLACED:
            values = [sample[name] for sample in self.samples if name in sample]
            if len(values) >= self.min_frames:
                placements[name] = _robust(values)[0]
        return CalibratedBody(
            dimensions=_dimensions(lengths, placements),
            keypoint_positions=placements,
            uncertainty=max(rigid),
            frames=len(self.samples),
            lengths=lengths,
        )


def _dimensions(lengths: dict, placements: dict) -> BodyDimensions:
    """Model dimensions from the measured lengths (the unmeasured ones at the 95th percentile)."""
    hip_height = lengths["hip_height"][0]
    shoulder_height = hip_height + lengths["shoulder_offset"][0]
    stature = shoulder_height + HEAD_TOP_ABOVE_SHOULDERS
    if "head" in placements:
        head_top = hip_height + float(placements["head"][2]) + HEAD_TOP_ABOVE_HEAD_KEYPOINT
        stature = max(stature, head_top)
    changes = {
        "hip_height": hip_height,
        "shoulder_height": shoulder_height,
        "neck_height": shoulder_height + NECK_ABOVE_SHOULDERS,
        "stature": stature,
        "shoulder_width": lengths["shoulder_width"][0],
    }
    if "upper_arm" in lengths:
        changes["upper_arm_length"] = lengths["upper_arm"][0]
    if "forearm" in lengths:
        changes["forearm_length"] = lengths["forearm"][0]
    if "handtip" in lengths:
        changes["hand_length"] = lengths["handtip"][0]
    elif "hand" in lengths:
        changes["hand_length"] = 2.0 * lengths["hand"][0]
    return replace(_FALLBACK, **changes)
