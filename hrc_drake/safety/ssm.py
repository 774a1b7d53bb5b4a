"""Speed and separation monitoring, ISO/TS 15066:2016 clause 5.5.4, as a continuous speed law.

The protective separation distance between a robot part and a person is

    S_p = S_h + S_r + S_s + C + Z_d + Z_r                                  (ISO/TS 15066 eq. 1)

with ``S_h = v_h (T_r + T_s)`` (the person moving at ``v_h`` while the robot reacts and stops),
``S_r = v_r T_r`` (the robot moving at its speed ``v_r`` towards the person while it reacts),
``S_s`` the robot's stopping distance, ``C`` the intrusion distance (ISO 13855), ``Z_d`` and
``Z_r`` the position uncertainties of the person (sensor) and of the robot.

Here every robot capsule is paired with every tracked keypoint (the joints a skeleton tracker
reports). The robot is the path played at speed scaling ``delta``, stopped by the controller's
braking model (`hrc_drake.robot.braking`): after the reaction time the override ramps from
``delta`` to 0 at ``1 / stop_time`` per second, so

    T_s = stop_time * delta,     S_s = v_r T_s / 2      (a linear ramp from v_r to 0),

and ``v_r = delta * w``, ``w`` the nominal speed (path velocity at delta = 1) of the capsule
towards the keypoint. ``T_r`` = the braking latency + the measurement's age + one control
period (the command computed now acts from the next period on). For each pair

    S_p(delta) = v_h T_r + C + Z_d + Z_r + delta (v_h stop_time + w T_r) + delta^2 w stop_time / 2

is increasing in delta, so the largest delta in [0, 1] with ``separation >= S_p(delta)`` is the
positive root of that quadratic, in closed form; the law commands the smallest over all pairs.

``w`` bounds how fast the segment can approach the keypoint: with ``u`` the unit vector from
the segment's point nearest the keypoint to the keypoint, the plane through that point normal
to ``u`` separates them, and every point of the segment (velocity affine along it) approaches
that plane at most at ``max(0, u.v_a, u.v_b)`` (v_a, v_b the end points' nominal velocities).
A part moving away (w = 0) still needs ``S_h + C + Z``: the person keeps walking.

The separation is the keypoint's distance to the segment less the capsule's radius (the robot's
surface; the scaling's extra ``margin`` is ours, not the standard's: ``C``, ``Z_d`` and ``Z_r``
carry the standard's allowances).
"""

from dataclasses import dataclass

import numpy as np
from numba import njit

DEFAULT_HUMAN_SPEED = 1.6
"""v_h (m/s): ISO/TS 15066:2016 5.5.4 takes ISO 13855's walking speed, 1600 mm/s, where the
person's speed is not monitored."""
DEFAULT_INTRUSION_DISTANCE = 0.85
"""C (m): ISO 13855:2010 Table 1 / 6.2.3, 850 mm, the reach of an arm through or past a
detection zone that detects the body, not the hand (a reach-through allowance)."""


