"""One control step of the speed scaling: distances, rows, LP; and the hysteresis.

`SpeedScalingSolver` is the hot path: built once, it keeps the LP program and
the last step's distance bounds, and takes `PreparedObstacles` (built once per
occupancy update). `speed_scaling` is the stable one-call API.

Exact pruning: a pair needs its exact distance only if it can bind or be the
minimum free distance. Per pair a cheap lower bound on the distance
(`distance_lower_bounds`, from each polytope's outer k-DOP, or the last step's
bounds less the segments' motion since) and an upper bound on its row coefficients
(from the polytope's bounding box) are computed; the nearest pair is settled
exactly, then the pairs its values cannot rule out, in order of the bound, each
skipped once the best exact values so far prove it can neither set delta nor the
minimum (a polytope's vertices are visited only when its exact coefficients could
tell). A skipped pair keeps its bounds in the LP rows: a conservative row that
provably does not bind, so the LP optimum is the exact one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hrc_drake.safety.constraints import (
    coefficient_upper_bounds,
    polytope_coefficients,
    row_offsets,
)
from hrc_drake.safety.distance import DIRECTIONS_T, PreparedObstacles
from hrc_drake.safety.lp import SOLVERS, ClpScalingLp


@dataclass(frozen=True)
class ScalingResult:
    """The outcome of one step.

    ``delta`` in [0, 1]; ``min_distance`` the smallest free distance over all
    segment-polytope pairs, ``max(0, min(dist - clearance))`` in metres (``inf`` with no
    polytopes, 0 on failure); ``binding`` (segment index, polytope index) of the row that
    sets delta, or None when nothing limits it below its upper bound; ``status`` "ok",
    "no obstacles", or why delta was forced to 0; ``binding_slice`` the occupancy slice of
    the binding row (-1: none, or rows without slices).
    """

    delta: float
    min_distance: float
    binding: tuple[int, int] | None
    status: str = "ok"
    binding_slice: int = -1

    @staticmethod
    def failed(reason: str) -> ScalingResult:
        return ScalingResult(0.0, 0.0, None, reason)


_INPUTS = ("r_a", "r_b", "J_a", "J_b", "clearance", "qdot_nominal")
#: Segment motion (m) after which the carried distance bounds are tightened by fresh k-DOP
#: bounds again (`SpeedScalingSolver._distance_bounds`).
REFRESH_DRIFT = 0.02
# Slack (m) on carried bounds for the rounding of the displacement and the distances.
_ROUNDING = 1e-12


class SpeedScalingSolver:
    """The speed scaling of one control step, for ``segment_count`` segments.

    ``solver``: "clp" (the LP in `MathematicalProgram` with `ClpSolver`) or "closed_form".
    """

    def __init__(self, segment_count: int, solver: str = "clp"):
        if solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
        if segment_count < 1:
            raise ValueError(f"segment_count must be >= 1, got {segment_count}")
        self.segment_count = segment_count
        self.solver = solver
        self._lp = ClpScalingLp() if solver == "clp" else None
        self._ones: dict[int, np.ndarray] = {}
        # (obstacles, ends, distance lower bounds there, drift since their k-DOP bounds): the
        # last step's bounds, exact for the pairs it settled, carried to the next step.
        self._carried: tuple | None = None

    def _total(self, array: np.ndarray) -> float:
        """The sum of ``array`` (non-finite when any entry is): one BLAS dot, the cheapest
        reduction numpy offers for small arrays."""
        ones = self._ones.get(array.size)
        if ones is None:
            ones = self._ones[array.size] = np.ones(array.size)
        return float(array.ravel().dot(ones))

    def _distance_bounds(self, ends: np.ndarray,
                         obstacles: PreparedObstacles) -> tuple[np.ndarray, float]:
        """(m, P) lower bounds on every segment-polytope distance at ``ends``, and how far
        the segments have moved since their k-DOP bounds were computed.

        A distance falls by at most the segment's displacement, the larger of its end
        points' (every point of it moves by a convex combination of theirs): the last
        step's bounds (exact for the pairs it settled), less that, stay lower bounds. The
        k-DOP bounds are recomputed for new obstacles or once the drift exceeds
        `REFRESH_DRIFT`."""
        carried = self._carried
        if carried is None or carried[0] is not obstacles:
            return distance_lower_bounds(ends, obstacles), 0.0
        _, previous, bounds, drift = carried
        moved = ends - previous
        moved *= moved
        moved = np.add.reduce(moved, axis=1)  # each end point's squared displacement
        m = self.segment_count
        moved = np.sqrt(np.maximum(moved[:m], moved[m:]))  # each segment's displacement
        step = float(moved[moved.argmax()])
        moved += _ROUNDING
        bounds = bounds - moved[:, None]
        if drift + step <= REFRESH_DRIFT:
            return bounds, drift + step
        return np.maximum(bounds, distance_lower_bounds(ends, obstacles)), 0.0

    def solve(self, r_a, r_b, J_a, J_b, clearance, qdot_nominal,
              obstacles: PreparedObstacles, Ts: float, upper: float = 1.0) -> ScalingResult:
        """delta for segments [r_a, r_b] (m, 3) with Jacobians J_a, J_b (m, 3, n), clearance
        (m,), nominal joint velocity (n,), obstacles, stopping time Ts; ``upper`` bounds
        delta (the rise-rate limit; 1 when off)."""
        m = self.segment_count
        r_a, r_b, J_a, J_b, clearance, qdot = inputs = [
            np.asarray(x, dtype=float) for x in (r_a, r_b, J_a, J_b, clearance, qdot_nominal)]
        n = J_a.shape[-1] if J_a.ndim == 3 else -1
        shapes = ((m, 3), (m, 3), (m, 3, n), (m, 3, n), (m,), (n,))
        if (r_a.shape, r_b.shape, J_a.shape, J_b.shape, clearance.shape, qdot.shape) != shapes:
            for name, x, shape in zip(_INPUTS, inputs, shapes, strict=True):
                if x.shape != shape:
                    shape = f"({m}, 3, n)" if name == "J_a" else shape
                    raise ValueError(f"{name} must have shape {shape}, got {x.shape}")
        if not isinstance(obstacles, PreparedObstacles):
            raise TypeError("obstacles must be PreparedObstacles")
        Ts, upper = float(Ts), float(upper)
        ends = np.concatenate((r_a, r_b))  # [r_a; r_b], (2m, 3)
        jacobians = np.concatenate((J_a, J_b))
        clearances = clearance.tolist()
        # One sum per stacked array: NaN or inf anywhere makes the total non-finite.
        total = (self._total(ends) + self._total(jacobians) + sum(qdot.tolist())
                 + sum(clearances) + Ts + upper)
        if not math.isfinite(total):
            bad = [k for k, x in zip(_INPUTS, inputs, strict=True) if not np.all(np.isfinite(x))]
            return ScalingResult.failed(f"non-finite input {', '.join(bad) or 'Ts/upper'}")
        if Ts <= 0.0:
            raise ValueError(f"Ts must be > 0, got {Ts}")
        if min(clearances) < 0.0:
            raise ValueError("clearance must be >= 0")
        upper = min(max(upper, 0.0), 1.0)
        if not obstacles.finite:
            return ScalingResult.failed("non-finite polytope vertices")
        if obstacles.count == 0:
            return ScalingResult(upper, float("inf"), None, "no obstacles")
        try:
            return self._solve(ends, jacobians, clearance, clearances, qdot, obstacles, Ts,
                               upper)
        except Exception as error:  # fail safe: any trouble stops the robot
            return ScalingResult.failed(f"error: {type(error).__name__}: {error}")

    def _solve(self, ends, jacobians, clearance, clearances, qdot, obstacles, Ts, upper):
        m, count = self.segment_count, obstacles.count
        velocities = jacobians.dot(qdot)  # [v_a; v_b]
        velocities *= Ts
        offsets = row_offsets(ends, velocities)
        # The rows' coefficients (2m, P): upper bounds from the bounding boxes, made exact
        # per polytope (all its vertices, every segment) once a pair of it may bind.
        rows = coefficient_upper_bounds(velocities, obstacles.boxes_t, offsets)
        # Flat over pairs i * P + j: the row of a pair that binds first (an upper bound until
        # its polytope is exact), and lower bounds on its free distance and on d.
        a = np.maximum(rows[:m], rows[m:]).ravel()
        bounds, drift = self._distance_bounds(ends, obstacles)
        free_low = (bounds - clearance[:, None]).ravel()
        d_low = np.maximum(free_low, 0.0)
        d_low *= d_low
        segments = ends.reshape(2, m, 3).transpose(1, 0, 2)  # segment i's [r_a, r_b]
        exact: dict[int, float] = {}  # pair -> exact distance
        exact_rows: set[int] = set()  # polytopes whose coefficients are exact
        best = [np.inf, upper, None]  # min free distance, min ratio d / a (delta), binding

        def make_exact(j: int) -> None:
            if j not in exact_rows:
                exact_rows.add(j)
                column = polytope_coefficients(velocities, obstacles.vertex_blocks_t[j],
                                               offsets)
                rows[:, j] = column
                a[j::count] = np.maximum(column[:m], column[m:])

        def may_matter(flat: int) -> bool:
            """Whether the pair's bounds still allow it to set the minimum or delta, its
            polytope's coefficients made exact first when only they could tell."""
            if free_low[flat] < best[0]:
                return True
            if not a[flat] * best[1] > d_low[flat]:
                return False
            make_exact(flat % count)
            return bool(a[flat] * best[1] > d_low[flat])

        def settle(flat: int) -> None:
            """The exact free distance of one pair, and what it does to the minimum and to
            delta (the closed form is the smallest ratio d / a, with exact a)."""
            i, j = divmod(flat, count)
            make_exact(j)
            distance = obstacles.distance(segments[i], j)
            if distance != distance:
                raise FloatingPointError(f"NaN distance for pair {(i, j)}")
            exact[flat] = distance
            free = distance - clearances[i]
            if free < best[0]:
                best[0] = free
            a_ij = float(a[flat])
            if a_ij > 0.0:
                ratio = (free * free if free > 0.0 else 0.0) / a_ij
                if ratio < best[1]:
                    best[1], best[2] = ratio, (i, j)

        # Exact distances for the pairs whose bounds may still set the minimum free distance
        # or delta, nearest bound first: the nearest, then those the values it gave cannot
        # settle, each checked again against the values found so far.
        settle(int(free_low.argmin()))
        open_pairs = ((free_low < best[0]) | (a * best[1] > d_low)).nonzero()[0]
        if open_pairs.size > 1:
            open_pairs = open_pairs[free_low[open_pairs].argsort(kind="stable")]
        for flat in open_pairs.tolist():
            if flat not in exact and may_matter(flat):
                settle(flat)
        best_free, best_ratio, binding = best
        min_distance = best_free if best_free > 0.0 else 0.0
        bounds.put(list(exact), list(exact.values()))
        self._carried = (obstacles, ends, bounds, drift)
        if self.solver == "closed_form":
            return ScalingResult(best_ratio, min_distance, binding)
        # The LP: exact rows where computed; elsewhere the distance's lower bound and the
        # coefficients' upper bounds, conservative rows that provably do not bind.
        d = np.maximum(bounds - clearance[:, None], 0.0).ravel()
        d *= d
        rows = rows.reshape(2, -1)  # row type, then pair
        row_bounds = np.full(rows.shape, np.inf)  # a_i <= 0: cannot bind
        np.divide(d, rows, out=row_bounds, where=rows > 0.0)
        solution = self._lp.solve_normalised(row_bounds.ravel(), upper)
        if solution.status != "ok":
            return ScalingResult.failed(solution.status)
        binding = None
        if solution.binding_row is not None:
            binding = divmod(solution.binding_row % d.size, count)
        return ScalingResult(solution.delta, min_distance, binding)


