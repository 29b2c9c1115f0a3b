"""sim_node's ground truth as messages: pure conversions (RealTimeTeam.truth()'s figures in, a ROS
message out; nothing is published here): /payload/truth, /sim/robots, /sim/support,
/human/applied, all in ``world``.
"""
import math
from typing import Any, Sequence, Tuple

from geometry_msgs.msg import Pose, PoseArray, PoseStamped, WrenchStamped
from std_msgs.msg import Float64MultiArray

from omnid.nodes.world_messages import WORLD, pose_in_world


def payload_truth(position: Sequence[float], rotation: Any, stamp: Any) -> PoseStamped:
    """The payload's true COM and rotation (payload -> world), stamped ``stamp``."""
    return pose_in_world(position, rotation, stamp)


def base_poses(bases: Sequence[Tuple[float, float, float]], header: Any) -> PoseArray:
    """Each robot's true base_link, (x, y, yaw) on the floor, in the robots' order."""
    out = PoseArray()
    out.header = header
    for x, y, yaw in bases:
        b = Pose()
        b.position.x, b.position.y = x, y
        b.orientation.z, b.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
        out.poses.append(b)
    return out


def support(forces: Sequence[float]) -> Float64MultiArray:
    """Each robot's vertical force on the payload (N), in the robots' order."""
    return Float64MultiArray(data=list(forces))


def human_applied(force: Sequence[float], stamp: Any) -> WrenchStamped:
    """What the humans apply to the payload (N, world)."""
    w = WrenchStamped()
    w.header.stamp, w.header.frame_id = stamp, WORLD
    w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = force
    return w
