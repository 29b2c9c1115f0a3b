"""base_node: owns one robot's base link; odometry, and the twist from recentering or cmd_vel.

The link thread polls the base at ``~rate`` Hz and runs omnid.driver.base.BaseDriver inside the
tick: wheel odometry from the encoder counters, then the twist: recentering under the wrist
(from the Delta node's ``delta/state``: the wrist offset, the gimbal yaw, whether the arm is
compliant), or ``cmd_vel`` (geometry_msgs/Twist, limited to the recentering limits), or a
trajectory (``base/trajectory``, nav_msgs/Path in <robot>/odom: each pose's stamp minus the
path's is its time from when the next tick takes it; the feed-forward velocities are the
poses' central differences; tracked on the odometry with config/omnid.yaml's base_trajectory
gains and limits), or stop (``~source``: recenter, cmd_vel, trajectory, stop).  A stale Delta
state, a stale cmd_vel or a link that is not OK stops the base.  Over any source, ``base/teleop``
(geometry_msgs/Twist, base_link; the keyboard node's) drives the base for placing it while its
last twist is younger than 0.5 s, unless the Delta floats a payload (float, approx_float), carries
more than control.task_max_load beyond its own weight, or the robot's stop holds it: then it is
refused, logged and on /diagnostics.

Publishes: ``odom`` (nav_msgs/Odometry, <robot>/odom -> <robot>/base_link) and its TF (50 Hz),
``base/cmd_vel`` (the twist commanded), ``base/gains`` (omnid/GainsRecord: each retune, with the
tick it was applied before), ``base/tick`` (omnid/BaseTickRecord: each tick's inputs, odometry
and twist, for replay), ``base/snapshot`` (the Recenterer's state every second), ``~config``
(latched), /diagnostics (1 Hz); the messages are omnid.nodes.base_messages's.
dynamic_reconfigure server ``~gains`` (cfg/BaseGains.cfg): the recentering PD gains kp_xy, kd_xy,
kp_yaw, kd_yaw, within the bounded ranges of omnid.control.gains.
On shutdown the base stops before the port closes.

:ROS Parameters:
    ``~robot`` ('omnid1'): the robot's name: its namespace, frames <robot>/odom, <robot>/base_link; $OMNID_ROBOT when set
    ``~port`` ('/dev/ttyUSB1'): the base's serial port
    ``~source`` ('recenter'): where the twist comes from: recenter, cmd_vel, trajectory, stop
    ``~rate`` (100.0): the link's poll rate (Hz): odometry and a twist every tick
    ``~rt_priority`` (10): the link thread's SCHED_FIFO priority (0: none)
    ``~robot_dir`` (''): this robot's directory (robot.yaml: devices/base_serial), '' none
    and the robot tree (config/omnid.yaml, validated; its recenter section gives the PD gains and
    the limits) and the link's ``~baudrate``, ``~latency``, ``~retries``
    (omnid.nodes.common.LinkParams).  A bad value is one fatal line naming it.
"""
import os
import queue
import time

import rospy
import yaml
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import Twist
from nav_msgs.msg import Path

from omnid.cfg import BaseGainsConfig
from omnid.config import ROBOT_FILE
from omnid.control.base_trajectory import BaseTrajectoryTracker
from omnid.control.gains import BASE_GAINS
from omnid.control.recenter import Recenterer
from omnid.driver.base import BaseDriver, path_points
from omnid.driver.status import robot_status
from omnid.errors import OmnidError
from omnid.link.messages import BASE_ADDRESS, DeviceKind
from omnid.link.poller import BASE, LinkRunner
from omnid.msg import DeltaState
from omnid.nodes import base_messages as M
from omnid.nodes.base_params import BaseParams
from omnid.nodes.base_publish import TickPublisher
from omnid.nodes.common import (
    LINK_PARAMS,
    GcWatch,
    LinkErrorLog,
    diagnostic,
    diagnostics_publisher,
    driver_poller,
    gains_server,
    link_level,
    link_values,
    publish_config,
    publish_diagnostics,
    robot_config,
    robot_dir,
    start_driver,
    start_node,
    stop_driver,
)


