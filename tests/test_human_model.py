"""Forward kinematics, limbs, keypoints and joint limits of the human model."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from physical_arm import shoulder_angles, shoulder_rotation, step, swing_and_spin

from hrc_drake.human import KEYPOINTS, LIMBS, BodyDimensions, HumanLimits, HumanModel
from hrc_drake.human.limits import (
    ARM_LIMITS,
    PAPER_ARM_LIMITS,
    RECORDED_ARM_LIMITS,
    alpha2_bounds_deg,
    alpha3_bounds_deg,
    arm_violation_deg,
    is_admissible,
    project_to_limits,
    reachable_intervals,
    shoulder_reach,
)

MODEL = HumanModel()
D = MODEL.dimensions


def neutral() -> np.ndarray:
    """Standing at the origin facing +x, arms hanging straight."""
    p = np.zeros(12)
    p[7] = p[11] = np.pi
    return p


def test_neutral_keypoints_are_where_the_dimensions_put_them():
    k = MODEL.keypoints(neutral())
    assert set(k) == set(KEYPOINTS)
    np.testing.assert_allclose(k["pelvis"], [0, 0, D.hip_height])
    np.testing.assert_allclose(k["shoulder_right"], [0, -D.shoulder_width / 2, D.shoulder_height])
    np.testing.assert_allclose(k["shoulder_left"], [0, D.shoulder_width / 2, D.shoulder_height])
    np.testing.assert_allclose(
        k["elbow_right"], [0, -D.shoulder_width / 2, D.shoulder_height - D.upper_arm_length]
    )
    wrist_z = D.shoulder_height - D.upper_arm_length - D.forearm_length
    np.testing.assert_allclose(k["wrist_left"], [0, D.shoulder_width / 2, wrist_z])


def test_base_pose_moves_and_turns_the_whole_body():
    p = neutral()
    p[:3] = [1.0, 2.0, np.pi / 2]
    k = MODEL.keypoints(p)
    # Facing +y: the right shoulder is on the +x side.
    np.testing.assert_allclose(
        k["shoulder_right"], [1 + D.shoulder_width / 2, 2, D.shoulder_height]
    )


def test_angle_conventions():
    p = neutral()
    p[4] = np.radians(90)  # right abduction: arm sideways, horizontal
    k = MODEL.keypoints(p)
    assert k["hand_right"][1] < -D.shoulder_width / 2 - 0.7
    np.testing.assert_allclose(k["hand_right"][2], D.shoulder_height, atol=1e-12)
    p = neutral()
    p[5] = p[9] = np.radians(90)  # flexion: both arms forward
    k = MODEL.keypoints(p)
    assert k["hand_right"][0] > 0.7 and k["hand_left"][0] > 0.7
    p = neutral()
    p[7] = np.radians(90)  # bent elbow: forearm forward
    p[6] = np.radians(45)  # internal rotation: forearm towards the belly (+y for the right)
    k = MODEL.keypoints(p)
    assert k["hand_right"][0] > 0.2 and k["hand_right"][1] > k["elbow_right"][1]
    p = neutral()
    p[3] = np.radians(60)  # torso flexion forward
    k = MODEL.keypoints(p)
    assert k["neck"][0] > 0.4 and k["pelvis"][0] == 0.0


def test_left_arm_mirrors_the_right():
    rng = np.random.default_rng(0)
    for _ in range(20):
        p = neutral()
        p[3] = rng.uniform(-0.5, 1.5)
        p[4:8] = rng.uniform(-1, 2, 4)
        p[8:12] = p[4:8]
        k = MODEL.keypoints(p)
        for name in ("shoulder", "elbow", "wrist", "hand", "handtip", "clavicle"):
            right, left = k[f"{name}_right"], k[f"{name}_left"]
            np.testing.assert_allclose(right * [1, -1, 1], left, atol=1e-12)


def test_limb_vertices_cover_the_keypoints_of_the_limb():
    p = neutral()
    p[4:8] = [0.3, 0.8, -0.4, 1.2]
    limbs = MODEL.limb_vertices(p)
    assert tuple(limbs) == LIMBS
    k = MODEL.keypoints(p)
    for limb, names in {
        "forearm_right": ("elbow_right", "wrist_right", "hand_right", "handtip_right"),
        "upper_arm_right": ("shoulder_right", "elbow_right"),
        "thorax": ("spine_chest", "neck"),
    }.items():
        vertices = limbs[limb]
        assert vertices.shape == (8, 3)
        # A box: its keypoints are convex combinations, checked in the box's own axes.
        centre = vertices.mean(axis=0)
        axes = np.linalg.svd(vertices - centre)[2]
        local = (vertices - centre) @ axes.T
        for name in names:
            point = (k[name] - centre) @ axes.T
            assert np.all(point <= local.max(axis=0) + 1e-9)
            assert np.all(point >= local.min(axis=0) - 1e-9)


def test_keypoints_of_the_arm_are_functions_of_p_only():
    p = neutral()
    p[4:8] = [0.3, 0.8, -0.4, 1.2]
    q = p.copy()
    q[8:12] = [1.0, 0.2, 0.1, 2.0]  # moving the left arm leaves the right arm alone
    a, b = MODEL.keypoints(p), MODEL.keypoints(q)
    for name in ("shoulder_right", "elbow_right", "wrist_right", "hand_right"):
        np.testing.assert_array_equal(a[name], b[name])
    assert not np.allclose(a["hand_left"], b["hand_left"])


def test_bad_configuration_raises():
    with pytest.raises(ValueError, match="shape"):
        MODEL.keypoints(np.zeros(11))
    p = neutral()
    p[5] = np.nan
    with pytest.raises(ValueError, match="finite"):
        MODEL.limb_vertices(p)


def test_dimensions_and_limits_validate():
    with pytest.raises(ValueError, match="upper_arm_length"):
        HumanModel(BodyDimensions(upper_arm_length=-0.1))
    with pytest.raises(ValueError, match="v_max"):
        HumanModel(limits=HumanLimits(v_max=float("nan")))
    with pytest.raises(ValueError, match="alpha_rate_max"):
        HumanLimits(alpha_rate_max=[1.0, 2.0]).validate()


def test_default_rates_imply_iso_13855_hand_speed():
    """a1 alone, arm straight: the hand keypoint moves at least 2.0 m/s."""
    p = neutral()
    p[4] = np.radians(40)
    dt = 1e-6
    q = p.copy()
    q[4] += MODEL.limits.alpha_rate_max[0] * dt
    speed = np.linalg.norm(MODEL.keypoints(q)["hand_right"] - MODEL.keypoints(p)["hand_right"]) / dt
    assert speed >= 2.0


def test_default_rates_reach_the_real_motion_maxima():
    """No default rate is below what real people were measured to do (beyond-the-paper.md
    item 6): the pelvis at 2.07 m/s, the wrist at 6.2 m/s (here: the fastest the model's
    wrist can move with every joint at its rate and the base walking, arms hanging)."""
    assert MODEL.limits.v_max >= 2.07
    p = neutral()
    rates = MODEL.limits.rates()
    h = 1e-7
    jacobian = np.empty((3, 12))
    for i in range(12):
        q = p.copy()
        q[i] += h
        jacobian[:, i] = (MODEL.keypoints(q)["wrist_right"] - MODEL.keypoints(p)["wrist_right"]) / h
    directions = np.random.default_rng(0).normal(size=(4000, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    # The base walks at most v_max in any horizontal direction (a disk, not a box).
    walk = MODEL.limits.v_max * np.hypot(directions[:, 0], directions[:, 1])
    speed = walk + np.abs(directions @ jacobian[:, 2:]) @ rates[2:]
    assert speed.max() >= 6.2


def test_limits_exactly_as_printed():
    arm = PAPER_ARM_LIMITS
    p = neutral()
    assert is_admissible(p, arm=arm)
    p[4] = np.radians(-9.5)
    assert not is_admissible(p, arm=arm)
    p[4] = np.radians(30)
    p[5] = np.radians(-43 + 10 - 0.5)  # below (15b)'s lower bound at a1 = 30
    assert not is_admissible(p, arm=arm)
    p[5] = np.radians(-43 + 10 + 0.5)
    assert is_admissible(p, arm=arm)
    lo3, hi3 = alpha3_bounds_deg(30, -32.5)
    assert lo3 == pytest.approx(-90 + 70 / 3 + 32.5 / 9 - 2 * 30 * 32.5 / 810)
    assert arm.alpha3_bounds_deg(30, -32.5) == pytest.approx((lo3, hi3))
    assert arm.alpha2_bounds_deg(30) == pytest.approx(alpha2_bounds_deg(30))
    p[6] = np.radians(hi3 + 0.1)
    assert not is_admissible(p, arm=arm)
    p[6] = np.radians(hi3 - 0.1)
    assert is_admissible(p, arm=arm)
    p[7] = np.radians(19.9)
    assert not is_admissible(p, arm=arm)
    p[7] = np.radians(20)
    p[3] = np.radians(90.1)
    assert not is_admissible(p, arm=arm)


def test_recorded_limits_are_the_paper_s_widened():
    arm = RECORDED_ARM_LIMITS
    assert arm.alpha1 == (-27.0, 173.0) and arm.alpha4 == PAPER_ARM_LIMITS.alpha4
    assert arm.alpha2_bounds_deg(30) == pytest.approx((-33.0, 158.0))
    lo3, hi3 = alpha3_bounds_deg(30, -32.5)
    bound = max(hi3, -lo3)
    assert arm.alpha3_bounds_deg(30, -32.5) == pytest.approx((-bound, bound))
    assert HumanLimits().arm is arm and HumanLimits(arm_limits="paper").arm is PAPER_ARM_LIMITS
    with pytest.raises(ValueError, match="human.limits.arm_limits"):
        HumanLimits(arm_limits="loose").validate()
    p = neutral()
    p[4:8] = np.radians([165.0, 30.0, -110.0, 150.0])  # over the head, rotated out (CMU 14_07)
    assert not is_admissible(p, arm=PAPER_ARM_LIMITS) and is_admissible(p)
    assert HumanModel(limits=HumanLimits(arm_limits="paper")).is_admissible(p) is False


@settings(deadline=None, max_examples=200)
@given(st.lists(st.floats(0, 1), min_size=4, max_size=4))
def test_recorded_limits_contain_the_paper_s(fractions):
    """Whatever (15) admits, the recorded limits admit: nothing the paper allows is cut."""
    arm = PAPER_ARM_LIMITS
    a1 = arm.alpha1[0] + fractions[0] * (arm.alpha1[1] - arm.alpha1[0])
    lo2, hi2 = arm.alpha2_bounds_deg(a1)
    a2 = lo2 + fractions[1] * (hi2 - lo2)
    lo3, hi3 = arm.alpha3_bounds_deg(a1, a2)
    a3 = lo3 + fractions[2] * (hi3 - lo3)
    a4 = arm.alpha4[0] + fractions[3] * (arm.alpha4[1] - arm.alpha4[0])
    assert arm_violation_deg([a1, a2, a3, a4], arm) <= 1e-9
    assert arm_violation_deg([a1, a2, a3, a4], RECORDED_ARM_LIMITS) <= 1e-9


@pytest.mark.parametrize("name", sorted(ARM_LIMITS))
@settings(deadline=None, max_examples=60)
@given(values=st.lists(st.floats(-4, 4), min_size=12, max_size=12))
def test_projection_is_admissible_and_idempotent(name, values):
    arm = ARM_LIMITS[name]
    projected = project_to_limits(np.array(values), arm)
    assert is_admissible(projected, arm=arm)
    np.testing.assert_allclose(project_to_limits(projected, arm), projected)
    np.testing.assert_array_equal(projected[:3], values[:3])


@pytest.mark.parametrize("name", sorted(ARM_LIMITS))
def test_coupled_bounds_never_cross_inside_15a(name):
    arm = ARM_LIMITS[name]
    a1 = np.linspace(*arm.alpha1, 400)
    lo2, hi2 = arm.alpha2_bounds_deg(a1)
    assert np.all(hi2 > lo2)
    a1g, a2g = np.meshgrid(a1, np.linspace(0, 1, 100))
    a2g = lo2 + a2g * (hi2 - lo2)
    lo3, hi3 = arm.alpha3_bounds_deg(a1g, a2g)
    assert np.all(hi3 > lo3)


@pytest.mark.parametrize("name", sorted(ARM_LIMITS))
@settings(deadline=None, max_examples=150)
@given(start=st.lists(st.floats(0, 1), min_size=4, max_size=4),
       target=st.lists(st.floats(0, 1), min_size=4, max_size=4),
       horizon=st.floats(0, 1.5))
def test_every_admissible_arm_within_reach_is_in_the_intervals(name, start, target, horizon):
    """Any two configurations inside the arm limits whose angles differ by at most
    ``rate * horizon``: the second lies in the first one's intervals."""
    limits = HumanLimits(arm_limits=name)
    arm = limits.arm

    def angles(fractions):
        a1 = arm.alpha1[0] + fractions[0] * (arm.alpha1[1] - arm.alpha1[0])
        lo2, hi2 = arm.alpha2_bounds_deg(a1)
        a2 = lo2 + fractions[1] * (hi2 - lo2)
        lo3, hi3 = arm.alpha3_bounds_deg(a1, a2)
        a3 = lo3 + fractions[2] * (hi3 - lo3)
        return np.radians([a1, a2, a3, arm.alpha4[0] + fractions[3] * (arm.alpha4[1] - 20.0)])

    p, q = neutral(), neutral()
    p[4:8] = p[8:12] = angles(start)
    reach = limits.rates()[4:8] * horizon
    # the target pulled towards the start until it is within reach (still admissible:
    # the fractions are interpolated, so a1, a2, a3, a4 stay within their bounds)
    for w in np.linspace(1.0, 0.0, 21):
        mixed = angles((1 - w) * np.array(start) + w * np.array(target))
        if np.all(np.abs(mixed - p[4:8]) <= reach + 1e-12):
            break
    q[4:8] = q[8:12] = mixed
    assert is_admissible(q, 1e-9, arm)
    intervals = reachable_intervals(p, horizon, limits)
    assert np.all(intervals[4:, 0] - 1e-12 <= q[4:]) and np.all(q[4:] <= intervals[4:, 1] + 1e-12)


