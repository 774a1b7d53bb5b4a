"""The bounded least squares of :mod:`hrc_drake.human.fit`: Levenberg-Marquardt on a box.

Hand-written rather than ``scipy.optimize.least_squares``: on the same real
frames, residuals and bounds it reaches the same residuals 7-13x faster
(``benchmarks/bench_fit.py --real``). Each evaluation is one batched call of
the caller's residuals at a point and its forward-difference stencil; the
arithmetic of a step is compiled (numba). A :class:`_Budget` shared by all the
refinements of one fit bounds its work.
"""

import numpy as np
from numba import njit

LSQ_EVALUATIONS = 40
"""Most batched residual evaluations of one least-squares refinement."""


LSQ_STEP = 1e-7
"""Forward-difference step of the Jacobian."""


LSQ_EXACT_COST = 1e-24
"""A sum of squared errors (m^2) this small is exact: the refinement stops."""


LSQ_TOLERANCE = 1e-6
"""The refinement stops when a step moves no coordinate further than this..."""


LSQ_RELATIVE_DECREASE = 1e-3
"""... or lowers the cost by less than this fraction."""


class _Budget:
    """Residual evaluations left for one fit, shared by all its refinements."""

    def __init__(self, evaluations: int):
        self.left = evaluations

    def take(self) -> int:
        """The evaluations the next refinement may use (at least its starting point)."""
        return max(1, min(LSQ_EVALUATIONS, self.left))

    def spend(self, evaluations: int) -> None:
        self.left -= evaluations


@njit(cache=True)
def _stencil(x, upper, step):
    """``x`` and its forward-difference neighbours (n + 1, n), steps pointing into the box."""
    n = x.shape[0]
    h = np.empty(n)
    points = np.empty((n + 1, n))
    for i in range(n):
        h[i] = step if x[i] + step <= upper[i] else -step
    for k in range(n + 1):
        points[k] = x
    for i in range(n):
        points[i + 1, i] = x[i] + h[i]
    return points, h


@njit(cache=True)
def _linearise(values, h):
    """Residuals at the stencil's centre, their Jacobian and the sum of their squares."""
    m, n = values.shape[1], h.shape[0]
    r = values[0].copy()
    jacobian = np.empty((m, n))
    cost = 0.0
    for j in range(m):
        cost += r[j] * r[j]
        for i in range(n):
            jacobian[j, i] = (values[i + 1, j] - r[j]) / h[i]
    return r, jacobian, cost


@njit(cache=True)
def _normal_equations(jacobian, r, x, lower, upper):
    """Gradient and Gauss-Newton matrix, with the variables on a bound that the gradient
    pushes outwards held (a projected step would stall on them); whether all are held."""
    m, n = jacobian.shape
    gradient = np.zeros(n)
    normal = np.zeros((n, n))
    for i in range(n):
        for j in range(m):
            gradient[i] += jacobian[j, i] * r[j]
        for k in range(n):
            for j in range(m):
                normal[i, k] += jacobian[j, i] * jacobian[j, k]
    held = 0
    for i in range(n):
        if (x[i] <= lower[i] and gradient[i] > 0.0) or (x[i] >= upper[i] and gradient[i] < 0.0):
            held += 1
            gradient[i] = 0.0
            normal[i, :] = 0.0
            normal[:, i] = 0.0
            normal[i, i] = 1.0
    return gradient, normal, held == n


@njit(cache=True)
def _damped_step(normal, gradient, damping):
    """The Levenberg-Marquardt step (diagonal scaling) and the decrease it predicts."""
    n = gradient.shape[0]
    system = normal.copy()
    for i in range(n):
        system[i, i] += damping * (normal[i, i] + 1e-9)
    move = np.linalg.solve(system, gradient)
    predicted = 0.0
    for i in range(n):
        predicted += 2.0 * move[i] * gradient[i]
        for k in range(n):
            predicted -= move[i] * normal[i, k] * move[k]
    return move, predicted


def _least_squares_box(residuals, x0, lower, upper, budget: _Budget):
    """Levenberg-Marquardt on a box, projected; ``residuals`` maps (N, n) -> (N, m).

    Each evaluation is one batched call at a point and its forward-difference
    stencil (steps pointing into the box), so a trial step that is accepted
    already carries the Jacobian for the next one. Returns the solution and
    its residuals. It stops when the linear
    model predicts, or a step achieves, a relative decrease below
    ``LSQ_RELATIVE_DECREASE``, and when its share of ``budget`` is spent:
    the work is bounded. The arithmetic of a step is compiled (numba); the
    residuals are the caller's.
    """
    max_evaluations = budget.take()
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)

    def evaluate(x):
        points, h = _stencil(x, upper, LSQ_STEP)
        return _linearise(np.asarray(residuals(points), dtype=float), h)

    x = np.minimum(np.maximum(np.asarray(x0, dtype=float), lower), upper)
    r, jacobian, cost = evaluate(x)
    evaluations = 1
    damping = 1e-3
    while cost > LSQ_EXACT_COST and evaluations < max_evaluations:
        gradient, normal, held = _normal_equations(jacobian, r, x, lower, upper)
        if held:
            break
        improved = False
        while evaluations < max_evaluations:
            move, predicted = _damped_step(normal, gradient, damping)
            if predicted < LSQ_RELATIVE_DECREASE * cost:
                budget.spend(evaluations)
                return x, r
            candidate = np.minimum(np.maximum(x - move, lower), upper)
            candidate_r, candidate_jacobian, candidate_cost = evaluate(candidate)
            evaluations += 1
            if candidate_cost < cost:
                improved = True
                moved = np.max(np.abs(candidate - x))
                decrease = (cost - candidate_cost) / cost
                x, r, jacobian, cost = candidate, candidate_r, candidate_jacobian, candidate_cost
                damping = max(damping / 3.0, 1e-9)
                break
            damping *= 4.0
        if not improved or moved < LSQ_TOLERANCE or decrease < LSQ_RELATIVE_DECREASE:
            break
    budget.spend(evaluations)
    return x, r
