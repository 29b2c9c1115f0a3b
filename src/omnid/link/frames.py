"""Framing of the RS-485 protocol: COBS-encoded bodies, 0x00 delimiters, CRC-16/CCITT-FALSE.

A frame on the wire is ``COBS(body) 0x00`` with

    body = version u8 | address u8 | type u8 | sequence u16 | payload | crc u16

little-endian (the Tiva TM4C123 controllers are little-endian Cortex-M4s).  The CRC is
CRC-16/CCITT-FALSE (polynomial 0x1021, initial value 0xFFFF, no reflection, no final xor) over
everything before it.  Why this one: it detects every burst up to 16 bits and every error of up
to three bits in frames of this size (Hamming distance 4 far beyond our 64-byte limit); the
TM4C123's CRC peripheral computes exactly this polynomial in hardware, so the firmware spends no
cycles on it; and Python's ``binascii.crc_hqx`` computes it in C, so the host's decoder is fast.

COBS (consistent-overhead byte stuffing) removes every 0x00 from the body at a cost of one byte
(bodies are shorter than 254 bytes), so 0x00 only ever marks a frame's end and a receiver that
lost sync resynchronises at the very next delimiter: a corrupt frame costs exactly that frame.

The decoder never raises on input bytes.  It counts what it drops by kind (``ErrorCounts``) and
hands on intact frames; what a frame *means* is the message catalogue's business.
"""
import binascii
import struct
from dataclasses import dataclass
from typing import Dict, List, NamedTuple, Optional

from omnid.errors import OmnidError

PROTOCOL_VERSION = 1
MAX_BODY = 64
"""Largest body (header + payload + CRC), bytes.  The longest message, Delta telemetry, needs 59."""
MAX_FRAME = MAX_BODY + 2
"""Largest frame on the wire: the body, one COBS overhead byte, the delimiter."""
BROADCAST = 0xFF
"""Address of an IDENTIFY that every device on a point-to-point port answers (with its own)."""
HEADER = struct.Struct("<BBBH")
CRC = struct.Struct("<H")
OVERHEAD = HEADER.size + CRC.size
DELIMITER = b"\x00"


class FrameError(OmnidError):
    """Raised only by the encoder, for a frame the host itself must never send."""


def crc16(data: bytes) -> int:
    """CRC-16/CCITT-FALSE of ``data`` (check value of b"123456789": 0x29B1)."""
    return binascii.crc_hqx(data, 0xFFFF)


def cobs_encode(data: bytes) -> bytes:
    """COBS-encode ``data`` (shorter than 254 bytes, so each run fits one code byte)."""
    if len(data) >= 254:
        raise FrameError("COBS: expected fewer than 254 bytes, got %d" % len(data))
    out = bytearray()
    for run in data.split(b"\x00"):
        out.append(len(run) + 1)
        out += run
    return bytes(out)


def cobs_decode(data: bytes) -> Optional[bytes]:
    """Inverse of cobs_encode, or None if ``data`` is not a valid encoding (never raises).

    Each code byte says how far the next one is; decoding turns every code byte into the zero it
    stands for, and drops the first.  The walk must land exactly on the end.
    """
    if 0 in data:
        return None
    buf = bytearray(data)
    n = len(buf)
    i = 0
    while i < n:  # no code byte is 0: data holds none
        code = buf[i]
        buf[i] = 0
        i += code
    if i != n or n == 0:
        return None
    del buf[0]
    return bytes(buf)


@dataclass
class ErrorCounts:
    """Dropped frames by kind, and sequence gaps (frames lost before an intact one)."""

    crc: int = 0          # CRC mismatch
    length: int = 0       # body too short, too long, or a payload of the wrong size for its type
    framing: int = 0      # not a valid COBS encoding
    unknown_type: int = 0  # a message type the catalogue does not know
    version: int = 0      # a protocol version other than ours
    sequence_gap: int = 0  # frames missing between two intact frames of one stream

    def total_dropped(self) -> int:
        return self.crc + self.length + self.framing + self.unknown_type + self.version

    def as_dict(self) -> Dict[str, int]:
        return dict(self.__dict__)


class Frame(NamedTuple):
    """One intact frame: header fields and the raw payload bytes (a tuple: cheap to build)."""

    version: int
    address: int
    msg_type: int
    sequence: int
    payload: bytes


_crc_hqx = binascii.crc_hqx
_HEADER_PACK = HEADER.pack
_HEADER_UNPACK_FROM = HEADER.unpack_from
_CRC_PACK = CRC.pack
_CRC_SIZE = CRC.size
_HEADER_SIZE = HEADER.size


def encode_frame(address: int, msg_type: int, sequence: int, payload: bytes,
                 version: int = PROTOCOL_VERSION) -> bytes:
    """The bytes on the wire for one frame (delimiter included)."""
    if not (type(address) is int and type(msg_type) is int and type(version) is int
            and type(sequence) is int and 0 <= address <= 255 and 0 <= msg_type <= 255
            and 0 <= version <= 255):  # the common case, plainly valid; else the full check
        if not all(isinstance(b, int) and not isinstance(b, bool) and 0 <= b <= 255
                   for b in (address, msg_type, version)) or not isinstance(sequence, int):
            raise FrameError("frame header: expected bytes, got address=%r type=%r version=%r "
                             "(and an integer sequence, got %r)"
                             % (address, msg_type, version, sequence))
    body = _HEADER_PACK(version, address, msg_type, sequence & 0xFFFF) + payload
    if len(body) + _CRC_SIZE > MAX_BODY:
        raise FrameError("frame: expected a body of at most %d bytes, got %d"
                         % (MAX_BODY, len(body) + _CRC_SIZE))
    body += _CRC_PACK(_crc_hqx(body, 0xFFFF))
    # cobs_encode (the body is shorter than 254 bytes here), then the delimiter
    out = bytearray()
    for run in body.split(b"\x00"):
        out.append(len(run) + 1)
        out += run
    out.append(0)
    return bytes(out)


