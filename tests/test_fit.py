"""Fitting the human model to skeleton keypoints: recovery, limits, missing joints."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import hrc_drake.human.fit as fit_module
from hrc_drake.human.fit import (
    TORSO_KEYPOINTS,
    FitError,
    _arm_chain,
    _torso_chain,
    _torso_rotation,
    arm_angles_from_unit,
    arm_unit_from_angles,
    fit_configuration,
)
from hrc_drake.human.limits import ARM_OFFSETS, HumanLimits, arm_violation_deg
from hrc_drake.human.model import HumanModel

MODEL = HumanModel()


def _configuration(base, rho_deg, unit_right, unit_left, arm=MODEL.limits.arm):
    p = np.zeros(12)
    p[:3] = base
    p[3] = np.radians(rho_deg)
    p[4:8] = arm_angles_from_unit(np.asarray(unit_right), arm)[0]
    p[8:12] = arm_angles_from_unit(np.asarray(unit_left), arm)[0]
    return p


REACHING = _configuration([1.0, -0.3, 3.0], 30.0, [0.2, 0.5, 0.5, 0.6], [0.1, 0.3, 0.4, 0.8])


def _keypoint_error(p, q):
    a, b = MODEL.keypoints(p), MODEL.keypoints(q)
    return max(np.linalg.norm(a[name] - b[name]) for name in a)


def _other_branch_admissible(alpha) -> bool:
    """Whether the shoulder's other branch, (a1 + 180, 180 - a2, a3 + 180) deg (the same
    arm), lies inside the limits for some whole turns of a1 and a3."""
    a1, a2, a3, a4 = np.degrees(alpha)
    return any(
        arm_violation_deg([a1 + 180 + t1, 180 - a2, a3 + 180 + t3, a4], MODEL.limits.arm) < 1e-6
        for t1 in (-360, 0) for t3 in (-360, 0))


_unit = st.floats(0.0, 1.0)
_arm = st.tuples(_unit, _unit, _unit, _unit)


@settings(deadline=None, max_examples=150, database=None)
@given(
    x=st.floats(-3.0, 3.0),
    y=st.floats(-3.0, 3.0),
    theta=st.floats(-np.pi, np.pi),
    rho=st.floats(-30.0, 90.0),
    right=_arm,
    left=_arm,
)
def test_fit_recovers_admissible_configurations(x, y, theta, rho, right, left):
    p = _configuration([x, y, theta], rho, right, left)
    assert MODEL.is_admissible(p)
    q, residual = fit_configuration(MODEL, MODEL.keypoints(p))
    assert MODEL.is_admissible(q)
    assert residual < 1e-6
    assert _keypoint_error(p, q) < 1e-5
    np.testing.assert_allclose(q[:2], p[:2], atol=1e-6)
    assert abs(np.angle(np.exp(1j * (q[2] - p[2])))) < 1e-6
    assert q[3] == pytest.approx(p[3], abs=1e-6)
    for arm in (slice(4, 8), slice(8, 12)):
        a1, a2, a3, a4 = np.degrees(p[arm])
        # Away from the arm's singularities (straight elbow: a3 is free; upper
        # arm along the a1 axis: a1 and a3 mix) and where the other shoulder branch is
        # outside the limits, the angles are unique (up to whole turns: the recorded
        # limits let a3 span more than one).
        if a4 < 170.0 and abs(abs(a2) - 90.0) > 10.0 and not _other_branch_admissible(p[arm]):
            np.testing.assert_allclose(np.angle(np.exp(1j * (q[arm] - p[arm]))), 0.0, atol=1e-4)


def test_humeral_rotation_past_180_degrees_is_recovered():
    # At a1 = 160 deg and a2 at its upper bound, (15c) lets a3 reach 185.7 deg:
    # the closed-form seed must not wrap it to -174.3 deg, outside the limits.
    model = HumanModel(limits=HumanLimits(arm_limits="paper"))
    p = _configuration([0.0, 0.0, 0.0], 90.0, [0.5, 0.5, 0.5, 0.5], [1.0, 1.0, 1.0, 0.5],
                       model.limits.arm)
    assert np.degrees(p[10]) > 180.0
    q, residual = fit_configuration(model, model.keypoints(p))
    assert residual < 1e-6
    np.testing.assert_allclose(q[8:12], p[8:12], atol=1e-4)


def test_warm_start_converges_to_the_same_fit():
    keypoints = MODEL.keypoints(REACHING)
    cold, _ = fit_configuration(MODEL, keypoints)
    warm, residual = fit_configuration(MODEL, keypoints, initial=REACHING + 0.05)
    assert residual < 1e-6
    np.testing.assert_allclose(warm, cold, atol=1e-5)


def test_noisy_keypoints_give_a_residual_of_the_noise():
    rng = np.random.default_rng(3)
    keypoints = {
        name: value + rng.normal(0.0, 0.01, 3) for name, value in MODEL.keypoints(REACHING).items()
    }
    q, residual = fit_configuration(MODEL, keypoints)
    assert 0.005 < residual < 0.03
    assert _keypoint_error(REACHING, q) < 0.06
    np.testing.assert_allclose(q[:2], REACHING[:2], atol=0.03)


def test_out_of_limits_pose_is_fitted_within_the_limits():
    p = REACHING.copy()
    p[3] = np.radians(110.0)  # beyond the 90 deg of (16)
    p[7] = np.radians(10.0)  # elbow closed beyond the 20 deg of (15d)
    keypoints = MODEL.keypoints(p)
    q, residual = fit_configuration(MODEL, keypoints)
    assert MODEL.is_admissible(q)
    assert q[3] == pytest.approx(np.radians(90.0))
    assert residual > 0.01
    # At least as good as clamping the true configuration into the limits.
    clamped = MODEL.keypoints(MODEL.project_to_limits(p))
    clamped_rms = np.sqrt(np.mean([np.sum((clamped[n] - keypoints[n]) ** 2) for n in keypoints]))
    assert residual <= clamped_rms + 1e-9


def test_missing_arm_keeps_the_previous_angles():
    keypoints = MODEL.keypoints(REACHING)
    for part in ("elbow", "wrist", "hand", "handtip"):
        del keypoints[f"{part}_left"]
    keypoints["nose"] = np.array([1.0, 0.0, 1.7])  # not in the model: ignored
    q, residual = fit_configuration(MODEL, keypoints, initial=REACHING)
    assert residual < 1e-6
    np.testing.assert_allclose(q, REACHING, atol=1e-5)
    q, _ = fit_configuration(MODEL, keypoints)
    assert q[11] == pytest.approx(np.pi)  # no previous fit: the arm hangs straight
    np.testing.assert_allclose(q[4:8], REACHING[4:8], atol=1e-4)


def test_hips_can_stand_in_for_the_pelvis():
    keypoints = MODEL.keypoints(REACHING)
    del keypoints["pelvis"]
    q, residual = fit_configuration(MODEL, keypoints)
    assert residual < 1e-6
    np.testing.assert_allclose(q[:4], REACHING[:4], atol=1e-6)


@pytest.mark.parametrize(
    "remove", [("shoulder_left",), ("shoulder_right",), ("pelvis", "hip_left")]
)
def test_too_few_keypoints_is_a_fit_error(remove):
    keypoints = MODEL.keypoints(REACHING)
    for name in remove:
        del keypoints[name]
    with pytest.raises(FitError):
        fit_configuration(MODEL, keypoints)


def test_bad_keypoints_are_a_fit_error():
    keypoints = MODEL.keypoints(REACHING)
    keypoints["elbow_left"] = np.array([np.nan, 0.0, 1.0])
    with pytest.raises(FitError, match="elbow_left"):
        fit_configuration(MODEL, keypoints)
    keypoints["elbow_left"] = np.zeros(2)
    with pytest.raises(FitError, match="3-vector"):
        fit_configuration(MODEL, keypoints)
    with pytest.raises(FitError, match="initial"):
        fit_configuration(MODEL, MODEL.keypoints(REACHING), initial=np.zeros(3))
    with pytest.raises(FitError):
        fit_configuration(MODEL, [1, 2, 3])


@settings(deadline=None, max_examples=50)
@given(_arm)
def test_limit_coordinates_are_admissible_and_invertible(unit):
    alpha = arm_angles_from_unit(np.asarray(unit))[0]
    p = np.zeros(12)
    p[4:8] = alpha
    p[8:12] = alpha
    assert MODEL.is_admissible(p)
    np.testing.assert_allclose(arm_angles_from_unit(arm_unit_from_angles(alpha))[0], alpha)


def test_torso_chain_matches_the_model():
    rng = np.random.default_rng(2)
    batch = REACHING + rng.normal(0.0, 0.5, (3, 12))
    chain = _torso_chain(MODEL)
    names = tuple(chain.index)
    assert set(names) >= set(TORSO_KEYPOINTS)
    expected = np.array([[MODEL.keypoints(p)[name] for name in names] for p in batch])
    np.testing.assert_allclose(chain(batch[:, :4])[:, chain.rows(names)], expected, atol=1e-12)


@pytest.mark.parametrize("side", ["right", "left"])
def test_arm_chain_matches_the_model_in_the_shoulder_frame(side):
    rng = np.random.default_rng(3)
    arm = slice(ARM_OFFSETS[side], ARM_OFFSETS[side] + 4)
    names = tuple(f"{part}_{side}" for part in ("elbow", "wrist", "hand", "handtip"))
    chain = _arm_chain(MODEL, side, names)
    batch = REACHING + rng.normal(0.0, 0.5, (3, 12))
    for p, shoulder_frame in zip(batch, chain(batch[:, arm].T), strict=True):
        torso = MODEL.to_world("torso", np.vstack([np.zeros(3), np.eye(3)]), p)
        np.testing.assert_allclose(torso[1:] - torso[0], _torso_rotation(p[2], p[3]).T, atol=1e-12)
        shoulder = MODEL.keypoints(p)[f"shoulder_{side}"]
        world = shoulder + (shoulder_frame * chain.mirror) @ (torso[1:] - torso[0])
        expected = np.array([MODEL.keypoints(p)[name] for name in names])
        np.testing.assert_allclose(world, expected, atol=1e-12)


def test_the_work_of_a_fit_is_bounded(monkeypatch):
    """Residual evaluations counted at the least squares: a search that runs out stops."""
    evaluations = []
    least_squares = fit_module._least_squares_box

    def counted(residuals, *args):
        def counting(batch):
            evaluations.append(1)
            return residuals(batch)

        return least_squares(counting, *args)

    monkeypatch.setattr(fit_module, "_least_squares_box", counted)
    monkeypatch.setattr(fit_module, "FIT_EVALUATIONS", 6)
    rng = np.random.default_rng(4)
    keypoints = {
        name: value + rng.normal(0.0, 0.2, 3) for name, value in MODEL.keypoints(REACHING).items()
    }
    q, residual = fit_configuration(MODEL, keypoints)
    # Past the budget only each arm's first seed still runs, once.
    assert len(evaluations) <= 6 + 2
    assert MODEL.is_admissible(q)
    assert np.isfinite(residual)
    evaluations.clear()
    monkeypatch.setattr(fit_module, "FIT_EVALUATIONS", 1000)
    fit_configuration(MODEL, keypoints)
    assert len(evaluations) > 8


@pytest.mark.parametrize("jumped", ["wrist_left", "head"])
def test_a_jumping_keypoint_is_left_out_and_its_error_still_reported(jumped):
    """An arm keypoint's jump refits only its arm, a torso keypoint's the whole body:
    either way the rest is explained exactly and the jump stays in the errors."""
    keypoints = MODEL.keypoints(REACHING)
    keypoints[jumped] = keypoints[jumped] + np.array([0.0, 0.3, 0.2])
    first, _ = fit_configuration(MODEL, {k: v for k, v in keypoints.items() if k != jumped})
    fit = fit_module.fit_keypoints(MODEL, keypoints, first, outlier_error=0.15)
    assert fit.outliers == (jumped,)
    assert fit.residual < 1e-6
    assert max(error for name, error in fit.errors.items() if name != jumped) < 1e-6
    assert fit.errors[jumped] == pytest.approx(np.hypot(0.3, 0.2), abs=1e-6)
    assert MODEL.is_admissible(fit.configuration)
    np.testing.assert_allclose(MODEL.keypoints(fit.configuration)["shoulder_left"],
                               MODEL.keypoints(REACHING)["shoulder_left"], atol=1e-6)
