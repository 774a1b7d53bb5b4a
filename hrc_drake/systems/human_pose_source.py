"""A scripted worker seen through a simulated body tracker.

The script is a timed list of configuration waypoints per human, linearly
interpolated (so the rates are constant between waypoints and easy to check
against the model's limits). The simulated sensor samples the script at its
rate and delivers each sample ``latency`` seconds late: at delivery time ``t``
the output holds the configuration at ``t - latency``, stamped with
``times = t - latency``. In a dropout window nothing is delivered: the last
measurement is held and ages. Before the script's first waypoint the worker stands
at it; after the last one, at the last.
"""

from collections.abc import Sequence

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from hrc_drake.human.poses import CONFIGURATION_SIZE, HumanConfigurations


class PiecewiseLinearMotion:
    """One human's configuration over time, linear between waypoints (SI units)."""

    def __init__(self, times: Sequence[float], configurations: np.ndarray):
        times = np.asarray(times, dtype=float)
        configurations = np.asarray(configurations, dtype=float)
        if times.ndim != 1 or times.size == 0:
            raise ValueError("a human script needs at least one waypoint")
        if configurations.shape != (times.size, CONFIGURATION_SIZE):
            raise ValueError(
                f"script configurations must have shape ({times.size}, {CONFIGURATION_SIZE}), "
                f"got {configurations.shape}"
            )
        if not (np.all(np.isfinite(times)) and np.all(np.isfinite(configurations))):
            raise ValueError("script waypoints must be finite")
        if np.any(np.diff(times) <= 0.0):
            raise ValueError("script waypoint times must be strictly increasing")
        self.times = times
        self.configurations = configurations

    def __call__(self, t: float) -> np.ndarray:
        """The configuration at time ``t`` (12,)."""
        times, configurations = self.times, self.configurations
        if t <= times[0]:
            return configurations[0].copy()
        if t >= times[-1]:
            return configurations[-1].copy()
        i = int(np.searchsorted(times, t, side="right")) - 1
        weight = (t - times[i]) / (times[i + 1] - times[i])
        return (1.0 - weight) * configurations[i] + weight * configurations[i + 1]

    def rates(self) -> np.ndarray:
        """The constant rate of each DOF on each waypoint interval, (m - 1, 12)."""
        return np.diff(self.configurations, axis=0) / np.diff(self.times)[:, None]


class ScriptedHumanPoseSource(LeafSystem):
    """Plays scripted humans, sampled at ``sensor_period`` and delivered ``latency`` late.

    A periodic discrete update at every multiple of ``sensor_period`` stores
    the configurations at ``t - latency`` and that time as the measurement
    time; ``measured_configurations`` reads that state (as always in Drake, an update at
    ``t_k`` is seen just after ``t_k``; at ``t = 0`` the output already holds
    the sample for delivery time 0). ``true_configurations`` is the
    script at the context time (where the bodies really are, shape
    ``k * 12``), for logging and checking the prediction against the truth.

    .. pydrake_system::

        name: ScriptedHumanPoseSource
        output_ports:
        - measured_configurations
        - true_configurations
    """

    def __init__(
        self,
        motions: Sequence[PiecewiseLinearMotion],
        sensor_period: float,
        latency: float,
        ids: Sequence[object] = (),
        dropouts: Sequence[tuple[float, float]] = (),
    ):
        super().__init__()
        if not (np.isfinite(sensor_period) and sensor_period > 0.0):
            raise ValueError(f"sensor_period must be > 0, got {sensor_period!r}")
        if not (np.isfinite(latency) and latency >= 0.0):
            raise ValueError(f"latency must be >= 0, got {latency!r}")
        self._motions = tuple(motions)
        self._ids = tuple(ids) if ids else tuple(range(len(self._motions)))
        if len(self._ids) != len(self._motions):
            raise ValueError("ScriptedHumanPoseSource: one id per human script")
        self._latency = latency
        self._dropouts = tuple((float(start), float(end)) for start, end in dropouts)
        count = len(self._motions)
        self._sample_size = count * CONFIGURATION_SIZE
        self._state = self.DeclareDiscreteState(self._sample(0.0))
        self.DeclarePeriodicDiscreteUpdateEvent(sensor_period, 0.0, self._update)
        self.DeclareAbstractOutputPort(
            "measured_configurations",
            lambda: AbstractValue.Make(HumanConfigurations()),
            self._calc_poses,
            {self.xd_ticket()},
        )
        self.DeclareVectorOutputPort(
            "true_configurations",
            BasicVector(self._sample_size),
            self._calc_true,
            {self.time_ticket()},
        )

    def _sample(self, delivery_time: float) -> np.ndarray:
        measured = delivery_time - self._latency
        configurations = [motion(measured) for motion in self._motions]
        flat = np.concatenate(configurations) if configurations else np.zeros(0)
        return np.concatenate([flat, np.full(len(self._motions), measured)])

    def _update(self, context, discrete_state):
        t = context.get_time()
        if any(start <= t < end for start, end in self._dropouts):
            held = context.get_discrete_state(self._state).get_value()
            discrete_state.get_mutable_vector(self._state).SetFromVector(held)
            return
        discrete_state.get_mutable_vector(self._state).SetFromVector(self._sample(t))

    def _calc_poses(self, context, output):
        state = context.get_discrete_state(self._state).get_value()
        configurations = state[: self._sample_size].reshape(-1, CONFIGURATION_SIZE)
        times = state[self._sample_size :]
        output.set_value(HumanConfigurations(configurations, times, self._ids, True))

    def _calc_true(self, context, output):
        t = context.get_time()
        values = [motion(t) for motion in self._motions]
        output.SetFromVector(np.concatenate(values) if values else np.zeros(0))
