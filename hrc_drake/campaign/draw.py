"""Drawing a campaign's scenarios: each one from (seed, draw index) alone.

``draw_scenario(spec, base, index)`` seeds a numpy Generator with ``[seed, index]``, so a
draw does not depend on the draws before it, on the order tasks run in or on the machine:
a rerun and a saved worst draw replay identically. A draw replaces the base scenario's
workers and sensor and keeps everything else (cell, path, safety, braking, human model).

A scripted worker is written as the scenario's own waypoints (``HumanScript``): a turn on
the spot, a straight walk, moves of torso and arms at constant rates, holds. Linear between
waypoints, every rate is exactly the drawn fraction of the model's limit (durations are
rounded up, never down), and every arm move is checked within the coupled joint limits along
its whole segment (they are not convex), so the scenario's validation accepts it, and its
true body is an admissible motion of the model. In a beyond-limits draw every walk, turn
and arm move runs at a fraction of its limit drawn in [1, factor] instead (the draw's factor
from ``beyond_factor``; joint limits still hold), and the script is marked
``beyond_limits``.

A recorded clip is what a person did, not held to the model's limits (its fit to the real
CMU clips even jumps between frames), so draws with a clip are a group of their own
(``Draw.group``): ``within`` (scripted workers within the limits), ``clips`` (at least one
clip, at a drawn time scale) and ``beyond`` (beyond the limits, clips played faster by the
same factor).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.common.yaml import yaml_dump_typed

from hrc_drake.campaign.spec import CampaignSpec
from hrc_drake.human.limits import RHO_LIMITS_DEG
from hrc_drake.human.model import HumanModel
from hrc_drake.scenario import (
    HumanScript,
    HumanWaypoint,
    Scenario,
    SensorConfig,
    SensorDropout,
)
from hrc_drake.tracking.clip import ClipConfig

REST_DEG = np.array([0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0])
"""Torso upright and both arms hanging (rho, then a1..a4 right and left; degrees)."""
POSITION_DIGITS, ANGLE_DIGITS, TIME_DIGITS = 4, 3, 3
"""Drawn values are rounded (0.1 mm, 0.001 deg, 1 ms) so the YAML reads well and replays
exactly; durations are computed from the rounded values and rounded up."""
MIN_WALK = 0.1
"""Goals nearer than this (m) are not walked to: a short walk's rounding would turn the
heading away from the direction of travel."""
SEGMENT_CHECKS = 17
"""Points at which an arm move is checked within the joint limits (more than the
scenario's own check, so whatever it checks passes)."""
TARGET_TRIES = 20


@dataclass
class Draw:
    """One drawn scenario and what was drawn (the report's columns)."""

    index: int
    scenario: Scenario
    beyond_limits: bool
    factor: float
    scripted: int
    clips: int
    dropouts: int
    info: dict = field(default_factory=dict)

    @property
    def group(self) -> str:
        """``beyond``, ``clips`` or ``within`` (module docstring)."""
        return "beyond" if self.beyond_limits else "clips" if self.clips else "within"

    def scenario_for(self, law: str) -> Scenario:
        scenario = copy.deepcopy(self.scenario)
        scenario.safety.law = law
        scenario.name = f"{self.scenario.name}_{law}"
        return scenario

    def yaml_for(self, law: str) -> str:
        """The scenario under ``law`` as YAML: what a task runs and a worst draw saves."""
        return yaml_dump_typed(self.scenario_for(law), schema=Scenario)


def generator(seed: int, index: int) -> np.random.Generator:
    """The draw's own Generator: a function of (seed, index) alone."""
    return np.random.default_rng([seed, index])


def draw_scenario(spec: CampaignSpec, base: Scenario, index: int) -> Draw:
    """Draw number ``index`` of ``spec`` on the cell of ``base`` (module docstring)."""
    rng = generator(spec.seed, index)
    beyond = bool(rng.random() < spec.beyond_limits)
    factor = float(rng.uniform(*spec.beyond_factor)) if beyond else 1.0
    scenario = copy.deepcopy(base)
    scenario.name = f"{spec.name}_draw{index:04d}"
    scenario.duration = spec.duration
    scenario.output_dir = ""
    scenario.irc5.enabled = False
    scenario.sensor = _draw_sensor(rng, spec)
    model = scenario.human_model()
    count = int(rng.integers(spec.workers.count[0], spec.workers.count[1] + 1))
    humans, clips = [], 0
    for k in range(count):
        if rng.random() < spec.clips.probability:
            humans.append(_draw_clip(rng, spec, factor, f"clip{k}"))
            clips += 1
        else:
            humans.append(_draw_script(rng, spec, model, factor, f"worker{k}"))
    scenario.humans = humans
    return Draw(index, scenario, beyond, round(factor, 3), count - clips, clips,
                len(scenario.sensor.dropouts))


def _uniform(rng, bounds) -> float:
    return float(rng.uniform(bounds[0], bounds[1]))


def _draw_sensor(rng, spec: CampaignSpec) -> SensorConfig:
    draws = spec.sensor
    sensor = SensorConfig(rate=round(_uniform(rng, draws.rate), 2),
                          latency=round(_uniform(rng, draws.latency), TIME_DIGITS))
    if rng.random() < draws.dropout_probability:
        count = int(rng.integers(draws.dropouts[0], draws.dropouts[1] + 1))
        for _ in range(count):
            sensor.dropouts.append(SensorDropout(
                start=round(_uniform(rng, (0.0, spec.duration)), TIME_DIGITS),
                duration=max(10.0 ** -TIME_DIGITS,
                             round(_uniform(rng, draws.dropout_duration), TIME_DIGITS))))
    return sensor


def _point(rng, region) -> np.ndarray:
    return np.round([_uniform(rng, region.x), _uniform(rng, region.y)], POSITION_DIGITS)


def _admissible_path(model: HumanModel, xy_theta, a_deg, b_deg) -> bool:
    """Every point of the straight move from torso-and-arms ``a`` to ``b`` (degrees) is
    within the joint limits."""
    for w in np.linspace(0.0, 1.0, SEGMENT_CHECKS):
        p = np.concatenate([xy_theta, np.radians((1.0 - w) * a_deg + w * b_deg)])
        if not model.is_admissible(p):
            return False
    return True


def _arm_target(rng, model: HumanModel, xy_theta, current_deg) -> np.ndarray:
    """Torso and arms at random within (15)-(16) (each angle uniform between its bounds
    given the ones it depends on), reachable from ``current`` and back to rest in straight
    moves; ``current`` itself if no such target turns up in ``TARGET_TRIES``."""
    for _ in range(TARGET_TRIES):
        target = [_uniform(rng, RHO_LIMITS_DEG)]
        limits = model.limits.arm
        for _arm in range(2):
            a1 = _uniform(rng, limits.alpha1)
            a2 = _uniform(rng, limits.alpha2_bounds_deg(a1))
            a3 = _uniform(rng, limits.alpha3_bounds_deg(a1, a2))
            a4 = _uniform(rng, limits.alpha4)
            target += [a1, a2, a3, a4]
        target = np.round(target, ANGLE_DIGITS)
        if (_admissible_path(model, xy_theta, current_deg, target)
                and _admissible_path(model, xy_theta, target, REST_DEG)):
            return target
    return current_deg


class _Script:
    """Waypoints of one worker as they are drawn (x, y in m, angles in degrees)."""

    def __init__(self, p_deg: np.ndarray, rates: np.ndarray):
        self.rates_deg = np.degrees(rates)  # per entry; x, y are handled as a walk
        self.v_max = float(rates[0])
        self.t = 0.0
        self.p = p_deg.copy()
        self.waypoints = [HumanWaypoint(time=0.0, p=self.p.tolist())]

    def _to(self, p: np.ndarray, duration: float) -> None:
        duration = math.ceil(duration * 10**TIME_DIGITS - 1e-6) / 10**TIME_DIGITS
        if duration <= 0.0:
            return
        self.t = round(self.t + duration, TIME_DIGITS)
        self.p = p.copy()
        self.waypoints.append(HumanWaypoint(time=self.t, p=self.p.tolist()))

    def hold(self, duration: float) -> None:
        self._to(self.p, duration)

    def move(self, target: np.ndarray, fraction: float) -> None:
        """Torso and arms (entries 3..11) to ``target`` at ``fraction`` of their rates: the
        slowest entry takes the longest, every other moves slower than its fraction."""
        p = self.p.copy()
        p[3:] = target
        change = np.abs(p[3:] - self.p[3:])
        self._to(p, float(np.max(change / (fraction * self.rates_deg[3:]))))

    def turn(self, heading_deg: float, fraction: float) -> None:
        p = self.p.copy()
        # the short way round
        p[2] = round(self.p[2] + (heading_deg - self.p[2] + 180.0) % 360.0 - 180.0, ANGLE_DIGITS)
        self._to(p, abs(p[2] - self.p[2]) / (fraction * self.rates_deg[2]))

    def walk(self, goal: np.ndarray, fraction: float, turn_fraction: float) -> None:
        step = goal - self.p[:2]
        distance = float(np.hypot(*step))
        if distance < MIN_WALK:
            return
        self.turn(math.degrees(math.atan2(step[1], step[0])), turn_fraction)
        p = self.p.copy()
        p[:2] = goal
        self._to(p, distance / (fraction * self.v_max))


def _draw_script(rng, spec: CampaignSpec, model: HumanModel, factor: float,
                 name: str) -> HumanScript:
    draws = spec.workers

    def fraction(bounds) -> float:
        """Of the rate limit: within ``bounds``, or beyond the limit, up to ``factor``."""
        return _uniform(rng, (1.0, factor) if factor > 1.0 else bounds)

    start = _point(rng, draws.start)
    heading = round(_uniform(rng, (-180.0, 180.0)), ANGLE_DIGITS)
    script = _Script(np.concatenate([start, [heading], REST_DEG]), model.limits.rates())
    script.hold(_uniform(rng, draws.start_delay))
    goals = int(rng.integers(draws.goals_per_worker[0], draws.goals_per_worker[1] + 1))
    for _ in range(goals):
        if script.t >= spec.duration:
            break
        script.walk(_point(rng, draws.goals), fraction(draws.walking_speed),
                    fraction(draws.turn_rate))
        script.turn(_uniform(rng, (-180.0, 180.0)), fraction(draws.turn_rate))
        xy_theta = np.array([*script.p[:2], math.radians(script.p[2])])
        for _ in range(int(rng.integers(draws.arm_motions[0], draws.arm_motions[1] + 1))):
            target = _arm_target(rng, model, xy_theta, script.p[3:])
            script.move(target, fraction(draws.arm_rate))
            script.hold(_uniform(rng, draws.hold))
        script.move(REST_DEG, fraction(draws.arm_rate))
    return HumanScript(name=name, waypoints=script.waypoints, beyond_limits=factor > 1.0)


def _draw_clip(rng, spec: CampaignSpec, factor: float, name: str) -> HumanScript:
    draws = spec.clips
    file = draws.files[int(rng.integers(len(draws.files)))]
    x, y = _point(rng, spec.workers.start)
    yaw = round(_uniform(rng, (-180.0, 180.0)), ANGLE_DIGITS)
    start_time = round(_uniform(rng, draws.start_time), TIME_DIGITS)
    scale = _uniform(rng, draws.time_scale) * factor
    clip = ClipConfig(file=file, place=[float(x), float(y), yaw], start_time=start_time,
                      time_scale=math.floor(scale * 1e4) / 1e4)
    return HumanScript(name=name, clip=clip, beyond_limits=factor > 1.0)
