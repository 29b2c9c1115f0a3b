"""Record a session into a ROS 1 bag, and read one back, with rosbags (no rospy).

The bag is an ordinary ROS 1 bag (format 2.0): ``rosbag info`` describes it and ``rosbag.Bag``
reads it. Each connection carries its message definition, so ROS can decode the omnid types even
where the package's messages are not built. The topics and types are those of
:mod:`omnid.bag.topics`.

Times are seconds (float) on the caller's clock. Each record's time becomes both its header
stamp and its record time in the bag (integer ns, rounded to the nearest ns). Near the Unix epoch
of today a float second has a resolution of about 0.24 us, so wall-clock times round-trip to
within a microsecond, and times counted from the start of a session round-trip exactly to the ns.
``header.seq`` counts the records of each topic from 1, as rospy's publishers do.

Failures are never silent. Some records cannot be written: a wrong shape, an integer outside its
field's range, a robot the recorder was not given, a time before the topic's last record, a
closed bag, an I/O error. Each is counted in ``failures`` under its topic, and
:class:`BagRecordError` is raised, chained to the cause. The recorder stays usable: a record is
built and serialised before any of it reaches the bag, so a bad value leaves nothing half-written. Floating-point values are recorded as given, NaN included,
because a recording has to show what happened.
"""
import json
import math
import numbers
import threading
from collections import Counter
from pathlib import Path
from typing import (
    Any,
    Callable,
    Dict,
    Iterable,
    Iterator,
    List,
    NamedTuple,
    Optional,
    Sequence,
    Tuple,
    Union,
)

import numpy as np
from rosbags.rosbag1 import Reader, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from omnid.bag import fields as F
from omnid.bag import topics as T
from omnid.bag.fields import (
    BagRecordError,
    check_flag,
    check_real,
    check_reals,
    check_text,
    check_uint,
)
from omnid.control.arm_controller import TERMS
from omnid.errors import OmnidError

PathLike = Union[str, Path]

_PACKAGE = "omnid"
_NS_PER_S = 10 ** 9
_MAX_SECONDS = 2 ** 32  # ROS 1 time: uint32 seconds


TERM_FIELDS = TERMS
"""DeltaCommandRecord's f_com terms: omnid.control.arm_controller.TERMS, in that order."""


def _constant(fields: Dict[str, Any]) -> Callable[[], Dict[str, Any]]:
    """``fields`` as the builder record_fields calls (the arm tick's are built already)."""
    return lambda: fields

class BagReadError(OmnidError):
    """A bag that cannot be read with this package's message types."""


# --- message types ------------------------------------------------------------------------------

def package_msg_dir() -> Path:
    """The package's msg/ directory, found from this module's path. In the source tree (which is
    also what the devel space runs) it is <root>/msg next to src/. In an install space it is
    <prefix>/share/omnid/msg, next to lib/python3/dist-packages/omnid."""
    here = Path(__file__).resolve()
    candidates = [here.parents[3] / "msg", here.parents[5] / "share" / _PACKAGE / "msg"]
    for c in candidates:
        if (c / "DeltaRawTelemetry.msg").is_file():
            return c
    raise BagReadError("omnid's message files not found: looked for DeltaRawTelemetry.msg in %s"
                       % ", ".join(str(c) for c in candidates))


def make_typestore(msg_dir: Optional[PathLike] = None) -> Any:
    """A rosbags ROS 1 Noetic typestore with every omnid/msg/*.msg type registered."""
    directory = Path(msg_dir) if msg_dir is not None else package_msg_dir()
    store = get_typestore(Stores.ROS1_NOETIC)
    types = {}  # type: Dict[str, Any]
    for path in sorted(directory.glob("*.msg")):
        types.update(get_types_from_msg(path.read_text(encoding="utf-8"),
                                        "%s/msg/%s" % (_PACKAGE, path.stem)))
    if not types:
        raise BagReadError("no message files in %s" % directory)
    store.register(types)
    return store


