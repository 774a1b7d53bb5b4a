"""End to end: the case study, shortened, run through `hrc-drake simulate`.

One simulation (module fixture) feeds every test: the behaviour of Fig. 9 from
the log, the executed path against the nominal path, the logged run replayed
against the worker's TRUE body, the outputs on disk, and the HTML replay in
headless Chromium.
"""

import argparse
import json

import numpy as np
import pytest

from hrc_drake.human import HumanModel
from hrc_drake.robot.irb140 import make_irb140_plant
from hrc_drake.robot.path import make_path
from hrc_drake.robot.segments import SegmentKinematics, load_segments
from hrc_drake.safety import segment_polytope_distance
from hrc_drake.scenario import load_scenario
from hrc_drake.simulation import add_arguments, main
from hrc_drake.systems.run_logger import read_log_csv

pytestmark = pytest.mark.slow

# The worker of case_study.yaml: at the door until 9 s, walking in 9-13 s, at the box
# 13-18.2 s (reaching down for it 14.7-16 s), walking out 18.2-22.2 s.
DURATION = 22.5
AT_DOOR = (1.0, 9.0)
WALKING_IN = (9.0, 13.0)
REACHING = (14.7, 16.0)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    output = tmp_path_factory.mktemp("case_study")
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    status = main(parser.parse_args(["--duration", str(DURATION), "--output", str(output)]))
    assert status == 0
    return output, read_log_csv(output / "log.csv"), load_scenario()


def between(log, interval):
    return (log["time"] >= interval[0]) & (log["time"] <= interval[1])


def test_outputs_are_written(run):
    output, log, _ = run
    for name in (
        "log.csv",
        "fig9_scaling_distance.png",
        "fig9_tcp_speed.png",
        "replay.html",
        "summary.txt",
        "summary.json",
    ):
        assert (output / name).stat().st_size > 0, name
    summary = json.loads((output / "summary.json").read_text())
    assert summary["cycles_completed"] == int(log["cycle"][-1]) >= 1
    assert 0.0 < summary["time_stopped"] < DURATION
    assert summary["minimum_distance"] == pytest.approx(np.nanmin(log["min_distance"]), abs=1e-6)
    assert (output / "replay.html").stat().st_size < 30e6
    assert summary["minimum_clearance_moving"] > 0.0
    assert np.isfinite(summary["minimum_clearance_at_rest"])
    assert "minimum clearance" in (output / "summary.txt").read_text()


def test_full_speed_while_the_worker_is_far(run):
    _, log, _ = run
    far = between(log, AT_DOOR)
    np.testing.assert_array_equal(log["delta_commanded"][far], 1.0)
    np.testing.assert_array_equal(log["delta_applied"][far], 1.0)


def test_speed_falls_as_the_worker_approaches_and_stops_at_the_box(run):
    _, log, _ = run
    delta = log["delta_commanded"]
    slowed = np.flatnonzero((delta < 1.0) & (log["time"] > AT_DOOR[1]))[0]
    stopped = np.flatnonzero((delta == 0.0) & (log["time"] > AT_DOOR[1]))[0]
    assert log["time"][slowed] < log["time"][stopped] < REACHING[0]
    # Between the first slow-down and the stop, delta takes intermediate values.
    assert np.any((delta[slowed:stopped] > 0.05) & (delta[slowed:stopped] < 0.95))
    # The worker is walking in (x decreasing) when the robot slows down.
    x = log["human_configurations"][:, 0, 0]
    assert x[slowed] < x[0] and WALKING_IN[0] < log["time"][slowed] < WALKING_IN[1]


def test_robot_stands_still_while_the_worker_swaps_the_box(run):
    _, log, _ = run
    swapping = between(log, REACHING)
    assert np.all(log["delta_applied"][swapping] == 0.0)
    assert np.all(log["tcp_speed"][swapping] < 1e-9)
    assert np.ptp(log["tau"][swapping]) == 0.0


def test_resumes_only_after_the_distance_exceeds_the_threshold(run):
    _, log, scenario = run
    delta = log["delta_commanded"]
    threshold = scenario.safety.hysteresis_threshold
    restarts = np.flatnonzero((delta[:-1] == 0.0) & (delta[1:] > 0.0)) + 1
    assert len(restarts) >= 1
    for k in restarts:
        # The distance the scaling saw when it released the hold.
        assert log["min_distance"][k] > threshold or log["min_distance"][k - 1] > threshold
    assert np.all(delta[log["time"] > DURATION - 1.0] == 1.0), "back to full speed at the end"


def test_executed_path_is_the_nominal_path(run):
    _, log, scenario = run
    path = make_path(scenario.path)
    nominal = np.array([path.value(tau).ravel() for tau in log["tau"][::10]])
    np.testing.assert_allclose(log["q"][::10], nominal, atol=1e-6)
    assert log["cycle"][-1] >= 1


def test_no_segment_reaches_the_true_body(run):
    """The logged run against HumanModel.limb_vertices of the logged configurations."""
    _, log, scenario = run
    model = HumanModel(scenario.human.dimensions, scenario.human.limits)
    kinematics = SegmentKinematics(make_irb140_plant(), load_segments(), 0.0)
    closest = np.inf
    for row in range(0, len(log["time"]), 5):
        r_a, r_b, _, _ = kinematics.evaluate(log["q"][row])
        for p in log["human_configurations"][row]:
            for vertices in model.limb_vertices(p).values():
                # Cheap lower bound first: only near pairs need the exact distance.
                centre = vertices.mean(axis=0)
                spread = np.linalg.norm(vertices - centre, axis=1).max()
                half = 0.5 * np.linalg.norm(r_b - r_a, axis=1)
                bound = np.linalg.norm(0.5 * (r_a + r_b) - centre, axis=1) - half - spread
                for i in np.flatnonzero(bound < kinematics.radii + 0.2):
                    distance = segment_polytope_distance(r_a[i], r_b[i], vertices)
                    closest = min(closest, distance - kinematics.radii[i])
                    assert distance > kinematics.radii[i], (log["time"][row], kinematics.names[i])
    assert np.isfinite(closest), "the worker never came near: the test checked nothing"


def test_replay_of_the_run_opens_in_chromium(run, tmp_path):
    from test_replay import assert_scene_rendered

    output, _, _ = run
    assert_scene_rendered(output / "replay.html", tmp_path)
