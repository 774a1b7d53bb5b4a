"""Link segments of the robot and their kinematics for the safety constraints.

Each segment is a capsule (end points ``a``, ``b`` and a ``radius``) fixed in one
body, listed in ``models/irb140/segments.yaml``. The safety LP needs, for the
current configuration, the end points in world ``r_a, r_b`` and their
translational Jacobians ``J_a, J_b`` (with respect to qdot). ``SegmentKinematics``
computes them from the plant's kinematic tree compiled into numpy (`hrc_drake.robot.chain`,
checked against the plant when built), or, for a tree the compiled chain does not read,
with the MultibodyPlant itself: one positions call and one Jacobian call per body.
"""

import logging
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_load_typed
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable, ModelInstanceIndex

from hrc_drake.paths import model_file
from hrc_drake.robot.chain import UnsupportedJoint, compile_chain
from hrc_drake.robot.irb140 import TCP_FRAME

SEGMENTS_FILE = "irb140/segments.yaml"
LOG = logging.getLogger("hrc_drake.robot")


@dataclass
class SegmentSpec:
    """A capsule fixed in the body frame ``frame``: end points ``a``, ``b`` (m), ``radius`` (m)."""

    name: str = ""
    frame: str = ""
    a: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    b: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    radius: float = 0.0

    def validate(self, prefix: str = "segment") -> None:
        if not self.name:
            raise ValueError(f"{prefix}.name must not be empty")
        if not self.frame:
            raise ValueError(f"{prefix}.frame must name a body of the robot, got {self.frame!r}")
        for key in ("a", "b"):
            value = np.asarray(getattr(self, key), dtype=float)
            if value.shape != (3,) or not np.all(np.isfinite(value)):
                raise ValueError(
                    f"{prefix}.{key} must be 3 finite numbers, got {getattr(self, key)!r}"
                )
        if not np.isfinite(self.radius) or self.radius <= 0.0:
            raise ValueError(f"{prefix}.radius must be > 0, got {self.radius!r}")
        if np.linalg.norm(np.subtract(self.b, self.a)) <= 1e-6:
            raise ValueError(f"{prefix}: a and b coincide; a segment needs a length > 0")


@dataclass
class SegmentSet:
    """The layout of ``segments.yaml``: a list under ``segments``."""

    segments: list[SegmentSpec] = field(default_factory=list)


def load_segments(path: str | Path | None = None) -> list[SegmentSpec]:
    """The segments from ``path`` (default: the shipped IRB 140 file), validated."""
    path = Path(path) if path is not None else model_file(SEGMENTS_FILE)
    loaded = yaml_load_typed(schema=SegmentSet, filename=str(path))
    if not loaded.segments:
        raise ValueError(f"{path}: no segments listed")
    names = [s.name for s in loaded.segments]
    if len(set(names)) != len(names):
        raise ValueError(f"{path}: segment names must be unique, got {names}")
    for i, segment in enumerate(loaded.segments):
        segment.validate(f"segments[{i}] ({segment.name})")
    return loaded.segments


