"""The LP (25): Clp in MathematicalProgram against the exact closed form, and every
failure mode ending at delta = 0."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hrc_drake.safety import lp
from hrc_drake.safety.lp import (
    ClpScalingLp,
    normalised_bounds,
    solve_closed_form,
    solve_scaling_lp,
)

PROGRAM = ClpScalingLp()  # one program for every row count: its rows are resized


def random_rows(seed, count):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=count) * 10.0 ** rng.uniform(-8, 2, size=count)
    d = rng.uniform(0, 0.3, size=count) ** 2
    d[rng.uniform(size=count) < 0.2] = 0.0
    a[rng.uniform(size=count) < 0.1] = 0.0
    return a, d


@settings(deadline=None, max_examples=60)
@given(seed=st.integers(0, 2**32 - 1), count=st.integers(0, 80),
       upper=st.one_of(st.just(1.0), st.floats(0.0, 1.0)))
def test_clp_agrees_with_the_closed_form(seed, count, upper):
    a, d = random_rows(seed, count)
    exact = solve_closed_form(a, d, upper)
    clp = PROGRAM.solve(a, d, upper)
    assert exact.status == clp.status == "ok"
    assert clp.delta == pytest.approx(exact.delta, abs=1e-9)
    assert 0.0 <= clp.delta <= upper
    # The answer is feasible and maximal.
    assert np.all(a * clp.delta <= d + 1e-12)
    if exact.delta < upper:
        assert exact.binding_row is not None
        assert a[exact.binding_row] * exact.delta == pytest.approx(d[exact.binding_row])
        assert np.any(a * max(exact.delta * (1 + 1e-6), 1e-9) > d)


def test_closed_form_values():
    assert solve_closed_form([2.0, -1.0, 0.0], [0.5, 0.0, 0.0]).delta == pytest.approx(0.25)
    assert solve_closed_form([2.0], [0.5]).binding_row == 0
    assert solve_closed_form([1.0], [4.0]).delta == 1.0  # bound above 1: delta = 1
    assert solve_closed_form([1.0], [4.0]).binding_row is None
    assert solve_closed_form([1.0], [0.0]).delta == 0.0  # contact while moving in
    assert solve_closed_form([-1.0], [0.0]).delta == 1.0  # contact while moving away
    assert solve_closed_form([0.5], [0.4], upper=0.3).delta == pytest.approx(0.3)


def test_no_rows_gives_the_upper_bound():
    for solver in lp.SOLVERS:
        solution = solve_scaling_lp(np.zeros(0), np.zeros(0), 1.0, solver)
        assert solution.delta == 1.0 and solution.binding_row is None


@pytest.mark.parametrize("solver", lp.SOLVERS)
@pytest.mark.parametrize(
    "a, d, upper",
    [
        ([1.0, np.nan], [0.1, 0.1], 1.0),
        ([1.0, 1.0], [np.inf, 0.1], 1.0),
        ([1.0, -np.inf], [0.1, 0.1], 1.0),
        ([1.0], [0.1], np.nan),
        ([1.0], [-0.1], 1.0),  # a negative right-hand side: the constraint is broken
    ],
)
def test_bad_numbers_give_zero(solver, a, d, upper):
    solution = solve_scaling_lp(np.array(a), np.array(d), upper, solver)
    assert solution.delta == 0.0 and solution.status != "ok"


def test_rows_are_normalised():
    bounds = normalised_bounds(np.array([1e-13, 2.0, -3.0, 0.0, 1e-300]),
                               np.array([1e-14, 0.5, 0.1, 0.0, 1.0]))
    np.testing.assert_allclose(bounds, [0.1, 0.25, 2.0, 2.0, 2.0])  # 2: cannot bind


def test_the_program_holds_the_rows_that_can_bind_and_never_zero_rows():
    program = ClpScalingLp()
    a = np.array([1.0, 2.0, -1.0, 4.0, 0.0, 1.0])
    d = np.array([0.5, 0.5, 0.1, 8.0, 0.0, 0.9])  # bounds 0.5, 0.25, -, 2, -, 0.9
    for upper, rows, delta, row in ((1.0, 3, 0.25, 1), (0.6, 2, 0.25, 1), (0.2, 1, 0.2, None),
                                    (0.0, 1, 0.0, None)):
        solution = program.solve(a, d, upper)
        assert program.rows == rows  # 0.2 and 0: none can bind, the padding row 0 delta <= 1
        assert solution.delta == pytest.approx(delta, abs=1e-12)
        assert solution.binding_row == row
    # Growing, shrinking and emptying the row block keeps answering exactly.
    for count in (3, 50, 3, 1, 0, 120, 2):
        a, d = random_rows(count, count)
        assert program.solve(a, d).delta == pytest.approx(solve_closed_form(a, d).delta,
                                                          abs=1e-9)


def test_an_answer_within_clps_tolerance_is_projected_onto_the_row():
    """Seen with hypothesis: rows delta <= 0 next to delta <= 6e-9, and Clp answers 6e-9."""
    for value, delta in ((5e-8, 0.0), (0.5 + 5e-8, 0.5), (0.5 - 5e-8, 0.5 - 5e-8)):
        program = ClpScalingLp()
        program._solver = FakeSolver(FakeResult(value=value))
        solution = program.solve(np.array([1.0, 1.0]), np.array([0.5, 0.5 if delta else 0.0]))
        assert solution.status == "ok" and solution.delta == delta
    a = np.array([1.0, 1.0, 2.0])
    assert ClpScalingLp().solve(a, np.array([0.0, 6.084170934218992e-09, 0.5])).delta == 0.0


def test_normalised_bounds_that_are_nan_or_negative_give_zero():
    for bounds in ([0.5, np.nan], [-0.1, 0.5]):
        solution = ClpScalingLp().solve_normalised(np.array(bounds))
        assert solution.delta == 0.0 and "NaN" in solution.status


class FakeResult:
    def __init__(self, success=True, value=0.5, status=None):
        from pydrake.solvers import SolutionResult

        self._success, self._value = success, value
        self._status = status if status is not None else SolutionResult.kSolutionFound

    def is_success(self):
        return self._success

    def get_solution_result(self):
        return self._status

    def GetSolution(self, *_):
        return np.array([self._value])


class FakeSolver:
    def __init__(self, result=None, error=None):
        self.result, self.error = result, error

    def Solve(self, _):
        if self.error:
            raise self.error
        return self.result


@pytest.mark.parametrize(
    "solver",
    [
        FakeSolver(error=RuntimeError("Clp crashed")),
        FakeSolver(FakeResult(success=False)),
        FakeSolver(FakeResult(status="infeasible")),  # Clp then returns an arbitrary x
        FakeSolver(FakeResult(value=np.nan)),
        FakeSolver(FakeResult(value=1.5)),
        FakeSolver(FakeResult(value=-0.5)),
        FakeSolver(FakeResult(value=0.9)),  # breaks the row delta <= 0.5
    ],
)
def test_solver_failures_give_zero(solver):
    program = ClpScalingLp()
    program._solver = solver
    solution = program.solve(np.array([1.0]), np.array([0.5]))
    assert solution.delta == 0.0 and solution.status != "ok"


def test_unknown_solver_is_refused():
    with pytest.raises(ValueError, match="solver"):
        solve_scaling_lp([1.0], [1.0], 1.0, "gurobi")
