"""delta_node's messages from its ticks: pure conversions (an ArmTick and the robot's geometry in,
a ROS message out; nothing is published here).

The recording's records come from omnid.bag.fields (one builder, the bag's too); these are the
rest: joint_states, delta/wrench, delta/state, the TF of the platform and gimbal, delta/markers,
safety.
"""
import math
from typing import Any, List, Optional, Sequence, Tuple

import rospy
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, TransformStamped, WrenchStamped
from sensor_msgs.msg import JointState
from visualization_msgs.msg import Marker, MarkerArray

from omnid.config import RobotConfig
from omnid.control.arm_controller import TERMS, ZERO_TERMS
from omnid.driver.arm import ArmTick
from omnid.driver.status import ERROR, OK, WARN
from omnid.model import visual
from omnid.model.delta import link_segments
from omnid.model.rotations import quaternion_rzyx
from omnid.model.urdf import CHASSIS_HEIGHT
from omnid.msg import DeltaState, SafetyState

LEVELS = {OK: DiagnosticStatus.OK, WARN: DiagnosticStatus.WARN, ERROR: DiagnosticStatus.ERROR}


class Frames:
    """A robot's frame names: <robot>/delta_base, /platform, /gimbal, /base_link."""

    def __init__(self, robot: str) -> None:
        self.robot = robot
        self.delta, self.platform = robot + "/delta_base", robot + "/platform"
        self.wrist, self.base = robot + "/gimbal", robot + "/base_link"


def joint_state(r: ArmTick, names: Sequence[str], gimbal_offset: float,
                stamp: Any) -> Optional[JointState]:
    """theta1..3, phi1..3, alpha_x/y/z and the platform's virtual prismatic joints (the gimbal
    centre less the offset); efforts the SEA torques on theta and phi (None without kinematics)."""
    if r.state is None or r.wrist is None:
        return None
    s = r.state
    centre = [r.wrist[0], r.wrist[1], r.wrist[2] - gimbal_offset]
    js = JointState(name=list(names), position=list(s.proximal_angles)
                    + list(s.actuator_angles) + list(s.gimbal_angles) + centre,
                    effort=list(s.spring_torques) * 2 + [0.0] * 6)
    js.header.stamp = stamp
    return js


def wrench(r: ArmTick, frame: str, stamp: Any) -> WrenchStamped:
    """f_com, on the payload, in <robot>/delta_base."""
    w = WrenchStamped()
    w.header.stamp, w.header.frame_id = stamp, frame
    w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = r.command.f_com
    return w


def delta_state(r: ArmTick, stopped: bool, dropped: int, home: Sequence[float], radius: float,
                frame: str, stamp: Any) -> DeltaState:
    """omnid/DeltaState: the tick's mode, command, wrist, its offset from home and margin to the
    workspace sphere (radius m), the link, the records dropped, the f_com terms."""
    c = r.command
    terms = r.terms or ZERO_TERMS
    wrist = r.wrist if r.wrist is not None else (math.nan,) * 3
    offset = tuple(a - b for a, b in zip(wrist, home))
    margin = radius - math.sqrt(sum(x * x for x in offset))
    st = DeltaState(tick=r.tick, tick_time=r.time, mode=r.mode, stopped=stopped,
                    compliant=r.compliant, reason=r.reason, warning=r.warning,
                    command_mode=c.mode.value, torques=list(c.torques), f_com=list(c.f_com),
                    wrist=list(wrist), wrist_offset=list(offset),
                    gimbal_yaw=float(r.state.gimbal_angles[2]) if r.state is not None else 0.0,
                    workspace_margin=margin, link_state=r.link_state.value, fresh=r.fresh,
                    missed_ticks=r.missed_ticks, dropped_records=dropped,
                    share_condition=r.share_condition, load=r.load,
                    **{k: list(v) for k, v in zip(TERMS, terms)})
    st.header.stamp, st.header.frame_id = stamp, frame
    return st


def gimbal_transforms(r: ArmTick, frames: Frames, gimbal_offset: float,
                      stamp: Any) -> List[TransformStamped]:
    """delta_base -> platform (the gimbal centre less the offset) -> gimbal (its orientation
    Rz Ry Rx, omnid.model.gimbal); [] without kinematics."""
    if r.state is None or r.wrist is None:
        return []
    plat = TransformStamped()
    plat.header.stamp, plat.header.frame_id, plat.child_frame_id = stamp, frames.delta, \
        frames.platform
    pt = plat.transform.translation
    pt.x, pt.y, pt.z = r.wrist[0], r.wrist[1], r.wrist[2] - gimbal_offset
    plat.transform.rotation.w = 1.0
    t = TransformStamped()
    t.header.stamp, t.header.frame_id, t.child_frame_id = stamp, frames.platform, frames.wrist
    t.transform.translation.z = gimbal_offset
    ax, ay, az = (float(a) for a in r.state.gimbal_angles)
    q = t.transform.rotation
    q.x, q.y, q.z, q.w = quaternion_rzyx(az, ay, ax)
    return [plat, t]


