"""The team simulation: N Delta firmware emulators, N arm controllers, N bases, one payload.

Lockstep in virtual time.  One control tick (100 Hz, ``TICKS_PER_CONTROL`` = 8 firmware ticks)
per robot: poll the Delta firmware with bytes through omnid.link.codec.CobsCrcCodec, decode its
telemetry, run the Delta node's own tick on it (omnid.driver.arm.ArmDriver: to_state, the
ArmController, the DeltaCommand), send the command; the base's commanded twist comes from the
base's driver and its Recenterer on the measured wrist offset while the arm floats.  Then 8 times: every firmware advances one loop tick
(its plant, an ArmPlant, reads the physics and stores the spring torques), then the physics
integrates one tick.  The controllers see only the telemetry, never the physics' truth: each
firmware's encoders carry the robot's mount offsets (``encoder_zero``) and each host converts
with the calibration its robot's own simulated routine gave (``calibrations``: omnid
sim-calibrate's files), or the nominal constants without one.

Each base runs the same way: the host polls the base firmware (omnid.sim.firmware.base) over its
own codec and runs the base node's own tick on the reply (omnid.driver.base.BaseDriver: wheel
odometry from the encoder counts, then the recentering twist on the wrist state the Delta's
driver reports, as delta_node publishes it to base_node, or stop while the robot's stop holds).  The firmware's wheels are a BasePlant: first-order wheels (the
profile's base lag) whose kinematic chassis twist, reduced by the robot's wheel slip, moves the
base in the physics, so odometry over-reports the travel by the slip, as on a real floor.
"""
import math
import random  # noqa: F401 (reply_loss_rng's type comment)
from typing import Any, Callable, List, Optional, Sequence, Tuple

from omnid.config import RobotConfig, robot_config_with_calibration
from omnid.control.arm_controller import ArmControlConfig, ArmController, Mode
from omnid.control.recenter import RecenterConfig, Recenterer
from omnid.control.types import ArmCommand, ArmMode
from omnid.driver.arm import COMPLIANT_MODES, ArmDriver, robot_arm_controller
from omnid.driver.base import STOP, BaseDriver, Odometry, wrist_offset
from omnid.link.codec import CobsCrcCodec
from omnid.link.messages import (
    BaseCommand,
    BasePoll,
    BaseTelemetry,
    DeltaPoll,
    DeltaState,  # noqa: F401 (last_state's type comment)
    DeltaStatus,
    DeltaTelemetry,
)
from omnid.link.poller import LinkState, PollerConfig, TickInput
from omnid.model.mecanum import MecanumGeometry, Pose2D
from omnid.model.payload import Payload
from omnid.model.sea import radians_to_ticks
from omnid.sim.firmware.base import BASE_ADDRESS, BaseFirmware
from omnid.sim.firmware.delta import DELTA_ADDRESS, DeltaFirmware
from omnid.sim.physics import TeamPhysics

TICKS_PER_CONTROL = 8
"""Firmware (and physics) ticks per control tick: 800 Hz / 100 Hz."""
_TORQUE_LIMIT = int(DeltaStatus.TORQUE_LIMIT)


DELTA_SERIAL = 1   # robot i's emulated Delta reports serial DELTA_SERIAL + i (its robot.yaml's)
BASE_SERIAL = 101  # and its base BASE_SERIAL + i

class ArmPlant:
    """The firmware's plant for robot ``index``: angles from the physics, torques stored into it.

    ``initial_phi`` (3,) rad, when given, is what the first proximal_angles() call reports: the
    firmware takes its power-on actuator angles from it, so the springs start preloaded (the
    payload was put on the braked arms and has settled).  Every later call, including the
    firmware's first loop tick, reads the physics.
    """

    FLOAT_LISTS = True
    """proximal_angles() and gimbal_angles() return lists of floats and step() takes a list: the
    firmware may skip its numpy conversions."""

    def __init__(self, physics: TeamPhysics, index: int,
                 initial_phi: Optional[Sequence[float]] = None) -> None:
        self.physics = physics
        self.index = index
        self._initial = list(initial_phi) if initial_phi is not None else None
        self._gimbal_tick = -1
        self._gimbal = [0.0, 0.0, 0.0]

    def proximal_angles(self) -> List[float]:
        """theta (3,) rad, the true proximal angles (on the first call: initial_phi)."""
        if self._initial is not None:
            initial, self._initial = self._initial, None
            return initial
        return self.physics.robots[self.index].theta

    def gimbal_angles(self) -> List[float]:
        """alpha (3,) rad (x, y, z), computed once per physics tick."""
        if self._gimbal_tick != self.physics.ticks:
            self._gimbal = self.physics.gimbal_angles(self.index)
            self._gimbal_tick = self.physics.ticks
        return self._gimbal

    def step(self, dt: float, spring_torques) -> None:
        """Store the springs' true torques (3,) Nm the firmware's drive computed; the physics
        integrates afterwards."""
        if type(spring_torques) is list and len(spring_torques) == 3 and \
                type(spring_torques[0]) is float and type(spring_torques[1]) is float and \
                type(spring_torques[2]) is float:
            self.physics.robots[self.index].tau_spring = list(spring_torques)
        else:
            self.physics.robots[self.index].tau_spring = [float(t) for t in spring_torques]


