"""Live human poses: skeleton frames from a receiver, fitted to the human model."""

import logging
import math
import select
import threading
import time
from array import array
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from hrc_drake.human.base_motion import PELVIS_ACCELERATION_MAX, estimate_base_velocity
from hrc_drake.human.calibration import BodyCalibration, CalibratedBody
from hrc_drake.human.fit import FitError, fit_keypoints
from hrc_drake.human.model import HumanModel
from hrc_drake.human.poses import HumanConfigurations
from hrc_drake.realtime import STEP_GATE, LatestSlot
from hrc_drake.tracking.frames import HEARTBEAT_BODY, SkeletonFrame
from hrc_drake.tracking.udp import ReceiverConfig, SkeletonReceiver

LOG = logging.getLogger("hrc_drake.tracking")

CALIBRATION_TRIES = 6
"""Estimates tried per ``calibration_frames`` frames while a body is not yet calibrated (every
5th frame by default, 6 a second at 30 Hz): one costs p50 2.1 ms, p99 3.2 ms of CPU over a
full history (300 frames of a real clip), and the fallback body it replaces is the larger,
so a later try only waits longer for a tighter fit, never less safe."""


@dataclass
class LivePoseConfig:
    """How live skeleton frames become human poses.

    - ``timeout`` (s): with no frame (heartbeats included) for this long the
      stream is stale and the poses are invalid, which stops the robot.
    - ``forget_after`` (s): a body not seen for this long is dropped. Until
      then it is assumed where it was last seen, its measurement ageing, so the
      occupancy predictor's horizon (and the predicted volume) keeps growing.
    - ``latency`` (s): the tracker's delay from capture to our receive; the
      measurement time is the receive time minus this.
    - ``min_confidence``: joints below this confidence are not fitted.
    - ``max_residual`` (m): a fit with a larger RMS keypoint error is
      implausible and rejected. Accepted fits grow the occupancy by their
      largest keypoint error instead (``HumanConfigurations.margins``). The default
      is measured (README, "Live skeleton input"): on the real recordings
      (``models/recordings/real``) the RMS of the 95th-percentile fallback
      body, before calibration, reached 0.23 m (a short-torsoed rig), of a
      calibrated body 0.043 m; 0.30 m accepts every real frame with room,
      and a skeleton that is not one person lies above it.
    - ``outlier_error`` (m): a keypoint this far off the first fit is left out
      of a second one (a jumping joint); its error still grows the margin.
    - ``calibration_frames``, ``calibration_uncertainty`` (m): a body is
      calibrated (:class:`~hrc_drake.human.calibration.BodyCalibration`)
      after this many frames, once its rigid lengths agree to within the
      uncertainty, and re-estimated every ``calibration_frames`` frames after
      (from the last ``calibration_history``); until then it is fitted with
      the model's own body (the 95th percentile fallback), an estimate tried
      :data:`CALIBRATION_TRIES` times every ``calibration_frames`` frames. Both
      are logged.
    - ``pelvis_error`` (m): a bound on the tracker's error of the pelvis keypoint's
      horizontal position, for the base velocity
      (:mod:`hrc_drake.human.base_motion`); inf (the default): not stated, so no
      velocity is estimated. It must come from the tracker's measured accuracy: a
      velocity from differences amplifies it by 2 / window. It must also cover the
      measurement times' error (receive time less ``latency``): a time off by tau
      puts the pelvis up to ``2.07 m/s * tau`` from where it was at the stated time.
    - ``require_arms``: a frame must show each arm's elbow and its wrist, hand
      or hand tip to be used. An arm the fit cannot see would otherwise keep
      its old (or a hanging) pose under a fresh time stamp, and its occupancy
      would not grow; without the frame the body ages instead, which is safe.
    """

    timeout: float = 0.25
    forget_after: float = 10.0
    latency: float = 0.05
    min_confidence: float = 0.3
    max_residual: float = 0.30
    require_arms: bool = True
    outlier_error: float = 0.15
    calibration_frames: int = 30
    calibration_uncertainty: float = 0.05
    calibration_history: int = 300
    pelvis_error: float = math.inf

    def validate(self, prefix: str = "live_poses") -> None:
        for name in ("timeout", "forget_after", "max_residual", "outlier_error"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
                raise ValueError(f"{prefix}.{name} must be a finite number > 0, got {value!r}")
        if not (math.isfinite(self.latency) and self.latency >= 0.0):
            raise ValueError(f"{prefix}.latency must be >= 0, got {self.latency!r}")
        if not (isinstance(self.pelvis_error, int | float) and self.pelvis_error >= 0.0):
            raise ValueError(f"{prefix}.pelvis_error must be a number >= 0 (inf: not "
                             f"stated), got {self.pelvis_error!r}")
        if not 0.0 <= self.min_confidence <= 1.0:
            raise ValueError(
                f"{prefix}.min_confidence must be in [0, 1], got {self.min_confidence!r}"
            )
        if self.forget_after < self.timeout:
            raise ValueError(f"{prefix}.forget_after must be >= timeout")
        self.calibration().validate(prefix)

    def calibration(self) -> BodyCalibration:
        """An empty calibration with these settings."""
        return BodyCalibration(
            min_frames=self.calibration_frames,
            max_uncertainty=self.calibration_uncertainty,
            max_frames=self.calibration_history,
        )


@dataclass
class LiveInputConfig:
    """The live skeleton input of a cell: the UDP receiver and the pose source."""

    receiver: ReceiverConfig = field(default_factory=ReceiverConfig)
    poses: LivePoseConfig = field(default_factory=LivePoseConfig)

    def validate(self, prefix: str = "skeleton") -> None:
        self.receiver.validate(f"{prefix}.receiver")
        self.poses.validate(f"{prefix}.poses")


@dataclass(frozen=True)
class _Body:
    configuration: np.ndarray
    time: float  # measurement time, diagram clock
    residual: float
    margin: float = 0.0  # m: the fit's largest keypoint error plus the calibration's uncertainty
    calibration: BodyCalibration | None = None
    body: CalibratedBody | None = None  # None: the fallback body
    model: HumanModel | None = None  # the model fitted (the calibrated body's)
    # (time, x, y, error) of the tracked pelvis within VELOCITY_HISTORY, oldest first
    track: tuple = ()


VELOCITY_HISTORY = 0.3
"""s of tracked pelvis positions kept per body for its velocity: the best window for a 5 cm
pelvis error at 12 m/s^2 is 0.13 s (:func:`~hrc_drake.human.base_motion.best_window`)."""


def _base_velocity(track: tuple, acceleration_limit: float):
    """(velocity (2,), error bound) of a body's track, (zeros, inf) if unknown."""
    if len(track) < 2:
        return np.zeros(2), math.inf
    samples = np.array(track)
    return estimate_base_velocity(samples[:, 0], samples[:, 1:3], samples[:, 3],
                                  acceleration_limit)


@dataclass(frozen=True)
class _Tracks:
    """Everything the source remembers; replaced (never mutated) at each update."""

    bodies: dict = field(default_factory=dict)  # body id -> _Body
    unplaced: dict = field(default_factory=dict)  # body id -> diagram time last seen unfitted
    alive: float = -math.inf  # diagram time the newest frame was received
    fit_rejected: int = 0
    faulted: bool = False

    def __deepcopy__(self, memo):
        """Never mutated: Drake clones abstract state by deep copy, and a copy may share it."""
        return self


def _check_arms_seen(keypoints: dict) -> None:
    for side in ("left", "right"):
        distal = any(f"{part}_{side}" in keypoints for part in ("wrist", "hand", "handtip"))
        if f"elbow_{side}" not in keypoints or not distal:
            raise FitError(f"the {side} arm is not seen (needs its elbow and wrist or hand)")


class LiveHumanPoseSource(LeafSystem):
    """Every ``period``: poll the receiver, fit each body's newest frame, output the poses.

    ``receiver`` is anything with ``poll() -> list[SkeletonFrame]`` (the UDP
    :class:`~hrc_drake.tracking.udp.SkeletonReceiver`, or a test double) and
    optionally ``rejected`` (frames it refused). Each body keeps its last
    fitted configuration (warm-starting its next fit); several bodies give
    several humans.

    Clocks: the sender's time stamps are never used. A frame's measurement
    time on the diagram clock is ``t - (clock() - frame.received) - latency``,
    with ``t`` the update's context time and ``clock`` the receiver's
    (monotonic, this PC) clock: its receive time mapped onto the diagram clock
    (exact when the diagram runs at wall-clock rate, as the runner does)
    minus the configured tracker latency.

    Fail safe: ``measured_configurations`` is invalid before the first frame, when no
    frame (heartbeats included) was received within ``timeout``, while a
    body seen within ``timeout`` has never been fitted (its frames fail the
    fit: a person is there but cannot be placed), and after any exception. A
    frame whose fit fails or exceeds ``max_residual`` is counted and not
    used; a known body then stays where it was last fitted, ageing. Each body
    is calibrated from its own frames (``LivePoseConfig.calibration_frames``)
    and fitted with its calibrated model; ``measured_configurations`` carries its body
    dimensions and its margin (the fit's largest keypoint error plus the
    calibration's uncertainty), by which the predictor grows its limbs.
    Each body's horizontal base velocity is estimated from its tracked pelvis keypoint
    (the base lies on the pelvis's vertical axis) over the last ``VELOCITY_HISTORY``:
    the best backward difference
    (:func:`~hrc_drake.human.base_motion.estimate_base_velocity`), with the tracker's
    ``LivePoseConfig.pelvis_error`` as the position error and ``acceleration_limit``
    (m/s^2) bounding how far the velocity moves within a window. With no stated
    ``pelvis_error`` (inf, the default), no pelvis in the frame, or a frame not used,
    there is no new sample; fewer than two give no velocity (error inf: unknown).

    ``background=True`` (the runner's choice) moves the polling and the fits off the
    control step: a worker thread waits for frames on the receiver and fits them, both
    between control steps (``hrc_drake.realtime.STEP_GATE``), and publishes the new tracks into a
    slot that never blocks; the periodic update only takes the newest tracks and forms
    the poses (the timeout check included) at its own time. The worker maps receive times
    onto the diagram clock through the newest update's (diagram time, ``clock()``) pair,
    which is exact when the diagram runs at wall-clock rate, as the mapping above; a
    worker that stalls or dies stops publishing, its last frame ages and the timeout
    makes the poses invalid. :meth:`close` stops it.

    Outputs: ``rejected_frames`` is the receiver's rejected count plus the
    fits rejected here; ``fit_residual`` the worst residual (m) of the
    tracked bodies' current fits.

    .. pydrake_system::

        name: LiveHumanPoseSource
        output_ports:
        - measured_configurations
        - rejected_frames
        - fit_residual
    """

    def __init__(
        self,
        receiver,
        model,
        period: float,
        config: LivePoseConfig | None = None,
        clock: Callable[[], float] = time.monotonic,
        background: bool = False,
        acceleration_limit: float = PELVIS_ACCELERATION_MAX,
    ):
        super().__init__()
        if not (math.isfinite(period) and period > 0.0):
            raise ValueError(f"period must be > 0, got {period!r}")
        if not (math.isfinite(acceleration_limit)
                and acceleration_limit >= PELVIS_ACCELERATION_MAX):
            raise ValueError(f"acceleration_limit must be >= {PELVIS_ACCELERATION_MAX} m/s^2 "
                             f"(beyond-the-paper.md item 6), got {acceleration_limit!r}")
        self._acceleration_limit = float(acceleration_limit)
        self._config = config if config is not None else LivePoseConfig()
        self._config.validate()
        self.receiver = receiver
        self._model = model
        self._clock = clock
        self._period = float(period)
        self._tracks = self.DeclareAbstractState(AbstractValue.Make(_Tracks()))
        self._poses = self.DeclareAbstractState(AbstractValue.Make(HumanConfigurations.invalid()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)
        self.DeclareStateOutputPort("measured_configurations", self._poses)
        self.DeclareVectorOutputPort(
            "rejected_frames", BasicVector(1), self._calc_rejected, {self.all_state_ticket()}
        )
        self.DeclareVectorOutputPort(
            "fit_residual", BasicVector(1), self._calc_residual, {self.all_state_ticket()}
        )
        self._worker = None
        if background:
            self._anchor = LatestSlot()  # (diagram time, clock()) of the newest update
            self._published = LatestSlot()  # the worker's newest tracks
            self._closed = threading.Event()
            #: s per worker pass that received frames (poll and fits), for the summary:
            #: wall time and this thread's CPU time
            self.compute_times = array("d")
            self.cpu_times = array("d")
            self._worker = threading.Thread(target=self._work, name="live_poses", daemon=True)
            self._worker.start()

    def close(self) -> None:
        """Stop the background worker (if any); the receiver is the caller's to close."""
        if self._worker is not None:
            self._closed.set()
            self._worker.join(timeout=1.0)

    def _wait_for_frames(self) -> None:
        """Until the receiver has a datagram, or one period passed (for the ageing), but
        not into a control step: a datagram arriving in a step is read after it (the
        kernel's receive time stamps it), and the call itself waits out a running step
        (``STEP_GATE``), so the step does not lose the interpreter lock to this wake-up."""
        try:
            select.select([self.receiver], [], [], min(self._period, STEP_GATE.quiet_time()))
        except (TypeError, ValueError, OSError):  # no fileno: a test double, or closed
            time.sleep(self._period)

    def _work(self) -> None:
        STEP_GATE.hold_off_steps()
        tracks = _Tracks()
        while not self._closed.is_set():
            self._wait_for_frames()
            anchor = self._anchor.get()
            if anchor is None:
                continue  # no update yet: no diagram time to map onto
            STEP_GATE.wait_idle()
            begin, begin_cpu = time.perf_counter(), time.thread_time()
            now = anchor[0] + (self._clock() - anchor[1])
            frames = ()
            try:
                frames = self.receiver.poll()
                tracks = self.step(tracks, frames, now)
            except Exception:  # noqa: BLE001 - the update turns a fault into invalid poses
                tracks = _Tracks(tracks.bodies, tracks.unplaced, tracks.alive,
                                 tracks.fit_rejected, True)
            self._published.put(tracks)
            if frames:
                self.compute_times.append(time.perf_counter() - begin)
                self.cpu_times.append(time.thread_time() - begin_cpu)

    def step(self, tracks: _Tracks, frames, now: float) -> _Tracks:
        """The tracks after the frames polled at diagram time ``now`` (a new object)."""
        config = self._config
        wall = self._clock()
        bodies = dict(tracks.bodies)
        unplaced = dict(tracks.unplaced)
        alive = tracks.alive
        rejected = tracks.fit_rejected
        newest = {}
        for frame in frames:
            delay = wall - frame.received
            received = now - (max(delay, 0.0) if math.isfinite(delay) else 0.0)
            alive = max(alive, received)
            if frame.body != HEARTBEAT_BODY:
                newest[frame.body] = (frame, received)
        for body, (frame, received) in newest.items():
            previous = bodies.get(body)
            try:
                keypoints = frame.keypoints(config.min_confidence)
                calibration, calibrated, model = self._calibrate(body, previous, keypoints)
                if config.require_arms:
                    _check_arms_seen(keypoints)
                fit = fit_keypoints(
                    model,
                    keypoints,
                    None if previous is None else previous.configuration,
                    config.outlier_error,
                )
                if fit.residual > config.max_residual:
                    raise FitError(f"residual {fit.residual:.3f} m > {config.max_residual} m")
            except FitError as error:
                rejected += 1
                if rejected <= 10 or rejected % 100 == 0:
                    LOG.warning("body %d: frame not used (%d so far): %s", body, rejected, error)
                if previous is None:
                    unplaced[body] = received
                else:
                    bodies[body] = replace(previous, calibration=calibration, body=calibrated,
                                           model=model)
                continue
            configuration = fit.configuration
            configuration.setflags(write=False)
            uncertainty = 0.0 if calibrated is None else calibrated.uncertainty
            measured = received - config.latency
            track = () if previous is None else previous.track
            if "pelvis" in keypoints and math.isfinite(config.pelvis_error):
                pelvis = keypoints["pelvis"]
                sample = (measured, float(pelvis[0]), float(pelvis[1]), config.pelvis_error)
                track = tuple(old for old in track
                              if measured - VELOCITY_HISTORY <= old[0] < measured) + (sample,)
            bodies[body] = _Body(configuration, measured, fit.residual,
                                 fit.max_error + uncertainty, calibration, calibrated, model,
                                 track)
            unplaced.pop(body, None)
        bodies = {
            body: state
            for body, state in bodies.items()
            if now - state.time <= config.forget_after + config.latency
        }
        unplaced = {body: t for body, t in unplaced.items() if now - t <= config.timeout}
        return _Tracks(bodies, unplaced, alive, rejected, False)

    def warm_up(self, frames) -> HumanConfigurations:
        """The poses of one body seen in ``frames`` (keypoint dicts, name -> world position,
        in order: the first fitted cold, the next warm-started) through the same code as
        received frames, with no state changed: it compiles (or loads) the fit's kernels
        before a real-time run."""
        tracks = _Tracks()
        for keypoints in frames:
            names = tuple(keypoints)
            frame = SkeletonFrame(0.0, 0, names, np.array([keypoints[n] for n in names]),
                                  np.ones(len(names)), self._clock())
            tracks = self.step(tracks, [frame], 0.0)
        return self.poses(tracks, 0.0)

    def _calibrate(self, body: int, previous: _Body | None, keypoints: dict):
        """The body's calibration with this frame, its calibrated body (or None) and the
        model to fit it with; the first sight and each new calibration are logged."""
        config = self._config
        if previous is None or previous.calibration is None:
            LOG.info("body %d: fitted with the fallback body until calibrated", body)
            calibration, calibrated, model = config.calibration(), None, self._model
        else:
            calibration, calibrated, model = (
                previous.calibration, previous.body, previous.model or self._model
            )
        seen = calibration.frames_added
        calibration = calibration.add(keypoints)
        # Counted over every frame measured: the history's length stops at its cap, and a
        # schedule by it then re-estimated at every frame once a body had been seen for
        # calibration_history frames (2.1 ms of CPU each, p50: most of the tracker's time).
        count, every = calibration.frames_added, config.calibration_frames
        if calibrated is None:  # tried until it converges, a few times a window
            every = max(1, every // CALIBRATION_TRIES)
        due = count > seen and count >= config.calibration_frames and (
            count - config.calibration_frames) % every == 0  # a frame not measured adds nothing
        estimate = calibration.estimate() if due else None
        changed = calibrated is None or (
            estimate is not None and estimate.dimensions != calibrated.dimensions
        )
        if estimate is not None and changed:
            d = estimate.dimensions
            LOG.info(
                "body %d: calibrated from %d frames: shoulders %.3f m high, %.3f m apart, "
                "upper arm %.3f m, forearm %.3f m, uncertainty %.3f m",
                body, estimate.frames, d.shoulder_height, d.shoulder_width,
                d.upper_arm_length, d.forearm_length, estimate.uncertainty,
            )
            calibrated = estimate
            model = HumanModel(
                d, self._model.limits, keypoint_positions=estimate.keypoint_positions
            )
        return calibration, calibrated, model

    def poses(self, tracks: _Tracks, now: float) -> HumanConfigurations:
        """The poses to output from ``tracks`` at diagram time ``now`` (fail safe)."""
        if tracks.faulted or now - tracks.alive > self._config.timeout or tracks.unplaced:
            return HumanConfigurations.invalid()
        ids = tuple(sorted(tracks.bodies))
        if not ids:
            return HumanConfigurations()
        velocities = [_base_velocity(tracks.bodies[i].track, self._acceleration_limit)
                      if tracks.bodies[i].track and tracks.bodies[i].track[-1][0]
                      == tracks.bodies[i].time else (np.zeros(2), math.inf) for i in ids]
        return HumanConfigurations(
            configurations=np.array([tracks.bodies[i].configuration for i in ids]),
            times=np.array([tracks.bodies[i].time for i in ids]),
            ids=ids,
            valid=True,
            bodies=tuple(
                None if tracks.bodies[i].body is None else tracks.bodies[i].body.dimensions
                for i in ids
            ),
            margins=np.array([tracks.bodies[i].margin for i in ids]),
            base_velocities=np.array([velocity for velocity, _ in velocities]),
            base_velocity_errors=np.array([error for _, error in velocities]),
        )

    def _update(self, context, state):
        tracks = context.get_abstract_state(int(self._tracks)).get_value()
        now = context.get_time()
        try:
            if self._worker is not None:
                self._anchor.put((now, self._clock()))
                tracks = self._published.get() or tracks
            else:
                tracks = self.step(tracks, self.receiver.poll(), now)
            poses = self.poses(tracks, now)
        except Exception:  # noqa: BLE001 - a failing receiver or fit must stop the robot
            tracks = _Tracks(
                tracks.bodies, tracks.unplaced, tracks.alive, tracks.fit_rejected, True
            )
            poses = HumanConfigurations.invalid()
        state.get_mutable_abstract_state(int(self._tracks)).set_value(tracks)
        state.get_mutable_abstract_state(int(self._poses)).set_value(poses)

    def _calc_rejected(self, context, output):
        tracks = context.get_abstract_state(int(self._tracks)).get_value()
        received = getattr(self.receiver, "rejected", 0)
        output.SetFromVector([float(received + tracks.fit_rejected)])

    def _calc_residual(self, context, output):
        tracks = context.get_abstract_state(int(self._tracks)).get_value()
        residuals = [body.residual for body in tracks.bodies.values()]
        output.SetFromVector([max(residuals, default=0.0)])


def make_live_pose_source(config: LiveInputConfig, model, period: float,
                          background: bool = False,
                          acceleration_limit: float = PELVIS_ACCELERATION_MAX
                          ) -> LiveHumanPoseSource:
    """A LiveHumanPoseSource on a new UDP receiver; close it with ``source.close()`` then
    ``source.receiver.close()``. ``acceleration_limit``: the predictor's (its velocity
    error bound holds only for a limit at least the predictor's)."""
    config.validate()
    receiver = SkeletonReceiver.from_config(config.receiver)
    try:
        return LiveHumanPoseSource(receiver, model, period, config.poses, clock=receiver.clock,
                                   background=background,
                                   acceleration_limit=acceleration_limit)
    except Exception:
        receiver.close()
        raise
