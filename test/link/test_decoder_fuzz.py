"""The stream decoder on damaged input (docs/protocol.md, "Frames"): it never raises, never invents
a frame, resynchronises at the next 0x00, and counts exactly what it drops.

Random inputs are hypothesis's (the deterministic profile in conftest.py); single-bit flips and
truncations are also checked exhaustively, on one frame of each type.  "Never invents a frame" can
only hold with overwhelming probability: a garbage chunk would have to be valid COBS, carry a
matching CRC-16 (one chance in 65536), version 1, a known type and that type's payload size.  With
the fixed seed the examples are the same on every run.
"""
import struct
from typing import List, Sequence, Tuple

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from support import any_message, u16

from omnid.link import frames
from omnid.link.codec import CobsCrcCodec, Packet
from omnid.link.frames import MAX_FRAME, FrameDecoder, cobs_encode, crc16
from omnid.link.messages import (
    PAYLOAD_SIZES,
    BaseCommand,
    BasePoll,
    BaseTelemetry,
    DeltaCommand,
    DeltaPoll,
    DeltaTelemetry,
    Identify,
    Identity,
    MsgType,
)

CODEC = CobsCrcCodec()
DROP_KINDS = ("crc", "length", "framing", "unknown_type", "version")

packets = st.builds(Packet, st.integers(0, 255), u16, any_message)
# Garbage that ends in a delimiter, so the decoder can resynchronise before the next frame; it may
# be long (past MAX_FRAME without a 0x00) or look like COBS.
garbage = st.one_of(
    st.binary(max_size=40),
    st.binary(min_size=MAX_FRAME, max_size=200).map(lambda b: b.replace(b"\x00", b"\x01")),
    st.lists(st.sampled_from([0, 1, 2, 3, 0xFF]), max_size=20).map(bytes),
).map(lambda b: b + b"\x00")

SAMPLES = [
    Identify(), DeltaPoll(), BasePoll(),
    Identity(1, 1, 0x0102, 0xDEADBEEF),
    DeltaCommand(1, (1.5, -2.25, 0.0), 1),
    DeltaTelemetry((1, 0x7FFFFF, 0x10000), (4, 5, 0), (0, 4095, 256), (0.5, -0.25, 0.0), 0x21, 7,
                   123456),
    BaseCommand(2, (1.0, 0.0, -3.0, 4.0), 1),
    BaseTelemetry((1, -2, 0, -(1 << 31)), (0.5, 1.5, 0.0, -3.5), 1, 9, 77),
]


def wire(p: Packet) -> bytes:
    return CODEC.encode(p.address, p.sequence, p.message)


def dropped(counts) -> int:
    return sum(counts[k] for k in DROP_KINDS)


def delimited_chunks(stream: bytes) -> List[bytes]:
    """The non-empty runs the decoder must account for: each ends in a delimiter, or is the
    stream's undelimited tail once it is over a frame's 65 encoded bytes (docs/protocol.md:
    counted when the 66th arrives)."""
    runs = stream.split(b"\x00")
    return [c for c in runs[:-1] if c] + ([runs[-1]] if len(runs[-1]) > 65 else [])


def raw_body_frame(body: bytes) -> bytes:
    """A frame from an arbitrary body, with its CRC appended and COBS applied."""
    return cobs_encode(body + struct.pack("<H", crc16(body))) + b"\x00"


def header(msg_type: int, sequence: int = 0, version: int = 1, address: int = 0x10) -> bytes:
    return struct.pack("<BBBH", version, address, msg_type, sequence)


def pieces(stream: bytes, cuts: Sequence[int]) -> List[bytes]:
    points = sorted({c % (len(stream) + 1) for c in cuts})
    out, last = [], 0
    for p in points + [len(stream)]:
        out.append(stream[last:p])
        last = p
    return out


# --- never raises, never invents -----------------------------------------------------------------

@given(st.binary(max_size=2000))
def test_random_bytes_never_raise_nor_decode(data):
    decoder = CODEC.decoder()
    assert decoder.feed(data) == []
    frame_decoder = FrameDecoder(PAYLOAD_SIZES)
    assert frame_decoder.feed(data) == []
    # Every delimited chunk is accounted for exactly once: no frame in random bytes, so a drop.
    assert frame_decoder.errors.total_dropped() == len(delimited_chunks(data))
    assert decoder.error_counts()["sequence_gap"] == 0


