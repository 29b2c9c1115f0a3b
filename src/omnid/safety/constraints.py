"""The constraint stack: payload velocity and kinetic energy -> a scaling in [0, 1] -> damping.

In the style of OpenPHRI's velocity and kinetic-energy constraints: each constraint gives a
scaling s in [0, 1] of the allowed payload velocity, the smallest applies.  A float mode is a
force controller, so the scaling is not applied to a velocity command: it becomes viscous wrist
damping that grows as s falls,

    b = (1 - s) b_max,    b_max = share headroom / v_max,

where ``headroom`` (N) is what the arm can still add to its force along -v within its limits
(the joint-torque limit less what supporting the payload takes: ArmController's capacity), so
that at v_max the damping force b_max v_max uses ``damping_share`` of that headroom.  The gravity support is
never scaled: only the damping is added on top of it.

b_max is also at most ``damping_rate`` times the mass the robot carries (its share of the
payload's weight / g; ``step``'s ``carried``).  Damping is a loop through the wrist velocity
estimate (filtered, sampled at the tick) and the torque ramp: over the team, b/m is the rate at
which the payload's speed falls, and once 1/(b/m) nears the loop's delay (tens of ms) the damping
overshoots and reverses the payload.  Vertically the arms have hundreds of N of headroom, so
b_max = headroom / v_max reached ~80/s: a payload shoved up was pulled down through its support,
fell, and coasted 9 cm below where the shove began.  0 leaves b_max uncapped (the law before).

- velocity: s_v = 1 below ``onset`` v_max, falling linearly to 0 at v_max;
- kinetic energy E = 1/2 m |v|^2 of the payload (its file's mass): s_E = 1 below onset^2 E_max,
  falling linearly in E to 0 at E_max, with E_max = 1/2 m v_max^2 unless configured (so for the
  payload's own mass the two agree; a configured E_max lower than that binds first).

A payload faster than v_max (1 + ``stop_margin``) for ``stop_after`` s without coming down (by
FALLING from its peak: each time it does, the time starts again) is more than the damping holds
off: a stop, with the reason.  (A push the damping does hold off overshoots while the bases catch
up with the payload, and then comes down: no stop.)  ``steady_speed`` says what speed a steady push of F newtons
settles at: F = b(v) v, solved for v, for the test's stated margins.
"""
import math
from dataclasses import dataclass, field
from typing import List, Optional, Sequence, Tuple

from omnid.errors import OmnidError
from omnid.snapshot import decode, encode, older
from omnid.validate import check_config

FALLING = 0.01
"""m/s: a speed this far below its peak over the stop's bound is coming down."""

OVER_CAP = 5.0
"""stop_after's: over the bound this long in a row is a stop even while it keeps coming down in
ripples (a noisy speed that falls FALLING below each new peak would otherwise never stop)."""

REDUCED_SPEED = 0.25
"""m/s: ISO 10218-1's reduced speed for hand guiding, the default payload speed limit."""


class ConstraintError(OmnidError):
    """A constraint configured with a value that cannot bound anything."""


@dataclass(frozen=True)
class SpeedLimits:
    """enabled: the float modes run the stack; max_speed (m/s); onset (fraction of it where
    damping starts); max_energy (J, 0: half the payload's mass times max_speed squared);
    stop_margin (fraction above max_speed that is a stop once it lasts stop_after s);
    damping_share: the fraction of the arm's force headroom (along the payload's velocity) the
    damping may take at max_speed, the rest kept for the support's own margins (the boundary
    spring, a payload heavier than its file within the mass tolerance); damping_rate (1/s, 0:
    none): the damping's cap per kg the robot carries, b_max <= damping_rate m."""

    enabled: bool = True
    max_speed: float = REDUCED_SPEED
    onset: float = 0.6
    max_energy: float = 0.0
    stop_margin: float = 0.2
    stop_after: float = 0.1
    damping_share: float = 1.0
    damping_rate: float = 0.0

    RULES = {"max_speed": "> 0", "onset": "[0, 1)", "max_energy": ">= 0",
             "damping_rate": ">= 0", "damping_share": "(0, 1]", "stop_margin": ">= 0",
             "stop_after": ">= 0"}

    def __post_init__(self) -> None:
        check_config(self, ConstraintError)


@dataclass(frozen=True, init=False)
class Active:
    """One constraint's state: its name, the value it watches (m/s or J), its bound, its
    scaling."""

    name: str
    value: float
    bound: float
    scaling: float

    def __init__(self, name: str, value: float, bound: float, scaling: float) -> None:
        # Two per float tick: the fields set at once (a frozen dataclass's own __init__ sets
        # each through object.__setattr__, several times slower)
        self.__dict__.update(name=name, value=value, bound=bound, scaling=scaling)


@dataclass(frozen=True, init=False)
class Verdict:
    """The stack's answer for one tick: the scaling that applies, the damping it asks for
    (N s/m, never negative), every constraint's state, and a stop reason ('' when none)."""

    scaling: float
    damping: float
    constraints: Tuple[Active, ...]
    stop: str = ""

    def __init__(self, scaling: float, damping: float, constraints: Tuple[Active, ...],
                 stop: str = "") -> None:
        # One per float tick: as Active's
        self.__dict__.update(scaling=scaling, damping=damping, constraints=constraints,
                             stop=stop)

    def active(self) -> List[Active]:
        """The constraints that scale (s < 1)."""
        return [c for c in self.constraints if c.scaling < 1.0]


