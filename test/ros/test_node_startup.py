"""Node start-up against a real ROS master: a bad parameter stops the node with one fatal line
naming the key.  Needs the built workspace sourced (``make test`` does that)."""
import os
import subprocess

import pytest
from support import interrupt

from omnid.tools.procs import free_port

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def launch(config_path, timeout=60):
    """roslaunch with its own master on a free port; returns (status, output). Bounded."""
    env = dict(os.environ, ROS_HOME=os.environ.get("ROS_HOME", "/tmp/omnid-ros-home"))
    r = subprocess.run(["roslaunch", "-p", str(free_port()), "omnid", "robot_params.launch",
                        "config:=%s" % config_path], env=env, stdout=subprocess.PIPE,
                       stderr=subprocess.STDOUT, universal_newlines=True, timeout=timeout)
    return r.returncode, r.stdout


@pytest.mark.parametrize("old, new, key", [
    ("stiffness: 60.1 ", "stiffness: -60.1 ", "sea.stiffness: expected a positive number, got -60.1"),
    ("distal_length: 0.368 ", "distal_length: long ", "delta.distal_length: expected a number, got 'long'"),
    ("  encoder_bits: 23 ", "  encoder_bits: 23.5 ", "sea.encoder_bits: expected an integer"),
])
def test_bad_parameter_stops_the_node_naming_the_key(tmp_path, old, new, key):
    text = open(os.path.join(ROOT, "config", "omnid.yaml")).read()
    assert old in text
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace(old, new))
    _, out = launch(str(bad))
    fatal = [line for line in out.splitlines() if "[FATAL]" in line]
    assert len(fatal) == 1, out
    assert key in fatal[0]
    assert "exit code 1" in out
    assert "Traceback" not in out


def launch_robot(args, timeout=60):
    """omnid.launch (delta_node and base_node) with its own master; returns (status, output)."""
    env = dict(os.environ, ROS_HOME=os.environ.get("ROS_HOME", "/tmp/omnid-ros-home"))
    r = subprocess.run(["roslaunch", "-p", str(free_port()), "omnid", "omnid.launch",
                        "required:=true"] + args,
                       env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                       universal_newlines=True, timeout=timeout)
    return r.returncode, r.stdout


@pytest.mark.parametrize("args, key, nodes", [
    (["rate:=5000"], "parameter ~rate: expected a rate in Hz within 10..1000, got 5000", None),
    (["mode:=fly"], "parameter ~mode: expected one of brake, hold, gravity_comp", 1),
    (["payload:=payloads/no_such.yaml"], "parameter ~payload:", 1),
    (["payload:=payloads/pvc_pipes.yaml", "grasp:=3"], "parameter ~grasp: expected < 3", 1),
    (["base_source:=joystick"],
     "parameter ~source: expected one of recenter, cmd_vel, trajectory, stop", 1),
    (["kp_xy:=20.0"], "parameter ~recenter/kp_xy: 20.0 1/s is outside its tunable range 0.1..10",
     1),
])
def test_bad_driver_parameter_stops_the_node_naming_it(tmp_path, args, key, nodes):
    link = str(tmp_path / "links")
    _, out = launch_robot(["sim:=true", "link_dir:=%s" % link] + args)
    fatal = [line for line in out.splitlines() if "[FATAL]" in line]
    # both drivers check ~rate: the first to die ends the launch (required), the other may
    # have had time to say it too
    assert (1 <= len(fatal) <= 2) if nodes is None else len(fatal) == nodes, out
    assert all(key in line for line in fatal), fatal
    assert "exit code 1" in out and "Traceback" not in out


def test_bad_robot_parameter_stops_both_drivers(tmp_path):
    text = open(os.path.join(ROOT, "config", "omnid.yaml")).read()
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("stiffness: 60.1 ", "stiffness: -60.1 "))
    # the robot description is made from the same tree before any node starts: the launch
    # stops there, its one line naming the key
    status, out = launch_robot(["sim:=true", "link_dir:=%s" % (tmp_path / "links"),
                                "config:=%s" % bad])
    said = [line for line in out.splitlines() if line.startswith("omnid urdf: ")]
    assert status != 0 and len(said) == 1, out
    assert said[0].endswith("sea.stiffness: expected a positive number, got -60.1"), said
    assert "Traceback" not in out
    # without the description, each driver stops with its fatal line
    _, out = launch_robot(["sim:=true", "link_dir:=%s" % (tmp_path / "links"),
                           "config:=%s" % bad, "description:=false"])
    fatal = [line for line in out.splitlines() if "[FATAL]" in line]
    assert 1 <= len(fatal) <= 2, out  # delta_node and base_node, one line each (the first ends it)
    assert all("sea.stiffness: expected a positive number, got -60.1" in f for f in fatal)
    assert "exit code 1" in out and "Traceback" not in out


