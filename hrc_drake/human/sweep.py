"""Compiled kernels of the occupancy sweep (paper Sec. IV-C): rotations, supports, vertices.

The prediction runs for every body at the sensor rate, and its steps are many
small array operations: in numpy, call overhead and temporaries cost more than
the arithmetic. These loops are compiled by numba (no Python runs inside them)
and do the arithmetic of :mod:`hrc_drake.human.geometry` without temporaries.
Every step is conservative in the same way: a swept point set is replaced by
points whose hull contains it, never by fewer.

Point sets live in fixed buffers ``points`` (L, capacity, 3) with their sizes
in ``counts`` (L,), so a whole batch of limbs is one call.
"""

import numpy as np
from numba import njit

#: Relative outward rounding of supports before vertices are solved from them (the
#: solve's rounding must never cut the set).
SUPPORT_ROUNDING = 1e-11


@njit(cache=True)
def _rounding(support: np.ndarray) -> float:
    largest = 0.0
    for value in support:
        largest = max(largest, abs(value))
    return SUPPORT_ROUNDING * (largest + 1.0)


@njit(cache=True)
def enclosing_vertex_set(support, triangles, inverses, out) -> None:
    """The meeting point of each triangle's three planes ``n . x = h(n)`` into ``out`` (t, 3).

    ``inverses`` (t, 3, 3) invert each triangle's three normals (as rows). The
    hull of these points contains EVERY set whose supports along the normals
    are at most ``support``, whatever its shape: a direction d in a triangle's
    cone is ``d = sum(l_i n_i)`` with ``l_i >= 0``, so by sublinearity of the
    support function ``h_S(d) <= sum(l_i h(n_i)) = d . v_t``, and the cones
    cover every direction. Supports are rounded outward first
    (``SUPPORT_ROUNDING``) so the solve's rounding never cuts the set.
    """
    pad = _rounding(support)
    for t in range(triangles.shape[0]):
        h0 = support[triangles[t, 0]] + pad
        h1 = support[triangles[t, 1]] + pad
        h2 = support[triangles[t, 2]] + pad
        for c in range(3):
            out[t, c] = inverses[t, c, 0] * h0 + inverses[t, c, 1] * h1 + inverses[t, c, 2] * h2


@njit(cache=True)
def axis_columns(directions, axis):
    """Per direction (4, k): its component along ``axis``, its two across it, and their length."""
    i, j = (axis + 1) % 3, (axis + 2) % 3
    columns = np.empty((4, directions.shape[0]))
    for k in range(directions.shape[0]):
        columns[0, k] = directions[k, axis]
        columns[1, k] = directions[k, i]
        columns[2, k] = directions[k, j]
        columns[3, k] = np.sqrt(directions[k, i] ** 2 + directions[k, j] ** 2)
    return columns


@njit(cache=True)
def exact_swept_support(points, count, axis, lower, upper, columns, out) -> None:
    """Exact supports ``out`` (k,) of ``points[:count]`` rotated about ``axis`` over [lower, upper].

    No arc is approximated (a range of 2 pi or more is a full turn): with the
    set first turned to the middle of its range, a point ``p`` contributes
    ``d_a p_a + max over |t| <= w of (A cos t + B sin t)``, with ``A`` and ``B``
    the in-plane products of ``p`` and ``d`` and ``w`` the half-width. That
    maximum is ``R = hypot(A, B)`` when the bearing of ``(A, B)`` lies within
    ``w`` (``A >= R cos w``), else ``A cos w + |B| sin w``. ``columns`` are the
    directions' :func:`axis_columns`.
    """
    i, j = (axis + 1) % 3, (axis + 2) % 3
    middle = 0.5 * (lower + upper)
    half = min(0.5 * (upper - lower), np.pi)
    c, s = np.cos(middle), np.sin(middle)
    cw, sw = np.cos(half), np.sin(half)
    along_d, across_i, across_j, in_plane = columns[0], columns[1], columns[2], columns[3]
    out[:] = -np.inf
    for p in range(count):
        along = points[p, axis]
        pi = c * points[p, i] - s * points[p, j]
        pj = s * points[p, i] + c * points[p, j]
        radial = np.sqrt(pi * pi + pj * pj)
        for k in range(out.shape[0]):  # contiguous, branch-free: the compiler vectorises it
            cosine = pi * across_i[k] + pj * across_j[k]
            peak = radial * in_plane[k]
            edge = cosine * cw + abs(pi * across_j[k] - pj * across_i[k]) * sw
            arc = peak if cosine >= peak * cw else edge
            out[k] = max(out[k], along * along_d[k] + arc)


