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
                seen[conn.msgtype] = seen.get(conn.msgtype, 0) + 1
    assert set(seen) == set(FIELDS) and min(seen.values()) > 1000


def test_the_twist_reader_agrees_with_rosbags():
    store = make_typestore()
    ty = store.types
    tw = ty["geometry_msgs/msg/Twist"](linear=ty["geometry_msgs/msg/Vector3"](x=0.1, y=-0.2, z=0.0),
                                       angular=ty["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.3))
    raw = store.serialize_ros1(tw, "geometry_msgs/msg/Twist")
    got = READERS["geometry_msgs/msg/Twist"](bytes(raw))
    assert (got.linear.x, got.linear.y, got.angular.z) == (0.1, -0.2, 0.3)
