"""Issue 19, item 6: the commands as ROS users type them.  ``rosrun omnid delta_node`` resolves
to one file (the workspace's copy of the package held a link back to the repository: rosrun's
find walked the loop and offered nine); ``rosrun omnid omnid`` is the command line; and
``catkin_make install`` gives an install space whose roslaunch resolves every node and whose
``omnid`` runs.  Needs the built workspace sourced (``make test`` does that)."""
import json
import os
import subprocess

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
WS = os.path.join(ROOT, ".ws")


def run(cmd, env=None, timeout=120, shell=False):
    if shell:  # (catkin's setup.bash is bash's)
        cmd, shell = ["bash", "-c", cmd], False
    return subprocess.run(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          stdin=subprocess.DEVNULL, universal_newlines=True, timeout=timeout,
                          shell=shell)


def test_rosrun_finds_one_file_for_each_node_and_the_command_line():
    for exe in ("delta_node", "base_node", "sim_node", "team_monitor", "robot_params", "omnid"):
        r = run(["rosrun", "--prefix", "echo", "omnid", exe])  # echo: print what it would run
        assert r.returncode == 0 and "non-unique" not in r.stdout, r.stdout
        assert "loop" not in r.stdout, r.stdout
        path = r.stdout.strip().splitlines()[-1]
        assert path == os.path.join(WS, "devel", "lib", "omnid", exe), r.stdout
    r = run(["rosrun", "omnid", "omnid", "params", "--json"])
    assert r.returncode == 0, r.stdout
    assert abs(json.loads(r.stdout)["stiffness_home_N_per_m"][2] - 2021.0) < 1.0  # Table I


def test_the_install_space_launches_and_runs(tmp_path):
    install = str(tmp_path / "install")
    r = run("catkin_make -C %s install -DCMAKE_INSTALL_PREFIX=%s > %s 2>&1" % (
        WS, install, tmp_path / "install.log"), shell=True, timeout=600)
    assert r.returncode == 0, open(str(tmp_path / "install.log")).read()[-3000:]
    try:
        shell = ". %s/setup.bash && " % install
        r = run(shell + "rospack find omnid && roslaunch --nodes omnid team_sim.launch && "
                "roslaunch --files omnid team.launch monitor:=true && rosrun --prefix echo "
                "omnid delta_node && rosrun omnid omnid params --json", shell=True)
        assert r.returncode == 0, r.stdout
        lines = r.stdout.splitlines()
        assert lines[0] == os.path.join(install, "share", "omnid")
        assert "/omnid2/delta_node" in lines and "/team_monitor" in lines
        assert os.path.join(install, "share", "omnid", "launch", "omnid.launch") in lines
        assert os.path.join(install, "lib", "omnid", "delta_node") in lines
        assert json.loads("\n".join(lines[lines.index(os.path.join(
            install, "lib", "omnid", "delta_node")) + 1:]))["stiffness_home_N_per_m"]
    finally:  # the workspace's build stays the devel one: reset the prefix
        run("catkin_make -C %s -DCMAKE_INSTALL_PREFIX=%s > /dev/null 2>&1" % (
            WS, os.path.join(WS, "install")), shell=True, timeout=600)
        os.sync()  # the install's writes flushed now, not in the next test's timing window