@settings(deadline=None, max_examples=60)
@given(
    st.lists(st.floats(-4, 4), min_size=12, max_size=12),
    st.floats(0, 2),
    st.lists(st.floats(0, 1), min_size=12, max_size=12),
)
def test_reachable_intervals_contain_reachable_and_measured(values, horizon, fractions):
    """Intervals contain the measured value; every admissible config within the rates is inside."""
    p = np.array(values)
    intervals = reachable_intervals(p, horizon, MODEL.limits)
    assert np.all(intervals[:, 0] <= p) and np.all(p <= intervals[:, 1])
    # A target within rate * horizon of an admissible start, clamped admissible in order.
    start = project_to_limits(p)
    intervals = reachable_intervals(start, horizon, MODEL.limits)
    reach = MODEL.limits.rates() * horizon
    target = start + (2 * np.array(fractions) - 1) * reach
    target = project_to_limits(target)
    if np.all(np.abs(target - start) <= reach + 1e-12):
        assert np.all(intervals[:, 0] - 1e-12 <= target)
        assert np.all(target <= intervals[:, 1] + 1e-12)


def test_joint_at_its_limit_does_not_move_past_it():
    p = neutral()  # a4 = 180 deg, its upper limit
    intervals = reachable_intervals(p, 0.2, MODEL.limits)  # short of a4's lower limit too
    assert intervals[7, 1] == pytest.approx(np.pi)
    assert intervals[7, 0] == pytest.approx(np.pi - 0.2 * MODEL.limits.alpha_rate_max[3])


