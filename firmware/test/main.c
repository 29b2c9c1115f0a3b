#include <stdio.h>

#include "runner.h"

unsigned long t_checks;
unsigned long t_failures;

#define X(name) void name(void);
#include "test_list.h"
#undef X

static const test_case tests[] = {
#define X(name) {#name, name},
#include "test_list.h"
#undef X
};

int main(void)
{
    size_t i;
    unsigned passed = 0, failed = 0;
    for (i = 0; i < sizeof tests / sizeof tests[0]; ++i) {
        t_failures = 0;
        tests[i].fn();
        if (t_failures == 0u) {
            ++passed;
            printf("ok   %s\n", tests[i].name);
        } else {
            ++failed;
            printf("FAIL %s (%lu failed checks)\n", tests[i].name, t_failures);
        }
    }
    printf("unit tests: %lu checks\n", t_checks);
    printf("unit: %u passed, %u failed\n", passed, failed);
    return failed == 0u ? 0 : 1;
}
