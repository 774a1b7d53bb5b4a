"""Campaigns (hrc_drake.campaign): drawing, the Dask runner, resuming, errors, the report.

One LocalCluster with two worker processes (module fixture) runs every campaign here: two
draws of a 1-second cell under two laws, twice with the same seed into two folders.
"""

import argparse
import copy
import csv
import json
import math
from dataclasses import replace

import numpy as np
import pytest
from pydrake.common.yaml import yaml_load_typed
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from hrc_drake.campaign.draw import draw_scenario
from hrc_drake.campaign.report import contact_upper_bound, law_summary, write_report
from hrc_drake.campaign.runner import (
    METRIC_FIELDS,
    RESULT_FIELDS,
    RESULTS_FILE,
    dask_client,
    execute,
    make_tasks,
    prepare_output,
    read_executions,
    read_results,
    run_campaign,
)
from hrc_drake.campaign.spec import CampaignSpec, load_campaign
from hrc_drake.paths import model_file
from hrc_drake.scenario import Scenario, load_scenario
from hrc_drake.systems.human_pose_source import PiecewiseLinearMotion, ScriptedHumanPoseSource
from hrc_drake.tracking.clip import ClipConfig

SPEC = "campaigns/case_study.yaml"


def small_spec(**changes) -> CampaignSpec:
    spec = load_campaign(model_file(SPEC))
    spec.draws, spec.duration, spec.worst = 2, 1.0, 1
    for name, value in changes.items():
        setattr(spec, name, value)
    spec.validate()
    return spec


@pytest.fixture(scope="module")
def base():
    return load_scenario(model_file("scenarios/case_study.yaml"))


@pytest.fixture(scope="module")
def client():
    with dask_client(workers=2) as client:
        yield client


@pytest.fixture(scope="module")
def campaigns(client, tmp_path_factory):
    """The same small campaign twice (same seed, two folders), then the first resumed."""
    spec = small_spec()
    first, second = tmp_path_factory.mktemp("first"), tmp_path_factory.mktemp("second")
    runs = [run_campaign(spec, folder, client=client) for folder in (first, second)]
    resumed = run_campaign(spec, first, client=client)
    paths = write_report(spec, runs[0]["rows"], first)
    return spec, first, runs, resumed, paths


# --- the spec and the draws ---------------------------------------------------------------

def test_the_shipped_spec_loads_and_bad_values_name_their_field(tmp_path):
    spec = load_campaign(model_file(SPEC))
    assert spec.laws == ["occupancy", "ssm"] and spec.draws == 200
    for text, field in (("laws: [occupancy, fast]", "campaign.laws"),
                        ("workers: {count: [0, 2]}", "campaign.workers.count"),
                        ("beyond_limits: 1.5", "campaign.beyond_limits"),
                        ("workers: {walking_speed: [0.5, 1.2]}", "campaign.workers.walking_speed"),
                        ("sensor: {latency: [0.1, 0.05]}", "campaign.sensor.latency")):
        path = tmp_path / "spec.yaml"
        path.write_text(text + "\n")
        with pytest.raises(ValueError, match=field.replace(".", r"\.")):
            load_campaign(path)
    path.write_text("draws: 3\nunknown_key: 1\n")
    with pytest.raises(RuntimeError, match="unknown_key"):
        load_campaign(path)


def test_a_draw_is_a_function_of_seed_and_index_alone(base):
    spec = small_spec(draws=50)
    forwards = [draw_scenario(spec, base, i).yaml_for("occupancy") for i in (7, 3)]
    backwards = [draw_scenario(spec, base, i).yaml_for("occupancy") for i in (3, 7)][::-1]
    assert forwards == backwards
    assert forwards[0] != forwards[1]
    other_seed = copy.deepcopy(spec)
    other_seed.seed += 1
    assert draw_scenario(other_seed, base, 7).yaml_for("occupancy") != forwards[0]


