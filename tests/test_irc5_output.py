"""Irc5Output in a Simulator, against the simulated IRC5 on loopback."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from test_irc5_simulated import cyclic_path, wait_for

from hrc_drake.irc5.client import Irc5ClientConfig
from hrc_drake.irc5.simulated import SimulatedIrc5, SimulatedIrc5Config
from hrc_drake.robot.braking import BrakingConfig
from hrc_drake.systems.irc5_output import Irc5Output

SIM = SimulatedIrc5Config(
    watchdog=0.15,
    duration=20.0,
    braking=BrakingConfig(latency=0.04, stop_time=0.1, resume_time=0.2),
)


def make_output(port: int, path, period: float = 0.02) -> Irc5Output:
    return Irc5Output(Irc5ClientConfig(port=port), path, period)


def run_realtime(system: Irc5Output, delta: float, duration: float):
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    system.get_input_port().FixValue(context, [delta])
    simulator.set_target_realtime_rate(1.0)
    simulator.AdvanceTo(duration)
    return simulator, context


def test_ports_and_initial_outputs():
    path = cyclic_path()
    system = make_output(50321, path)
    assert system.get_input_port().get_name() == "commanded_override"
    context = system.CreateDefaultContext()
    link = system.GetOutputPort("link_state").Eval(context)
    assert link[0] == 0.0 and np.isinf(link[1])
    assert np.all(np.isnan(system.GetOutputPort("measured_q").Eval(context)))
    assert system.GetOutputPort("reported_tau_is_new").Eval(context) is False
    np.testing.assert_array_equal(system.GetOutputPort("reported_tau").Eval(context), [0.0])
    system.close()
    with pytest.raises(ValueError, match="irc5.period"):
        make_output(50321, path, period=0.0)


def test_sends_delta_and_resynchronises_tau_from_the_reported_joints():
    path = cyclic_path()
    with SimulatedIrc5(path, SIM) as sim:
        system = make_output(sim.port, path)
        simulator, context = run_realtime(system, 0.6, 0.8)
        assert sim.status().received_override == pytest.approx(0.6)
        link = system.GetOutputPort("link_state").Eval(context)
        assert link[0] == 1.0 and link[1] < 0.5  # a reply within the reply timeout
        assert link[2] == pytest.approx(0.6, abs=0.01)
        # Stop the robot so the PC's view and the controller's can be compared exactly.
        system.get_input_port().FixValue(context, [0.0])
        simulator.AdvanceTo(1.4)
        status = sim.status()
        assert status.applied_override == 0.0 and status.tau > 0.2
        link = system.GetOutputPort("link_state").Eval(context)
        measured_q = system.GetOutputPort("measured_q").Eval(context)
        reported_tau = system.GetOutputPort("reported_tau").Eval(context)
        assert link[2] == 0.0 and link[3] < 1e-3
        np.testing.assert_allclose(measured_q, status.q, atol=np.radians(0.006))
        assert system.GetOutputPort("reported_tau_is_new").Eval(context) is True
        assert reported_tau[0] == pytest.approx(status.tau, abs=1e-3)
        system.close()
        assert wait_for(lambda: not sim.status().connected)
        assert sim.status().received_override == 0.0


def test_close_sends_zero_and_is_idempotent():
    path = cyclic_path()
    with SimulatedIrc5(path, SIM) as sim:
        with make_output(sim.port, path) as system:
            run_realtime(system, 0.5, 0.3)
            assert sim.status().last_command == 0.5
        system.close()
        assert wait_for(lambda: not sim.status().connected)
        assert sim.status().last_command == 0.0


EXIT_WITHOUT_CLOSE = """
import sys
from pydrake.systems.analysis import Simulator
from hrc_drake.irc5.client import Irc5ClientConfig
from hrc_drake.systems.irc5_output import Irc5Output
from test_irc5_simulated import cyclic_path

system = Irc5Output(Irc5ClientConfig(port=int(sys.argv[1])), cyclic_path(), 0.02)
simulator = Simulator(system)
system.get_input_port().FixValue(simulator.get_mutable_context(), [0.7])
simulator.set_target_realtime_rate(1.0)
simulator.AdvanceTo(0.3)
print("exiting without close()")
"""


def test_interpreter_exit_sends_zero():
    path = cyclic_path()
    with SimulatedIrc5(path, SIM) as sim:
        done = subprocess.run(
            [sys.executable, "-c", EXIT_WITHOUT_CLOSE, str(sim.port)],
            cwd=Path(__file__).parent,
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert done.returncode == 0, done.stderr
        assert wait_for(lambda: not sim.status().connected)
        status = sim.status()
    assert status.accepted > 1 and status.last_command == 0.0


def test_without_a_controller_the_link_reads_disconnected():
    path = cyclic_path()
    with SimulatedIrc5(path, SIM) as sim:
        port = sim.port
    system = make_output(port, path)
    _, context = run_realtime(system, 1.0, 0.2)
    link = system.GetOutputPort("link_state").Eval(context)
    assert link[0] == 0.0 and np.isinf(link[1])
    assert system.GetOutputPort("reported_tau_is_new").Eval(context) is False
    assert system.client.state.faults >= 1
    system.close()


def test_trajectory_source_follows_the_controller_not_its_own_delta():
    """The PC plays its path at delta = 1 but sends 0.3: synced, it moves at 0.3."""
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    from hrc_drake.systems.trajectory_source import TimeScaledTrajectorySource

    path = cyclic_path()
    with SimulatedIrc5(path, SIM) as sim:
        builder = DiagramBuilder()
        output = builder.AddSystem(make_output(sim.port, path))
        source = builder.AddSystem(TimeScaledTrajectorySource(path, 0.004))
        sent = builder.AddSystem(ConstantVectorSource([0.3]))
        own = builder.AddSystem(ConstantVectorSource([1.0]))
        builder.Connect(sent.get_output_port(), output.get_input_port())
        builder.Connect(own.get_output_port(), source.GetInputPort("applied_override"))
        for name in ("reported_tau", "reported_tau_is_new"):
            builder.Connect(output.GetOutputPort(name), source.GetInputPort(name))
        diagram = builder.Build()
        simulator = Simulator(diagram)
        simulator.set_target_realtime_rate(1.0)
        simulator.AdvanceTo(1.0)
        context = source.GetMyContextFromRoot(simulator.get_context())
        tau = source.GetOutputPort("tau").Eval(context)[0]
        controller_tau = sim.status().tau
        output.close()
    # Unsynced it would be at 1.0; the controller, with latency and ramp, is below 0.3.
    assert controller_tau < 0.3
    assert abs(tau - controller_tau) < 0.02


def test_network_io_happens_in_the_publish_event_only():
    """The update latches the command and copies what arrived; the publish event sends."""
    path = cyclic_path()
    system = make_output(50321, path)  # nobody listens: the exchanges fail, harmlessly
    sent = []
    exchange = system.client.update
    system.client.update = lambda percent: sent.append(percent) or exchange(percent)
    context = system.CreateDefaultContext()
    system.get_input_port().FixValue(context, [0.4])
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    assert sent == []  # no I/O in the update
    simulator = Simulator(system, context)
    simulator.AdvanceTo(0.02)
    assert sent and sent[-1] == pytest.approx(40.0)  # the latched command went out
    system.close()
