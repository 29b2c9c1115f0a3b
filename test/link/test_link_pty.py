"""The host link against the firmware emulators over real pseudo-terminals, byte by byte.

The host opens the emulator's stable link path with pyserial exactly as it would open
/dev/ttyUSB0.  Waits are on conditions with deadlines; nothing here asserts wall-clock speed.
"""
import os

import pytest
from support import host_link, poll_link, torque_then_hold, wait_until

from omnid.link.messages import (
    BaseCommand,
    CommandFlags,
    DeltaCommand,
    DeltaMode,
    DeltaStatus,
    DeviceKind,
)
from omnid.link.poller import (
    BASE,
    DELTA,
    DevicePoller,
    LinkRunner,
    LinkState,
    ReportLog,
)
from omnid.link.serial_link import HandshakeError, LinkConfig, LinkError, SerialLink
from omnid.sim.firmware.faults import FaultInjector
from omnid.sim.firmware.runner import BaseEmulator, DeltaEmulator


def delta_link(path, **kw):
    return host_link(path, "delta", **kw)


@pytest.fixture()
def link_dir(tmp_path):
    return str(tmp_path / "omnid1")


def run_delta(path, command_fn=torque_then_hold, config=None):
    return poll_link(delta_link(path), DELTA, command_fn, config)


def test_100_hz_for_10_s_loses_nothing_and_acknowledges_every_command(link_dir):
    path = os.path.join(link_dir, "delta")
    with DeltaEmulator(path, serial_number=101) as emu:
        poller, runner, log = run_delta(path)
        with runner:
            wait_until(lambda: len(log.items()) >= 1000, 40.0, "1000 ticks")
        reports = log.items()[:1000]
        stats = poller.link.stats.snapshot()
        with emu.lock:
            device_rx_errors = emu.device.rx_errors()
    not_ok = [(r.tick, r.state.value, r.error) for r in reports if r.state is not LinkState.OK]
    assert not not_ok, "ticks not OK (tick, state, error): %s" % not_ok[:5]
    # Zero frames lost or damaged in either direction: the sequence numbers have no gaps.
    assert all(v == 0 for v in stats["errors"].values()), stats["errors"]
    assert all(v == 0 for v in device_rx_errors.values()), device_rx_errors
    # Every telemetry acknowledges the command sent just before it.
    fresh = [r for r in reports[1:] if r.fresh]
    unacked = [(r.tick, r.attempts, r.telemetry.applied_sequence, reports[i - 1].command_sequence,
                reports[i - 1].state.value, reports[i - 1].error)
               for i, r in enumerate(reports) if i and r.fresh and not r.acknowledged]
    assert not unacked, ("commands not acknowledged (tick, attempts, applied, sent, state before, "
                         "error before): %s" % unacked)
    assert poller.unacknowledged == 0
    # A reply later than the tick's budget (the OS busy elsewhere) is a late tick, not a lost
    # frame: the tiers absorb it and the link never goes stale.  On a quiet machine there are none;
    # how many a busy one makes is the machine's (23 in a fresh-clone CI's Python 3.8 run, its
    # other checks all clean), so the bound only catches a link that loses replies wholesale.
    late = len(reports) - 1 - len(fresh)
    assert late <= 50, "%d of 1000 ticks without telemetry" % late
    assert all(r.state is LinkState.OK for r in reports)
    commands = [e for e in emu.events() if e.name == "command"]
    assert len(commands) >= 1000
    # The firmware saw the torques: TORQUE_ACTIVE, brakes released, no watchdog.
    last = [r for r in reports if r.fresh][-1].telemetry
    assert last.status & DeltaStatus.TORQUE_ACTIVE and not last.status & DeltaStatus.WATCHDOG
    assert stats["roundtrip_p50_s"] is not None


