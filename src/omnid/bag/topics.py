"""The topics of a recorded session: their names, their message types, the frames they use.

Every robot runs in its own namespace (``omnid1``, ``omnid2``, ...). Its nodes publish the
relative names below (``delta/raw``), which resolve to ``/omnid1/delta/raw``. A bag always holds
the resolved name (``rosbag record`` stores them that way), so the names here have the leading
slash. Frame ids follow REP 103/105 and docs/conventions.md, with the robot's namespace as prefix
and no leading slash (tf2's form): ``omnid1/base_link``.

Message types use the ROS 1 spelling (``omnid/DeltaRawTelemetry``). ``Topic.typename`` gives
the name rosbags uses for the same type (``omnid/msg/DeltaRawTelemetry``).
"""
import re
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple, Union

from omnid.errors import OmnidError

ROBOT_PREFIX = "omnid"
WORLD_FRAME = "world"  # the simulator's fixed frame: payload ground truth, the human's wrench

# Per robot: name relative to the robot's namespace, message type, what it carries.
DELTA_RAW = "delta/raw"
DELTA_COMMAND = "delta/command"
DELTA_LINK = "delta/link"
JOINT_STATES = "joint_states"
DELTA_WRENCH = "delta/wrench"
BASE_CMD_VEL = "base/cmd_vel"
ODOM = "odom"
MODE_REQUEST = "delta/mode_request"
SNAPSHOT = "delta/snapshot"
DELTA_INPUT = "delta/input"
DELTA_GAINS = "delta/gains"
BASE_GAINS = "base/gains"
BASE_TICK = "base/tick"
BASE_SNAPSHOT = "base/snapshot"
DELTA_CALIBRATION = "delta/calibration"
DELTA_STATE = "delta/state"
"""omnid/DeltaState, published by delta_node (not a replay input, so not in ROBOT_TOPICS)."""
SNAPSHOT_CONTROLLERS = ("arm", "recenter")
"""What ControllerSnapshot.controller names: the ArmController's, the Recenterer's state."""

ROBOT_TOPICS = (
    (DELTA_RAW, "omnid/DeltaRawTelemetry",
     "the Delta's telemetry as received: raw ticks, status, sequence numbers, firmware clock"),
    (DELTA_COMMAND, "omnid/DeltaCommandRecord",
     "the Delta command of each tick: mode, torques, release flag, f_com, reason, sequence"),
    (DELTA_LINK, "omnid/LinkRecord", "the Delta link of each tick: state, missed ticks, attempts"),
    (JOINT_STATES, "sensor_msgs/JointState",
     "theta1..3, phi1..3, alpha_x/y/z in rad; effort = SEA torques in Nm"),
    (DELTA_WRENCH, "geometry_msgs/WrenchStamped",
     "the wrist force estimate: on the payload, in delta_base axes"),
    (BASE_CMD_VEL, "geometry_msgs/Twist", "the base's commanded twist in base_link"),
    (ODOM, "nav_msgs/Odometry", "the base's odometry: odom -> base_link, twist in base_link"),
    (MODE_REQUEST, "omnid/ModeRequestRecord",
     "an arm mode request, the tick it was applied before, the controller's answer"),
    (SNAPSHOT, "omnid/ControllerSnapshot",
     "a controller's state (arm or recenter) as JSON, taken before control tick `tick`: restored "
     "into a fresh controller it replays the bag from there"),
    (DELTA_INPUT, "omnid/ArmInputRecord",
     "an impedance set point or motion trajectory, the tick it was applied before, accepted or "
     "why not"),
    (DELTA_GAINS, "omnid/GainsRecord",
     "a retune of the arm's gains (dynamic_reconfigure): the tick it was applied before, the "
     "changes, accepted or why not, the gains in force after it"),
    (BASE_GAINS, "omnid/GainsRecord", "a retune of the base's recentering gains, likewise"),
    (BASE_TICK, "omnid/BaseTickRecord",
     "a base tick: the wrist state and cmd_vel its twist came from, the odometry, the twist"),
    (BASE_SNAPSHOT, "omnid/ControllerSnapshot",
     "the base node's Recenterer state (controller 'recenter'), every second"),
    (DELTA_CALIBRATION, "omnid/CalibrationStep",
     "the robot calibration routine's tick: stage, mass on the wrist, state, operator prompt"),
)  # type: Tuple[Tuple[str, str, str], ...]

TO_RECORD = (DELTA_RAW, DELTA_COMMAND, DELTA_LINK, MODE_REQUEST, SNAPSHOT, DELTA_INPUT,
             DELTA_GAINS, DELTA_CALIBRATION, DELTA_STATE, BASE_TICK, BASE_SNAPSHOT, BASE_GAINS,
             BASE_CMD_VEL, ODOM, "delta_node/config", "base_node/config", "safety")
