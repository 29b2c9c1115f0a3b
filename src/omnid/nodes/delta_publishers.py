"""What delta_node puts out for each tick: its topics and TF (the messages' values are
omnid.nodes.delta_messages's, the records' fields omnid.bag.fields's: here they become ROS
messages), its own stop to the team, and its console lines (omnid.nodes.delta_notes)."""
from typing import Any, Iterable, List, Optional, Sequence, Tuple

import rospy
import tf2_ros
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, TransformStamped, WrenchStamped
from sensor_msgs.msg import JointState
from visualization_msgs.msg import Marker, MarkerArray

from omnid.bag import topics as T
from omnid.bag.fields import arm_tick_records
from omnid.config import RobotConfig
from omnid.driver.arm import ArmTick
from omnid.model.urdf import PLATFORM_JOINTS
from omnid.msg import (
    ArmInputRecord,
    CalibrationStep,
    ControllerSnapshot,
    DeltaCommandRecord,
    DeltaRawTelemetry,
    DeltaState,
    GainsRecord,
    LinkRecord,
    ModeRequestRecord,
    SafetyState,
    TeamStop,
)
from omnid.nodes import delta_messages as M
from omnid.nodes.delta_notes import Note, tick_notes
from omnid.nodes.values import Values, fill

RECORDS = ((T.DELTA_RAW, DeltaRawTelemetry, 50), (T.DELTA_COMMAND, DeltaCommandRecord, 50),
           (T.DELTA_LINK, LinkRecord, 50), (T.MODE_REQUEST, ModeRequestRecord, 10),
           (T.SNAPSHOT, ControllerSnapshot, 10), (T.DELTA_GAINS, GainsRecord, 10),
           (T.DELTA_INPUT, ArmInputRecord, 10), (T.DELTA_CALIBRATION, CalibrationStep, 50))
"""The recording's topics (omnid.bag.fields.arm_tick_records): message type, queue size."""

LOG = {"info": rospy.loginfo, "warn": rospy.logwarn}


def say(notes: Iterable[Note]) -> None:
    """Log each note at its level."""
    for level, line in notes:
        LOG[level]("%s", line)


def key_values(pairs: Iterable[Tuple[str, str]]) -> List[KeyValue]:
    return [KeyValue(key=k, value=v) for k, v in pairs]


def safety_msg(values: Values) -> SafetyState:
    return fill(SafetyState(), dict(values, values=key_values(values["values"])))


def status_msg(values: Values) -> DiagnosticStatus:
    return fill(DiagnosticStatus(), dict(values, values=key_values(values["values"])))


def marker_msg(values: Values) -> Marker:
    """A marker's values (omnid.nodes.delta_messages.arm_markers) as visualization_msgs/Marker:
    its type and action by their constants' names, its points, its lifetime (s)."""
    return fill(Marker(), dict(values, type=getattr(Marker, values["type"]),
                               action=getattr(Marker, values["action"]),
                               points=[Point(*p) for p in values["points"]],
                               lifetime=rospy.Duration(values["lifetime"])))


class DeltaPublishers:
    """One robot's arm topics: joint_states, delta/wrench, delta/state, delta/markers (10 Hz),
    the records, the latched safety, TF (20 Hz, with ``publish_tf``: the static mount on
    base_link too), and with ``team`` coupling its own stop on /team/stop."""

    def __init__(self, robot: str, cfg: RobotConfig, frames: M.Frames, solids: Sequence[Any],
                 publish_tf: bool, team: bool) -> None:
        self.robot, self.cfg, self.frames, self.solids = robot, cfg, frames, solids
        self.publish_tf = publish_tf
        self.home = tuple(float(v) for v in cfg.delta.home_position)
        self.joint_names = ["%s/%s" % (robot, j) for j in T.JOINTS + PLATFORM_JOINTS]
        self.joints = rospy.Publisher("joint_states", JointState, queue_size=10)
        self.wrench = rospy.Publisher("delta/wrench", WrenchStamped, queue_size=10)
        self.state = rospy.Publisher("delta/state", DeltaState, queue_size=10)
        self.markers = rospy.Publisher("delta/markers", MarkerArray, queue_size=2)
        self.records = {relative: (rospy.Publisher(relative, kind, queue_size=size), kind)
                        for relative, kind, size in RECORDS}
        # the safety state, latched: a late subscriber (team_monitor) hears it at once
        self.safety = rospy.Publisher("safety", SafetyState, queue_size=10, latch=True)
        self.tf = tf2_ros.TransformBroadcaster()
        self.static_tf = tf2_ros.StaticTransformBroadcaster()
        if publish_tf:  # the Delta's base sits on base_link (docs/conventions.md)
            mount = TransformStamped()
            mount.header.stamp, mount.header.frame_id = rospy.Time.now(), frames.base
            mount.child_frame_id, mount.transform.rotation.w = frames.delta, 1.0
            self.static_tf.sendTransform(mount)
        self.team_stop = rospy.Publisher("/team/stop", TeamStop, queue_size=10) \
            if team else None  # type: Optional[rospy.Publisher]
        self._stopped_seen = False

    def tick(self, r: ArmTick, report: Any, stamp: rospy.Time, stop: Any, dropped: int) -> None:
        """Every message of tick ``r``, each stamped with the tick's time (``stamp``); ``stop``
        the driver's stop latch, ``dropped`` the records dropped so far."""
        if self.team_stop is not None and M.own_stop(stop.stopped, self._stopped_seen,
                                                     stop.source):
            self.team_stop.publish(fill(TeamStop(), M.team_stop(self.robot, stop, stamp)))
        self._stopped_seen = stop.stopped
        say(tick_notes(self.robot, r))
        for relative, fields in arm_tick_records(r, report.command_sequence or 0,
                                                 report.attempts, report.error):
            pub, kind = self.records[relative]
            msg = kind(**fields)
            msg.header.stamp = stamp
            pub.publish(msg)
        goff, radius = self.cfg.delta.gimbal_offset, self.cfg.delta.workspace_radius
        js = M.joint_state(r, self.joint_names, goff, stamp)
        if js is not None:
            self.joints.publish(fill(JointState(), js))
        self.wrench.publish(fill(WrenchStamped(), M.wrench(r, self.frames.delta, stamp)))
        self.state.publish(fill(DeltaState(), M.delta_state(
            r, stop.stopped, dropped, self.home, radius, self.frames.delta, stamp)))
        if js is not None and r.tick % 10 == 0:  # markers at 10 Hz (js: the tick has kinematics)
            markers = M.arm_markers(r, self.cfg, self.frames, self.home, self.solids,
                                    bool(stop.stopped), stop.source or "", stamp) or []
            self.markers.publish(MarkerArray(markers=[marker_msg(m) for m in markers]))
        if self.publish_tf and js is not None and r.tick % 5 == 0:  # TF at 20 Hz
            self.tf.sendTransform([fill(TransformStamped(), t) for t in M.gimbal_transforms(
                r, self.frames, goff, stamp)])

