"""The kinematic human model of the paper (Fig. 2, Fig. 4): frames, limbs, keypoints.

Configuration ``p = [x, y, theta, rho, a1..a4 right, a1..a4 left]`` (m, rad).

Conventions (world z up; the body frame B has x forward, y to the left, z up):

- Base: B is at floor level at (x, y, 0), rotated by ``theta`` about z
  (``theta = 0`` faces world +x).
- Torso: the torso frame is at the hip pivot, ``hip_height`` above the base,
  rotated by ``rho`` about B's y axis (the hip's lateral axis): positive
  ``rho`` bends forward, towards the heading. Thorax, head and both shoulders
  are fixed on it. The legs and pelvis (``lower_body``) move with the base only.
- Arms (right arm; the left arm is its mirror image in the sagittal plane).
  At ``a = 0`` with ``a4 = 180`` deg the arm hangs straight down. The shoulder
  rotation is ``Rx(-a1) Ry(-a2) Rz(a3)`` in the torso frame (for the left arm
  ``Rx(a1) Ry(-a2) Rz(-a3)``):

  - ``a1``: abduction, elevation of the arm sideways, out of the body
    (range (15a) -9..160 deg: the trunk stops adduction just past 0);
  - ``a2``: flexion, forward elevation about the (abducted) lateral axis
    ((15b) -43..153 deg at a1 = 0: extension behind the body is negative);
  - ``a3``: humeral rotation about the upper arm's long axis, positive inwards
    (internal rotation brings the forearm of a bent elbow towards the belly);
  - ``a4``: the elbow's included angle, ``Ry(a4 - 180 deg)`` in the upper-arm
    frame: 180 deg is straight, 20 deg fully bent ((15d)); a bent elbow
    points the forearm forward at ``a = 0``.

Limbs are boxes (8 vertices) circumscribing the capsules of the body parts, so
a limb polytope contains the part; the arm boxes reach ``radius`` past each
joint so they cover the joints as well.

Default dimensions: a large adult, rounded 95th-percentile male values of the
ANSUR II survey (Gordon et al., "2012 Anthropometric Survey of U.S. Army
Personnel", NATICK/TR-15/007, 2014): stature 1.87 m, acromial height 1.545 m,
biacromial breadth 0.45 m, shoulder-elbow length 0.40 m, forearm-hand length
0.52 m (elbow-wrist 0.31 m, hand length 0.21 m), trochanterion height 1.00 m,
hip breadth 0.385 m, chest depth 0.29 m, head length 0.21 m, head breadth
0.165 m, head height (chin to vertex) 0.25 m. Joint centres lie inside the
surface landmarks: the shoulder joint centres are 0.05 m below the acromion
and 0.025 m inside it. Arm radii circumscribe the limb's cross-section (upper
arm 0.065 m, forearm and hand 0.06 m). The lower body is a frustum from the
hips down to the feet, widened at the floor to cover a stride
(``stride_half_length``) and the stance.
"""

from dataclasses import astuple, dataclass, fields

import numpy as np
from scipy.spatial import ConvexHull, HalfspaceIntersection

from hrc_drake.human.geometry import rotate_about_axis
from hrc_drake.human.limits import (
    ARM_OFFSETS,
    RHO,
    THETA,
    HumanLimits,
    check_configuration,
    is_admissible,
    project_to_limits,
    reachable_intervals,
)

LIMBS = (
    "lower_body",
    "thorax",
    "head",
    "upper_arm_right",
    "forearm_right",
    "upper_arm_left",
    "forearm_left",
)
"""Limb names; ``forearm_*`` is the forearm with the hand."""

KEYPOINTS = (
    "pelvis",
    "spine_navel",
    "spine_chest",
    "neck",
    "head",
    "clavicle_right",
    "shoulder_right",
    "elbow_right",
    "wrist_right",
    "hand_right",
    "handtip_right",
    "clavicle_left",
    "shoulder_left",
    "elbow_left",
    "wrist_left",
    "hand_left",
    "handtip_left",
    "hip_right",
    "knee_right",
    "ankle_right",
    "foot_right",
    "hip_left",
    "knee_left",
    "ankle_left",
    "foot_left",
)
"""Azure Kinect Body Tracking joint names (lower case) the model defines."""


