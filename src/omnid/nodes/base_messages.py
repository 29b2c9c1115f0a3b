"""base_node's messages, pure: a BaseTick (or an input message) in, field values out.

Each builder returns a message's values as a dict, nested like the message (``{"header":
{"stamp": ..., "frame_id": ...}, "pose": {...}}``); ``fill`` sets them on the ROS message the
node made.  Nothing here imports rospy or a message type, so the conversions are tested on
numbers without ROS.  The records' fields (base/snapshot) are omnid.bag.fields's, the bag's.
"""
import math
from typing import Any, Dict, List, Optional, Sequence, Tuple

from omnid.bag.fields import snapshot_fields
from omnid.driver.base import BaseTick
from omnid.nodes.values import Values

ZEROS = [0.0, 0.0, 0.0]


def frames(robot: str) -> Tuple[str, str]:
    """The base's odometry frame and its body frame: <robot>/odom, <robot>/base_link."""
    return "%s/odom" % robot, "%s/base_link" % robot


def yaw_rotation(yaw: float) -> Values:
    """The quaternion of a rotation by ``yaw`` (rad) about z: its z and w (x = y = 0)."""
    return {"z": math.sin(yaw / 2.0), "w": math.cos(yaw / 2.0)}


def odometry(r: BaseTick, odom_frame: str, base_frame: str, stamp: Any) -> Values:
    """nav_msgs/Odometry: the tick's pose in ``odom_frame``, its wheel twist in ``base_frame``
    (REP 105); covariances left zero."""
    return {"header": {"stamp": stamp, "frame_id": odom_frame}, "child_frame_id": base_frame,
            "pose": {"pose": {"position": {"x": r.pose.x, "y": r.pose.y},
                              "orientation": yaw_rotation(r.pose.yaw)}},
            "twist": {"twist": {"linear": {"x": r.odom_twist[0], "y": r.odom_twist[1]},
                                "angular": {"z": r.odom_twist[2]}}}}


def transform(r: BaseTick, odom_frame: str, base_frame: str, stamp: Any) -> Values:
    """geometry_msgs/TransformStamped ``odom_frame -> base_frame``: the odometry's TF."""
    return {"header": {"stamp": stamp, "frame_id": odom_frame}, "child_frame_id": base_frame,
            "transform": {"translation": {"x": r.pose.x, "y": r.pose.y},
                          "rotation": yaw_rotation(r.pose.yaw)}}


def twist(command: Sequence[float]) -> Values:
    """geometry_msgs/Twist of a planar twist (vx, vy m/s, wz rad/s)."""
    vx, vy, wz = command
    return {"linear": {"x": vx, "y": vy}, "angular": {"z": wz}}


def tick_record(r: BaseTick, stamp: Any) -> Values:
    """omnid/BaseTickRecord: the tick's inputs as the driver held them (an absent one: its
    has_ flag false, zeros), its odometry and the twist it commanded, for replay."""
    w, c, tp = r.wrist_input, r.cmd_vel_input, r.teleop_input
    return {"header": {"stamp": stamp}, "tick": r.tick, "tick_time": r.time,
            "link_state": r.link_state.value, "fresh": r.fresh, "source": r.source,
            "has_wrist": w is not None, "wrist_time": w[0] if w else 0.0,
            "wrist": list(w[1:4]) if w else list(ZEROS), "compliant": bool(w[4]) if w else False,
            "has_cmd_vel": c is not None, "cmd_vel_time": c[0] if c else 0.0,
            "cmd_vel": list(c[1:4]) if c else list(ZEROS),
            "pose": [r.pose.x, r.pose.y, r.pose.yaw], "odom_twist": list(r.odom_twist),
            "twist": list(r.command), "reason": r.reason, "arm_mode": r.arm[0],
            "arm_load": r.arm[1], "has_teleop": tp is not None,
            "teleop_time": tp[0] if tp else 0.0, "teleop": list(tp[1:4]) if tp else list(ZEROS),
            "teleop_status": r.teleop}


def snapshot(r: BaseTick, stamp: Any) -> Optional[Values]:
    """omnid/ControllerSnapshot of the Recenterer's state before the tick, on the ticks that
    carry one (every second of ticks); None on the others."""
    if r.snapshot is None:
        return None
    return dict(snapshot_fields("recenter", r.tick, r.snapshot), header={"stamp": stamp})


def wrist_input(offset: Sequence[float], gimbal_yaw: float,
                compliant: bool) -> Tuple[float, float, float, bool]:
    """delta/state's wrist for BaseDriver.set_wrist: (dx, dy, alpha_z, compliant).  An offset
    that is not finite (the Delta without kinematics) is (0, 0, 0, not compliant): the base
    does not chase it."""
    if not all(map(math.isfinite, offset)):
        return 0.0, 0.0, 0.0, False
    return offset[0], offset[1], gimbal_yaw, compliant


def path_samples(path: Any) -> List[Tuple[float, float, float, float, float, float, float]]:
    """A nav_msgs/Path's poses for omnid.driver.base.path_points: (t s from the path's stamp,
    x, y, the orientation's x, y, z, w)."""
    t0 = path.header.stamp
    return [((p.header.stamp - t0).to_sec(), p.pose.position.x, p.pose.position.y,
             p.pose.orientation.x, p.pose.orientation.y, p.pose.orientation.z,
             p.pose.orientation.w) for p in path.poses]


def status_message(link_state: str, source: str, r: Optional[BaseTick], last_error: str) -> str:
    """The base's /diagnostics line: the link, the source, what teleop does, why the base is
    stopped, and the link's last error while it is not OK."""
    msg = "link %s, source %s" % (link_state, source)
    if r is not None and r.teleop:
        msg += ", teleop " + r.teleop
    if r is not None and r.reason:
        msg += ", stopped: " + r.reason
    if link_state != "ok" and last_error:
        msg += " (%s)" % last_error
    return msg


def teleop_news(status: str) -> Tuple[str, str]:
    """What the console says when the teleop path's status becomes ``status``: ('warn', the
    refusal), ('info', it drives the base) or ('', '') when it stops (nothing said)."""
    if status.startswith("refused"):
        return "warn", "teleop " + status
    if status:
        return "info", "teleop driving the base"
    return "", ""
