"""The message catalogue (docs/protocol.md, "Messages"): layouts, round trips through the codec at
the extremes of every field, the encoder's refusals, and telemetry to SI units."""
import functools
import math
import operator
import struct

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from support import any_message, quad, ticks12, ticks23, triple

from omnid.link import frames
from omnid.link.codec import CobsCrcCodec, Codec, Packet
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
    MessageError,
    MsgType,
)
from omnid.model import sea
from omnid.model.mecanum import MecanumGeometry

CODEC = CobsCrcCodec()
TICKS23_MAX = (1 << 23) - 1
GIMBAL_MAX = (1 << 12) - 1
U16_MAX = 0xFFFF
U32_MAX = 0xFFFFFFFF
I32_MIN, I32_MAX = -(1 << 31), (1 << 31) - 1
F32_MAX = struct.unpack("<f", b"\xff\xff\x7f\x7f")[0]         # 3.4028234663852886e38
F32_MIN_NORMAL = struct.unpack("<f", b"\x00\x00\x80\x00")[0]  # 1.1754943508222875e-38
F32_MIN_SUBNORMAL = struct.unpack("<f", b"\x01\x00\x00\x00")[0]  # 1.401298464324817e-45
RES23 = 2.0 * math.pi / (1 << 23)
RES12 = 2.0 * math.pi / (1 << 12)


