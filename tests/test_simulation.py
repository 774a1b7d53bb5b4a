"""End to end: the case study, shortened, run through `hrc-drake simulate`.

One simulation (module fixture) feeds every test: the behaviour of Fig. 9 from
the log, the executed path against the nominal path, the logged run replayed
against the worker's TRUE body, the outputs on disk, and the HTML replay in
headless Chromium.
"""

import argparse
import json
import re
from pathlib import Path

import numpy as np
import pytest

from hrc_drake.human import HumanModel
from hrc_drake.robot.irb140 import make_irb140_plant
from hrc_drake.robot.path import make_path
from hrc_drake.robot.segments import SegmentKinematics, load_segments
from hrc_drake.safety import segment_polytope_distance
from hrc_drake.scenario import load_scenario
from hrc_drake.simulation import add_arguments, main, robot_moving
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


def connected_port_names(dot: str) -> set:
    """The port names a Drake Graphviz source shows (its table cells ``PORT="u0" ...>name``),
    but SceneGraph's, which carry the run's source ids (``Source_18_pose``)."""
    names = set(re.findall(r"PORT=\"[uy]\d+\"[^>]*>(\w+)<", dot))
    return {name for name in names if not name.startswith("Source_")}


def test_the_diagram_is_written_and_the_readme_picture_is_current(run):
    """``diagram.dot`` shows the run's Diagram, and docs/diagram.svg (the README's picture,
    rendered from it) names the same systems and ports: a renamed port fails here."""
    output, _, _ = run
    dot = (output / "diagram.dot").read_text()
    ports = connected_port_names(dot)
    assert {"measured_configurations", "occupancy", "commanded_override",
            "applied_override"} <= ports
    picture = (Path(__file__).parents[1] / "docs" / "diagram.svg").read_text()
    missing = sorted(name for name in ports | set(re.findall(r"name=(\w+)", dot))
                     if f">{name}<" not in picture and f"name={name}<" not in picture)
    assert not missing, (f"docs/diagram.svg is stale (missing {missing}): render it anew, "
                         "dot -Tsvg outputs/case_study/diagram.dot > docs/diagram.svg")


def test_full_speed_while_the_worker_is_far(run):
    _, log, _ = run
    far = between(log, AT_DOOR)
    np.testing.assert_array_equal(log["delta_commanded"][far], 1.0)
    np.testing.assert_array_equal(log["delta_applied"][far], 1.0)


def test_speed_falls_as_the_worker_approaches_and_stops_at_the_box(run):
    _, log, _ = run
    applied = log["delta_applied"]
    after_door = log["time"] > AT_DOOR[1]
    slowed = np.flatnonzero((applied < 1.0) & after_door)[0]
    at_rest = np.flatnonzero((applied == 0.0) & after_door)[0]
    assert log["time"][slowed] < log["time"][at_rest] < REACHING[0]
    # A slow-down, not a switch: between the first drop and the rest, the commands take
    # intermediate values for a good part of a second.
    commanded = log["delta_commanded"][slowed:at_rest]
    intermediate = np.count_nonzero((commanded > 0.05) & (commanded < 0.95))
    assert intermediate * (log["time"][1] - log["time"][0]) > 0.3
    # The worker is walking in (x decreasing) when the robot slows down.
    x = log["human_configurations"][:, 0, 0]
    assert x[slowed] < x[0] and WALKING_IN[0] < log["time"][slowed] < WALKING_IN[1]


def test_robot_stands_still_while_the_worker_swaps_the_box(run):
    _, log, _ = run
    swapping = between(log, REACHING)
    assert np.all(log["delta_applied"][swapping] == 0.0)
    assert np.all(log["tcp_speed"][swapping] < 1e-9)
    assert np.ptp(log["tau"][swapping]) == 0.0


def test_restarts_from_rest_once_per_stop_and_ends_at_full_speed(run):
    """The hysteresis: once at rest the robot restarts only with room to spare, so it does not
    restart and stop again at the sensor rate."""
    _, log, _ = run
    moving = robot_moving(log)
    restarts = np.flatnonzero(~moving[:-1] & moving[1:]) + 1
    stops = np.flatnonzero(moving[:-1] & ~moving[1:]) + 1
    assert 1 <= len(stops) <= 2 and len(restarts) <= len(stops) + 1
    delta = log["delta_commanded"]
    assert np.all(delta[log["time"] > DURATION - 1.0] == 1.0), "back to full speed at the end"


def test_executed_path_is_the_nominal_path(run):
    _, log, scenario = run
    path = make_path(scenario.path)
    nominal = np.array([path.value(tau).ravel() for tau in log["tau"][::10]])
    np.testing.assert_allclose(log["q"][::10], nominal, atol=1e-6)
    assert log["cycle"][-1] >= 1


def test_no_moving_segment_reaches_the_true_body(run):
    """The logged run against HumanModel.limb_vertices of the logged configurations, every
    other row in which the robot moves (at rest it may be reached: stop_before_contact)."""
    _, log, scenario = run
    model = HumanModel(scenario.human.dimensions, scenario.human.limits)
    kinematics = SegmentKinematics(make_irb140_plant(), load_segments(), 0.0)
    closest = np.inf
    for row in np.flatnonzero(robot_moving(log))[::2]:
        r_a, r_b, _, _ = kinematics.evaluate(log["q"][row])
        for p in log["human_configurations"][row]:
            for vertices in model.limb_vertices(p).values():
                # Cheap lower bound first: only near pairs need the exact distance.
                centre = vertices.mean(axis=0)
                spread = np.linalg.norm(vertices - centre, axis=1).max()
                half = 0.5 * np.linalg.norm(r_b - r_a, axis=1)
                bound = np.linalg.norm(0.5 * (r_a + r_b) - centre, axis=1) - half - spread
                for i in np.flatnonzero(bound < kinematics.radii + 1.5):
                    distance = segment_polytope_distance(r_a[i], r_b[i], vertices)
                    closest = min(closest, distance - kinematics.radii[i])
                    assert distance > kinematics.radii[i], (log["time"][row], kinematics.names[i])
    assert np.isfinite(closest), "the worker never came near: the test checked nothing"


def test_replay_of_the_run_opens_in_chromium(run, tmp_path):
    from test_replay import assert_scene_rendered

    output, _, _ = run
    assert_scene_rendered(output / "replay.html", tmp_path)
