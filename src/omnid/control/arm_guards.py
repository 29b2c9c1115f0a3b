"""The guards a torque mode consults each tick, behind one object (``ArmGuards``).

It owns omnid.safety's parts for one arm: the oscillation observer (every torque mode) and, in
the float modes, the settle damping (omnid.control.settle), the drift guard, the spin guard and
the speed constraint stack; and it times the float's lean on the workspace boundary.  Each
check gives '' or the reason of the hold it trips (the controller holds, and the driver's stop
latch keeps it as a fault); the dampings come back as forces on the other terms, added in the
order the controller always added them (a refactor changes no command).
"""
import math
from typing import Optional, Sequence, Tuple

from omnid.control.arm import ArmSnapshot
from omnid.control.arm_config import ArmControlConfig
from omnid.control.laws import add, scale
from omnid.control.settle import Settle
from omnid.model.dynamics import GRAVITY
from omnid.safety.constraints import ConstraintStack, Verdict
from omnid.safety.drift import DriftGuard
from omnid.safety.guards import OscillationObserver
from omnid.safety.spin import SpinGuard

Vec3 = Tuple[float, float, float]




def force_capacity(snap: ArmSnapshot, force: Sequence[float], direction: Sequence[float],
                   limit: float) -> float:
    """The largest force (N) an arm at ``snap`` can add along the unit ``direction`` on top of
    ``force`` (N) with every joint within ``limit`` (Nm): max f with |J^T (force + f u)| <= limit
    (0 when ``force`` alone is beyond it)."""
    base = snap.joint_torques(force)
    per_newton = snap.joint_torques(direction)
    capacity = math.inf
    for t0, c in zip(base, per_newton):
        if c > 0:
            capacity = min(capacity, (limit - t0) / c)
        elif c < 0:
            capacity = min(capacity, (-limit - t0) / c)
    return max(0.0, capacity)


class ArmGuards:
    """One arm's guards (see the module docstring); ``mass`` (kg): the payload's, for the speed
    stack's energy bound (the arm's moving mass without one)."""

    def __init__(self, config: ArmControlConfig, mass: float) -> None:
        self.config = config
        self.oscillation = OscillationObserver(config.oscillation)
        self.speed = ConstraintStack(mass, config.speed) if config.speed.enabled else None
        self.drift = DriftGuard(config.drift)
        self.spin = SpinGuard(config.spin)  # the base turning the payload: a hold
        self.settle = Settle(config.settle)  # the float's vertical settle damping (enabled: on)
        self.verdict: Optional[Verdict] = None  # the stack's, this mode's last tick
        self.warning = ""  # the last tick's (the speed over its limit), '' when none

    def enter(self, torque_mode: bool) -> None:
        """A mode begins: each guard watches it from its start (the drift and spin guards only
        a torque mode's: in a hold they keep what they found, for the drift's estimate)."""
        self.oscillation.reset()
        self.settle.reset()
        self.verdict = None
        if self.speed is not None:
            self.speed.reset()
        if torque_mode:
            self.drift.reset()
            self.spin.reset()

    def swing(self, t: float, xdot: Vec3) -> str:
        """A sustained oscillation of the wrist (velocity ``xdot`` m/s at ``t`` s)?"""
        found = self.oscillation.step(t, xdot) if self.config.oscillation.enabled else None
        return "" if found is None else found.reason()

    def lean(self, t: float, boundary: Vec3, since: Optional[float]) -> Tuple[Optional[float], str]:
        """A float leaning on the workspace boundary (its repulsion ``boundary`` N) with at least
        boundary_hold_force for boundary_hold_after s, since ``since`` (s, None: not leaning):
        (the new since, '' or the hold's reason)."""
        cfg = self.config
        leaning = math.sqrt(boundary[0] * boundary[0] + boundary[1] * boundary[1]
                            + boundary[2] * boundary[2])
        if leaning < cfg.boundary_hold_force:
            return None, ""
        if since is None:
            return t, ""
        if t - since >= cfg.boundary_hold_after:
            return since, (
                "workspace boundary: the wrist has leaned on the workspace boundary with %.1f N "
                "(at least %.1f N) for %.1f s in float: the payload's share here is not the "
                "file's (a COM error tipping it) or a hand holds it at the edge"
                % (leaning, cfg.boundary_hold_force, t - since))
        return since, ""

    def payload(self, t: float, snap: ArmSnapshot, support: Vec3, other: Vec3, damping: Vec3,
                carried: float, v: Vec3, f_springs: Vec3, last_f_com: Optional[Vec3],
                base_rate: float, yaw: float, watch_drift: bool) -> Tuple[str, str, Vec3, Vec3]:
        """A float mode's tick: the settle damping, then the drift, spin and speed guards, on the
        payload's velocity ``v`` (m/s) at the grasp; ``carried`` (kg) this robot's share of the
        payload, ``f_springs`` (N) the wrist force the springs measure against ``last_f_com``,
        the base's yaw rate ``base_rate`` (rad/s) and the gimbal's yaw (rad); ``watch_drift``:
        a payload file to watch it against.  (which guard tripped or '', its reason, the damping
        and the other terms with the dampings added)."""
        cfg = self.config
        if cfg.settle.enabled:
            fz, _ = self.settle.step(t, v[2], carried)
            damping, other = add(damping, (0.0, 0.0, fz)), add(other, (0.0, 0.0, fz))
        if cfg.drift.enabled and watch_drift:
            # (written out: the sum the generator made, in its order)
            error = math.inf if last_f_com is None else math.sqrt(
                (f_springs[0] - last_f_com[0]) ** 2 + (f_springs[1] - last_f_com[1]) ** 2
                + (f_springs[2] - last_f_com[2]) ** 2)
            drift = self.drift.step(t, v, error)
            if drift is not None:
                return "drift", drift.reason(), damping, other
        if cfg.spin.enabled:
            spin = self.spin.step(t, base_rate, yaw)
            if spin is not None:
                return "spin", spin.reason(), damping, other
        if self.speed is not None:
            stop, limited = self._speed_damping(self.speed, t, snap, add(support, other), v,
                                                carried)
            if stop:
                return "speed", stop, damping, other
            if limited is not None:
                damping, other = add(damping, limited), add(other, limited)
        return "", "", damping, other

    def _speed_damping(self, stack: ConstraintStack, t: float, snap: ArmSnapshot, force: Vec3,
                       v: Vec3, carried: float) -> Tuple[str, Optional[Vec3]]:
        """('' or the hold's reason when the payload is faster than the damping holds off, the
        constraint stack's damping force on the payload's velocity ``v`` or None when it adds
        none); ``carried`` (kg): this robot's share of the payload, for the damping's cap."""
        speed = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        headroom = 0.0
        if speed > stack.onset_speed:  # (the headroom only where a scaling can be below 1)
            headroom = force_capacity(snap, force, scale(v, -1.0 / speed),
                                      self.config.limits.torque_limit)
        verdict = self.verdict = stack.step(t, v, headroom, carried)
        if verdict.stop:
            return "speed limit: %s" % verdict.stop, None
        if speed > stack.limits.max_speed:
            self.warning = ("payload at %.2f m/s over the %.2f m/s limit: %.0f N s/m of "
                            "damping" % (speed, stack.limits.max_speed, verdict.damping))
        if verdict.damping <= 0.0:
            return "", None
        return "", scale(v, -verdict.damping)


def carried_mass(extra: Vec3) -> float:
    """kg: the mass a float's payload term ``extra`` (N) holds up (its upward part / g)."""
    return max(0.0, extra[2]) / -GRAVITY