@njit(cache=True)
def _sampled_sweep(points, count, axis, lower, width, sub_arcs, out) -> int:
    """Arc samples: each point at the two ends and the ``sub_arcs`` tangent intersections.

    See :func:`geometry.arc_samples`. Writes ``count * (sub_arcs + 2)`` points
    to ``out`` (``count``, turned by ``lower``, for ``sub_arcs = 0``: no range)
    and returns that number.
    """
    i, j = (axis + 1) % 3, (axis + 2) % 3
    delta = width / max(sub_arcs, 1)
    outer = 1.0 / np.cos(0.5 * delta)
    written = 0
    for sample in range(sub_arcs + 2 if sub_arcs > 0 else 1):
        if sample == 0:
            angle, scale = lower, 1.0
        elif sample == sub_arcs + 1:
            angle, scale = lower + width, 1.0
        else:
            angle, scale = lower + delta * (sample - 0.5), outer
        c, s = scale * np.cos(angle), scale * np.sin(angle)
        for p in range(count):
            out[written, axis] = points[p, axis]
            out[written, i] = c * points[p, i] - s * points[p, j]
            out[written, j] = s * points[p, i] + c * points[p, j]
            written += 1
    return written


@njit(cache=True)
def sweep_chain(points, counts, active, axes, dofs, signs, angle_offsets, offsets, intervals,
                max_arc, sample_up_to, directions, triangles, inverses) -> None:
    """Sweep L limbs (in place) through their joints, level by level, from the limb outwards.

    At level v every limb with ``active[v, l]`` turns about coordinate ``axes[v]``
    over ``signs[v, l] * intervals[dofs[v, l]] + angle_offsets[v, l]``, then
    moves by ``offsets[v, l]`` into the parent frame. A set whose arc samples
    stay within ``sample_up_to`` points is swept by them (each arc inside its
    circumscribed polygon, sub-arcs of at most ``max_arc``); a larger one is
    replaced by the enclosing vertices of its exact swept supports on the
    direction mesh (``directions``, ``triangles``, ``inverses``). A set on the
    axis, or a range of zero width, does not move.
    """
    limbs, levels = points.shape[0], active.shape[0]
    scratch = np.empty((points.shape[1], 3))
    support = np.empty(directions.shape[0])
    for v in range(levels):
        axis = axes[v]
        i, j = (axis + 1) % 3, (axis + 2) % 3
        columns = axis_columns(directions, axis)
        for limb in range(limbs):
            if not active[v, limb]:
                continue
            a = signs[v, limb] * intervals[dofs[v, limb], 0] + angle_offsets[v, limb]
            b = signs[v, limb] * intervals[dofs[v, limb], 1] + angle_offsets[v, limb]
            lower, upper = min(a, b), max(a, b)
            width = min(upper - lower, 2.0 * np.pi)
            count = counts[limb]
            off_axis = 0.0
            for p in range(count):
                off_axis = max(off_axis, abs(points[limb, p, i]), abs(points[limb, p, j]))
            if width <= 0.0 and off_axis > 1e-12:  # a joint that cannot move: its angle
                count = _sampled_sweep(points[limb], count, axis, lower, 0.0, 0, scratch)
                points[limb, :count] = scratch[:count]
            elif width > 0.0 and off_axis > 1e-12:
                sub_arcs = max(1, int(np.ceil(width / max_arc - 1e-12)))
                if count * (sub_arcs + 2) <= sample_up_to:
                    count = _sampled_sweep(points[limb], count, axis, lower, width, sub_arcs,
                                           scratch)
                    points[limb, :count] = scratch[:count]
                else:
                    exact_swept_support(points[limb], count, axis, lower, upper, columns,
                                        support)
                    enclosing_vertex_set(support, triangles, inverses, points[limb])
                    count = triangles.shape[0]
                counts[limb] = count
            for p in range(count):
                for c in range(3):
                    points[limb, p, c] += offsets[v, limb, c]


@njit(cache=True)
def enclosing_excess(vertices, support, directions, neighbours, out) -> None:
    """How far ``out`` (L,) the enclosing vertices (L, t, 3) lie outside their neighbours' planes.

    0 when the fixed-normal polytope has the mesh's combinatorics near every
    vertex; a large value marks a kink of the support function inside a
    triangle's cone, where the enclosing vertex overshoots the set. Local
    (each vertex against the planes of the three triangles beside its own):
    a cheap test of tightness, not of safety, which the enclosing vertices
    have anyway. ``neighbours`` (t, 3) index those planes.
    """
    for limb in range(vertices.shape[0]):
        worst = -np.inf
        for t in range(neighbours.shape[0]):
            for w in range(neighbours.shape[1]):
                k = neighbours[t, w]
                height = (vertices[limb, t, 0] * directions[k, 0]
                          + vertices[limb, t, 1] * directions[k, 1]
                          + vertices[limb, t, 2] * directions[k, 2])
                worst = max(worst, height - support[limb, k])
        out[limb] = worst


