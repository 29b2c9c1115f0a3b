"""Serve an emulated controller on a pty in real time, from a daemon thread.

``FirmwareRunner(device, link_path)`` opens a PtyPort behind ``link_path`` on start() and runs
the loop: select() on the pty master with a timeout up to the next firmware tick; on every
wake-up the current tick is floor((time.monotonic() - start) * loop_hz) and the device is
advanced to it first (``device.advance_to``), then any bytes that arrived are fed to
``device.receive_frames`` and the replies written at once: a reply does not wait for a loop tick,
as the real firmware answers from its UART interrupt.  Faults (omnid.sim.firmware.faults) are
applied on the way out and to the port.

The device is shared with the caller's thread: hold ``runner.lock`` to read or change it (or its
plant) while the runner is going.  ``events()`` merges the device's events with the runner's
own: ("port_closed"), ("port_reopened"), ("stall", end time), ("error", repr).
"""
import collections
import math
import select
import threading
import time
from typing import Deque, List, Optional, Tuple

from omnid.errors import OmnidError
from omnid.sim.firmware.base import BaseFirmware
from omnid.sim.firmware.core import LOOP_HZ, Event, FirmwareCore
from omnid.sim.firmware.delta import DeltaFirmware
from omnid.sim.firmware.faults import FaultInjector
from omnid.sim.pty import PtyPort

MAX_WAIT = 0.05
"""s: the longest the loop sleeps in select() (bounds stop() latency)."""


class RunnerError(OmnidError):
    """A runner built with a bad argument, started twice, or whose thread failed."""


