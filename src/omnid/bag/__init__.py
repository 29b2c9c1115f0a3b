"""Recorded sessions: ROS 1 bags written and read with rosbags (pure Python, no rospy).

``topics`` names what the nodes publish (per robot namespace ``omnidN``); ``record`` writes a bag
(:class:`BagRecorder`) and reads one back (:func:`read_bag`).
"""
from omnid.bag.record import (BagMessage, BagReadError, BagRecordError, BagRecorder,
                              make_typestore, package_msg_dir, read_bag)
from omnid.bag.topics import Topic, TopicError, robot_names, session_topics

__all__ = ["BagMessage", "BagReadError", "BagRecordError", "BagRecorder", "Topic", "TopicError",
           "make_typestore", "package_msg_dir", "read_bag", "robot_names", "session_topics"]
