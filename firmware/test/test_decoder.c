#include <string.h>

#include "omnid_proto/omnid_proto.h"
#include "runner.h"

/* Feed bytes; return the number of frames completed, keep a copy of the last one. */
static unsigned feed(omnid_decoder *d, const uint8_t *w, size_t n, omnid_frame *last,
                     uint8_t *last_payload)
{
    unsigned frames = 0;
    size_t i;
    for (i = 0; i < n; ++i) {
        const omnid_frame *f = omnid_decoder_push(d, w[i]);
        if (f) {
            ++frames;
            if (last) {
                *last = *f;
                memcpy(last_payload, f->payload, f->payload_len);
            }
        }
    }
    return frames;
}

static int counts_are(const omnid_decoder *d, uint32_t frames, uint32_t framing, uint32_t length,
                      uint32_t crc, uint32_t version, uint32_t unknown_type)
{
    const omnid_decoder_counts *c = omnid_decoder_counts_get(d);
    return c->frames == frames && c->framing == framing && c->length == length && c->crc == crc &&
           c->version == version && c->unknown_type == unknown_type;
}

TEST(test_decoder_every_type)
{
    static const uint8_t types[] = {OMNID_TYPE_IDENTIFY,        OMNID_TYPE_IDENTITY,
                                    OMNID_TYPE_DELTA_POLL,      OMNID_TYPE_DELTA_COMMAND,
                                    OMNID_TYPE_DELTA_TELEMETRY, OMNID_TYPE_BASE_POLL,
                                    OMNID_TYPE_BASE_COMMAND,    OMNID_TYPE_BASE_TELEMETRY};
    omnid_decoder d;
    unsigned t;
    omnid_decoder_init(&d);
    for (t = 0; t < sizeof types; ++t) {
        uint8_t payload[64], wire[80], got[64];
        omnid_frame f;
        const size_t n = (size_t)omnid_payload_size(types[t]);
        size_t i, w;
        for (i = 0; i < n; ++i) {
            payload[i] = (uint8_t)(i * 37u); /* includes zeros */
        }
        w = make_wire(wire, sizeof wire, 1, 0x10, types[t], (uint16_t)(0xBEEF + t), payload, n, 0);
        CHECK_EQ(w, OMNID_WIRE_SIZE(n));
        CHECK_EQ(feed(&d, wire, w, &f, got), 1u);
        CHECK_EQ(f.version, 1u);
        CHECK_EQ(f.address, 0x10u);
        CHECK_EQ(f.type, types[t]);
        CHECK_EQ(f.sequence, 0xBEEFu + t);
        CHECK_EQ(f.payload_len, n);
        CHECK(n == 0 || memcmp(got, payload, n) == 0);
    }
    CHECK(counts_are(&d, sizeof types, 0, 0, 0, 0, 0));
}

TEST(test_decoder_matches_frame_writer)
{
    omnid_decoder d;
    uint8_t a[80], b[80];
    uint8_t payload[14] = {1, 0, 0, 0, 0x80, 0x3F, 0, 0, 0, 0, 0, 0, 0x80, 0xBF};
    size_t na, nb;
    omnid_decoder_init(&d);
    na = make_wire(a, sizeof a, 1, 0x10, OMNID_TYPE_DELTA_COMMAND, 513, payload, 14, 0);
    nb = omnid_frame_write(b, sizeof b, 0x10, OMNID_TYPE_DELTA_COMMAND, 513, payload, 14);
    CHECK_EQ(na, nb);
    CHECK(memcmp(a, b, na) == 0);
}