@settings(deadline=None, max_examples=80)
@given(
    seed=st.integers(0, 2**32 - 1),
    alpha2=st.floats(-1.2, 2.9),
    horizon=st.floats(0.0, 0.3),
    mirror=st.sampled_from([1.0, -1.0]),
    bang=st.booleans(),
)
def test_shoulder_reach_bounds_the_angles_of_any_physical_swing(seed, alpha2, horizon, mirror,
                                                                bang):
    """A humerus swung and spun within the rates, in any direction (rotation matrices, not
    Euler rates), keeps a1, a2, a3 within shoulder_reach's travel at every moment."""
    rng = np.random.default_rng(seed)
    swing_rate, spin_rate = MODEL.limits.alpha_rate_max[0], MODEL.limits.alpha_rate_max[2]
    start = np.array([rng.uniform(-0.5, 3.0), alpha2, rng.uniform(-2.0, 2.0)])
    velocities = swing_and_spin(rng, swing_rate, spin_rate, 3, bang)
    switches = np.sort(rng.uniform(0.0, horizon, 2))
    steps = 60
    dt = horizon / steps
    rotation, angles = shoulder_rotation(start, mirror), start.copy()
    for index in range(1, steps + 1):
        rotation = step(rotation, velocities[np.searchsorted(switches, (index - 0.5) * dt)], dt)
        angles = shoulder_angles(rotation, mirror, angles)
        along, twist = shoulder_reach(alpha2, swing_rate * index * dt, spin_rate * index * dt)
        moved = np.abs(angles - start)
        assert moved[0] <= along + 1e-9
        assert moved[1] <= swing_rate * index * dt + 1e-9
        assert moved[2] <= twist + 1e-9


