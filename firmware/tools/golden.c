/* Golden frames, both ways, between this library and the host's Python (omnid.link), with no
 * shared code: each side encodes and decodes with its own implementation, and the files between
 * them carry the frames as hex and the fields each frame must decode to.
 *
 *   golden check FILE   decode every line of FILE (written by the Python side) with
 *                       omnid_decoder_push and omnid_unpack_*, check each line's expectation and,
 *                       at the end, every counter against the file's totals; exit 1 on any
 *                       disagreement (each one printed)
 *   golden write FILE   write frames of every message type with known fields (edge values,
 *                       sequence wrap and gaps) and corrupt frames of every drop kind, built with
 *                       this library, each line's expectation checked against this library's own
 *                       decoder first, and the totals it counted
 *
 * The format (one line per chunk of wire bytes; '#' starts a comment line):
 *   <hex bytes> expect=frame addr=A type=T seq=S [field=v[,v...] ...]
 *   <hex bytes> expect=drop:<kind>     kind: framing length crc version unknown_type
 *   <hex bytes> expect=none            (empty frames: no frame, nothing counted)
 *   totals frames=N framing=N length=N crc=N version=N unknown_type=N sequence_gap=N
 * Integers in C syntax (0x.. or decimal, negative allowed); float fields as the hex bits of
 * their IEEE-754 binary32 value. The field names are omnid.link.messages' attribute names.
 * sequence_gap is counted per address over the delivered frames (docs/protocol.md, "sequence").
 * Each chunk ends with its 0x00 delimiter, so lines are independent.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "omnid_proto/omnid_proto.h"

#define MAX_CHUNK 512
#define MAX_VALS 4

static unsigned long n_fail;

static void fail(int line, const char *fmt, const char *a, unsigned long long x,
                 unsigned long long y)
{
    ++n_fail;
    fprintf(stderr, "golden: line %d: ", line);
    fprintf(stderr, fmt, a, x, y);
    fputc('\n', stderr);
}

static uint32_t f2u(float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}

static float u2f(uint32_t u)
{
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

/* ---- the decoder under test, with sequence tracking per address ------------------------------ */
typedef struct {
    omnid_decoder dec;
    omnid_seq_tracker seq[256];
} rx;

static void rx_init(rx *r)
{
    unsigned i;
    omnid_decoder_init(&r->dec);
    for (i = 0; i < 256u; ++i) {
        omnid_seq_init(&r->seq[i]);
    }
}

static unsigned long rx_gaps(const rx *r)
{
    unsigned long g = 0;
    unsigned i;
    for (i = 0; i < 256u; ++i) {
        g += r->seq[i].sequence_gap;
    }
    return g;
}

/* Push a chunk; copy out the last frame delivered (if any). Returns frames delivered. */
static unsigned rx_push(rx *r, const uint8_t *b, size_t n, omnid_frame *last, uint8_t *payload)
{
    unsigned got = 0;
    size_t i;
    for (i = 0; i < n; ++i) {
        const omnid_frame *f = omnid_decoder_push(&r->dec, b[i]);
        if (f) {
            ++got;
            *last = *f;
            memcpy(payload, f->payload, f->payload_len);
            last->payload = payload;
            (void)omnid_seq_observe(&r->seq[f->address], f->sequence);
        }
    }
    return got;
}

/* ---- fields ------------------------------------------------------------------------------------ */
typedef struct {
    char name[32];
    int n;
    long long v[MAX_VALS];
} field;

typedef struct {
    int n;
    field f[16];
} fields;

/* The fields of a decoded frame, as omnid.link.messages names them. */
static void fields_of(const omnid_frame *fr, fields *out)
{
    int k = 0, i;
#define F1(nm, val) do { strcpy(out->f[k].name, nm); out->f[k].n = 1; out->f[k].v[0] = (long long)(val); ++k; } while (0)
#define FN(nm, arr, cnt, conv) do { strcpy(out->f[k].name, nm); out->f[k].n = (cnt); \
        for (i = 0; i < (cnt); ++i) { out->f[k].v[i] = (long long)conv((arr)[i]); } \
        ++k; } while (0)
