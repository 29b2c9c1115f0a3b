"""A control tick's ROS stamp from its own (monotonic) time, without the publisher thread's delay
or a preemption between two clock reads in it.

A tick's time is taken on the link's monotonic clock; its messages are stamped on the ROS (wall)
clock.  ``wall() - (monotonic() - tick_time)`` reads two clocks: a thread preempted between the
reads (a loaded 2-core PC does it for milliseconds) puts that delay into the stamp.  Here the
offset between the clocks is measured with the wall read bracketed by two monotonic reads, the
narrowest bracket of a few tries kept, and re-measured once a second so that a slewed or stepped
wall clock is followed.  Every tick's stamp is then ``tick_time + offset``: ticks 10 ms apart are
stamped 10 ms apart, to the microsecond.  Pure: the clocks are arguments (rospy stays in
``nodes.common``).
"""
import time
from typing import Callable, Optional, Tuple

REFRESH = 1.0
"""s: how long a measured offset is used before it is measured again."""
TRIES = 5
"""bracketed reads per measurement; the narrowest is kept."""
GOOD = 50e-6
"""s: a bracket this narrow ends a measurement early."""
TRUSTED = 0.5e-3
"""s: a re-measurement whose narrowest bracket is wider than this (every try preempted) keeps the
offset it would replace, unless that one is older than ``STALE``."""
STALE = 10.0
"""s: an offset older than this is replaced by any measurement."""


class TickStamps:
    """``stamp(tick_time)``: the wall-clock time (s) of an instant ``tick_time`` on ``mono``."""

    def __init__(self, wall: Callable[[], float],
                 mono: Callable[[], float] = time.monotonic) -> None:
        self._wall = wall
        self._mono = mono
        self._best = None  # type: Optional[Tuple[float, float, float]]  # (at, width, offset)
        # The mono time of the next measurement: kept apart from the offset's own time
        # (``_best[0]``) because a refused measurement leaves the old offset standing, and it
        # must still be retried REFRESH later, not on every tick until one is accepted.
        self._due = 0.0

    def measure(self) -> Tuple[float, float]:
        """One measurement: (bracket width, wall - mono at the bracket's middle), both s."""
        best = None  # type: Optional[Tuple[float, float]]
        for _ in range(TRIES):
            m0 = self._mono()
            w = self._wall()
            m1 = self._mono()
            width = m1 - m0
            if best is None or width < best[0]:
                best = (width, w - 0.5 * (m0 + m1))
            if width <= GOOD:
                break
        assert best is not None
        return best

    def offset(self) -> float:
        """wall - mono (s), measured at most ``REFRESH`` ago."""
        now = self._mono()
        kept = self._best
        if kept is None or now >= self._due:
            self._due = now + REFRESH
            width, offset = self.measure()
            if kept is None or width <= max(TRUSTED, kept[1]) or now - kept[0] >= STALE:
                kept = self._best = (now, width, offset)
        return kept[2]

    def stamp(self, tick_time: float) -> float:
        return tick_time + self.offset()
