"""The occupancy predicted in a background thread, off the control step's critical path."""

import threading
import time
from array import array

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from hrc_drake.human.polytope import Occupancy
from hrc_drake.human.poses import HumanConfigurations
from hrc_drake.realtime import STEP_GATE, LatestSlot
from hrc_drake.systems.occupancy_predictor import OccupancyPredictor


class BackgroundOccupancyPredictor(LeafSystem):
    """``OccupancyPredictor``'s ports and contract, the prediction run in its own thread.

    Every ``period`` the update hands the newest ``measured_configurations`` and the clock
    time ``r`` to a worker thread (a :class:`~hrc_drake.realtime.LatestSlot`: nothing waits) and
    takes the newest prediction the worker has finished into state. The worker predicts
    as an ``OccupancyPredictor`` with period ``period + max_lag`` would at ``r``: each
    human's occupancy over ``stopping_time + (r - times[i]) + period + max_lag``, slice
    times absolute (on the clock's fixed grid, up to ``r + stopping_time + period +
    max_lag``: `OccupancyPredictor`). The update uses a
    prediction requested at ``r`` only while ``t - r <= max_lag``; it then covers
    ``[t, t + period + stopping_time]`` like a prediction made in the step at ``t``
    would, so it is sound, larger by what the humans can move in ``max_lag``. An older
    one (the worker fell behind, or died) gives ``Occupancy.invalid()``, which stops the
    robot at once; or, with ``keep_late`` (for the certified speed law, ``rows: plane``),
    it is kept: the certificate reads its absolute slice times and requires the robot at
    rest by the last, so a late prediction is still sound, the motion only more cautious
    as it ages (a worker that died brings the robot to rest by then), instead of a stop
    and restart at each late prediction (measured on loopback with the prediction still
    ~15 ms: 31-34 such stops in 26 s). With the paper's rows (a horizon relative to the
    step) a late prediction is not sound: keep ``keep_late`` False there.

    Timing: a request made at ``r`` is picked up at the next update (``r + period``) if
    the worker finished within a period, so ``max_lag`` must be at least ``period``; the
    default ``2 * period`` lets one prediction spill over into the next period. The
    update does not wake the worker (waking a thread takes the interpreter lock from the
    step): the worker takes the newest request when a control step ends
    (``hrc_drake.realtime.STEP_GATE``; outside a runner it looks every half period), so
    it computes in the slack between steps.

    Run the diagram at wall-clock rate (the runner does): the worker is not part of the
    simulated time. Initialization predicts in the calling thread. :meth:`close` stops
    the worker (also at interpreter exit: it is a daemon).

    .. pydrake_system::

        name: BackgroundOccupancyPredictor
        input_ports:
        - measured_configurations
        output_ports:
        - occupancy
        - horizon
    """

    def __init__(self, model, stopping_time: float, period: float, base_model: str = "unicycle",
                 settings=None, future_tolerance: float = 1e-3, slices: int = 1,
                 max_lag: float | None = None, keep_late: bool = False,
                 plan_horizon: float = 0.0, plan_slices: int = 0, motion=None):
        super().__init__()
        max_lag = 2.0 * period if max_lag is None else float(max_lag)
        if not (np.isfinite(max_lag) and max_lag >= period > 0.0):
            raise ValueError(f"max_lag must be >= period ({period!r}), got {max_lag!r}")
        self.max_lag = max_lag
        self.keep_late = bool(keep_late)
        self.late_updates = 0  # updates that found the newest prediction older than max_lag
        self._predictor = OccupancyPredictor(model, stopping_time, period + max_lag, base_model,
                                             settings, future_tolerance, slices,
                                             plan_horizon, plan_slices, motion)
        self._requests = LatestSlot()
        self._results = LatestSlot()  # (occupancy, request time)
        self._poll = 0.5 * period  # s between looks for a request outside a runner
        self._closed = threading.Event()
        #: s per prediction, for the runner's summary (8 bytes a prediction): wall time
        #: (what it adds to the measurement's age) and this thread's CPU time (the work;
        #: the rest is waiting for the control step, which holds the interpreter)
        self.compute_times = array("d")
        self.cpu_times = array("d")
        self._poses = self.DeclareAbstractInputPort(
            "measured_configurations", AbstractValue.Make(HumanConfigurations())
        )
        self._occupancy = self.DeclareAbstractState(AbstractValue.Make(Occupancy.invalid()))
        self._horizon = self.DeclareDiscreteState(1)
        self.DeclareInitializationUnrestrictedUpdateEvent(self._initialize)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)
        self.DeclareStateOutputPort("occupancy", self._occupancy)
        self.DeclareVectorOutputPort(
            "horizon", BasicVector(1), self._calc_horizon, {self.xd_ticket()}
        )
        self._thread = threading.Thread(target=self._work, name="occupancy", daemon=True)
        self._thread.start()

    def predict(self, poses: HumanConfigurations, now: float) -> Occupancy:
        """What the worker predicts for ``poses`` requested at clock time ``now``, computed
        in the calling thread (``OccupancyPredictor.predict``; no state changed)."""
        return self._predictor.predict(poses, now)

    def close(self) -> None:
        self._closed.set()
        STEP_GATE.wake_all()
        self._thread.join(timeout=1.0)

    def _work(self) -> None:
        STEP_GATE.hold_off_steps()
        done = None
        while not self._closed.is_set():
            seen = STEP_GATE.steps_ended
            request = self._requests.get()
            if request is None or request is done:
                STEP_GATE.wait_step_end(self._poll, seen)  # the update does not wake us
                continue
            done = request
            STEP_GATE.wait_idle()
            poses, now = request
            begin, begin_cpu = time.perf_counter(), time.thread_time()
            occupancy = self._predictor.predict(poses, now)  # fail safe: invalid on errors
            self.compute_times.append(time.perf_counter() - begin)
            self.cpu_times.append(time.thread_time() - begin_cpu)
            self._results.put((occupancy, now))

    def _poses_now(self, context) -> HumanConfigurations:
        try:
            return self._poses.Eval(context)
        except Exception:  # noqa: BLE001 - e.g. an unconnected input: fail safe
            return HumanConfigurations.invalid()

    def _store(self, state, occupancy: Occupancy) -> None:
        state.get_mutable_abstract_state(self._occupancy).set_value(occupancy)
        state.get_mutable_discrete_state(self._horizon).SetFromVector([occupancy.horizon])

    def _initialize(self, context, state):
        now = context.get_time()
        occupancy = self._predictor.predict(self._poses_now(context), now)
        self._results.put((occupancy, now))
        self._store(state, occupancy)

    def _update(self, context, state):
        now = context.get_time()
        self._requests.put((self._poses_now(context), now))  # picked up at the step's end
        result = self._results.get()
        if result is None or now < result[1]:
            occupancy = Occupancy.invalid()  # nothing, or from another run's clock
        elif now - result[1] <= self.max_lag + 1e-9:
            occupancy = result[0]
        else:  # the worker is behind
            self.late_updates += 1
            occupancy = result[0] if self.keep_late else Occupancy.invalid()
        self._store(state, occupancy)

    def _calc_horizon(self, context, output):
        output.SetFromVector(context.get_discrete_state(self._horizon).get_value())
