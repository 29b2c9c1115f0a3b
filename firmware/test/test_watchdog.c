#include "omnid_proto/watchdog.h"
#include "runner.h"

TEST(test_watchdog_trips_after_period_and_latches)
{
    omnid_watchdog wd;
    uint32_t t;
    omnid_watchdog_init(&wd, 40, 0);
    omnid_watchdog_feed(&wd, 100);
    for (t = 101; t < 140u; ++t) {
        CHECK_EQ(omnid_watchdog_check(&wd, t), 0);
    }
    CHECK_EQ(omnid_watchdog_latched(&wd), 0);
    CHECK_EQ(omnid_watchdog_check(&wd, 140), 1); /* 40 ticks without a feed */
    CHECK_EQ(omnid_watchdog_latched(&wd), 1);
    CHECK_EQ(omnid_watchdog_check(&wd, 141), 0); /* edge only */
    omnid_watchdog_feed(&wd, 141);               /* feeding does not unlatch */
    CHECK_EQ(omnid_watchdog_latched(&wd), 1);
    omnid_watchdog_clear(&wd, 150);
    CHECK_EQ(omnid_watchdog_latched(&wd), 0);
    CHECK_EQ(omnid_watchdog_check(&wd, 189), 0);
    CHECK_EQ(omnid_watchdog_check(&wd, 190), 1);
}

TEST(test_watchdog_feed_postpones)
{
    omnid_watchdog wd;
    uint32_t t;
    omnid_watchdog_init(&wd, 40, 0);
    omnid_watchdog_feed(&wd, 0);
    for (t = 1; t < 1000u; ++t) {
        if (t % 39u == 0u) {
            omnid_watchdog_feed(&wd, t);
        }
        CHECK_EQ(omnid_watchdog_check(&wd, t), 0);
    }
}

TEST(test_watchdog_tick_counter_wraps)
{
    omnid_watchdog wd;
    omnid_watchdog_init(&wd, 40, 0);
    omnid_watchdog_feed(&wd, 0xFFFFFFF0u);
    CHECK_EQ(omnid_watchdog_check(&wd, 0xFFFFFFFFu), 0);
    CHECK_EQ(omnid_watchdog_check(&wd, 0x00000016u), 0); /* 38 ticks later */
    CHECK_EQ(omnid_watchdog_check(&wd, 0x00000018u), 1); /* 40 */
}

TEST(test_watchdog_zero_period)
{
    omnid_watchdog wd;
    omnid_watchdog_init(&wd, 0, 5);
    CHECK_EQ(omnid_watchdog_check(&wd, 5), 0); /* not armed */
    omnid_watchdog_feed(&wd, 6);
    CHECK_EQ(omnid_watchdog_check(&wd, 6), 1);
}

TEST(test_watchdog_armed_by_first_feed)
{
    omnid_watchdog wd;
    uint32_t t;
    omnid_watchdog_init(&wd, 40, 0);
    for (t = 1; t < 10000u; ++t) {
        CHECK_EQ(omnid_watchdog_check(&wd, t), 0);
    }
    omnid_watchdog_feed(&wd, 10000);
    CHECK_EQ(omnid_watchdog_check(&wd, 10039), 0);
    CHECK_EQ(omnid_watchdog_check(&wd, 10040), 1);
}
