#include "omnid_proto/decoder.h"

#include <string.h>

#include "omnid_proto/crc16.h"

static void start_frame(omnid_decoder *dec)
{
    dec->encoded = 0;
    dec->decoded = 0;
    dec->remaining = 0;
    dec->code = 0;
    dec->crc = OMNID_CRC16_INIT;
}

void omnid_decoder_init(omnid_decoder *dec)
{
    memset(dec, 0, sizeof *dec);
    start_frame(dec);
}

void omnid_decoder_reset(omnid_decoder *dec)
{
    start_frame(dec);
}

const omnid_decoder_counts *omnid_decoder_counts_get(const omnid_decoder *dec)
{
    return &dec->counts;
}

static const omnid_frame *finish_frame(omnid_decoder *dec)
{
    const omnid_frame *result = NULL;
    const uint8_t n = dec->decoded;

    if (dec->encoded > OMNID_MAX_ENCODED || dec->encoded == 0u) {
        /* over length (already counted), or an empty frame (not counted) */
    } else if (dec->remaining != 0u) {
        ++dec->counts.framing;
    } else if (n < OMNID_MIN_BODY) {
        ++dec->counts.length;
    } else if (dec->crc != (uint16_t)(dec->body[n - 2u] | (uint16_t)(dec->body[n - 1u] << 8))) {
        ++dec->counts.crc;
    } else if (dec->body[0] != OMNID_PROTOCOL_VERSION) {
        ++dec->counts.version;
    } else {
        const int expected = omnid_payload_size(dec->body[2]);
        const uint8_t payload_len = (uint8_t)(n - OMNID_MIN_BODY);
        if (expected < 0) {
            ++dec->counts.unknown_type;
        } else if ((int)payload_len != expected) {
            ++dec->counts.length;
        } else {
            omnid_frame *f = &dec->frame;
            f->version = dec->body[0];
            f->address = dec->body[1];
            f->type = dec->body[2];
            f->sequence = (uint16_t)(dec->body[3] | (uint16_t)(dec->body[4] << 8));
            f->payload_len = payload_len;
            f->payload = &dec->body[OMNID_HEADER_SIZE];
            ++dec->counts.frames;
            result = f;
        }
    }
    start_frame(dec);
    return result;
}

const omnid_frame *omnid_decoder_push(omnid_decoder *dec, uint8_t byte)
{
    const uint8_t n = dec->encoded;
    uint8_t i;

    if (byte == 0u) {
        return finish_frame(dec);
    }
    if (n >= OMNID_MAX_ENCODED) {
        /* over length: count once, then discard up to the delimiter (encoded stays at 66) */
        if (n == OMNID_MAX_ENCODED) {
            dec->encoded = (uint8_t)(n + 1u);
            ++dec->counts.length;
        }
        return NULL;
    }
    dec->encoded = (uint8_t)(n + 1u);
    if (dec->remaining != 0u) {
        --dec->remaining; /* a data byte of the current group */
    } else {
        /* a code byte: the group before it (if any, and unless a full 254-byte one) ended in a
         * zero, which is the body byte it stands for */
        const uint8_t previous = dec->code;
        dec->code = byte;
        dec->remaining = (uint8_t)(byte - 1u);
        if (n == 0u || previous == 0xFFu) {
            return NULL;
        }
        byte = 0u;
    }
    /* Append one body byte. decoded <= n - 1 <= 63 here (the first encoded byte decodes to
     * nothing), so the index is in range; the check costs one compare. The CRC lags two bytes
     * behind, so that at the delimiter it covers everything but the received CRC. */
    i = dec->decoded;
    if (i < OMNID_MAX_BODY) {
        dec->body[i] = byte;
        if (i >= 2u) {
            dec->crc = omnid_crc16_byte(dec->crc, dec->body[i - 2u]);
        }
        dec->decoded = (uint8_t)(i + 1u);
    }
    return NULL;
}

void omnid_seq_init(omnid_seq_tracker *t)
{
    t->last = 0;
    t->started = 0;
    t->sequence_gap = 0;
}

uint16_t omnid_seq_observe(omnid_seq_tracker *t, uint16_t sequence)
{
    uint16_t lost = 0;
    if (t->started) {
        const uint16_t d = (uint16_t)(sequence - t->last);
        if (d >= 2u && d < 0x8000u) {
            lost = (uint16_t)(d - 1u);
            t->sequence_gap += lost;
        }
    }
    t->started = 1;
    t->last = sequence;
    return lost;
}
