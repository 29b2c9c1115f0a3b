"""GcWatch: the collector's pauses are measured, and settle() freezes what start-up built."""
import gc

from omnid.driver.gc_watch import GcWatch


def test_settle_freezes_the_start_up_objects_and_pauses_are_measured():
    w = GcWatch()
    try:
        junk = [[i] for i in range(20000)]  # long-lived objects of a "start-up"
        w.settle()
        assert gc.get_freeze_count() >= len(junk)
        assert (w.max_pause, w.long_pauses) == (0.0, 0)  # the settle's own collection not counted
        gc.collect()
        assert w.max_pause > 0.0
        v = w.values()
        assert set(v) == {"gc_pause_max_ms", "gc_pauses_over_5ms"}
        assert v["gc_pause_max_ms"] == round(1e3 * w.max_pause, 3)
    finally:
        w.close()
    assert gc.get_freeze_count() == 0 and w._callback not in gc.callbacks
