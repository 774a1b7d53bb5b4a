"""Scripts run in a child process, so that an abort there fails one test, not the session.

Drake aborts the whole process when a Meshcat is destroyed outside the thread that made it;
the tests that guard against that run the risky sequence here.
"""

import subprocess
import sys

_COLLECT_IN_ANOTHER_THREAD = """
import gc as _gc, threading as _threading
_collector = _threading.Thread(target=_gc.collect)
_collector.start()
_collector.join()
print("alive")
"""


def assert_survives_collection_in_another_thread(script: str) -> None:
    """Run ``script``, then a garbage collection in another thread, in a child process; fail
    with the child's stderr unless it exits 0 having printed "alive"."""
    run = subprocess.run([sys.executable, "-c", script + _COLLECT_IN_ANOTHER_THREAD],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0 and "alive" in run.stdout, run.stderr[-2000:]
