"""The occupancy prediction contains every admissible motion of the body (paper Sec. IV-C)."""

import dataclasses

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from physical_arm import shoulder_angles, shoulder_rotation, step, swing_and_spin
from scipy.spatial import ConvexHull

from hrc_drake.human import BodyDimensions, HumanLimits, HumanModel
from hrc_drake.human.geometry import arc_samples, convex_hull, lattice_directions
from hrc_drake.human.limits import arm_violation_deg, project_arm_deg, project_to_limits
from hrc_drake.human.occupancy import (
    SweepSettings,
    base_polygon,
    predict_occupancies,
    predict_occupancy,
    predict_occupancy_slices,
    predict_occupancy_slices_batch,
)
from hrc_drake.human.reach import MotionSpace, support_lower_bounds

MODEL = HumanModel()
TOLERANCE = 1e-9


def neutral() -> np.ndarray:
    p = np.zeros(12)
    p[7] = p[11] = np.pi
    return p


def outside_distance(polytope_vertices: np.ndarray, points: np.ndarray) -> float:
    """Largest signed distance of the points outside the hull (<= 0 inside)."""
    equations = ConvexHull(polytope_vertices).equations
    return float((points @ equations[:, :3].T + equations[:, 3]).max())


def signed_volume(vertices, faces) -> float:
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


# --- geometry ---------------------------------------------------------------------------------


def test_arc_samples_split_wide_ranges():
    angles, scales = arc_samples(0.0, 3.0, np.radians(60))
    assert angles.size == 3 + 2 and np.all(np.diff(angles) > 0)
    np.testing.assert_allclose(angles[[0, -1]], [0.0, 3.0])
    np.testing.assert_allclose(scales[1:-1], 1 / np.cos(0.5))
    np.testing.assert_allclose(scales[[0, -1]], 1.0)
    with pytest.raises(ValueError, match="max_arc"):
        arc_samples(0.0, 1.0, 4.0)


def test_convex_hull_of_flat_and_degenerate_sets_is_exact():
    square = np.array([[0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1], [0.5, 0.5, 1]], dtype=float)
    vertices, faces = convex_hull(square)
    assert len(vertices) == 4 and faces.shape == (2, 3)
    assert {tuple(v) for v in vertices} == {tuple(v) for v in square[:4]}
    segment = np.array([[0, 0, 0], [1, 1, 1], [0.5, 0.5, 0.5]], dtype=float)
    vertices, faces = convex_hull(segment)
    assert len(vertices) == 2 and faces.shape == (0, 3)
    vertices, _ = convex_hull(np.ones((3, 3)))
    np.testing.assert_array_equal(vertices, np.ones((1, 3)))


# --- base models ------------------------------------------------------------------------------


def unicycle_endpoint(theta0, turn_first, v_max, omega_max, horizon, steps=400):
    """Turn on the spot at +omega_max for ``turn_first`` of the horizon, then walk straight."""
    dt = horizon / steps
    position, theta = np.zeros(2), theta0
    for k in range(steps):
        if k < turn_first * steps:
            theta += omega_max * dt
        else:
            position += v_max * dt * np.array([np.cos(theta), np.sin(theta)])
    return position


def test_paper_sector_misses_turn_then_walk_but_unicycle_contains_it():
    v_max, omega_max, horizon, theta0 = 1.6, 2.0, 0.5, 0.3
    point = unicycle_endpoint(theta0, 0.9, v_max, omega_max, horizon)
    assert np.linalg.norm(point) > 0.05
    arc = np.radians(10)
    for model, inside in (("paper", False), ("unicycle", True), ("omnidirectional", True)):
        polygon = base_polygon(model, theta0, v_max * horizon, omega_max, horizon, arc)
        hull = ConvexHull(polygon)
        distance = (hull.equations[:, :2] @ point + hull.equations[:, 2]).max()
        assert (distance <= TOLERANCE) == inside, model


def test_paper_prediction_misses_a_reachable_body_point():
    small = BodyDimensions(
        **{
            f.name: 0.01 * getattr(BodyDimensions(), f.name)
            for f in dataclasses.fields(BodyDimensions)
        }
    )
    model = HumanModel(small, HumanLimits(omega_max=2.0))
    p, horizon = neutral(), 0.5
    turned = p.copy()
    turned[2] = 0.9 * 2.0 * horizon
    turned[:2] = unicycle_endpoint(0.0, 0.9, 1.6, 2.0, horizon)
    body = model.limb_vertices(turned)["lower_body"]
    for base_model, inside in (("paper", False), ("unicycle", True)):
        polytope = predict_occupancy(model, p, horizon, base_model)[0]
        assert polytope.limb == "lower_body"
        assert (outside_distance(polytope.vertices, body) <= TOLERANCE) == inside, base_model


