"""The one parameter schema: every bad value is one error naming its key."""
import copy
import os

import pytest
import yaml

from omnid.config import (
    ConfigError,
    default_robot_file,
    load_payload,
    load_robot_config,
    payload_from_dict,
    robot_config_from_dict,
)

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PAYLOADS = os.path.join(ROOT, "config", "payloads")


@pytest.fixture()
def robot():
    with open(default_robot_file()) as f:
        return yaml.safe_load(f)


def test_robot_file_loads_into_frozen_objects():
    cfg = load_robot_config()
    assert cfg.delta.distal_length == 0.368
    assert cfg.delta.gimbal_offset == pytest.approx(0.06028, abs=1e-5)
    assert cfg.sea.stiffness == 60.1 and cfg.sea.encoder_bits == 23
    assert cfg.gimbal_encoder_bits == 12
    with pytest.raises(Exception):
        cfg.delta.distal_length = 1.0  # frozen


def test_explicit_gimbal_offset_overrides_the_derivation(robot):
    robot["delta"]["gimbal_offset"] = 0.05
    cfg = robot_config_from_dict(robot)
    assert cfg.delta.gimbal_offset == 0.05
    assert cfg.delta.home_position[2] == pytest.approx(0.420 - (0.06028 - 0.05), abs=1e-5)


@pytest.mark.parametrize("path, value, message", [
    (("delta", "distal_length"), -0.368, "delta.distal_length: expected a positive number, got -0.368"),
    (("delta", "distal_length"), "long", "delta.distal_length: expected a number, got 'long'"),
    (("delta", "distal_length"), None, "delta.distal_length: expected a number, got None"),
    (("delta", "platform_radius"), 0.3, "delta.platform_radius: expected less than base_radius"),
    (("delta", "joint_max"), -0.5, "delta.joint_max: expected greater than joint_min"),
    (("delta", "home_theta"), 1.9, "delta.home_theta: expected within"),
    (("delta", "base_radius"), 0.35, r"delta.home_height: home pose: expected R - r \+ L cos"),
    (("delta", "boundary_band"), 0.2, "delta.boundary_band: expected less than workspace_radius"),
    (("sea", "stiffness"), 0, "sea.stiffness: expected a positive number, got 0"),
    (("sea", "encoder_bits"), 23.5, "sea.encoder_bits: expected an integer, got 23.5"),
    (("sea", "encoder_bits"), 40, r"sea.encoder_bits: expected an integer within \[8, 32\]"),
    (("masses", "gimbal_mass"), -0.1, "masses.gimbal_mass: expected a non-negative number"),
    (("base", "wheel_radius"), float("nan"), "base.wheel_radius: expected a finite number"),
    (("safety", "max_wrist_stiffness"), True, "safety.max_wrist_stiffness: expected a number, got True"),
])
def test_bad_robot_value_names_the_key(robot, path, value, message):
    robot[path[0]][path[1]] = value
    with pytest.raises(ConfigError, match=message):
        robot_config_from_dict(robot, source="test.yaml")


@pytest.mark.parametrize("path, message", [
    (("delta", "distal_length"), "test.yaml: delta.distal_length: missing"),
    (("sea",), "test.yaml: sea: missing"),
])
def test_missing_robot_key_is_named(robot, path, message):
    node = robot
    for k in path[:-1]:
        node = node[k]
    del node[path[-1]]
    with pytest.raises(ConfigError, match=message):
        robot_config_from_dict(robot, source="test.yaml")


def test_misspelt_key_is_an_error_not_a_default(robot):
    robot["sea"]["stifness"] = 60.1
    with pytest.raises(ConfigError, match="sea.stifness: unknown key"):
        robot_config_from_dict(robot)


