"""Start-up measurements: average a wrist quantity over a window while the arm is still.

A float mode starts in hold: the springs carry the load while the robot averages the wrist force
it measures (and its height).  The window restarts whenever the arm moves or the reading jumps,
and after ``timeout`` seconds without a clean window the start-up is refused with the reason.
"""
import math
from dataclasses import dataclass
from typing import Optional, Sequence, Tuple

from omnid.control.recenter import SnapshotReader, snapshot_number, snapshot_vector
from omnid.errors import OmnidError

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

    def __post_init__(self) -> None:
        for name in ("window", "timeout", "max_speed", "max_spread"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise StartupError("StartupConfig.%s: expected a positive number, got %r" % (name, v))
        if self.timeout < self.window:
            raise StartupError("StartupConfig.timeout: expected at least the window (%r), got %r"
                               % (self.window, self.timeout))


@dataclass(frozen=True)
class StartupResult:
    force: Vec3      # mean wrist force (N) the arm applies to the payload
    height: float    # mean wrist z (m)
    samples: int


class StartupAverager:
    """Feed one sample per tick; ``done`` holds the result, ``refused`` the reason."""

    def __init__(self, config: StartupConfig) -> None:
        self.config = config
        self.reset(0.0)

    def reset(self, t: float) -> None:
        self.started = t
        self._window_start = None  # type: Optional[float]
        self._sum = [0.0, 0.0, 0.0, 0.0]
        self._n = 0
        self.restarts = 0
        self.done = None  # type: Optional[StartupResult]
        self.refused = ""

    def _restart(self, t: float) -> None:
        self._window_start = t
        self._sum = [0.0, 0.0, 0.0, 0.0]
        self._n = 0
        self.restarts += 1

    def add(self, t: float, force: Sequence[float], height: float, speed: float) -> None:
        if self.done is not None or self.refused:
            return
        cfg = self.config
        if t - self.started > cfg.timeout:
            self.refused = ("start-up refused: no still, steady %.2f s window within %.1f s (arm "
                            "moving or reading implausible; %d restarts)"
                            % (cfg.window, cfg.timeout, self.restarts))
            return
        if self._window_start is None:
            self._window_start = t
        still = speed <= cfg.max_speed
        steady = True
        if self._n:
            mean = [s / self._n for s in self._sum[:3]]
            spread = math.sqrt(sum((f - m) ** 2 for f, m in zip(force, mean)))
            steady = spread <= cfg.max_spread
        if not (still and steady):
            self._restart(t)
            return
        for i in range(3):
            self._sum[i] += force[i]
        self._sum[3] += height
        self._n += 1
        if t - self._window_start >= cfg.window and self._n >= 2:
            n = self._n
            self.done = StartupResult((self._sum[0] / n, self._sum[1] / n, self._sum[2] / n),
                                      self._sum[3] / n, n)

    # -- snapshots (a replay starts from one; adding them changed nothing above) ----------------
    _STATE_KEYS = ("started", "window_start", "sum", "n", "restarts", "done", "refused")

    def snapshot(self) -> dict:
        """The whole state as a JSON-serialisable dict (``done``: None or its force, height and
        samples); ``restore()`` on an averager of the same config makes it continue exactly."""
        done = self.done
        return {"started": snapshot_number(self.started),
                "window_start": snapshot_number(self._window_start),
                "sum": snapshot_vector(self._sum), "n": int(self._n),
                "restarts": int(self.restarts),
                "done": None if done is None else {"force": snapshot_vector(done.force),
                                                   "height": float(done.height),
                                                   "samples": int(done.samples)},
                "refused": self.refused}

    def restore(self, state: dict) -> None:
        """Take the state of ``snapshot()``'s dict.  SnapshotError (naming the key) on a dict that
        is not one, and then nothing has changed."""
        owner = "StartupAverager.restore"
        r = SnapshotReader(owner, state, self._STATE_KEYS)
        started = r.number("started")
        window_start = r.number("window_start", optional=True)
        sums = list(r.vector("sum", n=4))  # type: ignore[arg-type]
        n, restarts = r.integer("n"), r.integer("restarts")
        refused = r.text("refused")
        done = None
        if state["done"] is not None:
            d = SnapshotReader(owner + ": key 'done'", r.part("done"),
                               ("force", "height", "samples"))
            done = StartupResult(d.vector("force"), d.number("height"),  # type: ignore[arg-type]
                                 d.integer("samples", low=1))
        self.started = started
        self._window_start = window_start
        self._sum = sums
        self._n = n
        self.restarts = restarts
        self.done = done
        self.refused = refused