# --- random admissible motions ----------------------------------------------------------------


def sample_admissible(rng) -> np.ndarray:
    p = np.zeros(12)
    p[:2] = rng.uniform(-2, 2, 2)
    p[2] = rng.uniform(-np.pi, np.pi)
    p[3] = np.radians(rng.uniform(-30, 90))
    for offset in (4, 8):
        # Uniform in a box, then clamped into (15) in dependency order: admissible.
        raw = rng.uniform([-9, -50, -100, 20], [160, 160, 120, 180])
        p[offset : offset + 4] = np.radians(project_arm_deg(raw))
    return p


def simulate(rng, p0, horizon, base_model, kind, steps=40):
    """An admissible motion over [0, horizon], sampled at ``steps + 1`` times.

    Joint rates are piecewise constant within their limits (``kind``:
    "random", "bang" for +/- the maximum rate, or "turn_then_walk"); a step
    that would leave the coupled joint limits, or be pushed by them faster
    than a rate allows, keeps that arm where it is.
    """
    limits = MODEL.limits
    rates = limits.rates()
    dt = horizon / steps
    switches = np.sort(rng.uniform(0, horizon, 3))
    segments = (
        rng.choice([-1.0, 1.0], size=(4, 12))
        if kind != "random"
        else rng.uniform(-1, 1, size=(4, 12))
    )
    walk = rng.uniform(0, 1, size=(4, 2))
    turn_until = rng.uniform(0, 1) * horizon
    p, samples, t = p0.copy(), [p0.copy()], 0.0
    for _ in range(steps):
        segment = np.searchsorted(switches, t)
        u = segments[segment]
        q = p.copy()
        q[3:] += rates[3:] * u[3:] * dt
        q[3] = np.clip(q[3], np.radians(-30), np.radians(90))
        for offset in (4, 8):
            arm = slice(offset, offset + 4)
            clamped = np.radians(project_arm_deg(np.degrees(q[arm])))
            if np.all(np.abs(clamped - p[arm]) <= rates[arm] * dt + 1e-12):
                q[arm] = clamped
            else:
                q[arm] = p[arm]
        if kind == "turn_then_walk":
            omega = limits.omega_max * u[2] if t < turn_until else 0.0
            speed = 0.0 if t < turn_until else limits.v_max
        else:
            omega = limits.omega_max * u[2]
            speed = limits.v_max * (1.0 if kind == "bang" else walk[segment, 0])
        if base_model == "omnidirectional":
            direction = q[2] + 2 * np.pi * walk[segment, 1]
        else:
            direction = q[2]
        q[0] += speed * dt * np.cos(direction)
        q[1] += speed * dt * np.sin(direction)
        q[2] += omega * dt
        p, t = q, t + dt
        samples.append(p.copy())
    return samples


@settings(deadline=None, max_examples=25, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**32 - 1),
    horizon=st.floats(0.0, 0.8),
    base_model=st.sampled_from(["unicycle", "omnidirectional"]),
    kind=st.sampled_from(["random", "bang", "turn_then_walk"]),
)
def test_prediction_contains_every_admissible_motion(seed, horizon, base_model, kind):
    rng = np.random.default_rng(seed)
    p0 = sample_admissible(rng)
    assert MODEL.is_admissible(p0)
    polytopes = {poly.limb: poly for poly in predict_occupancy(MODEL, p0, horizon, base_model)}
    equations = {limb: ConvexHull(poly.vertices).equations for limb, poly in polytopes.items()}
    for p in simulate(rng, p0, horizon, base_model, kind):
        assert MODEL.is_admissible(p)
        for limb, vertices in MODEL.limb_vertices(p).items():
            eq = equations[limb]
            assert (vertices @ eq[:, :3].T + eq[:, 3]).max() <= TOLERANCE, limb