def test_unreadable_and_invalid_files(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        load_robot_config(str(tmp_path / "nope.yaml"))
    bad = tmp_path / "bad.yaml"
    bad.write_text("delta: [unclosed\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_robot_config(str(bad))
    top = tmp_path / "list.yaml"
    top.write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match="<top>: expected a mapping, got list"):
        load_robot_config(str(top))


def test_payload_files_load():
    pvc = load_payload(os.path.join(PAYLOADS, "pvc_pipes.yaml"))
    assert pvc.mass == pytest.approx(15.6)
    assert len(pvc.grasps) == 3
    hinged = load_payload(os.path.join(PAYLOADS, "hinged_panel.yaml"))
    assert len(hinged.bodies) == 2 and len(hinged.hinges) == 1
    assert [g.body for g in hinged.grasps] == [0, 0, 1]
    single = load_payload(os.path.join(PAYLOADS, "single_5kg.yaml"))
    assert single.mass == 5.0 and len(single.grasps) == 1


@pytest.mark.parametrize("change, message", [
    (lambda d: d.update(mass=-1.0), r"mass: expected within \[0.01, 1000.0\], got -1.0"),
    (lambda d: d.update(mass=1e-300), r"mass: expected within \[0.01, 1000.0\], got 1e-300"),
    (lambda d: d.update(com=[0.0, 0.0, 1e9]), "com: expected each within \\+-20 m"),
    (lambda d: d.update(com=[0, 0]), "com: expected a list of 3 numbers"),
    (lambda d: d.pop("grasps"), "grasps: missing"),
    (lambda d: d.update(grasps=[]), "grasps: expected a non-empty list"),
    (lambda d: d["grasps"][1].update(position=[0, "x", 0]), r"grasps\[1\].position: expected a list of 3 finite numbers"),
    (lambda d: d["grasps"][0].update(body=1), r"grasps\[0\].body: expected an integer within \[0, 0\]"),
    (lambda d: d.update(hinges=[{"point": [0, 0, 0], "axis": [0, 0, 1]}]), "hinges: expected 0 hinge"),
])
def test_bad_payload_value_names_the_key(change, message):
    with open(os.path.join(PAYLOADS, "pvc_pipes.yaml")) as f:
        data = yaml.safe_load(f)
    change(data)
    with pytest.raises(ConfigError, match=message):
        payload_from_dict(data, source="p.yaml")


def test_bad_hinge_axis_is_named():
    with open(os.path.join(PAYLOADS, "hinged_panel.yaml")) as f:
        data = yaml.safe_load(f)
    broken = copy.deepcopy(data)
    broken["hinges"][0]["axis"] = [0, 0, 0]
    with pytest.raises(ConfigError, match=r"hinges\[0\].axis: expected a non-zero vector"):
        payload_from_dict(broken)
    both = copy.deepcopy(data)
    both["mass"] = 3.0
    with pytest.raises(ConfigError, match="give either a top-level mass or bodies"):
        payload_from_dict(both)


def test_control_sections_load_and_are_validated(robot):
    cfg = robot_config_from_dict(robot)
    assert cfg.control.limits.torque_limit == 9.0
    assert cfg.control.startup.window == 0.5
    assert cfg.control.impedance.stiffness == (300.0, 300.0, 300.0)
    assert cfg.recenter.kp_xy == 1.5 and cfg.base_trajectory.kp_xy == 1.0
    bad = copy.deepcopy(robot)
    bad["sea"]["torque_limit"] = 6.0  # a robot whose SEAs are lowered: the control's follow
    bad["control"]["limits"]["torque_limit"] = 8.0
    with pytest.raises(ConfigError, match=r"control.limits.torque_limit: expected at most the "
                                          r"SEA's continuous limit"):
        robot_config_from_dict(bad, source="t.yaml")
    bad = copy.deepcopy(robot)
    bad["control"]["startup"]["window"] = -0.5
    with pytest.raises(ConfigError, match=r"t.yaml: control.startup: StartupConfig.window: "
                                          r"expected a positive number, got -0.5"):
        robot_config_from_dict(bad, source="t.yaml")
    bad = copy.deepcopy(robot)
    bad["control"]["impedance"]["stiffness"] = [300, 300]
    with pytest.raises(ConfigError, match=r"control.impedance.stiffness: expected a list of 3"):
        robot_config_from_dict(bad, source="t.yaml")
    bad = copy.deepcopy(robot)
    bad["recenter"]["kp_xy"] = "fast"
    with pytest.raises(ConfigError, match=r"recenter.kp_xy: expected a number, got 'fast'"):
        robot_config_from_dict(bad, source="t.yaml")
    bad = copy.deepcopy(robot)
    bad["control"]["gain"] = 1.0
    with pytest.raises(ConfigError, match=r"control.gain: unknown key"):
        robot_config_from_dict(bad, source="t.yaml")


def test_the_guards_sections_load_and_are_validated(robot):
    cfg = robot_config_from_dict(robot)
    assert cfg.control.speed.max_speed == 0.25 and cfg.control.speed.enabled
    assert cfg.control.speed.stop_after == 0.1 and cfg.control.oscillation.periods == 3
    assert cfg.control.drift.persist == 3.0 and cfg.control.drift.max_speed == 0.05
    assert cfg.control.spin.enabled and cfg.control.spin.persist == 1.5
    assert cfg.recenter.feedforward == 0.0
    for path, value, message in (
            (("control", "speed", "onset"), 1.5, r"control.speed: SpeedLimits.onset: expected a fraction in \[0, 1\)"),
            (("control", "speed", "enabled"), 1, r"control.speed.enabled: expected true or false"),
            (("control", "oscillation", "periods"), 2.5, r"control.oscillation.periods: expected "
                                                         r"an integer"),
            (("control", "drift", "min_speed"), 0.1, r"control.drift: min_speed: expected less "
                                                     r"than max_speed"),
            (("control", "spin", "min_lead"), 0.0, r"control.spin: min_lead: expected a "
                                                   r"positive number"),
            (("control", "spin", "keep"), 1.5, r"control.spin: keep: expected a fraction"),
            (("recenter", "feedforward"), 1.0, r"recenter: RecenterConfig.feedforward: expected "
                                               r"a fraction in \[0, 1\)"),
            (("recenter", "v_max"), 0.2, r"recenter.v_max: expected more than the payload's "
                                         r"speed limit control.speed.max_speed \(0.25 m/s\)")):
        bad = copy.deepcopy(robot)
        section = bad
        for key in path[:-1]:
            section = section[key]
        section[path[-1]] = value
        with pytest.raises(ConfigError, match=message):
            robot_config_from_dict(bad, source="t.yaml")
    off = copy.deepcopy(robot)  # the speed limit off: the bases' own limit is theirs to choose
    off["control"]["speed"]["enabled"] = False
    off["recenter"]["v_max"] = 0.2
    assert robot_config_from_dict(off).control.speed.enabled is False


@pytest.mark.parametrize("path, value, message", [
    (("sea", "torque_limit"), 20.0, r"^t.yaml: sea.torque_limit: expected at most 9.0, got 20.0$"),
    (("sea", "torque_limit"), 9.01, r"sea.torque_limit: expected at most 9.0"),
    (("control", "limits", "torque_limit"), 15.7, r"control.limits: LimitsConfig.torque_limit: "
                                                  r"expected at most the SEAs' rated 9.0 Nm"),
])
def test_the_seas_rated_torque_is_a_ceiling_no_file_raises(robot, path, value, message):
    """Issue 17: a robot file with 20 Nm limits put 15.7 Nm on the wire; the SEA's rated 9 Nm
    (Table I) is a ceiling in code that configuration may lower, never raise."""
    bad = copy.deepcopy(robot)
    section = bad
    for key in path[:-1]:
        section = section.setdefault(key, {})
    section[path[-1]] = value
    with pytest.raises(ConfigError, match=message):
        robot_config_from_dict(bad, source="t.yaml")
    lower = copy.deepcopy(robot)
    lower["sea"]["torque_limit"] = 6.0
    lower.setdefault("control", {}).setdefault("limits", {})["torque_limit"] = 6.0
    assert robot_config_from_dict(lower).sea.torque_limit == 6.0


def test_the_ceiling_holds_in_the_dataclasses_too():
    from omnid.control.limits import LimitsConfig, LimitsError
    from omnid.model.sea import RATED_TORQUE, EncoderError, SeaParameters
    assert RATED_TORQUE == 9.0
    with pytest.raises(EncoderError, match="at most the SEAs' rated 9.0 Nm, got 50.0"):
        SeaParameters(torque_limit=50.0)
    with pytest.raises(LimitsError, match="at most the SEAs' rated 9.0 Nm, got 9.5"):
        LimitsConfig(torque_limit=9.5)
    assert LimitsConfig(torque_limit=9.0).torque_limit == 9.0


def test_a_calibration_names_the_serial_it_was_measured_on():
    from omnid.config import robot_config_with_calibration
    cfg = load_robot_config()
    cal = robot_config_with_calibration(cfg, {"serial": 101, "proximal_zero": [1, 2, 3]})
    assert cal.delta_calibration().serial_number == 101
    assert robot_config_with_calibration(cfg, {}).delta_calibration().serial_number is None
    for bad in (-1, 2 ** 32, "101", 1.5):
        with pytest.raises(ConfigError, match=r"calibration.serial: expected an integer"):
            robot_config_with_calibration(cfg, {"serial": bad}, source="cal.yaml")


def _robot_tree(**sections):
    tree = copy.deepcopy(yaml.safe_load(open(default_robot_file())))
    for key, value in sections.items():
        section, _, name = key.partition("__")
        if name:
            tree[section][name] = value
        else:
            tree[section] = value
    return tree


def test_the_devices_pin_the_delta_and_the_base_and_refuse_another_arms_calibration(tmp_path):
    """Issue 17: a robot directory's robot.yaml names its devices' serials; the Delta pinned is
    its serial, else the one its calibration was measured on; the two differing is refused."""
    from omnid.config import load_calibration_file, robot_config_from_dict
    cfg = robot_config_from_dict(_robot_tree(devices={"delta_serial": 7, "base_serial": 8}))
    assert (cfg.devices.delta_serial, cfg.devices.base_serial, cfg.delta_serial()) == (7, 8, 7)
    assert load_robot_config().delta_serial() == 0  # config/omnid.yaml pins nothing
    cal = tmp_path / "calibration.yaml"
    cal.write_text("robot: omnid1\nserial: 5\nproximal_zero: [1, 2, 3]\n")
    assert load_calibration_file(load_robot_config(), str(cal)).delta_serial() == 5
    with pytest.raises(ConfigError) as e:
        load_calibration_file(cfg, str(cal))
    assert str(e.value) == ("%s: calibration.serial: the calibration was measured on the Delta "
                            "with serial 5, but devices.delta_serial is 7 (another arm's "
                            "calibration?)" % cal)
    for devices, key in (({"delta_serail": 1}, "devices.delta_serail: unknown key"),
                         ({"base_serial": -1}, "devices.base_serial: expected an integer"),
                         ({"delta_serial": 2 ** 32}, "devices.delta_serial: expected an integer")):
        with pytest.raises(ConfigError, match=key):
            robot_config_from_dict(_robot_tree(devices=devices))


def test_every_shipped_robot_directory_loads_over_omnid_yaml():
    """config/robots/<robot>/robot.yaml (and the simulated team's, with its calibrations) are
    what omnid.launch loads over config/omnid.yaml: each validates, and each simulated robot's
    calibration names the serial its robot.yaml pins (omnid.sim.team's emulated Delta)."""
    from omnid.config import load_calibration_file, robot_config_from_dict
    from omnid.sim.team import BASE_SERIAL, DELTA_SERIAL
    base = yaml.safe_load(open(default_robot_file()))
    found = 0
    for robots in ("robots", os.path.join("sim", "paper_plant_robots")):
        top = os.path.join(ROOT, "config", robots)
        for name in sorted(os.listdir(top)):
            d = os.path.join(top, name)
            if not os.path.isdir(d):
                continue
            tree = copy.deepcopy(base)
            tree.update(yaml.safe_load(open(os.path.join(d, "robot.yaml"))))
            cfg = robot_config_from_dict(tree, source=d)
            cal = os.path.join(d, "calibration.yaml")
            if robots != "robots":
                i = int(name[len("omnid"):]) - 1
                assert (cfg.devices.delta_serial, cfg.devices.base_serial) == (
                    DELTA_SERIAL + i, BASE_SERIAL + i)
                assert load_calibration_file(cfg, cal).calibration.serial_number == DELTA_SERIAL + i
            found += 1
    assert found >= 7


@pytest.mark.parametrize("key, value, message", [
    ("delta__base_radius", 1e300, "delta.base_radius: expected at most 2.0, got 1e+300"),
    ("sea__stiffness", 6.0e4, "sea.stiffness: expected at most 1000.0"),
    ("masses__platform_mass", 450.0, "masses.platform_mass: expected at most 50.0"),
    ("base__encoder_ticks_per_rev", 2 ** 40, "base.encoder_ticks_per_rev: expected an integer"),
    ("safety__max_payload_stiffness", 1e12, "safety.max_payload_stiffness: expected at most"),
    ("control__boundary_stiffness", 1e300, "control.boundary_stiffness: expected within "
                                           "[-1000000.0, 1000000.0], got 1e+300"),
    ("recenter__kp_xy", -1e9, "recenter.kp_xy: expected within"),
])
def test_every_number_of_the_robot_tree_has_a_physical_range(key, value, message):
    """Issue 17: values such as 1e300 were accepted; each is refused naming its key."""
    from omnid.config import robot_config_from_dict
    with pytest.raises(ConfigError, match=message.replace("[", r"\[").replace("+", r"\+")):
        robot_config_from_dict(_robot_tree(**{key: value}))
