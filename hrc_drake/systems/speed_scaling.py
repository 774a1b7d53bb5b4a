"""The speed scaling of the paper (Sec. V) as a Drake system, with its hysteresis.

A thin wrapper over ``hrc_drake.safety``. Every period it evaluates the link segments
at ``q`` and finds the largest safe delta against the predicted occupancy (plus the
cell's static obstacles):

- ``rows: plane`` (default): the certificate of `hrc_drake.safety.certification`: the
  motion the command leads to (the controller's delay line and braking, read from
  ``controller_state``), along the path itself (a table of the segments along the path,
  built once), clear of every occupancy slice while the robot moves.
- ``rows: paper``: the LP (25) over the rows (11)-(14) at the nominal path velocity.

Then the optional rise-rate limit, the hysteresis and (with ``safety.slow_down_time``)
the planned slow-down apply, and the outcome is kept in discrete state. The polytopes are
stacked once per occupancy update, not once per step (a cache entry on the occupancy
input).
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from hrc_drake.human.polytope import Occupancy
from hrc_drake.robot.braking import BrakingConfig
from hrc_drake.robot.path_sweep import PathSweepTable
from hrc_drake.safety.certification import MotionCertifier, SlicedObstacles
from hrc_drake.safety.config import SafetyConfig
from hrc_drake.safety.distance import PreparedObstacles, as_vertices, segment_polytope_distance
from hrc_drake.safety.scaling import (
    ScalingResult,
    SpeedScalingSolver,
    apply_hysteresis,
    rise_limit,
)

#: Spacing (s of path time) of the path table the certificate scans: at most this, and at
#: most one control period. Its between-sample bound is speed * spacing / 2 (~5 mm at
#: 2.5 m/s).
PATH_TABLE_SPACING = 0.004

# Discrete state layout.
DELTA, MIN_DISTANCE, STOPPED, BINDING_SEGMENT, BINDING_POLYTOPE, BINDING_SLICE = range(6)


class SpeedScaling(LeafSystem):
    """Largest safe speed scaling delta in [0, 1], with the Sec. V hysteresis.

    ``segment_kinematics`` provides ``evaluate(q) -> (r_a, r_b, J_a, J_b)``, ``clearance``
    and ``names`` (`hrc_drake.robot.segments.SegmentKinematics`); ``static_obstacles`` are
    (k, 3) vertex arrays or objects with ``.vertices`` (a table, a fence), appended after
    the occupancy polytopes, so a ``binding`` polytope index at or past the number of
    occupancy polytopes names a static obstacle. ``rows: plane`` needs the ``path`` the
    trajectory source plays (``cyclic`` as there) and the controller's ``braking``.

    Discrete state ``[delta, min_distance, stopped, binding segment, binding polytope,
    binding slice]``, updated every ``period`` from t = 0; outputs are read from it. It
    starts stopped (delta 0). Hysteresis: once delta is 0 it stays 0 until released; with
    the paper's rows when the minimum free distance exceeds
    ``config.hysteresis_threshold``; with plane rows when the restart is also certified had
    it begun ``config.restart_delay`` later (`MotionCertifier.command`; while delta stays
    above 0 any certified delta is taken: a slow-down, not a stop). ``min_distance`` is the smallest
    ``max(0, dist - clearance)`` over the whole horizon's polytopes and the cell (m; inf with
    none);
    ``binding`` is [segment, polytope, slice] of the row that limits delta, -1 where none
    does (the slice is -1 with the paper's rows).

    Fail safe: an invalid occupancy, one predicted over a horizon shorter than the stop
    (``config.stopping_time``; with plane rows the braking's ``motion_time``), an
    unconnected input, non-finite ``q``, ``v_nominal``, ``tau`` or ``controller_state``, or
    any exception gives delta = 0 and sets the stopped flag.

    .. pydrake_system::

        name: SpeedScaling
        input_ports:
        - occupancy
        - q
        - v_nominal
        - tau
        - controller_state
        output_ports:
        - commanded_override
        - min_distance
        - binding
    """

    def __init__(self, segment_kinematics, config: SafetyConfig, period: float,
                 static_obstacles=(), path=None, braking: BrakingConfig | None = None,
                 cyclic: bool = True):
        super().__init__()
        config.validate("safety")
        if not (np.isfinite(period) and period > 0.0):
            raise ValueError(f"SpeedScaling period must be > 0, got {period!r}")
        self._kinematics = segment_kinematics
        self._config = config
        self._period = float(period)
        self._clearance = np.asarray(segment_kinematics.clearance, dtype=float)
        self._static = tuple(static_obstacles)
        for i, obstacle in enumerate(self._static):
            if not np.all(np.isfinite(as_vertices(obstacle, f"static_obstacles[{i}]"))):
                raise ValueError(f"static_obstacles[{i}] has non-finite vertices")
        self._plane = config.rows == "plane"
        pending = 0
        #: The shortest occupancy horizon that covers the stop (`SafetyConfig.stop_horizon`).
        self._horizon = config.stopping_time
        if self._plane:
            if path is None or braking is None:
                raise ValueError("SpeedScaling with rows 'plane' needs the path and the braking")
            braking.check_within(config.stopping_time, "braking")
            pending = braking.delay_steps(self._period)
            self._horizon = config.stop_horizon(braking, self._period)
            longest = max(braking.stop_time, config.slow_down_time)
            reach = (pending + 3 + np.ceil(longest / self._period)) * self._period
            table = PathSweepTable(segment_kinematics, path,
                                   min(PATH_TABLE_SPACING, self._period), reach, cyclic)
            self._certifier = MotionCertifier(table, self._clearance, braking, self._period,
                                              config.semantics, config.solver,
                                              config.slow_down_time)
        else:
            self._solver = SpeedScalingSolver(len(segment_kinematics.names), config.solver)
        # Load the compiled GJK now, not in the first control period of a real-time run.
        segment_polytope_distance(np.zeros(3), np.ones(3), np.full((1, 3), 2.0))
        size = int(getattr(segment_kinematics, "num_positions", 6))

        occupancy = self.DeclareAbstractInputPort("occupancy",
                                                  AbstractValue.Make(Occupancy.invalid()))
        # The polytopes stacked for the solver: recomputed only when the occupancy changes.
        self._prepared = self.DeclareCacheEntry(
            "prepared obstacles", ValueProducer(allocate=lambda: AbstractValue.Make(None),
                                                calc=self._calc_prepared),
            {occupancy.ticket()})
        self.DeclareVectorInputPort("q", size)
        self.DeclareVectorInputPort("v_nominal", size)
        self.DeclareVectorInputPort("tau", 1)
        self.DeclareVectorInputPort("controller_state", 1 + pending)
        self._state = self.DeclareDiscreteState(np.array([0.0, 0.0, 1.0, -1.0, -1.0, -1.0]))
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
        ticket = {self.xd_ticket()}
        self.DeclareVectorOutputPort("commanded_override", BasicVector(1), self._output(DELTA),
                                     ticket)
        self.DeclareVectorOutputPort("min_distance", BasicVector(1),
                                     self._output(MIN_DISTANCE), ticket)
        self.DeclareVectorOutputPort("binding", BasicVector(3), self._calc_binding, ticket)
        if self._plane:  # load the compiled kernels now too
            self._certifier.certify(0.0, path.start_time(), np.zeros((2 * self._clearance.size,
                                    3)), 0.0, np.zeros(pending), 0.0,
                                    SlicedObstacles([(1.0, (np.full((1, 3), 9.0),))]), 1.0)

    def _output(self, index: int):
        def calc(context, output):
            output.SetAtIndex(0, context.get_discrete_state(self._state).GetAtIndex(index))
        return calc

    def _calc_binding(self, context, output):
        state = context.get_discrete_state(self._state).get_value()
        output.SetFromVector(state[[BINDING_SEGMENT, BINDING_POLYTOPE, BINDING_SLICE]])

    def _calc_prepared(self, context, value) -> None:
        """The cache entry: the occupancy's polytopes and the cell's stacked for the solver
        (None for an invalid occupancy, which `_scaling` refuses before reading this)."""
        occupancy = self.get_input_port(0).Eval(context)
        if not isinstance(occupancy, Occupancy) or not occupancy.valid:
            value.set_value(None)
        elif self._plane:
            slices = occupancy.slices or (
                ((float("inf"), occupancy.polytopes),) if occupancy.polytopes else ())
            pairs = [(s.time, s.polytopes) if hasattr(s, "time") else s for s in slices]
            # The whole stopping horizon's slice (plan slices may follow it).
            whole = next((k for k, (_, polytopes) in enumerate(pairs)
                          if polytopes is occupancy.polytopes), -1)
            value.set_value(SlicedObstacles(pairs, self._static, whole))
        else:
            value.set_value(PreparedObstacles(tuple(occupancy.polytopes) + self._static))

    def _scaling(self, context, previous_delta: float, stopped: bool) -> ScalingResult:
        ports = [self.get_input_port(i) for i in range(5 if self._plane else 3)]
        if not all(port.HasValue(context) for port in ports):
            return ScalingResult.failed("an input port is not connected")
        occupancy = ports[0].Eval(context)
        if not isinstance(occupancy, Occupancy) or not occupancy.valid:
            return ScalingResult.failed("occupancy invalid")
        if occupancy.polytopes and not occupancy.horizon >= self._horizon:
            # A prediction shorter than the stop does not cover it.
            return ScalingResult.failed("occupancy horizon shorter than the stop")
        q = np.asarray(ports[1].Eval(context), dtype=float)
        v_nominal = np.asarray(ports[2].Eval(context), dtype=float)
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v_nominal))):
            return ScalingResult.failed("non-finite q or v_nominal")
        r_a, r_b, J_a, J_b = self._kinematics.evaluate(q)
        obstacles = self._prepared.Eval(context)
        if not self._plane:
            upper = rise_limit(previous_delta, self._config.max_rise_rate, self._period)
            return self._solver.solve(r_a, r_b, J_a, J_b, self._clearance, v_nominal,
                                      obstacles, self._config.stopping_time, upper)
        tau = float(ports[3].Eval(context)[0])
        controller = np.asarray(ports[4].Eval(context), dtype=float)
        rate = self._config.max_rise_rate
        return self._certifier.command(
            context.get_time(), tau, np.concatenate((r_a, r_b)), controller[0], controller[1:],
            previous_delta, obstacles, stopped, self._config.restart_delay,
            rate * self._period if rate > 0.0 else np.inf)

    def _update(self, context, discrete_state):
        state = context.get_discrete_state(self._state).get_value()
        stopped = bool(state[STOPPED] > 0.5)
        try:
            result = self._scaling(context, float(state[DELTA]), stopped)
        except Exception as error:  # fail safe: any trouble stops the robot
            result = ScalingResult.failed(f"error: {type(error).__name__}: {error}")
        if self._plane:  # the hysteresis was applied in `MotionCertifier.command`
            delta = result.delta if np.isfinite(result.delta) and result.delta > 0.0 else 0.0
            stopped = delta <= 0.0
        else:
            stopped, delta = apply_hysteresis(stopped, result.delta, result.min_distance,
                                              self._config.hysteresis_threshold)
        segment, polytope = result.binding if result.binding is not None else (-1, -1)
        discrete_state.get_mutable_vector(self._state).SetFromVector(
            [delta, result.min_distance, float(stopped), segment, polytope,
             result.binding_slice])
