"""The certificate's inner loop, compiled: separating-plane travel limits along the path.

For a segment S (clearance Delta) and a convex polytope O, any unit direction n with
``n . s - max over O of n . y >= 0`` for s in S separates them (GJK's last direction
is the best; beyond-the-paper item 2). Each end point e keeps the slack
``n . r_e - max over O of n . y - Delta``; the capsule stays clear of O while neither
end point travels further than its slack along -n (every point of a segment moves by a
convex combination of its ends). How far it travels along the path is read from the
path table (`hrc_drake.robot.path_sweep`): a scan from the current sample finds the
first sample whose bound breaks either slack, so the curve of the path is accounted
for, not linearised.

`certify_motion` runs one control step's constraints (`hrc_drake.safety.certification`)
in one call: pairs whose bounding-box distance exceeds how far the segment can move at
all are skipped, and once a pair has limited a constraint the others are scanned only up
to that limit.
"""

import numpy as np
from numba import njit

from hrc_drake.robot.ramp import (
    ramp_committed,
    ramp_largest_override,
    ramp_last_moving,
    ramp_progress,
)
from hrc_drake.safety.gjk import segment_hull_distance, segment_hull_separation

#: numba caches a compiled function by its own file's time stamp, not by the compiled
#: functions of other files it calls, which are built into it: editing one of these files
#: must change this one too, or a stale kernel is loaded. Their SHA-256 prefixes, checked
#: by tests/test_separation.py.
KERNEL_SOURCES = {"safety/gjk.py": "93b965b8abd36438", "robot/ramp.py": "8d79b488b7789b03"}

#: Progress (s of path time) taken off an allowed progress: strictly inside the half
#: spacing the last sample that holds covers, by more than a bound on ``x`` rounded by
#: `hrc_drake.robot.braking.BOUND_ROUNDING` can move the robot (that times the stop's
#: length, under 1 s): a few nanometres at the robot's speeds.
_STRICT = 1e-9


#: Periods by which a slice time may fall short of a period's start and still count as in
#: it (`step_constraints`): 4e-12 s at 4 ms, in which a person moves less than 1e-11 m.
_PERIOD_ROUNDING = 1e-9


@njit(cache=True)
def box_gap(ends, i, m, low, high, j) -> float:
    """Distance between segment i's bounding box and polytope j's (a lower bound on theirs)."""
    total = 0.0
    for c in range(3):
        seg_low = min(ends[i, c], ends[m + i, c])
        seg_high = max(ends[i, c], ends[m + i, c])
        gap = max(low[j, c] - seg_high, seg_low - high[j, c], 0.0)
        total += gap * gap
    return total**0.5


@njit(cache=True)
def support_along(block, normal, plane) -> None:
    """``plane`` (4,) = (``normal``, the polytope's support along it, ``max n . y``): a
    separating plane of any direction is a valid one (the polytope lies below it), so a
    direction that separated once can be tried again, on the same polytope or another."""
    n0, n1, n2 = normal[0], normal[1], normal[2]
    top = -np.inf
    for k in range(block.shape[0]):
        value = n0 * block[k, 0] + n1 * block[k, 1] + n2 * block[k, 2]
        if value > top:
            top = value
    plane[0], plane[1], plane[2], plane[3] = n0, n1, n2, top


@njit(cache=True)
def separating_plane(ends, i, m, block, plane):
    """Segment i's distance to the polytope ``block``; writes GJK's separating plane into
    ``plane`` (4,): the unit normal n pointing from the polytope to the segment and the
    polytope's support along it, ``max n . y`` (n = 0 for touching sets)."""
    d, x = segment_hull_separation(ends[i], ends[m + i], block)
    norm = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]) ** 0.5
    plane[:] = 0.0
    if d <= 0.0 or norm <= 0.0:
        return d
    support_along(block, -x / norm, plane)
    return d


