#include "omnid_proto/messages.h"

#include <string.h>

#include "omnid_proto/crc16.h"

/* The wire carries IEEE-754 binary32; the library copies float bits through uint32_t. */
typedef char omnid_float_is_32_bits[(sizeof(float) == 4u) ? 1 : -1];

int omnid_payload_size(uint8_t type)
{
    switch (type) {
    case OMNID_TYPE_IDENTIFY: return (int)OMNID_IDENTIFY_SIZE;
    case OMNID_TYPE_IDENTITY: return (int)OMNID_IDENTITY_SIZE;
    case OMNID_TYPE_DELTA_POLL: return (int)OMNID_DELTA_POLL_SIZE;
    case OMNID_TYPE_DELTA_COMMAND: return (int)OMNID_DELTA_COMMAND_SIZE;
    case OMNID_TYPE_DELTA_TELEMETRY: return (int)OMNID_DELTA_TELEMETRY_SIZE;
    case OMNID_TYPE_BASE_POLL: return (int)OMNID_BASE_POLL_SIZE;
    case OMNID_TYPE_BASE_COMMAND: return (int)OMNID_BASE_COMMAND_SIZE;
    case OMNID_TYPE_BASE_TELEMETRY: return (int)OMNID_BASE_TELEMETRY_SIZE;
    default: return -1;
    }
}

void omnid_put_u16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)(v & 0xFFu);
    p[1] = (uint8_t)(v >> 8);
}

void omnid_put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v & 0xFFu);
    p[1] = (uint8_t)((v >> 8) & 0xFFu);
    p[2] = (uint8_t)((v >> 16) & 0xFFu);
    p[3] = (uint8_t)(v >> 24);
}

void omnid_put_i32(uint8_t *p, int32_t v)
{
    omnid_put_u32(p, (uint32_t)v); /* two's complement by definition of the conversion */
}

void omnid_put_f32(uint8_t *p, float v)
{
    uint32_t bits;
    memcpy(&bits, &v, sizeof bits);
    omnid_put_u32(p, bits);
}

uint16_t omnid_get_u16(const uint8_t *p)
{
    return (uint16_t)(p[0] | (uint16_t)(p[1] << 8));
}

uint32_t omnid_get_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

int32_t omnid_get_i32(const uint8_t *p)
{
    const uint32_t u = omnid_get_u32(p);
    if (u <= 0x7FFFFFFFu) {
        return (int32_t)u;
    }
    return (int32_t)(-(int32_t)(~u) - 1); /* no implementation-defined conversion */
}

float omnid_get_f32(const uint8_t *p)
{
    const uint32_t bits = omnid_get_u32(p);
    float v;
    memcpy(&v, &bits, sizeof v);
    return v;
}

void omnid_pack_identity(const omnid_identity *m, uint8_t *p)
{
    p[0] = m->device_kind;
    p[1] = m->protocol_version;
    omnid_put_u16(p + 2, m->firmware_version);
    omnid_put_u32(p + 4, m->serial_number);
}

void omnid_unpack_identity(const uint8_t *p, omnid_identity *m)
{
    m->device_kind = p[0];
    m->protocol_version = p[1];
    m->firmware_version = omnid_get_u16(p + 2);
    m->serial_number = omnid_get_u32(p + 4);
}

void omnid_pack_delta_command(const omnid_delta_command *m, uint8_t *p)
{
    unsigned i;
    p[0] = m->mode;
    p[1] = m->flags;
    for (i = 0; i < 3u; ++i) {
        omnid_put_f32(p + 2u + 4u * i, m->torque[i]);
    }
}

void omnid_unpack_delta_command(const uint8_t *p, omnid_delta_command *m)
{
    unsigned i;
    m->mode = p[0];
    m->flags = p[1];
    for (i = 0; i < 3u; ++i) {
        m->torque[i] = omnid_get_f32(p + 2u + 4u * i);
    }
}

/* DELTA_TELEMETRY offsets */
#define DT_PROXIMAL 0u
#define DT_ACTUATOR 12u
#define DT_GIMBAL 24u
#define DT_TORQUE 30u
#define DT_STATUS 42u
#define DT_APPLIED 44u
#define DT_TIME 46u
#define DT_POLL 50u

