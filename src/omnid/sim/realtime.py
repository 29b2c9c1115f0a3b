"""The team simulator in real time: every robot's Delta and base firmware on a pty pair, the
physics stepped at the firmware's 800 Hz against the wall clock, for the ROS driver nodes.

``RealTimeTeam(sim, link_dir)`` takes a TeamSim from omnid.sim.batch.build_team (its physics, its
firmwares with their plants; its host-side links are not used: the drivers are the nodes) and,
on start(), opens ``link_dir/<robot>/delta`` and ``link_dir/<robot>/base``, stable symlinks to
the pty slaves that the nodes open as they would /dev/ttyUSB0.  One thread runs the loop: wait in
select() on every pty master until the next tick or until bytes arrive; advance every firmware
and the physics tick by tick to the wall clock's tick; feed the bytes that arrived to their
firmware and write its replies at once (the firmware answers from its UART interrupt).

Bytes that arrived while the loop waited are fed at the tick it last ran, before it catches up
to the wall clock.  If the loop falls behind by more than ``max_lag`` s (a loaded machine), the
missing ticks are not bunched: the simulated clock slips (``slips`` counts it).  While it
catches up, the loop looks at the ports every ``catch_up`` ticks, so a poll is answered within
that much physics rather than after the whole catch-up (the drivers wait 4 ms for a reply).

``lock`` guards the physics and the firmwares: hold it to read the truth or push the payload from
another thread.  Fault injection per robot and device: ``stop_device(i, "delta")`` stops serving
the firmware (it sees no more commands, its watchdog brakes it, as a powered-off arm's brakes
would hold; the host sees silence), ``start_device`` resumes it, ``garble(i, device, n)`` flips a
byte in each of the next n replies.
"""
import math
import os
import select
import threading
import time
from typing import Dict, List, NamedTuple, Optional, Sequence, Tuple, Union

from omnid.bag.topics import robot_names
from omnid.link.poller import sched_fifo
from omnid.sim.firmware.base import BaseFirmware
from omnid.sim.firmware.delta import DeltaFirmware
from omnid.sim.physics import RigidBody
from omnid.sim.pty import PtyPort
from omnid.sim.team import TeamSim

DEVICES = ("delta", "base")
LOOP_HZ = 800.0


class Trip(NamedTuple):
    """An emulated device's watchdog trip: robot index, device, and how long after the last
    valid command it came, on the firmware's clock (s: its watchdog, 50 ms) and on the wall
    clock since the command's bytes were read (s).  The firmware counts a command at the tick
    the loop last reached, up to ``max_lag`` behind the wall clock, so the wall figure is less
    by that lag and more by how far the loop is behind as the watchdog trips."""

    robot: int
    device: str
    firmware_s: float
    wall_s: float


Firmware = Union[DeltaFirmware, BaseFirmware]
"""A device the loop steps and serves: a robot's Delta or its base."""


class ExternalWrench:
    """A human whose wrench is set from outside (a topic): force (N, world) at a payload-frame
    point, and a torque (Nm, world), each held until ``until`` (s of simulated time)."""

    def __init__(self, handle: Sequence[float] = (0.0, 0.0, 0.0)) -> None:
        self.handle = tuple(float(h) for h in handle)
        self.force = (0.0, 0.0, 0.0)  # type: Tuple[float, ...]
        self.torque = (0.0, 0.0, 0.0)  # type: Tuple[float, ...]
        self.until = -1.0
        self.last_force = [0.0, 0.0, 0.0]
        self.last_torque = [0.0, 0.0, 0.0]
        self.body = 0

    def set(self, force: Sequence[float], torque: Sequence[float], until: float) -> None:
        if not all(map(math.isfinite, list(force) + list(torque))):
            raise ValueError("a human wrench must be finite, got %r, %r" % (force, torque))
        self.force, self.torque, self.until = tuple(force), tuple(torque), float(until)

    def __call__(self, t: float, body: RigidBody):
        if t <= self.until:
            self.last_force, self.last_torque = list(self.force), list(self.torque)
        else:
            self.last_force, self.last_torque = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
        return self.last_force, self.handle, self.last_torque


