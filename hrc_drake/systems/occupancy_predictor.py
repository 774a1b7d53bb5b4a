"""Predicts the humans' occupancy once per period from the latest measured poses."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from hrc_drake.human.base_motion import BaseMotion, MotionAwareConfig
from hrc_drake.human.bodies import ModelCache
from hrc_drake.human.model import HumanModel
from hrc_drake.human.occupancy import (
    BASE_MODELS,
    SweepSettings,
    predict_occupancies,
    predict_occupancy_slices,
)
from hrc_drake.human.polytope import Occupancy, OccupancySlice
from hrc_drake.human.poses import HumanConfigurations


class OccupancyPredictor(LeafSystem):
    """Every ``period``, the polytopes each human can occupy before the robot can stop.

    The horizon of human ``i`` is ``stopping_time + (t - times[i]) + period``:
    the robot's stopping time, plus the age of the measurement (latency and
    processing: a late measurement gives a larger, still safe, prediction),
    plus the period during which this prediction is used. The prediction is
    computed in a periodic unrestricted update (and at initialization) and
    held in state; ``occupancy`` reads it, ``horizon`` is the longest horizon
    used (0 with no humans). Each human is predicted with its own body
    (``HumanConfigurations.bodies``, ``model``'s when None) grown by its margin
    (``HumanConfigurations.margins``, rounded up to 1 cm), the models built once and
    cached. With ``slices = K`` the occupancy is also resolved in time
    (``Occupancy.slices``): slice k, k = 1..K, holds everything each human can reach by
    the absolute time ``t + (stopping_time + period) * k / K``, predicted from its
    measurement over ``that time - times[i]``; slice K is the whole horizon (``polytopes``).
    With ``plan_horizon`` > ``stopping_time``, ``plan_slices`` more slices follow, evenly
    spaced up to ``t + plan_horizon + period``: what a planned slow-down to rest over
    that longer time must stay clear of (``SafetyConfig.slow_down_time``); they do not
    change the first K or ``polytopes``.
    With ``motion.enabled``, a human whose pose carries a measured base velocity
    (``HumanConfigurations.base_velocity_errors`` finite) has each slice's walk capped by
    what ``motion``'s acceleration and speed limits allow from it
    (:mod:`hrc_drake.human.base_motion`); the others keep the base model alone.
    Fail safe: invalid poses, a measurement more than
    ``future_tolerance`` ahead of the clock, or any error give
    ``Occupancy.invalid()``, which stops the robot.

    .. pydrake_system::

        name: OccupancyPredictor
        input_ports:
        - measured_configurations
        output_ports:
        - occupancy
        - horizon
    """

    def __init__(
        self,
        model: HumanModel,
        stopping_time: float,
        period: float,
        base_model: str = "unicycle",
        settings: SweepSettings | None = None,
        future_tolerance: float = 1e-3,
        slices: int = 1,
        plan_horizon: float = 0.0,
        plan_slices: int = 0,
        motion: MotionAwareConfig | None = None,
    ):
        super().__init__()
        self._motion = motion if motion is not None else MotionAwareConfig()
        self._motion.validate()
        if not (np.isfinite(stopping_time) and stopping_time > 0.0):
            raise ValueError(f"stopping_time must be > 0, got {stopping_time!r}")
        if not (np.isfinite(period) and period > 0.0):
            raise ValueError(f"period must be > 0, got {period!r}")
        if base_model not in BASE_MODELS:
            raise ValueError(f"base_model must be one of {BASE_MODELS}, got {base_model!r}")
        if not (isinstance(slices, int) and slices >= 1):
            raise ValueError(f"slices must be an integer >= 1, got {slices!r}")
        if not (isinstance(plan_slices, int) and plan_slices >= 0
                and np.isfinite(plan_horizon) and plan_horizon >= 0.0):
            raise ValueError(f"plan_slices must be an integer >= 0 and plan_horizon a finite "
                             f"number >= 0, got {plan_slices!r} and {plan_horizon!r}")
        if plan_slices and plan_horizon <= stopping_time:
            raise ValueError(f"plan_horizon ({plan_horizon!r}) must exceed the stopping time "
                             f"({stopping_time!r}) for plan slices")
        whole = stopping_time + period
        #: Each slice's time after the prediction's clock time (s); slice K-1 is the whole
        #: stopping horizon.
        self._ahead = np.concatenate([
            whole * np.arange(1, slices + 1) / slices,
            whole + (plan_horizon - stopping_time) * np.arange(1, plan_slices + 1)
            / max(plan_slices, 1)])
        self._whole = slices - 1
        if not (np.isfinite(future_tolerance) and future_tolerance >= 0.0):
            raise ValueError(f"future_tolerance must be >= 0, got {future_tolerance!r}")
        self._model = model
        self._stopping_time = float(stopping_time)
        self._period = float(period)
        self._base_model = base_model
        self._settings = settings if settings is not None else SweepSettings()
        self._settings.validate()
        # Load the compiled sweep now: its first call takes ~0.3 s, a stall that would
        # otherwise fall in the first control periods of a real-time run.
        resting = np.zeros(12)
        resting[[7, 11]] = np.pi  # arms hanging
        predict_occupancies(model, resting[None], self._stopping_time + self._period,
                            base_model, settings=self._settings)
        self._models = ModelCache(model)
        self._future_tolerance = float(future_tolerance)
        self._poses = self.DeclareAbstractInputPort(
            "measured_configurations", AbstractValue.Make(HumanConfigurations())
        )
        self._occupancy = self.DeclareAbstractState(AbstractValue.Make(Occupancy.invalid()))
        self._horizon = self.DeclareDiscreteState(1)
        self.DeclareInitializationUnrestrictedUpdateEvent(self._update)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)
        self.DeclareStateOutputPort("occupancy", self._occupancy)
        self.DeclareVectorOutputPort(
            "horizon", BasicVector(1), self._calc_horizon, {self.xd_ticket()}
        )

    def predict(self, poses: HumanConfigurations, now: float) -> Occupancy:
        """The occupancy for ``poses`` at clock time ``now`` (fail safe: see the class)."""
        try:
            if not isinstance(poses, HumanConfigurations) or not poses.valid:
                return Occupancy.invalid()
            times = np.asarray(poses.times, dtype=float)
            if not (np.isfinite(now) and np.all(np.isfinite(times))):
                return Occupancy.invalid()
            if np.any(times > now + self._future_tolerance):
                return Occupancy.invalid()
            ages = np.maximum(now - times, 0.0)
            ahead = self._ahead  # (K + plan_slices,)
            layers = [[] for _ in ahead]
            for p, age, human, body, margin, velocity, error in zip(
                poses.configurations, ages, poses.ids, poses.bodies, poses.margins,
                poses.base_velocities, poses.base_velocity_errors, strict=True
            ):
                model = self._models.model(body, margin)
                motion = None
                if self._motion.enabled and np.isfinite(error):
                    motion = BaseMotion(tuple(velocity), float(error),
                                        self._motion.acceleration_limit,
                                        self._motion.speed_limit)
                for layer, polytopes in zip(layers, predict_occupancy_slices(
                        model, p, age + ahead, self._base_model, human, self._settings,
                        motion), strict=True):
                    layer.extend(polytopes)
            slices = tuple(OccupancySlice(now + offset, tuple(layer))
                           for offset, layer in zip(ahead, layers, strict=True))
            longest = float(ages.max() + ahead[-1]) if ages.size else 0.0
            return Occupancy(polytopes=slices[self._whole].polytopes, horizon=longest, valid=True,
                             slices=slices)
        except Exception:  # noqa: BLE001 - any failure must stop the robot, not the diagram
            return Occupancy.invalid()

    def _update(self, context, state):
        try:
            poses = self._poses.Eval(context)
        except Exception:  # noqa: BLE001 - e.g. an unconnected input: fail safe
            poses = HumanConfigurations.invalid()
        occupancy = self.predict(poses, context.get_time())
        state.get_mutable_abstract_state(self._occupancy).set_value(occupancy)
        state.get_mutable_discrete_state(self._horizon).SetFromVector([occupancy.horizon])

    def _calc_horizon(self, context, output):
        output.SetFromVector(context.get_discrete_state(self._horizon).get_value())
