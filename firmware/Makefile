# omnid protocol library: host tests (make test), Cortex-M4 cross build (make cross), the
# conformance tools (make tools: golden frames, the device emulator), cycles (make cycles), clean.
# Outputs go to build/ (ignored by .gitignore).

BUILD := build
HOST := $(BUILD)/host
ARM := $(BUILD)/arm

LIB_SRCS := src/cobs.c src/crc16.c src/decoder.c src/messages.c src/watchdog.c \
            src/delta_device.c src/base_device.c
TEST_SRCS := $(sort $(wildcard test/test_*.c))
HDRS := $(wildcard include/omnid_proto/*.h) src/internal.h

# Fuzzing: a fixed seed and iteration count (per campaign; the device campaign runs 5x).
FUZZ_ITERS ?= 20000
FUZZ_SEED ?= 0x0C0FFEE5
PYTHON ?= python3

CC ?= cc
ifeq ($(origin CC),default)
CC := gcc
endif
STD := -std=c99 -Wall -Wextra -Werror -pedantic
LIB_WARN := -Wshadow -Wstrict-prototypes -Wmissing-prototypes -Wconversion -Wcast-qual \
            -Wcast-align -Wpointer-arith
SAN := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
HOST_CFLAGS := $(STD) -g -O1 $(SAN) -Iinclude -Isrc

ARM_CC := arm-none-eabi-gcc
ARM_AR := arm-none-eabi-ar
ARM_SIZE := arm-none-eabi-size
ARM_NM := arm-none-eabi-nm
ARM_FLAGS := -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -Os
ARM_CFLAGS := $(ARM_FLAGS) $(STD) $(LIB_WARN) -ffunction-sections -fdata-sections \
              -fstack-usage -Iinclude -Isrc

.PHONY: all test unit fuzz cross cycles tools clean
all: test

# ---- host ----------------------------------------------------------------------------------
$(HOST)/lib/%.o: src/%.c $(HDRS)
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) $(LIB_WARN) -c $< -o $@

$(HOST)/lib_bitwise/%.o: src/%.c $(HDRS)
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) $(LIB_WARN) -DOMNID_CRC16_BITWISE -c $< -o $@

HOST_LIB := $(patsubst src/%.c,$(HOST)/lib/%.o,$(LIB_SRCS))
HOST_LIB_BITWISE := $(patsubst src/%.c,$(HOST)/lib_bitwise/%.o,$(LIB_SRCS))

$(HOST)/test_list.h: $(TEST_SRCS)
	@mkdir -p $(dir $@)
	grep -ho '^TEST([a-z0-9_]*)' $(TEST_SRCS) | sed 's/^TEST(\(.*\))/X(\1)/' > $@

$(HOST)/unit: $(TEST_SRCS) test/main.c test/helpers.c test/runner.h $(HOST)/test_list.h $(HOST_LIB)
	$(CC) $(HOST_CFLAGS) -I$(HOST) $(TEST_SRCS) test/main.c test/helpers.c $(HOST_LIB) -o $@

$(HOST)/unit_bitwise: $(TEST_SRCS) test/main.c test/helpers.c test/runner.h $(HOST)/test_list.h $(HOST_LIB_BITWISE)
	$(CC) $(HOST_CFLAGS) -I$(HOST) $(TEST_SRCS) test/main.c test/helpers.c $(HOST_LIB_BITWISE) -o $@

$(HOST)/fuzz: test/fuzz.c test/helpers.c test/runner.h $(HOST_LIB)
	$(CC) $(HOST_CFLAGS) test/fuzz.c test/helpers.c $(HOST_LIB) -o $@

unit: $(HOST)/unit $(HOST)/unit_bitwise
	@echo "== unit tests (table CRC), ASan+UBSan =="
	$(HOST)/unit
	@echo "== unit tests (bitwise CRC, -DOMNID_CRC16_BITWISE), ASan+UBSan =="
	@$(HOST)/unit_bitwise > $(HOST)/unit_bitwise.log || { cat $(HOST)/unit_bitwise.log; exit 1; }
	@tail -n 2 $(HOST)/unit_bitwise.log

fuzz: $(HOST)/fuzz
	@echo "== fuzz, ASan+UBSan =="
	$(HOST)/fuzz $(FUZZ_ITERS) $(FUZZ_SEED)

test: unit fuzz

# The conformance tools (test/firmware/test_c_device.py runs them): the golden-frame checker and
# writer, and the device emulator served on a pty or a serial port. Both under ASan+UBSan too.
$(HOST)/golden: tools/golden.c $(HOST_LIB)
	$(CC) $(HOST_CFLAGS) tools/golden.c $(HOST_LIB) -o $@

$(HOST)/omnid_fw_emu: emulator/omnid_fw_emu.c $(HOST_LIB)
	$(CC) $(HOST_CFLAGS) emulator/omnid_fw_emu.c $(HOST_LIB) -lm -o $@

tools: $(HOST)/golden $(HOST)/omnid_fw_emu

# ---- Cortex-M4 ---------------------------------------------------------------------------------
ARM_OBJS := $(patsubst src/%.c,$(ARM)/%.o,$(LIB_SRCS))

$(ARM)/%.o: src/%.c $(HDRS)
	@mkdir -p $(dir $@)
	$(ARM_CC) $(ARM_CFLAGS) -c $< -o $@

$(ARM)/libomnid_proto.a: $(ARM_OBJS)
	rm -f $@
	$(ARM_AR) rcs $@ $^

# The sizes of the caller-owned state objects (RAM the firmware allocates).
$(ARM)/state_sizes.o: tools/state_sizes.c $(HDRS)
	$(ARM_CC) $(ARM_CFLAGS) -c $< -o $@

cross:
	@if ! command -v $(ARM_CC) >/dev/null 2>&1; then \
	  echo "make cross: $(ARM_CC) not found (Debian: apt-get install gcc-arm-none-eabi); skipped" >&2; \
	  exit 2; fi
	@$(MAKE) --no-print-directory cross-build

.PHONY: cross-build
cross-build: $(ARM)/libomnid_proto.a $(ARM)/state_sizes.o
	@echo "== $(ARM_CC) $(ARM_FLAGS) -Wall -Wextra -Werror: built =="
	@bad=$$($(ARM_NM) -u $(ARM_OBJS) | awk 'NF==2 {print $$2}' | sort -u | \
	  grep -v -E '^(memcpy|memmove|memset|omnid_[a-z0-9_]+)$$' || true); \
	  if [ -n "$$bad" ]; then echo "unexpected external symbols: $$bad" >&2; exit 1; fi; \
	  echo "external symbols: only memcpy/memmove/memset"
	$(ARM_SIZE) -t $(ARM)/libomnid_proto.a
	@echo "== caller-owned state (bytes; RAM) =="
	@$(ARM_NM) -S --size-sort $(ARM)/state_sizes.o | while read -r addr size kind name; do \
	  printf '  %-30s %d\n' "$${name#size_of_}" "$$((0x$$size))"; done
	@echo "== worst stack use per function (bytes, -fstack-usage) =="
	@cat $(ARM)/*.su | sort -t'	' -k2 -n -r | head -n 8 | sed 's/^/  /'

# Cycle estimate of decoding telemetry frames on the Cortex-M4 (needs python3 with unicorn).
cycles: $(ARM)/cycles.elf
	$(PYTHON) tools/cycles.py $(ARM)/cycles.elf $(ARM)/cycles.dis

$(ARM)/cycles.elf: tools/cycles_harness.c tools/cycles.ld $(ARM)/decoder.o $(ARM)/crc16.o $(ARM)/messages.o
	$(ARM_CC) $(ARM_FLAGS) -nostdlib -nostartfiles -T tools/cycles.ld \
	  -Iinclude tools/cycles_harness.c $(ARM)/decoder.o $(ARM)/crc16.o $(ARM)/messages.o -o $@ -lgcc
	arm-none-eabi-objdump -d $@ > $(ARM)/cycles.dis

clean:
	rm -rf $(BUILD)
