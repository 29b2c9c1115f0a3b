#include <string.h>

#include "omnid_proto/omnid_proto.h"
#include "runner.h"

/* Drive the device through the wire, as the ISR would: frame -> decoder -> handle. */
typedef struct {
    omnid_delta dev;
    omnid_decoder rx;  /* device side */
    omnid_decoder host;/* host side, decodes the replies */
    omnid_delta_sensors sensors;
    uint16_t seq;
    uint32_t now;
    uint8_t reply[OMNID_MAX_WIRE];
    size_t reply_len;
    omnid_delta_telemetry tel;
    omnid_identity id;
    int got_tel, got_id;
} rig;

static void rig_init(rig *r)
{
    omnid_delta_config cfg;
    unsigned i;
    memset(r, 0, sizeof *r);
    omnid_delta_default_config(&cfg);
    cfg.serial_number = 7;
    cfg.firmware_version = 0x0102;
    omnid_delta_init(&r->dev, &cfg, 0);
    omnid_decoder_init(&r->rx);
    omnid_decoder_init(&r->host);
    for (i = 0; i < 3u; ++i) {
        r->sensors.proximal_ticks[i] = 1000u + i;
        r->sensors.actuator_ticks[i] = 2000u + i;
        r->sensors.gimbal_ticks[i] = (uint16_t)(3000u + i);
        r->sensors.joint_torque[i] = 0.5f * (float)i;
    }
    r->sensors.firmware_time_us = 123456u;
    r->seq = 100;
}

static void deliver(rig *r, const uint8_t *w, size_t n)
{
    size_t i, j;
    r->got_tel = r->got_id = 0;
    r->reply_len = 0;
    for (i = 0; i < n; ++i) {
        const omnid_frame *f = omnid_decoder_push(&r->rx, w[i]);
        if (f) {
            r->reply_len = omnid_delta_handle(&r->dev, f, &r->sensors, r->now, r->reply,
                                              sizeof r->reply);
            for (j = 0; j < r->reply_len; ++j) {
                const omnid_frame *g = omnid_decoder_push(&r->host, r->reply[j]);
                if (g && g->type == OMNID_TYPE_DELTA_TELEMETRY) {
                    omnid_unpack_delta_telemetry(g->payload, &r->tel);
                    r->got_tel = 1;
                } else if (g && g->type == OMNID_TYPE_IDENTITY) {
                    omnid_unpack_identity(g->payload, &r->id);
                    r->got_id = 1;
                }
            }
        }
    }
}

static uint16_t poll(rig *r)
{
    uint8_t w[OMNID_MAX_WIRE];
    const uint16_t s = r->seq++;
    deliver(r, w, omnid_write_delta_poll(w, sizeof w, OMNID_ADDRESS_DELTA, s));
    CHECK(r->got_tel);
    CHECK_EQ(r->tel.poll_sequence, s);
    return r->tel.status;
}

static uint16_t command(rig *r, uint8_t mode, uint8_t flags, float t0, float t1, float t2)
{
    uint8_t w[OMNID_MAX_WIRE];
    omnid_delta_command c;
    const uint16_t s = r->seq++;
    c.mode = mode;
    c.flags = flags;
    c.torque[0] = t0;
    c.torque[1] = t1;
    c.torque[2] = t2;
    deliver(r, w, omnid_write_delta_command(w, sizeof w, OMNID_ADDRESS_DELTA, s, &c));
    CHECK_EQ(r->reply_len, 0u);
    return s;
}

static void ticks(rig *r, uint32_t n, int fault)
{
    uint32_t i;
    for (i = 0; i < n; ++i) {
        ++r->now;
        omnid_delta_tick(&r->dev, r->now, fault);
    }
}

#define REL OMNID_FLAG_RELEASE_BRAKES

