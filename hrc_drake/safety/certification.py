"""The speed scaling as a certificate: the motion a command leads to, checked in time.

Each control step asks: if the robot is commanded ``delta`` now and 0 after, does it
stay clear of everyone for as long as it moves? The motion is the braking model's
(`hrc_drake.robot.braking.StopProfile`): the overrides already in the controller's
delay line, then ``delta`` for one period, then the ramp to rest; no constraint assumes
that the new command acts at once. Where the robot goes is the path itself (the
path table, `hrc_drake.robot.path_sweep`), and how far each segment may travel towards
a polytope is its separating-plane slack (`hrc_drake.safety.separation`).

Semantics (``semantics``):

- ``"stop_before_contact"`` (ISO/TS 15066 5.5.4, speed and separation monitoring):
  the occupancy comes in time slices ``O_k``, everything the humans can reach by time
  ``t_k``. While the robot moves between ``t_{k-1}`` and ``t_k`` it must stay clear of
  ``O_k``, and it must be at rest by the last ``t_K``. A robot at rest may be reached.
- ``"keep_out"`` (the paper): as long as the robot moves it stays clear of the
  occupancy of the whole horizon (the last slice).

Static obstacles of the cell bound the whole motion. Every constraint is monotone in
``delta`` (a larger command never moves the robot less or stops it sooner), so each
gives a bound ``delta <= b`` and the largest certified command is the smallest bound
(the LP (25) over these rows; `ClpScalingLp` or the closed form). When no command is
certified, not even 0, the result is 0 anyway: that is the stop certified at the step
before (its slices still hold), so a certified fall-back always exists.

Optionally (``slow_down_time``) each slow-down is also planned as our own, slower
descent to rest, certified the same way against slices predicted further ahead; the
command then follows that descent, never above the controller-stop certificate
(`MotionCertifier.command`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from hrc_drake.robot.braking import BOUND_ROUNDING, BrakingConfig
from hrc_drake.robot.path_sweep import PathSweepTable
from hrc_drake.safety.config import SEMANTICS
from hrc_drake.safety.distance import as_vertices
from hrc_drake.safety.lp import SOLVERS, ClpScalingLp
from hrc_drake.safety.scaling import ScalingResult
from hrc_drake.safety.separation import certify_step

#: Index of the static obstacles' group in `SlicedObstacles.group`.
STATIC = -1


class SlicedObstacles:
    """The polytopes of one occupancy update, stacked once for every control step.

    ``slices`` is a sequence of ``(time, polytopes)`` with increasing absolute times (s):
    slice k holds everything the humans can reach up to ``time``; every slice lists the
    same limbs in the same order (index ``j`` of one slice is the same limb in all).
    ``static`` are the cell's obstacles. ``group`` (P,) gives each stacked polytope's
    slice (``STATIC`` for the cell's), ``index`` its index within its slice (static ones
    after the slice's polytopes, as the `SpeedScaling` binding output counts them).
    ``whole`` is the slice of the whole stopping horizon (the last unless slices for a
    planned slow-down follow it), the one ``min_distance`` is measured to.
    """

    def __init__(self, slices: Sequence, static: Sequence = (), whole: int = -1):
        self.times = np.array([float(time) for time, _ in slices])
        if self.times.size and not np.all(np.diff(self.times) > 0.0):
            raise ValueError(f"slice times must increase, got {self.times.tolist()}")
        layers = [tuple(polytopes) for _, polytopes in slices]
        sizes = {len(polytopes) for polytopes in layers}
        if len(sizes) > 1:
            raise ValueError(f"every slice must hold the same polytopes, got sizes {sizes}")
        per_slice = self.per_slice = sizes.pop() if sizes else 0
        static = tuple(static)
        polytopes = [polytope for layer in layers for polytope in layer] + list(static)
        moving = len(layers) * per_slice  # the slices' polytopes come first, then the cell's
        arrays = [getattr(polytope, "vertices", polytope) for polytope in polytopes]
        if not all(type(a) is np.ndarray and a.dtype == np.float64 and a.ndim == 2
                   and a.shape[1] == 3 and a.shape[0] >= 1 for a in arrays):
            arrays = [as_vertices(polytope, f"slice {i // per_slice}[{i % per_slice}]"
                                  if i < moving else f"slice {STATIC}[{i - moving}]")
                      for i, polytope in enumerate(polytopes)]
        self.count = len(arrays)
        self.group = np.concatenate([np.repeat(np.arange(len(layers)), per_slice),
                                     np.full(len(static), STATIC)]).astype(np.int64)
        self.index = np.concatenate([np.tile(np.arange(per_slice), len(layers)),
                                     per_slice + np.arange(len(static))]).astype(np.int64)
        sizes = np.fromiter((a.shape[0] for a in arrays), dtype=np.int64, count=self.count)
        self.sizes = sizes
        self.starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        # C order always: numpy keeps Fortran order when every input has it, and the kernel
        # would then load another compiled version of itself inside a control step (a
        # 36-47 ms stall, the loopback's two missed deadlines, when the first worker came).
        self.vertices = (np.ascontiguousarray(np.concatenate(arrays)) if arrays
                         else np.zeros((0, 3)))
        self.finite = bool(np.all(np.isfinite(self.vertices)))
        if arrays and self.finite:
            self.low = np.minimum.reduceat(self.vertices, self.starts, axis=0)
            self.high = np.maximum.reduceat(self.vertices, self.starts, axis=0)
        else:
            self.low = self.high = np.zeros((self.count, 3))
        #: [begin, end) of each slice's polytopes and of the static ones (``STATIC``): the
        #: stacking keeps each group together.
        self.ranges = {k: ((k * per_slice, (k + 1) * per_slice) if per_slice else (0, 0))
                       for k in range(len(layers))}
        self.ranges[STATIC] = (moving, self.count) if static else (0, 0)
        if not self.per_slice:  # nobody in the cell: no slice constrains the motion
            self.times = np.zeros(0)
        if not -len(slices) <= whole < max(len(slices), 1):
            raise ValueError(f"whole must index one of the {len(slices)} slices, got {whole}")
        self.whole = whole % self.times.size if self.times.size else STATIC
        #: The polytopes ``min_distance`` is measured to, as [begin, end) arrays: the whole
        #: stopping horizon's slice and the cell's (stacked after the last slice).
        distance = [self.ranges[self.whole]]
        if self.whole == self.times.size - 1:
            distance = [(distance[0][0], self.count)]
        elif self.whole != STATIC:
            distance.append(self.ranges[STATIC])
        self.distance_ranges = tuple(np.array([r[i] for r in distance], dtype=np.int64)
                                     for i in (0, 1))
        #: Each slice's [begin, end) as arrays, for the kernel.
        self.slice_ranges = tuple(
            np.array([self.ranges[k][i] for k in range(self.times.size)], dtype=np.int64)
            for i in (0, 1))


class MotionCertifier:
    """The largest certified speed scaling of one control step (module docstring).

    ``table`` is the path's `PathSweepTable`, ``clearance`` (m,) each segment's
    (radius + margin), ``braking`` the controller's response, ``period`` the control
    period, ``semantics`` one of `SEMANTICS`, ``solver`` "clp" or "closed_form".
    ``slow_down_time`` (s, 0: off; else above ``braking.stop_time``): plan every
    slow-down as our own descent to rest over that time (`command`).
    """

    def __init__(self, table: PathSweepTable, clearance, braking: BrakingConfig,
                 period: float, semantics: str = "stop_before_contact",
                 solver: str = "closed_form", slow_down_time: float = 0.0):
        if semantics not in SEMANTICS:
            raise ValueError(f"semantics must be one of {SEMANTICS}, got {semantics!r}")
        if solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
        if not (math.isfinite(period) and period > 0.0):
            raise ValueError(f"period must be > 0, got {period!r}")
        braking.validate("braking")
        if slow_down_time and not (math.isfinite(slow_down_time)
                                   and slow_down_time > braking.stop_time):
            raise ValueError(f"slow_down_time must exceed the braking's stop_time "
                             f"({braking.stop_time!r} s), got {slow_down_time!r}")
        if slow_down_time and semantics != "stop_before_contact":
            raise ValueError("slow_down_time needs the semantics 'stop_before_contact'")
        #: The planned descent as a controller that ramps down over ``slow_down_time``:
        #: once commanded, our own descent is what the controller applies (it is slower
        #: than the controller's own ramp, so the ramp never cuts it short).
        self.plan = (BrakingConfig(braking.latency, float(slow_down_time), braking.resume_time)
                     if slow_down_time else None)
        self.table = table
        self.clearance = np.asarray(clearance, dtype=float)
        self.braking = braking
        self.period = float(period)
        self.semantics = semantics
        self.solver = solver
        self._lp = ClpScalingLp() if solver == "clp" else None
        self._memory = np.zeros((0, 0, 3))
        self._pairs = None
        self._rows = np.empty(0)
        self._pair_segment = self._pair_polytope = np.empty(0, dtype=np.int64)
        self.segment_count = self.clearance.size
        if table.samples.shape[0] != 2 * self.segment_count:
            raise ValueError("the path table and the clearances disagree on the segments")

    def command(self, now: float, tau: float, ends: np.ndarray, applied: float, pending,
                command: float, obstacles: SlicedObstacles, stopped: bool,
                restart_delay: float, rise: float = np.inf) -> ScalingResult:
        """This step's command, with the hysteresis (paper Sec. V) after a stop.

        While the robot runs, any certified delta is taken (a slow-down, not a stop). Once
        the command has been 0 (``stopped``), it rises again only when the restart is also
        certified had it begun ``restart_delay`` (s) later: the same motion after that many
        more zero commands in the controller's delay line. The restart's first moments then
        meet no slice that was not checked before it began, whatever the phase of the slice
        grid (the next slice reaches further by a whole spacing), so it does not restart
        and stop again at the sensor rate. Arguments as `certify`.
        """
        pairs = self._reset_pairs(obstacles) if isinstance(obstacles, SlicedObstacles) else None
        if stopped and command <= 0.0 and restart_delay > 0.0:
            waits = np.zeros(max(1, math.ceil(restart_delay / self.period - 1e-9)))
            later = self.certify(now, tau, ends, applied,
                                 np.concatenate((np.asarray(pending, dtype=float).reshape(-1),
                                                 waits)),
                                 command, obstacles, rise, pairs=pairs)
            if not later.delta > 0.0:
                return ScalingResult(0.0, later.min_distance, later.binding,
                                     "held by the hysteresis", later.binding_slice)
        result = self.certify(now, tau, ends, applied, pending, command, obstacles, rise,
                              pairs=pairs)
        if self.plan is None or not result.delta > 0.0:
            return result
        return self._follow_plan(result, now, tau, ends, applied, pending, command, obstacles,
                                 rise, pairs)

    def _follow_plan(self, certified: ScalingResult, now, tau, ends, applied, pending,
                     command, obstacles, rise, pairs) -> ScalingResult:
        """The certified command, lowered to the planned slow-down where that asks for less.

        The plan: ``delta`` now, then a descent to rest at ``1 / slow_down_time`` per
        second. Its largest certified ``delta`` (against every slice, the plan slices
        included) is taken, but never less than last step's command less one period of
        descent: a plan once begun is followed down, not dropped in a jump. Only ever
        lowers ``certified`` (the controller-stop certificate), so it cannot make a
        command less safe; its rows are solved in closed form (the LP's exact solution:
        a policy needs no second solver).
        """
        planned = self.certify(now, tau, ends, applied, pending, command, obstacles, rise,
                               stop=self.plan, closed_form=True, pairs=pairs)
        descent = command - self.period / self.plan.stop_time
        delta = min(certified.delta, max(planned.delta, descent))
        if delta >= certified.delta:
            return certified
        binding = planned if planned.delta >= descent else certified
        return ScalingResult(max(delta, 0.0), certified.min_distance, binding.binding,
                             "slowing down as planned", binding.binding_slice)

    def certify(self, now: float, tau: float, ends: np.ndarray, applied: float, pending,
                command: float, obstacles: SlicedObstacles, rise: float = np.inf,
                extra_clearance: float = 0.0, stop: BrakingConfig | None = None,
                closed_form: bool = False, pairs=None) -> ScalingResult:
        """The largest certified ``delta`` in [0, 1] at clock time ``now``.

        ``tau`` is the path parameter now, ``ends`` (2m, 3) the segments' end points there
        ([r_a; r_b]), ``applied`` the override applied this period, ``pending`` the
        commands in the controller's delay line (oldest first), ``command`` the command it
        reads this period (the last step's result). ``rise`` bounds how far delta may rise
        above ``command`` in one step (smooth resumption); a command below the slowest
        override the ramp allows next (`StopProfile.lo`) moves the robot as that one
        does, so the rise counts from there. ``extra_clearance`` (m) is added to every
        segment's clearance (the hysteresis asks with a margin). ``stop`` is how the motion
        ends after ``delta`` (default: the controller's own stop, ``braking``; the
        committed overrides always follow ``braking``); ``closed_form`` skips the LP
        solver; ``pairs`` (`new_pairs`) shares the pairs' distances and separating planes
        between calls with the same ``ends`` and ``obstacles``. ``binding`` names the
        slice's limb (or a static obstacle after the slice's polytopes); the slice is in
        ``binding_slice``; ``status`` is "ok", "at rest" (nothing committed, nothing
        certified above 0), or why delta is 0.
        """
        ends = np.ascontiguousarray(ends, dtype=float)
        pending = np.ascontiguousarray(pending, dtype=float).reshape(-1)
        # One sum: NaN and inf propagate (an overflow to inf is refused too, fail safe).
        if not math.isfinite(now + tau + applied + command + extra_clearance
                             + float(ends.sum()) + float(pending.sum())):
            return ScalingResult.failed("non-finite input")
        if ends.shape != (2 * self.segment_count, 3):
            raise ValueError(f"ends must have shape ({2 * self.segment_count}, 3), "
                             f"got {ends.shape}")
        if not isinstance(obstacles, SlicedObstacles):
            raise TypeError("obstacles must be SlicedObstacles")
        if not obstacles.finite:
            return ScalingResult.failed("non-finite polytope vertices")
        if not rise >= 0.0:
            raise ValueError(f"rise must be >= 0, got {rise!r}")
        try:
            return self._certify(now, tau, ends, applied, pending, command, obstacles, rise,
                                 extra_clearance, stop or self.braking, closed_form, pairs)
        except Exception as error:  # fail safe: any trouble stops the robot
            return ScalingResult.failed(f"error: {type(error).__name__}: {error}")

    def new_pairs(self, obstacles: SlicedObstacles) -> tuple:
        """Room for every (segment, polytope) pair's distance (-1: not computed yet), GJK's
        separating plane and the remembered direction's plane (NaN: not yet), for
        `certify`'s ``pairs``."""
        size = (self.segment_count, obstacles.count)
        return np.full(size, -1.0), np.zeros((*size, 4)), np.full((*size, 4), np.nan)

    def _reset_pairs(self, obstacles: SlicedObstacles) -> tuple:
        """`new_pairs`, kept between steps and reset (allocating them took a tenth of a
        step): this step's segment ends make every earlier distance stale."""
        if self._pairs is None or self._pairs[0].shape[1] != obstacles.count:
            self._pairs = self.new_pairs(obstacles)
        else:
            self._pairs[0].fill(-1.0)
            self._pairs[2].fill(np.nan)
        return self._pairs

    def _memory_for(self, obstacles: SlicedObstacles) -> np.ndarray:
        """The directions that certified furthest, per (segment, polytope), kept from step to
        step (`certify_motion`); any direction is a valid plane, so a new occupancy keeps
        them as first guesses, and only a change in the number of polytopes starts over."""
        size = (self.segment_count, obstacles.count, 3)
        if self._memory.shape != size:
            self._memory = np.zeros(size)
        return self._memory

    def _certify(self, now, tau, ends, applied, pending, command, obstacles, rise, extra,
                 stop, closed_form, pairs):
        table, braking, period = self.table, self.braking, self.period
        exact, planes, recalled = pairs if pairs is not None else self.new_pairs(obstacles)
        size = obstacles.times.size + 2
        if self._rows.shape[0] < size:
            self._rows = np.empty(size)
            self._pair_segment = np.empty(size, dtype=np.int64)
            self._pair_polytope = np.empty(size, dtype=np.int64)
        clearance = self.clearance + extra if extra else self.clearance
        offset = table.offset(tau)
        rows, upper, min_distance = certify_step(
            ends, clearance, table.samples, int(np.floor(offset / table.spacing)),
            table.window_size, table.pad, table.spacing, offset, obstacles.vertices,
            obstacles.starts, obstacles.sizes, obstacles.low, obstacles.high, obstacles.times,
            now, self.semantics == "keep_out", *obstacles.slice_ranges,
            *obstacles.ranges[STATIC], *obstacles.distance_ranges, applied, pending, command,
            period, period / braking.stop_time, period / braking.resume_time,
            period / stop.stop_time, period / stop.resume_time, rise, BOUND_ROUNDING,
            self._rows, self._pair_segment, self._pair_polytope, exact, planes,
            self._memory_for(obstacles), recalled)
        delta, status = self._solve(rows, upper, None if closed_form else self._lp)
        binding, binding_slice = None, -1
        tightest = int(rows.argmin()) if rows.size else 0
        if rows.size and rows[tightest] < upper and rows[tightest] <= delta + 1e-9:
            polytope = self._pair_polytope[tightest]
            if polytope >= 0:
                binding = (int(self._pair_segment[tightest]), int(obstacles.index[polytope]))
                binding_slice = int(obstacles.group[polytope])
        return ScalingResult(delta, float(max(min_distance, 0.0)), binding, status,
                             binding_slice)

    @staticmethod
    def _solve(bounds: np.ndarray, upper: float, lp) -> tuple[float, str]:
        """The LP over the rows ``delta <= bounds`` (``lp``, or None: in closed form); 0
        with a status when none certifies."""
        smallest = float(bounds.min()) if bounds.size else np.inf
        if not smallest >= 0.0:
            return 0.0, "no certified motion: the stop certified before"
        if lp is None:
            return min(upper, smallest), "ok"
        solution = lp.solve_normalised(np.minimum(bounds, 2.0), upper)
        if solution.status != "ok":
            return 0.0, solution.status
        return solution.delta, "ok"
