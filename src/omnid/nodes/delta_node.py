"""delta_node: owns one robot's Delta link and runs its arm controller inside the link's tick.

The link thread (omnid.link.poller.LinkRunner) polls the Delta at ``~rate`` Hz; each reply goes
through omnid.driver.arm.ArmDriver (telemetry -> ArmController -> DeltaCommand) and the command is
written at once; each tick's record then goes onto a bounded queue a publisher thread drains (a
full queue drops it and counts it: ``dropped_records``).  Its topics, services and the stop are
docs/nodes.md's "delta_node"; the messages are omnid.bag.fields's (the recording) and
omnid.nodes.delta_messages's (the rest).  On shutdown the arm brakes before the port closes.

:ROS Parameters:
    ``~robot`` ('omnid1'): the robot's name: its namespace, frames <robot>/...; $OMNID_ROBOT when set
    ``~port`` ('/dev/ttyUSB0'): the Delta's serial port (it may appear later: the node waits)
    ``~payload`` (''): a payload file (config/payloads/ when relative), '' for none
    ``~grasp`` (0): this robot's grasp in the payload file (from 0)
    ``~mode`` ('hold'): the mode asked for once the link is up (a float mode with team coupling once the team's heartbeat is heard)
    ``~rate`` (100.0): the control rate (Hz)
    ``~publish_tf`` (True): TF of the mount, platform and gimbal (false where robot_state_publisher draws the robot description)
    ``~allow_uncalibrated`` (False): without the robot's calibration.yaml every torque mode is refused unless the port is an emulator's pty; true: they run on the nominal zeros with a WARN (bench testing)
    ``~rt_priority`` (10): the link thread's SCHED_FIFO priority (0: none)
    ``~robot_dir`` (''): this robot's directory (robot.yaml, calibration.yaml), '' none
    and the robot tree (config/omnid.yaml, validated) and the link's ``~baudrate``, ``~latency``,
    ``~retries`` (omnid.nodes.common.LinkParams).  A bad value is one fatal line naming it.
"""
import os
import queue
import sys

import rospy
import tf2_ros
import yaml
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PointStamped, TransformStamped, WrenchStamped
from nav_msgs.msg import Odometry, Path
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Header
from visualization_msgs.msg import MarkerArray

from omnid import yamlfile
from omnid.bag import topics as T
from omnid.bag.fields import arm_tick_records
from omnid.cfg import DeltaGainsConfig
from omnid.config import CALIBRATION_FILE, ROBOT_FILE, default_config_dir, payload_from_dict
from omnid.control.arm_controller import Mode
from omnid.control.gains import ARM_GAINS
from omnid.driver.arm import COMPLIANT_MODES, ArmDriver, ArmTick, robot_arm_controller
from omnid.driver.status import robot_status, safety_status
from omnid.errors import OmnidError
from omnid.link.messages import DELTA_ADDRESS, DeviceKind
from omnid.link.poller import DELTA, LinkRunner
from omnid.link.serial_link import emulated_port
from omnid.model import visual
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
from omnid.nodes.common import (
    LINK_PARAMS,
    SWITCH_INTERVAL,
    GcWatch,
    LinkErrorLog,
    diagnostic,
    diagnostics_publisher,
    driver_poller,
    fatal,
    gains_server,
    link_level,
    link_values,
    publish_config,
    publish_diagnostics,
    refuse_unknown_params,
    robot_config,
    robot_dir,
    start_driver,
    stop_driver,
    tick_stamp,
)
from omnid.nodes.params import DeltaParams, ParamError, names, read_params
from omnid.srv import Calibrate, CalibrateResponse, SetMode, SetModeResponse, Stop, StopResponse

