"""team_monitor: the team's view of its payload, from every robot's TF.

At ``~rate`` Hz it looks up each robot's gimbal centre in ``world`` (TF ``world ->
<robot>/gimbal``) and in its ``delta_base`` (TF ``<robot>/delta_base -> <robot>/gimbal``, whose
inverse kinematics give the proximal angles its stiffness needs: not the 100 Hz joint states,
which cost this node three quarters of a core to deserialise on the team's two-core PC), and
publishes omnid.team.monitor's view: ``/team/payload_pose`` (geometry_msgs/PoseStamped, world:
the payload frame fitted to the wrists, the team's payload frame, also as TF ``world ->
team/payload``), ``/team/state`` (omnid/TeamState: manipulability rank, collinearity, stiffness
against the bounds, warnings) and a "team" status on /diagnostics, led by the team's
collaborative-mode status from the robots' latched ``<robot>/safety`` states
(omnid/SafetyState; omnid.driver.status.team_status: every guard watching, or who is stopped
and why).  It also sends the team layer's ``/team/heartbeat`` (std_msgs/Header, 10 Hz).  It is
an observer: nothing in the robots' float loops depends on it.  The messages are
omnid.nodes.team_monitor_messages's, the status omnid.nodes.team_monitor_status's.

:ROS Parameters:
    ``~team_file`` (''): a team file (config/ when relative: teams/...), '' for none: its robots by grasp and its payload are ~robots' and ~payload's defaults
    ``~world_frames`` (False): true: publish the static world -> <robot>/odom from the team file's start poses; false: the simulator or an external localisation does
    ``~payload`` (None): the payload file (config/ when relative); None: the team file's, else payloads/pvc_pipes.yaml
    ``~robots`` (None): the robots' namespaces, one per grasp in grasp order; None: the team file's, else omnid1..N for the payload's N grasps
    ``~rate`` (10.0): the rate of the team's view (Hz)
    and the robot tree (config/omnid.yaml, validated).  A bad value, or files that do not
    agree (omnid.nodes.team_monitor_params.team_setup), is one fatal line naming it.
"""
import time
from typing import List, Optional, Tuple

import rospy
import tf2_ros
from geometry_msgs.msg import PoseStamped
from std_msgs.msg import Header

from omnid.config import RobotConfig
from omnid.driver.status import TEAM_STATUS, WARN
from omnid.model.delta import KinematicsError, inverse_kinematics
from omnid.msg import SafetyState, TeamState
from omnid.nodes import team_monitor_messages as M
from omnid.nodes.common import (
    diagnostic,
    diagnostics_publisher,
    odom_frames,
    or_fatal,
    publish_diagnostics,
    robot_config,
    start_node,
)
from omnid.nodes.team_monitor_params import TeamMonitorParams, TeamSetup, team_setup
from omnid.nodes.team_monitor_status import advice_kinds, heard, team_diagnostic
from omnid.nodes.values import LEVEL_NAMES, LEVELS
from omnid.team.monitor import TeamMonitor

HEARTBEAT_RATE = 10.0
"""Hz: /team/heartbeat (the robots hold when it is not heard for stop.heartbeat_timeout, 0.5 s)."""
HEARTBEAT_STALL = 2.0
"""s: the heartbeat stops when the team's view has not been updated for this long."""

TF_ERRORS = (tf2_ros.LookupException, tf2_ros.ConnectivityException,
             tf2_ros.ExtrapolationException)


