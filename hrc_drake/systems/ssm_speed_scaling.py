"""ISO/TS 15066 speed and separation monitoring as a Drake system, in place of ``SpeedScaling``.

A thin wrapper over ``hrc_drake.safety.ssm``: every control period it takes the tracked
humans' keypoints (the ``HumanModel`` keypoints of the measured configurations: the joints a
skeleton tracker reports), the robot's capsules at ``q`` and the path's nominal velocity, and
commands the largest delta for which every capsule-keypoint pair keeps the protective
separation distance S_p of ISO/TS 15066 5.5.4. Its outputs are those of ``SpeedScaling``, so
the rest of the Diagram does not change.

No rise limit: the controller's resume ramp (``braking.resume_time``) smooths a restart.
A restart rule only if ``ssm.restart_delay`` asks for one (off by default, as the standard
has none). Delta is continuous in the separation, but not in time: T_r grows as the
measurement ages, so near a worker who stays the law restarts on each new measurement and
stops again before the next (measured on the suite's ``beside_cell_arms``: 100 restarts in
30 s, 97 of them back at 0 within 0.1 s; `hrc-drake compare` counts them per run).
"""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from hrc_drake.human.model import HumanModel
from hrc_drake.human.poses import HumanConfigurations
from hrc_drake.robot.braking import BrakingConfig
from hrc_drake.safety.config import SafetyConfig
from hrc_drake.safety.ssm import ssm_speed_scaling

# Discrete state layout.
DELTA, MIN_DISTANCE, BINDING_SEGMENT = range(3)


class HumanKeypoints:
    """The keypoints (k, 3) of every human in a ``HumanConfigurations`` and each one's measurement
    time (k,), computed once per new measurement (the poses change at the sensor rate, the
    law runs at the control rate)."""

    def __init__(self, model: HumanModel):
        self._model = model
        self._key: bytes | None = None
        self._value = (np.zeros((0, 3)), np.zeros(0))

    def __call__(self, poses: HumanConfigurations) -> tuple[np.ndarray, np.ndarray]:
        key = poses.configurations.tobytes() + poses.times.tobytes()
        if key != self._key:
            points = [np.array(list(self._model.keypoints(p).values()))
                      for p in poses.configurations]
            count = len(points[0]) if points else 0
            self._value = (np.concatenate(points) if points else np.zeros((0, 3)),
                           np.repeat(poses.times, count))
            self._key = key
        return self._value


