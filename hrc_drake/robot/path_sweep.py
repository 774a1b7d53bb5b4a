"""Where the robot's link segments go along its path: a table for the safety check.

The path never changes, so the positions of every segment end point along it
can be computed once. The speed scaling then bounds how far a segment travels
towards an obstacle over any stretch of path ahead by scanning the table, with
no linearisation: the curve of the path is in the samples. Between two samples
a point is within ``pad = speed * spacing / 2`` of one of them (``speed`` the
largest speed of that end point along the path, per second of path time), so
the scan's bound holds for the continuous motion too.
"""

from __future__ import annotations

import math

import numpy as np

#: Factor on the largest sampled end-point speed: the speed between the sub-samples the
#: largest is taken over may be a little higher (it changes by at most spacing / 4 times
#: the path's acceleration, under 2 % on the case-study path at 4 ms).
SPEED_FACTOR = 1.25
#: Sub-samples per table sample used to find each end point's largest speed.
SPEED_SUBSAMPLES = 4


class PathSweepTable:
    """Segment end points ``[r_a; r_b]`` (2m, 3) at path parameters ``start + i * spacing``.

    ``kinematics`` (``SegmentKinematics``) evaluates the segments, ``path`` is the joint
    trajectory the source plays (``cyclic``: it wraps at its end time, otherwise it stops
    there), ``reach`` the longest stretch of path (s of path time) a window may ask for.
    ``samples`` is (2m, N, 3), one contiguous row of positions per end point; ``pad``
    (2m,) bounds the distance of any point of the path from its nearest sample.
    """

    def __init__(self, kinematics, path, spacing: float, reach: float, cyclic: bool = True):
        if not (math.isfinite(spacing) and spacing > 0.0):
            raise ValueError(f"spacing must be > 0, got {spacing!r}")
        if not (math.isfinite(reach) and reach >= 0.0):
            raise ValueError(f"reach must be >= 0, got {reach!r}")
        self.spacing = float(spacing)
        self.start = float(path.start_time())
        self.duration = float(path.end_time()) - self.start
        self.cyclic = bool(cyclic)
        cycle = int(math.ceil(self.duration / self.spacing))
        self.window_size = int(math.ceil(reach / self.spacing)) + 3
        count = cycle + self.window_size + 1
        fine = self.start + np.arange(count * SPEED_SUBSAMPLES) * (self.spacing / SPEED_SUBSAMPLES)
        q = path.vector_values(self._wrap(fine))
        qdot = path.derivative(1).vector_values(self._wrap(fine))
        if not self.cyclic:
            qdot[:, fine >= self.start + self.duration] = 0.0
        m = len(kinematics.names)
        positions = np.empty((count, 2 * m, 3))
        speeds = np.zeros(2 * m)
        for k in range(fine.size):
            r_a, r_b, J_a, J_b = kinematics.evaluate(q[:, k])
            if k % SPEED_SUBSAMPLES == 0:
                positions[k // SPEED_SUBSAMPLES] = np.concatenate((r_a, r_b))
            velocity = np.concatenate((J_a, J_b)) @ qdot[:, k]
            speeds = np.maximum(speeds, np.linalg.norm(velocity, axis=1))
        self.samples = np.ascontiguousarray(positions.transpose(1, 0, 2))
        self.samples.flags.writeable = False
        self.pad = SPEED_FACTOR * speeds * self.spacing / 2.0
        self.pad.flags.writeable = False

    def _wrap(self, tau: np.ndarray) -> np.ndarray:
        if self.cyclic:
            return self.start + np.mod(tau - self.start, self.duration)
        return np.minimum(tau, self.start + self.duration)

    def offset(self, tau: float) -> float:
        """``tau`` as path time since the table's start, in [0, duration] (wrapped when
        cyclic): sample ``i`` is at offset ``i * spacing``."""
        offset = float(tau) - self.start
        if self.cyclic:
            offset %= self.duration
        return min(max(offset, 0.0), self.duration)
