"""Issue 19, item 4: ``omnid team-mode MODE`` on the running simulated team (braked until
asked): every robot asked at once, each answering once its start-up decided; one robot's
refusal (its e-stop pressed) returns every robot to hold.  Needs the built workspace sourced
(``make test`` does that)."""
import os
import subprocess
import sys
import time

from test_node_startup import free_port, interrupt

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def team_mode(args, env, timeout=90):
    r = subprocess.run([sys.executable, "-m", "omnid", "team-mode"] + args, env=env, cwd=ROOT,
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                       universal_newlines=True, timeout=timeout)
    return r.returncode, r.stdout, r.stderr


def test_the_team_enters_a_mode_together_or_returns_to_hold(tmp_path):
    port = free_port()
    home = tmp_path / "ros_home"
    env = dict(os.environ, ROS_HOME=str(home), ROS_MASTER_URI="http://localhost:%d" % port)
    status, _, err = team_mode(["float"], env)  # no team yet: one line, at once
    assert status == 2 and err.strip().endswith("is the team up?"), err
    team = subprocess.Popen(["roslaunch", "-p", str(port), "omnid", "team_sim.launch",
                             "mode:=brake", "link_dir:=%s" % (tmp_path / "links")],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        import rosgraph
        master = rosgraph.Master("/test_team_mode", master_uri=env["ROS_MASTER_URI"])
        deadline = time.monotonic() + 60.0
        while True:  # every robot's set_mode registered (polling the master; bounded)
            try:
                names = [n for n, _ in master.getSystemState()[2]]
            except Exception:  # (the master coming up: a refused connection)
                names = []
            if all("/omnid%d/set_mode" % i in names for i in (1, 2, 3)):
                break
            assert time.monotonic() < deadline, "no team within 60 s"
            time.sleep(0.5)
        for i in (1, 2, 3):  # and every link up (its latched safety state says so)
            while True:
                r = subprocess.run(["rostopic", "echo", "-n", "1", "/omnid%d/safety/link" % i],
                                   env=env, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                                   universal_newlines=True, timeout=30)
                if r.stdout.startswith('"ok"'):
                    break
                assert time.monotonic() < deadline + 30.0, "omnid%d's link: %r" % (i, r.stdout)
                time.sleep(0.2)  # polling the latched state; bounded by the deadline
        status, out, err = team_mode(["float"], env)
        assert status == 0, (out, err)
        assert out.splitlines()[-1] == "every robot (3) in float", out
        assert all("omnid%d: float entered" % i in out for i in (1, 2, 3)), out
        # omnid2's e-stop: it refuses; every robot is asked to hold again
        press = subprocess.run(["rosservice", "call", "/omnid2/stop", "press"], env=env,
                               stdout=subprocess.PIPE, universal_newlines=True, timeout=30)
        assert "accepted: True" in press.stdout, press.stdout
        status, out, err = team_mode(["approx_float"], env)
        assert status == 1, (out, err)
        assert "omnid2: refused: refused approx_float: stopped" in out, out
        assert out.splitlines()[-1].startswith("omnid2 refused approx_float: every robot asked "
                                               "to hold (omnid1 holds; omnid2 holds; omnid3 "
                                               "holds)"), out
        status, out, err = team_mode(["float", "--robots", "omnid1,omnid9"], env)
        assert status == 2 and "no set_mode service for omnid9" in err, err
    finally:
        interrupt(team)
    # and Ctrl-C ends every node cleanly (team_monitor printed a traceback): no node's output
    # (output="log": its stdout and stderr in <node>-N-stdout.log) has one
    logs = [p for p in home.rglob("*-stdout.log") if p.is_file()]
    assert any("team_monitor" in p.name for p in logs), sorted(p.name for p in logs)
    for p in logs:
        text = p.read_text(errors="replace")
        assert "Traceback" not in text, (p.name, text[-2000:])
