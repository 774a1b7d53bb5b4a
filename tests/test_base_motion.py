"""Motion-aware base prediction: the displacement bound, the velocity estimate, the occupancy."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from hrc_drake.human import HumanModel
from hrc_drake.human.base_motion import (
    PELVIS_ACCELERATION_MAX,
    PELVIS_SPEED_MAX,
    BaseMotion,
    MotionAwareConfig,
    best_window,
    estimate_base_velocity,
    velocity_error_bound,
)
from hrc_drake.human.limits import project_arm_deg
from hrc_drake.human.motion import MotionSegment, admissible_motion
from hrc_drake.human.occupancy import SweepSettings, predict_occupancy_slices
from hrc_drake.human.poses import HumanConfigurations
from hrc_drake.human.sweep import displacement_bound, motion_walk_caps
from hrc_drake.systems.occupancy_predictor import OccupancyPredictor

MODEL = HumanModel()
A, V = PELVIS_ACCELERATION_MAX, PELVIS_SPEED_MAX


def _bound(initial, horizon):
    return displacement_bound(initial, A, V, horizon)


def test_the_bound_is_the_integral_of_the_capped_ramp():
    s = np.linspace(0.0, 0.6, 600_001)
    for initial in (-3.0, -1.2, 0.0, 0.5, 2.07, 3.0):
        ramp = np.minimum(np.clip(initial, -V, V) + A * s, V)
        numeric = np.sum(0.5 * (ramp[1:] + ramp[:-1]) * np.diff(s))
        assert _bound(initial, 0.6) == pytest.approx(numeric, abs=1e-9)


def test_the_real_motion_figures_fit_inside_the_default_limits():
    """beyond-the-paper.md item 6: from standstill at most 0.53, 0.65, 0.78 m in 0.4-0.6 s."""
    for horizon, moved in ((0.4, 0.53), (0.5, 0.65), (0.6, 0.78)):
        assert _bound(0.0, horizon) >= moved
    assert _bound(0.0, 0.6) == pytest.approx(1.06, abs=0.005)


def _double_integrators(rng, count, horizon, steps, v0):
    """Velocities (count, steps + 1, 2) and positions under random bang-bang accelerations
    of norm A (switching at random times), the speed kept <= V by projection (which moves
    the velocity no farther than the acceleration did: the ball is convex)."""
    dt = horizon / steps
    velocity = np.array(v0, dtype=float)
    switch = rng.uniform(0.0, horizon, (count, 4))
    angles = rng.uniform(-np.pi, np.pi, (count, 5))
    velocities, positions = [velocity.copy()], [np.zeros((count, 2))]
    for k in range(steps):
        phase = (switch < (k + 0.5) * dt).sum(axis=1)
        angle = angles[np.arange(count), phase]
        velocity = velocity + A * dt * np.stack([np.cos(angle), np.sin(angle)], axis=1)
        speed = np.linalg.norm(velocity, axis=1, keepdims=True)
        velocity = velocity * np.minimum(1.0, V / speed)
        positions.append(positions[-1] + 0.5 * dt * (velocity + velocities[-1]))
        velocities.append(velocity.copy())
    return np.stack(velocities, 1), np.stack(positions, 1)


@pytest.mark.parametrize("seed", range(4))
def test_no_bang_bang_trajectory_leaves_the_bound(seed):
    rng = np.random.default_rng(seed)
    count, horizon, steps = 3000, 0.6, 120
    speed = rng.uniform(0.0, V, (count, 1))
    heading = rng.uniform(-np.pi, np.pi, (count, 1))
    v0 = speed * np.hstack([np.cos(heading), np.sin(heading)])
    error = rng.uniform(0.0, 0.8)
    noise = rng.normal(size=(count, 2))
    noise *= error * rng.uniform(0, 1, (count, 1)) / np.linalg.norm(noise, axis=1, keepdims=True)
    measured = v0 + noise
    _, positions = _double_integrators(rng, count, horizon, steps, v0)
    times = np.linspace(0.0, horizon, steps + 1)
    worst = -np.inf
    for azimuth in np.linspace(0.0, 2 * np.pi, 24, endpoint=False):
        u = np.array([math.cos(azimuth), math.sin(azimuth)])
        initial = measured @ u + error
        bound = np.array([[_bound(c, t) for t in times] for c in initial[:200]])
        worst = max(worst, float((positions[:200] @ u - bound).max()))
    assert worst <= 1e-9


def test_the_bound_is_reached_by_full_acceleration_along_u():
    """Tight: the trajectory that accelerates along u at A from u.v0 = c reaches it."""
    for c in (-1.5, 0.0, 1.0):
        dt, x, v = 1e-5, 0.0, c
        for _ in range(round(0.6 / dt)):
            nv = min(v + A * dt, V)
            x += 0.5 * dt * (v + nv)
            v = nv
        assert x == pytest.approx(_bound(c, 0.6), abs=1e-6)


def test_walk_caps_cover_the_whole_interval_and_rotate_into_the_heading_frame():
    azimuths = np.linspace(0.0, 2 * np.pi, 24, endpoint=False)
    heading = 0.7
    motion = BaseMotion((-1.2 * math.cos(heading), -1.2 * math.sin(heading)), 0.2).kernel_array(1.6)
    caps = np.empty(24)
    for horizon in (0.05, 0.1, 0.3, 0.6):
        motion_walk_caps(azimuths, heading, motion, horizon, caps)
        for q, azimuth in enumerate(azimuths):
            along = -1.2 * math.cos(azimuth) + 0.2  # heading frame: walking backwards
            largest = max(max(_bound(along, t), 0.0) for t in np.linspace(0, horizon, 61))
            assert caps[q] >= largest
            assert caps[q] == pytest.approx(largest, abs=1e-9)
    unknown = motion.copy()
    unknown[2] = np.inf
    motion_walk_caps(azimuths, heading, unknown, 0.3, caps)
    assert np.all(np.isinf(caps))


@settings(deadline=None, max_examples=60)
@given(error=st.floats(0.0, 0.05), acceleration=st.floats(0.0, A),
       phase=st.floats(0.0, 2 * np.pi), v0=st.floats(-V, V), seed=st.integers(0, 2**31))
def test_the_velocity_estimate_is_within_its_bound(error, acceleration, phase, v0, seed):
    """A trajectory with |a| <= A, positions off by at most ``error``: |v(t0) - vhat| <= e_v."""
    rng = np.random.default_rng(seed)
    times = np.arange(0.0, 0.3, 1.0 / 30.0) + rng.uniform(0.0, 0.005, 9)
    times.sort()
    direction = np.array([math.cos(phase), math.sin(phase)])
    truth = np.outer(v0 * times + 0.5 * acceleration * times**2, direction)
    noise = rng.uniform(-1.0, 1.0, truth.shape)
    noise *= error / np.maximum(np.linalg.norm(noise, axis=1, keepdims=True), 1e-300)
    velocity, bound = estimate_base_velocity(times, truth + noise, np.full(times.size, error),
                                             A)
    true_velocity = (v0 + acceleration * times[-1]) * direction
    assert np.linalg.norm(velocity - true_velocity) <= bound + 1e-9
    if error > 1e-6:
        window = best_window(error, A)
        least = velocity_error_bound(error, error, window, A)
        assert least == pytest.approx(2.0 * math.sqrt(error * A), abs=1e-12)
        for other in (0.5 * window, 2.0 * window):
            assert velocity_error_bound(error, error, other, A) >= least


def test_fewer_than_two_samples_give_no_velocity():
    assert estimate_base_velocity([0.0], [[0.0, 0.0]], [0.01], A)[1] == math.inf
    assert estimate_base_velocity([0.0, 0.0], [[0, 0], [1, 1]], [0.01, 0.01], A)[1] == math.inf


@st.composite
def motions(draw):
    """An admissible start, its velocity, segments of inputs and the slices' horizons."""
    p0 = np.zeros(12)
    p0[:2] = draw(st.tuples(st.floats(-2, 2), st.floats(-2, 2)))
    p0[2] = draw(st.floats(-np.pi, np.pi))
    p0[3] = np.radians(draw(st.floats(-30, 90)))
    for offset in (4, 8):
        raw = [draw(st.floats(lo, hi)) for lo, hi in ((-9, 160), (-50, 160), (-100, 120),
                                                       (20, 180))]
        p0[offset : offset + 4] = np.radians(project_arm_deg(np.array(raw)))
    base_model = draw(st.sampled_from(["unicycle", "omnidirectional"]))
    speed = draw(st.floats(0.0, 1.0)) * MODEL.limits.v_max
    bearing = 0.0 if base_model == "unicycle" else draw(st.floats(-np.pi, np.pi))
    velocity = speed * np.array([math.cos(p0[2] + bearing), math.sin(p0[2] + bearing)])
    segments = draw(st.lists(st.builds(
        MotionSegment, duration=st.floats(0.02, 0.4),
        rates=st.lists(st.sampled_from([-1.0, -0.5, 0.0, 0.5, 1.0]), min_size=10,
                       max_size=10),
        speed=st.sampled_from([0.0, 0.5, 1.0]), bearing=st.floats(-np.pi, np.pi)),
        min_size=1, max_size=4))
    error = draw(st.floats(0.0, 0.6))
    noise_angle = draw(st.floats(-np.pi, np.pi))
    noise = draw(st.floats(0.0, 1.0)) * error * np.array([math.cos(noise_angle),
                                                          math.sin(noise_angle)])
    horizons = np.unique(np.round(np.sort(draw(st.lists(st.floats(0.02, 0.6), min_size=1,
                                                        max_size=4))), 4))
    return p0, base_model, velocity, segments, error, velocity + noise, horizons


