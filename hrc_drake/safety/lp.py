"""The speed-scaling LP (25): maximise delta s.t. a_i delta <= d_i, 0 <= delta <= upper.

``upper`` is 1, or lower when the rise of delta is rate-limited (Sec. V, smooth
resumption). Two solvers:

- "clp": a pydrake `MathematicalProgram` solved by `ClpSolver`, built once; each
  solve updates its rows and, when it changed, the bound on delta. Rows are
  normalised first (Clarabel and friends lose coefficients near 1e-12): a row
  with ``a_i > 0`` becomes ``delta <= d_i / a_i`` (capped at 2, above any bound
  on delta); a row with ``a_i <= 0`` (moving away) can never bind. The program
  holds the rows that can bind, those with ``d_i / a_i < upper`` (the others are
  implied by ``delta <= upper``; Clp's time grows with the row count, ~0.6 us a
  row here), and never zero rows: Drake drops a constraint added with zero rows,
  and later updates would then do nothing, so with no such row it holds the
  padding row ``0 delta <= 1``.
- "closed_form": ``delta = clip(min over a_i > 0 of d_i / a_i, 0, upper)``, the exact
  solution of the one-variable LP.

Fail safe: non-finite coefficients, a solver error, a status other than solved, a
non-finite solution, one outside [0, upper], or one breaking a row all give 0.
delta = 0 is always feasible (d_i >= 0), so 0 is never wrong, only slow.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.solvers import SolutionResult

SOLVERS = ("clp", "closed_form")
_SOLVED = SolutionResult.kSolutionFound
# Normalised bounds above this are inactive (delta <= 1 <= this).
_INACTIVE = 2.0
# Slack allowed on the solver's answer before it is refused.
_TOLERANCE = 1e-9
# Clp's primal feasibility tolerance: an answer that breaks a row by less is within what
# Clp promises, and is projected onto the row; more is refused.
_CLP_FEASIBILITY = 1e-7
# The row 0 delta <= 1: what the program holds when no row can bind.
_PADDING = (np.zeros((1, 1)), np.full(1, -np.inf), np.ones(1))


@dataclass(frozen=True)
class LpSolution:
    """delta, the index of the binding row (None when ``upper`` binds or no row does) and
    a status: "ok" or why delta was forced to 0."""

    delta: float
    binding_row: int | None
    status: str


def normalised_bounds(a: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Each row ``a_i delta <= d_i`` as ``delta <= b_i``, capped at 2 (above any bound on
    delta); rows that cannot bind (a_i <= 0, since d_i >= 0) get 2 too."""
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        bounds = np.where(a > 0.0, np.maximum(d, 0.0) / np.where(a > 0.0, a, 1.0), np.inf)
    return np.minimum(bounds, _INACTIVE)


def _binding(bounds: np.ndarray, delta: float, upper: float) -> int | None:
    if bounds.size == 0:
        return None
    row = int(np.argmin(bounds))
    return row if bounds[row] < upper and bounds[row] <= delta + _TOLERANCE else None


def _check_inputs(a: np.ndarray, d: np.ndarray, upper: float) -> str | None:
    if a.shape != d.shape or a.ndim != 1:
        raise ValueError(f"a and d must be 1-d of one length, got {a.shape} and {d.shape}")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(d)) and np.isfinite(upper)):
        return "non-finite LP coefficients"
    if np.any(d < 0.0):
        return "negative right-hand side"
    return None


def solve_closed_form(a: np.ndarray, d: np.ndarray, upper: float = 1.0) -> LpSolution:
    """The exact solution of the one-variable LP."""
    a, d = np.asarray(a, dtype=float), np.asarray(d, dtype=float)
    failure = _check_inputs(a, d, upper)
    if failure:
        return LpSolution(0.0, None, failure)
    upper = min(max(float(upper), 0.0), 1.0)
    bounds = normalised_bounds(a, d)
    delta = float(min(upper, bounds.min())) if bounds.size else upper
    delta = max(delta, 0.0)
    return LpSolution(delta, _binding(bounds, delta, upper), "ok")


