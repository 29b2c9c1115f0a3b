"""The host-clocked control tick of one device, with staleness in tiers, and its thread.

One tick (docs/protocol.md): poll; the firmware replies with telemetry; the command function
computes this tick's command from it at once; the command is written; the firmware reports its
sequence number in the next reply.  The command function runs inside the tick (the 100 Hz loop has
no topic hop); it must be fast and must not block.

Tiers, so a scheduling hiccup on a busy PC is not a fault:
- a missed reply is polled again within the same tick, while the tick's budget lasts;
- a tick that ends without a reply is still the command function's; the arm's answers None while
  the link is not yet stale (control.keep_on_missed_reply), and nothing is sent: the firmware
  keeps applying the last command, so one lost reply never moves the arm;
- ``stale_after_ticks`` consecutive ticks without telemetry make the link STALE: the command
  function is told so (controllers answer with hold) and the link leaves STALE by itself on the
  next fresh telemetry;
- a reply whose ``applied_sequence`` is a command this host never sent (another process
  writes to the port: root bypasses the port's locks) makes it LOST at once, and for
  ``foreign_brake`` s after the last such reply the poller sends the brake command every tick;
- STALE for longer than ``lost_after`` seconds, or the port failing, makes it LOST: the poller
  sends the device's brake command once if the port still works, then stops commanding, so the
  firmware's watchdog brakes in any case.  The command function is still called every tick (so
  the controller sees the lost link and its record says so); what it returns is not sent.  The
  poller keeps polling (and reopening the port) and returns to OK by itself; the firmware stays
  braked until a command explicitly releases it.
"""
import collections
import enum
import logging
import os
import threading
import time
from dataclasses import dataclass
from typing import Any, Callable, Deque, List, Optional, Set, Tuple, Type, Union, cast

from omnid.errors import OmnidError
from omnid.link.messages import (
    BaseCommand,
    BaseCommandKind,
    BasePoll,
    BaseTelemetry,
    DeltaCommand,
    DeltaMode,
    DeltaPoll,
    DeltaTelemetry,
    MessageError,
)
from omnid.link.serial_link import LinkDown, LinkError, SerialLink
from omnid.validate import check_config

_log = logging.getLogger(__name__)


SENT_WINDOW = 256
"""The command sequences a poller remembers sending: a reply may report any of them (a command
lost on the wire leaves the firmware applying an older one)."""


class LinkState(enum.Enum):
    CONNECTING = "connecting"  # never connected yet
    OK = "ok"
    STALE = "stale"
    LOST = "lost"


@dataclass(frozen=True)
class PollerConfig:
    """rate_hz: ticks per second; max_attempts: polls per tick (first try + retries);
    attempt_budget: fraction of the tick period the attempts may use; stale_after_ticks;
    lost_after (s); reconnect_interval (s) between attempts to reopen a lost port, doubling
    after each failed attempt up to reconnect_max (s), back to reconnect_interval once one
    succeeds.  An attempt (open and handshake) is bounded by the handshake's derived deadline,
    a few ms: the ticks, and with them the stop and the diagnostics, go on between attempts."""

    rate_hz: float = 100.0
    max_attempts: int = 3
    attempt_budget: float = 0.6
    stale_after_ticks: int = 3
    lost_after: float = 0.5
    reconnect_interval: float = 0.25
    reconnect_max: float = 2.0
    foreign_brake: float = 1.0

    RULES = {"rate_hz": "> 0", "attempt_budget": "(0, 1]", "max_attempts": "int >= 1",
             "stale_after_ticks": "int >= 1", "lost_after": "> 0", "reconnect_interval": "> 0",
             "reconnect_max": ">= reconnect_interval", "foreign_brake": "> 0"}

    def __post_init__(self) -> None:
        check_config(self, OmnidError)

    @property
    def period(self) -> float:
        return 1.0 / self.rate_hz


@dataclass(frozen=True)
class DeviceProfile:
    """What the poller needs to know of a device: its poll, its telemetry, its safe command."""

    poll: object
    telemetry_type: Type
    brake_command: object


DELTA = DeviceProfile(DeltaPoll(), DeltaTelemetry, DeltaCommand(DeltaMode.BRAKE))
BASE = DeviceProfile(BasePoll(), BaseTelemetry, BaseCommand(BaseCommandKind.STOP))


@dataclass(frozen=True)
class TickInput:
    """What the command function sees: the latest telemetry (fresh this tick or not), its age."""

    tick: int
    now: float
    state: LinkState
    telemetry: Optional[object]
    fresh: bool
    telemetry_age: Optional[float]
    missed_ticks: int = 0  # consecutive ticks without fresh telemetry, this one included
    converted: Optional[object] = None  # the check's result for ``telemetry`` (None: no check)


