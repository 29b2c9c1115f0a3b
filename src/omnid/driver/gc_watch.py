"""The garbage collector's pauses in a process with a control loop (pure; the nodes and the
latency benchmark use it).

A full collection stops every thread of the process (it holds the GIL).  In a rospy node it walks
the tens of thousands of long-lived objects that rospy, numpy, yaml and the configuration built
at start-up; on this project's 2-core test machine that took 45-90 ms, longer than the Delta
firmware's 50 ms watchdog, and the arms braked in the middle of a float (measured with this
class: team_sim.launch, 60 s, 3 robots).  ``settle()`` once start-up is done collects and then
freezes everything built so far (gc.freeze, Python 3.7+), so later collections only walk what the
running node allocates: the largest pause over the same 60 s fell to 0.11 ms.
"""
import gc
import time
from typing import Any, Dict


class GcWatch:
    """How long the garbage collector stops the process (every thread: it holds the GIL), for
    /diagnostics: the largest pause (s) and how many pauses were over 5 ms.  ``settle()`` after
    start-up moves everything built so far out of the collector's generations (gc.freeze), so
    the later full collections do not walk the node's long-lived objects with the link thread
    waiting."""

    def __init__(self) -> None:
        self.max_pause = 0.0
        self.long_pauses = 0
        self._start = 0.0
        gc.callbacks.append(self._callback)

    def _callback(self, phase: str, _info: Dict[str, int]) -> None:
        if phase == "start":
            self._start = time.perf_counter()
        else:
            pause = time.perf_counter() - self._start
            self.max_pause = max(self.max_pause, pause)
            self.long_pauses += pause > 0.005

    def settle(self) -> None:
        gc.collect()
        gc.freeze()
        self.max_pause, self.long_pauses = 0.0, 0  # from here on: the node's own pauses

    def values(self) -> Dict[str, Any]:
        return {"gc_pause_max_ms": round(1e3 * self.max_pause, 3),
                "gc_pauses_over_5ms": self.long_pauses}

    def close(self) -> None:
        """Stop watching, and give the frozen objects back to the collector (for a benchmark
        that settles only for its own measurement)."""
        if self._callback in gc.callbacks:
            gc.callbacks.remove(self._callback)
        gc.unfreeze()
