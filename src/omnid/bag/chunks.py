"""A sequential reader of ROS 1 bags (format 2.0) for the replay: every message of a set of
topics, in file order, as raw bytes, from one pass over the chunks.

rosbags' Reader is the reference (and what everything else here reads with): it parses the index
on open and then seeks record by record, about 0.17 s to open and 6 us a record on this machine
for a 60 s three-robot session.  A replay wants every record of a few topics once, in any order
that keeps each topic's own order, so one pass over the file is enough: the bag header gives where
the index starts, the connection records after it give each connection's topic, type, md5sum and
definition, and the chunks before it (uncompressed, or bz2 as ``rosbag compress`` writes them)
hold the messages.  Other compressions (lz4) raise ChunkFormatError, and the caller falls back to
rosbags.  test/bag/test_chunks.py checks it against rosbags on every fixture, record by record.

Layout (wiki.ros.org/Bags/Format/2.0): "#ROSBAG V2.0\\n", then records, each
``header_len u32, header, data_len u32, data``; a header is fields ``len u32, name=value``.  op
0x03 bag header (index_pos u64), 0x05 chunk (compression, size), 0x04 index data, 0x02 message
(conn u32, time: sec u32 + nsec u32), 0x07 connection (conn, topic; data: its connection header:
type, md5sum, message_definition, ...), 0x06 chunk info.
"""
import bz2
import struct
from typing import Dict, Iterator, List, NamedTuple, Optional, Set, Tuple

from omnid.bag.topics import rosbags_typename
from omnid.errors import OmnidError

MAGIC = b"#ROSBAG V2.0\n"
_U32 = struct.Struct("<I")
_U64 = struct.Struct("<Q")
_TIME = struct.Struct("<II")
OP_MESSAGE, OP_BAG_HEADER, OP_INDEX, OP_CHUNK, OP_CHUNK_INFO, OP_CONNECTION = (
    2, 3, 4, 5, 6, 7)


class ChunkFormatError(OmnidError):
    """A bag this reader does not take (not format 2.0, an unsupported compression, a truncated
    record): use rosbags, which says what is wrong or reads it."""


class Connection(NamedTuple):
    """What omnid.bag.record.checked_connections reads of a connection (the type as rosbags
    names it: ``omnid/msg/DeltaRawTelemetry``)."""

    id: int
    topic: str
    msgtype: str
    digest: str
    msgdef: str


def _fields(buf: bytes, pos: int, end: int) -> Dict[str, bytes]:
    out = {}
    while pos < end:
        (n,) = _U32.unpack_from(buf, pos)
        pos += 4
        field = buf[pos:pos + n]
        pos += n
        name, sep, value = field.partition(b"=")
        if not sep:
            raise ChunkFormatError("a header field without '='")
        out[str(name, "ascii", "replace")] = value
    return out


def _records(buf: bytes, pos: int, end: int) -> Iterator[Tuple[Dict[str, bytes], int, int]]:
    """(header fields, data start, data end) of each record in buf[pos:end]."""
    while pos < end:
        if pos + 4 > end:
            raise ChunkFormatError("truncated record at byte %d" % pos)
        (hlen,) = _U32.unpack_from(buf, pos)
        h0 = pos + 4
        header = _fields(buf, h0, h0 + hlen)
        d = h0 + hlen
        if d + 4 > end:
            raise ChunkFormatError("truncated record at byte %d" % pos)
        (dlen,) = _U32.unpack_from(buf, d)
        if d + 4 + dlen > end:
            raise ChunkFormatError("truncated record data at byte %d" % pos)
        yield header, d + 4, d + 4 + dlen
        pos = d + 4 + dlen


def _op(header: Dict[str, bytes]) -> int:
    op = header.get("op")
    if op is None or len(op) != 1:
        raise ChunkFormatError("a record without its op")
    return op[0]


def read_file(path: str) -> bytes:
    with open(path, "rb") as f:
        return f.read()


def connections(buf: bytes) -> Tuple[List[Connection], int]:
    """The bag's connections (from the records after its index) and where its index begins."""
    if not buf.startswith(MAGIC):
        raise ChunkFormatError("not a ROS 1 bag of format 2.0")
    first = next(_records(buf, len(MAGIC), len(buf)), None)
    if first is None or _op(first[0]) != OP_BAG_HEADER or "index_pos" not in first[0]:
        raise ChunkFormatError("no bag header")
    (index_pos,) = _U64.unpack(first[0]["index_pos"])
    if not len(MAGIC) < index_pos <= len(buf):
        raise ChunkFormatError("index position %d outside the file (unindexed or truncated)"
                               % index_pos)
    out = []
    for header, a, b in _records(buf, index_pos, len(buf)):
        if _op(header) != OP_CONNECTION:
            continue
        conn = _fields(buf, a, b)
        out.append(Connection(_U32.unpack(header["conn"])[0],
                              str(header["topic"], "utf-8"),
                              rosbags_typename(str(conn["type"], "utf-8")),
                              str(conn["md5sum"], "ascii"),
                              str(conn.get("message_definition", b""), "utf-8")))
    return out, index_pos


