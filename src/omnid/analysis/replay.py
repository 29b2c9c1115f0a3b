"""Replay a recorded session through the controllers (``python3 -m omnid replay BAG``).

For each robot the bag holds what its Delta node's tick consumed and decided (omnid.bag.topics):
the raw telemetry, the link's view of the tick (state, fresh, the telemetry's age, the tick's
clock), the mode requests, set points, trajectories and retunes applied before the tick, the
command with its f_com terms, and the controllers' snapshots; and its configuration (a node's
latched ``~config``, or the simulator's ``/omnid/config``).  Every record names its tick, so a
bag from ``rosbag record`` (stamped when received) replays the same as one the batch simulator
wrote.

A robot's replay starts from the first arm snapshot in the bag: a fresh ArmController of the
recorded configuration ``restore()``s it (its driver refusing every torque mode when the node's
did: the ``torque_refusal`` of its settled ``~config``), and then for each tick from there the
tick's recorded inputs go through the Delta node's own driver (omnid.driver.arm.ArmDriver: the
inputs, then the
mode requests, then the retunes, then the step), and its command is compared with the recorded
one.  Missed ticks and link faults are inputs like any other (a stale tick replays with the last
fresh telemetry and the recorded age); only a gap in the record itself (a tick with no link
record, a fresh tick with no telemetry) ends that robot's replay, with the reason.  A bag of the
bag with base ticks (base/tick, base/snapshot: the base node's, or the batch simulator's bases,
which run the same driver) also replays each base's twists through omnid.driver.base.BaseDriver
from its first Recenterer snapshot; an older batch bag replays them with omnid.sim.team.
recenter_twist from the arm's recenter snapshot; a bag without either has ``max_twist_diff``
None.

Result per robot: ticks replayed, the largest torque (Nm) and twist differences, the first tick
that differs beyond the tolerance and which term of f_com differs most there (or ``mode``, or
``limits`` when every term agrees and the shaped torques do not).  ``ReplayError`` is an
unusable bag: missing topics or configuration, an unreadable or truncated file.
"""
import bisect
import dataclasses
import json
import math
import os
from typing import Any, Dict, Iterator, List, Optional, Tuple

from omnid.bag import topics as T
from omnid.bag.chunks import open_bag
from omnid.bag.fast import READERS
from omnid.config import (
    SCHEMA_KEYS,
    ConfigError,
    default_config_dir,
    load_payload,
    load_robot_config,
    payload_from_dict,
    robot_config_from_dict,
    robot_config_with_calibration,
)
from omnid.control.arm_controller import TERMS, ZERO_TERMS, Mode
from omnid.control.base_trajectory import BaseTrajectoryTracker
from omnid.control.recenter import Recenterer
from omnid.driver.arm import INPUT_KINDS, ArmDriver, robot_arm_controller
from omnid.driver.base import BaseDriver
from omnid.errors import OmnidError, one_line, unreadable
from omnid.link.messages import DeltaTelemetry
from omnid.link.poller import LinkState, TickInput
from omnid.model.mecanum import Pose2D
from omnid.sim.rigid import vec3
from omnid.sim.team import recenter_twist
from omnid.snapshot import SnapshotError
from omnid.validate import finite_numbers
from omnid.yamlfile import YamlFileError, loads

__all__ = ["ReplayError", "replay", "replay_robot", "format_result", "read_records",
           "robot_setup", "robot_index", "telemetry_of", "tick_rate", "torque_refusal"]

DEFAULT_TOLERANCE = 1e-9


class ReplayError(OmnidError):
    """A bag that cannot be replayed; the message says why (one line)."""


