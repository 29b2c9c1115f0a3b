/* Fuzz the stream decoder (random bytes, bit flips, truncations, insertions) and the device state
 * machines, with a fixed seed and a fixed iteration count, checking invariants rather than only
 * "no crash". Built with AddressSanitizer and UndefinedBehaviorSanitizer by `make test`.
 *
 *   fuzz [iterations-per-campaign [seed]]     defaults: 20000, 0x0C0FFEE5
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "omnid_proto/omnid_proto.h"
#include "runner.h"

unsigned long t_checks;
unsigned long t_failures;

static uint32_t rs;
static uint32_t rnd(void) { return rng_next(&rs); }
static uint32_t below(uint32_t n) { return n ? rnd() % n : 0u; }

static const uint8_t host_types[] = {OMNID_TYPE_IDENTIFY, OMNID_TYPE_DELTA_POLL,
                                     OMNID_TYPE_DELTA_COMMAND, OMNID_TYPE_BASE_POLL,
                                     OMNID_TYPE_BASE_COMMAND};
static const uint8_t all_types[] = {OMNID_TYPE_IDENTIFY,        OMNID_TYPE_IDENTITY,
                                    OMNID_TYPE_DELTA_POLL,      OMNID_TYPE_DELTA_COMMAND,
                                    OMNID_TYPE_DELTA_TELEMETRY, OMNID_TYPE_BASE_POLL,
                                    OMNID_TYPE_BASE_COMMAND,    OMNID_TYPE_BASE_TELEMETRY};

static float special_float(void)
{
    static const uint32_t bits[] = {0x00000000u, 0x80000000u, 0x3F800000u, 0xBF800000u,
                                    0x41100000u, 0x41100001u, 0xC1100001u, 0x7149F2CAu,
                                    0x7F800000u, 0xFF800000u, 0x7FC00000u, 0xFFC00001u,
                                    0x7F800001u, 0x00000001u, 0x7F7FFFFFu, 0xFF7FFFFFu};
    uint32_t b;
    float f;
    if (below(3) == 0u) {
        b = rnd();
    } else {
        b = bits[below(sizeof bits / sizeof bits[0])];
    }
    memcpy(&f, &b, sizeof f);
    return f;
}

static int f32_finite(float v)
{
    uint32_t b;
    memcpy(&b, &v, sizeof b);
    return (b & 0x7F800000u) != 0x7F800000u;
}

/* A random valid frame; returns its wire length. */
static size_t random_frame(uint8_t *out, size_t cap, const uint8_t *types, size_t ntypes)
{
    uint8_t payload[OMNID_MAX_PAYLOAD];
    const uint8_t type = types[below((uint32_t)ntypes)];
    const size_t n = (size_t)omnid_payload_size(type);
    size_t i;
    for (i = 0; i < n; ++i) {
        payload[i] = below(4) == 0u ? 0u : (uint8_t)rnd();
    }
    return omnid_frame_write(out, cap, (uint8_t)rnd(), type, (uint16_t)rnd(), payload, n);
}

static uint32_t total_counts(const omnid_decoder *d)
{
    const omnid_decoder_counts *c = omnid_decoder_counts_get(d);
    return c->frames + c->framing + c->length + c->crc + c->version + c->unknown_type;
}

/* Every frame the decoder returns must be well formed. */
static void check_frame(const omnid_frame *f)
{
    CHECK_EQ(f->version, OMNID_PROTOCOL_VERSION);
    CHECK(omnid_payload_size(f->type) == (int)f->payload_len);
}

static unsigned long n_bytes, n_frames_out, n_false_accepts;

/* Campaign 1: random bytes. At most one count (frame or drop) per delimiter-separated run. */
static void campaign_random(unsigned long iters)
{
    static uint8_t buf[1024];
    unsigned long it;
    omnid_decoder d;
    omnid_decoder_init(&d);
    for (it = 0; it < iters; ++it) {
        const size_t n = below(sizeof buf) + 1u;
        const uint32_t zero_odds = below(80) + 1u;
        size_t i;
        uint32_t zeros = 0, before = total_counts(&d);
        for (i = 0; i < n; ++i) {
            buf[i] = below(zero_odds) == 0u ? 0u : (uint8_t)rnd();
            if (buf[i] == 0u) {
                ++zeros;
            }
        }
        for (i = 0; i < n; ++i) {
            const omnid_frame *f = omnid_decoder_push(&d, buf[i]);
            if (f) {
                check_frame(f);
                ++n_frames_out;
            }
        }
        n_bytes += n;
        CHECK(total_counts(&d) - before <= zeros + 1u);
        if (below(16) == 0u) {
            omnid_decoder_reset(&d);
        }
    }
}

