"""sim_node: the team simulator in real time, its firmware emulators on pty pairs.

Builds the team of a scenario (``~scenario``: its payload file, plant-error profile; ``~robots``,
default one per grasp) with omnid.sim.batch.build_team, and serves every robot's Delta and base
firmware on ``~link_dir``/<robot>/delta and .../base (stable symlinks to /dev/pts/N, so
omnid.launch's ``sim:=true`` names them the way it names /dev/ttyUSB0; a driver that starts first
waits for its port).  The controllers run in the drivers, never here.

Publishes ground truth: ``/payload/truth`` (geometry_msgs/PoseStamped, ``world``, 50 Hz, stamped
with the simulated instant of the pose: the node's start time plus the simulated time),
``/sim/robots`` (geometry_msgs/PoseArray, world, stamped as the payload's: each robot's true
base_link pose, in the robots' order), ``/sim/support`` (std_msgs/Float64MultiArray: each
robot's vertical force on the payload, N), ``/human/applied`` (geometry_msgs/WrenchStamped, what
the humans apply, world), and the TF ``world -> <robot>/odom`` (each robot's odom where it
started, latched static); the messages are omnid.nodes.sim_node_messages's.  Takes
``/human/wrench`` (geometry_msgs/WrenchStamped, world, at the payload's COM, held for
``~human_hold`` s after each message), and ``~push_at`` (s of sim time, < 0: none): the
scenario's scripted human move (its ``move`` segments) starting then.
Services: ``~fault`` (omnid/SimFault: stop or start one robot's device, or garble its replies).
Diagnostics: ``sim/realtime`` once a second (omnid.nodes.sim_node_status: the loop's lag, slips,
real-time factor, and every emulated firmware's watchdog trip: which device, how long after its
last command).

:ROS Parameters:
    ``~scenario`` ('pvc_float'): the scenario: its payload file and plant-error profile, and its scripted human move
    ``~robots`` (None): how many robots, 1..N for the N grasps of the scenario's payload; None: N
    ``~link_dir`` ('/tmp/omnid'): where the emulators' links go: <link_dir>/<robot>/delta, .../base
    ``~push_at`` (-1.0): s of sim time: the scenario's scripted human move starts then; < 0: none
    ``~human_hold`` (0.5): s each /human/wrench message is held for
    ``~rt_priority`` (0): the simulator loop's SCHED_FIFO priority (0: none)
    A bad value, a scenario without a payload, or more robots than its grasps
    (omnid.nodes.sim_node_params.sim_team) is one fatal line naming it.
"""
import os
from typing import Any, Dict, Optional

import rospy
import tf2_ros
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseArray, PoseStamped, WrenchStamped
from std_msgs.msg import Float64MultiArray

from omnid.bag.topics import robot_names
from omnid.driver.gc_watch import GcWatch
from omnid.driver.status import SIM_STATUS
from omnid.nodes import sim_node_messages as M
from omnid.nodes.common import (
    diagnostic,
    diagnostics_publisher,
    odom_frames,
    or_fatal,
    publish_diagnostics,
    start_node,
)
from omnid.nodes.sim_node_params import SimParams, sim_team
from omnid.nodes.sim_node_status import RealtimeStatus
from omnid.scenarios.common import setup_team
from omnid.sim.humans import LET_GO, PathTracker
from omnid.sim.realtime import RealTimeTeam
from omnid.srv import SimFault, SimFaultResponse


