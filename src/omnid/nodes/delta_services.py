"""delta_node's inputs: its services (set_mode, stop, calibrate), its subscriptions (the stops,
the dead-man, the base's odometry, set points and trajectories, the team's) and ``~gains``.
Each hands the driver an input for its next tick; a service answers once a tick has taken it
(or after a bound, withdrawn), so the answer is the driver's, never a guess."""
from typing import Any, Optional

import rospy
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Odometry, Path
from std_msgs.msg import Bool, Header

from omnid.cfg import DeltaGainsConfig
from omnid.control.arm_controller import Mode
from omnid.control.gains import ARM_GAINS
from omnid.driver.arm import COMPLIANT_MODES
from omnid.msg import TeamStop
from omnid.nodes import delta_messages as M
from omnid.nodes.common import gains_server
from omnid.nodes.delta_notes import startup_bound, unknown_mode, unknown_stop_action
from omnid.srv import Calibrate, CalibrateResponse, SetMode, SetModeResponse, Stop, StopResponse

ANSWER_WITHIN = 1.0
"""s: how long a service waits for a tick to take its input (the link not running: withdrawn)."""

class DeltaInputs:
    """The services and subscriptions of one robot's arm driver (omnid.driver.arm.ArmDriver)."""

    def __init__(self, driver: Any, robot: str, frames: M.Frames) -> None:
        self.driver, self.robot, self.frames = driver, robot, frames

    def serve(self, team: bool) -> Any:
        """Advertise and subscribe (with ``team`` coupling: the team layer's stop, e-stop and
        heartbeat); the ``~gains`` server, returned (it must be kept)."""
        d = self.driver
        rospy.Service("set_mode", SetMode, self.set_mode)
        rospy.Service("calibrate", Calibrate, self.calibrate)
        rospy.Service("stop", Stop, self.stop)
        rospy.Subscriber("estop", Bool, lambda m: d.estop(bool(m.data), "estop topic"),
                         queue_size=10)
        rospy.Subscriber("enable", Bool, lambda m: d.enable(bool(m.data)), queue_size=10)
        if team:
            rospy.Subscriber("/team/stop", TeamStop, lambda m: m.robot != self.robot and
                             d.team_stop("%s stopped: %s" % (m.robot, m.reason)), queue_size=10)
            rospy.Subscriber("/team/estop", Bool, lambda m: m.data and d.team_stop(
                "team e-stop pressed"), queue_size=10)
            rospy.Subscriber("/team/heartbeat", Header, lambda m: d.heartbeat(), queue_size=10)
        # the base's wheel odometry (base_link, REP 105): with the wrist's, the payload's speed
        rospy.Subscriber("odom", Odometry, lambda m: d.base_twist(
            (m.twist.twist.linear.x, m.twist.twist.linear.y, m.twist.twist.angular.z)),
            queue_size=1)
        rospy.Subscriber("delta/set_point", PointStamped, self.set_point, queue_size=10)
        rospy.Subscriber("delta/trajectory", Path, self.trajectory, queue_size=2)
        return gains_server(DeltaGainsConfig, ARM_GAINS, d.controller.gains, d.retune, "control")

    def set_mode(self, req: Any) -> SetModeResponse:
        c = self.driver.controller
        refused = unknown_mode(req.mode)
        if refused is not None:
            return SetModeResponse(accepted=False, reason=refused, mode=c.mode.value,
                                   started=False)
        mode = Mode(req.mode)
        request = self.driver.request(mode)
        accepted, reason = request.wait(ANSWER_WITHIN)
        started = accepted and mode.value in COMPLIANT_MODES
        if started:  # its start-up decides (the driver's ticks): answered once it has
            accepted, reason = request.wait_entered(startup_bound(c.config.startup))
        return SetModeResponse(accepted=accepted, reason=reason, mode=c.mode.value,
                               started=started)

    def stop(self, req: Any) -> StopResponse:
        refused = unknown_stop_action(req.action)
        if refused is not None:
            return StopResponse(False, refused, self.driver.stop.stopped)
        r = self.driver.resume() if req.action == "resume" else self.driver.estop(
            req.action == "press", "the stop service")
        accepted, reason = r.wait(ANSWER_WITHIN)
        rospy.loginfo("%s: stop %s: %s%s", self.robot, req.action,
                      "accepted" if accepted else "refused: ", reason)
        return StopResponse(accepted, reason, self.driver.stop.stopped)

    def calibrate(self, req: Any) -> CalibrateResponse:
        accepted, reason = self.driver.calibrate(req.action).wait(ANSWER_WITHIN)
        if accepted or reason:
            rospy.loginfo("%s: calibration %s: %s%s", self.robot, req.action,
                          "accepted" if accepted else "refused: ", reason)
        return CalibrateResponse(accepted, reason, self.driver.calibration_prompt())

    def _frame_ok(self, frame: str, what: str) -> bool:
        """An input in another frame than delta_base is ignored with a warning ('' is it)."""
        if frame in ("", self.frames.delta):
            return True
        rospy.logwarn("%s: %s in frame %r ignored: expected %s", self.robot, what, frame,
                      self.frames.delta)
        return False

    def set_point(self, msg: PointStamped) -> None:
        if self._frame_ok(msg.header.frame_id, "set point"):
            self.driver.set_point((msg.point.x, msg.point.y, msg.point.z))

    def trajectory(self, msg: Path) -> None:
        if self._frame_ok(msg.header.frame_id, "trajectory"):
            self.driver.follow(M.trajectory_points(msg))
