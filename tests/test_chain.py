"""The kinematic tree compiled into numpy against the MultibodyPlant it was read from."""

import logging

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable, PlanarJoint, PrismaticJoint

import hrc_drake.robot.chain as chain_module
from hrc_drake.paths import model_file
from hrc_drake.robot.chain import UnsupportedJoint, compile_chain
from hrc_drake.robot.irb140 import URDF, add_irb140, make_irb140_plant
from hrc_drake.robot.segments import SegmentKinematics, load_segments

BODIES = ["base_link", "link_1", "link_2", "link_3", "link_4", "link_5", "link_6", "tool0",
          "tcp", "payload"]


def tracked_points(plant, instance=None, rng=None):
    """Two points on every body of one robot (one of them the frame origin)."""
    rng = rng or np.random.default_rng(0)
    points = []
    for name in BODIES:
        frame = (plant.GetFrameByName(name) if instance is None
                 else plant.GetFrameByName(name, instance))
        points += [(frame, np.zeros(3)), (frame, rng.normal(size=3) * 0.2)]
    return points


def plant_answer(plant, context, points, instance=None):
    """Positions (N, 3) and Jacobians (N, 3, n) from the plant, the instance's columns."""
    world = plant.world_frame()
    if instance is None:
        columns = np.arange(plant.num_velocities())
    else:
        columns = plant.GetVelocitiesFromArray(instance, np.arange(plant.num_velocities()))
    columns = np.asarray(columns, dtype=int)
    positions, jacobians = [], []
    for frame, point in points:
        p = np.asarray(point, dtype=float).reshape(3, 1)
        positions.append(plant.CalcPointsPositions(context, frame, p, world)[:, 0])
        jacobians.append(plant.CalcJacobianTranslationalVelocity(
            context, JacobianWrtVariable.kV, frame, p, world, world)[:, columns])
    return np.array(positions), np.array(jacobians)


def check_against_plant(plant, points, instance=None, samples=20, scale=np.pi):
    chain = compile_chain(plant, points, instance)
    context = plant.CreateDefaultContext()
    rng = np.random.default_rng(1)
    for _ in range(samples):
        q = rng.uniform(-scale, scale, chain.num_positions)
        if instance is None:
            plant.SetPositions(context, q)
        else:
            plant.SetPositions(context, instance, q)
        positions, jacobians = chain.evaluate(q)
        expected_positions, expected_jacobians = plant_answer(plant, context, points, instance)
        np.testing.assert_allclose(positions, expected_positions, rtol=0, atol=1e-12)
        np.testing.assert_allclose(jacobians, expected_jacobians, rtol=0, atol=1e-12)
    return chain


def test_the_irb140_matches_the_plant():
    plant = make_irb140_plant()
    chain = check_against_plant(plant, tracked_points(plant))
    assert chain.num_positions == chain.num_columns == 6
    positions, jacobians = chain.evaluate(np.zeros(6))
    assert np.all(jacobians[:2] == 0.0)  # base_link points: welded to the world
    # Fresh arrays on every call: a caller may keep them.
    again = chain.evaluate(np.ones(6))
    assert not np.shares_memory(positions, again[0])
    assert not np.shares_memory(jacobians, again[1])


def two_robots():
    plant = MultibodyPlant(0.0)
    first = add_irb140(plant, "first")
    second = Parser(plant).AddModels(str(model_file(URDF)))[0]
    plant.RenameModelInstance(second, "second")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base_link", second),
                     RigidTransform([1.0, 0.5, 0.2]))
    plant.Finalize()
    return plant, first, second


def test_model_instances_select_positions_and_columns():
    plant, first, second = two_robots()
    for instance in (first, second):
        chain = check_against_plant(plant, tracked_points(plant, instance), instance)
        assert chain.num_positions == chain.num_columns == 6
    # Without an instance, q is the whole plant's and the Jacobian has its 12 columns.
    chain = check_against_plant(plant, tracked_points(plant, second))
    assert chain.num_columns == 12