@dataclass(frozen=True)
class TickReport:
    """What happened in one tick (for the owner's diagnostics and for tests)."""

    tick: int
    started: float
    state: LinkState
    telemetry: Optional[object]
    fresh: bool
    attempts: int
    command: Optional[object]
    command_sequence: Optional[int]
    acknowledged: Optional[bool]   # did this telemetry report the previous tick's command?
    error: str


CommandFn = Callable[[TickInput], Optional[object]]
CheckFn = Callable[[Any], object]  # (a reply of the device's telemetry type)


class DevicePoller:
    """Runs ticks on a SerialLink; owns the link (call it from one thread only)."""

    def __init__(self, link: SerialLink, profile: DeviceProfile, command_fn: CommandFn,
                 config: PollerConfig = PollerConfig(), check: Optional[CheckFn] = None) -> None:
        self.link = link
        # check(telemetry): converts a reply as its owner will (e.g. ticks to radians), raising
        # on one that cannot be; such a reply counts as lost (LinkStats.unconvertible)
        self.check = check
        self.profile = profile
        self.command_fn = command_fn
        self.config = config
        self.state = LinkState.CONNECTING
        self.tick_count = 0
        self.missed_ticks = 0
        self._last_error = ""
        self._error_tick = 0  # the tick last_error was said at
        self._good_tick = 0  # the last tick with fresh telemetry
        self.acknowledged = 0
        self.unacknowledged = 0
        self._telemetry = None  # type: Optional[object]
        self._telemetry_time = None  # type: Optional[float]
        self._stale_since = None  # type: Optional[float]
        self._next_reconnect = 0.0
        self._reconnect_delay = config.reconnect_interval  # doubles per failure (backoff)
        self.failed_connects = 0  # attempts to open and handshake that failed
        self._brake_sent = False
        self._last_command_sequence = None  # type: Optional[int]
        self._sent = collections.deque(maxlen=SENT_WINDOW)  # type: Deque[int]  # since connect
        self._sent_set = set()  # type: Set[int]  # the same sequences, for the per-tick lookup
        self._converted = None  # type: Optional[object]  # check(self._telemetry)
        self._own_applied = False  # the firmware has applied a command of ours since connect
        self.foreign = 0  # replies reporting a command this host never sent
        self._foreign_until = None  # type: Optional[float]

    def connect(self) -> None:
        """Open and handshake now; raises LinkError (naming the port) on failure, and on a link
        whose poll, reply and command cannot fit the tick (check_fit)."""
        self.check_fit()
        self.link.open()
        try:
            self.link.handshake()
        except LinkError:
            self.link.close()
            raise
        self._last_command_sequence = None
        self._sent.clear()
        self._sent_set.clear()
        self._own_applied = False

    def check_fit(self) -> None:
        """LinkError in one line naming the fix unless a tick's poll, reply (within the derived
        deadline) and command fit the period: a latency that cannot is refused at connect."""
        lc = self.link.config
        need = lc.tick_time
        if need > self.config.period:
            raise LinkError(
                "%s: a tick needs %.1f ms (a reply deadline of %.1f ms: %.1f ms of latency at %d "
                "baud, and the command), more than the %.1f ms period at %g Hz: lower the "
                "latency (set the USB adapter's latency_timer to 1 ms: config/udev/99-omnid.rules)"
                ", raise the baud rate or lower the rate"
                % (lc.port, 1e3 * need, 1e3 * lc.reply_deadline, 1e3 * lc.latency, lc.baudrate,
                   1e3 * self.config.period, self.config.rate_hz))

    @property
    def last_error(self) -> str:
        """What last went wrong on the link, for the diagnostics while it is not OK ('' for
        nothing): an outage says its own cause, never one from before the link recovered (going
        stale replaces an older error with the telemetry it lacks)."""
        return self._last_error

    @last_error.setter
    def last_error(self, text: str) -> None:
        self._last_error = text
        self._error_tick = self.tick_count

    def _reconnect(self, now: float) -> bool:
        if now < self._next_reconnect:
            return False
        try:
            self.connect()
        except LinkError as e:
            self.last_error = str(e)
            self.failed_connects += 1
            self._next_reconnect = now + self._reconnect_delay
            self._reconnect_delay = min(2.0 * self._reconnect_delay, self.config.reconnect_max)
            return False
        self._reconnect_delay = self.config.reconnect_interval
        if self.state is not LinkState.CONNECTING:
            self.link.stats.update(reconnects=1)
        return True

    def _foreign_writer(self, now: float, telemetry: object) -> bool:
        """Whether to discard this reply: it reports a command this host never sent since it
        connected (once the firmware has applied one of ours), so another process writes to the
        port, or one did within the last foreign_brake s.  Then the link is LOST with the error
        and the brake goes out every tick; the replies count as missing, so the controller's
        stale tiers brake it too, and it stays braked until a mode is requested again."""
        applied = getattr(telemetry, "applied_sequence", None)
        if applied is not None and self._sent:
            if applied in self._sent_set:
                self._own_applied = True
            elif self._own_applied:  # (before one of ours: what it applied before we connected)
                self.foreign += 1
                self.link.stats.update(foreign=1)
                self._foreign_until = now + self.config.foreign_brake
                self._lose("%s: the firmware applied command %d, which this host never sent: "
                           "another process writes to the port (braking)"
                           % (self.link.config.port, applied))
        return self._foreign_until is not None and now < self._foreign_until

    def _convert(self, telemetry: object) -> Tuple[bool, Optional[object]]:
        """(whether the owner can convert this CRC-valid reply, the conversion): one it cannot
        (an encoder reading beyond its range, a non-finite value) is a lost reply, counted and
        named in last_error, never an exception in the link thread.  The conversion reaches the
        command function in TickInput.converted, so a tick converts its reply once."""
        if self.check is None:
            return True, None
        try:
            return True, self.check(telemetry)
        except Exception as e:  # noqa: BLE001 - whatever the values, the link thread lives
            self.link.stats.update(unconvertible=1)
            self.last_error = "reply not convertible (counted as lost): %s" % (e,)
            return False, None

    def _lose(self, error: str) -> None:
        self.state = LinkState.LOST
        self.last_error = error

    def tick(self, now: float) -> TickReport:
        """One control tick started at ``now`` (monotonic s)."""
        self.tick_count += 1
        cfg = self.config
        if not self.link.is_open and not self._reconnect(now):
            if self.state is not LinkState.CONNECTING:
                self._lose(self.last_error)
            self._tell(now, False)  # nothing can be sent: the command function only learns it
            return self._report(now, None, False, 0, None, None, None)
        telemetry, converted, attempts = None, None, 0
        # the attempts' budget: at least one whole reply deadline (check_fit: it fits the tick)
        budget_end = now + max(cfg.attempt_budget * cfg.period, self.link.config.reply_deadline)
        try:
            while attempts < cfg.max_attempts:
                remaining = budget_end - self.link.clock()
                if remaining <= 0 and attempts > 0:
                    break
                attempts += 1
                timeout = max(min(self.link.config.reply_deadline, remaining), 1e-4)
                packet = self.link.request(self.profile.poll, self.profile.telemetry_type, timeout)
                if packet is not None:
                    ok, converted = self._convert(packet.message)
                    if ok:  # (a packet of the profile's telemetry_type)
                        telemetry = cast("Union[DeltaTelemetry, BaseTelemetry]", packet.message)
                        break
        except LinkDown as e:
            self._lose(str(e))
            self._next_reconnect = now + cfg.reconnect_interval
            return self._report(now, None, False, attempts, None, None, None)

        acknowledged = None  # type: Optional[bool]
        if telemetry is not None and self._foreign_writer(now, telemetry):
            telemetry = None  # (what another process commanded is not this host's telemetry)
        if telemetry is not None:
            if self._last_command_sequence is not None:
                acknowledged = telemetry.applied_sequence == self._last_command_sequence
                if acknowledged:
                    self.acknowledged += 1
                else:
                    self.unacknowledged += 1
            self._telemetry, self._telemetry_time = telemetry, now
            self._converted = converted
            self.missed_ticks = 0
            self._stale_since = None
            self._brake_sent = False
            self.state = LinkState.OK
            self._good_tick = self.tick_count
        else:
            self.missed_ticks += 1
            if self.missed_ticks >= cfg.stale_after_ticks:
                if self._stale_since is None:
                    self._stale_since = now
                    if self._error_tick <= self._good_tick:  # (an error of an earlier outage)
                        self.last_error = "no telemetry for %d ticks" % self.missed_ticks
                if self.state is not LinkState.LOST:
                    self.state = LinkState.STALE
                if now - self._stale_since >= cfg.lost_after:
                    self._lose("no telemetry for %.3f s" % (now - self._stale_since))

        command = None
        sequence = None
        try:
            asked = self._tell(now, telemetry is not None)
            if self.state is LinkState.LOST:
                if self._foreign_until is not None and now < self._foreign_until \
                        and self.link.is_open:
                    command = self.profile.brake_command  # every tick, against the other writer
                    sequence = self.link.send(command)
                elif not self._brake_sent and self.link.is_open:
                    command = self.profile.brake_command
                    sequence = self.link.send(command)
                    self._brake_sent = True
            else:
                command = asked
                if command is not None:
                    try:
                        sequence = self.link.send(command)
                    except MessageError as e:  # (a NaN torque, a mode with no wire value)
                        # a command the protocol cannot carry is a controller's bug, answered
                        # as one: the brake, this tick (the payload stays held), never nothing
                        _log.error("command cannot be sent (%s); sending the brake command", e)
                        self.last_error = "command cannot be sent: %s" % (e,)
                        command = self.profile.brake_command
                        sequence = self.link.send(command)
        except LinkDown as e:
            self._lose(str(e))
            self._next_reconnect = now + cfg.reconnect_interval
        if sequence is not None:
            self._last_command_sequence = sequence
            if len(self._sent) == SENT_WINDOW:
                self._sent_set.discard(self._sent[0])  # (the deque drops it on the append)
            self._sent.append(sequence)
            self._sent_set.add(sequence)
        return self._report(now, telemetry, telemetry is not None, attempts, command, sequence,
                            acknowledged)

    def _tell(self, now: float, fresh: bool) -> Optional[object]:
        """Call the command function (every tick, LOST included); a failure asks for the brake."""
        age = None if self._telemetry_time is None else now - self._telemetry_time
        try:
            return self.command_fn(TickInput(self.tick_count, now, self.state, self._telemetry,
                                             fresh, age, self.missed_ticks, self._converted))
        except Exception as e:  # noqa: BLE001 - a controller bug must not kill the link
            _log.exception("command function failed; sending the brake command")
            self.last_error = "command function failed: %r" % (e,)
            return self.profile.brake_command

    def _report(self, now: float, telemetry: Optional[object], fresh: bool, attempts: int,
                command: Optional[object], sequence: Optional[int],
                acknowledged: Optional[bool]) -> TickReport:
        return TickReport(self.tick_count, now, self.state, telemetry, fresh, attempts, command,
                          sequence, acknowledged, self.last_error)