TEST(test_delta_identity)
{
    rig r;
    uint8_t w[OMNID_MAX_WIRE];
    rig_init(&r);
    deliver(&r, w, omnid_write_identify(w, sizeof w, OMNID_ADDRESS_DELTA, 1));
    CHECK(r.got_id);
    CHECK(r.id.device_kind == OMNID_DEVICE_KIND_DELTA && r.id.protocol_version == 1 &&
          r.id.firmware_version == 0x0102 && r.id.serial_number == 7);
    deliver(&r, w, omnid_write_identify(w, sizeof w, OMNID_ADDRESS_BROADCAST, 2));
    CHECK(r.got_id);
    /* the reply carries the device's own address, even to a broadcast */
    {
        omnid_decoder d;
        size_t i;
        const omnid_frame *f = NULL;
        omnid_decoder_init(&d);
        for (i = 0; i < r.reply_len; ++i) {
            const omnid_frame *g = omnid_decoder_push(&d, r.reply[i]);
            if (g) {
                f = g;
            }
        }
        CHECK(f && f->address == OMNID_ADDRESS_DELTA && f->sequence == 1);
    }
    deliver(&r, w, omnid_write_identify(w, sizeof w, OMNID_ADDRESS_BASE, 3));
    CHECK(!r.got_id && r.reply_len == 0u);
    /* a poll at the broadcast address, another device's poll, or a device's frame: ignored */
    deliver(&r, w, omnid_write_delta_poll(w, sizeof w, OMNID_ADDRESS_BROADCAST, 4));
    CHECK_EQ(r.reply_len, 0u);
    deliver(&r, w, omnid_write_base_poll(w, sizeof w, OMNID_ADDRESS_DELTA, 5));
    CHECK_EQ(r.reply_len, 0u);
    {
        omnid_identity id = {1, 1, 0, 0};
        deliver(&r, w, omnid_write_identity(w, sizeof w, OMNID_ADDRESS_DELTA, 6, &id));
        CHECK_EQ(r.reply_len, 0u);
    }
    CHECK_EQ(r.dev.ignored, 4u);
}

TEST(test_delta_power_up_and_telemetry)
{
    rig r;
    unsigned i;
    rig_init(&r);
    CHECK_EQ(poll(&r), OMNID_DELTA_BRAKES_ENGAGED);
    CHECK_EQ(r.tel.applied_sequence, 0u);
    for (i = 0; i < 3u; ++i) {
        CHECK_EQ(r.tel.proximal_ticks[i], 1000u + i);
        CHECK_EQ(r.tel.actuator_ticks[i], 2000u + i);
        CHECK_EQ(r.tel.gimbal_ticks[i], 3000u + i);
        CHECK(r.tel.joint_torque[i] == 0.5f * (float)i);
    }
    CHECK_EQ(r.tel.firmware_time_us, 123456u);
    /* the device numbers its own frames: 0, 1, 2 ... */
    CHECK_EQ(r.dev.tx_sequence, 1u);
    poll(&r);
    CHECK_EQ(r.dev.tx_sequence, 2u);
    /* a poll with no sensors (NULL) or a too-small reply buffer is not answered */
    {
        uint8_t w[OMNID_MAX_WIRE];
        uint8_t small[10];
        omnid_frame f;
        uint8_t none = 0;
        (void)w;
        f.version = 1;
        f.address = OMNID_ADDRESS_DELTA;
        f.type = OMNID_TYPE_DELTA_POLL;
        f.sequence = 1;
        f.payload_len = 0;
        f.payload = &none;
        CHECK_EQ(omnid_delta_handle(&r.dev, &f, NULL, 0, small, sizeof small), 0u);
        CHECK_EQ(omnid_delta_handle(&r.dev, &f, &r.sensors, 0, small, sizeof small), 0u);
        CHECK_EQ(r.dev.tx_sequence, 2u);
    }
}

