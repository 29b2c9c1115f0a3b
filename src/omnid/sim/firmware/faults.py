"""Link faults a test injects into an emulated device's serial port.

Two kinds.  Standing faults, fixed for a run (``FaultConfig``): each reply frame is dropped with
``drop_probability``, has one random bit flipped with ``corrupt_probability`` (in the encoded
body, never the delimiter, so it costs that frame alone) and is held back ``delay_s`` seconds.
One-shot faults, requested from any thread on a ``FaultInjector``:

- ``stall(seconds)``: the device receives nothing (incoming bytes are discarded) and answers
  nothing for that long, while its firmware loop and watchdog keep running;
- ``garble(n_bytes)``: n random bytes, some of them 0x00, go onto the wire before the next reply;
- ``close_port(reopen_after_s)``: the runner closes the pty (the host's descriptor fails, the
  link disappears) and, after the delay, opens a new pair behind the same link path;
- ``drop_next(n)``: the next n replies are not sent.

Random choices are deterministic given ``seed``: one generator draws the same three numbers for
every reply frame (drop, corrupt, bit), another draws the garbage, so the n-th reply's fate does
not depend on timing.  The runner (omnid.sim.firmware.runner) asks ``stalled``, ``outgoing``
and ``take_close_request``; times are time.monotonic() seconds.
"""
import math
import random
import threading
import time
from dataclasses import dataclass
from typing import Callable, List, NamedTuple, Optional, Tuple

from omnid.errors import OmnidError
from omnid.validate import check_config


class FaultError(OmnidError):
    """A fault configured or requested with a bad argument."""


def _number(value, name: str, low: float, high: float = math.inf) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(float(value)) or not low <= float(value) <= high:
        raise FaultError("%s: expected a number in [%g, %g], got %r" % (name, low, high, value))
    return float(value)


def _count(value, name: str, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise FaultError("%s: expected an integer in [%d, %d], got %r" % (name, low, high, value))
    return value


@dataclass(frozen=True)
class FaultConfig:
    """Standing faults on every reply: probabilities in [0, 1], delay_s >= 0 (s), integer seed."""

    drop_probability: float = 0.0
    corrupt_probability: float = 0.0
    delay_s: float = 0.0
    seed: int = 0

    RULES = {"drop_probability": "[0, 1]", "corrupt_probability": "[0, 1]",
             "delay_s": "[0, 3600]", "seed": "int [-9223372036854775808, 9223372036854775807]"}

    def __post_init__(self) -> None:
        check_config(self, FaultError)


class CloseRequest(NamedTuple):
    """A pending close_port: reopen after this many seconds (None: stay closed)."""

    reopen_after_s: Optional[float]


class FaultInjector:
    """Thread-safe fault state shared by a test (requests) and a runner (applies them)."""

    def __init__(self, config: Optional[FaultConfig] = None) -> None:
        if config is None:
            config = FaultConfig()
        if not isinstance(config, FaultConfig):
            raise FaultError("config: expected a FaultConfig, got %r" % (config,))
        self.config = config
        self._lock = threading.Lock()
        self._frame_rng = random.Random(config.seed)
        self._garble_rng = random.Random("garble-%d" % config.seed)
        self._stall_until = -math.inf
        self._garble = []  # type: List[int]
        self._drop_next = 0
        self._rewrite = []  # type: List[Callable[[bytes], bytes]]
        self._close = None  # type: Optional[CloseRequest]
        self.frames_seen = 0
        self.frames_dropped = 0
        self.frames_corrupted = 0
        self.garble_bursts = 0
        self.garbage_bytes = 0

    # -- requests (any thread) ------------------------------------------------------------------
    def stall(self, seconds: float) -> float:
        """Receive and answer nothing for ``seconds`` from now; returns when it ends (monotonic)."""
        until = time.monotonic() + _number(seconds, "seconds", 0.0, 3600.0)
        with self._lock:
            self._stall_until = max(self._stall_until, until)
            return self._stall_until

    def garble(self, n_bytes: int) -> None:
        """Put ``n_bytes`` random bytes (some 0x00) on the wire before the next reply."""
        n = _count(n_bytes, "n_bytes", 1, 4096)
        with self._lock:
            self._garble.append(n)

    def close_port(self, reopen_after_s: Optional[float] = 0.1) -> None:
        """Close the port now and reopen it after ``reopen_after_s`` s (None: leave it closed)."""
        delay = None if reopen_after_s is None else _number(reopen_after_s, "reopen_after_s",
                                                           0.0, 3600.0)
        with self._lock:
            self._close = CloseRequest(delay)

    def drop_next(self, n: int = 1) -> None:
        """Send none of the next ``n`` replies."""
        count = _count(n, "n", 0, 1 << 30)
        with self._lock:
            self._drop_next += count

    def rewrite_next(self, rewrite: Callable[[bytes], bytes], n: int = 1) -> None:
        """Send each of the next ``n`` replies as ``rewrite(frame)`` made it: a test's
        CRC-valid frame that the firmware would never send (a reading beyond its encoder)."""
        if not callable(rewrite):
            raise FaultError("rewrite: expected a function of the frame, got %r" % (rewrite,))
        count = _count(n, "n", 1, 1 << 20)
        with self._lock:
            self._rewrite.extend([rewrite] * count)

    @property
    def pending_rewrites(self) -> int:
        """How many of the rewrites asked for are still to be sent."""
        with self._lock:
            return len(self._rewrite)

    # -- the runner's side ----------------------------------------------------------------------
    @property
    def stall_until(self) -> float:
        """The monotonic time the current (or last) stall ends, -inf if none was requested."""
        with self._lock:
            return self._stall_until

    def stalled(self, now: float) -> bool:
        with self._lock:
            return now < self._stall_until

    def take_close_request(self) -> Optional[CloseRequest]:
        """The pending close_port request, once."""
        with self._lock:
            request, self._close = self._close, None
            return request

    def outgoing(self, frame: bytes, now: float) -> List[Tuple[float, bytes]]:
        """What to write, and when (monotonic s), for one reply ``frame`` (ending in 0x00)."""
        with self._lock:
            due = now + self.config.delay_s
            out = [(due, self._garbage(n)) for n in self._garble]
            self._garble.clear()
            self.frames_seen += 1
            r_drop = self._frame_rng.random()
            r_corrupt = self._frame_rng.random()
            bit = self._frame_rng.randrange(max(1, 8 * (len(frame) - 1)))
            if self._drop_next > 0 or r_drop < self.config.drop_probability:
                self._drop_next = max(0, self._drop_next - 1)
                self.frames_dropped += 1
                return out
            if self._rewrite:
                frame = self._rewrite.pop(0)(frame)
            if r_corrupt < self.config.corrupt_probability and len(frame) > 1:
                data = bytearray(frame)
                data[bit // 8] ^= 1 << (bit % 8)
                frame = bytes(data)
                self.frames_corrupted += 1
            out.append((due, frame))
            return out

    def _garbage(self, n: int) -> bytes:
        """n random bytes: the first non-zero, about one in eight of the rest 0x00, at least one
        0x00 when n >= 2 (so the burst is counted as a bad frame of its own)."""
        rng = self._garble_rng
        data = bytearray(rng.randrange(1, 256) for _ in range(n))
        for i in range(1, n):
            if rng.random() < 0.125:
                data[i] = 0
        if n >= 2 and 0 not in data:
            data[rng.randrange(1, n)] = 0
        self.garble_bursts += 1
        self.garbage_bytes += n
        return bytes(data)
