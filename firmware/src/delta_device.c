#include "omnid_proto/delta_device.h"

#include <string.h>

#include "internal.h"

void omnid_delta_default_config(omnid_delta_config *cfg)
{
    cfg->address = (uint8_t)OMNID_ADDRESS_DELTA;
    cfg->firmware_version = 0x0100u;
    cfg->serial_number = 0u;
    cfg->torque_limit = OMNID_DELTA_DEFAULT_TORQUE_LIMIT;
    cfg->watchdog_ticks = OMNID_WATCHDOG_DEFAULT_TICKS;
}

static void engage_brake(omnid_delta *d)
{
    d->mode = (uint8_t)OMNID_DELTA_MODE_BRAKE;
    d->torque[0] = d->torque[1] = d->torque[2] = 0.0f;
}

void omnid_delta_init(omnid_delta *d, const omnid_delta_config *cfg, uint32_t now)
{
    memset(d, 0, sizeof *d);
    d->cfg = *cfg;
    engage_brake(d);
    omnid_watchdog_init(&d->watchdog, cfg->watchdog_ticks, now);
    omnid_seq_init(&d->host_sequence);
}

uint16_t omnid_delta_status(const omnid_delta *d)
{
    uint16_t s = 0;
    switch (d->mode) {
    case OMNID_DELTA_MODE_BRAKE: s |= OMNID_DELTA_BRAKES_ENGAGED; break;
    case OMNID_DELTA_MODE_TORQUE: s |= OMNID_DELTA_TORQUE_ACTIVE; break;
    case OMNID_DELTA_MODE_HOLD: s |= OMNID_DELTA_HOLDING; break;
    default: s |= OMNID_DELTA_RELAXED; break;
    }
    if (d->encoder_fault) {
        s |= OMNID_DELTA_ENCODER_FAULT;
    }
    if (d->torque_limit_pending) {
        s |= OMNID_DELTA_TORQUE_LIMIT;
    }
    if (omnid_watchdog_latched(&d->watchdog)) {
        s |= OMNID_DELTA_WATCHDOG;
    }
    if (d->rejected) {
        s |= OMNID_DELTA_COMMAND_REJECTED;
    }
    return s;
}

static void apply_command(omnid_delta *d, const omnid_delta_command *c, uint16_t sequence,
                          uint32_t now)
{
    uint8_t mode = c->mode;
    const int release = (c->flags & OMNID_FLAG_RELEASE_BRAKES) != 0u;
    unsigned i;

    if (mode > OMNID_DELTA_MODE_RELAX || !omnid_finite_f32(c->torque[0]) ||
        !omnid_finite_f32(c->torque[1]) || !omnid_finite_f32(c->torque[2])) {
        d->rejected = 1;
        return;
    }
    d->rejected = 0;
    d->applied_sequence = sequence;
    omnid_watchdog_feed(&d->watchdog, now);

    if (mode == OMNID_DELTA_MODE_TORQUE) {
        /* a torque command's set-points are clamped (and TORQUE_LIMIT set) even when it is
         * applied as brake below */
        const float lim = d->cfg.torque_limit;
        for (i = 0; i < 3u; ++i) {
            float t = c->torque[i];
            if (t > lim) {
                t = lim;
                d->torque_limit_pending = 1;
            } else if (t < -lim) {
                t = -lim;
                d->torque_limit_pending = 1;
            }
            d->torque[i] = t;
        }
    }
    if (release) {
        omnid_watchdog_clear(&d->watchdog, now); /* any accepted command with the flag */
    }
    if (mode != OMNID_DELTA_MODE_BRAKE && d->mode == OMNID_DELTA_MODE_BRAKE &&
        (!release || d->encoder_fault)) {
        mode = (uint8_t)OMNID_DELTA_MODE_BRAKE; /* applied as brake, acknowledged */
    }
    if (mode == OMNID_DELTA_MODE_HOLD && d->mode != OMNID_DELTA_MODE_HOLD) {
        ++d->hold_epoch;
    }
    d->mode = mode;
    if (mode != OMNID_DELTA_MODE_TORQUE) {
        d->torque[0] = d->torque[1] = d->torque[2] = 0.0f;
    }
}

