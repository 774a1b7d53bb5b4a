"""`hrc-drake compare`: the suite, the metrics, the command end to end, and the safety claim.

The closed-loop test runs every suite scenario under every law (shortened) and checks that
no law but `none` lets a moving robot touch a worker's true body, and that `none` does: the
suite puts the robot's path and the workers in each other's way.
"""

import argparse
import csv

import numpy as np
import pytest

from hrc_drake import compare
from hrc_drake.paths import model_file
from hrc_drake.scenario import load_scenario
from hrc_drake.simulation import robot_moving

SUITE = model_file("scenarios/suite")
SAFETY_DURATION = 16.0
"""Seconds of each scenario in the closed-loop test: every scenario's first close approach
(and the case study's box swap) falls within them."""


def test_suite_has_the_case_study_and_seven_more_on_the_same_cell():
    files = compare.scenario_files([SUITE])
    scenarios = [load_scenario(f) for f in files]
    names = {s.name for s in scenarios}
    assert len(files) >= 8 and len(names) == len(files)
    assert {"case_study", "beside_cell_arms", "walk_past_front", "quick_reach",
            "turn_step_back", "two_workers", "slow_approach", "recorded_clip"} <= names
    shipped = load_scenario()
    assert next(s for s in scenarios if s.name == "case_study") == shipped
    for scenario in scenarios:
        # Same cell, path, braking, sensor and speed-law settings: only the workers differ.
        assert scenario.path == shipped.path
        assert scenario.braking == shipped.braking
        assert scenario.sensor == shipped.sensor
        assert scenario.safety == shipped.safety
        assert scenario.static_obstacles == shipped.static_obstacles
    assert len(next(s for s in scenarios if s.name == "two_workers").humans) == 2
    assert next(s for s in scenarios if s.name == "recorded_clip").humans[0].clip is not None


def test_moving_counts_the_period_before_and_after():
    q = np.zeros((6, 2))
    q[3:, 0] = 0.1  # moved between rows 2 and 3
    assert robot_moving({"q": q}).tolist() == [False, False, True, True, False, False]


def test_approaches_are_slow_downs_from_full_speed():
    t = np.arange(0, 10, 0.5)
    delta = np.ones_like(t)
    delta[:2] = 0.0  # start-up: not an approach
    delta[4:8] = [0.5, 0.2, 0.0, 0.3]  # an approach that reaches 0
    delta[9] = 0.8  # back at 1 for only 0.5 s: the same approach
    delta[14:16] = [0.7, 0.6]  # another, not reaching 0
    distance = 10.0 - t
    result = compare.approach_distances(t, delta, distance)
    assert result == [(distance[4], distance[6]), (distance[14], None)]


def test_restarts_count_each_resumption_after_a_stop_and_the_brief_ones():
    t = np.arange(0.0, 3.0, 0.02)
    delta = np.zeros_like(t)
    delta[5:40] = 1.0  # the start-up: not a restart
    delta[50:52] = 0.3  # a restart back at 0 after 0.04 s: brief
    delta[60:80] = 0.5  # one that lasts 0.4 s
    delta[100:] = 0.2  # one still moving at the end
    assert compare.restart_counts(t, delta) == (3, 1)
    assert compare.restart_counts(t, np.ones_like(t)) == (0, 0)
    moving_from_the_start = np.ones_like(t)
    moving_from_the_start[10:20] = 0.0
    assert compare.restart_counts(t, moving_from_the_start) == (1, 0)


def test_compare_end_to_end_on_two_short_scenarios(tmp_path):
    files = [str(SUITE / "walk_past_front.yaml"), str(SUITE / "recorded_clip.yaml")]
    parser = argparse.ArgumentParser()
    compare.add_arguments(parser)
    args = parser.parse_args([*files, "--output", str(tmp_path), "--duration", "2.5",
                              "--jobs", "2"])
    assert compare.main(args) == 0
    for name in ("table.md", "table.csv", "progress.png", "delta_walk_past_front.png",
                 "delta_recorded_clip.png"):
        assert (tmp_path / name).stat().st_size > 0
    with (tmp_path / "table.csv").open() as stream:
        rows = list(csv.DictReader(stream))
    assert [(r["scenario"], r["law"]) for r in rows] == [
        (s, law) for s in ("walk_past_front", "recorded_clip") for law in compare.LAWS]
    for row in rows:
        assert float(row["duration"]) == pytest.approx(2.5)
        assert 0.0 < float(row["progress"]) < 0.5
    table = (tmp_path / "table.md").read_text()
    assert table.count("| walk_past_front |") == 4 and "Suite totals" in table
    with (tmp_path / "runs" / "recorded_clip__ssm.csv").open() as stream:
        series = list(csv.DictReader(stream))
    assert len(series) == round(2.5 / 0.004) + 1
    assert {"delta_commanded", "clearance_true_body", "moving", "worker_distance"} <= set(
        series[0])


def test_compare_refuses_bad_input(tmp_path, capsys):
    parser = argparse.ArgumentParser()
    compare.add_arguments(parser)
    assert compare.main(parser.parse_args([str(tmp_path / "none.yaml")])) == 2
    assert "no scenario file" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        parser.parse_args(["--laws", "fast"])


@pytest.mark.slow
def test_no_law_but_none_lets_a_moving_robot_touch_a_worker():
    files = compare.scenario_files([SUITE])
    metrics, _ = compare.run_all(files, compare.LAWS, duration=SAFETY_DURATION, jobs=2,
                                 progress=False)
    for m in metrics:
        if m.law != "none":
            assert m.contact_moving_time == 0.0, (m.scenario, m.law, m.min_clearance_moving)
            assert m.min_clearance_moving > 0.0, (m.scenario, m.law)
    collisions = [m.scenario for m in metrics if m.law == "none" and m.contact_moving]
    assert collisions, "the suite must bring the unscaled robot into a worker"
    # The laws do cost progress: `none` is the most that can be had.
    best = {m.scenario: m.progress for m in metrics if m.law == "none"}
    for m in metrics:
        assert m.progress <= best[m.scenario] + 1e-9


def test_readme_table_is_replaced_between_its_markers(tmp_path):
    readme, table = tmp_path / "README.md", tmp_path / "table.md"
    table.write_text("| new |\n")
    readme.write_text(f"intro\n{compare.README_BEGIN}\n| old |\n{compare.README_END}\nrest\n")
    compare.update_readme(readme, table)
    assert readme.read_text() == (f"intro\n{compare.README_BEGIN}\n| new |\n"
                                  f"{compare.README_END}\nrest\n")
    readme.write_text("no markers\n")
    with pytest.raises(ValueError, match="compare-table"):
        compare.update_readme(readme, table)
