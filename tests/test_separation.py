"""The certificate's compiled kernel: its cache stays in step with the files built into it,
and its scan agrees with a direct evaluation."""

import hashlib
from pathlib import Path

import numpy as np

import hrc_drake
from hrc_drake.safety.gjk import segment_hull_separation
from hrc_drake.safety.separation import (
    KERNEL_SOURCES,
    box_gap,
    first_violation,
    step_constraints,
)


def test_kernel_sources_are_recorded_so_numba_recompiles_the_kernel():
    root = Path(hrc_drake.__file__).parent
    for name, recorded in KERNEL_SOURCES.items():
        digest = hashlib.sha256((root / name).read_bytes()).hexdigest()[:16]
        assert digest == recorded, (
            f"{name} changed: set its hash in hrc_drake/safety/separation.py KERNEL_SOURCES "
            f"to {digest!r} (that edit makes numba recompile the kernel)")


def test_separating_direction_bounds_the_gap_from_both_sides():
    rng = np.random.default_rng(0)
    for _ in range(200):
        a, b = rng.normal(size=3), rng.normal(size=3)
        block = rng.normal(size=(20, 3)) * 0.3 + rng.normal(size=3) * 2.5
        d, x = segment_hull_separation(a, b, block)
        if d <= 0.0:
            continue
        n = -x / np.linalg.norm(x)
        gap = min(n @ a, n @ b) - (block @ n).max()
        assert gap >= d - 1e-9  # n separates them by the distance found


def test_first_violation_is_the_first_sample_breaking_a_slack():
    rng = np.random.default_rng(1)
    m = 1
    for _ in range(100):
        ends = rng.normal(size=(2, 3))
        block = rng.normal(size=(10, 3)) * 0.2 + np.array([2.0, 0.0, 0.0])
        # The segment moves along a random straight line, sampled every step.
        step = rng.normal(size=3) * 0.02
        samples = ends[:, None, :] + step * np.arange(60)[None, :, None]
        pad = np.full(2, 0.001)
        clearance = np.array([0.1])
        d, found = first_violation(ends, 0, m, clearance, samples, 0, pad, block, 60)
        dist, x = segment_hull_separation(ends[0], ends[1], block)
        assert d == dist
        if dist <= 0.0:  # touching: no separating direction, every sample violates
            assert found == 0
            continue
        n = -x / np.linalg.norm(x)
        top = (block @ n).max()
        expected = 60
        for e in range(2):
            slack = n @ ends[e] - top - clearance[0] - pad[e]
            travel = n @ ends[e] - samples[e] @ n
            broken = np.flatnonzero(travel > slack) if slack >= 0.0 else np.array([0])
            if broken.size:
                expected = min(expected, int(broken[0]))
        assert found == expected


def test_box_gap_is_a_lower_bound_on_the_distance():
    rng = np.random.default_rng(2)
    for _ in range(200):
        ends = rng.normal(size=(2, 3))
        block = rng.normal(size=(8, 3)) * 0.3 + rng.normal(size=3) * 2
        low, high = block.min(axis=0)[None], block.max(axis=0)[None]
        gap = box_gap(ends, 0, 1, low, high, 0)
        assert gap <= segment_hull_separation(ends[0], ends[1], block)[0] + 1e-12


def test_a_slice_time_stays_in_its_period_from_step_to_step():
    """On the clock's grid a slice time is often a whole number of control periods ahead;
    the quotient's rounding must not put it a period earlier at one step than at the next
    (64 of these 3000 steps did: the step after a certified stop then certified nothing)."""
    period, spacing = 0.004, (0.5 + 1 / 30) / 6
    slices = np.array([0, 1], dtype=np.int64), np.array([1, 2], dtype=np.int64)
    for j in range(3000):
        now = j * period
        times = np.ceil(now / spacing) * spacing + spacing * np.array([3.0, 4.0])
        here = step_constraints(times, now, period, False, *slices, 2, 2, 200)
        then = step_constraints(times, now + period, period, False, *slices, 2, 2, 200)
        assert here[3][0] - then[3][0] == 1 and here[2][1] - then[2][1] == 1, (j, here, then)