TEST(test_delta_brake_release_rules)
{
    rig r;
    omnid_delta_outputs o;
    uint16_t s;
    rig_init(&r);
    /* torque without RELEASE_BRAKES while braked: applied as brake, acknowledged */
    s = command(&r, OMNID_DELTA_MODE_TORQUE, 0, 1.0f, 2.0f, 3.0f);
    CHECK_EQ(poll(&r), OMNID_DELTA_BRAKES_ENGAGED);
    CHECK_EQ(r.tel.applied_sequence, s);
    omnid_delta_outputs_get(&r.dev, &o);
    CHECK(o.brakes_engaged && o.mode == OMNID_DELTA_MODE_BRAKE && o.torque[0] == 0.0f);
    /* hold and relax too */
    command(&r, OMNID_DELTA_MODE_HOLD, 0, 0, 0, 0);
    CHECK_EQ(poll(&r), OMNID_DELTA_BRAKES_ENGAGED);
    command(&r, OMNID_DELTA_MODE_RELAX, 0, 0, 0, 0);
    CHECK_EQ(poll(&r), OMNID_DELTA_BRAKES_ENGAGED);
    /* with it: torque mode */
    s = command(&r, OMNID_DELTA_MODE_TORQUE, REL, 1.0f, -2.0f, 3.0f);
    CHECK_EQ(poll(&r), OMNID_DELTA_TORQUE_ACTIVE);
    CHECK_EQ(r.tel.applied_sequence, s);
    omnid_delta_outputs_get(&r.dev, &o);
    CHECK(!o.brakes_engaged && o.motors_powered && o.mode == OMNID_DELTA_MODE_TORQUE);
    CHECK(o.torque[0] == 1.0f && o.torque[1] == -2.0f && o.torque[2] == 3.0f);
    /* once out of brake, other modes need no flag */
    command(&r, OMNID_DELTA_MODE_HOLD, 0, 5, 5, 5);
    CHECK_EQ(poll(&r), OMNID_DELTA_HOLDING);
    omnid_delta_outputs_get(&r.dev, &o);
    CHECK(o.torque[0] == 0.0f && o.motors_powered);
    command(&r, OMNID_DELTA_MODE_RELAX, 0, 0, 0, 0);
    CHECK_EQ(poll(&r), OMNID_DELTA_RELAXED);
    omnid_delta_outputs_get(&r.dev, &o);
    CHECK(!o.brakes_engaged && !o.motors_powered);
    command(&r, OMNID_DELTA_MODE_TORQUE, 0, 0, 0, 0);
    CHECK_EQ(poll(&r), OMNID_DELTA_TORQUE_ACTIVE);
    /* brake, then torque without flag stays braked */
    command(&r, OMNID_DELTA_MODE_BRAKE, REL, 0, 0, 0); /* the flag does not undo a brake */
    CHECK_EQ(poll(&r), OMNID_DELTA_BRAKES_ENGAGED);
    command(&r, OMNID_DELTA_MODE_TORQUE, 0, 1, 1, 1);
    CHECK_EQ(poll(&r), OMNID_DELTA_BRAKES_ENGAGED);
    /* reserved flag bits are ignored */
    command(&r, OMNID_DELTA_MODE_RELAX, 0xFE, 0, 0, 0);
    CHECK_EQ(poll(&r), OMNID_DELTA_BRAKES_ENGAGED);
    command(&r, OMNID_DELTA_MODE_RELAX, 0xFF, 0, 0, 0);
    CHECK_EQ(poll(&r), OMNID_DELTA_RELAXED);
}

TEST(test_delta_hold_epoch)
{
    rig r;
    omnid_delta_outputs o;
    uint32_t e0;
    rig_init(&r);
    omnid_delta_outputs_get(&r.dev, &o);
    e0 = o.hold_epoch;
    command(&r, OMNID_DELTA_MODE_HOLD, REL, 0, 0, 0);
    omnid_delta_outputs_get(&r.dev, &o);
    CHECK_EQ(o.hold_epoch, e0 + 1u);
    command(&r, OMNID_DELTA_MODE_HOLD, 0, 0, 0, 0); /* still holding: same angle */
    omnid_delta_outputs_get(&r.dev, &o);
    CHECK_EQ(o.hold_epoch, e0 + 1u);
    command(&r, OMNID_DELTA_MODE_TORQUE, 0, 0, 0, 0);
    command(&r, OMNID_DELTA_MODE_HOLD, 0, 0, 0, 0); /* hold begins again */
    omnid_delta_outputs_get(&r.dev, &o);
    CHECK_EQ(o.hold_epoch, e0 + 2u);
    CHECK_EQ(o.mode, OMNID_DELTA_MODE_HOLD);
}

