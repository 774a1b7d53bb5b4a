"""Compiled kernels of the occupancy sweep (paper Sec. IV-C): rotations, supports, vertices.

The prediction runs for every body and every time slice at the sensor rate, and
its steps are many small array operations: in numpy, call overhead and
temporaries cost more than the arithmetic. These loops are compiled by numba
(no Python runs inside them) and do the arithmetic of
:mod:`hrc_drake.human.geometry` without temporaries; :func:`predict_slices` is
one call per body for all its slices. Every step is conservative in the same
way: a swept point set is replaced by points whose hull contains it, a support
by a number no smaller than it, never the reverse.

Point sets live in fixed buffers ``points`` (L, capacity, 3) with their sizes
in ``counts`` (L,), so a whole batch of limbs is one call.
"""

import numpy as np
from numba import njit

from hrc_drake.human.limits import rotation_bounds, shoulder_reach

#: Relative outward rounding of supports before vertices are solved from them (the
#: solve's rounding must never cut the set).
SUPPORT_ROUNDING = 1e-11

#: The kernels' decorator. numpy's error model: no zero check (and raise) on every division
#: and modulo, about 5 % of an update, measured. Every division here has a guarded divisor; a
#: non-finite vertex would anyway fail safe (the certification refuses such polytopes).
compiled = njit(cache=True, error_model="numpy")


@compiled
def _rounding(support: np.ndarray) -> float:
    largest = 0.0
    for value in support:
        largest = max(largest, abs(value))
    return SUPPORT_ROUNDING * (largest + 1.0)


@compiled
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


@compiled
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


@compiled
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


@compiled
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


@compiled
def sub_arc_count(width, radius, max_arc, arc_tolerance) -> int:
    """Sub-arcs for a sweep of ``width`` (rad) at ``radius`` from the axis: each at most
    ``max_arc``, and short enough that its polygon overshoots the arc by at most
    ``arc_tolerance`` (m): ``radius (1 / cos(delta / 2) - 1)``."""
    widest = max_arc
    if radius > arc_tolerance:
        widest = min(widest, 2.0 * np.arccos(radius / (radius + arc_tolerance)))
    return max(1, int(np.ceil(width / widest - 1e-12)))


@compiled
def sweep_chain(points, counts, active, axes, dofs, signs, angle_offsets, offsets, intervals,
                levels, max_arc, arc_tolerance, sample_up_to, directions, triangles, inverses,
                across, edges, fit, warm, tris, adj, edg, alive, centres, reaches) -> None:
    """Sweep L limbs (in place) through their joints at levels 0 to ``levels - 1``, limb outwards.

    At level v every limb with ``active[v, l]`` turns about coordinate ``axes[v]``
    over ``signs[v, l] * intervals[dofs[v, l]] + angle_offsets[v, l]``, then
    moves by ``offsets[v, l]`` into the parent frame. A set whose arc samples
    stay within ``sample_up_to`` points is swept by them (each arc inside its
    circumscribed polygon, :func:`sub_arc_count` sub-arcs); a larger one is
    replaced by the vertices of a polytope around its exact swept supports on
    the direction mesh (``directions``, ``triangles``, ``inverses``): the
    enclosing vertices, fitted by flips (:func:`fitted_vertices`, with the mesh's
    ``across`` and ``edges``) if ``fit``. Each (limb, level)'s last fitted
    triangulation is kept (``tris``, ``adj``, ``edg`` (L, levels, t, 3), ``alive``
    (L, levels, t); ``warm`` (L, levels) says which hold one), so the next slice's
    fit there starts from it: slices grow smoothly, and few flips are left. A set on
    the axis, or a range of zero width, does not move.

    Each set also stays in a ball, ``centres`` (L, 3) and ``reaches`` (L,) on
    return (about the points; the caller adds a limb's radius): rotations keep a
    ball whose centre lies on their axis, so a ball about the joint centre (the
    shoulder's three joints share theirs) bounds how far the limb reaches however
    much the pruning loosened the points. Before a joint whose axis misses the
    centre, the ball is taken afresh about the joint, through the farthest point,
    or, if smaller, through the bound each joint leaves on the limb's distance from
    the next joint (:func:`swept_distance`: for the forearm, exact over the elbow's
    range, where the pruned points reach 1-3 cm farther).
    """
    limbs = points.shape[0]
    capacity = points.shape[1]
    scratch = np.empty((capacity, 3))
    support = np.empty(directions.shape[0])
    count_t = triangles.shape[0]
    fitted = np.empty((count_t, 3))
    rows = np.empty(count_t, dtype=np.int64)
    distances = np.empty(limbs)  # how far each set reaches from its frame's origin, at most
    for limb in range(limbs):
        centres[limb, :] = 0.0
        reaches[limb] = _farthest(points[limb], counts[limb])
        distances[limb] = reaches[limb]
    for v in range(levels):
        axis = axes[v]
        i, j = (axis + 1) % 3, (axis + 2) % 3
        columns = axis_columns(directions, axis)
        for limb in range(limbs):
            if not active[v, limb]:
                continue
            if abs(centres[limb, i]) + abs(centres[limb, j]) > 0.0:
                centres[limb, :] = 0.0
                reaches[limb] = min(_farthest(points[limb], counts[limb]), distances[limb])
            a = signs[v, limb] * intervals[dofs[v, limb], 0] + angle_offsets[v, limb]
            b = signs[v, limb] * intervals[dofs[v, limb], 1] + angle_offsets[v, limb]
            lower, upper = min(a, b), max(a, b)
            width = min(upper - lower, 2.0 * np.pi)
            count = counts[limb]
            # This joint turns about the frame's origin (distances kept), then moves it by
            # the offset: the triangle inequality, or, where a joint follows that may take
            # its ball from here, the turns of these points exactly.
            offset = offsets[v, limb]
            shift = np.sqrt(offset[0] ** 2 + offset[1] ** 2 + offset[2] ** 2)
            if shift > 0.0:
                distances[limb] += shift
                if v + 1 < levels:
                    distances[limb] = min(distances[limb], swept_distance(
                        points[limb], count, axis, lower, upper, offset))
            off_axis = 0.0
            for p in range(count):
                off_axis = max(off_axis, points[limb, p, i] ** 2 + points[limb, p, j] ** 2)
            off_axis = np.sqrt(off_axis)
            if width <= 0.0 and off_axis > 1e-12:  # a joint that cannot move: its angle
                count = _sampled_sweep(points[limb], count, axis, lower, 0.0, 0, scratch)
                points[limb, :count] = scratch[:count]
            elif width > 0.0 and off_axis > 1e-12:
                sub_arcs = sub_arc_count(width, off_axis, max_arc, arc_tolerance)
                # Past the swept arcs' ends the prism's octagons reach at most this far:
                # cheap where the set hugs the axis and the turn is wide.
                overshoot = off_axis * (1.0 / np.cos(np.pi / 8.0)
                                        - np.cos(max(0.0, np.pi - 0.5 * width)))
                if (count * (sub_arcs + 2) > 16 and overshoot <= 5.0 * arc_tolerance
                        and _prism(points[limb], count, axis, scratch)):
                    count = 16
                    points[limb, :count] = scratch[:count]
                elif count * (sub_arcs + 2) <= min(sample_up_to, capacity):
                    count = _sampled_sweep(points[limb], count, axis, lower, width, sub_arcs,
                                           scratch)
                    points[limb, :count] = scratch[:count]
                else:
                    exact_swept_support(points[limb], count, axis, lower, upper, columns,
                                        support)
                    if fit:
                        if not warm[limb, v]:
                            tris[limb, v] = triangles
                            adj[limb, v] = across
                            edg[limb, v] = edges
                            alive[limb, v] = True
                            warm[limb, v] = True
                        fitted_vertices(directions, support, tris[limb, v], adj[limb, v],
                                        edg[limb, v], alive[limb, v], fitted)
                        count = distinct_vertices(tris[limb, v], adj[limb, v], alive[limb, v],
                                                  fitted, points[limb], rows)
                    else:
                        enclosing_vertex_set(support, triangles, inverses, points[limb])
                        count = count_t
                counts[limb] = count
            for p in range(count):
                for c in range(3):
                    points[limb, p, c] += offsets[v, limb, c]
            for c in range(3):
                centres[limb, c] += offsets[v, limb, c]