@dataclass
class SsmConfig:
    """Parameters of ISO/TS 15066 5.5.4 (module docstring). Lengths m, speeds m/s.

    ``human_speed`` (v_h, default 1.6 m/s, ISO/TS 15066 5.5.4 / ISO 13855).
    ``intrusion_distance`` (C, default 0.85 m, ISO 13855 reach-through for body detection; a
    skeleton tracker sees the arms, where about 0 may be argued, but the default stays the
    standard's).
    ``sensor_uncertainty`` (Z_d): the position uncertainty of the tracked person, from the
    sensor's measurement error (ISO/TS 15066 5.5.4: Z_d); 0 by default because the simulated
    tracker is exact; set it to your tracker's measured error.
    ``robot_uncertainty`` (Z_r): the robot's position uncertainty, e.g. its position
    measurement's accuracy; 0 by default (the simulated robot is exactly on its path).
    ``restart_delay`` (s): after a stop (delta 0) the robot resumes only when the separation
    also holds with every reaction time longer by this much (the person approaching for that
    long more), the rule ``safety.restart_delay`` is for the occupancy law. 0 by default: the
    standard gives no restart rule, and without one this law stops and goes at the sensor
    rate where a worker stays near (the measurement ages by a sensor period, T_r grows with
    it, S_p by v_h times that; `hrc-drake compare` counts the restarts).
    """

    human_speed: float = DEFAULT_HUMAN_SPEED
    intrusion_distance: float = DEFAULT_INTRUSION_DISTANCE
    sensor_uncertainty: float = 0.0
    robot_uncertainty: float = 0.0
    restart_delay: float = 0.0

    def validate(self, prefix: str = "safety.ssm") -> None:
        for name in ("human_speed", "intrusion_distance", "sensor_uncertainty",
                     "robot_uncertainty", "restart_delay"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not np.isfinite(value) or value < 0.0:
                raise ValueError(f"{prefix}.{name} must be a finite number >= 0, got {value!r}")

    @property
    def allowance(self) -> float:
        """``C + Z_d + Z_r`` (m)."""
        return self.intrusion_distance + self.sensor_uncertainty + self.robot_uncertainty


@dataclass(frozen=True)
class SsmResult:
    """``delta`` in [0, 1]; ``min_distance``: the smallest separation (m; inf with no pair);
    ``binding``: (segment, keypoint) of the pair that sets delta below 1, or None."""

    delta: float
    min_distance: float
    binding: tuple | None


def protective_distance(delta, approach_speed, reaction_time, stop_time: float,
                        config: SsmConfig):
    """S_p (m) of ISO/TS 15066 eq. (1) at speed scaling ``delta`` (arrays broadcast).

    ``approach_speed``: w, the nominal speed (m/s, delta = 1) towards the person;
    ``reaction_time``: T_r (s); ``stop_time``: the braking ramp's time from full speed (s).
    """
    stopping_time = stop_time * delta  # T_s
    robot_speed = delta * approach_speed  # v_r
    human = config.human_speed * (reaction_time + stopping_time)  # S_h
    reaction = robot_speed * reaction_time  # S_r
    stopping = 0.5 * robot_speed * stopping_time  # S_s
    return human + reaction + stopping + config.allowance


@njit(cache=True)
def largest_safe_delta(separation: float, approach_speed: float, reaction_time: float,
                       stop_time: float, human_speed: float, allowance: float) -> float:
    """Largest delta in [0, 1] with ``separation >= S_p(delta)`` for one pair (closed form).

    ``A d^2 + B d + K <= 0`` with A = w stop_time / 2, B = v_h stop_time + w T_r and
    K = v_h T_r + C + Z - separation (``allowance`` = C + Z_d + Z_r); the root is taken as
    ``-2K / (B + sqrt(B^2 - 4AK))``, which does not cancel. K > 0 (even a robot at rest is
    too close) gives 0; anything non-finite gives 0.
    """
    a = 0.5 * approach_speed * stop_time
    b = human_speed * stop_time + approach_speed * reaction_time
    slack = separation - human_speed * reaction_time - allowance  # -K
    if not (slack >= 0.0 and a >= 0.0 and b >= 0.0) or not np.isfinite(a + b + slack):
        return 0.0
    denominator = b + np.sqrt(b * b + 4.0 * a * slack)
    if denominator <= 0.0:  # b = 0 and a * slack = 0
        return 1.0 if a <= 0.0 else 0.0  # nothing grows with delta / no slack to grow into
    return min(2.0 * slack / denominator, 1.0)


@njit(cache=True)
def _scale_pairs(r_a, r_b, J_a, J_b, radii, v_nominal, keypoints, reaction_times, stop_time,
                 human_speed, allowance):
    """(delta, smallest separation, binding segment, binding keypoint) over every pair; see
    ``ssm_speed_scaling``. Any non-finite input gives delta 0."""
    segments, joints = r_a.shape[0], v_nominal.shape[0]
    best, closest, segment, keypoint = 1.0, np.inf, -1, -1
    for i in range(segments):
        v_a = np.zeros(3)
        v_b = np.zeros(3)
        for axis in range(3):
            for j in range(joints):
                v_a[axis] += J_a[i, axis, j] * v_nominal[j]
                v_b[axis] += J_b[i, axis, j] * v_nominal[j]
        edge = r_b[i] - r_a[i]
        length2 = edge[0] ** 2 + edge[1] ** 2 + edge[2] ** 2
        fastest = max(np.sqrt(v_a @ v_a), np.sqrt(v_b @ v_b))
        for k in range(keypoints.shape[0]):
            offset = keypoints[k] - r_a[i]
            s = min(max((offset @ edge) / length2, 0.0), 1.0)
            diff = offset - s * edge
            distance = np.sqrt(diff @ diff)
            separation = distance - radii[i]
            if distance > 0.0:
                # The plane through the nearest point, normal to diff, separates them: every
                # point of the segment approaches it at most as fast as its faster end.
                towards = max((diff @ v_a) / distance, (diff @ v_b) / distance, 0.0)
            else:
                towards = fastest  # on the axis: no direction, take the full speed
            delta = largest_safe_delta(separation, towards, reaction_times[k], stop_time,
                                       human_speed, allowance)
            if not np.isfinite(separation + towards):
                delta = 0.0
            if separation < closest:
                closest = separation
            if delta < best:
                best, segment, keypoint = delta, i, k
    return best, closest, segment, keypoint


def ssm_speed_scaling(r_a, r_b, J_a, J_b, radii, v_nominal, keypoints, reaction_times,
                      stop_time: float, config: SsmConfig) -> SsmResult:
    """The SSM speed scaling for segments ``[r_a, r_b]`` (m, 3) with Jacobians (m, 3, n),
    capsule ``radii`` (m,), the path's nominal joint velocity (n,), keypoints (k, 3) and
    each keypoint's reaction time T_r (k,): the smallest ``largest_safe_delta`` over every
    (segment, keypoint) pair, compiled. Any non-finite input gives delta = 0."""
    keypoints = np.ascontiguousarray(keypoints, dtype=float).reshape(-1, 3)
    reaction_times = np.ascontiguousarray(reaction_times, dtype=float).reshape(-1)
    if keypoints.shape[0] != reaction_times.shape[0]:
        raise ValueError("one reaction time per keypoint")
    if keypoints.shape[0] == 0:
        return SsmResult(1.0, float("inf"), None)
    arrays = [np.ascontiguousarray(x, dtype=float) for x in (r_a, r_b, J_a, J_b, radii,
                                                              v_nominal)]
    if not all(np.isfinite(x).all() for x in arrays + [keypoints, reaction_times]):
        return SsmResult(0.0, 0.0, None)
    delta, closest, segment, keypoint = _scale_pairs(
        *arrays, keypoints, reaction_times, float(stop_time), float(config.human_speed),
        float(config.allowance))
    delta = min(max(float(delta), 0.0), 1.0) if np.isfinite(delta) else 0.0
    binding = (int(segment), int(keypoint)) if delta < 1.0 and segment >= 0 else None
    return SsmResult(delta, max(float(closest), 0.0), binding)