@settings(deadline=None, max_examples=25, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**32 - 1),
    last=st.floats(0.05, 0.8),
    count=st.integers(1, 6),
    base_model=st.sampled_from(["unicycle", "omnidirectional"]),
    kind=st.sampled_from(["random", "bang", "turn_then_walk"]),
)
def test_each_slice_contains_every_admissible_motion_up_to_its_horizon(seed, last, count,
                                                                       base_model, kind):
    """Slice k holds the body at every time in [0, horizons[k]], not only at the horizon."""
    rng = np.random.default_rng(seed)
    p0 = sample_admissible(rng)
    horizons = np.sort(rng.uniform(0.0, last, count))
    horizons[-1] = last
    horizons = np.unique(horizons)
    slices = predict_occupancy_slices(MODEL, p0, horizons, base_model)
    assert len(slices) == horizons.size and all(len(s) == 7 for s in slices)
    equations = [{poly.limb: ConvexHull(poly.vertices).equations for poly in polytopes}
                 for polytopes in slices]
    steps = 40
    for index, p in enumerate(simulate(rng, p0, last, base_model, kind, steps)):
        time = index * last / steps
        assert MODEL.is_admissible(p)
        for k in np.flatnonzero(horizons >= time - 1e-12):
            for limb, vertices in MODEL.limb_vertices(p).items():
                eq = equations[k][limb]
                assert (vertices @ eq[:, :3].T + eq[:, 3]).max() <= TOLERANCE, (k, limb, time)


@settings(deadline=None, max_examples=25, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**32 - 1),
    last=st.floats(0.02, 0.3),
    count=st.integers(1, 4),
    bang=st.booleans(),
)
def test_each_slice_contains_physical_arm_swings_near_the_singular_pose(seed, last, count, bang):
    """Arms that swing and spin as real ones do (rotation matrices at the clips' swing and
    spin rates, any direction), starting near forward horizontal where the shoulder's Euler
    angles are singular, while the body walks, turns and bends at its limits: every slice
    holds them up to its horizon."""
    rng = np.random.default_rng(seed)
    p0 = sample_admissible(rng)
    for offset in (4, 8):
        arm = np.degrees(p0[offset:offset + 4])
        arm[1] = rng.uniform(60.0, 120.0)
        p0[offset:offset + 4] = np.radians(project_arm_deg(arm))
    horizons = np.unique(np.append(np.sort(rng.uniform(0.01, last, count - 1)), last))
    slices = predict_occupancy_slices(MODEL, p0, horizons, "unicycle")
    equations = [{poly.limb: ConvexHull(poly.vertices).equations for poly in polytopes}
                 for polytopes in slices]
    swing_rate, spin_rate = MODEL.limits.alpha_rate_max[0], MODEL.limits.alpha_rate_max[2]
    arms = {offset: [mirror, shoulder_rotation(p0[offset:offset + 3], mirror),
                     p0[offset:offset + 3].copy(),
                     swing_and_spin(rng, swing_rate, spin_rate, 3, bang)]
            for offset, mirror in ((4, 1.0), (8, -1.0))}
    switches = np.sort(rng.uniform(0.0, last, 2))
    steps = 40
    dt = last / steps
    for index, p in enumerate(simulate(rng, p0, last, "unicycle", "bang" if bang else "random",
                                       steps)):
        time = index * dt
        for offset, state in arms.items():
            mirror, rotation, angles, velocities = state
            if index > 0:
                moved = step(rotation, velocities[np.searchsorted(switches, time - 0.5 * dt)], dt)
                turned = shoulder_angles(moved, mirror, angles)
                arm = np.degrees(np.append(turned, p[offset + 3]))
                if arm_violation_deg(arm) <= 1e-7:  # else the arm stops at its limit
                    state[1], state[2] = moved, turned
            p[offset:offset + 3] = state[2]
        assert MODEL.is_admissible(p, 1e-8)
        for k in np.flatnonzero(horizons >= time - 1e-12):
            for limb, vertices in MODEL.limb_vertices(p).items():
                eq = equations[k][limb]
                assert (vertices @ eq[:, :3].T + eq[:, 3]).max() <= TOLERANCE, (k, limb, time)


