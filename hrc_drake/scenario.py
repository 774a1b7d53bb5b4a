"""A scenario: everything a simulated (or deployed) run needs, in one YAML file.

``load_scenario(path)`` reads it with ``pydrake.common.yaml.yaml_load_typed``
into the ``Scenario`` dataclass (unknown keys are an error) and validates it:
a bad value raises ValueError naming the field, e.g.
``scenario.safety.stopping_time must be > 0``. The case study is
``models/scenarios/case_study.yaml``; its comments document every field.

Units are SI (m, s, rad) except where a field says ``_deg``, and the humans'
script: each waypoint's ``p`` is the model configuration
``[x, y, theta, rho, a1..a4 right, a1..a4 left]`` with x, y in metres and the
ten angles in degrees, for readability.
"""

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_load_typed

from hrc_drake.human.base_motion import MotionAwareConfig
from hrc_drake.human.limits import THETA, HumanLimits
from hrc_drake.human.model import BodyDimensions, HumanModel
from hrc_drake.human.occupancy import SweepSettings
from hrc_drake.human.polytope import Polytope
from hrc_drake.human.poses import CONFIGURATION_SIZE
from hrc_drake.irc5.client import Irc5ClientConfig
from hrc_drake.paths import model_file
from hrc_drake.robot.braking import BrakingConfig
from hrc_drake.robot.path import PathConfig
from hrc_drake.safety import SafetyConfig
from hrc_drake.systems.human_pose_source import PiecewiseLinearMotion
from hrc_drake.systems.live_pose_source import LiveInputConfig
from hrc_drake.tracking.clip import ClipConfig, ClipFit, fit_clip

DEFAULT_SCENARIO = "scenarios/case_study.yaml"
BASE_MODELS = ("unicycle", "omnidirectional", "paper")
ANGLE_ENTRIES = np.arange(2, CONFIGURATION_SIZE)
"""Entries of ``p`` given in degrees in the YAML (theta, rho and the arm angles)."""
HEADING_TOLERANCE_DEG = 2.0
"""How far a walking human's heading may be from its direction of travel (unicycle)."""


def _finite(value) -> bool:
    return isinstance(value, (int, float)) and bool(np.isfinite(value))


@dataclass
class RobotConfig:
    """The robot's link segments (a file below ``models/`` or a path)."""

    segments_file: str = "irb140/segments.yaml"

    def segments_path(self) -> Path:
        path = Path(self.segments_file)
        return path if path.is_absolute() else model_file(self.segments_file)

    def validate(self, prefix: str = "scenario.robot") -> None:
        try:
            self.segments_path()
        except FileNotFoundError as error:
            raise ValueError(f"{prefix}.segments_file: {error}") from error


@dataclass
class HumanModelConfig:
    """The human model of Sec. IV: body dimensions, rate limits, base motion model.

    ``base_model``: ``unicycle`` (the paper's model with the sound sector of the
    reading notes), ``omnidirectional`` (a disk: people also step sideways and
    back) or ``paper`` (the paper's sector, kept for comparison).
    ``motion_aware``: cap the base's walk by its measured velocity and an
    acceleration limit (:class:`~hrc_drake.human.base_motion.MotionAwareConfig`).
    ``sweep``: how finely the occupancy is computed
    (:class:`~hrc_drake.human.occupancy.SweepSettings`): tightness against time, every
    setting conservative, so a cell with CPU to spare may buy tighter polytopes here.
    """

    dimensions: BodyDimensions = field(default_factory=BodyDimensions)
    limits: HumanLimits = field(default_factory=HumanLimits)
    base_model: str = "unicycle"
    motion_aware: MotionAwareConfig = field(default_factory=MotionAwareConfig)
    sweep: SweepSettings = field(default_factory=SweepSettings)

    def validate(self, prefix: str = "scenario.human") -> None:
        self.dimensions.validate(f"{prefix}.dimensions")
        self.limits.validate(f"{prefix}.limits")
        self.motion_aware.validate(f"{prefix}.motion_aware")
        self.sweep.validate(f"{prefix}.sweep")
        if self.base_model not in BASE_MODELS:
            raise ValueError(
                f"{prefix}.base_model must be one of {BASE_MODELS}, got {self.base_model!r}"
            )


