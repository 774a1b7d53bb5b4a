"""The UDP skeleton receiver and the recording streamer, over loopback."""

import argparse
import math
import select
import socket
import time

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydrake.systems.analysis import Simulator

from hrc_drake.human.model import HumanModel
from hrc_drake.paths import model_file
from hrc_drake.systems.live_pose_source import LiveHumanPoseSource
from hrc_drake.tracking import stream
from hrc_drake.tracking.frames import (
    REJECT_REASONS,
    FrameError,
    FrameLimits,
    FrameValidator,
    encode_frame,
)
from hrc_drake.tracking.stream import load_lines
from hrc_drake.tracking.udp import (
    ReceiverConfig,
    SkeletonReceiver,
    read_recording,
    stream_recording,
)


def _line(t, body=0, z=1.0):
    return encode_frame(t, body, {"pelvis": [1.0, 0.0, z], "neck": [1.0, 0.0, z + 0.5]})


def _poll_until(receiver, total, rounds=50):
    """Poll until `total` datagrams were accepted or rejected (waits on select, no spinning)."""
    frames = []
    for _ in range(rounds):
        frames += receiver.poll()
        if receiver.accepted + receiver.rejected >= total:
            return frames
        select.select([receiver], [], [], 0.1)
    return frames


@pytest.fixture
def receiver():
    with SkeletonReceiver(port=0) as receiver:
        yield receiver


@pytest.fixture
def sender():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sender:
        yield sender


def test_poll_returns_accepted_frames_and_counts_rejects(receiver, sender):
    assert receiver.poll() == []
    address = receiver.address
    sender.sendto(_line(1.0).encode(), address)
    sender.sendto(b"garbage", address)
    sender.sendto(_line(1.0).encode(), address)  # same time again: not monotonic
    sender.sendto(_line(2.0, z=20.0).encode(), address)  # outside the cell
    sender.sendto(_line(1.1).encode(), address)
    frames = _poll_until(receiver, 5)
    assert [frame.time for frame in frames] == [1.0, 1.1]
    assert receiver.accepted == 2
    assert receiver.counts == {"json": 1, "non_monotonic": 1, "out_of_cell": 1}
    assert all(math.isfinite(frame.received) for frame in frames)
    assert receiver.poll() == []


def test_oversized_datagram_is_rejected(sender):
    with SkeletonReceiver(max_datagram_bytes=100) as receiver:
        sender.sendto(_line(1.0).encode(), receiver.address)
        assert _poll_until(receiver, 1) == []
        assert receiver.counts == {"too_large": 1}


def test_queue_is_bounded_and_keeps_the_newest(sender):
    with SkeletonReceiver(max_queue=3) as receiver:
        for i in range(5):
            sender.sendto(_line(1.0 + 0.01 * i).encode(), receiver.address)
        frames = _poll_until(receiver, 5)
        assert [frame.time for frame in frames] == [1.02, 1.03, 1.04]
        assert receiver.counts == {"overflow": 2} and receiver.accepted == 3


def test_constructor_checks_its_bounds():
    with pytest.raises(ValueError, match="max_queue"):
        SkeletonReceiver(max_queue=0)
    with pytest.raises(ValueError, match="max_datagram_bytes"):
        SkeletonReceiver(max_datagram_bytes=1)


def test_stream_recording_restamps_and_loops(receiver, tmp_path):
    path = tmp_path / "walk.jsonl"
    path.write_text("\n".join(_line(5.0 + i / 30, body=2) for i in range(4)) + "\n\n")
    lines = read_recording(path)
    assert len(lines) == 4
    sent = stream_recording(
        lines, receiver.address[1], speed=math.inf, loops=2, sender_clock=lambda: 1000.0
    )
    assert sent == 8
    frames = _poll_until(receiver, 8)
    times = [frame.time for frame in frames]
    assert len(times) == 8 and times[0] == 1000.0
    assert all(b > a for a, b in zip(times, times[1:], strict=False))  # monotonic across loops
    assert times[4] == pytest.approx(1000.0 + 4 / 30, abs=1e-6)


def test_stream_recording_sleeps_to_the_recorded_timing(receiver):
    lines = [_line(0.0), _line(0.5), _line(1.0)]
    now = [0.0]
    waits = []

    def sleep(seconds):
        waits.append(seconds)
        now[0] += seconds

    stream_recording(lines, receiver.address[1], speed=2.0, clock=lambda: now[0], sleep=sleep)
    assert waits == pytest.approx([0.25, 0.25])
    with pytest.raises(ValueError, match="speed"):
        stream_recording(lines, receiver.address[1], speed=0.0)


def test_read_recording_names_the_bad_line(tmp_path):
    path = tmp_path / "bad.jsonl"
    path.write_text(_line(0.0) + "\n" + '{"v": 1}\n')
    with pytest.raises(ValueError, match=":2: schema"):
        read_recording(path)


@settings(deadline=None, max_examples=100)
@given(st.lists(st.binary(max_size=200), max_size=8))
def test_random_datagrams_never_crash_the_receiver(datagrams):
    with SkeletonReceiver(max_queue=4) as receiver:
        for data in datagrams:
            assert receiver.ingest(data, 0.0) is None or receiver.accepted > 0
        assert set(receiver.counts) <= set(REJECT_REASONS)
        assert receiver.accepted + receiver.rejected == len(datagrams)


