"""Start-up measurements: average a wrist quantity over a window while the arm is still.

A float mode starts in hold: the springs carry the load while the robot averages the wrist force
it measures (and its height).  The window restarts whenever the arm moves or the reading jumps,
and after ``timeout`` seconds without a clean window the start-up is refused with the reason.

The stroke (``stroke`` > 0 m): a still window reads the load plus whatever the wrist's friction
holds -- after a set-down, up to its stiction (about 1 N), which the float would then keep as
an error of its support and a one-sided deadband.  So after the window the arm servoes its
wrist about the window's force up by ``stroke`` and back, z0 + stroke (1 - cos(2 pi t / T)) / 2,
twice over (``stroke_period`` T each, at rest at both ends of each) --
a servo of ``stroke_bandwidth`` Hz and ``stroke_damping_ratio`` on the mass the window weighed
(the load's weight over g plus the arm's moving mass), so a bare arm and a payload's share move
alike -- and averages the force it measures over the second period: the payload's momentum is
the same at both ends of it, and the friction, which the first period left sliding downward
whatever the set-down had left it holding, turns at the top as it turns at the start and slides
one way on the way up and the other way on the way down, so the mean is the load without
either.  A wrist that falls
``stroke_max_error`` m behind the stroke (a hand on the payload, another robot's motion) keeps
the still window's reading, with a note (``stroke_note``).
"""
import math
from dataclasses import dataclass, field
from typing import List, Optional, Sequence, Tuple

from omnid.errors import OmnidError
from omnid.snapshot import decode, encode, older

Vec3 = Tuple[float, float, float]


class StartupError(OmnidError):
    """A start-up configuration that cannot work."""


