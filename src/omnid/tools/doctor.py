"""``omnid doctor [--robot NAME] [--robot-dir DIR] [--delta-port P] [--base-port P] [--ros |
--no-ros] [--window S] [--json]``: a read-only check of one robot PC before a session.

Each check is one result: a level (``ok``; ``info``, an ok given for information; ``warn``;
``error``), a one-line message saying what to do, and its values:

- ``robot files``: the robot's directory (``--robot-dir``, else config/robots/<robot>/, as
  omnid.launch's ``robots_dir``/``robot``), its robot.yaml over config/omnid.yaml validated as the
  nodes validate it, and ``calibration``: its calibration.yaml (missing: warn, every torque mode is
  refused on a real port; an emulator's pty is exempt).
- ``serial delta``, ``serial base``: each port asked who is there (omnid.link.find_ports.probe,
  the identity handshake) and the kind and serial that answered compared with the pin the
  drivers use (devices/delta_serial, else the calibration's serial; devices/base_serial): ok when
  they match, warn when nothing is pinned (naming the key and the value to set), error for
  another serial or kind, a missing port, a port held by another process, no answer.
- ``latency timer delta|base``: an FTDI adapter's latency_timer (ms, sysfs) over 1 is a warn
  with the fix; a pty or another adapter has none.
- ``rt priority``: whether this user may put a thread on SCHED_FIFO at the drivers' priority 10
  (tried on a short-lived thread: the doctor itself stays at normal priority); ``cpu governor``
  (not performance: warn); ``kernel``: PREEMPT_RT, isolcpus and nohz, for information.
- ``clock <robot>``: with a ROS master (``--ros``; by default when ROS_MASTER_URI's master
  answers within 2 s), each robot publishing ``/<robot>/delta/state`` is listened to for
  ``--window`` s and its clock offset bounded by min(receive time - header.stamp): over 5 ms warn,
  over 50 ms error.  The stamps are the robots' control ticks on their own PCs' clocks.

Exit 0: no error (warnings allowed); 1: a check is an error; 2: a usage error (one line).
Nothing is written: not the ports (an identify is all that is sent), not sysfs, not the files.
"""
import argparse
import json
import math
import os
import re
import resource
import struct
import sys
import threading
import xmlrpc.client
from typing import Any, Callable, Dict, List, NoReturn, Optional, Sequence, Tuple

from omnid import yamlfile
from omnid.config import (
    CALIBRATION_FILE,
    ROBOT_FILE,
    ConfigError,
    default_config_dir,
    default_robot_file,
    load_calibration_file,
    merged_tree,
    robot_config_from_dict,
)
from omnid.errors import OmnidError, one_line
from omnid.link import find_ports
from omnid.link.messages import DeviceKind
from omnid.link.poller import sched_fifo
from omnid.link.serial_link import emulated_port

EXIT_ERROR = 1
EXIT_USAGE = 2

OK, INFO, WARN, ERROR = "ok", "info", "warn", "error"
LEVELS = (OK, INFO, WARN, ERROR)
LABELS = {OK: "OK", INFO: "INFO", WARN: "WARN", ERROR: "ERR"}

DEFAULT_PORTS = {"delta": "/dev/omnid_delta", "base": "/dev/omnid_base"}  # omnid.launch's
SERIAL_KEYS = {"delta": "devices/delta_serial", "base": "devices/base_serial"}
RT_PRIORITY = 10  # the drivers' ~rt_priority default (omnid.launch)
LATENCY_MAX_MS = 1
OFFSET_WARN = 0.005  # s
OFFSET_ERROR = 0.050  # s
MASTER_WAIT = 2.0  # s: the bound on asking the master anything
WINDOW = 3.0  # s: --window's default
WINDOW_MAX = 60.0
CALLER = "/omnid_doctor"
UDEV_RULE = 'ACTION=="add", SUBSYSTEM=="usb-serial", DRIVER=="ftdi_sio", ATTR{latency_timer}="1"'
LIMITS_LINE = "@realtime - rtprio 99"
_ROBOT = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")
_STATE_TOPIC = re.compile(r"/([A-Za-z][A-Za-z0-9_]*)/delta/state\Z")
_TTY_USB = re.compile(r"/dev/(ttyUSB[0-9]+)\Z")