def test_near_the_singular_pose_a_sideways_swing_needs_more_than_the_a1_rate():
    """Why shoulder_reach exists: with the arm near forward horizontal (a2 = 85 deg), a swing
    across at the humerus's rate moves a1 many times faster; a1 rate * t would miss it."""
    swing_rate = MODEL.limits.alpha_rate_max[0]
    start = np.radians([90.0, 85.0, 0.0])
    rotation = step(shoulder_rotation(start, 1.0), np.array([swing_rate, 0.0, 0.0]), 0.01)
    moved = np.abs(shoulder_angles(rotation, 1.0, start) - start)
    assert moved[0] > 5.0 * swing_rate * 0.01
    along, twist = shoulder_reach(start[1], swing_rate * 0.01, 0.0)
    assert moved[0] <= along and moved[2] <= twist
    # at the pole itself a1 and a3 are unbounded; at a2 = 0 a1 moves at the swing rate
    assert shoulder_reach(np.pi / 2, 0.01, 0.0) == (np.inf, np.inf)
    assert shoulder_reach(np.pi / 2, 0.0, 0.1) == (0.0, 0.1)  # no swing: the pose itself
    along, twist = shoulder_reach(0.0, 0.3, 0.2)
    assert along == pytest.approx(0.3) and 0.2 < twist < 0.2 + 0.3 * np.tan(0.3)


def test_measured_value_outside_limits_stays_in_its_interval():
    p = neutral()
    p[7] = np.radians(190)  # a noisy fit past straight
    intervals = reachable_intervals(p, 0.0, MODEL.limits)
    assert intervals[7, 0] <= p[7] <= intervals[7, 1]
    intervals = reachable_intervals(p, 0.5, MODEL.limits)
    assert intervals[7, 1] == pytest.approx(p[7])
