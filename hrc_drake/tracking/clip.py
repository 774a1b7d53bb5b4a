"""A recorded clip as a scripted worker: keypoints from a file, placed in the cell, fitted.

A clip is any motion file the playback reads: a BVH file (``hrc_drake.tracking.bvh``), an
ASF skeleton with its AMC motion (``hrc_drake.tracking.asf_amc``), or a JSON-lines skeleton
recording (``hrc_drake/tracking/FORMAT.md``, world frame). ``place = [x, y, yaw_deg]`` puts
it in the cell: a BVH or AMC file's (y-up) origin stands on the floor at (x, y), turned by
``yaw`` about z (as ``python -m hrc_drake.tracking.stream --place``); a recording, already in
the world frame, is turned by ``yaw`` about the world z axis, then moved by (x, y).

The worker's TRUE body is the human model fitted to the clip's keypoints frame by frame
(``fit_configuration``, warm-started from the previous frame: the fit the live input uses),
at ``fit_rate`` and linear between fitted frames. So the body that contact and clearance are
measured against is the model's (its dimensions, the scenario's) posed as the recorded person
was, to within the fit's residual (``ClipFit.residual_rms`` / ``residual_max``, m); the
simulated tracker reports the same body, late by its latency. Before the clip starts the
worker stands at its first frame, after it ends at its last.
"""

import math
from dataclasses import astuple, dataclass, field
from pathlib import Path

import numpy as np

from hrc_drake.human.fit import fit_configuration
from hrc_drake.human.limits import THETA
from hrc_drake.human.model import HumanModel
from hrc_drake.paths import model_file
from hrc_drake.tracking.asf_amc import amc_keypoints, read_asf_amc
from hrc_drake.tracking.bvh import bvh_keypoints, read_bvh
from hrc_drake.tracking.frames import HEARTBEAT_BODY, FrameLimits, FrameValidator
from hrc_drake.tracking.stream import AMC_FRAME_TIME, placement
from hrc_drake.tracking.udp import read_recording

CLIP_SUFFIXES = (".bvh", ".asf", ".jsonl")


@dataclass
class ClipConfig:
    """A recorded clip driving one worker (module docstring).

    ``file``: a ``.bvh``, ``.asf`` (with ``amc``) or ``.jsonl`` file, below ``models/`` or an
    absolute path. ``place``: [x (m), y (m), yaw (deg)]. ``start_time`` (s): the scenario time
    at which the clip's first frame plays. ``fit_rate`` (Hz): frames are fitted at most this
    often (the tracker's rate is the natural choice). ``body``: in a recording with several
    bodies, which one (default: the first seen). ``time_scale``: the clip plays this many
    times faster than recorded (0.5: half speed), from ``start_time``.
    """

    file: str = ""
    amc: str = ""
    place: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    start_time: float = 0.0
    fit_rate: float = 30.0
    body: int | None = None
    time_scale: float = 1.0

    def path(self, name: str = "file") -> Path:
        value = Path(getattr(self, name))
        return value if value.is_absolute() else model_file(str(value))

    def validate(self, prefix: str = "clip") -> None:
        if not self.file:
            raise ValueError(f"{prefix}.file must name a BVH, ASF or JSON-lines file")
        suffix = Path(self.file).suffix.lower()
        if suffix not in CLIP_SUFFIXES:
            raise ValueError(f"{prefix}.file must end in one of {CLIP_SUFFIXES}, got {self.file!r}")
        names = ("file", "amc") if suffix == ".asf" else ("file",)
        if suffix == ".asf" and not self.amc:
            raise ValueError(f"{prefix}.amc must name the AMC motion of the ASF skeleton")
        for name in names:
            try:
                self.path(name)
            except FileNotFoundError as error:
                raise ValueError(f"{prefix}.{name}: {error}") from error
        if len(self.place) != 3 or not all(_finite(v) for v in self.place):
            raise ValueError(f"{prefix}.place must be [x, y, yaw_deg], got {self.place!r}")
        if not _finite(self.start_time):
            raise ValueError(f"{prefix}.start_time must be finite, got {self.start_time!r}")
        if not _finite(self.fit_rate) or self.fit_rate <= 0.0:
            raise ValueError(f"{prefix}.fit_rate must be > 0 (Hz), got {self.fit_rate!r}")
        if not _finite(self.time_scale) or self.time_scale <= 0.0:
            raise ValueError(f"{prefix}.time_scale must be > 0, got {self.time_scale!r}")