class DoctorUsage(OmnidError):
    """A bad argument: one line, exit 2."""


def result(check: str, level: str, message: str, **values: Any) -> Dict[str, Any]:
    """One check's result: {"check", "level", "message", "values"}."""
    assert level in LEVELS, level
    return {"check": check, "level": level, "message": message, "values": values}


# -- the robot's files --------------------------------------------------------------------------
def default_robot_dir(robot: str) -> str:
    """config/robots/<robot>/ of the package (omnid.launch's robots_dir default)."""
    return os.path.join(default_config_dir(), "robots", robot)


def robot_pins(robot_dir: str, config_file: Optional[str] = None,
               emulated: bool = False) -> Tuple[Optional[Dict[str, Tuple[int, str]]],
                                                List[Dict[str, Any]]]:
    """The serials the drivers pin ({"delta": (serial, where), "base": ...}; None when the
    robot's files do not validate) and the ``robot files`` and ``calibration`` results.
    ``emulated``: the Delta's port is an emulator's pty (exempt from the calibration rule)."""
    config_file = config_file or default_robot_file()
    robot_file = os.path.join(robot_dir, ROBOT_FILE)
    cal_file = os.path.join(robot_dir, CALIBRATION_FILE)
    if not os.path.exists(robot_file):
        return None, [result("robot files", ERROR, "%s: missing: omnid.launch fails without it "
                             "(write its devices/delta_serial and devices/base_serial: "
                             "config/robots/README.md)" % robot_file, robot_file=robot_file)]
    try:
        data = merged_tree(yamlfile.read(config_file), yamlfile.read(robot_file))
        cfg = robot_config_from_dict(data, source="%s + %s" % (config_file, robot_file))
    except (yamlfile.YamlFileError, ConfigError) as e:
        return None, [result("robot files", ERROR, one_line(e) + " (the nodes refuse it too)",
                             robot_file=robot_file, config=config_file)]
    out = [result("robot files", OK, "%s over %s" % (robot_file, config_file),
                  robot_file=robot_file, config=config_file,
                  delta_serial=cfg.devices.delta_serial, base_serial=cfg.devices.base_serial)]
    if os.path.lexists(cal_file):
        try:
            cfg = load_calibration_file(cfg, cal_file)
        except ConfigError as e:
            out.append(result("calibration", ERROR, one_line(e) + " (delta_node stops on it)",
                              file=cal_file))
            return None, out
        serial = cfg.calibration.serial_number if cfg.calibration is not None else 0
        out.append(result("calibration", OK, "%s (measured on the Delta with serial %s)"
                          % (cal_file, serial or "unknown"), file=cal_file, serial=serial))
    elif emulated:
        out.append(result("calibration", INFO, "%s: none; an emulator's pty is exempt (a real "
                          "port refuses every torque mode without it)" % cal_file, file=cal_file))
    else:
        out.append(result("calibration", WARN, "%s: none: every torque mode is refused on a "
                          "real port; record the routine and run omnid calibrate robot BAG "
                          "--serial N --out %s" % (cal_file, cal_file), file=cal_file))
    delta_where = (SERIAL_KEYS["delta"] if cfg.devices.delta_serial
                   else "the serial %s names" % CALIBRATION_FILE if cfg.delta_serial()
                   else SERIAL_KEYS["delta"])
    return {"delta": (cfg.delta_serial(), delta_where),
            "base": (cfg.devices.base_serial, SERIAL_KEYS["base"])}, out


# -- serials ------------------------------------------------------------------------------------
def _kind_name(kind: Any) -> str:
    try:
        return DeviceKind(kind).name.lower()
    except ValueError:
        return "unknown kind %r" % (kind,)


