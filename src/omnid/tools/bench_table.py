"""The benchmark table of docs/results.md, from a recorded run of ``omnid bench``.

A benchmark's figure is a measurement of this machine at one time (the same machine's runs vary
by a fifth with other load, and a shared VM's CPU drifts by more over weeks), so no test can
re-measure it to its last digit the way the scenario table is re-checked.  What a test can hold
is that the table shows a recorded measurement and nothing typed: ``docs/bench.json`` keeps each
figure as the bench printed it, with the date and commit of its run, and the table is rendered
from it.

``python3 -m omnid.tools.bench_table --measure [NAME ...]`` runs those benchmarks (default:
every figure but the 5-minute load test's, which ``omnid.nodes.load_check`` measures with ROS
and rviz) and records them; ``--from run.json`` records a saved ``omnid bench --json`` run
instead (``--date``, ``--commit``: when and what it measured); ``--write docs/results.md``
renders the table between its markers.
test/tools/test_bench_table.py checks that the table is the record's, that every registered
figure has a row and a measurement, and that no recorded figure is an error.
"""
import argparse
import datetime
import json
import os
import re
import subprocess
import sys
from typing import Any, Dict, List, Optional, Sequence, Tuple

from omnid.bench import runner
from omnid.snapshot import is_number
from omnid.tools.layers import repository_root

RECORD = "docs/bench.json"
RESULTS = "docs/results.md"
BEGIN = ("<!-- bench-table: generated from docs/bench.json by "
         "`python3 -m omnid.tools.bench_table --write docs/results.md` -->")
END = "<!-- bench-table: end -->"

SLOW = ("hog_watchdog_trips", "hog_control_period_ms")
"""Figures --measure leaves out by default: 5 minutes of the ROS team with rviz and a CPU hog
per core (``make bench`` runs them)."""

ROWS = [
    ("frame_encode_us", "61-byte Delta telemetry frame"),
    ("frame_decode_us", "COBS decode + CRC verify + header"),
    ("message_decode_us", "to a `DeltaTelemetry`"),
    ("codec_vs_dynamixel_ratio", "ROBOTIS dynamixel-sdk 4.1.0 Protocol 2.0 packet parse ÷ ours, "
                                 "same payload"),
    ("codec_vs_dynamixel_encode_ratio", "the same for building a packet"),
    ("control_tick_us", "one float-mode tick: FK, J, f_manip, statics share, f_rest, τ = Jᵀf, "
                        "safety, ramp"),
    ("pty_roundtrip_ms", "poll write → reply's last byte read, emulator on a pty"),
    ("node_loop_latency_ms", "the Delta node's tick, telemetry decoded → command written "
                             "(aim: under 1 ms)"),
    ("replay_real_time_factor", "`omnid replay` of a three-robot `pvc_float` session, reading "
                                "the bag included; p99 = the slowest of 5 runs"),
    ("sim_real_time_factor", "`pvc_float` in batch, one core, both firmwares and codecs per "
                             "robot in the loop"),
    ("sim_real_time_factor_3", "the same, 3 robots"),
    ("sim_real_time_factor_6", "the same team with 6 robots"),
    ("sim_real_time_factor_12", "the same team with 12 robots"),
    ("sim_physics_step_us", "per 800 Hz step: three chains and the payload"),
    ("sim_firmware_step_us", "per 800 Hz step: three Delta drives and three bases"),
    ("sim_host_tick_us", "per 100 Hz tick: polls, codecs, three drivers and controllers, the "
                         "bases' host side"),
    ("hog_watchdog_trips", "5 min of the simulated team floating under rviz and a CPU hog per "
                           "core: the emulated firmwares' watchdog trips"),
    ("hog_control_period_ms", "the same 5 min: the Delta nodes' control period from their tick "
                              "times"),
]
"""Every figure ``omnid bench --list`` names, in the table's order, with what it measures."""

UNITS = {"us": "µs", "ms": "ms", "x": "×", "trips": "trips"}


def _commit() -> str:
    try:
        out = subprocess.run(["git", "-C", repository_root(), "rev-parse", "--short", "HEAD"],
                             stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, check=True,
                             timeout=10)
        return out.stdout.decode().strip()
    except (OSError, subprocess.SubprocessError):
        return ""


def load(path: str) -> Dict[str, Any]:
    """The record: {"machine": text, "figures": {name: figure + "measured", "commit"}}."""
    if not os.path.exists(path):
        return {"machine": "", "figures": {}}
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def record(old: Dict[str, Any], results: Dict[str, Any], day: str, commit: str
           ) -> Dict[str, Any]:
    """``old`` with each figure of ``results`` (run_all's) replaced by it, dated; a figure with
    an error or skipped is refused (ValueError naming it): a record holds measurements."""
    if not isinstance(results, dict):
        raise ValueError("expected a mapping of figure names to figures, got %s"
                         % type(results).__name__)
    for name, fig in results.items():
        if not (isinstance(fig, dict) and isinstance(fig.get("unit"), str)):
            raise ValueError("%s: expected a figure with a unit, got %r" % (name, fig))
        keys = ("p50", "p99") if "p50" in fig else ("value",)
        if "error" not in fig and "skipped" not in fig and not all(
                is_number(fig.get(k)) for k in keys):
            raise ValueError("%s: expected numbers for %s, got %r" % (name, ", ".join(keys), fig))
    bad = sorted(n for n, fig in results.items() if "error" in fig or "skipped" in fig)
    if bad:
        raise ValueError("not recorded, the bench did not measure: %s" % ", ".join(
            "%s (%s)" % (n, results[n].get("error") or results[n].get("skipped")) for n in bad))
    figures = dict(old.get("figures", {}))
    for name, fig in results.items():
        figures[name] = dict(fig, measured=day, commit=commit)
    return {"machine": old.get("machine", ""), "figures": figures}


