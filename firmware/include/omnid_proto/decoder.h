/* The stream decoder: fed one received byte at a time (from the UART interrupt), it returns each
 * complete, valid frame and drops everything else, counting each drop under the one name the
 * protocol gives it (docs/protocol.md, "Frames"). It never fails on any input, needs no heap and
 * does O(1) work per byte (COBS decoding and the CRC advance as the bytes arrive; the checks at
 * the delimiter look at a fixed number of bytes).
 *
 *     static omnid_decoder dec;             // omnid_decoder_init(&dec) once
 *     void uart_rx_isr(void) {
 *         const omnid_frame *f = omnid_decoder_push(&dec, UART_DR);
 *         if (f) handle(f);                 // f is valid until the next push or reset
 *     }
 *
 * Checks, in this order, at each 0x00 delimiter (a frame counts once, under the first that fails):
 *   length        more than OMNID_MAX_ENCODED (65) bytes without a delimiter: counted once when the
 *                 66th arrives, everything up to the next delimiter discarded;
 *   framing       not valid COBS (the last group's code points past the delimiter);
 *   length        a body shorter than 7 bytes (header and CRC);
 *   crc           CRC mismatch;
 *   version       version != OMNID_PROTOCOL_VERSION;
 *   unknown_type  a type not in the catalogue;
 *   length        a payload size other than the type's.
 * An empty frame (0x00 right after 0x00, or as the first byte) is no frame: not counted.
 *
 * The decoder does not look at the address: a device keeps the frames addressed to it
 * (delta_device.h, base_device.h), the host those from its device.
 */
#ifndef OMNID_PROTO_DECODER_H
#define OMNID_PROTO_DECODER_H

#include <stddef.h>
#include <stdint.h>

#include "omnid_proto/messages.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A decoded frame. payload points into the decoder and stays valid until the next push/reset. */
typedef struct {
    uint8_t version;
    uint8_t address;
    uint8_t type;
    uint16_t sequence;
    uint8_t payload_len;
    const uint8_t *payload;
} omnid_frame;

/* Drops by kind, as the protocol names them, and the frames delivered. Free-running, wrapping. */
typedef struct {
    uint32_t frames;
    uint32_t framing;
    uint32_t length;
    uint32_t crc;
    uint32_t version;
    uint32_t unknown_type;
} omnid_decoder_counts;

/* Opaque in use: read it only through the functions below. */
typedef struct {
    uint8_t body[OMNID_MAX_BODY];
    uint8_t encoded;   /* bytes since the last delimiter; OMNID_MAX_ENCODED + 1: discarding */
    uint8_t decoded;   /* body bytes so far */
    uint8_t remaining; /* data bytes left in the current COBS group */
    uint8_t code;      /* the current group's code byte */
    uint16_t crc;      /* CRC of body[0 .. decoded - 2), i.e. lagging two bytes */
    omnid_decoder_counts counts;
    omnid_frame frame;
} omnid_decoder;

void omnid_decoder_init(omnid_decoder *dec);
/* Forget a partial frame (e.g. after a UART framing/overrun error); keeps the counts. The next
 * byte starts a new frame. */
void omnid_decoder_reset(omnid_decoder *dec);
/* Feed one byte. Returns the frame it completes, or NULL. */
const omnid_frame *omnid_decoder_push(omnid_decoder *dec, uint8_t byte);
const omnid_decoder_counts *omnid_decoder_counts_get(const omnid_decoder *dec);

/* Sequence tracking (docs/protocol.md, "sequence"): one tracker per peer, fed the sequence of
 * every valid frame accepted from it. With d = (sequence - previous) mod 2^16:
 *   d == 1 in order; d == 0 a repeat; 2 <= d < 0x8000 a forward jump, d - 1 frames lost;
 *   d >= 0x8000 a step back (a restarted peer), no loss. The first frame has no predecessor. */
typedef struct {
    uint16_t last;
    uint8_t started;
    uint32_t sequence_gap; /* lost frames counted, wrapping */
} omnid_seq_tracker;

void omnid_seq_init(omnid_seq_tracker *t);
/* Returns the frames lost before this one (0 unless a forward jump). */
uint16_t omnid_seq_observe(omnid_seq_tracker *t, uint16_t sequence);

#ifdef __cplusplus
}
#endif

#endif