def judge_serial(device: str, port: str, got: Dict[str, Any],
                 pin: Optional[Tuple[int, str]], robot_file: str) -> Dict[str, Any]:
    """The ``serial <device>`` result from a probe's answer ``got`` (find_ports.probe) and the
    pin (serial, where it comes from; None: the robot's files did not validate)."""
    name = "serial %s" % device
    values = {"port": port, "realpath": os.path.realpath(port)}  # type: Dict[str, Any]
    if "error" in got:
        why = one_line(got["error"])
        if "cannot open" in why and not os.path.lexists(port):
            why += (": is the adapter plugged in, and config/udev/99-omnid.rules installed? "
                    "(omnid find-ports names each port that answers)")
        elif "no Omnid controller answered" in why:
            why += ": is the controller powered, its RS-485 wired and at the link's baud rate?"
        return result(name, ERROR, why, **values)
    values.update(kind=_kind_name(got["kind"]), serial=got["serial"], firmware=got["firmware"],
                  protocol=got["protocol"])
    if values["kind"] != device:
        return result(name, ERROR, "%s: the %s controller (serial %d) answers where the %s "
                      "should: is the udev rule swapped? (omnid find-ports names each port's)"
                      % (port, values["kind"], got["serial"], device), **values)
    if pin is None:
        return result(name, WARN, "%s: %s; not compared: the robot's files do not validate "
                      "(above)" % (port, got["found"]), **values)
    expected, where = pin
    values.update(expected=expected, pinned_by=where)
    if not expected:
        return result(name, WARN, "%s: %s, not pinned: set %s: %d in %s (the drivers take the "
                      "first %s that answers)" % (port, got["found"], SERIAL_KEYS[device],
                                                  got["serial"], robot_file, device), **values)
    if expected != got["serial"]:
        return result(name, ERROR, "%s: the %s that answers has serial %d, but %s is %d: "
                      "another %s behind the port, which the driver refuses; plug in serial %d "
                      "or fix %s" % (port, device, got["serial"], where, expected, device,
                                     expected, robot_file), **values)
    return result(name, OK, "%s: %s, as %s pins" % (port, got["found"], where), **values)


# -- adapter latency ----------------------------------------------------------------------------
def udev_sets_latency(rules_file: str) -> Optional[bool]:
    """Whether the udev rules file sets latency_timer (None: no such file)."""
    try:
        with open(rules_file) as f:
            text = f.read(1 << 20)
    except OSError:
        return None
    return any("latency_timer" in line for line in text.splitlines()
               if not line.lstrip().startswith("#"))


def latency_check(device: str, port: str, sysfs: str = "/sys",
                  rules_file: Optional[str] = None) -> Dict[str, Any]:
    """``latency timer <device>``: the FTDI adapter's latency_timer behind ``port`` (sysfs under
    ``sysfs``: tests give a tree of their own); ``rules_file``: the udev rules to say whether they
    set it (default config/udev/99-omnid.rules)."""
    name = "latency timer %s" % device
    real = os.path.realpath(port)
    values = {"port": port, "realpath": real}  # type: Dict[str, Any]
    if emulated_port(port):
        return result(name, OK, "%s: no latency timer (an emulator's pty, not an FTDI adapter)"
                      % port, **values)
    m = _TTY_USB.match(real)
    if not m:
        if not os.path.exists(port):
            return result(name, INFO, "%s: not checked: no such port (see serial %s)"
                          % (port, device), **values)
        return result(name, OK, "%s: no latency timer (not an FTDI adapter: %s)"
                      % (port, real), **values)
    tty = m.group(1)
    path = os.path.join(sysfs, "bus", "usb-serial", "devices", tty, "latency_timer")
    values["sysfs"] = path
    try:
        with open(path) as f:
            text = f.read(64).strip()
    except OSError:
        return result(name, OK, "%s: no latency timer (not an FTDI adapter: %s has no %s)"
                      % (port, tty, path), **values)
    try:
        ms = int(text)
    except ValueError:
        return result(name, WARN, "%s: %s reads %r, not a number of ms" % (port, path, text),
                      **values)
    values["latency_timer_ms"] = ms
    if ms <= LATENCY_MAX_MS:
        return result(name, OK, "%s: %s latency_timer %d ms" % (port, tty, ms), **values)
    if rules_file is None:
        rules_file = os.path.join(default_config_dir(), "udev", "99-omnid.rules")
    sets = udev_sets_latency(rules_file)
    values["udev_rules"] = rules_file
    values["udev_sets_latency"] = sets
    rule = ("add the rule %s to /etc/udev/rules.d/99-omnid.rules (%s sets no latency_timer)"
            % (UDEV_RULE, rules_file) if not sets
            else "install %s (it sets latency_timer) in /etc/udev/rules.d/" % rules_file)
    return result(name, WARN, "%s: %s latency_timer %d ms (a reply waits up to that in the "
                  "adapter; the link wants 1): echo 1 | sudo tee %s now, and to keep it %s, then "
                  "sudo udevadm control --reload && sudo udevadm trigger"
                  % (port, tty, ms, "/sys/bus/usb-serial/devices/%s/latency_timer" % tty, rule),
                  **values)


