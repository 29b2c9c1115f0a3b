/* The omnid protocol's constants and message catalogue (docs/protocol.md, "Frames", "Messages").
 *
 * Every payload has a fixed size per type. Multi-byte fields are little-endian on the wire,
 * whatever the byte order of the machine running this code: packing is byte by byte, floats go
 * through memcpy into a uint32_t (IEEE-754 single precision, which the library requires: see the
 * static check in messages.c).
 *
 * Two levels:
 *   omnid_pack_X / omnid_unpack_X    the payload alone, exactly OMNID_X_SIZE bytes;
 *   omnid_write_X / omnid_frame_write a whole wire frame: COBS(version address type sequence
 *                                    payload crc) 0x00, into a caller buffer, no other buffer used.
 */
#ifndef OMNID_PROTO_MESSAGES_H
#define OMNID_PROTO_MESSAGES_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define OMNID_PROTOCOL_VERSION 1u

#define OMNID_ADDRESS_DELTA 0x10u
#define OMNID_ADDRESS_BASE 0x20u
#define OMNID_ADDRESS_BROADCAST 0xFFu /* IDENTIFY only */

#define OMNID_HEADER_SIZE 5u   /* version, address, type, sequence u16 */
#define OMNID_CRC_SIZE 2u
#define OMNID_MIN_BODY (OMNID_HEADER_SIZE + OMNID_CRC_SIZE) /* 7 */
#define OMNID_MAX_BODY 64u
#define OMNID_MAX_ENCODED (OMNID_MAX_BODY + 1u) /* 65: one COBS code byte per body < 254 bytes */
#define OMNID_MAX_WIRE (OMNID_MAX_ENCODED + 1u) /* 66, with the 0x00 delimiter */
#define OMNID_MAX_PAYLOAD (OMNID_MAX_BODY - OMNID_MIN_BODY) /* 57 */
/* The wire size of a frame with a payload of n bytes (n <= OMNID_MAX_PAYLOAD). */
#define OMNID_WIRE_SIZE(n) ((n) + OMNID_MIN_BODY + 2u)

/* Message types. Bit 7 is set on the device -> host types. */
#define OMNID_TYPE_IDENTIFY 0x01u
#define OMNID_TYPE_IDENTITY 0x81u
#define OMNID_TYPE_DELTA_POLL 0x10u
#define OMNID_TYPE_DELTA_COMMAND 0x11u
#define OMNID_TYPE_DELTA_TELEMETRY 0x90u
#define OMNID_TYPE_BASE_POLL 0x20u
#define OMNID_TYPE_BASE_COMMAND 0x21u
#define OMNID_TYPE_BASE_TELEMETRY 0xA0u

#define OMNID_IDENTIFY_SIZE 0u
#define OMNID_IDENTITY_SIZE 8u
#define OMNID_DELTA_POLL_SIZE 0u
#define OMNID_DELTA_COMMAND_SIZE 14u
#define OMNID_DELTA_TELEMETRY_SIZE 52u
#define OMNID_BASE_POLL_SIZE 0u
#define OMNID_BASE_COMMAND_SIZE 18u
#define OMNID_BASE_TELEMETRY_SIZE 42u

/* IDENTITY device_kind */
#define OMNID_DEVICE_KIND_DELTA 1u
#define OMNID_DEVICE_KIND_BASE 2u

/* Command flags (DELTA_COMMAND and BASE_COMMAND); the other bits are reserved, sent as 0 and
 * ignored on receipt. */
#define OMNID_FLAG_RELEASE_BRAKES 0x01u

/* DELTA_COMMAND mode */
#define OMNID_DELTA_MODE_BRAKE 0u
#define OMNID_DELTA_MODE_TORQUE 1u
#define OMNID_DELTA_MODE_HOLD 2u
#define OMNID_DELTA_MODE_RELAX 3u

/* Delta status bits */
#define OMNID_DELTA_BRAKES_ENGAGED 0x01u
#define OMNID_DELTA_ENCODER_FAULT 0x02u
#define OMNID_DELTA_TORQUE_LIMIT 0x04u
#define OMNID_DELTA_WATCHDOG 0x08u
#define OMNID_DELTA_HOLDING 0x10u
#define OMNID_DELTA_TORQUE_ACTIVE 0x20u
#define OMNID_DELTA_COMMAND_REJECTED 0x40u
#define OMNID_DELTA_RELAXED 0x80u

/* BASE_COMMAND kind */
#define OMNID_BASE_KIND_STOP 0u
#define OMNID_BASE_KIND_TWIST 1u
#define OMNID_BASE_KIND_WHEELS 2u

/* Base status bits */
#define OMNID_BASE_STOPPED 0x01u
#define OMNID_BASE_WATCHDOG 0x02u
#define OMNID_BASE_MOTOR_FAULT 0x04u
#define OMNID_BASE_ENCODER_FAULT 0x08u
#define OMNID_BASE_SPEED_LIMIT 0x10u
#define OMNID_BASE_COMMAND_REJECTED 0x40u

/* Wheel order in every 4-array: front-left, front-right, rear-left, rear-right. */

typedef struct {
    uint8_t device_kind;       /* OMNID_DEVICE_KIND_* */
    uint8_t protocol_version;  /* OMNID_PROTOCOL_VERSION */
    uint16_t firmware_version; /* major << 8 | minor */
    uint32_t serial_number;
} omnid_identity;