@dataclass
class SensorDropout:
    """A window of scenario time (s) in which the tracker delivers nothing: the last
    measurement is held and ages, as a body lost behind an occlusion."""

    start: float = 0.0
    duration: float = 0.0


@dataclass
class SensorConfig:
    """The body tracker: sample ``rate`` (Hz), ``latency`` (s, sample to delivery) and
    ``dropouts`` (windows with no delivery; none by default)."""

    rate: float = 30.0
    latency: float = 0.05
    dropouts: list[SensorDropout] = field(default_factory=list)

    def validate(self, prefix: str = "scenario.sensor") -> None:
        if not _finite(self.rate) or self.rate <= 0.0:
            raise ValueError(f"{prefix}.rate must be > 0 (Hz), got {self.rate!r}")
        if not _finite(self.latency) or self.latency < 0.0:
            raise ValueError(f"{prefix}.latency must be >= 0 (s), got {self.latency!r}")
        for i, dropout in enumerate(self.dropouts):
            if not _finite(dropout.start) or dropout.start < 0.0:
                raise ValueError(f"{prefix}.dropouts[{i}].start must be >= 0 (s), "
                                 f"got {dropout.start!r}")
            if not _finite(dropout.duration) or dropout.duration <= 0.0:
                raise ValueError(f"{prefix}.dropouts[{i}].duration must be > 0 (s), "
                                 f"got {dropout.duration!r}")

    def dropout_windows(self) -> tuple[tuple[float, float], ...]:
        """The dropouts as (start, end) pairs of scenario time (s)."""
        return tuple((d.start, d.start + d.duration) for d in self.dropouts)

    @property
    def period(self) -> float:
        return 1.0 / self.rate


@dataclass
class HumanWaypoint:
    """Where a scripted human is at ``time`` (s): ``p`` = x, y (m), then 10 angles (deg)."""

    time: float = 0.0
    p: list[float] = field(default_factory=list)

    def configuration(self) -> np.ndarray:
        """``p`` in SI units (angles in radians), (12,)."""
        p = np.asarray(self.p, dtype=float).copy()
        p[ANGLE_ENTRIES] = np.radians(p[ANGLE_ENTRIES])
        return p


