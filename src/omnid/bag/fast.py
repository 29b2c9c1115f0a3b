"""Fast readers of the per-tick records a replay reads most (thousands per robot per minute):
omnid/DeltaRawTelemetry, omnid/DeltaCommandRecord, omnid/LinkRecord, omnid/BaseTickRecord and
geometry_msgs/Twist,
straight from their ROS 1 serialisation with ``struct`` (little-endian; strings as a uint32
length and bytes; fixed arrays inline).  rosbags' general deserialiser builds a dataclass with
numpy arrays per message, which made reading the bag half of a replay's time.

Each reader returns a small object with the message's field names (arrays as tuples of floats
or ints).  The layouts follow msg/*.msg; test/bag/test_fast.py checks every reader against
rosbags' deserialisation of the same bytes, field by field, so a changed .msg file that is not
changed here fails there (and the md5sum check of omnid.analysis.replay refuses an old bag).
"""
import struct
from typing import Any, Callable, Dict, Tuple

from omnid.control.arm_controller import TERMS

_U32 = struct.Struct("<I")
_HEADER = struct.Struct("<III")  # seq, stamp.sec, stamp.nsec; frame_id follows


class Record:
    """Attributes named as the message's fields."""

    def __init__(self, **fields: Any) -> None:
        self.__dict__.update(fields)


def _string(buf: bytes, pos: int) -> Tuple[str, int]:
    (n,) = _U32.unpack_from(buf, pos)
    pos += 4
    return buf[pos:pos + n].decode("utf-8"), pos + n


def _skip_header(buf: bytes) -> int:
    (n,) = _U32.unpack_from(buf, 12)
    return 16 + n


_RAW = struct.Struct("<3I3I3H3fHIIII")


def raw_telemetry(buf: bytes) -> Record:
    v = _RAW.unpack_from(buf, _skip_header(buf))
    return Record(proximal_ticks=v[0:3], actuator_ticks=v[3:6], gimbal_ticks=v[6:9],
                  joint_torques=v[9:12], status=v[12], applied_sequence=v[13],
                  firmware_time_us=v[14], poll_sequence=v[15], tick=v[16])


_CMD_A = struct.Struct("<3d?3d")
_CMD_B = struct.Struct("<II18d")


def command_record(buf: bytes) -> Record:
    mode, pos = _string(buf, _skip_header(buf))
    a = _CMD_A.unpack_from(buf, pos)
    reason, pos = _string(buf, pos + _CMD_A.size)
    b = _CMD_B.unpack_from(buf, pos)
    fields = {"mode": mode, "torques": a[0:3], "release_brakes": a[3], "f_com": a[4:7],
              "reason": reason, "sequence": b[0], "tick": b[1]}
    for k, name in enumerate(TERMS):
        fields[name] = b[2 + 3 * k:5 + 3 * k]
    return Record(**fields)


_LINK_A = struct.Struct("<IH")
_LINK_B = struct.Struct("<Id?d")


def link_record(buf: bytes) -> Record:
    state, pos = _string(buf, _skip_header(buf))
    missed, attempts = _LINK_A.unpack_from(buf, pos)
    error, pos = _string(buf, pos + _LINK_A.size)
    tick, tick_time, fresh, age = _LINK_B.unpack_from(buf, pos)
    return Record(state=state, missed_ticks=missed, attempts=attempts, error=error, tick=tick,
                  tick_time=tick_time, fresh=fresh, telemetry_age=age)


_BASE_A = struct.Struct("<Id")
_BASE_B = struct.Struct("<?d3d??d3d3d3d3d")
_BASE_C = struct.Struct("<d?d3d")


def base_tick_record(buf: bytes) -> Record:
    pos = _skip_header(buf)
    tick, tick_time = _BASE_A.unpack_from(buf, pos)
    link_state, pos = _string(buf, pos + _BASE_A.size)
    fresh = buf[pos] != 0
    source, pos = _string(buf, pos + 1)
    b = _BASE_B.unpack_from(buf, pos)
    reason, pos = _string(buf, pos + _BASE_B.size)
    arm_mode, pos = _string(buf, pos)
    c = _BASE_C.unpack_from(buf, pos)
    teleop_status, _ = _string(buf, pos + _BASE_C.size)
    return Record(tick=tick, tick_time=tick_time, link_state=link_state, fresh=fresh,
                  source=source, has_wrist=b[0], wrist_time=b[1], wrist=b[2:5], compliant=b[5],
                  has_cmd_vel=b[6], cmd_vel_time=b[7], cmd_vel=b[8:11], pose=b[11:14],
                  odom_twist=b[14:17], twist=b[17:20], reason=reason, arm_mode=arm_mode,
                  arm_load=c[0], has_teleop=c[1], teleop_time=c[2], teleop=c[3:6],
                  teleop_status=teleop_status)


_TWIST = struct.Struct("<6d")


def twist(buf: bytes) -> Record:
    v = _TWIST.unpack_from(buf, 0)
    return Record(linear=Record(x=v[0], y=v[1], z=v[2]), angular=Record(x=v[3], y=v[4], z=v[5]))


READERS = {
    "omnid/msg/DeltaRawTelemetry": raw_telemetry,
    "omnid/msg/DeltaCommandRecord": command_record,
    "omnid/msg/LinkRecord": link_record,
    "omnid/msg/BaseTickRecord": base_tick_record,
    "geometry_msgs/msg/Twist": twist,
}  # type: Dict[str, Callable[[bytes], Record]]
"""rosbags type name -> reader."""