def _ramp(value: float, start: float, end: float) -> float:
    """1 up to start, 0 from end, linear between."""
    if value <= start:
        return 1.0
    if value >= end:
        return 0.0
    return (end - value) / (end - start)


@dataclass
class StackState:
    """The stack's state: since when the payload has been over the bound it stops at (s), the
    highest speed since the last time it came down (m/s), when it first went over (s)."""

    over_since: Optional[float] = None
    peak: float = field(default=0.0, metadata=older())
    first_over: Optional[float] = field(default=None, metadata=older(lambda r: r["over_since"]))

    def check(self) -> str:
        if self.peak < 0:
            return "peak: expected a speed >= 0, got %r" % self.peak
        if (self.over_since is None) != (self.first_over is None):
            return "over_since and first_over: both or neither"
        return ""


class ConstraintStack:
    """The stack for a payload of ``mass`` kg under ``limits``; ``step(t, v, headroom)`` per
    tick with the payload's velocity (3,) m/s (world or any fixed axes) at time t (s)."""

    def __init__(self, mass: float, limits: SpeedLimits = SpeedLimits()) -> None:
        if not (math.isfinite(mass) and mass > 0):
            raise ConstraintError("mass: expected a positive kg, got %r" % (mass,))
        self.mass = float(mass)
        self.limits = limits
        self.max_energy = (limits.max_energy if limits.max_energy > 0
                           else 0.5 * self.mass * limits.max_speed ** 2)
        # m/s: below this speed every scaling is 1 (no damping, no headroom needed)
        self.onset_speed = min(limits.onset * limits.max_speed,
                               math.sqrt(2.0 * limits.onset ** 2 * self.max_energy / self.mass))
        self.state = StackState()

    def snapshot(self) -> dict:
        return encode(self.state)

    def restore(self, state: dict) -> None:
        """snapshot()'s dict back; SnapshotError (naming the key; nothing changed) when it is not
        one."""
        self.state = decode(StackState, state, "constraint stack state")

    def reset(self) -> None:
        self.state = StackState()

    def scalings(self, speed: float) -> Tuple[Active, Active]:
        lim = self.limits
        vmax = lim.max_speed
        e = 0.5 * self.mass * speed * speed
        return (Active("velocity", speed, vmax, _ramp(speed, lim.onset * vmax, vmax)),
                Active("kinetic_energy", e, self.max_energy,
                       _ramp(e, lim.onset ** 2 * self.max_energy, self.max_energy)))

    def b_max(self, headroom: float, carried: float = math.inf) -> float:
        """The damping at zero scaling (N s/m): the headroom's share over v_max, capped at
        damping_rate times the ``carried`` kg (when the rate is set)."""
        b = self.limits.damping_share * max(0.0, float(headroom)) / self.limits.max_speed
        if self.limits.damping_rate > 0:
            b = min(b, self.limits.damping_rate * max(0.0, float(carried)))
        return b

    def step(self, t: float, velocity: Sequence[float], headroom: float,
             carried: float = math.inf) -> Verdict:
        v0, v1, v2 = float(velocity[0]), float(velocity[1]), float(velocity[2])
        speed = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)  # (per tick: written out)
        cs = self.scalings(speed)
        s = min(cs[0].scaling, cs[1].scaling)
        b_max = self.b_max(headroom, carried)
        damping = (1.0 - s) * b_max
        stop, st = "", self.state
        limit = self.limits.max_speed * (1.0 + self.limits.stop_margin)
        if speed > limit:
            if st.over_since is None:
                st.over_since, st.peak, st.first_over = t, speed, t
            if speed < st.peak - FALLING:  # coming down: the damping is holding it off
                st.over_since, st.peak = t, speed
            st.peak = max(st.peak, speed)
            assert st.first_over is not None  # (set with over_since: restore checks it too)
            # (and however it ripples, never over the bound for OVER_CAP stop_after in a row)
            if t - st.over_since >= self.limits.stop_after \
                    or t - st.first_over >= OVER_CAP * self.limits.stop_after:
                stop = ("payload speed %.2f m/s beyond %.2f m/s (the %.2f m/s limit + %.0f %%) "
                        "for %.2f s: more than the damping can hold off"
                        % (speed, limit, self.limits.max_speed, 100 * self.limits.stop_margin,
                           t - st.over_since))
        else:
            st.over_since, st.peak, st.first_over = None, 0.0, None
        return Verdict(s, damping, cs, stop)

    def steady_speed(self, force: float, headroom: float, carried: float = math.inf) -> float:
        """The speed (m/s) a steady push of ``force`` N settles at against this damping alone
        (force = b(v) v; b = (1 - s(v)) b_max): inf when no speed up to the stop's bound holds it
        (the push is more than the damping can hold off).  For a team, the sums of the headrooms
        and of the carried masses."""
        b_max = self.b_max(headroom, carried)
        lo, hi = 0.0, self.limits.max_speed * (1.0 + self.limits.stop_margin)

        def net(v: float) -> float:
            s = min(c.scaling for c in self.scalings(v))
            return (1.0 - s) * b_max * v - force

        if net(hi) < 0:
            return math.inf
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if net(mid) < 0:
                lo = mid
            else:
                hi = mid
        return hi
