"""The speed-scaling LP of the paper (Sec. V) as a Drake system, with its hysteresis.

A thin wrapper over ``hrc_drake.safety``: at every period it evaluates the link
segments at ``q``, solves for the largest safe delta against the predicted
occupancy (plus the cell's static obstacles) for the nominal path velocity,
applies the optional rise-rate limit and the hysteresis, and keeps the outcome
in discrete state. The polytopes are prepared once per occupancy update, not
once per step; between updates the solver carries its distance bounds from step to step
(a cache of lower bounds checked against the segments' motion, never state that changes
the answer).
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from hrc_drake.human.polytope import Occupancy
from hrc_drake.safety.config import SafetyConfig
from hrc_drake.safety.distance import PreparedObstacles, as_vertices, segment_polytope_distance
from hrc_drake.safety.scaling import (
    ScalingResult,
    SpeedScalingSolver,
    apply_hysteresis,
    rise_limit,
)

# Discrete state layout.
DELTA, MIN_DISTANCE, STOPPED, BINDING_SEGMENT, BINDING_POLYTOPE = range(5)


class SpeedScaling(LeafSystem):
    """Largest safe speed scaling delta in [0, 1], with the Sec. V hysteresis.

    ``segment_kinematics`` provides ``evaluate(q) -> (r_a, r_b, J_a, J_b)``, ``clearance``
    and ``names`` (`hrc_drake.robot.segments.SegmentKinematics`); ``static_obstacles`` are
    (k, 3) vertex arrays or objects with ``.vertices`` (a table, a fence), appended after
    the occupancy polytopes, so a ``binding`` polytope index at or past the number of
    occupancy polytopes names a static obstacle.

    Discrete state ``[delta, min_distance, stopped, binding segment, binding polytope]``,
    updated every ``period`` from t = 0; outputs are read from it. It starts stopped
    (delta 0) and releases on the first update whose minimum free distance exceeds
    ``config.hysteresis_threshold``. ``min_distance`` is the smallest
    ``max(0, dist - clearance)`` over all pairs (m; inf with no polytope); ``binding`` is
    -1, -1 when no row limits delta.

    Fail safe: an invalid occupancy, one with polytopes predicted over a horizon shorter
    than ``config.stopping_time``, an unconnected input, non-finite ``q`` or
    ``v_nominal``, or any exception gives delta = 0 and sets the stopped flag.

    .. pydrake_system::

        name: SpeedScaling
        input_ports:
        - occupancy
        - q
        - v_nominal
        output_ports:
        - speed_scaling
        - min_distance
        - binding
    """

    def __init__(self, segment_kinematics, config: SafetyConfig, period: float,
                 static_obstacles=()):
        super().__init__()
        config.validate("safety")
        if not (np.isfinite(period) and period > 0.0):
            raise ValueError(f"SpeedScaling period must be > 0, got {period!r}")
        self._kinematics = segment_kinematics
        self._config = config
        self._period = float(period)
        self._clearance = np.asarray(segment_kinematics.clearance, dtype=float)
        self._solver = SpeedScalingSolver(len(segment_kinematics.names), config.solver)
        self._static = tuple(static_obstacles)
        for i, obstacle in enumerate(self._static):
            if not np.all(np.isfinite(as_vertices(obstacle, f"static_obstacles[{i}]"))):
                raise ValueError(f"static_obstacles[{i}] has non-finite vertices")
        self._prepared_for: tuple | None = None
        self._prepared: PreparedObstacles | None = None
        # Load the compiled GJK now, not in the first control period of a real-time run.
        segment_polytope_distance(np.zeros(3), np.ones(3), np.full((1, 3), 2.0))
        size = int(getattr(segment_kinematics, "num_positions", 6))

        self.DeclareAbstractInputPort("occupancy", AbstractValue.Make(Occupancy.invalid()))
        self.DeclareVectorInputPort("q", size)
        self.DeclareVectorInputPort("v_nominal", size)
        self._state = self.DeclareDiscreteState(np.array([0.0, 0.0, 1.0, -1.0, -1.0]))
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
        ticket = {self.xd_ticket()}
        self.DeclareVectorOutputPort("speed_scaling", BasicVector(1), self._output(DELTA),
                                     ticket)
        self.DeclareVectorOutputPort("min_distance", BasicVector(1),
                                     self._output(MIN_DISTANCE), ticket)
        self.DeclareVectorOutputPort("binding", BasicVector(2), self._calc_binding, ticket)

    def _output(self, index: int):
        def calc(context, output):
            output.SetAtIndex(0, context.get_discrete_state(self._state).GetAtIndex(index))
        return calc

    def _calc_binding(self, context, output):
        state = context.get_discrete_state(self._state).get_value()
        output.SetFromVector(state[[BINDING_SEGMENT, BINDING_POLYTOPE]])

    def _obstacles(self, occupancy: Occupancy) -> PreparedObstacles:
        """Prepared polytopes, rebuilt only when the occupancy's polytopes change."""
        key = occupancy.polytopes
        if self._prepared is None or self._prepared_for is not key:
            self._prepared = PreparedObstacles(tuple(key) + self._static)
            self._prepared_for = key
        return self._prepared

    def _scaling(self, context, previous_delta: float) -> ScalingResult:
        ports = [self.get_input_port(i) for i in range(3)]
        if not all(port.HasValue(context) for port in ports):
            return ScalingResult.failed("an input port is not connected")
        occupancy = ports[0].Eval(context)
        if not isinstance(occupancy, Occupancy) or not occupancy.valid:
            return ScalingResult.failed("occupancy invalid")
        if occupancy.polytopes and not occupancy.horizon >= self._config.stopping_time:
            # A prediction shorter than the stopping time does not cover the stop.
            return ScalingResult.failed("occupancy horizon shorter than the stopping time")
        q = np.asarray(ports[1].Eval(context), dtype=float)
        v_nominal = np.asarray(ports[2].Eval(context), dtype=float)
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v_nominal))):
            return ScalingResult.failed("non-finite q or v_nominal")
        r_a, r_b, J_a, J_b = self._kinematics.evaluate(q)
        upper = rise_limit(previous_delta, self._config.max_rise_rate, self._period)
        return self._solver.solve(r_a, r_b, J_a, J_b, self._clearance, v_nominal,
                                  self._obstacles(occupancy), self._config.stopping_time,
                                  upper)

    def _update(self, context, discrete_state):
        state = context.get_discrete_state(self._state).get_value()
        try:
            result = self._scaling(context, float(state[DELTA]))
        except Exception as error:  # fail safe: any trouble stops the robot
            result = ScalingResult.failed(f"error: {type(error).__name__}: {error}")
        stopped, delta = apply_hysteresis(bool(state[STOPPED] > 0.5), result.delta,
                                          result.min_distance,
                                          self._config.hysteresis_threshold)
        segment, polytope = result.binding if result.binding is not None else (-1, -1)
        discrete_state.get_mutable_vector(self._state).SetFromVector(
            [delta, result.min_distance, float(stopped), segment, polytope])
