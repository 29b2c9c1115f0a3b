"""What every omnid node does the same way: parameters read once into the validated config (a bad
one is one fatal line naming it, exit 1), its resolved configuration on a latched topic, and the
diagnostics helpers."""
import difflib
import os
import queue
import sys
import threading
import time
from typing import Any, Callable, Dict, NoReturn, Optional, Sequence, Type, TypeVar

import rospy
import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from std_msgs.msg import String

from omnid.bag.fields import gains_fields
from omnid.config import (
    CALIBRATION_FILE,
    SCHEMA_KEYS,
    ConfigError,
    RobotConfig,
    load_calibration_file,
    robot_config_from_dict,
)
from omnid.driver.gc_watch import GcWatch
from omnid.link.poller import DevicePoller, PollerConfig
from omnid.link.serial_link import BAUDRATES, DEFAULT_BAUDRATE, LinkConfig, LinkError, SerialLink
from omnid.nodes.params import ParamError, is_number, names, read_params
from omnid.nodes.stamps import TickStamps

SWITCH_INTERVAL = 0.0005
"""s: how long a Python thread may keep the GIL when another wants it (sys.setswitchinterval;
CPython's default is 5 ms).  The nodes' link threads must not wait behind the rospy publisher
thread for a whole default interval, or a 10 ms tick would be late by half its period."""



def fatal(message: str) -> NoReturn:
    """One fatal line, exit status 1 (a bad parameter stops the node at start-up)."""
    rospy.logfatal(message)
    sys.exit(1)


P = TypeVar("P")
R = TypeVar("R")


def start_node(name: str, cls: Type[P], extra: Sequence[str] = (), robot_tree: bool = True,
               link_threads: bool = True) -> P:
    """Every node's start: ``rospy.init_node(name)``; for a node with link threads, the GIL switch
    interval they need (``SWITCH_INTERVAL``); any private parameter the node does not know (its
    params class's, ``extra`` and, with ``robot_tree``, the robot tree's sections) refused; then
    its parameters read once into ``cls``, checked.  A bad one is one fatal line naming it."""
    rospy.init_node(name)
    if link_threads:
        sys.setswitchinterval(SWITCH_INTERVAL)
    refuse_unknown_params(names(cls) + tuple(extra), robot_tree)
    return or_fatal(read_params, cls, lambda n, d: rospy.get_param("~" + n, d),
                    rospy.get_name())


def or_fatal(check: Callable[..., R], *args: Any) -> R:
    """``check(*args)``, or its ParamError as the one fatal line (a node's start-up check)."""
    try:
        return check(*args)
    except ParamError as e:
        fatal(str(e))


def unknown_param(names: Sequence[str], prefix: str, own: Sequence[str],
                  robot_tree: bool) -> Optional[str]:
    """The first private parameter under ``prefix`` (the node's name and '/') that the node does
    not know, with the nearest known name, as the fatal line's text; None when every one is
    known.  Known: ``own``, the robot tree's sections where the node reads it (their keys are the
    loader's to check), and dynamic_reconfigure's ``gains``."""
    known = set(own) | {"gains"} | (set(SCHEMA_KEYS) if robot_tree else set())
    for full in sorted(names):
        if not full.startswith(prefix):
            continue
        key = full[len(prefix):].split("/")[0]
        if key in known:
            continue
        near = difflib.get_close_matches(key, sorted(known), 1, 0.6)
        hint = ("did you mean ~%s?" % near[0]) if near else (
            "known: %s" % ", ".join("~" + k for k in sorted(known)))
        return "parameter ~%s: unknown to this node (%s)" % (full[len(prefix):], hint)
    return None


def refuse_unknown_params(own: Sequence[str], robot_tree: bool = True) -> None:
    """At start-up: any private parameter the node does not know is a fatal line naming it and
    the nearest known name (a misspelt ~stpo/require_enable would drop the dead-man)."""
    name = rospy.get_name()
    found = unknown_param(rospy.get_param_names(), name.rstrip("/") + "/", own, robot_tree)
    if found:
        fatal("%s: %s" % (name, found))


LINK_PARAMS = ("baudrate", "latency", "retries")
"""The link's private parameters every driver node reads (read_link_params)."""


class LinkParams:
    """A driver's link parameters: ~baudrate (one of serial_link.BAUDRATES, the firmware's),
    ~latency (s, the round trip's allowance beyond the wire time: a USB adapter's latency timer,
    0 < latency <= 0.1) and ~retries (polls again within a tick, 0..5)."""

    def __init__(self, baudrate: int, latency: float, retries: int) -> None:
        self.baudrate, self.latency, self.retries = baudrate, latency, retries


