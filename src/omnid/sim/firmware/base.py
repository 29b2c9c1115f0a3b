"""The emulated mobile-base controller: four mecanum wheels in velocity control, encoders, watchdog.

Commands (docs/protocol.md): stop; a chassis twist (v_x m/s, v_y m/s, omega_z rad/s in
``base_link``, REP 103), turned into wheel speeds by omnid.model.mecanum.wheel_speeds; or the
four wheel speeds (rad/s, [fl, fr, rl, rr], positive rolling the base forward).  Wheel speeds
beyond ``speed_limit`` are limited (SPEED_LIMIT in the next telemetry) by scaling all four by
one factor, so the base keeps the commanded direction of motion instead of turning when one
wheel saturates.  The wheels follow the speeds through a wheel plant (default: first order,
time constant 0.05 s).  Telemetry reports free-running signed 32-bit counters of the integrated
wheel angles (geometry.encoder_ticks_per_rev counts per revolution, wrapping) and the wheel
speeds.  The watchdog stops the wheels and latches WATCHDOG; while it is latched a motion
command without RELEASE_BRAKES is applied as stop (and acknowledged); one with it clears the
latch.  Power-on state: stopped, not latched.
"""
import math
from typing import Optional, Sequence, Tuple

import numpy as np

from omnid.link import frames
from omnid.link.messages import (
    BASE_ADDRESS,
    BaseCommand,
    BaseCommandKind,
    BasePoll,
    BaseStatus,
    BaseTelemetry,
    DeviceKind,
    Identity,
)
from omnid.model import mecanum
from omnid.sim.firmware.core import DEFAULT_WATCHDOG_TICKS, FirmwareCore, FirmwareError, check_int
from omnid.sim.firmware.plants import FirstOrderWheels, WheelPlant

DEFAULT_GEOMETRY = mecanum.MecanumGeometry(wheel_radius=0.0762, half_track=0.2159,
                                           half_wheelbase=0.1905, encoder_ticks_per_rev=4096)
"""The SuperDroid IG52-DB4 of config/omnid.yaml (m; counts per wheel revolution)."""
DEFAULT_SPEED_LIMIT = 25.0
"""rad/s per wheel (about 1.9 m/s of wheel rim speed with 6-inch wheels)."""


_KINDS = frozenset(int(k) for k in BaseCommandKind)
_STOP, _TWIST = int(BaseCommandKind.STOP), int(BaseCommandKind.TWIST)


def wrap_int32(value: int) -> int:
    """``value`` reduced to a signed 32-bit count, [-2^31, 2^31)."""
    return ((int(value) + (1 << 31)) % (1 << 32)) - (1 << 31)