def sched_fifo(priority: int) -> str:
    """Put the calling thread on SCHED_FIFO at ``priority`` (Linux) where allowed; what it got:
    "off" (priority <= 0), "SCHED_FIFO <priority>", or "normal priority (SCHED_FIFO refused: ...)"."""
    if priority <= 0:
        return "off"
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        return "SCHED_FIFO %d" % priority
    except (AttributeError, OSError) as e:
        return "normal priority (SCHED_FIFO refused: %s)" % e


class LinkRunner:
    """The thread that owns one device's port and runs its ticks at the configured rate.

    Other threads only read :meth:`latest` and the link's statistics; ``on_report`` (optional)
    is called in the tick thread with each TickReport and must return at once (e.g. enqueue).
    """

    def __init__(self, poller: DevicePoller, on_report: Optional[Callable[[TickReport], None]] = None,
                 clock: Callable[[], float] = time.monotonic, name: str = "omnid-link",
                 realtime_priority: int = 0) -> None:
        self.poller = poller
        self.on_report = on_report
        self.clock = clock
        self.overruns = 0
        self.realtime_priority = int(realtime_priority)
        self.realtime = ""  # what the thread got: "SCHED_FIFO 10", or why not
        self._lock = threading.Lock()
        self._latest = None  # type: Optional[TickReport]
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)

    def start(self) -> "LinkRunner":
        self._thread.start()
        return self

    def stop(self, timeout: float = 2.0) -> None:
        self._stop.set()
        self._thread.join(timeout)
        self.poller.link.close()

    def __enter__(self) -> "LinkRunner":
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def latest(self) -> Optional[TickReport]:
        with self._lock:
            return self._latest

    def _set_priority(self) -> None:
        """SCHED_FIFO at ``realtime_priority`` for this thread (Linux), when allowed: the tick
        then preempts ordinary work on a busy PC (give the user the rtprio limit, e.g.
        /etc/security/limits.d, as for any real-time driver).  Without the permission the loop
        runs at normal priority and ``realtime`` says why."""
        self.realtime = sched_fifo(self.realtime_priority)
        if "refused" in self.realtime:
            _log.warning("link thread %s: %s", self._thread.name, self.realtime)

    def _run(self) -> None:
        self._set_priority()
        period = self.poller.config.period
        next_tick = self.clock()
        while not self._stop.is_set():
            try:
                report = self.poller.tick(self.clock())
            except Exception:  # noqa: BLE001 - keep owning the port; the firmware watchdog brakes
                _log.exception("link tick failed")
                self.poller.link.close()
                self._stop.wait(self.poller.config.reconnect_interval)
                continue
            with self._lock:
                self._latest = report
            if self.on_report is not None:
                self.on_report(report)
            next_tick += period
            now = self.clock()
            if next_tick < now:  # overran: skip the ticks we missed rather than bunching them
                self.overruns += 1
                next_tick = now
            self._stop.wait(max(0.0, next_tick - now))


class ReportLog:
    """A thread-safe list of tick reports, handy as ``on_report`` in tests and tools."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._items = []  # type: List[TickReport]

    def __call__(self, report: TickReport) -> None:
        with self._lock:
            self._items.append(report)

    def items(self) -> List[TickReport]:
        with self._lock:
            return list(self._items)