@njit(cache=True)
def first_breaking_sample(ends, i, m, clearance, samples, first, pad, d, plane, limit):
    """The index (from ``first``) of the first sample, below ``limit``, at which an end
    point of segment i travels along the ``plane``'s normal, plus the table's ``pad``,
    further than its slack; ``limit`` when none does. Touching sets break at 0."""
    n0, n1, n2, top = plane[0], plane[1], plane[2], plane[3]
    if d <= 0.0 or n0 * n0 + n1 * n1 + n2 * n2 <= 0.0:
        return 0
    found = limit
    for e in (i, m + i):
        level = n0 * ends[e, 0] + n1 * ends[e, 1] + n2 * ends[e, 2]
        slack = level - top - clearance[i] - pad[e]
        if slack < 0.0:
            return 0
        for s in range(found):
            w = samples[e, first + s]
            if level - (n0 * w[0] + n1 * w[1] + n2 * w[2]) > slack:
                found = s
                break
    return found


@njit(cache=True)
def first_violation(ends, i, m, clearance, samples, first, pad, block, limit):
    """(distance, first violating sample) of segment i against the polytope ``block``
    (`separating_plane`, then `first_breaking_sample`)."""
    plane = np.empty(4)
    d = separating_plane(ends, i, m, block, plane)
    return d, first_breaking_sample(ends, i, m, clearance, samples, first, pad, d, plane,
                                    limit)


@njit(cache=True)
def step_constraints(times, now, period, keep_out, slice_begin, slice_end, static_begin,
                     static_end, max_steps):
    """The constraints of one step for `certify_motion`: (polytope begin, end, first period,
    last period, rest only) arrays. The slices the motion may touch (each from the period
    holding the previous slice's time; for keep_out only the last, over all the motion),
    rest from the period holding the last slice's time (nothing is known beyond it), and
    the static cell over the whole motion. No slices (nobody in the cell): the cell only.
    A slice time within `_PERIOD_ROUNDING` periods of a period's start counts as in that
    period: on the clock's grid a slice time is often a whole number of periods ahead,
    and the quotient's rounding must not move it a period earlier at one step and not at
    the next (the step after a certified stop then certified nothing)."""
    count = times.shape[0]
    size = (count + 2) if count else 1
    begin = np.zeros(size, np.int64)
    end = np.zeros(size, np.int64)
    start = np.zeros(size, np.int64)
    stop = np.zeros(size, np.int64)
    rest = np.zeros(size, np.bool_)
    c = 0
    if count:
        previous = -1
        for k in range(count):
            steps = int(np.floor((times[k] - now) / period + _PERIOD_ROUNDING))
            if (keep_out and k == count - 1) or (not keep_out and steps >= 0):
                begin[c], end[c], stop[c] = slice_begin[k], slice_end[k], steps
                start[c] = 0 if keep_out or k == 0 or previous < 0 else previous
                c += 1
            previous = steps
        start[c], stop[c], rest[c] = max(previous, 0), max_steps, True
        c += 1
    begin[c], end[c], stop[c] = static_begin, static_end, max_steps
    c += 1
    return begin[:c], end[:c], start[:c], stop[:c], rest[:c]


