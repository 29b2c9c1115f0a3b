/* Helpers shared by the device state machines (not part of the public API). */
#ifndef OMNID_PROTO_INTERNAL_H
#define OMNID_PROTO_INTERNAL_H

#include <stdint.h>
#include <string.h>

/* IEEE-754 binary32: finite unless the exponent bits are all ones (no <math.h>). */
static inline int omnid_finite_f32(float v)
{
    uint32_t bits;
    memcpy(&bits, &v, sizeof bits);
    return (bits & 0x7F800000u) != 0x7F800000u;
}

static inline float omnid_abs_f32(float v)
{
    return v < 0.0f ? -v : v;
}

#endif
