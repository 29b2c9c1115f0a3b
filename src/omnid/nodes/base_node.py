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

Parameters (private): the robot tree (validated; the recenter section gives the PD gains and the
limits), ``~robot``, ``~port``, ``~source``, ``~rate`` (Hz, 100).
Publishes: ``odom`` (nav_msgs/Odometry, <robot>/odom -> <robot>/base_link) and its TF (50 Hz),
``base/cmd_vel`` (the twist commanded), ``base/gains`` (omnid/GainsRecord: each retune, with the
tick it was applied before), ``base/tick`` (omnid/BaseTickRecord: each tick's inputs, odometry
and twist, for replay), ``base/snapshot`` (the Recenterer's state every second), ``~config``
(latched), /diagnostics (1 Hz).
dynamic_reconfigure server ``~gains`` (cfg/BaseGains.cfg): the recentering PD gains kp_xy, kd_xy,
kp_yaw, kd_yaw, within the bounded ranges of omnid.control.gains.
On shutdown the base stops before the port closes.
"""
import json
import math
import os
import queue
import sys
import time

import rospy
import tf2_ros
import yaml
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import TransformStamped, Twist
from nav_msgs.msg import Odometry as OdometryMsg
from nav_msgs.msg import Path

from omnid.cfg import BaseGainsConfig
from omnid.config import ROBOT_FILE
from omnid.control.base_trajectory import BaseTrajectoryTracker
from omnid.control.gains import BASE_GAINS
from omnid.control.recenter import Recenterer
from omnid.driver.base import SOURCES, BaseDriver, BaseTick, path_points
from omnid.driver.status import robot_status
from omnid.errors import OmnidError
from omnid.link.messages import BASE_ADDRESS, DeviceKind
from omnid.link.poller import BASE, LinkRunner
from omnid.msg import BaseTickRecord, ControllerSnapshot, DeltaState, GainsRecord
from omnid.nodes.common import (
    SWITCH_INTERVAL,
    GcWatch,
    LinkErrorLog,
    diagnostic,
    diagnostics_publisher,
    driver_poller,
    gains_server,
    is_number,
    link_level,
    link_values,
    param,
    publish_config,
    publish_diagnostics,
    publish_retunes,
    refuse_unknown_params,
    robot_config,
    robot_dir,
    start_driver,
    stop_driver,
    tick_stamp,
)


class BaseNode:
    def __init__(self) -> None:
        refuse_unknown_params(("robot", "port", "source", "rate", "rt_priority",
                               "baudrate", "latency", "retries", "robot_dir"))
        self.robot_dir = robot_dir()
        self.cfg = robot_config()
        self.gc = GcWatch()
        self.robot = param("robot", os.environ.get("OMNID_ROBOT", "omnid1"),
                           lambda v: isinstance(v, str) and v.isidentifier(), "a robot name")
        self.port = param("port", "/dev/ttyUSB1", lambda v: isinstance(v, str) and v, "a port")
        self.source = param("source", "recenter", lambda v: v in SOURCES,
                            "one of " + ", ".join(SOURCES))
        self.rate = param("rate", 100.0, lambda v: is_number(v) and 10.0 <= v <= 1000.0,
                          "a rate in Hz within 10..1000")
        self.rt_priority = param("rt_priority", 10, lambda v: isinstance(v, int) and 0 <= v <= 99,
                                 "a SCHED_FIFO priority 1..99, or 0 for none")
        self.driver = BaseDriver(self.cfg.base, Recenterer(self.cfg.recenter), self.source,
                                 tracker=BaseTrajectoryTracker(self.cfg.base_trajectory),
                                 snapshot_every=max(1, int(round(float(self.rate)))),
                                 teleop_max_load=self.cfg.control.task_max_load)
        self._teleop_said = ""  # the teleop path's last state logged (a change is logged once)
        self._link_log = LinkErrorLog()
        self.poller = driver_poller(self.port, BASE_ADDRESS, DeviceKind.BASE, BASE, self.driver.command,
                                    self.driver.check, float(self.rate),
                                    serial=self.cfg.devices.base_serial)
        self.runner = LinkRunner(self.poller, on_report=self._enqueue,
                                 name="%s-base-link" % self.robot,
                                 realtime_priority=self.rt_priority)
        self.queue = queue.Queue(200)  # type: queue.Queue
        self.dropped = 0
        self.odom_frame, self.base_frame = "%s/odom" % self.robot, "%s/base_link" % self.robot
        self.pub_odom = rospy.Publisher("odom", OdometryMsg, queue_size=10)
        self.pub_cmd = rospy.Publisher("base/cmd_vel", Twist, queue_size=10)
        self.pub_gains = rospy.Publisher("base/gains", GainsRecord, queue_size=10)
        self.pub_tick = rospy.Publisher("base/tick", BaseTickRecord, queue_size=50)
        self.pub_snapshot = rospy.Publisher("base/snapshot", ControllerSnapshot, queue_size=10)
        self.pub_diag = diagnostics_publisher()
        self.tf = tf2_ros.TransformBroadcaster()
        publish_config({"robot": self.robot, "port": self.port, "source": self.source,
                        "rate": self.rate,
                        "config": yaml.safe_load(yaml.safe_dump(rospy.get_param("~")))})
        rospy.Subscriber("delta/state", DeltaState, self._delta_state, queue_size=1)
        rospy.Subscriber("cmd_vel", Twist, self._cmd_vel, queue_size=1)
        rospy.Subscriber("base/trajectory", Path, self._trajectory, queue_size=2)
        rospy.Subscriber("base/teleop", Twist, self._teleop, queue_size=1)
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
        if not all(map(math.isfinite, msg.wrist_offset)):
            self.driver.set_wrist(time.monotonic(), 0.0, 0.0, 0.0, False, msg.mode, msg.load)
            return
        self.driver.set_wrist(time.monotonic(), msg.wrist_offset[0], msg.wrist_offset[1],
                              msg.gimbal_yaw, msg.compliant, msg.mode, msg.load)

    def _cmd_vel(self, msg: Twist) -> None:
        self.driver.set_cmd_vel(time.monotonic(), msg.linear.x, msg.linear.y, msg.angular.z)

    def _teleop(self, msg: Twist) -> None:
        self.driver.set_teleop(time.monotonic(), msg.linear.x, msg.linear.y, msg.angular.z)

    def _trajectory(self, msg: Path) -> None:
        if msg.header.frame_id not in ("", self.odom_frame):
            rospy.logwarn("%s: base trajectory in frame %r ignored: expected %s", self.robot,
                          msg.header.frame_id, self.odom_frame)
            return
        t0 = msg.header.stamp
        try:
            points = path_points([((p.header.stamp - t0).to_sec(), p.pose.position.x,
                                   p.pose.position.y, p.pose.orientation.x, p.pose.orientation.y,
                                   p.pose.orientation.z, p.pose.orientation.w)
                                  for p in msg.poses])
        except (OmnidError, ValueError) as e:
            rospy.logwarn("%s: base trajectory refused: %s", self.robot, e)
            return
        self.driver.follow(points)

    def _publish(self, r: BaseTick) -> None:
        """Every message of one tick, each stamped with the tick's time."""
        stamp = tick_stamp(r.time)
        half = r.pose.yaw / 2.0
        odom = OdometryMsg()
        odom.header.stamp, odom.header.frame_id = stamp, self.odom_frame
        odom.child_frame_id = self.base_frame
        odom.pose.pose.position.x, odom.pose.pose.position.y = r.pose.x, r.pose.y
        odom.pose.pose.orientation.z, odom.pose.pose.orientation.w = math.sin(half), math.cos(half)
        odom.twist.twist.linear.x, odom.twist.twist.linear.y = r.odom_twist[0], r.odom_twist[1]
        odom.twist.twist.angular.z = r.odom_twist[2]
        self.pub_odom.publish(odom)
        publish_retunes(self.pub_gains, "recenter", r.tick, stamp, r.retunes)
        if r.snapshot is not None:
            snap = ControllerSnapshot(controller="recenter", tick=r.tick,
                                      state_json=json.dumps(r.snapshot, sort_keys=True))
            snap.header.stamp = stamp
            self.pub_snapshot.publish(snap)
        w, c, tp = r.wrist_input, r.cmd_vel_input, r.teleop_input
        if r.teleop != self._teleop_said:  # the teleop path's changes, each once
            if r.teleop.startswith("refused"):
                rospy.logwarn("%s: teleop %s", self.robot, r.teleop)
            elif r.teleop:
                rospy.loginfo("%s: teleop driving the base", self.robot)
            self._teleop_said = r.teleop
        rec = BaseTickRecord(tick=r.tick, tick_time=r.time, link_state=r.link_state.value,
                             fresh=r.fresh, source=r.source, has_wrist=w is not None,
                             wrist_time=w[0] if w else 0.0, wrist=list(w[1:4]) if w else [0.0] * 3,
                             compliant=bool(w[4]) if w else False, has_cmd_vel=c is not None,
                             cmd_vel_time=c[0] if c else 0.0,
                             cmd_vel=list(c[1:4]) if c else [0.0] * 3,
                             pose=[r.pose.x, r.pose.y, r.pose.yaw],
                             odom_twist=list(r.odom_twist), twist=list(r.command),
                             reason=r.reason, arm_mode=r.arm[0], arm_load=r.arm[1],
                             has_teleop=tp is not None, teleop_time=tp[0] if tp else 0.0,
                             teleop=list(tp[1:4]) if tp else [0.0] * 3, teleop_status=r.teleop)
        rec.header.stamp = stamp
        self.pub_tick.publish(rec)
        tw = Twist()
        tw.linear.x, tw.linear.y, tw.angular.z = r.command
        self.pub_cmd.publish(tw)
        if r.tick % 2:  # TF at 50 Hz (odom itself at the full rate)
            return
        t = TransformStamped()
        t.header.stamp, t.header.frame_id, t.child_frame_id = stamp, self.odom_frame, \
            self.base_frame
        t.transform.translation.x, t.transform.translation.y = r.pose.x, r.pose.y
        t.transform.rotation.z, t.transform.rotation.w = math.sin(half), math.cos(half)
        self.tf.sendTransform(t)

    def _diagnostics(self, _event) -> None:
        self._link_log(self.poller)
        r = self.driver.last
        state = self.poller.state.value
        msg = "link %s, source %s" % (state, self.source)
        if r is not None and r.teleop:
            msg += ", teleop " + r.teleop
        if r is not None and r.reason:
            msg += ", stopped: " + r.reason
        if state != "ok" and self.poller.last_error:
            msg += " (%s)" % self.poller.last_error
        level = link_level(self.poller)
        if r is not None and r.teleop.startswith("refused"):  # someone is trying: say why not
            level = max(level, DiagnosticStatus.WARN)
        publish_diagnostics(self.pub_diag, [diagnostic(
            robot_status(self.robot, "base"), level, msg,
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
        start_driver(self.runner, self.queue, self._publish, "%s-base-pub" % self.robot,
                     self._diagnostics,
                     lambda: stop_driver(self.driver, self.runner, self.rate), self.gc)


def main() -> None:
    rospy.init_node("base_node")
    sys.setswitchinterval(SWITCH_INTERVAL)
    BaseNode().run()
