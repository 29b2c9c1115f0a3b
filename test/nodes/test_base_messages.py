"""base_node's messages (omnid.nodes.base_messages): a tick's values, as the node fills them into
its ROS messages.  Pure: the messages are stand-ins with the ROS messages' field names."""
import json
import math
from types import SimpleNamespace as NS

import pytest
from support import msg_fields

from omnid.driver.base import BaseTick, path_points
from omnid.link.poller import LinkState
from omnid.model.mecanum import Pose2D
from omnid.nodes import base_messages as M
from omnid.nodes.values import fill


def tick(**kw):
    values = dict(tick=12, time=3.25, link_state=LinkState.OK, fresh=True,
                  pose=Pose2D(0.5, -0.25, math.pi / 3), odom_twist=(0.1, -0.2, 0.3),
                  command=(0.05, 0.04, -0.1), source="recenter", reason="")
    values.update(kw)
    return BaseTick(**values)


def vec():
    return NS(x=0.0, y=0.0, z=0.0)


def quat():
    return NS(x=0.0, y=0.0, z=0.0, w=0.0)


def test_fill_sets_each_value_into_its_sub_message():
    msg = NS(header=NS(stamp=None, frame_id=""), child_frame_id="", pose=NS(pose=NS(
        position=vec(), orientation=quat())), twist=NS(twist=NS(linear=vec(), angular=vec())))
    r = tick()
    assert fill(msg, M.odometry(r, "omnid1/odom", "omnid1/base_link", 42.0)) is msg
    assert (msg.header.stamp, msg.header.frame_id, msg.child_frame_id) == (
        42.0, "omnid1/odom", "omnid1/base_link")
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    assert (p.x, p.y, p.z) == (0.5, -0.25, 0.0)
    assert (q.x, q.y) == (0.0, 0.0)
    assert q.z == pytest.approx(0.5) and q.w == pytest.approx(math.sqrt(3) / 2)  # yaw 60 degrees
    t = msg.twist.twist
    assert (t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.z) == (
        0.1, -0.2, 0.0, 0.0, 0.3)


def test_the_frames_are_the_robot_s():
    assert M.frames("omnid2") == ("omnid2/odom", "omnid2/base_link")


@pytest.mark.parametrize("yaw", [0.0, 0.4, -1.2, math.pi / 2, 3.0, -3.1])
def test_the_yaw_quaternion_is_a_unit_one_path_points_reads_back(yaw):
    q = M.yaw_rotation(yaw)
    assert q["z"] ** 2 + q["w"] ** 2 == pytest.approx(1.0)
    (point,) = path_points([(0.0, 0.0, 0.0, 0.0, 0.0, q["z"], q["w"])])
    assert point.yaw == pytest.approx(yaw)


def test_the_transform_is_the_odometry_s_pose():
    r = tick(pose=Pose2D(1.5, 2.0, -math.pi / 2))
    v = M.transform(r, "omnid1/odom", "omnid1/base_link", 7.0)
    assert v["header"] == {"stamp": 7.0, "frame_id": "omnid1/odom"}
    assert v["child_frame_id"] == "omnid1/base_link"
    assert v["transform"]["translation"] == {"x": 1.5, "y": 2.0}
    rot = v["transform"]["rotation"]
    assert rot["z"] == pytest.approx(-math.sqrt(0.5)) and rot["w"] == pytest.approx(math.sqrt(0.5))


def test_the_twist_commanded():
    assert M.twist((0.2, -0.1, 0.5)) == {"linear": {"x": 0.2, "y": -0.1}, "angular": {"z": 0.5}}


def test_the_tick_record_has_the_msg_file_s_fields():
    v = M.tick_record(tick(), 1.0)
    assert v.pop("header") == {"stamp": 1.0}
    assert list(v) == msg_fields("BaseTickRecord")


def test_the_tick_record_without_inputs_is_zeros_and_flags_false():
    v = M.tick_record(tick(), 1.0)
    assert (v["tick"], v["tick_time"], v["link_state"], v["fresh"], v["source"]) == (
        12, 3.25, "ok", True, "recenter")
    for name in ("wrist", "cmd_vel", "teleop"):
        assert v["has_" + name] is False and v[name + "_time"] == 0.0
        assert v[name] == [0.0, 0.0, 0.0]
    assert v["compliant"] is False
    assert v["pose"] == [0.5, -0.25, math.pi / 3]
    assert (v["odom_twist"], v["twist"]) == ([0.1, -0.2, 0.3], [0.05, 0.04, -0.1])
    assert v["arm_mode"] == "" and math.isnan(v["arm_load"]) and v["teleop_status"] == ""
    v["wrist"][0] = 9.0  # each record its own lists
    assert M.tick_record(tick(), 1.0)["wrist"] == [0.0, 0.0, 0.0]


