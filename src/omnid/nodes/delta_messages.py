"""delta_node's messages from its ticks, pure: an ArmTick and the robot's geometry in, a
message's values out (nothing is published here).

Each builder returns a message's values as a dict, nested like the message (``{"header":
{"stamp": ..., "frame_id": ...}, "wrench": {...}}``); ``fill`` sets them on the ROS message the
node made (omnid.nodes.delta_publishers).  Where a message holds a list of sub-messages, the
values hold tuples: a marker's ``points`` (x, y, z), a status's ``values`` (key, value); a
marker's ``type`` is its constant's name and its ``lifetime`` seconds.  Nothing here imports
rospy or a message type, so the conversions are tested on numbers without ROS.

The recording's records are omnid.bag.fields's (the bag's too); these are the rest:
joint_states, delta/wrench, delta/state, the TF of the platform and gimbal, delta/markers,
safety, the team's stop; and the waypoints a delta/trajectory asks for.
"""
import math
from typing import Any, Dict, List, Optional, Sequence, Tuple

from omnid.config import RobotConfig
from omnid.control.arm_controller import TERMS, ZERO_TERMS
from omnid.driver.arm import ArmTick
from omnid.model import visual
from omnid.model.delta import link_segments
from omnid.model.rotations import quaternion_rzyx
from omnid.model.urdf import CHASSIS_HEIGHT
from omnid.nodes.values import LEVELS, Values

Vec3 = Tuple[float, float, float]


MARKER_LIFETIME = 0.5  # s: a marker the node stops drawing (its link lost) fades from rviz


def xyz(v: Sequence[float]) -> Values:
    return {"x": v[0], "y": v[1], "z": v[2]}


class Frames:
    """A robot's frame names: <robot>/delta_base, /platform, /gimbal, /base_link."""

    def __init__(self, robot: str) -> None:
        self.robot = robot
        self.delta, self.platform = robot + "/delta_base", robot + "/platform"
        self.wrist, self.base = robot + "/gimbal", robot + "/base_link"


def joint_state(r: ArmTick, names: Sequence[str], gimbal_offset: float,
                stamp: Any) -> Optional[Values]:
    """theta1..3, phi1..3, alpha_x/y/z and the platform's virtual prismatic joints (the gimbal
    centre less the offset); efforts the SEA torques on theta and phi (None without kinematics)."""
    if r.state is None or r.wrist is None:
        return None
    s = r.state
    centre = [r.wrist[0], r.wrist[1], r.wrist[2] - gimbal_offset]
    return {"header": {"stamp": stamp}, "name": list(names),
            "position": list(s.proximal_angles) + list(s.actuator_angles)
            + list(s.gimbal_angles) + centre,
            "effort": list(s.spring_torques) * 2 + [0.0] * 6}


def wrench(r: ArmTick, frame: str, stamp: Any) -> Values:
    """geometry_msgs/WrenchStamped: f_com, on the payload, in <robot>/delta_base."""
    return {"header": {"stamp": stamp, "frame_id": frame},
            "wrench": {"force": xyz(r.command.f_com)}}


def delta_state(r: ArmTick, stopped: bool, dropped: int, home: Sequence[float], radius: float,
                frame: str, stamp: Any) -> Values:
    """omnid/DeltaState: the tick's mode, command, wrist, its offset from home and margin to the
    workspace sphere (radius m), the link, the records dropped, the f_com terms."""
    c = r.command
    terms = r.terms or ZERO_TERMS
    wrist = r.wrist if r.wrist is not None else (math.nan,) * 3
    offset = tuple(a - b for a, b in zip(wrist, home))
    margin = radius - math.sqrt(sum(x * x for x in offset))
    values = {"header": {"stamp": stamp, "frame_id": frame}, "tick": r.tick,
              "tick_time": r.time, "mode": r.mode, "stopped": stopped,
              "compliant": r.compliant, "reason": r.reason, "warning": r.warning,
              "command_mode": c.mode.value, "torques": list(c.torques), "f_com": list(c.f_com),
              "wrist": list(wrist), "wrist_offset": list(offset),
              "gimbal_yaw": float(r.state.gimbal_angles[2]) if r.state is not None else 0.0,
              "workspace_margin": margin, "link_state": r.link_state.value, "fresh": r.fresh,
              "missed_ticks": r.missed_ticks, "dropped_records": dropped,
              "share_condition": r.share_condition, "load": r.load}  # type: Values
    values.update({k: list(v) for k, v in zip(TERMS, terms)})
    return values


