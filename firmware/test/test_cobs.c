#include <string.h>

#include "omnid_proto/cobs.h"
#include "runner.h"

static int encodes_to(const uint8_t *in, size_t n, const uint8_t *expect, size_t m)
{
    uint8_t out[600];
    uint8_t back[600];
    size_t len = omnid_cobs_encode(in, n, out, sizeof out);
    size_t blen = 0;
    if (len != m || memcmp(out, expect, m) != 0) {
        return 0;
    }
    if (omnid_cobs_decode(out, len, back, sizeof back, &blen) != OMNID_COBS_OK) {
        return 0;
    }
    return blen == n && (n == 0 || memcmp(back, in, n) == 0);
}

TEST(test_cobs_vectors)
{
    static const uint8_t i1[] = {0x00}, e1[] = {0x01, 0x01};
    static const uint8_t i2[] = {0x00, 0x00}, e2[] = {0x01, 0x01, 0x01};
    static const uint8_t i3[] = {0x00, 0x11, 0x00}, e3[] = {0x01, 0x02, 0x11, 0x01};
    static const uint8_t i4[] = {0x11, 0x22, 0x00, 0x33}, e4[] = {0x03, 0x11, 0x22, 0x02, 0x33};
    static const uint8_t i5[] = {0x11, 0x22, 0x33, 0x44}, e5[] = {0x05, 0x11, 0x22, 0x33, 0x44};
    static const uint8_t i6[] = {0x11, 0x00, 0x00, 0x00}, e6[] = {0x02, 0x11, 0x01, 0x01, 0x01};
    static const uint8_t e0[] = {0x01};
    uint8_t in[256], ex[260];
    unsigned i;
    CHECK(encodes_to(NULL, 0, e0, 1));
    CHECK(encodes_to(i1, sizeof i1, e1, sizeof e1));
    CHECK(encodes_to(i2, sizeof i2, e2, sizeof e2));
    CHECK(encodes_to(i3, sizeof i3, e3, sizeof e3));
    CHECK(encodes_to(i4, sizeof i4, e4, sizeof e4));
    CHECK(encodes_to(i5, sizeof i5, e5, sizeof e5));
    CHECK(encodes_to(i6, sizeof i6, e6, sizeof e6));
    /* 01 02 .. FE (254 bytes) -> FF 01 .. FE */
    for (i = 0; i < 254u; ++i) {
        in[i] = (uint8_t)(i + 1u);
        ex[1u + i] = (uint8_t)(i + 1u);
    }
    ex[0] = 0xFF;
    CHECK(encodes_to(in, 254, ex, 255));
    /* 00 01 .. FE (255 bytes) -> 01 FF 01 .. FE */
    in[0] = 0;
    for (i = 0; i < 254u; ++i) {
        in[1u + i] = (uint8_t)(i + 1u);
        ex[2u + i] = (uint8_t)(i + 1u);
    }
    ex[0] = 0x01;
    ex[1] = 0xFF;
    CHECK(encodes_to(in, 255, ex, 256));
    /* 01 .. FF (255 bytes) -> FF 01 .. FE 02 FF */
    for (i = 0; i < 255u; ++i) {
        in[i] = (uint8_t)(i + 1u);
    }
    ex[0] = 0xFF;
    for (i = 0; i < 254u; ++i) {
        ex[1u + i] = (uint8_t)(i + 1u);
    }
    ex[255] = 0x02;
    ex[256] = 0xFF;
    CHECK(encodes_to(in, 255, ex, 257));
    /* 02 .. FF 00 (255 bytes) -> FF 02 .. FF 01 01 */
    for (i = 0; i < 254u; ++i) {
        in[i] = (uint8_t)(i + 2u);
        ex[1u + i] = (uint8_t)(i + 2u);
    }
    in[254] = 0;
    ex[0] = 0xFF;
    ex[255] = 0x01;
    ex[256] = 0x01;
    CHECK(encodes_to(in, 255, ex, 257));
}

TEST(test_cobs_round_trip_random)
{
    uint32_t s = 7u;
    uint8_t in[600], enc[700], dec[600];
    unsigned iter;
    for (iter = 0; iter < 3000u; ++iter) {
        size_t n = rng_next(&s) % 600u;
        size_t i, m, back = 0;
        const unsigned zero_odds = 1u + rng_next(&s) % 8u;
        for (i = 0; i < n; ++i) {
            in[i] = (rng_next(&s) % zero_odds == 0u) ? 0u : (uint8_t)rng_next(&s);
        }
        m = omnid_cobs_encode(in, n, enc, sizeof enc);
        CHECK(m != 0u && m <= OMNID_COBS_MAX_ENCODED(n));
        CHECK(memchr(enc, 0, m) == NULL);
        CHECK_EQ(omnid_cobs_decode(enc, m, dec, sizeof dec, &back), OMNID_COBS_OK);
        CHECK_EQ(back, n);
        CHECK(n == 0u || memcmp(in, dec, n) == 0);
        /* exact capacity works, one less does not */
        CHECK_EQ(omnid_cobs_encode(in, n, enc, m), m);
        CHECK_EQ(omnid_cobs_encode(in, n, enc, m - 1u), 0u);
        if (n > 0u) {
            CHECK_EQ(omnid_cobs_decode(enc, m, dec, n, &back), OMNID_COBS_OK);
            CHECK_EQ(omnid_cobs_decode(enc, m, dec, n - 1u, &back), OMNID_COBS_OVERFLOW);
        }
    }
}

TEST(test_cobs_decode_errors)
{
    static const uint8_t truncated[] = {0x05, 0x11, 0x22};
    static const uint8_t zero_code[] = {0x02, 0x11, 0x00};
    static const uint8_t zero_data[] = {0x03, 0x00, 0x11};
    uint8_t out[16];
    size_t n = 99;
    CHECK_EQ(omnid_cobs_decode(truncated, 0, out, sizeof out, &n), OMNID_COBS_EMPTY);
    CHECK_EQ(omnid_cobs_decode(truncated, sizeof truncated, out, sizeof out, &n),
             OMNID_COBS_TRUNCATED);
    CHECK_EQ(omnid_cobs_decode(zero_code, sizeof zero_code, out, sizeof out, &n), OMNID_COBS_ZERO);
    CHECK_EQ(omnid_cobs_decode(zero_data, sizeof zero_data, out, sizeof out, &n), OMNID_COBS_ZERO);
    CHECK_EQ(n, 99u); /* untouched on error */
    CHECK_EQ(omnid_cobs_encode(truncated, 3, out, 0), 0u);
}
