"""Configuration of the speed scaling (loadable with ``yaml_load_typed``)."""

from dataclasses import dataclass, field

import numpy as np

from hrc_drake.safety.lp import SOLVERS
from hrc_drake.safety.ssm import SsmConfig
from hrc_drake.safety.zone import ZoneConfig

LAWS = ("occupancy", "ssm", "zone", "none")
"""The speed laws a scenario can select (``hrc_drake.systems.speed_laws``)."""


@dataclass
class SafetyConfig:
    """Parameters of the safety constraint, the LP and the hysteresis.

    ``stopping_time`` (Ts, s): the time the robot needs to stop from the commanded
    speed. ABB publishes no IRB 140 stopping data (facts.md); 0.5 s is conservative
    for a 6 kg arm near full speed and covers the default braking model of the
    controller (latency 0.1 s + ramp 0.3 s, `BrakingConfig.check_within`). The
    human prediction horizon must cover it too.
    ``margin`` (m): added to each segment's radius to give its clearance Delta.
    ``hysteresis_threshold`` (m): after a stop (delta = 0) the robot may resume only
    when the minimum free distance exceeds this (paper Sec. V).
    ``solver``: "clp" (LP in MathematicalProgram with ClpSolver) or "closed_form".
    ``max_rise_rate`` (1/s): delta may rise at most this much per second (smooth
    resumption); drops are immediate. 0 turns the limit off.
    ``law``: the speed law, ``occupancy`` (this project's, the default), ``ssm`` (ISO/TS
    15066 speed and separation monitoring, parameters in ``ssm``), ``zone`` (a stop zone,
    ``zone``) or ``none`` (full speed whatever the humans do: a reference for comparisons,
    refused by ``hrc-drake run``).
    """

    stopping_time: float = 0.5
    margin: float = 0.05
    hysteresis_threshold: float = 0.15
    solver: str = "clp"
    max_rise_rate: float = 2.0
    law: str = "occupancy"
    ssm: SsmConfig = field(default_factory=SsmConfig)
    zone: ZoneConfig = field(default_factory=ZoneConfig)

    def validate(self, prefix: str = "safety") -> None:
        if not np.isfinite(self.stopping_time) or self.stopping_time <= 0.0:
            raise ValueError(f"{prefix}.stopping_time must be > 0, got {self.stopping_time!r}")
        for name in ("margin", "hysteresis_threshold", "max_rise_rate"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0.0:
                raise ValueError(f"{prefix}.{name} must be a finite number >= 0, got {value!r}")
        if self.solver not in SOLVERS:
            raise ValueError(f"{prefix}.solver must be one of {SOLVERS}, got {self.solver!r}")
        if self.law not in LAWS:
            raise ValueError(f"{prefix}.law must be one of {LAWS}, got {self.law!r}")
        self.ssm.validate(f"{prefix}.ssm")
        self.zone.validate(f"{prefix}.zone")
