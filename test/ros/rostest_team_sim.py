#!/usr/bin/env python3
"""rostest: the simulated team comes up, floats the payload, answers set_mode, survives a Delta
emulator being stopped and restarted and a garbled link, follows a human push on /human/wrench,
takes live gains through dynamic_reconfigure (recorded for replay) and records its controller
snapshots.  Waits are bounded; rates come from the controllers' own
tick times in delta/state, not from delivery times."""
import collections
import json
import math
import os
import threading
import time
import unittest

import rospy
import rostest
import tf2_ros
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from dynamic_reconfigure.client import Client
from geometry_msgs.msg import PointStamped, PoseArray, PoseStamped, WrenchStamped
from nav_msgs.msg import Path
from std_msgs.msg import Bool

from omnid.config import default_config_dir, load_payload
from omnid.msg import ArmInputRecord, ControllerSnapshot, DeltaState, GainsRecord, TeamState
from omnid.srv import Calibrate, SetMode, SimFault, Stop

ROBOTS = ("omnid1", "omnid2", "omnid3")


class Watch:
    """Everything the checks read, filled by subscriber callbacks."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.states = {r: collections.deque(maxlen=2000) for r in ROBOTS}
        self.truth = collections.deque(maxlen=2000)
        self.truth_q = collections.deque(maxlen=2000)
        self.truth_sim = collections.deque(maxlen=2000)  # (simulated instant s, position)
        self.diag = {}
        for r in ROBOTS:
            rospy.Subscriber("/%s/delta/state" % r, DeltaState, self._state, r, queue_size=100)
        rospy.Subscriber("/payload/truth", PoseStamped, self._truth, queue_size=100)
        rospy.Subscriber("/diagnostics", DiagnosticArray, self._diag, queue_size=100)

    def _state(self, msg, robot):
        with self.lock:
            self.states[robot].append(msg)

    def _truth(self, msg):
        p, o = msg.pose.position, msg.pose.orientation
        with self.lock:
            self.truth.append((time.monotonic(), (p.x, p.y, p.z)))
            self.truth_sim.append((msg.header.stamp.to_sec(), (p.x, p.y, p.z)))
            self.truth_q.append((o.x, o.y, o.z, o.w))

    def _diag(self, msg):
        with self.lock:
            for s in msg.status:
                self.diag[s.name] = s

    def last(self, robot):
        with self.lock:
            return self.states[robot][-1] if self.states[robot] else None

    def still(self, robot, seconds=0.5, within=0.002):
        """The robot's wrist moved less than ``within`` m over its last ``seconds`` of states
        (a pushed floating payload coasts until friction stops it)."""
        with self.lock:
            states = list(self.states[robot])
        if not states:
            return False
        t_end = states[-1].tick_time
        recent = [s.wrist for s in states if t_end - s.tick_time <= seconds]
        return (states[0].tick_time <= t_end - seconds and len(recent) > 2
                and max(math.dist(w, recent[-1]) for w in recent) < within)

    def collect(self, topic, msg_type, until, timeout):
        """The messages on ``topic`` until ``until(messages)`` holds (bounded by ``timeout``)."""
        got = []
        sub = rospy.Subscriber(topic, msg_type, got.append, queue_size=100)
        try:
            self.wait("messages on %s" % topic, lambda: until(got), timeout)
        finally:
            sub.unregister()
        return got

    def diag_values(self, name):
        with self.lock:
            s = self.diag.get(name)
            return None if s is None else {kv.key: kv.value for kv in s.values}

    def wait(self, what, predicate, timeout):
        deadline = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > deadline:
                raise AssertionError("not within %.0f s: %s" % (timeout, what))
            rospy.rostime.wallsleep(0.05)  # polling callbacks' results; bounded by the deadline


class TeamSimTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.w = Watch()
        cls.tf = tf2_ros.Buffer()
        cls.tf_listener = tf2_ros.TransformListener(cls.tf)

        def floating():
            return all((cls.w.last(r) is not None and cls.w.last(r).mode == "float"
                        and cls.w.last(r).compliant) for r in ROBOTS)
        cls.floating = staticmethod(floating)
        cls.w.wait("every robot floats", floating, 90.0)

    def setUp(self):
        # every step starts from the team floating (a step before it may have held or braked
        # one and resumed it): the steps do not depend on their order
        self.w.wait("every robot floats before %s" % self._testMethodName, self.floating, 30.0)

    def test_1_loops_run_at_100_hz_by_their_own_clocks(self):
        rospy.rostime.wallsleep(8.5)  # collect 8.5 s of ticks (a measurement window, not a sync)
        for r in ROBOTS:
            with self.w.lock:
                ticks = [(m.tick, m.tick_time) for m in self.w.states[r]][-800:]
            periods = sorted((t1 - t0) / (k1 - k0) for (k0, t0), (k1, t1) in zip(ticks, ticks[1:])
                             if k1 > k0)
            self.assertGreater(len(periods), 700, r)
            rate = (ticks[-1][0] - ticks[0][0]) / (ticks[-1][1] - ticks[0][1])
            p99 = periods[int(0.99 * (len(periods) - 1))]
            self.assertAlmostEqual(rate, 100.0, delta=5.0, msg="%s: %.1f Hz" % (r, rate))
            self.assertLess(p99, 0.015, "%s: p99 period %.1f ms" % (r, 1e3 * p99))

    def test_2_the_tf_tree_is_complete_under_world(self):
        import xml.etree.ElementTree as ET
        for r in ROBOTS:
            # every link of the robot's description (robot_state_publisher draws it from
            # delta_node's joint_states) has a transform from world
            urdf = ET.fromstring(rospy.get_param("/%s/robot_description" % r))
            links = [l.get("name") for l in urdf.findall("link")]
            self.assertEqual(len(links), 18)
            for link in links:
                self.tf.lookup_transform("world", link, rospy.Time(0), rospy.Duration(5.0))
            for leaf in ("base_link", "delta_base", "platform", "gimbal"):
                t = self.tf.lookup_transform("world", "%s/%s" % (r, leaf), rospy.Time(0),
                                             rospy.Duration(5.0))
                self.assertTrue(all(map(math.isfinite, (t.transform.translation.x,
                                                        t.transform.translation.y,
                                                        t.transform.translation.z))))
        # the gimbal centres sit at the payload's grasps: as far apart as in the payload file
        g = [self.tf.lookup_transform("world", "%s/gimbal" % r, rospy.Time(0),
                                      rospy.Duration(5.0)).transform.translation for r in ROBOTS]
        grasps = load_payload(default_config_dir() + "/payloads/pvc_pipes.yaml").grasps
        for i, j in ((0, 1), (1, 2), (0, 2)):
            want = math.dist(grasps[i].position, grasps[j].position)
            got = math.dist((g[i].x, g[i].y, g[i].z), (g[j].x, g[j].y, g[j].z))
            self.assertAlmostEqual(got, want, delta=0.005)

    def test_2b_the_team_monitor_estimates_the_payload_pose(self):
        got = {}

        def state(msg):
            got["state"] = msg

        def pose(msg):
            got["pose"] = msg
        subs = [rospy.Subscriber("/team/state", TeamState, state),
                rospy.Subscriber("/team/payload_pose", PoseStamped, pose)]
        try:
            self.w.wait("the team monitor's view", lambda: "state" in got and "pose" in got
                        and got["state"].robots == 3, 15.0)
        finally:
            for sub in subs:
                sub.unregister()
        st = got["state"]
        self.assertEqual((st.rank, st.n_p, st.force_rank), (6, 6, 6))
        self.assertGreater(st.collinearity, 0.1)
        self.assertLess(st.pose_residual, 0.005)
        # each wrist's spring stiffness, its proximal angles from TF by inverse kinematics: about
        # the 2021 N/m of the home pose
        self.assertEqual(len(st.wrist_stiffness), 3)
        self.assertTrue(all(1900.0 < k < 2200.0 for k in st.wrist_stiffness), st.wrist_stiffness)
        # the PVC layout's passive rotational stiffness (3173 Nm/rad) over its 2000 bound is
        # advice, not a standing warning: the team status is OK while every robot floats
        self.assertTrue(any("rotational" in a for a in st.advice), st.advice)
        self.assertEqual(list(st.warnings), [])
        self.w.wait("the team status OK while every robot floats", lambda:
                    self.w.diag.get("team") is not None
                    and self.w.diag["team"].level == DiagnosticStatus.OK, 5.0)
        # the fitted frame's origin is the payload file's origin; the truth reports the COM of the
        # payload with the arms' moving masses on it, some centimetres from that origin
        with self.w.lock:
            truth = self.w.truth[-1][1]
        p = got["pose"].pose.position
        self.assertLess(math.dist((p.x, p.y, p.z), truth), 0.1)
        # and its orientation is the truth's: the wrists fix it, within half a degree
        with self.w.lock:
            q_truth = self.w.truth_q[-1]
        o = got["pose"].pose.orientation
        dot = abs(sum(a * b for a, b in zip((o.x, o.y, o.z, o.w), q_truth)))
        self.assertLess(math.degrees(2 * math.acos(min(1.0, dot))), 0.5)

    def test_2c_the_delta_nodes_record_a_controller_snapshot_every_second(self):
        snaps = self.w.collect("/omnid3/delta/snapshot", ControllerSnapshot,
                               lambda got: len(got) >= 2, 5.0)
        # 1 s of ticks at 100 Hz; taken on a fresh tick, so a stale one at the hundredth
        # (the simulator late on a loaded machine) puts it on the next fresh one
        self.assertTrue(100 <= snaps[1].tick - snaps[0].tick <= 105,
                        snaps[1].tick - snaps[0].tick)
        state = json.loads(snaps[1].state_json)
        self.assertEqual((snaps[1].controller, state["controller"], state["mode"]),
                         ("arm", "arm", "float"))
        self.assertAlmostEqual(state["gains"]["boundary_stiffness"], 1000.0)

    def test_2e_statuses_fall_in_one_group_and_the_safety_state_is_typed_and_latched(self):
        """Issue 19: every status on /diagnostics in exactly one of config/diagnostics.yaml's
        groups; <robot>/safety a latched omnid/SafetyState (a late subscriber hears it at once);
        each tick's messages stamped with the tick's time, not the publisher thread's."""
        import yaml

        from omnid.msg import SafetyState
        from omnid.tools.diagnostics_config import group_of, status_names
        with open(os.path.join(default_config_dir(), "diagnostics.yaml")) as f:
            tree = yaml.safe_load(f)
        want = set(status_names(ROBOTS))
        self.w.wait("every status on /diagnostics", lambda: want <= set(self.w.diag), 5.0)
        with self.w.lock:
            seen = sorted(self.w.diag)
        for name in seen:
            self.assertEqual(len(group_of(tree, name)), 1, "%s: %s" % (name, group_of(tree, name)))
        for r in ROBOTS:
            # latched: a message at once, without waiting for a change (a floating team's state
            # does not change); then the state of a robot that floats.  On a loaded machine a
            # late simulator tick may make the link stale for a moment (its own state, latched
            # too), so the state that counts is the last within a bound, not the first.
            def floats(m, r=r):
                return (m.robot, m.mode, m.collaborative, m.stopped, m.link) == (
                    r, "float", True, False, "ok")
            got = self.w.collect("/%s/safety" % r, SafetyState, lambda got: len(got) >= 1, 2.0)
            if not floats(got[-1]):
                got = self.w.collect("/%s/safety" % r, SafetyState,
                                     lambda got, f=floats: bool(got) and f(got[-1]), 5.0)
            m = got[-1]
            self.assertEqual(m.level, SafetyState.OK, m.message)
        # the stamp minus the tick's own (monotonic) time: the clocks' offset, the same for every
        # tick when stamped at the tick; publish-time stamps would spread by the queue's delay
        with self.w.lock:
            msgs = list(self.w.states["omnid1"])[-300:]
        offsets = sorted(m.header.stamp.to_sec() - m.tick_time for m in msgs)
        self.assertGreater(len(offsets), 200)
        self.assertLess(offsets[-1] - offsets[0], 0.002, "stamps spread %.2f ms around their ticks"
                        % (1e3 * (offsets[-1] - offsets[0])))

    def test_2d_the_simulator_publishes_the_bases_true_poses(self):
        truth = self.w.collect("/sim/robots", PoseArray, lambda got: len(got) >= 1, 5.0)[0]
        self.assertEqual(len(truth.poses), 3)
        for r, pose in zip(ROBOTS, truth.poses):
            # the odometry under world -> odom agrees with the truth up to the wheels' slip
            t = self.tf.lookup_transform("world", "%s/base_link" % r, rospy.Time(0),
                                         rospy.Duration(5.0)).transform.translation
            self.assertLess(math.dist((t.x, t.y), (pose.position.x, pose.position.y)), 0.02, r)

    def test_3_float_holds_the_payload_still(self):
        start = time.monotonic()
        rospy.rostime.wallsleep(5.0)  # the 5 s observation window of the claim
        with self.w.lock:
            window = [p for t, p in self.w.truth if t >= start]
        self.assertGreater(len(window), 200)
        drift = max(math.dist(p, window[0]) for p in window)
        self.assertLess(drift, 0.005, "drift %.2f mm" % (1e3 * drift))

    def test_4_set_mode_refuses_with_reasons(self):
        set_mode = rospy.ServiceProxy("/omnid1/set_mode", SetMode)
        set_mode.wait_for_service(10.0)
        r = set_mode("fly")
        self.assertFalse(r.accepted or r.started)  # refused outright: no start-up ran
        self.assertIn("unknown mode", r.reason)
        self.assertEqual(r.mode, "float")
        r = set_mode("motion")
        self.assertFalse(r.accepted)
        self.assertIn("carries", r.reason)  # a third of the payload on the wrist
        self.assertEqual(r.mode, "float")
        calibrate = rospy.ServiceProxy("/omnid1/calibrate", Calibrate)
        calibrate.wait_for_service(10.0)
        r = calibrate("start")  # the robot calibration routine: never with a payload afloat
        self.assertFalse(r.accepted)
        self.assertEqual(r.reason, "calibration starts from brake or hold (nothing on the "
                                   "wrist), not float")
        r = calibrate("next")
        self.assertEqual((r.accepted, r.reason), (False, "no calibration routine is running"))
        before = self.w.last("omnid1").tick
        r = set_mode("float")  # already floating: float's start-up again, from hold
        self.assertTrue(r.accepted and r.started, r.reason)
        # answered once the start-up decided (issue 19), not when the request was taken: the
        # start-up's hold ticks came before the answer, and the mode runs by then
        with self.w.lock:
            during = [m for m in self.w.states["omnid1"] if m.tick > before]
        self.assertTrue(any(m.command_mode == "hold" for m in during))
        self.assertGreater(during[-1].tick - before, 50)  # (the still window: half a second)
        self.w.wait("omnid1 floats (its next ticks)", lambda: self.w.last("omnid1").compliant,
                    1.0)

    def test_5_a_stopped_delta_brakes_reports_and_resumes_on_command(self):
        fault = rospy.ServiceProxy("/sim_node/fault", SimFault)
        fault.wait_for_service(10.0)
        self.assertTrue(fault("omnid2", "delta", "stop", 0).ok)
        self.w.wait("omnid2's link is lost", lambda: self.w.last("omnid2").link_state == "lost",
                    5.0)
        self.w.wait("omnid2's controller brakes",
                    lambda: self.w.last("omnid2").mode == "brake", 5.0)
        self.w.wait("/diagnostics reports omnid2's Delta link as an error",
                    lambda: self.w.diag.get("omnid2/delta") is not None
                    and self.w.diag["omnid2/delta"].level == DiagnosticStatus.ERROR, 5.0)
        for r in ("omnid1", "omnid3"):  # the others are unaffected
            last = self.w.last(r)
            self.assertEqual((last.mode, last.compliant), ("float", True),
                             "%s: %s %s (%s)" % (r, last.mode, last.command_mode, last.reason))
        self.assertTrue(fault("omnid2", "delta", "start", 0).ok)
        self.w.wait("omnid2's link is back", lambda: self.w.last("omnid2").link_state == "ok",
                    5.0)
        self.assertEqual(self.w.last("omnid2").mode, "brake")  # resumes only on command
        # and says so: not collaborative, braked, how to resume; the team not collaborative
        self.w.wait("omnid2's safety status: not collaborative, braked", lambda:
                    self.w.diag["omnid2/safety"].message.startswith("not collaborative: brake")
                    and self.w.diag["omnid2/safety"].message.endswith(
                        "ask for a mode to resume (set_mode)"), 5.0)
        self.w.wait("the team status: not collaborative, naming omnid2", lambda:
                    self.w.diag["team"].message.startswith("not collaborative: omnid2 brake"),
                    5.0)
        # the device status too: the link back up, the arm braked by the loss, a WARN with why
        self.w.wait("omnid2/delta: WARN, braked", lambda:
                    self.w.diag["omnid2/delta"].level == DiagnosticStatus.WARN
                    and self.w.diag["omnid2/delta"].message.startswith("mode brake, link ok: "),
                    5.0)
        r = rospy.ServiceProxy("/omnid2/set_mode", SetMode)("float")
        self.assertTrue(r.accepted, r.reason)
        self.w.wait("omnid2 floats again", lambda: self.w.last("omnid2").compliant, 15.0)
        with self.w.lock:  # the simulated team's links run without SCHED_FIFO (team_sim.launch:
            # on one PC six FIFO link threads preempted the simulator), and diagnostics say so
            sched = {kv.key: kv.value for kv in self.w.diag["omnid2/delta"].values}["scheduling"]
        self.assertEqual(sched, "off")


    def test_5b_a_base_back_from_a_watchdog_trip_is_cleared_and_recenters_again(self):
        self._base_watchdog_trip()

    def test_5c_an_estop_holds_one_robot_until_resumed_and_the_others_float_on(self):
        self._estop_and_resume()

    def _base_watchdog_trip(self):
        """omnid2's base link cut and restored: its firmware's watchdog trip is counted, the
        link comes back and the driver clears the latch."""
        fault = rospy.ServiceProxy("/sim_node/fault", SimFault)
        fault.wait_for_service(10.0)
        self.w.wait("omnid2's base diagnostics", lambda: self.w.diag_values("omnid2/base"), 5.0)
        before = int(self.w.diag_values("omnid2/base")["watchdog_trips"])
        self.assertTrue(fault("omnid2", "base", "stop", 0).ok)
        self.w.wait("omnid2's base link lost",
                    lambda: self.w.diag_values("omnid2/base")["link_state"] != "ok", 5.0)
        self.assertTrue(fault("omnid2", "base", "start", 0).ok)
        # its firmware's watchdog tripped while nobody commanded it: the driver clears it
        self.w.wait("the trip counted and the link back",
                    lambda: int(self.w.diag_values("omnid2/base")["watchdog_trips"]) > before
                    and self.w.diag_values("omnid2/base")["link_state"] == "ok", 10.0)
        self.w.wait("the latch cleared",
                    lambda: self.w.diag_values("omnid2/base")["watchdog_latched"] == "False", 5.0)

    def _estop_and_resume(self):
        """omnid3's e-stop: it holds, the others float on, diagnostics say why; a resume is
        refused while the stop is pressed, a release alone keeps it held, then it floats."""
        pub = rospy.Publisher("/omnid3/estop", Bool, queue_size=1, latch=True)
        pub.publish(Bool(True))
        self.w.wait("omnid3 holds on its e-stop",
                    lambda: self.w.last("omnid3").mode == "hold"
                    and self.w.last("omnid3").reason == "stopped: estop topic pressed", 5.0)
        self.assertTrue(self.w.last("omnid3").stopped)  # its base_node stops on this
        for r in ("omnid1", "omnid2"):  # coupling off: the others float on
            self.assertEqual(self.w.last(r).mode, "float")
            self.assertFalse(self.w.last(r).stopped)
        # /diagnostics: omnid3's safety status a warning with the stop's source and reason, the
        # others' every guard watching (1 Hz)
        self.w.wait("omnid3's safety status reports the e-stop",
                    lambda: self.w.diag.get("omnid3/safety") is not None
                    and self.w.diag["omnid3/safety"].message
                    == "stopped (estop): estop topic pressed", 5.0)
        self.assertEqual(self.w.diag["omnid3/safety"].level, DiagnosticStatus.WARN)
        values = {kv.key: kv.value for kv in self.w.diag["omnid3/safety"].values}
        self.assertEqual((values["stop_source"], values["asserted"]),
                         ("estop", "estop: estop topic pressed"))
        other = self.w.diag.get("omnid1/safety")
        self.assertIsNotNone(other)
        self.assertEqual(other.level, DiagnosticStatus.OK)
        stop = rospy.ServiceProxy("/omnid3/stop", Stop)
        stop.wait_for_service(10.0)
        r = stop("resume")
        self.assertEqual((r.accepted, r.reason, r.stopped),
                         (False, "cannot resume: estop topic pressed", True))
        pub.publish(Bool(False))  # released on the topic, and (synchronously) on the service
        r = stop("release")
        self.assertEqual((r.accepted, r.stopped), (True, True), r.reason)  # still held
        r = rospy.ServiceProxy("/omnid3/set_mode", SetMode)("float")
        self.assertFalse(r.accepted)
        self.assertIn("resume first", r.reason)
        r = stop("resume")
        self.assertEqual((r.accepted, r.stopped), (True, False), r.reason)
        self.w.wait("omnid3 floats again", lambda: self.w.last("omnid3").compliant, 15.0)
        self._wait_at_rest("the team at rest after omnid3's resume")

    def _wait_at_rest(self, what, timeout=10.0):
        """Every robot floating with its wrist still (under 1 mm over 1 s), within timeout."""
        self.w.wait(what, lambda: all(self.w.last(r).compliant and self.w.still(r, 1.0, 0.001)
                                      for r in ROBOTS), timeout)

    def test_3b_a_push_on_human_wrench_moves_the_payload_its_way(self):
        self._push_and_release("the team as it came up")

    def test_6_after_the_faults_the_same_push_is_left_in_place(self):
        # its own faults (not test_5b's and 5c's: each step stands alone, in any order): a base
        # watchdog trip and an e-stop and resume; before the rest radius (recenter.rest_radius)
        # the bases, closing on their rest targets, then dragged the released payload 13-17 mm
        # in 1.5 s here (on the team as it came up: 0.0 mm)
        self._base_watchdog_trip()
        self._estop_and_resume()
        self._push_and_release("the team after its faults")

    def _push_and_release(self, what):
        pub = rospy.Publisher("/human/wrench", WrenchStamped, queue_size=10)
        self._wait_at_rest("%s at rest before the push" % what)
        with self.w.lock:
            start = self.w.truth[-1][1]

        def send(fx):  # at 20 Hz, the way a joystick node publishes
            w = WrenchStamped()
            w.header.stamp, w.header.frame_id = rospy.Time.now(), "world"
            w.wrench.force.x = fx
            pub.publish(w)
            rospy.rostime.wallsleep(0.05)

        def velocity():  # m/s along x over the last 0.1 s of truth, on its simulated stamps
            # (its arrival times jitter by tens of ms on a busy machine; a longer window lags:
            # 0.2 s of it under the hand's braking let go of a payload already coming back)
            with self.w.lock:
                (t1, p1) = self.w.truth_sim[-1]
                t0, p0 = next((t, p) for t, p in reversed(self.w.truth_sim) if t <= t1 - 0.1)
            return (p1[0] - p0[0]) / (t1 - t0)

        deadline = time.monotonic() + 5.0
        while self.w.truth[-1][1][0] - start[0] <= 0.02:  # 8 N until it has moved 2 cm
            self.assertLess(time.monotonic(), deadline, "the payload did not move 2 cm")
            send(8.0)
        self.assertGreater(velocity(), 0.02)
        # and the person stops it again: a hand that brakes (-80 N s/m, at most 8 N: the grip of
        # a person, time constant 0.2 s on the 15.6 kg) until the payload is still (under 5 mm/s
        # at two looks in a row); the push's momentum, not a fixed back push, decides how long
        deadline = time.monotonic() + 5.0
        still = 0
        while still < 2:
            self.assertLess(time.monotonic(), deadline, "the payload did not stop")
            v = velocity()
            still = still + 1 if abs(v) < 0.005 else 0
            send(max(-8.0, min(8.0, -80.0 * v)) if still == 0 else 0.0)
        v_release = velocity()
        send(0.0)  # and lets go (a joystick node's zero, not the last brake force held 0.5 s)
        with self.w.lock:
            end = self.w.truth[-1][1]
        dx, dy, dz = (a - b for a, b in zip(end, start))
        self.assertGreater(dx, 0.02)
        self.assertLess(max(abs(dy), abs(dz)), dx / 3, (dx, dy, dz))
        # hands off for 1.5 s: it stays where it was left, within issue 16's 5 mm (before the
        # rest target the bases, dragging their wrists through the joints' friction, carried it
        # on at 5 mm/s; measured with the rest radius: 0.01-0.07 mm)
        t_off = time.monotonic()
        self.w.wait("1.5 s after the last touch", lambda: self.w.truth[-1][0] > t_off + 1.5, 5.0)
        with self.w.lock:
            rest = [p for t, p in self.w.truth if t >= t_off]
        rospy.logwarn("%s: the released payload moved %.2f mm in 1.5 s (let go at %.1f mm/s)",
                      what, 1e3 * math.dist(rest[-1], rest[0]), 1e3 * v_release)
        self.assertLess(math.dist(rest[-1], rest[0]), 0.005, "%s: from %s to %s, let go at "
                        "%.4f m/s" % (what, rest[0], rest[-1], v_release))
        pub.unregister()
        for r in ROBOTS:  # nobody dropped it: every arm still floats
            self.w.wait("%s floats after the push" % r, lambda r=r: self.w.last(r).compliant, 5.0)

    def test_7_a_garbled_link_is_counted_and_skipped(self):
        fault = rospy.ServiceProxy("/sim_node/fault", SimFault)
        fault.wait_for_service(10.0)
        self.w.wait("omnid3's diagnostics", lambda: self.w.diag_values("omnid3/delta"), 5.0)
        before = int(self.w.diag_values("omnid3/delta")["corrupt_frames"])
        self.assertTrue(fault("omnid3", "delta", "garble", 10).ok)
        self.w.wait("the corrupt replies counted on /diagnostics",
                    lambda: int(self.w.diag_values("omnid3/delta")["corrupt_frames"])
                    >= before + 5, 5.0)
        # 10 replies (0.1 s) lost: shorter than the stale-brake time, so the arm held and floats on
        self.w.wait("omnid3 floats on", lambda: self.w.last("omnid3").compliant
                    and self.w.last("omnid3").link_state == "ok", 5.0)
        self.assertEqual(self.w.last("omnid3").mode, "float")

    def test_8_gains_are_tuned_live_within_their_ranges_and_recorded(self):
        records = []
        sub = rospy.Subscriber("/omnid1/delta/gains", GainsRecord, records.append)
        client = Client("/omnid1/delta_node/gains", timeout=10.0)
        try:
            self.assertEqual(client.get_configuration(5.0)["wrist_damping"], 0.0)
            got = client.update_configuration({"wrist_damping": 8.0})
            self.assertEqual(got["wrist_damping"], 8.0)
            # beyond the range: refused naming the gain and its range (issue 19: it was clamped
            # to 30 N s/m silently), recorded as refused, the 8 N s/m kept
            got = client.update_configuration({"wrist_damping": 500.0})
            self.assertEqual(got["wrist_damping"], 8.0)
            client.update_configuration({"wrist_damping": 0.0})
            self.w.wait("three retunes recorded", lambda: len(records) >= 3, 5.0)
        finally:
            sub.unregister()
            client.close()
        self.assertEqual([json.loads(r.changes_json) for r in records[:3]],
                         [{"wrist_damping": 8.0}, {"wrist_damping": 500.0},
                          {"wrist_damping": 0.0}])
        self.assertEqual([r.accepted for r in records[:3]], [True, False, True])
        self.assertIn("wrist_damping", records[1].reason)
        self.assertIn("30", records[1].reason)  # its range's bound
        self.assertEqual(json.loads(records[1].gains_json)["wrist_damping"], 8.0)
        self.assertTrue(all(r.controller == "arm" for r in records[:3]))
        self.assertLess(records[0].tick, records[1].tick)
        self.assertEqual(json.loads(records[2].gains_json)["wrist_damping"], 0.0)
        # the base's recentering gains, likewise
        base = Client("/omnid2/base_node/gains", timeout=10.0)
        try:
            kp = base.get_configuration(5.0)["kp_xy"]
            self.assertEqual(kp, 8.0)  # team_sim.launch's
            self.assertEqual(base.update_configuration({"kp_xy": 6.0})["kp_xy"], 6.0)
            self.assertEqual(base.update_configuration({"kp_xy": kp})["kp_xy"], kp)
        finally:
            base.close()


    def test_9_set_points_and_trajectories_come_on_topics_and_a_loaded_arm_refuses_them(self):
        inputs = []
        # (delta/input also carries every tick's base_twist: the odometry the speed limit used)
        sub = rospy.Subscriber("/omnid1/delta/input", ArmInputRecord,
                               lambda m: m.kind != "base_twist" and inputs.append(m))
        pub_point = rospy.Publisher("/omnid1/delta/set_point", PointStamped, queue_size=10,
                                    latch=True)
        pub_path = rospy.Publisher("/omnid1/delta/trajectory", Path, queue_size=2, latch=True)
        set_mode = rospy.ServiceProxy("/omnid1/set_mode", SetMode)
        try:
            # the set points are placed by the wrist: first let the last test's push die out
            self.w.wait("omnid1's wrist still", lambda: self.w.still("omnid1"), 10.0)
            x0 = list(self.w.last("omnid1").wrist)
            far = PointStamped()
            far.header.frame_id = "omnid1/delta_base"
            far.point.x, far.point.y, far.point.z = x0[0] + 0.3, x0[1], x0[2]
            pub_point.publish(far)
            self.w.wait("the far set point answered", lambda: len(inputs) >= 1, 5.0)
            self.assertFalse(inputs[0].accepted)
            self.assertIn("outside the 0.15 m workspace sphere", inputs[0].reason)
            near = PointStamped()
            near.header.frame_id = "omnid1/delta_base"
            near.point.x, near.point.y, near.point.z = x0[0], x0[1], x0[2] + 0.01
            pub_point.publish(near)
            path = Path()
            path.header.frame_id = "omnid1/delta_base"
            path.header.stamp = rospy.Time(100.0)
            for dt, dx in ((0.0, 0.0), (1.5, 0.02)):
                p = PoseStamped()
                p.header.stamp = rospy.Time(100.0 + dt)
                p.pose.position.x, p.pose.position.y, p.pose.position.z = x0[0] + dx, x0[1], x0[2]
                path.poses.append(p)
            pub_path.publish(path)
            self.w.wait("the set point and the trajectory taken", lambda: len(inputs) >= 3, 5.0)
        finally:
            sub.unregister()
            pub_point.unregister()
            pub_path.unregister()
        # two subscriptions: the two may reach the link thread in either order
        got = {r.kind: r for r in inputs[1:3]}
        self.assertTrue(got["set_point"].accepted and got["trajectory"].accepted)
        self.assertEqual(json.loads(got["trajectory"].data_json)["waypoints"][1][0], 1.5)
        # but this wrist carries a third of the payload: impedance and motion would let it sink
        for mode in ("impedance", "motion"):
            r = set_mode(mode)
            self.assertFalse(r.accepted)
            self.assertIn("beyond the arm's own weight", r.reason)
            self.assertEqual(r.mode, "float")


if __name__ == "__main__":
    if os.environ.get("OMNID_TEST_ORDER") == "reverse":  # the steps stand alone: shown so
        unittest.TestLoader.sortTestMethodsUsing = staticmethod(lambda a, b: (a < b) - (a > b))
    rospy.init_node("test_team_sim", anonymous=True)
    rostest.rosrun("omnid", "team_sim", TeamSimTest)