def gimbal_transforms(r: ArmTick, frames: Frames, gimbal_offset: float,
                      stamp: Any) -> List[Values]:
    """geometry_msgs/TransformStamped delta_base -> platform (the gimbal centre less the
    offset) -> gimbal (its orientation Rz Ry Rx, omnid.model.gimbal); [] without kinematics."""
    if r.state is None or r.wrist is None:
        return []
    ax, ay, az = (float(a) for a in r.state.gimbal_angles)
    qx, qy, qz, qw = quaternion_rzyx(az, ay, ax)
    return [{"header": {"stamp": stamp, "frame_id": frames.delta},
             "child_frame_id": frames.platform,
             "transform": {"translation": xyz((r.wrist[0], r.wrist[1],
                                               r.wrist[2] - gimbal_offset)),
                           "rotation": {"w": 1.0}}},
            {"header": {"stamp": stamp, "frame_id": frames.platform},
             "child_frame_id": frames.wrist,
             "transform": {"translation": {"z": gimbal_offset},
                           "rotation": {"x": qx, "y": qy, "z": qz, "w": qw}}}]


def arm_markers(r: ArmTick, cfg: RobotConfig, frames: Frames, home: Sequence[float],
                solids: Sequence[Tuple[Any, Tuple[Any, Any]]], stopped: bool, source: str,
                stamp: Any) -> Optional[List[Values]]:
    """visualization_msgs/Marker's of delta/markers: the closed-chain Delta (links as lines,
    coloured by the mode: omnid.model.visual), the gimbal, the wrist force (an arrow, 5 mm per
    N), the workspace sphere and a label (name, mode, reason) in <robot>/delta_base; the base
    (chassis and wheels) in <robot>/base_link; the payload's solids this robot draws
    (omnid.model.visual) in <robot>/gimbal.  None without kinematics (the node draws only
    ticks that have them)."""
    robot = frames.robot
    state, wrist = r.state, r.wrist
    if state is None or wrist is None:
        return None

    def marker(mid: int, kind: str, scale: Sequence[float], rgba: Sequence[float],
               frame: Optional[str] = None, ns: Optional[str] = None) -> Values:
        return {"header": {"stamp": stamp, "frame_id": frame or frames.delta},
                "ns": ns or robot, "id": mid, "type": kind, "action": "ADD",
                "scale": xyz(scale), "points": [],
                "color": {"r": rgba[0], "g": rgba[1], "b": rgba[2], "a": rgba[3]},
                "pose": {"position": xyz((0.0, 0.0, 0.0)), "orientation": {"w": 1.0}},
                "lifetime": MARKER_LIFETIME}
    links = marker(0, "LINE_LIST", (0.012, 0.0, 0.0), visual.arm_colour(r.mode, stopped))
    for a, b in link_segments(cfg.delta, state.proximal_angles, wrist):
        links["points"] += [tuple(a), tuple(b)]
    gimbal = marker(1, "SPHERE", (0.04, 0.04, 0.04), (0.2, 0.4, 0.9, 1.0))
    gimbal["pose"]["position"] = xyz(wrist)
    force = marker(2, "ARROW", (0.01, 0.02, 0.02), (0.9, 0.3, 0.1, 1.0))
    f = r.command.f_com
    force["points"] = [tuple(wrist), tuple(w + 0.005 * fi for w, fi in zip(wrist, f))]
    sphere = marker(3, "SPHERE", (2 * cfg.delta.workspace_radius,) * 3, (0.3, 0.8, 0.3, 0.15))
    sphere["pose"]["position"] = xyz(home)
    label = marker(4, "TEXT_VIEW_FACING", (0.0, 0.0, 0.08), visual.LABEL_COLOUR)
    label["text"] = visual.arm_label(robot, r.mode, r.reason, stopped, source)
    label["pose"]["position"] = xyz((home[0], home[1],
                                     home[2] + cfg.delta.workspace_radius + 0.2))
    out = [links, gimbal, force, sphere, label]
    b = cfg.base
    chassis = marker(5, "CUBE", (2 * (b.half_wheelbase + b.wheel_radius), 2 * b.half_track,
                                 CHASSIS_HEIGHT), (0.35, 0.37, 0.42, 1.0), frames.base)
    chassis["pose"]["position"]["z"] = -CHASSIS_HEIGHT / 2
    out.append(chassis)
    for k, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
        wheel = marker(6 + k, "CYLINDER", (2 * b.wheel_radius, 2 * b.wheel_radius, 0.05),
                       (0.12, 0.12, 0.14, 1.0), frames.base)
        wheel["pose"]["position"] = xyz((sx * b.half_wheelbase, sy * b.half_track,
                                         -CHASSIS_HEIGHT - 0.02))
        wheel["pose"]["orientation"] = {"x": math.sqrt(0.5), "w": math.sqrt(0.5)}  # axis: y
        out.append(wheel)
    kinds = {"box": "CUBE", "cylinder": "CYLINDER", "sphere": "SPHERE"}
    for k, (solid, (pos, q)) in enumerate(solids):
        m = marker(k, kinds[solid.kind], solid.size, visual.PAYLOAD_COLOUR, frames.wrist,
                   "%s/payload" % robot)
        m["pose"] = {"position": xyz(pos), "orientation": {"x": q[0], "y": q[1], "z": q[2],
                                                           "w": q[3]}}
        out.append(m)
    return out


