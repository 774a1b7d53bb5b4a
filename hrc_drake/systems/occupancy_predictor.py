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
from hrc_drake.human.polytope import Occupancy, OccupancySlice, grid_slice_times
from hrc_drake.human.poses import HumanConfigurations


class OccupancyPredictor(LeafSystem):
    """Every ``period``, the polytopes each human can occupy before the robot can stop.

    The horizon of human ``i`` is ``stopping_time + (t - times[i]) + period``:
    how long the robot may still move after a step (the station passes
    `station.stop_horizon`: the braking's motion with plane rows, Ts with the
    paper's), plus the age of the measurement (latency and processing: a late
    measurement gives a larger, still safe, prediction), plus the period during
    which this prediction is used. The prediction is
    computed in a periodic unrestricted update (and at initialization) and
    held in state; ``occupancy`` reads it, ``horizon`` is the longest horizon
    used (0 with no humans). Each human is predicted with its own body
    (``HumanConfigurations.bodies``, ``model``'s when None) grown by its margin
    (``HumanConfigurations.margins``, rounded up to 1 cm), the models built once and
    cached. With ``slices = K`` the occupancy is also resolved in time
    (``Occupancy.slices``): each slice holds everything each human can reach by its
    absolute time, predicted from its measurement over ``that time - times[i]``. The
    times lie on a fixed grid of the clock: the multiples of ``W / K`` (``W =
    stopping_time + period``) after ``t``, up to the first at or after ``t + W``, the
    whole horizon (``polytopes``; less than ``W / K`` beyond ``t + W``): K or K + 1
    slices (`grid_slice_times`; with K = 1 the one slice is at ``t + W``, the paper's
    horizon, relative to the step as its rows need). So consecutive predictions share
    their slice times: what the humans can reach by a shared time, seen from a newer
    measurement, lies inside what the older one allowed (the fitted polytopes are not
    exactly nested: a newer one reached up to 0.12 m past the older at a shared time for
    a person standing still). Slice times relative to ``t`` moved a period later at every
    update, each slice then reaching further than the one it replaced, and a stop
    certified just before an update was often not certified after it.
    With ``plan_horizon`` > ``stopping_time``, more slices follow for another
    ``plan_horizon - stopping_time`` at least, on the grid of spacing ``(plan_horizon -
    stopping_time) / plan_slices`` (``plan_slices`` or one more): what a planned
    slow-down to rest over that longer time must stay clear of
    (``SafetyConfig.slow_down_time``); they do not change the first ones or
    ``polytopes``.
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
        #: The whole stopping horizon after the prediction's clock time (s), the spacing of
        #: its slices' grid; the plan slices' extra time beyond it and their spacing.
        self._whole = stopping_time + period
        self._slices = slices
        self._spacing = self._whole / slices
        self._plan = plan_horizon - stopping_time if plan_slices else 0.0
        self._plan_spacing = self._plan / plan_slices if plan_slices else 0.0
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

    def slice_times(self, now: float) -> tuple[np.ndarray, int]:
        """The absolute slice times of a prediction at clock time ``now`` (s), the whole
        stopping horizon's grid then the plan slices' (`grid_slice_times`), and the index
        of the whole horizon's slice."""
        if self._slices == 1:  # one horizon, the paper's: ``t + W`` itself
            times = np.array([now + self._whole])
        else:
            times = grid_slice_times(now, now + self._whole, self._spacing)
        whole = times.size - 1
        if self._plan:
            end = times[-1]
            times = np.concatenate([times, grid_slice_times(end, end + self._plan,
                                                            self._plan_spacing)])
        return times, whole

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
            slice_times, whole = self.slice_times(now)
            ahead = slice_times - now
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
            slices = tuple(OccupancySlice(float(time), tuple(layer))
                           for time, layer in zip(slice_times, layers, strict=True))
            longest = float(ages.max() + ahead[-1]) if ages.size else 0.0
            return Occupancy(polytopes=slices[whole].polytopes, horizon=longest, valid=True,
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
