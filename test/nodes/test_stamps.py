"""A tick's stamp is its own time plus the clocks' offset: a preemption between two clock reads
(what made a loaded CI's stamps spread 2.07 ms) no longer enters it."""
import random

from omnid.nodes import stamps
from omnid.nodes.stamps import TickStamps

OFFSET = 1.7e9  # s: wall minus monotonic


class Clocks:
    """A monotonic clock that advances 2 µs a read, and a wall clock ``OFFSET`` ahead of it; a
    read of either may be preceded by a preemption (the thread loses the CPU)."""

    def __init__(self, preempt=lambda: 0.0):
        self.t = 100.0
        self.preempt = preempt
        self.reads = 0

    def mono(self):
        self.t += 2e-6 + self.preempt()
        self.reads += 1
        return self.t

    def wall(self):
        self.t += 2e-6 + self.preempt()
        return self.t + OFFSET + self.step

    step = 0.0


def test_the_offset_is_the_clocks_to_a_bracket_width():
    c = Clocks()
    s = TickStamps(c.wall, c.mono)
    assert abs(s.offset() - OFFSET) < 1e-5
    assert abs(s.stamp(100.0) - (100.0 + OFFSET)) < 1e-5


def test_preemptions_of_milliseconds_do_not_spread_the_stamps():
    rng = random.Random(3)
    # one read in five waits 0.5 to 3 ms: the old two-read formula spreads by that much
    c = Clocks(lambda: rng.uniform(0.5e-3, 3e-3) if rng.random() < 0.2 else 0.0)
    s = TickStamps(c.wall, c.mono)
    errors = []
    for _ in range(3000):  # ten seconds or more of 100 Hz ticks
        tick = c.mono()
        errors.append(s.stamp(tick) - tick - OFFSET)
        c.t += 0.01
    assert max(errors) - min(errors) < 50e-6, (min(errors), max(errors))


def test_every_try_preempted_keeps_the_offset_it_had():
    c = Clocks()
    s = TickStamps(c.wall, c.mono)
    good = s.offset()
    c.t += stamps.REFRESH
    c.preempt = lambda: 2e-3  # every read: the brackets are all ~4 ms wide
    assert s.offset() == good
    c.t += stamps.STALE  # but not forever: after STALE any measurement replaces it
    assert abs(s.offset() - good) < 5e-3


def test_a_stepped_wall_clock_is_followed_within_a_refresh():
    c = Clocks()
    s = TickStamps(c.wall, c.mono)
    s.offset()
    c.step = 3.0  # the wall clock is set 3 s ahead
    assert abs(s.offset() - OFFSET) < 1e-5  # measured less than REFRESH ago: kept
    c.t += stamps.REFRESH
    assert abs(s.offset() - (OFFSET + 3.0)) < 1e-5


def test_a_measurement_costs_at_most_a_few_reads_once_a_second():
    c = Clocks()
    s = TickStamps(c.wall, c.mono)
    s.offset()
    reads = c.reads
    for _ in range(99):  # the rest of a second of 100 Hz ticks
        c.t += 0.01 - 4e-6
        s.offset()
    assert c.reads - reads == 99  # one clock read each: the offset was not re-measured