class BasePlant:
    """The base firmware's wheels for robot ``index``: omega' = (omega_cmd - omega) / T, stepped
    exactly for a held command, and the physics' chassis twist (1 - slip) H^+ omega (base_link).
    ``geometry``: MecanumGeometry; ``time_constant`` T (s); ``slip`` (fraction, [0, 1))."""

    def __init__(self, physics: TeamPhysics, index: int, geometry: MecanumGeometry,
                 time_constant: float, slip: float = 0.0) -> None:
        if not (0.0 <= slip < 1.0 and time_constant > 0.0):
            raise ValueError("BasePlant: expected 0 <= slip < 1 and time_constant > 0, got %r, %r"
                             % (slip, time_constant))
        self.physics, self.index = physics, index
        self.time_constant, self.slip = float(time_constant), float(slip)
        self._pinv = geometry.jacobian_pinv().tolist()
        self._speeds = [0.0, 0.0, 0.0, 0.0]
        self._angles = [0.0, 0.0, 0.0, 0.0]
        physics.robots[index].wheel_driven = True

    def speeds(self) -> List[float]:
        """Wheel speeds (4,) rad/s [fl, fr, rl, rr]."""
        return list(self._speeds)

    def angles(self) -> List[float]:
        """Wheel angles (4,) rad turned since start [fl, fr, rl, rr]."""
        return list(self._angles)

    def step(self, dt: float, commanded_speeds) -> None:
        cmd = commanded_speeds.tolist() if hasattr(commanded_speeds, "tolist") \
            else [float(c) for c in commanded_speeds]
        T = self.time_constant
        decay = math.exp(-dt / T)
        sp, an = self._speeds, self._angles
        for k in range(4):
            e = sp[k] - cmd[k]
            an[k] += cmd[k] * dt + e * T * (1.0 - decay)
            sp[k] = cmd[k] + e * decay
        keep = 1.0 - self.slip
        self.physics.robots[self.index].twist = [
            keep * (P[0] * sp[0] + P[1] * sp[1] + P[2] * sp[2] + P[3] * sp[3]) for P in self._pinv]


class BaseLink:
    """One robot's base host side: codec, and the base node's own tick (omnid.driver.base.
    BaseDriver: odometry from the encoder counts, the recentering twist from the wrist state
    its Delta reports, the robot's stop, the watchdog latch) on ``recenter``."""

    def __init__(self, geometry: MecanumGeometry, firmware: BaseFirmware,
                 recenter: Recenterer) -> None:
        self.geometry = geometry
        self.firmware = firmware
        self.codec = CobsCrcCodec()
        self.decoder = self.codec.decoder()
        self.sequence = 0
        self.driver = BaseDriver(geometry, recenter)
        self.last_telemetry = None  # type: Optional[BaseTelemetry]

    @property
    def odometry(self) -> Odometry:
        """base_link in odom from the wheels alone (the driver's)."""
        return self.driver.odometry

    @property
    def odom(self) -> Pose2D:
        """base_link in odom (m, rad) from the wheel encoders."""
        return self.odometry.pose

    @property
    def odom_twist(self) -> List[float]:
        """(v_x, v_y m/s, omega_z rad/s) base_link, from the wheel speeds."""
        return list(self.odometry.twist)

    def _send(self, message: object, tick: int) -> bytes:
        wire = self.codec.encode(BASE_ADDRESS, self.sequence, message)
        self.sequence = (self.sequence + 1) & 0xFFFF
        return self.firmware.receive(wire, tick)

    def _poll(self, tick: int) -> BaseTelemetry:
        replies = [p.message for p in self.decoder.feed(self._send(BasePoll(), tick))
                   if isinstance(p.message, BaseTelemetry)]
        if not replies:
            raise RuntimeError("no telemetry from the base firmware at tick %d" % tick)
        self.last_telemetry = telemetry = replies[-1]
        return telemetry

    def tick(self, tick: int, t: float) -> List[float]:
        """The base node's tick: poll, then BaseDriver.command on the reply (its inputs set
        before: set_wrist, set_stopped), the command sent; the twist commanded (zeros: stop)."""
        tel = self._poll(tick)
        command = self.driver.command(TickInput(tick, t, LinkState.OK, tel, True, 0.0))
        self._send(command, tick)
        record = self.driver.last
        assert record is not None  # (command() records every tick)
        return list(record.command)

    def drive(self, tick: int, twist: Optional[Sequence[float]]) -> None:
        """Poll (odometry), then command ``twist`` (base_link) or, with None, stop, bypassing
        the driver (a test's wheels)."""
        self.odometry.update(self._poll(tick))
        if twist is None:
            command = STOP
        else:
            command = BaseCommand.twist(float(twist[0]), float(twist[1]), float(twist[2]))
        self._send(command, tick)


