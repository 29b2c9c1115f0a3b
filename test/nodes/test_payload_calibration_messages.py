"""payload_calibration's conversions (omnid.nodes.payload_calibration_messages): a Delta node's
latched configuration in, the routine out; a tick's four records, in any order, joined into the
routine's Observation.  Pure: plain objects with the messages' fields, no ROS master."""
import copy
import os
from types import SimpleNamespace

import pytest
import yaml

from omnid.config import default_config_dir
from omnid.nodes import payload_calibration_messages as M
from omnid.nodes.payload_calibration_params import LiveError, live_options
from omnid.team import payload_routine as pr

CONFIG = os.path.join(default_config_dir(), "omnid.yaml")
PAYLOADS = os.path.join(default_config_dir(), "payloads")


def records(tick, fresh=True, mode="hold", reason="asked", state="hold"):
    """One tick's delta/command, delta/raw, delta/link and delta/state, by topic."""
    raw = SimpleNamespace(tick=tick, proximal_ticks=[1, 2, 3], actuator_ticks=[4, 5, 6],
                          gimbal_ticks=[7, 8, 9], joint_torques=[0.5, -0.25, 1.0], status=3,
                          applied_sequence=tick - 1, firmware_time_us=1000 * tick,
                          poll_sequence=tick)
    return {"delta/command": SimpleNamespace(tick=tick, mode=mode, reason=reason),
            "delta/raw": raw, "delta/link": SimpleNamespace(tick=tick, fresh=fresh),
            "delta/state": SimpleNamespace(tick=tick, mode=state)}


def test_a_tick_is_joined_once_its_last_record_came_in_any_order():
    j = M.TickJoiner()
    a, b = records(7, fresh=False, mode="torque", reason="float", state="gravity_comp"), \
        records(8)
    assert j.add("delta/state", a["delta/state"]) is None
    assert j.add("delta/raw", a["delta/raw"]) is None
    assert j.add("delta/command", b["delta/command"]) is None  # the next tick's, interleaved
    assert j.add("delta/link", a["delta/link"]) is None
    obs = j.add("delta/command", a["delta/command"])
    assert obs == pr.Observation(7, False, "torque", "float", "gravity_comp", obs.telemetry)
    t = obs.telemetry
    assert (t.proximal_ticks, t.actuator_ticks, t.gimbal_ticks) == ((1, 2, 3), (4, 5, 6),
                                                                    (7, 8, 9))
    assert t.joint_torques == (0.5, -0.25, 1.0) and (t.status, t.applied_sequence,
                                                     t.firmware_time_us, t.poll_sequence) == (
        3, 6, 7000, 7)
    assert sorted(j.parts) == [8]  # the joined tick is gone, the next one waits


def test_ticks_missing_a_record_are_bounded():
    j = M.TickJoiner()
    for tick in range(M.PENDING):  # 100 ticks with their command only: all kept
        assert j.add("delta/command", records(tick)["delta/command"]) is None
    assert len(j.parts) == 100
    j.add("delta/command", records(100)["delta/command"])  # the 101st: the newest 50 kept
    assert sorted(j.parts) == list(range(51, 101))
    rest = records(60)
    for rel in ("delta/raw", "delta/link", "delta/state"):
        obs = j.add(rel, rest[rel])
    assert obs is not None and obs.tick == 60 and len(j.parts) == 49


def test_a_config_is_a_mapping_or_none():
    assert M.config_of("robot: omnid2\nrate: 200.0\n") == {"robot": "omnid2", "rate": 200.0}
    assert M.config_of("[1, 2]") is None and M.config_of("") is None
    assert M.config_of("robot: [omnid2") is None  # not YAML


def latched(rates=(100.0, 100.0, 100.0), grasps=(0, 1, 2)):
    """Each robot's delta_node/config: the robot tree (config/omnid.yaml), grasp, rate."""
    with open(CONFIG) as f:
        tree = yaml.safe_load(f)
    return {"omnid%d" % (i + 1): {"robot": "omnid%d" % (i + 1), "grasp": g, "rate": r,
                                  "config": copy.deepcopy(tree)}
            for i, (r, g) in enumerate(zip(rates, grasps))}


def options(tmp_path, payload="pvc_pipes.yaml", steps=("set_down", "tilt_x")):
    return live_options(str(tmp_path / "live.bag"), os.path.join(PAYLOADS, payload),
                        str(tmp_path / "out.yaml"), None, list(steps))


def test_the_routine_runs_at_the_slowest_robot_s_rate_on_the_steps_asked(tmp_path):
    routine, rate = M.routine_of(options(tmp_path), latched((200.0, 100.0, 250.0)),
                                 pr.RoutineConfig())
    assert rate == 100.0
    assert routine.n == 3 and [s.name for s in routine.stages] == ["set_down", "tilt_x"]
    assert routine.unheard == [0, 1, 2] and routine.state == "wait"
    assert routine.prompt.startswith("step 1 of 2 (set_down): set the payload down")
    configs = latched()
    del configs["omnid2"]["rate"]  # (a node's config without one: 100 Hz)
    assert M.routine_of(options(tmp_path), configs, pr.RoutineConfig())[1] == 100.0


def test_a_configuration_that_does_not_load_names_its_robot(tmp_path):
    configs = latched()
    configs["omnid2"]["config"]["sea"]["stiffness"] = -1.0
    with pytest.raises(LiveError) as err:
        M.routine_of(options(tmp_path), configs, pr.RoutineConfig())
    assert str(err.value).startswith("omnid2: its configuration does not load: ")
    assert "sea.stiffness" in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("grasps", [(0, 1, 1), (0, 1, 3)])
def test_the_robots_must_hold_each_of_the_payload_s_grasps_once(tmp_path, grasps):
    with pytest.raises(LiveError) as err:
        M.routine_of(options(tmp_path), latched(grasps=grasps), pr.RoutineConfig())
    assert str(err.value) == "the robots hold grasps %s; pvc_pipes has 3" % (list(grasps),)


def test_a_payload_of_several_bodies_is_refused(tmp_path):
    o = options(tmp_path, "articulated.yaml")  # two panels on a hinge, three grasps
    with pytest.raises(LiveError) as err:
        M.routine_of(o, latched(), pr.RoutineConfig())
    assert str(err.value) == "articulated has 2 bodies: only a rigid payload (one body) is " \
        "calibrated"


def test_the_first_refusal_is_a_robot_s_not_a_start_up_s():
    def a(robot, accepted, reason="", started=False):
        return SimpleNamespace(robot=robot, accepted=accepted, reason=reason, started=started)
    assert M.first_refusal([a("omnid1", True), a("omnid2", True)]) == ""
    assert M.first_refusal([a("omnid1", False, "the start-up moved", started=True)]) == ""
    assert M.first_refusal([a("omnid1", True), a("omnid2", False, "stopped"),
                            a("omnid3", False, "no answer")]) == "omnid2: stopped"
