"""TimeScaledTrajectorySource: the path stays, only the speed along it changes."""

import logging
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput
from pydrake.trajectories import PiecewisePolynomial

from hrc_drake.robot.path import load_path_config, make_path
from hrc_drake.systems.trajectory_source import TimeScaledTrajectorySource, clamp_override

PERIOD = 0.01


@pytest.fixture(scope="module")
def path():
    return make_path(load_path_config())


def make(path, delta, **kwargs):
    source = TimeScaledTrajectorySource(path, PERIOD, **kwargs)
    context = source.CreateDefaultContext()
    source.GetInputPort("applied_override").FixValue(context, [delta])
    return source, context


def step(source, context, count=1):
    for _ in range(count):
        update = source.EvalUniquePeriodicDiscreteUpdate(context)
        context.SetDiscreteState(update.get_vector().value())


def out(source, context, name):
    return source.GetOutputPort(name).Eval(context)


def test_ports_and_initial_outputs(path):
    source, context = make(path, 1.0, initial_tau=2.2)
    assert [source.get_input_port(i).get_name() for i in range(3)] == [
        "applied_override", "reported_tau", "reported_tau_is_new"]
    np.testing.assert_allclose(out(source, context, "tau"), [2.2])
    np.testing.assert_allclose(out(source, context, "q"), path.value(2.2).ravel())
    np.testing.assert_allclose(
        out(source, context, "v_nominal"), path.derivative(1).value(2.2).ravel()
    )
    np.testing.assert_allclose(out(source, context, "v"), np.zeros(6))  # nothing applied yet
    assert source.period == PERIOD


def test_no_direct_feedthrough_so_the_scaling_can_be_fed_back(path):
    source = TimeScaledTrajectorySource(path, PERIOD)
    for i in range(source.num_input_ports()):
        for j in range(source.num_output_ports()):
            assert not source.HasDirectFeedthrough(i, j)


def test_delta_zero_holds_still(path):
    source, context = make(path, 0.0, initial_tau=1.0)
    q0 = out(source, context, "q").copy()
    step(source, context, 50)
    np.testing.assert_allclose(out(source, context, "q"), q0)
    np.testing.assert_allclose(out(source, context, "v"), np.zeros(6))
    assert np.linalg.norm(out(source, context, "v_nominal")) > 0.1  # direction still known


def test_delta_half_halves_the_speed(path):
    full, full_context = make(path, 1.0, initial_tau=1.0)
    half, half_context = make(path, 0.5, initial_tau=1.0)
    step(full, full_context, 20)
    step(half, half_context, 40)
    np.testing.assert_allclose(out(half, half_context, "tau"), [1.2])
    np.testing.assert_allclose(out(half, half_context, "q"), out(full, full_context, "q"))
    np.testing.assert_allclose(out(half, half_context, "v"), 0.5 * out(full, full_context, "v"))
    np.testing.assert_allclose(out(half, half_context, "played_override"), [0.5])


@pytest.mark.parametrize(
    "value, applied", [(1.5, 1.0), (-0.2, 0.0), (math.nan, 0.0), (math.inf, 0.0), (-math.inf, 0.0)]
)
def test_out_of_range_is_clamped_and_reported(path, value, applied, caplog):
    source, context = make(path, value, initial_tau=1.0)
    with caplog.at_level(logging.WARNING):
        step(source, context, 3)
    np.testing.assert_allclose(out(source, context, "played_override"), [applied])
    np.testing.assert_allclose(out(source, context, "override_clamped"), [1.0])
    np.testing.assert_allclose(out(source, context, "tau"), [1.0 + 3 * applied * PERIOD])
    warnings = [r for r in caplog.records if "applied_override" in r.getMessage()]
    assert len(warnings) == 1  # logged once, not every period


def test_in_range_is_not_reported(path):
    source, context = make(path, 0.7)
    step(source, context)
    np.testing.assert_allclose(out(source, context, "override_clamped"), [0.0])
    assert clamp_override(1.0) == (1.0, False) and clamp_override(0.0) == (0.0, False)