class SegmentKinematics:
    """World end points and translational Jacobians of the robot's link segments.

    ``plant`` must be finalized. With ``model_instance`` given, ``q`` holds that
    instance's positions only and the Jacobian columns are its velocities (the
    robot's joints are revolute, so qdot = v); otherwise ``q`` is every position
    of the plant. ``compiled`` tells whether the numpy chain is used (it is whenever the
    joints upstream of the segments are revolute, prismatic or welds and the chain matches
    the plant at test configurations); otherwise one internal context is reused by every
    call.
    """

    def __init__(
        self,
        plant: MultibodyPlant,
        segments: list[SegmentSpec],
        margin: float = 0.0,
        model_instance: ModelInstanceIndex | None = None,
        tcp_frame: str = TCP_FRAME,
    ):
        if not np.isfinite(margin) or margin < 0.0:
            raise ValueError(f"margin must be a finite number >= 0, got {margin!r}")
        if not segments:
            raise ValueError("SegmentKinematics needs at least one segment")
        for i, segment in enumerate(segments):
            segment.validate(f"segments[{i}] ({segment.name})")
        self._plant = plant
        self._context = plant.CreateDefaultContext()
        self._instance = model_instance
        self._world = plant.world_frame()
        self.names = tuple(s.name for s in segments)
        self.radii = np.array([s.radius for s in segments])
        self.clearance = self.radii + margin
        self.margin = float(margin)

        if plant.num_positions() != plant.num_velocities():
            raise ValueError("SegmentKinematics needs qdot = v (revolute or prismatic joints)")
        if model_instance is None:
            self.num_positions = plant.num_positions()
            self._columns = slice(None)
        else:
            self.num_positions = plant.num_positions(model_instance)
            start = _velocity_start(plant, model_instance)
            self._columns = slice(start, start + plant.num_velocities(model_instance))

        # Points grouped per body, one (3, k) array each; `_order` puts the stacked group
        # results back in the order [a_0..a_{m-1}, b_0..b_{m-1}].
        count = len(segments)
        groups: dict[str, tuple[list[np.ndarray], list[int]]] = {}
        for i, segment in enumerate(segments):
            points, rows = groups.setdefault(segment.frame, ([], []))
            points += [np.asarray(segment.a, float), np.asarray(segment.b, float)]
            rows += [i, count + i]
        self._groups = [
            (self._frame(name), np.array(points).T.copy()) for name, (points, _) in groups.items()
        ]
        self._order = np.argsort(np.concatenate([rows for _, rows in groups.values()]))
        self._tcp = self._frame(tcp_frame)
        self._origin = np.zeros((3, 1))
        self._chain = self._compiled_chain(segments)
        self.compiled = self._chain is not None

    @property
    def plant(self) -> MultibodyPlant:
        """The plant the segments are fixed in (shared, not copied)."""
        return self._plant

    def _frame(self, name: str):
        if self._instance is None:
            return self._plant.GetFrameByName(name)
        return self._plant.GetFrameByName(name, self._instance)

    def _compiled_chain(self, segments: list[SegmentSpec]):
        """The numpy chain of the points [a_0..a_{m-1}, b_0..b_{m-1}, tcp], or None when the
        tree is not one it reads or it disagrees with the plant (by 1e-9) at test
        configurations."""
        points = ([(self._frame(s.frame), s.a) for s in segments]
                  + [(self._frame(s.frame), s.b) for s in segments] + [(self._tcp, [0, 0, 0])])
        try:
            chain = compile_chain(self._plant, points, self._instance)
        except UnsupportedJoint as error:
            LOG.warning("segment kinematics: the compiled chain cannot read this plant (%s); "
                        "using the plant's own (slower) kinematics", error)
            return None
        # The plant is the truth: the chain is used only if it reproduces the plant's
        # points and Jacobians at the zero and three random configurations.
        rng = np.random.default_rng(0)
        for q in [np.zeros(self.num_positions), *rng.uniform(-3, 3, (3, self.num_positions))]:
            positions, jacobian = chain.evaluate(q)
            r_a, r_b, J_a, J_b = self._evaluate_plant(q)
            tcp = (self._tcp_position_plant(q), self._tcp_jacobian_plant(q))
            expected = (np.vstack([r_a, r_b, tcp[0]]), np.concatenate([J_a, J_b, tcp[1][None]]))
            position_error = float(np.abs(positions - expected[0]).max())
            jacobian_error = float(np.abs(jacobian - expected[1]).max())
            if not (position_error <= 1e-9 and jacobian_error <= 1e-9):
                LOG.warning(
                    "segment kinematics: the compiled chain disagrees with the plant at q = %s "
                    "(positions off by %.3g m, Jacobians by %.3g; tolerance 1e-9): a bug in "
                    "hrc_drake.robot.chain or a joint it misreads; using the plant's own "
                    "(slower) kinematics", np.round(q, 3).tolist(), position_error,
                    jacobian_error)
                return None
        return chain

    def _checked(self, q) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape != (self.num_positions,) or not math.isfinite(sum(q.tolist())):
            raise ValueError(f"q must be {self.num_positions} finite numbers, got {q!r}")
        return q

    def _set(self, q: np.ndarray) -> None:
        if self._instance is None:
            self._plant.SetPositions(self._context, q)
        else:
            self._plant.SetPositions(self._context, self._instance, q)

    def evaluate(self, q) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(r_a (m,3), r_b (m,3), J_a (m,3,n), J_b (m,3,n))`` at configuration ``q``."""
        q = self._checked(q)
        if self._chain is None:
            return self._evaluate_plant(q)
        positions, jacobians = self._chain.evaluate(q)
        m = len(self.names)
        return positions[:m], positions[m:-1], jacobians[:m], jacobians[m:-1]

    def tcp_position(self, q) -> np.ndarray:
        """Position of the tool centre point in world (3,)."""
        q = self._checked(q)
        if self._chain is None:
            return self._tcp_position_plant(q)
        return self._chain.evaluate(q)[0][-1]

    def tcp_jacobian(self, q) -> np.ndarray:
        """Translational Jacobian of the tool centre point (3, n)."""
        q = self._checked(q)
        if self._chain is None:
            return self._tcp_jacobian_plant(q)
        return self._chain.evaluate(q)[1][-1]

    def _evaluate_plant(self, q: np.ndarray):
        self._set(q)
        plant, context, world, count = self._plant, self._context, self._world, len(self.names)
        positions = np.concatenate(
            [
                plant.CalcPointsPositions(context, frame, points, world)
                for frame, points in self._groups
            ],
            axis=1,
        ).T[self._order]
        jacobians = np.concatenate(
            [
                plant.CalcJacobianTranslationalVelocity(
                    context, JacobianWrtVariable.kV, frame, points, world, world
                )[:, self._columns]
                for frame, points in self._groups
            ]
        )
        jacobians = jacobians.reshape(2 * count, 3, -1)[self._order]
        return positions[:count], positions[count:], jacobians[:count], jacobians[count:]

    def _tcp_position_plant(self, q: np.ndarray) -> np.ndarray:
        self._set(q)
        return self._plant.CalcPointsPositions(self._context, self._tcp, self._origin, self._world)[
            :, 0
        ]

    def _tcp_jacobian_plant(self, q: np.ndarray) -> np.ndarray:
        self._set(q)
        jacobian = self._plant.CalcJacobianTranslationalVelocity(
            self._context, JacobianWrtVariable.kV, self._tcp, self._origin, self._world, self._world
        )
        return jacobian[:, self._columns]


def _velocity_start(plant: MultibodyPlant, instance: ModelInstanceIndex) -> int:
    """First velocity index of ``instance`` (its velocities are contiguous in the plant)."""
    starts = [
        plant.get_joint(j).velocity_start()
        for j in plant.GetJointIndices(instance)
        if plant.get_joint(j).num_velocities() > 0
    ]
    if not starts:
        raise ValueError(f"model instance {plant.GetModelInstanceName(instance)} has no joints")
    return min(starts)
