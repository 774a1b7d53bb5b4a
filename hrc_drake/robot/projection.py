"""Where on its path the robot is: the path parameter tau nearest to measured joints.

The PC integrates its own tau, but the controller is the truth: it brakes and
resumes with its own latency. ``Irc5Output`` re-synchronises tau from the joints
the controller reports so the LP uses the nominal velocity at the robot's real
position. A cyclic path can pass near the same configuration twice (out and
back), so the search looks near the previous tau first and only falls back to
the whole path when nothing close enough is found there. A dwell (the robot
standing still on the path) cannot be told apart by the joints: among equally
near points the one nearest the hint is kept.

Each call is one compiled kernel (`project_onto_samples`) on precomputed samples: a
coarse search over the dense samples, then two zoom-ins on cubic Hermite interpolants
built from the sampled positions and velocities (exact for a cubic spline between its
breaks), finished by the vertex of a parabola through the three nearest grid points. It
runs in every control period of a moving robot (`Irc5Output`): as numpy's small array
operations it took 0.45 ms p50 a call, a fifth of the runner's step. A call with the
same joints and hint as the one before (a robot at rest, in every control period)
returns that call's result.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from hrc_drake.robot.path import cycle_of

#: Among points at (nearly) equal joint distance, prefer the one nearest the hint,
#: and ahead of it rather than behind (the controller's tau never goes back: at a
#: turning point the two sides are equally near and only the direction tells).
_TIE_BREAK = 1e-9
_BEHIND_WEIGHT = 4.0
#: Points per zoom stage of the refinement (odd: the centre is on the grid).
_ZOOM_POINTS = 65


@njit(cache=True)
def _tie_break(offset: float) -> float:
    return _TIE_BREAK * offset * offset * (_BEHIND_WEIGHT if offset < 0.0 else 1.0)


@njit(cache=True)
def _cyclic_offset(tau: float, hint: float, cycle: float) -> float:
    """Signed cyclic offset of ``tau`` from ``hint``, in [-cycle/2, cycle/2)."""
    return (tau - hint + 0.5 * cycle) % cycle - 0.5 * cycle


@njit(cache=True)
def _interpolated_cost(tau, q, controls, t0, spacing, hint, has_hint, cycle):
    """Squared joint distance from ``q`` of the Hermite interpolant at ``tau`` (wrapped
    onto the cycle), plus the tie-break towards the hint."""
    position = (tau - t0) / spacing
    start = np.floor(position)
    interval = int(start) % controls.shape[0]
    u = position - start
    u2, u3 = u * u, u * u * u
    b0, b1, b2, b3 = 2 * u3 - 3 * u2 + 1, u3 - 2 * u2 + u, -2 * u3 + 3 * u2, u3 - u2
    cost = 0.0
    for j in range(q.shape[0]):
        c = controls[interval]
        value = b0 * c[0, j] + b1 * c[1, j] + b2 * c[2, j] + b3 * c[3, j]
        cost += (value - q[j]) ** 2
    if has_hint:
        cost += _tie_break(_cyclic_offset(tau, hint, cycle))
    return cost


@njit(cache=True)
def project_onto_samples(q, samples, taus, controls, t0, spacing, cycle, hint, has_hint,
                         window, tolerance, zoom_points):
    """(tau, local) for joints ``q`` (module docstring): the nearest sample, or with a hint
    the nearest within ``window`` of it if that one is within ``tolerance`` (``local``);
    then two zoom stages of ``zoom_points`` over the Hermite interpolant of ``controls``
    (count, 4, n) and a parabola's vertex. ``tau`` is not wrapped."""
    count, n = samples.shape
    squared = np.empty(count)
    index = 0
    for i in range(count):
        total = 0.0
        for j in range(n):
            total += (samples[i, j] - q[j]) ** 2
        squared[i] = total
        if total < squared[index]:
            index = i
    local = False
    if has_hint:
        candidate, best_cost = -1, np.inf
        for i in range(count):
            offset = _cyclic_offset(taus[i], hint, cycle)
            if abs(offset) <= window:
                cost = squared[i] + _tie_break(offset)
                if cost < best_cost:
                    candidate, best_cost = i, cost
        if candidate >= 0 and squared[candidate] <= tolerance * tolerance:
            index, local = candidate, True
    tau, half = taus[index], spacing
    costs = np.empty(zoom_points)
    best, step = 0, 0.0
    for _ in range(2):
        step = 2.0 * half / (zoom_points - 1)
        first = tau - half
        best = 0
        for g in range(zoom_points):
            costs[g] = _interpolated_cost(first + g * step, q, controls, t0, spacing, hint,
                                          has_hint, cycle)
            if costs[g] < costs[best]:
                best = g
        tau, half = first + best * step, step
    if 0 < best < zoom_points - 1:  # the vertex of the parabola through the three
        left, centre, right = costs[best - 1], costs[best], costs[best + 1]
        curvature = left - 2.0 * centre + right
        if curvature > 0.0:
            tau += 0.5 * (left - right) / curvature * step
    return tau, local


