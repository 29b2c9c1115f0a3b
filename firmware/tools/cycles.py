#!/usr/bin/env python3
"""Cycle estimate of omnid_decoder_push on a Cortex-M4 (make cycles).

Runs the cross-compiled decoder (the same -mcpu=cortex-m4 -Os objects as `make cross`) in the
Unicorn emulator, records every instruction executed per pushed byte, and prices each one with
the Cortex-M4 instruction timings (ARM DDI 0439, "Processor instruction timings"), taking the
upper end wherever the manual gives a range:
  ALU / IT / MUL / untaken branch 1; LDR*/STR* 2 each (no credit for pipelined neighbours);
  LDM/STM/PUSH/POP 1+N (+P with PC); taken B/CBZ/CBNZ, BL, BX 1+P; TBB/TBH 2+P; divides 12;
  P (pipeline refill) = 3.
Memory is taken as zero-wait-state (an SRAM-resident or <= 40 MHz flash ISR); flash wait states
at 80 MHz and the exception entry/exit (12 + 10 cycles per interrupt) come on top.
Needs python3 with the `unicorn` package.
"""
import random
import re
import struct
import subprocess
import sys

from unicorn import UC_ARCH_ARM, UC_MODE_MCLASS, UC_MODE_THUMB, UC_HOOK_CODE, Uc
from unicorn.arm_const import UC_ARM_REG_LR, UC_ARM_REG_R0, UC_ARM_REG_R1, UC_ARM_REG_SP

P = 3
CONDS = {"eq", "ne", "cs", "cc", "hs", "lo", "mi", "pl", "vs", "vc", "hi", "ls", "ge", "lt",
         "gt", "le", "al"}
FLASH, RAM = 0x00000000, 0x20000000
STUB = 0x0003FF00


def symbols(elf):
    out = subprocess.run(["arm-none-eabi-nm", elf], check=True, capture_output=True, text=True)
    syms = {}
    for line in out.stdout.splitlines():
        parts = line.split()
        if len(parts) == 3:
            syms[parts[2]] = int(parts[0], 16)
    return syms


def disassembly(path):
    table = {}
    pat = re.compile(r"^\s*([0-9a-f]+):\s+([0-9a-f]{4}(?: [0-9a-f]{4})?)\s+(\S+)\s*(.*)$")
    with open(path) as f:
        for line in f:
            m = pat.match(line)
            if m:
                table[int(m.group(1), 16)] = (m.group(3), m.group(4))
    return table


def reg_count(ops):
    inside = ops[ops.find("{") + 1:ops.find("}")]
    n = 0
    for part in inside.split(","):
        part = part.strip()
        if "-" in part:
            a, b = part.split("-")
            n += int(b.strip()[1:]) - int(a.strip()[1:]) + 1
        elif part:
            n += 1
    return n


def cost(mnemonic, ops, taken):
    m = mnemonic.split(".")[0]
    if m == "b" or (m[:1] == "b" and m[1:] in CONDS):
        return 1 + P if taken else 1
    if m in ("cbz", "cbnz"):
        return 1 + P if taken else 1
    if m in ("bl", "blx", "bx"):
        return 1 + P
    if m in ("tbb", "tbh"):
        return 2 + P
    if m in ("push", "pop", "ldm", "ldmia", "ldmdb", "stm", "stmia", "stmdb"):
        return 1 + reg_count(ops) + (P if "pc" in ops and m in ("pop", "ldm", "ldmia") else 0)
    if m.startswith("ldr") or m.startswith("str"):
        return 2 + (P if m.startswith("ldr") and ops.startswith("pc") else 0)
    if m in ("udiv", "sdiv"):
        return 12
    if m in ("mla", "mls", "umull", "smull", "umlal", "smlal"):
        return 2
    return 1