MODES = {m.value: m for m in Mode}
QUEUE_SIZE = 200  # 2 s of ticks
RECORDS = ((T.DELTA_RAW, DeltaRawTelemetry, 50), (T.DELTA_COMMAND, DeltaCommandRecord, 50),
           (T.DELTA_LINK, LinkRecord, 50), (T.MODE_REQUEST, ModeRequestRecord, 10),
           (T.SNAPSHOT, ControllerSnapshot, 10), (T.DELTA_GAINS, GainsRecord, 10),
           (T.DELTA_INPUT, ArmInputRecord, 10), (T.DELTA_CALIBRATION, CalibrationStep, 50))
"""The recording's topics (omnid.bag.fields.arm_tick_records): message type, queue size."""


class DeltaNode:
    def __init__(self, p: DeltaParams) -> None:
        self.p, self.robot, self.port, self.mode, self.rate = p, p.robot, p.port, p.mode, p.rate
        self.robot_dir = robot_dir(p.robot_dir)
        self.cfg = robot_config(calibration_dir=self.robot_dir)
        self.gc = GcWatch()
        payload, payload_data = None, None
        if p.payload:  # read once: the file's contents go into ~config (a replay's, not today's)
            path = p.payload if os.path.isabs(p.payload) else os.path.join(default_config_dir(),
                                                                           p.payload)
            try:
                payload_data = yamlfile.read(path)
                payload = payload_from_dict(payload_data, source=path)
            except (OmnidError, OSError) as e:
                fatal("%s: parameter ~payload: %s" % (rospy.get_name(), e))
            if p.grasp >= len(payload.grasps):
                fatal("%s: parameter ~grasp: expected < %d (the grasps of %s), got %d"
                      % (rospy.get_name(), len(payload.grasps), payload.name, p.grasp))
        # the payload's solids this robot draws on delta/markers, posed in its gimbal frame
        self.solids = visual.solid_poses(payload, p.grasp) if payload is not None else []
        self.controller = robot_arm_controller(self.cfg, payload, p.grasp, robot=self.robot)
        self.queue = queue.Queue(QUEUE_SIZE)  # type: queue.Queue
        self.dropped = 0
        # a snapshot every second of ticks: a replay can start at any of them
        self.driver = ArmDriver(self.cfg, self.controller, rate=float(p.rate),
                                snapshot_every=max(1, int(round(float(p.rate)))))
        self.home = tuple(float(v) for v in self.cfg.delta.home_position)
        self._link_log = LinkErrorLog()
        self.poller = driver_poller(self.port, DELTA_ADDRESS, DeviceKind.DELTA, DELTA,
                                    self.driver.command, self.driver.check, float(p.rate),
                                    serial=self.cfg.delta_serial())
        # the tick's record is queued once the tick is done (its command written)
        self.runner = LinkRunner(self.poller, on_report=self._enqueue,
                                 name="%s-delta-link" % self.robot,
                                 realtime_priority=p.rt_priority)
        self._asked = self._waited = self._port_checked = self._stopped_seen = False
        self._logged, self._safety_seen = ("", ""), None  # type: object, object
        self.frames = M.Frames(self.robot)
        self.joint_names = ["%s/%s" % (self.robot, j) for j in T.JOINTS + PLATFORM_JOINTS]
        self.pub_joints = rospy.Publisher("joint_states", JointState, queue_size=10)
        self.pub_wrench = rospy.Publisher("delta/wrench", WrenchStamped, queue_size=10)
        self.pub_state = rospy.Publisher("delta/state", DeltaState, queue_size=10)
        self.pub_markers = rospy.Publisher("delta/markers", MarkerArray, queue_size=2)
        self.records = {relative: (rospy.Publisher(relative, kind, queue_size=size), kind)
                        for relative, kind, size in RECORDS}
        self.pub_diag = diagnostics_publisher()
        # the safety state, latched: a late subscriber (team_monitor) hears it at once
        self.pub_safety = rospy.Publisher("safety", SafetyState, queue_size=10, latch=True)
        self.tf = tf2_ros.TransformBroadcaster()
        self.static_tf = tf2_ros.StaticTransformBroadcaster()
        if p.publish_tf:  # the Delta's base sits on base_link (docs/conventions.md)
            mount = TransformStamped()
            mount.header.stamp, mount.header.frame_id = rospy.Time.now(), self.frames.base
            mount.child_frame_id, mount.transform.rotation.w = self.frames.delta, 1.0
            self.static_tf.sendTransform(mount)
        tree = yaml.safe_load(yaml.safe_dump(rospy.get_param("~")))
        cal_path = os.path.join(self.robot_dir, CALIBRATION_FILE) if self.robot_dir else ""
        if "calibration" not in tree and cal_path and os.path.lexists(cal_path):
            # the calibration the node converts with: a recording replays with it
            tree["calibration"] = yamlfile.read(cal_path)
        self._config = {"robot": self.robot, "port": self.port, "payload": p.payload,
                        "payload_data": payload_data, "grasp": p.grasp, "mode": self.mode,
                        "rate": self.rate, "config": tree}
        publish_config(self._config)  # (again once torque_refusal is settled: _handle)
        self._ros_inputs()

    def _ros_inputs(self) -> None:
        """The services and subscriptions: each hands the driver an input for the next tick."""
        d = self.driver
        rospy.Service("set_mode", SetMode, self._set_mode)
        rospy.Service("calibrate", Calibrate, self._calibrate)
        rospy.Service("stop", Stop, self._stop)
        rospy.Subscriber("estop", Bool, lambda m: d.estop(bool(m.data), "estop topic"),
                         queue_size=10)
        rospy.Subscriber("enable", Bool, lambda m: d.enable(bool(m.data)), queue_size=10)
        self.pub_team_stop = None
        if self.cfg.stop.team:  # team coupling: the team layer's stop, e-stop and heartbeat
            self.pub_team_stop = rospy.Publisher("/team/stop", TeamStop, queue_size=10)
            rospy.Subscriber("/team/stop", TeamStop, lambda m: m.robot != self.robot and
                             d.team_stop("%s stopped: %s" % (m.robot, m.reason)), queue_size=10)
            rospy.Subscriber("/team/estop", Bool, lambda m: m.data and d.team_stop(
                "team e-stop pressed"), queue_size=10)
            rospy.Subscriber("/team/heartbeat", Header, lambda m: d.heartbeat(), queue_size=10)
        # the base's wheel odometry (base_link, REP 105): with the wrist's, the payload's speed
        rospy.Subscriber("odom", Odometry, lambda m: d.base_twist(
            (m.twist.twist.linear.x, m.twist.twist.linear.y, m.twist.twist.angular.z)),
            queue_size=1)
        rospy.Subscriber("delta/set_point", PointStamped, self._set_point, queue_size=10)
        rospy.Subscriber("delta/trajectory", Path, self._trajectory, queue_size=2)
        self.gains = gains_server(DeltaGainsConfig, ARM_GAINS, self.controller.gains,
                                  d.retune, "control")

    def _enqueue(self, report) -> None:  # (the link thread: the record, the link's view of it)
        if self.driver.last is not None:
            try:
                self.queue.put_nowait((self.driver.last, report))
            except queue.Full:
                self.dropped += 1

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
        if req.action not in ("press", "release", "resume"):
            return StopResponse(False, "action: expected press, release or resume, got %r"
                                % (req.action,), self.driver.stop.stopped)
        r = self.driver.resume() if req.action == "resume" else self.driver.estop(
            req.action == "press", "the stop service")
        accepted, reason = r.wait(1.0)
        rospy.loginfo("%s: stop %s: %s%s", self.robot, req.action,
                      "accepted" if accepted else "refused: ", reason)
        return StopResponse(accepted, reason, self.driver.stop.stopped)

    def _calibrate(self, req) -> CalibrateResponse:
        accepted, reason = self.driver.calibrate(req.action).wait(1.0)
        if accepted or reason:
            rospy.loginfo("%s: calibration %s: %s%s", self.robot, req.action,
                          "accepted" if accepted else "refused: ", reason)
        return CalibrateResponse(accepted, reason, self.driver.calibration_prompt())

    def _frame_ok(self, frame: str, what: str) -> bool:
        if frame in ("", self.frames.delta):
            return True
        rospy.logwarn("%s: %s in frame %r ignored: expected %s", self.robot, what, frame,
                      self.frames.delta)
        return False

    def _set_point(self, msg: PointStamped) -> None:
        if self._frame_ok(msg.header.frame_id, "set point"):
            self.driver.set_point((msg.point.x, msg.point.y, msg.point.z))

    def _trajectory(self, msg: Path) -> None:
        if self._frame_ok(msg.header.frame_id, "trajectory"):
            t0 = msg.header.stamp
            self.driver.follow([((p.header.stamp - t0).to_sec(), (
                p.pose.position.x, p.pose.position.y, p.pose.position.z)) for p in msg.poses])

    def _publish(self, r: ArmTick, report, stamp: rospy.Time) -> None:
        """Every message of tick ``r``, each stamped with the tick's time (``stamp``)."""
        stop = self.driver.stop
        if stop.stopped and not self._stopped_seen and self.pub_team_stop is not None \
                and stop.source != "team":  # our own stop, not one propagated to us
            msg = TeamStop(robot=self.robot, source=stop.source or "", reason=stop.reason)
            msg.header.stamp = stamp
            self.pub_team_stop.publish(msg)
        self._stopped_seen = stop.stopped
        for kind, _, accepted, reason in r.inputs:
            if not accepted:
                rospy.logwarn("%s: %s refused: %s", self.robot, kind, reason)
        for mode, accepted, reason in r.requests:
            (rospy.loginfo if accepted else rospy.logwarn)(
                "%s: mode %s %s", self.robot, mode,
                "(tick %d)" % r.tick if accepted else "refused: " + reason)
        for relative, fields in arm_tick_records(r, report.command_sequence or 0,
                                                 report.attempts, report.error):
            pub, kind = self.records[relative]
            msg = kind(**fields)
            msg.header.stamp = stamp
            pub.publish(msg)
        goff = self.cfg.delta.gimbal_offset
        js = M.joint_state(r, self.joint_names, goff, stamp)
        if js is not None:
            self.pub_joints.publish(js)
        self.pub_wrench.publish(M.wrench(r, self.frames.delta, stamp))
        self.pub_state.publish(M.delta_state(r, stop.stopped, self.dropped, self.home,
                                             self.cfg.delta.workspace_radius, self.frames.delta,
                                             stamp))
        if js is not None and r.tick % 10 == 0:  # markers at 10 Hz
            self.pub_markers.publish(M.arm_markers(r, self.cfg, self.frames, self.home,
                                                   self.solids, bool(stop.stopped),
                                                   stop.source or "", stamp))
        if self.p.publish_tf and js is not None and r.tick % 5 == 0:  # TF at 20 Hz
            self.tf.sendTransform(M.gimbal_transforms(r, self.frames, goff, stamp))

    def _handle(self, item) -> None:
        """One queued tick: ask for ``~mode`` once the link has brought fresh telemetry (the
        request is resolved inside the next tick), then publish the tick."""
        r, report = item
        stamp = tick_stamp(r.time)  # the tick's ROS time, from its own clock (not this thread's)
        fresh = r.telemetry is not None and r.fresh
        if fresh and not self._port_checked:
            self._port_checked = True  # (the port is there now: a pty is an emulator's)
            if self.driver.torque_refusal and emulated_port(self.port):
                self.driver.torque_refusal = ""
                rospy.logwarn("%s: uncalibrated, on an emulator's port (%s): torque modes on "
                              "the nominal zeros", self.robot, os.path.realpath(self.port))
            # what the driver decided, in the record: a replay refuses the same requests
            publish_config(dict(self._config, torque_refusal=self.driver.torque_refusal))
        if fresh and not self._asked and self.mode != "brake":
            if not self.driver.waits_for_heartbeat(MODES[self.mode]):
                self._asked = True
                self.driver.request(MODES[self.mode])
            elif not self._waited:  # (float is refused until the team's heartbeat is heard)
                self._waited = True
                rospy.loginfo("%s: team coupling on: %s once /team/heartbeat is heard "
                              "(team_monitor)", self.robot, self.mode)
        if (r.mode, r.reason) != self._logged:  # every change of mode or reason, once
            self._logged = (r.mode, r.reason)
            log = rospy.logwarn if r.reason and r.mode in ("hold", "brake") else rospy.loginfo
            log("%s: %s%s", self.robot, r.mode, ": " + r.reason if r.reason else "")
        safety = (r.mode, r.reason, r.link_state, self.driver.stop.stopped, r.warning)
        if safety != self._safety_seen:  # the latched safety state, as it changes
            self._safety_seen = safety
            self.pub_safety.publish(M.safety_state(self.robot, safety_status(self.driver),
                                                   self.driver, stamp))
        self._publish(r, report, stamp)

    def _diagnostics(self, _event) -> None:
        self._link_log(self.poller)
        c, r, state = self.controller, self.driver.last, self.poller.state.value
        msg = "mode %s, link %s" % (c.mode.value, state) + (": " + c.reason if c.reason else "")
        if state != "ok" and self.poller.last_error:
            msg += " (link: %s)" % self.poller.last_error
        level = link_level(self.poller)
        if c.mode.value in ("brake", "hold") and c.reason not in ("", "requested"):
            level = max(level, DiagnosticStatus.WARN)  # braked or held by a fault, not asked
        safety = M.safety_state(self.robot, safety_status(self.driver), self.driver,
                                rospy.Time.now())
        self.pub_safety.publish(safety)
        publish_diagnostics(self.pub_diag, [diagnostic(
            robot_status(self.robot, "delta"), level, msg,
            dict(link_values(self.port, self.poller, self.runner, self.dropped, self.gc),
                 mode=c.mode.value, reason=c.reason, last_tick=r.tick if r is not None else None),
            hardware_id=self.port), DiagnosticStatus(
                level=safety.level, name=robot_status(self.robot, "safety"),
                message=safety.message, hardware_id=self.port, values=safety.values)])

    def run(self) -> None:
        rospy.loginfo("%s: Delta on %s at %.0f Hz, asking for %s", self.robot, self.port,
                      float(self.rate), self.mode)
        cal, serial = self.cfg.calibration, self.cfg.delta_serial()
        if not os.path.exists(self.port):
            rospy.logwarn("%s: %s is not there (yet): waiting for it", self.robot, self.port)
        where = os.path.join(self.robot_dir or "<robot_dir>", CALIBRATION_FILE)
        if cal is None and self.p.allow_uncalibrated:
            rospy.logwarn("%s: uncalibrated: torque modes on the nominal encoder zeros and "
                          "spring constants (~allow_uncalibrated, for bench testing; omnid "
                          "calibrate robot writes %s)", self.robot, where)
        elif cal is None:  # a real arm on nominal zeros would float a payload on wrong forces
            self.driver.torque_refusal = (
                "%s has no calibration (%s: omnid calibrate robot writes it; "
                "allow_uncalibrated:=true for bench testing)" % (self.robot, where))
            rospy.logwarn("%s: uncalibrated: every torque mode is refused unless %s is an "
                          "emulator's (%s)", self.robot, self.port, self.driver.torque_refusal)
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


def main() -> None:
    rospy.init_node("delta_node")
    sys.setswitchinterval(SWITCH_INTERVAL)
    refuse_unknown_params(names(DeltaParams) + LINK_PARAMS)
    try:  # read once, checked: a bad value is one fatal line naming it
        params = read_params(DeltaParams, lambda n, d: rospy.get_param("~" + n, d),
                             rospy.get_name())
    except ParamError as e:
        fatal(str(e))
    DeltaNode(params).run()
