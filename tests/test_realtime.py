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
from hrc_drake.systems import run_logger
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


def record(logger, context, k, binding=(1, 0, 2)):
    """One logged step ``k`` of fixed signals (``ForcedPublish``)."""
    context.SetTime(0.1 * k)
    occupancy = Occupancy((Polytope("forearm_left", np.eye(3), human=0),), 0.6)
    values = {"commanded_override": [0.5], "applied_override": [0.25],
              "min_distance": [0.7], "binding": list(binding),
              "q": [0.1, 0.2, 0.3 * k, 0.0, 1.0, 0.0], "v": [1.0, 0, 0, 0, 0, 0],
              "tau": [1.5 + k], "cycles": [2.0], "occupancy": occupancy,
              "true_configurations": np.arange(12.0) + k}
    for name, value in values.items():
        logger.GetInputPort(name).FixValue(context, value)
    logger.ForcedPublish(context)


def make_logger():
    kinematics = SegmentKinematics(make_irb140_plant(), load_segments(), 0.05)
    logger = RunLogger(kinematics, 0.004, ("worker",), ("fence",))
    return logger, logger.CreateDefaultContext()


def test_streamed_log_equals_the_kept_one(tmp_path):
    logs = []
    for stream in (False, True):
        logger, context = make_logger()
        if stream:
            logger.stream_to(tmp_path / "log.csv")
        for k, binding in enumerate([[1, 0, 2], [3, 1, -1], [-1, -1, -1]]):
            record(logger, context, k, binding)
        logs.append(logger.log(context))
        if stream:
            assert logger.snapshots(context) == []  # nothing kept in memory
            assert logger._memory_of(context).rows == []
            record(logger, context, 3)  # after log(): written at once
            logger.close_stream()
            assert len(run_logger.read_log_csv(tmp_path / "log.csv")["time"]) == 4
    kept, streamed = logs
    for name in ("time", "tau", "tcp_speed", "binding_slice", "q", "human_configurations"):
        np.testing.assert_allclose(streamed[name], kept[name], rtol=1e-8)
    assert list(streamed["binding_limb"]) == list(kept["binding_limb"])
    assert streamed["human_names"] == kept["human_names"]


def test_a_streamed_step_only_queues_its_row_while_the_disk_is_stuck(tmp_path, monkeypatch):
    """The rows are formatted and written by the writer thread, never by the step: with
    the writer held inside a write, the steps still return, and every row arrives, in
    order, once it is released."""
    released, writers = threading.Event(), []
    real_row = run_logger._csv_row

    def stuck_row(*args):
        writers.append(threading.current_thread().name)
        released.wait(timeout=10.0)
        return real_row(*args)

    monkeypatch.setattr(run_logger, "_csv_row", stuck_row)
    logger, context = make_logger()
    logger.stream_to(tmp_path / "log.csv")
    record(logger, context, 0)
    deadline = time.monotonic() + 5.0
    while not writers and time.monotonic() < deadline:
        time.sleep(0.01)
    for k in range(1, 5):
        record(logger, context, k)
    assert writers == ["run log"]  # the steps returned; only the writer is stuck
    released.set()
    log = logger.log(context)
    logger.close_stream()
    np.testing.assert_allclose(log["time"], 0.1 * np.arange(5))


def test_a_failed_log_write_stops_the_next_step(tmp_path, monkeypatch):
    def full_disk(*args):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(run_logger, "_csv_row", full_disk)
    logger, context = make_logger()
    logger.stream_to(tmp_path / "log.csv")
    record(logger, context, 0)
    logger._stream._thread.join(timeout=5.0)  # the writer met the error and ended
    with pytest.raises(RuntimeError, match="writing the run log .* failed.*No space left"):
        record(logger, context, 1)
    with pytest.raises(RuntimeError, match="No space left"):
        logger.close_stream()