def f32(x: float) -> float:
    """The float32 nearest ``x`` (what survives the wire exactly)."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


def round_trip(message, address=0x10, sequence=0x1234):
    wire = CODEC.encode(address, sequence, message)
    decoder = CODEC.decoder()
    packets = decoder.feed(wire)
    assert all(v == 0 for v in decoder.error_counts().values())
    return wire, packets


ALL_DELTA_STATUS = functools.reduce(operator.or_, list(DeltaStatus))
ALL_BASE_STATUS = functools.reduce(operator.or_, list(BaseStatus))

# --- the catalogue against the table in docs/protocol.md ------------------------------------------


def test_type_bytes_and_payload_sizes_match_the_contract():
    assert {int(t): PAYLOAD_SIZES[t] for t in PAYLOAD_SIZES} == {
        0x01: 0, 0x81: 8, 0x10: 0, 0x11: 14, 0x90: 52, 0x20: 0, 0x21: 18, 0xA0: 42}
    assert set(CATALOGUE) == set(MsgType)
    for msg_type, cls in CATALOGUE.items():
        assert cls.TYPE == msg_type


def test_enumerations_match_the_contract():
    assert {m.name: int(m) for m in DeltaStatus} == {
        "BRAKES_ENGAGED": 0x01, "ENCODER_FAULT": 0x02, "TORQUE_LIMIT": 0x04, "WATCHDOG": 0x08,
        "HOLDING": 0x10, "TORQUE_ACTIVE": 0x20, "COMMAND_REJECTED": 0x40,
        "RELAXED": 0x80}
    assert {m.name: int(m) for m in BaseStatus} == {
        "STOPPED": 0x01, "WATCHDOG": 0x02, "MOTOR_FAULT": 0x04, "ENCODER_FAULT": 0x08,
        "SPEED_LIMIT": 0x10, "COMMAND_REJECTED": 0x40}
    assert [int(m) for m in DeltaMode] == [0, 1, 2, 3]
    assert [int(m) for m in BaseCommandKind] == [0, 1, 2]
    assert int(CommandFlags.RELEASE_BRAKES) == 1
    assert (int(DeviceKind.DELTA), int(DeviceKind.BASE)) == (1, 2)


def test_delta_telemetry_is_the_longest_frame_at_61_bytes():
    msg = DeltaTelemetry((1, 2, 3), (4, 5, 6), (7, 8, 9), (0.5, 0.25, 1.0), 0, 0, 0)
    assert len(CODEC.encode(0x10, 0, msg)) == 61
    assert max(PAYLOAD_SIZES.values()) == PAYLOAD_SIZES[MsgType.DELTA_TELEMETRY] == 52


def test_delta_telemetry_payload_layout():
    msg = DeltaTelemetry((1, 2, 3), (4, 5, 6), (7, 8, 9), (0.5, -0.25, 2.0), 0x0102, 0x0304,
                         0x05060708, 0x090A)
    payload = msg.pack()
    assert payload == struct.pack("<3I3I3H3fHHIH", 1, 2, 3, 4, 5, 6, 7, 8, 9, 0.5, -0.25, 2.0,
                                  0x0102, 0x0304, 0x05060708, 0x090A)
    assert payload[:4] == b"\x01\x00\x00\x00"  # little-endian
    assert payload[-6:] == b"\x08\x07\x06\x05\x0a\x09"


# --- round trips ---------------------------------------------------------------------------------

FLOATS = [0.0, -0.0, 1.0, -1.0, 9.0, -9.0, f32(0.1), f32(-math.pi), F32_MAX, -F32_MAX,
          F32_MIN_NORMAL, -F32_MIN_NORMAL, F32_MIN_SUBNORMAL, -F32_MIN_SUBNORMAL, 2.0 ** 100,
          -(2.0 ** -100)]

EXTREME_MESSAGES = [
    Identify(),
    DeltaPoll(),
    BasePoll(),
    Identity(0, 0, 0, 0),
    Identity(DeviceKind.DELTA, 1, 0x0102, 123456789),
    Identity(0xFF, 0xFF, U16_MAX, U32_MAX),
    DeltaCommand(DeltaMode.BRAKE),
    DeltaCommand(DeltaMode.TORQUE, (9.0, -9.0, f32(0.1)), CommandFlags.RELEASE_BRAKES),
    DeltaCommand(0xFF, (F32_MAX, -F32_MAX, F32_MIN_SUBNORMAL), 0xFF),
    DeltaCommand(DeltaMode.HOLD, (-0.0, F32_MIN_NORMAL, -F32_MIN_SUBNORMAL), 0),
    DeltaTelemetry((0, 0, 0), (0, 0, 0), (0, 0, 0), (0.0, 0.0, 0.0), 0, 0, 0),
    DeltaTelemetry((TICKS23_MAX,) * 3, (TICKS23_MAX,) * 3, (GIMBAL_MAX,) * 3,
                   (F32_MAX, -F32_MAX, F32_MIN_SUBNORMAL), U16_MAX, U16_MAX, U32_MAX),
    DeltaTelemetry((0, TICKS23_MAX, 1), (TICKS23_MAX, 0, 1 << 22), (0, GIMBAL_MAX, 2048),
                   (f32(1.1), -2.0 ** 100, 2.0 ** -100), 0x7F, 0x8000, 1 << 31),
    BaseCommand(BaseCommandKind.STOP),
    BaseCommand.twist(f32(0.3), f32(-0.2), f32(1.5), CommandFlags.RELEASE_BRAKES),
    BaseCommand(0xFF, (F32_MAX, -F32_MAX, F32_MIN_NORMAL, -F32_MIN_SUBNORMAL), 0xFF),
    BaseTelemetry((0, 0, 0, 0), (0.0, 0.0, 0.0, 0.0), 0, 0, 0),
    BaseTelemetry((I32_MIN, I32_MAX, -1, 1), (F32_MAX, -F32_MAX, F32_MIN_SUBNORMAL, -0.0),
                  U16_MAX, U16_MAX, U32_MAX),
]


@pytest.mark.parametrize("message", EXTREME_MESSAGES, ids=lambda m: type(m).__name__)
@pytest.mark.parametrize("address, sequence", [(0x10, 0), (0x20, 0xFFFF), (0xFF, 0x8000), (0, 1)])
def test_every_message_round_trips_at_its_extremes(message, address, sequence):
    wire, packets = round_trip(message, address, sequence)
    assert packets == [Packet(address, sequence, message)]
    assert len(wire) == PAYLOAD_SIZES[message.TYPE] + frames.OVERHEAD + 2


def test_every_type_in_the_catalogue_is_covered():
    assert {type(m) for m in EXTREME_MESSAGES} == set(CATALOGUE.values())


@pytest.mark.parametrize("value", FLOATS)
def test_float_fields_survive_exactly(value):
    (packet,) = round_trip(DeltaCommand(DeltaMode.TORQUE, (value, value, value)))[1]
    assert packet.message.torques == (value,) * 3
    signs = [math.copysign(1.0, t) for t in packet.message.torques]
    assert signs == [math.copysign(1.0, value)] * 3
    (packet,) = round_trip(BaseTelemetry((0,) * 4, (value,) * 4, 0, 0, 0))[1]
    assert packet.message.wheel_speeds == (value,) * 4


def test_a_float_beyond_f32_precision_arrives_rounded_to_f32():
    (packet,) = round_trip(DeltaCommand(DeltaMode.TORQUE, (0.1, 1.0 / 3.0, math.pi)))[1]
    assert packet.message.torques == (f32(0.1), f32(1.0 / 3.0), f32(math.pi))


@given(any_message, st.integers(0, 255), st.integers(0, U16_MAX))
def test_any_message_round_trips(message, address, sequence):
    assert round_trip(message, address, sequence)[1] == [Packet(address, sequence, message)]
    assert type(message).unpack(message.pack()) == message


@pytest.mark.parametrize("bit", list(DeltaStatus) + [ALL_DELTA_STATUS], ids=str)
def test_delta_status_bits_round_trip(bit):
    msg = DeltaTelemetry((0, 0, 0), (0, 0, 0), (0, 0, 0), (0.0, 0.0, 0.0), int(bit), 0, 0)
    (packet,) = round_trip(msg)[1]
    assert packet.message.status == int(bit)
    status = packet.message.to_state().status
    assert isinstance(status, DeltaStatus) and status == bit
    for other in DeltaStatus:
        assert bool(status & other) == bool(int(bit) & int(other))


@pytest.mark.parametrize("bit", list(BaseStatus) + [ALL_BASE_STATUS], ids=str)
def test_base_status_bits_round_trip(bit):
    msg = BaseTelemetry((0, 0, 0, 0), (0.0, 0.0, 0.0, 0.0), int(bit), 0, 0)
    (packet,) = round_trip(msg)[1]
    assert packet.message.status == int(bit)
    status = packet.message.to_state(MecanumGeometry(0.05, 0.2, 0.25)).status
    assert isinstance(status, BaseStatus) and status == bit
    for other in BaseStatus:
        assert bool(status & other) == bool(int(bit) & int(other))


def test_all_status_bits_together():
    assert int(ALL_DELTA_STATUS) == 0xFF and int(ALL_BASE_STATUS) == 0x5F


def test_status_bits_outside_the_table_do_not_break_to_state():
    msg = DeltaTelemetry((0, 0, 0), (0, 0, 0), (0, 0, 0), (0.0, 0.0, 0.0), U16_MAX, 0, 0)
    assert int(round_trip(msg)[1][0].message.to_state().status) == U16_MAX


# --- the encoder's refusals ----------------------------------------------------------------------

def _delta(**kw):
    args = dict(proximal_ticks=(0, 0, 0), actuator_ticks=(0, 0, 0), gimbal_ticks=(0, 0, 0),
                joint_torques=(0.0, 0.0, 0.0), status=0, applied_sequence=0, firmware_time_us=0)
    args.update(kw)
    return DeltaTelemetry(**args)


def _base(**kw):
    args = dict(wheel_ticks=(0, 0, 0, 0), wheel_speeds=(0.0, 0.0, 0.0, 0.0), status=0,
                applied_sequence=0, firmware_time_us=0)
    args.update(kw)
    return BaseTelemetry(**args)


NAN, INF = float("nan"), float("inf")

OUT_OF_RANGE = [
    (Identity(256, 1, 0, 0), r"device_kind: expected 0\.\.255, got 256"),
    (Identity(1, -1, 0, 0), r"protocol_version: expected 0\.\.255, got -1"),
    (Identity(1, 1, U16_MAX + 1, 0), r"firmware_version: expected 0\.\.65535, got 65536"),
    (Identity(1, 1, 0, U32_MAX + 1), r"serial_number: expected 0\.\.4294967295, got 4294967296"),
    (DeltaCommand(256), r"mode: expected 0\.\.255, got 256"),
    (DeltaCommand(-1), r"mode: expected 0\.\.255, got -1"),
    (DeltaCommand(1, flags=256), r"flags: expected 0\.\.255, got 256"),
    (DeltaCommand(1, (NAN, 0.0, 0.0)), r"torques: expected 3 finite numbers"),
    (DeltaCommand(1, (0.0, INF, 0.0)), r"torques: expected 3 finite numbers"),
    (DeltaCommand(1, (0.0, 0.0, -INF)), r"torques: expected 3 finite numbers"),
    (DeltaCommand(1, (0.0, 0.0)), r"torques: expected 3 finite numbers"),  # type: ignore[arg-type]
    (DeltaCommand(1, (0.0,) * 4), r"torques: expected 3 finite numbers"),  # type: ignore[arg-type]
    (_delta(proximal_ticks=(0, TICKS23_MAX + 1, 0)), r"proximal_ticks: expected 0\.\.8388607, "
                                                      r"got 8388608"),
    (_delta(proximal_ticks=(-1, 0, 0)), r"proximal_ticks: expected 0\.\.8388607, got -1"),
    (_delta(actuator_ticks=(0, 0, TICKS23_MAX + 1)), r"actuator_ticks: expected 0\.\.8388607"),
    (_delta(actuator_ticks=(-1, 0, 0)), r"actuator_ticks: expected 0\.\.8388607, got -1"),
    (_delta(gimbal_ticks=(GIMBAL_MAX + 1, 0, 0)), r"gimbal_ticks: expected 0\.\.4095, got 4096"),
    (_delta(gimbal_ticks=(0, -1, 0)), r"gimbal_ticks: expected 0\.\.4095, got -1"),
    (_delta(joint_torques=(0.0, NAN, 0.0)), r"joint_torques: expected 3 finite numbers"),
    (_delta(joint_torques=(INF, 0.0, 0.0)), r"joint_torques: expected 3 finite numbers"),
    (_delta(status=U16_MAX + 1), r"status: expected 0\.\.65535, got 65536"),
    (_delta(status=-1), r"status: expected 0\.\.65535, got -1"),
    (_delta(applied_sequence=U16_MAX + 1), r"applied_sequence: expected 0\.\.65535, got 65536"),
    (_delta(firmware_time_us=U32_MAX + 1), r"firmware_time_us: expected 0\.\.4294967295"),
    (_delta(firmware_time_us=-1), r"firmware_time_us: expected 0\.\.4294967295, got -1"),
    (BaseCommand(256), r"kind: expected 0\.\.255, got 256"),
    (BaseCommand(1, flags=-1), r"flags: expected 0\.\.255, got -1"),
    (BaseCommand(2, (0.0, 0.0, NAN, 0.0)), r"values: expected 4 finite numbers"),
    (BaseCommand(2, (0.0, 0.0, 0.0, -INF)), r"values: expected 4 finite numbers"),
    (BaseCommand(2, (0.0,) * 3), r"values: expected 4 finite numbers"),  # type: ignore[arg-type]
    (BaseCommand.twist(NAN, 0.0, 0.0), r"values: expected 4 finite numbers"),
    (_base(wheel_ticks=(I32_MAX + 1, 0, 0, 0)), r"wheel_ticks: expected signed 32-bit counts, "
                                                r"got 2147483648"),
    (_base(wheel_ticks=(0, 0, 0, I32_MIN - 1)), r"wheel_ticks: expected signed 32-bit counts, "
                                                r"got -2147483649"),
    (_base(wheel_speeds=(0.0, INF, 0.0, 0.0)), r"wheel_speeds: expected 4 finite numbers"),
    (_base(wheel_speeds=(NAN, 0.0, 0.0, 0.0)), r"wheel_speeds: expected 4 finite numbers"),
    (_base(status=U16_MAX + 1), r"status: expected 0\.\.65535, got 65536"),
    (_base(applied_sequence=-1), r"applied_sequence: expected 0\.\.65535, got -1"),
    (_base(firmware_time_us=U32_MAX + 1), r"firmware_time_us: expected 0\.\.4294967295"),
]


@pytest.mark.parametrize("message, match", OUT_OF_RANGE,
                         ids=lambda v: type(v).__name__ if not isinstance(v, str) else "")
def test_encoder_refuses_what_the_protocol_cannot_carry(message, match):
    with pytest.raises(MessageError, match=match):
        message.pack()
    with pytest.raises(MessageError, match=match):
        CODEC.encode(0x10, 0, message)


def test_message_error_is_the_value_error_the_codec_promises():
    assert issubclass(MessageError, ValueError)
    assert issubclass(CobsCrcCodec, Codec)


@pytest.mark.parametrize("message", [
    DeltaCommand(DeltaMode.TORQUE, (1e39, 0.0, 0.0)),
    BaseCommand(BaseCommandKind.WHEEL_SPEEDS, (0.0, 0.0, 0.0, -1e39)),
    _delta(joint_torques=(0.0, 1e300, 0.0)),
], ids=["DeltaCommand", "BaseCommand", "DeltaTelemetry"])
def test_encoder_refuses_a_float_beyond_f32(message):
    with pytest.raises(MessageError, match="finite"):
        message.pack()


@pytest.mark.parametrize("message", [
    Identity(1, 1, INF, 0),  # type: ignore[arg-type]
    _delta(status=NAN),
    _base(wheel_ticks=(INF, 0, 0, 0)),
], ids=["Identity-inf", "DeltaTelemetry-nan", "BaseTelemetry-inf"])
def test_encoder_refuses_a_non_finite_integer_field(message):
    with pytest.raises(MessageError, match="expected"):
        message.pack()


# --- Identity ------------------------------------------------------------------------------------

def test_identity_describe():
    assert Identity(DeviceKind.DELTA, 1, 0x0102, 42).describe() == (
        "delta controller, protocol 1, firmware 1.2, serial 42")
    assert Identity(DeviceKind.BASE, 1, 0xFF00, U32_MAX).describe() == (
        "base controller, protocol 1, firmware 255.0, serial 4294967295")
    assert Identity(7, 2, 0, 0).describe().startswith(
        "unknown device kind 7 controller, protocol 2")


def test_base_command_twist():
    cmd = BaseCommand.twist(0.5, -0.25, 1.0, CommandFlags.RELEASE_BRAKES)
    assert cmd == BaseCommand(BaseCommandKind.TWIST, (0.5, -0.25, 1.0, 0.0), 1)


# --- DeltaTelemetry.to_state ----------------------------------------------------------------------

def _wrap(counts: int, bits: int) -> int:
    half = 1 << (bits - 1)
    return (counts + half) % (1 << bits) - half


def _check_state(msg: DeltaTelemetry, cal: DeltaCalibration) -> None:
    state = msg.to_state(cal)
    k = cal.spring.stiffness
    for i in range(3):
        for got, ticks, zero, bits, res in (
                (state.proximal_angles[i], msg.proximal_ticks[i], cal.proximal_zero[i], 23, RES23),
                (state.actuator_angles[i], msg.actuator_ticks[i], cal.actuator_zero[i], 23, RES23),
                (state.gimbal_angles[i], msg.gimbal_ticks[i], cal.gimbal_zero[i], 12, RES12)):
            assert -math.pi <= got < math.pi
            assert abs(got - _wrap(ticks - zero, bits) * res) <= res  # within one count
        # The spring deflection from the tick difference, relative to the relaxed calibration.
        counts = _wrap(msg.actuator_ticks[i] - msg.proximal_ticks[i]
                       - (cal.actuator_zero[i] - cal.proximal_zero[i]), 23)
        tau = state.spring_torques[i]
        assert round(tau / (k * RES23)) == counts  # exact to the count
        assert tau == pytest.approx(counts * k * RES23, rel=1e-12, abs=1e-15)
    np.testing.assert_array_equal(state.joint_torques, msg.joint_torques)
    assert state.applied_sequence == msg.applied_sequence
    assert state.firmware_time == pytest.approx(msg.firmware_time_us * 1e-6, rel=1e-15)


@given(triple(ticks23), triple(ticks23), triple(ticks12), triple(ticks23), triple(ticks23),
       triple(ticks12))
def test_delta_to_state_with_any_calibration(prox, act, gim, prox_zero, act_zero, gim_zero):
    msg = DeltaTelemetry(prox, act, gim, (0.5, -0.5, 0.0), 0, 9, 1000)
    _check_state(msg, DeltaCalibration(prox_zero, act_zero, gim_zero))


@given(triple(ticks23), triple(ticks23), triple(ticks12), triple(ticks23), triple(ticks23),
       triple(ticks12))
def test_to_state_is_the_model_s_conversion_bit_for_bit(prox, act, gim, prox_zero, act_zero,
                                                         gim_zero):
    """Issue 20: ticks -> radians is one formula (omnid.model.sea); the link's telemetry gives
    exactly what the model's array functions give, not an approximation of them."""
    cal = DeltaCalibration(prox_zero, act_zero, gim_zero)
    state = DeltaTelemetry(prox, act, gim, (0.0, 0.0, 0.0), 0, 0, 0).to_state(cal)
    bits = cal.spring.encoder_bits
    np.testing.assert_array_equal(state.proximal_angles, sea.ticks_to_radians(prox, bits, prox_zero))
    np.testing.assert_array_equal(state.actuator_angles, sea.ticks_to_radians(act, bits, act_zero))
    np.testing.assert_array_equal(state.gimbal_angles, sea.ticks_to_radians(gim, 12, gim_zero))
    zero = np.subtract(act_zero, prox_zero)
    np.testing.assert_array_equal(state.spring_torques,
                                  sea.spring_torque_from_ticks(cal.spring, act, prox, zero))
    assert list(state.proximal_angles) == sea.ticks_to_radians3(prox, bits, prox_zero)


