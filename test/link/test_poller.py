"""The tick engine's tiers, driven tick by tick with a scripted link (no port, no threads)."""
import dataclasses
import math
from typing import List, Optional

import pytest

from omnid.errors import OmnidError
from omnid.link.codec import Packet
from omnid.link.messages import DeltaCommand, DeltaMode, DeltaTelemetry, DeviceKind
from omnid.link.poller import DELTA, DevicePoller, LinkState, PollerConfig
from omnid.link.serial_link import LinkConfig, LinkDown, LinkStats

PERIOD = 0.01


class ScriptedLink:
    """Stands in for SerialLink: replies (or not) as the test says; time only moves when told."""

    def __init__(self) -> None:
        self.config = LinkConfig(port="/dev/scripted", address=0x10, kind=DeviceKind.DELTA)
        self.stats = LinkStats()
        self.now = 0.0
        self.open_ok = True
        self.is_open = False
        self.answer = True           # reply to polls?
        self.fail_io = False         # raise LinkDown on the next I/O
        self.sent = []  # type: List[object]
        self.seq = 0
        self.applied = 0
        self.ticks = 0

    def clock(self) -> float:
        return self.now

    def open(self) -> None:
        if not self.open_ok:
            from omnid.link.serial_link import LinkError
            raise LinkError("/dev/scripted: cannot open: gone")
        self.is_open = True

    def close(self) -> None:
        self.is_open = False

    def handshake(self) -> None:
        pass

    def send(self, message: object) -> int:
        if self.fail_io:
            self.is_open = False
            raise LinkDown("/dev/scripted: write failed")
        self.seq += 1
        self.sent.append(message)
        if isinstance(message, DeltaCommand):
            self.applied = self.seq
        return self.seq

    def request(self, message: object, reply_type: type, timeout: Optional[float] = None):
        self.send(message)
        self.now += 0.0005
        if not self.answer:
            self.now += timeout or 0.003
            return None
        return Packet(0x10, 0, DeltaTelemetry((0, 0, 0), (0, 0, 0), (0, 0, 0), (0.0, 0.0, 0.0),
                                              0, self.applied & 0xFFFF, 0))


def hold_when_stale(inp):
    if inp.state is LinkState.STALE:
        return DeltaCommand(DeltaMode.HOLD)
    return DeltaCommand(DeltaMode.TORQUE, (1.0, 1.0, 1.0))


def run(poller, link, n, answer=True):
    """n ticks, one every PERIOD of scripted time."""
    reports = []
    for _ in range(n):
        link.answer = answer
        link.ticks += 1
        link.now = link.ticks * PERIOD
        reports.append(poller.tick(link.now))
    return reports


@pytest.fixture()
def setup():
    link = ScriptedLink()
    poller = DevicePoller(link, DELTA, hold_when_stale, PollerConfig(rate_hz=100.0))
    return link, poller


def test_every_command_is_acknowledged_in_the_next_reply(setup):
    link, poller = setup
    reports = run(poller, link, 50)
    assert all(r.state is LinkState.OK for r in reports)
    assert all(r.acknowledged for r in reports[1:])
    assert poller.acknowledged == 49 and poller.unacknowledged == 0


def test_missed_replies_are_retried_within_the_tick(setup):
    link, poller = setup
    run(poller, link, 1)
    start = link.now
    r = run(poller, link, 1, answer=False)[0]
    # Each scripted attempt takes its whole timeout: the second uses what is left of the 6 ms
    # budget (60 % of the 10 ms tick) and the third is not started.
    assert r.attempts == 2
    assert link.now - (start + PERIOD) <= 0.6 * PERIOD + 1e-3
    assert r.state is LinkState.OK


def test_a_stall_one_tick_short_of_stale_changes_nothing(setup):
    link, poller = setup
    run(poller, link, 5)
    stalled = run(poller, link, 2, answer=False)   # stale_after_ticks = 3
    after = run(poller, link, 3)
    assert [r.state for r in stalled] == [LinkState.OK, LinkState.OK]
    # The controller kept commanding as before (no hold), and the link is OK throughout.
    assert all(r.command.mode == DeltaMode.TORQUE for r in stalled + after)
    assert all(r.state is LinkState.OK for r in after)


def test_stale_after_three_missed_ticks_then_recovers_by_itself(setup):
    link, poller = setup
    run(poller, link, 5)
    stalled = run(poller, link, 5, answer=False)
    assert [r.state for r in stalled] == [LinkState.OK, LinkState.OK] + [LinkState.STALE] * 3
    assert all(r.command.mode == DeltaMode.HOLD for r in stalled[2:])
    back = run(poller, link, 1)[0]
    assert back.state is LinkState.OK and back.command.mode == DeltaMode.TORQUE


