"""Framing (docs/protocol.md, "Frames"): CRC-16/CCITT-FALSE, COBS, the frame header, the encoder's
refusals.  The stream decoder's behaviour on damaged input is in test_decoder_fuzz.py."""
import struct

import pytest
from hypothesis import given
from hypothesis import strategies as st

from omnid.link import frames
from omnid.link.frames import (
    DELIMITER,
    MAX_BODY,
    MAX_FRAME,
    OVERHEAD,
    PROTOCOL_VERSION,
    FrameDecoder,
    FrameError,
    cobs_decode,
    cobs_encode,
    crc16,
    encode_frame,
)

MAX_PAYLOAD = MAX_BODY - OVERHEAD  # 57

# Bytes with many zeros (and 0x01/0xFF, the COBS code bytes' edge values) next to plain random.
zero_heavy = st.lists(st.one_of(st.just(0), st.just(0), st.just(1), st.just(0xFF),
                                st.integers(0, 255)), max_size=253).map(bytes)
cobs_input = st.one_of(st.binary(max_size=253), zero_heavy)


# --- CRC-16/CCITT-FALSE ---------------------------------------------------------------------------

def _crc_reference(data: bytes) -> int:
    """Bit-by-bit CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, not reflected, no final xor."""
    crc = 0xFFFF
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else (crc << 1)
            crc &= 0xFFFF
    return crc


def test_crc_check_value():
    assert crc16(b"123456789") == 0x29B1


def test_crc_of_nothing_is_the_initial_value():
    assert crc16(b"") == 0xFFFF  # no final xor


@given(st.binary(max_size=80))
def test_crc_matches_the_bitwise_definition(data):
    assert crc16(data) == _crc_reference(data)


def test_crc_is_little_endian_at_the_end_of_the_body():
    wire = encode_frame(0x10, 0x10, 0x0102, b"")
    body = cobs_decode(wire[:-1])
    assert body is not None
    assert body[-2:] == struct.pack("<H", crc16(body[:-2]))


# --- COBS -----------------------------------------------------------------------------------------

@given(cobs_input)
def test_cobs_round_trip(data):
    encoded = cobs_encode(data)
    assert 0 not in encoded
    assert len(encoded) == len(data) + 1  # one byte of overhead below 254 bytes
    assert cobs_decode(encoded) == data


@pytest.mark.parametrize("data", [
    b"", b"\x00", b"\x00\x00", b"\x11\x00", b"\x00\x11", bytes(253), bytes(range(1, 254)),
    b"\x01" * 253, b"\xff" * 253, b"\x11\x22\x00\x33",
])
def test_cobs_edge_cases(data):
    encoded = cobs_encode(data)
    assert 0 not in encoded and len(encoded) == len(data) + 1
    assert cobs_decode(encoded) == data


def test_cobs_known_encodings():
    # The textbook examples (Cheshire & Baker).
    assert cobs_encode(b"\x00") == b"\x01\x01"
    assert cobs_encode(b"\x00\x00") == b"\x01\x01\x01"
    assert cobs_encode(b"\x11\x22\x00\x33") == b"\x03\x11\x22\x02\x33"
    assert cobs_encode(b"\x11\x22\x33\x44") == b"\x05\x11\x22\x33\x44"
    assert cobs_encode(b"\x11\x00\x00\x00") == b"\x02\x11\x01\x01\x01"


def test_cobs_encode_refuses_254_bytes():
    with pytest.raises(FrameError, match="COBS: expected fewer than 254 bytes, got 254"):
        cobs_encode(b"\x01" * 254)


@pytest.mark.parametrize("data", [
    b"",                     # empty: not even the first code byte
    b"\x00",                 # a zero code byte
    b"\x02\x11\x00\x01",     # a zero where the walk expects a code byte
    b"\x05\x11\x22",         # a code pointing past the end
    b"\x02\x11\x05\x22",     # the second code points past the end
    b"\xff" + b"\x01" * 10,  # the largest code, far past the end of a short chunk
])
def test_cobs_decode_rejects_invalid_input(data):
    assert cobs_decode(data) is None


def test_cobs_decode_rejects_a_zero_data_byte():
    # Not a COBS encoding (an encoding holds no 0x00), yet cobs_decode returns b"\x00\x05".
    assert cobs_decode(b"\x03\x00\x05") is None


@given(st.binary(max_size=300))
def test_cobs_decode_never_raises(data):
    cobs_decode(data)


@given(st.lists(st.integers(1, 255), min_size=1, max_size=254).map(bytes))
def test_cobs_decode_accepts_exactly_the_encoders_outputs(data):
    # On zero-free input (what the stream decoder hands it), decoding is the exact inverse.
    decoded = cobs_decode(data)
    if decoded is not None:
        assert cobs_encode(decoded) == data


# --- the frame header and the encoder -------------------------------------------------------------

def test_limits():
    assert MAX_BODY == 64 and MAX_FRAME == 66 and OVERHEAD == 7
    assert PROTOCOL_VERSION == 1 and DELIMITER == b"\x00"


@given(version=st.integers(0, 255), address=st.integers(0, 255), msg_type=st.integers(0, 255),
       sequence=st.integers(0, 0xFFFF), payload=st.binary(max_size=MAX_PAYLOAD))
def test_every_header_field_survives(version, address, msg_type, sequence, payload):
    wire = encode_frame(address, msg_type, sequence, payload, version=version)
    assert wire.endswith(DELIMITER) and 0 not in wire[:-1]
    assert len(wire) == OVERHEAD + len(payload) + 2  # body, COBS overhead byte, delimiter
    decoder = FrameDecoder({msg_type: len(payload)}, version=version)
    assert decoder.feed(wire) == [frames.Frame(version, address, msg_type, sequence, payload)]
    assert decoder.errors.total_dropped() == 0 and decoder.frames == 1


