/* omnid_fw_emu: the omnid device library (libomnid_proto) driving a trivial plant, served on a
 * serial port or a pseudo-terminal -- a stand-in for a Delta or base controller board.
 *
 *   omnid_fw_emu --kind delta|base [--address A] [--serial N] [--watchdog-ticks N]
 *                [--loop-hz HZ] [--proximal P0,P1,P2] [--events FILE]
 *                (--pty LINK | --port DEVICE [--baud B])
 *
 *   --pty LINK     open a pseudo-terminal, make it raw, point the symlink LINK at its slave
 *                  (/dev/pts/N) and serve the master: the host opens LINK as it would
 *                  /dev/ttyUSB0. The emulator keeps a slave descriptor open, so the host may close
 *                  and reopen LINK. LINK is removed at exit.
 *   --port DEVICE  a real serial port (e.g. a USB-RS485 adapter cabled to the host's), set raw,
 *                  8N1, at --baud (default 1000000) through termios.
 *   --proximal     the three proximal encoder readings (23-bit counts) the plant holds; default
 *                  852842 each, the arm's home (0.6388 rad, omnid.model.delta's inverse
 *                  kinematics of the home position, with the nominal zeros).
 *   --events FILE  one line per event (see below), flushed at once; default: stdout.
 *
 * The firmware side is exactly what firmware/README.md tells a port to do: every received byte
 * goes through omnid_decoder_push; a frame goes to omnid_delta_handle / omnid_base_handle, whose
 * reply is written at once; a loop ticks at --loop-hz (800) from CLOCK_MONOTONIC: plant step,
 * sensors sampled, omnid_*_tick (watchdog, fault inputs), outputs read.
 *
 * The plant. Delta: per joint, the proximal link is held (a fixed encoder reading) and a torsion
 * spring (k = 60.1 Nm/rad, 23-bit encoders) connects it to the actuator; the torque loop is a
 * first-order lag (20 ms) of the spring deflection towards set-point / k in torque mode; hold
 * keeps the actuator where hold began, brake where it is; relax lets the deflection decay
 * (100 ms). joint_torque is k x deflection. Base: each wheel's speed follows its set-point with a
 * first-order lag (50 ms); wheel ticks integrate it (4096 counts per revolution).
 *
 * Faults the test injects, by signal:
 *   SIGUSR1  e-stop pressed: the e-stop chain cuts the drives' power. Protocol 1 has no e-stop
 *            bit, so the board sees what the power cut does: on the Delta the joint controllers
 *            stop answering (encoder reads fail: ENCODER_FAULT, the library brakes); on the base
 *            the motor drivers report a fault (MOTOR_FAULT, the library stops the wheels).
 *   SIGUSR2  e-stop released (the fault input clears; the brakes stay on until a command with
 *            RELEASE_BRAKES, as after any fault)
 *   SIGTERM, SIGINT  print the stats line and exit 0.
 *
 * Events (one per line, "name key=value ..."; tick = loop ticks since start):
 *   ready kind=delta address=0x10 port=/dev/pts/7 loop_hz=800 watchdog_ticks=40
 *   identify tick=T seq=S
 *   command tick=T seq=S mode=M flags=F applied=0|1      (base: kind=K instead of mode=M)
 *   brake tick=T reason=watchdog|fault     watchdog_clear tick=T     estop tick=T pressed=0|1
 *   late tick=T behind=N   (the emulator itself woke N >= 8 ticks late: a busy machine)
 *   stats ticks=N polls=N replies=N commands=N frames=N framing=N length=N crc=N version=N
 *         unknown_type=N sequence_gap=N ignored=N watchdog_trips=N overruns=N
 */
#define _GNU_SOURCE /* ppoll, cfmakeraw, B1000000 */

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "omnid_proto/omnid_proto.h"

#define TWO_PI 6.283185307179586
#define COUNTS_23 8388608.0
#define SPRING_K 60.1f
#define TORQUE_TAU 0.020
#define RELAX_TAU 0.100
#define WHEEL_TAU 0.050
#define WHEEL_COUNTS_PER_REV 4096.0

static volatile sig_atomic_t stop_requested;
static volatile sig_atomic_t estop_input;

