"""delta_node's messages (omnid.nodes.delta_messages) and /diagnostics statuses
(omnid.nodes.delta_diagnostics): a tick's values, as the node fills them into its ROS messages.
Pure: the tick is built from numbers, the messages are stand-ins with the ROS messages' fields."""
import math
import os
from types import SimpleNamespace as NS

import numpy as np
import pytest
from support import msg_fields

from omnid.config import default_config_dir, load_payload, load_robot_config
from omnid.control.arm_controller import TERMS, Mode
from omnid.control.types import ArmCommand, ArmMode
from omnid.driver.arm import ArmTick
from omnid.link.poller import LinkState
from omnid.model import visual
from omnid.model.delta import forward_kinematics
from omnid.model.rotations import quaternion_rzyx
from omnid.nodes import delta_messages as M
from omnid.nodes.delta_diagnostics import delta_diagnostics

CFG = load_robot_config()
HOME = tuple(float(v) for v in CFG.delta.home_position)
GOFF = CFG.delta.gimbal_offset
FRAMES = M.Frames("omnid2")
THETA = (0.1, 0.2, 0.15)


def tick(**kw):
    wrist = tuple(float(v) for v in forward_kinematics(CFG.delta, THETA))
    state = NS(proximal_angles=THETA, actuator_angles=(0.11, 0.21, 0.16),
               gimbal_angles=(0.05, -0.1, 0.7), spring_torques=(1.0, -2.0, 0.5))
    values = dict(tick=40, time=12.5, link_state=LinkState.OK, fresh=True, telemetry=None,
                  state=state, requests=(), wrist=wrist, mode="float", reason="", warning="",
                  command=ArmCommand(ArmMode.TORQUE, (0.3, 0.2, 0.1), (1.0, -2.0, 40.0)),
                  terms=tuple((float(i), 0.0, -float(i)) for i in range(len(TERMS))),
                  load=38.5)
    values.update(kw)
    return ArmTick(**values)


def test_joint_state_is_the_arm_s_angles_and_the_platform_s_centre():
    r = tick()
    names = ["n%d" % i for i in range(12)]
    js = M.joint_state(r, names, GOFF, 7)
    assert js["header"] == {"stamp": 7} and js["name"] == names
    assert js["position"][:9] == [0.1, 0.2, 0.15, 0.11, 0.21, 0.16, 0.05, -0.1, 0.7]
    assert js["position"][9:] == pytest.approx([r.wrist[0], r.wrist[1], r.wrist[2] - GOFF])
    assert js["effort"] == [1.0, -2.0, 0.5, 1.0, -2.0, 0.5] + [0.0] * 6
    assert M.joint_state(tick(state=None), names, GOFF, 7) is None
    assert M.joint_state(tick(wrist=None), names, GOFF, 7) is None


def test_wrench_is_f_com_in_delta_base():
    assert M.wrench(tick(), FRAMES.delta, 7) == {
        "header": {"stamp": 7, "frame_id": "omnid2/delta_base"},
        "wrench": {"force": {"x": 1.0, "y": -2.0, "z": 40.0}}}


def test_delta_state_has_every_field_and_the_wrist_s_offset_and_margin():
    r = tick(wrist=(HOME[0] + 0.03, HOME[1], HOME[2] - 0.04))
    st = M.delta_state(r, stopped=False, dropped=3, home=HOME, radius=0.15,
                       frame=FRAMES.delta, stamp=7)
    assert set(st) == set(msg_fields("DeltaState")) | {"header"}
    assert st["wrist_offset"] == pytest.approx([0.03, 0.0, -0.04])
    assert st["workspace_margin"] == pytest.approx(0.15 - 0.05)  # 3-4-5: 5 cm from home
    assert (st["tick"], st["tick_time"], st["mode"], st["command_mode"], st["compliant"]) == (
        40, 12.5, "float", "torque", True)
    assert (st["torques"], st["f_com"], st["gimbal_yaw"], st["load"]) == (
        [0.3, 0.2, 0.1], [1.0, -2.0, 40.0], 0.7, 38.5)
    assert (st["link_state"], st["dropped_records"], st["stopped"]) == ("ok", 3, False)
    assert [st[k] for k in TERMS] == [[float(i), 0.0, -float(i)] for i in range(len(TERMS))]
    bare = M.delta_state(tick(wrist=None, state=None, terms=()), True, 0, HOME, 0.15, "f", 7)
    assert all(math.isnan(v) for v in bare["wrist"] + bare["wrist_offset"])
    assert bare["gimbal_yaw"] == 0.0 and bare["f_task"] == [0.0, 0.0, 0.0]


