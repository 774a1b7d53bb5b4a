"""Convex polytopes of predicted occupancy, as passed between systems."""

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Polytope:
    """One convex polytope in the world frame.

    The polytope is the convex hull of ``vertices`` (n, 3): they include every
    hull vertex and may include interior points (the safety rows and distances
    are exact either way). ``faces`` (f, 3) index them as triangles for drawing;
    they may be empty (degenerate sets, or an exact hull computed without them).
    ``limb`` names the body part (or the static obstacle) it covers and
    ``human`` the tracked body it belongs to (``None`` for cell obstacles).
    """

    limb: str
    vertices: np.ndarray
    faces: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), dtype=np.int64))
    human: object = None

    def __deepcopy__(self, memo):
        """Immutable: Drake clones abstract values by deep copy, and a copy may share it."""
        return self


def grid_slice_times(begin: float, end: float, spacing: float) -> np.ndarray:
    """Absolute slice times from ``begin`` to at least ``end`` on a fixed grid of the
    clock: the multiples of ``spacing`` in ``(begin, end']``, ``end'`` the first multiple
    at or after ``end`` (s).

    On the grid, consecutive predictions share their slice times (all of the older's
    still ahead, its last included): what the humans can reach by a shared time, seen
    from a newer measurement, lies inside what the older one allowed, so a motion certified
    against the older can stay certified (`OccupancyPredictor`). Slice times relative to
    each prediction's own clock time move with it, each slice then reaching a little later
    than the one it replaces. A multiple within ``1e-9`` spacings of ``begin`` is left out
    (no slice at the prediction's own time), one within ``1e-9`` spacings of ``end`` is
    ``end'``.
    """
    if not (np.isfinite(begin) and np.isfinite(end) and end > begin):
        raise ValueError(f"need finite begin < end, got {begin!r} and {end!r}")
    if not (np.isfinite(spacing) and spacing > 0.0):
        raise ValueError(f"spacing must be > 0, got {spacing!r}")
    tolerance = 1e-9
    first = math.floor(begin / spacing + tolerance) + 1
    last = max(math.ceil(end / spacing - tolerance), first)
    return spacing * np.arange(first, last + 1, dtype=float)


@dataclass(frozen=True)
class OccupancySlice:
    """Everything the humans can occupy at any time up to ``time`` (absolute clock, s)."""

    time: float
    polytopes: tuple = ()

    def __deepcopy__(self, memo):
        return self


@dataclass(frozen=True)
class Occupancy:
    """Everything the speed scaling must keep clear of, for one control step.

    ``valid = False`` (a stale or failed prediction) makes the speed scaling
    command 0. ``horizon`` is the longest prediction horizon used (s).
    ``slices`` (increasing times) resolve it in time: slice k holds every point the
    humans can reach up to its time, and every slice lists the same limbs in the same
    order; ``polytopes`` are the slice of the whole stopping horizon (the last one,
    unless slices for a planned slow-down follow it: `OccupancyPredictor`).
    """

    polytopes: tuple = ()
    horizon: float = 0.0
    valid: bool = True
    slices: tuple = ()

    def __deepcopy__(self, memo):
        """Immutable: Drake clones abstract values by deep copy, and a copy may share it."""
        return self

    @staticmethod
    def invalid() -> "Occupancy":
        return Occupancy(valid=False)

