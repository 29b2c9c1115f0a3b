"""teleop_keyboard's params (omnid.nodes.teleop_params): read once, checked, each bad value one
line naming its key, the twist's speeds within what a person steering a base by keys can use;
the node's ``:ROS Parameters:`` block is the params class's.  robot_params reads none of its
own (NoParams).  Pure: no ROS master (the node modules are read as text, not imported)."""
import ast
import dataclasses
import os

import pytest

from omnid.nodes.params import NoParams, ParamError, names, read_params, ros_parameters_block
from omnid.nodes.teleop_params import TeleopParams
from omnid.tools.layers import package_root

OWNER = "/omnid2/teleop_keyboard"


def params(**values):
    return read_params(TeleopParams, lambda name, default: values.get(name, default), OWNER)


def doc_lines(node):
    path = os.path.join(package_root(), "nodes", node + ".py")
    doc = ast.get_docstring(ast.parse(open(path, encoding="utf-8").read()))
    return [line.strip() for line in doc.splitlines()]


def test_the_defaults_are_the_documented_ones():
    p = params()
    assert (p.speed, p.turn, p.hold, p.rate) == (0.1, 0.3, 0.6, 10.0)
    assert names(TeleopParams) == ("speed", "turn", "hold", "rate")
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.speed = 2.0  # type: ignore[misc]
    # roslaunch's value="20" is an int: taken as it is; the range's ends are in it
    assert params(rate=20, speed=1.0, turn=0.01).rate == 20


BAD = [("speed", 0.0), ("speed", 1.5), ("speed", "0.1"), ("speed", float("nan")),
       ("turn", 2.5), ("turn", -0.3), ("turn", True), ("hold", 0.05), ("hold", None),
       ("rate", 1.0), ("rate", 51), ("rate", float("inf"))]


@pytest.mark.parametrize("key, value", BAD, ids=["%s=%r" % b for b in BAD])
def test_a_bad_value_is_one_line_naming_its_key(key, value):
    with pytest.raises(ParamError) as err:
        params(**{key: value})
    message = str(err.value)
    assert message.startswith("%s: parameter ~%s: expected " % (OWNER, key))
    assert message.endswith("got %r" % (value,)) and "\n" not in message


def test_the_node_s_docstring_block_is_the_params_class_s():
    lines = doc_lines("teleop_keyboard")
    for line in ros_parameters_block(TeleopParams).splitlines():
        assert line.strip() in lines, line


def test_robot_params_reads_no_private_parameter_of_its_own():
    assert names(NoParams) == ()
    assert read_params(NoParams, lambda name, default: 1 / 0, "/robot_params") == NoParams()
    assert ":ROS Parameters:" in doc_lines("robot_params")
