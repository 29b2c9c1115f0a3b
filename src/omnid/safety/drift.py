"""The drift guard: the signature of a model error in a float mode, and the error it points to.

A robot cannot see whether a person touches the payload.  What it can see, at its own grasp, is
the payload's velocity (the base's odometry plus the wrist's; ArmController.payload_velocity) and
whether its wrist force is the one the model asked for.  A payload file with its mass or centre of
mass wrong leaves the float with an unbalanced force or torque: after a re-orientation, a slow,
steady creep (the FZI cartesian_controllers' users' "sinking after re-orientation").  The guard
calls it a drift when, for ``persist`` s without a break, at this grasp:

- the payload moves slowly: a creep begins between ``min_speed`` and ``max_speed`` (a person
  guiding moves it faster; a payload at rest, or held in the friction's deadband, slower), and
  one under way may speed up past ``max_speed`` as long as it stays gentle (a runaway);
- steadily: its acceleration (over the last 0.2 s) under ``max_accel``, its direction within
  ``max_turn`` of where the creep began, and never slowing below ``keep`` of its speed then (a
  pushed payload coasting to rest slows; a creep from a model error does not);
- with the wrist force as modelled: the springs' force within ``force_tolerance`` of the one
  commanded (a stiff contact or a person leaning on the wrist would not be).

Then the mode holds (a fault on the stop latch, as for the other guards) and, once the held
springs have settled, ``estimate`` says what error the load the springs now carry points to:
this robot's vertical force against its share of the file's weight at this orientation, as a
centre-of-mass error along the payload's normal (the one re-orientation reveals: level, it moves
no share) or as a mass error.  One robot sees its own share only, so it gives both readings.
"""
import math
from dataclasses import dataclass, field
from typing import Optional, Sequence, Tuple, cast

from omnid.errors import OmnidError
from omnid.model.float_share import FloatShare
from omnid.model.payload import Body, Payload
from omnid.snapshot import decode, encode, older, positional


