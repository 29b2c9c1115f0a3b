"""The SEA scenarios of the paper's "SEA Performance": a blocked proximal link, torque commands.

Both run the Delta firmware emulator itself (its 800 Hz torque loop, its encoder quantisation,
its saturation) in virtual time with the proximal links blocked, commanding through the real
protocol frames once per firmware tick, and read the spring torque the firmware reports.

- ``sea_step``: a 5 Nm step; the settling time to within 2 % of the step (paper: under 0.1 s).
- ``sea_freq``: +-1 Nm sinusoids about 5 Nm, swept in frequency; gain and phase at each frequency
  by correlation over whole periods, and the -3 dB bandwidth (paper: between 20 and 30 Hz).
"""
import math
from typing import Any, Dict, List, Sequence

from omnid.link.codec import CobsCrcCodec
from omnid.link.messages import CommandFlags, DeltaCommand, DeltaMode
from omnid.sim.firmware.core import LOOP_HZ
from omnid.sim.firmware.delta import HOME_THETA, DeltaFirmware
from omnid.sim.firmware.plants import BlockedJoints

_CODEC = CobsCrcCodec()


class _Bench:
    """A blocked-joint SEA driven frame by frame at the firmware's own rate."""

    def __init__(self) -> None:
        self.fw = DeltaFirmware(plant=BlockedJoints((HOME_THETA,) * 3))
        self.tick = 0
        self.seq = 0

    def command(self, torque: float) -> None:
        frame = _CODEC.encode(self.fw.address, self.seq,
                              DeltaCommand(DeltaMode.TORQUE, (torque, torque, torque),
                                           CommandFlags.RELEASE_BRAKES))
        self.seq = (self.seq + 1) & 0xFFFF
        self.fw.receive(frame, self.tick)

    def advance(self) -> float:
        """One firmware tick; the spring torque of joint 1 (Nm) afterwards."""
        self.tick += 1
        self.fw.advance_to(self.tick)
        return float(self.fw.spring_torques()[0])


def sea_step(step: float = 5.0, duration: float = 0.3) -> Dict[str, Any]:
    bench = _Bench()
    bench.command(0.0)
    for _ in range(40):
        bench.advance()
    trace = []  # type: List[float]
    for _ in range(int(duration * LOOP_HZ)):
        bench.command(step)
        trace.append(bench.advance())
    band = 0.02 * step
    settled_at = 0
    for i, tau in enumerate(trace):
        if abs(tau - step) > band:
            settled_at = i + 1
    overshoot = max(trace) - step
    settling = settled_at / float(LOOP_HZ)
    return {"settling_time_s": settling, "overshoot_Nm": overshoot,
            "final_torque_Nm": trace[-1], "step_Nm": step, "band_Nm": band,
            "dt_s": 1.0 / float(LOOP_HZ), "trace_Nm": trace,
            "claims": {"settles_under_0_1_s": settling < 0.1,  # the paper
                       "on_target": abs(trace[-1] - step) < 0.01}}  # its 0.01 Nm precision


def sea_freq(frequencies: Sequence[float] = (1, 2, 5, 10, 15, 20, 25, 30, 40, 60),
             offset: float = 5.0, amplitude: float = 1.0) -> Dict[str, Any]:
    gains, phases = [], []
    for f in frequencies:
        bench = _Bench()
        periods = max(3, int(math.ceil(0.5 * f)))      # settle for a while, then measure
        n_settle = int(round(periods * LOOP_HZ / f))
        n_measure = int(round(periods * LOOP_HZ / f))
        s = c = 0.0
        for i in range(n_settle + n_measure):
            t = i / float(LOOP_HZ)
            bench.command(offset + amplitude * math.sin(2 * math.pi * f * t))
            tau = bench.advance()
            if i >= n_settle:
                w = 2 * math.pi * f * (i + 1) / float(LOOP_HZ)
                s += (tau - offset) * math.sin(w)
                c += (tau - offset) * math.cos(w)
        s, c = 2 * s / n_measure, 2 * c / n_measure
        gains.append(math.hypot(s, c) / amplitude)
        phases.append(math.degrees(math.atan2(c, s)))
    bandwidth = None
    for (f0, g0), (f1, g1) in zip(zip(frequencies, gains), zip(frequencies[1:], gains[1:])):
        target = 1.0 / math.sqrt(2.0)
        if g0 >= target > g1:  # interpolate in log frequency
            a = (g0 - target) / (g0 - g1)
            bandwidth = math.exp(math.log(f0) + a * (math.log(f1) - math.log(f0)))
            break
    return {"bandwidth_hz": bandwidth, "frequencies_hz": list(frequencies), "gain": gains,
            "phase_deg": phases,
            "claims": {"bandwidth_20_to_30_hz": bandwidth is not None
                       and 20.0 <= bandwidth <= 30.0}}  # the paper