@njit(cache=True)
def ring_enclosing_vertices(support, directions, triangles, out) -> float:
    """:func:`enclosing_vertex_set` for L sets on a ring grid whose normals change per call.

    Each triangle's planes are solved by Cramer's rule, ``x = (h_a (b x c) + h_b (c x a)
    + h_c (a x b)) / (a . (b x c))``. Returns the smallest determinant (a folded or
    flat triangle has one near 0 or below, and its vertices are not to be used).
    """
    pads = np.empty(support.shape[0])
    for limb in range(support.shape[0]):
        pads[limb] = _rounding(support[limb])
    smallest = np.inf
    bc, ca, ab = np.empty(3), np.empty(3), np.empty(3)
    for t in range(triangles.shape[0]):
        a, b, c = triangles[t, 0], triangles[t, 1], triangles[t, 2]
        ax, ay, az = directions[a, 0], directions[a, 1], directions[a, 2]
        bx, by, bz = directions[b, 0], directions[b, 1], directions[b, 2]
        cx, cy, cz = directions[c, 0], directions[c, 1], directions[c, 2]
        bc[0], bc[1], bc[2] = by * cz - bz * cy, bz * cx - bx * cz, bx * cy - by * cx
        ca[0], ca[1], ca[2] = cy * az - cz * ay, cz * ax - cx * az, cx * ay - cy * ax
        ab[0], ab[1], ab[2] = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
        determinant = ax * bc[0] + ay * bc[1] + az * bc[2]
        smallest = min(smallest, determinant)
        for limb in range(support.shape[0]):
            ha = support[limb, a] + pads[limb]
            hb = support[limb, b] + pads[limb]
            hc = support[limb, c] + pads[limb]
            for k in range(3):
                out[limb, t, k] = (ha * bc[k] + hb * ca[k] + hc * ab[k]) / determinant
    return smallest


@njit(cache=True)
def azimuth_grid(turn: float, sector: float, count: int) -> np.ndarray:
    """``count`` (or more) sorted azimuths in [0, 2 pi) holding every kink of the swept support.

    In the heading frame the body's box edges run along x, y and z, so the swept
    set's straight edges at the ends of the turn have normals at ``+/- turn + k pi / 2``,
    and the base sector's straight edges at ``+/- (sector + pi / 2)``. Those azimuths
    are in the grid, the others spread over the gaps between them in proportion, so no
    kink of the support lies inside a mesh triangle's cone (where the enclosing vertex
    would overshoot by up to an edge's length). Any grid is conservative; this one is tight.
    """
    two_pi = 2.0 * np.pi
    raw = np.empty(14)
    size = 0
    for quarter in range(4):
        base = 0.5 * np.pi * quarter
        raw[size] = base
        size += 1
        if turn < np.pi:
            raw[size], raw[size + 1] = base + turn, base - turn
            size += 2
    if sector < np.pi:
        raw[size], raw[size + 1] = 0.5 * np.pi + sector, 0.5 * np.pi - sector
        size += 2
    values = np.sort(np.round(np.mod(raw[:size], two_pi), 12))
    breaks = np.empty(size)
    kept = 0
    for index in range(size):
        following = values[index + 1] if index + 1 < size else values[0] + two_pi
        if following - values[index] > 1e-6:
            breaks[kept] = values[index]
            kept += 1
    breaks = breaks[:kept]
    total = max(count, kept)
    gaps = np.empty(kept)
    for index in range(kept):
        following = breaks[index + 1] if index + 1 < kept else breaks[0] + two_pi
        gaps[index] = following - breaks[index]
    share = gaps / two_pi * (total - kept)
    steps = 1 + np.floor(share).astype(np.int64)
    order = np.argsort(-(share - np.floor(share)), kind="mergesort")
    for index in range(total - steps.sum()):
        steps[order[index]] += 1
    grid = np.empty(total)
    written = 0
    for index in range(kept):
        for step in range(steps[index]):
            grid[written] = breaks[index] + gaps[index] * step / steps[index]
            written += 1
    return grid


@njit(cache=True)
def _ring_directions(azimuths, elevations, out) -> None:
    """:func:`geometry.ring_directions` into ``out`` (2 + e * a, 3)."""
    out[0, 0], out[0, 1], out[0, 2] = 0.0, 0.0, -1.0
    out[1, 0], out[1, 1], out[1, 2] = 0.0, 0.0, 1.0
    size = azimuths.shape[0]
    for r in range(elevations.shape[0]):
        c, s = np.cos(elevations[r]), np.sin(elevations[r])
        for q in range(size):
            row = 2 + r * size + q
            out[row, 0] = c * np.cos(azimuths[q])
            out[row, 1] = c * np.sin(azimuths[q])
            out[row, 2] = s