class SsmSpeedScaling(LeafSystem):
    """Largest delta in [0, 1] that keeps ISO/TS 15066's S_p to every tracked keypoint.

    ``segment_kinematics``: ``evaluate(q) -> (r_a, r_b, J_a, J_b)``, ``radii``, ``names``
    (`hrc_drake.robot.segments.SegmentKinematics`); the separation is measured to the
    capsules' surfaces (``radii``, not the scaling's ``margin``). ``config.ssm`` holds v_h, C,
    Z_d, Z_r; ``braking`` gives the reaction latency (rounded up to whole periods, as the
    controller model applies it) and the stop ramp. The reaction time of a keypoint is that
    latency + its measurement's age + ``period``.

    Discrete state ``[delta, min_distance, binding segment]``, updated every ``period`` from
    t = 0, starting at delta 0. After a stop (delta 0 in the state) with
    ``config.ssm.restart_delay`` > 0, delta stays 0 until the separation also holds with each
    reaction time longer by that delay. ``min_distance``: the smallest separation (keypoint
    to capsule surface, m; inf with nobody in the cell). ``binding``: the segment of the pair
    that holds delta below 1, then -1, -1 (a keypoint is neither an occupancy polytope nor a
    slice), or -1, -1, -1.

    Fail safe: invalid poses, a measurement from the future, an unconnected input, non-finite
    values or any exception give delta = 0. Nobody in the cell gives 1.

    .. pydrake_system::

        name: SsmSpeedScaling
        input_ports:
        - measured_configurations
        - q
        - v_nominal
        output_ports:
        - commanded_override
        - min_distance
        - binding
    """

    def __init__(self, segment_kinematics, model: HumanModel, config: SafetyConfig,
                 braking: BrakingConfig, period: float, future_tolerance: float = 1e-3):
        super().__init__()
        config.validate("safety")
        braking.validate("braking")
        if not (np.isfinite(period) and period > 0.0):
            raise ValueError(f"SsmSpeedScaling period must be > 0, got {period!r}")
        self._kinematics = segment_kinematics
        self._radii = np.asarray(segment_kinematics.radii, dtype=float)
        self._config = config.ssm
        self._stop_time = float(braking.stop_time)
        self._latency = braking.delay_steps(period) * period
        self._period = float(period)
        self._future_tolerance = float(future_tolerance)
        self._keypoints = HumanKeypoints(model)
        size = int(getattr(segment_kinematics, "num_positions", 6))
        self.DeclareAbstractInputPort("measured_configurations",
                                      AbstractValue.Make(HumanConfigurations()))
        self.DeclareVectorInputPort("q", size)
        self.DeclareVectorInputPort("v_nominal", size)
        self._state = self.DeclareDiscreteState(np.array([0.0, 0.0, -1.0]))
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
        ticket = {self.xd_ticket()}
        self.DeclareVectorOutputPort("commanded_override", BasicVector(1), self._output(DELTA),
                                     ticket)
        self.DeclareVectorOutputPort("min_distance", BasicVector(1), self._output(MIN_DISTANCE),
                                     ticket)
        self.DeclareVectorOutputPort("binding", BasicVector(3), self._calc_binding, ticket)

    def _output(self, index: int):
        def calc(context, output):
            output.SetAtIndex(0, context.get_discrete_state(self._state).GetAtIndex(index))
        return calc

    def _calc_binding(self, context, output):
        segment = context.get_discrete_state(self._state).GetAtIndex(BINDING_SEGMENT)
        output.SetFromVector([segment, -1.0, -1.0])

    def _scaling(self, context, stopped: bool) -> tuple[float, float, int]:
        ports = [self.get_input_port(i) for i in range(3)]
        if not all(port.HasValue(context) for port in ports):
            return 0.0, 0.0, -1
        poses = ports[0].Eval(context)
        if not isinstance(poses, HumanConfigurations) or not poses.valid:
            return 0.0, 0.0, -1
        now = context.get_time()
        if np.any(poses.times > now + self._future_tolerance):
            return 0.0, 0.0, -1
        keypoints, times = self._keypoints(poses)
        reaction = self._latency + np.maximum(now - times, 0.0) + self._period
        q = np.asarray(ports[1].Eval(context), dtype=float)
        v_nominal = np.asarray(ports[2].Eval(context), dtype=float)
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v_nominal))):
            return 0.0, 0.0, -1
        r_a, r_b, J_a, J_b = self._kinematics.evaluate(q)
        result = ssm_speed_scaling(r_a, r_b, J_a, J_b, self._radii, v_nominal, keypoints,
                                   reaction, self._stop_time, self._config)
        segment = result.binding[0] if result.binding is not None else -1
        delay = self._config.restart_delay
        if stopped and delay > 0.0 and result.delta > 0.0:
            later = ssm_speed_scaling(r_a, r_b, J_a, J_b, self._radii, v_nominal, keypoints,
                                      reaction + delay, self._stop_time, self._config)
            if not later.delta > 0.0:
                return 0.0, result.min_distance, segment
        return result.delta, result.min_distance, segment

    def _update(self, context, discrete_state):
        stopped = not context.get_discrete_state(self._state).GetAtIndex(DELTA) > 0.0
        try:
            delta, distance, segment = self._scaling(context, stopped)
        except Exception:  # noqa: BLE001 - fail safe: any trouble stops the robot
            delta, distance, segment = 0.0, 0.0, -1
        if not np.isfinite(delta):
            delta = 0.0
        discrete_state.get_mutable_vector(self._state).SetFromVector(
            [min(max(delta, 0.0), 1.0), distance, float(segment)])