# -- real time ----------------------------------------------------------------------------------
def try_sched_fifo(priority: int = RT_PRIORITY, timeout: float = 2.0) -> str:
    """omnid.link.poller.sched_fifo(priority) on a short-lived thread (the doctor's own threads
    stay at normal priority): what the link thread would get."""
    got = []  # type: List[str]
    thread = threading.Thread(target=lambda: got.append(sched_fifo(priority)),
                              name="omnid-doctor-rt", daemon=True)
    thread.start()
    thread.join(timeout)
    return got[0] if got else "normal priority (the trial thread did not finish in %g s)" % timeout


def judge_rt(got: str, rlimit: Tuple[int, int], uid: int,
             priority: int = RT_PRIORITY) -> Dict[str, Any]:
    """``rt priority`` from what sched_fifo gave a thread and RLIMIT_RTPRIO (soft, hard)."""
    def shown(v: int) -> str:
        return "unlimited" if v == resource.RLIM_INFINITY else str(v)
    values = {"priority": priority, "got": got, "rlimit_rtprio": [shown(rlimit[0]),
                                                                  shown(rlimit[1])], "uid": uid}
    if got.startswith("SCHED_FIFO"):
        return result("rt priority", OK, "the link threads may take SCHED_FIFO %d (%s)"
                      % (priority, "root" if uid == 0 else "RLIMIT_RTPRIO %s" % shown(rlimit[0])),
                      **values)
    if uid == 0:
        fix = ("root is refused here: the container or cgroup allows no real-time scheduling "
               "(docker: --cap-add=SYS_NICE --ulimit rtprio=99; or cpu.rt_runtime_us)")
    else:
        fix = ("add '%s' to /etc/security/limits.d/99-realtime.conf, sudo groupadd -f realtime "
               "&& sudo usermod -aG realtime $USER, and log in again (RLIMIT_RTPRIO is now %s)"
               % (LIMITS_LINE, shown(rlimit[0])))
    return result("rt priority", WARN, "the link threads will run at normal priority (%s): %s"
                  % (got, fix), **values)


def rt_check(priority: int = RT_PRIORITY) -> Dict[str, Any]:
    return judge_rt(try_sched_fifo(priority), resource.getrlimit(resource.RLIMIT_RTPRIO),
                    os.getuid(), priority)


def governor_check(sysfs: str = "/sys") -> Dict[str, Any]:
    """``cpu governor``: every CPU's cpufreq scaling_governor; not performance: warn."""
    base = os.path.join(sysfs, "devices", "system", "cpu")
    governors = {}  # type: Dict[str, str]
    try:
        cpus = sorted((n for n in os.listdir(base) if re.match(r"cpu[0-9]+\Z", n)),
                      key=lambda n: int(n[3:]))
    except OSError:
        cpus = []
    for cpu in cpus:
        try:
            with open(os.path.join(base, cpu, "cpufreq", "scaling_governor")) as f:
                governors[cpu] = f.read(64).strip()
        except OSError:
            pass
    if not governors:
        return result("cpu governor", INFO, "no cpufreq scaling_governor under %s (a fixed "
                      "frequency or a VM)" % base)
    slow = {c: g for c, g in governors.items() if g != "performance"}
    if slow:
        return result("cpu governor", WARN, "%s (the link threads wake every 10 ms and a "
                      "clocked-down CPU answers late): echo performance | sudo tee %s/cpu*/"
                      "cpufreq/scaling_governor, or sudo cpupower frequency-set -g performance"
                      % (", ".join("%s %s" % cg for cg in sorted(slow.items(),
                                                                   key=lambda cg: int(cg[0][3:]))),
                         "/sys/devices/system/cpu"), governors=governors)
    return result("cpu governor", OK, "performance on all %d CPUs" % len(governors),
                  governors=governors)