def test_stale_past_the_bound_is_lost_brakes_once_then_recovers(setup):
    link, poller = setup
    run(poller, link, 2)
    stalled = run(poller, link, 60, answer=False)   # 0.6 s > lost_after 0.5 s
    lost = [r for r in stalled if r.state is LinkState.LOST]
    assert lost, "never lost"
    brakes = [r for r in lost if r.command is not None]
    assert len(brakes) == 1 and brakes[0].command.mode == DeltaMode.BRAKE
    assert "no telemetry for" in lost[0].error
    back = run(poller, link, 1)[0]
    assert back.state is LinkState.OK


def test_port_failure_is_lost_and_reopened_later(setup):
    link, poller = setup
    run(poller, link, 3)
    link.fail_io = True
    r = run(poller, link, 1)[0]
    assert r.state is LinkState.LOST and "write failed" in r.error
    link.fail_io = False
    link.open_ok = False
    for r in run(poller, link, 30):
        assert r.state is LinkState.LOST
    link.open_ok = True
    reports = run(poller, link, 30)   # reopened within reconnect_interval = 0.25 s
    assert reports[-1].state is LinkState.OK
    assert link.stats.snapshot()["reconnects"] == 1


def test_an_outage_says_its_own_cause_never_an_earlier_one(setup):
    """The diagnostics show last_error while the link is not OK.  An I/O error, a recovery,
    then a silent device: the stale link was reported with the old "write failed"."""
    link, poller = setup
    run(poller, link, 3)
    link.fail_io = True
    assert "write failed" in run(poller, link, 1)[0].error
    link.fail_io = False
    assert run(poller, link, 30)[-1].state is LinkState.OK
    reports = run(poller, link, 3, answer=False)
    assert reports[-1].state is LinkState.STALE
    assert reports[-1].error == poller.last_error == "no telemetry for 3 ticks"
    # an error said in this outage stays its own (a reply that could not be converted, say)
    poller.last_error = "reply not convertible (counted as lost): x"
    assert run(poller, link, 2, answer=False)[-1].error.startswith("reply not convertible")


def test_bad_poller_config_is_refused():
    with pytest.raises(OmnidError, match=r"^PollerConfig.max_attempts: expected an integer >= 1, "
                                         r"got 0$"):
        PollerConfig(max_attempts=0)
    with pytest.raises(OmnidError, match="^PollerConfig.rate_hz: expected a positive number"):
        PollerConfig(rate_hz=0)
    with pytest.raises(OmnidError, match="^PollerConfig.lost_after: expected a positive number"):
        PollerConfig(lost_after=-1)
    with pytest.raises(OmnidError, match=r"^PollerConfig.reconnect_max: expected a number >= "
                                         r"reconnect_interval \(0.25\), got 0.1$"):
        PollerConfig(reconnect_max=0.1)
    with pytest.raises(OmnidError, match="max_attempts: expected an integer >= 1, got 2.5"):
        PollerConfig(max_attempts=2.5)


class OutOfRangeLink(ScriptedLink):
    """Replies CRC-valid telemetry whose first proximal reading is 2^23 (beyond the 23-bit
    encoder) while ``bad`` is set: issue 17's 19 of 118 hostile frames."""

    bad = False

    def request(self, message, reply_type, timeout=None):
        packet = super().request(message, reply_type, timeout)
        if packet is None or not self.bad:
            return packet
        t = packet.message
        return Packet(0x10, 0, dataclasses.replace(t, proximal_ticks=(1 << 23, 0, 0)))


def test_a_reply_that_cannot_be_converted_is_a_lost_reply_never_an_exception():
    link = OutOfRangeLink()
    told = []

    def command(inp):
        told.append(inp)
        if inp.telemetry is not None:
            inp.telemetry.to_state()  # the owner's conversion: raises on the bad reading
        return hold_when_stale(inp)

    poller = DevicePoller(link, DELTA, command, PollerConfig(rate_hz=100.0),
                          check=lambda t: t.to_state())
    run(poller, link, 5)
    link.bad = True
    bad = run(poller, link, 5)
    assert [r.fresh for r in bad] == [False] * 5
    assert [r.state for r in bad] == [LinkState.OK, LinkState.OK] + [LinkState.STALE] * 3
    assert all(r.command.mode == DeltaMode.HOLD for r in bad[2:])  # the stale tier's hold
    assert link.stats.unconvertible == sum(r.attempts for r in bad) >= 5
    assert "reply not convertible (counted as lost): encoder ticks" in poller.last_error
    assert link.stats.snapshot()["unconvertible"] == link.stats.unconvertible
    # the command function only ever saw the last good telemetry, and never raised
    assert all(inp.telemetry is None or inp.telemetry.proximal_ticks[0] == 0 for inp in told)
    link.bad = False
    back = run(poller, link, 1)[0]
    assert back.fresh and back.state is LinkState.OK and back.command.mode == DeltaMode.TORQUE


