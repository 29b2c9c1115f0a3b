"""The message catalogue of the Delta and base controllers (docs/protocol.md is the contract).

Every message is a small frozen dataclass with a fixed little-endian payload layout (``LAYOUT``)
and a type byte (``TYPE``).  Raw values stay raw here — encoder ticks, status bits, the
firmware's microsecond clock — so bags keep what the wire carried; ``to_state`` converts to SI
units through the model's encoder functions.
"""
import enum
import math
import struct
from dataclasses import dataclass
from typing import Dict, Optional, Sequence, Tuple, Type, cast

import numpy as np

from omnid.errors import OmnidError
from omnid.model import sea
from omnid.model.mecanum import MecanumGeometry

_U16 = 0xFFFF
_U32 = 0xFFFFFFFF


class MessageError(OmnidError):
    """A message the host is asked to send that the protocol cannot carry."""


class DeviceKind(enum.IntEnum):
    DELTA = 1
    BASE = 2


class MsgType(enum.IntEnum):
    IDENTIFY = 0x01          # host -> any device: who are you?
    IDENTITY = 0x81          # reply
    DELTA_POLL = 0x10        # host -> Delta: sample and reply with telemetry
    DELTA_COMMAND = 0x11     # host -> Delta: apply on arrival, no reply
    DELTA_TELEMETRY = 0x90   # reply to DELTA_POLL
    BASE_POLL = 0x20
    BASE_COMMAND = 0x21
    BASE_TELEMETRY = 0xA0


class DeltaMode(enum.IntEnum):
    """brake: motor brakes on (holds the payload with power off); torque: track the set-points;
    hold: servo each actuator at the angle it had when hold began (springs keep compliance);
    relax: brakes off and motors unpowered, so each actuator coasts until its spring is relaxed
    (the calibration routine's spring-zero step, only with the proximal links pinned in the home
    jig: without it the arm would fall)."""

    BRAKE = 0
    TORQUE = 1
    HOLD = 2
    RELAX = 3


class DeltaStatus(enum.IntFlag):
    BRAKES_ENGAGED = 0x01
    ENCODER_FAULT = 0x02
    TORQUE_LIMIT = 0x04      # a set-point was clamped since the last telemetry
    WATCHDOG = 0x08          # latched: no valid command within the watchdog; cleared by release
    HOLDING = 0x10
    TORQUE_ACTIVE = 0x20
    COMMAND_REJECTED = 0x40  # the last command was invalid (non-finite or unknown mode)
    RELAXED = 0x80           # relax mode active: motors unpowered, the springs unwinding


class CommandFlags(enum.IntFlag):
    RELEASE_BRAKES = 0x01    # the explicit request that ends a brake (also clears WATCHDOG)


class BaseCommandKind(enum.IntEnum):
    STOP = 0
    TWIST = 1                # values = (v_x m/s, v_y m/s, omega_z rad/s, unused)
    WHEEL_SPEEDS = 2         # values = (fl, fr, rl, rr) rad/s


class BaseStatus(enum.IntFlag):
    STOPPED = 0x01           # wheels commanded to zero by stop, watchdog or fault
    WATCHDOG = 0x02          # latched; cleared by a command with RELEASE_BRAKES
    MOTOR_FAULT = 0x04
    ENCODER_FAULT = 0x08
    SPEED_LIMIT = 0x10       # wheel speeds were scaled to the limit since the last telemetry
    COMMAND_REJECTED = 0x40


# the status bits this protocol names: a reply with any other bit set comes from no firmware of
# this protocol version (the handshake checked it), and its owner counts it as a lost reply
DELTA_ADDRESS = 0x10
BASE_ADDRESS = 0x20
"""The devices' default addresses on their RS-485 links (docs/protocol.md: frames)."""
DELTA_STATUS_BITS = sum(int(m) for m in DeltaStatus)
BASE_STATUS_BITS = sum(int(m) for m in BaseStatus)

_F32_MAX = 3.4028234663852886e38