def test_gimbal_transforms_are_the_platform_then_the_gimbal_s_orientation():
    r = tick()
    plat, gimbal = M.gimbal_transforms(r, FRAMES, GOFF, 7)
    assert (plat["header"]["frame_id"], plat["child_frame_id"]) == (
        "omnid2/delta_base", "omnid2/platform")
    t = plat["transform"]["translation"]
    assert (t["x"], t["y"], t["z"]) == pytest.approx((r.wrist[0], r.wrist[1], r.wrist[2] - GOFF))
    assert (gimbal["header"]["frame_id"], gimbal["child_frame_id"]) == (
        "omnid2/platform", "omnid2/gimbal")
    assert gimbal["transform"]["translation"] == {"z": GOFF}
    q = gimbal["transform"]["rotation"]
    assert (q["x"], q["y"], q["z"], q["w"]) == pytest.approx(quaternion_rzyx(0.7, -0.1, 0.05))
    assert M.gimbal_transforms(tick(state=None), FRAMES, GOFF, 7) == []


def test_the_markers_draw_the_arm_the_base_and_the_payload_s_solids():
    pvc = load_payload(os.path.join(default_config_dir(), "payloads", "pvc_pipes.yaml"))
    solids = visual.solid_poses(pvc, 0)
    r = tick()
    out = M.arm_markers(r, CFG, FRAMES, HOME, solids, stopped=False, source="", stamp=7)
    arm = [m for m in out if m["ns"] == "omnid2"]
    assert [(m["id"], m["type"]) for m in arm] == [
        (0, "LINE_LIST"), (1, "SPHERE"), (2, "ARROW"), (3, "SPHERE"), (4, "TEXT_VIEW_FACING"),
        (5, "CUBE"), (6, "CYLINDER"), (7, "CYLINDER"), (8, "CYLINDER"), (9, "CYLINDER")]
    assert all(m["action"] == "ADD" and m["lifetime"] == 0.5 for m in out)
    links, gimbal, force, sphere, label = arm[:5]
    assert len(links["points"]) % 2 == 0 and links["color"] == dict(
        zip("rgba", visual.arm_colour("float")))
    assert links["points"][-1] == pytest.approx(r.wrist)  # the last segment ends at the gimbal
    assert gimbal["pose"]["position"] == pytest.approx(dict(zip("xyz", r.wrist)))
    tip = np.array(r.wrist) + 0.005 * np.array([1.0, -2.0, 40.0])  # 5 mm per N: 20 cm up
    assert np.allclose(force["points"], [r.wrist, tip])
    assert sphere["scale"] == {"x": 0.3, "y": 0.3, "z": 0.3}
    assert label["text"] == visual.arm_label("omnid2", "float", "", False, "")
    assert label["pose"]["position"]["z"] == pytest.approx(HOME[2] + 0.15 + 0.2)
    wheels = arm[6:]
    assert {(w["header"]["frame_id"], w["pose"]["position"]["x"], w["pose"]["position"]["y"])
            for w in wheels} == {("omnid2/base_link", sx * 0.1905, sy * 0.2159)
                                 for sx in (1, -1) for sy in (1, -1)}
    payload = [m for m in out if m["ns"] == "omnid2/payload"]
    assert len(payload) == len(solids) and payload
    assert all(m["header"]["frame_id"] == "omnid2/gimbal" for m in payload)
    (pos, q) = solids[0][1]
    assert payload[0]["pose"]["position"] == dict(zip("xyz", pos))
    assert payload[0]["pose"]["orientation"] == dict(zip("xyzw", q))
    stopped = M.arm_markers(r, CFG, FRAMES, HOME, [], True, "estop", 7)
    assert stopped[0]["color"] == dict(zip("rgba", visual.arm_colour("float", True)))
    assert M.arm_markers(tick(state=None), CFG, FRAMES, HOME, [], False, "", 7) is None


