"""The protocol core every emulated controller shares (docs/protocol.md is the contract).

A device is pure and deterministic: time moves only when the caller says so.  ``advance_to(tick)``
runs the 800 Hz firmware loop up to loop tick ``tick`` (tick 0 is power-on; one tick is
``DT`` = 1/800 s = 1250 us of firmware time), and ``receive(data, tick)`` plays bytes that
arrived at ``tick`` into the UART: intact frames addressed to this device are handled at once and
the reply bytes are returned (IDENTITY to IDENTIFY, telemetry sampled at that moment to a poll,
nothing to a command), as the real firmware answers from its UART interrupt.

The core does the framing (omnid.link.codec.CobsCrcCodec), the address filter, the device's own
16-bit frame numbering, the identity, ``applied_sequence``, ``COMMAND_REJECTED`` and the watchdog
(no valid command for ``watchdog_ticks`` loop ticks trips it once, at exactly
last-valid-command-tick + ``watchdog_ticks``; it is armed by the first valid command, the
device being stopped before that anyway).  Subclasses supply the loop step, the telemetry and
what a command and a watchdog trip do.
"""
import abc
import collections
import dataclasses
from typing import Callable, Deque, Dict, Generic, List, NamedTuple, Optional, Type, TypeVar

from omnid.errors import OmnidError
from omnid.link import frames
from omnid.link.codec import CobsCrcCodec
from omnid.link.frames import BROADCAST
from omnid.link.messages import (
    BaseCommand,
    BaseTelemetry,
    CommandFlags,
    DeltaCommand,
    DeltaTelemetry,
    Identify,
    Identity,
)

LOOP_HZ = 800
"""The firmware loop rate, Hz."""
DT = 1.0 / LOOP_HZ
"""One loop tick, s."""
US_PER_TICK = 1250
"""One loop tick of the firmware clock, us (firmware_time_us = tick * 1250, wrapping at 2^32)."""
DEFAULT_WATCHDOG_TICKS = 40
"""50 ms at 800 Hz."""
_RELEASE_BRAKES = int(CommandFlags.RELEASE_BRAKES)

CommandT = TypeVar("CommandT", DeltaCommand, BaseCommand)
"""The command message a device takes (its COMMAND)."""
TelemetryT = TypeVar("TelemetryT", DeltaTelemetry, BaseTelemetry)
"""The telemetry message a device answers a poll with."""


class FirmwareError(OmnidError):
    """A device built or driven with a bad argument (bad parameter, tick going backwards)."""


class Event(NamedTuple):
    """Something a device or its runner did: at loop ``tick``, ``name`` with ``detail``.

    Names: "command" (detail: sequence), "rejected" (sequence), "release" (sequence),
    "brake" (cause: "watchdog" or "encoder_fault"), "stop" (cause: "watchdog"), and the
    runner's "port_closed", "port_reopened", "stall" (its end, monotonic s), "error" (repr).
    """

    tick: int
    name: str
    detail: object = None


def check_int(value, name: str, low: int, high: int) -> int:
    """``value`` as an int in [low, high], else FirmwareError naming ``name``."""
    if isinstance(value, bool) or not hasattr(value, "__index__"):
        raise FirmwareError("%s: expected an integer, got %r" % (name, value))
    v = int(value.__index__())
    if not low <= v <= high:
        raise FirmwareError("%s: expected %d..%d, got %d" % (name, low, high, v))
    return v