typedef struct {
    uint8_t mode;   /* OMNID_DELTA_MODE_* */
    uint8_t flags;  /* OMNID_FLAG_* */
    float torque[3]; /* Nm, joint torque set-points (torque mode) */
} omnid_delta_command;

typedef struct {
    uint32_t proximal_ticks[3]; /* 23-bit absolute, after the spring */
    uint32_t actuator_ticks[3]; /* 23-bit absolute, before the spring */
    uint16_t gimbal_ticks[3];   /* 12-bit absolute, joints x, y, z */
    float joint_torque[3];      /* Nm */
    uint16_t status;            /* OMNID_DELTA_* status bits */
    uint16_t applied_sequence;
    uint32_t firmware_time_us;
    uint16_t poll_sequence;
} omnid_delta_telemetry;

typedef struct {
    uint8_t kind;   /* OMNID_BASE_KIND_* */
    uint8_t flags;  /* OMNID_FLAG_* */
    float value[4]; /* twist: v_x m/s, v_y m/s, omega_z rad/s, unused; wheels: rad/s */
} omnid_base_command;

typedef struct {
    int32_t wheel_ticks[4]; /* free-running */
    float wheel_speed[4];   /* rad/s */
    uint16_t status;        /* OMNID_BASE_* status bits */
    uint16_t applied_sequence;
    uint32_t firmware_time_us;
    uint16_t poll_sequence;
} omnid_base_telemetry;

/* The payload size of a known type, or -1 for an unknown type. */
int omnid_payload_size(uint8_t type);

/* Little-endian field helpers (exposed for tests and for ports that add their own fields). */
void omnid_put_u16(uint8_t *p, uint16_t v);
void omnid_put_u32(uint8_t *p, uint32_t v);
void omnid_put_i32(uint8_t *p, int32_t v);
void omnid_put_f32(uint8_t *p, float v);
uint16_t omnid_get_u16(const uint8_t *p);
uint32_t omnid_get_u32(const uint8_t *p);
int32_t omnid_get_i32(const uint8_t *p);
float omnid_get_f32(const uint8_t *p);

/* Payloads: pack writes exactly OMNID_X_SIZE bytes to p; unpack reads exactly that many. */
void omnid_pack_identity(const omnid_identity *m, uint8_t *p);
void omnid_unpack_identity(const uint8_t *p, omnid_identity *m);
void omnid_pack_delta_command(const omnid_delta_command *m, uint8_t *p);
void omnid_unpack_delta_command(const uint8_t *p, omnid_delta_command *m);
void omnid_pack_delta_telemetry(const omnid_delta_telemetry *m, uint8_t *p);
void omnid_unpack_delta_telemetry(const uint8_t *p, omnid_delta_telemetry *m);
void omnid_pack_base_command(const omnid_base_command *m, uint8_t *p);
void omnid_unpack_base_command(const uint8_t *p, omnid_base_command *m);
void omnid_pack_base_telemetry(const omnid_base_telemetry *m, uint8_t *p);
void omnid_unpack_base_telemetry(const uint8_t *p, omnid_base_telemetry *m);

/* Whole frames. out receives COBS(body) followed by the 0x00 delimiter; the return value is its
 * length (OMNID_WIRE_SIZE(payload_len)), or 0 when cap is too small or payload_len exceeds
 * OMNID_MAX_PAYLOAD (nothing useful is then in out). The version is OMNID_PROTOCOL_VERSION.
 *
 * omnid_frame_write copies payload (which may lie anywhere, even inside out) and needs no other
 * buffer: the body is built at out + 1 and COBS-encoded in place. */
size_t omnid_frame_write(uint8_t *out, size_t cap, uint8_t address, uint8_t type,
                         uint16_t sequence, const uint8_t *payload, size_t payload_len);
/* The same, for a payload the caller has already written at out + 1 + OMNID_HEADER_SIZE. */
size_t omnid_frame_finish(uint8_t *out, size_t cap, uint8_t address, uint8_t type,
                          uint16_t sequence, size_t payload_len);

size_t omnid_write_identify(uint8_t *out, size_t cap, uint8_t address, uint16_t sequence);
size_t omnid_write_identity(uint8_t *out, size_t cap, uint8_t address, uint16_t sequence,
                            const omnid_identity *m);
size_t omnid_write_delta_poll(uint8_t *out, size_t cap, uint8_t address, uint16_t sequence);
size_t omnid_write_delta_command(uint8_t *out, size_t cap, uint8_t address, uint16_t sequence,
                                 const omnid_delta_command *m);
size_t omnid_write_delta_telemetry(uint8_t *out, size_t cap, uint8_t address, uint16_t sequence,
                                   const omnid_delta_telemetry *m);
size_t omnid_write_base_poll(uint8_t *out, size_t cap, uint8_t address, uint16_t sequence);
size_t omnid_write_base_command(uint8_t *out, size_t cap, uint8_t address, uint16_t sequence,
                                const omnid_base_command *m);
size_t omnid_write_base_telemetry(uint8_t *out, size_t cap, uint8_t address, uint16_t sequence,
                                  const omnid_base_telemetry *m);

#ifdef __cplusplus
}
#endif

#endif
