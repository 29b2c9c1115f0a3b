#include <string.h>

#include "omnid_proto/omnid_proto.h"
#include "runner.h"

static int same_f32(float a, float b)
{
    return memcmp(&a, &b, sizeof a) == 0;
}

TEST(test_payload_sizes)
{
    unsigned t;
    unsigned known = 0;
    CHECK_EQ(omnid_payload_size(OMNID_TYPE_IDENTIFY), 0u);
    CHECK_EQ(omnid_payload_size(OMNID_TYPE_IDENTITY), 8u);
    CHECK_EQ(omnid_payload_size(OMNID_TYPE_DELTA_POLL), 0u);
    CHECK_EQ(omnid_payload_size(OMNID_TYPE_DELTA_COMMAND), 14u);
    CHECK_EQ(omnid_payload_size(OMNID_TYPE_DELTA_TELEMETRY), 52u);
    CHECK_EQ(omnid_payload_size(OMNID_TYPE_BASE_POLL), 0u);
    CHECK_EQ(omnid_payload_size(OMNID_TYPE_BASE_COMMAND), 18u);
    CHECK_EQ(omnid_payload_size(OMNID_TYPE_BASE_TELEMETRY), 42u);
    for (t = 0; t < 256u; ++t) {
        const int n = omnid_payload_size((uint8_t)t);
        if (n >= 0) {
            ++known;
            CHECK(n <= (int)OMNID_MAX_PAYLOAD);
        } else {
            CHECK_EQ(n, -1);
        }
    }
    CHECK_EQ(known, 8u);
}

TEST(test_field_helpers_little_endian)
{
    uint8_t b[4];
    omnid_put_u16(b, 0x1234u);
    CHECK(b[0] == 0x34 && b[1] == 0x12);
    CHECK_EQ(omnid_get_u16(b), 0x1234u);
    omnid_put_u32(b, 0x89ABCDEFu);
    CHECK(b[0] == 0xEF && b[1] == 0xCD && b[2] == 0xAB && b[3] == 0x89);
    CHECK_EQ(omnid_get_u32(b), 0x89ABCDEFu);
    omnid_put_i32(b, -2);
    CHECK(b[0] == 0xFE && b[1] == 0xFF && b[2] == 0xFF && b[3] == 0xFF);
    CHECK(omnid_get_i32(b) == -2);
    omnid_put_i32(b, INT32_MIN);
    CHECK(b[0] == 0 && b[1] == 0 && b[2] == 0 && b[3] == 0x80);
    CHECK(omnid_get_i32(b) == INT32_MIN);
    omnid_put_i32(b, INT32_MAX);
    CHECK(omnid_get_i32(b) == INT32_MAX);
    omnid_put_f32(b, 1.0f); /* 0x3F800000 */
    CHECK(b[0] == 0 && b[1] == 0 && b[2] == 0x80 && b[3] == 0x3F);
    CHECK(same_f32(omnid_get_f32(b), 1.0f));
    omnid_put_f32(b, -9.0f); /* 0xC1100000 */
    CHECK(b[0] == 0 && b[1] == 0 && b[2] == 0x10 && b[3] == 0xC1);
}

TEST(test_identity_layout_and_round_trip)
{
    omnid_identity m = {2, 1, 0x0103u, 0x00000007u}, r;
    uint8_t p[OMNID_IDENTITY_SIZE];
    static const uint8_t expect[] = {2, 1, 0x03, 0x01, 7, 0, 0, 0};
    omnid_pack_identity(&m, p);
    CHECK(memcmp(p, expect, sizeof expect) == 0);
    omnid_unpack_identity(p, &r);
    CHECK(r.device_kind == 2 && r.protocol_version == 1 && r.firmware_version == 0x0103u &&
          r.serial_number == 7u);
}

