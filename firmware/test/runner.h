/* A tiny self-made test runner: CHECK macros count checks; a test passes when none of its checks
 * failed. No external framework. */
#ifndef OMNID_TEST_RUNNER_H
#define OMNID_TEST_RUNNER_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

extern unsigned long t_checks;
extern unsigned long t_failures; /* failed checks in the current test */

#define CHECK(cond)                                                                               \
    do {                                                                                          \
        ++t_checks;                                                                               \
        if (!(cond)) {                                                                            \
            ++t_failures;                                                                         \
            fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond);              \
        }                                                                                         \
    } while (0)

#define CHECK_EQ(a, b)                                                                            \
    do {                                                                                          \
        const unsigned long long ca_ = (unsigned long long)(a);                                   \
        const unsigned long long cb_ = (unsigned long long)(b);                                   \
        ++t_checks;                                                                               \
        if (ca_ != cb_) {                                                                         \
            ++t_failures;                                                                         \
            fprintf(stderr, "%s:%d: CHECK_EQ failed: %s == %s (0x%llx != 0x%llx)\n", __FILE__,   \
                    __LINE__, #a, #b, ca_, cb_);                                                  \
        }                                                                                         \
    } while (0)

typedef void (*test_fn)(void);
typedef struct {
    const char *name;
    test_fn fn;
} test_case;

#define TEST(name) void name(void)

/* Shared helpers (helpers.c) */
/* Build a body (version, address, type, seq, payload, crc) and wire-encode it: returns the wire
 * length (with the delimiter). crc_xor perturbs the CRC. */
size_t make_wire(uint8_t *out, size_t cap, uint8_t version, uint8_t address, uint8_t type,
                 uint16_t seq, const uint8_t *payload, size_t payload_len, uint16_t crc_xor);
/* Encode an arbitrary body (CRC included by the caller) to wire form. */
size_t wire_from_body(uint8_t *out, size_t cap, const uint8_t *body, size_t len);

/* xorshift32 */
uint32_t rng_next(uint32_t *state);

#endif
