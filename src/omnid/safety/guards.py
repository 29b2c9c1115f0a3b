"""The oscillation observer: a sustained oscillation of the wrist (a gain too high, a stiff
contact) detected within a few periods, with its frequency and amplitude.

Per axis, the signal (the wrist velocity, m/s) is cut into half-periods at its zero crossings.
An oscillation is ``periods`` full periods in a row whose half-periods each reach
``min_amplitude`` at their peak and last between 1 / (2 f_max) and 1 / (2 f_min) s, each within
``regularity`` of the median of the run: a regular, growing or sustained swing.  Guiding by hand
is neither regular nor repeated: a push, a pause, a push in another direction.
"""
import math
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple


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


class _Axis:
    def __init__(self) -> None:
        self.sign = 0
        self.start = None  # type: Optional[float]
        self.peak = 0.0
        self.halves = []  # type: List[Tuple[float, float]]  # (duration s, peak m/s)


class OscillationObserver:
    """``step(t, v)`` per tick with the wrist velocity (3,) m/s; the Oscillation once detected
    (then every later tick until ``reset``), else None."""

    def __init__(self, config: OscillationConfig = OscillationConfig()) -> None:
        self.config = config
        self._axes = [_Axis(), _Axis(), _Axis()]
        self.found = None  # type: Optional[Oscillation]

    def reset(self) -> None:
        self._axes = [_Axis(), _Axis(), _Axis()]
        self.found = None

    def snapshot(self) -> dict:
        """The observer's state as JSON-serialisable lists (a controller's snapshot carries it)."""
        return {"axes": [[a.sign, a.start, a.peak, [list(h) for h in a.halves]]
                         for a in self._axes],
                "found": None if self.found is None else [
                    self.found.axis, self.found.frequency, self.found.amplitude,
                    self.found.detected_at]}

    def restore(self, state: dict) -> None:
        """snapshot()'s dict back; ValueError (nothing changed) when it is not one."""
        try:
            axes = []
            for sign, start, peak, halves in state["axes"]:
                a = _Axis()
                a.sign, a.start, a.peak = int(sign), None if start is None else float(start), \
                    float(peak)
                a.halves = [(float(d), float(p)) for d, p in halves]
                axes.append(a)
            found = state["found"]
            found = None if found is None else Oscillation(int(found[0]), float(found[1]),
                                                           float(found[2]), float(found[3]))
            if len(axes) != 3:
                raise ValueError("expected 3 axes")
            nums = [x for a in axes for x in ([a.peak] + ([a.start] if a.start is not None
                                                          else []) + [y for h in a.halves
                                                                      for y in h])]
            if found is not None:
                nums += [found.frequency, found.amplitude, found.detected_at]
            if not all(math.isfinite(x) for x in nums) or any(a.sign not in (-1, 0, 1)
                                                               for a in axes):
                raise ValueError("expected finite numbers and signs in -1, 0, 1")
        except (KeyError, TypeError, ValueError) as e:
            raise ValueError("oscillation observer state: %s" % e)
        self._axes, self.found = axes, found

    def step(self, t: float, velocity: Sequence[float]) -> Optional[Oscillation]:
        if self.found is not None:
            return self.found
        c = self.config
        for k, (axis, v) in enumerate(zip(self._axes, velocity)):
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
                self.found = Oscillation(k, 0.5 / (sum(d for d, _ in run) / len(run)),
                                         min(p for _, p in run), t)
                return self.found
        return None
