"""sim_node's params (omnid.nodes.sim_node_params): read once, checked, each bad value one line
naming its key; the scenario they name has a payload and the robots fit its grasps, or the line
names the key; the node's ``:ROS Parameters:`` block is the params class's.  Pure: no ROS master
(the node module is read as text, not imported)."""
import ast
import dataclasses
import os

import pytest

from omnid.nodes.params import ParamError, names, read_params, ros_parameters_block
from omnid.nodes.sim_node_params import SimParams, sim_team
from omnid.tools.layers import package_root

OWNER = "/sim_node"


def params(**values):
    return read_params(SimParams, lambda name, default: values.get(name, default), OWNER)


def test_the_defaults_are_the_documented_ones():
    p = params()
    assert (p.scenario, p.robots, p.link_dir, p.push_at, p.human_hold, p.rt_priority) == (
        "pvc_float", None, "/tmp/omnid", -1.0, 0.5, 0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.push_at = 3.0  # type: ignore[misc]
    assert names(SimParams) == ("scenario", "robots", "link_dir", "push_at", "human_hold",
                                "rt_priority")
    # roslaunch's value="-1" is an int: taken as it is
    assert params(push_at=-1, human_hold=10).push_at == -1


BAD = [("scenario", "pvc_floating"), ("scenario", ["pvc_float"]), ("robots", "3"),
       ("robots", 2.0), ("robots", True), ("link_dir", ""), ("link_dir", None),
       ("push_at", "3"), ("push_at", float("nan")), ("push_at", True), ("human_hold", 0.0),
       ("human_hold", 10.5), ("human_hold", "0.5"), ("rt_priority", 100), ("rt_priority", -1),
       ("rt_priority", 5.0)]


@pytest.mark.parametrize("key, value", BAD, ids=["%s=%r" % b for b in BAD])
def test_a_bad_value_is_one_line_naming_its_key(key, value):
    with pytest.raises(ParamError) as err:
        params(**{key: value})
    message = str(err.value)
    assert message.startswith("/sim_node: parameter ~%s: expected " % key)
    assert message.endswith("got %r" % (value,)) and "\n" not in message


def test_the_node_s_docstring_block_is_the_params_class_s():
    path = os.path.join(package_root(), "nodes", "sim_node.py")
    doc = ast.get_docstring(ast.parse(open(path, encoding="utf-8").read()))
    lines = [line.strip() for line in doc.splitlines()]
    for line in ros_parameters_block(SimParams).splitlines():
        assert line.strip() in lines, line


def test_the_robots_default_to_one_per_grasp_and_fit_the_grasps():
    spec, robots = sim_team(params(), OWNER)
    assert spec["payload"] == "payloads/pvc_pipes.yaml" and robots == 3
    assert sim_team(params(robots=2), OWNER)[1] == 2
    assert sim_team(params(scenario="table_float"), OWNER)[1] == 5
    for n in (0, 4, -1):
        with pytest.raises(ParamError) as err:
            sim_team(params(robots=n), OWNER)
        assert str(err.value) == ("/sim_node: parameter ~robots: expected 1..3 robots (the "
                                  "grasps of the payload), got %d" % n)


def test_a_scenario_without_a_payload_is_one_line_naming_it():
    with pytest.raises(ParamError) as err:
        sim_team(params(scenario="walk_the_dog"), OWNER)
    assert str(err.value) == ("/sim_node: parameter ~scenario: walk_the_dog has no payload to "
                              "simulate a team with")