@given(triple(ticks23), triple(st.integers(-5000, 5000)), triple(ticks23))
def test_spring_torque_is_exact_near_the_rollover(prox, deflection, prox_zero):
    # The spring is relaxed at the calibration (actuator_zero == proximal_zero); a deflection of
    # d counts reads k d 2 pi / 2^23 however the two encoders straddle 2^23 - 1 -> 0.
    act = tuple((p + d) % (1 << 23) for p, d in zip(prox, deflection))
    msg = DeltaTelemetry(prox, act, (0, 0, 0), (0.0, 0.0, 0.0), 0, 0, 0)
    tau = msg.to_state(DeltaCalibration(prox_zero, prox_zero, (0, 0, 0))).spring_torques
    for got, d in zip(tau, deflection):
        assert round(got / sea.SeaParameters().torque_resolution) == d


def test_roll_over_proximal_near_max_actuator_just_past_zero():
    msg = DeltaTelemetry((TICKS23_MAX, TICKS23_MAX - 2, TICKS23_MAX - 1000), (0, 2, 5),
                         (GIMBAL_MAX, 0, 1), (0.0, 0.0, 0.0), 0, 0, 0)
    state = msg.to_state()
    res = sea.SeaParameters().torque_resolution  # 60.1 * 2 pi / 2^23, about 45 uNm
    np.testing.assert_allclose(state.spring_torques, [1 * res, 5 * res, 1006 * res], rtol=1e-12)
    np.testing.assert_allclose(state.proximal_angles, [-RES23, -3 * RES23, -1001 * RES23],
                               rtol=1e-12)
    np.testing.assert_allclose(state.actuator_angles, [0.0, 2 * RES23, 5 * RES23], atol=1e-15)
    np.testing.assert_allclose(state.gimbal_angles, [-RES12, 0.0, RES12], atol=1e-15)
    # and with calibrated zeros on the far side of the roll-over too
    cal = DeltaCalibration(proximal_zero=(10, 10, 10), actuator_zero=(TICKS23_MAX,) * 3)
    _check_state(msg, cal)
    # zero deflection = actuator_zero - proximal_zero = -11 counts (wrapped)
    np.testing.assert_allclose(msg.to_state(cal).spring_torques,
                               [12 * res, 16 * res, 1017 * res], rtol=1e-12)