/* Campaigns 2 and 3: streams of valid frames, mutated. A frame whose own bytes, own delimiter and
 * the delimiter before it are untouched must come out exactly; anything else that comes out must be
 * well formed (and is, with probability ~2^-16 per damaged piece, a false accept: counted). */
#define MAXF 12
static void campaign_mutate(unsigned long iters, int truncations)
{
    static uint8_t stream[MAXF * OMNID_MAX_WIRE + 64];
    static uint8_t mutated[MAXF * OMNID_MAX_WIRE * 2 + 64];
    static uint8_t dirty[MAXF * OMNID_MAX_WIRE + 64];
    size_t start[MAXF], len[MAXF];
    unsigned long it;
    omnid_decoder d;
    omnid_decoder_init(&d);
    for (it = 0; it < iters; ++it) {
        const unsigned nf = 1u + below(MAXF);
        size_t pos = 0, mpos = 0, i;
        unsigned k, nmut;
        int expect[MAXF];
        unsigned got = 0;
        uint8_t out_seen[MAXF];
        memset(out_seen, 0, sizeof out_seen);
        for (k = 0; k < nf; ++k) {
            start[k] = pos;
            len[k] = random_frame(stream + pos, sizeof stream - pos, all_types,
                                  sizeof all_types);
            pos += len[k];
        }
        memset(dirty, 0, pos);
        /* mutations recorded per position: flips/replacements (both campaigns), deletions and
         * insertions (truncations campaign) */
        nmut = 1u + below(4);
        memcpy(mutated, stream, pos);
        if (!truncations) {
            for (k = 0; k < nmut; ++k) {
                const size_t at = below((uint32_t)pos);
                switch (below(3)) {
                case 0: mutated[at] ^= (uint8_t)(1u << below(8)); break;
                case 1: mutated[at] = (uint8_t)rnd(); break;
                default: mutated[at] = 0u; break; /* a byte corrupted into a delimiter */
                }
                if (mutated[at] != stream[at]) {
                    dirty[at] = 1;
                }
            }
            mpos = pos;
        } else {
            /* cut: drop a span, or insert random bytes, at a few places */
            size_t cut_at[8], cut_len[8], ins_at[8], ins_len[8];
            unsigned nc = 0, ni = 0;
            for (k = 0; k < nmut; ++k) {
                if (below(2)) {
                    cut_at[nc] = below((uint32_t)pos);
                    cut_len[nc] = 1u + below(70);
                    ++nc;
                } else {
                    ins_at[ni] = below((uint32_t)pos + 1u);
                    ins_len[ni] = 1u + below(70);
                    ++ni;
                }
            }
            for (i = 0; i <= pos; ++i) {
                for (k = 0; k < ni; ++k) {
                    if (ins_at[k] == i) {
                        size_t j;
                        for (j = 0; j < ins_len[k]; ++j) {
                            mutated[mpos++] = below(8) == 0u ? 0u : (uint8_t)rnd();
                        }
                        /* bytes inserted before position i damage the run containing i */
                        if (i < pos) {
                            dirty[i] = 1;
                        } else if (pos) {
                            dirty[pos - 1u] = 1;
                        }
                    }
                }
                if (i == pos) {
                    break;
                }
                {
                    int cut = 0;
                    for (k = 0; k < nc; ++k) {
                        if (i >= cut_at[k] && i < cut_at[k] + cut_len[k]) {
                            cut = 1;
                        }
                    }
                    if (cut) {
                        dirty[i] = 1;
                    } else {
                        mutated[mpos++] = stream[i];
                    }
                }
            }
        }
        /* which frames must survive */
        for (k = 0; k < nf; ++k) {
            int ok = 1;
            for (i = start[k]; i < start[k] + len[k]; ++i) {
                if (dirty[i]) {
                    ok = 0;
                }
            }
            if (k > 0u && dirty[start[k] - 1u]) {
                ok = 0; /* the previous delimiter */
            }
            expect[k] = ok;
        }
        /* the first frame is preceded by whatever the last iteration left: send a delimiter */
        (void)omnid_decoder_push(&d, 0u);
        for (i = 0; i < mpos; ++i) {
            const omnid_frame *f = omnid_decoder_push(&d, mutated[i]);
            if (f) {
                int matched = 0;
                check_frame(f);
                ++got;
                ++n_frames_out;
                for (k = 0; k < nf && !matched; ++k) {
                    /* compare with the original: re-encode and compare bytes */
                    uint8_t w[OMNID_MAX_WIRE];
                    const size_t n = omnid_frame_write(w, sizeof w, f->address, f->type,
                                                       f->sequence, f->payload, f->payload_len);
                    if (!out_seen[k] && n == len[k] && memcmp(w, stream + start[k], n) == 0) {
                        out_seen[k] = 1;
                        matched = 1;
                    }
                }
                if (!matched) {
                    ++n_false_accepts;
                }
            }
        }
        n_bytes += mpos + 1u;
        for (k = 0; k < nf; ++k) {
            if (expect[k]) {
                CHECK(out_seen[k]);
            }
        }
    }
}

