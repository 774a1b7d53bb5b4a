"""What a pose source hands to the occupancy predictor."""

from dataclasses import dataclass, field

import numpy as np

CONFIGURATION_SIZE = 12
"""``p = [x, y, theta, rho, alpha1..4 right, alpha1..4 left]`` (m, rad)."""


@dataclass(frozen=True)
class HumanConfigurations:
    """The latest measured configuration of every tracked human.

    ``times[i]`` is when human ``i`` was measured (diagram clock, s); the
    predictor widens its horizon by the age of each measurement, so a body
    that left tracking keeps growing at the maximum rates from where it was
    last seen. ``valid = False`` means the source itself is in doubt (no
    frame within its timeout, a fault): the speed scaling then stops the
    robot. No humans with ``valid = True`` means an empty cell.

    Per human, optionally: ``bodies[i]`` the calibrated
    :class:`~hrc_drake.human.model.BodyDimensions` (None: the predictor's own
    model, the 95th percentile fallback) and ``margins[i]`` (m) how far every
    limb is grown (the fit's keypoint error and the calibration's
    uncertainty). Both default so that existing callers keep the old meaning.

    ``base_velocities[i]`` (2,) the measured horizontal base velocity (world, m/s)
    at ``times[i]`` and ``base_velocity_errors[i]`` (m/s) a bound on its error
    (:func:`hrc_drake.human.base_motion.estimate_base_velocity`); an error of inf
    (the default) means unknown: the prediction is the base model's alone.
    """

    configurations: np.ndarray = field(
        default_factory=lambda: np.zeros((0, CONFIGURATION_SIZE))
    )
    times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    ids: tuple = ()
    valid: bool = True
    bodies: tuple = ()
    margins: np.ndarray | None = None
    base_velocities: np.ndarray | None = None
    base_velocity_errors: np.ndarray | None = None

    def __post_init__(self):
        configurations = np.asarray(self.configurations, dtype=float)
        times = np.asarray(self.times, dtype=float)
        if configurations.ndim != 2 or configurations.shape[1] != CONFIGURATION_SIZE:
            raise ValueError(
                f"HumanConfigurations.configurations must have shape (k, {CONFIGURATION_SIZE}), "
                f"got {configurations.shape}"
            )
        if times.shape != (configurations.shape[0],):
            raise ValueError(
                f"HumanConfigurations.times must have shape ({configurations.shape[0]},), "
                f"got {times.shape}"
            )
        ids = tuple(self.ids) if self.ids else tuple(range(configurations.shape[0]))
        if len(ids) != configurations.shape[0]:
            raise ValueError("HumanConfigurations.ids must name every configuration")
        count = configurations.shape[0]
        bodies = tuple(self.bodies) if self.bodies else (None,) * count
        if len(bodies) != count:
            raise ValueError(
                "HumanConfigurations.bodies must give a body (or None) for every configuration")
        margins = np.zeros(count) if self.margins is None else np.asarray(self.margins, float)
        if margins.shape != (count,) or not np.all(np.isfinite(margins)) or np.any(margins < 0):
            raise ValueError(f"HumanConfigurations.margins must be ({count},) finite values >= 0")
        velocities = (np.zeros((count, 2)) if self.base_velocities is None
                      else np.asarray(self.base_velocities, float))
        if velocities.shape != (count, 2) or not np.all(np.isfinite(velocities)):
            raise ValueError(
                f"HumanConfigurations.base_velocities must be ({count}, 2) finite values")
        errors = (np.full(count, np.inf) if self.base_velocity_errors is None
                  else np.asarray(self.base_velocity_errors, float))
        if errors.shape != (count,) or np.any(np.isnan(errors)) or np.any(errors < 0):
            raise ValueError(
                f"HumanConfigurations.base_velocity_errors must be ({count},) values >= 0 "
                "(inf: unknown)")
        object.__setattr__(self, "base_velocities", velocities)
        object.__setattr__(self, "base_velocity_errors", errors)
        object.__setattr__(self, "bodies", bodies)
        object.__setattr__(self, "margins", margins)
        object.__setattr__(self, "configurations", configurations)
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "ids", ids)

    def __deepcopy__(self, memo):
        """Immutable: Drake clones abstract values by deep copy, and a copy may share it."""
        return self

    @staticmethod
    def invalid() -> "HumanConfigurations":
        """The fail-safe value: nothing is known, so nothing is safe."""
        return HumanConfigurations(valid=False)