@njit(cache=True)
def certify_motion(ends, clearance, samples, first, window, pad, spacing, offset,
                   vertices, starts, sizes, low, high,
                   c_begin, c_end, c_start, c_stop, c_rest,
                   committed, cumulative, period, down, x_up,
                   bounds, pair_segment, pair_polytope, exact, planes, memory, recalled):
    """Runs every constraint of one step; returns the largest certified free-period
    override ``x`` (at most ``x_up``; below the ramp's lowest it certifies nothing).

    Constraint c covers polytopes ``c_begin..c_end`` and the motion of periods
    ``c_start..c_stop`` (`MotionCertifier`); ``c_rest[c]`` asks for rest from
    ``c_start`` on. ``committed``/``cumulative`` are the `StopProfile`'s. Writes per
    constraint its bound on ``x`` (``inf`` when it does not limit it up to the value
    reached when it was checked) and the limiting pair, and ``exact`` (m, P) every
    distance computed (-1 elsewhere) with its separating plane in ``planes`` (m, P, 4).
    Pairs already in ``exact`` are not computed again: calls for the same segment ends
    and polytopes (another motion, another clearance) share them.

    ``memory`` (m, P, 3) holds, per pair, the direction that certified the furthest
    progress in an earlier step (zero: none). It is tried first, with its support on
    this step's polytope (in ``recalled`` (m, P, 4), NaN until computed): a separating
    plane certifies the same samples from wherever the robot is, so the step after a
    certified one certifies at least the rest of its motion (on the same polytopes);
    GJK's plane from the current position, which may tilt towards the obstacle as the
    robot nears it, is computed only when the remembered one breaks too early, and
    remembered when it goes further.
    """
    m = clearance.shape[0]
    # Direction-free bound on each segment's travel over the first s + 1 samples.
    reach = np.empty((m, window))
    for i in range(m):
        far = 0.0
        for s in range(window):
            for e in (i, m + i):
                w = samples[e, first + s]
                moved = ((w[0] - ends[e, 0]) ** 2 + (w[1] - ends[e, 1]) ** 2
                         + (w[2] - ends[e, 2]) ** 2) ** 0.5 + pad[e]
                far = max(far, moved)
            reach[i, s] = far
    best = x_up
    for c in range(c_begin.shape[0]):
        bounds[c] = np.inf
        pair_segment[c] = -1
        pair_polytope[c] = -1
        if ramp_last_moving(committed, best, down) < c_start[c]:
            continue  # at rest by then, for every x up to the best so far
        if c_rest[c]:
            bounds[c] = ramp_largest_override(committed, cumulative, c_start[c], c_stop[c],
                                              -np.inf, down, period)
            best = min(best, bounds[c])
            continue
        need = ramp_progress(cumulative, c_stop[c], best, down, period)
        limit = min(int(np.floor((offset + need) / spacing)) - first + 2, window)
        checked = limit
        for j in range(c_begin[c], c_end[c]):
            block = vertices[starts[j]:starts[j] + sizes[j]]
            for i in range(m):
                if limit == 0:
                    break
                if box_gap(ends, i, m, low, high, j) - clearance[i] >= reach[i, limit - 1]:
                    continue
                found = -1
                mem = memory[i, j]
                if mem[0] != 0.0 or mem[1] != 0.0 or mem[2] != 0.0:
                    if np.isnan(recalled[i, j, 3]):
                        support_along(block, mem, recalled[i, j])
                    found = first_breaking_sample(ends, i, m, clearance, samples, first, pad,
                                                  np.inf, recalled[i, j], limit)
                if found < limit:
                    if exact[i, j] < 0.0:
                        exact[i, j] = separating_plane(ends, i, m, block, planes[i, j])
                    own = first_breaking_sample(ends, i, m, clearance, samples, first, pad,
                                                exact[i, j], planes[i, j], limit)
                    if own > found:
                        found = own
                        memory[i, j] = planes[i, j, :3]
                        recalled[i, j] = planes[i, j]
                if found < limit:
                    limit = found
                    pair_segment[c], pair_polytope[c] = i, j
        if limit < checked:
            # Up to half a spacing past the last sample that holds: the table's pad
            # covers every point within half a spacing of a sample.
            budget = (first + limit - 0.5) * spacing - offset - _STRICT
            bounds[c] = ramp_largest_override(committed, cumulative, c_start[c], c_stop[c],
                                              budget, down, period)
            best = min(best, bounds[c])
    return best


