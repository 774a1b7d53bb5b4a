"""The tightness reference's poses are admissible and reached within the horizon (checked
independently of how hrc_drake.human.reach builds them)."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from physical_arm import shoulder_angles, shoulder_rotation
from scipy.spatial.transform import Rotation

from hrc_drake.human import HumanModel
from hrc_drake.human.limits import arm_violation_deg, project_arm_deg
from hrc_drake.human.reach import (
    BASE_PARAMETERS,
    SWING_STEP,
    MotionSpace,
    _pole_distance,
    limb_vertices_batch,
    support_lower_bounds,
)

MODEL = HumanModel()


def admissible(rng) -> np.ndarray:
    p = np.zeros(12)
    p[:3] = rng.uniform([-2, -2, -np.pi], [2, 2, np.pi])
    p[3] = np.radians(rng.uniform(-30, 90))
    for offset in (4, 8):
        raw = rng.uniform([-9, -50, -100, 20], [160, 160, 120, 180])
        p[offset : offset + 4] = np.radians(project_arm_deg(raw))
    return p


def simulated_base(p, u, horizon, steps=2000):
    """The unicycle's three pieces integrated in small steps (not the exact arcs)."""
    limits = MODEL.limits
    first, second = sorted(u[:2])
    durations = horizon * np.array([first, second - first, 1.0 - second])
    x, y, heading = p[0], p[1], p[2]
    for piece, duration in enumerate(durations):
        speed = limits.v_max * u[2 + 2 * piece]
        rate = limits.omega_max * (2.0 * u[3 + 2 * piece] - 1.0)
        dt = duration / steps
        for _ in range(steps):
            x += speed * dt * np.cos(heading + 0.5 * rate * dt)
            y += speed * dt * np.sin(heading + 0.5 * rate * dt)
            heading += rate * dt
    return np.array([x, y, heading])


@settings(deadline=None, max_examples=30, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), horizon=st.sampled_from([0.05, 0.2, 0.6, 1.0]),
       base_model=st.sampled_from(["unicycle", "omnidirectional"]))
def test_every_valid_motion_is_admissible_and_reached_in_time(seed, horizon, base_model):
    rng = np.random.default_rng(seed)
    p = admissible(rng)
    space = MotionSpace(MODEL, p, horizon, base_model)
    u = rng.uniform(size=(64, space.size))
    u[:16] = np.round(u[:16])  # corners of the cube too
    q, valid = space.poses(u)
    assert valid.any()
    rates = MODEL.limits.rates()
    swings = {offset: u[:, column + 4] > 0.5 for offset, column in ((4, 1), (8, 6))}
    if horizon <= 0.2:
        assert any(np.any(valid & swinging) for swinging in swings.values())
    for row in np.flatnonzero(valid):
        target = q[row]
        assert MODEL.is_admissible(target)
        line = p.copy()
        for offset, swinging in swings.items():
            if swinging[row]:
                # The humerus swung and spun within the rates, the arm inside its limits at
                # the points checked (read here on the branch the motion follows, in steps of
                # 1/200; between the points a limit may be passed).
                mirror = 1.0 if offset == 4 else -1.0
                initial = shoulder_rotation(p[offset:offset + 3], mirror)
                turn = Rotation.from_matrix(
                    initial.T @ shoulder_rotation(target[offset:offset + 3], mirror))
                column = 1 if offset == 4 else 6
                bearing, size = 2 * np.pi * u[row, column], u[row, column + 1]
                spin = (2 * u[row, column + 2] - 1) * rates[offset + 2] * horizon
                swing = size * max(rates[offset], rates[offset + 1]) * horizon
                vector = np.array([swing * np.cos(bearing), swing * np.sin(bearing), spin])
                assert (turn.inv() * Rotation.from_rotvec(vector)).magnitude() < 1e-7
                largest = np.hypot(max(rates[offset], rates[offset + 1]), rates[offset + 2])
                checks = max(1, int(np.ceil(largest * horizon / SWING_STEP)))
                angles = p[offset:offset + 3].copy()
                for step in range(1, 201):
                    t = step / 200
                    rotation = initial @ Rotation.from_rotvec(t * vector).as_matrix()
                    angles = shoulder_angles(rotation, mirror, angles)
                    elbow = p[offset + 3] + t * (target[offset + 3] - p[offset + 3])
                    if (step * checks) % 200 == 0 or step == 200:
                        assert arm_violation_deg(np.degrees([*angles, elbow])) <= 1e-6
                np.testing.assert_allclose(angles, target[offset:offset + 3], atol=1e-6)
                line[offset:offset + 4] = target[offset:offset + 4]
        # Every other body joint within its rate limit of the measurement ...
        assert np.all(np.abs(target[3:] - line[3:]) <= rates[3:] * horizon + 1e-9)
        # ... and the straight line there admissible all along (dense check).
        for t in np.linspace(0.0, 1.0, 101):
            assert MODEL.is_admissible(line + t * (target - line), tolerance=1e-7)
        if base_model == "unicycle":
            reached = simulated_base(p, u[row, 11:], horizon)
            np.testing.assert_allclose(target[:3], reached, atol=1e-5)
        else:
            assert np.hypot(*(target[:2] - p[:2])) <= MODEL.limits.v_max * horizon + 1e-12
            assert abs(target[2] - p[2]) <= MODEL.limits.omega_max * horizon + 1e-12