def test_the_tick_record_carries_the_inputs_as_the_driver_held_them():
    r = tick(wrist_input=(3.0, 0.02, -0.01, 0.3, 1), cmd_vel_input=(3.1, 0.1, 0.0, -0.2),
             teleop_input=(3.2, 0.0, 0.15, 0.0), arm=("gravity_comp", 4.5),
             teleop="refused: the arm floats a payload", source="cmd_vel",
             reason="link stale", link_state=LinkState.STALE, fresh=False)
    v = M.tick_record(r, 1.0)
    assert (v["has_wrist"], v["wrist_time"], v["wrist"], v["compliant"]) == (
        True, 3.0, [0.02, -0.01, 0.3], True)
    assert (v["has_cmd_vel"], v["cmd_vel_time"], v["cmd_vel"]) == (True, 3.1, [0.1, 0.0, -0.2])
    assert (v["has_teleop"], v["teleop_time"], v["teleop"]) == (True, 3.2, [0.0, 0.15, 0.0])
    assert (v["arm_mode"], v["arm_load"], v["teleop_status"]) == (
        "gravity_comp", 4.5, "refused: the arm floats a payload")
    assert (v["source"], v["reason"], v["link_state"], v["fresh"]) == (
        "cmd_vel", "link stale", "stale", False)


def test_a_snapshot_only_on_the_ticks_that_carry_one():
    assert M.snapshot(tick(), 1.0) is None
    state = {"rate": [0.0, 0.5], "t_prev": 2.5, "gains": {"kp_xy": 1.0}}
    v = M.snapshot(tick(snapshot=state), 2.0)
    assert v == {"controller": "recenter", "tick": 12, "header": {"stamp": 2.0},
                 "state_json": json.dumps(state, sort_keys=True)}
    assert list(v) == ["controller", "state_json", "tick", "header"]
    assert set(v) - {"header"} == set(msg_fields("ControllerSnapshot"))


def test_the_wrist_input_of_a_delta_state():
    assert M.wrist_input((0.03, -0.02, 0.0), 0.4, True) == (0.03, -0.02, 0.4, True)
    for bad in (math.nan, math.inf):  # the Delta without kinematics: nothing to recenter on
        assert M.wrist_input((bad, 0.01, 0.0), 0.4, True) == (0.0, 0.0, 0.0, False)
        assert M.wrist_input((0.01, 0.01, bad), 0.4, True) == (0.0, 0.0, 0.0, False)


class Stamp:
    """rospy.Time's arithmetic, as path_samples uses it: a stamp less a stamp is a duration."""

    def __init__(self, ns):
        self.ns = ns

    def __sub__(self, other):
        return NS(to_sec=lambda: (self.ns - other.ns) / 1e9)


def pose(ns, x, y, yaw):
    q = M.yaw_rotation(yaw)
    return NS(header=NS(stamp=Stamp(ns)), pose=NS(position=NS(x=x, y=y, z=0.0),
                                                   orientation=NS(x=0.0, y=0.0, **q)))


def test_a_path_s_samples_are_timed_from_its_stamp():
    start = 1_700_000_000 * 10 ** 9
    path = NS(header=NS(stamp=Stamp(start)),
              poses=[pose(start, 0.0, 0.0, 0.0), pose(start + 500_000_000, 0.1, 0.0, 0.2),
                     pose(start + 10 ** 9, 0.2, 0.1, 0.4)])
    samples = M.path_samples(path)
    assert [s[0] for s in samples] == [0.0, 0.5, 1.0]
    assert [s[1:3] for s in samples] == [(0.0, 0.0), (0.1, 0.0), (0.2, 0.1)]
    points = path_points(samples)
    assert [p.yaw for p in points] == pytest.approx([0.0, 0.2, 0.4])
    # the middle pose's feed-forward: the central difference over 1 s
    assert (points[1].vx, points[1].vy, points[1].omega) == pytest.approx((0.2, 0.1, 0.4))
    assert M.path_samples(NS(header=NS(stamp=Stamp(start)), poses=[])) == []


def test_the_status_line():
    assert M.status_message("ok", "recenter", None, "") == "link ok, source recenter"
    assert M.status_message("ok", "recenter", tick(), "old error") == "link ok, source recenter"
    r = tick(teleop="refused: the arm floats a payload", reason="link lost")
    assert M.status_message("lost", "cmd_vel", r, "no reply") == (
        "link lost, source cmd_vel, teleop refused: the arm floats a payload, "
        "stopped: link lost (no reply)")
    assert M.status_message("connecting", "stop", None, "") == "link connecting, source stop"


def test_the_teleop_path_s_changes_on_the_console():
    assert M.teleop_news("refused: stopped") == ("warn", "teleop refused: stopped")
    assert M.teleop_news("driving") == ("info", "teleop driving the base")
    assert M.teleop_news("") == ("", "")
