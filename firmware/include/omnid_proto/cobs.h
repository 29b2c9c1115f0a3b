/* Consistent-overhead byte stuffing (COBS, Cheshire & Baker 1999), as the omnid protocol frames
 * its bodies (docs/protocol.md, "Frames"): the encoding has no 0x00 byte, and 0x00 ends a frame.
 *
 * These are the buffer-to-buffer forms, for any length (code 0xFF groups included). The stream
 * decoder (decoder.h) does the same decoding one byte at a time and does not call them.
 */
#ifndef OMNID_PROTO_COBS_H
#define OMNID_PROTO_COBS_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The longest encoding of len bytes: len + 1 + len / 254 (no delimiter). */
#define OMNID_COBS_MAX_ENCODED(len) ((len) + 1u + (len) / 254u)

/* Encode src[0..len) into dst (no trailing delimiter). Returns the encoded length, or 0 when
 * cap is too small (an encoding is never empty: it has at least its code byte). src and dst must
 * not overlap. */
size_t omnid_cobs_encode(const uint8_t *src, size_t len, uint8_t *dst, size_t cap);

typedef enum {
    OMNID_COBS_OK = 0,
    OMNID_COBS_EMPTY = 1,      /* len == 0: no code byte */
    OMNID_COBS_ZERO = 2,       /* a 0x00 byte inside the encoding */
    OMNID_COBS_TRUNCATED = 3,  /* the last group's code points past the end */
    OMNID_COBS_OVERFLOW = 4    /* the decoded bytes do not fit in cap */
} omnid_cobs_status;

/* Decode src[0..len) (one frame without its delimiter) into dst; *out_len is set on success.
 * src and dst must not overlap. */
omnid_cobs_status omnid_cobs_decode(const uint8_t *src, size_t len, uint8_t *dst, size_t cap,
                                    size_t *out_len);

#ifdef __cplusplus
}
#endif

#endif
