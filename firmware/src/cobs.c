#include "omnid_proto/cobs.h"

size_t omnid_cobs_encode(const uint8_t *src, size_t len, uint8_t *dst, size_t cap)
{
    size_t in;
    size_t out = 1;     /* next free position; always > code_at */
    size_t code_at = 0; /* where the current group's code byte goes */
    uint8_t code = 1;   /* 1 + data bytes in the current group */

    if (cap == 0u) {
        return 0u;
    }
    for (in = 0; in < len; ++in) {
        if (out >= cap) {
            return 0u; /* both branches take one more position */
        }
        if (src[in] == 0u) {
            dst[code_at] = code;
            code_at = out++;
            code = 1;
        } else {
            dst[out++] = src[in];
            ++code;
            if (code == 0xFFu) { /* a full group of 254 bytes: no implied zero */
                if (in + 1u == len) {
                    break; /* the input ends with it: no empty group after it */
                }
                dst[code_at] = code;
                if (out >= cap) {
                    return 0u;
                }
                code_at = out++;
                code = 1;
            }
        }
    }
    dst[code_at] = code;
    return out;
}

omnid_cobs_status omnid_cobs_decode(const uint8_t *src, size_t len, uint8_t *dst, size_t cap,
                                    size_t *out_len)
{
    size_t in = 0;
    size_t out = 0;

    if (len == 0u) {
        return OMNID_COBS_EMPTY;
    }
    while (in < len) {
        uint8_t code = src[in++];
        size_t i;
        if (code == 0u) {
            return OMNID_COBS_ZERO;
        }
        if ((size_t)(code - 1u) > len - in) {
            return OMNID_COBS_TRUNCATED;
        }
        for (i = 1; i < code; ++i) {
            uint8_t b = src[in++];
            if (b == 0u) {
                return OMNID_COBS_ZERO;
            }
            if (out >= cap) {
                return OMNID_COBS_OVERFLOW;
            }
            dst[out++] = b;
        }
        if (code != 0xFFu && in < len) {
            if (out >= cap) {
                return OMNID_COBS_OVERFLOW;
            }
            dst[out++] = 0u;
        }
    }
    *out_len = out;
    return OMNID_COBS_OK;
}