def test_a_bad_calibration_file_stops_the_delta_node_naming_its_key(tmp_path):
    """calibration:=FILE loads the robot's calibration (omnid calibrate robot's file) under
    delta_node's ~calibration; a spring 50 % stiffer than its rating is a failed fit."""
    bad = tmp_path / "omnid1_calibration.yaml"
    bad.write_text("robot: omnid1\nproximal_zero: [1, 2, 3]\nspring_zero: [0, 5, -5]\n"
                   "stiffness: [60.1, 90.0, 60.1]\n")
    _, out = launch_robot(["sim:=true", "link_dir:=%s" % (tmp_path / "links"),
                           "calibration:=%s" % bad])
    fatal = [line for line in out.splitlines() if "[FATAL]" in line]
    assert len(fatal) >= 1, out
    assert all("calibration.stiffness: expected each within 25 % of sea.stiffness" in f
               for f in fatal), fatal
    assert "exit code 1" in out and "Traceback" not in out



@pytest.mark.parametrize("edit, key", [
    # issue 17: a misspelt section silently dropped the dead-man requirement
    (lambda text: text + "\nstpo:\n  require_enable: true\n",
     "parameter ~stpo/require_enable: unknown to this node (did you mean ~stop?)"),
    (lambda text: text + "\nbaudrate: 115200\n", "parameter ~baudrate: unknown to this node"),
    # the SEAs' rated 9 Nm is a ceiling no file raises
    (lambda text: text.replace("  torque_limit: 9.0 ", "  torque_limit: 50.0 ", 1),
     "sea.torque_limit: expected at most 9.0, got 50.0"),
])
def test_an_unknown_or_over_the_ceiling_parameter_stops_the_node_naming_it(tmp_path, edit, key):
    text = open(os.path.join(ROOT, "config", "omnid.yaml")).read()
    bad = tmp_path / "bad.yaml"
    bad.write_text(edit(text))
    assert bad.read_text() != text
    _, out = launch(str(bad))
    fatal = [line for line in out.splitlines() if "[FATAL]" in line]
    assert len(fatal) == 1, out
    assert key in fatal[0], fatal[0]
    assert "exit code 1" in out and "Traceback" not in out



@pytest.mark.parametrize("args, key", [
    (["speed:=5.0"], "parameter ~speed: expected m/s within 0.01..1, got 5.0"),
    (["turn:=fast"], "parameter ~turn: expected rad/s within 0.01..2, got 'fast'"),
])
def test_a_bad_teleop_parameter_stops_it_naming_the_key(args, key):
    """teleop_keyboard reads its params once (omnid.nodes.teleop_params); a speed past 1 m/s
    would drive a base faster than anyone placing it by keys could stop."""
    env = dict(os.environ, ROS_HOME=os.environ.get("ROS_HOME", "/tmp/omnid-ros-home"))
    r = subprocess.run(["roslaunch", "-p", str(free_port()), "omnid", "teleop.launch"] + args,
                       env=env, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                       stderr=subprocess.STDOUT, universal_newlines=True, timeout=60)
    fatal = [line for line in r.stdout.splitlines() if "[FATAL]" in line]
    assert len(fatal) == 1, r.stdout
    assert "/omnid1/teleop_keyboard: " + key in fatal[0], fatal[0]
    assert "exit code 1" in r.stdout and "Traceback" not in r.stdout


def test_a_missing_port_is_an_error_on_the_console_within_seconds(tmp_path):
    """Issue 17: with no device at its port delta_node said only "Delta on ... at 100 Hz" and
    /diagnostics "link connecting".  The first failed open is now an ERROR naming the port."""
    port = str(tmp_path / "no_such_delta")
    seen = _console_until(["delta_port:=%s" % port, "base_port:=%s" % (tmp_path / "no_base")],
                          lambda line: "[ERROR]" in line and port in line)
    errors = [line for line in seen if "[ERROR]" in line and port in line]
    assert errors, "".join(seen[-20:])
    assert "delta_node: link connecting: %s: cannot open" % port in errors[0]