def test_draws_are_valid_scenarios_within_the_limits_unless_marked_beyond(base):
    spec = small_spec(draws=40, duration=8.0, beyond_limits=0.3)
    spec.clips.probability = 0.3  # every group among 40 draws, whatever the limits draw
    spec.validate()
    groups = set()
    for index in range(spec.draws):
        drawn = draw_scenario(spec, base, index)
        groups.add(drawn.group)
        scenario = yaml_load_typed(schema=Scenario, data=drawn.yaml_for("ssm"))
        scenario.validate()  # joint limits, rates (unless beyond), the unicycle's heading
        assert scenario.safety.law == "ssm" and scenario.duration == 8.0
        assert 1 <= len(scenario.humans) <= 3
        scripts = [h for h in scenario.humans if h.clip is None]
        assert all(h.beyond_limits == drawn.beyond_limits for h in scenario.humans)
        if drawn.beyond_limits and scripts:
            # the same script held to the limits is refused: it really is faster
            for script in scripts:
                script.beyond_limits = False
            with pytest.raises(ValueError, match="exceeds|above the model's limit"):
                scenario.validate()
    assert groups == {"within", "clips", "beyond"}


def test_dropouts_hold_the_last_measurement_and_it_ages():
    motion = PiecewiseLinearMotion([0.0, 2.0], np.array([[0.0] * 12, [2.0] + [0.0] * 11]))
    builder = DiagramBuilder()
    source = builder.AddSystem(ScriptedHumanPoseSource([motion], 0.1, 0.0,
                                                       dropouts=((0.45, 0.95),)))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = source.GetMyContextFromRoot(simulator.get_mutable_context())
    seen = {}
    for t in (0.42, 0.62, 0.92, 1.02):
        simulator.AdvanceTo(t)
        poses = source.get_output_port(0).Eval(context)
        seen[t] = (poses.times[0], poses.configurations[0, 0])
    assert seen[0.42] == pytest.approx((0.4, 0.4))
    assert seen[0.62] == seen[0.42] and seen[0.92] == seen[0.42]  # held through the dropout
    assert seen[1.02] == pytest.approx((1.0, 1.0))


def test_a_clip_plays_time_scaled(base):
    scenario = copy.deepcopy(base)
    scenario.humans[0].waypoints = []
    scenario.humans[0].clip = ClipConfig(file="recordings/real/cmu_07_01_walk.bvh",
                                         start_time=1.0)
    scenario.validate()
    recorded = scenario.humans[0].motion().times
    scenario.humans[0].clip.time_scale = 2.0
    scenario.validate()
    faster = scenario.humans[0].motion().times
    assert faster == pytest.approx(1.0 + (recorded - 1.0) / 2.0)


def test_clopper_pearson_bound():
    assert contact_upper_bound(0, 200) == pytest.approx(1.0 - 0.05 ** (1 / 200))
    assert contact_upper_bound(0, 200) < 0.015
    assert contact_upper_bound(3, 100) == pytest.approx(0.0757, abs=5e-4)
    assert contact_upper_bound(5, 5) == 1.0 and contact_upper_bound(0, 0) == 1.0


# --- the runner ---------------------------------------------------------------------------

def _table(rows):
    """The rows without their wall time and host, in (draw, law) order."""
    rows = sorted(rows, key=lambda row: (row["draw"], row["law"]))
    return [{k: v for k, v in row.items() if k not in ("wall_time", "cpu_time", "host")}
            for row in rows]


def test_every_task_runs_on_the_cluster_and_is_written(campaigns):
    spec, first, runs, _, _ = campaigns
    rows = runs[0]["rows"]
    assert [(r["draw"], r["law"]) for r in rows] == [(d, law) for d in range(2)
                                                       for law in spec.laws]
    assert all(r["status"] == "ok" for r in rows), [r["error"] for r in rows]
    assert all(r["duration"] == pytest.approx(1.0, abs=0.01) for r in rows)
    assert all(r["progress"] > 0.0 and math.isfinite(r["time_stopped"]) for r in rows)
    assert runs[0]["workers"] == 2
    assert _table(read_results(first / RESULTS_FILE)) == _table(rows)


def test_the_same_seed_gives_the_same_table(campaigns):
    _, _, runs, _, _ = campaigns
    assert _table(runs[0]["rows"]) == _table(runs[1]["rows"])


def test_a_rerun_skips_finished_tasks(campaigns):
    _, first, runs, resumed, _ = campaigns
    assert resumed["ran"] == 0
    assert _table(resumed["rows"]) == _table(runs[0]["rows"])
    assert len(read_results(first / RESULTS_FILE)) == len(runs[0]["rows"])