class ClpScalingLp:
    """The LP (25) as a `MathematicalProgram`, built once; every solve sets its rows to
    those that can bind (resized with ``UpdateCoefficients``, at least one row)."""

    def __init__(self):
        from pydrake.solvers import ClpSolver, MathematicalProgram

        self._program = MathematicalProgram()
        self._delta = self._program.NewContinuousVariables(1, "delta")
        self._program.AddLinearCost(np.array([-1.0]), 0.0, self._delta)
        self._box = self._program.AddBoundingBoxConstraint(0.0, 1.0, self._delta).evaluator()
        self._upper = 1.0
        self._rows = self._program.AddLinearConstraint(*_PADDING, self._delta).evaluator()
        self._solver = ClpSolver()
        if not self._solver.available():
            raise RuntimeError("ClpSolver is not available in this pydrake build")
        self._ones = np.ones((0, 1))
        self._lower = np.full(0, -np.inf)
        #: The number of rows the program held at the last solve (a padding row counts).
        self.rows = 1

    def solve(self, a: np.ndarray, d: np.ndarray, upper: float = 1.0) -> LpSolution:
        a, d = np.asarray(a, dtype=float), np.asarray(d, dtype=float)
        failure = _check_inputs(a, d, upper)
        if failure:
            return LpSolution(0.0, None, failure)
        return self.solve_normalised(normalised_bounds(a, d), upper)

    def solve_normalised(self, bounds: np.ndarray, upper: float = 1.0) -> LpSolution:
        """The LP for rows already normalised to ``delta <= bounds`` (>= 0; inf for a row
        that cannot bind, as is any at or above ``upper``); the hot path of
        `SpeedScalingSolver`."""
        upper = min(max(float(upper), 0.0), 1.0)
        if bounds.size and not bounds[bounds.argmin()] >= 0.0:  # argmin finds a NaN too
            return LpSolution(0.0, None, "normalised bounds negative or NaN")
        kept = np.flatnonzero(bounds < upper)  # the others are implied by delta <= upper
        tight = bounds[kept]
        count = tight.size
        if count > self._ones.shape[0]:
            self._ones = np.ones((2 * count, 1))
            self._lower = np.full(2 * count, -np.inf)
        try:
            if count:
                self._rows.UpdateCoefficients(self._ones[:count], self._lower[:count], tight)
            else:
                self._rows.UpdateCoefficients(*_PADDING)
            self.rows = max(count, 1)
            if upper != self._upper:
                self._box.set_bounds(np.zeros(1), np.array([upper]))
                self._upper = upper
            result = self._solver.Solve(self._program)
            if not result.is_success() or result.get_solution_result() != _SOLVED:
                return LpSolution(0.0, None, f"solver status {result.get_solution_result()}")
            delta = float(result.GetSolution()[0])
        except Exception as error:  # any solver trouble ends at 0
            return LpSolution(0.0, None, f"solver error: {error}")
        row = int(tight.argmin()) if count else -1
        tightest = float(tight[row]) if count else upper
        if not math.isfinite(delta) or delta < -_TOLERANCE or delta > upper + _TOLERANCE:
            return LpSolution(0.0, None, f"solver returned delta = {delta!r}")
        if delta > tightest + _CLP_FEASIBILITY:
            return LpSolution(0.0, None, f"solver returned delta = {delta!r} breaking a row")
        # Project onto the feasible set: Clp may overshoot a row by its tolerance (seen: 6e-9
        # over a row delta <= 0).
        delta = min(max(delta, 0.0), tightest)
        binding = int(kept[row]) if count and tightest <= delta + _TOLERANCE else None
        return LpSolution(delta, binding, "ok")


def solve_scaling_lp(a, d, upper: float = 1.0, solver: str = "clp",
                     program: ClpScalingLp | None = None) -> LpSolution:
    """Solve the LP (25) with ``solver`` ("clp" or "closed_form"); ``program`` reuses a
    `ClpScalingLp`."""
    if solver == "closed_form":
        return solve_closed_form(a, d, upper)
    if solver == "clp":
        return (program or ClpScalingLp()).solve(np.asarray(a, dtype=float),
                                                 np.asarray(d, dtype=float), upper)
    raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