class FirmwareRunner:
    """device: a FirmwareCore (DeltaFirmware, BaseFirmware); link_path: the stable symlink the
    host opens; faults: a FaultInjector or None; loop_hz: firmware ticks per wall-clock second
    (800 is real time).  Start with start() or a with-block; stop() joins the thread."""

    def __init__(self, device: FirmwareCore, link_path: str,
                 faults: Optional[FaultInjector] = None, loop_hz: float = float(LOOP_HZ),
                 event_limit: int = 10000) -> None:
        if not isinstance(device, FirmwareCore):
            raise RunnerError("device: expected a FirmwareCore, got %r" % (device,))
        if not isinstance(link_path, str) or not link_path:
            raise RunnerError("link_path: expected a file path, got %r" % (link_path,))
        if faults is not None and not isinstance(faults, FaultInjector):
            raise RunnerError("faults: expected a FaultInjector or None, got %r" % (faults,))
        if isinstance(loop_hz, bool) or not isinstance(loop_hz, (int, float)) \
                or not math.isfinite(loop_hz) or loop_hz <= 0:
            raise RunnerError("loop_hz: expected a positive number, got %r" % (loop_hz,))
        self.device = device
        self.link_path = link_path
        self.faults = faults
        self.loop_hz = float(loop_hz)
        self.lock = threading.RLock()
        self.port = None  # type: Optional[PtyPort]
        self.bytes_discarded = 0  # bytes that arrived during a stall
        self._events = collections.deque(maxlen=event_limit)  # type: Deque[Event]
        self._delayed = collections.deque()  # type: Deque[Tuple[float, bytes]]
        self._stop = threading.Event()
        self._thread = None  # type: Optional[threading.Thread]
        self._error = None  # type: Optional[BaseException]
        self._t0 = 0.0
        self._tick = device.tick
        self._reopen_at = None  # type: Optional[float]
        self._stalled = False

    # -- life cycle -----------------------------------------------------------------------------
    def start(self) -> "FirmwareRunner":
        """Open the port (the link exists when this returns) and start the loop thread."""
        if self._thread is not None:
            raise RunnerError("runner for %s: already started" % self.link_path)
        self.port = PtyPort(self.link_path)
        self._t0 = time.monotonic() - self.device.tick / self.loop_hz
        self._thread = threading.Thread(target=self._run, daemon=True,
                                        name="firmware-%s" % self.link_path)
        self._thread.start()
        return self

    def stop(self, timeout: float = 2.0) -> None:
        """Stop the loop (joining at most ``timeout`` s) and close the port; raises RunnerError
        if the thread did not stop or had failed.  A second call does nothing."""
        thread = self._thread
        if thread is None or self._stop.is_set():
            return
        self._stop.set()
        thread.join(timeout)
        if self.port is not None:
            self.port.close()
        if thread.is_alive():
            raise RunnerError("runner for %s: thread did not stop within %g s"
                              % (self.link_path, timeout))
        if self._error is not None:
            raise RunnerError("runner for %s: the loop failed: %r"
                              % (self.link_path, self._error)) from self._error

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive() and not self._stop.is_set()

    @property
    def error(self) -> Optional[BaseException]:
        """The exception that ended the loop, if any."""
        return self._error

    def __enter__(self) -> "FirmwareRunner":
        if self._thread is None:
            self.start()
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        try:
            self.stop()
        except RunnerError:
            if exc_type is None:
                raise

    # -- what the caller sees -------------------------------------------------------------------
    @property
    def tick(self) -> int:
        """The loop tick the device was last advanced to."""
        return self._tick

    def events(self) -> List[Event]:
        """The device's and the runner's events, by tick."""
        with self.lock:
            merged = self.device.events() + list(self._events)
        return sorted(merged, key=lambda e: e.tick)

    # -- the loop -------------------------------------------------------------------------------
    def _event(self, name: str, detail: object = None) -> None:
        with self.lock:
            self._events.append(Event(self._tick, name, detail))

    def _advance(self, now: float) -> int:
        tick = max(self._tick, int((now - self._t0) * self.loop_hz))
        with self.lock:
            self.device.advance_to(tick)
            self._tick = tick
        return tick

    def _run(self) -> None:
        try:
            while not self._stop.is_set():
                now = time.monotonic()
                self._advance(now)
                self._service_port(now)
                port = self.port
                timeout = self._timeout(now)
                if port is None or not port.is_open:
                    self._stop.wait(timeout)
                    continue
                readable, _, _ = select.select([port.master_fd], [], [], timeout)
                now = time.monotonic()
                tick = self._advance(now)
                if readable:
                    self._serve(port, now, tick)
                self._flush(port, now)
        except BaseException as e:  # surfaced by stop()
            self._error = e
            self._event("error", repr(e))

    def _timeout(self, now: float) -> float:
        wake = self._t0 + (self._tick + 1) / self.loop_hz
        if self._delayed:
            wake = min(wake, self._delayed[0][0])
        if self._reopen_at is not None:
            wake = min(wake, self._reopen_at)
        return min(MAX_WAIT, max(0.0, wake - now))

    def _service_port(self, now: float) -> None:
        faults = self.faults
        if faults is None:
            return
        stalled = faults.stalled(now)
        if stalled and not self._stalled:
            self._event("stall", faults.stall_until)
        self._stalled = stalled
        request = faults.take_close_request()
        if request is not None and self.port is not None:
            self.port.close()
            self._delayed.clear()
            self._event("port_closed")
            self._reopen_at = (None if request.reopen_after_s is None
                               else now + request.reopen_after_s)
        if self._reopen_at is not None and now >= self._reopen_at and self.port is not None:
            self._reopen_at = None
            self.port.reopen()
            self._event("port_reopened")

    def _serve(self, port: PtyPort, now: float, tick: int) -> None:
        data = port.read()
        if not data:
            return
        if self.faults is not None and self.faults.stalled(now):
            self.bytes_discarded += len(data)
            return
        with self.lock:
            replies = self.device.receive_frames(data, tick)
        for frame in replies:
            if self.faults is None:
                self._delayed.append((now, frame))
            else:
                self._delayed.extend(self.faults.outgoing(frame, now))

    def _flush(self, port: PtyPort, now: float) -> None:
        while self._delayed and self._delayed[0][0] <= now:
            port.write(self._delayed.popleft()[1])


def DeltaEmulator(link_path: str, faults: Optional[FaultInjector] = None,
                  loop_hz: float = float(LOOP_HZ), **device_kwargs) -> FirmwareRunner:
    """A runner (not yet started) serving DeltaFirmware(**device_kwargs) on ``link_path``."""
    return FirmwareRunner(DeltaFirmware(**device_kwargs), link_path, faults, loop_hz)


def BaseEmulator(link_path: str, faults: Optional[FaultInjector] = None,
                 loop_hz: float = float(LOOP_HZ), **device_kwargs) -> FirmwareRunner:
    """A runner (not yet started) serving BaseFirmware(**device_kwargs) on ``link_path``."""
    return FirmwareRunner(BaseFirmware(**device_kwargs), link_path, faults, loop_hz)