@compiled
def swept_distance(points, count, axis, lower, upper, offset) -> float:
    """The largest ``|offset + R x|`` for x in the hull of ``points[:count]`` and R the turns
    about ``axis`` over [lower, upper]: how far a joint's swept set reaches from the origin
    of its parent frame.

    ``|e + R x|^2 = |e|^2 + |x|^2 + 2 e.R x`` (R keeps lengths), convex in x, so a
    point's largest is at a vertex, and ``max over R of e.R x`` is ``|e|`` times the
    exact swept support of the point along ``e / |e|`` (:func:`exact_swept_support`).
    """
    length = np.sqrt(offset[0] ** 2 + offset[1] ** 2 + offset[2] ** 2)
    if length == 0.0:
        return _farthest(points, count)
    unit = np.empty((1, 3))
    unit[0, :] = offset / length
    columns = axis_columns(unit, axis)
    along = np.empty(1)
    largest = 0.0
    for p in range(count):
        exact_swept_support(points[p : p + 1], 1, axis, lower, upper, columns, along)
        square = (points[p, 0] ** 2 + points[p, 1] ** 2 + points[p, 2] ** 2
                  + length * length + 2.0 * length * along[0])
        largest = max(largest, square)
    return np.sqrt(largest)


@compiled
def _prism(points, count, axis, out) -> bool:
    """A set at two heights along ``axis`` turned by any angle: the octagonal prism round it.

    The circle of each height's farthest point lies in the regular octagon of
    circumradius ``r / cos(pi / 8)``, so the 16 corners hold every turn of the set
    (for a limb turned about its own long axis, a box's end faces, cheaper than
    the samples of a wide turn and 8 % of its radius looser). Writes them to
    ``out``; returns False (nothing written) unless the points lie at no more
    than two heights.
    """
    i, j = (axis + 1) % 3, (axis + 2) % 3
    low, high = np.inf, -np.inf
    for p in range(count):
        low = min(low, points[p, axis])
        high = max(high, points[p, axis])
    radius_low, radius_high = 0.0, 0.0
    for p in range(count):
        radius = np.sqrt(points[p, i] ** 2 + points[p, j] ** 2)
        if points[p, axis] == low:
            radius_low = max(radius_low, radius)
        elif points[p, axis] == high:
            radius_high = max(radius_high, radius)
        else:
            return False
    scale = 1.0 / np.cos(np.pi / 8.0)
    for k in range(8):
        c, s = np.cos(0.25 * np.pi * k), np.sin(0.25 * np.pi * k)
        for row, height, radius in ((k, low, radius_low), (8 + k, high, radius_high)):
            out[row, axis] = height
            out[row, i] = scale * radius * c
            out[row, j] = scale * radius * s
    return True


@compiled
def _farthest(points, count) -> float:
    """The largest distance of ``points[:count]`` from the origin."""
    largest = 0.0
    for p in range(count):
        largest = max(largest, points[p, 0] ** 2 + points[p, 1] ** 2 + points[p, 2] ** 2)
    return np.sqrt(largest)


@compiled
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


@compiled
def _sector_support(azimuth, radius, sector) -> float:
    """Support of the sector {r u(phi): r <= radius, |phi| <= sector} along u(azimuth)."""
    if sector >= np.pi:
        return radius
    off = abs(np.mod(azimuth + np.pi, 2.0 * np.pi) - np.pi) - sector
    if off <= 0.0:
        return radius
    return radius * max(np.cos(min(off, np.pi)), 0.0)


@compiled
def _wrapped_distance(angle) -> float:
    """|angle| folded into [0, pi] (the angle between two bearings)."""
    return abs(np.mod(angle + np.pi, 2.0 * np.pi) - np.pi)


@compiled
def _clipped_cosine_integral(x) -> float:
    """Antiderivative of ``max(0, cos(max(x, 0)))`` (1 for x <= 0, 0 past pi / 2)."""
    if x <= 0.0:
        return x
    if x >= 0.5 * np.pi:
        return 1.0
    return np.sin(x)


@compiled
def _distance_integral(c1, c2, half) -> float:
    """Integral over c from c1 to c2 of ``max(0, cos(max(|wrap(c)| - half, 0)))`` (c1 <= c2).

    ``|wrap(c)|`` is a triangle wave (slope +1 on [2m pi, (2m + 1) pi], -1 on the
    rest), so each of its linear pieces integrates exactly.
    """
    total = 0.0
    a = c1
    while a < c2:
        m = np.floor(a / np.pi)
        b = min(c2, (m + 1.0) * np.pi)
        if int(m) % 2 == 0:  # rising: |wrap(c)| = c - m pi
            total += (_clipped_cosine_integral(b - m * np.pi - half)
                      - _clipped_cosine_integral(a - m * np.pi - half))
        else:  # falling: |wrap(c)| = (m + 1) pi - c
            total += (_clipped_cosine_integral((m + 1.0) * np.pi - a - half)
                      - _clipped_cosine_integral((m + 1.0) * np.pi - b - half))
        a = b
    return total