def recenter_twist(recenter: Recenterer, controller: ArmController, command: Optional[ArmCommand],
                   wrist: Optional[Sequence[float]], home: Sequence[float], state: Any,
                   t: float) -> Optional[List[float]]:
    """The simulated base's twist (v_x, v_y, omega_z) for this tick as the batch simulator gave
    it before its bases ran the base node's driver: the recentering step on the wrist's offset
    from home and the gimbal yaw while the arm is compliant (gravity compensation or a float
    mode, torque commands flowing), else None (stop; the recenterer resets), on the odometry the
    arm was given.  The replay of such older bags (omnid.analysis.replay) calls it."""
    floating = controller.mode.value in COMPLIANT_MODES and command is not None \
        and command.mode is ArmMode.TORQUE
    if not floating or wrist is None:
        recenter.reset()
        return None
    tw = recenter.step(t, wrist[0] - home[0], wrist[1] - home[1],
                       float(state.gimbal_angles[2]),
                       base_velocity=controller.base_twist[:3])  # the odometry the arm was given
    return [tw.v_x, tw.v_y, tw.omega_z]


class RobotLink:
    """One robot's host side: codec, calibration, controller, recenterer, counters."""

    def __init__(self, cfg: RobotConfig, firmware: DeltaFirmware, controller: ArmController,
                 recenter: Recenterer) -> None:
        self.cfg = cfg
        self.firmware = firmware
        self.controller = controller
        self.recenter = recenter
        self.driver = ArmDriver(cfg, controller)
        self.codec = CobsCrcCodec()
        self.decoder = self.codec.decoder()
        self.sequence = 0
        self.home = [float(v) for v in cfg.delta.home_position]
        self.torque_limit_reports = 0
        self.brake_commands = 0
        self.last_command = None  # type: Optional[ArmCommand]
        self.last_command_sequence = 0
        # the raw telemetry the controller last consumed
        self.last_telemetry = None  # type: Optional[DeltaTelemetry]
        self.last_state = None  # type: Optional[DeltaState]
        self.wrist = None  # type: Optional[List[float]]  # measured gimbal centre (m, delta_base)
        self._was_unbraked = False
        # a lossy link (a test's fault): each tick's reply lost with this probability, drawn
        # from reply_loss_rng; the tick then runs as the DevicePoller runs one without a reply
        self.reply_loss = 0.0
        self.reply_loss_rng = None  # type: Optional[random.Random]
        self.missed_ticks = 0
        self.lost_replies = 0

    def _send(self, message: object, tick: int) -> bytes:
        wire = self.codec.encode(DELTA_ADDRESS, self.sequence, message)
        self.sequence = (self.sequence + 1) & 0xFFFF
        return self.firmware.receive(wire, tick)

    def _missed(self, tick: int) -> None:
        """A tick whose reply was lost, as the DevicePoller runs it: the last telemetry, not
        fresh; OK inside the stale tier (stale_after_ticks), STALE beyond; the command the
        driver gives, if any, sent (None: nothing on the wire)."""
        self.missed_ticks += 1
        self.lost_replies += 1
        m = self.missed_ticks
        state = LinkState.OK if m < PollerConfig().stale_after_ticks else LinkState.STALE
        command = self.driver.command(TickInput(tick, tick / 800.0, state, self.last_telemetry,
                                                False, 0.01 * m, m))
        if command is not None:
            self._send(command, tick)

    def control(self, tick: int) -> None:
        """Poll, step the controller, command; set the base's twist command target."""
        if self.reply_loss and self.last_telemetry is not None \
                and self.reply_loss_rng is not None \
                and self.reply_loss_rng.random() < self.reply_loss:
            self._missed(tick)
            return
        self.missed_ticks = 0
        reply = self._send(DeltaPoll(), tick)
        replies = [p.message for p in self.decoder.feed(reply)
                   if isinstance(p.message, DeltaTelemetry)]
        if not replies:
            raise RuntimeError("no telemetry from the Delta firmware at tick %d" % tick)
        self.last_telemetry = replies[-1]
        # the Delta node's own tick (omnid.driver.arm): to_state, the controller, the command
        command = self.driver.command(TickInput(tick, tick / 800.0, LinkState.OK,
                                                self.last_telemetry, True, 0.0))
        record = self.driver.last
        assert record is not None and record.state is not None  # (a fresh telemetry's tick)
        state, cmd = record.state, record.command
        self.last_state, self.last_command = state, cmd
        self.wrist = list(record.wrist) if record.wrist is not None else None
        if int(state.status) & _TORQUE_LIMIT:  # plain int operations: IntFlag's are slow
            self.torque_limit_reports += 1
        if cmd.mode is ArmMode.BRAKE:
            if self._was_unbraked:
                self.brake_commands += 1
            self._was_unbraked = False
        else:
            self._was_unbraked = True
        self.last_command_sequence = self.sequence
        self._send(command, tick)

    def wrist_input(self, t: float) -> Tuple[float, float, float, float, bool]:
        """(t, dx, dy, alpha_z, compliant) of the driver's last tick, as delta_node reports it
        on delta/state and base_node takes it (zeros and not compliant without a wrist)."""
        record = self.driver.last
        if record is None or record.wrist is None or record.state is None:
            return (t, 0.0, 0.0, 0.0, False)
        dx, dy = wrist_offset(record.wrist, self.home)
        return (t, dx, dy, float(record.state.gimbal_angles[2]), record.compliant)

    def arm_state(self) -> Tuple[str, float]:
        """(mode, load N) of the driver's last tick, as delta_node reports them on delta/state
        (the base's teleop gate): ('', NaN) before the first tick."""
        record = self.driver.last
        return ("", math.nan) if record is None else (record.mode, record.load)