void omnid_pack_delta_telemetry(const omnid_delta_telemetry *m, uint8_t *p)
{
    unsigned i;
    for (i = 0; i < 3u; ++i) {
        omnid_put_u32(p + DT_PROXIMAL + 4u * i, m->proximal_ticks[i]);
        omnid_put_u32(p + DT_ACTUATOR + 4u * i, m->actuator_ticks[i]);
        omnid_put_u16(p + DT_GIMBAL + 2u * i, m->gimbal_ticks[i]);
        omnid_put_f32(p + DT_TORQUE + 4u * i, m->joint_torque[i]);
    }
    omnid_put_u16(p + DT_STATUS, m->status);
    omnid_put_u16(p + DT_APPLIED, m->applied_sequence);
    omnid_put_u32(p + DT_TIME, m->firmware_time_us);
    omnid_put_u16(p + DT_POLL, m->poll_sequence);
}

void omnid_unpack_delta_telemetry(const uint8_t *p, omnid_delta_telemetry *m)
{
    unsigned i;
    for (i = 0; i < 3u; ++i) {
        m->proximal_ticks[i] = omnid_get_u32(p + DT_PROXIMAL + 4u * i);
        m->actuator_ticks[i] = omnid_get_u32(p + DT_ACTUATOR + 4u * i);
        m->gimbal_ticks[i] = omnid_get_u16(p + DT_GIMBAL + 2u * i);
        m->joint_torque[i] = omnid_get_f32(p + DT_TORQUE + 4u * i);
    }
    m->status = omnid_get_u16(p + DT_STATUS);
    m->applied_sequence = omnid_get_u16(p + DT_APPLIED);
    m->firmware_time_us = omnid_get_u32(p + DT_TIME);
    m->poll_sequence = omnid_get_u16(p + DT_POLL);
}

void omnid_pack_base_command(const omnid_base_command *m, uint8_t *p)
{
    unsigned i;
    p[0] = m->kind;
    p[1] = m->flags;
    for (i = 0; i < 4u; ++i) {
        omnid_put_f32(p + 2u + 4u * i, m->value[i]);
    }
}

void omnid_unpack_base_command(const uint8_t *p, omnid_base_command *m)
{
    unsigned i;
    m->kind = p[0];
    m->flags = p[1];
    for (i = 0; i < 4u; ++i) {
        m->value[i] = omnid_get_f32(p + 2u + 4u * i);
    }
}

/* BASE_TELEMETRY offsets */
#define BT_TICKS 0u
#define BT_SPEED 16u
#define BT_STATUS 32u
#define BT_APPLIED 34u
#define BT_TIME 36u
#define BT_POLL 40u

void omnid_pack_base_telemetry(const omnid_base_telemetry *m, uint8_t *p)
{
    unsigned i;
    for (i = 0; i < 4u; ++i) {
        omnid_put_i32(p + BT_TICKS + 4u * i, m->wheel_ticks[i]);
        omnid_put_f32(p + BT_SPEED + 4u * i, m->wheel_speed[i]);
    }
    omnid_put_u16(p + BT_STATUS, m->status);
    omnid_put_u16(p + BT_APPLIED, m->applied_sequence);
    omnid_put_u32(p + BT_TIME, m->firmware_time_us);
    omnid_put_u16(p + BT_POLL, m->poll_sequence);
}

void omnid_unpack_base_telemetry(const uint8_t *p, omnid_base_telemetry *m)
{
    unsigned i;
    for (i = 0; i < 4u; ++i) {
        m->wheel_ticks[i] = omnid_get_i32(p + BT_TICKS + 4u * i);
        m->wheel_speed[i] = omnid_get_f32(p + BT_SPEED + 4u * i);
    }
    m->status = omnid_get_u16(p + BT_STATUS);
    m->applied_sequence = omnid_get_u16(p + BT_APPLIED);
    m->firmware_time_us = omnid_get_u32(p + BT_TIME);
    m->poll_sequence = omnid_get_u16(p + BT_POLL);
}

