"""The emulated Delta controller: three SEA torque loops at 800 Hz, encoders, brakes, watchdog.

Per joint i the spring torque is tau_i = k (phi_i - theta_i) (Nm; phi the actuator angle before
the spring, theta the proximal angle after it, rad, docs/conventions.md).  The actuator is a
physical drive (omnid.sim.firmware.drive): motor and gearhead inertia through the 42.9:1
reduction, the firmware's 800 Hz PID on the measured spring torque in torque mode (the paper's
"800 Hz PID joint controllers"), a PID on the actuator angle in hold, the drive's friction and
peak torque, the brake's rating, the springs' travel stop.  The step response (a 5 Nm step on a
blocked joint settles in under 0.1 s, the paper) and the bandwidth (20-30 Hz, the paper) are
what those numbers give, measured by omnid.sim.sea_scenarios.  Brake locks the motor shaft; the
springs slip it beyond the brake's rating.  The spring torques act on the plant
(omnid.sim.firmware.plants) every tick.

Modes, flags, status bits, the torque clamp and the watchdog follow docs/protocol.md; telemetry
reports theta and phi as 23-bit ticks, alpha as 12-bit ticks (omnid.model.sea.radians_to_ticks
with configurable zeros) and the measured torques k x (tick difference), exact to one count.
A non-finite plant angle is a failed encoder read: the firmware brakes (event ("brake",
"encoder_fault")), reports ENCODER_FAULT and its last good readings, refuses RELEASE_BRAKES
while the fault lasts, and leaves the plant unstepped until the readings are finite again.
"""
import dataclasses
import math
from typing import List, Optional, Sequence, Tuple, Union

import numpy as np

from omnid.link import frames
from omnid.link.messages import (
    DELTA_ADDRESS,
    DeltaCommand,
    DeltaMode,
    DeltaPoll,
    DeltaStatus,
    DeltaTelemetry,
    DeviceKind,
    Identity,
)
from omnid.model import sea
from omnid.sim.firmware.core import (
    DEFAULT_WATCHDOG_TICKS,
    DT,
    FirmwareCore,
    FirmwareError,
    check_int,
)
from omnid.sim.firmware.drive import DriveParameters, advance, clamp
from omnid.sim.firmware.plants import BlockedJoints, DeltaPlant

MOTOR_FRICTION = 0.03
"""Nm at the joint: the Coulomb friction of an unpowered actuator and its drive (relax mode)."""
COAST_TIME_CONSTANT = 0.02
"""s: how fast an unpowered actuator's spring unwinds (the drive's viscous drag over k)."""
HOME_THETA = math.radians(36.6)
"""rad: the paper's home pose, every leg (the default plant sits there)."""
Zero = Union[np.ndarray, Sequence[int]]
"""An encoder's zero readings (3,) ticks."""


def _ticks3(values: Sequence[int], bits: int, name: str) -> np.ndarray:
    if not hasattr(values, "__len__") or len(values) != 3:
        raise FirmwareError("%s: expected 3 tick counts, got %r" % (name, values))
    return np.array([check_int(v, name, 0, (1 << bits) - 1) for v in values], dtype=np.int64)


