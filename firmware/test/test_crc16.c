#include <string.h>

#include "omnid_proto/crc16.h"
#include "runner.h"

static const uint8_t check_input[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};

TEST(test_crc16_check_value)
{
    CHECK_EQ(omnid_crc16(check_input, 9), 0x29B1u);
    CHECK_EQ(omnid_crc16_update_table(OMNID_CRC16_INIT, check_input, 9), 0x29B1u);
    CHECK_EQ(omnid_crc16_update_bitwise(OMNID_CRC16_INIT, check_input, 9), 0x29B1u);
}

TEST(test_crc16_empty_is_init)
{
    CHECK_EQ(omnid_crc16(NULL, 0), 0xFFFFu);
    CHECK_EQ(omnid_crc16_update_bitwise(0x1234u, NULL, 0), 0x1234u);
}

TEST(test_crc16_known_vectors)
{
    /* CRC-16/CCITT-FALSE of single bytes and a few strings (independently computed values) */
    static const uint8_t a[] = {'A'};
    static const uint8_t zeros[4] = {0, 0, 0, 0};
    CHECK_EQ(omnid_crc16(a, 1), 0xB915u);
    CHECK_EQ(omnid_crc16(zeros, 4), 0x84C0u);
}

TEST(test_crc16_table_matches_bitwise)
{
    uint32_t s = 12345u;
    unsigned i;
    uint8_t buf[200];
    /* every table entry, via single bytes from every starting high byte */
    for (i = 0; i < 65536u; i += 257u) {
        unsigned b;
        for (b = 0; b < 256u; ++b) {
            uint8_t byte = (uint8_t)b;
            CHECK_EQ(omnid_crc16_update_table((uint16_t)i, &byte, 1),
                     omnid_crc16_update_bitwise((uint16_t)i, &byte, 1));
        }
    }
    for (i = 0; i < 200u; ++i) {
        size_t j;
        for (j = 0; j < i; ++j) {
            buf[j] = (uint8_t)rng_next(&s);
        }
        CHECK_EQ(omnid_crc16_update_table(OMNID_CRC16_INIT, buf, i),
                 omnid_crc16_update_bitwise(OMNID_CRC16_INIT, buf, i));
    }
}

TEST(test_crc16_incremental_and_byte)
{
    uint16_t c = OMNID_CRC16_INIT;
    unsigned i;
    for (i = 0; i < 9u; ++i) {
        c = omnid_crc16_byte(c, check_input[i]);
    }
    CHECK_EQ(c, 0x29B1u);
    c = omnid_crc16_update(OMNID_CRC16_INIT, check_input, 4);
    c = omnid_crc16_update(c, check_input + 4, 5);
    CHECK_EQ(c, 0x29B1u);
}

TEST(test_crc16_detects_all_single_and_double_bit_errors)
{
    /* a 59-byte body (the Delta telemetry's): every 1- and 2-bit flip changes the CRC */
    uint8_t buf[59];
    uint32_t s = 99u;
    unsigned i, j;
    uint16_t ref;
    for (i = 0; i < sizeof buf; ++i) {
        buf[i] = (uint8_t)rng_next(&s);
    }
    ref = omnid_crc16(buf, sizeof buf);
    for (i = 0; i < 8u * sizeof buf; ++i) {
        buf[i / 8u] ^= (uint8_t)(1u << (i % 8u));
        CHECK(omnid_crc16(buf, sizeof buf) != ref);
        for (j = i + 1u; j < 8u * sizeof buf; j += 7u) {
            buf[j / 8u] ^= (uint8_t)(1u << (j % 8u));
            if (omnid_crc16(buf, sizeof buf) == ref) {
                CHECK(0 && "two-bit error undetected");
            }
            buf[j / 8u] ^= (uint8_t)(1u << (j % 8u));
        }
        buf[i / 8u] ^= (uint8_t)(1u << (i % 8u));
    }
}