size_t omnid_frame_finish(uint8_t *out, size_t cap, uint8_t address, uint8_t type,
                          uint16_t sequence, size_t payload_len)
{
    uint8_t *body;
    size_t body_len;
    size_t i;
    size_t code_at;
    uint8_t code;
    uint16_t crc;

    if (payload_len > OMNID_MAX_PAYLOAD || cap < OMNID_WIRE_SIZE(payload_len)) {
        return 0u;
    }
    body = out + 1;
    body[0] = (uint8_t)OMNID_PROTOCOL_VERSION;
    body[1] = address;
    body[2] = type;
    omnid_put_u16(body + 3, sequence);
    body_len = OMNID_HEADER_SIZE + payload_len;
    crc = omnid_crc16(body, body_len);
    omnid_put_u16(body + body_len, crc);
    body_len += OMNID_CRC_SIZE;

    /* COBS in place: body byte i sits at out[1 + i], which is exactly where its encoding goes;
     * each zero becomes the code byte of the group that follows it. Bodies are < 254 bytes, so
     * no group is full. */
    code_at = 0;
    code = 1;
    for (i = 0; i < body_len; ++i) {
        if (body[i] == 0u) {
            out[code_at] = code;
            code_at = 1u + i;
            code = 1;
        } else {
            ++code;
        }
    }
    out[code_at] = code;
    out[1u + body_len] = 0u;
    return 2u + body_len;
}

size_t omnid_frame_write(uint8_t *out, size_t cap, uint8_t address, uint8_t type,
                         uint16_t sequence, const uint8_t *payload, size_t payload_len)
{
    if (payload_len > OMNID_MAX_PAYLOAD || cap < OMNID_WIRE_SIZE(payload_len)) {
        return 0u;
    }
    if (payload_len != 0u) {
        memmove(out + 1u + OMNID_HEADER_SIZE, payload, payload_len);
    }
    return omnid_frame_finish(out, cap, address, type, sequence, payload_len);
}

#define WRITER(name, TYPE, SIZE, mtype, packer)                                                   \
    size_t omnid_write_##name(uint8_t *out, size_t cap, uint8_t address, uint16_t sequence,       \
                              const mtype *m)                                                     \
    {                                                                                             \
        if (cap < OMNID_WIRE_SIZE(SIZE)) {                                                        \
            return 0u;                                                                            \
        }                                                                                         \
        packer(m, out + 1u + OMNID_HEADER_SIZE);                                                  \
        return omnid_frame_finish(out, cap, address, TYPE, sequence, SIZE);                       \
    }

WRITER(identity, OMNID_TYPE_IDENTITY, OMNID_IDENTITY_SIZE, omnid_identity, omnid_pack_identity)
WRITER(delta_command, OMNID_TYPE_DELTA_COMMAND, OMNID_DELTA_COMMAND_SIZE, omnid_delta_command,
       omnid_pack_delta_command)
WRITER(delta_telemetry, OMNID_TYPE_DELTA_TELEMETRY, OMNID_DELTA_TELEMETRY_SIZE,
       omnid_delta_telemetry, omnid_pack_delta_telemetry)
WRITER(base_command, OMNID_TYPE_BASE_COMMAND, OMNID_BASE_COMMAND_SIZE, omnid_base_command,
       omnid_pack_base_command)
WRITER(base_telemetry, OMNID_TYPE_BASE_TELEMETRY, OMNID_BASE_TELEMETRY_SIZE, omnid_base_telemetry,
       omnid_pack_base_telemetry)

size_t omnid_write_identify(uint8_t *out, size_t cap, uint8_t address, uint16_t sequence)
{
    return omnid_frame_finish(out, cap, address, OMNID_TYPE_IDENTIFY, sequence, 0u);
}

size_t omnid_write_delta_poll(uint8_t *out, size_t cap, uint8_t address, uint16_t sequence)
{
    return omnid_frame_finish(out, cap, address, OMNID_TYPE_DELTA_POLL, sequence, 0u);
}

size_t omnid_write_base_poll(uint8_t *out, size_t cap, uint8_t address, uint16_t sequence)
{
    return omnid_frame_finish(out, cap, address, OMNID_TYPE_BASE_POLL, sequence, 0u);
}