class DeltaFirmware(FirmwareCore[DeltaCommand, DeltaTelemetry]):
    """The Delta controller.  Power-on state: braked, phi = theta (springs relaxed).

    plant: a Delta plant (default BlockedJoints at the home pose); serial_number, device_kind,
    protocol_version, firmware_version (major << 8 | minor): what IDENTITY reports;
    params: the SEA (stiffness k Nm/rad, torque_limit Nm, encoder bits); drive: the actuator
    as built and the firmware's loop gains (omnid.sim.firmware.drive.DriveParameters);
    watchdog_ticks: loop ticks (40 = 50 ms);
    proximal_zero, actuator_zero (23-bit), gimbal_zero (gimbal_bits): the encoder reading at
    angle 0 (3 each); frame_version: see FirmwareCore.

    The physical springs: their true torque is (k (phi - theta) - spring_bias) /
    (1 + spring_gain_error) (Nm), so the true stiffness is k / (1 + gain) and the true zero lies
    spring_bias / k rad from the firmware's.  The drive feels it, and it is what the plant is
    given (plant.step's spring torques); the firmware itself reads k (phi - theta).  In relax
    mode an unpowered actuator coasts until that torque is within its Coulomb friction
    ``motor_friction`` (Nm at the joint), relaxing with ``coast_time_constant`` (s): the spring
    zero a relaxed joint shows is off by up to motor_friction / k, on the side it came from.
    """

    POLL = DeltaPoll
    COMMAND = DeltaCommand
    WATCHDOG_EVENT = "brake"

    def __init__(self, plant: Optional[DeltaPlant] = None, serial_number: int = 0,
                 address: int = DELTA_ADDRESS, device_kind: int = int(DeviceKind.DELTA),
                 protocol_version: int = frames.PROTOCOL_VERSION, firmware_version: int = 0x0100,
                 params: sea.SeaParameters = sea.SeaParameters(),
                 drive: DriveParameters = DriveParameters(),
                 watchdog_ticks: int = DEFAULT_WATCHDOG_TICKS,
                 proximal_zero: Sequence[int] = (0, 0, 0),
                 actuator_zero: Sequence[int] = (0, 0, 0),
                 gimbal_zero: Sequence[int] = (0, 0, 0),
                 gimbal_bits: int = sea.GIMBAL_ENCODER_BITS,
                 frame_version: int = frames.PROTOCOL_VERSION,
                 spring_gain_error: Sequence[float] = (0.0, 0.0, 0.0),
                 spring_bias: Sequence[float] = (0.0, 0.0, 0.0),
                 motor_friction: float = MOTOR_FRICTION,
                 coast_time_constant: float = COAST_TIME_CONSTANT) -> None:
        identity = Identity(check_int(device_kind, "device_kind", 0, 255),
                            check_int(protocol_version, "protocol_version", 0, 255),
                            check_int(firmware_version, "firmware_version", 0, 0xFFFF),
                            check_int(serial_number, "serial_number", 0, 0xFFFFFFFF))
        super().__init__(address, identity, watchdog_ticks, frame_version)
        if not isinstance(params, sea.SeaParameters):
            raise FirmwareError("params: expected omnid.model.sea.SeaParameters, got %r"
                                % (params,))
        self.params = params
        self.plant = plant if plant is not None \
            else BlockedJoints(np.full(3, HOME_THETA))  # type: DeltaPlant
        for method in ("proximal_angles", "gimbal_angles", "step"):
            if not callable(getattr(self.plant, method, None)):
                raise FirmwareError("plant: expected an object with %s(), got %r"
                                    % (method, self.plant))
        self.gimbal_bits = check_int(gimbal_bits, "gimbal_bits", 1, 16)
        bits = params.encoder_bits
        # a test may set a zero to a plain sequence afterwards (_telemetry takes either)
        self.proximal_zero = _ticks3(proximal_zero, bits, "proximal_zero")  # type: Zero
        self.actuator_zero = _ticks3(actuator_zero, bits, "actuator_zero")  # type: Zero
        self.gimbal_zero = _ticks3(gimbal_zero, self.gimbal_bits, "gimbal_zero")  # type: Zero
        if not isinstance(drive, DriveParameters):
            raise FirmwareError("drive: expected omnid.sim.firmware.drive.DriveParameters, got %r"
                                % (drive,))
        if drive.peak_torque < params.torque_limit:
            raise FirmwareError("drive.peak_torque: expected at least the set-points' clamp, "
                                "params.torque_limit %g Nm, got %g" % (params.torque_limit,
                                                                     drive.peak_torque))
        self.drive = drive
        self.spring_gain_error = [float(v) for v in spring_gain_error]
        self.spring_bias = [float(v) for v in spring_bias]
        if len(self.spring_gain_error) != 3 or len(self.spring_bias) != 3 or not all(
                math.isfinite(v) for v in self.spring_gain_error + self.spring_bias) or any(
                v <= -1.0 for v in self.spring_gain_error):
            raise FirmwareError("spring_gain_error, spring_bias: expected 3 finite numbers each "
                                "(gains > -1), got %r, %r" % (spring_gain_error, spring_bias))
        for name, value in (("motor_friction", motor_friction),
                            ("coast_time_constant", coast_time_constant)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0.0):
                raise FirmwareError("%s: expected a number >= 0, got %r" % (name, value))
        self.motor_friction = float(motor_friction)
        self._coast_decay = math.exp(-DT / coast_time_constant) if coast_time_constant > 0 \
            else 0.0
        # the loop's state in plain floats, one per joint (numpy on 3-vectors costs more in
        # dispatch than the arithmetic; the operations and their order are the array ones)
        self._resolution = params.angle_resolution
        res = self._resolution
        self._phi = [float(v) for v in
                     np.array(self.plant.proximal_angles(), dtype=float).reshape(3)]
        self._phi_dot = [0.0, 0.0, 0.0]
        self._theta_q = [round(v / res) * res if math.isfinite(v) else v for v in self._phi]
        self._phi_hold = list(self._phi)
        # the loops' state per joint: integrator, last measured value (torque or angle)
        self._integral = [0.0, 0.0, 0.0]
        self._last_measured = [0.0, 0.0, 0.0]
        self._tau_set = [0.0, 0.0, 0.0]
        self._mode = DeltaMode.BRAKE
        self.torque_limited = False  # a set-point was clamped since the last telemetry
        self.encoder_fault = False  # the last encoder read failed (a non-finite plant angle)
        readings = self._read()
        if readings is None:
            raise FirmwareError("plant: expected finite initial angles, got %r"
                                % (self.plant.proximal_angles(),))
        self._last_readings = readings

    # -- state, for tests and tools -------------------------------------------------------------
    @property
    def mode(self) -> DeltaMode:
        """The mode in force (BRAKE while the brakes are engaged)."""
        return self._mode

    @property
    def brakes_engaged(self) -> bool:
        return self._mode == DeltaMode.BRAKE

    def actuator_angles(self) -> np.ndarray:
        """phi (3,) rad, exact (not quantised)."""
        return np.array(self._phi)

    def torque_setpoints(self) -> np.ndarray:
        """The clamped set-points in force (3,) Nm."""
        return np.array(self._tau_set)

    def spring_torques(self) -> np.ndarray:
        """k (phi - theta) (3,) Nm, exact (not quantised): the springs' torque as the firmware
        reads it (what acts on the plant is the true torque: the sensing errors removed)."""
        return self.params.stiffness * (np.array(self._phi)
                                        - np.asarray(self.plant.proximal_angles()))

    def status(self) -> DeltaStatus:
        """The status bits the next telemetry would carry."""
        return DeltaStatus(self._status_bits())

    def _status_bits(self) -> int:
        """status() as a plain int (IntFlag's operators are slow on the per-poll path)."""
        mode = self._mode
        if mode == DeltaMode.BRAKE:
            s = _BRAKES_ENGAGED
        elif mode == DeltaMode.HOLD:
            s = _HOLDING
        elif mode == DeltaMode.RELAX:
            s = _RELAXED
        else:
            s = _TORQUE_ACTIVE
        if self.encoder_fault:
            s |= _ENCODER_FAULT
        if self.torque_limited:
            s |= _TORQUE_LIMIT
        if self.watchdog_latched:
            s |= _WATCHDOG
        if self.command_rejected:
            s |= _COMMAND_REJECTED
        return s

    # -- the loop -------------------------------------------------------------------------------
    def _read(self) -> Optional[Tuple[List[float], List[float]]]:
        """(theta (3,), alpha (3,)) rad from the plant as float lists, or None if a reading is
        not finite."""
        plant = self.plant
        return self._readings(plant.proximal_angles(), plant.gimbal_angles())

    @staticmethod
    def _readings(theta, alpha) -> Optional[Tuple[List[float], List[float]]]:
        """_read's conversion and check of what the plant returned."""
        theta, alpha = _list3(theta), _list3(alpha)
        isfinite = math.isfinite
        if not (isfinite(theta[0]) and isfinite(theta[1]) and isfinite(theta[2])
                and isfinite(alpha[0]) and isfinite(alpha[1]) and isfinite(alpha[2])):
            return None
        return theta, alpha

    def _step(self, dt: float) -> None:
        plant = self.plant
        theta = plant.proximal_angles()
        alpha = plant.gimbal_angles()
        # _read, inline for the common case (lists of three floats, all finite; a finite sum
        # means finite terms), else _read itself
        readings = None
        if type(theta) is list and type(alpha) is list and len(theta) == 3 and len(alpha) == 3:
            t0, t1, t2 = theta
            x0, x1, x2 = alpha
            if (type(t0) is float and type(t1) is float and type(t2) is float
                    and type(x0) is float and type(x1) is float and type(x2) is float):
                total = t0 + t1 + t2 + x0 + x1 + x2
                if total - total == 0.0:
                    readings = ([t0, t1, t2], [x0, x1, x2])
        if readings is None:
            readings = self._readings(theta, alpha)
            if readings is None:  # an encoder read failed: brake, report, leave the plant alone
                if not self.encoder_fault:
                    self.encoder_fault = True
                    self._set_mode(_BRAKE)
                    self._event("brake", "encoder_fault")
                return
            t0, t1, t2 = readings[0]
        self.encoder_fault = False
        self._last_readings = readings
        res = self._resolution
        q0, q1, q2 = round(t0 / res) * res, round(t1 / res) * res, round(t2 / res) * res
        mode = self._mode
        phi = self._phi
        theta = [t0, t1, t2]
        k = self.params.stiffness
        gain, bias = self.spring_gain_error, self.spring_bias
        p = self.drive
        if mode is _RELAX:
            self._theta_q = [q0, q1, q2]
            self._phi_dot = [0.0, 0.0, 0.0]
            self._phi = phi = self._coast(phi, theta)
            torques = [(k * (phi[j] - theta[j]) - bias[j]) / (1.0 + gain[j]) for j in range(3)]
        else:
            qs = [q0, q1, q2]
            self._theta_q = qs
            phi_dot = self._phi_dot
            new_phi, new_dot, torques = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
            braked = mode is _BRAKE
            peak, band = p.peak_torque, p.integral_band
            integral, last = self._integral, self._last_measured
            for j in range(3):
                f = phi[j]
                fq = round(f / res) * res  # the actuator encoder
                if braked:
                    u = 0.0
                elif mode is _TORQUE:
                    ts = self._tau_set[j]
                    measured = k * (fq - qs[j])
                    e = ts - measured
                    u = ts + p.kp * e + p.ki * integral[j] - p.kd * (measured - last[j]) / dt
                    last[j] = measured
                    c = clamp(u, peak)
                    if c == u and -band < e < band:  # no wind-up: saturated, or in a transient
                        integral[j] += e * dt
                    u = c
                else:  # hold: the actuator angle held, the measured spring torque fed forward
                    e = self._phi_hold[j] - fq
                    u = k * (fq - qs[j]) + p.hold_kp * e + p.hold_ki * integral[j] \
                        - p.hold_kd * (fq - last[j]) / dt
                    last[j] = fq
                    c = clamp(u, peak)
                    if c == u:
                        integral[j] += e * dt
                    u = c
                nf, nd, true = advance(p, k, dt, u, braked, f, phi_dot[j], theta[j], gain[j],
                                       bias[j])
                new_phi[j], new_dot[j], torques[j] = nf, nd, true
            self._phi, self._phi_dot = new_phi, new_dot
        if getattr(plant, "FLOAT_LISTS", False):
            plant.step(dt, torques)
        else:
            plant.step(dt, np.array(torques))

    def _coast(self, phi: List[float], theta: List[float]) -> List[float]:
        """One tick of relax mode: each unpowered actuator coasts while its spring's true
        torque exceeds the motor's friction, toward the edge of that band."""
        k = self.params.stiffness
        band = self.motor_friction
        out = []
        for j in range(3):
            g, b = self.spring_gain_error[j], self.spring_bias[j]
            true = (k * (phi[j] - theta[j]) - b) / (1.0 + g)
            if true > band:
                true = band + (true - band) * self._coast_decay
            elif true < -band:
                true = -band + (true + band) * self._coast_decay
            else:
                out.append(phi[j])
                continue
            out.append(theta[j] + ((1.0 + g) * true + b) / k)
        return out

    def _on_watchdog(self) -> None:
        self._set_mode(DeltaMode.BRAKE)

    def _set_mode(self, mode: DeltaMode) -> None:
        """Enter ``mode``; the loops start bumplessly: torque with an empty integrator and the
        measured torque as its last reading, hold with the actuator angle as its target, an empty
        integrator (the measured spring torque is fed forward) and that angle as its last
        reading."""
        res, k = self._resolution, self.params.stiffness
        phi_q = [round(f / res) * res for f in self._phi]
        if mode == _TORQUE and self._mode != _TORQUE:
            self._integral = [0.0, 0.0, 0.0]
            self._last_measured = [k * (phi_q[j] - self._theta_q[j]) for j in range(3)]
        if mode == _HOLD and self._mode != _HOLD:
            self._phi_hold = list(self._phi)
            self._integral = [0.0, 0.0, 0.0]  # the springs' torque is fed forward
            self._last_measured = phi_q
        if mode == _BRAKE:
            self._phi_dot = [0.0, 0.0, 0.0]  # the brake locks the motor shaft
        member = _mode_member(mode)
        self._mode = member  # a member, so that _step may compare by identity

    # -- commands and telemetry -----------------------------------------------------------------
    def _valid(self, command: DeltaCommand) -> bool:
        try:
            known = command.mode in _MODE_VALUES
        except TypeError:  # unhashable: not equal to any mode either
            known = False
        if not known:
            return False
        torques = command.torques
        if type(torques) is tuple and len(torques) == 3:
            t0, t1, t2 = torques
            if type(t0) is float and type(t1) is float and type(t2) is float:
                isfinite = math.isfinite
                return isfinite(t0) and isfinite(t1) and isfinite(t2)
        return all(math.isfinite(t) for t in torques)

    def _apply(self, command: DeltaCommand, release: bool) -> bool:
        mode = _mode_member(command.mode)
        if mode == _TORQUE:
            limit = self.params.torque_limit
            clamped = []
            for t in command.torques:
                t = float(t)
                c = -limit if t < -limit else (limit if t > limit else t)  # as np.clip
                if c != t:
                    self.torque_limited = True
                clamped.append(float(c))
            self._tau_set = clamped
        braked = self._mode == _BRAKE
        if braked and (not release or self.encoder_fault):
            return False  # applied as brake: the brakes stay on
        self._set_mode(mode)
        return braked and mode != _BRAKE

    def _telemetry(self) -> DeltaTelemetry:
        bits = self.params.encoder_bits
        readings = self._read()  # sampled now; the last good reads if this one fails
        theta, alpha = readings if readings is not None else self._last_readings
        # the scalar paths check what they are given as the array functions do (and fall back
        # to them for anything unusual, e.g. zeros changed to something odd after construction)
        pz, az, gz = _zero_list(self.proximal_zero), _zero_list(self.actuator_zero), \
            _zero_list(self.gimbal_zero)
        fast = _telemetry_ticks(theta, self._phi, alpha, bits, self.gimbal_bits, pz, az, gz,
                                self.params.stiffness)
        if fast is not None:
            return _telemetry_message(fast[0], fast[1], fast[2], fast[3], self._status_bits(),
                                      self.applied_sequence, self.firmware_time_us,
                                      self._poll_sequence)
        prox = sea.radians_to_ticks3(theta, bits, pz)
        act = sea.radians_to_ticks3(self._phi, bits, az)
        gim = sea.radians_to_ticks3(alpha, self.gimbal_bits, gz)
        if type(az) is list and type(pz) is list and len(az) == 3 and len(pz) == 3:
            a0, a1, a2 = az
            p0, p1, p2 = pz
            zero_deflection = [int(a0) - int(p0), int(a1) - int(p1), int(a2) - int(p2)]
        else:
            zero_deflection = [int(a) - int(p) for a, p in zip(az, pz)]
        tau = sea.spring_torques_from_ticks3(self.params, act, prox, zero_deflection)
        return _telemetry_message(tuple(prox), tuple(act), tuple(gim), tuple(tau),
                                  self._status_bits(), self.applied_sequence,
                                  self.firmware_time_us, self._poll_sequence)

    def _after_telemetry(self) -> None:
        self.torque_limited = False


