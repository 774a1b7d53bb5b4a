"""The controller's response to a commanded speed override, as a Drake system.

The scaling LP commands delta; the robot moves at the override the controller
has actually applied. This system sits between the two so the simulated robot
moves as the IRC5 would: the command waits in a delay line for the
controller's latency, then the applied value follows it at the ramp rates of
``hrc_drake.robot.braking.step_override``.
"""

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from hrc_drake.robot.braking import BrakingConfig, step_override


class ControllerResponse(LeafSystem):
    """Delay line plus rate-limited ramp from commanded to applied speed scaling.

    The discrete state is ``[applied, c_{k-n}, ..., c_{k-1}]`` with
    ``n = config.delay_steps(period)``: a command read at step ``k`` is the
    target of the ramp from step ``k + n`` on, so it acts exactly
    ``n * period`` (the latency rounded up to whole periods) later. The robot
    starts at ``initial_applied`` (default 0: it ramps up to speed) and the
    delay line starts filled with it.

    .. pydrake_system::

        name: ControllerResponse
        input_ports:
        - commanded_override
        output_ports:
        - applied_override
        - controller_state

    ``controller_state`` is the whole state ``[applied, c_{k-n}, ..., c_{k-1}]``: what the
    speed scaling needs to know of the motion already committed (no new command acts
    before the ones waiting in the line).
    """

    def __init__(self, config: BrakingConfig, period: float, initial_applied: float = 0.0):
        super().__init__()
        config.validate("braking")
        if not (np.isfinite(period) and period > 0.0):
            raise ValueError(f"ControllerResponse period must be > 0, got {period!r}")
        if not 0.0 <= initial_applied <= 1.0:
            raise ValueError(f"initial_applied must be in [0, 1], got {initial_applied!r}")
        self._config = config
        self._period = period
        self.delay_steps = config.delay_steps(period)
        self.DeclareVectorInputPort("commanded_override", 1)
        state = np.full(1 + self.delay_steps, initial_applied)
        self._state = self.DeclareDiscreteState(state)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareVectorOutputPort(
            "applied_override", BasicVector(1), self._calc_applied, {self.xd_ticket()}
        )
        self.DeclareStateOutputPort("controller_state", self._state)

    def _calc_applied(self, context, output):
        output.SetAtIndex(0, context.get_discrete_state(self._state).GetAtIndex(0))

    def _update(self, context, discrete_state):
        state = context.get_discrete_state(self._state).get_value()
        command = float(self.get_input_port(0).Eval(context)[0])
        applied = state[0]
        line = state[1:]
        delayed = line[0] if self.delay_steps else command
        new_state = np.empty_like(state)
        new_state[0] = step_override(applied, delayed, self._period, self._config)
        if self.delay_steps:
            new_state[1:-1] = line[1:]
            new_state[-1] = command
        discrete_state.get_mutable_vector(self._state).SetFromVector(new_state)
