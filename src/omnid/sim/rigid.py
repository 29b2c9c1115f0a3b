"""Rigid-body pieces of the team physics, in plain Python floats (3x3 numpy per call costs more in
dispatch than the arithmetic here): vector helpers, RigidBody (semi-implicit Euler, Rodrigues
rotation update, Gram-Schmidt re-orthonormalisation) and combined_body (payload plus lumped
point masses).  Units SI; world frame z up.
"""
import math
from dataclasses import dataclass, field
from typing import List, Sequence, Tuple

import numpy as np

Vec = List[float]


def cross(a: Sequence[float], b: Sequence[float]) -> Vec:
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def matvec(M: Sequence[Sequence[float]], v: Sequence[float]) -> Vec:
    return [M[0][0] * v[0] + M[0][1] * v[1] + M[0][2] * v[2],
            M[1][0] * v[0] + M[1][1] * v[1] + M[1][2] * v[2],
            M[2][0] * v[0] + M[2][1] * v[1] + M[2][2] * v[2]]


def tmatvec(M: Sequence[Sequence[float]], v: Sequence[float]) -> Vec:
    """M^T v."""
    return [M[0][0] * v[0] + M[1][0] * v[1] + M[2][0] * v[2],
            M[0][1] * v[0] + M[1][1] * v[1] + M[2][1] * v[2],
            M[0][2] * v[0] + M[1][2] * v[1] + M[2][2] * v[2]]


def orthonormalise(R: List[List[float]]) -> List[List[float]]:
    """Gram-Schmidt on the columns of R (3x3 nested lists), returns a rotation."""
    c0 = [R[0][0], R[1][0], R[2][0]]
    n = math.sqrt(c0[0] ** 2 + c0[1] ** 2 + c0[2] ** 2)
    c0 = [x / n for x in c0]
    c1 = [R[0][1], R[1][1], R[2][1]]
    d = c0[0] * c1[0] + c0[1] * c1[1] + c0[2] * c1[2]
    c1 = [c1[k] - d * c0[k] for k in range(3)]
    n = math.sqrt(c1[0] ** 2 + c1[1] ** 2 + c1[2] ** 2)
    c1 = [x / n for x in c1]
    c2 = cross(c0, c1)
    return [[c0[r], c1[r], c2[r]] for r in range(3)]


def rodrigues(w: Sequence[float], h: float) -> List[List[float]]:
    """exp([w]x h): rotation by |w| h rad about w (rad/s, s)."""
    a = math.sqrt(w[0] ** 2 + w[1] ** 2 + w[2] ** 2) * h
    if a < 1e-12:
        x, y, z = w[0] * h, w[1] * h, w[2] * h
        return [[1.0, -z, y], [z, 1.0, -x], [-y, x, 1.0]]
    x, y, z = w[0] * h / a, w[1] * h / a, w[2] * h / a
    s, c = math.sin(a), math.cos(a)
    t = 1.0 - c
    return [[c + x * x * t, x * y * t - z * s, x * z * t + y * s],
            [y * x * t + z * s, c + y * y * t, y * z * t - x * s],
            [z * x * t - y * s, z * y * t + x * s, c + z * z * t]]


def matmul(A, B) -> List[List[float]]:
    return [[A[r][0] * B[0][c] + A[r][1] * B[1][c] + A[r][2] * B[2][c] for c in range(3)]
            for r in range(3)]


@dataclass
class RigidBody:
    """Mass M (kg), body inertia I (3x3 about the COM, payload axes, kg m^2), com c (payload
    frame, m); state p, R, v, Lw (see the module docstring)."""

    mass: float
    inertia: np.ndarray
    com: Tuple[float, float, float]
    p: Vec = field(default_factory=lambda: [0.0, 0.0, 0.0])
    R: List[List[float]] = field(default_factory=lambda: [[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]])
    v: Vec = field(default_factory=lambda: [0.0, 0.0, 0.0])
    Lw: Vec = field(default_factory=lambda: [0.0, 0.0, 0.0])

    def __post_init__(self) -> None:
        self.I_inv = np.linalg.inv(np.asarray(self.inertia, dtype=float)).tolist()
        self.I = np.asarray(self.inertia, dtype=float).tolist()

    def omega(self) -> Vec:
        """World angular velocity (rad/s): R I^-1 R^T Lw."""
        return matvec(self.R, matvec(self.I_inv, tmatvec(self.R, self.Lw)))

    def set_omega(self, w: Sequence[float]) -> None:
        self.Lw = matvec(self.R, matvec(self.I, tmatvec(self.R, w)))

    def point(self, r_payload: Sequence[float]) -> Vec:
        """World position (m) of a payload-frame point (m)."""
        d = matvec(self.R, [r_payload[k] - self.com[k] for k in range(3)])
        return [self.p[0] + d[0], self.p[1] + d[1], self.p[2] + d[2]]

    def kinetic_energy(self) -> float:
        w = self.omega()
        return 0.5 * self.mass * sum(x * x for x in self.v) + 0.5 * sum(
            w[k] * self.Lw[k] for k in range(3))

    def step(self, h: float, force: Sequence[float], torque: Sequence[float]) -> None:
        """Semi-implicit Euler over h (s) with the net force (N) and torque about the COM (Nm)."""
        m = self.mass
        for k in range(3):
            self.v[k] += h * force[k] / m
            self.p[k] += h * self.v[k]
            self.Lw[k] += h * torque[k]
        self.R = orthonormalise(matmul(rodrigues(self.omega(), h), self.R))


def combined_body(mass: float, com: Sequence[float], inertia: Sequence[float],
                  lumps: Sequence[Tuple[float, Sequence[float]]],
                  inertia_floor: float = 1e-3) -> RigidBody:
    """The payload (mass kg, com m, 9-number inertia about its com) plus point masses
    (kg, payload-frame position m): a RigidBody about the combined COM.  ``inertia_floor``
    (kg m^2) keeps a point-mass payload's inertia invertible."""
    parts = [(mass, np.asarray(com, float), np.asarray(inertia, float).reshape(3, 3))]
    parts += [(m, np.asarray(r, float), np.zeros((3, 3))) for m, r in lumps]
    M = sum(m for m, _, _ in parts)
    c = sum(m * r for m, r, _ in parts) / M
    I = np.eye(3) * inertia_floor
    for m, r, Ic in parts:
        d = r - c
        I = I + Ic + m * (float(d @ d) * np.eye(3) - np.outer(d, d))
    return RigidBody(float(M), I, (float(c[0]), float(c[1]), float(c[2])))
