"""team_monitor's messages from the team's view: pure conversions (a TeamView in, a ROS message or
its fields out; nothing is published here): /team/payload_pose, TF ``world -> team/payload``,
/team/state's fields (the levels: omnid.nodes.values).
"""
from typing import Any, Dict, Sequence

from geometry_msgs.msg import PoseStamped, TransformStamped

from omnid.model.rotations import quaternion_xyzw
from omnid.nodes.world_messages import WORLD, pose_in_world
from omnid.team.monitor import TeamView

PAYLOAD_FRAME = "team/payload"
"""The team's payload frame (TF child of world)."""


def payload_pose(position: Sequence[float], rotation: Any, stamp: Any) -> PoseStamped:
    """The payload frame fitted to the wrists (``rotation``: payload -> world), in world."""
    return pose_in_world(position, rotation, stamp)


def payload_transform(position: Sequence[float], rotation: Any, stamp: Any) -> TransformStamped:
    """The same pose as TF ``world -> team/payload``."""
    t = TransformStamped()
    t.header.stamp, t.header.frame_id, t.child_frame_id = stamp, WORLD, PAYLOAD_FRAME
    v = t.transform.translation
    v.x, v.y, v.z = position
    r = t.transform.rotation
    r.x, r.y, r.z, r.w = quaternion_xyzw(rotation)
    return t


def team_state_fields(view: TeamView) -> Dict[str, Any]:
    """omnid/TeamState's fields but the header (the message exists only in a built workspace)."""
    return dict(robots=view.robots, pose_residual=view.residual, rank=view.rank, n_p=view.n_p,
                force_rank=view.force_rank, collinearity=view.collinearity,
                wrist_stiffness=list(view.wrist_stiffness),
                payload_translational_stiffness=view.payload_stiffness[0],
                payload_rotational_stiffness=view.payload_stiffness[1],
                warnings=list(view.warnings), advice=list(view.advice))
