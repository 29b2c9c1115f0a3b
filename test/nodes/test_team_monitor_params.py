"""team_monitor's params (omnid.nodes.team_monitor_params): read once, checked, each bad value one
line naming its key; the files they name agree or the line names the key that does not; the
node's ``:ROS Parameters:`` block is the params class's.  Pure: no ROS master (the node module is
read as text, not imported)."""
import ast
import dataclasses
import os

import pytest

from omnid.nodes.params import ParamError, names, read_params, ros_parameters_block
from omnid.nodes.team_monitor_params import TeamMonitorParams, config_path, team_setup
from omnid.tools.layers import package_root

OWNER = "/team_monitor"


def reader(values):
    return lambda name, default: values.get(name, default)


def params(**values):
    return read_params(TeamMonitorParams, reader(values), OWNER)


def test_the_defaults_are_the_documented_ones():
    p = params()
    assert (p.team_file, p.world_frames, p.payload, p.robots, p.rate) == (
        "", False, None, None, 10.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.rate = 5.0  # type: ignore[misc]
    assert names(TeamMonitorParams) == ("team_file", "world_frames", "payload", "robots", "rate")


BAD = [("team_file", None), ("team_file", 3), ("world_frames", "true"), ("world_frames", 1),
       ("payload", ""), ("payload", 7), ("robots", "omnid1"), ("robots", ["omnid1", 2]),
       ("robots", ["omnid 1"]), ("robots", ["/omnid1"]), ("rate", 0.4), ("rate", 101.0),
       ("rate", float("inf")), ("rate", "10"), ("rate", True)]


@pytest.mark.parametrize("key, value", BAD, ids=["%s=%r" % b for b in BAD])
def test_a_bad_value_is_one_line_naming_its_key(key, value):
    with pytest.raises(ParamError) as err:
        params(**{key: value})
    message = str(err.value)
    assert message.startswith("/team_monitor: parameter ~%s: expected " % key)
    assert message.endswith("got %r" % (value,)) and "\n" not in message


def test_the_node_s_docstring_block_is_the_params_class_s():
    path = os.path.join(package_root(), "nodes", "team_monitor.py")
    doc = ast.get_docstring(ast.parse(open(path, encoding="utf-8").read()))
    lines = [line.strip() for line in doc.splitlines()]
    for line in ros_parameters_block(TeamMonitorParams).splitlines():
        assert line.strip() in lines, line


def test_without_a_team_file_the_pvc_assembly_and_omnid1_to_3():
    s = team_setup(params(), OWNER)
    assert s.team is None and s.payload_file == "payloads/pvc_pipes.yaml"
    assert len(s.payload.grasps) == 3 and s.robots == ("omnid1", "omnid2", "omnid3")


def test_the_team_file_gives_the_payload_and_the_robots_by_grasp():
    s = team_setup(params(team_file="teams/pvc_team.yaml", world_frames=True), OWNER)
    assert s.team is not None and s.payload_file == s.team.payload == "payloads/pvc_pipes.yaml"
    assert s.robots == ("omnid1", "omnid2", "omnid3")
    assert [r.start for r in s.team.robots][0] == (0.9, 0.0, 0.0)
    # the robots given win over the defaults, in grasp order
    s = team_setup(params(robots=["c", "b", "a"]), OWNER)
    assert s.robots == ("c", "b", "a")


def problem(**values):
    with pytest.raises(ParamError) as err:
        team_setup(params(**values), OWNER)
    message = str(err.value)
    assert "\n" not in message
    return message


def test_files_that_disagree_are_one_line_naming_the_key(tmp_path):
    assert problem(world_frames=True) == (
        "/team_monitor: parameter ~world_frames: true needs ~team_file (the start poses)")
    assert problem(team_file="teams/none.yaml").startswith(
        "/team_monitor: parameter ~team_file: ")
    assert problem(payload="payloads/none.yaml").startswith("/team_monitor: parameter ~payload: ")
    assert problem(robots=["omnid1", "omnid2"]) == (
        "/team_monitor: parameter ~robots: expected a list of 3 robot namespaces (one per "
        "grasp), got ['omnid1', 'omnid2']")
    two = tmp_path / "two.yaml"
    two.write_text("payload: payloads/pvc_pipes.yaml\nrobots:\n"
                   "  omnid1: {grasp: 0, start: [0, 0, 0]}\n  omnid2: {grasp: 1, start: [1, 0, 0]}\n")
    assert problem(team_file=str(two)) == (
        "/team_monitor: parameter ~team_file: 2 robots for the 3 grasps of "
        "payloads/pvc_pipes.yaml")
    far = tmp_path / "far.yaml"
    far.write_text("payload: payloads/pvc_pipes.yaml\nrobots:\n"
                   "  omnid1: {grasp: 0, start: [0, 0, 0]}\n  omnid2: {grasp: 1, start: [1, 0, 0]}\n"
                   "  omnid9: {grasp: 3, start: [2, 0, 0]}\n")
    assert problem(team_file=str(far)) == (
        "/team_monitor: parameter ~team_file: robot omnid9's grasp is not in "
        "payloads/pvc_pipes.yaml (3 grasps)")
    # ~payload names another payload than the team file's: its grasps are the count
    assert problem(team_file="teams/pvc_team.yaml", payload="payloads/single_5kg.yaml") == (
        "/team_monitor: parameter ~team_file: robot omnid2's grasp is not in "
        "payloads/single_5kg.yaml (1 grasps)")


def test_paths_are_config_relative_unless_absolute():
    assert config_path("/x/y.yaml") == "/x/y.yaml"
    assert config_path("teams/pvc_team.yaml").endswith(os.path.join("config", "teams",
                                                                    "pvc_team.yaml"))