_MODE_VALUES = frozenset(m.value for m in DeltaMode)
_MODE_MEMBERS = {m.value: m for m in DeltaMode}


def _mode_member(mode) -> DeltaMode:
    """DeltaMode(mode): the member by a dict look-up when mode is a plain int or a member."""
    if type(mode) is int or type(mode) is DeltaMode:
        member = _MODE_MEMBERS.get(mode)
        if member is not None:
            return member
    return DeltaMode(mode)


_BRAKE = DeltaMode.BRAKE
_TORQUE = DeltaMode.TORQUE
_HOLD = DeltaMode.HOLD
_RELAX = DeltaMode.RELAX
_RELAXED = int(DeltaStatus.RELAXED)
_BRAKES_ENGAGED = int(DeltaStatus.BRAKES_ENGAGED)
_HOLDING = int(DeltaStatus.HOLDING)
_TORQUE_ACTIVE = int(DeltaStatus.TORQUE_ACTIVE)
_ENCODER_FAULT = int(DeltaStatus.ENCODER_FAULT)
_TORQUE_LIMIT = int(DeltaStatus.TORQUE_LIMIT)
_WATCHDOG = int(DeltaStatus.WATCHDOG)
_COMMAND_REJECTED = int(DeltaStatus.COMMAND_REJECTED)


