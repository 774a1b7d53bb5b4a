import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from hrc_drake.human.poses import HumanConfigurations
from hrc_drake.systems.human_pose_source import PiecewiseLinearMotion, ScriptedHumanPoseSource


def walk():
    start, end = np.zeros(12), np.zeros(12)
    end[0], end[3] = 3.0, 0.5
    return PiecewiseLinearMotion([1.0, 4.0], [start, end])


def test_motion_interpolates_and_clamps():
    motion = walk()
    assert motion(0.0)[0] == 0.0
    assert motion(2.5)[0] == pytest.approx(1.5)
    assert motion(2.5)[3] == pytest.approx(0.25)
    assert motion(10.0)[0] == 3.0
    np.testing.assert_allclose(motion.rates()[0, [0, 3]], [1.0, 0.5 / 3.0])


def test_motion_rejects_bad_scripts():
    with pytest.raises(ValueError, match="increasing"):
        PiecewiseLinearMotion([1.0, 1.0], np.zeros((2, 12)))
    with pytest.raises(ValueError, match="shape"):
        PiecewiseLinearMotion([1.0], np.zeros((1, 11)))
    with pytest.raises(ValueError, match="finite"):
        PiecewiseLinearMotion([0.0, np.nan], np.zeros((2, 12)))


def test_ports():
    source = ScriptedHumanPoseSource([walk()], 1 / 30, 0.05)
    assert source.get_output_port(0).get_name() == "measured_configurations"
    assert source.get_output_port(1).get_name() == "true_configurations"
    assert source.num_input_ports() == 0


class PoseRecorder(LeafSystem):
    """Records what the pose source delivers, at a fine period."""

    def __init__(self, period):
        super().__init__()
        self.DeclareAbstractInputPort("measured_configurations", _abstract_poses())
        self.DeclareVectorInputPort("true_configurations", 12)
        # The offset keeps recording times off the sensor grid, away from ties.
        self.DeclarePeriodicPublishEvent(period, 0.0011, self._record)
        self.rows = []

    def _record(self, context):
        poses = self.get_input_port(0).Eval(context)
        true = self.get_input_port(1).Eval(context)
        self.rows.append((context.get_time(), poses.times[0], poses.configurations[0, 0], true[0]))


def _abstract_poses():
    from pydrake.common.value import AbstractValue

    return AbstractValue.Make(HumanConfigurations())


@settings(deadline=None, max_examples=6)
@given(st.sampled_from([1 / 30, 0.05, 0.1]), st.floats(0.0, 0.2))
def test_latency_and_sample_rate_are_exact(sensor_period, latency):
    builder = DiagramBuilder()
    source = builder.AddSystem(ScriptedHumanPoseSource([walk()], sensor_period, latency))
    recorder = builder.AddSystem(PoseRecorder(0.0025))
    builder.Connect(source.get_output_port(0), recorder.get_input_port(0))
    builder.Connect(source.get_output_port(1), recorder.get_input_port(1))
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(1.3)
    motion = walk()
    for t, measured, x, true_x in recorder.rows:
        delivery = np.floor(t / sensor_period) * sensor_period
        assert measured == pytest.approx(delivery - latency, abs=1e-9)
        assert x == pytest.approx(motion(measured)[0], abs=1e-9)
        assert true_x == pytest.approx(motion(t)[0], abs=1e-9)


def test_several_humans_keep_their_ids():
    source = ScriptedHumanPoseSource([walk(), walk()], 0.1, 0.0, ids=("a", "b"))
    context = source.CreateDefaultContext()
    poses = source.get_output_port(0).Eval(context)
    assert poses.ids == ("a", "b") and poses.valid
    assert poses.configurations.shape == (2, 12)
    assert source.get_output_port(1).Eval(context).shape == (24,)
    with pytest.raises(ValueError, match="one id"):
        ScriptedHumanPoseSource([walk()], 0.1, 0.0, ids=("a", "b"))


def test_rejects_bad_rates():
    with pytest.raises(ValueError, match="sensor_period"):
        ScriptedHumanPoseSource([walk()], 0.0, 0.0)
    with pytest.raises(ValueError, match="latency"):
        ScriptedHumanPoseSource([walk()], 0.1, -0.1)
