"""delta_node: owns one robot's Delta link and runs its arm controller inside the link's tick.

The link thread (omnid.link.poller.LinkRunner) polls the Delta at ``~rate`` Hz; each reply goes
through omnid.driver.arm.ArmDriver (telemetry -> ArmController -> DeltaCommand) and the command is
written at once; each tick's record then goes onto a bounded queue a publisher thread drains (a
full queue drops it and counts it: ``dropped_records``).  On shutdown the arm brakes before the
port closes.

Publishes joint_states, delta/wrench, delta/state, delta/markers, TF, the recording's records
(delta/raw, delta/command, ...), the latched safety and, with team coupling, its own stop on
/team/stop (omnid.nodes.delta_publishers; the messages are omnid.nodes.delta_messages's, the
records' fields omnid.bag.fields's), and /diagnostics (``<robot>/delta``, ``<robot>/safety``:
omnid.nodes.delta_diagnostics).  Subscribes to odom, estop, enable, delta/set_point,
delta/trajectory and, with team coupling, /team/stop, /team/estop, /team/heartbeat; serves
set_mode, stop, calibrate and ``~gains`` (omnid.nodes.delta_services).  docs/nodes.md's
"delta_node" has each of them.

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

import rospy

from omnid.config import default_config_dir
from omnid.control.arm_controller import Mode
from omnid.driver.arm import ArmDriver, robot_arm_controller
from omnid.driver.status import safety_status
from omnid.link.messages import DELTA_ADDRESS, DeviceKind
from omnid.link.poller import DELTA, LinkRunner
from omnid.link.serial_link import emulated_port
from omnid.model import visual
from omnid.nodes import delta_messages as M
from omnid.nodes.common import (
    LINK_PARAMS,
    GcWatch,
    LinkErrorLog,
    diagnostics_publisher,
    driver_poller,
    fatal,
    link_level,
    link_values,
    publish_config,
    publish_diagnostics,
    robot_config,
    robot_dir,
    start_driver,
    start_node,
    stop_driver,
    tick_stamp,
)
from omnid.nodes.delta_diagnostics import delta_diagnostics
from omnid.nodes.delta_notes import mode_note, startup_notes
from omnid.nodes.delta_params import DeltaParams
from omnid.nodes.delta_publishers import DeltaPublishers, safety_msg, say, status_msg
from omnid.nodes.delta_services import DeltaInputs
from omnid.nodes.delta_startup import config_record, read_payload
from omnid.nodes.params import ParamError

QUEUE_SIZE = 200  # 2 s of ticks


class DeltaNode:
    def __init__(self, p: DeltaParams) -> None:
        self.p, self.robot, self.port, self.mode, self.rate = p, p.robot, p.port, p.mode, p.rate
        self.robot_dir = robot_dir(p.robot_dir)
        self.cfg = robot_config(calibration_dir=self.robot_dir)
        self.gc = GcWatch()
        try:
            payload, payload_data = read_payload(p, default_config_dir())
        except ParamError as e:
            fatal("%s: %s" % (rospy.get_name(), e))
        # the payload's solids this robot draws on delta/markers, posed in its gimbal frame
        solids = visual.solid_poses(payload, p.grasp) if payload is not None else []
        self.controller = robot_arm_controller(self.cfg, payload, p.grasp, robot=self.robot)
        self.queue = queue.Queue(QUEUE_SIZE)  # type: queue.Queue
        self.dropped = 0
        # a snapshot every second of ticks: a replay can start at any of them
        self.driver = ArmDriver(self.cfg, self.controller, rate=float(p.rate),
                                snapshot_every=max(1, int(round(float(p.rate)))))
        self._link_log = LinkErrorLog()
        self.poller = driver_poller(self.port, DELTA_ADDRESS, DeviceKind.DELTA, DELTA,
                                    self.driver.command, self.driver.check, float(p.rate),
                                    serial=self.cfg.delta_serial())
        # the tick's record is queued once the tick is done (its command written)
        self.runner = LinkRunner(self.poller, on_report=self._enqueue,
                                 name="%s-delta-link" % self.robot,
                                 realtime_priority=p.rt_priority)
        self._asked = self._waited = self._port_checked = False
        self._logged, self._safety_seen = ("", ""), None  # type: object, object
        frames = M.Frames(self.robot)
        self.out = DeltaPublishers(self.robot, self.cfg, frames, solids, p.publish_tf,
                                   self.cfg.stop.team)
        self.pub_diag = diagnostics_publisher()
        # the tree as launched: read before the ~gains server writes its own under it
        self._config = config_record(p, payload_data, rospy.get_param("~"), self.robot_dir)
        publish_config(self._config)  # (again once torque_refusal is settled: _handle)
        self.inputs = DeltaInputs(self.driver, self.robot, frames)
        self.gains = self.inputs.serve(self.cfg.stop.team)  # (kept: the ~gains server)

    def _enqueue(self, report) -> None:  # (the link thread: the record, the link's view of it)
        if self.driver.last is not None:
            try:
                self.queue.put_nowait((self.driver.last, report))
            except queue.Full:
                self.dropped += 1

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
            if not self.driver.waits_for_heartbeat(Mode(self.mode)):
                self._asked = True
                self.driver.request(Mode(self.mode))
            elif not self._waited:  # (float is refused until the team's heartbeat is heard)
                self._waited = True
                rospy.loginfo("%s: team coupling on: %s once /team/heartbeat is heard "
                              "(team_monitor)", self.robot, self.mode)
        if (r.mode, r.reason) != self._logged:  # every change of mode or reason, once
            self._logged = (r.mode, r.reason)
            say([mode_note(self.robot, r.mode, r.reason)])
        safety = (r.mode, r.reason, r.link_state, self.driver.stop.stopped, r.warning)
        if safety != self._safety_seen:  # the latched safety state, as it changes
            self._safety_seen = safety
            self.out.safety.publish(safety_msg(M.safety_state(
                self.robot, safety_status(self.driver), self.driver, stamp)))
        self.out.tick(r, report, stamp, self.driver.stop, self.dropped)

    def _diagnostics(self, _event) -> None:
        """1 Hz: the link's new errors on the console, the safety state, /diagnostics."""
        poller, last = self.poller, self.driver.last
        self._link_log(poller)
        safety = M.safety_state(self.robot, safety_status(self.driver), self.driver,
                                rospy.Time.now())
        self.out.safety.publish(safety_msg(safety))
        statuses = delta_diagnostics(
            self.robot, self.port, self.controller, last.tick if last is not None else None,
            poller.state.value, poller.last_error, link_level(poller),
            link_values(self.port, poller, self.runner, self.dropped, self.gc), safety)
        publish_diagnostics(self.pub_diag, [status_msg(s) for s in statuses])

    def run(self) -> None:
        refusal, notes = startup_notes(self.p, self.robot_dir, self.cfg.calibration is not None,
                                       self.cfg.delta_serial(), os.path.exists(self.port))
        if refusal:
            self.driver.torque_refusal = refusal
        say(notes)
        # on shutdown: brake (the springs keep the load), then stop the link
        start_driver(self.runner, self.queue, self._handle, "%s-delta-pub" % self.robot,
                     self._diagnostics,
                     lambda: stop_driver(self.driver, self.runner, self.rate), self.gc)


def main() -> None:
    DeltaNode(start_node("delta_node", DeltaParams, LINK_PARAMS)).run()