def _robot_dir(tmp_path, robot, devices, calibration=None):
    """A robots_dir with one robot's directory (config/robots/README.md's layout)."""
    d = tmp_path / "robots" / robot
    d.mkdir(parents=True)
    (d / "robot.yaml").write_text("devices:\n" + "".join(
        "  %s: %d\n" % kv for kv in sorted(devices.items())))
    if calibration is not None:
        (d / "calibration.yaml").write_text(calibration)
    return str(tmp_path / "robots")


def test_a_calibration_of_another_delta_stops_the_delta_node_naming_both_serials(tmp_path):
    """Issue 17: the robot directory pins its Delta; its calibration names the Delta it was
    measured on.  The two differing is another arm's calibration: refused at start-up."""
    robots = _robot_dir(tmp_path, "omnid1", {"delta_serial": 7, "base_serial": 8},
                        "robot: omnid1\nserial: 5\nproximal_zero: [1, 2, 3]\n")
    _, out = launch_robot(["sim:=true", "link_dir:=%s" % (tmp_path / "links"),
                           "robots_dir:=%s" % robots])
    fatal = [line for line in out.splitlines() if "[FATAL]" in line]
    assert len(fatal) == 1, out
    assert "calibration.yaml: calibration.serial: the calibration was measured on the Delta " \
           "with serial 5, but devices.delta_serial is 7" in fatal[0], fatal[0]
    assert "exit code 1" in out and "Traceback" not in out


def _console_until(args, stop, timeout=60.0):
    """roslaunch ``args`` until a console line satisfies ``stop``; the lines seen. Bounded."""
    import select
    import time
    env = dict(os.environ, ROS_HOME=os.environ.get("ROS_HOME", "/tmp/omnid-ros-home"))
    proc = subprocess.Popen(["roslaunch", "-p", str(free_port()), "omnid", "omnid.launch"]
                            + args, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            universal_newlines=True)
    seen, deadline = [], time.monotonic() + timeout
    try:
        while time.monotonic() < deadline:
            ready, _, _ = select.select([proc.stdout], [], [], 1.0)
            if ready:
                line = proc.stdout.readline()
                if not line:
                    break
                seen.append(line)
                if stop(line):
                    break
    finally:
        interrupt(proc)
    return seen


def test_another_delta_on_the_port_is_an_error_naming_the_port_and_both_serials(tmp_path):
    """Issue 17: the robot directory's devices pin the Delta (serial 7); the emulated Delta on
    the port reports serial 5.  delta_node refuses it at the handshake with an ERROR naming the
    port and both serials, and its safety status is not OK (tested in test/link and
    test_team_sim: the link not up is an ERROR)."""
    import sys
    links = tmp_path / "links"
    robots = _robot_dir(tmp_path, "omnid1", {"delta_serial": 7, "base_serial": 0})
    env = dict(os.environ, PYTHONPATH=os.path.join(ROOT, "src"))
    emu = subprocess.Popen([sys.executable, "-m", "omnid", "emulate", "--dir", str(links),
                            "--robot", "omnid1", "--devices", "delta", "--serial", "5"],
                           env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        port = str(links / "omnid1" / "delta")
        seen = _console_until(["sim:=true", "link_dir:=%s" % links, "robots_dir:=%s" % robots],
                              lambda line: "[ERROR]" in line and "serial 7" in line)
    finally:
        emu.terminate()
        emu.wait(timeout=10)
    errors = [line for line in seen if "[ERROR]" in line and "serial 7" in line]
    assert errors, "".join(seen[-20:])
    assert "%s: expected the delta with serial 7, found delta" % port in errors[0]
    assert "serial 5" in errors[0]


def test_the_build_installs_the_omnid_command_line_as_an_executable():
    """Issue 19: there was no `omnid` executable; catkin now installs scripts/omnid."""
    import json
    exe = os.path.join(ROOT, ".ws", "devel", "lib", "omnid", "omnid")
    r = subprocess.run([exe, "params", "--json"], stdout=subprocess.PIPE,
                       stderr=subprocess.PIPE, universal_newlines=True, timeout=60)
    assert r.returncode == 0, r.stderr
    k = json.loads(r.stdout)["stiffness_home_N_per_m"]
    assert abs(k[2] - 2021.0) < 1.0  # Table I's K_z at home (2021 N/m from the geometry)