def test_load_lines_converts_motion_capture(tmp_path):
    lines = load_lines(model_file("recordings/sample.bvh"), place=(2.0, -0.35, 180.0), body=5)
    frames = [FrameValidator(FrameLimits(max_future=math.inf)).parse(line) for line in lines[:1]]
    pelvis = frames[0].keypoints()["pelvis"]
    assert frames[0].body == 5 and pelvis == pytest.approx([2.0, -0.35, 1.0])
    # Turned 180 deg about z: the file's left (+x) points to world -x.
    shoulder = frames[0].keypoints()["shoulder_left"]
    assert shoulder == pytest.approx([1.8, -0.35, 1.4])
    amc_lines = load_lines(
        model_file("recordings/sample.asf"), model_file("recordings/sample.amc"), (1.0, 0.0, 0.0)
    )
    assert len(amc_lines) == 2
    with pytest.raises(ValueError, match="AMC"):
        load_lines(model_file("recordings/sample.asf"))
    with pytest.raises(FrameError, match="out_of_cell"):
        load_lines(model_file("recordings/sample.bvh"), place=(9.0, 0.0, 0.0))


def test_stream_cli_sends_a_recording(receiver, tmp_path, capsys):
    path = tmp_path / "short.jsonl"
    path.write_text("\n".join(_line(1.0 + i / 30) for i in range(3)) + "\n")
    parser = argparse.ArgumentParser()
    stream.add_arguments(parser)
    args = parser.parse_args([str(path), "--port", str(receiver.address[1]), "--speed", "0"])
    assert stream.main(args) == 0
    assert "sent 3 frames" in capsys.readouterr().out
    assert len(_poll_until(receiver, 3)) == 3
    args = parser.parse_args([str(model_file("recordings/sample.asf")), "--port", "1"])
    assert stream.main(args) == 2
    assert "needs its AMC" in capsys.readouterr().err


def test_recording_over_udp_becomes_measured_configurations():
    """The shipped recording, streamed over loopback, fitted by LiveHumanPoseSource."""
    lines = read_recording(model_file("recordings/worker_swap.jsonl"))
    worker = [line for line in lines if '"body":1' in line][60:90]
    with SkeletonReceiver(limits=FrameLimits(max_future=math.inf)) as receiver:
        source = LiveHumanPoseSource(receiver, HumanModel(), period=1 / 30)
        simulator = Simulator(source)
        assert stream_recording(worker, receiver.address[1], speed=math.inf) == 30
        select.select([receiver], [], [], 1.0)
        simulator.AdvanceTo(1 / 30)
        poses = source.GetOutputPort("measured_configurations").Eval(simulator.get_context())
        assert poses.valid and poses.ids == (1,)
        assert 1.0 < poses.configurations[0, 0] < 2.8
        residual = source.GetOutputPort("fit_residual").Eval(simulator.get_context())[0]
        assert residual < 1e-3
        assert receiver.accepted == 30 and receiver.rejected == 0


def test_rejections_are_logged_and_rate_limited(receiver, caplog):
    with caplog.at_level("WARNING", logger="hrc_drake.tracking"):
        for _ in range(30):
            receiver.ingest(b"nonsense", 0.0)
    messages = [r.getMessage() for r in caplog.records if "rejected (json" in r.getMessage()]
    assert len(messages) == 10 and receiver.counts["json"] == 30


def test_receiver_config_validates_and_builds():
    with pytest.raises(ValueError, match="max_queue"):
        ReceiverConfig(max_queue=0).validate()
    with pytest.raises(ValueError, match="limits.max_future"):
        ReceiverConfig(limits=FrameLimits(max_future=-1)).validate()
    with SkeletonReceiver.from_config(ReceiverConfig(port=0, max_queue=5)) as receiver:
        assert receiver.max_queue == 5


def test_frames_that_queued_while_busy_keep_their_arrival_time(receiver, sender):
    if not receiver._kernel_stamps:
        pytest.skip("this platform does not stamp datagram arrivals")
    sender.sendto(_line(1.0).encode(), receiver.address)
    select.select([receiver], [], [], 1.0)
    time.sleep(0.3)  # the receiver is busy elsewhere; the datagram waits in the kernel
    polled = receiver.clock()
    (frame,) = receiver.poll()
    assert polled - frame.received >= 0.29


def test_a_burst_after_a_stall_is_accepted(sender):
    # A stall of 0.6 s, more than max_future: the frames of that time arrive together,
    # but stamped with their arrival, so they are not taken for a clock running ahead.
    if not SkeletonReceiver(port=0)._kernel_stamps:
        pytest.skip("this platform does not stamp datagram arrivals")
    with SkeletonReceiver(port=0, limits=FrameLimits(max_future=0.2)) as receiver:
        for k in range(4):
            sender.sendto(_line(0.2 * k).encode(), receiver.address)
            time.sleep(0.2)
        frames = _poll_until(receiver, 4)
    assert [frame.time for frame in frames] == pytest.approx([0.0, 0.2, 0.4, 0.6])
    assert receiver.rejected == 0