@given(st.lists(st.binary(max_size=100), max_size=30))
def test_random_pieces_never_raise(chunks):
    decoder = CODEC.decoder()
    for chunk in chunks:
        assert decoder.feed(chunk) == []
    assert dropped(decoder.error_counts()) == len(delimited_chunks(b"".join(chunks)))


@given(st.lists(st.tuples(garbage, packets), max_size=12), st.binary(max_size=80))
def test_frames_embedded_in_garbage_are_all_recovered(pairs, trailing):
    stream = b"".join(g + wire(p) for g, p in pairs) + trailing
    sent = [p for _, p in pairs]
    decoder = CODEC.decoder()
    got = decoder.feed(stream)
    assert all(p in sent for p in got)  # nothing that was not sent
    assert [p for p in got if p in sent] == sent  # everything sent, in order
    assert decoder.frames_decoded + dropped(decoder.error_counts()) == len(
        delimited_chunks(stream))


@given(st.lists(packets, min_size=1, max_size=10), st.binary(max_size=300))
def test_garbage_mixed_in_never_yields_an_unsent_frame(sent, noise):
    # Noise spliced in anywhere (even inside frames, destroying them) never creates a new frame.
    streams = b"".join(wire(p) for p in sent)
    cut = len(noise) and (noise[0] * 7) % (len(streams) + 1)
    stream = streams[:cut] + noise + streams[cut:]
    got = CODEC.decoder().feed(stream)
    assert all(p in sent for p in got)


# --- single-bit flips ----------------------------------------------------------------------------

def _check_flip(message, sequence: int, index: int, bit: int) -> None:
    before = Packet(0x10, (sequence - 1) & 0xFFFF, message)
    hit = Packet(0x10, sequence, message)
    after = Packet(0x10, (sequence + 1) & 0xFFFF, message)
    corrupted = bytearray(wire(hit))
    corrupted[index] ^= 1 << bit
    decoder = CODEC.decoder()
    got = decoder.feed(wire(before) + bytes(corrupted) + wire(after))
    counts = decoder.error_counts()
    assert got == [before, after]
    # A flip to 0x00 splits the frame in two chunks; each non-empty one is one drop.
    expected = len([c for c in bytes(corrupted[:-1]).split(b"\x00") if c])
    assert dropped(counts) == expected
    assert counts["unknown_type"] == counts["version"] == 0  # the CRC covers the header
    assert counts["sequence_gap"] == 1


@pytest.mark.parametrize("message", SAMPLES, ids=lambda m: type(m).__name__)
@pytest.mark.parametrize("sequence", [0x0001, 0x8000, 0xFFFF])
def test_every_single_bit_flip_is_counted_and_costs_only_that_frame(message, sequence):
    n = len(CODEC.encode(0x10, sequence, message)) - 1  # every byte but the delimiter
    for index in range(n):
        for bit in range(8):
            _check_flip(message, sequence, index, bit)


@given(any_message, u16, st.integers(0, 10 ** 6), st.integers(0, 7))
def test_a_random_single_bit_flip_is_counted(message, sequence, where, bit):
    n = len(CODEC.encode(0x10, sequence, message)) - 1
    _check_flip(message, sequence, where % n, bit)


def test_kinds_of_single_bit_flip():
    # One flip in a code byte breaks the COBS walk (framing); one in a data byte breaks the CRC.
    msg = SAMPLES[5]
    frame = bytearray(wire(Packet(0x10, 3, msg)))
    decoder = FrameDecoder(PAYLOAD_SIZES)
    flipped_code = bytearray(frame)
    flipped_code[0] ^= 0x40  # the first code byte now points past the end
    decoder.feed(bytes(flipped_code))
    assert decoder.errors.framing == 1 and decoder.errors.total_dropped() == 1
    flipped_data = bytearray(frame)
    index = next(i for i in range(1, len(frame) - 1) if frame[i] & 0xF0)  # a data byte, not 0x01
    flipped_data[index] ^= 0x80
    decoder.feed(bytes(flipped_data))
    assert decoder.errors.crc == 1 and decoder.errors.total_dropped() == 2


def test_a_flipped_delimiter_costs_the_next_frame_too():
    # The one corruption "costs exactly that frame" cannot cover: the delimiter itself.  The two
    # frames merge into one chunk (dropped once); the frame after them is recovered.
    a, b, c = (Packet(0x10, s, SAMPLES[5]) for s in (1, 2, 3))
    broken = bytearray(wire(a))
    broken[-1] ^= 0x01
    decoder = CODEC.decoder()
    assert decoder.feed(bytes(broken) + wire(b) + wire(c)) == [c]
    assert dropped(decoder.error_counts()) == 1


