"""The benchmark registry, the timing loop, and ``python3 -m omnid bench [--json]``.

A benchmark is a function ``fn(timing) -> Dict[str, dict]`` registered under the names of the
figures it produces, with the preconditions it may lack here (``register(units, requires=...)``).
Each figure is either a distribution, ``{"p50": float, "p99": float, "unit": str}``, or a single
value, ``{"value": float, "unit": str}`` (a figure may carry further informative keys).

A benchmark that cannot run is a failure unless a declared precondition is what it lacks:

- it raises ``BenchmarkUnavailable(precondition, reason)`` with one of its ``requires`` (an
  optional package not importable, no roslaunch on PATH, a long run outside full timing): each of
  its figures is reported as skipped, ``{"value": None, "unit": ..., "skipped": "<reason>",
  "precondition": "<precondition>"}``;
- anything else (any other exception, an ImportError included, a BenchmarkUnavailable naming an
  undeclared precondition, a figure missing or malformed) is a failure: each figure affected is
  reported as ``{"value": None, "unit": ..., "error": "<one line>"}`` (for an exception, its type,
  message and innermost frame), and ``omnid bench`` exits with status 1 after printing everything.

How times are taken (:func:`time_per_op`): the operation runs ``ops_per_batch`` times back to back
between two ``time.perf_counter_ns()`` readings, and the batch's total divided by the count is one
sample; ``batches`` such samples (after one warm-up batch) give the percentiles.  So p50 and p99
are percentiles of per-operation *batch means*, not of single calls: a single call is far shorter
than the clock's resolution and overhead.  The garbage collector is off during the batches (as
``timeit`` does).  The loop's own cost (a ``for`` step and a call through ``functools.partial``,
some tens of ns) is included in every figure, ours and the comparison's alike.
"""
import argparse
import functools
import gc
import json
import math
import os
import platform
import sys
import time
import traceback
from collections import OrderedDict
from dataclasses import dataclass
from typing import Callable, Dict, List, Optional, Sequence, Tuple, TypeVar

Figure = Dict[str, object]
Results = Dict[str, Figure]

R = TypeVar("R")


class BenchmarkUnavailable(Exception):
    """``BenchmarkUnavailable(precondition, reason)``: the benchmark cannot run here because
    ``precondition``, one of the ``requires`` it was registered with, does not hold; ``reason``
    (the message) is reported.  A precondition the benchmark did not declare is an error."""

    def __init__(self, precondition: str, reason: str) -> None:
        super().__init__(reason)
        self.precondition = precondition
        self.reason = reason


@dataclass(frozen=True)
class Timing:
    """ops_per_batch operations per timed batch, batches samples (after one warm-up batch)."""

    ops_per_batch: int = 1000
    batches: int = 200

    def __post_init__(self) -> None:
        if not (isinstance(self.ops_per_batch, int) and self.ops_per_batch >= 1
                and isinstance(self.batches, int) and self.batches >= 1):
            raise ValueError("Timing: expected ops_per_batch >= 1 and batches >= 1, got %r, %r"
                             % (self.ops_per_batch, self.batches))


FULL = Timing(1000, 200)
QUICK = Timing(10, 5)
"""A few operations only: checks that every benchmark runs, measures nothing worth reading."""

BenchFn = Callable[[Timing], Results]


class Registry:
    """Figure names -> the benchmark producing them, and their units (known before running)."""

    def __init__(self) -> None:
        self._figures = OrderedDict()  # type: OrderedDict[str, Tuple[BenchFn, str]]
        self._requires = {}  # type: Dict[BenchFn, Tuple[str, ...]]

    def register(self, units: Dict[str, str], requires: Sequence[str] = ()
                 ) -> Callable[[BenchFn], BenchFn]:
        """Decorator: ``@registry.register({"frame_encode_us": "us"})``; one function may produce
        several figures (it must return exactly those names).  ``requires``: the preconditions
        the benchmark may raise BenchmarkUnavailable for (e.g. ``("dynamixel_sdk",)``)."""
        if not units:
            raise ValueError("register: expected at least one figure name")
        if isinstance(requires, str) or not all(isinstance(r, str) and r for r in requires):
            raise ValueError("register: expected requires as a sequence of precondition names, "
                             "got %r" % (requires,))

        def deco(fn: BenchFn) -> BenchFn:
            for name, unit in units.items():
                if name in self._figures:
                    raise ValueError("register: figure %r is already registered" % name)
                self._figures[name] = (fn, unit)
            self._requires[fn] = tuple(requires)
            return fn
        return deco

    def names(self) -> List[str]:
        return list(self._figures)

    def unit(self, name: str) -> str:
        return self._figures[name][1]

    def requires(self, name: str) -> Tuple[str, ...]:
        """The declared preconditions of the benchmark producing ``name``."""
        return self._requires[self._figures[name][0]]

    def run(self, selected: Optional[Sequence[str]] = None, timing: Timing = FULL) -> Results:
        """Run the benchmarks producing ``selected`` (all if None), each function once."""
        names = self.names() if selected is None else list(selected)
        unknown = [n for n in names if n not in self._figures]
        if unknown:
            raise KeyError("unknown benchmark %s (known: %s)"
                           % (", ".join(repr(n) for n in unknown), ", ".join(self.names())))
        done = {}  # type: Dict[BenchFn, Results]
        out = OrderedDict()  # type: OrderedDict[str, Figure]
        for name in names:
            fn, unit = self._figures[name]
            if fn not in done:
                done[fn] = _run_one(fn, timing, [n for n, (f, _) in self._figures.items()
                                                 if f is fn], self)
            out[name] = done[fn][name]
        return out