@dataclass
class HumanScript:
    """One scripted human: a name and a timed list of waypoints, linear in between; or,
    instead of the waypoints, a recorded ``clip`` (``hrc_drake.tracking.clip``: the model
    fitted to a BVH, ASF/AMC or JSON-lines file placed in the cell).

    ``beyond_limits``: the script deliberately moves faster than the model's rate limits (a
    campaign's degradation draws, ``hrc_drake.campaign``): its rates are not checked; its
    joint limits and the unicycle's heading still are."""

    name: str = "worker"
    waypoints: list[HumanWaypoint] = field(default_factory=list)
    clip: ClipConfig | None = None
    beyond_limits: bool = False

    def motion(self) -> PiecewiseLinearMotion:
        if self.clip is not None:
            fitted = self.clip_fit()
            return PiecewiseLinearMotion(fitted.times / self.clip.time_scale
                                         + self.clip.start_time, fitted.configurations)
        return PiecewiseLinearMotion(
            [w.time for w in self.waypoints], [w.configuration() for w in self.waypoints]
        )

    def clip_fit(self) -> ClipFit:
        """The fitted clip (``validate`` fits it, for the scenario's body dimensions)."""
        fitted = getattr(self, "_clip_fit", None)
        if fitted is None:
            raise RuntimeError(f"human {self.name!r}: validate the scenario before its motion")
        return fitted

    def validate(self, model: HumanModel, base_model: str, prefix: str) -> None:
        """Shapes, times, joint limits and rate limits of the script.

        Between waypoints the motion is linear, so the rates are constant and
        are checked exactly; joint limits are checked at the waypoints and at
        points in between (the coupled limits (15c) are not convex). A clip is
        fitted (its frames within the joint limits by construction) and not
        held to the rate limits: it is a measurement of what a person did,
        which is what the comparison wants to see.
        """
        if not self.name or not self.name.isidentifier():
            raise ValueError(f"{prefix}.name must be a simple identifier, got {self.name!r}")
        if self.clip is not None:
            if self.waypoints:
                raise ValueError(f"{prefix}: give either waypoints or a clip, not both")
            self.clip.validate(f"{prefix}.clip")
            try:
                self._clip_fit = fit_clip(self.clip, model)
            except (ValueError, OSError) as error:
                raise ValueError(f"{prefix}.clip: {error}") from error
            return
        if not self.waypoints:
            raise ValueError(f"{prefix}.waypoints must list at least one waypoint")
        for i, waypoint in enumerate(self.waypoints):
            where = f"{prefix}.waypoints[{i}]"
            if len(waypoint.p) != CONFIGURATION_SIZE or not all(map(_finite, waypoint.p)):
                raise ValueError(
                    f"{where}.p must be {CONFIGURATION_SIZE} finite numbers, got {waypoint.p!r}"
                )
            if not _finite(waypoint.time):
                raise ValueError(f"{where}.time must be finite, got {waypoint.time!r}")
            if i and waypoint.time <= self.waypoints[i - 1].time:
                raise ValueError(f"{where}.time must be after the previous waypoint's")
        motion = self.motion()
        ends = zip(motion.times[:-1], motion.times[1:], strict=True)
        checks = [motion.times[:1]] + [np.linspace(start, end, 9) for start, end in ends]
        for t in np.concatenate(checks):
            if not model.is_admissible(motion(t)):
                raise ValueError(
                    f"{prefix}: at t = {t:.2f} s the configuration is outside the human "
                    "model's joint limits (15)-(16)"
                )
        limits = model.limits
        for i, rate in enumerate(motion.rates()):
            where = f"{prefix}.waypoints[{i}] -> [{i + 1}]"
            speed = float(np.hypot(rate[0], rate[1]))
            if speed > limits.v_max + 1e-9 and not self.beyond_limits:
                raise ValueError(
                    f"{where}: walking speed {speed:.2f} m/s exceeds human.limits.v_max = "
                    f"{limits.v_max}"
                )
            bounds = limits.rates()
            for j in range(THETA, CONFIGURATION_SIZE):
                if abs(rate[j]) > bounds[j] + 1e-9 and not self.beyond_limits:
                    raise ValueError(
                        f"{where}: rate of p[{j}] is {np.degrees(abs(rate[j])):.0f} deg/s, above "
                        f"the model's limit of {np.degrees(bounds[j]):.0f} deg/s"
                    )
            if base_model == "unicycle" and speed > 1e-9:
                travel = np.arctan2(rate[1], rate[0])
                for k in (i, i + 1):
                    heading = motion.configurations[k, THETA]
                    error = np.degrees(abs(np.angle(np.exp(1j * (heading - travel)))))
                    if error > HEADING_TOLERANCE_DEG:
                        raise ValueError(
                            f"{where}: the unicycle model walks forwards only, but the heading "
                            f"at waypoint {k} is {error:.1f} deg off the direction of travel; "
                            "turn on the spot first, or use base_model: omnidirectional"
                        )


@dataclass
class BoxObstacle:
    """A static box in the cell (a fence panel, a table): centre and size (m)."""

    name: str = ""
    center: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    size: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])

    def validate(self, prefix: str) -> None:
        if not self.name:
            raise ValueError(f"{prefix}.name must not be empty")
        for key in ("center", "size"):
            value = getattr(self, key)
            if len(value) != 3 or not all(map(_finite, value)):
                raise ValueError(f"{prefix}.{key} must be 3 finite numbers, got {value!r}")
        if min(self.size) <= 0.0:
            raise ValueError(f"{prefix}.size must be > 0 in every axis, got {self.size!r}")

    def polytope(self) -> Polytope:
        """The box as a cell polytope (8 vertices, 12 triangles, ``human = None``)."""
        signs = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1], indexing="ij")).reshape(3, -1).T
        vertices = np.asarray(self.center) + 0.5 * signs * np.asarray(self.size)
        faces = np.array(
            [
                [0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3],
            ]
        )  # fmt: skip
        return Polytope(self.name, vertices, faces, None)


