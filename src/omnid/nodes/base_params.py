"""base_node's private parameters: read once in its ``main()`` (omnid.nodes.params.read_params),
checked, a bad value one fatal line naming it.  Pure: no rospy here."""
import os
from dataclasses import dataclass

from omnid.driver.base import SOURCES
from omnid.nodes.params import is_name, is_text, priority, ros_param, within


@dataclass(frozen=True)
class BaseParams:
    """base_node's private parameters (its docstring's ``:ROS Parameters:`` block), besides
    the robot tree (config/omnid.yaml) and the link's (omnid.nodes.common.LinkParams)."""

    robot: str = ros_param(
        "omnid1", is_name, "a robot name",
        "the robot's name: its namespace, frames <robot>/odom, <robot>/base_link; $OMNID_ROBOT "
        "when set",
        default_from=lambda: os.environ.get("OMNID_ROBOT", "omnid1"))
    port: str = ros_param("/dev/ttyUSB1", lambda v: isinstance(v, str) and v != "", "a port",
                          "the base's serial port")
    source: str = ros_param("recenter", lambda v: v in SOURCES, "one of " + ", ".join(SOURCES),
                            "where the twist comes from: " + ", ".join(SOURCES))
    rate: float = ros_param(100.0, within(10.0, 1000.0), "a rate in Hz within 10..1000",
                            "the link's poll rate (Hz): odometry and a twist every tick")
    rt_priority: int = ros_param(10, priority, "a SCHED_FIFO priority 1..99, or 0 for none",
                                 "the link thread's SCHED_FIFO priority (0: none)")
    robot_dir: str = ros_param("", is_text, "a directory, or ''",
                               "this robot's directory (robot.yaml: devices/base_serial), '' none")