def test_batch_vertices_are_the_model_s():
    rng = np.random.default_rng(1)
    q = np.array([admissible(rng) for _ in range(5)])
    for limb in MODEL.local_limbs:
        batch = limb_vertices_batch(MODEL, limb, q)
        for row in range(5):
            np.testing.assert_allclose(batch[row], MODEL.limb_vertices(q[row])[limb], atol=1e-12)


def test_search_beats_its_own_samples_and_reports_valid_motions():
    rng = np.random.default_rng(2)
    p = admissible(rng)
    space = MotionSpace(MODEL, p, 0.3)
    directions = rng.normal(size=(30, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    searched, motions = support_lower_bounds(space, "forearm_left", directions, samples=500,
                                             rng=np.random.default_rng(3))
    q, valid = space.poses(motions)
    assert valid.all()
    reached = np.einsum("nkc,nc->nk", limb_vertices_batch(MODEL, "forearm_left", q),
                        directions).max(axis=1)
    np.testing.assert_allclose(reached, searched, atol=1e-12)
    samples = rng.uniform(size=(500, space.size))
    sq, svalid = space.poses(samples)
    sampled = (limb_vertices_batch(MODEL, "forearm_left", sq[svalid]) @ directions.T).max(
        axis=(0, 1))
    assert np.all(searched >= sampled - 1e-12) and np.mean(searched - sampled) > 0.01


def test_parameters_per_limb():
    space = MotionSpace(MODEL, admissible(np.random.default_rng(4)), 0.2)
    base = list(range(11, 11 + BASE_PARAMETERS["unicycle"]))
    assert space.limb_parameters("lower_body").tolist() == base
    assert space.limb_parameters("head").tolist() == [0, *base]
    assert space.limb_parameters("forearm_right").tolist() == [0, 1, 2, 3, 4, 5, *base]
    assert space.limb_parameters("upper_arm_left").tolist() == [0, 6, 7, 8, 9, 10, *base]
    with pytest.raises(KeyError):
        MotionSpace(MODEL, np.zeros(12), 0.2, "teleport").size  # noqa: B018


def test_pole_distance_is_the_least_along_a_swing():
    """A swing's closest approach to the shoulder's singular pose, against dense samples."""
    rng = np.random.default_rng(5)
    initial = Rotation.from_euler("XYZ", rng.uniform(-3, 3, 3))
    turns = rng.normal(size=(40, 3)) * rng.uniform(0, 8, (40, 1))
    exact = _pole_distance(initial, turns)
    times = np.linspace(0.0, 1.0, 2001)
    for turn, least in zip(turns, exact, strict=True):
        humerus = (initial * Rotation.from_rotvec(times[:, None] * turn)).apply([0, 0, -1.0])
        sampled = np.arccos(np.abs(humerus[:, 0]).max())
        assert sampled - 2e-3 <= least <= sampled + 1e-9