def test_watchdog_brakes_at_its_tick_after_the_last_valid_command(link_dir):
    path = os.path.join(link_dir, "delta")
    with DeltaEmulator(path, watchdog_ticks=40) as emu:
        poller, runner, log = run_delta(path)
        with runner:
            wait_until(lambda: len(log.items()) >= 20, 10.0, "20 ticks")
        # The host has stopped: no more commands.  The firmware brakes on its own.
        wait_until(lambda: any(e.name == "brake" for e in emu.events()), 5.0, "the watchdog brake")
        events = emu.events()
    last_command = [e for e in events if e.name == "command"][-1]
    brake = [e for e in events if e.name == "brake"][-1]
    assert brake.detail == "watchdog"
    assert brake.tick == last_command.tick + 40
    with emu.lock:
        assert emu.device.status() & DeltaStatus.WATCHDOG
        assert emu.device.status() & DeltaStatus.BRAKES_ENGAGED


def test_stall_one_tick_short_of_stale_changes_nothing(link_dir):
    path = os.path.join(link_dir, "delta")
    faults = FaultInjector()
    with DeltaEmulator(path, faults=faults):
        poller, runner, log = run_delta(path)
        with runner:
            wait_until(lambda: len(log.items()) >= 10, 10.0, "10 ticks")
            # 15 ms: misses at most two 10 ms ticks, one fewer than stale_after_ticks = 3.
            faults.stall(0.015)
            n = len(log.items())
            wait_until(lambda: len(log.items()) >= n + 20, 10.0, "20 more ticks")
        reports = log.items()
    assert all(r.state is LinkState.OK for r in reports)
    assert any(not r.fresh for r in reports), "the stall missed no tick at all"
    assert all(r.command.mode == DeltaMode.TORQUE for r in reports)


def test_stall_past_the_threshold_is_stale_and_recovers_by_itself(link_dir):
    path = os.path.join(link_dir, "delta")
    faults = FaultInjector()
    with DeltaEmulator(path, faults=faults, watchdog_ticks=400):
        poller, runner, log = run_delta(path)
        with runner:
            wait_until(lambda: len(log.items()) >= 10, 10.0, "10 ticks")
            faults.stall(0.08)
            wait_until(lambda: any(r.state is LinkState.STALE for r in log.items()), 10.0, "stale")
            wait_until(lambda: log.items()[-1].state is LinkState.OK and log.items()[-1].fresh,
                       10.0, "recovery")
        reports = log.items()
    stale = [r for r in reports if r.state is LinkState.STALE]
    assert stale and all(r.command.mode == DeltaMode.HOLD for r in stale)
    assert not any(r.state is LinkState.LOST for r in reports)


def test_closed_port_is_reported_and_the_link_resumes(link_dir):
    path = os.path.join(link_dir, "delta")
    faults = FaultInjector()
    with DeltaEmulator(path, faults=faults, watchdog_ticks=4000) as emu:
        poller, runner, log = run_delta(path)
        with runner:
            wait_until(lambda: len(log.items()) >= 10, 10.0, "10 ticks")
            faults.close_port(reopen_after_s=0.3)
            wait_until(lambda: any(r.state is LinkState.LOST for r in log.items()), 10.0, "lost")
            wait_until(lambda: log.items()[-1].state is LinkState.OK and log.items()[-1].fresh,
                       10.0, "the reopened port")
        reports = log.items()
        stats = poller.link.stats.snapshot()
    lost = [r for r in reports if r.state is LinkState.LOST]
    assert path in lost[0].error
    assert stats["disconnects"] >= 1 and stats["reconnects"] == 1
    assert any(e.name == "port_reopened" for e in emu.events())


def test_garbage_burst_costs_only_the_frames_it_hits(link_dir):
    path = os.path.join(link_dir, "delta")
    faults = FaultInjector()
    with DeltaEmulator(path, faults=faults):
        poller, runner, log = run_delta(path)
        with runner:
            wait_until(lambda: len(log.items()) >= 10, 10.0, "10 ticks")
            before = poller.link.stats.snapshot()
            for _ in range(5):
                faults.garble(40)
                n = len(log.items())
                wait_until(lambda: len(log.items()) >= n + 3, 10.0, "3 ticks")
            n = len(log.items())
            wait_until(lambda: len(log.items()) >= n + 10, 10.0, "10 more ticks")
        reports = log.items()
        after = poller.link.stats.snapshot()
    dropped = sum(after["errors"].values()) - sum(before["errors"].values())
    assert dropped >= 1, "the garbage was not seen"
    # Retries within the tick absorb a garbled reply: no tick went without telemetry.
    assert all(r.state is LinkState.OK for r in reports)
    assert all(r.fresh for r in reports[-10:])


