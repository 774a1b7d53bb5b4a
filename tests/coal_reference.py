"""The true segment-hull distance from coal, an independent library (test-only): the
reference for our compiled GJK (``test_gjk_coal``) and for the scaling's brute force
(``test_safety_scaling``).

coal's distance between a capsule of radius 0 (the segment) and the convex hull of the
vertices (qhull, via coal); for flat sets (qhull refuses them) the polygon of their 2D
hull (scipy), for collinear sets a second radius-0 capsule, for one point a capsule of
length 0.
"""

import numpy as np
import pytest

coal = pytest.importorskip("coal")
from scipy.spatial import ConvexHull  # noqa: E402

AGREE = 1e-6
"""m: how closely coal's GJK (tolerances below) gives the true distance."""


def _request():
    request = coal.DistanceRequest()
    request.gjk_tolerance = 1e-10
    request.rel_err = 0.0
    request.abs_err = 1e-10
    return request


def _frame(a, b):
    """coal transform putting a capsule's z axis on [a, b], its centre at the middle."""
    axis = b - a
    length = float(np.linalg.norm(axis))
    z = axis / length if length > 0.0 else np.array([0.0, 0.0, 1.0])
    helper = np.eye(3)[int(np.argmin(np.abs(z)))]
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    transform = coal.Transform3s()
    transform.setRotation(np.column_stack([x, np.cross(z, x), z]))
    transform.setTranslation(0.5 * (a + b))
    return coal.Capsule(0.0, length), transform


def _distance(shape_a, frame_a, shape_b, frame_b) -> float:
    result = coal.DistanceResult()
    coal.distance(shape_a, frame_a, shape_b, frame_b, _request(), result)
    return max(0.0, float(result.min_distance))  # negative: penetration; we report 0


def coal_distance(r_a, r_b, vertices) -> float:
    """The true distance between the segment and conv(vertices), by coal."""
    segment, segment_frame = _frame(np.asarray(r_a, float), np.asarray(r_b, float))
    centred = vertices - vertices.mean(axis=0)
    _, singular, basis = np.linalg.svd(centred, full_matrices=False)
    rank = int(np.count_nonzero(singular > 1e-9 * max(singular[0], 1e-300)))
    identity = coal.Transform3s()
    if rank == 0:  # one point
        return _distance(segment, segment_frame, *_frame(vertices[0], vertices[0]))
    if rank == 1:  # collinear: the hull is the segment between the extreme points
        along = centred @ basis[0]
        ends = vertices[int(np.argmin(along))], vertices[int(np.argmax(along))]
        return _distance(segment, segment_frame, *_frame(*ends))
    points = coal.StdVec_Vec3s()
    if rank == 2:  # flat (qhull refuses it): the 2D hull's polygon, fanned into triangles
        ring = vertices[ConvexHull(centred @ basis[:2].T).vertices]
        triangles = coal.StdVec_Triangle()
        for k in range(1, len(ring) - 1):
            triangles.append(coal.Triangle(0, k, k + 1))
        for vertex in ring:
            points.append(np.asarray(vertex, float))
        return _distance(segment, segment_frame, coal.Convex(points, triangles), identity)
    for vertex in vertices:
        points.append(np.asarray(vertex, float))
    return _distance(segment, segment_frame, coal.Convex.convexHull(points, False, ""),
                     identity)
