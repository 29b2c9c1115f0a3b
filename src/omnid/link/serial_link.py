"""SerialLink: one device on one serial port, with bounded deadlines, handshake and statistics.

A SerialLink is used by exactly one thread (the device's poller, see omnid.link.poller), which
owns the port; nothing else touches it.  Every wait is bounded by a deadline taken from
``time.monotonic()``; pyserial's ``timeout`` and ``write_timeout`` are set as a second fence.

The port may be anything pyserial opens: ``/dev/ttyUSB0``, a pty slave from the firmware
emulators (through its stable link such as ``/tmp/omnid/omnid1/delta``), or an URL such as
``loop://``.  Losing the device (USB unplugged, pty closed) raises :class:`LinkDown` from the call
that noticed; the owner closes the link and calls :meth:`open` again later.

One owner per port: a device path is opened with an exclusive lock (pyserial's ``exclusive``, an
flock that any other process opening it this way is refused) and put in the kernel's exclusive
mode (``TIOCEXCL``: a later open() by anyone but root fails with EBUSY).  A port held this way is
refused naming the holders' PIDs (from /proc).  Root bypasses TIOCEXCL, and a plain open()
ignores the flock: the poller catches a foreign writer by the firmware's ``applied_sequence``.
"""
import collections
import errno
import fcntl
import math
import os
import select
import termios
import threading
import time
from dataclasses import dataclass
from typing import Callable, Deque, Dict, List, Optional, Tuple, Type, cast

import serial
import serial.rs485

from omnid.errors import OmnidError
from omnid.link.codec import CobsCrcCodec, Codec, Packet
from omnid.link.frames import BROADCAST, PROTOCOL_VERSION
from omnid.link.messages import DeviceKind, Identify, Identity

DEFAULT_BAUDRATE = 1000000
POLL_WIRE_BYTES = 16
REPLY_WIRE_BYTES = 80
COMMAND_WIRE_BYTES = 40
"""Upper bounds of one frame on the wire (header, payload, CRC, COBS and the delimiter) of a poll,
of the largest reply (the Delta's 52-byte telemetry) and of a command: with 10 bits per byte
(8N1) and the baud rate, a tick's wire time."""
BAUDRATES = (9600, 19200, 38400, 57600, 115200, 230400, 460800, 500000, 576000, 921600, 1000000,
             1152000, 1500000, 2000000, 2500000, 3000000, 3500000, 4000000)


class LinkError(OmnidError):
    """The link cannot be used: a port that does not open, the wrong device, a bad version."""


class HandshakeError(LinkError):
    """The device on the port is not the one expected (kind or protocol version)."""


class LinkDown(LinkError):
    """The port failed during I/O: the device disappeared or the pty was closed."""


@dataclass(frozen=True)
class LinkConfig:
    """How to reach one device.

    port: device path or pyserial URL; baudrate (8N1); address: the device's bus address;
    kind: the device kind expected in the handshake; latency (s): the round trip's allowance
    beyond the wire time (a USB adapter's latency timer, the OS, the firmware's turnaround);
    reply_timeout (s): the deadline of one poll attempt, None to derive it (``reply_deadline``:
    the poll's and the reply's wire time at ``baudrate`` plus ``latency``); write_timeout (s);
    handshake_timeout (s): the deadline of one identity request, None to derive it (a poll's,
    ``reply_deadline``: the identity frame is no longer than a telemetry reply); serial_number: the device's, when pinned (None: the first device that
    answers is, for this link's life: a reconnect to another is refused); rs485: put the port in
    the kernel's RS-485
    mode (for adapters that need the driver to switch the transceiver); low_latency: ask the
    driver for ASYNC_LOW_LATENCY (ignored where the port has no such setting, e.g. a pty).
    """

    port: str
    address: int
    kind: DeviceKind
    baudrate: int = DEFAULT_BAUDRATE
    reply_timeout: Optional[float] = None
    latency: float = 0.003
    write_timeout: float = 0.005
    handshake_timeout: Optional[float] = None
    rs485: bool = False
    low_latency: bool = True
    serial_number: Optional[int] = None

    def __post_init__(self) -> None:
        if not self.port:
            raise LinkError("link port: expected a device path, got %r" % (self.port,))
        if not 0 <= self.address <= 255:
            raise LinkError("link address: expected 0..255, got %r" % (self.address,))
        if self.serial_number is not None and not (
                isinstance(self.serial_number, int) and not isinstance(self.serial_number, bool)
                and 0 <= self.serial_number <= 0xFFFFFFFF):
            raise LinkError("link serial_number: expected 0..2^32-1, got %r"
                            % (self.serial_number,))
        for name in ("baudrate", "reply_timeout", "latency", "write_timeout",
                     "handshake_timeout"):
            v = getattr(self, name)
            if v is None and name in ("reply_timeout", "handshake_timeout"):
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (
                    math.isfinite(v) and v > 0):
                raise LinkError("link %s: expected a positive number, got %r" % (name, v))

    def wire_time(self, n_bytes: int) -> float:
        """s: ``n_bytes`` on the wire at the baud rate (8N1: 10 bits a byte)."""
        return 10.0 * n_bytes / self.baudrate

    @property
    def reply_deadline(self) -> float:
        """s: how long a poll waits for its reply (reply_timeout, or derived from the link's
        physics: the poll's and the reply's wire time plus the latency allowance)."""
        if self.reply_timeout is not None:
            return float(self.reply_timeout)
        return self.wire_time(POLL_WIRE_BYTES + REPLY_WIRE_BYTES) + self.latency

    @property
    def handshake_deadline(self) -> float:
        """s: how long one identity request waits for its reply (handshake_timeout, or a poll's
        reply_deadline); a handshake of ``attempts`` requests and the broadcast that names what
        is there instead is bounded by (attempts + 1) of it."""
        if self.handshake_timeout is not None:
            return float(self.handshake_timeout)
        return self.reply_deadline

    @property
    def tick_time(self) -> float:
        """s: one tick's poll, reply (within its deadline) and command."""
        return self.reply_deadline + self.wire_time(COMMAND_WIRE_BYTES)


