"""The nodes' params objects (omnid.nodes.params): read once, checked, each bad value one line
naming its key; the node's ``:ROS Parameters:`` block is the params class's (it cannot go stale).
Pure: no ROS master (the node module is read as text, not imported)."""
import ast
import dataclasses
import os

import pytest

from omnid.nodes.params import DeltaParams, ParamError, names, read_params, ros_parameters_block
from omnid.tools.layers import package_root


def reader(values):
    return lambda name, default: values.get(name, default)


def test_the_defaults_are_the_documented_ones(monkeypatch):
    monkeypatch.delenv("OMNID_ROBOT", raising=False)
    p = read_params(DeltaParams, reader({}))
    assert (p.robot, p.port, p.payload, p.grasp, p.mode, p.rate, p.publish_tf,
            p.allow_uncalibrated, p.rt_priority, p.robot_dir) == (
        "omnid1", "/dev/ttyUSB0", "", 0, "hold", 100.0, True, False, 10, "")
    monkeypatch.setenv("OMNID_ROBOT", "omnid3")  # the robot's name from the environment
    assert read_params(DeltaParams, reader({})).robot == "omnid3"
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.rate = 50.0  # type: ignore[misc]


BAD = [("robot", "omnid 1"), ("robot", 7), ("port", ""), ("payload", None), ("grasp", -1),
       ("grasp", True), ("mode", "floating"), ("rate", 5.0), ("rate", float("nan")),
       ("rate", "100"), ("publish_tf", "yes"), ("allow_uncalibrated", 1), ("rt_priority", 100),
       ("robot_dir", 3)]


@pytest.mark.parametrize("key, value", BAD, ids=["%s=%r" % b for b in BAD])
def test_a_bad_value_is_one_line_naming_its_key(key, value):
    with pytest.raises(ParamError) as err:
        read_params(DeltaParams, reader({key: value}), "/omnid1/delta_node")
    message = str(err.value)
    assert message.startswith("/omnid1/delta_node: parameter ~%s: expected " % key)
    assert message.endswith("got %r" % (value,)) and "\n" not in message


def test_the_node_s_docstring_block_is_the_params_class_s():
    source = open(os.path.join(package_root(), "nodes", "delta_node.py"), encoding="utf-8").read()
    doc = ast.get_docstring(ast.parse(source))
    block = ros_parameters_block(DeltaParams)
    lines = [line.strip() for line in doc.splitlines()]
    for line in block.splitlines():
        assert line.strip() in lines, line
    assert set(names(DeltaParams)) >= {"robot", "port", "payload", "grasp", "mode", "rate"}
