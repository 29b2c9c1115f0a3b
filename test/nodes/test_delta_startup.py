"""delta_node's start-up (omnid.nodes.delta_startup, omnid.nodes.delta_notes): the payload file
and ~grasp, the ~config record, what it says before the link starts and the torque refusal it
starts with, each tick's lines, the services' refusals.  Pure: no ROS master."""
import os
from types import SimpleNamespace as NS

import pytest
import yaml

from omnid.config import default_config_dir, load_robot_config
from omnid.nodes import delta_notes as N
from omnid.nodes.delta_params import DeltaParams
from omnid.nodes.delta_startup import config_record, payload_path, read_payload
from omnid.nodes.params import ParamError, read_params

CONFIG = default_config_dir()


def params(**values):
    values.setdefault("robot", "omnid2")
    return read_params(DeltaParams, lambda name, default: values.get(name, default))


def test_the_payload_file_is_config_relative_and_read_once():
    assert read_payload(params(), CONFIG) == (None, None)
    payload, data = read_payload(params(payload="payloads/pvc_pipes.yaml", grasp=2), CONFIG)
    assert payload.name == "pvc_pipes" and len(payload.grasps) == 3
    assert data["name"] == "pvc_pipes"  # the file's contents, for ~config
    assert payload_path("payloads/x.yaml", "/c") == "/c/payloads/x.yaml"
    assert payload_path("/abs/x.yaml", "/c") == "/abs/x.yaml"


def test_a_bad_payload_or_grasp_is_a_line_naming_its_key(tmp_path):
    with pytest.raises(ParamError, match=r"^parameter ~payload: .*nothing\.yaml"):
        read_payload(params(payload=str(tmp_path / "nothing.yaml")), CONFIG)
    with pytest.raises(ParamError) as err:
        read_payload(params(payload="payloads/pvc_pipes.yaml", grasp=3), CONFIG)
    assert str(err.value) == "parameter ~grasp: expected < 3 (the grasps of pvc_pipes), got 3"


def test_config_records_the_parameters_and_the_calibration_it_converts_with(tmp_path):
    p = params(port="/dev/pts/4", payload="payloads/single_5kg.yaml", mode="float", rate=200.0)
    tree = {"robot": "omnid2", "control": {"gains": (1.0, 2.0)}}
    rec = config_record(p, {"name": "single_5kg"}, tree, "")
    assert rec == {"robot": "omnid2", "port": "/dev/pts/4", "payload": "payloads/single_5kg.yaml",
                   "payload_data": {"name": "single_5kg"}, "grasp": 0, "mode": "float",
                   "rate": 200.0, "config": {"robot": "omnid2", "control": {"gains": [1.0, 2.0]}}}
    (tmp_path / "calibration.yaml").write_text(yaml.safe_dump({"serial_number": 5}))
    assert config_record(p, None, tree, str(tmp_path))["config"]["calibration"] == {
        "serial_number": 5}  # the robot directory's file, when the tree has none
    given = dict(tree, calibration={"serial_number": 7})
    assert config_record(p, None, given, str(tmp_path))["config"]["calibration"] == {
        "serial_number": 7}
    assert "calibration" not in config_record(p, None, tree, str(tmp_path / "none"))["config"]


def test_an_uncalibrated_arm_refuses_torque_modes_unless_allowed():
    refusal, notes = N.startup_notes(params(port="/dev/ttyUSB1"), "/r/omnid2", calibrated=False,
                                     serial=0, port_there=False)
    assert refusal == ("omnid2 has no calibration (/r/omnid2/calibration.yaml: omnid calibrate "
                       "robot writes it; allow_uncalibrated:=true for bench testing)")
    assert notes == [
        ("info", "omnid2: Delta on /dev/ttyUSB1 at 100 Hz, asking for hold"),
        ("warn", "omnid2: /dev/ttyUSB1 is not there (yet): waiting for it"),
        ("warn", "omnid2: uncalibrated: every torque mode is refused unless /dev/ttyUSB1 is an "
                 "emulator's (%s)" % refusal),
        ("warn", "omnid2: the Delta is not pinned: any Delta on /dev/ttyUSB1 is accepted (set "
                 "devices/delta_serial in /r/omnid2/robot.yaml)")]
    refusal, notes = N.startup_notes(params(allow_uncalibrated=True), "", False, 0, True)
    assert refusal == "" and [level for level, _ in notes] == ["info", "warn", "warn"]
    assert "<robot_dir>/calibration.yaml" in notes[1][1] and "~allow_uncalibrated" in notes[1][1]


def test_a_calibrated_pinned_arm_says_its_serial():
    refusal, notes = N.startup_notes(params(rate=250.0, mode="float"), "", True, 5, True)
    assert refusal == "" and notes == [
        ("info", "omnid2: Delta on /dev/ttyUSB0 at 250 Hz, asking for float"),
        ("info", "omnid2: the Delta pinned to serial 5, its calibration's")]
    assert N.startup_notes(params(), "", False, 5, True)[1][-1] == (
        "info", "omnid2: the Delta pinned to serial 5")  # devices/delta_serial's


def test_each_tick_s_lines():
    assert N.mode_note("omnid2", "hold", "link lost") == ("warn", "omnid2: hold: link lost")
    assert N.mode_note("omnid2", "hold", "") == ("info", "omnid2: hold")
    assert N.mode_note("omnid2", "float", "starting up") == ("info", "omnid2: float: starting up")
    r = NS(tick=12, inputs=(("set_point", {}, True, ""), ("trajectory", {}, False, "too far")),
           requests=(("float", True, ""), ("motion", False, "carrying 50 N")))
    assert N.tick_notes("omnid2", r) == [("warn", "omnid2: trajectory refused: too far"),
                                         ("info", "omnid2: mode float (tick 12)"),
                                         ("warn", "omnid2: mode motion refused: carrying 50 N")]


def test_the_services_refuse_what_the_driver_cannot_take():
    assert N.unknown_mode("float") is None
    assert N.unknown_mode("floating") == (
        "unknown mode 'floating'; known: brake, hold, gravity_comp, float, approx_float, "
        "impedance, motion")
    assert [N.unknown_stop_action(a) for a in N.STOP_ACTIONS] == [None] * 3
    assert N.unknown_stop_action("push") == (
        "action: expected press, release or resume, got 'push'")
    startup = load_robot_config(os.path.join(CONFIG, "omnid.yaml")).control.startup
    assert N.startup_bound(startup) == pytest.approx(
        startup.timeout + 2 * startup.stroke_period + 2.0)
    assert N.startup_bound(NS(timeout=3.0, stroke_period=0.8)) == pytest.approx(6.6)