@dataclass(frozen=True)
class Projection:
    tau: float
    distance: float  # joint-space distance ||q(tau) - q|| (rad)
    local: bool  # found in the window around the hint


class PathProjector:
    """Projects joint positions onto a cyclic ``PiecewisePolynomial`` path.

    ``spacing``: tau between the precomputed samples (s); ``window``: half-width
    of the search around the hint (s of tau); ``tolerance``: the local result is
    accepted when it is within this joint distance (rad), else the whole path is
    searched.
    """

    def __init__(self, path, spacing: float = 0.01, window: float = 1.0, tolerance: float = 0.02):
        if not (np.isfinite(spacing) and spacing > 0.0):
            raise ValueError(f"projection.spacing must be > 0, got {spacing!r}")
        if not (np.isfinite(window) and window > 0.0):
            raise ValueError(f"projection.window must be > 0, got {window!r}")
        if not (np.isfinite(tolerance) and tolerance > 0.0):
            raise ValueError(f"projection.tolerance must be > 0, got {tolerance!r}")
        self._path = path
        self._t0, self._cycle = cycle_of(path, dof=path.rows())
        count = max(16, int(np.ceil(self._cycle / spacing)))
        self._spacing = self._cycle / count
        self._taus = self._t0 + self._spacing * np.arange(count)
        self._samples = np.asarray(path.vector_values(self._taus)).T  # (count, n)
        velocities = np.asarray(path.derivative(1).vector_values(self._taus)).T
        # Hermite control values of interval i = [tau_i, tau_i+1] (the last wraps to 0).
        following = np.roll(np.arange(count), -1)
        self._controls = np.stack(
            [
                self._samples,
                self._spacing * velocities,
                self._samples[following],
                self._spacing * velocities[following],
            ],
            axis=1,
        )  # (count, 4, n)
        self.window = window
        self.tolerance = tolerance
        self._last = None  # ((q bytes, hint), Projection) of the latest call
        self._project(self._samples[0], None)  # the kernel compiled (or loaded) here, not in a step

    @property
    def cycle(self) -> float:
        return self._cycle

    def wrap(self, tau):
        return self._t0 + (tau - self._t0) % self._cycle

    def project(self, q, tau_hint: float | None = None) -> Projection:
        q = np.asarray(q, dtype=float).reshape(-1)
        if q.shape[0] != self._samples.shape[1] or not np.all(np.isfinite(q)):
            raise ValueError(f"q must be {self._samples.shape[1]} finite values, got {q!r}")
        hint = float(tau_hint) if tau_hint is not None and np.isfinite(tau_hint) else None
        key = (q.tobytes(), hint, self.window, self.tolerance)
        if self._last is not None and self._last[0] == key:
            return self._last[1]  # a robot at rest reports the same joints every reply
        projection = self._project(q, hint)
        self._last = (key, projection)
        return projection

    def _project(self, q: np.ndarray, hint: float | None) -> Projection:
        tau, local = project_onto_samples(
            q, self._samples, self._taus, self._controls, self._t0, self._spacing,
            self._cycle, 0.0 if hint is None else hint, hint is not None, self.window,
            self.tolerance, _ZOOM_POINTS)
        tau = self.wrap(tau)
        distance = float(np.linalg.norm(np.asarray(self._path.value(tau)).reshape(-1) - q))
        return Projection(tau=float(tau), distance=distance, local=bool(local))
