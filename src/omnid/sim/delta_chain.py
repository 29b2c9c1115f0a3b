"""The simulated arm's own Delta: each leg as built, solved numerically as a closed chain.

The plant must be able to disagree with the controllers, so its arm is not the controllers'
closed form (omnid.control.arm) nor the model's (omnid.model.delta): each of the three legs has
its own base-joint radius, proximal and distal lengths and platform radius (each off the drawing
by its manufacturing error), the gimbal centre its own offset above the platform plane, and the
leg's loop closure is solved by Newton's method from the last solution.

Leg i, at azimuth a_i about the base's z (0, 120, 240 deg; unit radial u_i = (cos a_i, sin a_i,
0)): the proximal joint at R_i u_i, the knee at K_i(theta) = (R_i + L_i cos theta) u_i +
L_i sin theta z, the platform joint at P_i(x) = x - g z + r_i u_i for the gimbal centre x.
The closure is c_i(x, theta) = |P_i - K_i|^2 - l_i^2 = 0, one equation in theta per leg
(the outward knee: the root below the line from the joint to P_i, as the drawing has it).

Statics by virtual work: with theta_i(x) from c_i = 0, d theta_i / dx = -(dc/dx) / (dc/dtheta)
= (P_i - K_i) / ((P_i - K_i) . K_i'(theta)), so the joint torques tau (after gravity on the
links) give the wrist force f = sum_i (tau_i - dV_i/dtheta_i) d theta_i / dx, less the weight of
what moves with the wrist.  Checked against omnid.model.delta on the nominal geometry only
(test/sim/test_delta_chain.py).
"""
import math
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

_AZIMUTHS = (0.0, 2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0)


@dataclass(frozen=True)
class Leg:
    """One leg as built (m): base-joint radius, proximal and distal lengths, platform radius."""

    base_radius: float
    proximal: float
    distal: float
    platform_radius: float
    azimuth: float


