"""The limb boxes of many configurations at once (``HumanModel.limb_vertices``, batched).

Measuring a run against the workers' true bodies needs every limb at every control period:
tens of thousands of configurations. This walks the model's own chains (so it agrees with
``HumanModel.to_world`` by construction, and the tests check it) with one numpy operation per
joint for all configurations together.
"""

import numpy as np

from hrc_drake.human.limits import THETA


def _rotate(points: np.ndarray, axis: int, angles: np.ndarray) -> np.ndarray:
    """Points (n, v, 3) rotated about coordinate ``axis`` by per-row ``angles`` (n,)."""
    i, j = (axis + 1) % 3, (axis + 2) % 3
    c, s = np.cos(angles)[:, None], np.sin(angles)[:, None]
    rotated = points.copy()
    rotated[..., i] = c * points[..., i] - s * points[..., j]
    rotated[..., j] = s * points[..., i] + c * points[..., j]
    return rotated


def limb_vertices_many(model, configurations) -> np.ndarray:
    """World vertices (n, limbs, v, 3) of every limb box of ``configurations`` (n, 12), limbs
    in ``model.local_limbs`` order; limbs with fewer than v vertices repeat their first (the
    hull is unchanged)."""
    p = np.asarray(configurations, dtype=float).reshape(-1, 12)
    count = max(len(v) for v in model.local_limbs.values())
    out = np.empty((p.shape[0], len(model.local_limbs), count, 3))
    for index, (limb, local) in enumerate(model.local_limbs.items()):
        padded = np.vstack([local, np.repeat(local[:1], count - len(local), axis=0)])
        points = np.broadcast_to(padded, (p.shape[0], count, 3)).copy()
        for joint in model.chains[model.limb_frames[limb]]:
            points = _rotate(points, joint.axis, joint.sign * p[:, joint.dof] + joint.angle_offset)
            points += np.asarray(joint.offset)
        points = _rotate(points, 2, p[:, THETA])
        points[..., 0] += p[:, None, 0]
        points[..., 1] += p[:, None, 1]
        out[:, index] = points
    return out
