"""Simulated humans: a wrench at a handle point on the payload.

Each human is a callable ``(t, body) -> (force (3,) N world, handle (3,) m payload frame)``, the
omnid.sim.physics.Wrench signature, called once per physics tick; ``last_force`` keeps what it
applied.  The kinds:

- PathTracker: a bounded PD "hand" moving the handle along a minimum-jerk path from where it is
  at ``start`` by ``displacement`` (m, world) over ``duration`` s, then holding the end point
  until ``release``, on all three axes (a person also keeps the height); with ``kr`` > 0 the
  hands grip: a bounded rotational PD (kr Nm/rad, dr Nm s/rad, max_torque Nm) keeps the
  payload's orientation at ``start`` turned by ``turn`` along the same minimum-jerk profile
  (rad about the world vertical, or a world rotation vector, rad), returned as a third element
  (torque, world).  ``body``: which body of an articulated payload the hand holds.  ``ff_mass`` (kg)
  adds the feedforward ff_mass * a_ref of a person who knows the payload's heft (the bound
  still applies).
- SteadyPush: a constant force (N, world) at a handle from ``start`` for ``duration`` s (a
  person leaning on the payload, or a shove).
- RampPush: a force ramping at ``rate`` N/s along a unit direction from ``start`` until the
  handle has moved ``threshold`` m from where it was at ``start`` (the push found the deadband:
  ``breakaway_force`` N, ``breakaway_time`` s) or ``max_force`` is reached; then it lets go.
- PushAndStop: a push until the payload has moved a distance, then a braking hand until it is
  still, then hands off (the release the float must survive: the payload stays where it is left).
"""
import math
from typing import Optional, Sequence, Tuple

from omnid.sim.rigid import RigidBody, matmul, rodrigues

ZERO = (0.0, 0.0, 0.0)


LET_GO = "the scripted human lets go of the payload at"
"""What sim_node logs (then the sim time) when the scripted move's hands let go: ``omnid demo``
records until a while after it."""


def min_jerk(s: float) -> Tuple[float, float, float]:
    """Position, velocity and acceleration of the unit minimum-jerk profile at s in [0, 1]
    (per unit duration): 10 s^3 - 15 s^4 + 6 s^5 and its derivatives."""
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    if s >= 1.0:
        return 1.0, 0.0, 0.0
    return (10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5, 30 * s ** 2 - 60 * s ** 3 + 30 * s ** 4,
            60 * s - 180 * s ** 2 + 120 * s ** 3)


class PathTracker:
    """A bounded PD tracker (see the module docstring).  kp N/m, kd N s/m, max_force N; axes:
    which world axes the hand acts on."""

    def __init__(self, start: float, duration: float, displacement: Sequence[float],
                 handle: Sequence[float] = ZERO, kp: float = 150.0, kd: float = 40.0,
                 max_force: float = 40.0, release: Optional[float] = None,
                 axes: Sequence[int] = (0, 1, 2), kr: float = 0.0, dr: float = 0.0,
                 max_torque: float = 10.0, turn=0.0, ff_mass: float = 0.0,
                 body: int = 0) -> None:
        self.start, self.duration = float(start), float(duration)
        self.displacement = [float(d) for d in displacement]
        self.handle = tuple(float(h) for h in handle)
        self.kp, self.kd, self.max_force = kp, kd, max_force
        self.release = release if release is not None else self.start + self.duration + 1.0
        self.axes = tuple(axes)
        self.kr, self.dr, self.max_torque = kr, dr, max_torque
        if isinstance(turn, (int, float)):
            turn = (0.0, 0.0, float(turn))
        self.turn = [float(t) for t in turn]  # rotation vector, rad, world
        self.body = int(body)
        self.ff_mass = float(ff_mass)
        self.origin = None  # type: Optional[list]
        self.R0 = None  # type: Optional[list]
        self.last_force = [0.0, 0.0, 0.0]
        self.last_torque = [0.0, 0.0, 0.0]

    def reference(self, t: float) -> Tuple[list, list, list]:
        """The path: position (m), velocity (m/s), acceleration (m/s^2) at t (s)."""
        s, ds, dds = min_jerk((t - self.start) / self.duration)
        T = self.duration
        o = self.origin or [0.0, 0.0, 0.0]
        d = self.displacement
        return ([o[k] + s * d[k] for k in range(3)], [ds * d[k] / T for k in range(3)],
                [dds * d[k] / (T * T) for k in range(3)])

    def __call__(self, t: float, body: RigidBody):
        if t < self.start or t >= self.release:
            self.last_force = [0.0, 0.0, 0.0]
            self.last_torque = [0.0, 0.0, 0.0]
            return self.last_force, self.handle, self.last_torque
        h = body.point(self.handle)
        if self.origin is None:
            self.origin = list(h)
            self.R0 = [list(r) for r in body.R]
        w = body.omega()
        r = [h[k] - body.p[k] for k in range(3)]
        vh = [body.v[0] + w[1] * r[2] - w[2] * r[1], body.v[1] + w[2] * r[0] - w[0] * r[2],
              body.v[2] + w[0] * r[1] - w[1] * r[0]]
        p, v, acc = self.reference(t)
        f = [0.0, 0.0, 0.0]
        for k in self.axes:
            f[k] = self.kp * (p[k] - h[k]) + self.kd * (v[k] - vh[k]) + self.ff_mass * acc[k]
        mag = math.sqrt(sum(x * x for x in f))
        if mag > self.max_force:
            f = [x * self.max_force / mag for x in f]
        self.last_force = f
        tq = [0.0, 0.0, 0.0]
        if self.kr > 0.0:
            R, Rr, wr = body.R, self.R0, [0.0, 0.0, 0.0]
            assert Rr is not None  # (taken with the origin, above)
            if any(self.turn):  # the reference: R0 turned along the path's profile
                s, ds, _ = min_jerk((t - self.start) / self.duration)
                Rr = matmul(rodrigues(self.turn, s), Rr)
                wr = [ds * x / self.duration for x in self.turn]
            # rotation error of the reference relative to R: 1/2 sum_k R[:, k] x Rr[:, k]
            e = [0.0, 0.0, 0.0]
            for k in range(3):
                a = [R[0][k], R[1][k], R[2][k]]
                b = [Rr[0][k], Rr[1][k], Rr[2][k]]
                e[0] += 0.5 * (a[1] * b[2] - a[2] * b[1])
                e[1] += 0.5 * (a[2] * b[0] - a[0] * b[2])
                e[2] += 0.5 * (a[0] * b[1] - a[1] * b[0])
            tq = [self.kr * e[k] + self.dr * (wr[k] - w[k]) for k in range(3)]
            mag = math.sqrt(sum(x * x for x in tq))
            if mag > self.max_torque:
                tq = [x * self.max_torque / mag for x in tq]
        self.last_torque = tq
        return f, self.handle, tq