# --- truncations ---------------------------------------------------------------------------------

@pytest.mark.parametrize("message", SAMPLES, ids=lambda m: type(m).__name__)
def test_every_truncation_followed_by_a_delimiter_costs_one_frame(message):
    full = wire(Packet(0x10, 5, message))
    after = Packet(0x10, 6, message)
    for k in range(1, len(full) - 1):
        decoder = CODEC.decoder()
        assert decoder.feed(full[:k] + b"\x00" + wire(after)) == [after]
        counts = decoder.error_counts()
        assert dropped(counts) == 1
        assert counts["crc"] + counts["framing"] + counts["length"] == 1


@pytest.mark.parametrize("message", SAMPLES, ids=lambda m: type(m).__name__)
def test_a_truncation_without_a_delimiter_merges_with_the_next_frame(message):
    full = wire(Packet(0x10, 5, message))
    b, c = Packet(0x10, 6, message), Packet(0x10, 7, message)
    for k in range(1, len(full) - 1):
        decoder = CODEC.decoder()
        assert decoder.feed(full[:k] + wire(b) + wire(c)) == [c]
        assert dropped(decoder.error_counts()) == 1


def test_a_truncated_frame_at_the_end_is_pending_not_dropped():
    full = wire(Packet(0x20, 1, SAMPLES[7]))
    decoder = CODEC.decoder()
    assert decoder.feed(full[:20]) == []
    assert dropped(decoder.error_counts()) == 0  # it might still be completed
    assert decoder.feed(full[20:]) == [Packet(0x20, 1, SAMPLES[7])]
    decoder.feed(full[:20])
    decoder.feed(b"\x00")  # ... and now it never will be
    assert decoder.error_counts()["framing"] + decoder.error_counts()["crc"] == 1


# --- delimiters ----------------------------------------------------------------------------------

@given(st.lists(st.tuples(st.integers(0, 5), packets), max_size=10), st.integers(0, 5))
def test_duplicated_delimiters_are_not_errors(pairs, leading):
    stream = b"\x00" * leading + b"".join(wire(p) + b"\x00" * extra for extra, p in pairs)
    decoder = CODEC.decoder()
    assert decoder.feed(stream) == [p for _, p in pairs]
    assert dropped(decoder.error_counts()) == 0


def test_a_stream_of_delimiters_is_idle_line():
    decoder = FrameDecoder(PAYLOAD_SIZES)
    assert decoder.feed(b"\x00" * 1000) == []
    assert decoder.errors.total_dropped() == 0


# --- piecewise feeding ---------------------------------------------------------------------------

@given(st.lists(st.tuples(garbage, packets), max_size=8), st.binary(max_size=100),
       st.lists(st.integers(0, 10 ** 6), max_size=40))
def test_feeding_in_pieces_is_the_same_as_feeding_whole(pairs, trailing, cuts):
    stream = b"".join(g + wire(p) for g, p in pairs) + trailing
    whole = CODEC.decoder()
    expected = whole.feed(stream)
    piecewise = CODEC.decoder()
    got = []  # type: List[Packet]
    for piece in pieces(stream, cuts):
        got += piecewise.feed(piece)
    assert got == expected
    assert piecewise.error_counts() == whole.error_counts()


@given(st.lists(packets, max_size=5), st.binary(max_size=300))
def test_feeding_byte_by_byte_is_the_same_as_feeding_whole(sent, noise):
    stream = noise + b"\x00" + b"".join(wire(p) for p in sent) + noise
    whole = CODEC.decoder()
    expected = whole.feed(stream)
    single = CODEC.decoder()
    got = []  # type: List[Packet]
    for i in range(len(stream)):
        got += single.feed(stream[i:i + 1])
    assert got == expected == sent
    assert single.error_counts() == whole.error_counts()


def test_bytearray_input_is_accepted():
    p = Packet(0x10, 1, SAMPLES[5])
    assert CODEC.decoder().feed(bytearray(wire(p))) == [p]


# --- exact counters in constructed cases ---------------------------------------------------------

def _one(frame_bytes: bytes, **decoder_kw) -> Tuple[List[frames.Frame], FrameDecoder]:
    decoder = FrameDecoder(PAYLOAD_SIZES, **decoder_kw)
    return decoder.feed(frame_bytes), decoder