def test_a_prismatic_joint_is_read():
    """The arm on a linear track: a prismatic joint between the world and the base."""
    plant = MultibodyPlant(0.0)
    (instance,) = Parser(plant).AddModels(str(model_file(URDF)))
    plant.AddJoint(PrismaticJoint("track", plant.world_frame(),
                                  plant.GetFrameByName("base_link", instance),
                                  [0.6, 0.8, 0.0]))
    plant.Finalize()
    chain = check_against_plant(plant, tracked_points(plant, instance), instance)
    assert chain.num_positions == 7


def planar_mount():
    plant = MultibodyPlant(0.0)
    (instance,) = Parser(plant).AddModels(str(model_file(URDF)))
    plant.AddJoint(PlanarJoint("mount", plant.world_frame(),
                               plant.GetFrameByName("base_link", instance)))
    plant.Finalize()
    return plant, instance


def test_other_joints_and_other_instances_are_refused():
    plant, instance = planar_mount()
    with pytest.raises(UnsupportedJoint, match="planar"):
        compile_chain(plant, tracked_points(plant, instance), instance)
    plant = MultibodyPlant(0.0)
    rail = plant.AddModelInstance("rail")
    carriage = plant.AddRigidBody("carriage", rail)
    plant.AddJoint(PrismaticJoint("track", plant.world_frame(), carriage.body_frame(),
                                  [1.0, 0.0, 0.0]))
    (arm,) = Parser(plant).AddModels(str(model_file(URDF)))
    plant.WeldFrames(carriage.body_frame(), plant.GetFrameByName("base_link", arm))
    plant.Finalize()
    with pytest.raises(UnsupportedJoint, match="not in the model instance"):
        compile_chain(plant, tracked_points(plant, arm), arm)
    check_against_plant(plant, tracked_points(plant, arm))  # the whole plant's q: fine


def test_segment_kinematics_uses_the_chain_and_keeps_the_plant_path(caplog):
    with caplog.at_level(logging.WARNING, logger="hrc_drake.robot"):
        compiled = SegmentKinematics(make_irb140_plant(), load_segments())
    assert compiled.compiled and not caplog.records
    plant, instance = planar_mount()
    with caplog.at_level(logging.WARNING, logger="hrc_drake.robot"):
        fallback = SegmentKinematics(plant, load_segments(), model_instance=instance)
    assert not fallback.compiled and fallback.num_positions == 9
    assert "cannot read this plant" in caplog.text
    rng = np.random.default_rng(2)
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, 6)
        mounted = np.r_[0.0, 0.0, 0.0, q]  # the planar mount at its origin: the same arm
        for got, want in zip(fallback.evaluate(mounted), compiled.evaluate(q), strict=True):
            np.testing.assert_allclose(got[..., -6:], want, rtol=0, atol=1e-12)
        np.testing.assert_allclose(fallback.tcp_position(mounted), compiled.tcp_position(q),
                                   rtol=0, atol=1e-12)
        np.testing.assert_allclose(fallback.tcp_jacobian(mounted)[:, 3:],
                                   compiled.tcp_jacobian(q), rtol=0, atol=1e-12)


def test_a_chain_that_disagrees_with_the_plant_is_not_used(monkeypatch, caplog):
    evaluate = chain_module.KinematicChain.evaluate

    def off_by_a_micrometre(self, q):
        positions, jacobians = evaluate(self, q)
        return positions + 1e-6, jacobians

    monkeypatch.setattr(chain_module.KinematicChain, "evaluate", off_by_a_micrometre)
    with caplog.at_level(logging.WARNING, logger="hrc_drake.robot"):
        kinematics = SegmentKinematics(make_irb140_plant(), load_segments())
    assert not kinematics.compiled
    assert "disagrees with the plant" in caplog.text and "1e-06 m" in caplog.text
