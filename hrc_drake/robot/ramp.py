"""The braking model's ramp arithmetic, compiled (`hrc_drake.robot.braking.StopProfile`).

Kept in a file of its own, and changed rarely: the certificate's kernel
(`hrc_drake.safety.separation`) is compiled with these functions built in, and numba's
cache only notices changes to that kernel's own file (its ``KERNEL_SOURCES`` records
this one's hash; a test checks it).
"""

import numpy as np
from numba import njit

#: Relative tolerance on ramp arithmetic: the controller ramps by repeated subtraction,
#: these functions by multiplication; a period that may still move counts as moving (the
#: committed overrides are the controller's own arithmetic and need none).
RAMP_ROUNDING = 1e-9


@njit(cache=True)
def ramp_committed(applied, pending, command, down, up):
    """`committed_overrides` with the ramp rates ``down`` and ``up`` per period."""
    n = pending.shape[0]
    out = np.empty(n + 2)
    out[0] = applied
    for i in range(n + 1):
        target = pending[i] if i < n else command
        target = min(max(target, 0.0), 1.0) if np.isfinite(target) else 0.0
        out[i + 1] = min(max(target, out[i] - down), out[i] + up)
    return out


@njit(cache=True)
def ramp_last_moving(committed, x, down):
    """The last period in which the robot moves when the free period's override is ``x``
    (`StopProfile`), or -1 if it never moves."""
    free = committed.shape[0]
    if x > RAMP_ROUNDING:
        return free - 1 + int(np.ceil(x / down * (1.0 + RAMP_ROUNDING)))
    for i in range(free - 1, -1, -1):
        if committed[i] > 0.0:  # the controller's own values: any positive one moves
            return i
    return -1


@njit(cache=True)
def ramp_progress(cumulative, end_step, x, down, period):
    """Progress over periods ``0..end_step``; ``cumulative`` = cumsum(committed) * period."""
    if end_step < 0:
        return 0.0
    free = cumulative.shape[0]
    fixed = cumulative[min(end_step, free - 1)]
    count = end_step - free + 1
    total = 0.0
    r = 0
    while r < count:
        value = x - r * down
        if value <= 0.0:
            break
        total += value
        r += 1
    return fixed + period * total


@njit(cache=True)
def ramp_largest_override(committed, cumulative, start_step, end_step, budget, down, period):
    """The largest free-period override ``x`` with the robot at rest from period
    ``start_step`` on, or advancing at most ``budget`` over periods ``0..end_step``;
    ``-inf`` if none, ``inf`` if every ``x`` is (see `StopProfile.largest_override`)."""
    free = committed.shape[0]
    best = -np.inf
    if ramp_last_moving(committed, 0.0, down) < start_step:
        room = start_step - free
        best = room * down * (1.0 - RAMP_ROUNDING) if room > 0 else 0.0
    if budget == np.inf:
        return np.inf
    fixed = cumulative[min(end_step, free - 1)] if end_step >= 0 else 0.0
    count = end_step - free + 1
    left = (budget - fixed) / period
    if not left >= 0.0:
        return best
    if count <= 0:
        return np.inf
    # G(x) = sum over r < count of max(0, x - r down): piecewise linear, knots at s down.
    s, knot = 0, 0.0
    while s * down <= 1.0 + down:
        m = min(s + 1, count)
        following = down * (m * (s + 1) - m * (m - 1) / 2.0)
        if following > left:
            return max(best, s * down + (left - knot) / min(s + 1, count))
        s, knot = s + 1, following
    return np.inf
