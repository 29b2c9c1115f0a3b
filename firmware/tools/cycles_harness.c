/* Cortex-M4 image for tools/cycles.py: the decoder and the frame writer, with the few libc
 * functions they need (the firmware links its own). Not part of the library. */
#include "omnid_proto/omnid_proto.h"

void *memset(void *s, int c, size_t n);
void *memcpy(void *d, const void *s, size_t n);
void *memmove(void *d, const void *s, size_t n);

void *memset(void *s, int c, size_t n)
{
    uint8_t *p = s;
    while (n--) {
        *p++ = (uint8_t)c;
    }
    return s;
}

void *memcpy(void *d, const void *s, size_t n)
{
    uint8_t *a = d;
    const uint8_t *b = s;
    while (n--) {
        *a++ = *b++;
    }
    return d;
}

void *memmove(void *d, const void *s, size_t n)
{
    uint8_t *a = d;
    const uint8_t *b = s;
    if (a < b) {
        while (n--) {
            *a++ = *b++;
        }
    } else {
        while (n--) {
            a[n] = b[n];
        }
    }
    return d;
}

omnid_decoder harness_decoder;
uint8_t harness_wire[OMNID_MAX_WIRE];
omnid_delta_telemetry harness_telemetry;
const omnid_frame *volatile harness_last;

void harness_init(void);
uint32_t harness_write(void);

void harness_init(void)
{
    omnid_decoder_init(&harness_decoder);
}

/* Encode harness_telemetry into harness_wire; returns the wire length. */
uint32_t harness_write(void)
{
    return (uint32_t)omnid_write_delta_telemetry(harness_wire, sizeof harness_wire, 0x10, 0x1234,
                                                 &harness_telemetry);
}
