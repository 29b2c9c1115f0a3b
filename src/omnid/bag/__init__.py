"""Recorded sessions: ROS 1 bags written and read with rosbags (pure Python, no rospy).

``topics`` names what the nodes publish (per robot namespace ``omnidN``); ``record`` writes a bag
(:class:`BagRecorder`) and reads one back (:func:`read_bag`).  Import them from their modules:
``omnid.bag.topics`` needs nothing beyond the standard library, so the nodes (which run on the
ROS Python, where rosbags need not be installed) use it without pulling in rosbags.
"""
