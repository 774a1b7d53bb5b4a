"""Measuring recorded people's rates (hrc_drake.tracking.motion_rates) and `hrc-drake rates`."""

import math

import numpy as np
import pytest

from hrc_drake import cli
from hrc_drake.human import HumanLimits
from hrc_drake.paths import model_file
from hrc_drake.tracking.motion_rates import (
    MotionRates,
    exceeded,
    measure_rates,
    model_limits,
)

DT = 1.0 / 30.0


def rotation_z(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_y(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def figure(t, walk=0.0, turn=0.0, lean=0.0, swing=0.0, spin=0.0, flex=0.0):
    """A stick figure at time t: walking along x at ``walk`` m/s, its hips and shoulders
    turning at ``turn`` rad/s about z, the trunk leaning forward (about y) at ``lean``, the
    right humerus swinging forward from hanging at ``swing``, turning about itself at
    ``spin`` (the forearm, bent 90 deg, sweeps round it) and the elbow opening at ``flex``."""
    pelvis = np.array([walk * t, 0.0, 1.0])
    heading = rotation_z(turn * t)
    trunk = heading @ rotation_y(lean * t)
    neck = pelvis + trunk @ np.array([0.0, 0.0, 0.5])
    shoulder = neck + heading @ np.array([0.0, -0.2, 0.0])
    humerus = rotation_y(-swing * t) @ np.array([0.0, 0.0, -0.3])
    elbow = shoulder + humerus
    bend = math.pi / 2 - flex * t  # the forearm's angle off the humerus's line
    forearm = 0.28 * (math.cos(bend) * humerus / 0.3
                      + math.sin(bend) * (rotation_y(-swing * t) @ rotation_z(spin * t)
                                          @ np.array([1.0, 0.0, 0.0])))
    return {"pelvis": pelvis, "hip_left": pelvis + heading @ np.array([0.0, 0.1, 0.0]),
            "hip_right": pelvis + heading @ np.array([0.0, -0.1, 0.0]), "neck": neck,
            "shoulder_right": shoulder, "elbow_right": elbow, "wrist_right": elbow + forearm}


def rates_of(frames=31, **motion):
    times = np.arange(frames) * DT
    return measure_rates(times, [figure(t, **motion) for t in times])


def test_each_figure_measures_its_own_motion_and_no_other():
    still = rates_of()
    for value in (still.pelvis_speed, still.heading_rate, still.trunk_lean_rate,
                  still.humerus_swing, still.humerus_spin, still.elbow_rate, still.wrist_speed):
        assert value == pytest.approx(0.0, abs=1e-9)
    assert rates_of(walk=1.5).pelvis_speed == pytest.approx(1.5)
    assert rates_of(walk=1.5).heading_rate == pytest.approx(0.0, abs=1e-9)
    assert rates_of(turn=2.0).heading_rate == pytest.approx(2.0)
    assert rates_of(lean=0.8).trunk_lean_rate == pytest.approx(0.8)
    swung = rates_of(swing=3.0)
    assert swung.humerus_swing == pytest.approx(3.0)
    assert swung.elbow_rate == pytest.approx(0.0, abs=1e-9)
    assert swung.humerus_spin == pytest.approx(0.0, abs=1e-9)
    spun = rates_of(spin=2.5)
    assert spun.humerus_spin == pytest.approx(2.5)
    assert spun.humerus_swing == pytest.approx(0.0, abs=1e-9)
    assert rates_of(flex=1.5).elbow_rate == pytest.approx(1.5)


def test_the_spin_is_not_measured_on_a_straight_arm():
    """With the elbow straight the forearm cannot show the humerus's spin: not measured."""
    times = np.arange(10) * DT
    frames = []
    for t in times:
        f = figure(t, spin=3.0)
        f["wrist_right"] = f["elbow_right"] + 0.28 * (f["elbow_right"] - f["shoulder_right"]) / 0.3
        frames.append(f)
    assert math.isnan(measure_rates(times, frames).humerus_spin)


def test_missing_keypoints_leave_their_figures_unmeasured():
    times = np.arange(10) * DT
    frames = [{"pelvis": np.array([t, 0.0, 1.0])} for t in times]
    rates = measure_rates(times, frames)
    assert rates.pelvis_speed == pytest.approx(1.0)
    assert all(math.isnan(v) for v in (rates.heading_rate, rates.humerus_swing,
                                       rates.elbow_rate, rates.wrist_speed))
    assert not exceeded(rates, HumanLimits())  # NaN is never above a limit


def test_uneven_frame_times_are_divided_by_their_own_spacing():
    times = np.cumsum(np.r_[0.0, np.tile([0.02, 0.045], 10)])
    frames = [figure(t, walk=1.2) for t in times]
    assert measure_rates(times, frames).pelvis_speed == pytest.approx(1.2)


def test_bad_input_raises():
    frames = [figure(t) for t in (0.0, DT, 2 * DT)]
    with pytest.raises(ValueError, match="increasing"):
        measure_rates([0.0, 0.0, DT], frames)
    with pytest.raises(ValueError, match="one time per frame"):
        measure_rates([0.0, DT], frames)
    with pytest.raises(ValueError, match="window must be"):
        measure_rates([0.0, DT, 2 * DT], frames, window=0.0)
    with pytest.raises(ValueError, match="needs more than"):
        measure_rates([0.0, DT, 2 * DT], frames, window=0.1)


def test_exceeded_names_every_figure_above_the_model():
    limits = HumanLimits(v_max=1.0, omega_max=2.0, rho_rate_max=0.5,
                         alpha_rate_max=[3.0, 2.0, 1.0, 4.0])
    allowed = model_limits(limits)
    assert allowed.humerus_swing == 3.0  # the faster of a1, a2: any direction (shoulder_reach)
    assert math.isnan(allowed.wrist_speed)
    measured = MotionRates(1.2, 1.0, 0.5, 3.1, 0.9, 4.5, 7.0)
    assert exceeded(measured, limits) == ["pelvis_speed", "humerus_swing", "elbow_rate"]
    assert measured.largest(MotionRates(*[np.nan] * 7)) == measured


def test_the_command_passes_the_shipped_clips_and_fails_lowered_limits(tmp_path, capsys):
    assert cli.main(["rates"]) == 0
    out = capsys.readouterr().out
    assert "| reach |" in out and "within the model's limits" in out
    scenario = tmp_path / "slow_arms.yaml"
    scenario.write_text(f"based_on: {model_file('scenarios/case_study.yaml')}\n"
                        "human:\n  limits:\n    alpha_rate_max: [3.5, 3.5, 3.5, 4.0]\n")
    clip = str(model_file("recordings/real/cmu_14_07_reach.bvh"))
    assert cli.main(["rates", clip, "--bvh-scale", "0.05644", "--scenario", str(scenario)]) == 1
    out = capsys.readouterr().out
    assert "ABOVE THE MODEL'S LIMITS: humerus_swing, humerus_spin, elbow_rate" in out
    assert cli.main(["rates", str(tmp_path / "clip.txt")]) == 2
    assert "not a .bvh" in capsys.readouterr().err
    assert cli.main(["rates", "--scenario", str(tmp_path / "missing.yaml")]) == 2
    assert "hrc-drake rates:" in capsys.readouterr().err