@compiled
def walk_support(psi_low, psi_high, azimuth, turn, radius) -> float:
    """Largest walk along ``u(azimuth)`` of a unicycle ending at a heading in [psi_low, psi_high].

    The unicycle (heading frame: it starts at heading 0) turns at most
    ``omega_max`` and walks at ``0 <= v <= v_max`` for a time T, with ``turn =
    omega_max T`` and ``radius = v_max T``. In turned angle ``s = omega_max t``
    its heading lies in ``[-s, s]`` (from the start) and within ``turn - s`` of the
    final heading, so in the window ``[max(-s, psi_low - (turn - s)), min(s,
    psi_high + turn - s)]``; the walk along u is at most ``(radius / turn) *
    integral over s of max(0, cos(distance from azimuth to the window))``. That
    bound is reached (the heading nearest the azimuth in each window is itself a
    trajectory that turns no faster than omega_max), so it is the exact support of
    the positions reachable with such a final heading, and at most the sector's
    (:func:`_sector_support`) with half-angle ``min(turn, pi)``.

    The window's ends are linear in s with one kink each: three pieces, on each the
    distance is linear in s or in the window's centre, integrated exactly.
    """
    if radius <= 0.0:
        return 0.0
    if turn <= 1e-12:
        return radius * max(np.cos(azimuth), 0.0)
    kink_low = min(max(0.5 * (turn - psi_low), 0.0), turn)
    kink_high = min(max(0.5 * (turn + psi_high), 0.0), turn)
    first, second = min(kink_low, kink_high), max(kink_low, kink_high)
    # Up to the first kink the window is [-s, s]: the distance falls at slope 1.
    start = _wrapped_distance(azimuth)
    total = _clipped_cosine_integral(start) - _clipped_cosine_integral(start - first)
    # After the second the window is [psi_low - (turn - s), psi_high + (turn - s)].
    centre = _wrapped_distance(0.5 * (psi_low + psi_high) - azimuth)
    end_half = 0.5 * (psi_high - psi_low)
    total += (_clipped_cosine_integral(centre - end_half)
              - _clipped_cosine_integral(centre - end_half - (turn - second)))
    # In between, both ends move the same way: the window slides with a fixed width.
    if second > first:
        if kink_low < kink_high:  # [psi_low - (turn - s), s]: sliding towards +
            half = 0.5 * (turn - psi_low)
            c1 = 0.5 * (psi_low - turn) + first - azimuth
        else:  # [-s, psi_high + (turn - s)]: sliding towards -, mirrored
            half = 0.5 * (turn + psi_high)
            c1 = azimuth - 0.5 * (psi_high + turn) + first
        total += _distance_integral(c1, c1 + (second - first), half)
    return radius / turn * total * (1.0 + 1e-12)


@compiled
def _turn_windows(azimuths, turn):
    """Per azimuth, the grid indices (into the grid three times round) spanning +/- ``turn``."""
    size = azimuths.shape[0]
    extended = np.empty(3 * size)
    for copy in range(3):
        extended[copy * size : (copy + 1) * size] = azimuths + (copy - 1) * 2.0 * np.pi
    first = np.searchsorted(extended, azimuths - turn + 1e-12, side="right") - 1
    last = np.searchsorted(extended, azimuths + turn - 1e-12, side="left")
    return first, last


@compiled
def own_supports(points, counts, radii, directions, swept, axis, lower, upper, offsets, balls,
                 reaches, own, centres, verticals) -> None:
    """Supports ``own`` (L, k) of each set about its middle height, after its last body joint.

    Set ``l`` is the hull of ``points[l, :counts[l]]`` plus a ball of ``radii[l]``;
    where ``swept[l]``, it first turns about ``axis`` over ``[lower[l], upper[l]]``
    (exact supports, :func:`exact_swept_support`) and moves by ``offsets[l]`` (the
    torso joint, swept here rather than by samples). Each support is also capped by
    the ball of centre ``balls[l]`` and radius ``reaches[l]`` plus the limb's radius,
    swept the same way (:func:`sweep_chain`'s reach): both bound the set, so
    their smaller support does. ``centres`` (L,) get the middle heights;
    ``verticals`` (L,) the supports along the poles about them (equal up and down),
    which :func:`turn_and_walk` needs between grid azimuths.
    """
    dx = directions[:, 0].copy()
    dy = directions[:, 1].copy()
    dz = directions[:, 2].copy()
    columns = axis_columns(directions, axis)
    cap = np.empty(directions.shape[0])
    for limb in range(points.shape[0]):
        row = own[limb]
        if swept[limb]:
            exact_swept_support(points[limb], counts[limb], axis, lower[limb], upper[limb],
                                columns, row)
            ox, oy, oz = offsets[limb, 0], offsets[limb, 1], offsets[limb, 2]
            for k in range(row.shape[0]):
                row[k] += dx[k] * ox + dy[k] * oy + dz[k] * oz
        else:
            row[:] = -np.inf
            for p in range(counts[limb]):
                x, y, z = points[limb, p, 0], points[limb, p, 1], points[limb, p, 2]
                for k in range(row.shape[0]):  # contiguous: the compiler vectorises it
                    row[k] = max(row[k], dx[k] * x + dy[k] * y + dz[k] * z)
        shift = offsets[limb] if swept[limb] else np.zeros(3)
        if swept[limb]:
            exact_swept_support(balls[limb : limb + 1], 1, axis, lower[limb], upper[limb],
                                columns, cap)
        else:
            for k in range(row.shape[0]):
                cap[k] = dx[k] * balls[limb, 0] + dy[k] * balls[limb, 1] + dz[k] * balls[limb, 2]
        for k in range(row.shape[0]):
            reach = cap[k] + dx[k] * shift[0] + dy[k] * shift[1] + dz[k] * shift[2]
            row[k] = min(row[k], reach + reaches[limb])
        row += radii[limb]
        centre = 0.5 * (row[1] - row[0])  # directions 0 and 1 are -z and +z
        centres[limb] = centre
        for k in range(row.shape[0]):
            row[k] -= dz[k] * centre
        verticals[limb] = max(row[0], row[1])


