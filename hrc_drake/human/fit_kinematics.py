"""The closed-form kinematics that :mod:`hrc_drake.human.fit` evaluates.

The torso chain gives every keypoint off the forearms as a function of
(x, y, theta, rho); an arm chain gives one arm's keypoints in its shoulder
frame as a function of its four angles; both are compiled (numba) and
vectorised over a batch, and both are checked against the model's own
(``HumanModel.chains``, ``HumanModel.local_keypoints``) when built, so they are
the model's geometry. The arm's angles are reached through limit coordinates
``u in [0, 1]^4`` that follow the model's coupled arm limits
(:class:`hrc_drake.human.limits.ArmLimits`, read from their own coefficients):
every candidate is admissible.
"""

from functools import lru_cache

import numpy as np
from numba import njit

from hrc_drake.human.limits import (
    ALPHA4_LIMITS_DEG,
    ARM_OFFSETS,
    RECORDED_ARM_LIMITS,
    RHO,
    ArmLimits,
    rotation_bounds,
)
from hrc_drake.human.poses import CONFIGURATION_SIZE


def _rotate(points: np.ndarray, axis: int, angle: np.ndarray) -> np.ndarray:
    """Points (N, k, 3) rotated about a coordinate axis by per-batch angles (N,)."""
    i, j = (axis + 1) % 3, (axis + 2) % 3
    c = np.cos(angle)[:, None]
    s = np.sin(angle)[:, None]
    rotated = points.copy()
    rotated[..., i] = c * points[..., i] - s * points[..., j]
    rotated[..., j] = s * points[..., i] + c * points[..., j]
    return rotated


def _check_joint(joint, axis: int, dof: int, sign: float, angle_offset: float = 0.0) -> None:
    if (joint.axis, joint.dof, joint.sign, joint.angle_offset) != (axis, dof, sign, angle_offset):
        raise ValueError(f"the fit's kinematics does not match the model's joint {joint}")


class _TorsoChain:
    """World positions of the keypoints off the forearms as a function of (x, y, theta, rho).

    A point of a frame carried by the torso (the shoulders too: their
    keypoint is the arm chain's origin, which the arm's angles do not move)
    is expressed once in the torso frame; the torso joint and the base pose
    are then applied per call in closed form.
    ``index[name]`` is the keypoint's row in the result.
    """

    def __init__(self, model):
        neutral = _neutral_configuration()
        self.index = {}
        local, on_torso, offsets = [], [], []
        for name, (frame, position) in model.local_keypoints.items():
            chain = model.chains[frame]
            if frame.startswith("forearm"):
                continue
            if any(joint.dof in range(4, CONFIGURATION_SIZE) for joint in chain[:-1]):
                if np.any(np.asarray(position)):
                    raise ValueError(f"keypoint {name!r} moves with an arm: not a torso keypoint")
            point = np.asarray(position, dtype=float)
            if chain:
                torso = chain[-1]
                _check_joint(torso, axis=1, dof=RHO, sign=1.0)
                for joint in chain[:-1]:
                    angle = np.array([joint.sign * neutral[joint.dof] + joint.angle_offset])
                    point = _rotate(point[None, None], joint.axis, angle)[0, 0] + joint.offset
                offsets.append(torso.offset)
            else:
                offsets.append((0.0, 0.0, 0.0))
            self.index[name] = len(local)
            local.append(point)
            on_torso.append(bool(chain))
        self.local = np.array(local)
        self.on_torso = np.array(on_torso, dtype=bool)
        self.offsets = np.array(offsets, dtype=float)

    def rows(self, names) -> np.ndarray:
        return np.array([self.index[name] for name in names], dtype=int)

    def __call__(self, q: np.ndarray, rows=None) -> np.ndarray:
        """Positions (N, k, 3) for torso coordinates q (N, 4) = (x, y, theta, rho), of the
        keypoints in ``rows`` (all when None)."""
        if rows is None:
            return _torso_points(q, self.local, self.on_torso, self.offsets)
        return _torso_points(q, self.local[rows], self.on_torso[rows], self.offsets[rows])