def test_body_layout_is_little_endian():
    body = cobs_decode(encode_frame(0x20, 0xA0, 0xBEEF, b"\x01\x02", version=1)[:-1])
    assert body is not None
    assert body[:5] == b"\x01\x20\xA0\xEF\xBE" and body[5:7] == b"\x01\x02" and len(body) == 9


@pytest.mark.parametrize("sequence, on_the_wire", [(0x10000, 0), (0x1FFFF, 0xFFFF), (-1, 0xFFFF)])
def test_sequence_wraps_at_16_bits(sequence, on_the_wire):
    decoder = FrameDecoder({0x10: 0})
    (frame,) = decoder.feed(encode_frame(0x10, 0x10, sequence, b""))
    assert frame.sequence == on_the_wire


def test_largest_body_is_accepted():
    payload = bytes(range(1, MAX_PAYLOAD + 1))
    wire = encode_frame(0x10, 0x70, 7, payload)
    assert len(wire) == MAX_FRAME
    assert FrameDecoder({0x70: MAX_PAYLOAD}).feed(wire)[0].payload == payload


def test_encoder_refuses_a_body_over_max_body():
    with pytest.raises(FrameError, match="expected a body of at most 64 bytes, got 65"):
        encode_frame(0x10, 0x70, 0, bytes(MAX_PAYLOAD + 1))
    with pytest.raises(FrameError, match="expected a body of at most 64 bytes, got 207"):
        encode_frame(0x10, 0x70, 0, bytes(200))


@pytest.mark.parametrize("address, msg_type, version", [
    (256, 0x10, 1), (-1, 0x10, 1), (0x10, 256, 1), (0x10, -1, 1), (0x10, 0x10, 256),
    (0x10, 0x10, -1),
])
def test_encoder_refuses_bad_header_bytes(address, msg_type, version):
    with pytest.raises(FrameError, match="frame header: expected bytes, got address=%d type=%d "
                                         "version=%d" % (address, msg_type, version)):
        encode_frame(address, msg_type, 0, b"", version=version)


def test_encoder_refuses_a_non_integral_header_byte():
    with pytest.raises(FrameError, match="frame header"):
        encode_frame(16.5, 0x10, 0, b"")  # type: ignore[arg-type]


def test_frame_error_is_a_value_error():
    assert issubclass(FrameError, ValueError)


def test_a_device_counts_one_stream_over_its_frames_and_identify_to_broadcast():
    """docs/protocol.md: a device counts sequence gaps over the frames it accepts, those
    addressed to it and IDENTIFY to 0xFF, as one stream from its one peer.  The emulators
    keyed 0xFF apart, so IDENTIFY to 0x10, IDENTIFY to 0xFF, POLL to 0x10 (0, 1, 2) was a gap."""
    from omnid.link.frames import BROADCAST, FrameDecoder
    from omnid.link.messages import PAYLOAD_SIZES, MsgType
    ident, poll = int(MsgType.IDENTIFY), int(MsgType.DELTA_POLL)

    def frame(address, msg_type, seq):
        return encode_frame(address, msg_type, seq, bytes(PAYLOAD_SIZES[msg_type]))

    device = FrameDecoder(PAYLOAD_SIZES, device_address=0x10, identify_type=ident)
    host = FrameDecoder(PAYLOAD_SIZES)
    stream = [frame(0x10, ident, 0), frame(BROADCAST, ident, 1), frame(0x10, poll, 2),
              frame(0x20, poll, 900),        # another device's: not this device's stream
              frame(BROADCAST, poll, 700),   # only IDENTIFY is taken from 0xFF
              frame(0x10, poll, 3)]
    got = device.feed(b"".join(stream))
    assert len(got) == 6 and device.errors.sequence_gap == 0
    device.feed(frame(0x10, poll, 6))  # 4 and 5 lost
    assert device.errors.sequence_gap == 2
    device.feed(frame(BROADCAST, ident, 9))  # 7 and 8 lost: the broadcast is in the stream
    assert device.errors.sequence_gap == 4
    # the host's decoder keys each address apart (each device is a peer with its own count)
    tel = int(MsgType.DELTA_TELEMETRY)
    host.feed(b"".join(frame(a, tel, s) for a, s in ((0x10, 5), (0x20, 100), (0x10, 6),
                                                     (0x20, 101), (0x10, 8))))
    assert host.errors.sequence_gap == 1


@pytest.mark.parametrize("chunk", [1, 7, 65, 66, 67, 10000])
def test_a_stream_with_no_delimiter_is_counted_when_the_66th_byte_arrives(chunk):
    """docs/protocol.md: more than 65 bytes without a delimiter count ``length`` once, when the
    66th arrives.  The decoder counted it only at the next delimiter, so line noise (a wrong baud
    rate) that never sends a 0x00 showed no error at all."""
    from omnid.link.frames import FrameDecoder
    from omnid.link.messages import PAYLOAD_SIZES
    noise = bytes(range(1, 256)) * 40  # (10 200 bytes, no 0x00)
    d = FrameDecoder(PAYLOAD_SIZES)
    d.feed(noise[:65])
    assert d.errors.length == 0  # (65 encoded bytes: a maximum frame may still end)
    for i in range(65, len(noise), chunk):
        d.feed(noise[i:i + chunk])
    assert d.errors.length == 1 and d.errors.framing == 0
    good = encode_frame(0x10, 0x90, 7, bytes(PAYLOAD_SIZES[0x90]))
    got = d.feed(good)  # its delimiter ends the overflow; the next frame decodes
    assert d.errors.length == 1 and not got
    got = d.feed(good)
    assert len(got) == 1 and got[0].sequence == 7 and d.errors.length == 1