@dataclass
class BodyDimensions:
    """Body dimensions (m); defaults: 95th-percentile male (module docstring)."""

    stature: float = 1.87
    hip_height: float = 1.00
    neck_height: float = 1.60
    shoulder_height: float = 1.495
    shoulder_width: float = 0.40
    torso_width: float = 0.45
    torso_depth: float = 0.29
    head_length: float = 0.21
    head_breadth: float = 0.165
    head_height: float = 0.25
    upper_arm_length: float = 0.40
    upper_arm_radius: float = 0.065
    forearm_length: float = 0.31
    hand_length: float = 0.21
    forearm_radius: float = 0.06
    hip_breadth: float = 0.385
    hip_depth: float = 0.30
    stride_half_length: float = 0.40
    stance_half_width: float = 0.25

    def validate(self, prefix: str = "human.dimensions") -> None:
        for item in fields(self):
            value = getattr(self, item.name)
            if not isinstance(value, (int, float)) or not np.isfinite(value) or value <= 0.0:
                raise ValueError(f"{prefix}.{item.name} must be a finite number > 0, got {value!r}")
        if not self.hip_height < self.shoulder_height < self.neck_height < self.stature:
            raise ValueError(
                f"{prefix}: need hip_height < shoulder_height < neck_height < stature, got "
                f"{self.hip_height}, {self.shoulder_height}, {self.neck_height}, {self.stature}"
            )


@dataclass(frozen=True)
class Joint:
    """One revolute DOF: ``x_parent = offset + Rot(axis, sign * p[dof] + angle_offset) x``."""

    axis: int
    dof: int
    sign: float
    angle_offset: float
    offset: tuple


def _grown(vertices: np.ndarray, margin: float) -> np.ndarray:
    """Vertices of the convex limb moved out by ``margin`` along every face normal.

    The result contains the Minkowski sum of the limb with a ball of radius
    ``margin`` (a box becomes the box grown by ``margin`` each way). The limbs
    are simple polyhedra (three faces at each vertex), so the count stays the same.
    """
    if margin == 0.0:
        return vertices
    hull = ConvexHull(vertices)
    planes = np.unique(np.round(hull.equations, 12), axis=0)
    planes[:, 3] -= margin
    grown = HalfspaceIntersection(planes, vertices.mean(axis=0)).intersections
    return np.unique(np.round(grown, 12), axis=0)


def _box(x_range, y_range, z_range) -> np.ndarray:
    grid = np.array(np.meshgrid(x_range, y_range, z_range, indexing="ij"))
    return grid.reshape(3, -1).T.copy()


