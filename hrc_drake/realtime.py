"""Process settings for a real-time loop: one BLAS/OpenMP thread, and no GC in the step.

Why one thread: the control step's linear algebra is small (6-joint Jacobians, a few
hundred vertices); with numpy's default BLAS threads each call wakes a thread pool that
competes for the 2 cores with the receiver, the IRC5 link and the perception thread. On
this machine that made the runner's control period p99 47-49 ms against 10-11 ms with
one thread (issue 15). The BLAS and OpenMP libraries read these variables once, when
they load, so :func:`pin_threads` must run before numpy is first imported: the
``hrc-drake run`` and ``hrc-drake loopback`` entries call it first thing
(``hrc_drake.cli``). In a notebook or a script, call it in the first cell, before any
``import numpy`` (or set the variables in the shell: ``OPENBLAS_NUM_THREADS=1
OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 jupyter notebook``). ``hrc-drake simulate`` does not
need it (it does not run against the wall clock) but is not hurt by it either.
"""

import gc
import math
import os
import sys
import threading
import time
from contextlib import contextmanager

THREAD_VARIABLES = (
    "OPENBLAS_NUM_THREADS",
    "OMP_NUM_THREADS",
    "MKL_NUM_THREADS",
    "NUMEXPR_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
    "NUMBA_NUM_THREADS",
)


def pin_threads(count: int = 1) -> bool:
    """Set the BLAS/OpenMP/numba thread counts to ``count`` where the caller did not.

    Returns False (and changes nothing) when numpy is already imported: its BLAS has
    read its setting by then, so the caller must set the variables earlier.
    """
    if "numpy" in sys.modules:
        return False
    for name in THREAD_VARIABLES:
        os.environ.setdefault(name, str(count))
    return True


_PACKAGE = os.path.dirname(os.path.abspath(__file__))


class StepGate:
    """Tells background threads when the control step runs, so they keep out of it.

    Python threads share one interpreter lock: a perception thread computing while the
    control step runs takes the lock from it every switch interval, and if the OS
    deschedules that thread while it holds the lock (a shared 2-core machine), the step
    waits for it. Measured with the threads merely waiting for the step to end before each
    chunk of work: step p99 27 ms. So a background thread calls :meth:`hold_off_steps`
    once, first thing: from then on, whenever it enters a function of this package (or
    this package's code calls a C function) while a step runs or less than ``guard``
    seconds before the next one is due, it waits, not holding the lock, until that step
    is over. It only ever waits in this package's own frames, never inside the standard
    library or a library holding a lock of its own (``logging``'s, an import lock), so it
    cannot block the step on a lock; ``LatestSlot`` takes none. The runner marks each step
    with :meth:`stepping`, which announces the next; :meth:`next_step_at` announces one
    directly. Outside a runner the gate is always open.
    """

    def __init__(self, guard: float = 2e-3, clock=time.perf_counter):
        self._idle = threading.Event()
        self._idle.set()
        self._ended = threading.Condition()
        self.steps_ended = 0  # a plain attribute: reading it is no call the gate sees
        self._wakes = 0
        self.closed = False
        self.guard = guard
        self._clock = clock
        self._next = math.inf  # clock time the next step is due

    @contextmanager
    def stepping(self, next_step: float = math.inf):
        """Within: a step runs. ``next_step``: the clock time the next step is due, in force
        from this step's end (so that no moment between the two is left unannounced)."""
        self.closed = True
        self._idle.clear()
        try:
            yield
        finally:
            self.closed = False
            self._next = next_step
            with self._ended:
                self.steps_ended += 1
                self._ended.notify_all()
            self._idle.set()

    def next_step_at(self, when: float) -> None:
        """The next step is due at clock time ``when`` (the runner, after each step; inf:
        no step due, the loop is over, which ends every :meth:`wait_step_end`)."""
        self._next = when
        if when == math.inf:
            self.wake_all()

    def quiet_time(self) -> float:
        """s until the guard before the next step (0 while a step runs; inf outside a
        runner's loop): how long a held-off thread may block in a call (``select``) that
        would wake it, and take the interpreter lock, when it returns."""
        if self.closed:
            return 0.0
        return max(self._next - self.guard - self._clock(), 0.0)

    def wait_step_end(self, timeout: float, seen: int) -> None:
        """Until a step ends after the ``seen``-th (``steps_ended`` as the caller read it),
        or :meth:`wake_all`; outside a runner's loop (no step running or due) at most
        ``timeout`` s. A background thread waiting for work the step hands it waits here,
        so that nothing in the step has to wake it (a wake-up takes the interpreter lock
        from the step; the runner's end of step wakes it, outside the step's time)."""
        with self._ended:
            wakes = self._wakes
            while self.steps_ended == seen and self._wakes == wakes:
                if not (self.closed or self._next < math.inf):
                    self._ended.wait(timeout)
                    return
                self._ended.wait()

    def wake_all(self) -> None:
        """End every :meth:`wait_step_end` now (e.g. to close a background thread)."""
        with self._ended:
            self._wakes += 1
            self._ended.notify_all()

    def wait_idle(self, timeout: float | None = None) -> bool:
        return self._idle.wait(timeout)

    def _wait_past_next_step(self) -> None:
        steps = self.steps_ended
        with self._ended:
            while self.steps_ended == steps and (self.closed or self._clock() >= self._next
                                            - self.guard):
                self._ended.wait(0.05)

    def hold_off_steps(self) -> None:
        """Make the calling thread wait at its next call into this package during a step,
        or just before one."""
        clock, package = self._clock, _PACKAGE

        def wait_for_step(frame, event, arg):
            if ((self.closed or clock() >= self._next - self.guard)
                    and frame.f_code.co_filename.startswith(package)):
                self._wait_past_next_step()

        sys.setprofile(wait_for_step)


