"""A plant's kinematic tree compiled into numpy, for the segment kinematics of every step.

pydrake gives the segments' end points and Jacobians with one call per body and quantity
(8 calls, about 60 us a step on a slow machine). The tree read once from the plant's
joint objects (each joint's fixed frame on its parent, its axis, its child body's pose in
its moving frame) gives every tracked point and its translational Jacobian in about twenty
numpy calls: one batched product for all joint motions, one 4x4 product per joint, one
product for all points and axes, one for all Jacobian columns ``axis_k x (p - origin_k)``
(``axis_k`` for a prismatic joint), zeroed for joints not upstream of the point.

Only revolute, prismatic and weld joints are read; `compile_chain` refuses anything else
(`UnsupportedJoint`), and the caller then keeps pydrake's path. The plant stays the source
of truth: `SegmentKinematics` checks a compiled chain against it before using it, and
logs a warning (logger ``hrc_drake.robot``) when it falls back to the plant.

Reading the code, for a newcomer:

- `compile_chain` walks the plant once. Welds are folded into the fixed poses around them,
  so the chain is a list of *moving* joints only, parents before children. Each joint
  ``k`` keeps ``pre`` (4x4: its fixed frame F on the parent, in the parent joint's moving
  frame M, welds included), its unit ``axis`` (in F = M at q = 0), and which ``q`` entry
  and Jacobian column it drives. Each tracked point keeps the joint it rides on
  (``attach``, -1 for the world) and its position in that joint's moving frame.
- `KinematicChain.__init__` turns that into index arrays, so that `evaluate` is a fixed
  sequence of whole-array numpy products with no Python loop over points: the only loop is
  over the joints (six for the IRB 140), one 4x4 product each, to chain the poses.
- ``world = poses @ local`` is the one big product: its rows are the 4 rows of every
  joint's world pose (and the world's, last), its columns the tracked points, the joint
  origins, axes and negated axes, and a zero column. Everything `evaluate` returns is read
  out of it by precomputed flat indices (``take``): that is what ``flat(block, component,
  column)`` builds.
- Jacobian column ``k`` of a point ``p`` is ``w_k x (p - o_k)`` (``w_k``, ``o_k``: joint
  k's world axis and origin) when joint ``k`` is upstream of ``p``, else zero (the
  ``_upstream`` mask); it is computed as ``[w_k]x p - [w_k]x o_k`` for all points at once.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex

# [w]x[i, j] = _SIGN[i, j] * w[_PICK[i, j]]: the cross-product matrix of w.
_PICK = np.array([[0, 2, 1], [2, 0, 0], [1, 0, 0]])
_SIGN = np.array([[0.0, -1.0, 1.0], [1.0, 0.0, -1.0], [-1.0, 1.0, 0.0]])


class UnsupportedJoint(ValueError):
    """The tree holds a joint (or a topology) the compiled chain does not read."""


def _matrix(transform) -> np.ndarray:
    return np.asarray(transform.GetAsMatrix4(), dtype=float)


def _skew4(axis: np.ndarray) -> np.ndarray:
    generator = np.zeros((4, 4))
    generator[:3, :3] = _SIGN * axis[_PICK]
    return generator


class KinematicChain:
    """World positions and translational Jacobians of points fixed in a plant's bodies.

    Built by `compile_chain`. ``evaluate(q)`` returns ``(positions (N, 3), jacobian (N, 3,
    n))`` with ``n`` Jacobian columns (``num_columns``), fresh arrays on every call.
    """

    def __init__(self, joints: list[dict], attach: np.ndarray, local: np.ndarray,
                 num_positions: int, num_columns: int):
        count, points = len(joints), local.shape[1]
        self.num_positions, self.num_columns = num_positions, num_columns
        self._points = points
        q_index = np.array([joint["q"] for joint in joints], dtype=np.int64)
        self._q_index = None if np.array_equal(q_index, np.arange(num_positions)) else q_index
        # Joint k's pose in its parent's moving frame: pre_k X_FM(q_k), with
        # X_FM = I + K^2 + sin(q) K - cos(q) K^2 + q T (Rodrigues for a revolute joint with
        # cross-product generator K; T the translation generator of a prismatic one). So all
        # of them are one product of [1, sin q, cos q, q] with a fixed basis.
        self._trig = np.zeros(1 + 3 * count)
        self._trig[0] = 1.0
        basis = np.zeros((1 + 3 * count, count, 16))
        for k, joint in enumerate(joints):
            axis, pre = joint["axis"], joint["pre"]
            turn = _skew4(axis) if joint["revolute"] else np.zeros((4, 4))
            slide = np.zeros((4, 4))
            if not joint["revolute"]:
                slide[:3, 3] = axis
            turn2 = turn @ turn
            basis[0, k] = (pre @ (np.eye(4) + turn2)).ravel()
            basis[1 + k, k] = (pre @ turn).ravel()
            basis[1 + count + k, k] = -(pre @ turn2).ravel()
            basis[1 + 2 * count + k, k] = (pre @ slide).ravel()
        self._basis = basis.reshape(1 + 3 * count, 16 * count)
        # Preallocated work arrays, written in place by `evaluate` (hence not thread-safe):
        # each joint's motion X_FM(q_k), and each joint's world pose.
        self._motion = np.zeros((count, 4, 4))
        self._poses = np.zeros((count + 1, 4, 4))  # the last one is the world's
        self._poses[count] = np.eye(4)
        # Bound ndarray.dot of each parent's pose (-1 is the world): the cheapest 4x4 product.
        self._steps = [(self._poses[joint["parent"]].dot, self._motion[k], self._poses[k])
                       for k, joint in enumerate(joints)]  # parents first
        self._motion_flat = self._motion.reshape(-1)
        self._poses_flat = self._poses.reshape(-1, 4)
        # Transformed at once: the points (w = 1), each joint's origin (w = 1), axis and
        # negated axis (w = 0) in its moving frame, and a zero column.
        frames = np.zeros((4, count))
        frames[3] = 1.0
        axes = np.zeros((4, count))
        axes[:3] = np.array([joint["axis"] for joint in joints]).T
        self._local = np.concatenate([local, frames, axes, -axes, np.zeros((4, 1))], axis=1)
        width = self._local.shape[1]
        joint_rows = np.arange(count)

        def flat(block, component, column):  # index into the (4 (count + 1), width) product
            return (4 * np.asarray(block) + component) * width + column

        attach = np.where(attach < 0, count, attach)
        component = np.arange(3)
        # Points then joint origins, (N + count, 3).
        self._ends = flat(np.concatenate([attach, joint_rows])[:, None], component,
                          np.arange(points + count)[:, None])
        # The cross-product matrix of each joint's world axis (zero for a prismatic one),
        # read off the transformed axes and negated axes: (3 count, 3).
        revolute = np.array([joint["revolute"] for joint in joints])
        sign_column = np.where(_SIGN > 0, points + count, points + 2 * count)
        skew_column = np.where(revolute[:, None, None],
                               sign_column[None] + joint_rows[:, None, None], width - 1)
        skew_column = np.where(_SIGN[None] == 0, width - 1, skew_column)
        self._skew = flat(joint_rows[:, None, None], _PICK[None], skew_column).reshape(-1, 3)
        # Row 3k + i of the moments holds ([w_k]x origin_k)_i at column N + k.
        self._offsets = ((3 * joint_rows[:, None] + component) * (points + count)
                         + points + joint_rows[:, None]).reshape(-1, 1)
        self._slide = (None if revolute.all() else
                       flat(joint_rows[:, None], component, np.where(
                           revolute[:, None], width - 1, points + count + joint_rows[:, None])
                            ).reshape(-1, 1))
        # upstream[k, p] = 1 when joint k moves point p: walk up from the point's joint.
        upstream = np.zeros((count, points))
        for p, k in enumerate(attach.tolist()):
            while 0 <= k < count:
                upstream[k, p] = 1.0
                k = joints[k]["parent"]
        self._upstream = np.repeat(upstream, 3, axis=0)  # (3 count, N)
        self._shape = (count, 3, points)
        # Where each joint's column goes in the returned Jacobian (None: in order, 0..n-1;
        # otherwise a model instance's columns, scattered into a zero Jacobian).
        columns = np.array([joint["column"] for joint in joints], dtype=np.int64)
        self._columns = None if np.array_equal(columns, np.arange(num_columns)) else columns

    def evaluate(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Positions (N, 3) and translational Jacobians (N, 3, n) at ``q`` (unchecked: the
        caller validates it)."""
        angles = q if self._q_index is None else q[self._q_index]
        trig, count = self._trig, len(self._steps)
        np.sin(angles, out=trig[1:1 + count])
        np.cos(angles, out=trig[1 + count:1 + 2 * count])
        if self._slide is not None:  # only a prismatic joint's motion is linear in q
            trig[1 + 2 * count:] = angles
        trig.dot(self._basis, out=self._motion_flat)
        for parent_dot, motion, pose in self._steps:
            parent_dot(motion, out=pose)
        world = self._poses_flat.dot(self._local)
        ends = world.take(self._ends)  # points, then joint origins
        moments = world.take(self._skew).dot(ends.T)  # [w_k]x p for every point and origin
        columns = moments[:, :self._points] - moments.take(self._offsets)  # w x (p - o)
        if self._slide is not None:
            columns += world.take(self._slide)  # a prismatic joint's column is its axis
        columns *= self._upstream
        columns = columns.reshape(self._shape).transpose(2, 1, 0)
        if self._columns is None:
            return ends[:self._points], np.ascontiguousarray(columns)
        jacobian = np.zeros((self._points, 3, self.num_columns))
        jacobian[:, :, self._columns] = columns
        return ends[:self._points], jacobian


