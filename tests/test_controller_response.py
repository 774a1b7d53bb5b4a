import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

from hrc_drake.robot.braking import BrakingConfig, step_override
from hrc_drake.systems.controller_response import ControllerResponse

PERIOD = 0.004


def step_system(system, context, command):
    system.get_input_port(0).FixValue(context, [command])
    updated = system.EvalUniquePeriodicDiscreteUpdate(context)
    context.SetDiscreteState(updated.get_vector().get_value().copy())
    return system.get_output_port(0).Eval(context)[0]


def test_ports_and_delay_steps():
    system = ControllerResponse(BrakingConfig(latency=0.1), PERIOD)
    assert system.get_input_port(0).get_name() == "commanded_override"
    assert system.get_output_port(0).get_name() == "applied_override"
    assert system.delay_steps == 25


def test_command_acts_exactly_delay_steps_later():
    config = BrakingConfig(latency=0.02, stop_time=0.3, resume_time=0.5)
    system = ControllerResponse(config, PERIOD, initial_applied=1.0)
    context = system.CreateDefaultContext()
    applied = [step_system(system, context, 0.0) for _ in range(10)]
    # Five steps of delay: the applied value holds, then ramps down at 1/stop_time.
    np.testing.assert_allclose(applied[:5], 1.0)
    assert applied[5] == pytest.approx(1.0 - PERIOD / config.stop_time)


def test_zero_latency_follows_step_override():
    config = BrakingConfig(latency=0.0, stop_time=0.2, resume_time=0.4)
    system = ControllerResponse(config, PERIOD)
    context = system.CreateDefaultContext()
    expected = 0.0
    for command in [1.0, 1.0, 0.3, 0.0, 0.7, 1.0]:
        expected = step_override(expected, command, PERIOD, config)
        assert step_system(system, context, command) == pytest.approx(expected)


@settings(deadline=None, max_examples=25)
@given(
    st.lists(st.floats(0.0, 1.0), min_size=1, max_size=60),
    st.integers(0, 8),
)
def test_matches_delayed_reference(commands, delay):
    config = BrakingConfig(latency=delay * PERIOD, stop_time=0.1, resume_time=0.2)
    system = ControllerResponse(config, PERIOD, initial_applied=0.5)
    context = system.CreateDefaultContext()
    padded = [0.5] * delay + commands
    expected = 0.5
    for k, command in enumerate(commands):
        expected = step_override(expected, padded[k], PERIOD, config)
        assert step_system(system, context, command) == pytest.approx(expected)


def test_stops_within_latency_plus_stop_time_in_a_simulation():
    config = BrakingConfig(latency=0.1, stop_time=0.3, resume_time=0.5)
    builder = DiagramBuilder()
    command = builder.AddSystem(ConstantVectorSource([0.0]))
    response = builder.AddSystem(ControllerResponse(config, PERIOD, initial_applied=1.0))
    builder.Connect(command.get_output_port(), response.get_input_port(0))
    logger = builder.AddSystem(VectorLogSink(1, PERIOD))
    builder.Connect(response.get_output_port(0), logger.get_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.6)
    log = logger.FindLog(simulator.get_context())
    times, values = log.sample_times(), log.data()[0]
    assert np.all(values[times <= 0.1 - 1e-9] == 1.0)
    assert np.all(values[times >= config.time_to_stop() + 1e-9] == 0.0)


def test_rejects_bad_configuration():
    with pytest.raises(ValueError, match="period"):
        ControllerResponse(BrakingConfig(), 0.0)
    with pytest.raises(ValueError, match="braking.latency"):
        ControllerResponse(BrakingConfig(latency=-1.0), PERIOD)
    with pytest.raises(ValueError, match="initial_applied"):
        ControllerResponse(BrakingConfig(), PERIOD, initial_applied=2.0)
