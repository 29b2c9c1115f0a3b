"""Helpers shared by the test modules: bounded waits, host ends of a link, hypothesis strategies.

``conftest.py`` puts this directory on ``sys.path``, so a test module says ``from support import
...``.  Importing this module needs neither pyserial nor a pty: ``SerialHost`` imports pyserial
when one is made.
"""
import collections
import threading
import time
from typing import Any, Callable, Optional

from hypothesis import strategies as st

from omnid.link.codec import CobsCrcCodec
from omnid.link.messages import (
    BaseCommand, BasePoll, BaseTelemetry, DeltaCommand, DeltaPoll, DeltaTelemetry, Identify,
    Identity)

CODEC = CobsCrcCodec()
DEADLINE = 5.0  # s: generous, for a loaded 2-core machine; never reached when things work
PAUSE = 0.002  # s between two looks at a condition


# -- waiting on a condition -----------------------------------------------------------------------

def wait_until(predicate: Callable[[], Any], timeout: float = DEADLINE,
               what: Optional[str] = None) -> Any:
    """Poll ``predicate`` until it returns something truthy and return that value; fail with an
    AssertionError naming ``what`` (by default the predicate) once ``timeout`` s have passed."""
    deadline = time.monotonic() + timeout
    pause = threading.Event()
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError("timed out after %g s waiting for %s"
                                 % (timeout, what if what is not None else repr(predicate)))
        pause.wait(PAUSE)


# -- host ends of a link --------------------------------------------------------------------------

class SerialHost:
    """The robot PC's end: pyserial on the link path, the protocol's codec."""

    def __init__(self, path, address=0x10):
        import serial  # here, so that modules without pyserial can still import this one

        self.ser = serial.Serial(path, 1000000, timeout=0.01, write_timeout=0.1)
        self.address = address
        self.decoder = CODEC.decoder()
        self.seq = 0
        self.packets = collections.deque()

    def send(self, message):
        self.ser.write(CODEC.encode(self.address, self.seq, message))
        self.seq = (self.seq + 1) & 0xFFFF

    def receive(self, timeout=DEADLINE):
        """The next packet and the time it was read (monotonic s), or None after ``timeout``."""
        deadline = time.monotonic() + timeout
        while not self.packets:
            if time.monotonic() > deadline:
                return None
            data = self.ser.read(max(1, self.ser.in_waiting))
            now = time.monotonic()
            self.packets.extend((p, now) for p in self.decoder.feed(data))
        return self.packets.popleft()

    def request(self, message, timeout=DEADLINE):
        """Send ``message``; the next packet, or None after ``timeout``."""
        self.send(message)
        got = self.receive(timeout)
        return None if got is None else got[0]

    def close(self):
        self.ser.close()


class CoreHost:
    """The host end of a wire straight to one firmware core (no pty): numbers its frames, decodes
    the replies, polls with ``poll_message``."""

    def __init__(self, device, address, poll_message):
        self.device = device
        self.address = address
        self.poll_message = poll_message
        self.decoder = CODEC.decoder()
        self.seq = 0

    def send(self, message, tick, address=None):
        """Send one message at ``tick``; returns (its sequence, the decoded reply packets)."""
        seq = self.seq
        self.seq = (self.seq + 1) & 0xFFFF
        wire = CODEC.encode(self.address if address is None else address, seq, message)
        return seq, self.decoder.feed(self.device.receive(wire, tick))

    def poll(self, tick):
        """Poll at ``tick``; the one telemetry message the device answers with."""
        _, packets = self.send(self.poll_message, tick)
        assert len(packets) == 1
        return packets[0].message

    def send_unanswered(self, message, tick):
        """Send a message the device answers with nothing (a command); returns its sequence."""
        seq, packets = self.send(message, tick)
        assert packets == []
        return seq


# -- hypothesis strategies for the message catalogue ----------------------------------------------

f32s = st.floats(width=32, allow_nan=False, allow_infinity=False)
u8, u16, u32 = st.integers(0, 0xFF), st.integers(0, 0xFFFF), st.integers(0, 0xFFFFFFFF)
ticks23, ticks12 = st.integers(0, (1 << 23) - 1), st.integers(0, 4095)


def triple(s):
    return st.tuples(s, s, s)


def quad(s):
    return st.tuples(s, s, s, s)


any_message = st.one_of(
    st.just(Identify()), st.just(DeltaPoll()), st.just(BasePoll()),
    st.builds(Identity, u8, u8, u16, u32),
    st.builds(DeltaCommand, u8, triple(f32s), u8),
    st.builds(DeltaTelemetry, triple(ticks23), triple(ticks23), triple(ticks12), triple(f32s),
              u16, u16, u32),
    st.builds(BaseCommand, u8, quad(f32s), u8),
    st.builds(BaseTelemetry, quad(st.integers(-(1 << 31), (1 << 31) - 1)), quad(f32s), u16, u16,
              u32),
)