TEST(test_delta_command_layout_and_round_trip)
{
    omnid_delta_command m, r;
    uint8_t p[OMNID_DELTA_COMMAND_SIZE];
    static const uint8_t expect[] = {1, 1, 0, 0, 0x80, 0x3F, 0, 0, 0, 0, 0, 0, 0x10, 0xC1};
    m.mode = 1;
    m.flags = 1;
    m.torque[0] = 1.0f;
    m.torque[1] = 0.0f;
    m.torque[2] = -9.0f;
    omnid_pack_delta_command(&m, p);
    CHECK(memcmp(p, expect, sizeof expect) == 0);
    omnid_unpack_delta_command(p, &r);
    CHECK(r.mode == 1 && r.flags == 1);
    CHECK(same_f32(r.torque[0], 1.0f) && same_f32(r.torque[1], 0.0f) &&
          same_f32(r.torque[2], -9.0f));
}

TEST(test_delta_telemetry_layout_and_round_trip)
{
    omnid_delta_telemetry m, r;
    uint8_t p[OMNID_DELTA_TELEMETRY_SIZE];
    unsigned i;
    for (i = 0; i < 3u; ++i) {
        m.proximal_ticks[i] = 0x7FFFFFu - i;
        m.actuator_ticks[i] = 0x010203u + i;
        m.gimbal_ticks[i] = (uint16_t)(4095u - i);
        m.joint_torque[i] = -1.5f * (float)i;
    }
    m.status = 0x00A5u;
    m.applied_sequence = 0xABCDu;
    m.firmware_time_us = 0xDEADBEEFu;
    m.poll_sequence = 0x1357u;
    omnid_pack_delta_telemetry(&m, p);
    /* spot-check the offsets */
    CHECK(p[0] == 0xFF && p[1] == 0xFF && p[2] == 0x7F && p[3] == 0);   /* proximal[0] */
    CHECK(p[12] == 0x03 && p[13] == 0x02 && p[14] == 0x01);             /* actuator[0] */
    CHECK(p[24] == 0xFF && p[25] == 0x0F);                              /* gimbal[0] */
    CHECK(p[34] == 0 && p[35] == 0 && p[36] == 0xC0 && p[37] == 0xBF); /* torque[1] = -1.5 */
    CHECK(p[42] == 0xA5 && p[43] == 0x00);                              /* status */
    CHECK(p[44] == 0xCD && p[45] == 0xAB);                              /* applied_sequence */
    CHECK(p[46] == 0xEF && p[49] == 0xDE);                              /* firmware_time_us */
    CHECK(p[50] == 0x57 && p[51] == 0x13);                              /* poll_sequence */
    omnid_unpack_delta_telemetry(p, &r);
    for (i = 0; i < 3u; ++i) {
        CHECK_EQ(r.proximal_ticks[i], m.proximal_ticks[i]);
        CHECK_EQ(r.actuator_ticks[i], m.actuator_ticks[i]);
        CHECK_EQ(r.gimbal_ticks[i], m.gimbal_ticks[i]);
        CHECK(same_f32(r.joint_torque[i], m.joint_torque[i]));
    }
    CHECK_EQ(r.status, m.status);
    CHECK_EQ(r.applied_sequence, m.applied_sequence);
    CHECK_EQ(r.firmware_time_us, m.firmware_time_us);
    CHECK_EQ(r.poll_sequence, m.poll_sequence);
}

TEST(test_base_command_layout_and_round_trip)
{
    omnid_base_command m, r;
    uint8_t p[OMNID_BASE_COMMAND_SIZE];
    unsigned i;
    m.kind = 2;
    m.flags = 0x01;
    for (i = 0; i < 4u; ++i) {
        m.value[i] = (float)i - 1.0f;
    }
    omnid_pack_base_command(&m, p);
    CHECK(p[0] == 2 && p[1] == 1);
    CHECK(p[2] == 0 && p[3] == 0 && p[4] == 0x80 && p[5] == 0xBF); /* -1.0 */
    omnid_unpack_base_command(p, &r);
    CHECK(r.kind == 2 && r.flags == 1);
    for (i = 0; i < 4u; ++i) {
        CHECK(same_f32(r.value[i], m.value[i]));
    }
}