def _num(v: Any) -> str:
    """Three significant digits (a count as it is)."""
    if isinstance(v, int) and not isinstance(v, bool):
        return "%d" % v
    v = float(v)
    for limit, digits in ((1.0, 3), (10.0, 2), (100.0, 1)):
        if abs(v) < limit:
            return "%.*f" % (digits, v)
    return "%.0f" % v


def _cell(fig: Dict[str, Any], key: str) -> str:
    if key not in fig:
        return ""
    unit = UNITS.get(str(fig["unit"]), str(fig["unit"]))
    sep = "" if unit == "×" else " "
    value = int(fig[key]) if unit == "trips" else fig[key]  # (a count)
    return "%s%s%s" % (_num(value), sep, unit)


def render(rec: Dict[str, Any]) -> str:
    """The table's Markdown, one row per figure of ROWS: p50 (or the one value), p99, and the
    date and commit of the run that measured it."""
    figures = rec.get("figures", {})
    lines = ["| figure | p50 | p99 | measured |", "|---|---|---|---|"]
    for name, what in ROWS:
        fig = figures.get(name)
        if fig is None:
            lines.append("| `%s` (%s) | not measured | | |" % (name, what))
            continue
        p50 = _cell(fig, "p50") or _cell(fig, "value")
        when = "%s, `%s`" % (fig.get("measured", "?"), fig.get("commit") or "?")
        lines.append("| `%s` (%s) | %s | %s | %s |" % (name, what, p50, _cell(fig, "p99"), when))
    return "\n".join(lines)


def update(path: str, table: str) -> str:
    """The file's text with ``table`` between BEGIN and END (ValueError without the markers)."""
    with open(path, encoding="utf-8") as f:
        text = f.read()
    pattern = re.compile(re.escape(BEGIN) + r".*?" + re.escape(END), re.S)
    if not pattern.search(text):
        raise ValueError("%s: no bench-table markers" % path)
    return pattern.sub(lambda _: BEGIN + "\n" + table + "\n" + END, text, count=1)


def table_in(path: str) -> Optional[str]:
    """The table between the markers of ``path``, or None."""
    with open(path, encoding="utf-8") as f:
        text = f.read()
    m = re.search(re.escape(BEGIN) + r"\n(.*?)\n" + re.escape(END), text, re.S)
    return m.group(1) if m else None


def missing(rec: Dict[str, Any], names: Sequence[str]) -> Tuple[List[str], List[str], List[str]]:
    """(registered figures without a row, without a measurement; rows of no registered
    figure)."""
    rows = [n for n, _ in ROWS]
    return ([n for n in names if n not in rows],
            [n for n in names if n not in rec.get("figures", {})],
            [n for n in rows if n not in names])


def main(argv: Optional[Sequence[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="python3 -m omnid.tools.bench_table",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("--measure", nargs="*", metavar="NAME",
                   help="run these benchmarks (none named: all but %s) and record them in %s"
                   % (", ".join(SLOW), RECORD))
    p.add_argument("--from", dest="source", metavar="JSON",
                   help="record the figures of a saved `omnid bench --json` run instead")
    p.add_argument("--date", help="with --from: the day it ran (default today)")
    p.add_argument("--commit", help="with --from: the commit it measured (default HEAD)")
    p.add_argument("--write", metavar="FILE", help="render the table into FILE (%s)" % RESULTS)
    args = p.parse_args(argv)
    path = os.path.join(repository_root(), RECORD)
    rec = load(path)
    if args.measure is not None or args.source:
        try:
            if args.source:
                with open(args.source, encoding="utf-8") as f:
                    results = json.load(f)
            else:
                results = runner.run_all(args.measure or [n for n, _ in ROWS if n not in SLOW])
            rec = record(rec, results, args.date or datetime.date.today().isoformat(),
                         args.commit or _commit())
        except (KeyError, ValueError, OSError) as e:
            sys.stderr.write("bench_table: %s\n" % (e,))
            return 1
        with open(path, "w", encoding="utf-8") as f:
            json.dump(rec, f, indent=1, sort_keys=True)
            f.write("\n")
    table = render(rec)
    if args.write:
        text = update(args.write, table)
        with open(args.write, "w", encoding="utf-8") as f:
            f.write(text)
    else:
        print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
