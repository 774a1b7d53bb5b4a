"""The real-time plumbing: thread pinning, the step gate, the slots, background perception,
the streamed log."""

import threading
import time

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from hrc_drake.human import HumanConfigurations, HumanModel, Occupancy
from hrc_drake.human.polytope import Polytope
from hrc_drake.realtime import STEP_GATE, LatestSlot, StepGate, collect_garbage, pin_threads
from hrc_drake.robot.irb140 import make_irb140_plant
from hrc_drake.robot.segments import SegmentKinematics, load_segments
from hrc_drake.systems.background_occupancy import BackgroundOccupancyPredictor
from hrc_drake.systems.occupancy_predictor import OccupancyPredictor
from hrc_drake.systems.run_logger import RunLogger

MODEL = HumanModel()
TS, PERIOD = 0.5, 0.02


def neutral(x=0.0):
    p = np.zeros(12)
    p[0] = x
    p[7] = p[11] = np.pi
    return p


def test_pin_threads_refuses_once_numpy_is_loaded():
    assert not pin_threads()  # numpy is imported by now: too late to change its BLAS


def test_slot_keeps_only_the_newest_value():
    slot = LatestSlot()
    assert slot.get() is None
    slot.put(1)
    slot.put(2)
    assert slot.get() == 2


def test_gate_holds_a_thread_off_while_a_step_runs():
    gate = StepGate()
    progress = []
    done = threading.Event()

    def work():
        gate.hold_off_steps()
        while not done.is_set():
            _package_call(progress)

    thread = threading.Thread(target=work, daemon=True)
    thread.start()
    time.sleep(0.05)
    with gate.stepping():
        time.sleep(0.01)  # let the worker reach its next package call
        held = len(progress)
        time.sleep(0.1)
        during = len(progress) - held
    time.sleep(0.05)
    after = len(progress) - held - during
    done.set()
    thread.join(timeout=1.0)
    assert during <= 2, f"the worker went on {during} times during the step"
    assert after > 10, "the worker did not resume after the step"


def _package_call(progress):
    """A call into hrc_drake, where the gate makes a held-off thread wait."""
    progress.append(LatestSlot().get())


def test_collect_garbage_runs_between_steps():
    collect_garbage()  # never raises, with or without garbage


def test_background_prediction_matches_a_synchronous_one_with_the_lag_added():
    lag = 2 * PERIOD
    system = BackgroundOccupancyPredictor(MODEL, TS, PERIOD, max_lag=lag)
    reference = OccupancyPredictor(MODEL, TS, PERIOD + lag)
    poses = HumanConfigurations(np.array([neutral(2.0)]), np.array([0.0]), ("worker",))
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    system.get_input_port(0).FixValue(context, poses)
    try:
        simulator.Initialize()
        occupancy = system.GetOutputPort("occupancy").Eval(context)
        expected = reference.predict(poses, 0.0)
        assert occupancy.valid
        assert occupancy.horizon == pytest.approx(expected.horizon)
        assert occupancy.horizon == pytest.approx(TS + PERIOD + lag)
        for got, want in zip(occupancy.polytopes, expected.polytopes, strict=True):
            np.testing.assert_allclose(got.vertices, want.vertices)
        # At wall-clock rate the worker keeps up: later updates stay valid and fresh.
        for k in range(1, 6):
            time.sleep(PERIOD)
            simulator.AdvanceTo(k * PERIOD)
        occupancy = system.GetOutputPort("occupancy").Eval(context)
        assert occupancy.valid
        assert occupancy.slices[-1].time >= 5 * PERIOD + TS + PERIOD - 1e-9
    finally:
        system.close()


def test_a_worker_that_falls_behind_stops_the_robot():
    system = BackgroundOccupancyPredictor(MODEL, TS, PERIOD)
    poses = HumanConfigurations(np.array([neutral(2.0)]), np.array([0.0]), ("worker",))
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    system.get_input_port(0).FixValue(context, poses)
    simulator.Initialize()
    system.close()  # the worker is gone: nothing newer than t = 0 arrives
    # An update at t is applied as the simulator leaves t: after AdvanceTo(3 P) the
    # newest update is at 2 P, a lag of 2 periods, still within max_lag (2 periods).
    simulator.AdvanceTo(3 * PERIOD)
    assert system.GetOutputPort("occupancy").Eval(context).valid
    simulator.AdvanceTo(4 * PERIOD)  # the update at 3 P: lag 3 periods, too old
    occupancy = system.GetOutputPort("occupancy").Eval(context)
    assert not occupancy.valid