def arm_markers(r: ArmTick, cfg: RobotConfig, frames: Frames, home: Sequence[float],
                solids: Sequence[Tuple[Any, Tuple[Any, Any]]], stopped: bool, source: str,
                stamp: Any) -> MarkerArray:
    """The closed-chain Delta (links as lines, coloured by the mode: omnid.model.visual), the
    gimbal, the wrist force (an arrow, 5 mm per N), the workspace sphere and a label (name,
    mode, reason) in <robot>/delta_base; the base (chassis and wheels) in <robot>/base_link;
    the payload's solids this robot draws (omnid.model.visual) in <robot>/gimbal."""
    robot = frames.robot

    def marker(mid, kind, scale, rgba, frame=None, ns=None):
        m = Marker()
        m.header.stamp, m.header.frame_id = stamp, frame or frames.delta
        m.ns, m.id, m.type, m.action = ns or robot, mid, kind, Marker.ADD
        m.scale.x, m.scale.y, m.scale.z = scale
        m.color.r, m.color.g, m.color.b, m.color.a = rgba
        m.pose.orientation.w = 1.0
        m.lifetime = rospy.Duration(0.5)
        return m
    links = marker(0, Marker.LINE_LIST, (0.012, 0.0, 0.0), visual.arm_colour(r.mode, stopped))
    for a, b in link_segments(cfg.delta, r.state.proximal_angles, r.wrist):
        links.points += [Point(*a), Point(*b)]
    gimbal = marker(1, Marker.SPHERE, (0.04, 0.04, 0.04), (0.2, 0.4, 0.9, 1.0))
    gimbal.pose.position = Point(*r.wrist)
    force = marker(2, Marker.ARROW, (0.01, 0.02, 0.02), (0.9, 0.3, 0.1, 1.0))
    f = r.command.f_com
    force.points = [Point(*r.wrist), Point(*(w + 0.005 * fi for w, fi in zip(r.wrist, f)))]
    sphere = marker(3, Marker.SPHERE, (2 * cfg.delta.workspace_radius,) * 3, (0.3, 0.8, 0.3, 0.15))
    sphere.pose.position = Point(*home)
    label = marker(4, Marker.TEXT_VIEW_FACING, (0.0, 0.0, 0.08), visual.LABEL_COLOUR)
    label.text = visual.arm_label(robot, r.mode, r.reason, stopped, source)
    label.pose.position = Point(home[0], home[1], home[2] + cfg.delta.workspace_radius + 0.2)
    out = [links, gimbal, force, sphere, label]
    b = cfg.base
    chassis = marker(5, Marker.CUBE, (2 * (b.half_wheelbase + b.wheel_radius), 2 * b.half_track,
                                      CHASSIS_HEIGHT), (0.35, 0.37, 0.42, 1.0), frames.base)
    chassis.pose.position.z = -CHASSIS_HEIGHT / 2
    out.append(chassis)
    for k, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
        wheel = marker(6 + k, Marker.CYLINDER, (2 * b.wheel_radius, 2 * b.wheel_radius, 0.05),
                       (0.12, 0.12, 0.14, 1.0), frames.base)
        wheel.pose.position = Point(sx * b.half_wheelbase, sy * b.half_track,
                                    -CHASSIS_HEIGHT - 0.02)
        wheel.pose.orientation.x = wheel.pose.orientation.w = math.sqrt(0.5)  # axis along y
        out.append(wheel)
    kinds = {"box": Marker.CUBE, "cylinder": Marker.CYLINDER, "sphere": Marker.SPHERE}
    for k, (solid, (pos, q)) in enumerate(solids):
        m = marker(k, kinds[solid.kind], solid.size, visual.PAYLOAD_COLOUR, frames.wrist,
                   "%s/payload" % robot)
        m.pose.position = Point(*pos)
        o = m.pose.orientation
        o.x, o.y, o.z, o.w = q
        out.append(m)
    return MarkerArray(markers=out)


def safety_state(robot: str, status: Tuple[int, str, dict], driver: Any, stamp: Any) -> SafetyState:
    """omnid/SafetyState from omnid.driver.status.safety_status's (level, message, values) and
    the driver's stop latch and last tick."""
    level, message, values = status
    stop, c = driver.stop, driver.controller
    link = driver.last.link_state.value if driver.last is not None else ""
    msg = SafetyState(robot=robot, level=LEVELS[level],
                      collaborative=values.get("collaborative") == "true",
                      mode=c.mode.value, reason=c.reason, message=message,
                      stopped=bool(stop.stopped), stop_source=stop.source or "",
                      stop_reason=stop.reason or "", link=link,
                      values=[KeyValue(key=str(k), value=str(v)) for k, v in values.items()])
    msg.header.stamp = stamp
    return msg