def _run_one(fn: BenchFn, timing: Timing, names: List[str], registry: Registry) -> Results:
    try:
        results = fn(timing)
    except BenchmarkUnavailable as e:
        declared = registry.requires(names[0])
        if e.precondition not in declared:
            return _errors(names, registry, "undeclared precondition %r (declared: %s): %s" % (
                e.precondition, ", ".join(declared) or "none", e.reason))
        return {n: {"value": None, "unit": registry.unit(n), "skipped": _one_line(e.reason),
                    "precondition": e.precondition} for n in names}
    except Exception as e:  # a failure, reported as such (ImportError included)
        return _errors(names, registry, _describe(e))
    if not isinstance(results, dict):
        return _errors(names, registry, "benchmark %s returned %s, expected a dict of figures"
                       % (fn.__name__, type(results).__name__))
    out = {}  # type: Results
    for n in names:
        problem = ("benchmark %s did not report %s" % (fn.__name__, n) if n not in results
                   else _malformed(results[n]))
        out[n] = results[n] if problem is None else _errors([n], registry, problem)[n]
    return out


def _errors(names: Sequence[str], registry: Registry, message: str) -> Results:
    message = _one_line(message)
    return {n: {"value": None, "unit": registry.unit(n), "error": message} for n in names}


def _number(v: object) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and not math.isnan(v)


def _malformed(fig: object) -> Optional[str]:
    """Why ``fig``, as a benchmark returned it, is not a figure (None when it is one)."""
    if not isinstance(fig, dict) or not isinstance(fig.get("unit"), str):
        return "not a figure (expected a dict with a unit): %r" % (fig,)
    for key in ("skipped", "error"):
        if key in fig:
            return "the benchmark reported %r itself (%s); expected a measurement" % (key, fig[key])
    if not (_number(fig.get("p50")) and _number(fig.get("p99")) or _number(fig.get("value"))):
        return "no measurement (expected p50 and p99, or a value): %r" % (fig,)
    return None


def _one_line(text: str, limit: int = 400) -> str:
    line = " ".join(str(text).split())
    return line if len(line) <= limit else line[:limit - 3] + "..."


def _describe(e: BaseException) -> str:
    """``Type: message (file.py:line in function)``, the innermost frame of its traceback."""
    where = ""
    tb = traceback.extract_tb(e.__traceback__)
    if tb:
        frame = tb[-1]
        where = " (%s:%d in %s)" % (os.path.basename(frame.filename), frame.lineno or 0, frame.name)
    message = _one_line(str(e), 300)
    return ("%s: %s" % (type(e).__name__, message) if message else type(e).__name__) + where


REGISTRY = Registry()
register = REGISTRY.register


def _load_builtin() -> None:
    # Importing a benchmark module registers its figures with REGISTRY, in import order (the
    # figures' order): hog_bench last, in a statement of its own.
    from omnid.bench import (  # noqa: F401
        codec_bench,
        control_bench,
        link_bench,
        replay_bench,
        sim_bench,
    )
    # isort: split
    from omnid.bench import hog_bench  # noqa: F401  (last: the 5-minute ROS run)


# --- timing ---------------------------------------------------------------------------------------

def time_per_op(op: Callable[[], object], timing: Timing) -> List[float]:
    """Per-operation batch means of ``op()`` in ns, one per batch (see the module's docstring)."""
    n = timing.ops_per_batch
    loop = range(n)
    clock = time.perf_counter_ns
    samples = []  # type: List[float]
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        for batch in range(timing.batches + 1):
            t0 = clock()
            for _ in loop:
                op()
            t1 = clock()
            if batch:  # the first batch warms up caches and allocator
                samples.append((t1 - t0) / n)
    finally:
        if was_enabled:
            gc.enable()
    return samples


