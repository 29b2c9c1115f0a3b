"""delta_node's params object (omnid.nodes.delta_params): read once, checked, each bad value one
line naming its key; the node's ``:ROS Parameters:`` block is the params class's (it cannot go
stale).  Pure: no ROS master (the node module is read as text, not imported)."""
import ast
import dataclasses
import os

import pytest

from omnid.control.arm_controller import Mode
from omnid.nodes.delta_params import MODES, DeltaParams
from omnid.nodes.params import ParamError, names, read_params, ros_parameters_block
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
    assert read_params(DeltaParams, reader({"robot": "omnid2"})).robot == "omnid2"
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.rate = 50.0  # type: ignore[misc]


def test_the_modes_asked_for_are_the_controller_s():
    assert MODES == tuple(m.value for m in Mode)  # set_mode lists them in this order
    for mode in MODES:
        assert read_params(DeltaParams, reader({"mode": mode})).mode == mode


BAD = [("robot", "omnid 1"), ("robot", 7), ("port", ""), ("payload", None), ("grasp", -1),
       ("grasp", True), ("mode", "floating"), ("rate", 5.0), ("rate", 1000.5),
       ("rate", float("nan")), ("rate", "100"), ("publish_tf", "yes"),
       ("allow_uncalibrated", 1), ("rt_priority", 100), ("rt_priority", 1.5), ("robot_dir", 3)]


@pytest.mark.parametrize("key, value", BAD, ids=["%s=%r" % b for b in BAD])
def test_a_bad_value_is_one_line_naming_its_key(key, value):
    with pytest.raises(ParamError) as err:
        read_params(DeltaParams, reader({key: value}), "/omnid1/delta_node")
    message = str(err.value)
    assert message.startswith("/omnid1/delta_node: parameter ~%s: expected " % key)
    assert message.endswith("got %r" % (value,)) and "\n" not in message


def test_the_bounds_are_taken():
    p = read_params(DeltaParams, reader({"rate": 10, "rt_priority": 0, "grasp": 3}))
    assert (p.rate, p.rt_priority, p.grasp) == (10, 0, 3)
    assert read_params(DeltaParams, reader({"rate": 1000.0, "rt_priority": 99})).rate == 1000.0


def parameters_block(doc):
    """The docstring's ``:ROS Parameters:`` line and the ``~name`` lines right after it."""
    lines = doc.splitlines()
    start = lines.index(":ROS Parameters:")
    block = [lines[start]]
    for line in lines[start + 1:]:
        if not line.startswith("    ``~"):
            break
        block.append(line)
    return "\n".join(block)


def test_the_node_s_docstring_block_is_the_params_class_s():
    path = os.path.join(package_root(), "nodes", "delta_node.py")
    doc = ast.get_docstring(ast.parse(open(path, encoding="utf-8").read()))
    assert parameters_block(doc) == ros_parameters_block(DeltaParams)
    assert set(names(DeltaParams)) == {"robot", "port", "payload", "grasp", "mode", "rate",
                                       "publish_tf", "allow_uncalibrated", "rt_priority",
                                       "robot_dir"}
