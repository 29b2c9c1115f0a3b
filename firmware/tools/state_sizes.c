/* Not part of the library: one object of each caller-owned state type, so that `nm -S` reports
 * their sizes for the target (make cross). */
#include "omnid_proto/omnid_proto.h"

omnid_decoder size_of_omnid_decoder;
omnid_delta size_of_omnid_delta;
omnid_base size_of_omnid_base;
omnid_watchdog size_of_omnid_watchdog;
