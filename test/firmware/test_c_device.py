"""The C device library (firmware/) against the host's Python (omnid.link, omnid.driver).

Two kinds of conformance, with no shared code:

- golden frames both ways: frames built by omnid.link are decoded by the C library
  (firmware/tools/golden.c, ``golden check``), and frames built by the C library
  (``golden write``) are decoded by omnid.link; every message type, edge values, sequence wrap
  and corrupt frames of every drop kind, whose counters must agree;
- a session: the C device emulator (firmware/emulator/omnid_fw_emu.c: the library plus a trivial
  plant) is served on a pty, and the package's own poller (omnid.link.poller) and drivers
  (omnid.driver) run against it with the Python emulator's pty-test assertions
  (test/link/test_link_pty.py): the handshake, a minute at 100 Hz, a watchdog brake and its
  recovery, an e-stop.

On a lab bench the session runs against a real board instead of the emulator: set
OMNID_FW_DELTA_PORT (and/or OMNID_FW_BASE_PORT) to the serial port the board is on, and
OMNID_FW_BAUD (default 1000000); the board must run the library with the default watchdog
(40 ticks of 800 Hz). Checks that need the emulator's own record (its event log, its receive
counters, the e-stop by signal) are then skipped; OMNID_FW_ESTOP=manual runs the e-stop tests
with a person pressing and releasing the button when the test says so (run pytest with -s).
"""
import math
import os
import signal
import struct
import subprocess
import time
from typing import Dict, List, Optional, Tuple

import pytest
from support import host_link, poll_link, torque_then_hold, wait_until

from omnid.config import load_robot_config
from omnid.control.arm_controller import Mode
from omnid.control.recenter import Recenterer
from omnid.driver.arm import ArmDriver, robot_arm_controller
from omnid.driver.base import BaseDriver
from omnid.link.frames import (
    HEADER,
    FrameDecoder,
    cobs_decode,
    cobs_encode,
    crc16,
    encode_frame,
)
from omnid.link.messages import (
    CATALOGUE,
    PAYLOAD_SIZES,
    BaseCommand,
    BaseCommandKind,
    BasePoll,
    BaseStatus,
    BaseTelemetry,
    CommandFlags,
    DeltaCalibration,
    DeltaCommand,
    DeltaMode,
    DeltaPoll,
    DeltaStatus,
    DeltaTelemetry,
    DeviceKind,
    Identify,
    Identity,
    MsgType,
)
from omnid.link.poller import (
    BASE,
    DELTA,
    LinkState,
)
from omnid.link.serial_link import SerialLink

pytestmark = pytest.mark.firmware

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FIRMWARE = os.path.join(ROOT, "firmware")
HOST_BUILD = os.path.join(FIRMWARE, "build", "host")
GOLDEN = os.path.join(HOST_BUILD, "golden")
EMULATOR = os.path.join(HOST_BUILD, "omnid_fw_emu")
BENCH_PORTS = {"delta": os.environ.get("OMNID_FW_DELTA_PORT", ""),
               "base": os.environ.get("OMNID_FW_BASE_PORT", "")}
BAUD = int(os.environ.get("OMNID_FW_BAUD", "1000000"))
MANUAL_ESTOP = os.environ.get("OMNID_FW_ESTOP", "") == "manual"
WATCHDOG_TICKS = 40  # the library's default: 50 ms at 800 Hz
LOOP_HZ = 800.0
RELEASE = int(CommandFlags.RELEASE_BRAKES)
K_SPRING = 60.1  # Nm/rad: the emulator's springs, the SEA's rated k (omnid.model.sea)
ONE_COUNT_NM = K_SPRING * 2 * math.pi / 2 ** 23  # ~45 uNm
# Float fields carry their IEEE-754 bits in the golden files.
FLOAT_FIELDS = {"torques", "joint_torques", "values", "wheel_speeds"}
COUNTERS = ("framing", "length", "crc", "version", "unknown_type")


@pytest.fixture(scope="module")
def tools():
    """make -C firmware tools: the golden-frame tool and the emulator, under ASan+UBSan."""
    done = subprocess.run(["make", "-s", "-C", FIRMWARE, "tools"], stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, timeout=300)
    assert done.returncode == 0, done.stdout.decode(errors="replace")[-3000:]
    assert os.access(GOLDEN, os.X_OK) and os.access(EMULATOR, os.X_OK)
    return GOLDEN, EMULATOR


# ---- golden frames ------------------------------------------------------------------------------

def f32(bits: int) -> float:
    return struct.unpack("<f", struct.pack("<I", bits))[0]


