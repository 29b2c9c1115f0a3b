"""team_monitor's messages (omnid.nodes.team_monitor_messages), built from numbers without a ROS
master: the payload pose and its TF in world, /team/state's fields, the levels both ways.
Needs ROS's message packages (geometry_msgs); the ROS Python's (marked ros_python: deselected in the
Python 3.8 run, whose venv has no ROS messages; under the ROS Python a missing one fails)."""
import importlib
import math

import numpy as np
import pytest

from omnid.team.monitor import TeamView

YAW_90 = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # payload -> world

pytestmark = pytest.mark.ros_python


@pytest.fixture(scope="module")
def M():
    """The module under test: it builds ROS messages (geometry_msgs), imported here so the Python
    3.8 run can collect this file and deselect it."""
    return importlib.import_module("omnid.nodes.team_monitor_messages")


def test_the_payload_pose_and_its_transform_in_world(M):
    p = M.payload_pose((0.5, -0.25, 1.125), YAW_90, 12.5)
    assert (p.header.stamp, p.header.frame_id) == (12.5, "world")
    assert (p.pose.position.x, p.pose.position.y, p.pose.position.z) == (0.5, -0.25, 1.125)
    o = p.pose.orientation
    h = math.sqrt(0.5)
    assert (o.x, o.y, o.z, o.w) == pytest.approx((0.0, 0.0, h, h))
    t = M.payload_transform((0.5, -0.25, 1.125), YAW_90, 12.5)
    assert (t.header.frame_id, t.child_frame_id) == ("world", "team/payload")
    v, r = t.transform.translation, t.transform.rotation
    assert (v.x, v.y, v.z) == (0.5, -0.25, 1.125)
    assert (r.x, r.y, r.z, r.w) == pytest.approx((o.x, o.y, o.z, o.w))
    o = M.payload_pose((0.0, 0.0, 0.0), np.eye(3), 0.0).pose.orientation
    assert (o.x, o.y, o.z, o.w) == pytest.approx((0.0, 0.0, 0.0, 1.0))


def test_the_team_state_fields(M):
    v = TeamView(robots=2, position=None, rotation=None, residual=math.nan, rank=0, n_p=6,
                 force_rank=3, collinearity=0.02, wrist_stiffness=(900.0, 910.0),
                 payload_stiffness=(0.0, 0.0), warnings=("omnid3 unheard",),
                 advice=("translational: 3100 N/m over 2500",))
    f = M.team_state_fields(v)
    assert f == {"robots": 2, "pose_residual": f["pose_residual"], "rank": 0, "n_p": 6,
                 "force_rank": 3, "collinearity": 0.02, "wrist_stiffness": [900.0, 910.0],
                 "payload_translational_stiffness": 0.0, "payload_rotational_stiffness": 0.0,
                 "warnings": ["omnid3 unheard"], "advice": ["translational: 3100 N/m over 2500"]}
    assert math.isnan(f["pose_residual"])