@settings(deadline=None, max_examples=12, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**32 - 1),
    horizon=st.sampled_from([0.05, 0.1, 0.3, 0.6]),
    base_model=st.sampled_from(["unicycle", "omnidirectional"]),
    arm_cores=st.booleans(),
)
def test_prediction_contains_the_farthest_reachable_poses(seed, horizon, base_model, arm_cores):
    """Adversarial: per direction, the pose that reaches farthest (searched, not sampled)."""
    rng = np.random.default_rng(seed)
    p0 = sample_admissible(rng)
    space = MotionSpace(MODEL, p0, horizon, base_model)
    directions = rng.normal(size=(40, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    settings_ = SweepSettings(arm_cores=arm_cores)
    for polytope in predict_occupancy(MODEL, p0, horizon, base_model, settings=settings_):
        reached, motions = support_lower_bounds(space, polytope.limb, directions, samples=300,
                                                sweeps=5, starts=1, rng=rng)
        assert np.all((polytope.vertices @ directions.T).max(axis=0) >= reached - TOLERANCE)


# --- properties -------------------------------------------------------------------------------


def test_zero_horizon_is_the_body_itself():
    p = sample_admissible(np.random.default_rng(3))
    for poly in predict_occupancy(MODEL, p, 0.0):
        body = MODEL.limb_vertices(p)[poly.limb]
        assert {tuple(np.round(v, 12)) for v in poly.vertices} == {
            tuple(np.round(v, 12)) for v in body
        }
        assert signed_volume(poly.vertices, poly.faces) == pytest.approx(
            ConvexHull(body).volume, rel=1e-9
        )


def volumes(model, p, horizon):
    return np.array([ConvexHull(q.vertices).volume for q in predict_occupancy(model, p, horizon)])


def test_prediction_grows_with_horizon_and_rates():
    p = sample_admissible(np.random.default_rng(4))
    small, large = volumes(MODEL, p, 0.1), volumes(MODEL, p, 0.4)
    assert np.all(large > small)
    fast = HumanModel(
        limits=HumanLimits(
            v_max=2.5, omega_max=6.0, rho_rate_max=4.0, alpha_rate_max=[10.0, 10.0, 6.0, 6.0]
        )
    )
    assert np.all(volumes(fast, p, 0.1) > small)


def test_joint_at_its_limit_does_not_sweep_past_it():
    """Only the elbow moves; from straight (180 deg, its limit) it can only bend forward."""
    still = HumanLimits(
        v_max=0.0, omega_max=0.0, rho_rate_max=0.0, alpha_rate_max=[0.0, 0.0, 0.0, 4.0]
    )
    model = HumanModel(limits=still)
    p = neutral()
    forearm = {q.limb: q for q in predict_occupancy(model, p, 0.3)}["forearm_right"]

    def fingertip(elbow_deg):
        q = p.copy()
        q[7] = np.radians(elbow_deg)
        return model.keypoints(q)["handtip_right"][None, :]

    assert outside_distance(forearm.vertices, fingertip(180)) <= TOLERANCE
    assert outside_distance(forearm.vertices, fingertip(180 - np.degrees(1.2))) <= TOLERANCE
    assert outside_distance(forearm.vertices, fingertip(195)) > 0.02  # past the limit


def test_measured_pose_outside_the_limits_stays_inside_the_prediction():
    p = neutral()
    p[7] = np.radians(195)  # past straight: a noisy fit
    p[4] = np.radians(-20)  # past (15a)
    assert not MODEL.is_admissible(p)
    for horizon in (0.0, 0.3):
        for poly in predict_occupancy(MODEL, p, horizon):
            body = MODEL.limb_vertices(p)[poly.limb]
            assert outside_distance(poly.vertices, body) <= TOLERANCE


def test_several_humans_each_with_its_horizon():
    rng = np.random.default_rng(5)
    configurations = np.array([sample_admissible(rng) for _ in range(3)])
    polytopes = predict_occupancies(MODEL, configurations, [0.0, 0.2, 0.4], humans=("a", "b", "c"))
    assert len(polytopes) == 3 * 7
    assert [q.human for q in polytopes[::7]] == ["a", "b", "c"]
    first = polytopes[:7]
    for q in first:
        assert len(q.vertices) == 8  # horizon 0: the body
    single = predict_occupancy(MODEL, configurations[2], 0.4, human="c")
    for a, b in zip(polytopes[14:], single, strict=True):
        np.testing.assert_array_equal(a.vertices, b.vertices)
    assert predict_occupancies(MODEL, np.zeros((0, 12)), 0.5) == []


PROBES = np.random.default_rng(0).normal(size=(300, 3))


def same_polytope(a, b, tolerance=1e-3) -> bool:
    """Supports within ``tolerance`` (m) along many directions: the same polytope up to the
    flips a fit could not finish (it starts from the slice before)."""
    difference = (a.vertices @ PROBES.T).max(axis=0) - (b.vertices @ PROBES.T).max(axis=0)
    return bool(np.abs(difference).max() <= tolerance * np.linalg.norm(PROBES, axis=1).max())


def test_slices_are_predictions_at_each_horizon():
    p = sample_admissible(np.random.default_rng(11))
    horizons = [0.0, 0.12, 0.3, 0.55]
    slices = predict_occupancy_slices(MODEL, p, horizons, human="w")
    assert [len(s) for s in slices] == [7, 7, 7, 7]
    assert all(q.human == "w" for s in slices for q in s)
    for polytope, body in zip(slices[0], MODEL.limb_vertices(p).values(), strict=True):
        assert len(polytope.vertices) == 8  # horizon 0: the body
        assert outside_distance(polytope.vertices, body) <= TOLERANCE
    # One horizon on its own gives the same polytopes, up to where the fits started.
    for horizon, polytopes in zip(horizons[1:], slices[1:], strict=True):
        for a, b in zip(polytopes, predict_occupancy(MODEL, p, horizon, human="w"), strict=True):
            assert same_polytope(a, b)


def test_slices_of_several_humans_with_their_own_ages():
    rng = np.random.default_rng(12)
    configurations = np.array([sample_admissible(rng) for _ in range(3)])
    times = np.array([0.1, 0.25, 0.5])
    ages = np.array([[0.0], [0.02], [0.04]])
    slices = predict_occupancy_slices_batch(MODEL, configurations, times + ages,
                                            humans=("a", "b", "c"))
    assert len(slices) == 3 and all(len(s) == 21 for s in slices)
    for k in range(3):
        assert [q.human for q in slices[k][::7]] == ["a", "b", "c"]
        single = predict_occupancy(MODEL, configurations[2], times[k] + 0.04, human="c")
        for a, b in zip(slices[k][14:], single, strict=True):
            assert a.limb == b.limb and same_polytope(a, b)
    assert predict_occupancy_slices_batch(MODEL, np.zeros((0, 12)), np.zeros((0, 2))) == [[], []]
    with pytest.raises(ValueError, match="horizons"):
        predict_occupancy_slices_batch(MODEL, configurations, times)  # not (h, K)
    with pytest.raises(ValueError, match="increase"):
        predict_occupancy_slices_batch(MODEL, configurations[:1], [[0.3, 0.3]])
    with pytest.raises(ValueError, match="finite"):
        predict_occupancy_slices(MODEL, configurations[0], [0.1, np.inf])
    with pytest.raises(ValueError, match="finite"):
        predict_occupancy_slices(MODEL, configurations[0], [-0.1, 0.2])
    with pytest.raises(ValueError, match="humans"):
        predict_occupancy_slices_batch(MODEL, configurations, times + ages, humans=("a",))


def test_short_horizon_reach_of_a_standing_worker():
    """Issue 12: at 0.1 s the forearm of a worker with arms hanging reached 1.06 m from the
    pelvis; the farthest reachable poses (searched by the tightness benchmark's reference)
    reach 0.92 m, the polytope now 0.97 m. The issue's figure is of the model it had: walking
    at 1.6 m/s, turning at 4.0 rad/s, its arms at 3.5 rad/s (4.0 the elbow). Today's
    defaults, from real people, reach 1.34 m at 0.1 s (1.02 m with the old arm rates)."""
    p = neutral()
    model = HumanModel(limits=HumanLimits(v_max=1.6, omega_max=4.0,
                                          alpha_rate_max=[3.5, 3.5, 3.5, 4.0]))
    pelvis = np.array([0.0, 0.0, model.dimensions.hip_height])
    forearm = predict_occupancy(model, p, 0.1)[4]
    assert forearm.limb == "forearm_right"
    assert np.linalg.norm(forearm.vertices - pelvis, axis=1).max() < 1.0


def test_forearms_at_a_short_horizon_stay_near_the_reachable_set():
    """Issue 12 item 4 at 0.1 s: how far each forearm's polytope reaches on average past
    the farthest poses 100 searched motions reach, for a leaning worker with both arms
    raised (the case that was loosest). Item 4 asks 0.15 m; with the Euler-rate arm it was
    0.124 and 0.121 m. Swung as real humeri swing (shoulder_reach), the right arm, 19 deg
    from the shoulder's singular pose, spans a1 and a3 whole at 0.1 s and the left one's a3
    doubles: 0.215 and 0.150 m, which these bounds hold. The old 15 deg ring grid fails them
    (0.261 and 0.188 m)."""
    p = project_to_limits(np.array([-0.08, -1.36, -1.3, 1.1, 1.11, 1.91, 1.23, 0.63, 0.09,
                                    -0.16, -0.92, 2.75]), MODEL.limits.arm)
    directions = lattice_directions(100)
    space = MotionSpace(MODEL, p, 0.1, "unicycle")
    polytopes = {poly.limb: poly for poly in predict_occupancy(MODEL, p, 0.1)}
    for limb, bound in (("forearm_right", 0.23), ("forearm_left", 0.17)):
        reference, _ = support_lower_bounds(space, limb, directions, 100,
                                            rng=np.random.default_rng(0))
        excess = (polytopes[limb].vertices @ directions.T).max(axis=0) - reference
        assert excess.min() > -1e-9  # the searched poses lie inside
        assert excess.mean() < bound, (limb, excess.mean())


def test_bad_input_raises():
    p = neutral()
    with pytest.raises(ValueError, match="shape"):
        predict_occupancy(MODEL, p[:5], 0.5)
    bad = p.copy()
    bad[0] = np.nan
    with pytest.raises(ValueError, match="finite"):
        predict_occupancy(MODEL, bad, 0.5)
    with pytest.raises(ValueError, match="horizon"):
        predict_occupancy(MODEL, p, -0.1)
    with pytest.raises(ValueError, match="horizon"):
        predict_occupancy(MODEL, p, float("inf"))
    with pytest.raises(ValueError, match="base_model"):
        predict_occupancy(MODEL, p, 0.5, base_model="teleport")
    with pytest.raises(ValueError, match="max_arc"):
        predict_occupancy(MODEL, p, 0.5, settings=SweepSettings(max_arc=0.0))
    with pytest.raises(ValueError, match="elevations"):
        predict_occupancy(MODEL, p, 0.5, settings=SweepSettings(elevations=[30.0, 0.0]))
    with pytest.raises(ValueError, match="fit_above"):
        predict_occupancy(MODEL, p, 0.5, settings=SweepSettings(fit_above=-1.0))
    with pytest.raises(ValueError, match="configurations"):
        predict_occupancies(MODEL, p, 0.5)
    with pytest.raises(ValueError, match="horizons"):
        predict_occupancies(MODEL, np.array([p, p]), [0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match="humans"):
        predict_occupancies(MODEL, np.array([p]), 0.5, humans=("a", "b"))


def test_projection_keeps_base_and_is_admissible():
    p = neutral()
    p[3] = 3.0
    projected = project_to_limits(p)
    assert MODEL.is_admissible(projected) and projected[3] == pytest.approx(np.pi / 2)


def test_every_output_setting_is_conservative():
    """Cheaper and finer settings, sampled and exact sweeps, enclosing and exact output: all
    contain sampled motions."""
    rng = np.random.default_rng(8)
    p0 = sample_admissible(rng)
    motions = [simulate(rng, p0, 0.4, "unicycle", kind) for kind in ("bang", "turn_then_walk")]
    for options in (
        {"fit_above": 1e9},
        {"fit_above": 0.0},
        {"max_arc": np.radians(60), "heading_max_arc": np.radians(30), "elevations": [0.0]},
        {"pruning_normals": 162, "sample_up_to": 8},  # every moving set swept exactly
        {"pruning_normals": 12, "sample_up_to": 4000},  # every set by arc samples
        {"fit_pruning": False, "arm_cores": True, "turn_cell": 0.2},
        {"arm_cores": True, "heading_max_arc": np.radians(5), "turn_cell": 3.0},
    ):
        polytopes = predict_occupancy(MODEL, p0, 0.4, settings=SweepSettings(**options))
        equations = {q.limb: ConvexHull(q.vertices).equations for q in polytopes}
        for samples in motions:
            for p in samples:
                for limb, vertices in MODEL.limb_vertices(p).items():
                    eq = equations[limb]
                    assert (vertices @ eq[:, :3].T + eq[:, 3]).max() <= TOLERANCE, (options, limb)


def test_faces_index_the_vertices():
    p = sample_admissible(np.random.default_rng(9))
    for poly in predict_occupancy(MODEL, p, 0.3):
        assert poly.faces.ndim == 2 and poly.faces.shape[1] == 3
        if len(poly.faces):
            assert poly.faces.min() >= 0 and poly.faces.max() < len(poly.vertices)