def test_a_command_this_host_never_sent_is_a_lost_link_that_brakes_every_tick():
    """Issue 17: root bypasses the port's locks, so another process can write commands; the
    firmware's applied_sequence then reports one this host never sent.  The link is LOST at once
    naming it, the brake goes out every tick for foreign_brake s (here while the other writer
    goes on, and 1 s after), and the replies count as missing meanwhile."""
    link = ScriptedLink()
    poller = DevicePoller(link, DELTA, hold_when_stale, PollerConfig(rate_hz=100.0))
    run(poller, link, 5)
    assert poller.foreign == 0
    real_request = link.request
    writing = {"on": True}

    def request(message, reply_type, timeout=None):
        packet = real_request(message, reply_type, timeout)
        if writing["on"]:
            link.applied = 40000  # the other process's command, applied last
            packet = Packet(0x10, 0, dataclasses.replace(packet.message, applied_sequence=40000))
        return packet

    link.request = request
    during = run(poller, link, 20)
    assert all(r.state is LinkState.LOST and not r.fresh for r in during)
    assert all(r.command == DeltaCommand(DeltaMode.BRAKE) for r in during)
    assert poller.foreign == 20
    assert "/dev/scripted: the firmware applied command 40000, which this host never sent" \
        in poller.last_error
    writing["on"] = False
    after = run(poller, link, 100)  # 1 s more of braking after the last foreign reply
    assert all(r.command == DeltaCommand(DeltaMode.BRAKE) for r in after[:99])
    assert all(r.state is LinkState.LOST for r in after[:99])
    back = run(poller, link, 2)
    assert back[-1].state is LinkState.OK and back[-1].fresh
    assert back[-1].command.mode == DeltaMode.TORQUE  # (the controller's own choice again)


def test_after_a_reconnect_what_the_firmware_applied_before_is_not_foreign(setup):
    link, poller = setup
    poller.connect()
    link.applied = 12345  # a previous session's command
    r = run(poller, link, 3)
    assert all(x.state is LinkState.OK for x in r) and poller.foreign == 0


class EncodingLink(ScriptedLink):
    """Encodes every message as the serial link does before it is sent: a message the
    protocol cannot carry raises there."""

    def send(self, message: object) -> int:
        from omnid.link.codec import CobsCrcCodec
        CobsCrcCodec().encode(0x10, self.seq & 0xFFFF, message)
        return super().send(message)


@pytest.mark.parametrize("bad", [(math.nan, 0.0, 0.0), (0.0, math.inf, 0.0), (0.0, 0.0, 1e39)])
def test_a_command_the_protocol_cannot_carry_brakes_that_tick_and_the_link_stays_up(bad):
    """A controller's NaN torque (or one past float32) raised out of the tick, and no brake
    went out until the firmware's watchdog fired 50 ms later; it is now the brake, this tick."""
    link = EncodingLink()
    wanted = [False]

    def command(inp):
        return DeltaCommand(DeltaMode.TORQUE, bad if wanted[0] else (1.0, 1.0, 1.0))

    poller = DevicePoller(link, DELTA, command, PollerConfig(rate_hz=100.0))
    run(poller, link, 3)
    wanted[0] = True
    reports = run(poller, link, 3)
    assert all(r.state is LinkState.OK and r.fresh for r in reports)
    assert all(r.command == DELTA.brake_command and r.command_sequence is not None
               for r in reports)
    assert "command cannot be sent: " in poller.last_error
    commands = [m for m in link.sent if isinstance(m, DeltaCommand)]
    assert commands[-3:] == [DELTA.brake_command] * 3
    assert all(math.isfinite(t) for c in commands for t in c.torques)
    wanted[0] = False
    back = run(poller, link, 1)[0]
    assert back.command.mode == DeltaMode.TORQUE and back.acknowledged


def test_a_message_that_cannot_be_encoded_spends_no_sequence_number():
    from omnid.link.messages import MessageError
    from omnid.link.serial_link import SerialLink
    link = SerialLink(LinkConfig(port="/dev/scripted", address=0x10, kind=DeviceKind.DELTA))
    written = []
    link._port = object()  # (open, as far as send is concerned)
    link._write = written.append  # type: ignore[method-assign]
    first = link.send(DeltaCommand(DeltaMode.HOLD))
    with pytest.raises(MessageError):
        link.send(DeltaCommand(DeltaMode.TORQUE, (math.nan, 0.0, 0.0)))
    assert link.send(DeltaCommand(DeltaMode.HOLD)) == (first + 1) & 0xFFFF
    assert len(written) == 2
