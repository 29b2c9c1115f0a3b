"""delta_node: owns one robot's Delta link and runs its arm controller inside the link's tick.

The link thread (omnid.link.poller.LinkRunner) polls the Delta at ``~rate`` Hz; each reply goes
through omnid.driver.arm.ArmDriver (telemetry -> ArmController -> DeltaCommand) and the command is
written at once: no topic hop inside the loop, and the rospy publish path is not in it either.
Each tick's record goes, once its command is written, onto a bounded queue that a publisher thread
drains (a full queue drops the record and counts it, ``dropped_records`` in delta/state and on
/diagnostics).

Parameters (private): the robot tree (config/omnid.yaml, validated; a bad one is one fatal line
naming it), ``~robot`` (the namespace's name, frames ``<robot>/...``), ``~port`` (the Delta's
serial port; it may appear later: the node waits for it), ``~payload`` (a payload file, '' for
none), ``~grasp`` (this robot's grasp index in it), ``~mode`` (the mode asked for once the link is
up: hold, gravity_comp, float, approx_float; with team coupling a float mode once the team's
heartbeat is heard), ``~rate`` (Hz, 100), ``~allow_uncalibrated`` (false: without the robot's
calibration.yaml every torque mode is refused, unless the port is an emulator's pty; true: they
run on the nominal zeros with a WARN, for bench testing).

Publishes (relative to the robot's namespace): ``joint_states`` (sensor_msgs/JointState),
``delta/wrench`` (geometry_msgs/WrenchStamped, f_com in <robot>/delta_base), ``delta/state``
(omnid/DeltaState), TF <robot>/base_link -> <robot>/delta_base (static) -> <robot>/platform ->
<robot>/gimbal (the gimbal centre and its orientation R(alpha), 20 Hz; docs/conventions.md), the
replay records ``delta/raw``, ``delta/command``, ``delta/link``, ``delta/mode_request``,
``delta/snapshot`` (omnid/ControllerSnapshot: the arm controller's state before the first tick
with telemetry and then every second), ``delta/gains`` (omnid/GainsRecord: each retune, with the
tick it was applied before),
``delta/markers`` (visualization_msgs/MarkerArray, 10 Hz: the links coloured by the mode, the
gimbal, the wrist force, the workspace sphere, the base, a label, the payload's shape: see
``_markers``), ``~config`` (latched YAML; again, with ``torque_refusal``, once the
first fresh tick settled it: a replay refuses what the node refused), ``safety`` (omnid/SafetyState, latched: as
it changes and every second), /diagnostics (1 Hz: ``<robot>/delta``, WARN when braked or held
by a fault, and ``<robot>/safety``).  Every message of a tick is stamped with the tick's time
(omnid.nodes.common.tick_stamp), not its publish time. Service ``set_mode``
(omnid/SetMode); service ``calibrate`` (omnid/Calibrate: start, next, end) runs the robot
calibration routine in place of the controller (omnid.driver.robot_calibration), its ticks on
``delta/calibration`` (omnid/CalibrationStep); service ``stop`` (omnid/Stop: press, release,
resume) and topic ``estop`` (std_msgs/Bool): the stop that holds (omnid.safety.stop: the arm
held where it is with its load until an explicit resume); ``enable`` (std_msgs/Bool), the
dead-man input when ``stop/require_enable``; with ``stop/team`` (team coupling) ``/team/stop``
(omnid/TeamStop: robot, source, reason, stamped with the tick; published on this robot's
own stop, taken from the others'), ``/team/estop`` (std_msgs/Bool) and ``/team/heartbeat`` (std_msgs/Header, from
team_monitor): a lost heartbeat holds the arm.  Subscribes ``delta/set_point`` (geometry_msgs/PointStamped, <robot>/delta_base:
the impedance mode's set point) and ``delta/trajectory`` (nav_msgs/Path, <robot>/delta_base: the
motion mode's waypoints, each pose's stamp minus the path's the waypoint's time from when the
next tick takes it; orientations ignored); each is checked against the workspace sphere, taken
at once in its mode and by the next set_mode for it, and recorded on ``delta/input``
(omnid/ArmInputRecord).  Subscribes ``odom`` (nav_msgs/Odometry, base_node's wheel odometry):
its twist, with the wrist's own velocity, is the payload's speed the float modes limit
(omnid.safety.constraints), recorded on ``delta/input`` as ``base_twist``.  dynamic_reconfigure server ``~gains`` (cfg/DeltaGains.cfg): wrist damping,
boundary stiffness, approximate-float c and epsilon, within the bounded ranges of
omnid.control.gains; each change is applied in the link thread before the next tick.
On shutdown the arm brakes (the springs keep the load) before the port closes.
"""
import math
import os
import queue
import sys