def kernel_check(proc: str = "/proc", sysfs: str = "/sys",
                 version: Optional[str] = None) -> Dict[str, Any]:
    """``kernel``, for information: PREEMPT_RT, and isolcpus/nohz from the command line."""
    version = os.uname().version if version is None else version
    try:
        with open(os.path.join(proc, "cmdline")) as f:
            cmdline = f.read(1 << 16).split()
    except OSError:
        cmdline = []
    tokens = [t for t in cmdline if t.split("=")[0] in ("isolcpus", "nohz", "nohz_full")]
    rt = "PREEMPT_RT" in version or "PREEMPT RT" in version
    try:
        with open(os.path.join(sysfs, "kernel", "realtime")) as f:
            rt = rt or f.read(8).strip() == "1"
    except OSError:
        pass
    return result("kernel", INFO, "%s; %s" % ("PREEMPT_RT" if rt else "not PREEMPT_RT",
                                             " ".join(tokens) if tokens else
                                             "no isolcpus or nohz on the command line"),
                  preempt_rt=rt, cmdline=tokens)


# -- clocks (pure) ------------------------------------------------------------------------------
def estimate_offset(pairs: Sequence[Tuple[float, float]]) -> Optional[float]:
    """min over (stamp, receive) pairs of receive - stamp (s): this PC's clock less the robot's
    plus the least latency, an upper bound on that offset (the min filters the latency); None
    when there are no pairs."""
    diffs = [r - s for s, r in pairs if math.isfinite(r - s)]
    return min(diffs) if diffs else None


def judge_offset(robot: str, pairs: Sequence[Tuple[float, float]],
                 window: float) -> Dict[str, Any]:
    """``clock <robot>`` from its delta/state's (header.stamp, receive time) pairs."""
    name = "clock %s" % robot
    est = estimate_offset(pairs)
    if est is None:
        return result(name, WARN, "no /%s/delta/state arrived in %g s though the master lists "
                      "it: is its delta_node ticking, and can this PC reach it (ROS_IP or "
                      "ROS_HOSTNAME on both PCs)?" % (robot, window), messages=0, window_s=window)
    values = {"offset_ms": round(1e3 * est, 3), "messages": len(pairs), "window_s": window}
    if est >= 0:
        what = ("its stamps lag this PC's clock by at most %.1f ms (offset plus latency)"
                % (1e3 * est))
    else:
        what = ("its stamps are ahead of this PC's clock by at least %.1f ms (they arrive "
                "before they were stamped)" % (-1e3 * est))
    what += ", min over %d messages" % len(pairs)
    if abs(est) > OFFSET_ERROR:
        return result(name, ERROR, "%s: install chrony; the team's stamps disagree" % what,
                      **values)
    if abs(est) > OFFSET_WARN:
        return result(name, WARN, "%s: over %.0f ms: sync the PCs' clocks (chrony, one PC the "
                      "others' server)" % (what, 1e3 * OFFSET_WARN), **values)
    return result(name, OK, what, **values)


def robots_of_topics(topics: Sequence[Sequence[str]]) -> List[str]:
    """The robots publishing /<robot>/delta/state in the master's [[topic, type], ...]."""
    out = set()
    for t in topics:
        m = _STATE_TOPIC.match(t[0])
        if m and (len(t) < 2 or t[1] in ("omnid/DeltaState", "*")):
            out.add(m.group(1))
    return sorted(out)


def header_stamp(buff: bytes) -> Optional[float]:
    """A serialized message's header.stamp (s), when its first field is a std_msgs/Header
    (uint32 seq, uint32 secs, uint32 nsecs, little-endian): DeltaState's is."""
    if len(buff) < 12:
        return None
    _, secs, nsecs = struct.unpack_from("<III", buff, 0)
    return secs + 1e-9 * nsecs


# -- clocks (the master, then rospy) ------------------------------------------------------------
class _Transport(xmlrpc.client.Transport):
    def __init__(self, timeout: float) -> None:
        super().__init__()
        self._timeout = timeout

    def make_connection(self, host: Any) -> Any:
        conn = super().make_connection(host)
        conn.timeout = self._timeout
        return conn


