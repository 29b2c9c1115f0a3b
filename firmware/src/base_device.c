#include "omnid_proto/base_device.h"

#include <string.h>

#include "internal.h"

void omnid_base_default_config(omnid_base_config *cfg)
{
    cfg->address = (uint8_t)OMNID_ADDRESS_BASE;
    cfg->firmware_version = 0x0100u;
    cfg->serial_number = 0u;
    cfg->speed_limit = 25.0f;
    cfg->wheel_radius = 0.0762f;
    cfg->half_track = 0.2159f;
    cfg->half_wheelbase = 0.1905f;
    cfg->watchdog_ticks = OMNID_WATCHDOG_DEFAULT_TICKS;
}

static void stop_wheels(omnid_base *b)
{
    b->stopped = 1;
    b->wheel_speed[0] = b->wheel_speed[1] = b->wheel_speed[2] = b->wheel_speed[3] = 0.0f;
}

void omnid_base_init(omnid_base *b, const omnid_base_config *cfg, uint32_t now)
{
    memset(b, 0, sizeof *b);
    b->cfg = *cfg;
    stop_wheels(b);
    omnid_watchdog_init(&b->watchdog, cfg->watchdog_ticks, now);
    omnid_seq_init(&b->host_sequence);
}

uint16_t omnid_base_status(const omnid_base *b)
{
    uint16_t s = 0;
    if (b->stopped) {
        s |= OMNID_BASE_STOPPED;
    }
    if (omnid_watchdog_latched(&b->watchdog)) {
        s |= OMNID_BASE_WATCHDOG;
    }
    if (b->motor_fault) {
        s |= OMNID_BASE_MOTOR_FAULT;
    }
    if (b->encoder_fault) {
        s |= OMNID_BASE_ENCODER_FAULT;
    }
    if (b->speed_limit_pending) {
        s |= OMNID_BASE_SPEED_LIMIT;
    }
    if (b->rejected) {
        s |= OMNID_BASE_COMMAND_REJECTED;
    }
    return s;
}

static float bound(float v, float lim)
{
    return v > lim ? lim : (v < -lim ? -lim : v);
}

void omnid_base_twist_to_wheels(const omnid_base_config *cfg, float vx, float vy, float wz,
                                float wheels[4])
{
    const float l = cfg->half_track + cfg->half_wheelbase;
    const float inv_r = 1.0f / cfg->wheel_radius;
    wheels[0] = (vx - vy - l * wz) * inv_r;
    wheels[1] = (vx + vy + l * wz) * inv_r;
    wheels[2] = (vx + vy - l * wz) * inv_r;
    wheels[3] = (vx - vy + l * wz) * inv_r;
}

static void apply_command(omnid_base *b, const omnid_base_command *c, uint16_t sequence,
                          uint32_t now)
{
    unsigned i;
    float w[4];
    float fastest = 0.0f;

    if (c->kind > OMNID_BASE_KIND_WHEELS) {
        b->rejected = 1;
        return;
    }
    for (i = 0; i < 4u; ++i) {
        if (!omnid_finite_f32(c->value[i])) { /* all four, whatever the kind */
            b->rejected = 1;
            return;
        }
    }
    if (c->kind == OMNID_BASE_KIND_TWIST) {
        omnid_base_twist_to_wheels(&b->cfg, c->value[0], c->value[1], c->value[2], w);
    } else if (c->kind == OMNID_BASE_KIND_WHEELS) {
        for (i = 0; i < 4u; ++i) {
            w[i] = c->value[i];
        }
    } else {
        w[0] = w[1] = w[2] = w[3] = 0.0f;
    }
    for (i = 0; i < 4u; ++i) {
        const float a = omnid_abs_f32(w[i]);
        if (!omnid_finite_f32(w[i])) {
            b->rejected = 1; /* a twist whose wheel speeds overflow */
            return;
        }
        if (a > fastest) {
            fastest = a;
        }
    }
    b->rejected = 0;
    b->applied_sequence = sequence;
    omnid_watchdog_feed(&b->watchdog, now);
    if (c->flags & OMNID_FLAG_RELEASE_BRAKES) {
        omnid_watchdog_clear(&b->watchdog, now);
    }
    if (fastest > b->cfg.speed_limit) {
        const float scale = b->cfg.speed_limit / fastest;
        for (i = 0; i < 4u; ++i) {
            /* the fastest lands on the limit; rounding never takes one past it */
            w[i] = bound(w[i] * scale, b->cfg.speed_limit);
        }
        b->speed_limit_pending = 1; /* also when the command is applied as stop below */
    }
    if (c->kind == OMNID_BASE_KIND_STOP || omnid_watchdog_latched(&b->watchdog) ||
        b->motor_fault || b->encoder_fault) {
        stop_wheels(b);
        return;
    }
    b->stopped = 0;
    for (i = 0; i < 4u; ++i) {
        b->wheel_speed[i] = w[i];
    }
}