import rospy
import tf2_ros
import yaml
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PointStamped, TransformStamped, WrenchStamped
from nav_msgs.msg import Odometry, Path
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Header
from visualization_msgs.msg import Marker, MarkerArray

from omnid import yamlfile
from omnid.bag import topics as T
from omnid.bag.fields import arm_tick_records
from omnid.bag.topics import JOINTS
from omnid.cfg import DeltaGainsConfig
from omnid.config import (
    CALIBRATION_FILE,
    ROBOT_FILE,
    ConfigError,
    default_config_dir,
    load_payload,
)
from omnid.control.arm_controller import TERMS, ZERO_TERMS, Mode
from omnid.control.gains import ARM_GAINS
from omnid.driver.arm import COMPLIANT_MODES, ArmDriver, ArmTick, robot_arm_controller
from omnid.driver.status import ERROR, OK, WARN, robot_status, safety_status
from omnid.link.messages import DeviceKind
from omnid.link.poller import DELTA, LinkRunner
from omnid.link.serial_link import emulated_port
from omnid.model import visual
from omnid.model.delta import link_segments
from omnid.model.rotations import quaternion_rzyx
from omnid.model.urdf import CHASSIS_HEIGHT, PLATFORM_JOINTS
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
from omnid.nodes.common import (
    SWITCH_INTERVAL,
    GcWatch,
    LinkErrorLog,
    diagnostic,
    diagnostics_publisher,
    driver_poller,
    fatal,
    gains_server,
    is_number,
    link_level,
    link_values,
    param,
    publish_config,
    publish_diagnostics,
    refuse_unknown_params,
    robot_config,
    robot_dir,
    start_driver,
    stop_driver,
    tick_stamp,
)
from omnid.srv import Calibrate, CalibrateResponse, SetMode, SetModeResponse, Stop, StopResponse

MODES = {m.value: m for m in Mode}
QUEUE_SIZE = 200  # 2 s of ticks


