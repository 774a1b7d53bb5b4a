"""Configuration of the speed scaling (loadable with ``yaml_load_typed``)."""

from dataclasses import dataclass, field

import numpy as np

from hrc_drake.safety.lp import SOLVERS
from hrc_drake.safety.ssm import SsmConfig
from hrc_drake.safety.zone import ZoneConfig

LAWS = ("occupancy", "ssm", "zone", "none")
"""The speed laws a scenario can select (``hrc_drake.systems.speed_laws``)."""

ROWS = ("plane", "paper")
SEMANTICS = ("stop_before_contact", "keep_out")


@dataclass
class SafetyConfig:
    """Parameters of the safety constraint, the LP and the hysteresis.

    ``stopping_time`` (Ts, s): the time the robot needs to stop from the commanded
    speed. ABB publishes no IRB 140 stopping data (facts.md); 0.5 s is conservative
    for a 6 kg arm near full speed and covers the default braking model of the
    controller (latency 0.1 s + ramp 0.3 s, `BrakingConfig.check_within`). With the
    paper's rows the human prediction's horizon covers it; with plane rows the
    certificate asks for rest by the last slice, so the slices cover the braking's own
    motion instead (`BrakingConfig.motion_time`, 0.412 s at 250 Hz; `station.stop_horizon`).
    ``margin`` (m): added to each segment's radius to give its clearance Delta.
    ``hysteresis_threshold`` (m, the paper's rows): after a stop (delta = 0) the robot may
    resume only when the minimum free distance exceeds this (paper Sec. V).
    ``restart_delay`` (s, plane rows): after a stop the robot may resume only when the
    restart is also certified had it begun this much later (`MotionCertifier.command`).
    0.1 s is at least one slice spacing (the horizon over K: 0.037 s with the defaults,
    0.074 s with 6 slices), so the restart's first moments meet no slice it was not
    checked against.
    Measured on the suite's ``beside_cell_arms`` (a worker's arms within reach of the
    resting robot), with 6 slices: 209 restarts in 30 s without a hysteresis, 165 with a
    0.05 m clearance margin, 5 with 0.15 m, 2 with this delay; the delay kept 0.5 % more of
    the suite's cycle than the 0.15 m margin. With 12 slices: 215 restarts without it (154
    of them stopped again within 0.1 s), 104 with 0.05 s, 2 with 0.1 s; the stutter
    bought 5 % and 2.4 % more of that scenario's cycle. A delay that leaves a restart no
    room before the horizon's end holds the robot at rest.
    ``solver``: "clp" (LP in MathematicalProgram with ClpSolver) or "closed_form".
    ``max_rise_rate`` (1/s): delta may rise at most this much per second (smooth
    resumption); drops are immediate. 0 turns the limit off.
    ``rows``: "plane" (separating-plane travel limits along the path, certified against
    the braking model: `hrc_drake.safety.certification`) or "paper" (the rows (11)-(14)
    with Ts at the commanded speed; keep_out only).
    ``semantics``: "stop_before_contact" (ISO/TS 15066 5.5.4: the robot is at rest before
    any part of a person can reach it; needs the time-sliced occupancy) or "keep_out"
    (the paper: the moving robot never enters the occupancy of the whole horizon).
    ``slices``: how many time slices the occupancy is predicted at, evenly spaced over the
    horizon (1 for keep_out suffices; more slices follow the stop more closely). A motion
    in (t_{k-1}, t_k] is checked against everything reachable by t_k, so the spacing is
    reach given away: 12 by measurement. Against 6, on the same runs: the suite
    (``hrc-drake compare``) 19.45 -> 19.72 cycles (24 slices: 19.81), 40 campaign draws of
    workers near the path 6.40 -> 7.46 (24: 7.91), no contact with a moving robot in any;
    one occupancy update of one worker 1.6 -> 2.9 ms (24: 4.9 ms), the control step
    unchanged (``benchmarks/bench_control_step.py --slices``). Those were over Ts + the
    sensor period (0.533 s); over the braking's motion (0.445 s) the same 12 slices are
    0.037 s apart instead of 0.044 s: the suite 19.798 -> 19.836 cycles and the 40 draws
    (seed 14, today's spec) 7.874 -> 8.052, at the same CPU (13 slices over either window:
    p50 2.4-2.7 ms); 10 slices (the old spacing) give 19.817 and 7.881 for 10-12 % less CPU
    per update (p50 2.2 ms, measured). No contact while moving in any.
    With ``rows: plane`` the scenario's ``braking`` must be the controller's measured
    response: the certificate relies on it instead of on ``stopping_time``.
    ``slow_down_time`` (s): 0 (the default) takes the largest certified delta at every
    step, so a robot at full speed meets a worker with a full stop. Above the braking's
    ``stop_time``, the law also plans every slow-down as a descent to rest over
    ``slow_down_time`` (commanded by us, followed by the controller after its latency),
    certified like the stop against ``slow_down_slices`` more occupancy slices predicted
    that far; the command then falls at most ``1 / slow_down_time`` per second, unless
    the controller-stop certificate (the safety, unchanged) asks for less. A slow-down,
    not a switch: it only ever lowers the certified command (plane rows and
    stop_before_contact only).
    ``law``: the speed law, ``occupancy`` (this project's, the default), ``ssm`` (ISO/TS
    15066 speed and separation monitoring, parameters in ``ssm``), ``zone`` (a stop zone,
    ``zone``) or ``none`` (full speed whatever the humans do: a reference for comparisons,
    refused by ``hrc-drake run``).
    """

    stopping_time: float = 0.5
    margin: float = 0.05
    hysteresis_threshold: float = 0.15
    restart_delay: float = 0.1
    solver: str = "clp"
    max_rise_rate: float = 2.0
    rows: str = "plane"
    semantics: str = "stop_before_contact"
    slices: int = 12
    slow_down_time: float = 0.0
    slow_down_slices: int = 3
    law: str = "occupancy"
    ssm: SsmConfig = field(default_factory=SsmConfig)
    zone: ZoneConfig = field(default_factory=ZoneConfig)

    def stop_horizon(self, braking, period: float) -> float:
        """How long (s) after a control step at ``period`` the robot may still move, which
        the occupancy must cover: with plane rows the longest certified motion under
        ``braking`` (`BrakingConfig.motion_time`; the certificate asks for rest by the last
        slice), with the paper's rows ``stopping_time`` (they hold the speed that long)."""
        return braking.motion_time(period) if self.rows == "plane" else self.stopping_time

    def validate(self, prefix: str = "safety") -> None:
        if not np.isfinite(self.stopping_time) or self.stopping_time <= 0.0:
            raise ValueError(f"{prefix}.stopping_time must be > 0, got {self.stopping_time!r}")
        for name in ("margin", "hysteresis_threshold", "max_rise_rate"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0.0:
                raise ValueError(f"{prefix}.{name} must be a finite number >= 0, got {value!r}")
        if not (np.isfinite(self.restart_delay) and 0.0 <= self.restart_delay
                < self.stopping_time):
            raise ValueError(f"{prefix}.restart_delay must be in [0, stopping_time "
                             f"{self.stopping_time!r}) s, got {self.restart_delay!r}")
        if self.solver not in SOLVERS:
            raise ValueError(f"{prefix}.solver must be one of {SOLVERS}, got {self.solver!r}")
        if self.rows not in ROWS:
            raise ValueError(f"{prefix}.rows must be one of {ROWS}, got {self.rows!r}")
        if self.semantics not in SEMANTICS:
            raise ValueError(
                f"{prefix}.semantics must be one of {SEMANTICS}, got {self.semantics!r}")
        if self.rows == "paper" and self.semantics != "keep_out":
            raise ValueError(f"{prefix}: rows 'paper' keep the paper's semantics; set "
                             f"{prefix}.semantics to 'keep_out' or use rows 'plane'")
        if not isinstance(self.slices, int) or isinstance(self.slices, bool) or not (
                1 <= self.slices <= 32):
            raise ValueError(f"{prefix}.slices must be an integer in 1..32, got {self.slices!r}")
        if not (np.isfinite(self.slow_down_time) and 0.0 <= self.slow_down_time <= 10.0):
            raise ValueError(f"{prefix}.slow_down_time must be in [0, 10] s, "
                             f"got {self.slow_down_time!r}")
        if not isinstance(self.slow_down_slices, int) or isinstance(
                self.slow_down_slices, bool) or not 1 <= self.slow_down_slices <= 32:
            raise ValueError(f"{prefix}.slow_down_slices must be an integer in 1..32, "
                             f"got {self.slow_down_slices!r}")
        if self.slow_down_time > 0.0 and (self.rows, self.semantics) != (
                "plane", "stop_before_contact"):
            raise ValueError(f"{prefix}.slow_down_time needs rows 'plane' and semantics "
                             f"'stop_before_contact'")
        if self.law not in LAWS:
            raise ValueError(f"{prefix}.law must be one of {LAWS}, got {self.law!r}")
        self.ssm.validate(f"{prefix}.ssm")
        self.zone.validate(f"{prefix}.zone")
