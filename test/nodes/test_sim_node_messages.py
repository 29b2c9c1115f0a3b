"""sim_node's ground truth as messages (omnid.nodes.sim_node_messages), built from numbers without
a ROS master.  Needs ROS's message packages (geometry_msgs, std_msgs); the ROS Python's (marked ros_python: deselected in the
Python 3.8 run, whose venv has no ROS messages; under the ROS Python a missing one fails)."""
import importlib
import math

import pytest

pytestmark = pytest.mark.ros_python


@pytest.fixture(scope="module")
def M():
    """The module under test: it builds ROS messages (geometry_msgs), imported here so the Python
    3.8 run can collect this file and deselect it."""
    return importlib.import_module("omnid.nodes.sim_node_messages")



def test_the_payload_truth_in_world(M):
    R = [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]  # 90 deg about x
    p = M.payload_truth([0.1, 0.2, 0.9], R, 7.25)
    assert (p.header.stamp, p.header.frame_id) == (7.25, "world")
    assert (p.pose.position.x, p.pose.position.y, p.pose.position.z) == (0.1, 0.2, 0.9)
    o, h = p.pose.orientation, math.sqrt(0.5)
    assert (o.x, o.y, o.z, o.w) == pytest.approx((h, 0.0, 0.0, h))


def test_each_base_on_the_floor_with_the_payload_s_header(M):
    header = M.payload_truth([0.0, 0.0, 0.0], [[1, 0, 0], [0, 1, 0], [0, 0, 1]], 3.0).header
    a = M.base_poses([(0.9, 0.0, 0.0), (-0.45, 0.75, math.pi)], header)
    assert a.header is header and len(a.poses) == 2
    b = a.poses[1]
    assert (b.position.x, b.position.y, b.position.z) == (-0.45, 0.75, 0.0)
    assert (b.orientation.x, b.orientation.y) == (0.0, 0.0)
    assert (b.orientation.z, b.orientation.w) == pytest.approx((1.0, 0.0))
    assert (a.poses[0].orientation.z, a.poses[0].orientation.w) == (0.0, 1.0)


def test_the_support_and_the_humans_force(M):
    assert M.support((40.5, 41.0, 39.25)).data == [40.5, 41.0, 39.25]
    w = M.human_applied([5.0, -2.0, 0.5], 9.0)
    assert (w.header.stamp, w.header.frame_id) == (9.0, "world")
    f, t = w.wrench.force, w.wrench.torque
    assert (f.x, f.y, f.z, t.x, t.y, t.z) == (5.0, -2.0, 0.5, 0.0, 0.0, 0.0)