class RecordedRobot:
    """One robot's records, by tick."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.link = {}  # type: Dict[int, Any]
        self.raw = {}  # type: Dict[int, Any]
        self.command = {}  # type: Dict[int, Any]
        self.command_ns = {}  # type: Dict[int, int]  # each command's record time (ns)
        self.requests = {}  # type: Dict[int, List[str]]
        self.inputs = {}  # type: Dict[int, List[Tuple[str, dict]]]
        self.retunes = {}  # type: Dict[int, List[dict]]
        self.snapshots = {}  # type: Dict[int, Dict[str, dict]]
        self.twist = {}  # type: Dict[int, Tuple[float, float, float]]
        self.config = None  # type: Optional[dict]
        self.base_config = None  # type: Optional[dict]
        self.base_tick = {}  # type: Dict[int, Any]  # base_node's ticks (its own numbering)
        self.base_snapshots = {}  # type: Dict[int, dict]
        self.base_retunes = {}  # type: Dict[int, List[dict]]
        self.calibration = {}  # type: Dict[int, Any]  # the robot calibration routine's ticks
        self.runs = 1  # the node's runs in the bag (a restart starts another: RUN_STRIDE)
        self.configs = []  # type: List[Tuple[int, dict]]  # each delta_node/config: (ns, it)
        # why the node's driver refused every torque mode, by run (its settled ~config's
        # torque_refusal; a run without one: torque_refusal())
        self.torque_refusals = {}  # type: Dict[int, str]


def read_records(path: str, only: Optional[str] = None
                 ) -> Tuple[Dict[str, RecordedRobot], Optional[dict]]:
    """Every robot's records by tick (or only robot ``only``'s) and the session's configuration,
    from a bag (calibrate and plot read bags through this too); a restarted node's runs apart
    (RUN_STRIDE)."""
    problem = unreadable(path, "bag")
    if problem:
        raise ReplayError("%s: %s" % (path, problem))
    robots = {}  # type: Dict[str, RecordedRobot]
    session = None
    try:
        where = {}  # type: Dict[str, Optional[Tuple[RecordedRobot, str]]]  # topic -> (robot, rel)
        pending = {}  # type: Dict[str, List[Tuple[str, int, Any]]]  # by robot
        for topic, ns, m in _messages(path, only):
            if topic == T.CONFIG:
                session = _yaml(m.data, topic)
                continue
            found = where.get(topic)
            if found is None and topic not in where:  # (None: a topic of no robot's)
                parts = topic.split("/")
                if len(parts) < 3 or not parts[1].startswith(T.ROBOT_PREFIX) \
                        or parts[1] == "omnid":
                    found = None
                else:
                    r = robots.get(parts[1])
                    if r is None:
                        r = robots[parts[1]] = RecordedRobot(parts[1])
                    found = (r, "/".join(parts[2:]))
                where[topic] = found
            if found is None:
                continue
            r, rel = found
            if rel == "delta_node/config":
                r.config = _yaml(m.data, topic)
                r.configs.append((ns, r.config))
            elif rel == "base_node/config":
                r.base_config = _yaml(m.data, topic)
            elif rel == T.BASE_CMD_VEL:
                # the batch simulator's records are at t = tick / 100 s exactly
                r.twist[int(round(ns * 1e-7))] = (m.linear.x, m.linear.y, m.angular.z)
            else:  # filed by run once every link record is read (_file_runs)
                pending.setdefault(r.name, []).append((rel, ns, m))
        for r in robots.values():
            _file_runs(r, pending.get(r.name, []))
    except ReplayError:
        raise
    except Exception as e:  # rosbags' reader errors, a truncated chunk, a bad definition
        raise ReplayError("%s: cannot read the bag: %s" % (path, one_line(e)))
    return robots, session


RUN_STRIDE = 10 ** 9
"""A restarted node numbers its ticks from the start again: the records of its run k (0-based,
in the order recorded) are keyed ``k * RUN_STRIDE + tick`` (run 1's tick 153 is 1000000153), so
no run's records overwrite another's and a replay sees each run apart."""


def run_tick(key: int) -> Tuple[int, int]:
    """(run, tick) of a record key."""
    return key // RUN_STRIDE, key % RUN_STRIDE


def tick_name(key: int) -> str:
    """A record key as a person reads it: "tick 153", or "run 2 tick 153" after a restart."""
    run, tick = run_tick(key)
    return "tick %d" % tick if run == 0 else "run %d tick %d" % (run + 1, tick)


def torque_refusal(robot: RecordedRobot, run: int = 0) -> str:
    """Why the node's driver refused every torque mode in run ``run`` ('' for none): the
    ``torque_refusal`` of the ~config delta_node re-publishes once its first fresh tick settled
    it (a real port without a calibration: every torque mode refused), that run's, else the
    robot's last config's; a bag from before it has none: ''."""
    if run in robot.torque_refusals:
        return robot.torque_refusals[run]
    return str((robot.config or {}).get("torque_refusal") or "")


def _file_runs(r: RecordedRobot, records: List[Tuple[str, int, Any]]) -> None:
    """File a robot's per-tick records by run and tick.  The runs come from its link records
    (every tick has one), in the order recorded: a tick number lower than the one before starts
    a new run; a record of any topic belongs to the run its record time falls in (between one
    run's last link record and the next run's first)."""
    from omnid.bag.record import snapshot_state  # (rosbags)
    last_tick, last_ns = -1, 0
    bounds = []  # type: List[float]
    for rel, ns, m in records:
        if rel != T.DELTA_LINK:
            continue
        if m.tick < last_tick:
            bounds.append(0.5 * (last_ns + ns))
        last_tick, last_ns = m.tick, ns
    r.runs = len(bounds) + 1
    for ns, config in r.configs:  # each run's: the last that says (delta_node settles it)
        if "torque_refusal" in config:
            r.torque_refusals[bisect.bisect_right(bounds, ns)] = str(
                config["torque_refusal"] or "")
    for rel, ns, m in records:
        key = m.tick + RUN_STRIDE * bisect.bisect_right(bounds, ns) if bounds else m.tick
        if rel == T.DELTA_RAW:
            r.raw[key] = m
        elif rel == T.DELTA_COMMAND:
            r.command[key] = m
            r.command_ns[key] = ns
        elif rel == T.DELTA_LINK:
            r.link[key] = m
        elif rel == T.BASE_TICK:
            r.base_tick[key] = m
        elif rel == T.BASE_SNAPSHOT:
            r.base_snapshots[key] = snapshot_state(m)
        elif rel == T.BASE_GAINS:
            r.base_retunes.setdefault(key, []).append(json.loads(m.changes_json))
        elif rel == T.MODE_REQUEST:
            r.requests.setdefault(key, []).append(m.mode)
        elif rel == T.DELTA_INPUT:
            r.inputs.setdefault(key, []).append((m.kind, json.loads(m.data_json)))
        elif rel == T.DELTA_GAINS:
            r.retunes.setdefault(key, []).append(json.loads(m.changes_json))
        elif rel == T.SNAPSHOT:
            r.snapshots.setdefault(key, {})[m.controller] = snapshot_state(m)
        elif rel == T.DELTA_CALIBRATION:
            r.calibration[key] = m


_REPLAYED = ("delta_node/config", T.DELTA_LINK, T.DELTA_RAW, T.DELTA_COMMAND, T.MODE_REQUEST,
             T.DELTA_INPUT, T.DELTA_GAINS, T.SNAPSHOT, T.BASE_CMD_VEL, "base_node/config",
             T.BASE_TICK, T.BASE_SNAPSHOT, T.BASE_GAINS, T.DELTA_CALIBRATION)
"""The per-robot topics a replay reads (the rest of a bag is not deserialised)."""


def _replayed(topic: str, only: Optional[str] = None) -> bool:
    parts = topic.split("/", 2)
    return topic == T.CONFIG or (len(parts) == 3 and parts[1].startswith(T.ROBOT_PREFIX)
                                 and parts[1] != "omnid" and parts[2] in _REPLAYED
                                 and (only is None or parts[1] == only))


def _messages(path: str, only: Optional[str] = None) -> Iterator[Tuple[str, int, Any]]:
    """(topic, ns, message) of the replayed topics, each topic's in its own order (every record
    names its tick, so no merge into time order is needed): one pass over the file through
    omnid.bag.chunks where it takes the bag, else one connection after another through rosbags;
    the hot per-tick types decoded by omnid.bag.fast, the others by rosbags."""
    from rosbags.rosbag1 import Reader

    from omnid.bag.record import checked_connections, make_typestore
    store = make_typestore()
    aliases = {}  # type: Dict[str, str]  # (topics recorded with an older definition)

    def decode(c: Any, raw: bytes) -> Any:
        fast = None if c.topic in aliases else READERS.get(c.msgtype)
        return fast(raw) if fast is not None else store.deserialize_ros1(
            raw, aliases.get(c.topic, c.msgtype))

    bag = open_bag(path)  # one pass over the chunks; None: rosbags reads it
    if bag is not None:
        wanted = {c.topic for c in bag.connections if _replayed(c.topic, only)}
        conns = checked_connections(bag, store, path, wanted, missing_ok=True, aliases=aliases)
        for c, ns, raw in bag.messages(conns):
            yield c.topic, ns, decode(c, raw)
        return
    with Reader(path) as reader:
        wanted = {c.topic for c in reader.connections if _replayed(c.topic, only)}
        for c in checked_connections(reader, store, path, wanted, missing_ok=True,
                                     aliases=aliases):
            for _, ns, raw in reader.messages(connections=[c]):
                yield c.topic, ns, decode(c, raw)


def _yaml(text: str, topic: str) -> dict:
    try:
        data = loads(text, topic)  # (a bag is input too: no aliases, bounded nesting)
    except YamlFileError as e:
        raise ReplayError(one_line(e))
    if not isinstance(data, dict):
        raise ReplayError("%s: expected a mapping, got %r" % (topic, data))
    return data


class _Setup:
    """What a robot's controllers are built from."""

    def __init__(self, cfg: Any, payload: Any, grasp: int, recenter: Any, batch: bool) -> None:
        self.cfg, self.payload, self.grasp, self.recenter, self.batch = (cfg, payload, grasp,
                                                                         recenter, batch)


