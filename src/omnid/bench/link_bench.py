"""The poll -> reply round trip over a pty against the Delta firmware emulator.

``pty_roundtrip_ms``: from just before the poll is written to the moment the reply's last byte
has been read and decoded (SerialLink's own round-trip measurement), one sample per poll, the
emulator running in a thread of this process as in the simulator.  This is the host's view of
one tick's I/O; at 1 Mbaud on real RS-485 the two frames' 69 bytes add about 0.7 ms of wire time.
"""
import os
import tempfile

from omnid.bench.runner import Results, Timing, register
from omnid.link.messages import DeltaPoll, DeltaTelemetry, DeviceKind
from omnid.link.serial_link import LinkConfig, SerialLink


@register({"pty_roundtrip_ms": "ms"})
def pty_roundtrip(timing: Timing) -> Results:
    from omnid.sim.firmware.runner import DeltaEmulator

    polls = max(20, min(5000, timing.batches * 10))
    with tempfile.TemporaryDirectory(prefix="omnid-bench-") as tmp:
        path = os.path.join(tmp, "omnid1", "delta")
        with DeltaEmulator(path):
            link = SerialLink(LinkConfig(port=path, address=0x10, kind=DeviceKind.DELTA,
                                         reply_timeout=0.05))
            link.open()
            try:
                link.handshake()
                for _ in range(20):  # warm-up
                    link.request(DeltaPoll(), DeltaTelemetry)
                link.stats.roundtrips.clear()
                for _ in range(polls):
                    link.request(DeltaPoll(), DeltaTelemetry)
                samples = sorted(link.stats.roundtrips)
                timeouts = link.stats.timeouts
            finally:
                link.close()
    if not samples:
        return {"pty_roundtrip_ms": {"value": None, "unit": "ms", "skipped": "no replies"}}
    p50 = samples[len(samples) // 2] * 1e3
    p99 = samples[min(len(samples) - 1, int(0.99 * len(samples)))] * 1e3
    return {"pty_roundtrip_ms": {"p50": p50, "p99": p99, "unit": "ms", "polls": polls,
                                 "timeouts": timeouts, "max": samples[-1] * 1e3}}
