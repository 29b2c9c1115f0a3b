"""base_node's per-tick outputs: every message of one BaseTick, published from the publisher
thread (omnid.nodes.common.start_driver drains the ticks into it), each stamped with the tick's
own time; their values are omnid.nodes.base_messages's."""
import rospy
import tf2_ros
from geometry_msgs.msg import TransformStamped, Twist
from nav_msgs.msg import Odometry

from omnid.driver.base import BaseTick
from omnid.msg import BaseTickRecord, ControllerSnapshot, GainsRecord
from omnid.nodes import base_messages as M
from omnid.nodes.common import publish_retunes, tick_stamp
from omnid.nodes.values import fill


class TickPublisher:
    """``odom`` and its TF (every other tick: 50 Hz at 100 Hz), ``base/cmd_vel``, ``base/gains``
    (each retune applied before the tick), ``base/tick``, ``base/snapshot`` (the ticks that
    carry one); and, on the console, each change of the teleop path once."""

    def __init__(self, robot: str) -> None:
        self.robot = robot
        self.odom_frame, self.base_frame = M.frames(robot)
        self._teleop_said = ""  # the teleop path's last state logged (a change is logged once)
        self.pub_odom = rospy.Publisher("odom", Odometry, queue_size=10)
        self.pub_cmd = rospy.Publisher("base/cmd_vel", Twist, queue_size=10)
        self.pub_gains = rospy.Publisher("base/gains", GainsRecord, queue_size=10)
        self.pub_tick = rospy.Publisher("base/tick", BaseTickRecord, queue_size=50)
        self.pub_snapshot = rospy.Publisher("base/snapshot", ControllerSnapshot, queue_size=10)
        self.tf = tf2_ros.TransformBroadcaster()

    def __call__(self, r: BaseTick) -> None:
        stamp = tick_stamp(r.time)
        self.pub_odom.publish(fill(Odometry(), M.odometry(r, self.odom_frame, self.base_frame,
                                                            stamp)))
        publish_retunes(self.pub_gains, "recenter", r.tick, stamp, r.retunes)
        snap = M.snapshot(r, stamp)
        if snap is not None:
            self.pub_snapshot.publish(fill(ControllerSnapshot(), snap))
        if r.teleop != self._teleop_said:  # the teleop path's changes, each once
            level, text = M.teleop_news(r.teleop)
            if level:
                (rospy.logwarn if level == "warn" else rospy.loginfo)("%s: %s", self.robot, text)
            self._teleop_said = r.teleop
        self.pub_tick.publish(fill(BaseTickRecord(), M.tick_record(r, stamp)))
        self.pub_cmd.publish(fill(Twist(), M.twist(r.command)))
        if r.tick % 2 == 0:  # TF at 50 Hz (odom itself at the full rate)
            self.tf.sendTransform(fill(TransformStamped(), M.transform(
                r, self.odom_frame, self.base_frame, stamp)))
