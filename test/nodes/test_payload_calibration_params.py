"""payload_calibration's inputs (omnid.nodes.payload_calibration_params): it reads no private
parameter (an anonymous node; its docstring's ``:ROS Parameters:`` block says so and is the
params class's), and the command line's options are checked once into a frozen LiveOptions,
each refusal one line naming the option.  Pure: no ROS master (the node module is read as text,
not imported)."""
import ast
import dataclasses
import os

import pytest

from omnid.config import default_config_dir
from omnid.nodes.params import names, read_params, ros_parameters_block
from omnid.nodes.payload_calibration_params import (
    LiveError,
    PayloadCalibrationParams,
    live_options,
)
from omnid.team import payload_routine as pr
from omnid.tools.layers import package_root

PVC = os.path.join(default_config_dir(), "payloads", "pvc_pipes.yaml")  # three grasps


def test_it_reads_no_private_parameter():
    asked = []
    p = read_params(PayloadCalibrationParams, lambda n, d: asked.append(n))
    assert names(PayloadCalibrationParams) == () and asked == []
    assert dataclasses.is_dataclass(p) and PayloadCalibrationParams.__dataclass_params__.frozen


def test_the_node_s_docstring_block_is_the_params_class_s():
    source = open(os.path.join(package_root(), "nodes", "payload_calibration.py"),
                  encoding="utf-8").read()
    doc = ast.get_docstring(ast.parse(source))
    lines = [line.strip() for line in doc.splitlines()]
    block = ros_parameters_block(PayloadCalibrationParams).splitlines()
    assert block == [":ROS Parameters:"]
    at = lines.index(block[0])
    assert lines[at + 1].startswith("none: an anonymous node")
    assert "get_param" not in source  # (nor does it read one anywhere else)


def test_the_defaults_are_one_robot_per_grasp_and_every_step(tmp_path):
    bag, out = str(tmp_path / "live.bag"), str(tmp_path / "pvc.yaml")
    o = live_options(bag, PVC, out, None, None)
    assert (o.bag, o.payload_path, o.out) == (bag, PVC, out)
    assert o.payload.name == "pvc_pipes" and len(o.payload.grasps) == 3
    assert o.robots == ("omnid1", "omnid2", "omnid3")
    assert o.stages == pr.DEFAULT_STAGES and len(o.stages) == 4
    o = live_options(bag, PVC, out, ["a", "b", "c"], ["tilt_x", "set_down"])
    assert o.robots == ("a", "b", "c") and [s.name for s in o.stages] == ["tilt_x", "set_down"]
    with pytest.raises(dataclasses.FrozenInstanceError):
        o.out = "elsewhere.yaml"  # type: ignore[misc]


def _bad(tmp_path, key):
    """The options with ``key``'s value bad, every other good; the message expected."""
    bag, out = str(tmp_path / "live.bag"), str(tmp_path / "pvc.yaml")
    args = {"bag_path": bag, "payload_path": PVC, "out": out, "robots": None, "steps": None}
    if key == "bag":
        (tmp_path / "live.bag").write_text("")
        return args, "%s exists already: a bag is never overwritten" % bag
    if key == "out":
        args["out"] = str(tmp_path / "nowhere" / "pvc.yaml")
        return args, "--out: %s: no such directory" % (tmp_path / "nowhere")
    if key == "payload":
        args["payload_path"] = str(tmp_path / "none.yaml")
        return args, "--payload: "
    if key == "robots":
        args["robots"] = ["omnid1", "omnid2"]
        return args, "2 robots for pvc_pipes's 3 grasps"
    args["steps"] = ["set_down", "tilt_z", "spin"]
    return args, ("--steps: unknown tilt_z, spin (known: set_down, tilt_x, tilt_y, "
                  "tilt_y_back)")


@pytest.mark.parametrize("key", ["bag", "out", "payload", "robots", "steps"])
def test_a_bad_option_is_one_line_naming_it(tmp_path, key):
    args, expected = _bad(tmp_path, key)
    with pytest.raises(LiveError) as err:
        live_options(**args)
    message = str(err.value)
    assert message.startswith(expected) and "\n" not in message
    if key == "payload":
        assert "none.yaml" in message


def test_the_bag_is_checked_first(tmp_path):
    (tmp_path / "live.bag").write_text("")
    with pytest.raises(LiveError, match="exists already"):
        live_options(str(tmp_path / "live.bag"), str(tmp_path / "none.yaml"),
                     str(tmp_path / "nowhere" / "x.yaml"), ["a"], ["spin"])