class SimNode:
    def __init__(self, p: SimParams, spec: dict, robots: int) -> None:
        self.spec, self.link_dir = spec, p.link_dir
        self.push_at, self.human_hold = float(p.push_at), float(p.human_hold)
        sim = setup_team(self.spec, None, robots)
        self.names = robot_names(robots)
        self.team = RealTimeTeam(sim, self.link_dir, self.names,
                                 realtime_priority=p.rt_priority)
        self.pushed = False
        self.release_t = None  # type: Optional[float]
        self.status = RealtimeStatus(self.names)
        self.pub_truth = rospy.Publisher("/payload/truth", PoseStamped, queue_size=10)
        self.pub_bases = rospy.Publisher("/sim/robots", PoseArray, queue_size=10)
        self.pub_support = rospy.Publisher("/sim/support", Float64MultiArray, queue_size=10)
        self.pub_human = rospy.Publisher("/human/applied", WrenchStamped, queue_size=10)
        self.static_tf = tf2_ros.StaticTransformBroadcaster()
        self.pub_diag = diagnostics_publisher()
        rospy.Subscriber("/human/wrench", WrenchStamped, self._human, queue_size=1)
        rospy.Service("~fault", SimFault, self._fault)

    def _human(self, msg: WrenchStamped) -> None:
        f, tq = msg.wrench.force, msg.wrench.torque
        try:
            with self.team.lock:
                self.team.human.set((f.x, f.y, f.z), (tq.x, tq.y, tq.z),
                                    self.team.t + self.human_hold)
        except ValueError as e:
            rospy.logwarn("ignoring /human/wrench: %s", e)

    def _fault(self, req) -> SimFaultResponse:
        if req.robot not in self.names:
            return SimFaultResponse(False, "unknown robot %r; known: %s" % (
                req.robot, ", ".join(self.names)))
        i = self.names.index(req.robot)
        try:
            if req.action == "stop":
                self.team.stop_device(i, req.device)
            elif req.action == "start":
                self.team.start_device(i, req.device)
            elif req.action == "garble":
                self.team.garble(i, req.device, max(1, req.count))
            else:
                return SimFaultResponse(False, "unknown action %r: stop, start or garble"
                                        % req.action)
        except ValueError as e:
            return SimFaultResponse(False, str(e))
        rospy.logwarn("fault injected: %s %s of %s", req.action, req.device, req.robot)
        return SimFaultResponse(True, "")

    def _start_push(self) -> None:
        mv = self.spec.get("move")
        if not mv:
            return
        seg = (mv.get("segments") or [mv])[0]
        get = lambda k, d=None: seg.get(k, mv.get(k, d))  # noqa: E731
        with self.team.lock:
            t0 = self.team.physics.t + 0.01
            self.release_t = t0 + get("duration") + mv.get("settle", 1.0)
            self.team.physics.humans.append(PathTracker(
                t0, get("duration"), get("displacement", (0.0, 0.0, 0.0)),
                get("handle", (0.0, 0.0, 0.0)), get("kp", 150.0), get("kd", 40.0),
                get("max_force", 40.0), release=self.release_t,
                kr=get("kr", 0.0), dr=get("dr", 0.0), ff_mass=get("ff_mass", 0.0)))
        rospy.loginfo("the scripted human starts moving the payload (%s)",
                      get("displacement", (0, 0, 0)))

    def _publish(self, _event) -> None:
        truth = self.team.truth()  # type: Dict[str, Any]
        # the truth stamped with the simulated time of the pose (start + sim t)
        p = M.payload_truth(truth["p"], truth["R"], self.t0 + rospy.Duration.from_sec(
            truth["t"] - self.sim_t0))
        self.pub_truth.publish(p)
        self.pub_bases.publish(M.base_poses(truth["bases"], p.header))
        self.pub_support.publish(M.support(truth["support"]))
        self.pub_human.publish(M.human_applied(truth["human_force"], rospy.Time.now()))
        if self.push_at >= 0 and not self.pushed and truth["t"] >= self.push_at:
            self.pushed = True
            self._start_push()
        elif self.release_t is not None and truth["t"] >= self.release_t:
            self.release_t = None  # once; omnid demo waits for this line
            rospy.loginfo("%s %.2f s of sim time", LET_GO, truth["t"])

    def _diagnostics(self, _event) -> None:
        """sim/realtime on /diagnostics, once a second: whether the emulated hardware kept the
        wall clock (WARN for a second in which it slipped or lagged past LAG_WARN, or a
        watchdog tripped)."""
        warn, msg, values = self.status(self.team.timing(), self.team.trips, self.team.realtime,
                                        self.team.t)
        publish_diagnostics(self.pub_diag, [diagnostic(
            SIM_STATUS, DiagnosticStatus.WARN if warn else DiagnosticStatus.OK, msg, values)])

    def run(self) -> None:
        self.t0, self.sim_t0 = rospy.Time.now(), self.team.t
        GcWatch().settle()  # the emulators' loop must not stop for a full collection either
        self.team.start()
        truth = self.team.truth()  # type: Dict[str, Any]
        self.static_tf.sendTransform(odom_frames(list(zip(self.names, truth["bases"]))))
        rospy.Timer(rospy.Duration(0.02), self._publish)
        rospy.Timer(rospy.Duration(1.0), self._diagnostics)
        rospy.on_shutdown(self.team.stop)
        rospy.loginfo("simulating %d Omnids under %s; links in %s; the loop at %s",
                      len(self.names), self.spec.get("payload"),
                      os.path.abspath(self.link_dir), self.team.realtime)
        rospy.spin()


def main() -> None:
    p = start_node("sim_node", SimParams, robot_tree=False)
    spec, robots = or_fatal(sim_team, p, rospy.get_name())
    SimNode(p, spec, robots).run()