"""What to record of each robot (relative to its namespace) for ``omnid replay``, ``calibrate``,
``plot`` and ``report``: every replay input and command, its snapshots and configuration, the
state and the safety state; ``omnid.launch record:=PREFIX`` records exactly these (a test checks
the launch file against this list).  joint_states, delta/wrench, delta/markers and TF are not
needed: they are derived from these."""

PAYLOAD_TRUTH = "/payload/truth"
HUMAN_WRENCH = "/human/wrench"
CONFIG = "/omnid/config"

GLOBAL_TOPICS = (
    (PAYLOAD_TRUTH, "geometry_msgs/PoseStamped", "simulator ground truth of the payload's pose"),
    (HUMAN_WRENCH, "geometry_msgs/WrenchStamped", "the human's wrench on the payload"),
    (CONFIG, "std_msgs/String", "the resolved configuration as YAML, once (latched)"),
)  # type: Tuple[Tuple[str, str, str], ...]

LATCHED = frozenset([CONFIG])

# The joints of sensor_msgs/JointState, in this order, each prefixed with the robot's namespace.
JOINTS = ("theta1", "theta2", "theta3", "phi1", "phi2", "phi3", "alpha_x", "alpha_y", "alpha_z")

_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")


class TopicError(OmnidError):
    """A robot name that cannot be a ROS namespace, or a topic that the session does not have."""


@dataclass(frozen=True)
class Topic:
    """name: resolved topic name; msgtype: ROS 1 type name; robot: the robot's namespace, None
    for the session-wide topics; latched: published once and latched (the configuration)."""

    name: str
    msgtype: str
    robot: Optional[str]
    description: str
    latched: bool = False

    @property
    def typename(self) -> str:
        """The type name as rosbags spells it: ``omnid/msg/DeltaRawTelemetry``."""
        return rosbags_typename(self.msgtype)


def rosbags_typename(msgtype: str) -> str:
    """``pkg/Name`` (ROS 1) -> ``pkg/msg/Name`` (rosbags); a name already in that form is kept."""
    parts = msgtype.split("/")
    if len(parts) == 2:
        return "%s/msg/%s" % (parts[0], parts[1])
    return msgtype


def check_robot(robot: str) -> str:
    """The robot's namespace, as given, if it is one ROS name segment (no slashes)."""
    if not isinstance(robot, str) or not _NAME.match(robot):
        raise TopicError("robot: expected a ROS namespace such as 'omnid1' (a letter, then "
                         "letters, digits or '_'), got %r" % (robot,))
    return robot


def robot_names(n: int) -> List[str]:
    """The namespaces of n robots: omnid1 .. omnidN."""
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise TopicError("robots: expected a count >= 0, got %r" % (n,))
    return ["%s%d" % (ROBOT_PREFIX, i) for i in range(1, n + 1)]


def robot_topic(robot: str, relative: str) -> str:
    """The resolved name of a robot's topic: robot_topic('omnid1', 'delta/raw') -> /omnid1/delta/raw."""
    return "/%s/%s" % (check_robot(robot), relative)


def frame(robot: str, name: str) -> str:
    """A robot's frame id (REP 103, no leading slash): frame('omnid1', 'base_link')."""
    return "%s/%s" % (check_robot(robot), name)


def joint_names(robot: str) -> List[str]:
    """The JointState names of a robot: omnidN/theta1..3, phi1..3, alpha_x, alpha_y, alpha_z."""
    return [frame(robot, j) for j in JOINTS]


def _robots(robots: Union[int, Sequence[str]]) -> List[str]:
    names = robot_names(robots) if isinstance(robots, int) else list(robots)
    for r in names:
        check_robot(r)
    if len(set(names)) != len(names):
        raise TopicError("robots: expected distinct names, got %r" % (names,))
    return names


def session_topics(robots: Union[int, Sequence[str]]) -> List[Topic]:
    """Every topic of a session of these robots (a count n means omnid1 .. omnidN): each robot's
    topics, robot by robot in ROBOT_TOPICS' order, then the session-wide ones."""
    out = []  # type: List[Topic]
    for robot in _robots(robots):
        for relative, msgtype, description in ROBOT_TOPICS:
            out.append(Topic(robot_topic(robot, relative), msgtype, robot, description))
    for name, msgtype, description in GLOBAL_TOPICS:
        out.append(Topic(name, msgtype, None, description, name in LATCHED))
    return out