# --- time and value checks ----------------------------------------------------------------------

def to_ns(t: float) -> int:
    """Seconds (float) -> integer ns, rounded to the nearest ns. ROS 1 time: 0 <= t < 2^32 s."""
    if isinstance(t, bool) or not isinstance(t, numbers.Real) or not math.isfinite(t):
        raise BagRecordError("t: expected finite seconds, got %r" % (t,))
    if not 0 <= t < _MAX_SECONDS:
        raise BagRecordError("t: expected 0 <= t < 2^32 s (ROS 1 time), got %r" % (t,))
    t = float(t)
    sec = math.floor(t)
    ns = sec * _NS_PER_S + int(round((t - sec) * _NS_PER_S))  # t - sec is exact
    return min(ns, _MAX_SECONDS * _NS_PER_S - 1)


def to_seconds(ns: int) -> float:
    """Integer ns -> seconds, the float nearest to the exact value."""
    return ns / _NS_PER_S


# --- the recorder -------------------------------------------------------------------------------

class BagRecorder:
    """Writes one session's records to a new ROS 1 bag at ``path`` (an existing file is never
    overwritten). ``robots``: the robots' namespaces (``['omnid1', 'omnid2']``). Each record
    method takes the time ``t`` (s), then the robot where the topic is per robot.

    Each topic's records must come in time order (equal times allowed); the topics may
    interleave in any order. ROS's rosbag expects it: it reads a connection's index as sorted, and
    rosbags' writer keeps the order it is given. ``chunk_size``: bytes of records per chunk.

    A connection is added the first time its topic is written, so the bag lists the topics that
    have records. ``counts`` and ``failures`` are copies of the per-topic tallies. Safe to use from
    several threads (one lock). ``close()`` writes the bag's index. Leaving the ``with`` block
    closes the bag too, even on an exception, so everything recorded until then is kept.
    """

    def __init__(self, path: PathLike, robots: Sequence[str], chunk_size: int = 1 << 20,
                 msg_dir: Optional[PathLike] = None) -> None:
        self.path = Path(path)
        if isinstance(robots, str):
            raise T.TopicError("robots: expected a list of namespaces, got the string %r" % robots)
        topics = T.session_topics(list(robots))
        self.robots = list(robots)  # type: List[str]
        self._topics = {t.name: t for t in topics}  # type: Dict[str, T.Topic]
        self._typestore = make_typestore(msg_dir)
        self._types = self._typestore.types
        self._lock = threading.Lock()
        self._counts = Counter()  # type: Counter
        self._failures = Counter()  # type: Counter
        self._connections = {}  # type: Dict[str, Any]
        self._last_ns = {}  # type: Dict[str, int]
        self.last_error = ""
        if self.path.exists():
            raise BagRecordError("%s exists already: a bag is never overwritten" % self.path)
        if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
            raise BagRecordError("chunk_size: expected bytes >= 1, got %r" % (chunk_size,))
        self._writer = Writer(self.path)
        self._writer.chunk_threshold = chunk_size
        self._writer.open()
        self._closed = False

    # --- bookkeeping ---

    @property
    def counts(self) -> Dict[str, int]:
        """Records written, per topic."""
        with self._lock:
            return dict(self._counts)

    @property
    def failures(self) -> Dict[str, int]:
        """Records that could not be written, per topic (each also raised BagRecordError)."""
        with self._lock:
            return dict(self._failures)

    @property
    def closed(self) -> bool:
        return self._closed

    def topics(self) -> List[T.Topic]:
        """The topics this session may record (whether written yet or not)."""
        return list(self._topics.values())

    def summary(self) -> str:
        counts, failures = self.counts, self.failures
        return "%s: %d records on %d topics, %d failed" % (
            self.path, sum(counts.values()), len(counts), sum(failures.values()))

    # --- writing ---

    def _header(self, seq: int, ns: int, frame_id: str) -> Any:
        time = self._types["builtin_interfaces/msg/Time"](sec=ns // _NS_PER_S,
                                                           nanosec=ns % _NS_PER_S)
        return self._types["std_msgs/msg/Header"](seq=seq, stamp=time, frame_id=frame_id)

    def _connection(self, topic: T.Topic) -> Any:
        conn = self._connections.get(topic.name)
        if conn is None:
            conn = self._writer.add_connection(topic.name, topic.typename,
                                               typestore=self._typestore,
                                               latching=1 if topic.latched else None)
            self._connections[topic.name] = conn
        return conn

    def _record(self, name: Callable[[], str], t: float, build: Callable[[int, int], Any]) -> None:
        """Write one record: name() gives the topic, build(seq, ns) the message. Any failure is
        counted under the topic name (a robot not given to the recorder too) and raised."""
        with self._lock:
            key = "?"  # a name() that fails is counted here
            try:
                key = name()
                topic = self._topics.get(key)
                if topic is None:
                    raise BagRecordError("not a topic of this session (robots %s)"
                                         % (", ".join(self.robots) or "none"))
                if self._closed:
                    raise BagRecordError("the bag %s is closed" % self.path)
                if topic.latched and self._counts[key]:
                    raise BagRecordError("it is recorded once per session, and was already")
                ns = to_ns(t)
                last = self._last_ns.get(key)
                if last is not None and ns < last:
                    raise BagRecordError("earlier than this topic's last record (t=%r): a topic's "
                                         "records must come in time order" % to_seconds(last))
                msg = build(self._counts[key] + 1, ns)
                data = self._typestore.serialize_ros1(msg, topic.typename)
                self._writer.write(self._connection(topic), ns, bytes(data))
            except Exception as e:
                self._failures[key] += 1
                self.last_error = "%s at t=%r: %s" % (key, t, e)
                raise BagRecordError(self.last_error) from e
            self._counts[key] += 1
            self._last_ns[key] = ns

    @staticmethod
    def _robot_topic(robot: str, relative: str) -> Callable[[], str]:
        # Not checked here: a robot not given to the recorder names no topic of the session.
        return lambda: "/%s/%s" % (robot, relative)

    def raw_telemetry(self, t: float, robot: str, proximal_ticks: Sequence[int],
                      actuator_ticks: Sequence[int], gimbal_ticks: Sequence[int],
                      joint_torques: Sequence[float], status: int, applied_sequence: int,
                      firmware_time_us: int, poll_sequence: int = 0, tick: int = 0) -> None:
        """omnid/DeltaRawTelemetry (omnid.bag.fields.raw_fields) from its fields."""
        fields = {"proximal_ticks": proximal_ticks, "actuator_ticks": actuator_ticks,
                  "gimbal_ticks": gimbal_ticks, "joint_torques": joint_torques,
                  "status": status, "applied_sequence": applied_sequence,
                  "firmware_time_us": firmware_time_us, "poll_sequence": poll_sequence,
                  "tick": tick}
        self.record_fields(t, robot, T.DELTA_RAW, lambda: fields)

    def raw_telemetry_of(self, t: float, robot: str, telemetry: Any, tick: int = 0) -> None:
        """raw_telemetry from an omnid.link.messages.DeltaTelemetry (or anything with its fields;
        one without poll_sequence records 0)."""
        self.record_fields(t, robot, T.DELTA_RAW, lambda: F.raw_fields(telemetry, tick))

    def command(self, t: float, robot: str, mode: Any, torques: Sequence[float],
                release_brakes: bool, f_com: Sequence[float], reason: str, sequence: int,
                tick: int = 0, terms: Optional[Sequence[Sequence[float]]] = None) -> None:
        """omnid/DeltaCommandRecord (omnid.bag.fields.command_fields)."""
        self.record_fields(t, robot, T.DELTA_COMMAND, lambda: F.command_fields(
            mode, torques, release_brakes, f_com, reason, sequence, tick, terms))

    def command_of(self, t: float, robot: str, command: Any, sequence: int, tick: int = 0,
                   terms: Optional[Sequence[Sequence[float]]] = None) -> None:
        """command from an omnid.control.types.ArmCommand and its link sequence number."""
        self.command(t, robot, command.mode, command.torques, command.release_brakes,
                     command.f_com, command.reason, sequence, tick, terms)

    def link(self, t: float, robot: str, state: Any, missed: int, attempts: int,
             error: str = "", tick: int = 0, tick_time: float = 0.0, fresh: bool = True,
             telemetry_age: Optional[float] = 0.0) -> None:
        """omnid/LinkRecord (omnid.bag.fields.link_fields)."""
        self.record_fields(t, robot, T.DELTA_LINK, lambda: F.link_fields(
            state, missed, attempts, error, tick, tick_time, fresh, telemetry_age))

    def joint_states(self, t: float, robot: str, theta: Sequence[float], phi: Sequence[float],
                     alpha: Sequence[float], torques: Sequence[float]) -> None:
        """sensor_msgs/JointState: positions theta (3,), phi (3,), alpha (x, y, z) rad; efforts: the
        SEA torques (3,) Nm on theta_i and on phi_i (a spring carries the same torque at both
        ends), 0 on the passive gimbal joints. No velocities (the field stays empty)."""
        def build(seq: int, ns: int) -> Any:
            tau = check_reals(torques, 3, "torques")
            position = np.concatenate([check_reals(theta, 3, "theta"), check_reals(phi, 3, "phi"),
                                       check_reals(alpha, 3, "alpha")])
            return self._types["sensor_msgs/msg/JointState"](
                header=self._header(seq, ns, ""), name=T.joint_names(robot), position=position,
                velocity=np.zeros(0, dtype=np.float64),
                effort=np.concatenate([tau, tau, np.zeros(3, dtype=np.float64)]))
        self._record(self._robot_topic(robot, T.JOINT_STATES), t, build)

    def _wrench(self, seq: int, ns: int, frame_id: str, force: Sequence[float],
                torque: Sequence[float]) -> Any:
        return self._types["geometry_msgs/msg/WrenchStamped"](
            header=self._header(seq, ns, frame_id),
            wrench=self._types["geometry_msgs/msg/Wrench"](
                force=self._vector3(force, "f"), torque=self._vector3(torque, "torque")))

    def _vector3(self, values: Sequence[float], what: str) -> Any:
        x, y, z = check_reals(values, 3, what).tolist()
        return self._types["geometry_msgs/msg/Vector3"](x=x, y=y, z=z)

    def wrench(self, t: float, robot: str, f: Sequence[float]) -> None:
        """geometry_msgs/WrenchStamped: the wrist force estimate f (3,) N, the force on the payload
        in omnidN/delta_base axes; torque 0 (the gimbal transmits none)."""
        self._record(self._robot_topic(robot, T.DELTA_WRENCH), t,
                     lambda seq, ns: self._wrench(seq, ns, T.frame(robot, "delta_base"), f,
                                                  (0.0, 0.0, 0.0)))

    def _twist(self, vx: float, vy: float, wz: float) -> Any:
        return self._types["geometry_msgs/msg/Twist"](
            linear=self._vector3((vx, vy, 0.0), "v"), angular=self._vector3((0.0, 0.0, wz), "w"))

    def twist(self, t: float, robot: str, vx: float, vy: float, wz: float) -> None:
        """geometry_msgs/Twist on base/cmd_vel: v_x, v_y m/s, omega_z rad/s in base_link. The
        message has no header: t is the record time only."""
        self._record(self._robot_topic(robot, T.BASE_CMD_VEL), t,
                     lambda seq, ns: self._twist(vx, vy, wz))

    def odom(self, t: float, robot: str, x: float, y: float, yaw: float, vx: float, vy: float,
             wz: float) -> None:
        """nav_msgs/Odometry: pose (x, y m, yaw rad) of omnidN/base_link in omnidN/odom; twist
        (v_x, v_y m/s, omega_z rad/s) in base_link (REP 105). Covariances 0 (not estimated)."""
        def build(seq: int, ns: int) -> Any:
            ty = self._types
            half = check_real(yaw, "yaw") / 2.0
            pose = ty["geometry_msgs/msg/Pose"](
                position=self._point((x, y, 0.0), "position"),
                orientation=ty["geometry_msgs/msg/Quaternion"](
                    x=0.0, y=0.0, z=math.sin(half), w=math.cos(half)))
            return ty["nav_msgs/msg/Odometry"](
                header=self._header(seq, ns, T.frame(robot, "odom")),
                child_frame_id=T.frame(robot, "base_link"),
                pose=ty["geometry_msgs/msg/PoseWithCovariance"](
                    pose=pose, covariance=np.zeros(36, dtype=np.float64)),
                twist=ty["geometry_msgs/msg/TwistWithCovariance"](
                    twist=self._twist(vx, vy, wz), covariance=np.zeros(36, dtype=np.float64)))
        self._record(self._robot_topic(robot, T.ODOM), t, build)

    def _point(self, values: Sequence[float], what: str) -> Any:
        x, y, z = check_reals(values, 3, what).tolist()
        return self._types["geometry_msgs/msg/Point"](x=x, y=y, z=z)

    def _string(self, text: str, what: str) -> Any:
        return self._types["std_msgs/msg/String"](data=check_text(text, what))

    def mode_request(self, t: float, robot: str, mode: str, tick: int = 0,
                     accepted: bool = True, reason: str = "") -> None:
        """omnid/ModeRequestRecord (omnid.bag.fields.request_fields)."""
        self.record_fields(t, robot, T.MODE_REQUEST, lambda: F.request_fields(
            tick, mode, accepted, reason))

    def calibration_step(self, t: float, robot: str, step: Any) -> None:
        """omnid/CalibrationStep on delta/calibration (omnid.bag.fields.calibration_fields)."""
        self.record_fields(t, robot, T.DELTA_CALIBRATION, lambda: F.calibration_fields(step))

    def controller_snapshot(self, t: float, robot: str, controller: str, state: Any,
                            tick: int) -> None:
        """omnid/ControllerSnapshot on delta/snapshot: a controller's ``snapshot()`` dict (or its
        JSON text), ``controller`` one of topics.SNAPSHOT_CONTROLLERS ('arm', 'recenter'), taken
        before control tick ``tick``. The dict is written as JSON, keys sorted, every float exactly
        (non-finite ones as NaN and Infinity, which Python's json reads back)."""
        self._controller_snapshot(t, robot, controller, lambda: state, tick)

    def controller_snapshot_of(self, t: float, robot: str, controller: str, obj: Any,
                               tick: int) -> None:
        """controller_snapshot of ``obj.snapshot()`` (an ArmController or a Recenterer); an error
        of snapshot() is this record's failure, counted like any other."""
        self._controller_snapshot(t, robot, controller, lambda: obj.snapshot(), tick)

    def arm_input(self, t: float, robot: str, tick: int, kind: str, data: Dict[str, Any],
                  accepted: bool, reason: str) -> None:
        """omnid/ArmInputRecord on delta/input (omnid.bag.fields.input_fields)."""
        self.record_fields(t, robot, T.DELTA_INPUT, lambda: F.input_fields(
            tick, kind, data, accepted, reason))

    def gains_record(self, t: float, robot: str, controller: str, tick: int,
                     changes: Dict[str, float], accepted: bool, reason: str,
                     gains: Dict[str, float]) -> None:
        """omnid/GainsRecord on delta/gains (controller 'arm') or base/gains ('recenter')
        (omnid.bag.fields.gains_fields)."""
        topic = T.DELTA_GAINS if controller == "arm" else T.BASE_GAINS
        self.record_fields(t, robot, topic, lambda: F.gains_fields(
            controller, tick, changes, accepted, reason, gains))

    def base_tick(self, t: float, robot: str, tick: int, tick_time: float, link_state: Any,
                  fresh: bool, source: str, wrist: Optional[Sequence[Any]],
                  cmd_vel: Optional[Sequence[float]], pose: Sequence[float],
                  twist: Sequence[float], reason: str,
                  odom_twist: Sequence[float] = (0.0, 0.0, 0.0),
                  teleop: Optional[Sequence[float]] = None,
                  arm: Tuple[str, float] = ("", math.nan), teleop_status: str = "") -> None:
        """omnid/BaseTickRecord on base/tick: one base tick (omnid.driver.base.BaseTick) with its
        inputs: wrist (t, dx, dy, alpha_z, compliant) or None, cmd_vel (t, vx, vy, wz) or None,
        teleop (t, vx, vy, wz) or None, the arm's (mode, load N)."""
        def build(seq: int, ns: int) -> Any:
            w = list(wrist) if wrist is not None else None
            c = list(cmd_vel) if cmd_vel is not None else None
            tp = list(teleop) if teleop is not None else None
            load = float(arm[1])
            return self._types["omnid/msg/BaseTickRecord"](
                header=self._header(seq, ns, ""), tick=check_uint(tick, 32, "tick"),
                tick_time=check_real(tick_time, "tick_time"), link_state=check_text(link_state, "state"),
                fresh=check_flag(fresh, "fresh"), source=check_text(source, "source"),
                has_wrist=w is not None, wrist_time=check_real(w[0], "wrist") if w else 0.0,
                wrist=check_reals(w[1:4] if w else (0.0, 0.0, 0.0), 3, "wrist"),
                compliant=check_flag(bool(w[4]), "compliant") if w else False,
                has_cmd_vel=c is not None, cmd_vel_time=check_real(c[0], "cmd_vel") if c else 0.0,
                cmd_vel=check_reals(c[1:4] if c else (0.0, 0.0, 0.0), 3, "cmd_vel"),
                pose=check_reals(pose, 3, "pose"), odom_twist=check_reals(odom_twist, 3, "odom_twist"),
                twist=check_reals(twist, 3, "twist"), reason=check_text(reason, "reason"),
                arm_mode=check_text(arm[0], "arm_mode"),
                arm_load=check_real(load, "arm_load") if math.isfinite(load) else math.nan,
                has_teleop=tp is not None, teleop_time=check_real(tp[0], "teleop") if tp else 0.0,
                teleop=check_reals(tp[1:4] if tp else (0.0, 0.0, 0.0), 3, "teleop"),
                teleop_status=check_text(teleop_status, "teleop_status"))
        self._record(self._robot_topic(robot, T.BASE_TICK), t, build)

    def base_snapshot(self, t: float, robot: str, state: Any, tick: int) -> None:
        """omnid/ControllerSnapshot on base/snapshot: the base node's Recenterer state."""
        self._controller_snapshot(t, robot, "recenter", lambda: state, tick, T.BASE_SNAPSHOT)

    def _controller_snapshot(self, t: float, robot: str, controller: str,
                             get_state: Callable[[], Any], tick: int,
                             topic: str = T.SNAPSHOT) -> None:
        self.record_fields(t, robot, topic, lambda: F.snapshot_fields(
            controller, tick, get_state()))

    def record_fields(self, t: float, robot: str, relative: str,
                      fields: Callable[[], Dict[str, Any]]) -> None:
        """One record of robot ``robot``'s topic ``relative`` (omnid.bag.topics) from the
        fields ``fields()`` gives (omnid.bag.fields: the node's too), each checked against the
        record type's SPEC; a failure, the fields' own included, is this record's, counted."""
        topic = "/%s/%s" % (robot, relative)

        def build(seq: int, ns: int) -> Any:
            typename = self._topics[topic].typename
            return self._types[typename](header=self._header(seq, ns, ""),
                                         **F.checked(typename, fields()))
        self._record(lambda: topic, t, build)

    def arm_tick(self, t: float, robot: str, tick: Any, sequence: int, attempts: int,
                 error: str = "") -> None:
        """Every record of one arm tick (an omnid.driver.arm.ArmTick), as the Delta node
        publishes them (omnid.bag.fields.arm_tick_records)."""
        for relative, fields in F.arm_tick_records(tick, sequence, attempts, error):
            self.record_fields(t, robot, relative, _constant(fields))

    def payload_truth(self, t: float, position: Sequence[float],
                      quaternion_xyzw: Sequence[float], frame_id: str = T.WORLD_FRAME) -> None:
        """geometry_msgs/PoseStamped: the simulator's payload pose, position (3,) m and orientation
        (x, y, z, w) in frame_id (recorded as given, not normalised)."""
        def build(seq: int, ns: int) -> Any:
            qx, qy, qz, qw = check_reals(quaternion_xyzw, 4, "quaternion_xyzw").tolist()
            return self._types["geometry_msgs/msg/PoseStamped"](
                header=self._header(seq, ns, check_text(frame_id, "frame_id")),
                pose=self._types["geometry_msgs/msg/Pose"](
                    position=self._point(position, "position"),
                    orientation=self._types["geometry_msgs/msg/Quaternion"](
                        x=qx, y=qy, z=qz, w=qw)))
        self._record(lambda: T.PAYLOAD_TRUTH, t, build)

    def human_wrench(self, t: float, f: Sequence[float], torque: Sequence[float],
                     frame_id: str = T.WORLD_FRAME) -> None:
        """geometry_msgs/WrenchStamped: the human's force (3,) N and torque (3,) Nm on the payload,
        in frame_id axes."""
        self._record(lambda: T.HUMAN_WRENCH, t,
                     lambda seq, ns: self._wrench(seq, ns, check_text(frame_id, "frame_id"), f, torque))

    def config(self, t: float, yaml_text: str) -> None:
        """std_msgs/String on /omnid/config (latched): the resolved configuration as YAML. Once per
        bag: a second call is a failure."""
        self._record(lambda: T.CONFIG, t, lambda seq, ns: self._string(yaml_text, "yaml_text"))

    # --- closing ---

    def close(self) -> None:
        """Write the index and close the file (a second call does nothing)."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            try:
                self._writer.close()
            except Exception as e:
                self.last_error = "closing %s: %s" % (self.path, e)
                raise BagRecordError(self.last_error) from e

    def __enter__(self) -> "BagRecorder":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# --- reading ------------------------------------------------------------------------------------

class BagMessage(NamedTuple):
    """One record read back: topic, record time t (s), the message (a rosbags dataclass)."""

    topic: str
    t: float
    message: Any


def _msgdef_text(connection: Any) -> str:
    msgdef = connection.msgdef  # rosbags 0.9: str; 0.10 and later: MessageDefinition(format, data)
    return getattr(msgdef, "data", msgdef)


def _older_definition(store: Any, c: Any) -> Optional[Dict[str, Any]]:
    """The bag's definition of ``c``'s type when it is the package's with fields missing at the
    end (recorded before fields were appended: its messages read with it, the new fields absent),
    else None."""
    try:
        old = get_types_from_msg(_msgdef_text(c), c.msgtype)
        new = get_types_from_msg(store.generate_msgdef(c.msgtype)[0], c.msgtype)
    except Exception:  # (a definition rosbags cannot parse: not an older one of ours)
        return None
    if set(old) != set(new):
        return None
    for name in old:
        (oc, of), (nc, nf) = old[name][:2], new[name][:2]
        if name != c.msgtype and (oc, of) != (nc, nf):
            return None
        if name == c.msgtype and not (oc == nc and len(of) < len(nf) and list(nf[:len(of)]) == list(of)):
            return None
    return old


def checked_connections(reader: Any, store: Any, path: PathLike, wanted: Optional[set],
                        missing_ok: bool = False,
                        aliases: Optional[Dict[str, str]] = None) -> List[Any]:
    """The open bag's connections of the ``wanted`` topics (None: all), their types registered
    in ``store`` (a type this package does not define: with the bag's own definition), and every
    one checked: a definition that differs from the package's (its md5sum) raises BagReadError,
    as does a wanted topic that is missing (unless ``missing_ok``) — except an older definition
    of the package's own type, the same fields with newer ones appended since: given
    ``aliases``, it is registered under its own name, put in ``aliases`` (topic -> the type name
    to deserialise it with), and its messages lack the new fields (readers default them)."""
    connections = [c for c in reader.connections if wanted is None or c.topic in wanted]
    if wanted is not None and not missing_ok:
        missing = wanted - {c.topic for c in connections}
        if missing:
            raise BagReadError("%s has no topic %s" % (path, ", ".join(sorted(missing))))
    unknown = {}  # type: Dict[str, Any]
    for c in connections:
        if c.msgtype not in store.types and c.msgtype not in unknown:
            unknown.update(get_types_from_msg(_msgdef_text(c), c.msgtype))
    if unknown:
        store.register(unknown)
    for c in connections:
        md5 = store.generate_msgdef(c.msgtype)[1]
        if md5 != c.digest and aliases is not None:
            old = _older_definition(store, c)
            if old is not None:
                alias = "%s_%s" % (c.msgtype, c.digest[:8])  # (a valid, distinct type name)
                if alias not in store.types:
                    store.register({alias: old[c.msgtype]})
                aliases[c.topic] = alias
                continue
        if md5 != c.digest:
            raise BagReadError("%s: %s in %s has md5sum %s, this package's %s has %s: the bag "
                               "was recorded with another definition"
                               % (c.topic, c.msgtype, path, c.digest, c.msgtype, md5))
    return connections


def read_bag(path: PathLike, topics: Optional[Iterable[str]] = None,
             msg_dir: Optional[PathLike] = None,
             missing_ok: bool = False) -> Iterator[BagMessage]:
    """Every record of the bag (or of ``topics``) in time order (records of equal time: in
    connection order), deserialised with the package's types. A type this package does not
    define is read with the definition the bag carries. A type whose definition in the bag differs
    from the package's (its md5sum differs) raises BagReadError rather than being misread.  A
    topic of ``topics`` the bag does not have raises BagReadError, unless ``missing_ok``."""
    store = make_typestore(msg_dir)
    wanted = None if topics is None else set(topics)
    aliases = {}  # type: Dict[str, str]
    with Reader(str(path)) as reader:
        connections = checked_connections(reader, store, path, wanted, missing_ok, aliases)
        if not connections:
            return
        for connection, ns, raw in reader.messages(connections=connections):
            yield BagMessage(connection.topic, to_seconds(ns), store.deserialize_ros1(
                raw, aliases.get(connection.topic, connection.msgtype)))


def snapshot_state(message: Any) -> Dict[str, Any]:
    """The snapshot dict of a delta/snapshot record (an omnid/ControllerSnapshot read back), ready
    for the controller's ``restore()``."""
    try:
        state = json.loads(message.state_json)
    except ValueError as e:
        raise BagReadError("ControllerSnapshot.state_json: not JSON: %s" % e) from e
    if not isinstance(state, dict):
        raise BagReadError("ControllerSnapshot.state_json: expected a JSON object, got %r"
                           % (state,))
    return state
