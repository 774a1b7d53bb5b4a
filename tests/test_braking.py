import numpy as np
import pytest

from hrc_drake.robot.braking import (
    BrakingConfig,
    StopProfile,
    committed_overrides,
    step_override,
)


def run(config, commands, period):
    applied, history = 1.0, []
    for command in commands:
        applied = step_override(applied, command, period, config)
        history.append(applied)
    return np.array(history)


def test_stops_within_stop_time_from_full_speed():
    config = BrakingConfig(latency=0.0, stop_time=0.3, resume_time=0.5)
    history = run(config, [0.0] * 400, 0.001)
    assert history[299] == pytest.approx(0.0, abs=1e-9)
    assert history[250] > 0.0


def test_rises_no_faster_than_resume_time():
    config = BrakingConfig(latency=0.0, stop_time=0.3, resume_time=0.5)
    applied = 0.0
    for _ in range(250):
        applied = step_override(applied, 1.0, 0.001, config)
    assert applied == pytest.approx(0.5)


def test_non_finite_command_brakes():
    config = BrakingConfig()
    assert step_override(1.0, float("nan"), 0.01, config) < 1.0
    assert step_override(0.0, float("inf"), 0.01, config) == 0.0


def test_response_slower_than_ts_is_refused():
    with pytest.raises(ValueError, match="exceeds the stopping time"):
        BrakingConfig(latency=0.2, stop_time=0.4).check_within(0.5)
    BrakingConfig(latency=0.1, stop_time=0.3).check_within(0.5)


def test_delay_steps_rounds_up():
    assert BrakingConfig(latency=0.1).delay_steps(0.001) == 100
    assert BrakingConfig(latency=0.0105).delay_steps(0.001) == 11


def test_bad_values_name_the_field():
    with pytest.raises(ValueError, match="braking.stop_time"):
        BrakingConfig(stop_time=-1.0).validate()


@pytest.mark.parametrize("latency, stop_time, period", [
    (0.1, 0.3, 0.004), (0.1, 0.3, 0.02), (0.12, 0.25, 0.004), (0.05, 0.37, 0.003)])
def test_motion_time_is_the_longest_certified_motion(latency, stop_time, period):
    """From full speed, with every override in the delay line at 1, a command of 1 moves the
    robot until exactly `motion_time` (the last moving period's end); never less than the
    braking's own latency + stop_time."""
    config = BrakingConfig(latency, stop_time, 0.5)
    pending = np.ones(config.delay_steps(period))
    profile = StopProfile(committed_overrides(1.0, pending, 1.0, period, config), period, config)
    moving = profile.last_moving_step(1.0) + 1
    assert config.motion_time(period) == pytest.approx(moving * period)
    assert config.motion_time(period) >= config.time_to_stop()
    slower = StopProfile(committed_overrides(0.5, 0.5 * pending, 0.5, period, config), period,
                         config)
    assert (slower.last_moving_step(0.5) + 1) * period <= config.motion_time(period)
