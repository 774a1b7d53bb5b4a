"""ISO/TS 15066 5.5.4 speed and separation monitoring: hand-computed cases and its closed form.

Every expected number is worked out here from the standard's formula
S_p = S_h + S_r + S_s + C + Z_d + Z_r, with S_h = v_h (T_r + T_s), S_r = v_r T_r,
S_s = v_r T_s / 2 (the braking model's linear ramp) and T_s = stop_time * delta.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hrc_drake.safety.ssm import (
    SsmConfig,
    largest_safe_delta,
    protective_distance,
    ssm_speed_scaling,
)

LATENCY, AGE, PERIOD = 0.1, 0.05, 0.004
T_R = LATENCY + AGE + PERIOD  # 0.154 s
STOP = 0.3  # s, the braking ramp from full speed
V_H, C = 1.6, 0.85
RADIUS = 0.1


def segment_moving(velocity):
    """One segment (0, 0, 0.5)-(0.5, 0, 0.5), both ends at ``velocity`` for v_nominal = [1]."""
    r_a = np.array([[0.0, 0.0, 0.5]])
    r_b = np.array([[0.5, 0.0, 0.5]])
    J = np.asarray(velocity, dtype=float).reshape(1, 3, 1)
    return r_a, r_b, J, J.copy()


def scale(keypoints, velocity=(1.0, 0.0, 0.0), reaction=T_R, config=None, J_b=None):
    r_a, r_b, J_a, J = segment_moving(velocity)
    keypoints = np.atleast_2d(keypoints)
    return ssm_speed_scaling(r_a, r_b, J_a, J if J_b is None else J_b, np.array([RADIUS]),
                             np.array([1.0]), keypoints, np.full(len(keypoints), reaction),
                             STOP, config or SsmConfig())


def test_defaults_are_the_standards():
    config = SsmConfig()
    assert config.human_speed == 1.6  # ISO/TS 15066 5.5.4, ISO 13855 walking speed
    assert config.intrusion_distance == 0.85  # ISO 13855 reach-through
    assert config.sensor_uncertainty == 0.0 and config.robot_uncertainty == 0.0
    assert config.restart_delay == 0.0  # the standard has no restart rule
    with pytest.raises(ValueError, match="restart_delay"):
        SsmConfig(restart_delay=-0.1).validate()


def test_approaching_robot_hand_computed():
    # Keypoint 1.7 m beyond the segment's end, the robot moving straight at it at 1 m/s:
    # separation 1.7 - 0.1 = 1.6 m, w = 1 m/s.
    # S_p(d) = 1.6 (0.154 + 0.3 d) + d 0.154 + d 0.3 d / 2 + 0.85
    #        = 1.0964 + 0.634 d + 0.15 d^2 = 1.6
    #   ->  d = (-0.634 + sqrt(0.634^2 + 4 * 0.15 * 0.5036)) / (2 * 0.15)
    expected = (-0.634 + math.sqrt(0.634**2 + 4 * 0.15 * 0.5036)) / 0.3
    assert math.isclose(expected, 0.68372, abs_tol=1e-5)
    result = scale([2.2, 0.0, 0.5])
    assert math.isclose(result.delta, expected, rel_tol=1e-9)
    assert math.isclose(result.min_distance, 1.6, rel_tol=1e-12)
    assert result.binding == (0, 0)
    # At that delta the separation is exactly the protective distance.
    s_p = protective_distance(result.delta, 1.0, T_R, STOP, SsmConfig())
    assert math.isclose(s_p, 1.6, rel_tol=1e-9)


def test_receding_robot_still_needs_the_humans_share():
    # Moving away: v_r = 0, S_p(d) = 1.6 (0.154 + 0.3 d) + 0.85 = 1.0964 + 0.48 d.
    # Separation 1.3 m: d = (1.3 - 1.0964) / 0.48 = 0.42417.
    result = scale([1.9, 0.0, 0.5], velocity=(-1.0, 0.0, 0.0))
    assert math.isclose(result.delta, (1.3 - 1.0964) / 0.48, rel_tol=1e-9)


def test_too_close_even_at_rest_gives_zero_and_far_gives_one():
    # At rest S_p(0) = v_h T_r + C = 1.0964 m: a separation of 1.09 m is not enough.
    assert scale([0.5 + 1.09 + RADIUS, 0.0, 0.5]).delta == 0.0
    # S_p(1) = 1.0964 + 0.634 + 0.15 = 1.8804 m: a separation of 1.9 m allows full speed.
    far = scale([0.5 + 1.9 + RADIUS, 0.0, 0.5])
    assert far.delta == 1.0 and far.binding is None


def test_allowances_add_to_the_distance():
    # Z_d = 0.1, Z_r = 0.05: S_p(d) = 1.2464 + 0.48 d for a receding robot; separation 1.3.
    config = SsmConfig(sensor_uncertainty=0.1, robot_uncertainty=0.05)
    result = scale([1.9, 0.0, 0.5], velocity=(-1.0, 0.0, 0.0), config=config)
    assert math.isclose(result.delta, (1.3 - 1.2464) / 0.48, rel_tol=1e-9)


def test_the_faster_end_sets_the_approach_speed():
    # A segment turning about its a end: v_a = 0, v_b = 1 m/s in +y. The keypoint straight
    # above b in +y, 1.7 m away: the same numbers as the approaching case.
    r_a, r_b, _, _ = segment_moving((0, 0, 0))
    J_a = np.zeros((1, 3, 1))
    J_b = np.array([0.0, 1.0, 0.0]).reshape(1, 3, 1)
    result = ssm_speed_scaling(r_a, r_b, J_a, J_b, np.array([RADIUS]), np.array([1.0]),
                               np.array([[0.5, 1.7, 0.5]]), np.array([T_R]), STOP, SsmConfig())
    expected = (-0.634 + math.sqrt(0.634**2 + 4 * 0.15 * 0.5036)) / 0.3
    assert math.isclose(result.delta, expected, rel_tol=1e-9)


def test_every_keypoint_of_every_human_counts_and_older_measurements_weigh_more():
    near, far = [2.2, 0.0, 0.5], [0.5, 3.0, 0.5]
    r_a, r_b, J_a, J_b = segment_moving((1.0, 0.0, 0.0))
    both = ssm_speed_scaling(r_a, r_b, J_a, J_b, np.array([RADIUS]), np.array([1.0]),
                             np.array([far, near]), np.array([T_R, T_R]), STOP, SsmConfig())
    assert both.binding == (0, 1)
    assert both.delta == scale(near).delta
    # The same keypoint measured 0.2 s earlier: T_r = 0.354 s, so delta is lower.
    older = scale(near, reaction=T_R + 0.2)
    # S_p(d) = 1.6 (0.354 + 0.3 d) + 0.354 d + 0.15 d^2 + 0.85 = 1.4164 + 0.834 d + 0.15 d^2
    expected = (-0.834 + math.sqrt(0.834**2 + 4 * 0.15 * (1.6 - 1.4164))) / 0.3
    assert math.isclose(older.delta, expected, rel_tol=1e-9)


def test_nobody_gives_one_and_bad_input_gives_zero():
    r_a, r_b, J_a, J_b = segment_moving((1.0, 0.0, 0.0))
    empty = ssm_speed_scaling(r_a, r_b, J_a, J_b, np.array([RADIUS]), np.array([1.0]),
                              np.zeros((0, 3)), np.zeros(0), STOP, SsmConfig())
    assert empty.delta == 1.0 and empty.min_distance == math.inf
    for bad in ([np.nan, 0, 0.5], [np.inf, 0, 0.5]):
        assert scale(bad).delta == 0.0
    assert scale([2.2, 0, 0.5], reaction=np.nan).delta == 0.0
    # A keypoint on the segment itself: delta 0 (no direction, no separation).
    assert scale([0.25, 0.0, 0.5]).delta == 0.0


@settings(max_examples=300, deadline=None)
@given(
    separation=st.floats(-0.5, 5.0),
    speed=st.floats(0.0, 3.0),
    reaction=st.floats(0.0, 1.0),
    stop_time=st.floats(0.01, 1.0),
    human_speed=st.floats(0.0, 2.5),
    allowance=st.floats(0.0, 1.0),
)
def test_closed_form_is_the_largest_delta_that_keeps_the_distance(
        separation, speed, reaction, stop_time, human_speed, allowance):
    config = SsmConfig(human_speed=human_speed, intrusion_distance=allowance)
    delta = largest_safe_delta(separation, speed, reaction, stop_time, human_speed, allowance)
    assert 0.0 <= delta <= 1.0
    s_p = protective_distance(delta, speed, reaction, stop_time, config)
    if s_p > separation + 1e-9:
        # Only delta = 0 may fail the distance, and then nothing could keep it.
        assert delta == 0.0
    elif delta < 1.0:
        # Maximal: a little more speed would break it (unless S_p hardly grows with delta).
        more = protective_distance(delta + 1e-6, speed, reaction, stop_time, config)
        assert more > separation or more - s_p < 1e-12