@settings(deadline=None, max_examples=30, suppress_health_check=[HealthCheck.too_slow])
@given(case=motions(), fitted=st.booleans())
def test_motions_within_the_acceleration_limit_stay_in_every_slice(case, fitted):
    """``fitted``: the output polytopes fitted by flips (``fit_above`` 0), which must
    cope with capped supports that are no support function."""
    p0, base_model, velocity, segments, error, measured, horizons = case
    motion = admissible_motion(MODEL, p0, segments, base_model, dt=0.01,
                               acceleration_limit=A, initial_velocity=velocity)
    sweep = SweepSettings(fit_above=0.0 if fitted else math.inf)
    slices = predict_occupancy_slices(MODEL, p0, horizons, base_model, settings=sweep,
                                      motion=BaseMotion(tuple(measured), error))
    equations = [{poly.limb: ConvexHull(poly.vertices).equations for poly in polytopes}
                 for polytopes in slices]
    for t in np.linspace(0.0, horizons[-1], 31):
        p = motion(t)
        for k in np.flatnonzero(horizons >= t - 1e-12):
            for limb, vertices in MODEL.limb_vertices(p).items():
                eq = equations[k][limb]
                assert (vertices @ eq[:, :3].T + eq[:, 3]).max() <= 1e-9, (k, limb, t)