def safety_state(robot: str, status: Tuple[str, str, Dict[str, str]], driver: Any,
                 stamp: Any) -> Values:
    """omnid/SafetyState from omnid.driver.status.safety_status's (level, message, values) and
    the driver's stop latch and last tick."""
    level, message, values = status
    stop, c = driver.stop, driver.controller
    link = driver.last.link_state.value if driver.last is not None else ""
    return {"header": {"stamp": stamp}, "robot": robot, "level": LEVELS[level],
            "collaborative": values.get("collaborative") == "true",
            "mode": c.mode.value, "reason": c.reason, "message": message,
            "stopped": bool(stop.stopped), "stop_source": stop.source or "",
            "stop_reason": stop.reason or "", "link": link,
            "values": [(str(k), str(v)) for k, v in values.items()]}


def team_stop(robot: str, stop: Any, stamp: Any) -> Values:
    """omnid/TeamStop: this robot's stop (omnid.safety.stop.StopLatch) for the rest of the team."""
    return {"header": {"stamp": stamp}, "robot": robot, "source": stop.source or "",
            "reason": stop.reason}


def own_stop(stopped: bool, was_stopped: bool, source: Optional[str]) -> bool:
    """Whether a stop just tripped here, to tell the team: not one propagated to us (source
    "team"), and once per stop."""
    return bool(stopped and not was_stopped and source != "team")


def trajectory_points(path: Any) -> List[Tuple[float, Vec3]]:
    """delta/trajectory's (nav_msgs/Path) waypoints: (s after the path's stamp, position)."""
    t0 = path.header.stamp
    return [((p.header.stamp - t0).to_sec(), (p.pose.position.x, p.pose.position.y,
                                              p.pose.position.z)) for p in path.poses]