_TWO_PI = 2.0 * math.pi


def _zero_list(zero: Zero) -> Sequence[int]:
    """A zero as omnid.model.sea's scalar paths take it: an array's list, anything else as is."""
    return zero.tolist() if hasattr(zero, "tolist") else zero


def _telemetry_ticks(theta, phi, alpha, bits, gimbal_bits, pz, az, gz, stiffness):
    """(prox, act, gim, tau) tuples exactly as _telemetry's calls of omnid.model.sea's scalar
    paths compute them, for the case in which all of them take their fast path (three finite
    floats per angle, three in-range int zeros, valid bit counts); else None."""
    if not (type(bits) is int and 1 <= bits <= 32 and type(gimbal_bits) is int
            and 1 <= gimbal_bits <= 32 and type(theta) is list and type(phi) is list
            and type(alpha) is list and len(theta) == 3 and len(phi) == 3 and len(alpha) == 3
            and type(pz) is list and type(az) is list and type(gz) is list
            and len(pz) == 3 and len(az) == 3 and len(gz) == 3):
        return None
    t0, t1, t2 = theta
    f0, f1, f2 = phi
    x0, x1, x2 = alpha
    if not (type(t0) is float and type(t1) is float and type(t2) is float
            and type(f0) is float and type(f1) is float and type(f2) is float
            and type(x0) is float and type(x1) is float and type(x2) is float):
        return None
    total = t0 + t1 + t2 + f0 + f1 + f2 + x0 + x1 + x2
    if total - total != 0.0:  # some angle not finite (or just a huge sum): the general path
        return None
    m = 1 << bits
    gm = 1 << gimbal_bits
    pz0, pz1, pz2 = pz
    az0, az1, az2 = az
    gz0, gz1, gz2 = gz
    if not (type(pz0) is int and type(pz1) is int and type(pz2) is int
            and type(az0) is int and type(az1) is int and type(az2) is int
            and type(gz0) is int and type(gz1) is int and type(gz2) is int
            and 0 <= pz0 < m and 0 <= pz1 < m and 0 <= pz2 < m
            and 0 <= az0 < m and 0 <= az1 < m and 0 <= az2 < m
            and 0 <= gz0 < gm and 0 <= gz1 < gm and 0 <= gz2 < gm):
        return None
    cpr = float(m)
    p0 = (round(t0 * cpr / _TWO_PI) + pz0) % m
    p1 = (round(t1 * cpr / _TWO_PI) + pz1) % m
    p2 = (round(t2 * cpr / _TWO_PI) + pz2) % m
    a0 = (round(f0 * cpr / _TWO_PI) + az0) % m
    a1 = (round(f1 * cpr / _TWO_PI) + az1) % m
    a2 = (round(f2 * cpr / _TWO_PI) + az2) % m
    gcpr = float(gm)
    gim = ((round(x0 * gcpr / _TWO_PI) + gz0) % gm, (round(x1 * gcpr / _TWO_PI) + gz1) % gm,
           (round(x2 * gcpr / _TWO_PI) + gz2) % gm)
    half = m >> 1
    scale = _TWO_PI / float(m)
    k = stiffness
    tau = (k * (float((a0 - p0 - (az0 - pz0) + half) % m - half) * scale),
           k * (float((a1 - p1 - (az1 - pz1) + half) % m - half) * scale),
           k * (float((a2 - p2 - (az2 - pz2) + half) % m - half) * scale))
    return (p0, p1, p2), (a0, a1, a2), gim, tau