def bits(value: float) -> int:
    return struct.unpack("<I", struct.pack("<f", value))[0]


EDGE_BITS = [0x00000000, 0x80000000, 0x3F800000, 0xBF800000, 0x41100000, 0xC1100000,
             0x41100001, 0x7F7FFFFF, 0xFF7FFFFF, 0x00000001, 0x00800000, 0x3DCCCCCD]
EDGE = [f32(b) for b in EDGE_BITS]


def message_fields(msg: object) -> Dict[str, List[int]]:
    """The fields of a message as the golden files carry them (floats as their f32 bits)."""
    out = {}  # type: Dict[str, List[int]]
    for name, value in vars(msg).items():
        values = list(value) if isinstance(value, tuple) else [value]
        out[name] = [bits(v) if name in FLOAT_FIELDS else int(v) for v in values]
    return out


def counts(decoder: FrameDecoder) -> Dict[str, int]:
    c = dict(decoder.errors.as_dict(), frames=decoder.frames)
    return c


class GoldenWriter:
    """Python-side lines: each chunk fed to omnid.link's decoder first, which must agree with
    the line's expectation (what the protocol says), then written for the C to check."""

    def __init__(self) -> None:
        self.decoder = FrameDecoder(PAYLOAD_SIZES)
        self.lines = ["# written by test/firmware/test_c_device.py with omnid.link"]

    def frame(self, wire: bytes) -> None:
        before = counts(self.decoder)
        frames = self.decoder.feed(wire)
        assert len(frames) == 1, wire.hex()
        after = counts(self.decoder)
        assert all(after[k] == before[k] for k in COUNTERS), (wire.hex(), before, after)
        f = frames[0]
        tokens = [wire.hex(), "expect=frame", "addr=%d" % f.address, "type=%d" % f.msg_type,
                  "seq=%d" % f.sequence]
        msg = CATALOGUE[f.msg_type].unpack(f.payload)
        for name, values in message_fields(msg).items():
            tokens.append("%s=%s" % (name, ",".join(str(v) for v in values)))
        self.lines.append(" ".join(tokens))

    def message(self, address: int, seq: int, msg: object) -> None:
        self.frame(encode_frame(address, int(msg.TYPE), seq, msg.pack()))  # type: ignore

    def drop(self, wire: bytes, kind: str) -> None:
        before = counts(self.decoder)
        assert self.decoder.feed(wire) == [], wire.hex()
        after = counts(self.decoder)
        for k in COUNTERS:
            assert after[k] - before[k] == (1 if k == kind else 0), (kind, k, wire.hex())
        self.lines.append("%s expect=%s" % (wire.hex(), "drop:" + kind if kind else "none"))

    def text(self) -> str:
        c = counts(self.decoder)
        self.lines.append("totals frames=%d framing=%d length=%d crc=%d version=%d "
                          "unknown_type=%d sequence_gap=%d" % (
                              c["frames"], c["framing"], c["length"], c["crc"], c["version"],
                              c["unknown_type"], c["sequence_gap"]))
        return "\n".join(self.lines) + "\n"


def reencode(body: bytes) -> bytes:
    return cobs_encode(body) + b"\x00"


def with_crc(header_and_payload: bytes, crc_xor: int = 0) -> bytes:
    return header_and_payload + struct.pack("<H", crc16(header_and_payload) ^ crc_xor)


