"""A campaign spec: the base scenario, the laws, how many draws, the seed and the distributions.

``load_campaign(path)`` reads it with ``pydrake.common.yaml.yaml_load_typed`` into
``CampaignSpec`` (unknown keys are an error) and validates it: a bad value raises ValueError
naming the field. Every range is ``[low, high]``, drawn uniformly. Rates are fractions of the
base scenario's human rate limits (``human.limits``), so "within the model's limits" follows
the model the cell is configured with; ``beyond_limits`` is the fraction of draws that move
faster than those limits, up to a factor drawn from ``beyond_factor``. The case-study cell's
spec is ``models/campaigns/case_study.yaml``; its comments document every field.
"""

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from hrc_drake.paths import model_file
from hrc_drake.safety.config import LAWS


def _finite(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and bool(
        np.isfinite(value))


def _check_range(value, prefix: str, low: float = -np.inf, high: float = np.inf,
                 integer: bool = False) -> None:
    kind = int if integer else (int, float)
    if (len(value) != 2 or not all(isinstance(v, kind) and _finite(v) for v in value)
            or value[0] > value[1]):
        raise ValueError(f"{prefix} must be [low, high] with low <= high, got {value!r}")
    if value[0] < low or value[1] > high:
        raise ValueError(f"{prefix} must lie within [{low}, {high}], got {value!r}")


@dataclass
class Region:
    """A rectangle of the floor (m, world frame)."""

    x: list[float] = field(default_factory=lambda: [0.0, 0.0])
    y: list[float] = field(default_factory=lambda: [0.0, 0.0])

    def validate(self, prefix: str) -> None:
        _check_range(self.x, f"{prefix}.x")
        _check_range(self.y, f"{prefix}.y")


@dataclass
class WorkerDraws:
    """The scripted workers: how many, where they appear, where they go, how they move.

    A worker stands at ``start`` for ``start_delay`` s, then per goal turns on the spot to
    face it, walks straight to it, turns to a random heading and does ``arm_motions`` moves
    of torso and arms to random configurations within the joint limits (15)-(16), holding
    each for ``hold`` s, returns the arms to their sides and walks on. ``walking_speed``,
    ``turn_rate`` and ``arm_rate`` are fractions of ``v_max``, ``omega_max`` and the torso
    and arm rate limits of the base scenario's human model.
    """

    count: list[int] = field(default_factory=lambda: [1, 3])
    start: Region = field(default_factory=Region)
    goals: Region = field(default_factory=Region)
    goals_per_worker: list[int] = field(default_factory=lambda: [1, 3])
    start_delay: list[float] = field(default_factory=lambda: [0.0, 4.0])
    walking_speed: list[float] = field(default_factory=lambda: [0.3, 1.0])
    turn_rate: list[float] = field(default_factory=lambda: [0.3, 1.0])
    arm_rate: list[float] = field(default_factory=lambda: [0.2, 1.0])
    arm_motions: list[int] = field(default_factory=lambda: [1, 4])
    hold: list[float] = field(default_factory=lambda: [0.0, 1.5])

    def validate(self, prefix: str) -> None:
        _check_range(self.count, f"{prefix}.count", 1, 3, integer=True)
        self.start.validate(f"{prefix}.start")
        self.goals.validate(f"{prefix}.goals")
        _check_range(self.goals_per_worker, f"{prefix}.goals_per_worker", 1, integer=True)
        _check_range(self.start_delay, f"{prefix}.start_delay", 0.0)
        for name in ("walking_speed", "turn_rate", "arm_rate"):
            _check_range(getattr(self, name), f"{prefix}.{name}", 1e-3, 1.0)
        _check_range(self.arm_motions, f"{prefix}.arm_motions", 0, integer=True)
        _check_range(self.hold, f"{prefix}.hold", 0.0)


@dataclass
class ClipDraws:
    """Recorded clips in place of scripted workers: each worker is a clip with
    ``probability``, one of ``files`` (below ``models/`` or absolute) at a random position of
    ``WorkerDraws.start`` and heading, starting at a time in ``start_time`` and played
    ``time_scale`` times as fast as recorded. A clip is not held to the model's limits, so
    its draws are reported as a group of their own."""

    files: list[str] = field(default_factory=list)
    probability: float = 0.0
    start_time: list[float] = field(default_factory=lambda: [0.0, 10.0])
    time_scale: list[float] = field(default_factory=lambda: [0.5, 1.0])

    def validate(self, prefix: str) -> None:
        if not _finite(self.probability) or not 0.0 <= self.probability <= 1.0:
            raise ValueError(f"{prefix}.probability must be in [0, 1], got {self.probability!r}")
        if self.probability > 0.0 and not self.files:
            raise ValueError(f"{prefix}.files must name at least one clip when probability > 0")
        for i, name in enumerate(self.files):
            path = Path(name)
            try:
                path if path.is_absolute() else model_file(name)
            except FileNotFoundError as error:
                raise ValueError(f"{prefix}.files[{i}]: {error}") from error
        _check_range(self.start_time, f"{prefix}.start_time", 0.0)
        _check_range(self.time_scale, f"{prefix}.time_scale", 1e-3)


@dataclass
class SensorDraws:
    """The body tracker of each draw: ``rate`` (Hz), ``latency`` (s) and, with
    ``dropout_probability`` per draw, ``dropouts`` windows of ``dropout_duration`` s with no
    delivery, starting anywhere in the run."""

    rate: list[float] = field(default_factory=lambda: [15.0, 30.0])
    latency: list[float] = field(default_factory=lambda: [0.02, 0.1])
    dropout_probability: float = 0.0
    dropouts: list[int] = field(default_factory=lambda: [1, 3])
    dropout_duration: list[float] = field(default_factory=lambda: [0.05, 0.5])

    def validate(self, prefix: str) -> None:
        _check_range(self.rate, f"{prefix}.rate", 1e-3)
        _check_range(self.latency, f"{prefix}.latency", 0.0)
        if not _finite(self.dropout_probability) or not 0.0 <= self.dropout_probability <= 1.0:
            raise ValueError(f"{prefix}.dropout_probability must be in [0, 1], "
                             f"got {self.dropout_probability!r}")
        _check_range(self.dropouts, f"{prefix}.dropouts", 1, integer=True)
        _check_range(self.dropout_duration, f"{prefix}.dropout_duration", 1e-3)


@dataclass
class CampaignSpec:
    """A campaign (module docstring). ``duration``: simulated seconds of every draw.
    ``base_scenario``: below ``models/`` or a path; its cell, path, safety and human model are
    kept, its workers and sensor replaced by the draws. ``beyond_limits``: the fraction of
    draws whose scripted workers move faster than the model's limits (every move at 1 to
    ``factor`` times its limit, the draw's factor drawn in ``beyond_factor``) and whose clips
    play faster by that factor; reported apart."""

    name: str = "campaign"
    base_scenario: str = "scenarios/case_study.yaml"
    laws: list[str] = field(default_factory=lambda: ["occupancy", "ssm"])
    draws: int = 100
    seed: int = 0
    duration: float = 20.0
    workers: WorkerDraws = field(default_factory=WorkerDraws)
    clips: ClipDraws = field(default_factory=ClipDraws)
    sensor: SensorDraws = field(default_factory=SensorDraws)
    beyond_limits: float = 0.0
    beyond_factor: list[float] = field(default_factory=lambda: [1.2, 2.0])
    worst: int = 3

    def validate(self, prefix: str = "campaign") -> None:
        if not self.name or not self.name.replace("-", "_").isidentifier():
            raise ValueError(f"{prefix}.name must be a simple name, got {self.name!r}")
        try:
            self.base_scenario_path()
        except FileNotFoundError as error:
            raise ValueError(f"{prefix}.base_scenario: {error}") from error
        unknown = [law for law in self.laws if law not in LAWS]
        if not self.laws or unknown or len(set(self.laws)) != len(self.laws):
            raise ValueError(f"{prefix}.laws must be distinct laws of {LAWS}, got {self.laws!r}")
        if not isinstance(self.draws, int) or self.draws < 1:
            raise ValueError(f"{prefix}.draws must be an integer >= 1, got {self.draws!r}")
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"{prefix}.seed must be an integer >= 0, got {self.seed!r}")
        if not _finite(self.duration) or self.duration <= 0.0:
            raise ValueError(f"{prefix}.duration must be > 0 (s), got {self.duration!r}")
        self.workers.validate(f"{prefix}.workers")
        self.clips.validate(f"{prefix}.clips")
        self.sensor.validate(f"{prefix}.sensor")
        if not _finite(self.beyond_limits) or not 0.0 <= self.beyond_limits <= 1.0:
            raise ValueError(f"{prefix}.beyond_limits must be a fraction in [0, 1], "
                             f"got {self.beyond_limits!r}")
        _check_range(self.beyond_factor, f"{prefix}.beyond_factor", 1.0)
        if not isinstance(self.worst, int) or self.worst < 0:
            raise ValueError(f"{prefix}.worst must be an integer >= 0, got {self.worst!r}")

    def base_scenario_path(self) -> Path:
        path = Path(self.base_scenario)
        return path if path.is_absolute() else model_file(self.base_scenario)


def load_campaign(filename: str | Path) -> CampaignSpec:
    """Load and validate a campaign spec file."""
    filename = Path(filename)
    if not filename.is_file():
        raise FileNotFoundError(f"no campaign spec {filename}")
    spec = yaml_load_typed(schema=CampaignSpec, filename=str(filename))
    spec.validate()
    return spec


def campaign_text(spec: CampaignSpec) -> str:
    """The spec as YAML (every field written), to keep with the results it produced."""
    return yaml_dump_typed(spec, schema=CampaignSpec)


def campaign_from_text(text: str) -> CampaignSpec:
    spec = yaml_load_typed(schema=CampaignSpec, data=text)
    spec.validate()
    return spec