TEST(test_decoder_drop_kinds)
{
    omnid_decoder d;
    uint8_t wire[400], body[400];
    uint8_t payload[64] = {0};
    size_t n;
    omnid_decoder_init(&d);

    /* crc */
    n = make_wire(wire, sizeof wire, 1, 0x10, OMNID_TYPE_DELTA_POLL, 1, NULL, 0, 0x0001);
    CHECK_EQ(feed(&d, wire, n, NULL, NULL), 0u);
    CHECK(counts_are(&d, 0, 0, 0, 1, 0, 0));
    /* version (intact frame of another version) */
    n = make_wire(wire, sizeof wire, 2, 0x10, OMNID_TYPE_DELTA_POLL, 1, NULL, 0, 0);
    CHECK_EQ(feed(&d, wire, n, NULL, NULL), 0u);
    CHECK(counts_are(&d, 0, 0, 0, 1, 1, 0));
    /* version 0 too */
    n = make_wire(wire, sizeof wire, 0, 0x10, OMNID_TYPE_DELTA_POLL, 1, NULL, 0, 0);
    CHECK_EQ(feed(&d, wire, n, NULL, NULL), 0u);
    CHECK(counts_are(&d, 0, 0, 0, 1, 2, 0));
    /* unknown type */
    n = make_wire(wire, sizeof wire, 1, 0x10, 0x42, 1, NULL, 0, 0);
    CHECK_EQ(feed(&d, wire, n, NULL, NULL), 0u);
    CHECK(counts_are(&d, 0, 0, 0, 1, 2, 1));
    /* wrong payload size for a known type */
    n = make_wire(wire, sizeof wire, 1, 0x10, OMNID_TYPE_DELTA_POLL, 1, payload, 1, 0);
    CHECK_EQ(feed(&d, wire, n, NULL, NULL), 0u);
    n = make_wire(wire, sizeof wire, 1, 0x10, OMNID_TYPE_DELTA_COMMAND, 1, payload, 13, 0);
    CHECK_EQ(feed(&d, wire, n, NULL, NULL), 0u);
    CHECK(counts_are(&d, 0, 0, 2, 1, 2, 1));
    /* body shorter than header + crc: 6 bytes, and the empty body (code 0x01 alone) */
    memset(body, 0x11, 6);
    n = wire_from_body(wire, sizeof wire, body, 6);
    CHECK_EQ(feed(&d, wire, n, NULL, NULL), 0u);
    {
        static const uint8_t lone_code[] = {0x01, 0x00};
        CHECK_EQ(feed(&d, lone_code, 2, NULL, NULL), 0u);
    }
    CHECK(counts_are(&d, 0, 0, 4, 1, 2, 1));
    /* framing: a code pointing past the delimiter */
    {
        static const uint8_t bad[] = {0x09, 0x01, 0x10, 0x10, 0x00};
        CHECK_EQ(feed(&d, bad, sizeof bad, NULL, NULL), 0u);
    }
    CHECK(counts_are(&d, 0, 1, 4, 1, 2, 1));
    /* over length: a 64-byte body is fine, 65 (66 encoded bytes) is not */
    n = make_wire(wire, sizeof wire, 1, 0x10, OMNID_TYPE_DELTA_POLL, 1, payload, 57, 0);
    CHECK_EQ(n, 66u);
    CHECK_EQ(feed(&d, wire, n, NULL, NULL), 0u); /* valid size for no type: length */
    CHECK(counts_are(&d, 0, 1, 5, 1, 2, 1));
    n = make_wire(wire, sizeof wire, 1, 0x10, OMNID_TYPE_DELTA_POLL, 1, payload, 58, 0);
    CHECK_EQ(n, 67u);
    CHECK_EQ(feed(&d, wire, n, NULL, NULL), 0u);
    CHECK(counts_are(&d, 0, 1, 6, 1, 2, 1));
    /* a long run without delimiter counts once */
    memset(wire, 0x55, 300);
    wire[300] = 0;
    CHECK_EQ(feed(&d, wire, 301, NULL, NULL), 0u);
    CHECK(counts_are(&d, 0, 1, 7, 1, 2, 1));
    /* and the next frame is fine */
    n = make_wire(wire, sizeof wire, 1, 0x20, OMNID_TYPE_BASE_POLL, 9, NULL, 0, 0);
    CHECK_EQ(feed(&d, wire, n, NULL, NULL), 1u);
    CHECK(counts_are(&d, 1, 1, 7, 1, 2, 1));
}

TEST(test_decoder_check_order)
{
    /* the first failing check names the drop */
    omnid_decoder d;
    uint8_t wire[100];
    size_t n;
    omnid_decoder_init(&d);
    /* bad crc + bad version + unknown type -> crc */
    n = make_wire(wire, sizeof wire, 7, 0x10, 0x55, 1, NULL, 0, 0x8000);
    feed(&d, wire, n, NULL, NULL);
    CHECK(counts_are(&d, 0, 0, 0, 1, 0, 0));
    /* bad version + unknown type -> version */
    n = make_wire(wire, sizeof wire, 7, 0x10, 0x55, 1, NULL, 0, 0);
    feed(&d, wire, n, NULL, NULL);
    CHECK(counts_are(&d, 0, 0, 0, 1, 1, 0));
    /* unknown type with any size -> unknown_type */
    {
        uint8_t p[20] = {0};
        n = make_wire(wire, sizeof wire, 1, 0x10, 0x55, 1, p, 20, 0);
        feed(&d, wire, n, NULL, NULL);
    }
    CHECK(counts_are(&d, 0, 0, 0, 1, 1, 1));
}