static size_t identity_reply(omnid_base *b, uint8_t *reply, size_t cap)
{
    omnid_identity id;
    size_t n;
    id.device_kind = (uint8_t)OMNID_DEVICE_KIND_BASE;
    id.protocol_version = (uint8_t)OMNID_PROTOCOL_VERSION;
    id.firmware_version = b->cfg.firmware_version;
    id.serial_number = b->cfg.serial_number;
    n = omnid_write_identity(reply, cap, b->cfg.address, b->tx_sequence, &id);
    if (n) {
        ++b->tx_sequence;
    }
    return n;
}

static size_t telemetry_reply(omnid_base *b, const omnid_base_sensors *s, uint16_t poll_sequence,
                              uint8_t *reply, size_t cap)
{
    omnid_base_telemetry t;
    size_t n;
    memcpy(t.wheel_ticks, s->wheel_ticks, sizeof t.wheel_ticks);
    memcpy(t.wheel_speed, s->wheel_speed, sizeof t.wheel_speed);
    t.status = omnid_base_status(b);
    t.applied_sequence = b->applied_sequence;
    t.firmware_time_us = s->firmware_time_us;
    t.poll_sequence = poll_sequence;
    n = omnid_write_base_telemetry(reply, cap, b->cfg.address, b->tx_sequence, &t);
    if (n) {
        ++b->tx_sequence;
        b->speed_limit_pending = 0;
    }
    return n;
}

size_t omnid_base_handle(omnid_base *b, const omnid_frame *f, const omnid_base_sensors *sensors,
                         uint32_t now, uint8_t *reply, size_t cap)
{
    const int to_me = f->address == b->cfg.address;
    const int broadcast = f->address == OMNID_ADDRESS_BROADCAST;

    if (f->version != OMNID_PROTOCOL_VERSION || (f->type & 0x80u) != 0u ||
        (int)f->payload_len != omnid_payload_size(f->type) ||
        !(to_me || (broadcast && f->type == OMNID_TYPE_IDENTIFY))) {
        ++b->ignored;
        return 0u;
    }
    switch (f->type) {
    case OMNID_TYPE_IDENTIFY:
        (void)omnid_seq_observe(&b->host_sequence, f->sequence);
        return identity_reply(b, reply, cap);
    case OMNID_TYPE_BASE_POLL:
        (void)omnid_seq_observe(&b->host_sequence, f->sequence);
        if (sensors == NULL) {
            return 0u;
        }
        return telemetry_reply(b, sensors, f->sequence, reply, cap);
    case OMNID_TYPE_BASE_COMMAND: {
        omnid_base_command c;
        (void)omnid_seq_observe(&b->host_sequence, f->sequence);
        omnid_unpack_base_command(f->payload, &c);
        apply_command(b, &c, f->sequence, now);
        return 0u;
    }
    default:
        ++b->ignored;
        return 0u;
    }
}

void omnid_base_tick(omnid_base *b, uint32_t now, int motor_fault, int encoder_fault)
{
    b->motor_fault = motor_fault != 0;
    b->encoder_fault = encoder_fault != 0;
    if (b->motor_fault || b->encoder_fault) {
        stop_wheels(b);
    }
    if (omnid_watchdog_check(&b->watchdog, now)) {
        stop_wheels(b);
    }
}

void omnid_base_outputs_get(const omnid_base *b, omnid_base_outputs *out)
{
    unsigned i;
    out->stopped = b->stopped;
    for (i = 0; i < 4u; ++i) {
        out->wheel_speed[i] = b->wheel_speed[i];
    }
}