@pytest.mark.parametrize("n", [1, 2, 7, 50])
def test_n_corrupted_frames_are_n_drops(n):
    good = [Packet(0x10, 2 * i, SAMPLES[5]) for i in range(n + 1)]
    bad = []
    for i in range(n):
        body = header(MsgType.DELTA_TELEMETRY, 2 * i + 1) + SAMPLES[5].pack()
        crc = crc16(body) ^ (1 << (i % 16))
        bad.append(cobs_encode(body + struct.pack("<H", crc)) + b"\x00")
    interleaved = (w for pair in zip((wire(p) for p in good), bad) for w in pair)
    stream = b"".join(interleaved) + wire(good[-1])
    decoder = CODEC.decoder()
    assert decoder.feed(stream) == good
    counts = decoder.error_counts()
    assert counts["crc"] == n and dropped(counts) == n
    assert counts["sequence_gap"] == n  # each corrupt frame's number is missing from the stream


@pytest.mark.parametrize("sequences, gap", [
    ([0, 1, 3], 1),             # one skipped
    ([0, 4], 3),                # three skipped
    ([0xFFFE, 0xFFFF, 0, 1], 0),  # wrapping is not a gap
    ([0xFFFF, 1], 1),           # a gap across the wrap
    ([5, 5, 5], 0),             # a repeat is not a gap
    ([100, 3, 4], 0),           # a step back (restarted peer) is not a gap ...
    ([100, 3, 5], 1),           # ... and numbering goes on from where it stepped back to
    ([0, 0x7FFF], 0x7FFE),      # the largest jump counted forward
    ([0, 0x8000], 0),           # half the range and beyond is a step back (docs/protocol.md:
    ([0, 0x8001], 0),           # 2 <= d < 0x8000 a jump of d - 1, d >= 0x8000 a step back)
])
def test_sequence_gaps(sequences, gap):
    decoder = CODEC.decoder()
    sent = [Packet(0x10, s, DeltaPoll()) for s in sequences]
    assert decoder.feed(b"".join(wire(p) for p in sent)) == sent
    assert decoder.error_counts() == dict(crc=0, length=0, framing=0, unknown_type=0, version=0,
                                          sequence_gap=gap)


def test_sequences_are_per_address():
    decoder = CODEC.decoder()
    sent = [Packet(0x10, 0, DeltaPoll()), Packet(0x20, 100, BasePoll()),
            Packet(0x10, 1, DeltaPoll()), Packet(0x20, 102, BasePoll())]
    decoder.feed(b"".join(wire(p) for p in sent))
    assert decoder.error_counts()["sequence_gap"] == 1


def test_reset_sequences_forgets_the_history():
    decoder = CODEC.decoder()
    decoder.feed(wire(Packet(0x10, 10, DeltaPoll())))
    decoder.reset_sequences()
    decoder.feed(wire(Packet(0x10, 20, DeltaPoll())))
    assert decoder.error_counts()["sequence_gap"] == 0
    decoder.feed(wire(Packet(0x10, 22, DeltaPoll())))
    assert decoder.error_counts()["sequence_gap"] == 1


def test_wrong_version_is_counted_and_recorded():
    other = frames.encode_frame(0x10, MsgType.DELTA_POLL, 0, b"", version=2)
    decoder = CODEC.decoder()
    p = Packet(0x10, 1, DeltaPoll())
    assert decoder.feed(other + wire(p)) == [p]
    counts = decoder.error_counts()
    assert counts["version"] == 1 and dropped(counts) == 1
    assert decoder.versions_seen() == {2: 1}
    decoder.feed(other + frames.encode_frame(0x10, 0x55, 0, b"", version=0))  # even unknown types
    assert decoder.versions_seen() == {2: 2, 0: 1}
    assert decoder.error_counts()["version"] == 3 and decoder.error_counts()["unknown_type"] == 0


def test_a_codec_of_another_version_speaks_only_that_version():
    v2 = CobsCrcCodec(version=2)
    p = Packet(0x10, 1, DeltaPoll())
    decoder = v2.decoder()
    assert decoder.feed(v2.encode(0x10, 1, DeltaPoll())) == [p]
    assert decoder.feed(wire(p)) == []
    assert decoder.versions_seen() == {1: 1}


def test_unknown_type_is_counted():
    got, decoder = _one(frames.encode_frame(0x10, 0x55, 0, b"\x01\x02"))
    assert got == [] and decoder.errors.unknown_type == 1 and decoder.errors.total_dropped() == 1