def robot_setup(robot: RecordedRobot, index: int, session: Optional[dict]) -> _Setup:
    try:
        if robot.config is not None:  # a Delta node's ~config
            tree = robot.config.get("config") or {}
            cfg = robot_config_from_dict({k: tree[k] for k in SCHEMA_KEYS if k in tree},
                                         source="%s's recorded configuration" % robot.name)
            path = robot.config.get("payload") or ""
            payload = None
            if isinstance(robot.config.get("payload_data"), dict):  # the file as it was then
                payload = payload_from_dict(robot.config["payload_data"],
                                            source="%s's recorded payload" % robot.name)
            elif path:
                payload = load_payload(path if os.path.isabs(path)
                                       else os.path.join(default_config_dir(), path))
            return _Setup(cfg, payload, int(robot.config.get("grasp", 0)), cfg.recenter, False)
        if session is None or "spec" not in session:
            raise ReplayError("%s: no configuration in the bag (neither /%s/delta_node/config nor "
                              "%s)" % (robot.name, robot.name, T.CONFIG))
        spec = session["spec"]
        if not isinstance(spec, dict):
            raise ReplayError("%s: the session's scenario spec is not a mapping" % T.CONFIG)
        cfg = (robot_config_from_dict(session["robot"], source="the bag's robot tree")
               if "robot" in session else load_robot_config())
        cal = (session.get("calibrations") or {}).get(robot.name)
        if cal is not None:  # the robot's own calibration (omnid sim-calibrate's file)
            cfg = robot_config_with_calibration(cfg, cal, "%s's recorded calibration"
                                                % robot.name)
        p = spec.get("payload")
        payload = None
        if isinstance(p, dict):
            payload = payload_from_dict(p, source="the bag's scenario")
        elif p:
            payload = load_payload(os.path.join(default_config_dir(), p))
        recenter = dataclasses.replace(cfg.recenter, **spec.get("recenter", {}))
        return _Setup(cfg, payload, index, recenter, True)
    except (ConfigError, OSError, TypeError, ValueError) as e:
        raise ReplayError("%s: its configuration does not load: %s" % (robot.name, one_line(e)))