class RampPush:
    """A ramped push that stops when the handle moves (see the module docstring)."""

    def __init__(self, start: float, direction: Sequence[float], rate: float = 0.5,
                 threshold: float = 6e-4, max_force: float = 3.0,
                 handle: Sequence[float] = ZERO) -> None:
        n = math.sqrt(sum(d * d for d in direction))
        self.direction = [d / n for d in direction]
        self.start, self.rate, self.threshold, self.max_force = start, rate, threshold, max_force
        self.handle = tuple(float(h) for h in handle)
        self.origin = None  # type: Optional[list]
        self.breakaway_force = None  # type: Optional[float]
        self.breakaway_time = None  # type: Optional[float]
        self.done = False
        self.last_force = [0.0, 0.0, 0.0]

    def __call__(self, t: float, body: RigidBody):
        if t < self.start or self.done:
            self.last_force = [0.0, 0.0, 0.0]
            return self.last_force, self.handle
        h = body.point(self.handle)
        if self.origin is None:
            self.origin = list(h)
        moved = math.sqrt(sum((h[k] - self.origin[k]) ** 2 for k in range(3)))
        mag = self.rate * (t - self.start)
        if moved > self.threshold or mag > self.max_force:
            self.done = True
            if moved > self.threshold:
                self.breakaway_force, self.breakaway_time = mag, t
            self.last_force = [0.0, 0.0, 0.0]
            return self.last_force, self.handle
        self.last_force = [mag * d for d in self.direction]
        return self.last_force, self.handle


class SteadyPush:
    """A constant push (see the module docstring)."""

    def __init__(self, start: float, duration: float, force: Sequence[float],
                 handle: Sequence[float] = ZERO) -> None:
        self.start, self.end = float(start), float(start) + float(duration)
        self.force = [float(f) for f in force]
        self.handle = tuple(float(h) for h in handle)
        self.last_force = [0.0, 0.0, 0.0]

    def __call__(self, t: float, body: RigidBody):
        self.last_force = list(self.force) if self.start <= t < self.end else [0.0, 0.0, 0.0]
        return self.last_force, self.handle


class PushAndStop:
    """A person who pushes the payload and stops it again (see the module docstring): ``force``
    (N, world) at the COM from ``start`` until the payload has moved ``distance`` m, then a
    braking hand, -``brake`` N s/m times its velocity (at most ``max_force`` N), until it is
    slower than ``still`` m/s; then lets go (``released_at``, s)."""

    def __init__(self, start: float, force: Sequence[float], distance: float,
                 brake: float = 150.0, max_force: float = 8.0, still: float = 0.01) -> None:
        self.start, self.force = float(start), [float(f) for f in force]
        self.distance, self.brake = float(distance), float(brake)
        self.max_force, self.still = float(max_force), float(still)
        self.phase = "wait"
        self.origin = None  # type: Optional[list]
        self.released_at = None  # type: Optional[float]
        self.last_force = [0.0, 0.0, 0.0]

    def __call__(self, t: float, body: RigidBody):
        f = [0.0, 0.0, 0.0]
        if self.phase == "wait" and t >= self.start:
            self.phase, self.origin = "push", list(body.p)
        if self.phase == "push":
            assert self.origin is not None  # (taken as the push began)
            moved = math.sqrt(sum((a - b) ** 2 for a, b in zip(body.p, self.origin)))
            if moved >= self.distance:
                self.phase = "brake"
            else:
                f = list(self.force)
        if self.phase == "brake":
            speed = math.sqrt(sum(v * v for v in body.v))
            if speed < self.still:
                self.phase, self.released_at = "released", t
            else:
                k = min(self.brake, self.max_force / speed)
                f = [-k * v for v in body.v]
        self.last_force = f
        return self.last_force, ZERO