class RealTimeTeam:
    """See the module docstring.  names: the robots' namespaces (default omnid1..N)."""

    def __init__(self, sim: TeamSim, link_dir: str, names: Optional[Sequence[str]] = None,
                 loop_hz: float = LOOP_HZ, max_lag: float = 0.02,
                 realtime_priority: int = 0) -> None:
        self.sim = sim
        self.physics = sim.physics
        self.names = list(names) if names is not None else robot_names(len(sim.links))
        self.link_dir = link_dir
        self.loop_hz = float(loop_hz)
        self.max_lag = float(max_lag)
        self.catch_up = 2  # ticks stepped between looks at the ports while the loop is behind
        self.realtime_priority = int(realtime_priority)
        self.realtime = "off"  # what the loop's thread got (SCHED_FIFO, or why not)
        self.lock = threading.RLock()
        self.devices = []  # type: List[Tuple[int, str, Firmware, str]]
        for i, name in enumerate(self.names):
            self.devices.append((i, "delta", sim.links[i].firmware,
                                 os.path.join(link_dir, name, "delta")))
            self.devices.append((i, "base", sim.bases[i].firmware,
                                 os.path.join(link_dir, name, "base")))
        self._firmwares = [d[2] for d in self.devices]  # stepped every tick, in this order
        self.ports = {}  # type: Dict[Tuple[int, str], PtyPort]
        self.stopped = set()  # type: set
        self._garble = {}  # type: Dict[Tuple[int, str], int]
        self.human = ExternalWrench()
        self.physics.humans.append(self.human)
        self.slips = 0
        self.slipped = 0.0  # s of simulated time the slips gave up
        self.lag_max = 0.0  # s: the loop's worst lag behind the wall clock since timing()
        self.tick = sim.tick
        # each device's watchdog trips (Trip, told by its firmware as it trips), and when its
        # last valid command arrived (wall, monotonic s)
        self._last_command_wall = {}  # type: Dict[Tuple[int, str], float]
        self.trips = []  # type: List[Trip]
        for i, device, fw, _ in self.devices:
            fw.on_watchdog_trip = self._tripped(i, device)
        self._wall0, self._sim0 = None, self.tick  # type: Optional[float], int
        self._t0 = 0.0
        self._stop = threading.Event()
        self._thread = None  # type: Optional[threading.Thread]
        self.error = None  # type: Optional[BaseException]

    @property
    def t(self) -> float:
        """Simulated time (s)."""
        return self.tick / self.loop_hz

    def link_path(self, i: int, device: str) -> str:
        return os.path.join(self.link_dir, self.names[i], device)

    # -- life cycle -----------------------------------------------------------------------------
    def start(self) -> "RealTimeTeam":
        for i, device, _, path in self.devices:
            self.ports[(i, device)] = PtyPort(path)
        self._t0 = time.monotonic() - self.tick / self.loop_hz
        self._wall0, self._sim0 = time.monotonic(), self.tick
        self._thread = threading.Thread(target=self._run, name="omnid-sim", daemon=True)
        self._thread.start()
        return self

    def stop(self, timeout: float = 2.0) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)
        for port in self.ports.values():
            port.close()
        if self.error is not None:
            raise RuntimeError("the simulator loop failed: %r" % (self.error,))

    def __enter__(self) -> "RealTimeTeam":
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # -- faults ---------------------------------------------------------------------------------
    def stop_device(self, i: int, device: str) -> None:
        self._check(i, device)
        with self.lock:
            self.stopped.add((i, device))

    def start_device(self, i: int, device: str) -> None:
        self._check(i, device)
        with self.lock:
            self.stopped.discard((i, device))

    def garble(self, i: int, device: str, replies: int) -> None:
        self._check(i, device)
        with self.lock:
            self._garble[(i, device)] = int(replies)

    def _check(self, i: int, device: str) -> None:
        if not (isinstance(i, int) and 0 <= i < len(self.names)) or device not in DEVICES:
            raise ValueError("expected a robot index in 0..%d and a device in %s, got %r, %r"
                             % (len(self.names) - 1, DEVICES, i, device))

    # -- the loop -------------------------------------------------------------------------------
    def _advance(self, now: float) -> bool:
        """Step toward the wall clock's tick, at most ``catch_up`` ticks; True while behind."""
        target = int((now - self._t0) * self.loop_hz)
        behind = target - self.tick
        self.lag_max = max(self.lag_max, behind / self.loop_hz)
        if behind > self.max_lag * self.loop_hz:  # slip the clock rather than bunch the ticks
            self.slips += 1
            self.slipped += (behind - 1) / self.loop_hz
            self._t0 += (behind - 1) / self.loop_hz
            target = self.tick + 1
        end = min(target, self.tick + self.catch_up)
        with self.lock:
            physics = self.physics
            while self.tick < end:
                self.tick += 1
                for fw in self._firmwares:
                    fw.advance_to(self.tick)
                physics.step()
            self.sim.tick = self.tick
        return self.tick < target

    def _tripped(self, i: int, device: str):
        """Device (i, device)'s watchdog listener: records its Trip (under ``lock``, from the
        loop's firmware step)."""
        def trip(tick: int, last_valid: int) -> None:
            since = self._last_command_wall.get((i, device))
            self.trips.append(Trip(i, device, (tick - last_valid) / self.loop_hz,
                                   time.monotonic() - since if since is not None else math.nan))
        return trip

    def _run(self) -> None:
        # SCHED_FIFO where asked and allowed: the simulator stands in for microcontrollers,
        # which no host load delays
        self.realtime = sched_fifo(self.realtime_priority)
        try:
            fds = {}
            for (i, device), port in self.ports.items():
                fds[port.master_fd] = (i, device, port)
            fw_of = {(i, d): fw for i, d, fw, _ in self.devices}
            while not self._stop.is_set():
                now = time.monotonic()
                behind = self._advance(now)
                wake = self._t0 + (self.tick + 1) / self.loop_hz
                # behind: only look at the ports between chunks of the catch-up, so a late loop
                # still answers a poll within a few ticks' physics, not after the whole catch-up
                readable, _, _ = select.select(list(fds), [], [], 0.0 if behind
                                               else max(0.0, min(0.05, wake - now)))
                # bytes that arrived while this thread waited (or was kept off the CPU) count at
                # the tick it last ran, before the catch-up: a late loop must not make the
                # firmware's watchdog see a gap the host never left
                tick = self.tick
                for fd in readable:
                    i, device, port = fds[fd]
                    data = port.read()
                    if not data:
                        continue
                    with self.lock:
                        if (i, device) in self.stopped:
                            continue
                        fw = fw_of[(i, device)]
                        before = fw.last_valid_tick
                        replies = fw.receive_frames(data, tick)
                        if fw.last_valid_tick != before:  # a valid command came in
                            self._last_command_wall[(i, device)] = time.monotonic()
                        for frame in replies:
                            if self._garble.get((i, device), 0) > 0:  # flip one byte
                                frame = frame[:2] + bytes([frame[2] ^ 0x55]) + frame[3:]
                                self._garble[(i, device)] -= 1
                            port.write(frame)
        except BaseException as e:  # noqa: BLE001 - surfaced by stop()
            self.error = e

    def timing(self) -> Dict[str, float]:
        """How well the loop kept the wall clock: ``slips`` and the simulated time they gave up
        (s, since start), the worst lag behind the wall clock since the last call (s), and the
        real-time factor since start (simulated s per wall s; 1 when it kept up)."""
        wall = time.monotonic() - self._wall0 if self._wall0 is not None else 0.0
        out = {"slips": self.slips, "slipped_s": self.slipped, "lag_max_s": self.lag_max,
               "watchdog_trips": len(self.trips),
               "real_time_factor": (self.tick - self._sim0) / self.loop_hz / wall
               if wall > 0 else 1.0}
        self.lag_max = 0.0
        return out

    # -- the truth ------------------------------------------------------------------------------
    def truth(self) -> Dict[str, object]:
        """The payload's COM (m, world) and rotation, each robot's base pose (x, y, yaw), the
        humans' force (N), the simulated time (s)."""
        with self.lock:
            b = self.physics.body
            return {"t": self.t, "p": list(b.p), "R": [list(r) for r in b.R],
                    "v": list(b.v),
                    "bases": [(r.x, r.y, r.yaw) for r in self.physics.robots],
                    "human_force": list(self.physics.human_force),
                    "support": [r.force[2] for r in self.physics.robots]}