@compiled
def turn_and_walk(own, centres, verticals, azimuths, elevations, turn, walk_radius, sector,
                  coupled, turn_cell, walk_caps, support) -> None:
    """Supports (L, k) of the sets ``own`` describes, turned about z and walked.

    ``own`` are the supports on the ring grid about the heights ``centres`` (from
    :func:`own_supports`). The heading turns over ``[-turn, turn]`` and the base
    walks ``walk_radius``. A direction between two grid azimuths, a gap g apart,
    is bounded by sublinearity: at most ``1 / cos(g / 2)`` times the larger
    neighbour's support plus the vertical remainder.

    ``coupled`` (the unicycle): per output direction, the turn is split into the
    cells between grid azimuths; each cell adds the walk that its final headings
    allow (:func:`walk_support`), so a body turned far round is not also walked
    the whole radius the other way. Otherwise the turn is a sliding window maximum
    along each ring and the walk adds the support of the sector of half-angle
    ``sector`` (pi: a disk), whatever the heading.

    ``walk_caps`` (one per azimuth; inf: none) bound the walk along each grid
    azimuth from another model (:func:`motion_walk_caps`): the walk added is the
    smaller of the two. Each is an upper bound on the displacement's support, so
    the smaller is too, and the enclosing vertices need only upper bounds at the
    grid normals (the min is not itself a support function, nor needs to be).
    """
    size, rings, limbs = azimuths.shape[0], elevations.shape[0], own.shape[0]
    for limb in range(limbs):
        support[limb, 0] = own[limb, 0] - centres[limb]
        support[limb, 1] = own[limb, 1] + centres[limb]
    gaps = np.empty(size)
    for q in range(size):
        following = azimuths[q + 1] if q + 1 < size else azimuths[0] + 2.0 * np.pi
        gaps[q] = following - azimuths[q]
    slacks = 1.0 / np.cos(0.5 * gaps) - 1.0
    # Per limb, ring and gap: the bound on every direction of the gap.
    bound = np.empty((limbs, rings, size))
    for limb in range(limbs):
        for r in range(rings):
            base = 2 + r * size
            vertical = abs(np.sin(elevations[r])) * verticals[limb]
            for q in range(size):
                larger = max(own[limb, base + q], own[limb, base + (q + 1) % size])
                bound[limb, r, q] = larger + slacks[q] * (max(larger, 0.0) + vertical)
    if coupled and turn > 0.0:
        _coupled_rings(own, centres, azimuths, elevations, gaps, bound, turn, walk_radius,
                       turn_cell, walk_caps, support)
        return
    first, last = _turn_windows(azimuths, min(max(turn, 0.0), np.pi))
    widest = gaps.max()
    slack = 1.0 / np.cos(0.5 * widest) - 1.0
    walk = np.empty(size)
    for q in range(size):
        walk[q] = min(_sector_support(azimuths[q], walk_radius, sector), walk_caps[q])
    ring = np.empty(3 * size)
    queue = np.empty(3 * size, dtype=np.int64)
    for limb in range(limbs):
        for r in range(rings):
            base = 2 + r * size
            vertical = abs(np.sin(elevations[r])) * verticals[limb]
            for copy in range(3):
                ring[copy * size : (copy + 1) * size] = own[limb, base : base + size]
            whole = ring[:size].max()
            head, tail, cursor = 0, 0, 0  # a deque of indices with decreasing values
            for q in range(size):
                if turn <= 0.0:
                    swept = own[limb, base + q]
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
                                           + centres[limb] * np.sin(elevations[r]))