static size_t identity_reply(omnid_delta *d, uint8_t *reply, size_t cap)
{
    omnid_identity id;
    size_t n;
    id.device_kind = (uint8_t)OMNID_DEVICE_KIND_DELTA;
    id.protocol_version = (uint8_t)OMNID_PROTOCOL_VERSION;
    id.firmware_version = d->cfg.firmware_version;
    id.serial_number = d->cfg.serial_number;
    n = omnid_write_identity(reply, cap, d->cfg.address, d->tx_sequence, &id);
    if (n) {
        ++d->tx_sequence;
    }
    return n;
}

static size_t telemetry_reply(omnid_delta *d, const omnid_delta_sensors *s, uint16_t poll_sequence,
                              uint8_t *reply, size_t cap)
{
    omnid_delta_telemetry t;
    size_t n;
    memcpy(t.proximal_ticks, s->proximal_ticks, sizeof t.proximal_ticks);
    memcpy(t.actuator_ticks, s->actuator_ticks, sizeof t.actuator_ticks);
    memcpy(t.gimbal_ticks, s->gimbal_ticks, sizeof t.gimbal_ticks);
    memcpy(t.joint_torque, s->joint_torque, sizeof t.joint_torque);
    t.status = omnid_delta_status(d);
    t.applied_sequence = d->applied_sequence;
    t.firmware_time_us = s->firmware_time_us;
    t.poll_sequence = poll_sequence;
    n = omnid_write_delta_telemetry(reply, cap, d->cfg.address, d->tx_sequence, &t);
    if (n) {
        ++d->tx_sequence;
        d->torque_limit_pending = 0; /* reported */
    }
    return n;
}

size_t omnid_delta_handle(omnid_delta *d, const omnid_frame *f, const omnid_delta_sensors *sensors,
                          uint32_t now, uint8_t *reply, size_t cap)
{
    const int to_me = f->address == d->cfg.address;
    const int broadcast = f->address == OMNID_ADDRESS_BROADCAST;

    if (f->version != OMNID_PROTOCOL_VERSION || (f->type & 0x80u) != 0u ||
        (int)f->payload_len != omnid_payload_size(f->type) ||
        !(to_me || (broadcast && f->type == OMNID_TYPE_IDENTIFY))) {
        ++d->ignored;
        return 0u;
    }
    switch (f->type) {
    case OMNID_TYPE_IDENTIFY:
        (void)omnid_seq_observe(&d->host_sequence, f->sequence);
        return identity_reply(d, reply, cap);
    case OMNID_TYPE_DELTA_POLL:
        (void)omnid_seq_observe(&d->host_sequence, f->sequence);
        if (sensors == NULL) {
            return 0u;
        }
        return telemetry_reply(d, sensors, f->sequence, reply, cap);
    case OMNID_TYPE_DELTA_COMMAND: {
        omnid_delta_command c;
        (void)omnid_seq_observe(&d->host_sequence, f->sequence);
        omnid_unpack_delta_command(f->payload, &c);
        apply_command(d, &c, f->sequence, now);
        return 0u;
    }
    default:
        ++d->ignored; /* another device's message */
        return 0u;
    }
}

void omnid_delta_tick(omnid_delta *d, uint32_t now, int encoder_fault)
{
    d->encoder_fault = encoder_fault != 0;
    if (d->encoder_fault) {
        engage_brake(d);
    }
    if (omnid_watchdog_check(&d->watchdog, now)) {
        engage_brake(d);
    }
}

void omnid_delta_outputs_get(const omnid_delta *d, omnid_delta_outputs *out)
{
    out->mode = d->mode;
    out->brakes_engaged = d->mode == OMNID_DELTA_MODE_BRAKE;
    out->motors_powered = d->mode == OMNID_DELTA_MODE_TORQUE || d->mode == OMNID_DELTA_MODE_HOLD;
    out->torque[0] = d->torque[0];
    out->torque[1] = d->torque[1];
    out->torque[2] = d->torque[2];
    out->hold_epoch = d->hold_epoch;
}
