"""The speed law of a run, chosen by ``scenario.safety.law``: one factory, one wiring helper.

Every law is a LeafSystem with the output ports of ``SpeedScaling`` (``commanded_override``,
``min_distance``, ``binding``), so ``build_diagram`` swaps one for another and everything
downstream (controller model, trajectory source, IRC5 link, logger) stays the same. Their
inputs differ; ``connect_speed_law`` connects each input the chosen system has from the
Diagram's source of that name.

- ``occupancy``: ``SpeedScaling``, the certified speed scaling on the predicted occupancy
  (inputs ``occupancy``, ``q``, ``v_nominal``, ``tau``, ``controller_state``);
- ``ssm``: ``SsmSpeedScaling``, ISO/TS 15066 5.5.4 (``measured_configurations``, ``q``,
  ``v_nominal``);
- ``zone``: ``ZoneSpeedScaling``, a stop zone of ISO 13855 radius (``measured_configurations``);
- ``none``: ``FullSpeed``, delta 1 always (no inputs); comparisons only.
"""

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import DiagramBuilder, LeafSystem, OutputPort

from hrc_drake.human.model import HumanModel
from hrc_drake.robot.irb140 import make_irb140_plant
from hrc_drake.robot.path import make_path
from hrc_drake.robot.segments import SegmentKinematics
from hrc_drake.safety.config import LAWS
from hrc_drake.systems.full_speed import FullSpeed
from hrc_drake.systems.speed_scaling import SpeedScaling
from hrc_drake.systems.ssm_speed_scaling import SsmSpeedScaling
from hrc_drake.systems.zone_speed_scaling import ZoneSpeedScaling

__all__ = ["LAWS", "connect_speed_law", "make_speed_law", "robot_base_axis"]


def robot_base_axis(plant: MultibodyPlant | None = None) -> np.ndarray:
    """(x, y) of the IRB 140 base's vertical axis in world (m), from ``plant`` (a finalized
    plant holding the IRB 140; default: a new one)."""
    plant = plant if plant is not None else make_irb140_plant()
    context = plant.CreateDefaultContext()
    return plant.GetFrameByName("base_link").CalcPoseInWorld(context).translation()[:2].copy()


def make_speed_law(scenario, kinematics: SegmentKinematics, model: HumanModel,
                   path=None) -> LeafSystem:
    """The LeafSystem of ``scenario.safety.law`` (a validated ``Scenario``).

    ``kinematics``: the robot's segments with the scaling's margin (``SegmentKinematics``;
    its ``plant`` also places the zone law's base axis); ``model``: the human model whose
    keypoints stand for a tracked person; ``path``: the path the trajectory source plays
    (default: made from ``scenario.path``).
    """
    safety, period = scenario.safety, scenario.control_period
    law = safety.law
    if law == "occupancy":
        path = path if path is not None else make_path(scenario.path, "scenario.path")
        return SpeedScaling(kinematics, safety, period, scenario.obstacle_polytopes(), path,
                            scenario.braking)
    if law == "ssm":
        return SsmSpeedScaling(kinematics, model, safety, scenario.braking, period)
    if law == "zone":
        braking = scenario.braking.delay_steps(period) * period + scenario.braking.stop_time
        return ZoneSpeedScaling(
            model,
            safety.zone.zone_radius(safety.stopping_time),
            robot_base_axis(kinematics.plant),
            period,
            safety.zone.human_speed,
            covered_age=max(safety.stopping_time - braking - period, 0.0),
        )
    if law == "none":
        return FullSpeed()
    raise ValueError(f"scenario.safety.law must be one of {LAWS}, got {law!r}")


def connect_speed_law(builder: DiagramBuilder, law: LeafSystem,
                      sources: dict[str, OutputPort]) -> None:
    """Connect every input port of ``law`` from ``sources[port name]``; an input with no
    source is an error (an unconnected input would stop the robot, silently)."""
    for i in range(law.num_input_ports()):
        name = law.get_input_port(i).get_name()
        if name not in sources:
            raise ValueError(f"speed law {law.GetName()!r}: no source for its input {name!r}")
        builder.Connect(sources[name], law.get_input_port(i))