def tick_rate(robot: RecordedRobot, default: float = 100.0) -> float:
    """Hz: the robot's control rate, from its link records' own clock (the median over
    consecutive ticks), or ``default`` without them."""
    ticks = sorted(robot.link)
    rates = sorted((b - a) / (robot.link[b].tick_time - robot.link[a].tick_time)
                   for a, b in zip(ticks, ticks[1:])
                   if robot.link[b].tick_time > robot.link[a].tick_time)
    return rates[len(rates) // 2] if rates else default


def telemetry_of(raw: Any) -> DeltaTelemetry:
    return DeltaTelemetry(vec3(map(int, raw.proximal_ticks)),
                          vec3(map(int, raw.actuator_ticks)),
                          vec3(map(int, raw.gimbal_ticks)),
                          vec3(map(float, raw.joint_torques)), int(raw.status),
                          int(raw.applied_sequence), int(raw.firmware_time_us),
                          int(raw.poll_sequence))


def _diff(a: Any, b: Any) -> float:
    """The largest difference of two vectors' elements; inf where one is NaN on either side (a
    NaN is never a match, wherever it stands)."""
    d = 0.0
    for x, y in zip(a, b):
        e = abs(float(x) - float(y))
        if e > d:
            d = e
        elif e != e:
            return math.inf
    return d


def _corrupt(n: int, want: Any, twist: Any, link: Any, inputs: Any) -> str:
    """Why tick ``n``'s records cannot be judged ('' when they can): a recorded command, twist,
    tick time or input that is not finite is a corrupt record, never a match."""
    if not (finite_numbers(want.torques) and finite_numbers(want.f_com)):
        return "tick %d: the recorded command is not finite" % n
    if twist is not None and not finite_numbers(twist):
        return "tick %d: the recorded base twist is not finite" % n
    if not math.isfinite(float(link.tick_time)):
        return "tick %d: the recorded tick time is not finite" % n
    for kind, data in inputs:
        if not finite_numbers(data):
            return "tick %d: the recorded input %s is not finite" % (n, kind)
    return ""


def replay_robot(robot: RecordedRobot, setup: _Setup, tolerance: float,
                 gains: Optional[Dict[str, float]] = None) -> Dict[str, Any]:
    """One robot's replay (module docstring); its result dict.  ``gains``: retune the arm's
    controller right after the restore (what would it have done with these gains?).

    Each run of the node (a restart starts another: RUN_STRIDE) replays from its first arm
    snapshot.  A gap in the record (a tick with no link record or command, a fresh tick without
    its telemetry) is not a difference: it is listed in ``gaps`` with the ticks replayed either
    side, and the replay resumes at the next snapshot after it ("gap"), or, with none left in
    that run, the run's tail is not replayed ("tail": a recorder killed mid-write)."""
    out = {"ticks": 0, "max_torque_diff_Nm": 0.0, "max_twist_diff": None,
           "first_divergence_tick": None, "term": None, "start_tick": None, "ended": "",
           "corrupt": "", "gaps": [], "runs": robot.runs,
           "segments": []}  # type: Dict[str, Any]
    starts = sorted(t for t, s in robot.snapshots.items() if "arm" in s)
    if not starts:
        raise ReplayError("%s: no controller snapshot (delta/snapshot) to start from" % robot.name)
    if not robot.command:
        raise ReplayError("%s: no commands (delta/command) to compare with" % robot.name)
    out["start_tick"] = starts[0]
    runs = sorted({run_tick(k)[0] for k in starts})
    run_last = {}  # type: Dict[int, int]  # each run's last command
    for k in robot.command:
        run = run_tick(k)[0]
        run_last[run] = max(run_last.get(run, k), k)
    base_ticks = bool(robot.base_tick and robot.base_snapshots)
    at = starts[0]
    try:
        for run in runs:
            first = [k for k in starts if run_tick(k)[0] == run]
            at = first[0]
            last = run_last.get(run)
            while last is not None and at <= last:
                kit = _restart(robot, setup, at, gains, out)
                n0 = out["ticks"]
                stop, why = _replay_ticks(robot, *kit, at, last, tolerance, out)
                out["segments"].append({"from_tick": at, "ticks": out["ticks"] - n0})
                if out["corrupt"] or stop is None:
                    break
                later = [k for k in first if k > stop]
                out["gaps"].append({
                    "kind": "gap" if later else "tail", "tick": stop, "why": why,
                    "replayed_to_tick": stop - 1 if out["ticks"] > n0 else None,
                    "resumed_at_tick": later[0] if later else None,
                    "lost_ticks": (later[0] if later else last + 1) - stop})
                if not later:
                    break
                at = later[0]
            if out["corrupt"]:
                break
        if base_ticks and not out["corrupt"]:
            _replay_base(robot, tolerance, out, setup if setup.batch else None)
    except ReplayError:
        raise
    except (KeyError, TypeError, ValueError, OmnidError) as e:
        raise ReplayError("%s: a record the replay cannot use, after %s: %s"
                          % (robot.name, tick_name(at), one_line(e)))
    if out["gaps"]:
        g = out["gaps"][0]
        out["ended"] = "%s %s" % ("a gap at" if g["kind"] == "gap" else "the tail lost from",
                                  tick_name(g["tick"]))
    return out


def _restart(robot: RecordedRobot, setup: _Setup, at: int, gains: Optional[Dict[str, float]],
             out: Dict[str, Any]) -> Tuple[Any, Any, Any, List[float], Any]:
    """The Delta node's driver and controller as the snapshot before tick ``at`` left them:
    (driver, controller, recenter, home, the last fresh telemetry before it)."""
    controller = robot_arm_controller(setup.cfg, setup.payload, setup.grasp, robot=robot.name)
    state = dict(robot.snapshots[at]["arm"])
    driver_state = state.pop("driver", None)  # the inputs the driver kept (newer bags)
    try:
        controller.restore(state)
    except SnapshotError as e:
        raise ReplayError("%s: the snapshot before %s does not restore: %s"
                          % (robot.name, tick_name(at), e))
    if gains:
        accepted, reason = controller.retune(gains)
        if not accepted:
            raise ReplayError("--gain: %s" % reason)
    driver = ArmDriver(setup.cfg, controller)
    driver.twist_timeout = False  # (a zero it gave for an unheard base is in the records)
    driver.torque_refusal = torque_refusal(robot, run_tick(at)[0])  # (as the node's driver)
    if isinstance(driver_state, dict):
        try:
            driver.restore_driver(driver_state)
        except SnapshotError as e:
            raise ReplayError("%s: the driver's snapshot before %s does not restore: %s"
                              % (robot.name, tick_name(at), e))
    recenter = None
    base_ticks = bool(robot.base_tick and robot.base_snapshots)
    if setup.batch and not base_ticks and "recenter" in robot.snapshots[at] and robot.twist:
        # a batch bag from before its bases ran the base node's driver: their twists replay here
        recenter = Recenterer(setup.recenter)
        recenter.restore(robot.snapshots[at]["recenter"])
        if out["max_twist_diff"] is None:
            out["max_twist_diff"] = 0.0
    home = [float(v) for v in setup.cfg.delta.home_position]
    # the telemetry a stale first tick would use: the last fresh reply before it, in its run
    run = run_tick(at)[0]
    before = [t for t in robot.raw if t <= at and run_tick(t)[0] == run]
    telemetry = telemetry_of(robot.raw[max(before)]) if before else None
    return driver, controller, recenter, home, telemetry


def _replay_base(robot: RecordedRobot, tolerance: float, out: Dict[str, Any],
                 setup: Optional[_Setup] = None) -> None:
    """The base node's ticks from its first Recenterer snapshot: each tick's recorded inputs
    (the Delta's wrist state and cmd_vel as the driver held them, the odometry pose, the link
    state) through omnid.driver.base.BaseDriver; the twists compared with the recorded ones."""
    conf = robot.base_config or {}
    if setup is not None:  # a batch bag: the session's robot tree and scenario recentering
        cfg, recenter_config = setup.cfg, setup.recenter
    else:
        tree = conf.get("config") or {}
        cfg = robot_config_from_dict({k: tree[k] for k in SCHEMA_KEYS if k in tree},
                                     source="%s's recorded base configuration" % robot.name)
        recenter_config = cfg.recenter
    start = min(robot.base_snapshots)
    recenter = Recenterer(recenter_config)
    recenter.restore(robot.base_snapshots[start])
    driver = BaseDriver(cfg.base, recenter, conf.get("source", "recenter"),
                        tracker=BaseTrajectoryTracker(cfg.base_trajectory),
                        teleop_max_load=cfg.control.task_max_load)
    out["max_twist_diff"], out["base_ticks"], out["base_start_tick"] = 0.0, 0, start
    for n in range(start, max(robot.base_tick) + 1):
        rec = robot.base_tick.get(n)
        if rec is None:
            out["ended"] = out["ended"] or "the record has no base tick %d (a gap)" % n
            return
        if not finite_numbers([list(rec.wrist), list(rec.pose), list(rec.odom_twist), list(rec.twist),
                        list(rec.cmd_vel), float(rec.tick_time)]):
            out["corrupt"] = out.get("corrupt") or "base tick %d: a recorded value is not finite" % n
            return
        for changes in robot.base_retunes.get(n, ()):
            driver.retune(changes)
        # (a bag from before the teleop path has none of its fields: no teleop, arm unknown)
        teleop = ((rec.teleop_time,) + tuple(rec.teleop)
                  if getattr(rec, "has_teleop", False) else None)
        driver.set_inputs((rec.wrist_time,) + tuple(rec.wrist) + (rec.compliant,)
                          if rec.has_wrist else None,
                          (rec.cmd_vel_time,) + tuple(rec.cmd_vel) if rec.has_cmd_vel else None,
                          teleop, (getattr(rec, "arm_mode", ""),
                                   float(getattr(rec, "arm_load", math.nan))))
        driver.odometry.pose = Pose2D(*rec.pose)  # the pose and twist this tick's twist used
        driver.odometry.twist = vec3(map(float, rec.odom_twist))
        driver.set_stopped(rec.source == "stop" and driver.source != "stop")  # the robot's stop
        driver.command(TickInput(n, float(rec.tick_time), LinkState(rec.link_state), None,
                                 False, None))
        assert driver.last is not None  # (command() records every tick)
        d = _diff(driver.last.command, rec.twist)
        out["max_twist_diff"] = max(out["max_twist_diff"], d)
        out["base_ticks"] += 1
        if d > tolerance and out.get("first_base_divergence_tick") is None:
            out["first_base_divergence_tick"] = n


def _replay_ticks(robot: RecordedRobot, driver: Any, controller: Any, recenter: Any, home: List[float],
                  telemetry: Any, start: int, last: int, tolerance: float,
                  out: Dict[str, Any]) -> Tuple[Optional[int], str]:
    """Ticks ``start``..``last`` (record keys); (the tick of a gap in the record and why, or
    (None, '') replayed to the end or stopped at a corrupt record)."""
    for n in range(start, last + 1):
        link = robot.link.get(n)
        if link is None:
            return n, "no record of the tick (delta/link)"
        if link.fresh:
            raw = robot.raw.get(n)
            if raw is None:
                return n, "fresh, but its telemetry (delta/raw) is not in the bag"
            telemetry = telemetry_of(raw)
        want = robot.command.get(n)
        if want is None:
            return n, "no command recorded (delta/command)"
        bad = _corrupt(n, want, robot.twist.get(n), link, robot.inputs.get(n, ()))
        if not bad and link.fresh:
            try:
                driver.check(telemetry)
            except (ValueError, TypeError, OverflowError) as e:  # (EncoderError is a ValueError)
                bad = "tick %d: the recorded telemetry cannot be converted: %s" % (n, e)
        if bad:
            out["corrupt"] = bad
            return None, ""
        for kind, data in robot.inputs.get(n, ()):
            if kind in INPUT_KINDS:  # (a kind this driver does not know: not its input)
                driver.apply_input(kind, data)
        for mode in robot.requests.get(n, ()):
            driver.request(Mode(mode))
        for changes in robot.retunes.get(n, ()):
            driver.retune(changes)
        age = None if math.isnan(link.telemetry_age) else float(link.telemetry_age)
        driver.command(TickInput(n, float(link.tick_time), LinkState(link.state), telemetry,
                                 bool(link.fresh), age))
        got = driver.last
        cmd = got.command
        out["ticks"] += 1
        dt = _diff(cmd.torques, want.torques)
        out["max_torque_diff_Nm"] = max(out["max_torque_diff_Nm"], dt)
        diverged = cmd.mode.value != want.mode or dt > tolerance \
            or _diff(cmd.f_com, want.f_com) > tolerance
        if recenter is not None and n in robot.twist:
            tw = recenter_twist(recenter, controller, cmd, got.wrist, home, got.state,
                                n / 100.0) if got.state is not None else None
            tw = tw if tw is not None else [0.0, 0.0, 0.0]
            d = _diff(tw, robot.twist[n])
            out["max_twist_diff"] = max(out["max_twist_diff"], d)
            diverged = diverged or d > tolerance
        if diverged and out["first_divergence_tick"] is None:
            out["first_divergence_tick"] = n
            out["term"] = _term(cmd, got.terms, want, tolerance)
    return None, ""


def _term(cmd: Any, terms: Any, want: Any, tolerance: float) -> str:
    """Which part of the command differs at the first divergent tick."""
    if cmd.mode.value != want.mode:
        return "mode (%s, recorded %s)" % (cmd.mode.value, want.mode)
    rows = terms or ZERO_TERMS
    diffs = [(_diff(row, getattr(want, name)), name) for name, row in zip(TERMS, rows)]
    size, name = max(diffs)
    if size > tolerance:
        return "%s (by %.3g N)" % (name, size)
    if _diff(cmd.torques, want.torques) > tolerance:
        return "limits (every term agrees; the shaped torques do not)"
    return "twist"


def robot_index(name: str) -> int:
    digits = name[len(T.ROBOT_PREFIX):]
    return int(digits) - 1 if digits.isdigit() else 0


def _replay_one(path: str, name: str, tolerance: float,
                gains: Optional[Dict[str, float]]) -> Dict[str, Any]:
    """One robot, reading only its own topics (and the session's configuration)."""
    robots, session = read_records(path, name)
    return replay_robot(robots[name], robot_setup(robots[name], robot_index(name), session),
                        tolerance, gains)


def _robot_names(path: str) -> List[str]:
    """The robots with commands in the bag."""
    from rosbags.rosbag1 import Reader


    def names(connections: Any) -> List[str]:
        return sorted({c.topic.split("/")[1] for c in connections
                       if _replayed(c.topic) and c.topic.endswith("/" + T.DELTA_COMMAND)})
    bag = open_bag(path)  # (rosbags' open parses the whole index: 0.2 s for a minute's team)
    if bag is not None:
        return names(bag.connections)
    try:
        with Reader(path) as reader:
            return names(reader.connections)
    except Exception as e:  # rosbags' reader errors: not a bag, a truncated index
        raise ReplayError("%s: cannot read the bag: %s" % (path, one_line(e)))


def replay(path: str, robot: Optional[str] = None, tolerance: float = DEFAULT_TOLERANCE,
           gains: Optional[Dict[str, float]] = None, jobs: Optional[int] = None
           ) -> Dict[str, Any]:
    """The replay of every robot in the bag (or of ``robot``): {"robots": {name: result},
    "ok": every robot within the tolerance and replayed to its last command}.  The robots are
    independent (each reads its own records): with ``jobs`` > 1 (default: the CPUs, at most the
    robots) they replay in that many processes."""
    if not (isinstance(tolerance, (int, float)) and tolerance >= 0):
        raise ReplayError("tolerance: expected a number >= 0, got %r" % (tolerance,))
    problem = unreadable(path, "bag")
    if problem:
        raise ReplayError("%s: %s" % (path, problem))
    names = _robot_names(path)
    if robot is not None:
        if robot not in names:
            raise ReplayError("%s: no robot %r (the bag has: %s)"
                              % (path, robot, ", ".join(names) or "none"))
        names = [robot]
    if not names:
        raise ReplayError("%s: no robot's commands (/<robot>/%s) in the bag" % (path,
                                                                               T.DELTA_COMMAND))
    jobs = min(len(names), os.cpu_count() or 1) if jobs is None else max(1, int(jobs))
    if jobs > 1:
        import concurrent.futures
        import multiprocessing

        # what every worker imports, imported once before the fork (the rest is at the top)
        import omnid.bag.record  # noqa: F401  (rosbags: only where a bag is read)
        with concurrent.futures.ProcessPoolExecutor(
                jobs, mp_context=multiprocessing.get_context("fork")) as pool:
            futures = [pool.submit(_replay_one, path, n, float(tolerance), gains) for n in names]
            done = [f.result() for f in futures]  # a ReplayError in a worker is raised here
    else:
        done = [_replay_one(path, n, float(tolerance), gains) for n in names]
    results = dict(zip(names, done))
    corrupt = {n: r["corrupt"] for n, r in results.items() if r.get("corrupt")}
    ok = not corrupt and all(r["first_divergence_tick"] is None
                             and r.get("first_base_divergence_tick") is None
                             for r in results.values())
    gaps = {n: r["gaps"] for n, r in results.items() if r["gaps"]}
    return {"robots": results, "ok": ok, "tolerance": float(tolerance), "corrupt": corrupt,
            "gaps": gaps, "complete": not gaps}


def format_result(result: Dict[str, Any]) -> str:
    lines = []
    for name, r in sorted(result["robots"].items()):
        twist = ("%.3g" % r["max_twist_diff"]) if r["max_twist_diff"] is not None \
            else "not replayed (no base inputs in the bag)"
        lines.append("%s: %d ticks from the snapshot before %s; largest torque difference "
                     "%.3g Nm, twist %s" % (name, r["ticks"], tick_name(r["start_tick"]),
                                             r["max_torque_diff_Nm"], twist))
        if r.get("runs", 1) > 1:
            lines.append("  %d runs of the node (restarted): each replayed from its first "
                         "snapshot" % r["runs"])
        if r["first_divergence_tick"] is not None:
            lines.append("  first differs at %s: %s" % (tick_name(r["first_divergence_tick"]),
                                                       r["term"]))
        for g in r.get("gaps", ()):
            lines.append("  %s at %s: %s; replayed %s, %s" % (
                "GAP" if g["kind"] == "gap" else "TRUNCATED TAIL", tick_name(g["tick"]),
                g["why"], "to " + tick_name(g["replayed_to_tick"])
                if g["replayed_to_tick"] is not None else "nothing before it",
                "resumed at the snapshot before " + tick_name(g["resumed_at_tick"])
                if g["resumed_at_tick"] is not None else
                "the %d ticks after it not replayed" % g["lost_ticks"]))
        if r.get("corrupt"):
            lines.append("  CORRUPT RECORD: %s" % r["corrupt"])
    verdict = ("CORRUPT" if result.get("corrupt") else "DIFFERS" if not result["ok"]
               else "matches, with gaps in the record" if result.get("gaps") else "matches")
    lines.append("replay %s (tolerance %g)" % (verdict, result["tolerance"]))
    return "\n".join(lines)