def python_golden() -> GoldenWriter:
    g = GoldenWriter()
    D, B = 0x10, 0x20
    g.message(0xFF, 0, Identify())
    g.message(0x00, 1, Identify())
    for seq in (0xFFFE, 0xFFFF, 0x0000):  # the wrap: no gap
        g.message(D, seq, DeltaPoll())
    g.message(B, 0x7FFF, BasePoll())
    g.message(B, 0x8000, BasePoll())
    for i, ident in enumerate([Identity(1, 1, 0x0100, 0), Identity(2, 1, 0xFFFF, 0xFFFFFFFF),
                               Identity(0, 0, 0, 0), Identity(0xFF, 0xFF, 0x0203, 0x80000000)]):
        g.message(D if i % 2 == 0 else B, 100 + i, ident)
    n = len(EDGE)
    for i in range(n):
        g.message(D, 200 + i, DeltaCommand(i % 5 if i % 5 != 4 else 0xFF,
                                           (EDGE[i], EDGE[(i + 3) % n], EDGE[(i + 7) % n]),
                                           (0x01, 0xFF, 0x00, 0x00)[i % 4]))
    # non-finite torques: frames the firmware rejects; DeltaCommand refuses to pack them, so
    # the payload is packed by hand (struct) and framed by omnid.link
    for i, special in enumerate((0x7FC00000, 0x7F800000, 0xFF800000)):
        payload = struct.pack("<BB3f", 1, 1, f32(special), 1.0, -1.0)
        g.frame(encode_frame(D, int(MsgType.DELTA_COMMAND), 220 + i, payload))
    top, g12 = 2 ** 23 - 1, 4095
    for i, (p, a, gi) in enumerate([(0, top, 0), (top, 0, g12), (0x400000, 0x12345, 2048),
                                    (1, top - 1, 1)]):
        g.message(D, 300 + i, DeltaTelemetry(
            (p, p, p), (a, a, a), (gi, gi, gi), (EDGE[(3 * i) % n], EDGE[(3 * i + 1) % n],
                                                 EDGE[(3 * i + 2) % n]),
            (0, 0xFFFF, 0x00FF, 3)[i], (0, 0xFFFF, 2, 3)[i], (0, 0xFFFFFFFF, 2000000, 3)[i],
            (0xFFFE, 0xFFFF, 0, 1)[i]))
    for i in range(n):
        g.message(B, 400 + i, BaseCommand((0, 1, 2, 7)[i % 4],
                                          tuple(EDGE[(i + 2 * j) % n] for j in range(4)),
                                          i & 1))
    lim = (0, 2 ** 31 - 1, -2 ** 31, -1)
    for i in range(4):
        g.message(B, 500 + i, BaseTelemetry(tuple(lim[(i + j) % 4] for j in range(4)),
                                            tuple(EDGE[(4 * i + j) % n] for j in range(4)),
                                            (0, 0x5F, 2, 3)[i], (0, 0xFFFF, 2, 3)[i],
                                            (0, 0xFFFFFFFF, 2, 3)[i], 0xFFFF - i))
    # the wrap, a gap of 2, a repeat, steps back (d = 0xFFFE, 0x8001), the longest jump
    # (d = 0x7FFF); d = 0x8000 exactly: test_a_jump_of_exactly_half_the_sequence_space...
    for seq in (0xFFFD, 0xFFFE, 0xFFFF, 0, 1, 4, 4, 2, 0x8003, 0x8004, 3):
        g.message(0x30, seq, DeltaPoll())
    # corrupt frames, one per drop kind, some several ways
    hdr = HEADER.pack(1, D, int(MsgType.DELTA_POLL), 0x1234)
    g.drop(reencode(with_crc(hdr, 0x0001)), "crc")
    body = bytearray(cobs_decode(encode_frame(D, int(MsgType.DELTA_COMMAND), 0x1234,
                                              DeltaCommand(1, (1.0, 2.0, 3.0)).pack())[:-1]))
    body[7] ^= 0x10  # a torque bit flipped after the CRC was computed
    g.drop(reencode(bytes(body)), "crc")
    g.drop(encode_frame(D, int(MsgType.DELTA_POLL), 0x1234, b"", version=2), "version")
    g.drop(encode_frame(B, int(MsgType.BASE_POLL), 0x1234, b"", version=0), "version")
    g.drop(reencode(with_crc(HEADER.pack(2, D, int(MsgType.DELTA_POLL), 0x1234), 0x0100)), "crc")
    g.drop(encode_frame(D, 0x55, 0x1234, b""), "unknown_type")
    g.drop(encode_frame(D, 0x00, 0x1234, b"\x00\x00\x00"), "unknown_type")
    g.drop(encode_frame(D, int(MsgType.DELTA_POLL), 0x1234, b"\x00"), "length")
    g.drop(encode_frame(D, int(MsgType.DELTA_TELEMETRY), 0x1234, bytes(51)), "length")
    g.drop(encode_frame(B, int(MsgType.BASE_COMMAND), 0x1234, bytes(17)), "length")
    g.drop(encode_frame(D, int(MsgType.DELTA_TELEMETRY), 0x1234, bytes(57)), "length")
    g.drop(reencode(bytes([1, D, 0x10, 0, 0, 0])), "length")  # shorter than header + CRC
    g.drop(b"\x01\x00", "length")  # an empty body
    g.drop(b"\x05\x01\x02\x00", "framing")  # the last code byte points past the delimiter
    wire = bytearray(encode_frame(D, int(MsgType.DELTA_POLL), 0x1234, b""))
    wire[0] = len(wire)  # the first code byte one past the end
    g.drop(bytes(wire), "framing")
    g.drop(b"\xff\x01\x00", "framing")
    g.drop(bytes(range(1, 67)) + b"\x00", "length")  # 66 bytes: one over the longest encoding
    g.drop(bytes(0x41 + i % 7 for i in range(200)) + b"\x00", "length")
    g.drop(b"\x41" + b"\x33" * 64 + b"\x00", "crc")  # the longest encoding: a 64-byte body
    g.drop(b"\x00", "")
    g.drop(b"\x00\x00\x00", "")
    g.frame(b"\x00" + encode_frame(B, int(MsgType.BASE_POLL), 0x8001, b""))
    return g