def driver_poller(port: str, address: int, kind: Any, profile: Any, command_fn: Any, check: Any,
                  rate: float, serial: int = 0) -> Any:
    """A driver's DevicePoller on its port with the node's link parameters (read_link_params); a
    latency, baud rate and rate whose tick cannot fit its period is the fatal line naming the
    fix (DevicePoller.check_fit), before the port is touched.  The device is pinned by
    ``serial`` (the robot directory's devices, or the serial the calibration names; 0: the first
    that answers): another device on the port is refused at the handshake and at every
    reconnect, naming both."""
    lp = read_link_params()
    pinned = serial
    link = SerialLink(LinkConfig(port=port, address=address, kind=kind, baudrate=lp.baudrate,
                                 latency=lp.latency, serial_number=pinned or None))
    poller = DevicePoller(link, profile, command_fn,
                          PollerConfig(rate_hz=rate, max_attempts=lp.retries + 1), check=check)
    try:
        poller.check_fit()
    except LinkError as e:
        fatal("%s: parameter ~latency: %s" % (rospy.get_name(), e))
    return poller


def read_link_params() -> LinkParams:
    baudrate = param("baudrate", DEFAULT_BAUDRATE, lambda v: v in BAUDRATES and is_number(v),
                     "one of the baud rates %s" % ", ".join(str(b) for b in BAUDRATES))
    latency = param("latency", 0.003, lambda v: is_number(v) and 0.0 < v <= 0.1,
                    "seconds within (0, 0.1]")
    retries = param("retries", 2, lambda v: isinstance(v, int) and not isinstance(v, bool)
                    and 0 <= v <= 5, "an integer 0..5")
    return LinkParams(int(baudrate), float(latency), int(retries))


ROBOT_DIR_HELP = "each robot's files live in config/robots/<robot>/ (config/robots/README.md)"


def robot_dir(value: Optional[str] = None) -> str:
    """~robot_dir (or ``value``, a params object's): this robot's directory (omnid.launch:
    robots_dir/robot, whose robot.yaml it loads over config/omnid.yaml), '' for none; a
    directory that is not is the fatal line."""
    d = param("robot_dir", "", lambda v: isinstance(v, str), "a directory, or ''") \
        if value is None else value
    if d and not os.path.isdir(d):
        fatal("%s: parameter ~robot_dir: %s: no such directory (%s)"
              % (rospy.get_name(), d, ROBOT_DIR_HELP))
    return d


def robot_config(namespace: str = "~", calibration_dir: str = "") -> RobotConfig:
    """The robot's validated configuration from the parameter tree under ``namespace``; with
    ``calibration_dir`` (the robot's directory) and no ``calibration`` parameters, the
    directory's calibration.yaml (omnid calibrate robot's file), if it has one."""
    tree = {k: rospy.get_param(namespace + k) for k in SCHEMA_KEYS
            if rospy.has_param(namespace + k)}
    try:
        cfg = robot_config_from_dict(tree, source="rosparam %s" % rospy.get_name())
        path = os.path.join(calibration_dir, CALIBRATION_FILE) if calibration_dir else ""
        if path and "calibration" not in tree and os.path.lexists(path):
            cfg = load_calibration_file(cfg, path)
        return cfg
    except ConfigError as e:
        fatal(str(e))
        raise  # not reached


def param(name: str, default: Any, check: Callable[[Any], bool], expected: str) -> Any:
    """A private parameter, or the fatal line naming it when ``check`` fails."""
    value = rospy.get_param("~" + name, default)
    try:
        ok = check(value)
    except (TypeError, ValueError):
        ok = False
    if not ok:
        fatal("%s: parameter ~%s: expected %s, got %r" % (rospy.get_name(), name, expected,
                                                          value))
    return value


def publish_config(resolved: Dict[str, Any]) -> rospy.Publisher:
    """The node's resolved configuration, once, latched on ~config (std_msgs/String, YAML)."""
    pub = rospy.Publisher("~config", String, queue_size=1, latch=True)
    pub.publish(String(data=yaml.safe_dump(resolved, sort_keys=True)))
    return pub


def diagnostic(name: str, level: int, message: str, values: Dict[str, Any],
               hardware_id: str = "") -> DiagnosticStatus:
    return DiagnosticStatus(level=level, name=name, message=message, hardware_id=hardware_id,
                            values=[KeyValue(key=str(k), value=str(v)) for k, v in values.items()])