def distance_lower_bounds(ends: np.ndarray, obstacles: PreparedObstacles) -> np.ndarray:
    """Cheap (m, P) lower bounds on every segment-polytope distance, for segments whose end
    points are ``ends = [r_a; r_b]`` (2m, 3): the separation of the segment from the
    polytope's outer k-DOP along the best of the fixed axes (`DIRECTIONS`). Negative when
    no axis separates them (the distance is then only known to be >= 0)."""
    m = len(ends) // 2
    along = ends.dot(DIRECTIONS_T)  # (2m, K)
    near_side = np.minimum(along[:m], along[m:])
    return np.maximum.reduce(near_side[:, None, :] - obstacles.support[None, :, :], axis=2)


def prepare_obstacles(polytopes) -> PreparedObstacles:
    """`PreparedObstacles` from a list of (k, 3) arrays or objects with ``.vertices``."""
    if isinstance(polytopes, PreparedObstacles):
        return polytopes
    return PreparedObstacles(list(polytopes))


def speed_scaling(r_a, r_b, J_a, J_b, clearance, qdot_nominal, polytopes, Ts,
                  solver: str = "clp", upper: float = 1.0) -> ScalingResult:
    """The largest safe speed scaling delta in [0, upper] for one step (no hysteresis).

    ``r_a, r_b`` (m, 3) segment end points, ``J_a, J_b`` (m, 3, n) their translational
    Jacobians, ``clearance`` (m,) per segment (link radius + margin), ``qdot_nominal``
    (n,) the nominal path velocity, ``polytopes`` a list of (k, 3) vertex arrays or
    objects with ``.vertices`` (or `PreparedObstacles`), ``Ts`` the stopping time.
    Shape errors raise ValueError; non-finite values give delta = 0.
    """
    m = np.shape(r_a)[0] if np.ndim(r_a) == 2 else 0
    if m < 1:
        raise ValueError(f"r_a must have shape (m, 3) with m >= 1, got {np.shape(r_a)}")
    return SpeedScalingSolver(m, solver).solve(r_a, r_b, J_a, J_b, clearance, qdot_nominal,
                                               prepare_obstacles(polytopes), Ts, upper)


def apply_hysteresis(stopped: bool, delta: float, min_distance: float,
                     threshold: float) -> tuple[bool, float]:
    """Sec. V: once delta reaches 0 it is held at 0 until ``min_distance`` exceeds
    ``threshold``. Returns (stopped, delta_out). NaN distance keeps it stopped; a
    non-finite delta counts as 0."""
    if not np.isfinite(delta) or delta <= 0.0:
        return True, 0.0
    if stopped and not min_distance > threshold:
        return True, 0.0
    return False, float(delta)


def rise_limit(previous: float, max_rise_rate: float, period: float) -> float:
    """The upper bound on delta this step: ``previous + max_rise_rate * period`` (1 when the
    rate is 0, i.e. off). Drops are never limited."""
    if max_rise_rate <= 0.0:
        return 1.0
    previous = float(previous) if np.isfinite(previous) else 0.0
    return float(min(1.0, max(0.0, previous) + max_rise_rate * period))
