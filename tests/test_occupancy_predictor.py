"""OccupancyPredictor: periodic prediction, horizon from the measurement age, fail safe."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from hrc_drake.human import HumanConfigurations, HumanModel, Occupancy, predict_occupancy
from hrc_drake.human.polytope import grid_slice_times
from hrc_drake.systems.occupancy_predictor import OccupancyPredictor

MODEL = HumanModel()
TS, PERIOD = 0.5, 0.04


def neutral(x=0.0):
    p = np.zeros(12)
    p[0] = x
    p[7] = p[11] = np.pi
    return p


def run(poses, until=0.0, system=None):
    """Simulate with ``poses`` fixed on the input; return system, context after ``until``."""
    system = system or OccupancyPredictor(MODEL, TS, PERIOD)
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    system.get_input_port(0).FixValue(context, poses)
    simulator.AdvanceTo(until)
    return system, context


def outputs(system, context):
    occupancy = system.GetOutputPort("occupancy").Eval(context)
    horizon = system.GetOutputPort("horizon").Eval(context)[0]
    return occupancy, horizon


def test_ports_and_initial_prediction():
    poses = HumanConfigurations(np.array([neutral()]), np.array([0.0]), ("worker",))
    system, context = run(poses)
    assert system.get_input_port(0).get_name() == "measured_configurations"
    occupancy, horizon = outputs(system, context)
    assert occupancy.valid and len(occupancy.polytopes) == 7
    assert horizon == pytest.approx(TS + PERIOD)
    assert occupancy.horizon == pytest.approx(TS + PERIOD)
    assert {q.human for q in occupancy.polytopes} == {"worker"}
    expected = predict_occupancy(MODEL, neutral(), TS + PERIOD, human="worker")
    for a, b in zip(occupancy.polytopes, expected, strict=True):
        np.testing.assert_array_equal(a.vertices, b.vertices)


def test_horizon_grows_with_the_age_of_each_measurement():
    poses = HumanConfigurations(np.array([neutral(), neutral(3.0)]), np.array([0.1, 0.2]))
    system, context = run(poses, until=0.41)
    occupancy, horizon = outputs(system, context)
    # The last update ran at t = 0.40 (a multiple of the period): ages 0.3 and 0.2.
    assert horizon == pytest.approx(TS + 0.3 + PERIOD)
    first = predict_occupancy(MODEL, neutral(), TS + 0.3 + PERIOD, human=0)
    second = predict_occupancy(MODEL, neutral(3.0), TS + 0.2 + PERIOD, human=1)
    for a, b in zip(occupancy.polytopes, first + second, strict=True):
        assert a.human == b.human
        np.testing.assert_allclose(a.vertices, b.vertices)


def test_empty_cell_is_valid_and_empty():
    system, context = run(HumanConfigurations(), until=0.1)
    occupancy, horizon = outputs(system, context)
    assert occupancy.valid and occupancy.polytopes == () and horizon == 0.0


@pytest.mark.parametrize(
    "poses",
    [
        HumanConfigurations.invalid(),
        HumanConfigurations(np.array([neutral()]), np.array([5.0])),  # from the future
        HumanConfigurations(np.array([np.full(12, np.nan)]), np.array([0.0])),  # NaN configuration
    ],
)
def test_bad_poses_give_invalid_occupancy(poses):
    system, context = run(poses, until=0.1)
    occupancy, _ = outputs(system, context)
    assert occupancy == Occupancy.invalid()


def test_measurement_slightly_ahead_of_the_clock_is_tolerated():
    system = OccupancyPredictor(MODEL, TS, PERIOD)
    occupancy = system.predict(HumanConfigurations(np.array([neutral()]), np.array([1.0005])), 1.0)
    assert occupancy.valid and occupancy.horizon == pytest.approx(TS + PERIOD)


def test_unconnected_input_is_fail_safe():
    system = OccupancyPredictor(MODEL, TS, PERIOD)
    simulator = Simulator(system)
    simulator.AdvanceTo(0.1)
    occupancy, _ = outputs(system, simulator.get_context())
    assert not occupancy.valid


def test_state_changes_only_at_updates():
    system = OccupancyPredictor(MODEL, TS, PERIOD)
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    port = system.get_input_port(0)
    port.FixValue(context, HumanConfigurations(np.array([neutral()]), np.array([0.0])))
    simulator.AdvanceTo(0.05)
    assert system.GetOutputPort("occupancy").Eval(context).valid
    port.FixValue(context, HumanConfigurations.invalid())
    assert system.GetOutputPort("occupancy").Eval(context).valid  # held until the next update
    simulator.AdvanceTo(0.09)  # passes the update at t = 0.08
    assert not system.GetOutputPort("occupancy").Eval(context).valid


def test_bad_construction_raises():
    with pytest.raises(ValueError, match="stopping_time"):
        OccupancyPredictor(MODEL, 0.0, PERIOD)
    with pytest.raises(ValueError, match="period"):
        OccupancyPredictor(MODEL, TS, -1.0)
    with pytest.raises(ValueError, match="base_model"):
        OccupancyPredictor(MODEL, TS, PERIOD, base_model="teleport")


def test_construction_loads_the_compiled_sweep():
    """A fresh process: after building the system the sweep's kernels are compiled, so the
    first update of a real-time run does not stall (~0.3 s) on loading them; and a
    read-only configuration (a row of the frozen measured poses) needs no other version
    (it did: loading it stalled the first live prediction by 73-90 ms)."""
    import subprocess
    import sys

    script = (
        "import numpy as np\n"
        "from hrc_drake.human import HumanModel\n"
        "from hrc_drake.human import sweep\n"
        "from hrc_drake.human.occupancy import predict_occupancy_slices\n"
        "from hrc_drake.systems.occupancy_predictor import OccupancyPredictor\n"
        "assert not sweep.predict_slices.signatures\n"
        "OccupancyPredictor(HumanModel(), stopping_time=0.5, period=0.02)\n"
        "assert len(sweep.predict_slices.signatures) == 1\n"
        "p = np.zeros(12)\n"
        "p[[7, 11]] = np.pi\n"
        "p.flags.writeable = False\n"
        "predict_occupancy_slices(HumanModel(), p, [0.1, 0.2])\n"
        "assert len(sweep.predict_slices.signatures) == 1, sweep.predict_slices.signatures\n"
    )
    subprocess.run([sys.executable, "-c", script], check=True, timeout=600)


def test_models_of_past_calibrations_are_released():
    """A live run builds a model per calibrated body and margin; the prediction's caches
    must not keep every one alive (a 30-minute soak grew by 50 MB before)."""
    import gc
    import weakref

    from hrc_drake.human.model import BodyDimensions
    from hrc_drake.human.occupancy import predict_occupancy

    p = np.zeros(12)
    p[[7, 11]] = np.pi
    first = HumanModel(BodyDimensions(), margin=0.01)
    predict_occupancy(first, p, 0.3)
    released = weakref.ref(first)
    del first
    for k in range(40):  # later calibrations
        predict_occupancy(HumanModel(BodyDimensions(), margin=0.02 + 0.01 * k), p, 0.3)
    gc.collect()
    assert released() is None


def test_slice_times_lie_on_a_grid_of_the_clock():
    assert np.allclose(grid_slice_times(0.0, 0.5, 0.1), [0.1, 0.2, 0.3, 0.4, 0.5])
    assert np.allclose(grid_slice_times(0.03, 0.53, 0.1), [0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    assert np.allclose(grid_slice_times(0.1 + 1e-12, 0.6 - 1e-12, 0.1), [0.2, 0.3, 0.4, 0.5,
                                                                          0.6])
    assert np.allclose(grid_slice_times(0.01, 0.02, 0.1), [0.1])
    for bad in ((0.5, 0.5, 0.1), (0.0, np.inf, 0.1), (0.0, 0.5, 0.0)):
        with pytest.raises(ValueError):
            grid_slice_times(*bad)


def test_consecutive_predictions_share_their_slice_times():
    """Every slice time of a prediction still ahead at the next update is one of the next
    prediction's (on the grid), the whole horizon's included; relative times would all
    move one period later."""
    system = OccupancyPredictor(MODEL, TS, 1 / 30, slices=6)
    poses = HumanConfigurations(np.array([neutral(2.0)]), np.array([0.0]), ("worker",))
    whole = TS + 1 / 30
    earlier = None
    for update in range(12):
        now = update / 30
        occupancy = system.predict(poses, now)
        times = np.array([s.time for s in occupancy.slices])
        assert len(times) in (6, 7) and np.all(times > now)
        assert occupancy.polytopes is occupancy.slices[-1].polytopes
        assert whole - 1e-9 <= times[-1] - now < whole + whole / 6
        if earlier is not None:
            ahead = earlier[earlier > now + 1e-9]
            assert np.all(np.min(np.abs(ahead[:, None] - times[None]), axis=1) < 1e-9)
        earlier = times

