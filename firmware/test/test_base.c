#include <string.h>

#include "omnid_proto/omnid_proto.h"
#include "runner.h"

typedef struct {
    omnid_base dev;
    omnid_decoder rx, host;
    omnid_base_sensors sensors;
    uint16_t seq;
    uint32_t now;
    uint8_t reply[OMNID_MAX_WIRE];
    size_t reply_len;
    omnid_base_telemetry tel;
    omnid_identity id;
    int got_tel, got_id;
} rig;

static void rig_init(rig *r)
{
    omnid_base_config cfg;
    unsigned i;
    memset(r, 0, sizeof *r);
    omnid_base_default_config(&cfg);
    cfg.serial_number = 9;
    omnid_base_init(&r->dev, &cfg, 0);
    omnid_decoder_init(&r->rx);
    omnid_decoder_init(&r->host);
    for (i = 0; i < 4u; ++i) {
        r->sensors.wheel_ticks[i] = -1000 * (int32_t)i;
        r->sensors.wheel_speed[i] = 0.1f * (float)i;
    }
    r->sensors.firmware_time_us = 42u;
}

static void deliver(rig *r, const uint8_t *w, size_t n)
{
    size_t i, j;
    r->got_tel = r->got_id = 0;
    r->reply_len = 0;
    for (i = 0; i < n; ++i) {
        const omnid_frame *f = omnid_decoder_push(&r->rx, w[i]);
        if (f) {
            r->reply_len =
                omnid_base_handle(&r->dev, f, &r->sensors, r->now, r->reply, sizeof r->reply);
            for (j = 0; j < r->reply_len; ++j) {
                const omnid_frame *g = omnid_decoder_push(&r->host, r->reply[j]);
                if (g && g->type == OMNID_TYPE_BASE_TELEMETRY) {
                    omnid_unpack_base_telemetry(g->payload, &r->tel);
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
    deliver(r, w, omnid_write_base_poll(w, sizeof w, OMNID_ADDRESS_BASE, s));
    CHECK(r->got_tel);
    CHECK_EQ(r->tel.poll_sequence, s);
    return r->tel.status;
}

static uint16_t command(rig *r, uint8_t kind, uint8_t flags, float a, float b, float c, float d)
{
    uint8_t w[OMNID_MAX_WIRE];
    omnid_base_command m;
    const uint16_t s = r->seq++;
    m.kind = kind;
    m.flags = flags;
    m.value[0] = a;
    m.value[1] = b;
    m.value[2] = c;
    m.value[3] = d;
    deliver(r, w, omnid_write_base_command(w, sizeof w, OMNID_ADDRESS_BASE, s, &m));
    CHECK_EQ(r->reply_len, 0u);
    return s;
}

static void ticks(rig *r, uint32_t n, int motor, int enc)
{
    uint32_t i;
    for (i = 0; i < n; ++i) {
        ++r->now;
        omnid_base_tick(&r->dev, r->now, motor, enc);
    }
}

static int near(float a, float b)
{
    const float d = a - b;
    return d < 1e-4f && d > -1e-4f;
}

static float f32_bits(uint32_t bits)
{
    float f;
    memcpy(&f, &bits, sizeof f);
    return f;
}

TEST(test_base_identity_and_telemetry)
{
    rig r;
    uint8_t w[OMNID_MAX_WIRE];
    unsigned i;
    rig_init(&r);
    deliver(&r, w, omnid_write_identify(w, sizeof w, OMNID_ADDRESS_BROADCAST, 1));
    CHECK(r.got_id && r.id.device_kind == OMNID_DEVICE_KIND_BASE && r.id.serial_number == 9u);
    deliver(&r, w, omnid_write_identify(w, sizeof w, OMNID_ADDRESS_DELTA, 2));
    CHECK(!r.got_id);
    deliver(&r, w, omnid_write_delta_poll(w, sizeof w, OMNID_ADDRESS_BASE, 3));
    CHECK_EQ(r.reply_len, 0u);
    CHECK_EQ(poll(&r), OMNID_BASE_STOPPED);
    CHECK_EQ(r.tel.applied_sequence, 0u);
    CHECK_EQ(r.tel.firmware_time_us, 42u);
    for (i = 0; i < 4u; ++i) {
        CHECK(r.tel.wheel_ticks[i] == -1000 * (int32_t)i);
        CHECK(r.tel.wheel_speed[i] == 0.1f * (float)i);
    }
}

TEST(test_base_kinematics)
{
    omnid_base_config cfg;
    float w[4];
    const float r = 0.0762f, l = 0.2159f + 0.1905f;
    omnid_base_default_config(&cfg);
    omnid_base_twist_to_wheels(&cfg, 0.1f, 0, 0, w); /* forward: all wheels forward */
    CHECK(near(w[0], 0.1f / r) && near(w[1], 0.1f / r) && near(w[2], 0.1f / r) &&
          near(w[3], 0.1f / r));
    omnid_base_twist_to_wheels(&cfg, 0, 0.1f, 0, w); /* left: X layout */
    CHECK(near(w[0], -0.1f / r) && near(w[1], 0.1f / r) && near(w[2], 0.1f / r) &&
          near(w[3], -0.1f / r));
    omnid_base_twist_to_wheels(&cfg, 0, 0, 0.5f, w); /* counter-clockwise: right side forward */
    CHECK(near(w[0], -0.5f * l / r) && near(w[1], 0.5f * l / r) && near(w[2], -0.5f * l / r) &&
          near(w[3], 0.5f * l / r));
}

TEST(test_base_commands)
{
    rig r;
    omnid_base_outputs o;
    uint16_t s;
    rig_init(&r);
    s = command(&r, OMNID_BASE_KIND_WHEELS, 0, 1, -2, 3, -4);
    CHECK_EQ(poll(&r), 0u);
    CHECK_EQ(r.tel.applied_sequence, s);
    omnid_base_outputs_get(&r.dev, &o);
    CHECK(!o.stopped && o.wheel_speed[0] == 1.0f && o.wheel_speed[3] == -4.0f);
    command(&r, OMNID_BASE_KIND_TWIST, 0, 0.1f, 0, 0, 0);
    CHECK_EQ(poll(&r), 0u);
    omnid_base_outputs_get(&r.dev, &o);
    CHECK(near(o.wheel_speed[0], 0.1f / 0.0762f));
    command(&r, OMNID_BASE_KIND_TWIST, 0, 0, 0, 0, 0); /* a twist of zeros is not a stop */
    CHECK_EQ(poll(&r), 0u);
    command(&r, OMNID_BASE_KIND_STOP, 0, 0, 0, 0, 0);
    CHECK_EQ(poll(&r), OMNID_BASE_STOPPED);
    omnid_base_outputs_get(&r.dev, &o);
    CHECK(o.stopped && o.wheel_speed[0] == 0.0f && o.wheel_speed[1] == 0.0f);
    /* an ordinary stop needs no flag to leave */
    command(&r, OMNID_BASE_KIND_WHEELS, 0, 1, 1, 1, 1);
    CHECK_EQ(poll(&r), 0u);
}

TEST(test_base_rejects)
{
    rig r;
    omnid_base_outputs o;
    uint16_t good;
    rig_init(&r);
    good = command(&r, OMNID_BASE_KIND_WHEELS, 0, 1, 1, 1, 1);
    command(&r, 3, 0, 0, 0, 0, 0);
    CHECK_EQ(poll(&r), OMNID_BASE_COMMAND_REJECTED);
    command(&r, OMNID_BASE_KIND_WHEELS, 0, 1, 1, 1, f32_bits(0xFF800000u));
    command(&r, OMNID_BASE_KIND_TWIST, 0, 0, 0, f32_bits(0x7FC00001u), 0);
    CHECK_EQ(poll(&r), OMNID_BASE_COMMAND_REJECTED);
    /* every value must be finite, whatever the kind uses */
    command(&r, OMNID_BASE_KIND_TWIST, 0, 0.1f, 0, 0, f32_bits(0x7FC00000u));
    command(&r, OMNID_BASE_KIND_STOP, 0, f32_bits(0x7F800000u), 0, 0, 0);
    CHECK_EQ(poll(&r), OMNID_BASE_COMMAND_REJECTED);
    /* a twist whose wheel speeds overflow */
    command(&r, OMNID_BASE_KIND_TWIST, 0, 3.0e38f, -3.0e38f, 0, 0);
    CHECK_EQ(poll(&r), OMNID_BASE_COMMAND_REJECTED);
    CHECK_EQ(r.tel.applied_sequence, good);
    omnid_base_outputs_get(&r.dev, &o);
    CHECK(o.wheel_speed[0] == 1.0f);
    command(&r, OMNID_BASE_KIND_STOP, 0, 0, 0, 0, 0);
    CHECK_EQ(poll(&r), OMNID_BASE_STOPPED);
}

TEST(test_base_speed_limit_scales)
{
    rig r;
    omnid_base_outputs o;
    rig_init(&r);
    command(&r, OMNID_BASE_KIND_WHEELS, 0, 50, -12.5f, 25, 0); /* limit 25 rad/s */
    omnid_base_outputs_get(&r.dev, &o);
    CHECK(near(o.wheel_speed[0], 25) && near(o.wheel_speed[1], -6.25f) &&
          near(o.wheel_speed[2], 12.5f) && o.wheel_speed[3] == 0.0f);
    CHECK_EQ(poll(&r), OMNID_BASE_SPEED_LIMIT);
    CHECK_EQ(poll(&r), 0u); /* reported once */
    command(&r, OMNID_BASE_KIND_WHEELS, 0, 25, -25, 0, 0); /* at the limit */
    CHECK_EQ(poll(&r), 0u);
    command(&r, OMNID_BASE_KIND_TWIST, 0, 1.0e30f, -1.0e30f, 1.0e30f, 0); /* huge but finite */
    omnid_base_outputs_get(&r.dev, &o);
    {
        unsigned i;
        float fastest = 0;
        for (i = 0; i < 4u; ++i) {
            const float a = o.wheel_speed[i] < 0 ? -o.wheel_speed[i] : o.wheel_speed[i];
            CHECK(a <= 25.0f);
            if (a > fastest) {
                fastest = a;
            }
        }
        CHECK(near(fastest, 25.0f));
    }
    CHECK_EQ(poll(&r), OMNID_BASE_SPEED_LIMIT);
    command(&r, OMNID_BASE_KIND_WHEELS, 0, 3.4e38f, -3.4e38f, 1, 0);
    omnid_base_outputs_get(&r.dev, &o);
    CHECK(near(o.wheel_speed[0], 25) && near(o.wheel_speed[1], -25) && near(o.wheel_speed[2], 0));
}

TEST(test_base_watchdog_and_release)
{
    rig r;
    omnid_base_outputs o;
    rig_init(&r);
    command(&r, OMNID_BASE_KIND_WHEELS, 0, 1, 1, 1, 1);
    ticks(&r, 39, 0, 0);
    CHECK_EQ(poll(&r), 0u);
    ticks(&r, 1, 0, 0);
    CHECK_EQ(poll(&r), OMNID_BASE_STOPPED | OMNID_BASE_WATCHDOG);
    omnid_base_outputs_get(&r.dev, &o);
    CHECK(o.stopped && o.wheel_speed[0] == 0.0f);
    command(&r, OMNID_BASE_KIND_WHEELS, 0, 1, 1, 1, 1); /* applied as stop */
    CHECK_EQ(poll(&r), OMNID_BASE_STOPPED | OMNID_BASE_WATCHDOG);
    command(&r, OMNID_BASE_KIND_WHEELS, 0, 99, 1, 1, 1); /* applied as stop, still limited */
    CHECK_EQ(poll(&r), OMNID_BASE_STOPPED | OMNID_BASE_WATCHDOG | OMNID_BASE_SPEED_LIMIT);
    command(&r, OMNID_BASE_KIND_STOP, OMNID_FLAG_RELEASE_BRAKES, 0, 0, 0, 0); /* clears it */
    CHECK_EQ(poll(&r), OMNID_BASE_STOPPED);
    ticks(&r, 40, 0, 0);
    command(&r, OMNID_BASE_KIND_TWIST, OMNID_FLAG_RELEASE_BRAKES, 0.1f, 0, 0, 0);
    CHECK_EQ(poll(&r), 0u);
}

TEST(test_base_faults)
{
    rig r;
    rig_init(&r);
    command(&r, OMNID_BASE_KIND_WHEELS, 0, 1, 1, 1, 1);
    ticks(&r, 1, 1, 0);
    CHECK_EQ(poll(&r), OMNID_BASE_STOPPED | OMNID_BASE_MOTOR_FAULT);
    command(&r, OMNID_BASE_KIND_WHEELS, 0, 1, 1, 1, 1);
    ticks(&r, 1, 0, 1);
    CHECK_EQ(poll(&r), OMNID_BASE_STOPPED | OMNID_BASE_ENCODER_FAULT);
    ticks(&r, 1, 0, 0);
    CHECK_EQ(poll(&r), OMNID_BASE_STOPPED); /* no automatic resume */
    command(&r, OMNID_BASE_KIND_WHEELS, 0, 1, 1, 1, 1);
    CHECK_EQ(poll(&r), 0u);
}
