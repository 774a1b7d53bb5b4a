"""Clearance between the robot's capsules and convex bodies, for many instants at once.

``capsule_clearances`` gives, per instant, the smallest ``dist(segment, hull) - radius`` over
every capsule and every convex body (the workers' limb boxes): below or at 0 the capsule
touches the body. Compiled (numba), on the compiled GJK of ``hrc_drake.safety.gjk``: a run's
every control period is measured in well under a second. GJK returns a lower bound when
rounding stalls it, so a clearance is never reported larger than it is.
"""

import numpy as np
from numba import njit

from hrc_drake.safety.gjk import segment_hull_distance


@njit(cache=True)
def _clearances(r_a, r_b, radii, bodies):
    rows, segments, count = r_a.shape[0], r_a.shape[1], bodies.shape[1]
    out = np.empty(rows)
    for k in range(rows):
        best = np.inf
        for i in range(segments):
            for j in range(count):
                value = segment_hull_distance(r_a[k, i], r_b[k, i], bodies[k, j]) - radii[i]
                if value < best:
                    best = value
        out[k] = best
    return out


def capsule_clearances(r_a, r_b, radii, bodies) -> np.ndarray:
    """Smallest capsule-to-body clearance per instant (n,) in m.

    ``r_a``, ``r_b``: segment end points (n, m, 3); ``radii`` (m,); ``bodies``: vertices of
    convex bodies (n, b, v, 3). ``inf`` where there is no body.
    """
    r_a = np.ascontiguousarray(r_a, dtype=float)
    r_b = np.ascontiguousarray(r_b, dtype=float)
    bodies = np.ascontiguousarray(bodies, dtype=float)
    if bodies.shape[0] != r_a.shape[0] or r_a.shape != r_b.shape:
        raise ValueError("capsule_clearances: one row of segments and bodies per instant")
    if bodies.shape[1] == 0 or r_a.shape[0] == 0:
        return np.full(r_a.shape[0], np.inf)
    return _clearances(r_a, r_b, np.ascontiguousarray(radii, dtype=float), bodies)