def test_frames_built_by_omnid_link_decode_in_the_c_library(tools, tmp_path):
    golden, _ = tools
    g = python_golden()
    path = tmp_path / "python_frames.txt"
    path.write_text(g.text())
    done = subprocess.run([golden, "check", str(path)], stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, timeout=60)
    out = done.stdout.decode(errors="replace")
    assert done.returncode == 0, out
    assert "totals compared: equal" in out
    c = counts(g.decoder)
    # every message type and every drop kind is in the file
    kinds = {int(line.split("type=")[1].split()[0]) for line in g.lines if "expect=frame" in line}
    assert kinds == set(int(t) for t in MsgType)
    assert all(c[k] >= 1 for k in COUNTERS), c


# docs/protocol.md: 2 <= d < 0x8000 is a jump, d >= 0x8000 a step back (the host counted
# d = 0x8000 as 0x7FFF lost frames until this test found it)
def test_a_jump_of_exactly_half_the_sequence_space_is_a_step_back_on_both_sides(tools, tmp_path):
    golden, _ = tools
    decoder = FrameDecoder(PAYLOAD_SIZES)
    lines = []
    for seq in (0x0003, 0x8003):  # d = 0x8000
        wire = encode_frame(0x30, int(MsgType.DELTA_POLL), seq, b"")
        assert len(decoder.feed(wire)) == 1
        lines.append("%s expect=frame addr=48 type=16 seq=%d" % (wire.hex(), seq))
    lines.append("totals frames=2 framing=0 length=0 crc=0 version=0 unknown_type=0 "
                 "sequence_gap=0")
    path = tmp_path / "half.txt"
    path.write_text("\n".join(lines) + "\n")
    done = subprocess.run([golden, "check", str(path)], stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, timeout=60)
    assert done.returncode == 0, done.stdout.decode(errors="replace")  # the C: a step back
    assert decoder.errors.sequence_gap == 0  # omnid.link: 0x7FFF


def parse_golden(text: str) -> Tuple[List[Tuple[bytes, str, Dict[str, List[int]]]],
                                     Dict[str, int]]:
    lines, totals = [], {}  # type: ignore[var-annotated]
    for line in text.splitlines():
        if not line or line.startswith("#"):
            continue
        tokens = line.split()
        if tokens[0] == "totals":
            totals = {k: int(v) for k, v in (t.split("=") for t in tokens[1:])}
            continue
        fields = {}  # type: Dict[str, List[int]]
        expect = ""
        for t in tokens[1:]:
            k, v = t.split("=", 1)
            if k == "expect":
                expect = v
            else:
                fields[k] = [int(x, 0) for x in v.split(",")]
        lines.append((bytes.fromhex(tokens[0]), expect, fields))
    return lines, totals


def test_frames_built_by_the_c_library_decode_in_omnid_link(tools, tmp_path):
    golden, _ = tools
    path = tmp_path / "c_frames.txt"
    done = subprocess.run([golden, "write", str(path)], stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, timeout=60)
    assert done.returncode == 0, done.stdout.decode(errors="replace")
    lines, totals = parse_golden(path.read_text())
    decoder = FrameDecoder(PAYLOAD_SIZES)
    types, checked = set(), 0
    for wire, expect, fields in lines:
        before = counts(decoder)
        frames = decoder.feed(wire)
        after = counts(decoder)
        if expect == "frame":
            assert len(frames) == 1, wire.hex()
            f = frames[0]
            assert [f.address, f.msg_type, f.sequence] == \
                [fields.pop("addr")[0], fields.pop("type")[0], fields.pop("seq")[0]]
            msg = CATALOGUE[f.msg_type].unpack(f.payload)
            assert message_fields(msg) == fields, wire.hex()
            types.add(f.msg_type)
            checked += sum(len(v) for v in fields.values())
        else:
            kind = expect[len("drop:"):] if expect.startswith("drop:") else ""
            assert frames == [], wire.hex()
            for k in COUNTERS:
                assert after[k] - before[k] == (1 if k == kind else 0), (expect, k, wire.hex())
    assert counts(decoder) == totals
    assert types == set(int(t) for t in MsgType)
    assert checked > 200


# ---- the C device on a pty ----------------------------------------------------------------------

