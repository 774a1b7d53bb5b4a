"""Where on its path the robot is: the path parameter tau nearest to measured joints.

The PC integrates its own tau, but the controller is the truth: it brakes and
resumes with its own latency. ``Irc5Output`` re-synchronises tau from the joints
the controller reports so the LP uses the nominal velocity at the robot's real
position. A cyclic path can pass near the same configuration twice (out and
back), so the search looks near the previous tau first and only falls back to
the whole path when nothing close enough is found there. A dwell (the robot
standing still on the path) cannot be told apart by the joints: among equally
near points the one nearest the hint is kept.

Everything per call is numpy on precomputed samples: a coarse search over the
dense samples, then two zoom-ins on cubic Hermite interpolants built from the
sampled positions and velocities (exact for a cubic spline between its breaks),
finished by the vertex of a parabola through the three nearest grid points. A call
with the same joints and hint as the one before (a robot at rest, in every control
period) returns that call's result.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hrc_drake.robot.path import cycle_of

#: Among points at (nearly) equal joint distance, prefer the one nearest the hint,
#: and ahead of it rather than behind (the controller's tau never goes back: at a
#: turning point the two sides are equally near and only the direction tells).
_TIE_BREAK = 1e-9
_BEHIND_WEIGHT = 4.0
#: Points per zoom stage of the refinement (odd: the centre is on the grid).
_ZOOM_POINTS = 65


def _tie_break(offset: np.ndarray) -> np.ndarray:
    return _TIE_BREAK * offset**2 * np.where(offset < 0.0, _BEHIND_WEIGHT, 1.0)


def _hermite_basis(s: np.ndarray) -> np.ndarray:
    """Cubic Hermite basis at s in [0, 1]: columns for q0, h*v0, q1, h*v1."""
    s2, s3 = s * s, s * s * s
    return np.stack([2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, -2 * s3 + 3 * s2, s3 - s2], axis=-1)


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
        self._around = np.linspace(-1.0, 1.0, _ZOOM_POINTS)
        self.window = window
        self.tolerance = tolerance
        self._last = None  # ((q bytes, hint), Projection) of the latest call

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
        squared = np.sum((self._samples - q) ** 2, axis=1)
        index, local = int(np.argmin(squared)), False
        if hint is not None:
            offset = self._offset(self._taus, hint)
            cost = np.where(np.abs(offset) <= self.window, squared + _tie_break(offset), np.inf)
            candidate = int(np.argmin(cost))
            if np.isfinite(cost[candidate]) and squared[candidate] <= self.tolerance**2:
                index, local = candidate, True
        tau = self.wrap(self._refine(q, index, hint))
        distance = float(np.linalg.norm(np.asarray(self._path.value(tau)).reshape(-1) - q))
        return Projection(tau=float(tau), distance=distance, local=local)

    def _refine(self, q: np.ndarray, index: int, hint: float | None) -> float:
        """Nearest point within one sample spacing of sample ``index``, in two zoom stages."""
        tau, half = self._taus[index], self._spacing
        for _ in range(2):
            taus = tau + half * self._around
            cost = self._cost(self._interpolate(taus), taus, q, hint)
            best = int(np.argmin(cost))
            tau, half = taus[best], half / (_ZOOM_POINTS - 1) * 2.0
        if 0 < best < _ZOOM_POINTS - 1:  # the vertex of the parabola through the three
            left, centre, right = cost[best - 1 : best + 2]
            curvature = left - 2.0 * centre + right
            if curvature > 0.0:
                return float(tau + 0.5 * (left - right) / curvature * (taus[1] - taus[0]))
        return float(tau)

    def _interpolate(self, taus: np.ndarray) -> np.ndarray:
        """The Hermite interpolant at any ``taus`` (wrapped onto the cycle)."""
        position = (taus - self._t0) / self._spacing
        start = np.floor(position)
        intervals = start.astype(int) % len(self._taus)
        return np.einsum("gk,gkn->gn", _hermite_basis(position - start), self._controls[intervals])

    def _cost(self, values, taus, q, hint) -> np.ndarray:
        cost = np.sum((values - q) ** 2, axis=1)
        if hint is not None:
            cost = cost + _tie_break(self._offset(taus, hint))
        return cost

    def _offset(self, tau, hint: float):
        """Signed cyclic offset of ``tau`` from ``hint``, in [-cycle/2, cycle/2)."""
        return (tau - hint + 0.5 * self._cycle) % self._cycle - 0.5 * self._cycle