def master_uri() -> str:
    return os.environ.get("ROS_MASTER_URI") or "http://localhost:11311"


def ask_master(uri: str, method: str, *args: Any, timeout: float = MASTER_WAIT) -> Any:
    """The master's answer to one XML-RPC call (ROS's master API), within ``timeout``;
    OSError, or xmlrpc's errors, when it does not answer."""
    proxy = xmlrpc.client.ServerProxy(uri, transport=_Transport(timeout))
    code, status, value = getattr(proxy, method)(CALLER, *args)
    if code != 1:
        raise LookupError(status)
    return value


def _listen(robots: Sequence[str], window: float) -> Dict[str, List[Tuple[float, float]]]:
    """(header.stamp, receive time) of each robot's delta/state over ``window`` s: the ROS edge,
    omnid.nodes.clock_listen (the doctor itself stays ROS-free)."""
    from omnid.nodes.clock_listen import listen
    return listen(robots, window)


def clock_checks(ros: Optional[bool], window: float, uri: Optional[str] = None,
                 listen: Callable[[Sequence[str], float],
                                  Dict[str, List[Tuple[float, float]]]] = _listen
                 ) -> List[Dict[str, Any]]:
    """The ``clock <robot>`` results.  ``ros``: True (--ros: a master is required), False
    (--no-ros: skipped), None (when ``uri``'s master answers within MASTER_WAIT)."""
    if ros is False:
        return [result("clock", INFO, "skipped: --no-ros")]
    uri = uri or master_uri()
    try:
        topics = ask_master(uri, "getPublishedTopics", "")
        sim_time = False
        try:
            sim_time = bool(ask_master(uri, "getParam", "/use_sim_time"))
        except LookupError:  # not set
            pass
    except (OSError, LookupError, xmlrpc.client.Error, ValueError) as e:
        if ros:
            return [result("clock", ERROR, "no ROS master at %s (%s): is the team up, and "
                           "ROS_MASTER_URI its master?" % (uri, one_line(e)), master=uri)]
        return [result("clock", INFO, "skipped: no ROS master at %s (give --ros with a running "
                       "team)" % uri, master=uri)]
    if sim_time:
        return [result("clock", INFO, "skipped: the team runs on simulated time "
                       "(/use_sim_time): its stamps are not the PCs' clocks", master=uri)]
    robots = robots_of_topics(topics)
    if not robots:
        return [result("clock", WARN if ros else INFO, "no /<robot>/delta/state on the master "
                       "at %s: no robot to compare (start the team's delta_nodes)" % uri,
                       master=uri)]
    got = listen(robots, window)
    return [judge_offset(r, got.get(r, []), window) for r in robots]


# -- the whole -----------------------------------------------------------------------------------
def run(robot: str, robot_dir: str, delta_port: str, base_port: str, ros: Optional[bool] = None,
        window: float = WINDOW, config_file: Optional[str] = None, sysfs: str = "/sys",
        proc: str = "/proc", rules_file: Optional[str] = None,
        probe: Optional[Callable[[str], Dict[str, Any]]] = None,
        master: Optional[str] = None) -> List[Dict[str, Any]]:
    """Every check's result, in order."""
    if probe is None:
        probe = find_ports.probe
    ports = {"delta": delta_port, "base": base_port}
    pins, out = robot_pins(robot_dir, config_file, emulated=emulated_port(delta_port))
    out[0]["values"]["robot"] = robot
    for device in ("delta", "base"):
        out.append(judge_serial(device, ports[device], probe(ports[device]),
                                None if pins is None else pins[device],
                                os.path.join(robot_dir, ROBOT_FILE)))
    for device in ("delta", "base"):
        out.append(latency_check(device, ports[device], sysfs, rules_file))
    out.append(rt_check())
    out.append(governor_check(sysfs))
    out.append(kernel_check(proc, sysfs))
    out.extend(clock_checks(ros, window, master))
    return out


def exit_code(results: Sequence[Dict[str, Any]]) -> int:
    return EXIT_ERROR if any(r["level"] == ERROR for r in results) else 0


