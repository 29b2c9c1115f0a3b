"""Helpers shared by the test modules: bounded waits, host ends of a link, hypothesis strategies.

``conftest.py`` puts this directory on ``sys.path``, so a test module says ``from support import
...``.  Importing this module needs neither pyserial nor a pty: ``SerialHost`` imports pyserial
when one is made.  Nor does it load the robot's configuration or the scenarios: ``CFG``, ``KIN``,
``K``, ``HOME`` (the shipped robot) and ``PVC``, ``GRASPS`` (the PVC assembly's file) are loaded
on first use, the simulator inside the functions that run it.
"""
import collections
import functools
import math
import os
import signal
import subprocess
import threading
import time
from typing import Any, Callable, Optional

from hypothesis import strategies as st

from omnid.link.codec import CobsCrcCodec
from omnid.link.messages import (
    BaseCommand,
    BasePoll,
    BaseTelemetry,
    CommandFlags,
    DeltaCommand,
    DeltaMode,
    DeltaPoll,
    DeltaTelemetry,
    Identify,
    Identity,
)
from omnid.tools.layers import repository_root

CODEC = CobsCrcCodec()
DEADLINE = 5.0  # s: generous, for a loaded 2-core machine; never reached when things work
PAUSE = 0.002  # s between two looks at a condition


# -- waiting on a condition -----------------------------------------------------------------------

def wait_until(predicate: Callable[[], Any], timeout: float = DEADLINE,
               what: Optional[str] = None) -> Any:
    """Poll ``predicate`` until it returns something truthy and return that value; fail with an
    AssertionError naming ``what`` (by default the predicate) once ``timeout`` s have passed."""
    deadline = time.monotonic() + timeout
    pause = threading.Event()
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError("timed out after %g s waiting for %s"
                                 % (timeout, what if what is not None else repr(predicate)))
        pause.wait(PAUSE)


# -- host ends of a link --------------------------------------------------------------------------

class SerialHost:
    """The robot PC's end as bytes: pyserial on the link path, the protocol's codec."""

    def __init__(self, path, address=0x10):
        import serial  # here, so that modules without pyserial can still import this one

        self.ser = serial.Serial(path, 1000000, timeout=0.01, write_timeout=0.1)
        self.address = address
        self.decoder = CODEC.decoder()
        self.seq = 0
        self.packets = collections.deque()

    def send(self, message):
        self.ser.write(CODEC.encode(self.address, self.seq, message))
        self.seq = (self.seq + 1) & 0xFFFF

    def receive(self, timeout=DEADLINE):
        """The next packet and the time it was read (monotonic s), or None after ``timeout``."""
        deadline = time.monotonic() + timeout
        while not self.packets:
            if time.monotonic() > deadline:
                return None
            data = self.ser.read(max(1, self.ser.in_waiting))
            now = time.monotonic()
            self.packets.extend((p, now) for p in self.decoder.feed(data))
        return self.packets.popleft()

    def request(self, message, timeout=DEADLINE):
        """Send ``message``; the next packet, or None after ``timeout``."""
        self.send(message)
        got = self.receive(timeout)
        return None if got is None else got[0]

    def close(self):
        self.ser.close()


class CoreHost:
    """The host end of a wire straight to one firmware core (no pty): numbers its frames, decodes
    the replies, polls with ``poll_message``."""

    def __init__(self, device, address, poll_message):
        self.device = device
        self.address = address
        self.poll_message = poll_message
        self.decoder = CODEC.decoder()
        self.seq = 0

    def send(self, message, tick, address=None):
        """Send one message at ``tick``; returns (its sequence, the decoded reply packets)."""
        seq = self.seq
        self.seq = (self.seq + 1) & 0xFFFF
        wire = CODEC.encode(self.address if address is None else address, seq, message)
        return seq, self.decoder.feed(self.device.receive(wire, tick))

    def poll(self, tick):
        """Poll at ``tick``; the one telemetry message the device answers with."""
        _, packets = self.send(self.poll_message, tick)
        assert len(packets) == 1
        return packets[0].message

    def send_unanswered(self, message, tick):
        """Send a message the device answers with nothing (a command); returns its sequence."""
        seq, packets = self.send(message, tick)
        assert packets == []
        return seq