def _forward_reach(p, horizons, motion, base_model="unicycle"):
    return np.array([max(poly.vertices[:, 0].max() for poly in polytopes)
                     for polytopes in predict_occupancy_slices(MODEL, p, horizons, base_model,
                                                               motion=motion)])


def test_a_person_standing_or_walking_away_is_predicted_tighter_at_short_horizons():
    p = np.zeros(12)
    p[[7, 11]] = np.pi
    horizons = [0.1, 0.3, 0.6]
    today = _forward_reach(p, horizons, None)
    standing = _forward_reach(p, horizons, BaseMotion((0.0, 0.0), 0.0))
    assert today[0] - standing[0] > 0.09  # 0.1 s: 0.06 m instead of 0.21 m of walk
    assert np.all(standing <= today + 1e-9)
    p[2] = np.pi  # facing and walking away from +x
    turned = _forward_reach(p, horizons, None)
    away = _forward_reach(p, horizons, BaseMotion((-1.2, 0.0), 0.3))
    # The unicycle already makes him turn round before he walks back: nothing to gain.
    assert np.all(away <= turned + 1e-9)
    # A person who may step back (omnidirectional) cannot reverse at once.
    disk = _forward_reach(p, horizons, None, "omnidirectional")
    disk_away = _forward_reach(p, horizons, BaseMotion((-1.2, 0.0), 0.3), "omnidirectional")
    assert np.all(disk - disk_away >= np.array([0.15, 0.2, 0.05]))
    walking = _forward_reach(np.where(np.arange(12) == 2, 0.0, p), horizons,
                             BaseMotion((MODEL.limits.v_max, 0.0), 0.0))
    assert np.allclose(walking, today)  # walking at full speed towards it: no gain


