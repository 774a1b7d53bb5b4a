import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_irc5_simulated import cyclic_path

from hrc_drake.robot.projection import PathProjector, _tie_break

CYCLE = 4.0
PATH = cyclic_path(CYCLE)  # out and back: q(t) = q(CYCLE - t)
PROJECTOR = PathProjector(PATH)


def q_at(tau: float) -> np.ndarray:
    return PATH.value(tau).ravel()


def cyclic_gap(a: float, b: float) -> float:
    return abs((a - b + 0.5 * CYCLE) % CYCLE - 0.5 * CYCLE)


@given(tau=st.floats(0.0, CYCLE, exclude_max=True), drift=st.floats(-0.3, 0.3))
@settings(deadline=None, max_examples=200)
def test_recovers_tau_near_the_hint(tau, drift):
    hint = tau + drift
    result = PROJECTOR.project(q_at(tau), tau_hint=hint)
    assert result.local
    assert result.distance < 1e-5

    # Of the points with these joints, the one nearest the hint (ahead preferred) is
    # chosen: the true one unless its mirror image is as near to the hint.
    def preference(t):
        return _tie_break((t - hint + CYCLE / 2) % CYCLE - CYCLE / 2)

    assert preference(result.tau) <= preference(tau) + 1e-15
    if preference(CYCLE - tau) > 1.5 * preference(tau) + 1e-12:
        assert cyclic_gap(result.tau, tau) < 1e-4


@given(tau=st.floats(0.05, CYCLE - 0.05))
@settings(deadline=None, max_examples=100)
def test_out_and_back_is_resolved_by_the_hint(tau):
    mirror = CYCLE - tau
    if cyclic_gap(tau, mirror) < 0.5:
        return  # at the turning points both branches coincide
    result = PROJECTOR.project(q_at(tau), tau_hint=tau + 0.1)
    assert cyclic_gap(result.tau, tau) < 1e-4
    result = PROJECTOR.project(q_at(tau), tau_hint=mirror - 0.1)
    assert cyclic_gap(result.tau, mirror) < 1e-4


@given(tau=st.floats(0.0, CYCLE, exclude_max=True))
@settings(deadline=None, max_examples=100)
def test_without_a_hint_finds_a_point_with_the_same_joints(tau):
    result = PROJECTOR.project(q_at(tau))
    assert not result.local
    assert result.distance < 1e-5
    assert PATH.start_time() <= result.tau < PATH.end_time()


def test_falls_back_to_the_whole_path_when_the_hint_is_far():
    narrow = PathProjector(PATH, window=0.5)
    result = narrow.project(q_at(1.0), tau_hint=2.0)  # 1.0 and its mirror 3.0 are 1 s away
    assert not result.local and result.distance < 1e-5


def test_reports_the_distance_of_a_configuration_off_the_path():
    result = PROJECTOR.project(q_at(1.0) + 0.1, tau_hint=1.0)
    assert result.distance > 0.1


def test_rejects_bad_input():
    with pytest.raises(ValueError, match="q must be 6"):
        PROJECTOR.project(np.zeros(5))
    with pytest.raises(ValueError, match="q must be 6"):
        PROJECTOR.project(np.full(6, np.nan))
    with pytest.raises(ValueError, match="projection.spacing"):
        PathProjector(PATH, spacing=0.0)


def test_at_a_turning_point_the_robot_is_taken_to_move_forward():
    # q(0.01) = q(-0.01): the hint sits on the turning point, equally near both.
    result = PROJECTOR.project(q_at(0.01), tau_hint=0.0)
    assert cyclic_gap(result.tau, 0.01) < 1e-4
    result = PROJECTOR.project(q_at(CYCLE / 2 + 0.01), tau_hint=CYCLE / 2)
    assert cyclic_gap(result.tau, CYCLE / 2 + 0.01) < 1e-4


def test_the_same_joints_and_hint_again_give_the_same_projection_without_a_search():
    projector = PathProjector(PATH)
    q = np.asarray(PATH.value(2.3)).reshape(-1)
    first = projector.project(q, 2.2)
    searched = []
    search = projector._project
    projector._project = lambda *args: searched.append(args) or search(*args)  # a search shows
    assert projector.project(q.copy(), 2.2) is first and not searched
    moved = projector.project(q + 1e-6, 2.2)  # other joints: searched again
    assert searched and moved is not first