TEST(test_base_telemetry_layout_and_round_trip)
{
    omnid_base_telemetry m, r;
    uint8_t p[OMNID_BASE_TELEMETRY_SIZE];
    unsigned i;
    m.wheel_ticks[0] = -1;
    m.wheel_ticks[1] = INT32_MIN;
    m.wheel_ticks[2] = INT32_MAX;
    m.wheel_ticks[3] = 123456;
    for (i = 0; i < 4u; ++i) {
        m.wheel_speed[i] = 0.25f * (float)i;
    }
    m.status = 0x0053u;
    m.applied_sequence = 7;
    m.firmware_time_us = 1000000u;
    m.poll_sequence = 0xFFFFu;
    omnid_pack_base_telemetry(&m, p);
    CHECK(p[0] == 0xFF && p[3] == 0xFF && p[7] == 0x80 && p[11] == 0x7F);
    CHECK(p[32] == 0x53 && p[34] == 7 && p[40] == 0xFF && p[41] == 0xFF);
    omnid_unpack_base_telemetry(p, &r);
    for (i = 0; i < 4u; ++i) {
        CHECK(r.wheel_ticks[i] == m.wheel_ticks[i]);
        CHECK(same_f32(r.wheel_speed[i], m.wheel_speed[i]));
    }
    CHECK_EQ(r.status, m.status);
    CHECK_EQ(r.applied_sequence, m.applied_sequence);
    CHECK_EQ(r.firmware_time_us, m.firmware_time_us);
    CHECK_EQ(r.poll_sequence, m.poll_sequence);
}

/* Every message through the whole path: write a frame, decode it byte by byte, unpack. */
TEST(test_every_message_round_trips_through_the_wire)
{
    omnid_decoder d;
    uint8_t w[OMNID_MAX_WIRE];
    size_t n, i;
    const omnid_frame *f = NULL;
    uint32_t s = 4242u;
    unsigned iter;
    omnid_decoder_init(&d);
    for (iter = 0; iter < 200u; ++iter) {
        const uint16_t seq = (uint16_t)rng_next(&s);
        const uint8_t addr = (uint8_t)rng_next(&s);
        unsigned k;
        for (k = 0; k < 8u; ++k) {
            omnid_identity id, id2;
            omnid_delta_command dc, dc2;
            omnid_delta_telemetry dt, dt2;
            omnid_base_command bc, bc2;
            omnid_base_telemetry bt, bt2;
            uint8_t bytes[sizeof dt];
            size_t j;
            /* random bit patterns in every field (floats included: any bits must survive) */
            for (j = 0; j < sizeof bytes; ++j) {
                bytes[j] = (uint8_t)rng_next(&s);
            }
            memcpy(&id, bytes, sizeof id);
            memcpy(&dc, bytes, sizeof dc);
            memcpy(&dt, bytes, sizeof dt);
            memcpy(&bc, bytes, sizeof bc);
            memcpy(&bt, bytes, sizeof bt);
            switch (k) {
            case 0: n = omnid_write_identify(w, sizeof w, addr, seq); break;
            case 1: n = omnid_write_identity(w, sizeof w, addr, seq, &id); break;
            case 2: n = omnid_write_delta_poll(w, sizeof w, addr, seq); break;
            case 3: n = omnid_write_delta_command(w, sizeof w, addr, seq, &dc); break;
            case 4: n = omnid_write_delta_telemetry(w, sizeof w, addr, seq, &dt); break;
            case 5: n = omnid_write_base_poll(w, sizeof w, addr, seq); break;
            case 6: n = omnid_write_base_command(w, sizeof w, addr, seq, &bc); break;
            default: n = omnid_write_base_telemetry(w, sizeof w, addr, seq, &bt); break;
            }
            CHECK(n > 0u);
            CHECK_EQ(w[n - 1u], 0u);
            CHECK(memchr(w, 0, n - 1u) == NULL);
            f = NULL;
            for (i = 0; i < n; ++i) {
                const omnid_frame *g = omnid_decoder_push(&d, w[i]);
                if (g) {
                    CHECK_EQ(i, n - 1u);
                    f = g;
                }
            }
            CHECK(f != NULL);
            if (!f) {
                continue;
            }
            CHECK_EQ(f->address, addr);
            CHECK_EQ(f->sequence, seq);
            switch (k) {
            case 0: CHECK_EQ(f->type, OMNID_TYPE_IDENTIFY); break;
            case 1:
                omnid_unpack_identity(f->payload, &id2);
                CHECK(id2.device_kind == id.device_kind && id2.serial_number == id.serial_number &&
                      id2.firmware_version == id.firmware_version &&
                      id2.protocol_version == id.protocol_version);
                break;
            case 2: CHECK_EQ(f->type, OMNID_TYPE_DELTA_POLL); break;
            case 3:
                omnid_unpack_delta_command(f->payload, &dc2);
                CHECK(dc2.mode == dc.mode && dc2.flags == dc.flags);
                for (j = 0; j < 3u; ++j) {
                    CHECK(same_f32(dc2.torque[j], dc.torque[j]));
                }
                break;
            case 4:
                omnid_unpack_delta_telemetry(f->payload, &dt2);
                for (j = 0; j < 3u; ++j) {
                    CHECK(dt2.proximal_ticks[j] == dt.proximal_ticks[j]);
                    CHECK(dt2.actuator_ticks[j] == dt.actuator_ticks[j]);
                    CHECK(dt2.gimbal_ticks[j] == dt.gimbal_ticks[j]);
                    CHECK(same_f32(dt2.joint_torque[j], dt.joint_torque[j]));
                }
                CHECK(dt2.status == dt.status && dt2.applied_sequence == dt.applied_sequence &&
                      dt2.firmware_time_us == dt.firmware_time_us &&
                      dt2.poll_sequence == dt.poll_sequence);
                break;
            case 5: CHECK_EQ(f->type, OMNID_TYPE_BASE_POLL); break;
            case 6:
                omnid_unpack_base_command(f->payload, &bc2);
                CHECK(bc2.kind == bc.kind && bc2.flags == bc.flags);
                for (j = 0; j < 4u; ++j) {
                    CHECK(same_f32(bc2.value[j], bc.value[j]));
                }
                break;
            default:
                omnid_unpack_base_telemetry(f->payload, &bt2);
                for (j = 0; j < 4u; ++j) {
                    CHECK(bt2.wheel_ticks[j] == bt.wheel_ticks[j]);
                    CHECK(same_f32(bt2.wheel_speed[j], bt.wheel_speed[j]));
                }
                CHECK(bt2.status == bt.status && bt2.applied_sequence == bt.applied_sequence &&
                      bt2.firmware_time_us == bt.firmware_time_us &&
                      bt2.poll_sequence == bt.poll_sequence);
                break;
            }
        }
    }
    CHECK_EQ(omnid_decoder_counts_get(&d)->frames, 200u * 8u);
}