@dataclass(frozen=True)
class ClipFit:
    """The fitted clip: frame ``times`` (s from the clip's start), ``configurations``
    (n, 12; theta unwrapped so that linear interpolation turns the short way), the fit's RMS
    residual per frame (m), and the largest rates of the fitted motion."""

    times: np.ndarray
    configurations: np.ndarray
    residuals: np.ndarray

    @property
    def residual_rms(self) -> float:
        return float(np.sqrt(np.mean(self.residuals**2)))

    @property
    def residual_max(self) -> float:
        return float(self.residuals.max())

    def peak_rates(self) -> np.ndarray:
        """Each DOF's largest rate between fitted frames (12,): m/s for x, y, rad/s after."""
        if len(self.times) < 2:
            return np.zeros(self.configurations.shape[1])
        rates = np.diff(self.configurations, axis=0) / np.diff(self.times)[:, None]
        return np.abs(rates).max(axis=0)

    def peak_walking_speed(self) -> float:
        if len(self.times) < 2:
            return 0.0
        steps = np.diff(self.configurations[:, :2], axis=0)
        return float((np.linalg.norm(steps, axis=1) / np.diff(self.times)).max())


def _finite(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _rotation_z(yaw_deg: float) -> np.ndarray:
    c, s = np.cos(np.radians(yaw_deg)), np.sin(np.radians(yaw_deg))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def clip_keypoints(config: ClipConfig) -> tuple[np.ndarray, list[dict]]:
    """The clip's frame times (s, first frame at 0) and keypoints (name -> (3,)) in the cell."""
    path = config.path()
    x, y, yaw = (float(v) for v in config.place)
    suffix = path.suffix.lower()
    if suffix == ".bvh":
        motion = read_bvh(path)
        frames = bvh_keypoints(motion, file_pose=placement(x, y, yaw))
        return np.arange(len(frames)) * motion.frame_time, frames
    if suffix == ".asf":
        skeleton, motion = read_asf_amc(path, config.path("amc"))
        frames = amc_keypoints(skeleton, motion, file_pose=placement(x, y, yaw))
        return np.arange(len(frames)) * AMC_FRAME_TIME, frames
    validator = FrameValidator(FrameLimits(max_future=math.inf))
    rotation, shift = _rotation_z(yaw), np.array([x, y, 0.0])
    times, frames, body, start = [], [], config.body, None
    for line in read_recording(path):
        frame = validator.parse(line)
        start = frame.time if start is None else start
        if frame.body == HEARTBEAT_BODY or (body is not None and frame.body != body):
            continue
        body = frame.body
        times.append(frame.time - start)
        frames.append({name: rotation @ p + shift for name, p in frame.keypoints().items()})
    if not frames:
        raise ValueError(f"{path}: no body in the recording")
    return np.array(times), frames


def fit_clip(config: ClipConfig, model: HumanModel) -> ClipFit:
    """Fit ``model`` to the clip; cached per file (and its modification time), placement,
    rate, body and body dimensions, since a scenario is validated more than once."""
    path = config.path()
    amc = str(config.path("amc")) if config.amc else ""
    key = (str(path), path.stat().st_mtime_ns, amc, tuple(config.place), config.fit_rate,
           config.body, astuple(model.dimensions))
    if key not in _FITS:
        if len(_FITS) >= 8:
            _FITS.pop(next(iter(_FITS)))
        _FITS[key] = _fit(config, model)
    return _FITS[key]


_FITS: dict = {}


def _fit(config: ClipConfig, model: HumanModel) -> ClipFit:
    fit_rate = config.fit_rate
    times, frames = clip_keypoints(config)
    keep, last = [], -np.inf
    for k, t in enumerate(times):
        # 1 % slack: frame times written with a few digits must not skip every other frame
        if t >= last + 0.99 / fit_rate or k == len(times) - 1:
            keep.append(k)
            last = t
    configurations, residuals, previous = [], [], None
    for k in keep:
        try:
            p, residual = fit_configuration(model, frames[k], initial=previous)
        except ValueError as error:
            raise ValueError(f"{config.file}: frame {k} (t = {times[k]:.3f} s): {error}") from error
        configurations.append(p)
        residuals.append(residual)
        previous = p
    configurations = np.array(configurations)
    configurations[:, THETA] = np.unwrap(configurations[:, THETA])
    return ClipFit(times[keep], configurations, np.array(residuals))
