"""A stop zone (a laser scanner's protective field) as a Drake system, in place of ``SpeedScaling``.

Delta is 0 while any tracked keypoint is inside the zone, a vertical cylinder of radius R
about the robot base's axis (``hrc_drake.safety.zone``), and 1 once every keypoint is outside;
the controller's braking and resume ramps do the rest. No hysteresis: the issue's zone is
"0 while inside, 1 once clear", as a scanner field without a restart delay.
"""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from hrc_drake.human.model import HumanModel
from hrc_drake.human.poses import HumanConfigurations
from hrc_drake.safety.zone import zone_speed_scaling
from hrc_drake.systems.ssm_speed_scaling import HumanKeypoints


class ZoneSpeedScaling(LeafSystem):
    """Delta 0 while any keypoint is within ``radius`` of the vertical axis at ``axis_xy``.

    ``radius`` covers a measurement up to ``covered_age`` seconds old (the part of the
    stopping time T in R = reach + v_h T + C that is not the controller's own braking); an
    older measurement (a body that left tracking) grows the zone by ``human_speed`` times the
    excess, as far as the person may have walked since.

    Discrete state ``[delta, min_distance]``, updated every ``period`` from t = 0, starting at
    delta 0. ``min_distance``: the nearest keypoint's horizontal distance to the axis less the
    (grown) radius, floored at 0 (m; inf with nobody). ``binding``: always -1, -1, -1.

    Fail safe: invalid poses, a measurement from the future, an unconnected input, non-finite
    keypoints or any exception give delta = 0.

    .. pydrake_system::

        name: ZoneSpeedScaling
        input_ports:
        - measured_configurations
        output_ports:
        - commanded_override
        - min_distance
        - binding
    """

    def __init__(self, model: HumanModel, radius: float, axis_xy, period: float,
                 human_speed: float, covered_age: float, future_tolerance: float = 1e-3):
        super().__init__()
        values = (radius, period, human_speed, covered_age)
        if not all(np.isfinite(v) and v >= 0.0 for v in values) or period <= 0.0:
            raise ValueError(f"ZoneSpeedScaling: radius, human_speed, covered_age must be >= 0 "
                             f"and period > 0, got {values!r}")
        self.radius = float(radius)
        self._axis = np.asarray(axis_xy, dtype=float)[:2]
        self._human_speed = float(human_speed)
        self._covered_age = float(covered_age)
        self._future_tolerance = float(future_tolerance)
        self._keypoints = HumanKeypoints(model)
        self.DeclareAbstractInputPort("measured_configurations",
                                      AbstractValue.Make(HumanConfigurations()))
        self._state = self.DeclareDiscreteState(np.array([0.0, 0.0]))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        ticket = {self.xd_ticket()}
        for index, name in enumerate(("commanded_override", "min_distance")):
            self.DeclareVectorOutputPort(name, BasicVector(1), self._output(index), ticket)
        self.DeclareVectorOutputPort("binding", BasicVector(3),
                                     lambda context, output: output.SetFromVector([-1.0] * 3))

    def _output(self, index: int):
        def calc(context, output):
            output.SetAtIndex(0, context.get_discrete_state(self._state).GetAtIndex(index))
        return calc

    def _scaling(self, context) -> tuple[float, float]:
        port = self.get_input_port(0)
        if not port.HasValue(context):
            return 0.0, 0.0
        poses = port.Eval(context)
        if not isinstance(poses, HumanConfigurations) or not poses.valid:
            return 0.0, 0.0
        now = context.get_time()
        if np.any(poses.times > now + self._future_tolerance):
            return 0.0, 0.0
        keypoints, times = self._keypoints(poses)
        if keypoints.shape[0] == 0:
            return 1.0, float("inf")
        stale = float(np.max(now - times)) - self._covered_age
        radius = self.radius + self._human_speed * max(stale, 0.0)
        return zone_speed_scaling(keypoints, self._axis, radius)

    def _update(self, context, discrete_state):
        try:
            delta, margin = self._scaling(context)
        except Exception:  # noqa: BLE001 - fail safe: any trouble stops the robot
            delta, margin = 0.0, 0.0
        discrete_state.get_mutable_vector(self._state).SetFromVector([delta, margin])