@dataclass
class Irc5Config:
    """The link to the controller. Off in simulation unless a simulated IRC5 is running."""

    enabled: bool = False
    host: str = "127.0.0.1"
    port: int = 1025
    period: float = 0.02

    def validate(self, prefix: str = "scenario.irc5") -> None:
        if not isinstance(self.port, int) or not 0 < self.port < 65536:
            raise ValueError(f"{prefix}.port must be a TCP port (1-65535), got {self.port!r}")
        if not self.host:
            raise ValueError(f"{prefix}.host must not be empty")
        if not _finite(self.period) or self.period <= 0.0:
            raise ValueError(f"{prefix}.period must be > 0, got {self.period!r}")


@dataclass
class HardwareConfig:
    """The live parts of a cell; a scenario with this block is a deployment (``hrc-drake run``).

    ``skeleton``: the UDP receiver of the tracker's frames and how they become poses
    (``LiveInputConfig``); ``irc5``: the controller's address and the link's supervision
    (``Irc5ClientConfig``); ``irc5_period`` (s): how often the override is sent (the RAPID
    TRAP applies it every 50 ms). The scenario's scripted ``humans`` and its simulated
    ``irc5`` link are not used in a deployment. ``realtime_priority``: 1-99 runs the
    control loop's thread under the real-time scheduler (``SCHED_FIFO`` at this priority,
    ``hrc_drake.realtime.realtime_priority``; it needs ``CAP_SYS_NICE``), so other
    processes on the PC cannot delay a step; 0 (the default): the ordinary scheduler.
    """

    skeleton: LiveInputConfig = field(default_factory=LiveInputConfig)
    irc5: Irc5ClientConfig = field(default_factory=Irc5ClientConfig)
    irc5_period: float = 0.02
    realtime_priority: int = 0

    def validate(self, prefix: str = "scenario.hardware") -> None:
        self.skeleton.validate(f"{prefix}.skeleton")
        self.irc5.validate(f"{prefix}.irc5")
        if not _finite(self.irc5_period) or self.irc5_period <= 0.0:
            raise ValueError(f"{prefix}.irc5_period must be > 0 (s), got {self.irc5_period!r}")
        priority = self.realtime_priority
        if isinstance(priority, bool) or not isinstance(priority, int) or not 0 <= priority <= 99:
            raise ValueError(f"{prefix}.realtime_priority must be an integer in [0, 99] "
                             f"(0: the ordinary scheduler), got {priority!r}")