class CDevice:
    """The C emulator (or, on a bench, a real board: then only the port) for one test."""

    def __init__(self, emulator: str, kind: str, link: str, serial: int = 0,
                 watchdog_ticks: int = WATCHDOG_TICKS, proximal: str = "") -> None:
        self.kind = kind
        self.bench = BENCH_PORTS[kind]
        self.proc = None  # type: Optional[subprocess.Popen]
        self.stats = {}  # type: Dict[str, int]
        if self.bench:
            self.path = self.bench
            return
        self.path = link
        self.events_path = link + ".events"
        os.makedirs(os.path.dirname(link), exist_ok=True)
        self.proc = subprocess.Popen([emulator, "--kind", kind, "--pty", link, "--serial",
                                      str(serial), "--watchdog-ticks", str(watchdog_ticks),
                                      "--events", self.events_path]
                                     + (["--proximal", proximal] if proximal else []))
        wait_until(lambda: os.path.islink(link) and self.events("ready"), 10.0,
                   "the C emulator's pty")

    @property
    def emulated(self) -> bool:
        return self.proc is not None

    def events(self, name: Optional[str] = None) -> List[Dict[str, str]]:
        try:
            with open(self.events_path) as f:
                text = f.read()
        except OSError:
            return []
        out = []
        for line in text[:text.rfind("\n") + 1].splitlines():  # whole lines only
            parts = line.split()
            if not parts or (name is not None and parts[0] != name):
                continue
            ev = dict(p.split("=", 1) for p in parts[1:] if "=" in p)
            ev["name"] = parts[0]
            out.append(ev)
        return out

    def estop(self, pressed: bool) -> None:
        if self.proc is not None:
            self.proc.send_signal(signal.SIGUSR1 if pressed else signal.SIGUSR2)
        else:
            print("\n*** %s: %s the e-stop now ***" % (self.path,
                                                       "PRESS" if pressed else "RELEASE"))

    def stop(self) -> Dict[str, int]:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(10.0)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(10.0)
                raise
            assert self.proc.returncode == 0, "the C emulator exited with %d" % self.proc.returncode
            (stats,) = self.events("stats")
            self.stats = {k: int(v) for k, v in stats.items() if k != "name"}
        return self.stats

    def __enter__(self) -> "CDevice":
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


@pytest.fixture()
def device(tools, tmp_path):
    made = []  # type: List[CDevice]

    def start(kind: str, **kw) -> CDevice:
        d = CDevice(tools[1], kind, str(tmp_path / "dev" / kind), **kw)
        made.append(d)
        return d

    yield start
    for d in made:
        d.stop()


def delta_link(path: str) -> SerialLink:
    return host_link(path, "delta", baudrate=BAUD)


def base_link(path: str) -> SerialLink:
    return host_link(path, "base", baudrate=BAUD)


def fresh_status(link: SerialLink, poll, telemetry_type, attempts: int = 5) -> Optional[int]:
    """The status of a fresh reply; a poll that misses its few-ms deadline on a busy machine is
    polled again, as the poller's tiers do (at most ``attempts`` polls)."""
    for _ in range(attempts):
        packet = link.request(poll, telemetry_type)
        if packet is not None:
            return int(packet.message.status)
    return None


MINUTE_TICKS = 6000