def odom_frames(starts: Sequence[Any]) -> list:
    """The static ``world -> <robot>/odom`` transforms (geometry_msgs/TransformStamped) for
    ``starts``: (robot, (x, y, yaw)) pairs, each base's odometry zero where it started (sim_node
    from the simulator's truth, team_monitor from a team file)."""
    import math

    from geometry_msgs.msg import TransformStamped
    out = []
    for robot, (x, y, yaw) in starts:
        t = TransformStamped()
        t.header.stamp, t.header.frame_id = rospy.Time.now(), "world"
        t.child_frame_id = "%s/odom" % robot
        t.transform.translation.x, t.transform.translation.y = x, y
        t.transform.rotation.z, t.transform.rotation.w = math.sin(yaw / 2), math.cos(yaw / 2)
        out.append(t)
    return out


_STAMPS = TickStamps(rospy.get_time)


def tick_stamp(tick_time: float) -> rospy.Time:
    """The ROS time of a control tick that started at ``tick_time`` (s, on the link's monotonic
    clock), the same for every message of the tick, whenever the publisher thread gets round to
    it: the tick's time plus the clocks' measured offset (``omnid.nodes.stamps``).  Under
    simulated time (``/use_sim_time``) the offset is not steady, and the stamp is now less the
    time since the tick."""
    if rospy.rostime.is_wallclock():
        return rospy.Time.from_sec(_STAMPS.stamp(tick_time))
    return rospy.Time.from_sec(rospy.get_time() - max(0.0, time.monotonic() - tick_time))


def diagnostics_publisher() -> rospy.Publisher:
    return rospy.Publisher("/diagnostics", DiagnosticArray, queue_size=10)


def publish_diagnostics(pub: rospy.Publisher, statuses: Sequence[DiagnosticStatus]) -> None:
    msg = DiagnosticArray(status=list(statuses))
    msg.header.stamp = rospy.Time.now()
    pub.publish(msg)


def link_values(port: str, poller: Any, runner: Any, dropped: int,
                gc_watch: Any) -> Dict[str, Any]:
    """The /diagnostics values every driver reports about its link, its loop and the node: port,
    link state, ticks, scheduling, overruns, dropped records, the link's frame counters and
    round trip, the collector's pauses."""
    s = poller.link.stats.snapshot()
    values = {"port": port, "link_state": poller.state.value, "ticks": poller.tick_count,
              "missed_ticks": poller.missed_ticks, "scheduling": runner.realtime,
              "overruns": runner.overruns, "dropped_records": dropped,
              "frames_out": s.get("frames_out"), "frames_in": s.get("frames_in"),
              "timeouts": s.get("timeouts"), "corrupt_frames": sum(s.get("errors", {}).values()),
              "disconnects": s.get("disconnects"), "reconnects": s.get("reconnects"),
              "failed_connects": getattr(poller, "failed_connects", 0),
              "late_replies": s.get("late"), "unconvertible_replies": s.get("unconvertible"),
              "foreign_commands": s.get("foreign"), "exclusive": getattr(poller.link, "exclusive", False),
              "last_error": poller.last_error,
              "device": poller.link.identity.describe()
              if getattr(poller.link, "identity", None) is not None else "-",
              "roundtrip_p99_s": s.get("roundtrip_p99_s")}
    values.update(gc_watch.values())
    return values


def level_for(link_state: str, fault: Optional[str] = None) -> int:
    if fault or link_state == "lost":
        return DiagnosticStatus.ERROR
    if link_state in ("stale", "connecting"):
        return DiagnosticStatus.WARN
    return DiagnosticStatus.OK


def link_level(poller: Any) -> int:
    """A driver's link on /diagnostics: ERROR when lost, or when it never came up and its last
    attempt failed (a missing port, a port another process holds, another device), WARN while
    stale or still connecting, else OK."""
    state = poller.state.value
    return level_for(state, poller.last_error if state == "connecting" else None)


class LinkErrorLog:
    """Logs each new link error once, at ERROR (called from the 1 Hz diagnostics): a missing
    port or another device is said on the console, not only on /diagnostics; and, at INFO, the
    device each time the link comes up with one (its serial, for the robot directory's pin)."""

    def __init__(self) -> None:
        self.last = ""
        self.device = ""

    def __call__(self, poller: Any) -> None:
        error = poller.last_error if poller.state.value != "ok" else ""
        if error and error != self.last:
            rospy.logerr("%s: link %s: %s", rospy.get_name(), poller.state.value, error)
        self.last = error
        identity = getattr(poller.link, "identity", None)
        device = identity.describe() if poller.state.value == "ok" and identity else ""
        if device and device != self.device:
            rospy.loginfo("%s: link up on %s: %s", rospy.get_name(), poller.link.config.port,
                          device)
            self.device = device


