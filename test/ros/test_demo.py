"""``make demo`` is part of ``make test``: the demo's whole run through ROS (roscore,
team_sim.launch, the scripted push, rosbag record) and its summary's claims, so a demo that
fails cannot land.  Needs the built workspace sourced (``make test`` does that).

The simulated team in real time takes about 1.2-1.5 of this machine's 2 cores; on a shared VM a
slow spell puts the emulated hardware behind the wall clock or the drivers' ticks late (poll
timeouts, firmware watchdog trips), and the person pushes arms whose controllers no longer see
the plant in real time.  Such a run that fails says nothing about the claims: the summary calls
it void (exit status 3, with what the machine missed), it is reported and the demo runs again
(twice at most); the last run's claims are the verdict.  A run that kept real time and fails a
claim fails at once, and a run whose claims hold passes however its links fared."""
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
VOID = 3  # omnid.tools.demo.VOID: the run could not keep real time


def _demo(bag):
    # the built workspace's omnid (its generated messages), as `make demo` runs it
    r = subprocess.run([sys.executable, "-m", "omnid", "demo", "--bag", bag], cwd=ROOT,
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                       universal_newlines=True, timeout=240)
    return r.returncode, r.stdout


def test_the_demo_runs_and_every_claim_holds(tmp_path):
    code, out = _demo(str(tmp_path / "demo.bag"))
    for again in (2, 3):  # at most two more runs, each only after a void one
        if code != VOID:
            break
        sys.stdout.write("run %d could not keep real time; running the demo again:\n%s\n"
                         % (again - 1, out))
        code, out = _demo(str(tmp_path / ("demo%d.bag" % again)))
    assert code == 0 and "every claim holds" in out, out
    drift = float(re.search(r"nobody touching it: ([0-9.]+) mm", out).group(1))
    assert drift < 5.0
    moved = float(re.search(r"the human moved it ([0-9.]+) m", out).group(1))
    assert 0.45 < moved < 0.55, out  # the scripted 0.5 m move
    after = re.search(r"after the human let go: drift ([0-9.]+) mm over ([0-9.]+) s", out)
    assert float(after.group(1)) < 5.0 and float(after.group(2)) >= 1.0, out  # hands off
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
