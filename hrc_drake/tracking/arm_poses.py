"""The arm poses of a real recording, fitted without joint limits: what the limits must admit.

:func:`unconstrained_arm_poses` fits a clip with the calibrated body (the
tracked fit of :mod:`hrc_drake.human.fit`, for the torso), then each arm's four
angles again with no limit but ``0 <= a4 <= 180`` deg (any elbow is one such
angle: a4 past 180 is the same arm with a3 turned by half a turn). Among the
angles that explain the keypoints equally well (a straight elbow leaves a3
free; the shoulder has two branches; whole turns) the one nearest the given
limits is taken: a small penalty (:data:`NEAREST_WEIGHT`) on the excess over
each bound picks it. ``benchmarks/bench_arm_limits.py`` prints the figures;
:mod:`hrc_drake.human.limits` cites them.
"""

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from hrc_drake.human import fit as fit_module
from hrc_drake.human.calibration import BodyCalibration
from hrc_drake.human.limits import ARM_OFFSETS, ArmLimits, arm_violations_deg
from hrc_drake.human.model import HumanModel

NEAREST_WEIGHT = 1e-4
"""m of residual per degree outside a bound: 10 deg outside cost as much as 1 mm of fit, so
the penalty only chooses between fits the keypoints cannot tell apart."""
BOUNDS = ("15a low", "15a high", "15b low", "15b high", "15c low", "15c high", "15d low",
          "15d high")
"""The rows of :func:`hrc_drake.human.limits.arm_violations_deg`."""


@dataclass(frozen=True)
class ArmPose:
    """One arm in one frame: ``alpha_deg`` (4,), and the RMS error (m) of its keypoints."""

    frame: int
    side: str
    alpha_deg: np.ndarray
    residual: float


def calibrated_model(recording) -> HumanModel:
    """The model of the clip's person, calibrated on all its frames."""
    calibration = BodyCalibration(min_frames=10)
    for keypoints in recording.frames:
        calibration = calibration.add(keypoints)
    body = calibration.estimate()
    if body is None:
        raise ValueError(f"calibration did not converge on {recording.name!r}")
    return HumanModel(body.dimensions, keypoint_positions=body.keypoint_positions)


def _representations(alpha_deg: np.ndarray, arm: ArmLimits) -> list:
    """The same arm as ``alpha_deg`` with a4 in [0, 180]: both shoulder branches, each angle
    turned by whole turns to lie nearest its bounds."""

    def nearest(value, low, high):
        value = (value + 180.0) % 360.0 - 180.0
        return min((value - 360.0, value, value + 360.0),
                   key=lambda c: max(low - c, 0.0) + max(c - high, 0.0))

    a1, a2, a3, a4 = alpha_deg
    a4 = (a4 + 180.0) % 360.0 - 180.0
    if a4 < 0.0:
        a3, a4 = a3 + 180.0, -a4
    result = []
    for b1, b2, b3 in ((a1, a2, a3), (a1 + 180.0, 180.0 - a2, a3 + 180.0)):
        x1 = nearest(b1, *arm.alpha1)
        x2 = nearest(b2, *arm.alpha2_bounds_deg(x1))
        x3 = nearest(b3, *arm.alpha3_bounds_deg(x1, x2))
        result.append(np.array([x1, x2, x3, min(max(a4, 1e-6), 180.0 - 1e-6)]))
    return result


def _arm_pose(problem, start_deg: np.ndarray, arm: ArmLimits) -> tuple[np.ndarray, float]:
    """The unconstrained angles (deg) of one arm problem nearest ``arm``, and the RMS error."""

    def errors(x):
        return (problem.chain(np.radians(x).reshape(4, 1))[0] - problem.targets).ravel()

    def penalised(x):
        return np.concatenate([errors(x), NEAREST_WEIGHT * np.clip(arm_violations_deg(x, arm),
                                                                    0.0, None)])

    targets = problem.targets
    forearm = targets[-1] - targets[0] if len(targets) > 1 else None
    seeds = [start_deg] + [np.degrees(seed) for seed in fit_module._arm_closed_form(
        targets[0], forearm, arm)]
    bounds = ([-np.inf] * 3 + [0.0], [np.inf] * 3 + [180.0])
    best, best_cost = None, np.inf
    for seed in seeds:
        free = least_squares(errors, seed, method="lm").x
        for start in _representations(free, arm):
            solution = least_squares(penalised, start, method="trf", bounds=bounds)
            cost = float(np.sum(solution.fun**2))
            if cost < best_cost:
                best, best_cost = solution.x, cost
    return best, float(np.sqrt(np.mean(np.sum(errors(best).reshape(-1, 3) ** 2, axis=1))))


def unconstrained_arm_poses(recording, arm: ArmLimits) -> list[ArmPose]:
    """Every arm of every frame of ``recording``, fitted without limits (module docstring),
    the representation nearest ``arm`` taken."""
    model = calibrated_model(recording)
    previous, poses = None, []
    for k, keypoints in enumerate(recording.frames):
        fit = fit_module.fit_keypoints(model, keypoints, previous, outlier_error=0.15)
        previous = fit.configuration
        points = fit_module._check_keypoints(model, keypoints)
        for problem in fit_module._arm_problems(model, points, fit.configuration):
            offset = ARM_OFFSETS[problem.side]
            start = np.degrees(fit.configuration[offset : offset + 4])
            alpha, residual = _arm_pose(problem, start, arm)
            poses.append(ArmPose(k, problem.side, alpha, residual))
    return poses