def test_a_log_that_falls_too_far_behind_stops_the_step(tmp_path, monkeypatch):
    stuck, released = threading.Event(), threading.Event()
    real_row = run_logger._csv_row

    def stuck_row(*args):
        stuck.set()
        released.wait(10.0)
        return real_row(*args)

    monkeypatch.setattr(run_logger, "_csv_row", stuck_row)
    stream = run_logger.CsvStream(tmp_path / "log.csv", ["a"], max_backlog=3)
    row = (np.zeros(1), "", "", np.zeros(0))
    stream.put(row)
    assert stuck.wait(5.0)  # the writer took the first row and is stuck in it
    for _ in range(3):
        stream.put(row)
    with pytest.raises(RuntimeError, match="3 rows behind the control loop"):
        stream.put(row)
    released.set()
    stream.close()
    assert len((tmp_path / "log.csv").read_text().splitlines()) == 1 + 4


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
        assert len(source.cpu_times) == len(source.compute_times)
        # A pass's own CPU time, at most its wall time (the summary reports both).
        assert all(0.0 <= cpu <= wall + 1e-4
                   for cpu, wall in zip(source.cpu_times, source.compute_times, strict=True))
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


def test_wait_step_end_returns_at_a_step_end_or_a_wake_not_before():
    gate = StepGate()
    seen = gate.steps_ended
    begin = time.perf_counter()
    gate.wait_step_end(0.05, seen)  # no runner: a look after the timeout
    assert 0.04 <= time.perf_counter() - begin < 0.5
    gate.next_step_at(time.perf_counter() + 10.0)  # in a runner's loop: waits for a step
    returned = threading.Event()
    waiter = threading.Thread(target=lambda: (gate.wait_step_end(0.01, seen), returned.set()),
                              daemon=True)
    waiter.start()
    assert not returned.wait(0.2), "returned with no step ended (the timeout is for no runner)"
    with gate.stepping():
        assert not returned.wait(0.05), "returned while the step ran"
    assert returned.wait(1.0), "the step's end did not end the wait"
    waiter = threading.Thread(target=gate.wait_step_end, args=(0.01, gate.steps_ended),
                              daemon=True)
    waiter.start()
    time.sleep(0.05)
    gate.wake_all()  # e.g. a worker closing
    waiter.join(timeout=1.0)
    assert not waiter.is_alive()
    gate.next_step_at(float("inf"))


class WatchedSlot(LatestSlot):
    """A slot that notes, for each ``get``, whether a control step was running (defined
    here, outside the package: the step gate does not hold its calls off)."""

    def __init__(self):
        super().__init__()
        self.in_step = []

    def get(self):
        self.in_step.append(STEP_GATE.closed)
        return super().get()


def test_the_background_predictor_is_not_woken_inside_a_step():
    """The update hands the worker its request without waking it (a wake-up takes the
    interpreter lock from the step): the worker looks for work only after the step, and
    then predicts what the step requested."""
    system = BackgroundOccupancyPredictor(MODEL, TS, PERIOD)
    poses = HumanConfigurations(np.array([neutral(2.0)]), np.array([0.0]), ("worker",))
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    system.get_input_port(0).FixValue(context, poses)
    system._requests = watched = WatchedSlot()
    try:
        simulator.Initialize()
        STEP_GATE.next_step_at(time.perf_counter() + 10.0)  # as the runner's loop does
        time.sleep(0.1)  # the worker idle, waiting for a step's end
        predictions = len(system.compute_times)
        with STEP_GATE.stepping():
            simulator.AdvanceTo(PERIOD)  # the update requests a prediction at P
            time.sleep(0.1)
        assert not any(watched.in_step), "the worker was woken during the step"
        deadline = time.monotonic() + 2.0
        while len(system.compute_times) == predictions and time.monotonic() < deadline:
            time.sleep(0.005)
        assert len(system.compute_times) == predictions + 1
        assert len(system.cpu_times) == len(system.compute_times)
        assert 0.0 < system.cpu_times[-1] <= system.compute_times[-1] + 1e-4
        assert system.GetOutputPort("occupancy").Eval(context).valid
    finally:
        STEP_GATE.next_step_at(float("inf"))
        system.close()


