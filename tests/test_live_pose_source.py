"""LiveHumanPoseSource with a fake receiver: timeouts, rejects, bodies that leave."""

import numpy as np
import pytest
from pydrake.common.yaml import yaml_load_typed
from pydrake.systems.analysis import Simulator

from hrc_drake.human.fit import arm_angles_from_unit
from hrc_drake.human.model import HumanModel
from hrc_drake.human.poses import HumanConfigurations
from hrc_drake.systems.live_pose_source import (
    LiveHumanPoseSource,
    LiveInputConfig,
    LivePoseConfig,
    make_live_pose_source,
)
from hrc_drake.tracking.frames import FrameError, FrameValidator, encode_frame, encode_heartbeat

MODEL = HumanModel()
PERIOD = 1.0 / 30.0


def _worker(x=1.2):
    p = np.zeros(12)
    p[:3] = [x, -0.3, 3.0]
    p[3] = np.radians(20.0)
    p[4:8] = arm_angles_from_unit(np.array([0.2, 0.5, 0.5, 0.6]))[0]
    p[8:12] = arm_angles_from_unit(np.array([0.1, 0.3, 0.4, 0.8]))[0]
    return p


class FakeReceiver:
    """Validates queued lines like the UDP receiver, stamped with the given clock."""

    def __init__(self, clock):
        self.clock = clock
        self.validator = FrameValidator()
        self.pending = []
        self.rejected = 0
        self.fail = False

    def send(self, line, received=None):
        self.pending.append((line, received))

    def poll(self):
        if self.fail:
            raise OSError("socket closed")
        frames = []
        for line, received in self.pending:
            try:
                frames.append(
                    self.validator.parse(line, self.clock() if received is None else received)
                )
            except FrameError:
                self.rejected += 1
        self.pending = []
        return frames


class Rig:
    def __init__(self, config=None):
        self.simulator = None
        self.receiver = FakeReceiver(self.now)
        self.system = LiveHumanPoseSource(
            self.receiver, MODEL, PERIOD, config or LivePoseConfig(), clock=self.now
        )
        self.simulator = Simulator(self.system)
        self.context = self.simulator.get_mutable_context()
        self.sender_time = 100.0

    def now(self):
        return self.simulator.get_context().get_time() if self.simulator else 0.0

    def send_body(self, body=1, p=None, joints=None, received=None):
        self.sender_time += PERIOD
        keypoints = MODEL.keypoints(_worker() if p is None else p)
        if joints is not None:
            keypoints = {name: keypoints[name] for name in joints}
        self.receiver.send(encode_frame(self.sender_time, body, keypoints), received)

    def heartbeat(self):
        self.sender_time += PERIOD
        self.receiver.send(encode_heartbeat(self.sender_time))

    def advance(self, t):
        self.simulator.AdvanceTo(t)

    def poses(self) -> HumanConfigurations:
        return self.system.GetOutputPort("measured_configurations").Eval(self.context)

    def rejected(self):
        return self.system.GetOutputPort("rejected_frames").Eval(self.context)[0]

    def residual(self):
        return self.system.GetOutputPort("fit_residual").Eval(self.context)[0]


def test_invalid_until_the_first_frame_then_valid():
    rig = Rig()
    rig.advance(0.5)
    assert not rig.poses().valid
    rig.heartbeat()
    rig.advance(0.5 + PERIOD)
    poses = rig.poses()
    assert poses.valid and poses.configurations.shape == (0, 12)


def test_a_body_is_fitted_and_time_stamped_on_the_diagram_clock():
    config = LivePoseConfig(latency=0.05)
    rig = Rig(config)
    rig.advance(1.0)
    # Received 0.1 s before the update that polls it (on the receiver's clock).
    rig.send_body(received=1.0 - 0.1 + PERIOD)
    rig.advance(1.0 + PERIOD)
    poses = rig.poses()
    assert poses.valid and poses.ids == (1,)
    np.testing.assert_allclose(poses.configurations[0], _worker(), atol=5e-3)  # 0.1 mm on the wire
    t_update = rig.context.get_time()
    assert poses.times[0] == pytest.approx(t_update - 0.1 - 0.05, abs=1e-9)
    assert rig.residual() < 2e-4 and rig.rejected() == 0


def test_stale_stream_is_invalid_within_the_timeout_and_recovers():
    config = LivePoseConfig(timeout=0.2)
    rig = Rig(config)
    t = 0.0
    for _ in range(10):
        rig.send_body()
        t += PERIOD
        rig.advance(t)
        assert rig.poses().valid
    last_frame = t
    while t < last_frame + 0.5:
        t += PERIOD
        rig.advance(t)
        if not rig.poses().valid:
            break
    assert not rig.poses().valid
    assert t <= last_frame + 0.2 + PERIOD + 1e-9  # invalid within timeout + one period
    rig.advance(t + 1.0)
    assert not rig.poses().valid  # stays invalid while nothing arrives
    rig.send_body()
    rig.advance(t + 1.0 + PERIOD)
    assert rig.poses().valid and rig.poses().ids == (1,)