@dataclass(frozen=True)
class DriftConfig:
    enabled: bool = True
    min_speed: float = 0.003   # m/s
    max_speed: float = 0.05    # m/s
    max_accel: float = 0.05    # m/s^2
    max_turn: float = 45.0     # deg
    keep: float = 0.8          # fraction of the creep's starting speed it never falls below
    force_tolerance: float = 3.0  # N
    persist: float = 3.0       # s
    settle: float = 0.5        # s in hold before the estimate
    smoothing: float = 0.5     # s, the velocity's low-pass time constant

    def __post_init__(self) -> None:
        for name in ("min_speed", "max_speed", "max_accel", "max_turn", "force_tolerance",
                     "persist", "settle"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise DriftError("%s: expected a positive number, got %r" % (name, v))
        if not self.min_speed < self.max_speed:
            raise DriftError("min_speed: expected less than max_speed, got %r" % (self.min_speed,))
        if not 0.0 < self.keep <= 1.0:
            raise DriftError("keep: expected a fraction in (0, 1], got %r" % (self.keep,))


class DriftError(OmnidError):
    """A drift guard configured with a value that cannot work."""


@dataclass(frozen=True)
class Drift:
    """A detected creep: since (s), its distance (m) and speed (m/s) at the detection, its unit
    direction (base_link axes)."""

    since: float
    detected_at: float
    distance: float
    speed: float
    direction: Tuple[float, float, float]

    def reason(self) -> str:
        return ("drift guard: the payload crept %.0f mm at %.0f mm/s for %.1f s with the wrist "
                "force as modelled (a payload-file error, or a steady push)"
                % (1e3 * self.distance, 1e3 * self.speed, self.detected_at - self.since))


positional(Drift)  # (a snapshot writes it as a list)

Vec3 = Tuple[float, float, float]


@dataclass
class DriftState:
    """The drift guard's state: when the creep under way began (s), its starting velocity (m/s)
    and speed, the distance crept (m), the last tick's (t, filtered velocity), the acceleration's
    reference sample (t, velocity), the drift once found, the filtered velocity."""

    since: Optional[float] = None
    v0: Vec3 = (0.0, 0.0, 0.0)
    speed0: float = 0.0
    distance: float = 0.0
    last: Optional[Tuple[float, Vec3]] = None
    accel_ref: Optional[Tuple[float, Vec3]] = None
    found: Optional[Drift] = None
    filtered: Optional[Vec3] = field(default=None, metadata=older())  # (absent before smoothing)

    def check(self) -> str:
        if self.since is not None and not self.speed0 > 0:
            return "a creep under way needs its starting speed > 0"
        return ""


def _norm(v: Sequence[float]) -> float:
    # (per tick: written out for a 3-vector, the same sum in the same order)
    x, y, z = float(v[0]), float(v[1]), float(v[2])
    return math.sqrt(x * x + y * y + z * z)


class DriftGuard:
    """``step(t, v, force_error)`` per float tick (v: the payload's velocity at the grasp, m/s;
    force_error: |f_springs - f_commanded|, N): the Drift once detected (and on every later tick
    until ``reset``), else None."""

    def __init__(self, config: DriftConfig = DriftConfig()) -> None:
        self.config = config
        self._cos_turn = math.cos(math.radians(config.max_turn))
        self.reset()

    def reset(self) -> None:
        self.state = DriftState()

    @property
    def found(self) -> Optional[Drift]:
        return self.state.found

    def snapshot(self) -> dict:
        return encode(self.state)

    def restore(self, state: dict) -> None:
        """snapshot()'s dict back; SnapshotError (naming the key; nothing changed) when it is not
        one."""
        self.state = decode(DriftState, state, "drift guard state")

    def step(self, t: float, velocity: Sequence[float], force_error: float) -> Optional[Drift]:
        c, s = self.config, self.state
        if s.found is not None:
            return s.found
        raw = (float(velocity[0]), float(velocity[1]), float(velocity[2]))
        # the creep is what remains of the velocity over a second: a bounce on the springs or
        # the boundary band averages out, a model error's creep does not
        f = s.filtered
        if f is None or s.last is None or not t > s.last[0]:
            v = raw
        else:
            a = min(1.0, (t - s.last[0]) / c.smoothing)
            v = (f[0] + a * (raw[0] - f[0]), f[1] + a * (raw[1] - f[1]), f[2] + a * (raw[2] - f[2]))
        s.filtered = v
        speed = _norm(v)
        if s.last is not None and t > s.last[0]:
            if s.since is not None:
                s.distance += _norm(raw) * (t - s.last[0])
        s.last = (t, v)
        # the acceleration over the last 0.2 s (a reference sample kept at least that old)
        ref = s.accel_ref
        if ref is None or t - ref[0] > 0.4:
            s.accel_ref = ref = (t, v)
        accel = 0.0
        if t - ref[0] >= 0.2:
            accel = _norm([v[k] - ref[1][k] for k in range(3)]) / (t - ref[0])
            s.accel_ref = (t, v)
        # max_speed bounds where a creep may begin (a person guiding moves faster); one under
        # way that keeps speeding up gently past it is still one (an unattended runaway)
        if not (c.min_speed <= speed and (speed <= c.max_speed or s.since is not None)
                and accel <= c.max_accel and force_error <= c.force_tolerance):
            s.since = None
            return None
        if s.since is None or speed < c.keep * s.speed0 or sum(
                a * b for a, b in zip(v, s.v0)) < self._cos_turn * speed * s.speed0:
            self._start(t, v, speed)  # a creep begins here (or again: it turned or slowed)
            return None
        if t - s.since >= c.persist:
            s.found = Drift(s.since, t, s.distance, speed,
                               tuple(x / speed for x in v))  # type: ignore[arg-type]
            return s.found
        return None

    def _start(self, t: float, v: Tuple[float, float, float], speed: float) -> None:
        s = self.state
        s.since, s.v0, s.speed0, s.distance = t, v, speed, 0.0


def estimate(payload: Payload, index: int, alpha: Sequence[float],
             measured_z: float, step: float = 0.01) -> Tuple[float, float, float]:
    """(share_z N, COM error along the payload's normal m, mass error kg): robot ``index``'s share
    of the file's weight at gimbal angles ``alpha`` and the errors its measured vertical force
    ``measured_z`` (N, the held springs' beyond the arm's weight) points to, each read alone
    (the COM error: from the share's change for a COM moved by ``step`` m along the normal)."""
    share = FloatShare(payload, index)
    s0 = share.share(alpha)[0][2]
    b = payload.bodies[0]
    normal = (0.0, 0.0, 1.0)  # the payload frame's z
    moved_com = cast("Tuple[float, float, float]",
                     tuple(b.com[k] + step * normal[k] for k in range(3)))
    moved = Payload(payload.name, (Body(b.mass, moved_com, b.inertia),)
                    + tuple(payload.bodies[1:]), payload.grasps, payload.hinges)
    s1 = FloatShare(moved, index).share(alpha)[0][2]
    per_metre = (s1 - s0) / step
    com = (measured_z - s0) / per_metre if abs(per_metre) > 1e-6 else math.nan
    mass = (measured_z / s0 - 1.0) * payload.mass if abs(s0) > 1e-6 else math.nan
    return s0, com, mass
