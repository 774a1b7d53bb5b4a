"""The kinematic human model, its fit to skeleton keypoints, and the
prediction of the space it can occupy within a horizon."""

from hrc_drake.human.base_motion import BaseMotion, MotionAwareConfig, estimate_base_velocity
from hrc_drake.human.calibration import BodyCalibration, CalibratedBody
from hrc_drake.human.fit import FitError, FitResult, fit_configuration, fit_keypoints
from hrc_drake.human.limits import HumanLimits, is_admissible, project_to_limits
from hrc_drake.human.model import KEYPOINTS, LIMBS, BodyDimensions, HumanModel
from hrc_drake.human.occupancy import (
    BASE_MODELS,
    SweepSettings,
    body_polytopes,
    predict_occupancies,
    predict_occupancy,
    predict_occupancy_slices,
    predict_occupancy_slices_batch,
)
from hrc_drake.human.polytope import Occupancy, Polytope
from hrc_drake.human.poses import CONFIGURATION_SIZE, HumanConfigurations

__all__ = [
    "BASE_MODELS",
    "CONFIGURATION_SIZE",
    "BaseMotion",
    "BodyCalibration",
    "CalibratedBody",
    "FitError",
    "FitResult",
    "KEYPOINTS",
    "LIMBS",
    "MotionAwareConfig",
    "BodyDimensions",
    "HumanLimits",
    "HumanModel",
    "HumanConfigurations",
    "Occupancy",
    "Polytope",
    "SweepSettings",
    "body_polytopes",
    "estimate_base_velocity",
    "fit_configuration",
    "fit_keypoints",
    "is_admissible",
    "predict_occupancies",
    "predict_occupancy",
    "predict_occupancy_slices",
    "predict_occupancy_slices_batch",
    "project_to_limits",
]