def percentile(samples: Sequence[float], q: float) -> float:
    """The q-th percentile (0..100) with linear interpolation between order statistics (numpy's
    default method)."""
    if not samples:
        raise ValueError("percentile: expected at least one sample")
    s = sorted(samples)
    pos = (len(s) - 1) * q / 100.0
    lo = int(pos)
    hi = min(lo + 1, len(s) - 1)
    return s[lo] + (s[hi] - s[lo]) * (pos - lo)


def distribution(samples_ns: Sequence[float], unit: str = "us") -> Figure:
    """p50 and p99 of ns samples, in ``unit`` ("ns", "us" or "ms")."""
    scale = {"ns": 1.0, "us": 1e-3, "ms": 1e-6}[unit]
    return {"p50": percentile(samples_ns, 50) * scale, "p99": percentile(samples_ns, 99) * scale,
            "unit": unit}


def timed(fn: Callable[..., R], *args: object) -> Callable[[], R]:
    """``fn(*args)`` as a zero-argument operation for :func:`time_per_op`."""
    return functools.partial(fn, *args)


# --- the public entry points ----------------------------------------------------------------------

def run_all(selected: Optional[Sequence[str]] = None, quick: bool = False,
            registry: Optional[Registry] = None) -> Results:
    """Figure name -> figure for ``selected`` names (every registered one if None).

    quick: a tiny repetition count (QUICK), for tests; registry: another Registry (tests), by
    default the built-in benchmarks.  Raises KeyError for an unknown name.
    """
    if registry is None:
        _load_builtin()
        registry = REGISTRY
    return registry.run(selected, QUICK if quick else FULL)


def _fmt(v: object) -> str:
    if isinstance(v, float):
        return "%.3f" % v if abs(v) < 1000 else "%.0f" % v
    return str(v)


def format_table(results: Results) -> str:
    rows = [("figure", "p50", "p99", "unit", "")]
    for name, fig in results.items():
        unit = str(fig["unit"])
        if "error" in fig:
            rows.append((name, "-", "-", unit, "error: %s" % fig["error"]))
        elif "skipped" in fig:
            rows.append((name, "-", "-", unit, "skipped: %s" % fig["skipped"]))
        elif "p50" in fig:
            rows.append((name, _fmt(fig["p50"]), _fmt(fig["p99"]), unit, ""))
        else:
            extra = ", ".join("%s %s" % (k, _fmt(v)) for k, v in fig.items()
                              if k not in ("value", "unit"))
            rows.append((name, _fmt(fig["value"]), "", unit, extra))
    widths = [max(len(r[i]) for r in rows) for i in range(5)]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="omnid bench",
        description="Micro-benchmarks of the link layer (p50/p99 of per-operation batch means).")
    parser.add_argument("names", nargs="*", metavar="NAME",
                        help="figures to measure (default: all; see --list)")
    parser.add_argument("--json", action="store_true", help="print JSON")
    parser.add_argument("--quick", action="store_true",
                        help="a few repetitions only (checks that everything runs)")
    parser.add_argument("--list", action="store_true", help="list the figures and exit")
    return parser


def main(argv: Optional[Sequence[str]] = None) -> int:
    """``omnid bench [NAME ...] [--json] [--quick] [--list]``; argv: the arguments after ``bench``
    (default sys.argv[1:]).  Exit status 0 (skipped figures included); 1 when any figure has an
    error (after printing every figure, and a line on stderr naming them); 2 for an unknown
    figure name."""
    args = build_parser().parse_args(sys.argv[1:] if argv is None else list(argv))
    _load_builtin()
    if args.list:
        for name in REGISTRY.names():
            print("%s (%s)" % (name, REGISTRY.unit(name)))
        return 0
    try:
        results = run_all(args.names or None, quick=args.quick)
    except KeyError as e:
        sys.stderr.write("omnid bench: %s\n" % e.args[0])
        return 2
    if args.json:
        print(json.dumps(results, indent=2))
    else:
        timing = QUICK if args.quick else FULL
        print("Python %s on %s; %d batches of %d operations per figure" % (
            platform.python_version(), platform.machine(), timing.batches, timing.ops_per_batch))
        print(format_table(results))
    failed = [name for name, fig in results.items() if "error" in fig]
    if failed:
        sys.stderr.write("omnid bench: %d figure%s failed: %s\n" % (
            len(failed), "" if len(failed) == 1 else "s", ", ".join(failed)))
        return 1
    return 0
