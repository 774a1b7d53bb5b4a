"""A recorded clip as a scenario's worker: files, placement, the fit as the true body."""

import math

import numpy as np
import pytest

from hrc_drake.human.model import HumanModel
from hrc_drake.paths import model_file
from hrc_drake.scenario import HumanScript, HumanWaypoint, load_scenario
from hrc_drake.tracking.clip import ClipConfig, clip_keypoints, fit_clip
from hrc_drake.tracking.make_recording import configuration_at
from hrc_drake.tracking.udp import read_recording


def test_recording_is_turned_and_moved_into_the_cell():
    plain = ClipConfig(file="recordings/worker_swap.jsonl")
    placed = ClipConfig(file="recordings/worker_swap.jsonl", place=[1.0, -2.0, 90.0])
    times, frames = clip_keypoints(plain)
    placed_times, placed_frames = clip_keypoints(placed)
    assert np.array_equal(times, placed_times)
    # The recording has 1 s of heartbeats before the worker: his first frame plays at 1 s.
    assert math.isclose(times[0], 1.0, abs_tol=1e-6)
    x, y, z = frames[10]["pelvis"]
    assert np.allclose(placed_frames[10]["pelvis"], [1.0 - y, -2.0 + x, z])


def test_fit_of_the_shipped_recording_is_the_script_it_was_made_from():
    model = HumanModel()
    fitted = fit_clip(ClipConfig(file="recordings/worker_swap.jsonl"), model)
    assert fitted.residual_max < 1e-3  # generated from the model: the fit is exact
    # 30 Hz frames fitted at 30 Hz: every frame of the worker is used.
    assert len(fitted.times) == sum('"body":1' in line for line in read_recording(
        model_file("recordings/worker_swap.jsonl")))
    for k in (0, 100, 300):
        truth = configuration_at(fitted.times[k] - fitted.times[0])
        assert np.allclose(fitted.configurations[k, :2], truth[:2], atol=1e-3)
    assert fitted.peak_walking_speed() < 1.6


@pytest.mark.parametrize("clip", [
    ClipConfig(file="recordings/sample.bvh", place=[2.0, 0.5, 180.0]),
    ClipConfig(file="recordings/sample.asf", amc="recordings/sample.amc", place=[2.0, 0.5, 180.0]),
])
def test_bvh_and_asf_clips_play_where_they_are_placed(clip):
    fitted = fit_clip(clip, HumanModel())
    assert np.all(np.isfinite(fitted.configurations))
    assert np.allclose(fitted.configurations[:, :2], [2.0, 0.5], atol=0.1)
    script = HumanScript(name="worker", clip=clip)
    script.validate(HumanModel(), "unicycle", "humans[0]")
    motion = script.motion()
    assert np.allclose(motion(-5.0), fitted.configurations[0])
    assert np.allclose(motion(100.0), fitted.configurations[-1])


def test_clip_errors_name_the_field():
    model = HumanModel()
    bad = [
        (ClipConfig(file="recordings/none.bvh"), r"humans\[0\]\.clip\.file"),
        (ClipConfig(file="recordings/worker_swap.txt"), r"clip\.file must end in"),
        (ClipConfig(file="recordings/sample.asf"), r"clip\.amc must name"),
        (ClipConfig(file="recordings/sample.bvh", place=[1.0, 2.0]), r"clip\.place"),
        (ClipConfig(file="recordings/sample.bvh", fit_rate=0.0), r"clip\.fit_rate"),
    ]
    for clip, message in bad:
        with pytest.raises(ValueError, match=message):
            HumanScript(name="worker", clip=clip).validate(model, "unicycle", "humans[0]")
    both = HumanScript(name="worker", clip=ClipConfig(file="recordings/sample.bvh"),
                       waypoints=[HumanWaypoint(0.0, [3.0, 0.0] + [0.0] * 10)])
    with pytest.raises(ValueError, match="either waypoints or a clip"):
        both.validate(model, "unicycle", "humans[0]")


def test_suite_clip_scenario_plays_the_recording_turned_into_the_cell():
    scenario = load_scenario(model_file("scenarios/suite/recorded_clip.yaml"))
    (script,) = scenario.humans
    motion = script.motion()
    start = script.clip.start_time + 1.0  # the first body frame of the recording
    first = motion(start)
    # The recording starts at (4.6, -0.35); turned by 40 deg about the base axis.
    angle = math.radians(40.0)
    expected = [4.6 * math.cos(angle) + 0.35 * math.sin(angle),
                4.6 * math.sin(angle) - 0.35 * math.cos(angle)]
    assert np.allclose(first[:2], expected, atol=1e-3)