@njit(cache=True)
def _torso_points(q, local, on_torso, offsets):
    """:class:`_TorsoChain` compiled: ``Rz(theta) (Ry(rho) local + offset) + (x, y, 0)``
    for each q (N, 4), ``rho`` applied to the points on the torso (``on_torso`` 1) only."""
    out = np.empty((q.shape[0], local.shape[0], 3))
    for n in range(q.shape[0]):
        ct, st = np.cos(q[n, 2]), np.sin(q[n, 2])
        cr, sr = np.cos(q[n, 3]), np.sin(q[n, 3])
        for i in range(local.shape[0]):
            c, s = (cr, sr) if on_torso[i] else (1.0, 0.0)
            bx = c * local[i, 0] + s * local[i, 2] + offsets[i, 0]
            by = local[i, 1] + offsets[i, 1]
            out[n, i, 0] = ct * bx - st * by + q[n, 0]
            out[n, i, 1] = st * bx + ct * by + q[n, 1]
            out[n, i, 2] = c * local[i, 2] - s * local[i, 0] + offsets[i, 2]
    return out


class _ArmChain:
    """One arm's keypoints in its shoulder frame as a function of the arm's four angles.

    The shoulder frame is the torso frame moved to the shoulder joint and,
    for the left arm, mirrored in the sagittal plane (y -> -y), which turns
    the left arm's chain into the right arm's: ``Rx(-a1) Ry(-a2) Rz(a3)``
    then the elbow ``Ry(a4 - 180 deg)`` (see :mod:`hrc_drake.human.model`).
    The elbow and the arm's keypoints lie on the limbs' long axes, so a
    keypoint is ``elbow_z * E - z * F`` with ``E`` the upper arm's axis and
    ``F`` the forearm's direction, written out in closed form.
    """

    def __init__(self, model, side: str, names):
        offset = ARM_OFFSETS[side]
        mirror = 1.0 if side == "right" else -1.0
        rotation, flexion, abduction, _ = model.chains[f"upper_arm_{side}"]
        elbow = model.chains[f"forearm_{side}"][0]
        _check_joint(rotation, axis=2, dof=offset + 2, sign=mirror)
        _check_joint(flexion, axis=1, dof=offset + 1, sign=-1.0)
        _check_joint(abduction, axis=0, dof=offset, sign=-mirror)
        _check_joint(elbow, axis=1, dof=offset + 3, sign=1.0, angle_offset=-np.pi)
        if any(np.any(np.asarray(joint.offset)) for joint in (rotation, flexion)):
            raise ValueError("the fit's arm kinematics needs the shoulder's axes to intersect")
        if np.any(np.asarray(elbow.offset)[:2]):
            raise ValueError("the fit's arm kinematics needs the elbow on the upper arm's axis")
        self.mirror = np.array([1.0, mirror, 1.0])
        self.elbow_z = float(elbow.offset[2])
        axial = []
        for name in names:
            frame, position = model.local_keypoints[name]
            if frame != f"forearm_{side}" or np.any(np.asarray(position)[:2]):
                raise ValueError(f"arm keypoint {name!r} must lie on the forearm's axis")
            axial.append(position[2])
        self.axial = np.array(axial, dtype=float)

    def same_points(self, other: "_ArmChain") -> bool:
        """Whether ``other`` gives the same positions (the other arm, the same keypoints)."""
        return self.elbow_z == other.elbow_z and np.array_equal(self.axial, other.axial)

    def __call__(self, alpha: np.ndarray) -> np.ndarray:
        """Positions (N, k, 3) in the shoulder frame for arm angles alpha (4, N) (rad)."""
        return _arm_points(alpha, self.elbow_z, self.axial)


@njit(cache=True)
def _arm_points(alpha, elbow_z, axial):
    """:class:`_ArmChain` compiled: ``elbow_z * E - axial * F`` for each column of alpha."""
    out = np.empty((alpha.shape[1], axial.shape[0], 3))
    for n in range(alpha.shape[1]):
        c1, s1 = np.cos(alpha[0, n]), np.sin(alpha[0, n])
        c2, s2 = np.cos(alpha[1, n]), np.sin(alpha[1, n])
        c3, s3 = np.cos(alpha[2, n]), np.sin(alpha[2, n])
        c4, s4 = np.cos(alpha[3, n]), np.sin(alpha[3, n])
        upper = (-s2, s1 * c2, c1 * c2)  # Rx(-a1) Ry(-a2) e_z
        x, y, z = c3 * s4, s3 * s4, c4  # Rz(a3) (sin a4, 0, cos a4)
        x, z = c2 * x - s2 * z, s2 * x + c2 * z  # Ry(-a2)
        forearm = (x, c1 * y + s1 * z, c1 * z - s1 * y)  # Rx(-a1)
        for i in range(axial.shape[0]):
            for j in range(3):
                out[n, i, j] = elbow_z * upper[j] - axial[i] * forearm[j]
    return out