def test_max_lag_below_one_period_is_an_error():
    with pytest.raises(ValueError, match="max_lag"):
        BackgroundOccupancyPredictor(MODEL, TS, PERIOD, max_lag=0.5 * PERIOD)


def test_streamed_log_equals_the_kept_one(tmp_path):
    kinematics = SegmentKinematics(make_irb140_plant(), load_segments(), 0.05)
    logs = []
    for stream in (False, True):
        logger = RunLogger(kinematics, 0.004, ("worker",), ("fence",))
        if stream:
            logger.stream_to(tmp_path / "log.csv")
        context = logger.CreateDefaultContext()
        occupancy = Occupancy((Polytope("forearm_left", np.eye(3), human=0),), 0.6)
        for k, binding in enumerate([[1, 0, 2], [3, 1, -1], [-1, -1, -1]]):
            context.SetTime(0.1 * k)
            values = {"commanded_override": [0.5], "applied_override": [0.25],
                      "min_distance": [0.7], "binding": binding,
                      "q": [0.1, 0.2, 0.3 * k, 0.0, 1.0, 0.0], "v": [1.0, 0, 0, 0, 0, 0],
                      "tau": [1.5 + k], "cycles": [2.0], "occupancy": occupancy,
                      "true_configurations": np.arange(12.0) + k}
            for name, value in values.items():
                logger.GetInputPort(name).FixValue(context, value)
            logger.ForcedPublish(context)
        logs.append(logger.log(context))
        if stream:
            assert logger.snapshots(context) == []  # nothing kept in memory
            assert logger._memory_of(context).rows == []
            logger.close_stream()
    kept, streamed = logs
    for name in ("time", "tau", "tcp_speed", "binding_slice", "q", "human_configurations"):
        np.testing.assert_allclose(streamed[name], kept[name], rtol=1e-8)
    assert list(streamed["binding_limb"]) == list(kept["binding_limb"])
    assert streamed["human_names"] == kept["human_names"]


def test_the_process_gate_is_open_outside_a_runner():
    assert STEP_GATE.wait_idle(timeout=0.0)


def test_background_pose_source_fits_off_the_step_and_times_out_when_frames_stop():
    from hrc_drake.systems.live_pose_source import LiveHumanPoseSource
    from hrc_drake.tracking.frames import FrameValidator, encode_frame

    class Receiver:  # frames queued by the test, validated on the monotonic clock
        def __init__(self):
            self.validator, self.lines, self.rejected = FrameValidator(), [], 0

        def poll(self):
            lines, self.lines = self.lines, []
            return [self.validator.parse(line, time.monotonic()) for line in lines]

    receiver = Receiver()
    period = 1.0 / 30.0
    source = LiveHumanPoseSource(receiver, MODEL, period, background=True)
    simulator = Simulator(source)
    context = simulator.get_mutable_context()
    keypoints = MODEL.keypoints(neutral(1.5))
    source.warm_up([keypoints])  # the fit's kernels loaded (run alone, the first fit is slow)
    try:
        for k in range(1, 16):
            receiver.lines.append(encode_frame(time.time(), 3, keypoints))
            time.sleep(period)
            simulator.AdvanceTo(k * period)
        poses = source.GetOutputPort("measured_configurations").Eval(context)
        assert poses.valid and poses.ids == (3,)
        assert poses.times[0] <= context.get_time()  # on the diagram clock, not ahead
        np.testing.assert_allclose(poses.configurations[0][:2], [1.5, 0.0], atol=0.02)
        assert len(source.compute_times) > 0
        for k in range(16, 30):  # no more frames: stale after the timeout (0.25 s)
            time.sleep(period)
            simulator.AdvanceTo(k * period)
        assert not source.GetOutputPort("measured_configurations").Eval(context).valid
    finally:
        source.close()


def test_a_late_prediction_is_kept_for_the_certificate_when_asked():
    system = BackgroundOccupancyPredictor(MODEL, TS, PERIOD, keep_late=True)
    poses = HumanConfigurations(np.array([neutral(2.0)]), np.array([0.0]), ("worker",))
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    system.get_input_port(0).FixValue(context, poses)
    simulator.Initialize()
    first = system.GetOutputPort("occupancy").Eval(context)
    system.close()
    simulator.AdvanceTo(6 * PERIOD)  # 5 periods late: kept, its slice times unchanged
    late = system.GetOutputPort("occupancy").Eval(context)
    assert late.valid and system.late_updates > 0
    assert [s.time for s in late.slices] == [s.time for s in first.slices]