def host_link(path, kind="delta", **kw):
    """The package's SerialLink to the ``kind`` ("delta" or "base") device at ``path``, with the
    device's protocol address, as a driver node opens it; ``kw``: LinkConfig's other fields."""
    from omnid.link.messages import BASE_ADDRESS, DELTA_ADDRESS, DeviceKind
    from omnid.link.serial_link import LinkConfig, SerialLink

    address, device = {"delta": (DELTA_ADDRESS, DeviceKind.DELTA),
                       "base": (BASE_ADDRESS, DeviceKind.BASE)}[kind]
    return SerialLink(LinkConfig(port=path, address=address, kind=device, **kw))


def torque_then_hold(inp):
    """A Delta command function: release the brakes, 1, -1, 0.5 Nm; hold when the link is
    stale."""
    from omnid.link.poller import LinkState

    if inp.state is LinkState.STALE:
        return DeltaCommand(DeltaMode.HOLD)
    return DeltaCommand(DeltaMode.TORQUE, (1.0, -1.0, 0.5), CommandFlags.RELEASE_BRAKES)


def poll_link(link, profile, command_fn, config=None, check=None, on_report=None):
    """``link`` connected by the package's DevicePoller with ``profile`` (poller.DELTA or BASE):
    (the poller, its LinkRunner, the ReportLog every report goes to, then ``on_report``)."""
    from omnid.link.poller import DevicePoller, LinkRunner, PollerConfig, ReportLog

    log = ReportLog()
    poller = DevicePoller(link, profile, command_fn, config or PollerConfig(), check=check)
    poller.connect()

    def report(r):
        log(r)
        if on_report is not None:
            on_report(r)

    return poller, LinkRunner(poller, on_report=report), log


# -- hypothesis strategies for the message catalogue ----------------------------------------------

f32s = st.floats(width=32, allow_nan=False, allow_infinity=False)
u8, u16, u32 = st.integers(0, 0xFF), st.integers(0, 0xFFFF), st.integers(0, 0xFFFFFFFF)
ticks23, ticks12 = st.integers(0, (1 << 23) - 1), st.integers(0, 4095)


def triple(s):
    return st.tuples(s, s, s)


def quad(s):
    return st.tuples(s, s, s, s)


any_message = st.one_of(
    st.just(Identify()), st.just(DeltaPoll()), st.just(BasePoll()),
    st.builds(Identity, u8, u8, u16, u32),
    st.builds(DeltaCommand, u8, triple(f32s), u8),
    st.builds(DeltaTelemetry, triple(ticks23), triple(ticks23), triple(ticks12), triple(f32s),
              u16, u16, u32),
    st.builds(BaseCommand, u8, quad(f32s), u8),
    st.builds(BaseTelemetry, quad(st.integers(-(1 << 31), (1 << 31) - 1)), quad(f32s), u16, u16,
              u32),
)


# -- the shipped robot's arm controller, ticked with the arm still (test/control) ----------------

DT = 0.01  # s: the controllers' 100 Hz tick


@functools.lru_cache(maxsize=None)
def _robot():
    """The shipped robot's configuration and the constants made from it, loaded once."""
    from omnid.config import load_robot_config
    from omnid.control.arm import ArmKinematics

    cfg = load_robot_config()
    return {"CFG": cfg, "KIN": ArmKinematics(cfg.delta, cfg.masses), "K": cfg.sea.stiffness,
            "HOME": cfg.delta.home_angles}


@functools.lru_cache(maxsize=None)
def _pvc():
    """The PVC assembly's payload file and its grasp positions, loaded once."""
    from omnid.config import default_config_dir, load_payload

    path = default_config_dir() + "/payloads/pvc_pipes.yaml"
    return {"PVC": path, "GRASPS": [g.position for g in load_payload(path).grasps]}


def __getattr__(name):
    """The constants loaded on first use (PEP 562): CFG, KIN, K, HOME, PVC, GRASPS."""
    if name in ("CFG", "KIN", "K", "HOME"):
        return _robot()[name]
    if name in ("PVC", "GRASPS"):
        return _pvc()[name]
    raise AttributeError("module %r has no attribute %r" % (__name__, name))


def measure(theta, f_load, alpha=(0.0, 0.0, 0.0), t=0.0, fresh=True, braked=False):
    """The arm at rest at theta carrying its own weight and pushing f_load (N) on the payload."""
    import numpy as np

    from omnid.control.types import ArmMeasurement

    kin, k = _robot()["KIN"], _robot()["K"]
    snap = kin.evaluate(theta)
    tau = snap.joint_torques(np.add(kin.f_manip(snap), f_load))
    theta = np.asarray(theta, dtype=float)
    return ArmMeasurement(t, theta, theta + np.asarray(tau) / k, np.asarray(alpha, dtype=float),
                          np.asarray(tau), fresh, braked)