STEP_GATE = StepGate()
"""The process's gate: the runner's loop closes it during each step."""

SWITCH_INTERVAL = 5e-4
"""s: how long the interpreter lets a thread hold its lock while another waits (Python's
default is 5 ms). The runner sets it so that a control step woken from its sleep gets the
lock from a perception thread within 0.5 ms, not 5 ms."""


class LatestSlot:
    """The newest value one thread published for another; older values are dropped.

    ``put`` and ``get`` never wait: each is one attribute store or load, atomic under
    the interpreter lock, so no lock is needed (and none can be held by a thread that
    :meth:`StepGate.hold_off_steps` makes wait). Publish immutable values (or values
    the publisher no longer changes).
    """

    def __init__(self, value=None):
        self._value = value

    def put(self, value) -> None:
        self._value = value

    def get(self):
        return self._value


@contextmanager
def realtime_priority(priority: int):
    """Within: the calling thread under ``SCHED_FIFO`` at ``priority`` (1-99), restored on
    exit; 0: unchanged. The background threads keep the ordinary scheduler.

    On a PC shared with other work the step's wall time is mostly the OS's: measured with
    ``hrc-drake loopback`` on this 2-core machine shared with other jobs (load average
    4-8), step p99 4.4-4.5 ms and no deadline missed with ``--realtime-priority 10``,
    against 11.7-13.7 ms (0-1 missed) without, alternated in one session (later, on a
    slower host: 4.8-7.1 ms and still none missed, against 8.6-11.7 ms). Needs
    ``CAP_SYS_NICE`` (root, or ``setcap cap_sys_nice+ep`` on the Python binary); without
    it a RuntimeError says so.
    """
    if priority == 0:
        yield
        return
    thread = 0  # Linux: the calling thread
    policy, parameters = os.sched_getscheduler(thread), os.sched_getparam(thread)
    try:
        os.sched_setscheduler(thread, os.SCHED_FIFO, os.sched_param(priority))
    except PermissionError as error:
        raise RuntimeError(
            f"hardware.realtime_priority {priority}: the real-time scheduler needs "
            "CAP_SYS_NICE (run as root, or `setcap cap_sys_nice+ep` the Python binary), or "
            "set realtime_priority: 0") from error
    try:
        yield
    finally:
        os.sched_setscheduler(thread, policy, parameters)


@contextmanager
def gc_outside_steps():
    """Within: no automatic garbage collection, and what exists on entry frozen; the
    runner calls :func:`collect_garbage` between steps, in the slack before the next
    deadline.

    Python's collector otherwise runs whenever allocations pass a threshold, i.e. at a
    random point inside a control step (or in a perception thread, holding the
    interpreter lock). Measured on the loopback runner (1000 periods): young collections
    up to 8 ms, and a full one of the whole heap (Drake, numba, the path tables) 88-211
    ms, which no slack can absorb. So on entry one full collection, then ``gc.freeze``:
    the heap built so far is never scanned again, and a full collection later scans only
    what the run made since. Reference counting still frees everything not in a cycle.
    """
    enabled = gc.isenabled()
    gc.disable()
    gc.collect()
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()
        if enabled:
            gc.enable()


def collect_garbage() -> None:
    """One collection, of the generation Python's own schedule would collect now (its
    thresholds, ``gc.get_threshold``); none when too few objects were made."""
    count, threshold = gc.get_count(), gc.get_threshold()
    if count[0] < threshold[0]:
        return
    generation = 0
    if count[1] >= threshold[1]:
        generation = 2 if count[2] >= threshold[2] else 1
    gc.collect(generation)
