"""omnid.bag.fast reads the hot per-tick records exactly as rosbags deserialises them."""
import os

import numpy as np
from rosbags.rosbag1 import Reader

from omnid.bag.fast import READERS
from omnid.bag.record import make_typestore

DATA = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data")
FIELDS = {
    "omnid/msg/DeltaRawTelemetry": ("proximal_ticks", "actuator_ticks", "gimbal_ticks",
                                    "joint_torques", "status", "applied_sequence",
                                    "firmware_time_us", "poll_sequence", "tick"),
    "omnid/msg/DeltaCommandRecord": ("mode", "torques", "release_brakes", "f_com", "reason",
                                     "sequence", "tick", "f_manip", "f_support", "f_spring",
                                     "f_boundary", "f_damping", "f_task"),
    "omnid/msg/LinkRecord": ("state", "missed_ticks", "attempts", "error", "tick", "tick_time",
                             "fresh", "telemetry_age"),
}
BASE_TICK_FIELDS = ("tick", "tick_time", "link_state", "fresh", "source", "has_wrist",
                    "wrist_time", "wrist", "compliant", "has_cmd_vel", "cmd_vel_time", "cmd_vel",
                    "pose", "odom_twist", "twist", "reason", "arm_mode", "arm_load", "has_teleop",
                    "teleop_time", "teleop", "teleop_status")
"""(the fixtures' base ticks have an older definition, which rosbags reads under an alias)"""


def _same(a, b):
    if isinstance(b, np.ndarray):
        return list(a) == b.tolist()
    if isinstance(b, float) and b != b:
        return a != a  # NaN
    return a == b


def test_every_fast_reader_agrees_with_rosbags_on_the_fixtures():
    store = make_typestore()
    seen = {}
    for name in ("link_fault.bag", "float.bag"):
        with Reader(os.path.join(DATA, name)) as reader:
            for conn, _, raw in reader.messages():
                fast = READERS.get(conn.msgtype)
                if fast is None or conn.msgtype not in FIELDS:
                    continue
                want, got = store.deserialize_ros1(raw, conn.msgtype), fast(raw)
                for f in FIELDS[conn.msgtype]:
                    assert _same(getattr(got, f), getattr(want, f)), (conn.topic, f)
                assert set(FIELDS[conn.msgtype]) == _fields(want), conn.msgtype
                seen[conn.msgtype] = seen.get(conn.msgtype, 0) + 1
    assert set(seen) == set(FIELDS) and min(seen.values()) > 1000


def _fields(msg):
    """A deserialised message's field names but its header (a field added to the .msg and not
    to this file's list fails the comparison)."""
    return {f for f in msg.__dataclass_fields__ if f != "header" and not f.startswith("__")}


def test_the_base_tick_reader_agrees_with_rosbags_field_by_field():
    store = make_typestore()
    ty = store.types
    header = ty["std_msgs/msg/Header"](seq=7, stamp=ty["builtin_interfaces/msg/Time"](
        sec=12, nanosec=34), frame_id="f")
    for teleop in (False, True):
        msg = ty["omnid/msg/BaseTickRecord"](
            header=header, tick=4321, tick_time=43.21, link_state="ok", fresh=True,
            source="teleop" if teleop else "recenter", has_wrist=True, wrist_time=43.2,
            wrist=np.array([0.01, -0.02, 0.3]), compliant=True, has_cmd_vel=False,
            cmd_vel_time=0.0, cmd_vel=np.array([0.0, 0.0, 0.0]),
            pose=np.array([1.5, -2.25, 0.125]), odom_twist=np.array([0.1, 0.2, -0.3]),
            twist=np.array([-0.05, 0.06, 0.07]), reason="" if teleop else "stopped: why",
            arm_mode="float", arm_load=float("nan") if teleop else 12.5, has_teleop=teleop,
            teleop_time=43.0 if teleop else 0.0,
            teleop=np.array([0.2, 0.0, 0.1] if teleop else [0.0, 0.0, 0.0]),
            teleop_status="driving" if teleop else "")
        raw = bytes(store.serialize_ros1(msg, "omnid/msg/BaseTickRecord"))
        want = store.deserialize_ros1(raw, "omnid/msg/BaseTickRecord")
        got = READERS["omnid/msg/BaseTickRecord"](raw)
        assert set(BASE_TICK_FIELDS) == _fields(want)
        for f in BASE_TICK_FIELDS:
            assert _same(getattr(got, f), getattr(want, f)), f


def test_the_twist_reader_agrees_with_rosbags():
    store = make_typestore()
    ty = store.types
    tw = ty["geometry_msgs/msg/Twist"](linear=ty["geometry_msgs/msg/Vector3"](x=0.1, y=-0.2, z=0.0),
                                       angular=ty["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.3))
    raw = store.serialize_ros1(tw, "geometry_msgs/msg/Twist")
    got = READERS["geometry_msgs/msg/Twist"](bytes(raw))
    assert (got.linear.x, got.linear.y, got.angular.z) == (0.1, -0.2, 0.3)
