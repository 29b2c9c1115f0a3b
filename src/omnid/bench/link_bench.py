"""The poll -> reply round trip over a pty against the Delta firmware emulator.

``pty_roundtrip_ms``: from just before the poll is written to the moment the reply's last byte
has been read and decoded (SerialLink's own round-trip measurement), one sample per poll, the
emulator running in a thread of this process as in the simulator.  This is the host's view of
one tick's I/O; at 1 Mbaud on real RS-485 the two frames' 69 bytes add about 0.7 ms of wire time.
"""
import os
import subprocess
import sys
import tempfile
from typing import List, Optional

from omnid.bench.runner import Results, Timing, register
from omnid.config import load_robot_config
from omnid.control.arm import ArmKinematics
from omnid.control.arm_controller import ArmController, Mode
from omnid.driver.arm import ArmDriver
from omnid.driver.gc_watch import GcWatch
from omnid.link.messages import DeltaPoll, DeltaTelemetry, DeviceKind
from omnid.link.poller import DELTA, DevicePoller, LinkRunner, PollerConfig
from omnid.link.serial_link import LinkConfig, SerialLink
from omnid.sim.firmware.runner import DeltaEmulator


@register({"pty_roundtrip_ms": "ms"})
def pty_roundtrip(timing: Timing) -> Results:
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
        raise RuntimeError("pty_roundtrip: no replies from the emulator to %d polls (%d time-outs)"
                           % (polls, timeouts))
    p50 = samples[len(samples) // 2] * 1e3
    p99 = samples[min(len(samples) - 1, int(0.99 * len(samples)))] * 1e3
    return {"pty_roundtrip_ms": {"p50": p50, "p99": p99, "unit": "ms", "polls": polls,
                                 "timeouts": timeouts, "max": samples[-1] * 1e3}}


@register({"node_loop_latency_ms": "ms"})
def node_loop_latency(timing: Timing) -> Results:
    """``node_loop_latency_ms``: inside the Delta node's tick, from the telemetry reply having been
    read and decoded (its last byte in) to the command's write having returned: the driver
    (to_state, ArmController.step in gravity compensation, to_delta_command), the encode and the
    write.  The node's own path: DevicePoller + ArmDriver on a SerialLink to the emulator on a
    pty, ticking at 100 Hz from a LinkRunner thread while a second thread drains the records as
    the node's publisher does (the rospy publish path is not in the loop).  The emulator runs in
    its own process (``omnid emulate``), as sim_node does for the nodes."""
    import queue
    import time

    ticks = max(50, min(3000, timing.batches * 5))
    cfg = load_robot_config()
    records = queue.Queue()  # type: queue.Queue
    driver = ArmDriver(cfg, ArmController(ArmKinematics(cfg.delta, cfg.masses), cfg.control),
                       snapshot_every=100)  # as delta_node: a snapshot every second
    samples = []  # type: List[float]
    with tempfile.TemporaryDirectory(prefix="omnid-bench-") as tmp:
        path = os.path.join(tmp, "omnid1", "delta")
        with _emulator_process(tmp, path):
            link = SerialLink(LinkConfig(port=path, address=0x10, kind=DeviceKind.DELTA))
            got = [None]  # type: List[Optional[float]]
            request, send = link.request, link.send

            def timed_request(*a, **kw):
                packet = request(*a, **kw)
                got[0] = time.perf_counter() if packet is not None else None
                return packet

            def timed_send(message):
                seq = send(message)
                if got[0] is not None:
                    samples.append(time.perf_counter() - got[0])
                    got[0] = None
                return seq

            link.request, link.send = timed_request, timed_send  # type: ignore[method-assign]
            poller = DevicePoller(link, DELTA, driver.command, PollerConfig(rate_hz=100.0),
                                  check=driver.check)
            switch = sys.getswitchinterval()
            sys.setswitchinterval(0.0005)  # as the nodes set it (omnid.nodes.common)
            gc_watch = GcWatch()
            gc_watch.settle()  # as the nodes do before their link starts
            try:
                _drain(driver, records, samples, ticks, poller, Mode)
            finally:
                sys.setswitchinterval(switch)
                gc_pause = gc_watch.max_pause
                gc_watch.close()
            mode = driver.controller.mode.value
    s = sorted(samples[:ticks])
    if not s:
        raise RuntimeError("node_loop_latency: no ticks (a reply then a command) within %.0f s"
                           % (ticks / 100.0 + 10.0))
    return {"node_loop_latency_ms": {"p50": s[len(s) // 2] * 1e3,
                                     "p99": s[min(len(s) - 1, int(0.99 * len(s)))] * 1e3,
                                     "unit": "ms", "ticks": len(s), "max": s[-1] * 1e3,
                                     "mode": mode, "gc_pause_max_ms": gc_pause * 1e3}}


def _drain(driver, records, samples, ticks, poller, Mode) -> None:
    """Run the node's loop thread; drain its records as the publisher thread does."""
    import queue
    import time

    with LinkRunner(poller, on_report=lambda _: records.put_nowait(driver.last)):  # as the node
        deadline = time.monotonic() + 10.0
        while driver.last is None or driver.last.telemetry is None:
            if time.monotonic() > deadline:
                raise RuntimeError("no telemetry from the emulator within 10 s")
            try:
                records.get(timeout=1.0)
            except queue.Empty:
                pass
        driver.request(Mode.GRAVITY_COMP).wait(1.0)
        del samples[:]
        deadline = time.monotonic() + ticks / 100.0 + 10.0
        while len(samples) < ticks and time.monotonic() < deadline:
            try:
                records.get(timeout=1.0)
            except queue.Empty:
                pass


class _emulator_process:
    """``python -m omnid emulate`` serving one Delta under ``tmp`` until the block ends."""

    def __init__(self, tmp: str, path: str) -> None:
        self.tmp, self.path = tmp, path
        self.proc = None  # type: Optional[subprocess.Popen]

    def __enter__(self) -> "_emulator_process":
        import time
        src = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        env = dict(os.environ, PYTHONPATH=src + os.pathsep + os.environ.get("PYTHONPATH", ""))
        self.proc = subprocess.Popen([sys.executable, "-m", "omnid", "emulate", "--dir", self.tmp,
                                      "--robot", "omnid1", "--devices", "delta"], env=env,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        deadline = time.monotonic() + 10.0
        while not os.path.exists(self.path):
            if self.proc.poll() is not None or time.monotonic() > deadline:
                stderr = self.proc.stderr
                self.__exit__()
                raise RuntimeError("the emulator did not come up: %s" % (
                    stderr.read().decode(errors="replace") if stderr is not None else ""))
            time.sleep(0.02)  # polling for the link to appear; bounded by the deadline
        return self

    def __exit__(self, *exc: object) -> None:
        import signal
        if self.proc is not None and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(5.0)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5.0)