TEST(test_frame_write_capacity_and_overlap)
{
    uint8_t w[100];
    uint8_t payload[14] = {3, 1, 0, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8};
    omnid_delta_command dc;
    memset(&dc, 0, sizeof dc);
    CHECK_EQ(omnid_write_delta_command(w, OMNID_WIRE_SIZE(14) - 1u, 0x10, 0, &dc), 0u);
    CHECK_EQ(omnid_write_delta_command(w, OMNID_WIRE_SIZE(14), 0x10, 0, &dc), OMNID_WIRE_SIZE(14));
    CHECK_EQ(omnid_write_identify(w, 8, 0xFF, 0), 0u);
    CHECK_EQ(omnid_write_identify(w, 9, 0xFF, 0), 9u);
    CHECK_EQ(omnid_frame_write(w, sizeof w, 0x10, 0x55, 0, payload, OMNID_MAX_PAYLOAD + 1u), 0u);
    /* payload already inside out (overlapping) */
    {
        uint8_t ref[100];
        size_t a = omnid_frame_write(ref, sizeof ref, 0x10, OMNID_TYPE_DELTA_COMMAND, 9, payload,
                                     14);
        size_t b;
        memcpy(w + 3, payload, 14);
        b = omnid_frame_write(w, sizeof w, 0x10, OMNID_TYPE_DELTA_COMMAND, 9, w + 3, 14);
        CHECK_EQ(a, b);
        CHECK(memcmp(ref, w, a) == 0);
    }
}
