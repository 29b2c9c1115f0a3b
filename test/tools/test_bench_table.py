"""docs/results.md's benchmark table is a recorded run of the bench, not typed text: the table is
docs/bench.json's rendering, every figure the bench registers has a row and a measurement, and
the record holds no error (omnid.tools.bench_table)."""
import json
import os

import pytest

from omnid.bench import runner
from omnid.tools import bench_table as B
from omnid.tools.layers import repository_root

ROOT = repository_root()


def test_the_table_in_results_md_is_the_records_rendering():
    rec = B.load(os.path.join(ROOT, B.RECORD))
    shown = B.table_in(os.path.join(ROOT, B.RESULTS))
    assert shown is not None, "docs/results.md has no bench-table markers"
    assert shown == B.render(rec), ("docs/results.md's benchmark table is not docs/bench.json's: "
                                    "run python3 -m omnid.tools.bench_table --write "
                                    "docs/results.md")


def test_every_registered_figure_has_a_row_and_a_dated_measurement():
    runner._load_builtin()
    with open(os.path.join(ROOT, B.RECORD), encoding="utf-8") as f:
        assert set(json.load(f)) == {"machine", "figures"}  # (plain JSON, nothing else in it)
    rec = B.load(os.path.join(ROOT, B.RECORD))
    assert rec["machine"], "docs/bench.json names no machine"
    no_row, unmeasured, stale = B.missing(rec, runner.REGISTRY.names())
    assert (no_row, unmeasured, stale) == ([], [], [])
    for name, fig in rec["figures"].items():
        assert "error" not in fig and "skipped" not in fig, name
        assert fig["measured"][:2] == "20" and fig["commit"], name
        assert fig["unit"] == runner.REGISTRY.unit(name), name
        assert ("p50" in fig and fig["p50"] >= 0 and fig["p99"] >= 0) or "value" in fig, name


def test_a_run_with_an_error_is_not_recorded():
    old = {"machine": "", "figures": {"a": {"p50": 1.0, "p99": 2.0, "unit": "us",
                                            "measured": "2026-01-01", "commit": "x"}}}
    with pytest.raises(ValueError, match="b .no pty"):
        B.record(old, {"a": {"p50": 3.0, "p99": 4.0, "unit": "us"},
                       "b": {"error": "no pty", "unit": "ms"}}, "2026-12-25", "abc")
    new = B.record(old, {"a": {"p50": 3.0, "p99": 4.0, "unit": "us"}}, "2026-12-25", "abc")
    assert new["figures"]["a"] == {"p50": 3.0, "p99": 4.0, "unit": "us",
                                   "measured": "2026-12-25", "commit": "abc"}
    assert old["figures"]["a"]["p50"] == 1.0  # (the old record is not changed)


def test_the_cells_carry_three_digits_and_the_unit():
    rec = {"figures": {"control_tick_us": {"p50": 47.63, "p99": 65.61, "unit": "us",
                                           "measured": "2026-12-25", "commit": "abc"},
                       "replay_real_time_factor": {"p50": 22.04, "p99": 20.2, "unit": "x",
                                                   "measured": "2026-12-25", "commit": "abc"},
                       "hog_watchdog_trips": {"value": 0.0, "unit": "trips",
                                              "measured": "2026-12-24", "commit": "def"}}}
    table = B.render(rec).splitlines()
    row = {line.split("`")[1]: line for line in table[2:]}
    assert "| 47.6 µs | 65.6 µs | 2026-12-25, `abc` |" in row["control_tick_us"]
    assert "| 22.0× | 20.2× |" in row["replay_real_time_factor"]
    assert "| 0 trips |  | 2026-12-24, `def` |" in row["hog_watchdog_trips"]
    assert "not measured" in row["frame_encode_us"]


@pytest.mark.parametrize("results, says", [
    ([1, 2], "expected a mapping"),
    ({"a": 3.0}, "a: expected a figure with a unit"),
    ({"a": {"p50": 1.0, "unit": 5}}, "a: expected a figure with a unit"),
    ({"a": {"p50": 1.0, "p99": "fast", "unit": "us"}}, "a: expected numbers for p50, p99"),
    ({"a": {"value": None, "unit": "x"}}, "expected numbers"),
])
def test_a_hostile_run_file_is_one_error_naming_the_figure(results, says):
    with pytest.raises(ValueError, match=says):
        B.record({"machine": "", "figures": {}}, results, "2026-12-25", "abc")
