"""Benchmarks of the link codec, and a comparison with ROBOTIS's Dynamixel Protocol 2.0 packet code.

Every figure works on the longest frame of the protocol, Delta telemetry: a 50-byte payload, a
59-byte body, 61 bytes on the wire.

- ``frame_encode_us``: frames.encode_frame of the pre-packed payload (header, CRC, COBS).
- ``frame_decode_us``: FrameDecoder.feed of that frame (COBS decode, CRC check, header, sequence).
- ``message_decode_us``: CobsCrcCodec's decoder.feed, up to the DeltaTelemetry object.
- ``codec_vs_dynamixel_ratio`` / ``codec_vs_dynamixel_encode_ratio``: the same 50 payload bytes
  through dynamixel_sdk's Protocol2PacketHandler (installed separately: ``pip install
  dynamixel-sdk``; skipped without it).  Decode: ``rxPacket`` parsing a status packet (header
  search, length, CRC-16/IBM-by-table, byte unstuffing) from an in-memory port, against our
  frame_decode (the same layer: header fields and raw payload out, no field unpacking).  Encode:
  ``txPacket`` of a prebuilt instruction packet (byte stuffing, header, CRC, a write to the
  in-memory port), against our frame_encode.  The ratio is their p50 / our p50: above 1 means ours
  is faster.  The SDK's packet list is built once and reused (txPacket rewrites it in place and
  needs no stuffing for this payload), which spares it a cost ours pays, so the encode ratio errs
  in the SDK's favour.
"""
from typing import Dict, List

from omnid.bench.runner import (
    BenchmarkUnavailable,
    Results,
    Timing,
    distribution,
    register,
    time_per_op,
    timed,
)
from omnid.link import frames
from omnid.link.codec import CobsCrcCodec
from omnid.link.messages import DELTA_ADDRESS, PAYLOAD_SIZES, DeltaStatus, DeltaTelemetry, MsgType

TELEMETRY = DeltaTelemetry(
    proximal_ticks=(3123456, 4194304, 7000001), actuator_ticks=(3123501, 4194250, 7000042),
    gimbal_ticks=(1024, 2048, 3071), joint_torques=(2.03125, -1.5, 0.375),
    status=int(DeltaStatus.TORQUE_ACTIVE), applied_sequence=4321, firmware_time_us=123456789)
"""A representative telemetry reply (mid-range ticks, a few Nm, torque mode)."""


def telemetry_payload() -> bytes:
    return TELEMETRY.pack()


def telemetry_wire(sequence: int = 7) -> bytes:
    return frames.encode_frame(DELTA_ADDRESS, MsgType.DELTA_TELEMETRY, sequence,
                               telemetry_payload())


@register({"frame_encode_us": "us"})
def frame_encode(timing: Timing) -> Results:
    payload = telemetry_payload()
    op = timed(frames.encode_frame, DELTA_ADDRESS, int(MsgType.DELTA_TELEMETRY), 7, payload)
    if len(op()) != 61:
        raise RuntimeError("frame_encode: expected a 61-byte Delta telemetry frame")
    return {"frame_encode_us": distribution(time_per_op(op, timing), "us")}


@register({"frame_decode_us": "us"})
def frame_decode(timing: Timing) -> Results:
    wire = telemetry_wire()
    decoder = frames.FrameDecoder(PAYLOAD_SIZES)
    op = timed(decoder.feed, wire)
    (frame,) = op()
    if frame.payload != telemetry_payload():
        raise RuntimeError("frame_decode: the frame did not survive")
    samples = time_per_op(op, timing)
    if decoder.errors.total_dropped() or decoder.frames != timing.batches * timing.ops_per_batch \
            + timing.ops_per_batch + 1:
        raise RuntimeError("frame_decode: the decoder dropped frames: %r" % decoder.errors)
    return {"frame_decode_us": distribution(samples, "us")}


@register({"message_decode_us": "us"})
def message_decode(timing: Timing) -> Results:
    decoder = CobsCrcCodec().decoder()
    op = timed(decoder.feed, telemetry_wire())
    (packet,) = op()
    if packet.message != TELEMETRY:
        raise RuntimeError("message_decode: the message did not survive")
    return {"message_decode_us": distribution(time_per_op(op, timing), "us")}


# --- ROBOTIS Dynamixel SDK, Protocol 2.0 ----------------------------------------------------------