class Machine:
    def __init__(self, elf, dis):
        self.syms = symbols(elf)
        self.dis = disassembly(dis)
        subprocess.run(["arm-none-eabi-objcopy", "-O", "binary", "-j", ".text", elf,
                        elf + ".flash.bin"], check=True)
        with open(elf + ".flash.bin", "rb") as f:
            flash = f.read()
        self.uc = Uc(UC_ARCH_ARM, UC_MODE_THUMB | UC_MODE_MCLASS)
        self.uc.mem_map(FLASH, 256 * 1024)
        self.uc.mem_map(RAM, 64 * 1024)
        self.uc.mem_write(FLASH, flash)
        self.uc.mem_write(STUB, b"\xfe\xe7")  # b .
        self.trace = []
        self.uc.hook_add(UC_HOOK_CODE, lambda uc, addr, size, _: self.trace.append((addr, size)))

    def call(self, name, *args):
        for reg, value in zip((UC_ARM_REG_R0, UC_ARM_REG_R1), args):
            self.uc.reg_write(reg, value)
        self.uc.reg_write(UC_ARM_REG_SP, RAM + 64 * 1024 - 16)
        self.uc.reg_write(UC_ARM_REG_LR, STUB | 1)
        self.trace = []
        self.uc.emu_start(self.syms[name] | 1, STUB)
        return self.uc.reg_read(UC_ARM_REG_R0)

    def cycles_of_trace(self):
        total = 0
        for i, (addr, size) in enumerate(self.trace):
            nxt = self.trace[i + 1][0] if i + 1 < len(self.trace) else STUB
            mnemonic, ops = self.dis[addr]
            total += cost(mnemonic, ops, nxt != addr + size)
        return total, len(self.trace)


def telemetry_bytes(fields):
    # omnid_delta_telemetry as arm-none-eabi lays it out (AAPCS): 56 bytes
    return struct.pack("<3I3I3H2x3fHHIH2x", *fields)


def main():
    elf, dis = sys.argv[1], sys.argv[2]
    mach = Machine(elf, dis)
    rng = random.Random(20240521)
    dec = mach.syms["harness_decoder"]
    cases = []
    cases.append(("all fields zero", [0] * 9 + [0.0] * 3 + [0, 0, 0, 0]))
    cases.append(("all bytes non-zero", [0x7F7F7F] * 6 + [0x0F0F] * 3 + [1.0e-3] * 3 +
                  [0x0101, 0x0101, 0x01010101, 0x0101]))
    for _ in range(300):
        cases.append(("random", [rng.randrange(1 << 23) for _ in range(6)] +
                      [rng.randrange(4096) for _ in range(3)] +
                      [rng.uniform(-9, 9) for _ in range(3)] +
                      [rng.randrange(256), rng.randrange(65536), rng.randrange(1 << 32),
                       rng.randrange(65536)]))
    worst_frame = None
    worst_byte = (0, None)
    per_kind = {"data": 0, "code": 0, "delimiter": 0}
    for label, fields in cases:
        mach.uc.mem_write(mach.syms["harness_telemetry"], telemetry_bytes(fields))
        n = mach.call("harness_write")
        wire = bytes(mach.uc.mem_read(mach.syms["harness_wire"], n))
        mach.call("harness_init")
        total = 0
        instructions = 0
        remaining = 0
        for i, b in enumerate(wire):
            result = mach.call("omnid_decoder_push", dec, b)
            c, k = mach.cycles_of_trace()
            total += c
            instructions += k
            if b == 0:
                kind = "delimiter"
                if result == 0:
                    raise SystemExit("harness: the frame did not decode")
            elif remaining == 0:
                kind = "code"
                remaining = b - 1
            else:
                kind = "data"
                remaining -= 1
            per_kind[kind] = max(per_kind[kind], c)
            if c > worst_byte[0]:
                worst_byte = (c, kind)
        if worst_frame is None or total > worst_frame[0]:
            worst_frame = (total, instructions, label, len(wire))
    total, instructions, label, n = worst_frame
    print(f"cycles: {len(cases)} DELTA_TELEMETRY frames ({n} wire bytes each) decoded by "
          f"omnid_decoder_push on the emulated Cortex-M4")
    print(f"cycles: worst frame ({label}): {total} cycles, {instructions} instructions, "
          f"{total / n:.1f} cycles/byte")
    print(f"cycles: worst single byte: {worst_byte[0]} cycles ({worst_byte[1]}); worst by kind: "
          + ", ".join(f"{k} {v}" for k, v in per_kind.items()))
    print(f"cycles: bound from the worst byte kinds: {per_kind['code']} + "
          f"{n - 2} x {max(per_kind['data'], per_kind['code'])} + {per_kind['delimiter']} = "
          f"{per_kind['code'] + (n - 2) * max(per_kind['data'], per_kind['code']) + per_kind['delimiter']}")
    print(f"cycles: at 80 MHz the worst frame is {total / 80:.1f} us of CPU, "
          f"{(total + 22 * n) / 80:.1f} us with one interrupt entry/exit (22 cycles) per byte; "
          f"the frame itself takes {n * 10} us on the wire at 1 Mbaud")


if __name__ == "__main__":
    main()