def test_a_minute_at_100_hz_against_the_c_delta(device):
    """test_link_pty's 100 Hz test, for a minute: the handshake, every tick OK, no frame lost or
    damaged either way, every command acknowledged, the plant's springs at the set-points."""
    # the proximal readings near the encoders' wrap: the +1 Nm actuator wraps past 2^23, the
    # -1 Nm one below 0 (the arm's pose does not matter to this command function)
    dev = device("delta", serial=101, proximal="0x7FFFF0,0x000010,0x400000")
    poller, runner, log = poll_link(delta_link(dev.path), DELTA, torque_then_hold)
    ident = poller.link.identity
    assert ident is not None and ident.device_kind == DeviceKind.DELTA
    assert ident.protocol_version == 1 and ident.firmware_version == 0x0100
    if dev.emulated:
        assert ident.serial_number == 101
    started = time.monotonic()
    with runner:
        wait_until(lambda: len(log.items()) >= MINUTE_TICKS, 60.0 * 1.5 + 30.0, "6000 ticks")
    wall = time.monotonic() - started
    reports = log.items()[:MINUTE_TICKS]
    stats = poller.link.stats.snapshot()
    device_stats = dev.stop()
    # test_link_pty's 10 s expect every tick OK; a minute on a shared two-core machine may see
    # the host's thread (or the emulator) held off for 3 ticks: STALE then, by the tiers, and
    # back to OK by itself; never LOST, and rare (the bound: 30 of 6000 ticks)
    not_ok = [(r.tick, r.state.value, r.error) for r in reports if r.state is not LinkState.OK]
    assert all(state == "stale" for _, state, _ in not_ok), not_ok[:5]
    assert len(not_ok) <= 30, "ticks not OK (tick, state, error): %s" % not_ok[:5]
    assert reports[-1].state is LinkState.OK
    # no frame lost or damaged in either direction: no drop, no sequence gap
    assert all(v == 0 for v in stats["errors"].values()), stats["errors"]
    if dev.emulated:
        assert {k: device_stats[k] for k in COUNTERS + ("sequence_gap",)} == dict.fromkeys(
            COUNTERS + ("sequence_gap",), 0), device_stats
        assert device_stats["ignored"] == 0
    fresh = [r for r in reports[1:] if r.fresh]
    unacked = [(r.tick, r.attempts, r.telemetry.applied_sequence, reports[i - 1].command_sequence)
               for i, r in enumerate(reports) if i and r.fresh and not r.acknowledged]
    assert not unacked, "commands not acknowledged (tick, attempts, applied, sent): %s" % unacked
    assert poller.unacknowledged == 0
    # a reply later than the tick's budget (the machine busy elsewhere) is a late tick, not a
    # lost frame: the bound scales test_link_pty's 50 of 1000 to the minute
    missed = len(reports) - 1 - len(fresh)
    assert missed <= 300, "%d of %d ticks without telemetry" % (missed, MINUTE_TICKS)
    last = [r for r in reports if r.fresh][-1].telemetry
    assert last.status & DeltaStatus.TORQUE_ACTIVE and not last.status & DeltaStatus.WATCHDOG
    # the springs: the torque loop settled at the set-points, and the host's wrap-safe
    # conversion of the raw ticks (two of the three actuators wrap past 0 / 2^23) agrees
    state = last.to_state(DeltaCalibration())
    assert list(state.spring_torques) == pytest.approx([1.0, -1.0, 0.5], abs=2 * ONE_COUNT_NM)
    assert list(last.joint_torques) == pytest.approx([1.0, -1.0, 0.5], abs=2 * ONE_COUNT_NM)
    if dev.emulated:
        commands = dev.events("command")
        assert len(commands) >= MINUTE_TICKS and all(c["applied"] == "1" for c in commands)
        assert device_stats["polls"] >= MINUTE_TICKS
        # A watchdog trip while the host commanded can only be the watchdog doing its job: 40
        # loop ticks without a command, which a machine too busy to run the host's thread or
        # the emulator's process for 50 ms makes (the emulator logs its own late wake-ups); each
        # one is exact, recovered at once (RELEASE_BRAKES on every command), and rare.
        cmd_ticks = [int(c["tick"]) for c in commands]
        trips = [int(b["tick"]) for b in dev.events("brake")]
        for b in trips:
            before = [t for t in cmd_ticks if t <= b]
            assert before and b == before[-1] + WATCHDOG_TICKS, (b, before[-3:])
        during = [b for b in trips if b < cmd_ticks[-1]]
        assert len(during) <= 3, during
        late = dev.events("late")
        starts = [r.started for r in reports]
        host_gap = max(b - a for a, b in zip(starts, starts[1:]))
        if during:  # then the host's own record shows a gap of commands as long
            assert host_gap >= 0.9 * WATCHDOG_TICKS / LOOP_HZ - 0.015, host_gap
        print("\nthe host's longest gap between ticks: %.1f ms (runner overruns %d)"
              % (1e3 * host_gap, runner.overruns))
        print("\nwatchdog trips during the minute: %d (at loop ticks %s); the emulator woke late "
              "(>= 10 ms) %d times, at most %s ticks" % (
                  len(during), during, len(late), max([int(e["behind"]) for e in late] or [0])))
    print("\nC delta, %d ticks in %.1f s: %d fresh, %d without telemetry, %d stale, host errors "
          "%s, device %s, round trip p50 %s s" % (len(reports), wall, len(fresh) + 1, missed,
                                                  len(not_ok), stats["errors"],
                                   device_stats, stats["roundtrip_p50_s"]))