@dataclass
class Scenario:
    """A whole run; the fields are documented in ``models/scenarios/case_study.yaml``.

    ``control_period`` is the period of the speed scaling, the controller
    model and the trajectory source: 0.004 s (250 Hz), the rate of an IRC5's
    external interfaces (EGM). The predictor runs at the sensor period: the
    prediction cannot change between two measurements, and its horizon covers
    the period it is used for.

    ``based_on``: a scenario file (relative to this one, or absolute) whose values this
    file starts from; the keys given here replace them (nested blocks key by key, lists
    whole). ``hardware``: the live skeleton input and the IRC5 link of a real cell (a
    deployment file is a scenario plus this block, e.g.
    ``models/scenarios/deploy_loopback.yaml``); with it ``duration`` 0 runs until Ctrl-C.
    """

    based_on: str = ""
    name: str = "case_study"
    robot: RobotConfig = field(default_factory=RobotConfig)
    path: PathConfig = field(default_factory=PathConfig)
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    braking: BrakingConfig = field(default_factory=BrakingConfig)
    control_period: float = 0.004
    human: HumanModelConfig = field(default_factory=HumanModelConfig)
    sensor: SensorConfig = field(default_factory=SensorConfig)
    humans: list[HumanScript] = field(default_factory=list)
    static_obstacles: list[BoxObstacle] = field(default_factory=list)
    irc5: Irc5Config = field(default_factory=Irc5Config)
    hardware: HardwareConfig | None = None
    duration: float = 50.0
    output_dir: str = ""
    replay_rate: float = 5.0

    def validate(self, prefix: str = "scenario") -> None:
        if not self.name or not self.name.replace("-", "_").isidentifier():
            raise ValueError(f"{prefix}.name must be a simple name, got {self.name!r}")
        self.robot.validate(f"{prefix}.robot")
        self.path.validate(f"{prefix}.path")
        self.safety.validate(f"{prefix}.safety")
        self.braking.validate(f"{prefix}.braking")
        self.braking.check_within(self.safety.stopping_time, f"{prefix}.braking")
        if 0.0 < self.safety.slow_down_time <= self.braking.stop_time:
            raise ValueError(
                f"{prefix}.safety.slow_down_time ({self.safety.slow_down_time} s) must exceed "
                f"{prefix}.braking.stop_time ({self.braking.stop_time} s), or be 0 (off)")
        if not _finite(self.control_period) or self.control_period <= 0.0:
            raise ValueError(
                f"{prefix}.control_period must be > 0 (s), got {self.control_period!r}"
            )
        self.human.validate(f"{prefix}.human")
        self.sensor.validate(f"{prefix}.sensor")
        model = self.human_model()
        names = [script.name for script in self.humans]
        if len(set(names)) != len(names):
            raise ValueError(f"{prefix}.humans: names must be unique, got {names}")
        for i, script in enumerate(self.humans):
            script.validate(model, self.human.base_model, f"{prefix}.humans[{i}]")
        for i, obstacle in enumerate(self.static_obstacles):
            obstacle.validate(f"{prefix}.static_obstacles[{i}]")
        self.irc5.validate(f"{prefix}.irc5")
        if self.hardware is not None:
            self.hardware.validate(f"{prefix}.hardware")
            if not _finite(self.duration) or self.duration < 0.0:
                raise ValueError(f"{prefix}.duration must be >= 0 (s; 0 runs until Ctrl-C), "
                                 f"got {self.duration!r}")
        elif not _finite(self.duration) or self.duration <= 0.0:
            raise ValueError(f"{prefix}.duration must be > 0 (s), got {self.duration!r}")
        if not _finite(self.replay_rate) or self.replay_rate <= 0.0:
            raise ValueError(f"{prefix}.replay_rate must be > 0 (Hz), got {self.replay_rate!r}")

    def human_model(self) -> HumanModel:
        return HumanModel(self.human.dimensions, self.human.limits)

    def obstacle_polytopes(self) -> tuple:
        return tuple(obstacle.polytope() for obstacle in self.static_obstacles)

    def output_path(self) -> Path:
        """``output_dir``, or ``outputs/<name>`` below the working directory."""
        return Path(self.output_dir) if self.output_dir else Path("outputs") / self.name


def load_scenario(filename: str | Path | None = None) -> Scenario:
    """Load and validate a scenario file (default: the shipped case study), on top of the
    file it is ``based_on``, if any."""
    filename = Path(filename) if filename is not None else model_file(DEFAULT_SCENARIO)
    if not filename.is_file():
        raise FileNotFoundError(f"no scenario file {filename}")
    scenario = read_scenario(filename)
    scenario.validate()
    return scenario


def read_scenario(filename: Path, including: tuple = ()) -> Scenario:
    """The scenario of ``filename`` over its ``based_on`` chain, not validated."""
    own = yaml_load_typed(schema=Scenario, filename=str(filename))
    if not own.based_on:
        return own
    base = Path(own.based_on)
    base = base if base.is_absolute() else filename.parent / base
    chain = (*including, filename.resolve())
    if not base.is_file():
        raise FileNotFoundError(f"{filename}: based_on: no scenario file {base}")
    if base.resolve() in chain:
        raise ValueError(f"{filename}: based_on: {base} is already in the chain {chain}")
    return yaml_load_typed(schema=Scenario, filename=str(filename),
                           defaults=read_scenario(base, chain))