class LoopbackPort:
    """The part of dynamixel_sdk.PortHandler that Protocol2PacketHandler's txPacket and rxPacket
    use, in memory: writes are counted and kept; reads replay ``rx`` cyclically, so each rxPacket
    call parses the same packet afresh.  A read that runs dry reports a packet time-out."""

    def __init__(self, rx: bytes = b"", baudrate: int = 1000000) -> None:
        self.is_using = False
        self.baudrate = baudrate
        self.written = []  # type: List[int]
        self.writes = 0
        self._rx = bytes(rx)
        self._n = len(self._rx)
        self._pos = 0

    # transmit side
    def clearPort(self) -> None:
        pass

    def writePort(self, packet: List[int]) -> int:
        self.written = packet
        self.writes += 1
        self.is_using = False  # the bus is done with it (writeTxOnly clears it after txPacket)
        return len(packet)

    # receive side
    def readPort(self, length: int) -> bytes:
        pos = self._pos
        if pos >= self._n:
            pos = 0
        chunk = self._rx[pos:pos + length]
        self._pos = pos + len(chunk)
        return chunk

    def getBytesAvailable(self) -> int:
        return self._n - self._pos if self._pos < self._n else self._n

    def setPacketTimeout(self, packet_length: int) -> None:
        pass

    def setPacketTimeoutMillis(self, msec: float) -> None:
        pass

    def isPacketTimeout(self) -> bool:
        return self._pos >= self._n

    def getBaudRate(self) -> int:
        return self.baudrate


def _dynamixel():
    try:
        from dynamixel_sdk import protocol2_packet_handler as p2
    except ImportError as e:
        raise BenchmarkUnavailable("dynamixel_sdk", "dynamixel_sdk cannot be imported (pip install "
                                   "dynamixel-sdk): %s" % e) from e
    return p2


def dynamixel_status_packet(p2, dxl_id: int, params: bytes) -> bytes:
    """A Protocol 2.0 status packet (instruction 0x55, error 0) carrying ``params``, stuffed and
    with its CRC, as a servo would send it."""
    length = 1 + 1 + len(params) + 2  # instruction, error, parameters, CRC
    pkt = [0xFF, 0xFF, 0xFD, 0x00, dxl_id, length & 0xFF, length >> 8, 0x55, 0x00] + list(params) \
        + [0, 0]
    handler = p2.Protocol2PacketHandler()
    pkt = handler.addStuffing(pkt)
    n = len(pkt)
    crc = handler.updateCRC(0, pkt, n - 2)
    pkt[n - 2], pkt[n - 1] = crc & 0xFF, crc >> 8
    return bytes(pkt)


def dynamixel_instruction_packet(dxl_id: int, params: bytes, instruction: int = 0x03) -> List[int]:
    """An unsent Protocol 2.0 instruction packet list (header and CRC filled in by txPacket)."""
    length = 1 + len(params) + 2  # instruction, parameters, CRC
    return [0, 0, 0, 0, dxl_id, length & 0xFF, length >> 8, instruction] + list(params) + [0, 0]


@register({"codec_vs_dynamixel_ratio": "x", "codec_vs_dynamixel_encode_ratio": "x"},
          requires=("dynamixel_sdk",))
def codec_vs_dynamixel(timing: Timing) -> Results:
    p2 = _dynamixel()
    payload = telemetry_payload()
    handler = p2.Protocol2PacketHandler()
    success = p2.COMM_SUCCESS

    # Their decode: rxPacket of a status packet carrying our payload.
    rx_port = LoopbackPort(dynamixel_status_packet(p2, DELTA_ADDRESS, payload))
    rx_op = timed(handler.rxPacket, rx_port, False)
    rxpacket, result = rx_op()
    if result != success or bytes(rxpacket[9:9 + len(payload)]) != payload:
        raise RuntimeError("dynamixel rxPacket: expected the payload back, got result %r" % result)
    theirs_decode = distribution(time_per_op(rx_op, timing), "us")

    # Their encode: txPacket of an instruction packet carrying our payload.
    tx_port = LoopbackPort()
    txpacket = dynamixel_instruction_packet(DELTA_ADDRESS, payload)
    tx_op = timed(handler.txPacket, tx_port, txpacket)
    if tx_op() != success or len(tx_port.written) != 7 + 1 + len(payload) + 2:
        raise RuntimeError("dynamixel txPacket: expected a %d-byte packet" % (len(payload) + 10))
    written = tx_port.written
    if handler.updateCRC(0, written, len(written) - 2) != written[-2] | (written[-1] << 8):
        raise RuntimeError("dynamixel txPacket: bad CRC")
    theirs_encode = distribution(time_per_op(tx_op, timing), "us")

    ours_decode = frame_decode(timing)["frame_decode_us"]
    ours_encode = frame_encode(timing)["frame_encode_us"]
    sdk_version = _sdk_version()

    def ratio(theirs: Dict[str, object], ours: Dict[str, object]) -> Dict[str, object]:
        return {"value": float(theirs["p50"]) / float(ours["p50"]),  # type: ignore[arg-type]
                "unit": "x", "theirs_p50_us": theirs["p50"], "ours_p50_us": ours["p50"],
                "dynamixel_sdk": sdk_version}

    return {"codec_vs_dynamixel_ratio": ratio(theirs_decode, ours_decode),
            "codec_vs_dynamixel_encode_ratio": ratio(theirs_encode, ours_encode)}


def _sdk_version() -> str:
    try:
        from importlib import metadata  # Python 3.8+
        return metadata.version("dynamixel-sdk")
    except Exception:  # the package was found by import but not by its distribution name
        return "unknown"