def test_the_c_delta_brakes_on_its_watchdog_latches_and_recovers_on_release(device):
    dev = device("delta")
    poller, runner, log = poll_link(delta_link(dev.path), DELTA, torque_then_hold)
    with runner:
        wait_until(lambda: len(log.items()) >= 20, 10.0, "20 ticks")
    # the host has stopped: no more commands (LinkRunner.stop closed the port after its last)
    stopped_at = time.monotonic()
    link = delta_link(dev.path)
    link.open()
    try:
        link.handshake()
        status = wait_until(lambda: (fresh_status(link, DeltaPoll(), DeltaTelemetry) or 0)
                            & DeltaStatus.WATCHDOG and 1, 5.0, "WATCHDOG")
        seen = time.monotonic() - stopped_at
        assert status
        # latched: polls do not feed or clear it; the brakes are on
        for _ in range(20):
            s = fresh_status(link, DeltaPoll(), DeltaTelemetry)
            assert s is not None and s & DeltaStatus.WATCHDOG and s & DeltaStatus.BRAKES_ENGAGED
            assert not s & DeltaStatus.TORQUE_ACTIVE
        # a command without RELEASE_BRAKES is applied as brake and does not clear it
        link.send(DeltaCommand(DeltaMode.TORQUE, (1.0, 1.0, 1.0)))
        s = fresh_status(link, DeltaPoll(), DeltaTelemetry)
        assert s is not None and s & DeltaStatus.WATCHDOG and s & DeltaStatus.BRAKES_ENGAGED
        # RELEASE_BRAKES clears it
        link.send(DeltaCommand(DeltaMode.TORQUE, (1.0, 1.0, 1.0), RELEASE))
        s = fresh_status(link, DeltaPoll(), DeltaTelemetry)
        assert s is not None and not s & DeltaStatus.WATCHDOG and s & DeltaStatus.TORQUE_ACTIVE
    finally:
        link.close()
    # the brake came within the watchdog's period of the last command (on the firmware's clock,
    # exactly at its 40th loop tick; on the host's, at most the time to see it)
    assert seen < 5.0
    if dev.emulated:
        events = dev.events()
        last_command = [e for e in events if e["name"] == "command"
                        and int(e["tick"]) <= int(dev.events("brake")[0]["tick"])][-1]
        (brake,) = dev.events("brake")
        assert brake["reason"] == "watchdog"
        assert int(brake["tick"]) == int(last_command["tick"]) + WATCHDOG_TICKS
        assert len(dev.events("watchdog_clear")) == 1
        assert dev.stop()["watchdog_trips"] == 1


def test_the_c_delta_reports_the_e_stop_and_the_arm_driver_brakes(device):
    """The e-stop (the emulator: SIGUSR1, the drives' power cut, seen as ENCODER_FAULT): the
    firmware brakes; the package's ArmDriver sees the firmware's brake and commands brake; after
    the release the brakes stay on until the driver is asked for a mode again."""
    if BENCH_PORTS["delta"] and not MANUAL_ESTOP:
        pytest.skip("on a bench the e-stop test needs OMNID_FW_ESTOP=manual")
    cfg = load_robot_config()
    ctrl = robot_arm_controller(cfg)
    drv = ArmDriver(cfg, ctrl)
    dev = device("delta")  # the plant's proximal links at the arm's home
    poller, runner, log = poll_link(delta_link(dev.path), DELTA, drv.command, check=drv.check)
    released = DeltaStatus.TORQUE_ACTIVE | DeltaStatus.HOLDING
    timeout = 60.0 if dev.bench else 5.0

    def status():
        r = [x for x in log.items() if x.fresh]
        return int(r[-1].telemetry.status) if r else 0

    def ticks(n):
        k = len(log.items())
        wait_until(lambda: len(log.items()) >= k + n, 10.0, "%d more ticks" % n)
        return log.items()[k:]

    with runner:
        ticks(10)
        assert status() == DeltaStatus.BRAKES_ENGAGED  # power-up
        gc = drv.request(Mode.GRAVITY_COMP)  # the way out of the brake (RELEASE_BRAKES)
        assert gc.wait(5.0)[0], gc.wait(0.0)
        wait_until(lambda: status() & released and ctrl.mode is Mode.GRAVITY_COMP, 5.0,
                   "gravity compensation")
        ticks(20)
        assert status() & released and not status() & DeltaStatus.BRAKES_ENGAGED
        dev.estop(True)
        wait_until(lambda: status() & DeltaStatus.ENCODER_FAULT, timeout, "ENCODER_FAULT")
        assert status() & DeltaStatus.BRAKES_ENGAGED and not status() & released
        wait_until(lambda: ctrl.mode is Mode.BRAKE, 5.0, "the controller's brake")
        assert "firmware braked" in ctrl.reason
        after = ticks(10)
        assert all(r.command is None or r.command.mode == int(DeltaMode.BRAKE) for r in after)
        dev.estop(False)
        wait_until(lambda: not status() & DeltaStatus.ENCODER_FAULT, timeout, "the release")
        ticks(10)
        assert status() == DeltaStatus.BRAKES_ENGAGED and ctrl.mode is Mode.BRAKE
        again = drv.request(Mode.GRAVITY_COMP)
        assert again.wait(5.0)[0], again.wait(0.0)
        wait_until(lambda: status() & released, 5.0, "the brakes released again")
    if dev.emulated:
        assert [e["pressed"] for e in dev.events("estop")] == ["1", "0"]
        assert [e["reason"] for e in dev.events("brake")] == ["fault"]
        stats = dev.stop()
        assert all(stats[k] == 0 for k in COUNTERS + ("sequence_gap",)), stats


