#include "omnid_proto/watchdog.h"

void omnid_watchdog_init(omnid_watchdog *wd, uint32_t period, uint32_t now)
{
    wd->period = period;
    wd->last_feed = now;
    wd->latched = 0;
    wd->armed = 0;
}

void omnid_watchdog_feed(omnid_watchdog *wd, uint32_t now)
{
    wd->last_feed = now;
    wd->armed = 1;
}

int omnid_watchdog_check(omnid_watchdog *wd, uint32_t now)
{
    if (wd->latched || !wd->armed) {
        return 0;
    }
    if ((uint32_t)(now - wd->last_feed) >= wd->period) {
        wd->latched = 1;
        return 1;
    }
    return 0;
}

int omnid_watchdog_latched(const omnid_watchdog *wd)
{
    return wd->latched != 0u;
}

void omnid_watchdog_clear(omnid_watchdog *wd, uint32_t now)
{
    wd->latched = 0;
    wd->last_feed = now;
}