def compile_chain(plant: MultibodyPlant, points: list, model_instance: ModelInstanceIndex |
                  None = None) -> KinematicChain:
    """The chain of ``points``, a list of ``(frame, p (3,))`` (p in the frame), of a
    finalized ``plant``. With ``model_instance``, ``q`` and the Jacobian columns are that
    instance's; every joint upstream of a point must then belong to it. Raises
    `UnsupportedJoint` for joints other than revolute, prismatic and weld upstream of a
    point, or a body entered by two joints."""
    world = plant.world_body().index()
    inboard = {}
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        child = joint.child_body().index()
        if child in inboard:
            raise UnsupportedJoint(f"body {joint.child_body().name()} has two inboard joints")
        inboard[child] = joint
    if model_instance is None:
        num_positions, num_columns = plant.num_positions(), plant.num_velocities()
        q_of, column_of = {i: i for i in range(num_positions)}, {i: i for i in
                                                               range(num_columns)}
    else:
        selected_q = plant.GetPositionsFromArray(model_instance, np.arange(plant.num_positions()))
        selected_v = plant.GetVelocitiesFromArray(model_instance,
                                                  np.arange(plant.num_velocities()))
        num_positions, num_columns = len(selected_q), len(selected_v)
        q_of = {int(i): k for k, i in enumerate(selected_q)}
        column_of = {int(i): k for k, i in enumerate(selected_v)}
    joints: list[dict] = []
    known: dict = {}

    def ancestor(body, pose: np.ndarray) -> tuple[int, np.ndarray]:
        """The nearest moving joint at or above ``body`` (-1: world) and the pose of a frame
        given in ``body`` (``pose``) in that joint's moving frame M."""
        while body.index() != world:
            joint = inboard.get(body.index())
            if joint is None:
                raise UnsupportedJoint(f"body {body.name()} has no inboard joint")
            from_child = _matrix(joint.frame_on_child().GetFixedPoseInBodyFrame().inverse())
            kind = joint.type_name()
            if kind in ("revolute", "prismatic"):
                return register(joint, kind), from_child @ pose
            if kind != "weld":
                raise UnsupportedJoint(f"joint {joint.name()} is {kind}")
            pose = (_matrix(joint.frame_on_parent().GetFixedPoseInBodyFrame())
                    @ _matrix(joint.X_FM()) @ from_child @ pose)
            body = joint.parent_body()
        return -1, pose

    def register(joint, kind: str) -> int:
        if joint.index() in known:
            return known[joint.index()]
        parent, pre = ancestor(joint.parent_body(),
                               _matrix(joint.frame_on_parent().GetFixedPoseInBodyFrame()))
        start_q, start_v = joint.position_start(), joint.velocity_start()
        if start_q not in q_of or start_v not in column_of:
            raise UnsupportedJoint(f"joint {joint.name()} is not in the model instance")
        axis = np.asarray(joint.revolute_axis() if kind == "revolute"
                          else joint.translation_axis(), dtype=float)
        known[joint.index()] = len(joints)
        joints.append(dict(parent=parent, pre=pre, axis=axis / np.linalg.norm(axis),
                           revolute=kind == "revolute", q=q_of[start_q],
                           column=column_of[start_v]))
        return known[joint.index()]

    attach, local = [], []
    for frame, point in points:
        pose = _matrix(frame.GetFixedPoseInBodyFrame())
        pose[:3, 3] = pose[:3, :3] @ np.asarray(point, dtype=float) + pose[:3, 3]
        k, in_joint = ancestor(frame.body(), pose)
        attach.append(k)
        local.append(in_joint[:, 3])
    return KinematicChain(joints, np.array(attach, dtype=np.int64), np.array(local).T,
                          num_positions, num_columns)
