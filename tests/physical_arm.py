"""Physical shoulder motions for the tests: the humerus swung and spun by rotation matrices,
not by Euler rates, and read back as the model's shoulder angles on the branch it follows.

This is how real arms move (the clips measure a swing and a spin, not a1..a3 rates), and
near a2 = +-90 deg it moves a1 and a3 faster than any fixed rate
(:func:`hrc_drake.human.limits.shoulder_reach`).
"""

import warnings

import numpy as np
from scipy.spatial.transform import Rotation


def shoulder_rotation(alpha, mirror: float) -> np.ndarray:
    """The model's shoulder ``Rx(-m a1) Ry(-a2) Rz(m a3)`` (m = 1 right arm, -1 left)."""
    return Rotation.from_euler(
        "XYZ", [-mirror * alpha[0], -alpha[1], mirror * alpha[2]]).as_matrix()


def shoulder_angles(rotation: np.ndarray, mirror: float, previous: np.ndarray) -> np.ndarray:
    """(a1, a2, a3) of ``rotation`` on the branch nearest ``previous``, unwrapped (a continuous
    motion read at small steps stays on its branch)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # gimbal lock: any split of a1/a3 serves
        x, y, z = Rotation.from_matrix(rotation).as_euler("XYZ")
    first = np.array([-mirror * x, -y, mirror * z])
    second = np.array([first[0] + np.pi, np.pi - first[1], first[2] + np.pi])
    best = None
    for branch in (first, second):
        branch = previous + (branch - previous + np.pi) % (2.0 * np.pi) - np.pi
        if best is None or np.abs(branch - previous).sum() < np.abs(best - previous).sum():
            best = branch
    return best


def swing_and_spin(rng, swing_rate: float, spin_rate: float, segments: int, bang: bool):
    """Body-frame angular velocities (segments, 3) of the upper arm: a swing across the
    humerus (its frame's x, y) of at most ``swing_rate`` and a spin about it (z) of at most
    ``spin_rate``; ``bang``: both at their limits."""
    bearing = rng.uniform(0.0, 2.0 * np.pi, segments)
    swing = swing_rate * (np.ones(segments) if bang else rng.uniform(0.0, 1.0, segments))
    spin = spin_rate * (rng.choice([-1.0, 1.0], segments) if bang
                        else rng.uniform(-1.0, 1.0, segments))
    return np.column_stack([swing * np.cos(bearing), swing * np.sin(bearing), spin])


def step(rotation: np.ndarray, velocity: np.ndarray, dt: float) -> np.ndarray:
    """The rotation after ``dt`` at body-frame angular ``velocity`` (exact for a constant one)."""
    return rotation @ Rotation.from_rotvec(velocity * dt).as_matrix()