def text(results: Sequence[Dict[str, Any]]) -> str:
    lines = ["%-4s %s: %s" % (LABELS[r["level"]], r["check"], r["message"]) for r in results]
    n_err = sum(r["level"] == ERROR for r in results)
    n_warn = sum(r["level"] == WARN for r in results)
    lines.append("omnid doctor: %d error%s, %d warning%s (exit %d)"
                 % (n_err, "" if n_err == 1 else "s", n_warn, "" if n_warn == 1 else "s",
                    exit_code(results)))
    return "\n".join(lines)


class _Parser(argparse.ArgumentParser):
    """argparse that fails with one line and status 2 (as omnid's CLI)."""

    def error(self, message: str) -> NoReturn:
        raise DoctorUsage(message)


def parse(argv: Sequence[str]) -> argparse.Namespace:
    ap = _Parser(prog="omnid doctor", description=__doc__.split("\n\n")[0])
    ap.add_argument("--robot", default=os.environ.get("OMNID_ROBOT") or "omnid1",
                    help="the robot (default $OMNID_ROBOT, else omnid1)")
    ap.add_argument("--robot-dir", help="the robot's files (default config/robots/<robot>, as "
                    "omnid.launch's robots_dir)")
    ap.add_argument("--config", help="the robot tree under robot.yaml (default "
                    "config/omnid.yaml)")
    ap.add_argument("--delta-port", default=DEFAULT_PORTS["delta"],
                    help="default %s" % DEFAULT_PORTS["delta"])
    ap.add_argument("--base-port", default=DEFAULT_PORTS["base"],
                    help="default %s" % DEFAULT_PORTS["base"])
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--ros", dest="ros", action="store_const", const=True, default=None,
                   help="compare the robots' clocks: a ROS master is required (default: when "
                   "ROS_MASTER_URI's master answers within %g s)" % MASTER_WAIT)
    g.add_argument("--no-ros", dest="ros", action="store_const", const=False,
                   help="skip the clocks")
    ap.add_argument("--window", type=float, default=WINDOW,
                    help="s to listen to each robot's delta/state (default %g)" % WINDOW)
    ap.add_argument("--json", action="store_true", help="a JSON list of the results")
    ap.add_argument("--sysfs", default="/sys", help=argparse.SUPPRESS)  # (tests: a fake tree)
    ap.add_argument("--proc", default="/proc", help=argparse.SUPPRESS)
    args = ap.parse_args(list(argv))
    if not _ROBOT.match(args.robot):
        raise DoctorUsage("--robot: expected a robot name (a ROS namespace: a letter, then "
                          "letters, digits or _), got %r" % args.robot)
    if not (math.isfinite(args.window) and 0.0 < args.window <= WINDOW_MAX):
        raise DoctorUsage("--window: expected seconds within (0, %g], got %r"
                          % (WINDOW_MAX, args.window))
    if args.robot_dir is None:
        args.robot_dir = default_robot_dir(args.robot)
        if not os.path.isdir(args.robot_dir):
            raise DoctorUsage("--robot %s: no robot directory %s (give --robot-dir DIR: "
                              "config/robots/README.md)" % (args.robot, args.robot_dir))
    elif not os.path.isdir(args.robot_dir):
        raise DoctorUsage("--robot-dir: %s: no such directory" % args.robot_dir)
    if args.config is not None and not os.path.isfile(args.config):
        raise DoctorUsage("--config: %s: no such file" % args.config)
    for opt, port in (("--delta-port", args.delta_port), ("--base-port", args.base_port)):
        if not port:
            raise DoctorUsage("%s: expected a device path" % opt)
    return args


def main(argv: Optional[Sequence[str]] = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        args = parse(argv)
        results = run(args.robot, args.robot_dir, args.delta_port, args.base_port, ros=args.ros,
                      window=args.window, config_file=args.config, sysfs=args.sysfs,
                      proc=args.proc)
    except OmnidError as e:
        sys.stderr.write("omnid doctor: %s\n" % one_line(e))
        return EXIT_USAGE
    if args.json:
        print(json.dumps(results, indent=2, sort_keys=True))
    else:
        print(text(results))
    return exit_code(results)