def driver(stopped=False, source="", reason=""):
    return NS(stop=NS(stopped=stopped, source=source, reason=reason),
              controller=NS(mode=Mode.HOLD, reason="link lost"),
              last=NS(link_state=LinkState.STALE))


def test_safety_state_has_the_status_and_the_stop():
    status = ("warn", "held: link lost", {"collaborative": "false", "stopped": "True"})
    s = M.safety_state("omnid2", status, driver(True, "estop", "pressed"), 7)
    assert set(s) == set(msg_fields("SafetyState")) | {"header"}
    assert (s["level"], s["message"], s["mode"], s["reason"], s["link"]) == (
        1, "held: link lost", "hold", "link lost", "stale")
    assert (s["stopped"], s["stop_source"], s["stop_reason"], s["collaborative"]) == (
        True, "estop", "pressed", False)
    assert s["values"] == [("collaborative", "false"), ("stopped", "True")]


def test_the_team_hears_our_own_stop_once():
    assert M.team_stop("omnid2", NS(source="estop", reason="pressed"), 7) == {
        "header": {"stamp": 7}, "robot": "omnid2", "source": "estop", "reason": "pressed"}
    assert M.team_stop("omnid2", NS(source=None, reason="x"), 7)["source"] == ""
    assert M.own_stop(True, False, "estop")
    assert not M.own_stop(True, True, "estop")  # already told
    assert not M.own_stop(True, False, "team")  # propagated to us: not ours to tell
    assert not M.own_stop(False, False, "")


def test_a_path_s_waypoints_are_timed_from_its_stamp():
    class Stamp(float):
        def __sub__(self, other):
            return NS(to_sec=lambda: float(self) - float(other))

    def pose(t, x, y, z):
        return NS(header=NS(stamp=Stamp(t)), pose=NS(position=NS(x=x, y=y, z=z)))
    path = NS(header=NS(stamp=Stamp(100.0)),
              poses=[pose(100.0, 0.0, 0.0, 0.4), pose(101.5, 0.01, 0.0, 0.4)])
    assert M.trajectory_points(path) == [(0.0, (0.0, 0.0, 0.4)), (1.5, (0.01, 0.0, 0.4))]


def test_diagnostics_warn_when_a_fault_holds_the_arm():
    safety = {"level": 2, "message": "stopped", "values": [("stopped", "True")]}
    held = NS(mode=Mode.HOLD, reason="link lost")
    delta, safe = delta_diagnostics("omnid2", "/dev/pts/3", held, 40, "stale", "timeout", 0,
                                    {"ticks": 41}, safety)
    assert (delta["name"], delta["level"], delta["hardware_id"]) == (
        "omnid2/delta", 1, "/dev/pts/3")
    assert delta["message"] == "mode hold, link stale: link lost (link: timeout)"
    assert delta["values"] == [("ticks", "41"), ("mode", "hold"), ("reason", "link lost"),
                               ("last_tick", "40")]
    assert safe == {"level": 2, "name": "omnid2/safety", "message": "stopped",
                    "hardware_id": "/dev/pts/3", "values": [("stopped", "True")]}
    asked = NS(mode=Mode.HOLD, reason="requested")  # held as asked: the link's level
    delta, _ = delta_diagnostics("omnid2", "p", asked, None, "ok", "old", 0, {}, safety)
    assert (delta["level"], delta["message"]) == (0, "mode hold, link ok: requested")
    assert delta["values"][-1] == ("last_tick", "None")
    lost = NS(mode=Mode.FLOAT, reason="")  # the link's ERROR is kept
    assert delta_diagnostics("omnid2", "p", lost, 1, "lost", "", 2, {}, safety)[0]["level"] == 2