@njit(cache=True)
def nearest_free_distance(ends, clearance, vertices, starts, sizes, low, high, begin, end,
                          exact) -> float:
    """The smallest ``distance - clearance`` over polytopes ``begin..end`` (m): exact for the
    nearest pair, the bounding-box bound (or a distance in ``exact``, -1 if unknown) for the
    others; inf for none."""
    m = clearance.shape[0]
    best, best_i, best_j, best_exact = np.inf, -1, -1, False
    for j in range(begin, end):
        for i in range(m):
            known = exact[i, j] >= 0.0
            value = (exact[i, j] if known else box_gap(ends, i, m, low, high, j)) - clearance[i]
            if value < best:
                best, best_i, best_j, best_exact = value, i, j, known
    if best_i >= 0 and not best_exact:
        block = vertices[starts[best_j]:starts[best_j] + sizes[best_j]]
        best = segment_hull_distance(ends[best_i], ends[m + best_i], block) - clearance[best_i]
        for j in range(begin, end):  # the others' bounds may now be lower
            for i in range(m):
                if i == best_i and j == best_j:
                    continue
                known = exact[i, j] >= 0.0
                value = (exact[i, j] if known else box_gap(ends, i, m, low, high, j))
                best = min(best, value - clearance[i])
    return best


@njit(cache=True)
def command_bounds(bounds, lo, hi, rounding, rows) -> None:
    """Each bound on the free period's override ``x`` in [lo, hi] as the largest command
    whose ``x`` stays within it (`StopProfile.command_bound`, ``rounding`` its
    `BOUND_ROUNDING`), into ``rows``."""
    for c in range(bounds.shape[0]):
        x_max = bounds[c]
        if x_max >= hi:
            rows[c] = np.inf
        elif x_max >= lo:
            rows[c] = x_max
        elif x_max >= lo - rounding:
            rows[c] = lo
        else:
            rows[c] = -np.inf


@njit(cache=True)
def certify_step(ends, clearance, samples, first, window, pad, spacing, offset, vertices,
                 starts, sizes, low, high, times, now, keep_out, slice_begin, slice_end,
                 static_begin, static_end, distance_begin, distance_end, applied, pending,
                 command, period, committed_down, committed_up, down, up, rise,
                 bound_rounding, rows, pair_segment, pair_polytope, exact, planes, memory,
                 recalled):
    """One certificate (`MotionCertifier.certify`) in one call: returns (rows, upper,
    smallest free distance).

    The committed overrides (the controller's ramp rates ``committed_down`` and
    ``committed_up`` per period, `ramp_committed`), then ``delta`` ramping down at ``down``
    per period (``up``: the one step up the free period allows); ``upper`` is the largest
    command considered (the last ``command`` plus ``rise``, counted from the slowest
    override the ramp allows next), the constraints (`step_constraints`) are run by
    `certify_motion`, and each bound on the free period's override becomes a row
    ``delta <= rows[c]`` on the command (`StopProfile.command_bound`, ``bound_rounding``
    its `BOUND_ROUNDING`). The distance is `nearest_free_distance`'s over the polytopes
    ``distance_begin[r]..distance_end[r]`` of every range r. Fills ``rows`` and the pair
    arrays (as `certify_motion`) for the constraints' count, ``rows.shape[0]`` at least.
    """
    committed = ramp_committed(applied, pending, command, committed_down, committed_up)
    free = committed.shape[0]
    last = committed[free - 1]
    lo = max(0.0, last - down)
    hi = min(1.0, last + up)
    cumulative = np.cumsum(committed) * period
    max_steps = free + int(np.ceil(1.0 / down)) + 2
    upper = min(1.0, max(min(max(command, 0.0), 1.0), lo) + rise)
    c_begin, c_end, c_start, c_stop, c_rest = step_constraints(
        times, now, period, keep_out, slice_begin, slice_end, static_begin, static_end,
        max_steps)
    count = c_begin.shape[0]
    bounds = np.empty(count)
    certify_motion(ends, clearance, samples, first, window, pad, spacing, offset, vertices,
                   starts, sizes, low, high, c_begin, c_end, c_start, c_stop, c_rest,
                   committed, cumulative, period, down, min(max(upper, lo), hi), bounds,
                   pair_segment, pair_polytope, exact, planes, memory, recalled)
    command_bounds(bounds, lo, hi, bound_rounding, rows)
    nearest = np.inf
    for r in range(distance_begin.shape[0]):
        nearest = min(nearest, nearest_free_distance(
            ends, clearance, vertices, starts, sizes, low, high, distance_begin[r],
            distance_end[r], exact))
    return rows[:count], upper, nearest
