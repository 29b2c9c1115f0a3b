/* The Delta controller's side of the protocol (docs/protocol.md, "Delta command", "Delta status
 * bits", "Watchdog"): identity reply, poll -> telemetry, command handling, watchdog and encoder
 * fault. Pure state machine: no I/O, no clock of its own, no globals.
 *
 * Wiring on the robot:
 *   UART receive interrupt:   f = omnid_decoder_push(&dec, byte);
 *                             if (f) { n = omnid_delta_handle(&delta, f, &latest_sample, ticks,
 *                                                              tx, sizeof tx);
 *                                      if (n) start_transmit(tx, n); }
 *   800 Hz loop, every tick:  ticks++; sample sensors into latest_sample;
 *                             omnid_delta_tick(&delta, ticks, encoder_read_failed);
 *                             omnid_delta_outputs_get(&delta, &out); drive motors from out.
 * The two contexts share `delta`: the caller serialises them (same interrupt priority, or the
 * loop masks the UART interrupt around its two calls, a few hundred cycles).
 *
 * Behaviour (the protocol's rules, and the clarifications docs/protocol.md states):
 *  - Accepted frames: version 1 (the decoder checks), host->device types addressed to cfg.address;
 *    IDENTIFY also at OMNID_ADDRESS_BROADCAST. Everything else is ignored (counted in `ignored`).
 *  - IDENTIFY -> IDENTITY (kind Delta, protocol 1, cfg versions, own address).
 *    DELTA_POLL -> DELTA_TELEMETRY from `sensors`, poll_sequence = the poll's sequence;
 *    TORQUE_LIMIT is cleared once reported. DELTA_COMMAND -> no reply.
 *  - Each frame sent takes the next tx sequence (0 first, wrapping).
 *  - A command with a non-finite torque or a mode > 3 is rejected: nothing applied, watchdog not
 *    fed, applied_sequence unchanged, COMMAND_REJECTED set until the next accepted command.
 *    (Torques are checked in every mode.) Reserved flag bits are ignored.
 *  - An accepted command feeds (and the first one arms) the watchdog, sets applied_sequence, and
 *    is applied as its mode, except that torque, hold and relax are applied as brake (and
 *    acknowledged) while the brakes are engaged if the command lacks RELEASE_BRAKES or the encoder
 *    fault is present. Any accepted command with RELEASE_BRAKES clears a latched WATCHDOG (a brake
 *    command with it stays a brake).
 *  - A torque command's set-points are clamped to +-cfg.torque_limit, one by one; a clamp sets
 *    TORQUE_LIMIT until the next telemetry has reported it, also when the command is applied as
 *    brake. Outputs: the set-points in torque mode, 0 in the others.
 *  - Hold: entering hold (from any other applied mode) increments outputs.hold_epoch; the torque
 *    loop latches each actuator's angle when it sees a new epoch, and servos there.
 *  - omnid_delta_tick: the watchdog (cfg.watchdog_ticks without an accepted command, once one has
 *    armed it: brake and latch WATCHDOG), and the encoder fault input (present: brake;
 *    ENCODER_FAULT reports the input as last given).
 *  - Power-up state: brake, no status bit but BRAKES_ENGAGED, applied_sequence 0.
 */
#ifndef OMNID_PROTO_DELTA_DEVICE_H
#define OMNID_PROTO_DELTA_DEVICE_H

#include <stddef.h>
#include <stdint.h>

#include "omnid_proto/decoder.h"
#include "omnid_proto/messages.h"
#include "omnid_proto/watchdog.h"

#ifdef __cplusplus
extern "C" {
#endif

#define OMNID_DELTA_DEFAULT_TORQUE_LIMIT 9.0f /* Nm, the SEA's continuous limit */

typedef struct {
    uint8_t address;           /* OMNID_ADDRESS_DELTA by default */
    uint16_t firmware_version; /* major << 8 | minor */
    uint32_t serial_number;
    float torque_limit;        /* Nm, > 0 */
    uint32_t watchdog_ticks;   /* loop ticks */
} omnid_delta_config;

/* The sensors a telemetry reports, as the 800 Hz loop last sampled them. */
typedef struct {
    uint32_t proximal_ticks[3];
    uint32_t actuator_ticks[3];
    uint16_t gimbal_ticks[3];
    float joint_torque[3];
    uint32_t firmware_time_us;
} omnid_delta_sensors;

/* What the torque loop must do. */
typedef struct {
    uint8_t mode;           /* OMNID_DELTA_MODE_*: the mode applied */
    uint8_t brakes_engaged; /* 1 in brake mode */
    uint8_t motors_powered; /* 1 in torque and hold */
    float torque[3];        /* Nm, set-points in torque mode (clamped), 0 otherwise */
    uint32_t hold_epoch;    /* changes each time hold begins */
} omnid_delta_outputs;

typedef struct {
    omnid_delta_config cfg;
    uint8_t mode;
    uint8_t torque_limit_pending;
    uint8_t rejected;
    uint8_t encoder_fault;
    float torque[3];
    uint16_t applied_sequence;
    uint16_t tx_sequence;
    uint32_t hold_epoch;
    uint32_t ignored; /* frames of a valid format not for this device */
    omnid_watchdog watchdog;
    omnid_seq_tracker host_sequence; /* over the frames accepted from the host */
} omnid_delta;

void omnid_delta_default_config(omnid_delta_config *cfg);
void omnid_delta_init(omnid_delta *d, const omnid_delta_config *cfg, uint32_t now);

/* Handle one decoded frame at loop tick `now`. Writes the reply frame (if any) into reply and
 * returns its length, 0 for no reply (also when cap < the reply's size; the reply is then lost
 * but the frame is still handled). sensors is read only for a DELTA_POLL and may be NULL
 * otherwise; a poll with sensors NULL is not answered. */
size_t omnid_delta_handle(omnid_delta *d, const omnid_frame *f, const omnid_delta_sensors *sensors,
                          uint32_t now, uint8_t *reply, size_t cap);

/* Every loop tick: the watchdog check and the encoder fault input (non-zero: a read failed). */
void omnid_delta_tick(omnid_delta *d, uint32_t now, int encoder_fault);

void omnid_delta_outputs_get(const omnid_delta *d, omnid_delta_outputs *out);
/* The status word the next telemetry would carry. */
uint16_t omnid_delta_status(const omnid_delta *d);

#ifdef __cplusplus
}
#endif

#endif
