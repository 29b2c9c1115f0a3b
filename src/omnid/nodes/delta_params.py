"""delta_node's private parameters: read once in its ``main()`` (omnid.nodes.params.read_params),
checked, a bad value one fatal line naming it.  Pure: no rospy here."""
import os
from dataclasses import dataclass

from omnid.nodes.params import is_flag, is_index, is_name, is_text, priority, ros_param, within

MODES = ("brake", "hold", "gravity_comp", "float", "approx_float", "impedance", "motion")


@dataclass(frozen=True)
class DeltaParams:
    """delta_node's private parameters (its docstring's ``:ROS Parameters:`` block), besides
    the robot tree (config/omnid.yaml) and the link's (omnid.nodes.common.LinkParams)."""

    robot: str = ros_param(
        "omnid1", is_name, "a robot name",
        "the robot's name: its namespace, frames <robot>/...; $OMNID_ROBOT when set",
        default_from=lambda: os.environ.get("OMNID_ROBOT", "omnid1"))
    port: str = ros_param("/dev/ttyUSB0", lambda v: isinstance(v, str) and v != "", "a port",
                          "the Delta's serial port (it may appear later: the node waits)")
    payload: str = ros_param("", is_text, "a payload file or ''",
                             "a payload file (config/payloads/ when relative), '' for none")
    grasp: int = ros_param(0, is_index, "a grasp index >= 0",
                           "this robot's grasp in the payload file (from 0)")
    mode: str = ros_param("hold", lambda v: v in MODES, "one of " + ", ".join(MODES),
                          "the mode asked for once the link is up (a float mode with team "
                          "coupling once the team's heartbeat is heard)")
    rate: float = ros_param(100.0, within(10.0, 1000.0), "a rate in Hz within 10..1000",
                            "the control rate (Hz)")
    publish_tf: bool = ros_param(True, is_flag, "true or false",
                                 "TF of the mount, platform and gimbal (false where "
                                 "robot_state_publisher draws the robot description)")
    allow_uncalibrated: bool = ros_param(
        False, is_flag, "true or false",
        "without the robot's calibration.yaml every torque mode is refused unless the port is "
        "an emulator's pty; true: they run on the nominal zeros with a WARN (bench testing)")
    rt_priority: int = ros_param(10, priority, "a SCHED_FIFO priority 1..99, or 0 for none",
                                 "the link thread's SCHED_FIFO priority (0: none)")
    robot_dir: str = ros_param("", is_text, "a directory, or ''",
                               "this robot's directory (robot.yaml, calibration.yaml), '' none")