def test_another_spec_in_the_same_folder_is_refused(campaigns, client):
    spec, first, _, _, _ = campaigns
    with pytest.raises(ValueError, match="another campaign"):
        run_campaign(small_spec(seed=spec.seed + 1), first, client=client)


def test_a_task_that_raises_is_an_error_row_and_is_retried(client, tmp_path):
    spec = small_spec(draws=1, laws=["ssm"])
    tasks = make_tasks(spec)
    broken = [replace(tasks[0], scenario_yaml=tasks[0].scenario_yaml.replace(
        "duration: 1.0", "duration: -1.0"))]
    rows = execute(broken, client)
    assert rows[0]["status"] == "error" and "scenario.duration must be > 0" in rows[0]["error"]
    # a worker-side failure outside the task's own guard (the function itself raises)
    rows = execute(tasks, client, task_function=len)
    assert rows[0]["status"] == "error" and "TypeError" in rows[0]["error"]
    assert rows[0]["draw"] == 0 and rows[0]["law"] == "ssm"
    # an error row in the results is reported, and retried by the next run
    folder = tmp_path / "retry"
    prepare_output(spec, folder)
    with (folder / RESULTS_FILE).open("w", newline="") as stream:
        writer = csv.DictWriter(stream, RESULT_FIELDS)
        writer.writeheader()
        writer.writerow({name: rows[0].get(name, "") for name in RESULT_FIELDS})
    summary = law_summary(read_results(folder / RESULTS_FILE), "ssm", None)
    assert summary["errors"] == 1 and summary["runs"] == 0
    run = run_campaign(spec, folder, client=client)
    assert run["ran"] == 1 and run["rows"][0]["status"] == "ok"


# --- the report ---------------------------------------------------------------------------

def test_report_histograms_and_worst_draws_are_written(campaigns):
    spec, first, _, _, paths = campaigns
    text = paths["report"].read_text()
    assert "| occupancy |" in text and "| ssm |" in text and "rate bound (95 %)" in text
    assert all(path.stat().st_size > 0 for path in paths["histograms"])
    names = sorted(path.name for path in paths["worst"])
    assert len(names) == 2 * len(spec.laws)
    assert any(name.startswith("occupancy_clearance_1_draw") for name in names)
    assert "## Worst draws" in text and "`ssm_progress_1_draw" in text
    executions = read_executions(first)
    assert [e["tasks"] for e in executions] == [4]  # the resumed run ran nothing
    assert "4 runs on 2 Dask workers" in text


def test_a_worst_draw_replays_to_the_same_metrics(campaigns, tmp_path):
    from hrc_drake.simulation import main as simulate

    _, _, runs, _, paths = campaigns
    worst = next(p for p in paths["worst"] if p.name.startswith("ssm_clearance"))
    draw = int(worst.stem.split("draw")[1])
    row = next(r for r in runs[0]["rows"] if r["draw"] == draw and r["law"] == "ssm")
    assert simulate(argparse.Namespace(scenario=str(worst), output=str(tmp_path),
                                       duration=None, meshcat=False)) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["minimum_clearance_moving"] == pytest.approx(row["min_clearance_moving"],
                                                                abs=1e-12)
    assert summary["minimum_clearance_at_rest"] == pytest.approx(row["min_clearance_at_rest"],
                                                                 abs=1e-12)
    assert summary["time_at_full_speed"] == pytest.approx(row["time_at_full_speed"], abs=1e-12)
    assert summary["cycles_completed"] == row["cycles_completed"]
    assert set(METRIC_FIELDS) <= set(row)


def test_the_command_runs_a_campaign_and_refuses_bad_input(tmp_path, capsys):
    from hrc_drake import cli

    assert cli.main(["campaign", str(tmp_path / "missing.yaml")]) == 2
    assert "no campaign spec" in capsys.readouterr().err
    spec = str(model_file(SPEC))
    assert cli.main(["campaign", spec, "--workers", "0"]) == 2
    assert "--workers must be >= 1" in capsys.readouterr().err
    output = tmp_path / "cli"
    assert cli.main(["campaign", spec, "--draws", "1", "--duration", "1", "--workers", "1",
                     "--output", str(output), "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "# Campaign case_study" in out and "2 runs on 1 Dask workers" in out
    assert (output / "report.md").is_file() and len(read_results(output / RESULTS_FILE)) == 2