/* Campaign 4: the device state machines under random valid frames, ticks and faults. */
static void campaign_devices(unsigned long iters)
{
    omnid_delta delta;
    omnid_base base;
    omnid_delta_config dc;
    omnid_base_config bc;
    omnid_delta_sensors ds;
    omnid_base_sensors bs;
    omnid_decoder rx, check_rx;
    uint32_t now = rnd();
    unsigned long it;
    omnid_delta_default_config(&dc);
    omnid_base_default_config(&bc);
    omnid_delta_init(&delta, &dc, now);
    omnid_base_init(&base, &bc, now);
    omnid_decoder_init(&rx);
    omnid_decoder_init(&check_rx);
    memset(&ds, 0x5A, sizeof ds);
    memset(&bs, 0xA5, sizeof bs);
    for (it = 0; it < iters; ++it) {
        uint8_t w[OMNID_MAX_WIRE], reply[OMNID_MAX_WIRE];
        size_t n = 0, i;
        const unsigned what = below(10);
        if (what < 3u) {
            omnid_delta_command c;
            c.mode = (uint8_t)(below(8) == 0u ? rnd() : below(4));
            c.flags = (uint8_t)(below(4) == 0u ? rnd() : below(2));
            for (i = 0; i < 3u; ++i) {
                c.torque[i] = below(2) ? special_float() : (float)((int32_t)below(4000) - 2000) / 100.0f;
            }
            n = omnid_write_delta_command(w, sizeof w, below(8) ? OMNID_ADDRESS_DELTA : (uint8_t)rnd(),
                                          (uint16_t)rnd(), &c);
        } else if (what < 6u) {
            omnid_base_command c;
            c.kind = (uint8_t)(below(8) == 0u ? rnd() : below(3));
            c.flags = (uint8_t)(below(4) == 0u ? rnd() : below(2));
            for (i = 0; i < 4u; ++i) {
                c.value[i] = below(2) ? special_float() : (float)((int32_t)below(8000) - 4000) / 100.0f;
            }
            n = omnid_write_base_command(w, sizeof w, below(8) ? OMNID_ADDRESS_BASE : (uint8_t)rnd(),
                                         (uint16_t)rnd(), &c);
        } else if (what < 8u) {
            static const uint8_t addrs[] = {OMNID_ADDRESS_DELTA, OMNID_ADDRESS_BASE,
                                            OMNID_ADDRESS_BROADCAST, 0x00};
            const uint8_t type = host_types[below(sizeof host_types)];
            uint8_t payload[OMNID_MAX_PAYLOAD];
            const size_t pl = (size_t)omnid_payload_size(type);
            for (i = 0; i < pl; ++i) {
                payload[i] = (uint8_t)rnd();
            }
            n = omnid_frame_write(w, sizeof w, addrs[below(4)], type, (uint16_t)rnd(), payload, pl);
        } else {
            n = random_frame(w, sizeof w, all_types, sizeof all_types);
        }
        for (i = 0; i < n; ++i) {
            const omnid_frame *f = omnid_decoder_push(&rx, w[i]);
            if (f) {
                size_t r1, r2, j;
                r1 = omnid_delta_handle(&delta, f, below(16) ? &ds : NULL, now, reply,
                                        below(16) ? sizeof reply : below(sizeof reply));
                for (j = 0; j < r1; ++j) {
                    const omnid_frame *g = omnid_decoder_push(&check_rx, reply[j]);
                    CHECK(g == NULL || j == r1 - 1u);
                    if (j == r1 - 1u) {
                        CHECK(g != NULL);
                    }
                }
                r2 = omnid_base_handle(&base, f, below(16) ? &bs : NULL, now, reply,
                                       below(16) ? sizeof reply : below(sizeof reply));
                for (j = 0; j < r2; ++j) {
                    const omnid_frame *g = omnid_decoder_push(&check_rx, reply[j]);
                    if (j == r2 - 1u) {
                        CHECK(g != NULL);
                    }
                }
                CHECK(r1 == 0u || r2 == 0u || f->address == OMNID_ADDRESS_BROADCAST);
            }
        }
        /* loop ticks */
        {
            const uint32_t nt = below(4) == 0u ? below(60) : below(3);
            uint32_t t;
            for (t = 0; t < nt; ++t) {
                ++now;
                omnid_delta_tick(&delta, now, below(200) == 0u);
                omnid_base_tick(&base, now, below(300) == 0u, below(300) == 0u);
            }
        }
        /* invariants */
        {
            omnid_delta_outputs o;
            omnid_base_outputs bo;
            const uint16_t s = omnid_delta_status(&delta);
            const uint16_t bst = omnid_base_status(&base);
            unsigned modes = 0;
            omnid_delta_outputs_get(&delta, &o);
            for (i = 0; i < 3u; ++i) {
                CHECK(f32_finite(o.torque[i]));
                CHECK(o.torque[i] <= dc.torque_limit && o.torque[i] >= -dc.torque_limit);
                if (o.mode != OMNID_DELTA_MODE_TORQUE) {
                    CHECK(o.torque[i] == 0.0f);
                }
            }
            CHECK(o.mode <= OMNID_DELTA_MODE_RELAX);
            CHECK(o.brakes_engaged == (o.mode == OMNID_DELTA_MODE_BRAKE));
            modes += (s & OMNID_DELTA_BRAKES_ENGAGED) != 0u;
            modes += (s & OMNID_DELTA_TORQUE_ACTIVE) != 0u;
            modes += (s & OMNID_DELTA_HOLDING) != 0u;
            modes += (s & OMNID_DELTA_RELAXED) != 0u;
            CHECK_EQ(modes, 1u);
            if (s & (OMNID_DELTA_WATCHDOG | OMNID_DELTA_ENCODER_FAULT)) {
                CHECK(s & OMNID_DELTA_BRAKES_ENGAGED);
            }
            omnid_base_outputs_get(&base, &bo);
            for (i = 0; i < 4u; ++i) {
                CHECK(f32_finite(bo.wheel_speed[i]));
                CHECK(bo.wheel_speed[i] <= bc.speed_limit && bo.wheel_speed[i] >= -bc.speed_limit);
                if (bo.stopped) {
                    CHECK(bo.wheel_speed[i] == 0.0f);
                }
            }
            if (bst & (OMNID_BASE_WATCHDOG | OMNID_BASE_MOTOR_FAULT | OMNID_BASE_ENCODER_FAULT)) {
                CHECK(bst & OMNID_BASE_STOPPED);
            }
        }
    }
    n_frames_out += omnid_decoder_counts_get(&rx)->frames;
}

