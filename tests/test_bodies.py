"""Per-human bodies and margins: grown limbs, the model cache, HumanConfigurations' new fields."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from hrc_drake.human import BodyDimensions, HumanConfigurations, HumanModel
from hrc_drake.human.bodies import MARGIN_STEP, ModelCache, quantized_margin

BASE = HumanModel()
GROWN = HumanModel(margin=0.07)


@settings(max_examples=60, deadline=None)
@given(
    limb=st.sampled_from(sorted(BASE.local_limbs)),
    weights=st.lists(st.floats(0.0, 1.0), min_size=8, max_size=8),
    direction=st.tuples(*[st.floats(-1.0, 1.0)] * 3),
)
def test_a_grown_limb_contains_the_limb_plus_a_ball_of_the_margin(limb, weights, direction):
    vertices = BASE.local_limbs[limb]
    w = np.asarray(weights) + 1e-9
    point = (w / w.sum()) @ vertices  # a point of the limb
    d = np.asarray(direction)
    d = d / max(np.linalg.norm(d), 1e-9) * 0.07 * 0.999
    planes = ConvexHull(GROWN.local_limbs[limb]).equations
    assert np.all(planes[:, :3] @ (point + d) + planes[:, 3] <= 1e-9)


def test_grown_boxes_keep_eight_vertices_and_grow_each_way():
    for limb, vertices in GROWN.local_limbs.items():
        assert vertices.shape == (8, 3)
        if limb != "lower_body":
            np.testing.assert_allclose(vertices.max(axis=0), BASE.local_limbs[limb].max(axis=0)
                                       + 0.07, atol=1e-9)


def test_margins_round_up_and_models_are_shared():
    assert quantized_margin(0.0) == 0.0
    assert quantized_margin(0.031) >= 0.031 and quantized_margin(0.031) == pytest.approx(0.04)
    cache = ModelCache(BASE, size=2)
    assert cache.model(None, 0.0) is BASE
    short = BodyDimensions(shoulder_height=1.30, neck_height=1.40, stature=1.70, hip_height=0.9)
    a = cache.model(short, 0.032)
    assert cache.model(BodyDimensions(**vars(short)), 0.038) is a  # same body, same step
    assert a.margin == pytest.approx(4 * MARGIN_STEP) and a.dimensions == short
    cache.model(short, 0.2)
    cache.model(short, 0.3)  # past the size: the least recently used goes
    assert cache.model(short, 0.032) is not a


def test_measured_configurations_carry_bodies_and_margins_with_defaults():
    p = np.zeros((2, 12))
    poses = HumanConfigurations(configurations=p, times=np.zeros(2))
    assert poses.bodies == (None, None) and np.all(poses.margins == 0.0)
    with pytest.raises(ValueError, match="margins"):
        HumanConfigurations(configurations=p, times=np.zeros(2), margins=[0.1, -0.1])
    with pytest.raises(ValueError, match="bodies"):
        HumanConfigurations(configurations=p, times=np.zeros(2), bodies=(None,))
    with pytest.raises(ValueError, match="margin"):
        HumanModel(margin=-0.01)