def test_wrong_device_on_the_port_is_refused_naming_it(link_dir):
    path = os.path.join(link_dir, "delta")
    with BaseEmulator(path, serial_number=7):
        poller = DevicePoller(delta_link(path), DELTA, torque_then_hold)
        with pytest.raises(HandshakeError, match=r"%s: expected a delta controller at address "
                           r"0x10, found base controller, protocol 1, firmware 1\.0, serial 7 at "
                           r"address 0x20" % path):
            poller.connect()


def test_incompatible_protocol_version_is_refused_naming_the_port(link_dir):
    path = os.path.join(link_dir, "delta")
    with DeltaEmulator(path, protocol_version=2):
        link = delta_link(path)
        link.open()
        with pytest.raises(HandshakeError, match=r"%s: the delta controller.*speaks protocol "
                           r"version 2, this host speaks 1" % path):
            link.handshake()
        link.close()
    with DeltaEmulator(path, frame_version=3):
        link = delta_link(path, handshake_timeout=0.05)
        link.open()
        with pytest.raises(HandshakeError, match=r"%s: the device speaks protocol version 3, "
                           r"this host speaks 1" % path):
            link.handshake()
        link.close()


def test_missing_port_is_a_clear_error(link_dir):
    link = delta_link(os.path.join(link_dir, "nothing-here"))
    with pytest.raises(LinkError, match="nothing-here: cannot open"):
        link.open()


def test_base_twist_round_trip(link_dir):
    path = os.path.join(link_dir, "base")
    with BaseEmulator(path):
        log = ReportLog()
        link = SerialLink(LinkConfig(port=path, address=0x20, kind=DeviceKind.BASE))
        poller = DevicePoller(link, BASE, lambda inp: BaseCommand.twist(0.2, 0.0, 0.0,
                                                                       CommandFlags.RELEASE_BRAKES))
        poller.connect()
        with LinkRunner(poller, on_report=log):
            # The wheels' first-order response (0.05 s) settles within a few tenths of a second.
            wait_until(lambda: len(log.items()) >= 50, 10.0, "50 ticks")
        last = [r for r in log.items() if r.fresh][-1].telemetry
    # 0.2 m/s forward on 0.0762 m wheels: every wheel at 2.62 rad/s.
    assert last.wheel_speeds == pytest.approx([0.2 / 0.0762] * 4, rel=0.02)
    assert all(r.acknowledged for r in log.items()[1:] if r.fresh)


def test_port_options_on_a_pty(link_dir):
    path = os.path.join(link_dir, "delta")
    with DeltaEmulator(path):
        # Low latency is asked for and its absence on a pty tolerated.
        link = delta_link(path)
        link.open()
        assert link.is_open and link.low_latency is False
        assert link.handshake().device_kind == DeviceKind.DELTA
        link.close()
        # The kernel's RS-485 mode needs a UART that has it: a pty does not, and says so.
        with pytest.raises(LinkError, match="%s: cannot open: .*RS485" % path):
            delta_link(path, rs485=True).open()


def test_a_write_that_went_through_is_not_a_timeout_however_late_the_thread_runs():
    # pyserial's write raises "Write timeout" after a complete write whenever its thread was
    # descheduled for write_timeout; ours asks the clock only while bytes are left to write.
    import pty
    import tty

    master, slave = pty.openpty()
    tty.setraw(slave)
    late = iter(range(0, 10 ** 6, 1))  # every clock reading a second after the last
    try:
        link = SerialLink(LinkConfig(port=os.ttyname(slave), address=0x10, kind=DeviceKind.DELTA),
                          clock=lambda: float(next(late)))
        link.open()
        seq = link.send(DeltaCommand(DeltaMode.HOLD))
        assert seq == 0 and link.stats.snapshot()["frames_out"] == 1
        assert os.read(master, 256).endswith(b"\x00")  # the whole frame, delimiter included
        # a reader that never drains: the pty fills, then the deadline holds (a clock in s)
        with pytest.raises(LinkError):
            for _ in range(100000):
                link.send(DeltaCommand(DeltaMode.HOLD))
        assert link.stats.snapshot()["disconnects"] == 1
    finally:
        os.close(master)
        os.close(slave)
