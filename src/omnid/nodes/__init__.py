"""Thin rospy adapters: parameters -> config objects, messages <-> dataclasses.

The only place in omnid that imports rospy.
"""