TEST(test_delta_clamp_and_torque_limit_bit)
{
    rig r;
    omnid_delta_outputs o;
    rig_init(&r);
    command(&r, OMNID_DELTA_MODE_TORQUE, REL, 9.0f, -9.0f, 0.0f); /* at the limit: no clamp */
    CHECK_EQ(poll(&r), OMNID_DELTA_TORQUE_ACTIVE);
    command(&r, OMNID_DELTA_MODE_TORQUE, 0, 12.0f, -100.0f, 3.0e38f);
    omnid_delta_outputs_get(&r.dev, &o);
    CHECK(o.torque[0] == 9.0f && o.torque[1] == -9.0f && o.torque[2] == 9.0f);
    command(&r, OMNID_DELTA_MODE_TORQUE, 0, 1.0f, 1.0f, 1.0f); /* pending until reported */
    CHECK_EQ(poll(&r), OMNID_DELTA_TORQUE_ACTIVE | OMNID_DELTA_TORQUE_LIMIT);
    CHECK_EQ(poll(&r), OMNID_DELTA_TORQUE_ACTIVE);
    /* large torques in a mode without set-points are not clamps */
    command(&r, OMNID_DELTA_MODE_HOLD, 0, 50.0f, 0, 0);
    CHECK_EQ(poll(&r), OMNID_DELTA_HOLDING);
    /* a torque command applied as brake is still clamped (and says so) */
    command(&r, OMNID_DELTA_MODE_BRAKE, 0, 0, 0, 0);
    command(&r, OMNID_DELTA_MODE_TORQUE, 0, 50.0f, 0, 0);
    CHECK_EQ(poll(&r), OMNID_DELTA_BRAKES_ENGAGED | OMNID_DELTA_TORQUE_LIMIT);
    omnid_delta_outputs_get(&r.dev, &o);
    CHECK(o.torque[0] == 0.0f);
    command(&r, OMNID_DELTA_MODE_HOLD, REL, 0, 0, 0);
    /* a configured limit */
    {
        omnid_delta_config cfg;
        omnid_delta_default_config(&cfg);
        cfg.torque_limit = 2.5f;
        omnid_delta_init(&r.dev, &cfg, r.now);
        command(&r, OMNID_DELTA_MODE_TORQUE, REL, 3.0f, -2.0f, -2.6f);
        omnid_delta_outputs_get(&r.dev, &o);
        CHECK(o.torque[0] == 2.5f && o.torque[1] == -2.0f && o.torque[2] == -2.5f);
        CHECK(poll(&r) & OMNID_DELTA_TORQUE_LIMIT);
    }
}

TEST(test_delta_rejects_non_finite_and_unknown_mode)
{
    rig r;
    omnid_delta_outputs o;
    uint16_t good;
    float inf, nan_;
    uint32_t bits = 0x7F800000u;
    memcpy(&inf, &bits, sizeof inf);
    bits = 0x7FC00000u;
    memcpy(&nan_, &bits, sizeof nan_);
    rig_init(&r);
    good = command(&r, OMNID_DELTA_MODE_TORQUE, REL, 1, 1, 1);
    command(&r, OMNID_DELTA_MODE_TORQUE, 0, nan_, 0, 0);
    CHECK_EQ(poll(&r), OMNID_DELTA_TORQUE_ACTIVE | OMNID_DELTA_COMMAND_REJECTED);
    CHECK_EQ(r.tel.applied_sequence, good);
    omnid_delta_outputs_get(&r.dev, &o);
    CHECK(o.torque[0] == 1.0f); /* not applied */
    command(&r, OMNID_DELTA_MODE_BRAKE, 0, 0, -inf, 0); /* rejected in every mode */
    CHECK_EQ(poll(&r), OMNID_DELTA_TORQUE_ACTIVE | OMNID_DELTA_COMMAND_REJECTED);
    command(&r, 4, REL, 0, 0, 0);
    command(&r, 0xFF, REL, 0, 0, 0);
    CHECK_EQ(poll(&r), OMNID_DELTA_TORQUE_ACTIVE | OMNID_DELTA_COMMAND_REJECTED);
    CHECK_EQ(r.tel.applied_sequence, good);
    /* the bit reports the last command: cleared by the next accepted one */
    good = command(&r, OMNID_DELTA_MODE_TORQUE, 0, 2, 2, 2);
    CHECK_EQ(poll(&r), OMNID_DELTA_TORQUE_ACTIVE);
    CHECK_EQ(r.tel.applied_sequence, good);
}

