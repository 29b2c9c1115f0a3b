"""robot_params node: validate a robot's parameters on the parameter server, publish what follows.

Reads the robot parameter tree from the private namespace (``~``; launch/robot_params.launch
loads config/omnid.yaml there), validates it with the same schema the tools use, and writes the
derived home properties (Table I) under ``~derived/``.  A bad parameter stops the node at start-up
with one fatal line naming the key, exit status 1.

:ROS Parameters:
    None of its own: the robot tree's sections under ``~`` (config/omnid.yaml's keys, checked by
    omnid.config); any other private parameter is one fatal line naming it.
:Writes:
    ``~derived``: Table I's home properties (omnid.model.derived.home_properties).
"""
import rospy

from omnid.config import ConfigError
from omnid.model.derived import home_properties
from omnid.nodes.common import fatal, robot_config, start_node
from omnid.nodes.params import NoParams


def main() -> None:
    # (~derived is what it writes: a restart finds last run's there)
    start_node("robot_params", NoParams, extra=("derived",), link_threads=False)
    cfg = robot_config()
    try:
        props = home_properties(cfg.delta, cfg.sea)
    except ConfigError as e:
        fatal(str(e))
    rospy.set_param("~derived", props.as_dict())
    rospy.loginfo("%s: K at home = %.0f, %.0f, %.0f N/m, max f_z = %.1f N, gimbal offset %.4f m",
                  cfg.name, *(props.stiffness_home_N_per_m + [props.max_force_z_N,
                                                               props.gimbal_offset_m]))
    rospy.spin()
