"""base_node's params object (omnid.nodes.base_params): read once, checked, each bad value one
line naming its key; the node's ``:ROS Parameters:`` block is the params class's.  Pure: no ROS
master (the node module is read as text, not imported)."""
import ast
import dataclasses
import os

import pytest

from omnid.driver.base import SOURCES
from omnid.nodes.base_params import BaseParams
from omnid.nodes.params import ParamError, names, read_params, ros_parameters_block
from omnid.tools.layers import package_root


def reader(values):
    return lambda name, default: values.get(name, default)


def test_the_defaults_are_the_documented_ones(monkeypatch):
    monkeypatch.delenv("OMNID_ROBOT", raising=False)
    p = read_params(BaseParams, reader({}))
    assert (p.robot, p.port, p.source, p.rate, p.rt_priority, p.robot_dir) == (
        "omnid1", "/dev/ttyUSB1", "recenter", 100.0, 10, "")
    monkeypatch.setenv("OMNID_ROBOT", "omnid3")  # the robot's name from the environment
    assert read_params(BaseParams, reader({})).robot == "omnid3"
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.rate = 50.0  # type: ignore[misc]


def test_every_good_value_is_taken_as_given():
    given = {"robot": "omnid2", "port": "/tmp/links/omnid2_base", "source": "cmd_vel",
             "rate": 250, "rt_priority": 0, "robot_dir": "/tmp/robots/omnid2"}
    p = read_params(BaseParams, reader(given))
    assert dataclasses.asdict(p) == given
    for source in SOURCES:
        assert read_params(BaseParams, reader({"source": source})).source == source
    assert read_params(BaseParams, reader({"rate": 10.0})).rate == 10.0  # both ends are in
    assert read_params(BaseParams, reader({"rate": 1000})).rate == 1000


BAD = [("robot", "omnid 1"), ("robot", 7), ("robot", ""), ("port", ""), ("port", None),
       ("source", "joystick"), ("source", "teleop"), ("rate", 5000), ("rate", 9.99),
       ("rate", float("nan")), ("rate", "100"), ("rate", True), ("rt_priority", 100),
       ("rt_priority", -1), ("rt_priority", 10.0), ("rt_priority", True), ("robot_dir", 3)]


@pytest.mark.parametrize("key, value", BAD, ids=["%s=%r" % b for b in BAD])
def test_a_bad_value_is_one_line_naming_its_key(key, value):
    with pytest.raises(ParamError) as err:
        read_params(BaseParams, reader({key: value}), "/omnid1/base_node")
    message = str(err.value)
    assert message.startswith("/omnid1/base_node: parameter ~%s: expected " % key)
    assert message.endswith("got %r" % (value,)) and "\n" not in message


def test_the_source_s_fatal_line_names_every_source():
    with pytest.raises(ParamError) as err:
        read_params(BaseParams, reader({"source": "joystick"}), "/omnid1/base_node")
    assert str(err.value) == ("/omnid1/base_node: parameter ~source: expected one of recenter, "
                              "cmd_vel, trajectory, stop, got 'joystick'")


def test_the_node_s_docstring_block_is_the_params_class_s():
    source = open(os.path.join(package_root(), "nodes", "base_node.py"), encoding="utf-8").read()
    doc = ast.get_docstring(ast.parse(source))
    assert ros_parameters_block(BaseParams) in doc  # the block's lines, in its order
    # the names the node knows (any other private parameter is refused): these and the link's
    # (omnid.nodes.common.LINK_PARAMS: baudrate, latency, retries)
    assert names(BaseParams) == ("robot", "port", "source", "rate", "rt_priority", "robot_dir")