class FrameDecoder:
    """Stream decoder: feed it any bytes, get back the intact frames; never raises.

    ``payload_sizes`` maps each known message type to its fixed payload size; frames of other
    types, wrong sizes, other versions or with bad CRCs are counted in ``errors`` and dropped.
    Sequence numbers are checked per peer (each sender numbers every frame it sends, 16 bits,
    wrapping): a jump forward counts the frames missed; a repeat or a step back (a restarted
    device) is not a gap.  On the host (``device_address`` None) each address is a peer.  On a
    device at ``device_address`` the host is its one peer, and docs/protocol.md counts over the
    frames the device accepts: those addressed to it and IDENTIFY (``identify_type``) to 0xFF,
    as one stream; frames for other addresses are not counted.
    """

    def __init__(self, payload_sizes: Dict[int, int], version: int = PROTOCOL_VERSION,
                 device_address: Optional[int] = None, identify_type: int = -1) -> None:
        self.payload_sizes = dict(payload_sizes)
        self.version = version
        self.device_address = device_address
        self.identify_type = identify_type
        self.errors = ErrorCounts()
        self.frames = 0
        self.versions_seen = {}  # type: Dict[int, int]
        self._buffer = bytearray()
        self._overflow = False
        self._last_sequence = {}  # type: Dict[int, int]

    def reset_sequences(self) -> None:
        """Forget sequence history (after a reconnect the device may have restarted)."""
        self._last_sequence.clear()

    def feed(self, data: bytes) -> List[Frame]:
        if type(data) is not bytes:
            data = bytes(data)
        if not self._buffer and not self._overflow:
            # the common case: whole frames, nothing pending (the loop below, unrolled)
            end = data.find(0)
            if end >= 0 and end == len(data) - 1:
                if end == 0:
                    return []
                frame = self._decode(data[:end])
                return [] if frame is None else [frame]
        out = []  # type: List[Frame]
        start = 0
        while True:
            end = data.find(0, start)
            if end < 0:
                break
            chunk = data[start:end]
            start = end + 1
            if self._buffer:
                self._buffer += chunk
                chunk = bytes(self._buffer)
                self._buffer.clear()
            if self._overflow:  # (counted when it overflowed)
                self._overflow = False
                continue
            if chunk:
                frame = self._decode(chunk)
                if frame is not None:
                    out.append(frame)
        tail = data[start:]
        if tail and not self._overflow:
            self._buffer += tail
            if len(self._buffer) > MAX_FRAME - 1:
                # No delimiter within a maximum frame (65 encoded bytes): counted now, when the
                # 66th arrives (docs/protocol.md; line noise that never sends a 0x00 shows up),
                # then dropped up to the next delimiter.
                self._buffer.clear()
                self._overflow = True
                self.errors.length += 1
        return out

    def _decode(self, chunk: bytes) -> Optional[Frame]:
        n = len(chunk)
        if n > MAX_FRAME - 1:
            self.errors.length += 1
            return None
        # cobs_decode, inline: without a 0x00 in the chunk no code byte is 0
        if n == 0 or 0 in chunk:
            self.errors.framing += 1
            return None
        buf = bytearray(chunk)
        i = 0
        while i < n:
            code = buf[i]
            buf[i] = 0
            i += code
        if i != n:
            self.errors.framing += 1
            return None
        del buf[0]
        body = bytes(buf)
        nb = n - 1
        if nb < OVERHEAD:
            self.errors.length += 1
            return None
        if _crc_hqx(body[:-2], 0xFFFF) != body[nb - 2] | (body[nb - 1] << 8):
            self.errors.crc += 1
            return None
        version, address, msg_type, sequence = _HEADER_UNPACK_FROM(body, 0)
        if version != self.version:
            self.errors.version += 1
            self.versions_seen[version] = self.versions_seen.get(version, 0) + 1
            return None
        size = self.payload_sizes.get(msg_type)
        if size is None:
            self.errors.unknown_type += 1
            return None
        if len(body) - OVERHEAD != size:
            self.errors.length += 1
            return None
        peer = address  # type: Optional[int]
        own = self.device_address
        if own is not None and address != own:  # (a device: the host's frames to it, one stream)
            peer = own if address == BROADCAST and msg_type == self.identify_type else None
        if peer is not None:
            last = self._last_sequence.get(peer)
            if last is not None:
                step = (sequence - last) & 0xFFFF  # docs/protocol.md: 2 <= step < 0x8000 a jump
                if 2 <= step < 0x8000:             # of step - 1 lost frames; >= 0x8000 a step back
                    self.errors.sequence_gap += step - 1
            self._last_sequence[peer] = sequence
        self.frames += 1
        return Frame(version, address, msg_type, sequence, body[_HEADER_SIZE:-2])
