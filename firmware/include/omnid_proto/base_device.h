/* The mobile-base controller's side of the protocol (docs/protocol.md, "Base command", "Base
 * status bits", "Watchdog"). Same shape as delta_device.h (see its wiring notes).
 *
 * Behaviour:
 *  - Accepted frames: host->device types addressed to cfg.address; IDENTIFY also at broadcast.
 *  - IDENTIFY -> IDENTITY (kind base). BASE_POLL -> BASE_TELEMETRY (SPEED_LIMIT cleared once
 *    reported). BASE_COMMAND -> no reply. Tx sequence 0 first, wrapping.
 *  - A command with kind > 2, a non-finite value (any of the four, whatever the kind uses), or a
 *    twist whose wheel speeds overflow to non-finite, is rejected: not applied, watchdog not fed,
 *    applied_sequence unchanged, COMMAND_REJECTED set until the next accepted command.
 *  - An accepted command feeds (the first one arms) the watchdog and sets applied_sequence;
 *    RELEASE_BRAKES clears a latched WATCHDOG. It is applied as stop while WATCHDOG is (still)
 *    latched or a fault is present.
 *  - Twist -> wheel speeds by the X-layout mecanum inverse kinematics (wheel order fl, fr, rl, rr;
 *    positive drives the base forward; L = half_track + half_wheelbase, r = wheel_radius):
 *        fl = (vx - vy - L wz) / r     fr = (vx + vy + L wz) / r
 *        rl = (vx + vy - L wz) / r     rr = (vx - vy + L wz) / r
 *  - Speed limit: when any wheel speed exceeds +-cfg.speed_limit, all four are scaled by the same
 *    factor so that the fastest is at the limit (the direction of motion is kept), and SPEED_LIMIT
 *    is set until the next telemetry has reported it (also when the command is applied as stop).
 *  - STOPPED: the wheels are commanded to zero by a stop command, the watchdog or a fault
 *    (a twist of zeros is not a stop). MOTOR_FAULT / ENCODER_FAULT report the inputs as last
 *    given to omnid_base_tick; a fault stops the wheels, and motion resumes only with a new command
 *    once the fault is gone.
 *  - Power-up: stopped, applied_sequence 0, watchdog not armed until the first accepted command.
 */
#ifndef OMNID_PROTO_BASE_DEVICE_H
#define OMNID_PROTO_BASE_DEVICE_H

#include <stddef.h>
#include <stdint.h>

#include "omnid_proto/decoder.h"
#include "omnid_proto/messages.h"
#include "omnid_proto/watchdog.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    uint8_t address;           /* OMNID_ADDRESS_BASE by default */
    uint16_t firmware_version; /* major << 8 | minor */
    uint32_t serial_number;
    float speed_limit;         /* rad/s per wheel, > 0 */
    float wheel_radius;        /* m, > 0 */
    float half_track;          /* m, half the left-right wheel separation */
    float half_wheelbase;      /* m, half the front-rear wheel separation */
    uint32_t watchdog_ticks;   /* loop ticks */
} omnid_base_config;

typedef struct {
    int32_t wheel_ticks[4];
    float wheel_speed[4];
    uint32_t firmware_time_us;
} omnid_base_sensors;

typedef struct {
    uint8_t stopped;        /* 1: wheels commanded to zero */
    float wheel_speed[4];   /* rad/s set-points for the wheels' velocity loops */
} omnid_base_outputs;

typedef struct {
    omnid_base_config cfg;
    uint8_t stopped;
    uint8_t speed_limit_pending;
    uint8_t rejected;
    uint8_t motor_fault;
    uint8_t encoder_fault;
    float wheel_speed[4];
    uint16_t applied_sequence;
    uint16_t tx_sequence;
    uint32_t ignored;
    omnid_watchdog watchdog;
    omnid_seq_tracker host_sequence;
} omnid_base;

/* Defaults: address 0x20, the SuperDroid IG52-DB4 geometry of config/omnid.yaml (r 0.0762 m,
 * half track 0.2159 m, half wheelbase 0.1905 m), speed limit 25 rad/s (as the emulator; set the
 * drive's own), watchdog 40 ticks. */
void omnid_base_default_config(omnid_base_config *cfg);
void omnid_base_init(omnid_base *b, const omnid_base_config *cfg, uint32_t now);
/* As omnid_delta_handle. sensors is read only for a BASE_POLL. */
size_t omnid_base_handle(omnid_base *b, const omnid_frame *f, const omnid_base_sensors *sensors,
                         uint32_t now, uint8_t *reply, size_t cap);
/* Every loop tick: watchdog check and fault inputs (non-zero: present). */
void omnid_base_tick(omnid_base *b, uint32_t now, int motor_fault, int encoder_fault);
void omnid_base_outputs_get(const omnid_base *b, omnid_base_outputs *out);
uint16_t omnid_base_status(const omnid_base *b);

/* The inverse kinematics alone (no limit): wheel speeds fl, fr, rl, rr for a twist. */
void omnid_base_twist_to_wheels(const omnid_base_config *cfg, float vx, float vy, float wz,
                                float wheels[4]);

#ifdef __cplusplus
}
#endif

#endif
