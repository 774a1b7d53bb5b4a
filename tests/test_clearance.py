"""Clearance to the true body every control period: batched limbs, compiled distances."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from hrc_drake.human.limbs import limb_vertices_many
from hrc_drake.human.model import HumanModel
from hrc_drake.robot.irb140 import make_irb140_plant
from hrc_drake.robot.segments import SegmentKinematics, load_segments
from hrc_drake.safety import segment_polytope_distance
from hrc_drake.safety.clearance import capsule_clearances
from hrc_drake.simulation import body_clearance, true_body_clearances


def test_batched_limbs_are_the_models():
    model = HumanModel()
    rng = np.random.default_rng(3)
    configurations = rng.uniform(-2.5, 2.5, (40, 12))
    batched = limb_vertices_many(model, configurations)
    for k, p in enumerate(configurations):
        for j, vertices in enumerate(model.limb_vertices(p).values()):
            assert np.allclose(batched[k, j, : len(vertices)], vertices, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_compiled_clearances_are_the_per_pair_minimum(seed):
    rng = np.random.default_rng(seed)
    rows, segments, bodies = 5, 3, 4
    r_a = rng.uniform(-1, 1, (rows, segments, 3))
    r_b = r_a + rng.uniform(-0.5, 0.5, (rows, segments, 3))
    radii = rng.uniform(0.01, 0.2, segments)
    hulls = rng.uniform(-1, 1, (rows, bodies, 1, 3)) + rng.uniform(-0.3, 0.3, (rows, bodies, 8, 3))
    result = capsule_clearances(r_a, r_b, radii, hulls)
    for k in range(rows):
        expected = min(segment_polytope_distance(r_a[k, i], r_b[k, i], hulls[k, j]) - radii[i]
                       for i in range(segments) for j in range(bodies))
        assert abs(result[k] - expected) < 1e-9


def test_run_clearance_finds_the_touching_row():
    kinematics = SegmentKinematics(make_irb140_plant(), load_segments(), 0.0)
    model = HumanModel()
    q = np.zeros((3, 6))
    r_a, r_b, _, _ = kinematics.evaluate(q[0])
    far, near = np.zeros(12), np.zeros(12)
    far[[0, 2, 7, 11]] = [5.0, np.pi, np.pi, np.pi]
    near[[0, 2, 7, 11]] = [r_b[-1, 0] + 0.1, np.pi, np.pi, np.pi]  # the tool inside his chest
    log = {"time": np.arange(3) * 0.004, "q": q,
           "human_configurations": np.stack([far, near, far])[:, None, :]}
    clearances = true_body_clearances(log, model, kinematics)
    assert clearances[0] > 3.0 and clearances[2] == clearances[0]
    assert clearances[1] <= 0.0
    assert body_clearance(log, model, kinematics) == clearances[1]
    nobody = dict(log, human_configurations=np.zeros((3, 0, 12)))
    assert np.all(np.isinf(true_body_clearances(nobody, model, kinematics)))