def test_cyclic_wraps_and_counts_cycles(path):
    period = path.end_time()
    source, context = make(path, 1.0, initial_tau=period - 0.025)
    step(source, context, 5)
    np.testing.assert_allclose(out(source, context, "tau"), [0.025], atol=1e-12)
    np.testing.assert_allclose(out(source, context, "cycles"), [1.0])
    np.testing.assert_allclose(out(source, context, "q"), path.value(0.025).ravel())
    wrapped = TimeScaledTrajectorySource(path, PERIOD, initial_tau=-1.0)
    np.testing.assert_allclose(
        out(wrapped, wrapped.CreateDefaultContext(), "tau"), [period - 1.0], atol=1e-12
    )


def test_non_cyclic_stops_at_the_end():
    line = PiecewisePolynomial.FirstOrderHold([0.0, 1.0], np.array([[0.0, 1.0]]))
    source, context = make(line, 1.0, cyclic=False, initial_tau=0.97)
    step(source, context, 10)
    np.testing.assert_allclose(out(source, context, "tau"), [1.0])
    np.testing.assert_allclose(out(source, context, "cycles"), [0.0])
    np.testing.assert_allclose(out(source, context, "q"), [1.0])


def test_reported_tau_resets_only_when_new(path):
    source, context = make(path, 1.0, initial_tau=1.0)
    sync, is_new = source.GetInputPort("reported_tau"), source.GetInputPort("reported_tau_is_new")
    sync.FixValue(context, [5.0])
    step(source, context)  # reported_tau_is_new not connected: reported_tau alone is ignored
    np.testing.assert_allclose(out(source, context, "tau"), [1.0 + PERIOD])
    is_new.FixValue(context, AbstractValue.Make(False))
    step(source, context)
    np.testing.assert_allclose(out(source, context, "tau"), [1.0 + 2 * PERIOD])
    is_new.FixValue(context, AbstractValue.Make(True))
    step(source, context)
    np.testing.assert_allclose(out(source, context, "tau"), [5.0])
    sync.FixValue(context, [math.nan])
    step(source, context)
    np.testing.assert_allclose(out(source, context, "tau"), [5.0])
    np.testing.assert_allclose(out(source, context, "v"), np.zeros(6))


def test_bad_arguments_are_refused(path):
    with pytest.raises(ValueError, match="period must be > 0"):
        TimeScaledTrajectorySource(path, 0.0)
    with pytest.raises(ValueError, match="initial_tau must be finite"):
        TimeScaledTrajectorySource(path, PERIOD, initial_tau=math.nan)


def test_simulator_advances_tau_by_delta_times_time(path):
    builder = DiagramBuilder()
    source = builder.AddSystem(TimeScaledTrajectorySource(path, PERIOD))
    scaling = builder.AddSystem(ConstantVectorSource([0.5]))
    builder.Connect(scaling.get_output_port(), source.GetInputPort("applied_override"))
    logger = LogVectorOutput(source.GetOutputPort("tau"), builder, PERIOD)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(1.0)
    log = logger.FindLog(simulator.get_context())
    np.testing.assert_allclose(log.data()[0], 0.5 * log.sample_times(), atol=1e-12)


@settings(deadline=None, max_examples=30)
@given(
    history=st.lists(st.one_of(st.floats(-0.5, 1.5), st.just(math.nan)), min_size=1, max_size=200)
)
def test_any_delta_history_stays_on_the_path(path, history):
    source, context = make(path, 0.0, initial_tau=7.0)  # near the end: histories wrap
    port = source.GetInputPort("applied_override")
    expected = 7.0
    for value in history:
        port.FixValue(context, [value])
        step(source, context)
        expected += (min(max(value, 0.0), 1.0) if math.isfinite(value) else 0.0) * PERIOD
        tau = out(source, context, "tau")[0]
        # Same q at the same tau, whatever the speed was on the way.
        np.testing.assert_allclose(out(source, context, "q"), path.value(tau).ravel(), atol=1e-12)
        np.testing.assert_allclose(
            out(source, context, "v"),
            path.derivative(1).value(tau).ravel() * out(source, context, "played_override"),
            atol=1e-12,
        )
    cycles = out(source, context, "cycles")[0]
    np.testing.assert_allclose(cycles * path.end_time() + tau, expected, atol=1e-9)