@pytest.mark.parametrize("msg_type, size", [
    (MsgType.DELTA_TELEMETRY, 49), (MsgType.DELTA_TELEMETRY, 51), (MsgType.DELTA_POLL, 1),
    (MsgType.IDENTITY, 0), (MsgType.BASE_TELEMETRY, 34),
])
def test_wrong_payload_size_is_a_length_error(msg_type, size):
    got, decoder = _one(frames.encode_frame(0x10, msg_type, 0, bytes(range(1, size + 1))))
    assert got == [] and decoder.errors.length == 1 and decoder.errors.total_dropped() == 1


@pytest.mark.parametrize("body", [b"", b"\x01", b"\x01\x10", b"\x01\x10\x10\x00"])
def test_a_body_shorter_than_the_header_is_a_length_error(body):
    got, decoder = _one(raw_body_frame(body))
    assert got == [] and decoder.errors.length == 1 and decoder.errors.total_dropped() == 1


def test_invalid_cobs_is_a_framing_error():
    got, decoder = _one(b"\x05\x01\x01\x00")
    assert got == [] and decoder.errors.framing == 1 and decoder.errors.total_dropped() == 1


def test_crc_mismatch_is_a_crc_error():
    body = header(MsgType.DELTA_POLL, 3)
    got, decoder = _one(cobs_encode(body + struct.pack("<H", crc16(body) ^ 0x8000)) + b"\x00")
    assert got == [] and decoder.errors.crc == 1 and decoder.errors.total_dropped() == 1


def test_crc_check_comes_before_the_header():
    # A frame of a wrong version *and* a bad CRC is a CRC error: the header is not trusted.
    body = header(MsgType.DELTA_POLL, 3, version=9)
    got, decoder = _one(cobs_encode(body + struct.pack("<H", crc16(body) ^ 1)) + b"\x00")
    assert decoder.errors.crc == 1 and decoder.errors.version == 0 and decoder.versions_seen == {}


@pytest.mark.parametrize("size", [MAX_FRAME + 1, MAX_FRAME + 2, 200, 1000])
@pytest.mark.parametrize("piece", [0, 1, 7, MAX_FRAME])
def test_an_overlong_run_without_delimiter_is_one_length_error(size, piece):
    p = Packet(0x10, 1, SAMPLES[5])
    stream = b"\x07" * size + b"\x00" + wire(p)
    decoder = CODEC.decoder()
    if piece:
        got = []  # type: List[Packet]
        for i in range(0, len(stream), piece):
            got += decoder.feed(stream[i:i + piece])
    else:
        got = decoder.feed(stream)
    assert got == [p]
    counts = decoder.error_counts()
    assert counts["length"] == 1 and dropped(counts) == 1


def test_overlong_bytes_are_discarded_up_to_the_next_delimiter():
    # A frame right after an overlong run, without a delimiter between, goes down with it.
    p, q = Packet(0x10, 1, SAMPLES[5]), Packet(0x10, 2, SAMPLES[5])
    decoder = CODEC.decoder()
    assert decoder.feed(b"\x07" * 100) == []
    assert decoder.feed(wire(p) + wire(q)) == [q]
    assert decoder.error_counts()["length"] == 1 and dropped(decoder.error_counts()) == 1


def test_the_longest_legal_chunk_is_not_a_length_error():
    decoder = FrameDecoder({0x70: frames.MAX_BODY - frames.OVERHEAD})
    longest = frames.encode_frame(0x10, 0x70, 0, b"\x01" * 57)
    assert len(longest) == MAX_FRAME
    assert len(decoder.feed(longest)) == 1
    # One more byte in the chunk, however it arrives, is too long.
    for piece in (1, len(longest) + 1):
        d = FrameDecoder({0x70: 57})
        stream = b"\x01" + longest
        for i in range(0, len(stream), piece):
            d.feed(stream[i:i + piece])
        assert d.errors.length == 1 and d.errors.total_dropped() == 1


@settings(max_examples=100)
@given(st.lists(st.one_of(packets.map(wire), garbage, st.binary(max_size=150)), max_size=15),
       st.lists(st.integers(0, 10 ** 6), max_size=30))
def test_every_delimited_chunk_is_one_frame_or_one_drop(parts, cuts):
    stream = b"".join(parts)
    decoder = FrameDecoder(PAYLOAD_SIZES)
    n = 0
    for piece in pieces(stream, cuts):
        n += len(decoder.feed(piece))
    assert n == decoder.frames
    assert decoder.frames + decoder.errors.total_dropped() == len(delimited_chunks(stream))