@compiled
def _coupled_rings(own, centres, azimuths, elevations, gaps, bound, turn, walk_radius,
                   turn_cell, walk_caps, support) -> None:
    """:func:`turn_and_walk` for the unicycle: each part of the turn with the walk it allows.

    The final heading's range ``[-turn, turn]`` is cut into N equal parts of at most
    ``turn_cell`` (rad). For a part ``[psi_a, psi_b]`` and an output azimuth phi, the
    body's supports come from the grid gaps its azimuths ``phi - psi`` cross (a
    sliding window maximum along each ring, as phi runs round) and the walk from
    :func:`walk_support` over the part, so a body turned far round is not also walked
    the whole radius the other way. Each part's walk is capped by ``walk_caps`` (the
    walk reachable with such a final heading AND within the other bound lies in both
    sets, so its support is at most the smaller of theirs).
    """
    size, rings, limbs = azimuths.shape[0], elevations.shape[0], own.shape[0]
    two_pi = 2.0 * np.pi
    parts = max(1, int(np.ceil(2.0 * turn / turn_cell - 1e-12)))
    width = 2.0 * turn / parts
    cosines = np.cos(elevations)
    sines = np.sin(elevations)
    step = two_pi / size
    uniform = True
    for q in range(size):
        uniform = uniform and abs(azimuths[q] - q * step) <= 1e-12
    walks = np.empty((size, parts))
    for q in range(size):
        mirror = (size - q) % size  # on a uniform grid: azimuth -phi
        for i in range(parts):
            if uniform and (mirror < q or (mirror == q and parts - 1 - i < i)):
                # The walk is symmetric: part i at phi is part (parts - 1 - i) at -phi.
                walks[q, i] = walks[mirror, parts - 1 - i]
                continue
            low = -turn + i * width
            walks[q, i] = walk_support(low, low + width, azimuths[q], turn, walk_radius)
    for q in range(size):
        for i in range(parts):
            walks[q, i] = min(walks[q, i], walk_caps[q])
    best = np.full((limbs, rings, size), -np.inf)
    if width >= two_pi:  # every part covers the whole ring
        for limb in range(limbs):
            for r in range(rings):
                whole = bound[limb, r].max()
                for q in range(size):
                    for i in range(parts):
                        best[limb, r, q] = max(best[limb, r, q],
                                               whole + cosines[r] * walks[q, i])
    else:
        copies = 5
        extended = np.empty(copies * size + 1)
        for j in range(copies * size):
            extended[j] = azimuths[j % size] + two_pi * (j // size)
        extended[copies * size] = azimuths[0] + two_pi * copies
        first = np.empty(size, dtype=np.int64)
        last = np.empty(size, dtype=np.int64)
        queue = np.empty(copies * size, dtype=np.int64)
        # The bounds round the grid once more than the windows reach (below 5 turns): the
        # windows index them without a division.
        tiled = np.empty((limbs, rings, (copies + 1) * size))
        for limb in range(limbs):
            for r in range(rings):
                for copy in range(copies + 1):
                    tiled[limb, r, copy * size : (copy + 1) * size] = bound[limb, r]
        for i in range(parts):
            psi_low = -turn + i * width
            shift = two_pi * (2.0 - np.floor((azimuths[0] - psi_low - width) / two_pi))
            for q in range(size):  # gaps holding the ends of phi - [psi_low, psi_low + width]
                low = azimuths[q] - psi_low - width + shift
                high = azimuths[q] - psi_low + shift
                if uniform:
                    first[q] = int(np.floor(low / step))
                    last[q] = int(np.ceil(high / step)) - 1
                else:
                    first[q] = np.searchsorted(extended, low, side="right") - 1
                    last[q] = np.searchsorted(extended, high, side="left") - 1
                if last[q] < first[q]:
                    last[q] = first[q]
            for limb in range(limbs):
                for r in range(rings):
                    values = tiled[limb, r]
                    head, tail, cursor = 0, 0, first[0]
                    for q in range(size):
                        while cursor <= last[q]:
                            value = values[cursor]
                            while tail > head and values[queue[tail - 1]] <= value:
                                tail -= 1
                            queue[tail] = cursor
                            tail += 1
                            cursor += 1
                        while queue[head] < first[q]:
                            head += 1
                        best[limb, r, q] = max(best[limb, r, q], values[queue[head]]
                                               + cosines[r] * walks[q, i])
    for limb in range(limbs):
        for r in range(rings):
            for q in range(size):
                support[limb, 2 + r * size + q] = best[limb, r, q] + centres[limb] * sines[r]


@compiled
def displacement_bound(initial, acceleration, speed, horizon) -> float:
    """``integral over [0, horizon] of min(initial + acceleration s, speed) ds`` (m).

    The largest displacement along a unit direction u of a point whose velocity
    v has ``u.v(0) <= initial``, changes at most at ``acceleration`` (> 0) and
    never exceeds ``speed`` in norm: ``u.v(s) <= min(u.v(0) + acceleration s,
    speed)``. ``initial`` is first clamped into [-speed, speed] (u.v lies there).
    """
    c = min(max(initial, -speed), speed)
    reach_time = (speed - c) / acceleration  # when u.v could reach the speed limit
    if horizon <= reach_time:
        return c * horizon + 0.5 * acceleration * horizon * horizon
    return c * reach_time + 0.5 * acceleration * reach_time * reach_time + speed * (
        horizon - reach_time)


@compiled
def motion_walk_caps(azimuths, heading, motion, horizon, out) -> None:
    """Per grid azimuth (heading frame), the motion-aware bound on the walk over [0, horizon].

    ``motion`` (5,): the base velocity measured in the world (vx, vy), its error
    bound e_v (inf: unknown, no cap), the acceleration limit and the speed limit.
    Along u the displacement at time t is at most :func:`displacement_bound` of
    ``u.v0 + e_v``; that is convex in t and 0 at t = 0, so over [0, horizon] its
    largest value is at an end: ``max(0, bound(horizon))`` (the start itself is
    in every slice). Filled into ``out`` (one per azimuth).
    """
    if not motion[2] < np.inf:
        out[:] = np.inf
        return
    c, s = np.cos(heading), np.sin(heading)
    vx = c * motion[0] + s * motion[1]  # the velocity in the heading frame
    vy = -s * motion[0] + c * motion[1]
    for q in range(azimuths.shape[0]):
        along = np.cos(azimuths[q]) * vx + np.sin(azimuths[q]) * vy + motion[2]
        bound = displacement_bound(along, motion[3], motion[4], horizon)
        out[q] = max(bound, 0.0) * (1.0 + 1e-12) + 1e-12


#: Smallest triple product of a triangle's three normals that a flip may create: below it
#: the solve for the triangle's vertex would amplify rounding past SUPPORT_ROUNDING.
SMALLEST_DETERMINANT = 1e-3


@compiled
def _solve_vertex(directions, support, pad, a, b, c, out) -> None:
    """The point where the planes ``n . x = h(n) + pad`` of normals a, b, c meet (Cramer)."""
    ax, ay, az = directions[a, 0], directions[a, 1], directions[a, 2]
    bx, by, bz = directions[b, 0], directions[b, 1], directions[b, 2]
    cx, cy, cz = directions[c, 0], directions[c, 1], directions[c, 2]
    bc0, bc1, bc2 = by * cz - bz * cy, bz * cx - bx * cz, bx * cy - by * cx
    ca0, ca1, ca2 = cy * az - cz * ay, cz * ax - cx * az, cx * ay - cy * ax
    ab0, ab1, ab2 = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
    determinant = ax * bc0 + ay * bc1 + az * bc2
    ha, hb, hc = support[a] + pad, support[b] + pad, support[c] + pad
    out[0] = (ha * bc0 + hb * ca0 + hc * ab0) / determinant
    out[1] = (ha * bc1 + hb * ca1 + hc * ab1) / determinant
    out[2] = (ha * bc2 + hb * ca2 + hc * ab2) / determinant


@compiled
def _triple(directions, a, b, c) -> float:
    return (directions[a, 0] * (directions[b, 1] * directions[c, 2]
                                - directions[b, 2] * directions[c, 1])
            + directions[a, 1] * (directions[b, 2] * directions[c, 0]
                                  - directions[b, 0] * directions[c, 2])
            + directions[a, 2] * (directions[b, 0] * directions[c, 1]
                                  - directions[b, 1] * directions[c, 0]))


@compiled
def _link(adjacency, edges, t, k, nt, nk) -> None:
    adjacency[t, k], edges[t, k] = nt, nk
    adjacency[nt, nk], edges[nt, nk] = t, k


@compiled
def _push(stack, queued, size, t, k) -> int:
    if not queued[t, k]:
        queued[t, k] = True
        stack[size] = 3 * t + k
        size += 1
    return size


@compiled
def fitted_vertices(directions, support, tris, adj, edg, alive, vertices, tolerance=1e-9,
                    max_steps=4096) -> int:
    """Vertices of a polytope that contains every set with supports ``support``, fitted by flips.

    Any triangulation of the sphere by the normals gives such a polytope: the
    meeting points of each triangle's three planes (the sublinearity argument of
    :func:`enclosing_vertex_set` holds in each triangle's cone, and the cones
    cover the sphere). From the triangulation given (``tris`` (t, 3), outward, of
    which ``alive``; ``adj`` and ``edg``: the triangle across edge k, from corner
    k to k + 1, and that edge's index there; a mesh's, or an earlier fit's, warm),
    changed in place: an edge whose triangle's vertex lies outside the plane of the
    far corner of the triangle beside it is flipped (the quad's other diagonal),
    and a normal left with three triangles whose neighbours' planes already meet
    inside its own plane is removed (its plane is redundant). Every step keeps a
    triangulation of the sphere (each new triple product above
    ``SMALLEST_DETERMINANT``), so every intermediate result is conservative; with
    no edge left to flip it is the exact fixed-normal polytope ``{x : n . x <= h(n)}``
    (its normals that the triangulation still holds). ``max_steps`` bounds the work.
    Fills ``vertices`` (t, 3) of the live triangles; returns their number.
    """
    count = tris.shape[0]
    normals = directions.shape[0]
    pad = _rounding(support)
    degree = np.zeros(normals, dtype=np.int64)
    incident = np.zeros(normals, dtype=np.int64)
    queued = np.zeros((count, 3), dtype=np.bool_)
    stack = np.empty(3 * count, dtype=np.int64)
    size = 0
    for t in range(count):
        if not alive[t]:
            continue
        for k in range(3):
            degree[tris[t, k]] += 1
            incident[tris[t, k]] = t
        _solve_vertex(directions, support, pad, tris[t, 0], tris[t, 1], tris[t, 2], vertices[t])
    scale = 0.0
    for value in support:
        scale = max(scale, abs(value))
    tolerance = tolerance * (scale + 1.0)
    for t in range(count):  # only the edges that need a look
        if not alive[t]:
            continue
        for k in range(3):
            u, j = adj[t, k], edg[t, k]
            if u < t:
                continue
            d = tris[u, (j + 2) % 3]
            height = (directions[d, 0] * vertices[t, 0] + directions[d, 1] * vertices[t, 1]
                      + directions[d, 2] * vertices[t, 2])
            if height - support[d] - pad > tolerance:
                size = _push(stack, queued, size, t, k)
    live_normals = 0
    for n in range(normals):
        if degree[n] > 0:
            live_normals += 1
    meeting = np.empty(3)
    steps = 0
    while steps < max_steps:
        while size > 0 and steps < max_steps:
            size -= 1
            t, k = stack[size] // 3, stack[size] % 3
            queued[t, k] = False
            if not alive[t]:
                continue
            steps += 1
            u, j = adj[t, k], edg[t, k]
            a, b, c = tris[t, k], tris[t, (k + 1) % 3], tris[t, (k + 2) % 3]
            d = tris[u, (j + 2) % 3]
            height = (directions[d, 0] * vertices[t, 0] + directions[d, 1] * vertices[t, 1]
                      + directions[d, 2] * vertices[t, 2])
            if height - support[d] - pad <= tolerance:
                continue
            if (_triple(directions, a, d, c) <= SMALLEST_DETERMINANT
                    or _triple(directions, d, b, c) <= SMALLEST_DETERMINANT):
                continue
            n_ca, e_ca = adj[t, (k + 2) % 3], edg[t, (k + 2) % 3]
            n_bc, e_bc = adj[t, (k + 1) % 3], edg[t, (k + 1) % 3]
            n_ad, e_ad = adj[u, (j + 1) % 3], edg[u, (j + 1) % 3]
            n_db, e_db = adj[u, (j + 2) % 3], edg[u, (j + 2) % 3]
            tris[t, 0], tris[t, 1], tris[t, 2] = a, d, c
            tris[u, 0], tris[u, 1], tris[u, 2] = d, b, c
            _link(adj, edg, t, 0, n_ad, e_ad)
            _link(adj, edg, t, 2, n_ca, e_ca)
            _link(adj, edg, u, 0, n_db, e_db)
            _link(adj, edg, u, 1, n_bc, e_bc)
            _link(adj, edg, t, 1, u, 2)
            degree[a] -= 1
            degree[b] -= 1
            degree[c] += 1
            degree[d] += 1
            incident[a], incident[b], incident[c], incident[d] = t, u, t, t
            _solve_vertex(directions, support, pad, a, d, c, vertices[t])
            _solve_vertex(directions, support, pad, d, b, c, vertices[u])
            for nt, nk in ((t, 0), (t, 2), (u, 0), (u, 1)):
                size = _push(stack, queued, size, nt, nk)
        removed = False
        for n in range(normals):
            if degree[n] != 3 or live_normals <= 4:
                continue
            t = incident[n]
            k = 0
            while tris[t, k] != n:
                k += 1
            x, y = tris[t, (k + 1) % 3], tris[t, (k + 2) % 3]
            s = adj[t, (k + 2) % 3]  # across y -> n: the triangle (n, y, z)
            m = 0
            while tris[s, m] != n:
                m += 1
            z = tris[s, (m + 2) % 3]
            r = adj[s, (m + 2) % 3]  # across z -> n: the triangle (n, z, x)
            if _triple(directions, x, y, z) <= SMALLEST_DETERMINANT:
                continue
            _solve_vertex(directions, support, pad, x, y, z, meeting)
            height = (directions[n, 0] * meeting[0] + directions[n, 1] * meeting[1]
                      + directions[n, 2] * meeting[2])
            if height - support[n] - pad > tolerance:
                continue  # its plane still cuts there: keep it
            q = 0
            while tris[r, q] != n:
                q += 1
            n_xy, e_xy = adj[t, (k + 1) % 3], edg[t, (k + 1) % 3]
            n_yz, e_yz = adj[s, (m + 1) % 3], edg[s, (m + 1) % 3]
            n_zx, e_zx = adj[r, (q + 1) % 3], edg[r, (q + 1) % 3]
            tris[t, 0], tris[t, 1], tris[t, 2] = x, y, z
            _link(adj, edg, t, 0, n_xy, e_xy)
            _link(adj, edg, t, 1, n_yz, e_yz)
            _link(adj, edg, t, 2, n_zx, e_zx)
            alive[s] = False
            alive[r] = False
            vertices[t, :] = meeting
            degree[n] = 0
            degree[x] -= 1
            degree[y] -= 1
            degree[z] -= 1
            incident[x], incident[y], incident[z] = t, t, t
            live_normals -= 1
            removed = True
            for nk in range(3):
                size = _push(stack, queued, size, t, nk)
        if not removed:
            break
    live = 0
    for t in range(count):
        if alive[t]:
            live += 1
    return live


@compiled
def fitted_faces(tris, adj, alive, index, normals):
    """Outward triangles (f, 3) over the vertices of :func:`fitted_vertices`, for drawing.

    One fan per live normal, over the vertices of the triangles around it in
    turn; ``index`` maps each live triangle to its vertex's row
    (:func:`distinct_vertices`); fans skip repeated vertices.
    """
    count = tris.shape[0]
    live = 0
    for t in range(count):
        if alive[t]:
            live += 1
    seen = np.zeros(normals, dtype=np.bool_)
    faces = np.empty((2 * live, 3), dtype=np.int64)
    written = 0
    ring = np.empty(count, dtype=np.int64)
    for t in range(count):
        if not alive[t]:
            continue
        for k in range(3):
            n = tris[t, k]
            if seen[n]:
                continue
            seen[n] = True
            size, current, corner = 0, t, k
            while True:
                row = index[current]
                if size == 0 or (row != ring[size - 1] and row != ring[0]):
                    ring[size] = row
                    size += 1
                following = adj[current, (corner + 2) % 3]
                corner = 0
                while tris[following, corner] != n:
                    corner += 1
                current = following
                if current == t or size >= count:
                    break
            for m in range(1, size - 1):
                if written < faces.shape[0]:
                    faces[written, 0] = ring[0]
                    faces[written, 1] = ring[m]
                    faces[written, 2] = ring[m + 1]
                    written += 1
    return faces[:written]


@compiled
def ring_output(points, counts, radii, swept, axis, lower, upper, offsets, balls, reaches,
                azimuths, elevations, directions, turn, walk_radius, sector, coupled, turn_cell,
                walk_caps, triangles, inverses, mesh_faces, neighbours, across, edges, fit_above,
                fitted,
                tris, adj, edg, alive, vertices, faces, vertex_counts, face_counts) -> None:
    """The polytopes of L sets, turned, walked and bounded on a ring grid (heading frame).

    :func:`own_supports` (the last body joint swept exactly where ``swept``),
    :func:`turn_and_walk`, then each triangle's enclosing vertex (``inverses``:
    the inverse of each triangle's three normals). A set whose enclosing vertices
    lie more than ``fit_above`` (m) outside a neighbouring plane (a kink of its
    supports inside a mesh triangle), or that was ``fitted`` before, gets them
    fitted by flips (:func:`fitted_vertices`) from its last triangulation
    (``tris``, ``adj``, ``edg``, ``alive`` (L, t, ...): kept between calls, so a
    slice starts from the one before) and its own faces. Fills ``vertices`` (L, t,
    3) and ``faces`` (L, 2 t, 3) with ``vertex_counts`` and ``face_counts`` (L,;
    -1: the mesh's faces ``mesh_faces``).
    """
    limbs = points.shape[0]
    own = np.empty((limbs, directions.shape[0]))
    support = np.empty((limbs, directions.shape[0]))
    centres = np.empty(limbs)
    verticals = np.empty(limbs)
    own_supports(points, counts, radii, directions, swept, axis, lower, upper, offsets, balls,
                 reaches, own, centres, verticals)
    turn_and_walk(own, centres, verticals, azimuths, elevations, turn, walk_radius, sector,
                  coupled, turn_cell, walk_caps, support)
    count = triangles.shape[0]
    work = np.empty((count, 3))
    rows = np.empty(count, dtype=np.int64)
    excess = np.empty(1)
    for limb in range(limbs):
        if not fitted[limb]:
            enclosing_vertex_set(support[limb], triangles, inverses, vertices[limb])
            vertex_counts[limb] = count
            face_counts[limb] = -1  # the mesh's own
            if not fit_above < np.inf:
                continue
            enclosing_excess(vertices[limb : limb + 1], support[limb : limb + 1], directions,
                             neighbours, excess)
            if excess[0] <= fit_above:
                continue
            tris[limb] = triangles
            adj[limb] = across
            edg[limb] = edges
            alive[limb] = True
            fitted[limb] = True
        fitted_vertices(directions, support[limb], tris[limb], adj[limb], edg[limb],
                        alive[limb], work)
        vertex_counts[limb] = distinct_vertices(tris[limb], adj[limb], alive[limb], work,
                                                vertices[limb], rows)
        drawn = fitted_faces(tris[limb], adj[limb], alive[limb], rows, directions.shape[0])
        face_counts[limb] = drawn.shape[0]
        faces[limb, : drawn.shape[0]] = drawn


@compiled
def distinct_vertices(tris, adj, alive, vertices, out, index) -> int:
    """The live triangles' vertices without repeats, into ``out``; returns their number.

    Triangles whose vertices coincide (several planes through one point of the
    polytope: its normal cone holds several normals) share edges, so a union over
    the live edges with coinciding ends finds them all. ``index`` (t,) gets each
    live triangle's row in ``out`` (-1 for the dead).
    """
    count = tris.shape[0]
    parent = np.arange(count)
    scale = 0.0
    for t in range(count):
        if alive[t]:
            for c in range(3):
                scale = max(scale, abs(vertices[t, c]))
    tolerance = 1e-10 * (scale + 1.0)
    for t in range(count):
        if not alive[t]:
            continue
        for k in range(3):
            u = adj[t, k]
            if u <= t or not alive[u]:
                continue
            if (abs(vertices[t, 0] - vertices[u, 0]) <= tolerance
                    and abs(vertices[t, 1] - vertices[u, 1]) <= tolerance
                    and abs(vertices[t, 2] - vertices[u, 2]) <= tolerance):
                a, b = t, u
                while parent[a] != a:
                    a = parent[a]
                while parent[b] != b:
                    b = parent[b]
                if a != b:
                    parent[max(a, b)] = min(a, b)
    written = 0
    index[:] = -1
    for t in range(count):
        if not alive[t]:
            continue
        root = t
        while parent[root] != root:
            root = parent[root]
        if index[root] < 0:
            index[root] = written
            for c in range(3):
                out[written, c] = vertices[root, c]
            written += 1
        index[t] = index[root]
    return written


@compiled
def _bounded(value, reach, lower, upper):
    return min(max(value - reach, lower), value), max(min(value + reach, upper), value)


@compiled
def reachable_intervals_batch(p, horizons, rates, arm, out) -> None:
    """:func:`limits.reachable_intervals` at every horizon (K,) at once, into ``out`` (K, 12, 2).

    The same arithmetic (eq. 17 within the arm limits ``arm``, the (7, 4) array of
    :meth:`limits.ArmLimits.kernel_arrays`, and (16), each coupled bound at its most
    permissive over the intervals it depends on, a1 and a3 moving by
    :func:`limits.shoulder_reach`), compiled: the prediction needs
    it for every slice of every body at each update.
    """
    deg, rad = 180.0 / np.pi, np.pi / 180.0
    for k in range(horizons.shape[0]):
        t = horizons[k]
        for i in range(3):
            out[k, i, 0] = p[i] - rates[i] * t
            out[k, i, 1] = p[i] + rates[i] * t
        out[k, 3, 0], out[k, 3, 1] = _bounded(p[3], rates[3] * t, -30.0 * rad, 90.0 * rad)
        for offset in (4, 8):
            swing = max(rates[offset], rates[offset + 1]) * t
            along, twist = shoulder_reach(p[offset + 1], swing, rates[offset + 2] * t)
            a1 = _bounded(p[offset], along, arm[0, 0] * rad, arm[0, 1] * rad)
            x0, x1 = a1[0] * deg, a1[1] * deg
            low2 = min(arm[2, 0] + arm[2, 1] * x0, arm[2, 0] + arm[2, 1] * x1)
            high2 = max(arm[3, 0] + arm[3, 1] * x0, arm[3, 0] + arm[3, 1] * x1)
            a2 = _bounded(p[offset + 1], swing, low2 * rad, high2 * rad)
            low3, high3 = np.inf, -np.inf
            for x in (x0, x1):
                for y in (a2[0] * deg, a2[1] * deg):
                    low, high = rotation_bounds(x, y, arm)
                    low3 = min(low3, low)
                    high3 = max(high3, high)
            a3 = _bounded(p[offset + 2], twist, low3 * rad, high3 * rad)
            a4 = _bounded(p[offset + 3], rates[offset + 3] * t, arm[1, 0] * rad, arm[1, 1] * rad)
            for j, pair in enumerate((a1, a2, a3, a4)):
                out[k, offset + j, 0], out[k, offset + j, 1] = pair


@compiled
def predict_slices(p, horizons, rates, arm, boxes, cores, core_radii, has_core, active, axes,
                   dofs, signs, angle_offsets, offsets, max_arc, arc_tolerance, sample_up_to,
                   capacity, mesh_directions, mesh_triangles, mesh_inverses, mesh_across,
                   mesh_edges, fit_pruning, azimuths, elevations, directions, base_model, turn_cell,
                   triangles, inverses, mesh_faces, neighbours, ring_across, ring_edges,
                   fit_above, motion, vertices, faces, vertex_counts, face_counts) -> None:
    """Every limb's polytope at every horizon (K,) > 0 for one body at ``p``, world frame.

    Per horizon: the reachable intervals (:func:`reachable_intervals_batch`, within the
    arm limits ``arm``); each
    limb from its box (8 points, ``boxes`` (L, 8, 3)), or, where ``has_core`` and
    one of its joints moves, from the two points and radius of its capsule
    (``cores``, ``core_radii``); swept through its joints below the torso
    (:func:`sweep_chain`), the torso and the turn and walk on one ring grid for
    all horizons (``azimuths``, ``elevations``, their ``directions``, ``triangles``
    and the triangles' ``inverses``; :func:`ring_output`, each slice's fits
    starting from the slice before; ``base_model`` 0 unicycle, 1
    omnidirectional, 2 the paper's sector). ``motion`` (5,) caps the walk by the
    measured base velocity (:func:`motion_walk_caps`; its error inf: no cap).
    Outputs (K, L, ...) as :func:`ring_output`'s.
    """
    limbs, levels = boxes.shape[0], active.shape[0]
    count = horizons.shape[0]
    intervals = np.empty((count, 12, 2))
    reachable_intervals_batch(p, horizons, rates, arm, intervals)
    points = np.empty((limbs, capacity, 3))
    counts = np.empty(limbs, dtype=np.int64)
    radii = np.empty(limbs)
    swept = np.empty(limbs, dtype=np.bool_)
    lower = np.empty(limbs)
    upper = np.empty(limbs)
    balls = np.empty((limbs, 3))
    reaches = np.empty(limbs)
    last = levels - 1
    size = triangles.shape[0]
    pruned = mesh_triangles.shape[0]
    warm = np.zeros((limbs, levels), dtype=np.bool_)
    warm_tris = np.empty((limbs, levels, pruned, 3), dtype=np.int64)
    warm_adj = np.empty((limbs, levels, pruned, 3), dtype=np.int64)
    warm_edg = np.empty((limbs, levels, pruned, 3), dtype=np.int64)
    warm_alive = np.empty((limbs, levels, pruned), dtype=np.bool_)
    fitted = np.zeros(limbs, dtype=np.bool_)
    tris = np.empty((limbs, size, 3), dtype=np.int64)
    adj = np.empty((limbs, size, 3), dtype=np.int64)
    edg = np.empty((limbs, size, 3), dtype=np.int64)
    alive = np.empty((limbs, size), dtype=np.bool_)
    caps = np.empty(azimuths.shape[0])
    for k in range(count):
        box = intervals[k]
        for limb in range(limbs):
            moving = False
            for v in range(levels):
                if active[v, limb] and box[dofs[v, limb], 1] > box[dofs[v, limb], 0]:
                    moving = True
            if has_core[limb] and moving:
                points[limb, :2] = cores[limb]
                counts[limb], radii[limb] = 2, core_radii[limb]
            else:
                points[limb, :8] = boxes[limb]
                counts[limb], radii[limb] = 8, 0.0
            swept[limb] = active[last, limb]
            a = signs[last, limb] * box[dofs[last, limb], 0] + angle_offsets[last, limb]
            b = signs[last, limb] * box[dofs[last, limb], 1] + angle_offsets[last, limb]
            lower[limb], upper[limb] = min(a, b), max(a, b)
        sweep_chain(points, counts, active, axes, dofs, signs, angle_offsets, offsets, box,
                    last, max_arc, arc_tolerance, sample_up_to, mesh_directions,
                    mesh_triangles, mesh_inverses, mesh_across, mesh_edges, fit_pruning, warm,
                    warm_tris, warm_adj, warm_edg, warm_alive, balls, reaches)
        turn = 0.5 * (box[2, 1] - box[2, 0])
        walk = rates[0] * horizons[k]
        if base_model == 1:
            sector = np.pi
        elif base_model == 0:
            sector = min(turn, np.pi)
        else:
            sector = min(0.5 * turn, np.pi)
        motion_walk_caps(azimuths, p[2], motion, horizons[k], caps)
        ring_output(points, counts, radii, swept, axes[last], lower, upper, offsets[last],
                    balls, reaches, azimuths, elevations, directions, turn, walk, sector,
                    base_model == 0, turn_cell, caps, triangles, inverses, mesh_faces, neighbours,
                    ring_across, ring_edges, fit_above, fitted, tris, adj, edg, alive,
                    vertices[k], faces[k], vertex_counts[k], face_counts[k])
    c, s = np.cos(p[2]), np.sin(p[2])  # the heading frame into the world
    for k in range(count):
        for limb in range(limbs):
            for v in range(vertex_counts[k, limb]):
                x, y = vertices[k, limb, v, 0], vertices[k, limb, v, 1]
                vertices[k, limb, v, 0] = c * x - s * y + p[0]
                vertices[k, limb, v, 1] = s * x + c * y + p[1]