class BaseNode:
    def __init__(self, p: BaseParams) -> None:
        self.p = p
        self.robot, self.port, self.source, self.rate = p.robot, p.port, p.source, p.rate
        self.robot_dir = robot_dir(p.robot_dir)
        self.cfg = robot_config()
        self.gc = GcWatch()
        self.driver = BaseDriver(self.cfg.base, Recenterer(self.cfg.recenter), self.source,
                                 tracker=BaseTrajectoryTracker(self.cfg.base_trajectory),
                                 snapshot_every=max(1, int(round(float(self.rate)))),
                                 teleop_max_load=self.cfg.control.task_max_load)
        self._link_log = LinkErrorLog()
        self.poller = driver_poller(self.port, BASE_ADDRESS, DeviceKind.BASE, BASE,
                                    self.driver.command, self.driver.check, float(self.rate),
                                    serial=self.cfg.devices.base_serial)
        self.runner = LinkRunner(self.poller, on_report=self._enqueue,
                                 name="%s-base-link" % self.robot,
                                 realtime_priority=p.rt_priority)
        self.queue = queue.Queue(200)  # type: queue.Queue
        self.dropped = 0
        self.publish = TickPublisher(self.robot)  # the ticks' messages (the publisher thread)
        self.odom_frame = self.publish.odom_frame
        self.pub_diag = diagnostics_publisher()
        publish_config({"robot": self.robot, "port": self.port, "source": self.source,
                        "rate": self.rate,
                        "config": yaml.safe_load(yaml.safe_dump(rospy.get_param("~")))})
        rospy.Subscriber("delta/state", DeltaState, self._delta_state, queue_size=1)
        rospy.Subscriber("cmd_vel", Twist, lambda m: self.driver.set_cmd_vel(
            time.monotonic(), m.linear.x, m.linear.y, m.angular.z), queue_size=1)
        rospy.Subscriber("base/trajectory", Path, self._trajectory, queue_size=2)
        rospy.Subscriber("base/teleop", Twist, lambda m: self.driver.set_teleop(
            time.monotonic(), m.linear.x, m.linear.y, m.angular.z), queue_size=1)
        self.gains = gains_server(BaseGainsConfig, BASE_GAINS, self.driver.recenter.gains,
                                  self.driver.retune, "recenter")

    def _enqueue(self, _report) -> None:
        """After each tick (its command written): the tick's record for the publisher thread."""
        if self.driver.last is None:
            return
        try:
            self.queue.put_nowait(self.driver.last)
        except queue.Full:
            self.dropped += 1

    def _delta_state(self, msg: DeltaState) -> None:
        self.driver.set_stopped(bool(msg.stopped))  # the robot's stop: the base stops too
        self.driver.set_wrist(time.monotonic(), *M.wrist_input(msg.wrist_offset, msg.gimbal_yaw,
                                                               msg.compliant), msg.mode, msg.load)

    def _trajectory(self, msg: Path) -> None:
        if msg.header.frame_id not in ("", self.odom_frame):
            rospy.logwarn("%s: base trajectory in frame %r ignored: expected %s", self.robot,
                          msg.header.frame_id, self.odom_frame)
            return
        try:
            points = path_points(M.path_samples(msg))
        except (OmnidError, ValueError) as e:
            rospy.logwarn("%s: base trajectory refused: %s", self.robot, e)
            return
        self.driver.follow(points)

    def _diagnostics(self, _event) -> None:
        self._link_log(self.poller)
        r = self.driver.last
        level = link_level(self.poller)
        if r is not None and r.teleop.startswith("refused"):  # someone is trying: say why not
            level = max(level, DiagnosticStatus.WARN)
        publish_diagnostics(self.pub_diag, [diagnostic(
            robot_status(self.robot, "base"), level,
            M.status_message(self.poller.state.value, self.source, r, self.poller.last_error),
            dict(link_values(self.port, self.poller, self.runner, self.dropped, self.gc),
                 source=self.source, watchdog_trips=self.driver.watchdog_trips,
                 watchdog_latched=self.driver.latched, teleop=r.teleop if r else ""),
            hardware_id=self.port)])

    def run(self) -> None:
        rospy.loginfo("%s: base on %s at %.0f Hz, twist from %s", self.robot, self.port,
                      float(self.rate), self.source)
        if not self.cfg.devices.base_serial:
            rospy.logwarn("%s: the base is not pinned: any base on %s is accepted (set "
                          "devices/base_serial in %s)", self.robot, self.port,
                          os.path.join(self.robot_dir or "<robot_dir>", ROBOT_FILE))
        start_driver(self.runner, self.queue, self.publish, "%s-base-pub" % self.robot,
                     self._diagnostics,
                     lambda: stop_driver(self.driver, self.runner, self.rate), self.gc)


def main() -> None:
    BaseNode(start_node("base_node", BaseParams, LINK_PARAMS)).run()
