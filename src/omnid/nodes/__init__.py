"""Thin rospy adapters: parameters -> config objects, messages <-> dataclasses.

The only place in omnid that imports rospy: the nodes, and the ROS-side tools that drive them
(``fixtures``: re-records the replay fixtures through roslaunch and rosbag record).
"""
