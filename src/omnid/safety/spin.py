"""The spin guard: a base turning the payload, the one thing guiding never makes it do.

In a float mode the arm holds the payload weightless and the base follows it: a person turns the
payload and the base's yaw PD catches up.  The gimbal's bearings carry friction, so a base that
turns *faster than the payload, in the payload's direction* drags the payload round with it —
a spin that feeds itself.  Measured (issue 16) under the paper's recentering law with the wrists
docked off their bases' yaw (random_payload seeds 1 and 7, ``recenter.keep_start_yaw`` false):
the bases turn at omega_max towards alpha_z = 0 and the weightless payload turns with them, the
base leading it by over 2 deg/s for 4.1-4.2 s; pvc_float's and release_each's guided turns make
the same signal for at most 0.26 s.

At this grasp the robot sees its base's yaw rate (the wheels' odometry, omega_b) and its gimbal's
yaw alpha_z (the payload's yaw relative to the base).  The payload turns at omega_p = omega_b +
d(alpha_z)/dt; the base *leads* it by ``-d(alpha_z)/dt * sign(omega_p)`` (positive: the base turns
further than the payload, in the payload's direction; while a person turns it and the base
follows, the payload leads and this is negative).  The guard calls it a spin when, for
``persist`` s without a break, the payload turns at least ``min_rate``, the base leads it by
at least ``min_lead`` (both low-passed over ``smoothing`` s), and the payload never slows below
``keep`` of the fastest it turned since: the base's friction speeds it up or keeps it turning.
(A person stopping a fast turn also has the base lead, catching up, for as long as its yaw PD
lags, 1.5 s after a 180 deg turn in 6 s; but the payload slows as they stop it.)  Then the mode holds (a fault on
the stop latch, as for the other guards; the team's when coupled).  A base turning under a still
payload (recentering doing its job) is not one; neither is a payload coasting round after a
push while its base follows.
"""
import math
from dataclasses import dataclass
from typing import Optional

from omnid.errors import OmnidError
from omnid.snapshot import decode, encode, positional


@dataclass(frozen=True)
class SpinConfig:
    enabled: bool = True
    min_rate: float = 0.0087   # rad/s (0.5 deg/s): the payload turns at least this
    min_lead: float = 0.0349   # rad/s (2 deg/s): the base turns faster than it by at least this
    persist: float = 1.5       # s of both without a break
    keep: float = 0.8          # fraction of its fastest turn since that the payload keeps
    smoothing: float = 0.3     # s, the rates' low-pass time constant

    def __post_init__(self) -> None:
        for name in ("min_rate", "min_lead", "persist", "smoothing"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise SpinError("%s: expected a positive number, got %r" % (name, v))
        if not (isinstance(self.keep, (int, float)) and 0.0 < self.keep <= 1.0):
            raise SpinError("keep: expected a fraction in (0, 1], got %r" % (self.keep,))


class SpinError(OmnidError):
    """A spin guard configured with a value that cannot work."""


@dataclass(frozen=True)
class Spin:
    """A detected spin: since and detected_at (s), the payload's turn over it (rad), its rate and
    the base's lead at the detection (rad/s)."""

    since: float
    detected_at: float
    turned: float
    rate: float
    lead: float

    def reason(self) -> str:
        return ("spin guard: the base turned the payload %.1f deg in %.1f s, turning %.1f deg/s "
                "faster than it (the base's yaw dragging the payload through the gimbal's "
                "friction; a person turning it leads the base)"
                % (math.degrees(abs(self.turned)), self.detected_at - self.since,
                   math.degrees(self.lead)))


positional(Spin)  # (a snapshot writes it as a list)


@dataclass
class SpinState:
    """The spin guard's state: the last tick's time (s) and gimbal yaw (rad), the low-passed
    rates (rad/s: d(alpha_z)/dt, the base's omega_b), when the run began (s), the payload's turn
    over it (rad), its fastest rate since (rad/s), and the spin once found."""

    last_t: Optional[float] = None
    last_yaw: float = 0.0
    yaw_rate: float = 0.0
    base_rate: float = 0.0
    since: Optional[float] = None
    turned: float = 0.0
    peak: float = 0.0
    found: Optional[Spin] = None


class SpinGuard:
    """``step(t, base_rate, gimbal_yaw)`` per float tick (base_rate: the base's yaw rate, rad/s,
    from its odometry; gimbal_yaw: alpha_z, rad): the Spin once detected (and on every later tick
    until ``reset``), else None.  State: ``state`` (SpinState)."""

    def __init__(self, config: SpinConfig = SpinConfig()) -> None:
        self.config = config
        self.reset()

    def reset(self) -> None:
        self.state = SpinState()

    @property
    def found(self) -> Optional[Spin]:
        return self.state.found

    def snapshot(self) -> dict:
        return encode(self.state)

    def restore(self, state: dict) -> None:
        """snapshot()'s dict back; SnapshotError (naming the key; nothing changed) when it is not
        one."""
        self.state = decode(SpinState, state, "spin guard state")

    def step(self, t: float, base_rate: float, gimbal_yaw: float) -> Optional[Spin]:
        c, s = self.config, self.state
        if s.found is not None:
            return s.found
        last = s.last_t
        s.last_t, yaw, s.last_yaw = t, s.last_yaw, float(gimbal_yaw)
        if last is None or not t > last:
            s.base_rate = float(base_rate)
            return None
        dt = t - last
        a = min(1.0, dt / c.smoothing)
        raw = math.remainder(float(gimbal_yaw) - yaw, 2.0 * math.pi) / dt
        s.yaw_rate += a * (raw - s.yaw_rate)
        s.base_rate += a * (float(base_rate) - s.base_rate)
        rate = s.base_rate + s.yaw_rate  # the payload's, over the ground
        lead = -s.yaw_rate * math.copysign(1.0, rate)
        if abs(rate) < c.min_rate or lead < c.min_lead:
            s.since, s.turned = None, 0.0
            return None
        if s.since is None or abs(rate) < c.keep * s.peak:  # (again: it slowed)
            s.since, s.turned, s.peak = last, 0.0, abs(rate)
        s.peak = max(s.peak, abs(rate))
        s.turned += rate * dt
        if t - s.since >= c.persist:
            s.found = Spin(s.since, t, s.turned, rate, lead)
        return s.found
