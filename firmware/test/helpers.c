#include <string.h>

#include "omnid_proto/omnid_proto.h"
#include "runner.h"

size_t wire_from_body(uint8_t *out, size_t cap, const uint8_t *body, size_t len)
{
    size_t n;
    if (cap == 0u) {
        return 0u;
    }
    n = omnid_cobs_encode(body, len, out, cap - 1u);
    if (n == 0u) {
        return 0u;
    }
    out[n] = 0u;
    return n + 1u;
}

size_t make_wire(uint8_t *out, size_t cap, uint8_t version, uint8_t address, uint8_t type,
                 uint16_t seq, const uint8_t *payload, size_t payload_len, uint16_t crc_xor)
{
    uint8_t body[300];
    uint16_t crc;
    size_t n = 0;
    body[n++] = version;
    body[n++] = address;
    body[n++] = type;
    body[n++] = (uint8_t)(seq & 0xFFu);
    body[n++] = (uint8_t)(seq >> 8);
    if (payload_len) {
        memcpy(body + n, payload, payload_len);
    }
    n += payload_len;
    crc = (uint16_t)(omnid_crc16(body, n) ^ crc_xor);
    body[n++] = (uint8_t)(crc & 0xFFu);
    body[n++] = (uint8_t)(crc >> 8);
    return wire_from_body(out, cap, body, n);
}

uint32_t rng_next(uint32_t *state)
{
    uint32_t x = *state;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    *state = x;
    return x;
}