@dataclass(frozen=True)
class StartupConfig:
    """window (s) to average over; timeout (s) before refusing; max_speed (m/s) of the wrist
    counted as still; max_spread (N) of the force about its running mean counted as steady."""

    window: float = 0.5
    timeout: float = 3.0
    max_speed: float = 0.01
    max_spread: float = 3.0
    stroke: float = 0.0  # m; 0: the still window alone (the paper's start-up)
    stroke_period: float = 0.8
    stroke_bandwidth: float = 2.5
    stroke_damping_ratio: float = 0.7
    stroke_max_error: float = 0.005

    def __post_init__(self) -> None:
        for name in ("window", "timeout", "max_speed", "max_spread", "stroke_period",
                     "stroke_bandwidth", "stroke_damping_ratio", "stroke_max_error"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise StartupError("StartupConfig.%s: expected a positive number, got %r" % (name, v))
        if not (isinstance(self.stroke, (int, float)) and math.isfinite(self.stroke)
                and 0.0 <= self.stroke <= 0.01):
            raise StartupError("StartupConfig.stroke: expected a number within [0, 0.01] m, got %r"
                               % (self.stroke,))
        if self.timeout < self.window:
            raise StartupError("StartupConfig.timeout: expected at least the window (%r), got %r"
                               % (self.window, self.timeout))


@dataclass(frozen=True)
class StartupResult:
    force: Vec3      # mean wrist force (N) the arm applies to the payload
    height: float    # mean wrist z (m)
    samples: int = field(metadata={"low": 1})


@dataclass
class StrokeState:
    """The stroke once the still window is done: its start t (s) and wrist x0 (m) (None before
    its first tick), the window's result, the sums of force (3, N) and height (m) over its
    second period and their count."""

    t0: Optional[float]
    x0: Optional[List[float]] = field(metadata={"n": 3})
    window: StartupResult
    sum: List[float] = field(metadata={"n": 4})
    n: int


@dataclass
class StartupState:
    """The averager's state: when it started (s), the still window's start (s), sums of force
    (3, N) and height (m) and their count, the windows restarted, the result or the refusal, the
    stroke while it runs (None outside it), the stroke's note."""

    started: float = 0.0
    window_start: Optional[float] = None
    sum: List[float] = field(default_factory=lambda: [0.0, 0.0, 0.0, 0.0], metadata={"n": 4})
    n: int = 0
    restarts: int = 0
    done: Optional[StartupResult] = None
    refused: str = ""
    stroke: Optional[StrokeState] = field(default=None, metadata=older())
    stroke_note: str = field(default="", metadata=older())


class StartupAverager:
    """Feed one sample per tick; ``done`` holds the result, ``refused`` the reason.  State:
    ``state`` (StartupState)."""

    def __init__(self, config: StartupConfig) -> None:
        self.config = config
        self.reset(0.0)

    def reset(self, t: float) -> None:
        self.state = StartupState(started=t)

    @property
    def done(self) -> Optional[StartupResult]:
        return self.state.done

    @property
    def refused(self) -> str:
        return self.state.refused

    @property
    def restarts(self) -> int:
        return self.state.restarts

    @property
    def stroke_note(self) -> str:
        return self.state.stroke_note

    @property
    def stroking(self) -> bool:
        """The still window is done and the stroke runs: call ``stroke()`` each tick."""
        return self.state.stroke is not None

    @property
    def stroke_begun(self) -> bool:
        """The stroke has had its first tick (``stroke()`` called)."""
        return self.state.stroke is not None and self.state.stroke.x0 is not None

    @property
    def stroke_force(self) -> Vec3:
        """The still window's mean force (N): the stroke's feed-forward."""
        assert self.state.stroke is not None
        return self.state.stroke.window.force

    def stroke(self, t: float, force: Sequence[float], x: Sequence[float],
               xdot: Sequence[float], mass: float) -> Optional[Vec3]:
        """One tick of the stroke with the measured force (N), the wrist's position (m) and
        velocity (m/s) and the mass it moves (kg): the servo force (N) to add to
        ``stroke_force``, or None when the stroke is over (``done`` holds the result then)."""
        s = self.state
        st = s.stroke
        if st is None:
            return None
        cfg = self.config
        t0 = st.t0
        if st.x0 is None or t0 is None:  # (its first tick)
            t0 = st.t0 = t
            st.x0 = [float(v) for v in x]
        phase = (t - t0) / cfg.stroke_period
        if phase >= 2.0:
            n = st.n
            sums = st.sum
            s.done = StartupResult((sums[0] / n, sums[1] / n, sums[2] / n), sums[3] / n, n) \
                if n >= 2 else st.window
            s.stroke = None
            return None
        w = 2.0 * math.pi / cfg.stroke_period
        x0 = st.x0
        target = (x0[0], x0[1], x0[2] + 0.5 * cfg.stroke * (1.0 - math.cos(2.0 * math.pi * phase)))
        v_target = (0.0, 0.0, 0.5 * cfg.stroke * w * math.sin(2.0 * math.pi * phase))
        error = math.sqrt(sum((a - b) ** 2 for a, b in zip(target, x)))
        if error > cfg.stroke_max_error:
            s.stroke_note = ("start-up stroke abandoned: the wrist %.1f mm off its path (a "
                             "hand on the payload?); the still reading kept, with the "
                             "friction it holds" % (1000.0 * error))
            s.done = st.window
            s.stroke = None
            return None
        if phase >= 1.0:
            sums = st.sum
            for j in range(3):
                sums[j] += float(force[j])
            sums[3] += float(x[2])
            st.n += 1
        wn = 2.0 * math.pi * cfg.stroke_bandwidth
        k, d = wn * wn * mass, 2.0 * cfg.stroke_damping_ratio * wn * mass
        return (k * (target[0] - x[0]) - d * xdot[0], k * (target[1] - x[1]) - d * xdot[1],
                k * (target[2] - x[2]) + d * (v_target[2] - xdot[2]))

    def _restart(self, t: float) -> None:
        st = self.state
        st.window_start = t
        st.sum = [0.0, 0.0, 0.0, 0.0]
        st.n = 0
        st.restarts += 1

    def add(self, t: float, force: Sequence[float], height: float, speed: float) -> None:
        st = self.state
        if st.done is not None or st.refused or st.stroke is not None:
            return
        cfg = self.config
        if t - st.started > cfg.timeout:
            st.refused = ("start-up refused: no still, steady %.2f s window within %.1f s (arm "
                          "moving or reading implausible; %d restarts)"
                          % (cfg.window, cfg.timeout, st.restarts))
            return
        if st.window_start is None:
            st.window_start = t
        still = speed <= cfg.max_speed
        steady = True
        if st.n:
            mean = [v / st.n for v in st.sum[:3]]
            spread = math.sqrt(sum((f - m) ** 2 for f, m in zip(force, mean)))
            steady = spread <= cfg.max_spread
        if not (still and steady):
            self._restart(t)
            return
        for i in range(3):
            st.sum[i] += force[i]
        st.sum[3] += height
        st.n += 1
        if t - st.window_start >= cfg.window and st.n >= 2:
            n = st.n
            result = StartupResult((st.sum[0] / n, st.sum[1] / n, st.sum[2] / n),
                                   st.sum[3] / n, n)
            if cfg.stroke > 0.0:
                st.stroke = StrokeState(None, None, result, [0.0, 0.0, 0.0, 0.0], 0)
            else:
                st.done = result

    # -- snapshots (a replay starts from one; adding them changed nothing above) ----------------
    def snapshot(self) -> dict:
        """The whole state as a JSON-serialisable dict (``done``: None or its force, height and
        samples); ``restore()`` on an averager of the same config makes it continue exactly."""
        return encode(self.state)

    def restore(self, state: dict) -> None:
        """Take the state of ``snapshot()``'s dict.  SnapshotError (naming the key) on a dict that
        is not one, and then nothing has changed."""
        self.state = decode(StartupState, state, "StartupAverager.restore")