class HumanModel:
    """Forward kinematics, limbs and keypoints of the human model (module docstring).

    ``chains[frame]`` lists the joints from ``frame`` towards the base frame,
    innermost first; the base heading and position follow. Both the forward
    kinematics and the occupancy sweep walk these chains, so they agree.
    """

    def __init__(
        self,
        dimensions: BodyDimensions | None = None,
        limits: HumanLimits | None = None,
        margin: float = 0.0,
        keypoint_positions: dict | None = None,
    ):
        self.dimensions = dimensions if dimensions is not None else BodyDimensions()
        self.limits = limits if limits is not None else HumanLimits()
        self.dimensions.validate()
        self.limits.validate()
        if not (isinstance(margin, int | float) and np.isfinite(margin) and margin >= 0.0):
            raise ValueError(f"margin must be a finite number >= 0, got {margin!r}")
        self.margin = float(margin)
        d = self.dimensions
        torso = Joint(axis=1, dof=RHO, sign=1.0, angle_offset=0.0, offset=(0.0, 0.0, d.hip_height))
        self.chains = {"base": (), "torso": (torso,)}
        for side, offset in ARM_OFFSETS.items():
            mirror = 1.0 if side == "right" else -1.0
            shoulder = (0.0, -mirror * d.shoulder_width / 2.0, d.shoulder_height - d.hip_height)
            upper_arm = (
                Joint(
                    axis=2, dof=offset + 2, sign=mirror, angle_offset=0.0, offset=(0.0, 0.0, 0.0)
                ),
                Joint(axis=1, dof=offset + 1, sign=-1.0, angle_offset=0.0, offset=(0.0, 0.0, 0.0)),
                Joint(axis=0, dof=offset, sign=-mirror, angle_offset=0.0, offset=shoulder),
                torso,
            )
            elbow = Joint(
                axis=1,
                dof=offset + 3,
                sign=1.0,
                angle_offset=-np.pi,
                offset=(0.0, 0.0, -d.upper_arm_length),
            )
            self.chains[f"upper_arm_{side}"] = upper_arm
            self.chains[f"forearm_{side}"] = (elbow,) + upper_arm
        self.limb_frames = {
            "lower_body": "base",
            "thorax": "torso",
            "head": "torso",
            "upper_arm_right": "upper_arm_right",
            "forearm_right": "forearm_right",
            "upper_arm_left": "upper_arm_left",
            "forearm_left": "forearm_left",
        }
        self.local_limbs = {
            limb: _grown(vertices, self.margin) for limb, vertices in self._make_limbs().items()
        }
        self.local_keypoints = self._make_keypoints(keypoint_positions or {})

    def body_key(self) -> tuple:
        """What the limbs depend on: equal keys give equal occupancies (for caching models)."""
        return astuple(self.dimensions) + (self.margin,)

    def _make_limbs(self) -> dict:
        d = self.dimensions
        torso_top = d.neck_height - d.hip_height
        head_centre = d.stature - d.head_height / 2.0 - d.hip_height
        r_u, r_f = d.upper_arm_radius, d.forearm_radius
        floor = np.array(
            [
                [sx * d.stride_half_length, sy * d.stance_half_width, 0.0]
                for sx in (-1, 1)
                for sy in (-1, 1)
            ]
        )
        hips = np.array(
            [
                [sx * d.hip_depth / 2.0, sy * d.hip_breadth / 2.0, d.hip_height]
                for sx in (-1, 1)
                for sy in (-1, 1)
            ]
        )
        upper_arm = _box((-r_u, r_u), (-r_u, r_u), (-d.upper_arm_length - r_u, r_u))
        forearm = _box((-r_f, r_f), (-r_f, r_f), (-d.forearm_length - d.hand_length, r_f))
        return {
            "lower_body": np.vstack([floor, hips]),
            "thorax": _box(
                (-d.torso_depth / 2.0, d.torso_depth / 2.0),
                (-d.torso_width / 2.0, d.torso_width / 2.0),
                (0.0, torso_top),
            ),
            "head": _box(
                (-d.head_length / 2.0, d.head_length / 2.0),
                (-d.head_breadth / 2.0, d.head_breadth / 2.0),
                (head_centre - d.head_height / 2.0, head_centre + d.head_height / 2.0),
            ),
            "upper_arm_right": upper_arm,
            "forearm_right": forearm,
            "upper_arm_left": upper_arm.copy(),
            "forearm_left": forearm.copy(),
        }

    def _make_keypoints(self, overrides: dict) -> dict:
        """Keypoint name -> (frame, position in that frame); ``overrides`` name -> position.

        An override moves a keypoint within its own frame (where a tracker puts
        it, from :mod:`hrc_drake.human.calibration`); the frame stays the one
        below, so the fit's closed-form chains still apply.
        """
        d = self.dimensions
        shoulder_z = d.shoulder_height - d.hip_height
        torso_top = d.neck_height - d.hip_height
        head_centre = d.stature - d.head_height / 2.0 - d.hip_height
        keypoints = {
            "pelvis": ("base", (0.0, 0.0, d.hip_height)),
            "spine_navel": ("torso", (0.0, 0.0, 0.35 * torso_top)),
            "spine_chest": ("torso", (0.0, 0.0, 0.65 * torso_top)),
            "neck": ("torso", (0.0, 0.0, torso_top)),
            "head": ("torso", (0.0, 0.0, head_centre)),
        }
        hip_y, knee_z, ankle_z = d.hip_breadth / 4.0, 0.52 * d.hip_height, 0.08 * d.hip_height
        for side in ARM_OFFSETS:
            mirror = 1.0 if side == "right" else -1.0
            forearm = f"forearm_{side}"
            keypoints.update(
                {
                    f"clavicle_{side}": (
                        "torso",
                        (0.0, -mirror * d.shoulder_width / 4.0, shoulder_z),
                    ),
                    f"shoulder_{side}": (f"upper_arm_{side}", (0.0, 0.0, 0.0)),
                    f"elbow_{side}": (forearm, (0.0, 0.0, 0.0)),
                    f"wrist_{side}": (forearm, (0.0, 0.0, -d.forearm_length)),
                    f"hand_{side}": (forearm, (0.0, 0.0, -d.forearm_length - d.hand_length / 2.0)),
                    f"handtip_{side}": (forearm, (0.0, 0.0, -d.forearm_length - d.hand_length)),
                    f"hip_{side}": ("base", (0.0, -mirror * hip_y, d.hip_height)),
                    f"knee_{side}": ("base", (0.0, -mirror * hip_y, knee_z)),
                    f"ankle_{side}": ("base", (0.0, -mirror * hip_y, ankle_z)),
                    f"foot_{side}": ("base", (0.12, -mirror * hip_y, 0.03)),
                }
            )
        for name, position in overrides.items():
            if name not in keypoints or keypoints[name][0] not in ("base", "torso"):
                raise ValueError(f"keypoint {name!r} cannot be placed (only base and torso ones)")
            position = np.asarray(position, dtype=float)
            if position.shape != (3,) or not np.all(np.isfinite(position)):
                raise ValueError(f"keypoint {name!r} position must be 3 finite numbers")
            keypoints[name] = (keypoints[name][0], position)
        return {name: (keypoints[name][0], np.array(keypoints[name][1])) for name in KEYPOINTS}

    def to_base(self, frame: str, points, p) -> np.ndarray:
        """Points (n, 3) of ``frame`` expressed in the base frame B at configuration ``p``."""
        points = np.array(points, dtype=float, copy=True)
        for joint in self.chains[frame]:
            angle = joint.sign * p[joint.dof] + joint.angle_offset
            points = rotate_about_axis(points, joint.axis, angle) + joint.offset
        return points

    def to_world(self, frame: str, points, p) -> np.ndarray:
        """Points (n, 3) of ``frame`` in the world frame at configuration ``p``."""
        p = check_configuration(p)
        in_base = self.to_base(frame, points, p)
        return rotate_about_axis(in_base, 2, p[THETA]) + np.array([p[0], p[1], 0.0])

    def limb_vertices(self, p) -> dict:
        """Limb name -> (8, 3) vertices of its box in the world frame."""
        return {
            limb: self.to_world(self.limb_frames[limb], vertices, p)
            for limb, vertices in self.local_limbs.items()
        }

    def keypoints(self, p) -> dict:
        """Keypoint name (Azure Kinect, lower case) -> (3,) world position."""
        p = check_configuration(p)
        by_frame = {}
        for name, (frame, position) in self.local_keypoints.items():
            by_frame.setdefault(frame, []).append((name, position))
        result = {}
        for frame, items in by_frame.items():
            world = self.to_world(frame, np.array([position for _, position in items]), p)
            result.update({name: world[i] for i, (name, _) in enumerate(items)})
        return {name: result[name] for name in KEYPOINTS}

    def is_admissible(self, p, tolerance: float = 1e-9) -> bool:
        """Whether ``p`` is inside the arm limits ``limits.arm`` and (16)."""
        return is_admissible(p, tolerance, self.limits.arm)

    def project_to_limits(self, p) -> np.ndarray:
        """``p`` clamped into the joint limits (see :func:`limits.project_to_limits`)."""
        return project_to_limits(p, self.limits.arm)

    def reachable_intervals(self, p, horizon: float) -> np.ndarray:
        """Per-DOF intervals (12, 2) reachable within ``horizon`` (eq. 17, limited)."""
        return reachable_intervals(p, horizon, self.limits)