def _telemetry_message(*fields) -> DeltaTelemetry:
    """DeltaTelemetry(*fields), without the frozen dataclass __init__'s setattr calls (the
    fields are what _telemetry computed: plain ints and floats, three-tuples)."""
    telemetry = _new(DeltaTelemetry)
    telemetry.__dict__.update(zip(_TELEMETRY_FIELDS, fields))
    return telemetry


_new = object.__new__
_TELEMETRY_FIELDS = tuple(f.name for f in dataclasses.fields(DeltaTelemetry))
assert not hasattr(DeltaTelemetry, "__post_init__") and "__slots__" not in DeltaTelemetry.__dict__


def _list3(values) -> List[float]:
    """A fresh list of three floats: the plant's list copied when it is one, else _floats3."""
    if type(values) is list and len(values) == 3:
        a, b, c = values
        if type(a) is float and type(b) is float and type(c) is float:
            return [a, b, c]
    return _floats3(values)


def _floats3(values) -> List[float]:
    """Three angles as Python floats: a list or tuple of three floats as is, anything else
    through numpy exactly as before (np.asarray(values, dtype=float).reshape(3))."""
    if type(values) in (list, tuple) and len(values) == 3:
        a, b, c = values
        if type(a) is float and type(b) is float and type(c) is float:
            return [a, b, c]
    return np.asarray(values, dtype=float).reshape(3).tolist()