class FirmwareCore(abc.ABC, Generic[CommandT, TelemetryT]):
    """Shared firmware machinery; see the module docstring.

    address: bus address (both directions); identity: what IDENTITY reports (device_kind,
    protocol_version, firmware_version, serial_number); watchdog_ticks: loop ticks without a
    valid command before the watchdog trips; frame_version: the version byte of the frames the
    device writes (another value lets a test present a device speaking another protocol; the
    device still decodes the host's version 1); event_limit: events kept (oldest dropped).
    """

    POLL = None  # type: Optional[type]
    COMMAND = None  # type: Optional[Type[CommandT]]
    WATCHDOG_EVENT = "stop"

    def __init__(self, address: int, identity: Identity,
                 watchdog_ticks: int = DEFAULT_WATCHDOG_TICKS,
                 frame_version: int = frames.PROTOCOL_VERSION, event_limit: int = 10000) -> None:
        self.address = check_int(address, "address", 0, 255)
        if not isinstance(identity, Identity):
            raise FirmwareError("identity: expected an omnid.link.messages.Identity, got %r"
                                % (identity,))
        try:
            identity.pack()
        except ValueError as e:  # omnid.link.messages.MessageError
            raise FirmwareError("identity: %s" % e)
        self.identity = identity
        self.watchdog_ticks = check_int(watchdog_ticks, "watchdog_ticks", 1, 1 << 30)
        self._tx_codec = CobsCrcCodec(check_int(frame_version, "frame_version", 0, 255))
        self._decoder = CobsCrcCodec().decoder(self.address)  # (counts as docs/protocol.md)
        self._events = collections.deque(
            maxlen=check_int(event_limit, "event_limit", 1, 1 << 24))  # type: Deque[Event]
        self._tick = 0
        self._tx_sequence = 0
        self.applied_sequence = 0
        self.command_rejected = False
        self.watchdog_latched = False
        self._last_valid_tick = None  # type: Optional[int]
        self._watchdog_tripped = False
        # called with (trip tick, last valid command's tick) as the watchdog trips (a simulator
        # counting the trips: omnid.sim.realtime), None for nobody
        self.on_watchdog_trip = None  # type: Optional[Callable[[int, int], None]]
        self._poll_sequence = 0  # the sequence number of the poll being answered
        self.frames_received = 0
        self.ignored_frames = 0  # intact frames for another address or of a type not ours

    # -- time ---------------------------------------------------------------------------------
    @property
    def tick(self) -> int:
        """The loop tick the device has run up to (0 at power-on)."""
        return self._tick

    @property
    def last_valid_tick(self) -> Optional[int]:
        """The loop tick of the last valid command (None before the first): the watchdog's."""
        return self._last_valid_tick

    @property
    def firmware_time_us(self) -> int:
        """The firmware clock, us: tick * 1250, wrapping at 2^32."""
        return (self._tick * US_PER_TICK) & 0xFFFFFFFF

    def advance_to(self, tick: int) -> None:
        """Run the loop for every tick after the current one up to and including ``tick``.

        Per tick: the watchdog first, then the subclass's loop step (dt = DT).  A tick before the
        current one raises FirmwareError; the current one does nothing.
        """
        if type(tick) is int and self._tick <= tick <= (1 << 62):
            target = tick  # the common case, already valid
        else:
            target = check_int(tick, "tick", 0, 1 << 62)
            if target < self._tick:
                raise FirmwareError("tick: expected >= the device's tick %d, got %d"
                                    % (self._tick, target))
        step = self._step
        while self._tick < target:
            t = self._tick + 1
            self._tick = t
            last = self._last_valid_tick
            if (last is not None and t - last >= self.watchdog_ticks
                    and not self._watchdog_tripped):
                self._watchdog_tripped = True
                self.watchdog_latched = True
                self._on_watchdog()
                self._event(self.WATCHDOG_EVENT, "watchdog")
                if self.on_watchdog_trip is not None:
                    self.on_watchdog_trip(t, last)
            step(DT)

    # -- the UART -----------------------------------------------------------------------------
    def receive(self, data: bytes, tick: int) -> bytes:
        """Bytes that arrived at ``tick``; returns the reply bytes (possibly empty)."""
        return b"".join(self.receive_frames(data, tick))

    def receive_frames(self, data: bytes, tick: int) -> List[bytes]:
        """As receive, but one bytes object per reply frame (each ends with its 0x00)."""
        self.advance_to(tick)
        replies = []  # type: List[bytes]
        for packet in self._decoder.feed(data if type(data) is bytes else bytes(data)):
            message = packet.message
            if packet.address != self.address and not (
                    packet.address == BROADCAST and isinstance(message, Identify)):
                self.ignored_frames += 1
                continue
            self.frames_received += 1
            if isinstance(message, Identify):
                replies.append(self._send(self.identity))
            elif self.POLL is not None and isinstance(message, self.POLL):
                self._poll_sequence = packet.sequence  # a subclass may build it in already
                try:
                    telemetry = self._telemetry()
                finally:
                    self._poll_sequence = 0
                if getattr(telemetry, "poll_sequence", None) != packet.sequence:
                    telemetry = dataclasses.replace(telemetry, poll_sequence=packet.sequence)
                replies.append(self._send(telemetry))
                self._after_telemetry()
            elif self.COMMAND is not None and isinstance(message, self.COMMAND):
                self._command(message, packet.sequence)
            else:
                self.ignored_frames += 1
        return replies

    def rx_errors(self) -> Dict[str, int]:
        """What the device's decoder dropped, by kind (omnid.link.frames.ErrorCounts)."""
        return self._decoder.error_counts()

    @property
    def tx_sequence(self) -> int:
        """The sequence number the next transmitted frame will carry."""
        return self._tx_sequence

    def events(self) -> List[Event]:
        """The recorded events, oldest first (a copy)."""
        return list(self._events)

    def _event(self, name: str, detail: object = None) -> None:
        self._events.append(Event(self._tick, name, detail))

    def _send(self, message: object) -> bytes:
        wire = self._tx_codec.encode(self.address, self._tx_sequence, message)
        self._tx_sequence = (self._tx_sequence + 1) & 0xFFFF
        return wire

    def _command(self, command: CommandT, sequence: int) -> None:
        if not self._valid(command):
            self.command_rejected = True
            self._event("rejected", sequence)
            return
        self.command_rejected = False
        self._last_valid_tick = self._tick
        self._watchdog_tripped = False
        self.applied_sequence = sequence
        release = bool(getattr(command, "flags", 0) & _RELEASE_BRAKES)
        self._event("command", sequence)
        if self._apply(command, release):
            self._event("release", sequence)
        if release:
            self.watchdog_latched = False

    # -- what a device supplies ---------------------------------------------------------------
    @abc.abstractmethod
    def _step(self, dt: float) -> None:
        """One loop tick of dt seconds (after the watchdog)."""

    @abc.abstractmethod
    def _on_watchdog(self) -> None:
        """The watchdog tripped: stop (brake the Delta, stop the wheels)."""

    @abc.abstractmethod
    def _telemetry(self) -> TelemetryT:
        """The telemetry message, sampled now."""

    def _after_telemetry(self) -> None:
        """Telemetry went out: clear the flags that report 'since the last telemetry'."""

    @abc.abstractmethod
    def _valid(self, command: CommandT) -> bool:
        """Whether a command is valid (known mode/kind, finite values)."""

    @abc.abstractmethod
    def _apply(self, command: CommandT, release: bool) -> bool:
        """Apply a valid command; return True if it released a brake or a latched stop."""
