"""Settle damping: the float's vertical axis comes to rest when the hands let go.

In payload float (paper: f_com = f_manip + f_pay + f_rest) the payload is weightless, and nothing
acts on it vertically: a horizontal motion ends in the wrists' friction and the bases'
recentering, but a payload shoved up or down keeps its vertical speed until the workspace
boundary's spring turns it round, and then coasts to the other side of the workspace.  Measured
on the PVC team (60 N up for 0.5 s, then hands off): it left at 0.24 m/s, met the boundary 15 cm
up and coasted down through where the shove began to 9 cm below it.

This adds a vertical viscous force -c v_z at each wrist, c = m rate, with m the mass the robot
carries (its share of the payload's weight / g) and v_z the grasp's vertical velocity, in the way
of variable admittance for hand guiding (Lecours, Mayer-St-Onge and Gosselin, ICRA 2012: low
damping while the human drives the load, high while it slows):

- ``rate_low`` while guided: a hand lifting 19 kg at 0.1 m/s feels 0.95 N (0.5/s);
- ``rate_high`` once the payload is let go: faster than ``trigger_speed`` and slowing at least
  half as fast as the low damping alone slows a coast (r = -a v_z / v_z^2 >= rate_low / 2, with a
  the acceleration: the wrist velocity estimate's derivative, filtered over ``accel_filter`` s).
  It stays high until the payload rests (under ``rest_speed``) or something pushes it along its
  motion again (r < 0: a hand guiding it on).

A hand slowing a fast vertical motion looks like a coast and gets the high damping too (it helps
the stop); a lift at walking-the-payload speeds (under trigger_speed, 0.12 m/s: pvc_float lifts
at 0.094 m/s at most) never does, so the paper's weightlessness is kept there.

``enabled: false`` (the schema's default) is the paper's law: no settle force.
"""
import math
from dataclasses import dataclass
from typing import Optional, Tuple

from omnid.errors import OmnidError
from omnid.snapshot import decode, encode


class SettleError(OmnidError):
    """A settle configuration that cannot work."""


@dataclass(frozen=True)
class SettleConfig:
    """enabled; rate_low and rate_high (1/s): the damping per kg carried while guided and once
    let go; accel_filter (s): time constant of the acceleration estimate; rest_speed (m/s):
    slower is at rest (the high damping ends); trigger_speed (m/s): the high damping starts only
    for a payload at least this fast."""

    enabled: bool = False
    rate_low: float = 0.5
    rate_high: float = 10.0
    accel_filter: float = 0.03
    rest_speed: float = 0.002
    trigger_speed: float = 0.12

    def __post_init__(self) -> None:
        for name in ("rate_low", "rate_high", "accel_filter", "rest_speed", "trigger_speed"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise SettleError("%s: expected a positive number, got %r"
                                  % (name, v))
        if self.rate_high < self.rate_low:
            raise SettleError("rate_high: expected at least rate_low (%r), got %r"
                              % (self.rate_low, self.rate_high))


@dataclass
class SettleState:
    """The settle damping's state: the last time (s) and vertical velocity (m/s), the
    acceleration estimate (m/s^2), whether the high damping is engaged."""

    t: Optional[float] = None
    v: float = 0.0
    accel: float = 0.0
    engaged: bool = False


class Settle:
    """``step(t, v_z, mass) -> (force_z N, s)`` per tick of a float mode; ``reset()`` when one
    starts.  State: ``state`` (SettleState)."""

    def __init__(self, config: SettleConfig = SettleConfig()) -> None:
        self.config = config
        self.reset()

    def reset(self) -> None:
        self.state = SettleState()
        self.scaling = 0.0  # s of the last step

    def snapshot(self) -> dict:
        return encode(self.state)

    def restore(self, state: dict) -> None:
        """snapshot()'s dict back; SnapshotError (naming the key; nothing changed) when it is not
        one."""
        self.state = decode(SettleState, state, "settle state")

    def step(self, t: float, v_z: float, mass: float) -> Tuple[float, float]:
        cfg, st = self.config, self.state
        if st.t is not None and t > st.t:
            dt = t - st.t
            k = dt / (cfg.accel_filter + dt)
            st.accel += k * ((v_z - st.v) / dt - st.accel)
        st.t, st.v = t, v_z
        m = max(0.0, mass)
        speed = abs(v_z)
        if speed < cfg.rest_speed:
            st.engaged = False  # at rest
        else:
            # 1/s: the rate the speed falls at (negative: something pushes it along its motion)
            slowing = -st.accel * v_z / (speed * speed)
            if slowing < 0.0:
                st.engaged = False  # a hand pushes it on: guided
            elif speed >= cfg.trigger_speed and slowing >= 0.5 * cfg.rate_low:
                st.engaged = True   # fast, and slowing as a coast does: let go
        s = 1.0 if st.engaged else 0.0
        self.scaling = s
        c = m * (cfg.rate_low + (cfg.rate_high - cfg.rate_low) * s)
        return -c * v_z, s