class BaseFirmware(FirmwareCore[BaseCommand, BaseTelemetry]):
    """The mobile-base controller.

    geometry: MecanumGeometry (default DEFAULT_GEOMETRY); wheels: a wheel plant (default
    FirstOrderWheels(time_constant), time_constant in s); speed_limit: rad/s per wheel;
    initial_ticks: the counters at power-on (4,) signed 32-bit; serial_number, device_kind,
    protocol_version, firmware_version, watchdog_ticks, frame_version: as for DeltaFirmware.
    """

    POLL = BasePoll
    COMMAND = BaseCommand
    WATCHDOG_EVENT = "stop"

    def __init__(self, geometry: Optional[mecanum.MecanumGeometry] = None,
                 wheels: Optional[WheelPlant] = None, serial_number: int = 0,
                 address: int = BASE_ADDRESS, device_kind: int = int(DeviceKind.BASE),
                 protocol_version: int = frames.PROTOCOL_VERSION, firmware_version: int = 0x0100,
                 speed_limit: float = DEFAULT_SPEED_LIMIT, time_constant: float = 0.05,
                 watchdog_ticks: int = DEFAULT_WATCHDOG_TICKS,
                 initial_ticks: Sequence[int] = (0, 0, 0, 0),
                 frame_version: int = frames.PROTOCOL_VERSION) -> None:
        identity = Identity(check_int(device_kind, "device_kind", 0, 255),
                            check_int(protocol_version, "protocol_version", 0, 255),
                            check_int(firmware_version, "firmware_version", 0, 0xFFFF),
                            check_int(serial_number, "serial_number", 0, 0xFFFFFFFF))
        super().__init__(address, identity, watchdog_ticks, frame_version)
        self.geometry = geometry if geometry is not None else DEFAULT_GEOMETRY
        if not isinstance(self.geometry, mecanum.MecanumGeometry):
            raise FirmwareError("geometry: expected a MecanumGeometry, got %r" % (geometry,))
        if isinstance(speed_limit, bool) or not isinstance(speed_limit, (int, float)) \
                or not math.isfinite(speed_limit) or speed_limit <= 0:
            raise FirmwareError("speed_limit: expected a positive number of rad/s, got %r"
                                % (speed_limit,))
        self.speed_limit = float(speed_limit)
        self.wheels = wheels if wheels is not None \
            else FirstOrderWheels(time_constant)  # type: WheelPlant
        for method in ("speeds", "angles", "step"):
            if not callable(getattr(self.wheels, method, None)):
                raise FirmwareError("wheels: expected an object with %s(), got %r"
                                    % (method, self.wheels))
        if not hasattr(initial_ticks, "__len__") or len(initial_ticks) != 4:
            raise FirmwareError("initial_ticks: expected 4 counts, got %r" % (initial_ticks,))
        self.initial_ticks = [check_int(t, "initial_ticks", -(1 << 31), (1 << 31) - 1)
                              for t in initial_ticks]
        self._counts_per_rad = self.geometry.encoder_ticks_per_rev / (2.0 * math.pi)
        self._H = self.geometry.jacobian().tolist()
        self._command_speeds = np.zeros(4)
        self.stopped = True
        self.speed_limited = False  # a wheel speed was limited since the last telemetry

    # -- state, for tests and tools -------------------------------------------------------------
    def commanded_speeds(self) -> np.ndarray:
        """The wheel speeds in force (4,) rad/s, after the limit."""
        return self._command_speeds.copy()

    def wheel_ticks(self) -> Tuple[int, int, int, int]:
        """The four counters (fl, fr, rl, rr), signed 32-bit, from the integrated wheel angles."""
        angles = np.asarray(self.wheels.angles(), dtype=float)
        t0, t1, t2, t3 = (wrap_int32(t + int(math.floor(a * self._counts_per_rad)))
                          for t, a in zip(self.initial_ticks, angles))
        return t0, t1, t2, t3

    def status(self) -> BaseStatus:
        """The status bits the next telemetry would carry."""
        s = BaseStatus(0)
        if self.stopped:
            s |= BaseStatus.STOPPED
        if self.watchdog_latched:
            s |= BaseStatus.WATCHDOG
        if self.speed_limited:
            s |= BaseStatus.SPEED_LIMIT
        if self.command_rejected:
            s |= BaseStatus.COMMAND_REJECTED
        return s

    # -- the loop -------------------------------------------------------------------------------
    def _step(self, dt: float) -> None:
        self.wheels.step(dt, self._command_speeds)

    def _on_watchdog(self) -> None:
        self._command_speeds = np.zeros(4)
        self.stopped = True

    # -- commands and telemetry -----------------------------------------------------------------
    def _targets(self, command: BaseCommand) -> Optional[np.ndarray]:
        """The wheel speeds a command asks for (4,) rad/s, or None if it is invalid."""
        kind = command.kind
        if kind not in _KINDS:
            return None
        values = [float(v) for v in command.values]
        if not all(map(math.isfinite, values)):
            return None
        if kind == _STOP:
            return np.zeros(4)
        if kind == _TWIST:  # H @ (v_x, v_y, omega_z), H from mecanum.MecanumGeometry.jacobian
            H = self._H
            vx, vy, wz = values[0], values[1], values[2]
            values = [row[0] * vx + row[1] * vy + row[2] * wz for row in H]
        return np.array(values) if all(map(math.isfinite, values)) else None

    def _valid(self, command: BaseCommand) -> bool:
        return self._targets(command) is not None

    def _apply(self, command: BaseCommand, release: bool) -> bool:
        speeds = self._targets(command)
        assert speeds is not None
        peak = float(np.max(np.abs(speeds)))
        if peak > self.speed_limit:
            speeds = speeds * (self.speed_limit / peak)
            self.speed_limited = True
        latched = self.watchdog_latched
        if command.kind == BaseCommandKind.STOP or (latched and not release):
            self._command_speeds = np.zeros(4)
            self.stopped = True
        else:
            self._command_speeds = speeds
            self.stopped = False
        return latched and release

    def _telemetry(self) -> BaseTelemetry:
        speeds = np.asarray(self.wheels.speeds(), dtype=float)
        w0, w1, w2, w3 = (float(w) for w in speeds)
        return BaseTelemetry(self.wheel_ticks(), (w0, w1, w2, w3),
                             int(self.status()), self.applied_sequence, self.firmware_time_us)

    def _after_telemetry(self) -> None:
        self.speed_limited = False