class TeamSim:
    """Firmwares, controllers and physics in lockstep (see the module docstring).

    cfg: the robots' nominal configuration (all robots alike); payload: the payload *file* the
    controllers use; physics: the truth; initial_phi: per robot the preloaded actuator angles
    (or None: springs relaxed); control: ArmControlConfig (default cfg.control); recenter:
    RecenterConfig (default cfg.recenter); wheel_slip: per robot (fraction, default 0); base_lag:
    the wheels' time constant (s, default the physics' base_lag).
    """

    def __init__(self, cfg: RobotConfig, payload: Optional[Payload], physics: TeamPhysics,
                 initial_phi: Optional[Sequence[Optional[Sequence[float]]]] = None,
                 control: Optional[ArmControlConfig] = None,
                 recenter: Optional[RecenterConfig] = None,
                 wheel_slip: Optional[Sequence[float]] = None,
                 base_lag: Optional[float] = None,
                 encoder_zero: Optional[Sequence[Sequence[float]]] = None,
                 calibrations: Optional[Sequence[Optional[dict]]] = None) -> None:
        self.cfg = cfg
        self.payload = payload
        self.physics = physics
        self.tick = 0
        self.links = []  # type: List[RobotLink]
        self.taps = []  # type: List[Callable[[TeamSim], None]]
        bits = cfg.sea.encoder_bits
        for i in range(len(physics.robots)):
            phi = initial_phi[i] if initial_phi is not None else None
            r = physics.robots[i]  # the springs' sensing errors: the firmware owns the springs
            # each encoder's mount offset shifts both its readings (the spring's unchanged)
            zero = [radians_to_ticks(float(z), bits)
                    for z in (encoder_zero[i] if encoder_zero is not None else (0.0,) * 3)]
            fw = DeltaFirmware(plant=ArmPlant(physics, i, phi), serial_number=DELTA_SERIAL + i,
                               params=cfg.sea, gimbal_bits=cfg.gimbal_encoder_bits,
                               spring_gain_error=r.torque_gain_error, spring_bias=r.torque_bias,
                               proximal_zero=zero, actuator_zero=zero)
            host = cfg
            section = calibrations[i] if calibrations is not None else None
            if section is not None:  # what omnid calibrate robot fitted for this robot
                host = robot_config_with_calibration(cfg, section)
            ctrl = robot_arm_controller(host, payload, i, control, robot="omnid%d" % (i + 1))
            self.links.append(RobotLink(host, fw, ctrl, Recenterer(recenter or cfg.recenter)))
        lag = physics.base_lag if base_lag is None else base_lag
        self.bases = []  # type: List[BaseLink]
        for i, r in enumerate(physics.robots):
            slip = wheel_slip[i] if wheel_slip is not None else 0.0
            plant = BasePlant(physics, i, cfg.base, lag, slip)
            self.bases.append(BaseLink(cfg.base, BaseFirmware(cfg.base, plant,
                                                              serial_number=BASE_SERIAL + i),
                                       self.links[i].recenter))  # the same Recenterer

    @property
    def t(self) -> float:
        """Virtual time, s."""
        return self.tick / 800.0

    def request(self, mode: Mode,
                on_tick: Optional[Callable[["TeamSim"], None]] = None) -> List[str]:
        """Ask every robot for ``mode`` as its Delta node does: queued on its driver
        (omnid.driver.arm.ArmDriver.request; refused there while the robot's stop holds),
        applied before the next control tick's step, which this runs (``on_tick`` as
        control_step's).  Each robot's answer, '' when accepted."""
        pending = [link.driver.request(mode) for link in self.links]
        self.control_step(on_tick)
        return [r.result[1] if r.result is not None else "no answer from the driver"
                for r in pending]

    def advance_firmware(self) -> None:
        """One firmware tick of every Delta and base (the physics not yet stepped)."""
        self.tick += 1
        for link in self.links:
            link.firmware.advance_to(self.tick)
        for base in self.bases:
            base.firmware.advance_to(self.tick)

    def advance(self) -> None:
        """One firmware and physics tick (no host traffic: alone, the robots powered on before
        their nodes run, the firmwares keeping their modes; braked at power-on)."""
        self.advance_firmware()
        self.physics.step()

    def host_tick(self) -> None:
        """Every robot's hosts for one control tick: the Delta node's (poll, driver, command)
        and the base's (poll, odometry, the recentering twist or stop)."""
        t = self.t
        for link, base, robot in zip(self.links, self.bases, self.physics.robots):
            if link.cfg.stop.team:  # team_monitor's /team/heartbeat, heard every tick
                link.driver.heartbeat()
            was = link.driver.stop.stopped
            link.driver.base_twist(base.odometry.twist)  # as delta_node hears base_node's odom
            link.control(self.tick)
            # what delta_node publishes on delta/state and base_node takes from it
            base.driver.set_stopped(link.driver.stop.stopped)
            base.driver.set_wrist(*link.wrist_input(t), *link.arm_state())
            robot.twist_cmd = base.tick(self.tick, t)
            stop = link.driver.stop
            if link.cfg.stop.team and stop.stopped and not was and stop.source != "team":
                # delta_node's /team/stop: its own stop, heard by the others for their next tick
                for other in self.links:
                    if other is not link and other.cfg.stop.team:
                        other.driver.team_stop("%s stopped: %s" % (link.controller.robot,
                                                                   stop.reason))

    def control_step(self, on_tick: Optional[Callable[["TeamSim"], None]] = None) -> None:
        """One control tick (host_tick, the taps), then TICKS_PER_CONTROL firmware+physics
        ticks; ``on_tick(self)`` after each physics tick."""
        self.host_tick()
        for tap in self.taps:  # e.g. a bag recorder: what the controllers consumed and sent
            tap(self)
        for _ in range(TICKS_PER_CONTROL):
            self.advance()
            if on_tick is not None:
                on_tick(self)

    def run(self, duration: float, on_tick: Optional[Callable[["TeamSim"], None]] = None) -> None:
        """Control ticks for ``duration`` s of virtual time."""
        n = int(math.ceil(duration * 100.0 - 1e-9))
        for _ in range(n):
            self.control_step(on_tick)