def test_to_state_uses_the_calibrated_stiffness():
    msg = DeltaTelemetry((0, 0, 0), (1, -1 % (1 << 23), 100), (0, 0, 0), (0.0, 0.0, 0.0), 0, 0, 0)
    cal = DeltaCalibration(spring=sea.SeaParameters(stiffness=100.0))
    np.testing.assert_allclose(msg.to_state(cal).spring_torques,
                               [100.0 * RES23, -100.0 * RES23, 100 * 100.0 * RES23], rtol=1e-12)
    _check_state(msg, cal)


def test_to_state_fields():
    msg = DeltaTelemetry((0, 0, 0), (0, 0, 0), (1024, 2048, 3072), (1.5, -2.5, 0.25),
                         int(DeltaStatus.HOLDING | DeltaStatus.TORQUE_LIMIT), 77, U32_MAX)
    state = msg.to_state()
    np.testing.assert_allclose(state.gimbal_angles, [math.pi / 2, -math.pi, -math.pi / 2])
    np.testing.assert_array_equal(state.joint_torques, [1.5, -2.5, 0.25])
    assert state.status == DeltaStatus.HOLDING | DeltaStatus.TORQUE_LIMIT
    assert state.applied_sequence == 77
    assert state.firmware_time == pytest.approx(4294.967295)


