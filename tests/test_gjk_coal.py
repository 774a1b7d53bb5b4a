"""Our compiled GJK (``hrc_drake.safety.gjk``) against coal, an independent library
(the Flexible Collision Library's successor; test-only), at production sizes.

Production polytopes: the predicted limbs have 288 vertices each, a whole body 7 x 288 =
2016. The reference: ``coal_reference.coal_distance``. Our distance must never exceed the
true one (a larger distance would let the robot come closer than it may) and must agree
with coal to ``AGREE`` where both are exact; the direction ``segment_hull_separation``
returns must separate the sets by at
least the distance it reports.
"""

import numpy as np
import pytest

pytest.importorskip("coal")
from coal_reference import AGREE, coal_distance  # noqa: E402

from hrc_drake.human import HumanModel, predict_occupancy  # noqa: E402
from hrc_drake.safety.gjk import segment_hull_distance, segment_hull_separation  # noqa: E402

NEVER_ABOVE = 1e-9  # m: rounding allowed on the safe side's boundary


def check(r_a, r_b, vertices, exact=True):
    r_a, r_b = np.asarray(r_a, float), np.asarray(r_b, float)
    vertices = np.ascontiguousarray(vertices, dtype=float)
    truth = coal_distance(r_a, r_b, vertices)
    ours = segment_hull_distance(r_a, r_b, vertices)
    assert ours <= truth + NEVER_ABOVE, f"GJK {ours} above the true distance {truth}"
    if exact:
        assert ours == pytest.approx(truth, abs=AGREE)
    distance, x = segment_hull_separation(r_a, r_b, vertices)
    assert distance == ours
    if np.linalg.norm(x) > 0.0:  # the plane along n = -x/|x| separates by >= distance
        n = -x / np.linalg.norm(x)
        gap = min(n @ r_a, n @ r_b) - float((vertices @ n).max())
        assert gap >= distance - AGREE
    return ours, truth


def _limbs():
    model = HumanModel()
    p = np.zeros(12)
    p[:3] = 1.4, -0.2, 2.6
    p[4:6] = 0.6, 0.3  # the right arm raised
    p[7] = p[11] = np.pi
    return [polytope.vertices for polytope in predict_occupancy(model, p, 0.6)]


LIMBS = _limbs()
BODY = np.concatenate(LIMBS)  # 1792 vertices


def _segments(rng, centre, count, spread):
    for _ in range(count):
        r_a = centre + rng.normal(size=3) * spread
        yield r_a, r_a + rng.normal(size=3) * 0.3


def test_production_sizes():
    # The ring grid's 2 + 4 x 32 normals: 256 vertices a limb (SweepSettings).
    assert {len(v) for v in LIMBS} == {256} and len(BODY) == 1792


@pytest.mark.parametrize("index", range(7))
def test_predicted_limbs(index):
    rng = np.random.default_rng(index)
    vertices = LIMBS[index]
    centre = vertices.mean(axis=0)
    for r_a, r_b in _segments(rng, centre, 12, 1.0):
        check(r_a, r_b, vertices)


def test_whole_body_hull():
    rng = np.random.default_rng(7)
    for r_a, r_b in _segments(rng, BODY.mean(axis=0), 12, 1.5):
        check(r_a, r_b, BODY)


@pytest.mark.parametrize("count", [288, 1000, 2016])
@pytest.mark.parametrize("seed", range(3))
def test_random_round_hulls(count, seed):
    """Points on an ellipsoid: every point a hull vertex, the hardest case for GJK."""
    rng = np.random.default_rng(seed)
    directions = rng.normal(size=(count, 3))
    vertices = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    vertices = vertices * rng.uniform(0.1, 0.6, size=3) + rng.normal(size=3)
    for r_a, r_b in _segments(rng, vertices.mean(axis=0), 8, 0.8):
        check(r_a, r_b, vertices)


@pytest.mark.parametrize("count", [288, 2016])
def test_flat_sets(count):
    rng = np.random.default_rng(count)
    planar = rng.normal(size=(count, 2)) * 0.3
    normal = rng.normal(size=3)
    normal /= np.linalg.norm(normal)
    u = np.cross(normal, [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    vertices = planar[:, :1] * u + planar[:, 1:] * np.cross(normal, u) + [0.3, 0.1, 1.0]
    for r_a, r_b in _segments(rng, vertices.mean(axis=0), 10, 0.5):
        check(r_a, r_b, vertices)
    # A segment parallel to the plane, above it: the distance is the height.
    above = vertices.mean(axis=0) + 0.2 * normal
    ours, truth = check(above, above + 0.1 * u, vertices)
    assert truth == pytest.approx(0.2, abs=1e-9)


@pytest.mark.parametrize("count", [288, 2016])
def test_degenerate_sets(count):
    rng = np.random.default_rng(count + 1)
    line = np.outer(rng.uniform(-1.0, 1.0, size=count), [0.3, -0.2, 0.5]) + [1.0, 0.0, 0.5]
    repeated = np.repeat(line[:3], count // 3, axis=0)  # three points, many times each
    single = np.repeat(line[:1], count, axis=0)  # one point
    for vertices in (line, repeated, single):
        for r_a, r_b in _segments(rng, vertices.mean(axis=0), 8, 0.5):
            check(r_a, r_b, vertices)


def test_touching():
    """The segment touches the hull: at a vertex, on a face, along an edge (distance 0)."""
    for vertices in (LIMBS[0], BODY):
        top = vertices[int(np.argmax(vertices[:, 2]))]
        ours, truth = check(top, top + [0.0, 0.0, 0.4], vertices)  # from the top vertex up
        assert ours <= NEVER_ABOVE
    cube = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    dense = np.concatenate([cube, np.random.default_rng(0).uniform(0, 1, size=(280, 3))])
    for r_a, r_b in (([1.0, 0.5, 0.5], [2.0, 0.5, 0.5]),  # an end on a face
                     ([1.0, -1.0, 0.5], [1.0, 2.0, 0.5]),  # along a face
                     ([1.0, 1.0, -1.0], [1.0, 1.0, 2.0])):  # along an edge
        ours, truth = check(r_a, r_b, dense, exact=False)
        assert ours <= NEVER_ABOVE and truth <= AGREE


def test_overlapping():
    """The segment inside the hull or through it: distance 0."""
    rng = np.random.default_rng(3)
    for vertices in (LIMBS[2], BODY):
        centre = vertices.mean(axis=0)
        for r_a, r_b in ((centre, centre + 0.01), (centre - 3.0, centre + 3.0)):
            ours, truth = check(r_a, r_b, vertices, exact=False)
            assert ours <= NEVER_ABOVE
        for r_a, r_b in _segments(rng, centre, 8, 0.05):
            ours, _ = check(r_a, r_b, vertices, exact=False)