def test_malformed_frame_is_counted_and_not_used():
    rig = Rig()
    rig.send_body()
    rig.advance(PERIOD)
    before = rig.poses()
    rig.receiver.send(
        '{"v": 1, "t": 1e9, "body": 1, "frame": "world", "units": "mm", "joints": {}}'
    )
    rig.receiver.send(encode_frame(rig.sender_time + 1, 1, {"head": [0, 0, 1.7]}, 1.5))
    rig.heartbeat()
    rig.advance(2 * PERIOD)
    assert rig.rejected() == 2
    after = rig.poses()
    assert after.valid
    np.testing.assert_array_equal(after.configurations, before.configurations)
    assert after is not before  # a new value each update, never mutated in place


def test_a_body_that_leaves_is_kept_with_growing_age_then_forgotten():
    config = LivePoseConfig(forget_after=1.0)
    rig = Rig(config)
    rig.send_body(body=4)
    rig.advance(PERIOD)
    seen = rig.poses().times[0]
    t = PERIOD
    ages = []
    for _ in range(20):  # only heartbeats: the tracker lost body 4
        rig.heartbeat()
        t += PERIOD
        rig.advance(t)
        poses = rig.poses()
        assert poses.valid and poses.ids == (4,) and poses.times[0] == seen
        ages.append(t - poses.times[0])
    assert ages == sorted(ages) and ages[-1] > 0.5
    for _ in range(20):
        rig.heartbeat()
        t += PERIOD
        rig.advance(t)
    assert rig.poses().valid and rig.poses().ids == ()


def test_a_known_body_that_cannot_be_fitted_keeps_its_last_pose():
    rig = Rig()
    rig.send_body(body=2)
    rig.advance(PERIOD)
    first = rig.poses().times[0]
    rig.send_body(body=2, joints=["head", "elbow_left"])  # no shoulders: FitError
    rig.advance(2 * PERIOD)
    poses = rig.poses()
    assert poses.valid and poses.times[0] == first
    assert rig.rejected() == 1


def test_a_new_body_that_cannot_be_placed_stops_the_robot():
    rig = Rig(LivePoseConfig(timeout=0.2))
    rig.send_body(body=1)
    rig.send_body(body=7, joints=["head"])
    rig.advance(PERIOD)
    assert not rig.poses().valid and rig.rejected() == 1
    t = PERIOD
    for _ in range(10):  # body 7 gone: valid again after the timeout
        rig.send_body(body=1)
        t += PERIOD
        rig.advance(t)
    poses = rig.poses()
    assert poses.valid and poses.ids == (1,)


def test_a_jumping_joint_is_left_out_and_grows_the_margin():
    rig = Rig(LivePoseConfig(max_residual=0.02))
    p = _worker()
    keypoints = MODEL.keypoints(p)
    keypoints["hand_left"] = keypoints["hand_left"] + [0.0, 0.0, 0.5]
    rig.sender_time += PERIOD
    rig.receiver.send(encode_frame(rig.sender_time, 1, keypoints))
    rig.advance(PERIOD)
    poses = rig.poses()
    assert poses.valid and rig.rejected() == 0
    assert poses.margins[0] >= 0.5  # the occupancy still covers the jumped hand
    assert rig.system.GetOutputPort("fit_residual").Eval(rig.context)[0] < 0.02


def test_a_poor_fit_is_rejected():
    rig = Rig(LivePoseConfig(max_residual=0.02))
    keypoints = MODEL.keypoints(_worker())
    rng = np.random.default_rng(3)
    for name in keypoints:  # not one person: every joint off by 0.1 m
        keypoints[name] = keypoints[name] + rng.normal(0.0, 0.1, 3)
    rig.sender_time += PERIOD
    rig.receiver.send(encode_frame(rig.sender_time, 1, keypoints))
    rig.advance(PERIOD)
    assert not rig.poses().valid and rig.rejected() == 1


def test_several_bodies_give_several_humans():
    rig = Rig()
    rig.send_body(body=9, p=_worker(x=1.0))
    rig.send_body(body=3, p=_worker(x=2.0))
    rig.advance(PERIOD)
    poses = rig.poses()
    assert poses.ids == (3, 9)
    np.testing.assert_allclose(poses.configurations[:, 0], [2.0, 1.0], atol=1e-3)