def messages(buf: bytes, index_pos: int, wanted: Set[int]
             ) -> Iterator[Tuple[int, int, bytes]]:
    """(connection id, time ns, raw message) of every message of the ``wanted`` connections, in
    file order (each connection's own order).  Each chunk is followed by its index records (per
    connection: time and offset of each of its messages in the chunk), so only the wanted
    messages' records are parsed: a robot's replay reads a tenth of a team's bag."""
    chunk = None  # type: Optional[Tuple[Dict[str, bytes], int, int]]
    offsets = []  # type: List[int]
    for header, a, b in _records(buf, len(MAGIC), index_pos):
        op = _op(header)
        if op == OP_INDEX:
            (conn,) = _U32.unpack(header["conn"])
            if conn in wanted and chunk is not None:
                (count,) = _U32.unpack(header["count"])
                if b - a != 12 * count:
                    raise ChunkFormatError("an index record of %d bytes for %d entries"
                                           % (b - a, count))
                offsets.extend(_ENTRY.unpack_from(buf, a + 12 * i)[2] for i in range(count))
            continue
        if op == OP_CHUNK:
            if chunk is not None and offsets:
                for item in _chunk_messages(buf, chunk, offsets, wanted):
                    yield item
            chunk, offsets = (header, a, b), []
    if chunk is not None and offsets:
        for item in _chunk_messages(buf, chunk, offsets, wanted):
            yield item


_ENTRY = struct.Struct("<IIi")  # an index entry: time (sec, nsec), offset in the chunk's data


def _chunk_messages(buf: bytes, chunk: Tuple[Dict[str, bytes], int, int], offsets: List[int],
                    wanted: Set[int]) -> Iterator[Tuple[int, int, bytes]]:
    header, a, b = chunk
    compression = header.get("compression", b"none")
    if compression == b"none":
        data, base, end = buf, a, b
    elif compression == b"bz2":
        data = bz2.decompress(buf[a:b])
        base, end = 0, len(data)
    else:
        raise ChunkFormatError("chunk compression %s" % str(compression, "ascii", "replace"))
    unpack_u32 = _U32.unpack_from
    for off in sorted(offsets):
        pos = base + off
        if not base <= pos < end - 4:
            raise ChunkFormatError("an index offset %d outside its chunk" % off)
        # the usual message header, as rosbag and rosbags write it: op, conn, time (38 bytes);
        # anything else takes the general parse
        (hlen,) = unpack_u32(data, pos)
        h0 = pos + 4
        if hlen == 38 and data[h0:h0 + 8] == _OP2 and data[h0 + 12:h0 + 17] == b"conn=" \
                and data[h0 + 25:h0 + 30] == b"time=":
            conn = unpack_u32(data, h0 + 17)[0]
            sec, nsec = _TIME.unpack_from(data, h0 + 30)
            d = h0 + 38
            (dlen,) = unpack_u32(data, d)
            d0, d1 = d + 4, d + 4 + dlen
        else:
            h, d0, d1 = next(_records(data, pos, end))
            if h.get("op") != b"\x02":
                raise ChunkFormatError("an index offset that is not a message")
            (conn,) = _U32.unpack(h["conn"])
            sec, nsec = _TIME.unpack(h["time"])
        if d1 > end:
            raise ChunkFormatError("truncated record data in a chunk")
        if conn in wanted:
            yield conn, sec * 1000000000 + nsec, data[d0:d1]


_OP2 = b"\x04\x00\x00\x00op=\x02"
"""A header's first field when it is op = 2 (a message): its length (4) and its bytes."""


class Bag:
    """An open bag's bytes and connections: ``connections`` (as rosbags' Reader names them, for
    omnid.bag.record.checked_connections) and ``messages(conns)``."""

    def __init__(self, path: str) -> None:
        self.buf = read_file(path)
        self.connections, self._index = connections(self.buf)
        for header, _, _ in _records(self.buf, len(MAGIC), self._index):  # the chunks' headers
            if _op(header) == OP_CHUNK and header.get("compression", b"none") not in (
                    b"none", b"bz2"):
                raise ChunkFormatError("chunk compression %r" % header.get("compression"))

    def messages(self, conns: List[Connection]) -> Iterator[Tuple[Connection, int, bytes]]:
        by_id = {c.id: c for c in conns}
        for conn, ns, raw in messages(self.buf, self._index, set(by_id)):
            yield by_id[conn], ns, raw


def open_bag(path: str) -> Optional[Bag]:
    """The bag for a one-pass read, or None when this reader does not take it (rosbags will)."""
    try:
        return Bag(path)
    except (ChunkFormatError, KeyError, struct.error, UnicodeDecodeError, OSError, ValueError):
        return None