class DeltaChain:
    """The three legs and the gimbal offset (m); ``solve(x, guess)`` and ``wrist_force``."""

    def __init__(self, legs: Sequence[Leg], gimbal_offset: float) -> None:
        if len(legs) != 3:
            raise ValueError("DeltaChain: expected 3 legs, got %d" % len(legs))
        self.legs = tuple(legs)
        self.gimbal_offset = float(gimbal_offset)
        self._u = [(math.cos(leg.azimuth), math.sin(leg.azimuth)) for leg in self.legs]

    @classmethod
    def build(cls, geometry, errors: Optional[Sequence[float]] = None) -> "DeltaChain":
        """From a DeltaGeometry's drawing and the 13 manufacturing errors (m): base radius,
        proximal, distal, platform radius per leg (leg-major: 4 per leg), then the gimbal
        offset; None: as drawn."""
        e = list(errors) if errors is not None else [0.0] * 13
        if len(e) != 13:
            raise ValueError("DeltaChain.build: expected 13 errors, got %d" % len(e))
        legs = [Leg(geometry.base_radius + e[4 * i], geometry.proximal_length + e[4 * i + 1],
                    geometry.distal_length + e[4 * i + 2],
                    geometry.platform_radius + e[4 * i + 3], _AZIMUTHS[i]) for i in range(3)]
        return cls(legs, geometry.gimbal_offset + e[12])

    def _leg(self, i: int, x: Sequence[float]) -> Tuple[float, float, float]:
        """The platform joint of leg i in the leg's (radial, tangential, z) frame, less the
        base joint's radius: (a, b, z) for the gimbal centre x."""
        c, s = self._u[i]
        leg = self.legs[i]
        pz = x[2] - self.gimbal_offset
        radial = x[0] * c + x[1] * s + leg.platform_radius - leg.base_radius
        tangential = -x[0] * s + x[1] * c
        return radial, tangential, pz

    def solve(self, x: Sequence[float], guess: Sequence[float],
              tolerance: float = 1e-7, iterations: int = 30) -> Optional[List[float]]:
        """theta (3,) rad for the gimbal centre x (m), by Newton from ``guess`` on each leg's
        closure; None when a leg does not close (x out of reach)."""
        out = []
        for i in range(3):
            leg = self.legs[i]
            a, b, pz = self._leg(i, x)
            L, l = leg.proximal, leg.distal
            rest = b * b - l * l
            t = float(guess[i])
            for _ in range(iterations):
                ct, st = math.cos(t), math.sin(t)
                dr, dz = a - L * ct, pz - L * st
                c_val = dr * dr + dz * dz + rest
                dc = 2.0 * L * (dr * st - dz * ct)  # d c / d theta
                if dc == 0.0:
                    return None
                step = c_val / dc
                # keep the outward knee: a Newton step never crosses the straight leg
                if step > 0.5:
                    step = 0.5
                elif step < -0.5:
                    step = -0.5
                t -= step
                if abs(step) < tolerance:
                    break
            ct, st = math.cos(t), math.sin(t)
            dr, dz = a - L * ct, pz - L * st
            if abs(dr * dr + dz * dz + rest) > 1e-9 or (dr * st - dz * ct) >= 0.0:
                return None  # not closed, or the inward knee (the closure's other root)
            out.append((t + math.pi) % (2.0 * math.pi) - math.pi)
        return out

    def wrist_force(self, theta: Sequence[float], x: Sequence[float], tau: Sequence[float],
                    link_weight: Sequence[float], moving_weight: float,
                    rates: Optional[list] = None) -> List[float]:
        """f (N, base axes) the arm applies to the payload at its gimbal centre x (m) with the
        joint torques tau (Nm, the springs' true torques); link_weight (Nm): each leg's gravity
        torque scale, dV_i/dtheta_i = link_weight_i cos theta_i; moving_weight (N): what hangs
        at the wrist (platform, gimbal, the distal links' share).  ``rates``: a list that gets
        each leg's d theta_i / dx (rad/m, base axes), for the arm's inertia."""
        f = [0.0, 0.0, -moving_weight]
        for i in range(3):
            col, den, ct = self._statics(i, theta[i], x)
            q = (tau[i] - link_weight[i] * ct) / den
            f[0] += q * col[0]
            f[1] += q * col[1]
            f[2] += q * col[2]
            if rates is not None:
                rates.append((col[0] / den, col[1] / den, col[2] / den))
        return f

    def _statics(self, i: int, theta: float, x: Sequence[float]
                 ) -> Tuple[Tuple[float, float, float], float, float]:
        """Leg i at theta (rad) and wrist x (m): P - K in base axes, (P - K) . dK/dtheta (with
        dK/dtheta = L (-sin, 0, cos) in the leg frame), and cos theta."""
        leg = self.legs[i]
        c, s = self._u[i]
        ct, st = math.cos(theta), math.sin(theta)
        a, b, pz = self._leg(i, x)
        dr, dz = a - leg.proximal * ct, pz - leg.proximal * st  # P - K, leg frame
        return (dr * c - b * s, dr * s + b * c, dz), leg.proximal * (-dr * st + dz * ct), ct

    def joint_torques(self, theta: Sequence[float], x: Sequence[float], f: Sequence[float],
                      link_weight: Sequence[float], moving_weight: float) -> Optional[List[float]]:
        """The inverse of ``wrist_force``: the joint torques (Nm) that make the wrist force f
        (N) at theta, x; None at a singular pose."""
        legs = [self._statics(i, theta[i], x) for i in range(3)]
        cols, dens = [leg[0] for leg in legs], [leg[1] for leg in legs]
        A = [[cols[j][k] for j in range(3)] for k in range(3)]
        q = _solve3(A, [f[0], f[1], f[2] + moving_weight])
        if q is None:
            return None
        return [link_weight[i] * math.cos(theta[i]) + dens[i] * q[i] for i in range(3)]

    def forward(self, theta: Sequence[float], guess: Sequence[float],
                iterations: int = 30) -> Optional[List[float]]:
        """x (m) with the chain closed at theta, by Newton on the three closures from ``guess``
        (for tests and tools)."""
        x = [float(v) for v in guess]
        for _ in range(iterations):
            rows, vals = [], []
            for i in range(3):
                leg = self.legs[i]
                c, s = self._u[i]
                ct, st = math.cos(theta[i]), math.sin(theta[i])
                a, b, pz = self._leg(i, x)
                dr, dz = a - leg.proximal * ct, pz - leg.proximal * st
                vals.append(dr * dr + b * b + dz * dz - leg.distal ** 2)
                rows.append((2.0 * (dr * c - b * s), 2.0 * (dr * s + b * c), 2.0 * dz))
            dx = _solve3(rows, vals)
            if dx is None:
                return None
            x = [x[k] - dx[k] for k in range(3)]
            if max(abs(v) for v in dx) < 1e-14:
                break
        return x


def _solve3(A: Sequence[Sequence[float]], b: Sequence[float]) -> Optional[List[float]]:
    """A x = b for 3x3 by Cramer's rule; None when singular."""
    (a, b_, c), (d, e, f), (g, h, i) = A
    det = a * (e * i - f * h) - b_ * (d * i - f * g) + c * (d * h - e * g)
    if abs(det) < 1e-18:
        return None
    y0, y1, y2 = b
    return [(y0 * (e * i - f * h) - b_ * (y1 * i - f * y2) + c * (y1 * h - e * y2)) / det,
            (a * (y1 * i - f * y2) - y0 * (d * i - f * g) + c * (d * y2 - y1 * g)) / det,
            (a * (e * y2 - y1 * h) - b_ * (d * y2 - y1 * g) + y0 * (d * h - e * g)) / det]
