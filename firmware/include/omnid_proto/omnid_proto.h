/* The omnid protocol library: include this for everything. */
#ifndef OMNID_PROTO_H
#define OMNID_PROTO_H

#include "omnid_proto/base_device.h"
#include "omnid_proto/cobs.h"
#include "omnid_proto/crc16.h"
#include "omnid_proto/decoder.h"
#include "omnid_proto/delta_device.h"
#include "omnid_proto/messages.h"
#include "omnid_proto/watchdog.h"

#endif
