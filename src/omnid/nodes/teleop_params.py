"""teleop_keyboard's private parameters, read once in ``main()`` into a frozen, checked object.

Pure: no rospy, so the checks are tested without a ROS master (test/nodes/test_teleop_params.py).
"""
from dataclasses import dataclass

from omnid.nodes.params import ros_param, within


@dataclass(frozen=True)
class TeleopParams:
    """teleop_keyboard's private parameters (its docstring's ``:ROS Parameters:`` block)."""

    speed: float = ros_param(0.1, within(0.01, 1.0), "m/s within 0.01..1",
                             "m/s of a linear key's twist")
    turn: float = ros_param(0.3, within(0.01, 2.0), "rad/s within 0.01..2",
                            "rad/s of a turning key's twist")
    hold: float = ros_param(0.6, within(0.1, 2.0), "s within 0.1..2",
                            "s a key's twist lasts without a repeat")
    rate: float = ros_param(10.0, within(2.0, 50.0), "Hz within 2..50",
                            "Hz the twist is published at while a key's twist lasts")
