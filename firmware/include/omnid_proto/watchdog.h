/* The firmware's command watchdog (docs/protocol.md, "Watchdog"), counted in the firmware's own
 * loop ticks (800 Hz; 40 ticks = 50 ms by default).
 *
 * The tick count is a free-running uint32_t the loop increments; every function takes it as
 * `now`, so the watchdog is a pure function of its state and the tick count, and the wrap of the
 * counter (after 62 days at 800 Hz) is harmless: only differences are used. Feed it with every
 * valid command; call omnid_watchdog_check every loop tick. The first feed arms it (before it the
 * device is stopped anyway); then it trips on the first check at which
 * now - (tick of the last feed) >= period, i.e. `period` ticks without a feed, and stays latched
 * until omnid_watchdog_clear. A period of 0 trips at the first check after a feed.
 */
#ifndef OMNID_PROTO_WATCHDOG_H
#define OMNID_PROTO_WATCHDOG_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define OMNID_WATCHDOG_DEFAULT_TICKS 40u

typedef struct {
    uint32_t period;    /* ticks */
    uint32_t last_feed; /* tick of the last feed (or of init/clear) */
    uint8_t latched;
    uint8_t armed;      /* fed at least once since init */
} omnid_watchdog;

/* Not armed, not latched. */
void omnid_watchdog_init(omnid_watchdog *wd, uint32_t period, uint32_t now);
void omnid_watchdog_feed(omnid_watchdog *wd, uint32_t now);
/* Returns 1 on the check that trips it (the edge), 0 otherwise (also while latched). */
int omnid_watchdog_check(omnid_watchdog *wd, uint32_t now);
int omnid_watchdog_latched(const omnid_watchdog *wd);
/* Unlatch, and count from now again (armed or not, as before). */
void omnid_watchdog_clear(omnid_watchdog *wd, uint32_t now);

#ifdef __cplusplus
}
#endif

#endif