class TeamMonitorNode:
    def __init__(self, cfg: RobotConfig, p: TeamMonitorParams, setup: TeamSetup) -> None:
        self.cfg, self.team, self.payload = cfg, setup.team, setup.payload
        self.world_frames, self.robots, self.rate = p.world_frames, setup.robots, float(p.rate)
        self.monitor = TeamMonitor(self.cfg, self.payload)
        self.tf = tf2_ros.Buffer()
        self.listener = tf2_ros.TransformListener(self.tf)
        self.broadcaster = tf2_ros.TransformBroadcaster()
        self.pub_pose = rospy.Publisher("/team/payload_pose", PoseStamped, queue_size=10)
        self.pub_state = rospy.Publisher("/team/state", TeamState, queue_size=10)
        # the team layer's heartbeat: robots with team coupling hold when it falls silent
        self.pub_heartbeat = rospy.Publisher("/team/heartbeat", Header, queue_size=10)
        self.pub_diag = diagnostics_publisher()
        # the robots' latched <robot>/safety states (each as it changes and every second): the
        # team's collaborative-mode status
        self.safety = {}  # type: dict
        self._advised = ()  # type: Tuple[str, ...]
        for r in self.robots:
            rospy.Subscriber("/%s/safety" % r, SafetyState, self._safety, queue_size=10)

    def _safety(self, m: SafetyState) -> None:
        if m.robot in self.robots:
            self.safety[m.robot] = (LEVEL_NAMES.get(m.level, WARN), m.message,
                                    bool(m.collaborative), time.monotonic())

    def _theta(self, robot: str) -> Optional[List[float]]:
        """The proximal angles (rad) that put the gimbal where TF says it is in delta_base."""
        try:
            t = self.tf.lookup_transform("%s/delta_base" % robot, "%s/gimbal" % robot,
                                         rospy.Time(0))
        except TF_ERRORS:
            return None
        v = t.transform.translation
        try:
            return [float(a) for a in inverse_kinematics(self.cfg.delta, (v.x, v.y, v.z),
                                                         check_limits=False)]
        except KinematicsError:
            return None

    def _wrist(self, robot: str) -> Optional[List[float]]:
        try:
            t = self.tf.lookup_transform("world", "%s/gimbal" % robot, rospy.Time(0))
        except TF_ERRORS:
            return None
        if (rospy.Time.now() - t.header.stamp).to_sec() > 0.5:
            return None  # a robot not heard from for half a second is not part of the view
        v = t.transform.translation
        return [v.x, v.y, v.z]

    def _beat(self, _event) -> None:
        """The team layer's heartbeat, on its own timer (thread): a slow view (the first
        statics, a loaded CPU) does not starve it; a view stalled for HEARTBEAT_STALL s does,
        and the coupled robots hold."""
        if time.monotonic() - self._view_done <= HEARTBEAT_STALL:
            try:
                self.pub_heartbeat.publish(Header(stamp=rospy.Time.now(), frame_id="world"))
            except rospy.ROSException:  # (shut down between the check and the publish)
                # rospy closes the topics before is_shutdown() turns true: ask whether the
                # shutdown has begun, not whether it has ended
                if not rospy.core.is_shutdown_requested():
                    raise

    def _tick(self, _event) -> None:
        try:
            self._view()
        except (rospy.ROSException, tf2_ros.TransformException):
            if not rospy.core.is_shutdown_requested():  # Ctrl-C mid-view: a clean exit
                raise
        finally:
            self._view_done = time.monotonic()

    def _view(self) -> None:
        wrists = [self._wrist(r) for r in self.robots]
        thetas = [self._theta(r) if w is not None else None for r, w in zip(self.robots, wrists)]
        view = self.monitor.update(wrists, thetas)
        stamp = rospy.Time.now()
        if view.position is not None:
            self.pub_pose.publish(M.payload_pose(view.position, view.rotation, stamp))
            self.broadcaster.sendTransform(M.payload_transform(view.position, view.rotation,
                                                               stamp))
        st = TeamState(**M.team_state_fields(view))
        st.header.stamp, st.header.frame_id = stamp, M.WORLD
        self.pub_state.publish(st)
        # a status older than SAFETY_STALE s is a robot unheard
        level, message, values = team_diagnostic(view, self.robots,
                                                 heard(self.safety, time.monotonic()))
        publish_diagnostics(self.pub_diag, [diagnostic(TEAM_STATUS, LEVELS[level], message,
                                                       values)])
        kinds = advice_kinds(view.advice)  # what is over, not by how much
        if kinds != self._advised:  # said once as it changes (a value, not a warning)
            self._advised = kinds
            if view.advice:
                rospy.loginfo("team monitor: passive stiffness: %s", "; ".join(view.advice))

    def _world_frames(self) -> None:
        """world -> <robot>/odom for every robot, static, from the team file's start poses:
        each base's odometry starts at zero where it was placed."""
        assert self.team is not None  # (team_setup: world_frames needs the team file)
        self.static_tf = tf2_ros.StaticTransformBroadcaster()
        self.static_tf.sendTransform(odom_frames([(r.name, r.start) for r in self.team.robots]))

    def run(self) -> None:
        if self.world_frames:
            self._world_frames()
        self._view_done = time.monotonic()
        rospy.Timer(rospy.Duration(1.0 / HEARTBEAT_RATE), self._beat)
        rospy.Timer(rospy.Duration(1.0 / self.rate), self._tick)
        rospy.loginfo("team monitor: %s under %s", ", ".join(self.robots), self.payload.name)
        rospy.spin()


def main() -> None:
    try:
        p = start_node("team_monitor", TeamMonitorParams, link_threads=False)
        cfg = robot_config()
        setup = or_fatal(team_setup, p, rospy.get_name())  # files that disagree: one fatal line
        TeamMonitorNode(cfg, p, setup).run()
    except (rospy.ROSInterruptException, KeyboardInterrupt):
        pass  # Ctrl-C: nothing to say