TEST(test_delta_watchdog)
{
    rig r;
    omnid_delta_outputs o;
    float nan_;
    uint32_t bits = 0x7FC00000u;
    memcpy(&nan_, &bits, sizeof nan_);
    rig_init(&r);
    command(&r, OMNID_DELTA_MODE_TORQUE, REL, 1, 1, 1);
    ticks(&r, 39, 0);
    CHECK_EQ(poll(&r), OMNID_DELTA_TORQUE_ACTIVE); /* polls do not feed it */
    command(&r, OMNID_DELTA_MODE_TORQUE, 0, 1, 1, 1); /* fed at tick 39 */
    ticks(&r, 39, 0);
    command(&r, OMNID_DELTA_MODE_TORQUE, 0, nan_, 1, 1); /* rejected: does not feed */
    ticks(&r, 1, 0); /* 40 ticks since the last valid command */
    CHECK_EQ(poll(&r), OMNID_DELTA_BRAKES_ENGAGED | OMNID_DELTA_WATCHDOG |
                           OMNID_DELTA_COMMAND_REJECTED);
    omnid_delta_outputs_get(&r.dev, &o);
    CHECK(o.brakes_engaged && o.torque[0] == 0.0f && o.torque[1] == 0.0f);
    /* latched: commands without the flag stay braked, and the bit stays */
    command(&r, OMNID_DELTA_MODE_TORQUE, 0, 1, 1, 1);
    ticks(&r, 100, 0);
    command(&r, OMNID_DELTA_MODE_HOLD, 0, 0, 0, 0);
    CHECK_EQ(poll(&r), OMNID_DELTA_BRAKES_ENGAGED | OMNID_DELTA_WATCHDOG);
    /* any accepted command with the flag clears the latch; a brake stays a brake */
    command(&r, OMNID_DELTA_MODE_BRAKE, REL, 0, 0, 0);
    CHECK_EQ(poll(&r), OMNID_DELTA_BRAKES_ENGAGED);
    ticks(&r, 40, 0);
    CHECK_EQ(poll(&r), OMNID_DELTA_BRAKES_ENGAGED | OMNID_DELTA_WATCHDOG);
    /* releasing the brakes clears it too */
    command(&r, OMNID_DELTA_MODE_HOLD, REL, 0, 0, 0);
    CHECK_EQ(poll(&r), OMNID_DELTA_HOLDING);
    ticks(&r, 39, 0);
    CHECK_EQ(poll(&r), OMNID_DELTA_HOLDING);
    ticks(&r, 1, 0);
    CHECK_EQ(poll(&r), OMNID_DELTA_BRAKES_ENGAGED | OMNID_DELTA_WATCHDOG); /* hold -> brake too */
}

TEST(test_delta_watchdog_armed_by_first_command)
{
    rig r;
    rig_init(&r);
    ticks(&r, 1000, 0); /* never commanded: braked, not latched */
    CHECK_EQ(poll(&r), OMNID_DELTA_BRAKES_ENGAGED);
    command(&r, OMNID_DELTA_MODE_BRAKE, 0, 0, 0, 0); /* a brake command arms it too */
    ticks(&r, 40, 0);
    CHECK_EQ(poll(&r), OMNID_DELTA_BRAKES_ENGAGED | OMNID_DELTA_WATCHDOG);
    command(&r, OMNID_DELTA_MODE_TORQUE, REL, 0, 0, 0);
    CHECK_EQ(poll(&r), OMNID_DELTA_TORQUE_ACTIVE);
}

TEST(test_delta_encoder_fault)
{
    rig r;
    rig_init(&r);
    command(&r, OMNID_DELTA_MODE_TORQUE, REL, 1, 1, 1);
    ticks(&r, 1, 1);
    CHECK_EQ(poll(&r), OMNID_DELTA_BRAKES_ENGAGED | OMNID_DELTA_ENCODER_FAULT);
    command(&r, OMNID_DELTA_MODE_TORQUE, REL, 1, 1, 1); /* refused while the fault lasts */
    ticks(&r, 1, 1);
    CHECK_EQ(poll(&r), OMNID_DELTA_BRAKES_ENGAGED | OMNID_DELTA_ENCODER_FAULT);
    ticks(&r, 1, 0); /* gone: the brakes stay until a release */
    CHECK_EQ(poll(&r), OMNID_DELTA_BRAKES_ENGAGED);
    command(&r, OMNID_DELTA_MODE_TORQUE, 0, 1, 1, 1);
    CHECK_EQ(poll(&r), OMNID_DELTA_BRAKES_ENGAGED);
    command(&r, OMNID_DELTA_MODE_TORQUE, REL, 1, 1, 1);
    CHECK_EQ(poll(&r), OMNID_DELTA_TORQUE_ACTIVE);
}

TEST(test_delta_sequence_tracking)
{
    rig r;
    rig_init(&r);
    poll(&r);
    r.seq = (uint16_t)(r.seq + 5u); /* 5 host frames lost */
    poll(&r);
    CHECK_EQ(r.dev.host_sequence.sequence_gap, 5u);
}