class LinkStats:
    """Counters of one link, safe to read from other threads (a snapshot under a lock)."""

    def __init__(self, window: int = 1000) -> None:
        self._lock = threading.Lock()
        self.frames_out = 0
        self.frames_in = 0
        self.bytes_out = 0
        self.bytes_in = 0
        self.timeouts = 0
        self.late = 0
        self.other_address = 0
        self.unexpected = 0
        self.unconvertible = 0  # CRC-valid replies whose values cannot be converted (lost)
        self.foreign = 0  # replies reporting a command this host never sent (another writer)
        self.disconnects = 0
        self.reconnects = 0
        self.last_rx = None  # type: Optional[float]
        self.decoder_errors = {}  # type: Dict[str, int]
        self._error_base = {}  # type: Dict[str, int]
        self.roundtrips = collections.deque(maxlen=window)  # type: Deque[float]

    def update(self, **kw: int) -> None:
        with self._lock:
            for k, v in kw.items():
                setattr(self, k, getattr(self, k) + v)

    def record_rx(self, now: float, roundtrip: Optional[float]) -> None:
        with self._lock:
            self.last_rx = now
            if roundtrip is not None:
                self.roundtrips.append(roundtrip)

    def set_decoder_errors(self, counts: Dict[str, int]) -> None:
        with self._lock:
            self.decoder_errors = {k: self._error_base.get(k, 0) + v for k, v in counts.items()}

    def fold_decoder(self) -> None:
        """Keep the counts of a decoder being replaced (on reconnect) in the running totals."""
        with self._lock:
            self._error_base = dict(self.decoder_errors)

    def snapshot(self, now: Optional[float] = None) -> Dict[str, object]:
        with self._lock:
            rts = sorted(self.roundtrips)
            age = None if self.last_rx is None or now is None else now - self.last_rx
            return {
                "frames_out": self.frames_out, "frames_in": self.frames_in,
                "bytes_out": self.bytes_out, "bytes_in": self.bytes_in,
                "timeouts": self.timeouts, "late": self.late,
                "other_address": self.other_address,
                "unexpected": self.unexpected, "unconvertible": self.unconvertible,
                "foreign": self.foreign,
                "disconnects": self.disconnects,
                "reconnects": self.reconnects, "errors": dict(self.decoder_errors),
                "last_telemetry_age_s": age,
                "roundtrip_p50_s": rts[len(rts) // 2] if rts else None,
                "roundtrip_p99_s": rts[min(len(rts) - 1, int(0.99 * len(rts)))] if rts else None,
                "roundtrip_max_s": rts[-1] if rts else None,
            }


def _is_device(port: str) -> bool:
    return "://" not in port  # (a pyserial URL such as loop:// has no owner to check)


def _open_serial(config: LinkConfig) -> serial.SerialBase:
    extra = {"exclusive": True} if _is_device(config.port) else {}
    return serial.serial_for_url(config.port, baudrate=config.baudrate, bytesize=serial.EIGHTBITS,
                                 parity=serial.PARITY_NONE, stopbits=serial.STOPBITS_ONE,
                                 timeout=config.reply_deadline, write_timeout=config.write_timeout,
                                 do_not_open=True, **extra)


def port_holders(path: str) -> List[Tuple[int, str]]:
    """The other processes that have ``path`` (a symlink is followed) open: (pid, command
    line), from /proc; [] where neither can be read."""
    try:
        st = os.stat(path)
        pids = os.listdir("/proc")
    except OSError:
        return []
    found = []
    for pid in pids:
        if not pid.isdigit() or int(pid) == os.getpid():
            continue
        fd_dir = "/proc/%s/fd" % pid
        try:
            fds = os.listdir(fd_dir)
        except OSError:
            continue
        for fd in fds:
            try:
                s = os.stat(os.path.join(fd_dir, fd))
            except OSError:
                continue
            if (s.st_dev, s.st_ino) == (st.st_dev, st.st_ino):
                try:
                    with open("/proc/%s/cmdline" % pid, "rb") as f:
                        cmd = f.read(400).replace(b"\0", b" ").decode("utf-8", "replace")
                    cmd = " ".join(cmd.split())[:80]  # one line, whatever the arguments hold
                except OSError:
                    cmd = "?"
                found.append((int(pid), cmd))
                break
    return found


def _held(path: str, error: Exception) -> LinkError:
    holders = port_holders(path)
    who = ", ".join("pid %d (%s)" % h for h in holders) if holders else "its pid not readable"
    return LinkError("%s: held by another process, %s: one owner per port; stop it first (%s)"
                     % (path, who, error))


class SerialLink:
    """One device behind one port: send, request with a deadline, handshake, statistics."""

    def __init__(self, config: LinkConfig, codec: Optional[Codec] = None,
                 clock: Callable[[], float] = time.monotonic,
                 serial_factory: Callable[[LinkConfig], serial.SerialBase] = _open_serial) -> None:
        self.config = config
        self.codec = codec or CobsCrcCodec()
        self.clock = clock
        self.stats = LinkStats()
        self.identity = None  # type: Optional[Identity]
        self._factory = serial_factory
        self._port = None  # type: Optional[serial.SerialBase]
        self._decoder = self.codec.decoder()
        self._sequence = 0
        self._pending = collections.deque()  # type: Deque[Packet]
        self.low_latency = False
        self.exclusive = False  # TIOCEXCL set on the open port
        self.pinned_serial = None  # type: Optional[int]  # the device's, once it answered

    # -- port -----------------------------------------------------------------------------------
    @property
    def is_open(self) -> bool:
        return self._port is not None

    def open(self) -> None:
        """Open the port (LinkError naming it if that fails); does not handshake."""
        self.close()
        port = self._factory(self.config)
        try:
            if self.config.rs485:
                port.rs485_mode = serial.rs485.RS485Settings()
            port.open()
        except (serial.SerialException, OSError, ValueError) as e:
            if getattr(e, "errno", None) in (errno.EBUSY, errno.EAGAIN, errno.EWOULDBLOCK):
                raise _held(self.config.port, e)  # TIOCEXCL (EBUSY) or the flock (EAGAIN)
            raise LinkError("%s: cannot open: %s" % (self.config.port, e))
        self.exclusive = False
        if _is_device(self.config.port):
            try:  # the kernel's exclusive mode: another open() (not root's) fails with EBUSY
                fcntl.ioctl(port.fileno(), termios.TIOCEXCL)
                self.exclusive = True
            except (AttributeError, OSError, ValueError, serial.SerialException):
                pass  # not a tty (a test's fake port): the flock is still held
        self.low_latency = False
        if self.config.low_latency:
            try:
                port.set_low_latency_mode(True)
                self.low_latency = True
            except (AttributeError, NotImplementedError, ValueError, OSError):
                pass  # a pty or a URL has no such setting; the link works without it
        self._port = port
        self.stats.fold_decoder()
        self._decoder = self.codec.decoder()
        self._pending.clear()
        try:
            port.reset_input_buffer()
        except (serial.SerialException, OSError):
            pass

    def close(self) -> None:
        port, self._port = self._port, None
        if port is not None:
            if self.exclusive:  # (a pty's emulator keeps the slave open: leave it reopenable)
                try:
                    fcntl.ioctl(port.fileno(), termios.TIOCNXCL)
                except (AttributeError, OSError, ValueError, serial.SerialException):
                    pass
                self.exclusive = False
            try:
                port.close()
            except (serial.SerialException, OSError):
                pass

    def _lost(self, what: str, error: Exception) -> LinkDown:
        self.close()
        self.stats.update(disconnects=1)
        return LinkDown("%s: %s failed: %s" % (self.config.port, what, error))

    # -- frames ---------------------------------------------------------------------------------
    def _write(self, data: bytes) -> None:
        """Write all of ``data`` within write_timeout.  On a real port (a tty or pty: pyserial's
        posix Serial, whose descriptor is non-blocking) the write loop is ours: pyserial's own
        raises "Write timeout" after a write that went through whenever its thread was kept
        off the CPU for write_timeout (5 ms is one GIL switch interval), which read as a lost
        link under load.  Other ports (URLs such as loop://) use pyserial's write."""
        port = self._port
        if not isinstance(port, serial.Serial):
            port.write(data)  # type: ignore[union-attr]
            return
        fd = port.fileno()
        deadline = self.clock() + self.config.write_timeout
        view = memoryview(data)
        while True:
            try:
                view = view[os.write(fd, view):]
            except BlockingIOError:
                pass
            if not view:
                return
            remaining = deadline - self.clock()
            if remaining <= 0.0:
                raise serial.SerialTimeoutException("Write timeout (%d of %d bytes unsent)"
                                                    % (len(view), len(data)))
            select.select([], [fd], [], remaining)

    def send(self, message: object) -> int:
        """Encode and write one message; returns its sequence number."""
        if self._port is None:
            raise LinkDown("%s: not open" % self.config.port)
        seq = self._sequence
        # (encoded before the sequence is spent: a message the protocol cannot carry raises
        # MessageError and leaves no gap in the device's count)
        data = self.codec.encode(self.config.address, seq, message)
        self._sequence = (seq + 1) & 0xFFFF
        try:
            self._write(data)
        except (serial.SerialException, serial.SerialTimeoutException, OSError) as e:
            raise self._lost("write", e)
        self.stats.update(frames_out=1, bytes_out=len(data))
        return seq

    def _read_available(self, deadline: float, any_address: bool = False) -> bool:
        """Wait until bytes arrive or the deadline passes; decode them. False on timeout."""
        port = self._port
        if port is None:
            raise LinkDown("%s: not open" % self.config.port)
        remaining = deadline - self.clock()
        try:
            fileno = port.fileno()
        except (AttributeError, NotImplementedError, serial.SerialException, OSError):
            fileno = None
        try:
            if fileno is not None:
                if remaining > 0:
                    ready, _, _ = select.select([fileno], [], [], remaining)
                    if not ready:
                        return False
                n = port.in_waiting
                if n == 0:
                    # select said readable yet nothing is there: the far end hung up.
                    data = port.read(1)
                    if not data:
                        raise serial.SerialException("device reports readiness but returned no data")
                else:
                    data = port.read(n)
            else:  # URL ports without a file descriptor: pyserial's own timeout bounds the read
                data = port.read(max(1, port.in_waiting))
        except (serial.SerialException, OSError, TypeError) as e:
            raise self._lost("read", e)
        if not data:
            return False
        self.stats.update(bytes_in=len(data))
        for packet in self._decoder.feed(data):
            if packet.address != self.config.address and not any_address:
                self.stats.update(other_address=1)
                continue
            self._pending.append(packet)
        self.stats.set_decoder_errors(self._decoder.error_counts())
        return True

    def receive(self, message_type: Type, deadline: float, sent_at: Optional[float] = None,
                reply_to: Optional[int] = None) -> Optional[Packet]:
        """The next packet of ``message_type`` from our device before ``deadline``, else None.

        reply_to: the sequence number of the request; a reply that carries ``poll_sequence`` of an
        earlier request (late, after its own deadline) is counted as late and dropped.  Packets
        of other types that arrive meanwhile are counted as unexpected and dropped.
        """
        while True:
            while self._pending:
                packet = self._pending.popleft()
                if isinstance(packet.message, message_type):
                    answered = getattr(packet.message, "poll_sequence", None)
                    if reply_to is not None and answered is not None and answered != reply_to:
                        self.stats.update(late=1)
                        continue
                    now = self.clock()
                    self.stats.update(frames_in=1)
                    self.stats.record_rx(now, None if sent_at is None else now - sent_at)
                    return packet
                self.stats.update(unexpected=1)
            if self.clock() >= deadline:
                return None
            self._read_available(deadline)

    def request(self, message: object, reply_type: Type, timeout: Optional[float] = None
                ) -> Optional[Packet]:
        """Send ``message`` and wait for a ``reply_type`` packet; None after ``timeout`` (s)."""
        self._pending.clear()
        sent_at = self.clock()
        seq = self.send(message)
        deadline = sent_at + (self.config.reply_deadline if timeout is None else timeout)
        packet = self.receive(reply_type, deadline, sent_at, reply_to=seq)
        if packet is None:
            self.stats.update(timeouts=1)
        return packet

    # -- handshake ------------------------------------------------------------------------------
    def identify_any(self) -> Optional[Tuple[int, Identity]]:
        """Whoever is on the port (a broadcast IDENTIFY): (its address, its identity), or None
        within the handshake deadline (omnid find-ports)."""
        packet = self._identify_any()
        return None if packet is None else (packet.address, cast(Identity, packet.message))

    def _identify_any(self) -> Optional[Packet]:
        """Ask whoever is on the port (broadcast IDENTIFY), to say what is there instead."""
        self._pending.clear()
        sent_at = self.clock()
        seq = self._sequence
        self._sequence = (seq + 1) & 0xFFFF
        try:
            self._write(self.codec.encode(BROADCAST, seq, Identify()))
        except (serial.SerialException, OSError) as e:
            raise self._lost("write", e)
        deadline = sent_at + self.config.handshake_deadline
        while self.clock() < deadline:
            while self._pending:
                packet = self._pending.popleft()
                if isinstance(packet.message, Identity):
                    return packet
            self._read_available(deadline, any_address=True)
        return None

    def handshake(self, attempts: int = 3) -> Identity:
        """Ask for identity; HandshakeError naming the port for a wrong device or version."""
        for _ in range(attempts):
            packet = self.request(Identify(), Identity, self.config.handshake_deadline)
            if packet is not None:
                break
        else:
            other = self._identify_any()
            if other is not None:
                raise HandshakeError("%s: expected a %s controller at address 0x%02x, found %s at "
                                     "address 0x%02x" % (self.config.port,
                                                         self.config.kind.name.lower(),
                                                         self.config.address,
                                                         cast(Identity, other.message).describe(),
                                                         other.address))
            versions = self._decoder.versions_seen()
            if versions:
                raise HandshakeError(
                    "%s: the device speaks protocol version %s, this host speaks %d"
                    % (self.config.port, ", ".join(str(v) for v in sorted(versions)),
                       PROTOCOL_VERSION))
            raise HandshakeError("%s: no identity reply from address 0x%02x within %.3f s "
                                 "(%d attempts)" % (self.config.port, self.config.address,
                                                    self.config.handshake_deadline, attempts))
        identity = cast(Identity, packet.message)  # (request: a reply_type packet)
        if identity.device_kind != int(self.config.kind):
            raise HandshakeError("%s: expected a %s controller, found %s" % (
                self.config.port, self.config.kind.name.lower(), identity.describe()))
        if identity.protocol_version != PROTOCOL_VERSION:
            raise HandshakeError("%s: the %s speaks protocol version %d, this host speaks %d"
                                 % (self.config.port, identity.describe(),
                                    identity.protocol_version, PROTOCOL_VERSION))
        pinned = self.config.serial_number if self.config.serial_number is not None \
            else self.pinned_serial
        if pinned is not None and identity.serial_number != pinned:
            raise HandshakeError("%s: expected the %s with serial %d, found %s: another device "
                                 "on the port (its calibration is not this one's)"
                                 % (self.config.port, self.config.kind.name.lower(), pinned,
                                    identity.describe()))
        self.pinned_serial = identity.serial_number  # (a reconnect must find this one again)
        self.identity = identity
        self._decoder.reset_sequences()
        return identity


def emulated_port(port: str) -> bool:
    """The port is a pseudo-terminal (the firmware emulators': omnid emulate, the simulator),
    not a serial adapter: the rules for real hardware (a calibration) need not hold for it."""
    try:
        return os.path.realpath(port).startswith("/dev/pts/")
    except (OSError, ValueError):
        return False
