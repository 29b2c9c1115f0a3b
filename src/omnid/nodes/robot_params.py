"""robot_params node: validate a robot's parameters on the parameter server, publish what follows.

Reads the robot parameter tree from the private namespace (``~``; launch/robot_params.launch
loads config/omnid.yaml there), validates it with the same schema the tools use, and writes the
derived home properties (Table I) under ``~derived/``.  A bad parameter stops the node at start-up
with one fatal line naming the key, exit status 1.
"""
import sys

import rospy

from omnid.config import ConfigError, robot_config_from_dict
from omnid.model.derived import home_properties

SCHEMA_KEYS = ("name", "delta", "sea", "gimbal", "masses", "base", "safety", "control",
               "recenter", "base_trajectory")


def main() -> None:
    rospy.init_node("robot_params")
    private = {k: rospy.get_param("~" + k) for k in SCHEMA_KEYS if rospy.has_param("~" + k)}
    try:
        cfg = robot_config_from_dict(private, source="rosparam %s" % rospy.get_name())
        props = home_properties(cfg.delta, cfg.sea)
    except ConfigError as e:
        rospy.logfatal(str(e))
        sys.exit(1)
    rospy.set_param("~derived", props.as_dict())
    rospy.loginfo("%s: K at home = %.0f, %.0f, %.0f N/m, max f_z = %.1f N, gimbal offset %.4f m",
                  cfg.name, *(props.stiffness_home_N_per_m + [props.max_force_z_N,
                                                               props.gimbal_offset_m]))
    rospy.spin()