def test_the_c_base_follows_the_base_driver_trips_recovers_and_stops_on_the_e_stop(device):
    """The package's BaseDriver (cmd_vel source) against the C base: the wheels follow the
    twist; a host that stops commanding trips the watchdog (STOPPED, latched); the driver's next
    twist carries RELEASE_BRAKES, counts the trip and the wheels resume; the e-stop (MOTOR_FAULT)
    stops the wheels, which resume after the release with the driver's next command."""
    cfg = load_robot_config()
    drv = BaseDriver(cfg.base, Recenterer(cfg.recenter), source="cmd_vel")
    dev = device("base")
    v = 0.2

    def keep_cmd_vel(report):
        drv.set_cmd_vel(time.monotonic(), v, 0.0, 0.0)

    def last_fresh(log):
        r = [x for x in log.items() if x.fresh]
        return r[-1].telemetry if r else None

    expected = v / cfg.base.wheel_radius
    poller, runner, log = poll_link(base_link(dev.path), BASE, drv.command, check=drv.check,
                              on_report=keep_cmd_vel)
    assert poller.link.identity.device_kind == DeviceKind.BASE
    with runner:
        wait_until(lambda: len(log.items()) >= 60, 10.0, "60 ticks")
    t = last_fresh(log)
    assert list(t.wheel_speeds) == pytest.approx([expected] * 4, rel=0.02)
    assert all(r.acknowledged for r in log.items()[2:] if r.fresh)
    # the host stopped commanding: the watchdog stops the wheels and latches
    link = base_link(dev.path)
    link.open()
    try:
        link.handshake()
        wait_until(lambda: (fresh_status(link, BasePoll(), BaseTelemetry) or 0)
                   & BaseStatus.WATCHDOG, 5.0, "WATCHDOG")
        s = fresh_status(link, BasePoll(), BaseTelemetry)
        assert s is not None and s & BaseStatus.STOPPED and s & BaseStatus.WATCHDOG
    finally:
        link.close()
    # the driver resumes: RELEASE_BRAKES on its next twist, the trip counted once
    poller, runner, log = poll_link(base_link(dev.path), BASE, drv.command, check=drv.check,
                              on_report=keep_cmd_vel)
    with runner:
        wait_until(lambda: len(log.items()) >= 60, 10.0, "60 ticks")
        t = last_fresh(log)
        assert not t.status & (BaseStatus.WATCHDOG | BaseStatus.STOPPED)
        assert list(t.wheel_speeds) == pytest.approx([expected] * 4, rel=0.02)
        assert drv.watchdog_trips == 1
        released = [r for r in log.items() if r.command is not None
                    and r.command.flags & RELEASE]
        assert released and released[0].command.kind == int(BaseCommandKind.TWIST)
        if dev.emulated or MANUAL_ESTOP:
            timeout = 60.0 if dev.bench else 5.0
            dev.estop(True)
            wait_until(lambda: last_fresh(log).status & BaseStatus.MOTOR_FAULT, timeout,
                       "MOTOR_FAULT")
            assert last_fresh(log).status & BaseStatus.STOPPED
            wait_until(lambda: max(abs(w) for w in last_fresh(log).wheel_speeds) < 0.01, 5.0,
                       "the wheels at rest")
            dev.estop(False)
            wait_until(lambda: not last_fresh(log).status & (BaseStatus.MOTOR_FAULT |
                                                            BaseStatus.STOPPED), timeout,
                       "the release")
            wait_until(lambda: last_fresh(log).wheel_speeds[0] == pytest.approx(
                expected, rel=0.02), 5.0, "the wheels back at speed")
    if dev.emulated:
        stats = dev.stop()
        assert stats["watchdog_trips"] == 1
        assert all(stats[k] == 0 for k in COUNTERS + ("sequence_gap",)), stats
        assert [e["reason"] for e in dev.events("brake")] == ["watchdog", "fault"]