def test_low_confidence_joints_are_not_fitted():
    rig = Rig(LivePoseConfig(min_confidence=0.5))
    rig.sender_time += PERIOD
    keypoints = MODEL.keypoints(_worker())
    confidence = {name: 1.0 for name in keypoints}
    confidence["shoulder_left"] = 0.2
    rig.receiver.send(encode_frame(rig.sender_time, 1, keypoints, confidence))
    rig.advance(PERIOD)
    assert not rig.poses().valid and rig.rejected() == 1  # a shoulder is required


def test_receiver_failure_is_invalid():
    rig = Rig()
    rig.send_body()
    rig.advance(PERIOD)
    rig.receiver.fail = True
    rig.advance(2 * PERIOD)
    assert not rig.poses().valid
    rig.receiver.fail = False
    rig.send_body()
    rig.advance(3 * PERIOD)
    assert rig.poses().valid


@pytest.mark.parametrize(
    "config, field",
    [
        (LivePoseConfig(timeout=0.0), "timeout"),
        (LivePoseConfig(forget_after=float("inf")), "forget_after"),
        (LivePoseConfig(latency=-1.0), "latency"),
        (LivePoseConfig(min_confidence=2.0), "min_confidence"),
        (LivePoseConfig(timeout=5.0, forget_after=1.0), "forget_after"),
        (LivePoseConfig(pelvis_error=-0.01), "pelvis_error"),
        (LivePoseConfig(pelvis_error=float("nan")), "pelvis_error"),
    ],
)
def test_config_validate_names_the_field(config, field):
    with pytest.raises(ValueError, match=field):
        config.validate()
    with pytest.raises(ValueError, match="period"):
        LiveHumanPoseSource(FakeReceiver(lambda: 0.0), MODEL, 0.0)


def test_live_input_config_loads_from_yaml_and_builds_a_source():
    config = yaml_load_typed(
        schema=LiveInputConfig,
        data="receiver: {port: 0, limits: {cell_min: [-3, -3, 0]}}\nposes: {timeout: 0.5}",
    )
    assert config.receiver.limits.cell_min == [-3.0, -3.0, 0.0] and config.poses.timeout == 0.5
    source = make_live_pose_source(config, MODEL, PERIOD)
    try:
        assert source.receiver.address[1] > 0
        assert source.GetOutputPort("measured_configurations") is not None
    finally:
        source.receiver.close()
    config.receiver.port = 70000
    with pytest.raises(ValueError, match="skeleton.receiver.port"):
        make_live_pose_source(config, MODEL, PERIOD)


def test_fit_rejections_are_logged(caplog):
    rig = Rig()
    rig.send_body(body=2, joints=["head"])
    with caplog.at_level("WARNING", logger="hrc_drake.tracking"):
        rig.advance(PERIOD)
    assert "body 2: frame not used" in caplog.text


def test_a_frame_that_hides_an_arm_is_not_used():
    rig = Rig()
    rig.send_body(body=2)
    rig.advance(PERIOD)
    first = rig.poses().times[0]
    visible = [name for name in MODEL.keypoints(_worker()) if not name.endswith("_left")]
    visible += ["shoulder_left", "elbow_left"]  # elbow but no wrist or hand
    rig.send_body(body=2, joints=visible)
    rig.advance(2 * PERIOD)
    assert rig.poses().valid and rig.poses().times[0] == first and rig.rejected() == 1
    permissive = Rig(LivePoseConfig(require_arms=False))
    permissive.send_body(body=2, joints=visible)
    permissive.advance(PERIOD)
    assert permissive.poses().valid and permissive.rejected() == 0


def test_the_base_velocity_is_estimated_only_with_a_stated_pelvis_error():
    """A body walking at 1 m/s along x: with pelvis_error the poses carry its velocity
    within the bound (two samples a period apart); without, the velocity is unknown."""
    for error in (float("inf"), 0.002):
        rig = Rig(LivePoseConfig(pelvis_error=error))
        p = _worker()
        for k in range(4):
            moved = p.copy()
            moved[0] += 1.0 * k * PERIOD
            rig.send_body(p=moved)
            rig.advance((k + 1) * PERIOD)
        poses = rig.poses()
        if error == float("inf"):
            assert np.isinf(poses.base_velocity_errors[0])
            continue
        bound = poses.base_velocity_errors[0]
        assert bound == pytest.approx(
            min(2 * error / (j * PERIOD) + 6.0 * j * PERIOD for j in (1, 2, 3)), rel=1e-9)
        # 0.1 mm on the wire: the keypoints' rounding adds at most 2e-4 / PERIOD
        assert np.linalg.norm(poses.base_velocities[0] - [1.0, 0.0]) <= bound
    with pytest.raises(ValueError, match="acceleration_limit"):
        LiveHumanPoseSource(FakeReceiver(lambda: 0.0), MODEL, PERIOD, acceleration_limit=6.0)
