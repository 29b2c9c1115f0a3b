"""The codec interface between bytes and messages, and the protocol's own codec.

A lab whose firmware already speaks another framing implements :class:`Codec` (encode one message,
make a stream decoder) and passes it to :class:`omnid.link.serial_link.SerialLink`; nothing above
the link changes.
"""
import abc
from typing import Dict, List, NamedTuple, Optional

from omnid.link import frames
from omnid.link.messages import CATALOGUE, PAYLOAD_SIZES, MsgType

_encode_frame = frames.encode_frame
_TYPE_BYTES = {cls: int(cls.TYPE) for cls in CATALOGUE.values()}
"""int(message.TYPE) of the catalogue's own classes (an IntEnum's int() is slow-ish)."""


class Packet(NamedTuple):
    """A decoded message with the header fields the link needs."""

    address: int
    sequence: int
    message: object


class StreamDecoder(abc.ABC):
    """Turns arbitrary input bytes into packets; never raises; counts what it drops."""

    @abc.abstractmethod
    def feed(self, data: bytes) -> List[Packet]:
        """All packets completed by ``data``, in order."""

    @abc.abstractmethod
    def error_counts(self) -> Dict[str, int]:
        """Dropped frames and sequence gaps by kind."""

    def versions_seen(self) -> Dict[int, int]:
        """Protocol versions of frames dropped for their version (for a clear handshake error)."""
        return {}

    def reset_sequences(self) -> None:
        """Forget sequence history (the peer restarted)."""


class Codec(abc.ABC):
    @abc.abstractmethod
    def encode(self, address: int, sequence: int, message: object) -> bytes:
        """The bytes on the wire for ``message``; raises ValueError for a message it cannot carry."""

    @abc.abstractmethod
    def decoder(self) -> StreamDecoder:
        """A fresh stream decoder (one per port and connection)."""


class _CobsCrcDecoder(StreamDecoder):
    def __init__(self, version: int, device_address: Optional[int] = None) -> None:
        self._frames = frames.FrameDecoder(PAYLOAD_SIZES, version, device_address,
                                           int(MsgType.IDENTIFY))

    def feed(self, data: bytes) -> List[Packet]:
        catalogue = CATALOGUE
        return [Packet(f[1], f[3], catalogue[f[2]].unpack(f[4]))  # address, sequence, type, payload
                for f in self._frames.feed(data)]

    def error_counts(self) -> Dict[str, int]:
        return self._frames.errors.as_dict()

    def versions_seen(self) -> Dict[int, int]:
        return dict(self._frames.versions_seen)

    def reset_sequences(self) -> None:
        self._frames.reset_sequences()

    @property
    def frames_decoded(self) -> int:
        return self._frames.frames


class CobsCrcCodec(Codec):
    """docs/protocol.md: COBS bodies, 0x00 delimiters, CRC-16/CCITT-FALSE, fixed payloads."""

    def __init__(self, version: int = frames.PROTOCOL_VERSION) -> None:
        self.version = version

    def encode(self, address: int, sequence: int, message: object) -> bytes:
        msg_type = _TYPE_BYTES.get(type(message))
        if msg_type is None:
            msg_type = int(message.TYPE)  # type: ignore[attr-defined]
        return _encode_frame(address, msg_type, sequence,
                             message.pack(), self.version)  # type: ignore[attr-defined]

    def decoder(self, device_address: Optional[int] = None) -> StreamDecoder:
        """A host's decoder, or with ``device_address`` a device's (its sequence count over the
        frames it accepts: omnid.link.frames.FrameDecoder)."""
        return _CobsCrcDecoder(self.version, device_address)