#define ID(x) (x)
    switch (fr->type) {
    case OMNID_TYPE_IDENTITY: {
        omnid_identity m;
        omnid_unpack_identity(fr->payload, &m);
        F1("device_kind", m.device_kind);
        F1("protocol_version", m.protocol_version);
        F1("firmware_version", m.firmware_version);
        F1("serial_number", m.serial_number);
        break;
    }
    case OMNID_TYPE_DELTA_COMMAND: {
        omnid_delta_command m;
        omnid_unpack_delta_command(fr->payload, &m);
        F1("mode", m.mode);
        FN("torques", m.torque, 3, f2u);
        F1("flags", m.flags);
        break;
    }
    case OMNID_TYPE_DELTA_TELEMETRY: {
        omnid_delta_telemetry m;
        omnid_unpack_delta_telemetry(fr->payload, &m);
        FN("proximal_ticks", m.proximal_ticks, 3, ID);
        FN("actuator_ticks", m.actuator_ticks, 3, ID);
        FN("gimbal_ticks", m.gimbal_ticks, 3, ID);
        FN("joint_torques", m.joint_torque, 3, f2u);
        F1("status", m.status);
        F1("applied_sequence", m.applied_sequence);
        F1("firmware_time_us", m.firmware_time_us);
        F1("poll_sequence", m.poll_sequence);
        break;
    }
    case OMNID_TYPE_BASE_COMMAND: {
        omnid_base_command m;
        omnid_unpack_base_command(fr->payload, &m);
        F1("kind", m.kind);
        FN("values", m.value, 4, f2u);
        F1("flags", m.flags);
        break;
    }
    case OMNID_TYPE_BASE_TELEMETRY: {
        omnid_base_telemetry m;
        omnid_unpack_base_telemetry(fr->payload, &m);
        FN("wheel_ticks", m.wheel_ticks, 4, ID);
        FN("wheel_speeds", m.wheel_speed, 4, f2u);
        F1("status", m.status);
        F1("applied_sequence", m.applied_sequence);
        F1("firmware_time_us", m.firmware_time_us);
        F1("poll_sequence", m.poll_sequence);
        break;
    }
    default: /* IDENTIFY and the polls: no payload */
        break;
    }
#undef F1
#undef FN
#undef ID
    out->n = k;
}

static const field *find_field(const fields *fs, const char *name)
{
    int i;
    for (i = 0; i < fs->n; ++i) {
        if (strcmp(fs->f[i].name, name) == 0) {
            return &fs->f[i];
        }
    }
    return NULL;
}