def run_startup(ctl, theta, f_load, alpha=(0.0, 0.0, 0.0), seconds=1.0, t0=0.0):
    """Tick at 100 Hz with the arm still; returns the last command and the time reached."""
    t = t0
    cmd = None
    for _ in range(int(round(seconds / DT))):
        cmd = ctl.step(measure(theta, f_load, alpha, t))
        t += DT
    return cmd, t


def started(mode, payload=None, grasp_index=0, f_load=(0.0, 0.0, 0.0), alpha=(0.0, 0.0, 0.0),
            config=None, theta=None):
    """(controller, last command, time reached): ``mode`` asked at theta (HOME), 1 s of start-up."""
    from omnid.control.arm_controller import ArmControlConfig, ArmController

    config = ArmControlConfig() if config is None else config
    theta = _robot()["HOME"] if theta is None else theta
    ctl = ArmController(_robot()["KIN"], config, payload, grasp_index)
    ctl.step(measure(theta, f_load, alpha, 0.0))
    ok, why = ctl.request(mode)
    assert ok, why
    cmd, t = run_startup(ctl, theta, f_load, alpha, seconds=1.0, t0=DT)
    return ctl, cmd, t


# -- the PVC assembly held still (test/analysis, test/bag) ---------------------------------------

def holds(mass, com, tilts):
    """Per segment, per robot: the forces that hold a rigid payload still at each tilt (the
    least-norm solution of the six equilibrium equations), in each robot's frame (here all the
    same: world), and the payload rotations."""
    import numpy as np

    from omnid.model.gimbal import rotation_from_rpy

    forces, rotations = [], []
    p = np.asarray(_pvc()["GRASPS"])
    for roll, pitch in tilts:
        R = np.asarray(rotation_from_rpy(roll, pitch, 0.3))
        w = np.array([0.0, 0.0, -9.81 * mass])
        rc = R @ np.asarray(com)
        # sum f = -w; sum (R p_i) x f_i = -(R c) x w
        A = np.zeros((6, 3 * len(p)))
        for i, pi in enumerate(p):
            r = R @ pi
            A[0:3, 3 * i:3 * i + 3] = np.eye(3)
            A[3:6, 3 * i:3 * i + 3] = [[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]]
        b = np.concatenate([-w, -np.cross(rc, w)])
        f = np.linalg.lstsq(A, b, rcond=None)[0].reshape(-1, 3)
        forces.append(list(f))
        rotations.append([R] * len(p))
    return forces, rotations


# -- the simulated team floating the PVC assembly (test/safety, test/driver) ---------------------

def pvc_float_team():
    """The pvc_float scenario's simulated team, started and floating (4 s of start-up allowed)."""
    from omnid.scenarios.common import load_spec, setup_team, start_float
    from omnid.sim.batch import Recorder

    sim = setup_team(load_spec("pvc_float"), None, None)
    assert start_float(sim, Recorder(sim), 4.0) == ""
    return sim


def push_payload(sim, force, duration, after=0.0):
    """Push along +x for ``duration`` s, then ``after`` s more; per tick (t, payload speed,
    payload height) and the robots' modes."""
    from omnid.sim.humans import SteadyPush

    t0 = sim.t
    sim.physics.humans[:] = [SteadyPush(t0, duration, (force, 0.0, 0.0))]
    trace = []
    for _ in range(int(round((duration + after) * 100))):
        sim.control_step()
        b = sim.physics.body
        trace.append((sim.t - t0, math.sqrt(sum(v * v for v in b.v)), b.p[2],
                      tuple(l.controller.mode for l in sim.links)))
    return trace


# -- processes the ROS tests start (test/ros) ----------------------------------------------------

def interrupt(proc):
    """Ctrl-C to a roslaunch, as a user stops it; killed if it has not ended in 30 s."""
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout=10)


def msg_fields(typename):
    """The field names of msg/<typename>.msg, in order, without the header (the oracle the
    nodes' message builders are checked against)."""
    names = []
    path = os.path.join(repository_root(), "msg", typename + ".msg")
    for line in open(path, encoding="utf-8"):
        line = line.split("#")[0].strip()
        if line and "=" not in line:
            names.append(line.split()[1])
    return [n for n in names if n != "header"]