static void on_signal(int sig)
{
    if (sig == SIGUSR1) estop_input = 1;
    else if (sig == SIGUSR2) estop_input = 0;
    else stop_requested = 1;
}

static FILE *events;

static void event(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static void event(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vfprintf(events, fmt, ap);
    va_end(ap);
    fputc('\n', events);
    fflush(events);
}

static double mono(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void usage(void)
{
    fprintf(stderr, "usage: omnid_fw_emu --kind delta|base [--address A] [--serial N] "
                    "[--watchdog-ticks N] [--loop-hz HZ] [--proximal P0,P1,P2] [--events FILE] "
                    "(--pty LINK | --port DEVICE [--baud B])\n");
    exit(2);
}

static speed_t baud_constant(long baud)
{
    switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    case 460800: return B460800;
    case 500000: return B500000;
    case 921600: return B921600;
    case 1000000: return B1000000;
    case 2000000: return B2000000;
    default: return 0;
    }
}

static int make_raw(int fd, speed_t speed)
{
    struct termios t;
    if (tcgetattr(fd, &t) != 0) return -1;
    cfmakeraw(&t);
    t.c_cflag |= (tcflag_t)(CLOCAL | CREAD);
    t.c_cflag &= (tcflag_t)~(tcflag_t)(CSTOPB | PARENB | CRTSCTS);
    t.c_cc[VMIN] = 0;
    t.c_cc[VTIME] = 0;
    if (speed != 0 && (cfsetispeed(&t, speed) != 0 || cfsetospeed(&t, speed) != 0)) return -1;
    return tcsetattr(fd, TCSANOW, &t);
}

/* ---- the plant ---------------------------------------------------------------------------------- */
typedef struct {
    uint32_t proximal[3];  /* fixed readings */
    double deflection[3];  /* rad, actuator - proximal */
    double hold_deflection[3];
    uint32_t hold_epoch;
} delta_plant;

static void delta_plant_step(delta_plant *p, const omnid_delta_outputs *o, double dt)
{
    unsigned i;
    if (o->mode == OMNID_DELTA_MODE_HOLD && o->hold_epoch != p->hold_epoch) {
        p->hold_epoch = o->hold_epoch; /* hold begins: latch the actuators */
        for (i = 0; i < 3u; ++i) p->hold_deflection[i] = p->deflection[i];
    }
    for (i = 0; i < 3u; ++i) {
        switch (o->mode) {
        case OMNID_DELTA_MODE_TORQUE:
            p->deflection[i] += (o->torque[i] / SPRING_K - p->deflection[i]) * (dt / TORQUE_TAU);
            break;
        case OMNID_DELTA_MODE_HOLD:
            p->deflection[i] = p->hold_deflection[i];
            break;
        case OMNID_DELTA_MODE_RELAX:
            p->deflection[i] -= p->deflection[i] * (dt / RELAX_TAU);
            break;
        default: /* brake: the actuator stays */
            break;
        }
    }
}

static void delta_plant_sample(const delta_plant *p, uint32_t time_us, omnid_delta_sensors *s)
{
    unsigned i;
    for (i = 0; i < 3u; ++i) {
        const long counts = lround(p->deflection[i] * COUNTS_23 / TWO_PI);
        s->proximal_ticks[i] = p->proximal[i];
        s->actuator_ticks[i] = (uint32_t)((long)p->proximal[i] + counts) & 0x7FFFFFu;
        s->gimbal_ticks[i] = 0u; /* the gimbal at its zero */
        /* the joint controllers' torque: k x the deflection the encoders give */
        s->joint_torque[i] = (float)(SPRING_K * TWO_PI * (double)counts / COUNTS_23);
    }
    s->firmware_time_us = time_us;
}

typedef struct {
    double speed[4];  /* rad/s */
    double angle[4];  /* rad */
} base_plant;

static void base_plant_step(base_plant *p, const omnid_base_outputs *o, double dt)
{
    unsigned i;
    for (i = 0; i < 4u; ++i) {
        const double target = o->stopped ? 0.0 : (double)o->wheel_speed[i];
        p->speed[i] += (target - p->speed[i]) * (dt / WHEEL_TAU);
        p->angle[i] += p->speed[i] * dt;
    }
}

static void base_plant_sample(const base_plant *p, uint32_t time_us, omnid_base_sensors *s)
{
    unsigned i;
    for (i = 0; i < 4u; ++i) {
        const double counts = floor(p->angle[i] * WHEEL_COUNTS_PER_REV / TWO_PI);
        /* free-running signed 32-bit counters: wrap as the hardware's */
        s->wheel_ticks[i] = (int32_t)(uint32_t)(int64_t)fmod(counts, 4294967296.0);
        s->wheel_speed[i] = (float)p->speed[i];
    }
    s->firmware_time_us = time_us;
}

/* ---- main ---------------------------------------------------------------------------------------- */
int main(int argc, char **argv)
{
    const char *kind_s = NULL, *pty_link = NULL, *port = NULL, *events_path = NULL;
    const char *proximal_s = "852842,852842,852842";
    long address = -1, baud = 1000000, loop_hz = 800, watchdog_ticks = OMNID_WATCHDOG_DEFAULT_TICKS;
    unsigned long serial = 0;
    int is_delta, fd = -1, keep_slave = -1, i;
    char port_name[256] = "";
    static omnid_decoder dec;
    static omnid_delta delta;
    static omnid_base base;
    delta_plant dp;
    base_plant bp;
    omnid_delta_sensors ds;
    omnid_base_sensors bs;
    double t0, period;
    uint32_t tick = 0;
    unsigned long polls = 0, replies = 0, commands = 0, trips = 0, overruns = 0, identifies = 0;
    int last_estop = 0;
    struct sigaction sa;

    for (i = 1; i < argc; ++i) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!v) usage();
        if (strcmp(a, "--kind") == 0) kind_s = v;
        else if (strcmp(a, "--address") == 0) address = strtol(v, NULL, 0);
        else if (strcmp(a, "--serial") == 0) serial = strtoul(v, NULL, 0);
        else if (strcmp(a, "--watchdog-ticks") == 0) watchdog_ticks = strtol(v, NULL, 0);
        else if (strcmp(a, "--loop-hz") == 0) loop_hz = strtol(v, NULL, 0);
        else if (strcmp(a, "--baud") == 0) baud = strtol(v, NULL, 0);
        else if (strcmp(a, "--events") == 0) events_path = v;
        else if (strcmp(a, "--proximal") == 0) proximal_s = v;
        else if (strcmp(a, "--pty") == 0) pty_link = v;
        else if (strcmp(a, "--port") == 0) port = v;
        else usage();
        ++i;
    }
    if (!kind_s || (strcmp(kind_s, "delta") != 0 && strcmp(kind_s, "base") != 0) ||
        (!pty_link) == (!port) || loop_hz <= 0 || watchdog_ticks < 0 || address > 255) {
        usage();
    }
    is_delta = strcmp(kind_s, "delta") == 0;
    if (address < 0) address = is_delta ? OMNID_ADDRESS_DELTA : OMNID_ADDRESS_BASE;
    events = stdout;
    if (events_path && !(events = fopen(events_path, "w"))) {
        perror(events_path);
        return 1;
    }

    if (pty_link) {
        const char *name;
        char tmp[4096];
        fd = posix_openpt(O_RDWR | O_NOCTTY);
        if (fd < 0 || grantpt(fd) != 0 || unlockpt(fd) != 0 || !(name = ptsname(fd))) {
            perror("omnid_fw_emu: posix_openpt");
            return 1;
        }
        snprintf(port_name, sizeof port_name, "%s", name);
        keep_slave = open(port_name, O_RDWR | O_NOCTTY);
        if (keep_slave < 0 || make_raw(keep_slave, 0) != 0) {
            perror(port_name);
            return 1;
        }
        snprintf(tmp, sizeof tmp, "%s.%ld.tmp", pty_link, (long)getpid());
        unlink(tmp);
        if (symlink(port_name, tmp) != 0 || rename(tmp, pty_link) != 0) {
            perror(pty_link);
            return 1;
        }
    } else {
        const speed_t sp = baud_constant(baud);
        if (sp == 0) {
            fprintf(stderr, "omnid_fw_emu: baud %ld: not one of the termios rates\n", baud);
            return 2;
        }
        fd = open(port, O_RDWR | O_NOCTTY);
        if (fd < 0 || make_raw(fd, sp) != 0) {
            perror(port);
            return 1;
        }
        snprintf(port_name, sizeof port_name, "%s", port);
    }
    fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK);

    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGUSR1, &sa, NULL);
    sigaction(SIGUSR2, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGINT, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);

    omnid_decoder_init(&dec);
    memset(&dp, 0, sizeof dp);
    memset(&bp, 0, sizeof bp);
    {
        char *end;
        const char *q = proximal_s;
        for (i = 0; i < 3; ++i) {
            const unsigned long v = strtoul(q, &end, 0);
            if (end == q || v > 0x7FFFFFul || (i < 2 && *end != ',') || (i == 2 && *end)) usage();
            dp.proximal[i] = (uint32_t)v;
            q = end + 1;
        }
    }
    if (is_delta) {
        omnid_delta_config c;
        omnid_delta_default_config(&c);
        c.address = (uint8_t)address;
        c.serial_number = (uint32_t)serial;
        c.watchdog_ticks = (uint32_t)watchdog_ticks;
        omnid_delta_init(&delta, &c, 0u);
    } else {
        omnid_base_config c;
        omnid_base_default_config(&c);
        c.address = (uint8_t)address;
        c.serial_number = (uint32_t)serial;
        c.watchdog_ticks = (uint32_t)watchdog_ticks;
        omnid_base_init(&base, &c, 0u);
    }
    period = 1.0 / (double)loop_hz;
    t0 = mono();
    delta_plant_sample(&dp, 0u, &ds);
    base_plant_sample(&bp, 0u, &bs);
    event("ready kind=%s address=0x%02lx port=%s loop_hz=%ld watchdog_ticks=%ld pid=%ld", kind_s,
          address, port_name, loop_hz, watchdog_ticks, (long)getpid());

    while (!stop_requested) {
        const double now = mono();
        const uint32_t due = (uint32_t)((now - t0) / period);
        struct pollfd pfd;
        struct timespec wait_ts;
        double wait_s;
        int r;
        /* the 800 Hz loop: every tick that is due (a late wake-up runs the ticks it missed, so
         * the watchdog counts firmware time) */
        if ((uint32_t)(due - tick) > 1u) overruns += (uint32_t)(due - tick) - 1u;
        if ((uint32_t)(due - tick) >= 8u) { /* this process woke 10 ms or more late */
            event("late tick=%lu behind=%lu", (unsigned long)tick, (unsigned long)(due - tick));
        }
        while (tick != due) {
            const int estop = estop_input;
            const uint32_t time_us = (uint32_t)(uint64_t)(((double)tick + 1.0) * period * 1e6);
            ++tick;
            if (estop != last_estop) {
                event("estop tick=%lu pressed=%d", (unsigned long)tick, estop);
                last_estop = estop;
            }
            if (is_delta) {
                omnid_delta_outputs o;
                const uint16_t before = omnid_delta_status(&delta);
                uint16_t after;
                omnid_delta_outputs_get(&delta, &o);
                delta_plant_step(&dp, &o, period);
                delta_plant_sample(&dp, time_us, &ds);
                omnid_delta_tick(&delta, tick, estop);
                after = omnid_delta_status(&delta);
                if ((after & OMNID_DELTA_WATCHDOG) && !(before & OMNID_DELTA_WATCHDOG)) {
                    ++trips;
                    event("brake tick=%lu reason=watchdog", (unsigned long)tick);
                } else if ((after & OMNID_DELTA_ENCODER_FAULT) &&
                           !(before & OMNID_DELTA_ENCODER_FAULT)) {
                    event("brake tick=%lu reason=fault", (unsigned long)tick);
                }
            } else {
                omnid_base_outputs o;
                const uint16_t before = omnid_base_status(&base);
                uint16_t after;
                omnid_base_outputs_get(&base, &o);
                base_plant_step(&bp, &o, period);
                base_plant_sample(&bp, time_us, &bs);
                omnid_base_tick(&base, tick, estop, 0);
                after = omnid_base_status(&base);
                if ((after & OMNID_BASE_WATCHDOG) && !(before & OMNID_BASE_WATCHDOG)) {
                    ++trips;
                    event("brake tick=%lu reason=watchdog", (unsigned long)tick);
                } else if ((after & OMNID_BASE_MOTOR_FAULT) && !(before & OMNID_BASE_MOTOR_FAULT)) {
                    event("brake tick=%lu reason=fault", (unsigned long)tick);
                }
            }
        }
        /* the UART: bytes until the next tick is due */
        wait_s = t0 + ((double)tick + 1.0) * period - mono();
        pfd.fd = fd;
        pfd.events = POLLIN;
        if (wait_s < 0.0) wait_s = 0.0;
        wait_ts.tv_sec = (time_t)wait_s;
        wait_ts.tv_nsec = (long)((wait_s - (double)wait_ts.tv_sec) * 1e9);
        r = ppoll(&pfd, 1, &wait_ts, NULL);
        if (r < 0 && errno != EINTR) {
            perror("omnid_fw_emu: poll");
            break;
        }
        if (r > 0 && (pfd.revents & POLLIN)) {
            uint8_t buf[512];
            const ssize_t n = read(fd, buf, sizeof buf);
            ssize_t k;
            for (k = 0; k < n; ++k) {
                const omnid_frame *f = omnid_decoder_push(&dec, buf[k]);
                uint8_t reply[OMNID_MAX_WIRE];
                size_t len = 0;
                uint16_t status_before, status_after;
                if (!f) continue;
                if (is_delta) {
                    status_before = omnid_delta_status(&delta);
                    len = omnid_delta_handle(&delta, f, &ds, tick, reply, sizeof reply);
                    status_after = omnid_delta_status(&delta);
                } else {
                    status_before = omnid_base_status(&base);
                    len = omnid_base_handle(&base, f, &bs, tick, reply, sizeof reply);
                    status_after = omnid_base_status(&base);
                }
                if (len) {
                    ssize_t w = write(fd, reply, len);
                    (void)w;
                    ++replies;
                }
                if (f->type == OMNID_TYPE_DELTA_POLL || f->type == OMNID_TYPE_BASE_POLL) {
                    ++polls;
                } else if (f->type == OMNID_TYPE_IDENTIFY && len) {
                    ++identifies;
                    event("identify tick=%lu seq=%u", (unsigned long)tick, f->sequence);
                } else if ((f->type == OMNID_TYPE_DELTA_COMMAND && is_delta) ||
                           (f->type == OMNID_TYPE_BASE_COMMAND && !is_delta)) {
                    const int mask = is_delta ? OMNID_DELTA_WATCHDOG : OMNID_BASE_WATCHDOG;
                    const int rejected = is_delta ? OMNID_DELTA_COMMAND_REJECTED
                                                  : OMNID_BASE_COMMAND_REJECTED;
                    const int applied = !(status_after & rejected);
                    if (f->address != (uint8_t)address) continue;
                    ++commands;
                    event("command tick=%lu seq=%u %s=%u flags=%u applied=%d",
                          (unsigned long)tick, f->sequence, is_delta ? "mode" : "kind",
                          f->payload[0], f->payload[1], applied);
                    if ((status_before & mask) && !(status_after & mask)) {
                        event("watchdog_clear tick=%lu", (unsigned long)tick);
                    }
                }
            }
        }
    }
    {
        const omnid_decoder_counts *c = omnid_decoder_counts_get(&dec);
        const omnid_seq_tracker *s = is_delta ? &delta.host_sequence : &base.host_sequence;
        event("stats ticks=%lu polls=%lu replies=%lu identifies=%lu commands=%lu frames=%lu "
              "framing=%lu length=%lu crc=%lu version=%lu unknown_type=%lu sequence_gap=%lu "
              "ignored=%lu watchdog_trips=%lu overruns=%lu",
              (unsigned long)tick, polls, replies, identifies, commands, (unsigned long)c->frames,
              (unsigned long)c->framing, (unsigned long)c->length, (unsigned long)c->crc,
              (unsigned long)c->version, (unsigned long)c->unknown_type,
              (unsigned long)s->sequence_gap,
              (unsigned long)(is_delta ? delta.ignored : base.ignored), trips, overruns);
    }
    if (pty_link) unlink(pty_link);
    close(fd);
    if (keep_slave >= 0) close(keep_slave);
    return 0;
}