/* ---- check ------------------------------------------------------------------------------------- */
static int hexval(int c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

static int parse_hex(const char *s, uint8_t *out, size_t cap, size_t *n)
{
    size_t len = strlen(s), i;
    if (len % 2u != 0u || len / 2u > cap) return -1;
    for (i = 0; i < len / 2u; ++i) {
        const int hi = hexval(s[2 * i]), lo = hexval(s[2 * i + 1]);
        if (hi < 0 || lo < 0) return -1;
        out[i] = (uint8_t)(hi * 16 + lo);
    }
    *n = len / 2u;
    return 0;
}

static int parse_values(const char *s, field *f)
{
    char *end;
    f->n = 0;
    for (;;) {
        if (f->n == MAX_VALS) return -1;
        errno = 0;
        f->v[f->n] = strtoll(s, &end, 0);
        if (end == s || errno != 0) {
            /* values above LLONG_MAX do not occur (u32 at most) */
            return -1;
        }
        ++f->n;
        if (*end == '\0') return 0;
        if (*end != ',') return -1;
        s = end + 1;
    }
}

static const char *counter_names[] = {"frames", "framing", "length", "crc", "version",
                                      "unknown_type", "sequence_gap"};

static unsigned long counter(const rx *r, int i)
{
    const omnid_decoder_counts *c = omnid_decoder_counts_get(&r->dec);
    switch (i) {
    case 0: return c->frames;
    case 1: return c->framing;
    case 2: return c->length;
    case 3: return c->crc;
    case 4: return c->version;
    case 5: return c->unknown_type;
    default: return rx_gaps(r);
    }
}

static int check_file(const char *path)
{
    static char line[4096];
    static rx r;
    FILE *fp = fopen(path, "r");
    int lineno = 0, have_totals = 0;
    unsigned long n_frames = 0, n_drops = 0, n_fields = 0, n_lines = 0;
    if (!fp) {
        perror(path);
        return 2;
    }
    rx_init(&r);
    while (fgets(line, sizeof line, fp)) {
        char *tok, *save = NULL;
        uint8_t bytes[MAX_CHUNK], payload[OMNID_MAX_BODY];
        size_t n = 0;
        unsigned long before[7];
        omnid_frame fr;
        unsigned got;
        int i;
        fields want, have;
        const char *expect = NULL;
        ++lineno;
        line[strcspn(line, "\r\n")] = '\0';
        if (line[0] == '#' || line[0] == '\0') continue;
        tok = strtok_r(line, " ", &save);
        if (strcmp(tok, "totals") == 0) {
            have_totals = 1;
            while ((tok = strtok_r(NULL, " ", &save)) != NULL) {
                char *eq = strchr(tok, '=');
                int found = 0;
                if (!eq) { fail(lineno, "bad totals token %s%llu%llu", tok, 0, 0); continue; }
                *eq = '\0';
                for (i = 0; i < 7; ++i) {
                    if (strcmp(tok, counter_names[i]) == 0) {
                        const unsigned long want_n = strtoul(eq + 1, NULL, 0);
                        found = 1;
                        if (counter(&r, i) != want_n) {
                            fail(lineno, "total %s: this decoder counted %llu, the file says %llu",
                                 tok, counter(&r, i), want_n);
                        }
                    }
                }
                if (!found) fail(lineno, "unknown total %s%llu%llu", tok, 0, 0);
            }
            continue;
        }
        ++n_lines;
        if (parse_hex(tok, bytes, sizeof bytes, &n) != 0) {
            fail(lineno, "bad hex %s%llu%llu", tok, 0, 0);
            continue;
        }
        want.n = 0;
        while ((tok = strtok_r(NULL, " ", &save)) != NULL) {
            char *eq = strchr(tok, '=');
            if (!eq) { fail(lineno, "bad token %s%llu%llu", tok, 0, 0); continue; }
            *eq = '\0';
            if (strcmp(tok, "expect") == 0) {
                expect = eq + 1;
                continue;
            }
            if (want.n == 16) { fail(lineno, "too many fields%s%llu%llu", "", 0, 0); break; }
            strncpy(want.f[want.n].name, tok, sizeof want.f[0].name - 1u);
            want.f[want.n].name[sizeof want.f[0].name - 1u] = '\0';
            if (parse_values(eq + 1, &want.f[want.n]) != 0) {
                fail(lineno, "bad value for %s%llu%llu", tok, 0, 0);
                continue;
            }
            ++want.n;
        }
        if (!expect) { fail(lineno, "no expect=%s%llu%llu", "", 0, 0); continue; }
        for (i = 0; i < 7; ++i) before[i] = counter(&r, i);
        got = rx_push(&r, bytes, n, &fr, payload);
        if (strcmp(expect, "frame") == 0) {
            ++n_frames;
            if (got != 1u) {
                fail(lineno, "expected one frame%s, this decoder delivered %llu (%llu)", "", got, 0);
                continue;
            }
            fields_of(&fr, &have);
            for (i = 0; i < want.n; ++i) {
                const field *w = &want.f[i];
                long long hv[MAX_VALS];
                int hn, j;
                if (strcmp(w->name, "addr") == 0) { hv[0] = fr.address; hn = 1; }
                else if (strcmp(w->name, "type") == 0) { hv[0] = fr.type; hn = 1; }
                else if (strcmp(w->name, "seq") == 0) { hv[0] = fr.sequence; hn = 1; }
                else {
                    const field *h = find_field(&have, w->name);
                    if (!h) {
                        fail(lineno, "field %s: not in a frame of this type (0x%llx)%llu", w->name,
                             fr.type, 0);
                        continue;
                    }
                    hn = h->n;
                    memcpy(hv, h->v, sizeof hv);
                }
                ++n_fields;
                if (hn != w->n) {
                    fail(lineno, "field %s: %llu values decoded, %llu expected", w->name,
                         (unsigned long long)hn, (unsigned long long)w->n);
                    continue;
                }
                for (j = 0; j < hn; ++j) {
                    if (hv[j] != w->v[j]) {
                        fail(lineno, "field %s: decoded 0x%llx, expected 0x%llx", w->name,
                             (unsigned long long)hv[j], (unsigned long long)w->v[j]);
                    }
                }
            }
            /* every field the frame has must be in the file: nothing unchecked */
            for (i = 0; i < have.n; ++i) {
                int j, found = 0;
                for (j = 0; j < want.n; ++j) found |= strcmp(want.f[j].name, have.f[i].name) == 0;
                if (!found) fail(lineno, "field %s decoded but not in the file%llu%llu",
                                 have.f[i].name, 0, 0);
            }
        } else if (strncmp(expect, "drop:", 5) == 0 || strcmp(expect, "none") == 0) {
            const char *kind = expect[0] == 'd' ? expect + 5 : "";
            int k;
            ++n_drops;
            if (got != 0u) fail(lineno, "expected %s, this decoder delivered a frame%llu%llu",
                                expect, 0, 0);
            for (k = 1; k < 6; ++k) {
                const unsigned long d = counter(&r, k) - before[k];
                const unsigned long want_d = strcmp(kind, counter_names[k]) == 0 ? 1u : 0u;
                if (d != want_d) {
                    fail(lineno, "counter %s rose by %llu, expected %llu", counter_names[k], d,
                         want_d);
                }
            }
        } else {
            fail(lineno, "unknown expectation %s%llu%llu", expect, 0, 0);
        }
    }
    fclose(fp);
    if (!have_totals) fail(lineno, "no totals line%s%llu%llu", "", 0, 0);
    printf("golden check %s: %lu chunks (%lu frames, %lu fields compared; %lu drops/empties), "
           "totals compared: %s\n", path, n_lines, n_frames, n_fields, n_drops,
           n_fail ? "FAILED" : "equal");
    printf("golden check: this decoder counted frames=%lu framing=%lu length=%lu crc=%lu "
           "version=%lu unknown_type=%lu sequence_gap=%lu\n", counter(&r, 0), counter(&r, 1),
           counter(&r, 2), counter(&r, 3), counter(&r, 4), counter(&r, 5), counter(&r, 6));
    return n_fail ? 1 : 0;
}

/* ---- write ------------------------------------------------------------------------------------- */
static FILE *out;
static rx wr;
static unsigned long w_lines;

static void put_hex(const uint8_t *b, size_t n)
{
    size_t i;
    for (i = 0; i < n; ++i) fprintf(out, "%02x", b[i]);
}

static void put_vals(const char *name, const long long *v, int n)
{
    int i;
    fprintf(out, " %s=", name);
    for (i = 0; i < n; ++i) fprintf(out, "%s%lld", i ? "," : "", v[i]);
}

/* Write a chunk that must decode to one frame, with the fields this library unpacks from it
 * (checked against the values the caller meant, `want`, when given). */
static void emit_frame(const uint8_t *b, size_t n, const fields *want)
{
    omnid_frame fr;
    uint8_t payload[OMNID_MAX_BODY];
    fields have;
    int i;
    const unsigned got = rx_push(&wr, b, n, &fr, payload);
    if (got != 1u) {
        fail(0, "write: own frame not decoded%s (%llu)%llu", "", got, 0);
        return;
    }
    fields_of(&fr, &have);
    if (want) {
        for (i = 0; i < want->n; ++i) {
            const field *h = find_field(&have, want->f[i].name);
            if (!h || memcmp(h->v, want->f[i].v, sizeof(long long) * (size_t)h->n) != 0) {
                fail(0, "write: own field %s does not round-trip%llu%llu", want->f[i].name, 0, 0);
            }
        }
    }
    put_hex(b, n);
    fprintf(out, " expect=frame addr=%u type=%u seq=%u", fr.address, fr.type, fr.sequence);
    for (i = 0; i < have.n; ++i) put_vals(have.f[i].name, have.f[i].v, have.f[i].n);
    fputc('\n', out);
    ++w_lines;
}

static void emit_drop(const uint8_t *b, size_t n, const char *kind)
{
    omnid_frame fr;
    uint8_t payload[OMNID_MAX_BODY];
    unsigned long before[7];
    int k;
    for (k = 0; k < 7; ++k) before[k] = counter(&wr, k);
    if (rx_push(&wr, b, n, &fr, payload) != 0u) fail(0, "write: %s chunk delivered%llu%llu", kind, 0, 0);
    for (k = 1; k < 6; ++k) {
        const unsigned long d = counter(&wr, k) - before[k];
        if (d != (strcmp(kind, counter_names[k]) == 0 ? 1u : 0u)) {
            fail(0, "write: own decoder disagrees on a %s chunk (%llu, counter %llu)", kind, d,
                 (unsigned long long)k);
        }
    }
    put_hex(b, n);
    if (kind[0]) fprintf(out, " expect=drop:%s\n", kind);
    else fprintf(out, " expect=none\n");
    ++w_lines;
}

static size_t raw_frame(uint8_t *o, size_t cap, uint8_t version, uint8_t address, uint8_t type,
                        uint16_t seq, const uint8_t *payload, size_t plen, uint16_t crc_xor)
{
    uint8_t body[300];
    size_t n = 0, e;
    uint16_t crc;
    body[n++] = version;
    body[n++] = address;
    body[n++] = type;
    body[n++] = (uint8_t)(seq & 0xFFu);
    body[n++] = (uint8_t)(seq >> 8);
    if (plen) memcpy(body + n, payload, plen);
    n += plen;
    crc = (uint16_t)(omnid_crc16(body, n) ^ crc_xor);
    body[n++] = (uint8_t)(crc & 0xFFu);
    body[n++] = (uint8_t)(crc >> 8);
    e = omnid_cobs_encode(body, n, o, cap - 1u);
    o[e] = 0u;
    return e + 1u;
}

static const uint32_t edge_floats[] = {
    0x00000000u, /* 0 */
    0x80000000u, /* -0 */
    0x3F800000u, /* 1 */
    0xBF800000u, /* -1 */
    0x41100000u, /* 9: the torque limit */
    0xC1100000u, /* -9 */
    0x41100001u, /* just above 9 */
    0x7F7FFFFFu, /* FLT_MAX */
    0xFF7FFFFFu, /* -FLT_MAX */
    0x00000001u, /* smallest subnormal */
    0x00800000u, /* FLT_MIN */
    0x3DCCCCCDu, /* 0.1 */
};
#define N_EDGE (sizeof edge_floats / sizeof edge_floats[0])

static int write_file(const char *path)
{
    uint8_t b[MAX_CHUNK], p[OMNID_MAX_PAYLOAD];
    size_t n, i;
    unsigned k;
    uint16_t seq;
    out = fopen(path, "w");
    if (!out) {
        perror(path);
        return 2;
    }
    rx_init(&wr);
    fprintf(out, "# written by firmware/tools/golden.c (golden write) with libomnid_proto\n");

    /* IDENTIFY at every address class, polls */
    n = omnid_write_identify(b, sizeof b, OMNID_ADDRESS_BROADCAST, 0u); emit_frame(b, n, NULL);
    n = omnid_write_identify(b, sizeof b, 0x00u, 1u); emit_frame(b, n, NULL);
    n = omnid_write_delta_poll(b, sizeof b, OMNID_ADDRESS_DELTA, 0xFFFEu); emit_frame(b, n, NULL);
    n = omnid_write_delta_poll(b, sizeof b, OMNID_ADDRESS_DELTA, 0xFFFFu); emit_frame(b, n, NULL);
    n = omnid_write_delta_poll(b, sizeof b, OMNID_ADDRESS_DELTA, 0x0000u); emit_frame(b, n, NULL);
    n = omnid_write_base_poll(b, sizeof b, OMNID_ADDRESS_BASE, 0x7FFFu); emit_frame(b, n, NULL);
    n = omnid_write_base_poll(b, sizeof b, OMNID_ADDRESS_BASE, 0x8000u); emit_frame(b, n, NULL);

    /* IDENTITY: zeros, maxima, both kinds */
    {
        const omnid_identity ids[] = {{1u, 1u, 0x0100u, 0u}, {2u, 1u, 0xFFFFu, 0xFFFFFFFFu},
                                      {0u, 0u, 0u, 0u}, {0xFFu, 0xFFu, 0x0203u, 0x80000000u}};
        for (k = 0; k < sizeof ids / sizeof ids[0]; ++k) {
            n = omnid_write_identity(b, sizeof b, k & 1u ? OMNID_ADDRESS_BASE : OMNID_ADDRESS_DELTA,
                                     (uint16_t)(100u + k), &ids[k]);
            emit_frame(b, n, NULL);
        }
    }
    /* DELTA_COMMAND: every mode (and unknown ones), every edge float in each slot, NaN/inf
     * (valid frames the firmware rejects) */
    for (k = 0; k < N_EDGE + 4u; ++k) {
        omnid_delta_command c;
        c.mode = (uint8_t)(k % 5u == 4u ? 0xFFu : k % 5u);
        c.flags = (uint8_t)(k & 1u ? 0x01u : (k & 2u ? 0xFFu : 0u));
        if (k < N_EDGE) {
            c.torque[0] = u2f(edge_floats[k]);
            c.torque[1] = u2f(edge_floats[(k + 3u) % N_EDGE]);
            c.torque[2] = u2f(edge_floats[(k + 7u) % N_EDGE]);
        } else {
            const uint32_t special[] = {0x7FC00000u, 0x7F800000u, 0xFF800000u, 0xFFC00000u};
            c.torque[0] = u2f(special[k - N_EDGE]);
            c.torque[1] = 1.0f;
            c.torque[2] = -1.0f;
        }
        n = omnid_write_delta_command(b, sizeof b, OMNID_ADDRESS_DELTA, (uint16_t)(200u + k), &c);
        emit_frame(b, n, NULL);
    }
    /* DELTA_TELEMETRY: zeros (the most COBS groups), maxima, mid values */
    for (k = 0; k < 4u; ++k) {
        omnid_delta_telemetry t;
        memset(&t, 0, sizeof t);
        for (i = 0; i < 3u; ++i) {
            const uint32_t big[] = {0u, 0x7FFFFFu, 0x400000u + (uint32_t)i, 0x12345u};
            const uint16_t g[] = {0u, 4095u, 2048u, 1u};
            t.proximal_ticks[i] = big[k];
            t.actuator_ticks[i] = big[(k + 1u) % 4u];
            t.gimbal_ticks[i] = g[k];
            t.joint_torque[i] = u2f(edge_floats[(k * 3u + i) % N_EDGE]);
        }
        t.status = (uint16_t)(k == 1u ? 0xFFFFu : (k == 2u ? 0x00FFu : 0x0001u * k));
        t.applied_sequence = (uint16_t)(k == 1u ? 0xFFFFu : k);
        t.firmware_time_us = k == 1u ? 0xFFFFFFFFu : 1000000u * k;
        t.poll_sequence = (uint16_t)(k == 1u ? 0xFFFFu : 0xFFFEu + k);
        n = omnid_write_delta_telemetry(b, sizeof b, OMNID_ADDRESS_DELTA, (uint16_t)(300u + k), &t);
        emit_frame(b, n, NULL);
    }
    /* BASE_COMMAND: every kind (and an unknown one), edge floats */
    for (k = 0; k < N_EDGE; ++k) {
        omnid_base_command c;
        c.kind = (uint8_t)(k % 4u == 3u ? 7u : k % 4u);
        c.flags = (uint8_t)(k & 1u);
        for (i = 0; i < 4u; ++i) c.value[i] = u2f(edge_floats[(k + 2u * i) % N_EDGE]);
        n = omnid_write_base_command(b, sizeof b, OMNID_ADDRESS_BASE, (uint16_t)(400u + k), &c);
        emit_frame(b, n, NULL);
    }
    /* BASE_TELEMETRY: signed extremes */
    for (k = 0; k < 4u; ++k) {
        omnid_base_telemetry t;
        const int32_t ticks[] = {0, INT32_MAX, INT32_MIN, -1};
        memset(&t, 0, sizeof t);
        for (i = 0; i < 4u; ++i) {
            t.wheel_ticks[i] = ticks[(k + i) % 4u];
            t.wheel_speed[i] = u2f(edge_floats[(k * 4u + i) % N_EDGE]);
        }
        t.status = (uint16_t)(k == 1u ? 0x5Fu : k);
        t.applied_sequence = (uint16_t)(k == 1u ? 0xFFFFu : k);
        t.firmware_time_us = k == 1u ? 0xFFFFFFFFu : k;
        t.poll_sequence = (uint16_t)(0xFFFFu - k);
        n = omnid_write_base_telemetry(b, sizeof b, OMNID_ADDRESS_BASE, (uint16_t)(500u + k), &t);
        emit_frame(b, n, NULL);
    }
    /* sequences from one sender (address 0x30): wrap without a gap, a jump of 3 (2 lost), a
     * repeat, steps back (d = 0xFFFE, d = 0x8001: no loss), and the longest jump (d = 0x7FFF:
     * 0x7FFE lost). (d = 0x8000 exactly, a step back by docs/protocol.md, is left out here:
     * test_c_device.py checks it on its own, as omnid.link counts it otherwise.) */
    {
        const uint16_t seqs[] = {0xFFFDu, 0xFFFEu, 0xFFFFu, 0x0000u, 0x0001u, 0x0004u, 0x0004u,
                                 0x0002u, 0x8003u, 0x8004u, 0x0003u};
        for (k = 0; k < sizeof seqs / sizeof seqs[0]; ++k) {
            n = omnid_write_delta_poll(b, sizeof b, 0x30u, seqs[k]);
            emit_frame(b, n, NULL);
        }
    }

    /* corrupt frames, one per drop kind (and more than one way for some) */
    seq = 0x1234u;
    memset(p, 0, sizeof p);
    /* crc: the CRC off by one bit, and a payload byte changed after the CRC */
    n = raw_frame(b, sizeof b, 1u, OMNID_ADDRESS_DELTA, OMNID_TYPE_DELTA_POLL, seq, NULL, 0u, 0x0001u);
    emit_drop(b, n, "crc");
    n = raw_frame(b, sizeof b, 1u, OMNID_ADDRESS_DELTA, OMNID_TYPE_DELTA_COMMAND, seq, p, 14u, 0x8000u);
    emit_drop(b, n, "crc");
    /* version 0 and 2, valid CRC */
    n = raw_frame(b, sizeof b, 2u, OMNID_ADDRESS_DELTA, OMNID_TYPE_DELTA_POLL, seq, NULL, 0u, 0u);
    emit_drop(b, n, "version");
    n = raw_frame(b, sizeof b, 0u, OMNID_ADDRESS_BASE, OMNID_TYPE_BASE_POLL, seq, NULL, 0u, 0u);
    emit_drop(b, n, "version");
    /* version 2 with a bad CRC: the CRC first */
    n = raw_frame(b, sizeof b, 2u, OMNID_ADDRESS_DELTA, OMNID_TYPE_DELTA_POLL, seq, NULL, 0u, 0x0100u);
    emit_drop(b, n, "crc");
    /* unknown types */
    n = raw_frame(b, sizeof b, 1u, OMNID_ADDRESS_DELTA, 0x55u, seq, NULL, 0u, 0u);
    emit_drop(b, n, "unknown_type");
    n = raw_frame(b, sizeof b, 1u, OMNID_ADDRESS_DELTA, 0x00u, seq, p, 3u, 0u);
    emit_drop(b, n, "unknown_type");
    /* wrong payload sizes for known types */
    n = raw_frame(b, sizeof b, 1u, OMNID_ADDRESS_DELTA, OMNID_TYPE_DELTA_POLL, seq, p, 1u, 0u);
    emit_drop(b, n, "length");
    n = raw_frame(b, sizeof b, 1u, OMNID_ADDRESS_DELTA, OMNID_TYPE_DELTA_TELEMETRY, seq, p, 51u, 0u);
    emit_drop(b, n, "length");
    n = raw_frame(b, sizeof b, 1u, OMNID_ADDRESS_BASE, OMNID_TYPE_BASE_COMMAND, seq, p, 17u, 0u);
    emit_drop(b, n, "length");
    /* the longest body (64 bytes: 57-byte payload), valid CRC, no type that size */
    n = raw_frame(b, sizeof b, 1u, OMNID_ADDRESS_DELTA, OMNID_TYPE_DELTA_TELEMETRY, seq, p, 57u, 0u);
    emit_drop(b, n, "length");
    /* a body of 6 bytes (shorter than header + CRC), valid COBS */
    {
        const uint8_t body6[] = {1u, 0x10u, 0x10u, 0u, 0u, 0u};
        n = omnid_cobs_encode(body6, sizeof body6, b, sizeof b - 1u);
        b[n++] = 0u;
        emit_drop(b, n, "length");
    }
    /* a single non-zero byte: the code byte of an empty body (1 byte: too short) */
    b[0] = 0x01u; b[1] = 0u;
    emit_drop(b, 2u, "length");
    /* framing: the last code byte points past the delimiter */
    {
        const uint8_t bad1[] = {0x05u, 0x01u, 0x02u, 0x00u};
        memcpy(b, bad1, sizeof bad1);
        emit_drop(b, sizeof bad1, "framing");
        /* a valid frame with its last code byte raised by one */
        n = omnid_write_delta_poll(b, sizeof b, OMNID_ADDRESS_DELTA, seq);
        b[0] = (uint8_t)(n - 1u + 1u); /* a single group: code = length + 1 */
        emit_drop(b, n, "framing");
        /* 0xFF code in a short frame */
        b[0] = 0xFFu; b[1] = 0x01u; b[2] = 0x00u;
        emit_drop(b, 3u, "framing");
    }
    /* over length: 66 non-zero bytes then the delimiter (one more than the longest encoding),
     * 200 bytes, and 65 bytes (the longest encoding: valid length, here bad CRC) */
    for (i = 0; i < 66u; ++i) b[i] = (uint8_t)(1u + i % 200u);
    b[66] = 0u;
    emit_drop(b, 67u, "length");
    for (i = 0; i < 200u; ++i) b[i] = (uint8_t)(0x41u + i % 7u);
    b[200] = 0u;
    emit_drop(b, 201u, "length");
    /* 65 encoded bytes: a 64-byte body of non-zero bytes, one code byte 0x41 */
    b[0] = 0x41u;
    for (i = 1; i < 65u; ++i) b[i] = 0x33u;
    b[65] = 0u;
    emit_drop(b, 66u, "crc");
    /* empty frames: nothing counted; a leading delimiter before a frame changes nothing */
    b[0] = 0u;
    emit_drop(b, 1u, "");
    b[0] = 0u; b[1] = 0u; b[2] = 0u;
    emit_drop(b, 3u, "");
    b[0] = 0u;
    n = omnid_write_base_poll(b + 1, sizeof b - 1u, OMNID_ADDRESS_BASE, 0x8001u);
    emit_frame(b, n + 1u, NULL);

    fprintf(out, "totals frames=%lu framing=%lu length=%lu crc=%lu version=%lu unknown_type=%lu "
            "sequence_gap=%lu\n", counter(&wr, 0), counter(&wr, 1), counter(&wr, 2),
            counter(&wr, 3), counter(&wr, 4), counter(&wr, 5), counter(&wr, 6));
    fclose(out);
    printf("golden write %s: %lu chunks, counted frames=%lu framing=%lu length=%lu crc=%lu "
           "version=%lu unknown_type=%lu sequence_gap=%lu\n", path, w_lines, counter(&wr, 0),
           counter(&wr, 1), counter(&wr, 2), counter(&wr, 3), counter(&wr, 4), counter(&wr, 5),
           counter(&wr, 6));
    return n_fail ? 1 : 0;
}

int main(int argc, char **argv)
{
    if (argc == 3 && strcmp(argv[1], "check") == 0) return check_file(argv[2]);
    if (argc == 3 && strcmp(argv[1], "write") == 0) return write_file(argv[2]);
    fprintf(stderr, "usage: golden check FILE | golden write FILE\n");
    return 2;
}