def test_motion_aware_config_rejects_limits_below_the_real_motion_figures():
    MotionAwareConfig().validate()
    with pytest.raises(ValueError, match="motion_aware.acceleration_limit"):
        MotionAwareConfig(acceleration_limit=6.0).validate()
    with pytest.raises(ValueError, match="motion_aware.speed_limit"):
        MotionAwareConfig(speed_limit=1.6).validate()
    with pytest.raises(ValueError, match="motion_aware.enabled"):
        MotionAwareConfig(enabled=1).validate()


def test_poses_carry_the_velocity_unknown_by_default():
    poses = HumanConfigurations(np.zeros((2, 12)), np.zeros(2))
    assert poses.base_velocities.shape == (2, 2) and np.all(np.isinf(poses.base_velocity_errors))
    with pytest.raises(ValueError, match="base_velocity_errors"):
        HumanConfigurations(np.zeros((1, 12)), np.zeros(1), base_velocity_errors=[np.nan])
    with pytest.raises(ValueError, match="base_velocities"):
        HumanConfigurations(np.zeros((1, 12)), np.zeros(1), base_velocities=[[np.inf, 0.0]])


def test_the_predictor_uses_a_measured_velocity_only_when_enabled():
    p = np.zeros((1, 12))
    p[0, [7, 11]] = np.pi
    measured = HumanConfigurations(p, np.zeros(1), base_velocities=[[0.0, 0.0]],
                          base_velocity_errors=[0.1])
    unknown = HumanConfigurations(p, np.zeros(1))

    def volume(predictor, poses):
        occupancy = predictor.predict(poses, 0.0)
        assert occupancy.valid
        return sum(ConvexHull(poly.vertices).volume for poly in occupancy.slices[0].polytopes)

    on = OccupancyPredictor(MODEL, 0.1, 0.02, slices=4, motion=MotionAwareConfig(enabled=True))
    off = OccupancyPredictor(MODEL, 0.1, 0.02, slices=4)
    assert volume(on, measured) < 0.97 * volume(off, measured)  # 6 % at 0.03 s
    assert volume(on, unknown) == pytest.approx(volume(off, unknown), rel=1e-12)
    assert volume(off, measured) == pytest.approx(volume(off, unknown), rel=1e-12)


@pytest.mark.parametrize("base_model", ["unicycle", "omnidirectional"])
def test_an_acceleration_limited_motion_respects_its_limit(base_model):
    p0 = np.zeros(12)
    p0[[7, 11]] = np.pi
    segments = [MotionSegment(0.3, [1.0] + [0.0] * 9, 1.0, 2.0),
                MotionSegment(0.3, [-1.0] + [0.0] * 9, 0.0, -2.0)]
    dt = 0.01
    motion = admissible_motion(MODEL, p0, segments, base_model, dt=dt, acceleration_limit=A,
                               initial_velocity=(0.5, 0.0))
    velocities = np.diff(motion.configurations[:, :2], axis=0) / dt
    np.testing.assert_allclose(velocities[0], [0.5, 0.0])
    changes = np.linalg.norm(np.diff(velocities, axis=0), axis=1)
    assert changes.max() <= A * dt + 1e-9 and changes.max() > 0.5 * A * dt
    assert np.linalg.norm(velocities, axis=1).max() <= MODEL.limits.v_max + 1e-9
    if base_model == "unicycle":
        headings = motion.configurations[:-1, 2]
        across = velocities[:, 1] * np.cos(headings) - velocities[:, 0] * np.sin(headings)
        assert np.abs(across).max() <= 1e-9  # along the heading
    with pytest.raises(ValueError, match="initial_velocity"):
        admissible_motion(MODEL, p0, segments, base_model, initial_velocity=(0.5, 0.0))