def test_to_state_refuses_ticks_beyond_the_encoder():
    # The u32 field can carry 2^23 from a misbehaving firmware: the CRC passes, to_state refuses.
    payload = struct.pack("<3I3I3H3fHHIH", 1 << 23, 0, 0, 0, 0, 0, 0, 0, 0, 0.0, 0.0, 0.0, 0, 0, 0,
                          0)
    msg = DeltaTelemetry.unpack(payload)
    with pytest.raises(sea.EncoderError, match=r"encoder ticks: expected 0 <= ticks < 2\*\*23"):
        msg.to_state()
    gimbal = DeltaTelemetry.unpack(struct.pack("<3I3I3H3fHHIH", 0, 0, 0, 0, 0, 0, 4096, 0, 0,
                                               0.0, 0.0, 0.0, 0, 0, 0, 0))
    with pytest.raises(sea.EncoderError, match=r"encoder ticks: expected 0 <= ticks < 2\*\*12"):
        gimbal.to_state()


# --- BaseTelemetry.to_state ----------------------------------------------------------------------

def test_base_to_state_wheel_angles():
    geom = MecanumGeometry(0.05, 0.2, 0.25, encoder_ticks_per_rev=4096)
    msg = BaseTelemetry((0, 4096, -2048, 1), (1.0, -2.0, 0.5, 0.0),
                        int(BaseStatus.SPEED_LIMIT), 5, 2000000)
    state = msg.to_state(geom)
    np.testing.assert_allclose(state.wheel_angles, [0.0, 2 * math.pi, -math.pi, RES12],
                               rtol=1e-15, atol=0)
    np.testing.assert_array_equal(state.wheel_speeds, [1.0, -2.0, 0.5, 0.0])
    assert state.wheel_ticks == (0, 4096, -2048, 1)
    assert state.status == BaseStatus.SPEED_LIMIT
    assert state.applied_sequence == 5 and state.firmware_time == pytest.approx(2.0)


@given(quad(st.integers(I32_MIN, I32_MAX)), st.integers(1, 1 << 20))
def test_base_to_state_at_any_count(ticks, per_rev):
    geom = MecanumGeometry(0.05, 0.2, 0.25, encoder_ticks_per_rev=per_rev)
    (packet,) = round_trip(BaseTelemetry(ticks, (0.0,) * 4, 0, 0, 0))[1]
    state = packet.message.to_state(geom)
    assert state.wheel_ticks == ticks
    for got, t in zip(state.wheel_angles, ticks):
        assert got == pytest.approx(t * 2 * math.pi / per_rev, rel=1e-15, abs=0)
