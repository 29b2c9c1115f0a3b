"""firmware/README.md's footprint and decode cost are what the build measures now: each figure
is re-measured (`make cross`, `make cycles`) and compared with the README's text, so a change to
the C or its flags that moves one fails here until the README says the new number."""
import os
import re
import subprocess
import sys

import pytest

pytestmark = pytest.mark.firmware

FIRMWARE = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(
    __file__)))), "firmware")


def make(*targets: str) -> str:
    done = subprocess.run(["make", "--no-print-directory", "-C", FIRMWARE] + list(targets)
                          + ["PYTHON=" + sys.executable], stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, timeout=300)
    out = done.stdout.decode(errors="replace")
    assert done.returncode == 0, out[-3000:]
    return out


def readme() -> str:
    with open(os.path.join(FIRMWARE, "README.md"), encoding="utf-8") as f:
        return " ".join(f.read().split())


def test_the_footprint_is_the_cross_build_s():
    out = make("cross")
    text, data, bss = (int(v) for v in re.search(
        r"^\s*(\d+)\s+(\d+)\s+(\d+)\s+\d+\s+\w+\s+\(TOTALS\)", out, re.M).groups())
    said = readme()
    assert "%d bytes of flash for the whole library" % text in said
    assert (data, bss) == (0, 0) and "no `.data`, no `.bss`" in said
    for state in ("omnid_decoder", "omnid_delta", "omnid_base"):
        size = int(re.search(r"^\s*%s\s+(\d+)$" % state, out, re.M).group(1))
        assert re.search(r"`%s` %d\b" % (state, size), said), (state, size)


def test_the_decode_cost_is_the_emulated_cortex_m4_s():
    out = make("cycles")
    worst = re.search(r"worst frame \(all fields zero\): (\d+) cycles, \d+ instructions, "
                      r"([\d.]+) cycles/byte", out)
    byte = re.search(r"worst single byte: (\d+) cycles", out)
    said = readme()
    assert "worst case, %s cycles (%s cycles/byte)" % worst.groups() in said
    assert "the worst single byte %s cycles" % byte.group(1) in said