TEST(test_decoder_empty_frames_and_resync)
{
    omnid_decoder d;
    uint8_t wire[100];
    size_t n;
    omnid_frame f;
    uint8_t p[64];
    static const uint8_t zeros[] = {0, 0, 0, 0};
    static const uint8_t garbage[] = {0x33, 0x12, 0x99};
    omnid_decoder_init(&d);
    CHECK_EQ(feed(&d, zeros, sizeof zeros, NULL, NULL), 0u);
    CHECK(counts_are(&d, 0, 0, 0, 0, 0, 0));
    /* garbage then a frame without a leading delimiter: both merge (one drop), then resync */
    n = make_wire(wire, sizeof wire, 1, 0x10, OMNID_TYPE_DELTA_POLL, 5, NULL, 0, 0);
    feed(&d, garbage, sizeof garbage, NULL, NULL);
    CHECK_EQ(feed(&d, wire, n, NULL, NULL), 0u);
    CHECK_EQ(feed(&d, wire, n, &f, p), 1u);
    CHECK_EQ(f.sequence, 5u);
    /* a leading delimiter protects the frame from the garbage before it */
    feed(&d, garbage, sizeof garbage, NULL, NULL);
    CHECK_EQ(feed(&d, zeros, 1, NULL, NULL), 0u);
    CHECK_EQ(feed(&d, wire, n, &f, p), 1u);
    /* reset drops a partial frame silently */
    feed(&d, wire, n - 3u, NULL, NULL);
    omnid_decoder_reset(&d);
    CHECK_EQ(feed(&d, wire, n, &f, p), 1u);
    CHECK_EQ(omnid_decoder_counts_get(&d)->frames, 3u);
}

TEST(test_decoder_corrupt_frame_costs_that_frame)
{
    omnid_decoder d;
    uint8_t stream[400];
    size_t a, b, c, pos = 0;
    unsigned frames;
    uint8_t payload[52];
    memset(payload, 0xA5, sizeof payload);
    omnid_decoder_init(&d);
    a = make_wire(stream, sizeof stream, 1, 0x10, OMNID_TYPE_DELTA_TELEMETRY, 1, payload, 52, 0);
    pos = a;
    b = make_wire(stream + pos, sizeof stream - pos, 1, 0x10, OMNID_TYPE_DELTA_TELEMETRY, 2,
                  payload, 52, 0);
    stream[pos + 10] ^= 0x40; /* corrupt the middle frame */
    pos += b;
    c = make_wire(stream + pos, sizeof stream - pos, 1, 0x10, OMNID_TYPE_DELTA_TELEMETRY, 3,
                  payload, 52, 0);
    pos += c;
    frames = feed(&d, stream, pos, NULL, NULL);
    CHECK_EQ(frames, 2u);
    CHECK_EQ(omnid_decoder_counts_get(&d)->crc, 1u);
}

TEST(test_decoder_max_body)
{
    /* a 64-byte body that happens to be valid COBS decodes up to the type check */
    omnid_decoder d;
    uint8_t wire[100];
    uint8_t p[57];
    size_t n;
    memset(p, 0, sizeof p); /* all zeros: every byte becomes a code byte */
    omnid_decoder_init(&d);
    n = make_wire(wire, sizeof wire, 1, 0x10, OMNID_TYPE_DELTA_TELEMETRY, 0, p, 57, 0);
    CHECK_EQ(n, OMNID_MAX_WIRE);
    CHECK_EQ(feed(&d, wire, n, NULL, NULL), 0u);
    CHECK(counts_are(&d, 0, 0, 1, 0, 0, 0)); /* 57 != 52 */
}

TEST(test_seq_tracker)
{
    omnid_seq_tracker t;
    omnid_seq_init(&t);
    CHECK_EQ(omnid_seq_observe(&t, 1000), 0u); /* first: no predecessor */
    CHECK_EQ(omnid_seq_observe(&t, 1001), 0u);
    CHECK_EQ(omnid_seq_observe(&t, 1001), 0u); /* repeat */
    CHECK_EQ(omnid_seq_observe(&t, 1005), 3u); /* 1002..1004 lost */
    CHECK_EQ(omnid_seq_observe(&t, 10), 0u);   /* step back: restarted peer */
    CHECK_EQ(omnid_seq_observe(&t, 11), 0u);
    CHECK_EQ(t.sequence_gap, 3u);
    omnid_seq_init(&t);
    omnid_seq_observe(&t, 0xFFFE);
    CHECK_EQ(omnid_seq_observe(&t, 0xFFFF), 0u);
    CHECK_EQ(omnid_seq_observe(&t, 0x0001), 1u); /* wraps: 0x0000 lost */
    CHECK_EQ(omnid_seq_observe(&t, 0x8000), 0x7FFEu); /* d = 0x7FFF: the largest jump */
    CHECK_EQ(omnid_seq_observe(&t, 0x0000), 0u);      /* d = 0x8000: a step back */
    CHECK_EQ(t.sequence_gap, 1u + 0x7FFEu);
}
