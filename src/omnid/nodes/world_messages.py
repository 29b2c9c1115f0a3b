"""The ROS messages more than one node builds in ``world`` (team_monitor's fitted payload pose,
sim_node's true one): one builder each, so the two cannot drift apart."""
from typing import Any, Sequence

from geometry_msgs.msg import PoseStamped

from omnid.model.rotations import quaternion_xyzw

WORLD = "world"


def pose_in_world(position: Sequence[float], rotation: Any, stamp: Any) -> PoseStamped:
    """geometry_msgs/PoseStamped in world: ``position`` (m) and ``rotation`` (a frame -> world
    matrix) as a quaternion (omnid.model.rotations: correct at 180 degrees)."""
    p = PoseStamped()
    p.header.stamp, p.header.frame_id = stamp, WORLD
    p.pose.position.x, p.pose.position.y, p.pose.position.z = position
    o = p.pose.orientation
    o.x, o.y, o.z, o.w = quaternion_xyzw(rotation)
    return p