@lru_cache(maxsize=16)
def _torso_chain(model) -> _TorsoChain:
    return _TorsoChain(model)


@lru_cache(maxsize=64)
def _arm_chain(model, side: str, names: tuple) -> _ArmChain:
    return _ArmChain(model, side, names)


@njit(cache=True)
def _angles_from_unit(u, arm):
    """Arm angles (4, N) in radians from limit coordinates u (N, 4), compiled (see
    :func:`_unit_to_angles`); ``arm``: the limits' :meth:`ArmLimits.kernel_arrays`."""
    out = np.empty((4, u.shape[0]))
    for n in range(u.shape[0]):
        a1 = arm[0, 0] + u[n, 0] * (arm[0, 1] - arm[0, 0])
        low = arm[2, 0] + arm[2, 1] * a1
        high = arm[3, 0] + arm[3, 1] * a1
        a2 = low + u[n, 1] * (high - low)
        low, high = rotation_bounds(a1, a2, arm)
        a3 = low + u[n, 2] * (high - low)
        a4 = arm[1, 0] + u[n, 3] * (arm[1, 1] - arm[1, 0])
        out[0, n] = np.radians(a1)
        out[1, n] = np.radians(a2)
        out[2, n] = np.radians(a3)
        out[3, n] = np.radians(a4)
    return out


def _unit_to_angles(u: np.ndarray, arm: ArmLimits) -> np.ndarray:
    """Arm angles (4, N) in radians from limit coordinates u (N, 4): a1 between its bounds,
    a2 between its bounds at that a1, a3 between its bounds at (a1, a2), a4 between its bounds
    (of the arm limits ``arm``)."""
    return _angles_from_unit(np.ascontiguousarray(u, dtype=float), arm.kernel_arrays())


def arm_angles_from_unit(u: np.ndarray, arm: ArmLimits = RECORDED_ARM_LIMITS) -> np.ndarray:
    """Arm angles (N, 4) in radians from limit coordinates u (N, 4) in [0, 1] of ``arm``."""
    return _unit_to_angles(np.atleast_2d(np.asarray(u, dtype=float)), arm).T


def arm_unit_from_angles(alpha: np.ndarray, arm: ArmLimits = RECORDED_ARM_LIMITS) -> np.ndarray:
    """The inverse of :func:`arm_angles_from_unit` for one arm (4,), clipped into [0, 1]."""
    a1, a2, a3, a4 = (float(value) for value in np.degrees(alpha))

    def unit(value, low, high):
        return min(max((value - float(low)) / (float(high) - float(low)), 0.0), 1.0)

    u1 = unit(a1, *arm.alpha1)
    a1 = arm.alpha1[0] + u1 * (arm.alpha1[1] - arm.alpha1[0])
    lo2, hi2 = arm.alpha2_bounds_deg(a1)
    u2 = unit(a2, lo2, hi2)
    a2 = float(lo2) + u2 * float(hi2 - lo2)
    u3 = unit(a3, *arm.alpha3_bounds_deg(a1, a2))
    u4 = unit(a4, *arm.alpha4)
    return np.array([u1, u2, u3, u4])


def _neutral_configuration() -> np.ndarray:
    """Arms hanging straight (a = 0, a4 = 180 deg), torso upright."""
    p = np.zeros(CONFIGURATION_SIZE)
    for offset in ARM_OFFSETS.values():
        p[offset + 3] = np.radians(ALPHA4_LIMITS_DEG[1])
    return p


def _torso_rotation(theta: float, rho: float) -> np.ndarray:
    """The torso frame's orientation in the world, ``Rz(theta) Ry(rho)`` (3, 3)."""
    ct, st, cr, sr = np.cos(theta), np.sin(theta), np.cos(rho), np.sin(rho)
    return np.array([[ct * cr, -st, ct * sr], [st * cr, ct, st * sr], [-sr, 0.0, cr]])