def test_quiet_time_is_the_time_to_the_next_steps_guard():
    gate = StepGate(guard=0.002)
    assert gate.quiet_time() == float("inf")  # no runner
    gate.next_step_at(time.perf_counter() + 0.1)
    assert 0.09 < gate.quiet_time() <= 0.098
    with gate.stepping():
        assert gate.quiet_time() == 0.0


def test_the_pose_worker_does_not_wait_for_frames_into_a_step(monkeypatch):
    """A datagram that arrives during a step does not wake the pose worker there (its
    ``select`` ends at the guard before the step); it is read after the step."""
    import socket

    import hrc_drake.systems.live_pose_source as live

    returns = []  # was a step running when the worker's select returned?
    real_select = live.select.select

    def watched_select(*args):
        ready = real_select(*args)
        returns.append((STEP_GATE.closed, bool(ready[0])))
        return ready

    class Receiver:  # a real socket to wait on; frames are not the point here
        def __init__(self):
            self.socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            self.socket.bind(("127.0.0.1", 0))
            self.socket.setblocking(False)
            self.rejected = 0
            self.read = []  # was a step running when a datagram was read?

        def fileno(self):
            return self.socket.fileno()

        def poll(self):
            try:
                while True:
                    self.socket.recv(65536)
                    self.read.append(STEP_GATE.closed)
            except BlockingIOError:
                return []

    monkeypatch.setattr(live.select, "select", watched_select)
    receiver = Receiver()
    source = live.LiveHumanPoseSource(receiver, MODEL, 0.2, background=True)
    source._anchor.put((0.0, time.monotonic()))  # as after a first update
    sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        due = time.perf_counter() + 0.3  # past the select begun before this announcement
        STEP_GATE.next_step_at(due)  # as the runner: each step announced ...
        for _ in range(3):
            time.sleep(max(due - time.perf_counter(), 0.0))
            due += 0.1
            with STEP_GATE.stepping(due):  # ... run when due, announcing the next
                time.sleep(0.01)
                sender.sendto(b"{}", receiver.socket.getsockname())
                time.sleep(0.03)
        assert returns, "the worker never waited for frames"
        assert not any(in_step for in_step, _ in returns), "woken inside a step"
        time.sleep(0.3)
        assert receiver.read == [False] * 3  # each datagram read, after its step
        assert len(source.compute_times) == 0  # no frame came of them: no fit timed
    finally:
        STEP_GATE.next_step_at(float("inf"))
        source.close()
        sender.close()
        receiver.socket.close()


def test_realtime_priority_schedules_only_the_calling_thread_and_restores_it(monkeypatch):
    import os

    from hrc_drake.realtime import realtime_priority

    before = os.sched_getscheduler(0)
    with realtime_priority(0):
        assert os.sched_getscheduler(0) == before  # 0: unchanged
    calls = []
    monkeypatch.setattr(os, "sched_setscheduler",
                        lambda thread, policy, parameters: calls.append((thread, policy)))
    with realtime_priority(10):
        assert calls == [(0, os.SCHED_FIFO)]
    assert calls[-1] == (0, before)  # restored on exit

    def refused(*args):
        raise PermissionError("Operation not permitted")

    monkeypatch.setattr(os, "sched_setscheduler", refused)
    with pytest.raises(RuntimeError, match="realtime_priority 10.*CAP_SYS_NICE"):
        with realtime_priority(10):
            pass


def test_realtime_priority_for_real_where_permitted():
    import os

    from hrc_drake.realtime import realtime_priority

    seen = {}

    def run():
        try:
            with realtime_priority(5):
                seen["inside"] = os.sched_getscheduler(0)
            seen["after"] = os.sched_getscheduler(0)
        except RuntimeError as error:
            seen["refused"] = str(error)

    thread = threading.Thread(target=run)  # a thread of its own: the test's is untouched
    thread.start()
    thread.join()
    if "refused" in seen:
        pytest.skip(seen["refused"])
    assert seen == {"inside": os.SCHED_FIFO, "after": os.SCHED_OTHER}
    assert os.sched_getscheduler(0) == os.SCHED_OTHER  # other threads keep theirs
