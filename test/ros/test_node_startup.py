"""Node start-up against a real ROS master: a bad parameter stops the node with one fatal line
naming the key.  Needs the built workspace sourced (``make test`` does that)."""
import os
import socket
import subprocess

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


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
