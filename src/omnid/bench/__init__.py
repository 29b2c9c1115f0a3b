"""Micro-benchmarks of the robot software (``python3 -m omnid bench [--json]``).

``run_all(selected=None, quick=False)`` returns figure name -> ``{"p50", "p99", "unit"}`` or
``{"value", "unit"}`` (``"skipped"`` and ``value`` None when a benchmark cannot run here);
``main(argv)`` prints them as a table or JSON.  See omnid.bench.runner for how times are taken and
omnid.bench.codec_bench for the link-layer figures.
"""
from omnid.bench.runner import (
    FULL, QUICK, REGISTRY, BenchmarkUnavailable, Registry, Timing, main, register, run_all)

__all__ = ["FULL", "QUICK", "REGISTRY", "BenchmarkUnavailable", "Registry", "Timing", "main",
           "register", "run_all"]