def _int(value: int, low: int, high: int, what: str, expected: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not low <= value <= high:
        raise MessageError("%s: expected %s, got %r" % (what, expected, value))
    return int(value)


def _u(value: int, mask: int, what: str) -> int:
    return _int(value, 0, mask, what, "0..%d" % mask)


def _finite(values: Sequence[float], n: int, what: str) -> Tuple[float, ...]:
    """n numbers that a little-endian f32 carries: finite and within float32's range."""
    try:
        vals = tuple(float(v) for v in values)
    except (TypeError, ValueError):
        raise MessageError("%s: expected %d numbers, got %r" % (what, n, values))
    if len(vals) != n or not all(math.isfinite(v) and abs(v) <= _F32_MAX for v in vals):
        raise MessageError("%s: expected %d finite numbers (within float32's range), got %r"
                           % (what, n, values))
    return vals


_U23 = (1 << 23) - 1
_U12 = (1 << 12) - 1


class _Empty:
    """A message without payload (identify, polls)."""

    LAYOUT = struct.Struct("<")

    def pack(self) -> bytes:
        return b""

    @classmethod
    def unpack(cls, payload: bytes) -> "_Empty":
        return cls()


@dataclass(frozen=True)
class Identify(_Empty):
    TYPE = MsgType.IDENTIFY


@dataclass(frozen=True)
class Identity:
    """device_kind (DeviceKind), protocol_version, firmware_version (major << 8 | minor), serial."""

    device_kind: int
    protocol_version: int
    firmware_version: int
    serial_number: int
    TYPE = MsgType.IDENTITY
    LAYOUT = struct.Struct("<BBHI")

    def pack(self) -> bytes:
        return self.LAYOUT.pack(_u(self.device_kind, 0xFF, "device_kind"),
                                _u(self.protocol_version, 0xFF, "protocol_version"),
                                _u(self.firmware_version, _U16, "firmware_version"),
                                _u(self.serial_number, _U32, "serial_number"))

    @classmethod
    def unpack(cls, payload: bytes) -> "Identity":
        return cls(*cls.LAYOUT.unpack(payload))

    def describe(self) -> str:
        try:
            kind = DeviceKind(self.device_kind).name.lower()
        except ValueError:
            kind = "unknown device kind %d" % self.device_kind
        return "%s controller, protocol %d, firmware %d.%d, serial %d" % (
            kind, self.protocol_version, self.firmware_version >> 8, self.firmware_version & 0xFF,
            self.serial_number)


@dataclass(frozen=True)
class DeltaPoll(_Empty):
    TYPE = MsgType.DELTA_POLL


@dataclass(frozen=True)
class DeltaCommand:
    """mode (DeltaMode), joint torque set-points (3,) Nm, flags (CommandFlags)."""

    mode: int
    torques: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    flags: int = 0
    TYPE = MsgType.DELTA_COMMAND
    LAYOUT = struct.Struct("<BB3f")

    def pack(self) -> bytes:
        tq, mode, flags = self.torques, self.mode, self.flags
        if type(tq) is tuple and len(tq) == 3 and type(mode) is int and type(flags) is int \
                and 0 <= mode <= 0xFF and 0 <= flags <= 0xFF:  # fast path: nothing to check
            t0, t1, t2 = tq
            if (type(t0) is float and type(t1) is float and type(t2) is float
                    and -_F32_MAX <= t0 <= _F32_MAX and -_F32_MAX <= t1 <= _F32_MAX
                    and -_F32_MAX <= t2 <= _F32_MAX):  # False for nan
                return _COMMAND_PACK(mode, flags, t0, t1, t2)
        return self.LAYOUT.pack(_u(self.mode, 0xFF, "mode"), _u(self.flags, 0xFF, "flags"),
                                *_finite(self.torques, 3, "torques"))

    @classmethod
    def unpack(cls, payload: bytes) -> "DeltaCommand":
        mode, flags, t1, t2, t3 = cls.LAYOUT.unpack(payload)
        if cls is DeltaCommand:  # the dataclass __init__'s result, without its setattr calls
            obj = _new(cls)
            obj.__dict__.update(mode=mode, torques=(t1, t2, t3), flags=flags)
            return obj
        return cls(mode, (t1, t2, t3), flags)


@dataclass(frozen=True)
class DeltaState:
    """Delta telemetry in SI units: angles rad, torques Nm, firmware time s."""

    proximal_angles: np.ndarray   # theta (3,)
    actuator_angles: np.ndarray   # phi (3,)
    gimbal_angles: np.ndarray     # alpha (3,) (x, y, z)
    spring_torques: np.ndarray    # k (phi - theta) from the tick difference (3,)
    joint_torques: np.ndarray     # as measured by the joint controllers (3,)
    status: DeltaStatus
    applied_sequence: int
    firmware_time: float


@dataclass(frozen=True)
class DeltaCalibration:
    """Encoder zeros (the raw reading at angle 0) and the SEA parameters (stiffness, bits).

    actuator_zero - proximal_zero is each spring's zero: the raw (actuator - proximal) reading
    with the spring relaxed.  joint_stiffness: each SEA's own k (Nm/rad), None for
    spring.stiffness on every joint (the robot calibration's fit, omnid.analysis.robot_calibration).

    The firmware's torque loop knows only its own constants: it regulates spring.stiffness x
    (raw actuator - raw proximal) (docs/protocol.md).  ``firmware_torques`` turns the torques the
    controllers want into that loop's set-points; ``nominal`` says the two agree (no conversion).
    """

    proximal_zero: Tuple[int, int, int] = (0, 0, 0)
    actuator_zero: Tuple[int, int, int] = (0, 0, 0)
    gimbal_zero: Tuple[int, int, int] = (0, 0, 0)
    spring: sea.SeaParameters = sea.SeaParameters()
    gimbal_bits: int = sea.GIMBAL_ENCODER_BITS
    joint_stiffness: Optional[Tuple[float, float, float]] = None
    serial_number: Optional[int] = None  # the Delta's it was measured on (None: not named)

    def __post_init__(self) -> None:
        ks = self.joint_stiffness
        if ks is not None and not (len(ks) == 3 and all(
                isinstance(k, (int, float)) and math.isfinite(k) and k > 0 for k in ks)):
            raise sea.EncoderError("DeltaCalibration.joint_stiffness: expected 3 positive "
                                   "numbers (Nm/rad) or None, got %r" % (ks,))
        try:
            nominal = (ks is None or all(float(k) == self.spring.stiffness for k in ks)) and all(
                int(a) == int(p) for a, p in zip(self.actuator_zero, self.proximal_zero))
        except (TypeError, ValueError, AttributeError):
            nominal = False  # unusual zeros: to_state's general path will say what is wrong
        object.__setattr__(self, "_nominal", nominal)
        # the conversion to the firmware's set-points, per joint (k_fw / k_j, k_fw zero_j):
        # computed once, not on every tick's command
        conversion = None
        if not nominal:
            try:
                k_fw = self.spring.stiffness
                conversion = tuple((k_fw / k, k_fw * z) for k, z in zip(
                    self.stiffnesses(), self.spring_zero_radians()))
            except (TypeError, ValueError, AttributeError, OmnidError):
                conversion = None  # bad zeros: to_state refuses them with the reason
        object.__setattr__(self, "_conversion", conversion)

    def stiffnesses(self) -> Tuple[float, float, float]:
        """k of each joint (Nm/rad)."""
        if self.joint_stiffness is None:
            k = self.spring.stiffness
            return (k, k, k)
        return tuple(float(v) for v in self.joint_stiffness)  # type: ignore[return-value]

    def spring_zero_radians(self) -> Tuple[float, float, float]:
        """Each spring's zero as a deflection (rad) of the raw readings: the firmware's zero
        deflection is 0 ticks, so this is how far the true zero is from it."""
        bits = self.spring.encoder_bits
        return tuple(sea.counts_to_radians(sea.wrap_counts(int(a) - int(p), bits), bits)
                     for a, p in zip(self.actuator_zero, self.proximal_zero))

    @property
    def nominal(self) -> bool:
        """The firmware's constants are the true ones: torques go to it unconverted."""
        return self._nominal  # type: ignore[attr-defined]

    def firmware_torques(self, torques: Sequence[float]) -> Tuple[float, float, float]:
        """The firmware set-points (Nm in its units) that give ``torques`` (Nm) in the springs:
        the deflection tau / k_j + zero_j, times the firmware's k."""
        conversion = self._conversion  # type: ignore[attr-defined]
        if conversion is None:
            return tuple(float(t) for t in torques)  # type: ignore[return-value]
        (a0, b0), (a1, b1), (a2, b2) = conversion
        t0, t1, t2 = torques
        return (a0 * float(t0) + b0, a1 * float(t1) + b1, a2 * float(t2) + b2)

    def true_torques(self, firmware_torques: Sequence[float]) -> Tuple[float, float, float]:
        """firmware_torques' inverse: the spring torques (Nm) the firmware's set-points give."""
        conversion = self._conversion  # type: ignore[attr-defined]
        if conversion is None:
            return tuple(float(t) for t in firmware_torques)  # type: ignore[return-value]
        return tuple((float(t) - b) / a for t, (a, b) in zip(
            firmware_torques, conversion))


@dataclass(frozen=True)
class DeltaTelemetry:
    """Raw reply to a poll: 23-bit proximal and actuator ticks, 12-bit gimbal ticks, measured
    joint torques (Nm), status bits, last applied command sequence, firmware clock (us), and the
    sequence number of the poll it answers (so a late reply is never taken for a newer one's)."""

    proximal_ticks: Tuple[int, int, int]
    actuator_ticks: Tuple[int, int, int]
    gimbal_ticks: Tuple[int, int, int]
    joint_torques: Tuple[float, float, float]
    status: int
    applied_sequence: int
    firmware_time_us: int
    poll_sequence: int = 0
    TYPE = MsgType.DELTA_TELEMETRY
    LAYOUT = struct.Struct("<3I3I3H3fHHIH")

    def pack(self) -> bytes:
        # fast path: every field already a plain int in range and every torque a finite float
        # within float32's range; anything else goes through the checks below (same errors)
        prox, act, gim, tq = (self.proximal_ticks, self.actuator_ticks, self.gimbal_ticks,
                              self.joint_torques)
        status, applied, fw_time, poll = (self.status, self.applied_sequence,
                                          self.firmware_time_us, self.poll_sequence)
        if (type(prox) is tuple and type(act) is tuple and type(gim) is tuple
                and type(tq) is tuple and len(prox) == 3 and len(act) == 3 and len(gim) == 3
                and len(tq) == 3 and type(status) is int and type(applied) is int
                and type(fw_time) is int and type(poll) is int and 0 <= status <= _U16
                and 0 <= applied <= _U16 and 0 <= poll <= _U16 and 0 <= fw_time <= _U32):
            p0, p1, p2 = prox
            a0, a1, a2 = act
            g0, g1, g2 = gim
            t0, t1, t2 = tq
            if (type(p0) is int and type(p1) is int and type(p2) is int
                    and type(a0) is int and type(a1) is int and type(a2) is int
                    and type(g0) is int and type(g1) is int and type(g2) is int
                    and type(t0) is float and type(t1) is float and type(t2) is float
                    and 0 <= p0 <= _U23 and 0 <= p1 <= _U23 and 0 <= p2 <= _U23
                    and 0 <= a0 <= _U23 and 0 <= a1 <= _U23 and 0 <= a2 <= _U23
                    and 0 <= g0 <= _U12 and 0 <= g1 <= _U12 and 0 <= g2 <= _U12
                    and -_F32_MAX <= t0 <= _F32_MAX and -_F32_MAX <= t1 <= _F32_MAX
                    and -_F32_MAX <= t2 <= _F32_MAX):  # False for nan
                return _TELEMETRY_PACK(p0, p1, p2, a0, a1, a2, g0, g1, g2, t0, t1, t2,
                                       status, applied, fw_time, poll)
        return self.LAYOUT.pack(
            *[_u(t, (1 << 23) - 1, "proximal_ticks") for t in self.proximal_ticks],
            *[_u(t, (1 << 23) - 1, "actuator_ticks") for t in self.actuator_ticks],
            *[_u(t, (1 << 12) - 1, "gimbal_ticks") for t in self.gimbal_ticks],
            *_finite(self.joint_torques, 3, "joint_torques"),
            _u(self.status, _U16, "status"), _u(self.applied_sequence, _U16, "applied_sequence"),
            _u(self.firmware_time_us, _U32, "firmware_time_us"),
            _u(self.poll_sequence, _U16, "poll_sequence"))

    @classmethod
    def unpack(cls, payload: bytes) -> "DeltaTelemetry":
        v = cls.LAYOUT.unpack(payload)
        if cls is DeltaTelemetry:  # the dataclass __init__'s result, without its setattr calls
            obj = _new(cls)
            obj.__dict__.update(proximal_ticks=v[0:3], actuator_ticks=v[3:6],
                                gimbal_ticks=v[6:9], joint_torques=v[9:12], status=v[12],
                                applied_sequence=v[13], firmware_time_us=v[14],
                                poll_sequence=v[15])
            return obj
        return cls(v[0:3], v[3:6], v[6:9], v[9:12], v[12], v[13], v[14], v[15])

    def to_state(self, calibration: DeltaCalibration = DeltaCalibration()) -> DeltaState:
        """SI units through the model's wrap-around-safe encoder conversions.

        Ticks beyond an encoder's range (the frame passed its CRC but the firmware misbehaved)
        raise omnid.model.sea.EncoderError, which callers treat like a lost reply.
        """
        fast = _calibration_constants(calibration)
        if fast is not None:
            (modulus, half, scale, pz0, pz1, pz2, az0, az1, az2, dz0, dz1, dz2,
             gmodulus, ghalf, gscale, gz0, gz1, gz2, k0, k1, k2) = fast
            p0, p1, p2 = self.proximal_ticks
            a0, a1, a2 = self.actuator_ticks
            g0, g1, g2 = self.gimbal_ticks
            if (type(p0) is int and type(p1) is int and type(p2) is int
                    and type(a0) is int and type(a1) is int and type(a2) is int
                    and type(g0) is int and type(g1) is int and type(g2) is int
                    and 0 <= p0 < modulus and 0 <= p1 < modulus and 0 <= p2 < modulus
                    and 0 <= a0 < modulus and 0 <= a1 < modulus and 0 <= a2 < modulus
                    and 0 <= g0 < gmodulus and 0 <= g1 < gmodulus and 0 <= g2 < gmodulus):
                # omnid.model.sea's one formula (wrapped_angle), as its scalar paths
                # (ticks_to_radians3, spring_torques_from_ticks3) use it
                status = self.status
                member = _STATUS_MEMBERS.get(status) if type(status) is int else None
                if member is None:
                    member = DeltaStatus(status)
                angle = sea.wrapped_angle
                state = _new(DeltaState)
                state.__dict__.update(
                    proximal_angles=_array([angle(p0 - pz0, modulus, half, scale),
                                            angle(p1 - pz1, modulus, half, scale),
                                            angle(p2 - pz2, modulus, half, scale)]),
                    actuator_angles=_array([angle(a0 - az0, modulus, half, scale),
                                            angle(a1 - az1, modulus, half, scale),
                                            angle(a2 - az2, modulus, half, scale)]),
                    gimbal_angles=_array([angle(g0 - gz0, gmodulus, ghalf, gscale),
                                          angle(g1 - gz1, gmodulus, ghalf, gscale),
                                          angle(g2 - gz2, gmodulus, ghalf, gscale)]),
                    spring_torques=_array([k0 * angle(a0 - p0 - dz0, modulus, half, scale),
                                           k1 * angle(a1 - p1 - dz1, modulus, half, scale),
                                           k2 * angle(a2 - p2 - dz2, modulus, half, scale)]),
                    joint_torques=_array(self.joint_torques, dtype=float),
                    status=member, applied_sequence=self.applied_sequence,
                    firmware_time=self.firmware_time_us * 1e-6)
                return state
        bits = calibration.spring.encoder_bits
        # per joint in Python ints and floats (omnid.model.sea's scalar paths: the same results
        # and, through their fallback to the array functions, the same EncoderErrors)
        prox, act = self.proximal_ticks, self.actuator_ticks
        theta = sea.ticks_to_radians3(prox, bits, calibration.proximal_zero)
        phi = sea.ticks_to_radians3(act, bits, calibration.actuator_zero)
        alpha = sea.ticks_to_radians3(self.gimbal_ticks, calibration.gimbal_bits,
                                      calibration.gimbal_zero)
        deflection_zero = [int(a) - int(p) for a, p in zip(calibration.actuator_zero,
                                                           calibration.proximal_zero)]
        tau = sea.spring_torques_from_ticks3(calibration.spring, act, prox, deflection_zero)
        if calibration.joint_stiffness is not None:  # each joint's own k on the same deflection
            unit = sea.SeaParameters(1.0, calibration.spring.torque_limit, bits)
            d = sea.spring_torques_from_ticks3(unit, act, prox, deflection_zero)
            tau = [float(k) * v for k, v in zip(calibration.joint_stiffness, d)]
        return DeltaState(np.array(theta), np.array(phi), np.array(alpha), np.array(tau),
                          np.array(self.joint_torques, dtype=float),
                          DeltaStatus(self.status), self.applied_sequence,
                          self.firmware_time_us * 1e-6)


@dataclass(frozen=True)
class BasePoll(_Empty):
    TYPE = MsgType.BASE_POLL


@dataclass(frozen=True)
class BaseCommand:
    """kind (BaseCommandKind), four values (see BaseCommandKind), flags (CommandFlags)."""

    kind: int
    values: Tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    flags: int = 0
    TYPE = MsgType.BASE_COMMAND
    LAYOUT = struct.Struct("<BB4f")

    def pack(self) -> bytes:
        return self.LAYOUT.pack(_u(self.kind, 0xFF, "kind"), _u(self.flags, 0xFF, "flags"),
                                *_finite(self.values, 4, "values"))

    @classmethod
    def unpack(cls, payload: bytes) -> "BaseCommand":
        kind, flags, *values = cls.LAYOUT.unpack(payload)
        return cls(kind, tuple(values), flags)

    @classmethod
    def twist(cls, vx: float, vy: float, wz: float, flags: int = 0) -> "BaseCommand":
        return cls(BaseCommandKind.TWIST, (vx, vy, wz, 0.0), flags)


@dataclass(frozen=True)
class BaseState:
    """Base telemetry in SI units: wheel angles rad (from counts), wheel speeds rad/s."""

    wheel_ticks: Tuple[int, int, int, int]
    wheel_angles: np.ndarray
    wheel_speeds: np.ndarray
    status: BaseStatus
    applied_sequence: int
    firmware_time: float


@dataclass(frozen=True)
class BaseTelemetry:
    """Raw reply to a base poll: four free-running signed 32-bit wheel counts (fl, fr, rl, rr),
    wheel speeds (rad/s), status bits, last applied command sequence, firmware clock (us), the
    sequence number of the poll it answers."""

    wheel_ticks: Tuple[int, int, int, int]
    wheel_speeds: Tuple[float, float, float, float]
    status: int
    applied_sequence: int
    firmware_time_us: int
    poll_sequence: int = 0
    TYPE = MsgType.BASE_TELEMETRY
    LAYOUT = struct.Struct("<4i4fHHIH")

    def pack(self) -> bytes:
        ticks = [_int(t, -(1 << 31), (1 << 31) - 1, "wheel_ticks", "signed 32-bit counts")
                 for t in self.wheel_ticks]
        return self.LAYOUT.pack(*ticks, *_finite(self.wheel_speeds, 4, "wheel_speeds"),
                                _u(self.status, _U16, "status"),
                                _u(self.applied_sequence, _U16, "applied_sequence"),
                                _u(self.firmware_time_us, _U32, "firmware_time_us"),
                                _u(self.poll_sequence, _U16, "poll_sequence"))

    @classmethod
    def unpack(cls, payload: bytes) -> "BaseTelemetry":
        v = cls.LAYOUT.unpack(payload)
        return cls(v[0:4], v[4:8], v[8], v[9], v[10], v[11])

    def to_state(self, geometry: MecanumGeometry) -> BaseState:
        angles = np.array(self.wheel_ticks, dtype=float) * (2.0 * math.pi / geometry.encoder_ticks_per_rev)
        ticks = cast("Tuple[int, int, int, int]", tuple(self.wheel_ticks))
        return BaseState(ticks, angles, np.array(self.wheel_speeds, dtype=float),
                         BaseStatus(self.status), self.applied_sequence,
                         self.firmware_time_us * 1e-6)


_new = object.__new__
_array = np.array
_COMMAND_PACK = DeltaCommand.LAYOUT.pack
_TELEMETRY_PACK = DeltaTelemetry.LAYOUT.pack
for _cls in (DeltaCommand, DeltaTelemetry, DeltaState):
    # the fast constructions above fill __dict__ as the dataclass __init__ would: only valid
    # while the class has no __post_init__ and no __slots__
    assert not hasattr(_cls, "__post_init__") and "__slots__" not in _cls.__dict__, _cls
del _cls


class _StatusMembers(dict):
    """DeltaStatus(v) by plain int v, built once per value (IntFlag's constructor is slow; it
    caches its members itself, so this returns the very objects it would)."""

    def __missing__(self, value: int) -> DeltaStatus:
        member = DeltaStatus(value)
        if len(self) < 1024:
            self[value] = member
        return member

    def get(self, value, default=None):
        try:
            return self[value]
        except ValueError:  # a value DeltaStatus refuses: let the caller raise it
            return default


_STATUS_MEMBERS = _StatusMembers()


def _zeros_ok(zeros, modulus: int) -> bool:
    if type(zeros) is not tuple or len(zeros) != 3:
        return False
    a, b, c = zeros
    return (type(a) is int and type(b) is int and type(c) is int
            and 0 <= a < modulus and 0 <= b < modulus and 0 <= c < modulus)


_CALIBRATIONS = {}  # type: Dict[int, Tuple[DeltaCalibration, object]]


def _calibration_constants(calibration: DeltaCalibration):
    """The fast to_state's constants for ``calibration``, or None to take the general path.

    Only for calibrations whose parts are immutable (tuples of plain ints, SeaParameters): the
    constants are then computed once per calibration object (kept alive by the cache, so its id
    is not reused while cached).
    """
    entry = _CALIBRATIONS.get(id(calibration))
    if entry is not None and entry[0] is calibration:
        return entry[1]
    constants = None
    if type(calibration) is DeltaCalibration:
        spring = calibration.spring
        bits = spring.encoder_bits if type(spring) is sea.SeaParameters else None
        gbits = calibration.gimbal_bits
        if sea.bits_ok(bits) and sea.bits_ok(gbits):
            modulus = 1 << cast(int, bits)  # (bits_ok: an int)
            gmodulus = 1 << gbits
            pz, az, gz = (calibration.proximal_zero, calibration.actuator_zero,
                          calibration.gimbal_zero)
            if _zeros_ok(pz, modulus) and _zeros_ok(az, modulus) and _zeros_ok(gz, gmodulus):
                k0, k1, k2 = calibration.stiffnesses()
                constants = (modulus, modulus >> 1, sea.TWO_PI / float(modulus),
                             pz[0], pz[1], pz[2], az[0], az[1], az[2],
                             az[0] - pz[0], az[1] - pz[1], az[2] - pz[2],
                             gmodulus, gmodulus >> 1, sea.TWO_PI / float(gmodulus),
                             gz[0], gz[1], gz[2], k0, k1, k2)
    if len(_CALIBRATIONS) >= 64:
        _CALIBRATIONS.clear()
    _CALIBRATIONS[id(calibration)] = (calibration, constants)
    return constants


Message = object
CATALOGUE = {cls.TYPE: cls for cls in (
    Identify, Identity, DeltaPoll, DeltaCommand, DeltaTelemetry, BasePoll, BaseCommand,
    BaseTelemetry)}  # type: Dict[int, Type]
PAYLOAD_SIZES = {t: cls.LAYOUT.size for t, cls in CATALOGUE.items()}  # type: Dict[int, int]
