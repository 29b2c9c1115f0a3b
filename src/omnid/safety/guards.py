"""The oscillation observer: a sustained oscillation of the wrist (a gain too high, a stiff
contact) detected within a few periods, with its frequency and amplitude.

Per axis, the signal (the wrist velocity, m/s) is cut into half-periods at its zero crossings.
An oscillation is ``periods`` full periods in a row whose half-periods each reach
``min_amplitude`` at their peak and last between 1 / (2 f_max) and 1 / (2 f_min) s, each within
``regularity`` of the median of the run: a regular, growing or sustained swing.  Guiding by hand
is neither regular nor repeated: a push, a pause, a push in another direction.
"""
from dataclasses import dataclass, field
from typing import List, Optional, Sequence, Tuple

from omnid.snapshot import decode, encode, positional


@dataclass(frozen=True)
class OscillationConfig:
    enabled: bool = True
    min_amplitude: float = 0.01   # m/s at each half-period's peak
    f_min: float = 0.5            # Hz
    f_max: float = 50.0           # Hz (the 100 Hz loop's Nyquist: a tick-by-tick flip)
    periods: int = 3
    regularity: float = 0.3       # fraction: each half-period within this of the median


@dataclass(frozen=True)
class Oscillation:
    axis: int
    frequency: float  # Hz
    amplitude: float  # m/s (the smallest peak of the run)
    detected_at: float  # s

    def reason(self) -> str:
        return ("a sustained oscillation of the wrist along %s: %.1f Hz, %.0f mm/s peak"
                % ("xyz"[self.axis], self.frequency, 1e3 * self.amplitude))


positional(Oscillation)  # (a snapshot writes it as a list)


@positional
@dataclass
class AxisState:
    """One axis's half-period in progress: its sign (-1, 0 before the first motion, 1), when it
    began (s), its peak (m/s), and the half-periods before it (duration s, peak m/s)."""

    sign: int = field(default=0, metadata={"low": -1, "high": 1})
    start: Optional[float] = None
    peak: float = 0.0
    halves: List[Tuple[float, float]] = field(default_factory=list)


@dataclass
class OscillationState:
    """The observer's state: the three axes', the oscillation once found."""

    axes: List[AxisState] = field(default_factory=lambda: [AxisState() for _ in range(3)],
                                  metadata={"n": 3})
    found: Optional[Oscillation] = None


class OscillationObserver:
    """``step(t, v)`` per tick with the wrist velocity (3,) m/s; the Oscillation once detected
    (then every later tick until ``reset``), else None.  State: ``state`` (OscillationState)."""

    def __init__(self, config: OscillationConfig = OscillationConfig()) -> None:
        self.config = config
        self.reset()

    def reset(self) -> None:
        self.state = OscillationState()

    @property
    def found(self) -> Optional[Oscillation]:
        return self.state.found

    def snapshot(self) -> dict:
        """The observer's state as JSON-serialisable lists (a controller's snapshot carries it)."""
        return encode(self.state)

    def restore(self, state: dict) -> None:
        """snapshot()'s dict back; SnapshotError (naming the key; nothing changed) when it is not
        one."""
        self.state = decode(OscillationState, state, "oscillation observer state")

    def step(self, t: float, velocity: Sequence[float]) -> Optional[Oscillation]:
        c, s = self.config, self.state
        if s.found is not None:
            return s.found
        for k, (axis, v) in enumerate(zip(s.axes, velocity)):
            v = float(v)
            sign = 1 if v > 0 else (-1 if v < 0 else 0)
            if sign == 0:
                continue
            if axis.sign == 0:
                axis.sign, axis.start, axis.peak = sign, t, abs(v)
                continue
            if sign == axis.sign:
                axis.peak = max(axis.peak, abs(v))
                continue
            # a zero crossing: the half-period that just ended
            axis.halves.append((t - axis.start, axis.peak))  # type: ignore[operator]
            axis.sign, axis.start, axis.peak = sign, t, abs(v)
            run = axis.halves[-2 * c.periods:]
            axis.halves = run
            if len(run) < 2 * c.periods:
                continue
            durations = sorted(d for d, _ in run)
            median = durations[len(durations) // 2]
            lo, hi = 0.5 / c.f_max, 0.5 / c.f_min
            if all(p >= c.min_amplitude and lo <= d <= hi
                   and abs(d - median) <= c.regularity * median for d, p in run):
                s.found = Oscillation(k, 0.5 / (sum(d for d, _ in run) / len(run)),
                                      min(p for _, p in run), t)
                return s.found
        return None