int main(int argc, char **argv)
{
    const unsigned long iters = argc > 1 ? strtoul(argv[1], NULL, 0) : 20000ul;
    const uint32_t seed = argc > 2 ? (uint32_t)strtoul(argv[2], NULL, 0) : 0x0C0FFEE5u;
    rs = seed ? seed : 1u;
    printf("fuzz: seed 0x%08lX, %lu iterations per campaign, 4 campaigns\n", (unsigned long)seed,
           iters);
    {
        static const char *const names[] = {"random bytes", "bit flips / byte replacements / "
                                            "injected delimiters", "truncations / insertions",
                                            "device state machines"};
        unsigned c, passed = 0, failed = 0;
        for (c = 0; c < 4u; ++c) {
            const unsigned long before = t_failures;
            switch (c) {
            case 0: campaign_random(iters); break;
            case 1: campaign_mutate(iters, 0); break;
            case 2: campaign_mutate(iters, 1); break;
            default: campaign_devices(iters * 5ul); break;
            }
            if (t_failures == before) {
                ++passed;
            } else {
                ++failed;
            }
            printf("fuzz: %-50s %s (%lu cases)\n", names[c], t_failures == before ? "ok" : "FAIL",
                   c == 3u ? iters * 5ul : iters);
        }
        printf("fuzz: %lu bytes decoded, %lu frames delivered, %lu false accepts (CRC collisions "
               "of damaged pieces), %lu checks, %lu failed\n",
               n_bytes, n_frames_out, n_false_accepts, t_checks, t_failures);
        printf("fuzz: %u passed, %u failed\n", passed, failed);
    }
    return t_failures == 0u ? 0 : 1;
}