def gains_server(config_type: Any, gains: Sequence[Any], current: Callable[[], Dict[str, float]],
                 retune: Callable[[Dict[str, float]], Any], section: str) -> Any:
    """The node's dynamic_reconfigure server ``~gains`` for its live-tunable gains
    (omnid.control.gains: ``gains``, bounded ranges; cfg/*.cfg).

    It starts from the validated configuration (``current()``), which overrides whatever a
    previous run left on the parameter server; a configured value outside its tunable range is
    a fatal line naming ``~<section>/<name>``.  Each change goes through ``retune(changes)`` (the
    driver's queue: applied in the link thread before the next tick, recorded with that tick),
    and the server reports back the gains in force, so a refused change shows as not taken."""
    from dynamic_reconfigure.server import Server

    class Unclamped(Server):
        """dynamic_reconfigure clamps a value outside the .cfg range to its bound before the
        callback sees it (500 N s/m became 30, silently).  Here nothing is clamped: the
        driver's own range check refuses it, naming the gain and its range, and records the
        refusal (delta/gains); the server then reports the gains still in force."""

        def _clamp(self, config: Any) -> None:
            return None
    start = current()
    for g in gains:
        v = start[g.name]
        if not g.low <= v <= g.high:
            fatal("%s: parameter ~%s/%s: %r %s is outside its tunable range %g..%g"
                  % (rospy.get_name(), section, g.name, v, g.unit, g.low, g.high))
        rospy.set_param("~gains/" + g.name, v)

    def callback(config: Any, _level: int) -> Any:
        now = current()
        changes = {g.name: float(config[g.name]) for g in gains
                   if float(config[g.name]) != now[g.name]}
        if changes:
            accepted, reason = retune(changes).wait(1.0)
            if accepted:
                rospy.loginfo("%s: gains retuned: %s", rospy.get_name(), changes)
            else:
                rospy.logwarn("%s: retune refused: %s", rospy.get_name(), reason)
        for name, v in current().items():
            config[name] = v
        return config

    return Unclamped(config_type, callback, namespace="~gains")


def publish_retunes(pub: rospy.Publisher, controller: str, tick: int, stamp: Any,
                    retunes: Sequence[Any]) -> None:
    """One omnid/GainsRecord per retune applied before ``tick`` (omnid.driver.arm.Retune),
    its fields omnid.bag.fields.gains_fields's (a bag's)."""
    from omnid.msg import GainsRecord
    for changes, accepted, reason, after in retunes:
        g = GainsRecord(**gains_fields(controller, tick, changes, accepted, reason, after))
        g.header.stamp = stamp
        pub.publish(g)


def stop_driver(driver: Any, runner: Any, rate: float) -> None:
    """A driver's shutdown: tell it (its ticks brake the arm or stop the base), give the link two
    ticks to send that (at most three periods), then stop the link thread and close the port."""
    driver.shut_down()
    deadline = time.monotonic() + 3.0 / float(rate)
    last = driver.last.tick if driver.last is not None else -1
    while time.monotonic() < deadline:
        r = driver.last
        if r is not None and r.tick >= last + 2:
            break
        time.sleep(0.002)  # the link thread's ticks; bounded by the deadline
    runner.stop()


def drain(q: "queue.Queue", publish: Callable[..., None]) -> None:
    """The publisher thread's loop: publish each queued tick record until ROS shuts down."""
    while not rospy.is_shutdown():
        try:
            item = q.get(timeout=0.1)
        except queue.Empty:
            continue
        try:
            publish(item)
        except rospy.ROSException:
            return  # shutting down


def start_driver(runner: Any, q: "queue.Queue", publish: Callable[..., None], name: str,
                 diagnostics: Callable[[Any], None], shutdown: Callable[[], None],
                 gc_watch: Optional[GcWatch] = None) -> None:
    """Start the link thread, the publisher thread draining ``q`` into ``publish``, the 1 Hz
    diagnostics, the shutdown hook; then spin."""
    if gc_watch is not None:
        gc_watch.settle()
    runner.start()
    threading.Thread(target=drain, args=(q, publish), name=name, daemon=True).start()
    rospy.Timer(rospy.Duration(1.0), diagnostics)
    rospy.on_shutdown(shutdown)
    rospy.spin()