class DeltaNode:
    def __init__(self) -> None:
        refuse_unknown_params(("robot", "port", "payload", "grasp", "mode", "rate", "rt_priority",
                               "baudrate", "latency", "retries", "robot_dir",
                               "allow_uncalibrated", "publish_tf"))
        self.robot_dir = robot_dir()
        self.cfg = robot_config(calibration_dir=self.robot_dir)
        self.gc = GcWatch()
        self.robot = param("robot", os.environ.get("OMNID_ROBOT", "omnid1"),
                           lambda v: isinstance(v, str) and v.isidentifier(), "a robot name")
        self.port = param("port", "/dev/ttyUSB0", lambda v: isinstance(v, str) and v, "a port")
        payload_path = param("payload", "", lambda v: isinstance(v, str), "a payload file or ''")
        self.grasp = param("grasp", 0, lambda v: isinstance(v, int) and v >= 0,
                           "a grasp index >= 0")
        self.mode = param("mode", "hold", lambda v: v in MODES, "one of " + ", ".join(MODES))
        self.rate = param("rate", 100.0, lambda v: is_number(v) and 10.0 <= v <= 1000.0,
                          "a rate in Hz within 10..1000")
        # false where robot_state_publisher draws the robot description (omnid urdf) from
        # joint_states: the mount, platform and gimbal frames are then its
        self.publish_tf = param("publish_tf", True, lambda v: isinstance(v, bool), "true or false")
        self.allow_uncalibrated = param("allow_uncalibrated", False,
                                        lambda v: isinstance(v, bool), "true or false")
        self.rt_priority = param("rt_priority", 10, lambda v: isinstance(v, int) and 0 <= v <= 99,
                                 "a SCHED_FIFO priority 1..99, or 0 for none")
        payload = None
        if payload_path:
            path = payload_path if os.path.isabs(payload_path) else os.path.join(
                default_config_dir(), payload_path)
            try:
                payload = load_payload(path)
            except (ConfigError, OSError) as e:
                fatal("%s: parameter ~payload: %s" % (rospy.get_name(), e))
            if self.grasp >= len(payload.grasps):
                fatal("%s: parameter ~grasp: expected < %d (the grasps of %s), got %d"
                      % (rospy.get_name(), len(payload.grasps), payload.name, self.grasp))
        # the payload's solids this robot draws on delta/markers, posed in its gimbal frame
        self.payload_solids = visual.solid_poses(payload, self.grasp) \
            if payload is not None else []
        self.controller = robot_arm_controller(self.cfg, payload, self.grasp, robot=self.robot)
        self.queue = queue.Queue(QUEUE_SIZE)  # type: queue.Queue
        self.dropped = 0
        # a snapshot every second of ticks: a replay can start at any of them
        self.driver = ArmDriver(self.cfg, self.controller,
                                snapshot_every=max(1, int(round(float(self.rate)))),
                                rate=float(self.rate))
        self.home = tuple(float(v) for v in self.cfg.delta.home_position)
        self._link_log = LinkErrorLog()
        self.poller = driver_poller(self.port, 0x10, DeviceKind.DELTA, DELTA, self.driver.command,
                                    self.driver.check, float(self.rate),
                                    serial=self.cfg.delta_serial())
        # the tick's record is queued once the tick is done (its command written): the queue's
        # wake-up of the publisher thread is not on the path from telemetry to command
        self.runner = LinkRunner(self.poller, on_report=self._enqueue,
                                 name="%s-delta-link" % self.robot,
                                 realtime_priority=self.rt_priority)
        self._asked = False
        self._waited = False  # said that ~mode waits for the team's heartbeat
        self._port_checked = False  # whether the port (once up) is an emulator's pty
        self._logged = ("", "")  # the (mode, reason) last logged

        frame = lambda name: "%s/%s" % (self.robot, name)  # noqa: E731
        self.frame_delta = frame("delta_base")
        # and the platform's virtual prismatic joints (omnid.model.urdf: the closed chain is not
        # a URDF tree), from forward kinematics
        self.joint_names = [frame(j) for j in JOINTS + PLATFORM_JOINTS]
        self.pub_joints = rospy.Publisher("joint_states", JointState, queue_size=10)
        self.pub_wrench = rospy.Publisher("delta/wrench", WrenchStamped, queue_size=10)
        self.pub_state = rospy.Publisher("delta/state", DeltaState, queue_size=10)
        self.pub_markers = rospy.Publisher("delta/markers", MarkerArray, queue_size=2)
        # the recording's topics (omnid.bag.fields.arm_tick_records): publisher, message type
        self.records = {relative: (rospy.Publisher(relative, kind, queue_size=size), kind)
                        for relative, kind, size in (
                            (T.DELTA_RAW, DeltaRawTelemetry, 50),
                            (T.DELTA_COMMAND, DeltaCommandRecord, 50),
                            (T.DELTA_LINK, LinkRecord, 50), (T.MODE_REQUEST, ModeRequestRecord, 10),
                            (T.SNAPSHOT, ControllerSnapshot, 10), (T.DELTA_GAINS, GainsRecord, 10),
                            (T.DELTA_INPUT, ArmInputRecord, 10),
                            (T.DELTA_CALIBRATION, CalibrationStep, 50))}
        self.pub_diag = diagnostics_publisher()
        # the safety state, latched: a late subscriber (team_monitor) hears it at once
        self.pub_safety = rospy.Publisher("safety", SafetyState, queue_size=10, latch=True)
        self._safety_seen = None  # type: object  # (mode, reason, link, stopped, warning) last
        self.frame_platform, self.frame_wrist = frame("platform"), frame("gimbal")
        self.tf = tf2_ros.TransformBroadcaster()
        self.static_tf = tf2_ros.StaticTransformBroadcaster()
        mount = TransformStamped()  # the Delta's base sits on base_link (docs/conventions.md)
        mount.header.stamp, mount.header.frame_id = rospy.Time.now(), frame("base_link")
        mount.child_frame_id = self.frame_delta
        mount.transform.rotation.w = 1.0
        if self.publish_tf:
            self.static_tf.sendTransform(mount)
        payload_data = None
        if payload is not None:  # the file's contents: a replay must not read today's file
            payload_data = yamlfile.read(path)  # (load_payload read it the same way just now)
        tree = yaml.safe_load(yaml.safe_dump(rospy.get_param("~")))
        cal_path = os.path.join(self.robot_dir, CALIBRATION_FILE) if self.robot_dir else ""
        if "calibration" not in tree and cal_path and os.path.lexists(cal_path):
            # the calibration the node converts with (robot_config read the same file just
            # now): a recording of this node replays and calibrates with it, not without it
            tree["calibration"] = yamlfile.read(cal_path)
        self._config = {"robot": self.robot, "port": self.port, "payload": payload_path,
                        "payload_data": payload_data,
                        "grasp": self.grasp, "mode": self.mode, "rate": self.rate,
                        "config": tree}
        publish_config(self._config)  # (again once torque_refusal is settled: _handle)
        rospy.Service("set_mode", SetMode, self._set_mode)
        rospy.Service("calibrate", Calibrate, self._calibrate)
        rospy.Service("stop", Stop, self._stop)
        rospy.Subscriber("estop", Bool, self._estop, queue_size=10)
        rospy.Subscriber("enable", Bool, lambda m: self.driver.enable(bool(m.data)),
                         queue_size=10)
        self._stopped_seen = False
        self.pub_team_stop = None
        if self.cfg.stop.team:  # team coupling: the team layer's stop, e-stop and heartbeat
            self.pub_team_stop = rospy.Publisher("/team/stop", TeamStop, queue_size=10)
            rospy.Subscriber("/team/stop", TeamStop, self._team_stop, queue_size=10)
            rospy.Subscriber("/team/estop", Bool, lambda m: m.data and self.driver.team_stop(
                "team e-stop pressed"), queue_size=10)
            rospy.Subscriber("/team/heartbeat", Header, lambda m: self.driver.heartbeat(),
                             queue_size=10)
        # the base's wheel odometry: with the wrist's velocity, the payload's (the speed limit)
        rospy.Subscriber("odom", Odometry, self._odom, queue_size=1)
        rospy.Subscriber("delta/set_point", PointStamped, self._set_point, queue_size=10)
        rospy.Subscriber("delta/trajectory", Path, self._trajectory, queue_size=2)
        self.gains = gains_server(DeltaGainsConfig, ARM_GAINS, self.controller.gains,
                                  self.driver.retune, "control")

    # -- the link thread side -------------------------------------------------------------------
    def _enqueue(self, report) -> None:
        record = self.driver.last  # this tick's (the link thread runs both)
        if record is None:
            return
        try:  # with the link's view of the tick: the command's sequence number, the attempts
            self.queue.put_nowait((record, report))
        except queue.Full:
            self.dropped += 1

    # -- ROS side -------------------------------------------------------------------------------
    def _set_mode(self, req) -> SetModeResponse:
        mode = MODES.get(req.mode)
        if mode is None:
            return SetModeResponse(accepted=False, reason="unknown mode %r; known: %s" % (
                req.mode, ", ".join(MODES)), mode=self.controller.mode.value, started=False)
        request = self.driver.request(mode)
        accepted, reason = request.wait(1.0)
        started = accepted and mode.value in COMPLIANT_MODES
        if started:  # its start-up decides (the driver's ticks): answered once it has
            cfg = self.controller.config.startup
            accepted, reason = request.wait_entered(
                cfg.timeout + 2 * cfg.stroke_period + 2.0)  # the still window, strokes, margin
        return SetModeResponse(accepted=accepted, reason=reason, mode=self.controller.mode.value,
                               started=started)

    def _stop(self, req) -> StopResponse:
        if req.action in ("press", "release"):
            r = self.driver.estop(req.action == "press", "the stop service")
        elif req.action == "resume":
            r = self.driver.resume()
        else:
            return StopResponse(False, "action: expected press, release or resume, got %r"
                                % (req.action,), self.driver.stop.stopped)
        accepted, reason = r.wait(1.0)
        rospy.loginfo("%s: stop %s: %s%s", self.robot, req.action,
                      "accepted" if accepted else "refused: ", reason)
        return StopResponse(accepted, reason, self.driver.stop.stopped)

    def _team_stop(self, msg: TeamStop) -> None:
        if msg.robot != self.robot:  # another robot's stop, propagated
            self.driver.team_stop("%s stopped: %s" % (msg.robot, msg.reason))

    def _estop(self, msg: Bool) -> None:
        self.driver.estop(bool(msg.data), "estop topic")

    def _calibrate(self, req) -> CalibrateResponse:
        accepted, reason = self.driver.calibrate(req.action).wait(1.0)
        if accepted or reason:
            rospy.loginfo("%s: calibration %s: %s%s", self.robot, req.action,
                          "accepted" if accepted else "refused: ", reason)
        return CalibrateResponse(accepted, reason, self.driver.calibration_prompt())

    def _frame_ok(self, frame: str, what: str) -> bool:
        if frame in ("", self.frame_delta):
            return True
        rospy.logwarn("%s: %s in frame %r ignored: expected %s", self.robot, what, frame,
                      self.frame_delta)
        return False

    def _odom(self, msg: Odometry) -> None:
        t = msg.twist.twist  # base_link (child_frame_id), REP 105
        self.driver.base_twist((t.linear.x, t.linear.y, t.angular.z))

    def _set_point(self, msg: PointStamped) -> None:
        if self._frame_ok(msg.header.frame_id, "set point"):
            self.driver.set_point((msg.point.x, msg.point.y, msg.point.z))

    def _trajectory(self, msg: Path) -> None:
        if not self._frame_ok(msg.header.frame_id, "trajectory"):
            return
        t0 = msg.header.stamp
        self.driver.follow([((p.header.stamp - t0).to_sec(),
                             (p.pose.position.x, p.pose.position.y, p.pose.position.z))
                            for p in msg.poses])

    def _publish(self, r: ArmTick, report, stamp: rospy.Time) -> None:
        """Every message of tick ``r``, each stamped with the tick's time (``stamp``)."""
        stop = self.driver.stop
        stopped = stop.stopped
        if stopped and not self._stopped_seen and self.pub_team_stop is not None:
            if stop.source != "team":  # our own stop, not one propagated to us
                msg = TeamStop(robot=self.robot, source=stop.source or "", reason=stop.reason)
                msg.header.stamp = stamp
                self.pub_team_stop.publish(msg)
        self._stopped_seen = stopped
        for kind, _, accepted, reason in r.inputs:
            if not accepted:
                rospy.logwarn("%s: %s refused: %s", self.robot, kind, reason)
        for mode, accepted, reason in r.requests:
            if accepted:
                rospy.loginfo("%s: mode %s (tick %d)", self.robot, mode, r.tick)
            else:
                rospy.logwarn("%s: mode %s refused: %s", self.robot, mode, reason)
        # the recording's records (omnid.bag.fields: the same fields a bag of the sim holds)
        for relative, fields in arm_tick_records(r, report.command_sequence or 0,
                                                 report.attempts, report.error):
            pub, kind = self.records[relative]
            msg = kind(**fields)
            msg.header.stamp = stamp
            pub.publish(msg)
        c = r.command
        terms = r.terms or ZERO_TERMS
        if r.state is not None and r.wrist is not None:  # (no platform without kinematics)
            s = r.state
            centre = [r.wrist[0], r.wrist[1], r.wrist[2] - self.cfg.delta.gimbal_offset]
            js = JointState(name=self.joint_names,
                            position=list(s.proximal_angles) + list(s.actuator_angles)
                            + list(s.gimbal_angles) + centre,
                            effort=list(s.spring_torques) * 2 + [0.0] * 6)
            js.header.stamp = stamp
            self.pub_joints.publish(js)
        w = WrenchStamped()
        w.header.stamp, w.header.frame_id = stamp, self.frame_delta
        w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = c.f_com
        self.pub_wrench.publish(w)
        wrist = r.wrist if r.wrist is not None else (math.nan,) * 3
        offset = tuple(a - b for a, b in zip(wrist, self.home))
        margin = self.cfg.delta.workspace_radius - math.sqrt(sum(x * x for x in offset))
        st = DeltaState(tick=r.tick, tick_time=r.time, mode=r.mode,
                        stopped=self.driver.stop.stopped,
                        compliant=r.compliant,
                        reason=r.reason, warning=r.warning, command_mode=c.mode.value,
                        torques=list(c.torques), f_com=list(c.f_com), wrist=list(wrist),
                        wrist_offset=list(offset),
                        gimbal_yaw=float(r.state.gimbal_angles[2]) if r.state is not None
                        else 0.0, workspace_margin=margin, link_state=r.link_state.value,
                        fresh=r.fresh, missed_ticks=r.missed_ticks,
                        dropped_records=self.dropped, share_condition=r.share_condition,
                        load=r.load,
                        **{k: list(v) for k, v in zip(TERMS, terms)})
        st.header.stamp, st.header.frame_id = stamp, self.frame_delta
        self.pub_state.publish(st)
        if r.state is not None and r.wrist is not None and r.tick % 10 == 0:  # markers at 10 Hz
            self.pub_markers.publish(self._markers(stamp, r))
        if self.publish_tf and r.state is not None and r.wrist is not None \
                and r.tick % 5 == 0:  # TF at 20 Hz
            goff = self.cfg.delta.gimbal_offset
            plat = TransformStamped()
            plat.header.stamp, plat.header.frame_id, plat.child_frame_id = stamp, \
                self.frame_delta, self.frame_platform
            pt = plat.transform.translation
            pt.x, pt.y, pt.z = r.wrist[0], r.wrist[1], r.wrist[2] - goff
            plat.transform.rotation.w = 1.0
            t = TransformStamped()
            t.header.stamp, t.header.frame_id, t.child_frame_id = stamp, self.frame_platform, \
                self.frame_wrist
            t.transform.translation.z = goff
            ax, ay, az = (float(a) for a in r.state.gimbal_angles)
            q = t.transform.rotation  # the wrist frame's Rz Ry Rx (omnid.model.gimbal)
            q.x, q.y, q.z, q.w = quaternion_rzyx(az, ay, ax)
            self.tf.sendTransform([plat, t])

    def _markers(self, stamp, r: ArmTick) -> MarkerArray:
        """The closed-chain Delta (links as lines, coloured by the mode: omnid.model.visual), the
        gimbal, the wrist force (an arrow, 5 mm per N), the workspace sphere and a label (name,
        mode, reason) in <robot>/delta_base; the base (chassis and wheels) in <robot>/base_link;
        the payload's solids this robot draws (omnid.model.visual) in <robot>/gimbal."""
        def marker(mid, kind, scale, rgba, frame=None, ns=None):
            m = Marker()
            m.header.stamp, m.header.frame_id = stamp, frame or self.frame_delta
            m.ns, m.id, m.type, m.action = ns or self.robot, mid, kind, Marker.ADD
            m.scale.x, m.scale.y, m.scale.z = scale
            m.color.r, m.color.g, m.color.b, m.color.a = rgba
            m.pose.orientation.w = 1.0
            m.lifetime = rospy.Duration(0.5)
            return m
        stop = self.driver.stop
        stopped = bool(stop.stopped)
        links = marker(0, Marker.LINE_LIST, (0.012, 0.0, 0.0), visual.arm_colour(r.mode, stopped))
        for a, b in link_segments(self.cfg.delta, r.state.proximal_angles, r.wrist):
            links.points += [Point(*a), Point(*b)]
        gimbal = marker(1, Marker.SPHERE, (0.04, 0.04, 0.04), (0.2, 0.4, 0.9, 1.0))
        gimbal.pose.position = Point(*r.wrist)
        force = marker(2, Marker.ARROW, (0.01, 0.02, 0.02), (0.9, 0.3, 0.1, 1.0))
        f = r.command.f_com
        force.points = [Point(*r.wrist), Point(*(w + 0.005 * fi for w, fi in zip(r.wrist, f)))]
        sphere = marker(3, Marker.SPHERE, (2 * self.cfg.delta.workspace_radius,) * 3,
                        (0.3, 0.8, 0.3, 0.15))
        sphere.pose.position = Point(*self.home)
        label = marker(4, Marker.TEXT_VIEW_FACING, (0.0, 0.0, 0.08), visual.LABEL_COLOUR)
        label.text = visual.arm_label(self.robot, r.mode, r.reason, stopped, stop.source or "")
        label.pose.position = Point(self.home[0], self.home[1],
                                    self.home[2] + self.cfg.delta.workspace_radius + 0.2)
        out = [links, gimbal, force, sphere, label]
        b, base = self.cfg.base, "%s/base_link" % self.robot
        chassis = marker(5, Marker.CUBE, (2 * (b.half_wheelbase + b.wheel_radius),
                                          2 * b.half_track, CHASSIS_HEIGHT),
                         (0.35, 0.37, 0.42, 1.0), base)
        chassis.pose.position.z = -CHASSIS_HEIGHT / 2
        out.append(chassis)
        for k, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
            wheel = marker(6 + k, Marker.CYLINDER, (2 * b.wheel_radius, 2 * b.wheel_radius, 0.05),
                           (0.12, 0.12, 0.14, 1.0), base)
            wheel.pose.position = Point(sx * b.half_wheelbase, sy * b.half_track,
                                        -CHASSIS_HEIGHT - 0.02)
            wheel.pose.orientation.x = wheel.pose.orientation.w = math.sqrt(0.5)  # axis along y
            out.append(wheel)
        kinds = {"box": Marker.CUBE, "cylinder": Marker.CYLINDER, "sphere": Marker.SPHERE}
        for k, (solid, (pos, q)) in enumerate(self.payload_solids):
            m = marker(k, kinds[solid.kind], solid.size, visual.PAYLOAD_COLOUR, self.frame_wrist,
                       "%s/payload" % self.robot)
            m.pose.position = Point(*pos)
            o = m.pose.orientation
            o.x, o.y, o.z, o.w = q
            out.append(m)
        return MarkerArray(markers=out)

    def _handle(self, item) -> None:
        """One queued tick: ask for ``~mode`` once the link has brought fresh telemetry (the
        request is resolved inside the next tick), then publish the tick."""
        r, report = item
        stamp = tick_stamp(r.time)  # the tick's ROS time, from its own clock (not this thread's)
        if not self._port_checked and r.telemetry is not None and r.fresh:
            self._port_checked = True  # (the port is there now: a pty is an emulator's)
            if self.driver.torque_refusal and emulated_port(self.port):
                self.driver.torque_refusal = ""
                rospy.logwarn("%s: uncalibrated, on an emulator's port (%s): torque modes on "
                              "the nominal zeros", self.robot, os.path.realpath(self.port))
            # what the driver decided, in the record: a replay refuses the same requests
            publish_config(dict(self._config, torque_refusal=self.driver.torque_refusal))
        if not self._asked and r.telemetry is not None and r.fresh and self.mode != "brake":
            if self.driver.waits_for_heartbeat(MODES[self.mode]):
                if not self._waited:  # (float is refused until the team's heartbeat is heard)
                    self._waited = True
                    rospy.loginfo("%s: team coupling on: %s once /team/heartbeat is heard "
                                  "(team_monitor)", self.robot, self.mode)
            else:
                self._asked = True
                self.driver.request(MODES[self.mode])
        if (r.mode, r.reason) != self._logged:  # every change of mode or reason, once
            self._logged = (r.mode, r.reason)
            log = rospy.logwarn if r.reason and r.mode in ("hold", "brake") else rospy.loginfo
            log("%s: %s%s", self.robot, r.mode, ": " + r.reason if r.reason else "")
        safety = (r.mode, r.reason, r.link_state, self.driver.stop.stopped, r.warning)
        if safety != self._safety_seen:  # the latched safety state, as it changes
            self._safety_seen = safety
            self._publish_safety(stamp)
        self._publish(r, report, stamp)

    def _diagnostics(self, _event) -> None:
        self._link_log(self.poller)
        r = self.driver.last
        state = self.poller.state.value
        c = self.controller
        msg = "mode %s, link %s" % (c.mode.value, state)
        if c.reason:
            msg += ": " + c.reason
        if state != "ok" and self.poller.last_error:
            msg += " (link: %s)" % self.poller.last_error
        level = link_level(self.poller)
        if c.mode.value in ("brake", "hold") and c.reason not in ("", "requested"):
            level = max(level, DiagnosticStatus.WARN)  # braked or held by a fault, not asked
        safety = self._publish_safety(rospy.Time.now())
        publish_diagnostics(self.pub_diag, [diagnostic(
            robot_status(self.robot, "delta"), level, msg,
            dict(link_values(self.port, self.poller, self.runner, self.dropped, self.gc),
                 mode=self.controller.mode.value, reason=self.controller.reason,
                 last_tick=r.tick if r is not None else None),
            hardware_id=self.port), DiagnosticStatus(
                level=safety.level, name=robot_status(self.robot, "safety"),
                message=safety.message, hardware_id=self.port, values=safety.values)])

    def _publish_safety(self, stamp: rospy.Time) -> SafetyState:
        """The latched ``safety`` (omnid/SafetyState): on every change of mode, reason, link or
        stop, and with the 1 Hz diagnostics; returned for the <robot>/safety status."""
        level, message, values = safety_status(self.driver)
        stop, c = self.driver.stop, self.controller
        link = self.driver.last.link_state.value if self.driver.last is not None else ""
        msg = SafetyState(robot=self.robot, level=_LEVELS[level],
                          collaborative=values.get("collaborative") == "true",
                          mode=c.mode.value, reason=c.reason, message=message,
                          stopped=bool(stop.stopped), stop_source=stop.source or "",
                          stop_reason=stop.reason or "", link=link,
                          values=[KeyValue(key=str(k), value=str(v)) for k, v in values.items()])
        msg.header.stamp = stamp
        self.pub_safety.publish(msg)
        return msg

    def run(self) -> None:
        rospy.loginfo("%s: Delta on %s at %.0f Hz, asking for %s", self.robot, self.port,
                      float(self.rate), self.mode)
        cal, serial = self.cfg.calibration, self.cfg.delta_serial()
        if not os.path.exists(self.port):
            rospy.logwarn("%s: %s is not there (yet): waiting for it", self.robot, self.port)
        if cal is None:
            where = os.path.join(self.robot_dir or "<robot_dir>", CALIBRATION_FILE)
            if self.allow_uncalibrated:
                rospy.logwarn("%s: uncalibrated: torque modes on the nominal encoder zeros and "
                              "spring constants (~allow_uncalibrated, for bench testing; omnid "
                              "calibrate robot writes %s)", self.robot, where)
            else:  # a real arm on nominal zeros would float a payload on wrong forces
                self.driver.torque_refusal = (
                    "%s has no calibration (%s: omnid calibrate robot writes it; "
                    "allow_uncalibrated:=true for bench testing)" % (self.robot, where))
                rospy.logwarn("%s: uncalibrated: every torque mode is refused unless %s is an "
                              "emulator's (%s)", self.robot, self.port,
                              self.driver.torque_refusal)
        if not serial:
            rospy.logwarn("%s: the Delta is not pinned: any Delta on %s is accepted (set "
                          "devices/delta_serial in %s)", self.robot, self.port,
                          os.path.join(self.robot_dir or "<robot_dir>", ROBOT_FILE))
        else:
            rospy.loginfo("%s: the Delta pinned to serial %d%s", self.robot, serial,
                          "" if cal is None else ", its calibration's")
        # on shutdown: brake (the springs keep the load), then stop the link
        start_driver(self.runner, self.queue, self._handle, "%s-delta-pub" % self.robot,
                     self._diagnostics,
                     lambda: stop_driver(self.driver, self.runner, self.rate), self.gc)


_LEVELS = {OK: DiagnosticStatus.OK, WARN: DiagnosticStatus.WARN, ERROR: DiagnosticStatus.ERROR}


def main() -> None:
    rospy.init_node("delta_node")
    sys.setswitchinterval(SWITCH_INTERVAL)
    DeltaNode().run()
