"""RunLogger, the CSV log and its reader, the summary and the plots (no simulation)."""

import numpy as np
import pytest

from hrc_drake.human.polytope import Occupancy, Polytope
from hrc_drake.plots import plot_scaling_distance, plot_tcp_speed
from hrc_drake.robot.irb140 import make_irb140_plant
from hrc_drake.robot.segments import SegmentKinematics, load_segments
from hrc_drake.simulation import summarize
from hrc_drake.systems.run_logger import RunLogger, read_log_csv, write_log_csv


@pytest.fixture(scope="module")
def kinematics():
    return SegmentKinematics(make_irb140_plant(), load_segments(), 0.05)


def make_logger(kinematics):
    return RunLogger(kinematics, 0.004, ("worker",), ("fence",), snapshot_period=0.2)


def fix_inputs(logger, context, t, binding, occupancy):
    context.SetTime(t)
    values = {
        "commanded_override": [0.5],
        "applied_override": [0.25],
        "min_distance": [0.7],
        "binding": binding,
        "q": [0.1, 0.2, 0.3, 0.0, 1.0, 0.0],
        "v": [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        "tau": [1.5],
        "cycles": [2.0],
        "occupancy": occupancy,
        "true_configurations": np.arange(12.0),
    }
    for name, value in values.items():
        logger.GetInputPort(name).FixValue(context, value)


def test_logger_records_rows_names_and_snapshots(kinematics):
    logger = make_logger(kinematics)
    context = logger.CreateDefaultContext()
    occupancy = Occupancy((Polytope("forearm_left", np.eye(3), human=0),), 0.6)
    for k, binding in enumerate([[1, 0, 2], [3, 1, -1], [-1, -1, -1]]):
        fix_inputs(logger, context, 0.1 * k, binding, occupancy)
        logger.ForcedPublish(context)
    log = logger.log(context)
    assert list(log["binding_segment"]) == ["forearm", "tool", ""]
    assert list(log["binding_limb"]) == ["worker:forearm_left", "fence", ""]
    np.testing.assert_array_equal(log["binding_slice"], [2, -1, -1])
    np.testing.assert_allclose(log["delta_commanded"], 0.5)
    np.testing.assert_allclose(log["cycle"], 2.0)
    # TCP speed = |J_tcp v| for the logged q.
    q = np.array([0.1, 0.2, 0.3, 0.0, 1.0, 0.0])
    expected = np.linalg.norm(kinematics.tcp_jacobian(q)[:, 0])
    np.testing.assert_allclose(log["tcp_speed"], expected)
    assert log["human_configurations"].shape == (3, 1, 12)
    assert [t for t, _ in logger.snapshots(context)] == [0.0, pytest.approx(0.2)]
    # The log lives in the Context: another one holds its own.
    other = logger.CreateDefaultContext()
    fix_inputs(logger, other, 0.0, [1, 0, 2], occupancy)
    logger.ForcedPublish(other)
    assert len(logger.log(other)["time"]) == 1 and len(logger.log(context)["time"]) == 3


def test_csv_round_trip(kinematics, tmp_path):
    logger = make_logger(kinematics)
    context = logger.CreateDefaultContext()
    for k in range(5):
        fix_inputs(logger, context, 0.004 * k, [0, 0, k % 3 - 1], Occupancy())
        logger.ForcedPublish(context)
    log = logger.log(context)
    path = write_log_csv(tmp_path / "log.csv", log)
    header = path.read_text().splitlines()[0].split(",")
    assert header[:10] == [
        "time", "delta_commanded", "delta_applied", "min_distance", "tcp_speed", "tau",
        "cycle", "binding_slice", "binding_segment", "binding_limb",
    ]  # fmt: skip
    assert "worker_a4_left" in header and "q6" in header
    back = read_log_csv(path)
    for name in ("time", "delta_applied", "tcp_speed", "binding_slice", "q",
                 "human_configurations"):
        np.testing.assert_allclose(back[name], log[name], rtol=1e-8)
    assert back["human_names"] == ("worker",)


def test_summary_counts_full_speed_and_stopped_time():
    period = 0.004
    n = 1000
    log = {
        "time": np.arange(n) * period,
        "delta_applied": np.r_[np.ones(600), np.zeros(400)],
        "tcp_speed": np.r_[np.ones(600), np.zeros(400)],
        "min_distance": np.r_[np.full(999, 0.8), 0.3],
        "cycle": np.r_[np.zeros(500), np.ones(500)],
    }
    summary = summarize(log, period)
    assert summary["time_at_full_speed"] == pytest.approx(2.4)
    assert summary["time_stopped"] == pytest.approx(1.6)
    assert summary["minimum_distance"] == pytest.approx(0.3)
    assert summary["cycles_completed"] == 1
    assert summary["duration"] == pytest.approx(4.0)


def test_plots_are_written(tmp_path):
    t = np.linspace(0, 10, 200)
    log = {
        "time": t,
        "delta_commanded": np.clip(t / 5, 0, 1),
        "delta_applied": np.clip(t / 5 - 0.1, 0, 1),
        "min_distance": 1 + np.sin(t),
        "tcp_speed": np.abs(np.cos(t)),
    }
    for path in (
        plot_scaling_distance(log, tmp_path / "a.png", 0.5),
        plot_tcp_speed(log, tmp_path / "b.png"),
    ):
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_hysteresis_line_is_drawn_only_for_the_papers_rows():
    from hrc_drake.plots import paper_threshold
    from hrc_drake.scenario import load_scenario

    scenario = load_scenario()
    assert paper_threshold(scenario) is None  # the certified law: a margin on restarts
    scenario.safety.rows, scenario.safety.semantics = "paper", "keep_out"
    assert paper_threshold(scenario) == scenario.safety.hysteresis_threshold