@njit(cache=True)
def _sector_support(azimuth, radius, sector) -> float:
    """Support of the sector {r u(phi): r <= radius, |phi| <= sector} along u(azimuth)."""
    if sector >= np.pi:
        return radius
    off = abs(np.mod(azimuth + np.pi, 2.0 * np.pi) - np.pi) - sector
    if off <= 0.0:
        return radius
    return radius * max(np.cos(min(off, np.pi)), 0.0)


@njit(cache=True)
def _turn_windows(azimuths, turn):
    """Per azimuth, the grid indices (into the grid three times round) spanning +/- ``turn``."""
    size = azimuths.shape[0]
    extended = np.empty(3 * size)
    for copy in range(3):
        extended[copy * size : (copy + 1) * size] = azimuths + (copy - 1) * 2.0 * np.pi
    first = np.searchsorted(extended, azimuths - turn + 1e-12, side="right") - 1
    last = np.searchsorted(extended, azimuths + turn - 1e-12, side="left")
    return first, last


@njit(cache=True)
def ring_prediction(points, counts, radii, azimuths, elevations, turn, walk_radius, sector,
                    triangles, neighbours, directions, support, vertices, excess) -> float:
    """Turn L sets about z over [-turn, turn], walk them, and bound them on a ring grid.

    Set ``l`` is the hull of ``points[l, :counts[l]]`` plus a ball of ``radii[l]``.
    Fills ``directions`` (the ring grid, :func:`geometry.ring_directions`),
    ``support`` (L, k), the enclosing ``vertices`` (L, t, 3) of ``triangles`` and
    their ``excess`` (L,) over the neighbouring planes; returns the smallest
    triangle determinant (near 0 or below: a folded grid, not to be used).

    Supports are taken about each set's middle height. The turn maximises each
    ring's supports over the grid azimuths within ``turn`` (a sliding window), and a
    direction between two grid azimuths, a gap g apart, is bounded by
    sublinearity: at most ``1 / cos(g / 2)`` times the larger neighbour's support
    plus the vertical remainder. The walk adds ``cos(elevation)`` times the exact
    support of the base's sector (radius ``walk_radius``, half-angle ``sector``).
    """
    size, rings = azimuths.shape[0], elevations.shape[0]
    _ring_directions(azimuths, elevations, directions)
    widest = 2.0 * np.pi - azimuths[-1] + azimuths[0]
    for q in range(size - 1):
        widest = max(widest, azimuths[q + 1] - azimuths[q])
    slack = 1.0 / np.cos(0.5 * widest) - 1.0
    first, last = _turn_windows(azimuths, min(max(turn, 0.0), np.pi))
    walk = np.empty(size)
    for q in range(size):
        walk[q] = _sector_support(azimuths[q], walk_radius, sector)
    own = np.empty(directions.shape[0])
    dx = directions[:, 0].copy()
    dy = directions[:, 1].copy()
    dz = directions[:, 2].copy()
    ring = np.empty(3 * size)
    queue = np.empty(3 * size, dtype=np.int64)
    for limb in range(points.shape[0]):
        low, high = np.inf, -np.inf
        for p in range(counts[limb]):
            low = min(low, points[limb, p, 2])
            high = max(high, points[limb, p, 2])
        centre = 0.5 * (low + high)
        own[:] = -np.inf
        for p in range(counts[limb]):
            x, y, z = points[limb, p, 0], points[limb, p, 1], points[limb, p, 2] - centre
            for k in range(own.shape[0]):  # contiguous: the compiler vectorises it
                own[k] = max(own[k], dx[k] * x + dy[k] * y + dz[k] * z)
        own += radii[limb]
        support[limb, 0] = own[0] - centre
        support[limb, 1] = own[1] + centre
        for r in range(rings):
            base = 2 + r * size
            pole = own[1] if elevations[r] > 0.0 else own[0]
            vertical = max(abs(np.sin(elevations[r])) * pole, 0.0)
            for copy in range(3):
                ring[copy * size : (copy + 1) * size] = own[base : base + size]
            whole = ring[:size].max()
            head, tail, cursor = 0, 0, 0  # a deque of indices with decreasing values
            for q in range(size):
                if turn <= 0.0:
                    swept = own[base + q]
                elif turn >= np.pi:
                    swept = whole
                else:
                    while cursor <= last[q]:
                        while tail > head and ring[queue[tail - 1]] <= ring[cursor]:
                            tail -= 1
                        queue[tail] = cursor
                        tail += 1
                        cursor += 1
                    while queue[head] < first[q]:
                        head += 1
                    swept = ring[queue[head]]
                if turn > 0.0:
                    swept += slack * (max(swept, 0.0) + vertical)
                support[limb, base + q] = (swept + np.cos(elevations[r]) * walk[q]
                                           + centre * directions[base + q, 2])
    smallest = ring_enclosing_vertices(support, directions, triangles, vertices)
    enclosing_excess(vertices, support, directions, neighbours, excess)
    return smallest
