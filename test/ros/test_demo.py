"""``make demo`` is part of ``make test``: the demo's whole run through ROS (roscore,
team_sim.launch, the scripted push, rosbag record) and its summary's claims, so a demo that
fails cannot land.  Needs the built workspace sourced (``make test`` does that)."""
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_the_demo_runs_and_every_claim_holds(tmp_path):
    bag = str(tmp_path / "demo.bag")
    # the built workspace's omnid (its generated messages), as `make demo` runs it
    r = subprocess.run([sys.executable, "-m", "omnid", "demo", "--bag", bag], cwd=ROOT,
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                       universal_newlines=True, timeout=240)
    out = r.stdout
    assert r.returncode == 0 and "every claim holds" in out, out
    drift = float(re.search(r"nobody touching it: ([0-9.]+) mm", out).group(1))
    assert drift < 5.0
    moved = float(re.search(r"the human moved it ([0-9.]+) m", out).group(1))
    assert 0.45 < moved < 0.55, out  # the scripted 0.5 m move
    free = re.search(r"undamped .*peak effort ([0-9.]+) N against an inertial force of "
                     r"([0-9.]+) N", out)
    assert float(free.group(1)) <= 1.2 * float(free.group(2)) + 3.0
    damped = re.search(r"damped \(.*peak effort ([0-9.]+) N against inertial \+ damping "
                       r"([0-9.]+) N", out)
    assert float(damped.group(1)) <= 1.2 * float(damped.group(2)) + 3.0
    support = re.search(r"support per robot: .* \(sum ([0-9.]+) N", out)
    assert abs(float(support.group(1)) - 15.6 * 9.81) <= 0.03 * 15.6 * 9.81
    for robot in ("omnid1", "omnid2", "omnid3"):
        assert re.search(r"%s/delta +link ok" % robot, out), out
        assert re.search(r"%s/safety +(ok|warn)" % robot, out), out
