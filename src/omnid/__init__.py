"""omnid: robot software for the Omnid mocobots (Elwin et al., "Human-Multirobot Collaborative
Mobile Manipulation: the Omnid Mocobots").

The pure core (``omnid.model``, ``omnid.config``, ``omnid.cli``) never imports rospy; the ROS
adapters live in ``omnid.nodes``.
"""

__version__ = "0.1.0"
