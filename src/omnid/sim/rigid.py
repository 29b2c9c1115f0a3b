"""Rigid-body pieces of the team physics, in plain Python floats (3x3 numpy per call costs more in
dispatch than the arithmetic here): vector helpers, RigidBody (semi-implicit Euler, Rodrigues
rotation update, Gram-Schmidt re-orthonormalisation) and combined_body (payload plus lumped
point masses).  Units SI; world frame z up.
"""
import math
from dataclasses import dataclass, field
from typing import Iterable, List, Sequence, Tuple, TypeVar

import numpy as np

Vec = List[float]
Vec3 = Tuple[float, float, float]
_T = TypeVar("_T")


def vec3(values: Iterable[_T]) -> Tuple[_T, _T, _T]:
    """Three values as a 3-tuple, each as it is (ValueError unless there are exactly three):
    what a 3-vector field is given from a generator or a file's list."""
    a, b, c = values
    return a, b, c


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
        # matvec(R, matvec(I_inv, tmatvec(R, Lw))) written out (same operations, same order)
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = self.R
        l0, l1, l2 = self.Lw
        a0 = r00 * l0 + r10 * l1 + r20 * l2
        a1 = r01 * l0 + r11 * l1 + r21 * l2
        a2 = r02 * l0 + r12 * l1 + r22 * l2
        (i00, i01, i02), (i10, i11, i12), (i20, i21, i22) = self.I_inv
        b0 = i00 * a0 + i01 * a1 + i02 * a2
        b1 = i10 * a0 + i11 * a1 + i12 * a2
        b2 = i20 * a0 + i21 * a1 + i22 * a2
        return [r00 * b0 + r01 * b1 + r02 * b2,
                r10 * b0 + r11 * b1 + r12 * b2,
                r20 * b0 + r21 * b1 + r22 * b2]

    def set_omega(self, w: Sequence[float]) -> None:
        self.Lw = matvec(self.R, matvec(self.I, tmatvec(self.R, w)))

    def point(self, r_payload: Sequence[float]) -> Vec:
        """World position (m) of a payload-frame point (m)."""
        c = self.com
        x, y, z = r_payload[0] - c[0], r_payload[1] - c[1], r_payload[2] - c[2]
        R0, R1, R2 = self.R
        p = self.p
        return [p[0] + (R0[0] * x + R0[1] * y + R0[2] * z),
                p[1] + (R1[0] * x + R1[1] * y + R1[2] * z),
                p[2] + (R2[0] * x + R2[1] * y + R2[2] * z)]

    def kinetic_energy(self) -> float:
        w = self.omega()
        return 0.5 * self.mass * sum(x * x for x in self.v) + 0.5 * sum(
            w[k] * self.Lw[k] for k in range(3))

    def step(self, h: float, force: Sequence[float], torque: Sequence[float]) -> None:
        """Semi-implicit Euler over h (s) with the net force (N) and torque about the COM (Nm)."""
        m = self.mass
        v, p, Lw = self.v, self.p, self.Lw
        for k in range(3):
            v[k] += h * force[k] / m
            p[k] += h * v[k]
            Lw[k] += h * torque[k]
        self.R = _orthonormalised_product(rodrigues(self.omega(), h), self.R)


def _orthonormalised_product(A, B) -> List[List[float]]:
    """orthonormalise(matmul(A, B)) written out (the same operations in the same order)."""
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = A
    (b00, b01, b02), (b10, b11, b12), (b20, b21, b22) = B
    # the columns 0 and 1 of A B; column 2 is not used by Gram-Schmidt
    m00 = a00 * b00 + a01 * b10 + a02 * b20
    m10 = a10 * b00 + a11 * b10 + a12 * b20
    m20 = a20 * b00 + a21 * b10 + a22 * b20
    m01 = a00 * b01 + a01 * b11 + a02 * b21
    m11 = a10 * b01 + a11 * b11 + a12 * b21
    m21 = a20 * b01 + a21 * b11 + a22 * b21
    n = math.sqrt(m00 ** 2 + m10 ** 2 + m20 ** 2)
    c00, c01, c02 = m00 / n, m10 / n, m20 / n
    d = c00 * m01 + c01 * m11 + c02 * m21
    e0, e1, e2 = m01 - d * c00, m11 - d * c01, m21 - d * c02
    n = math.sqrt(e0 ** 2 + e1 ** 2 + e2 ** 2)
    c10, c11, c12 = e0 / n, e1 / n, e2 / n
    c20, c21, c22 = c01 * c12 - c02 * c11, c02 * c10 - c00 * c12, c00 * c11 - c01 * c10
    return [[c00, c10, c20], [c01, c11, c21], [c02, c12, c22]]


def combined_body(mass: float, com: Sequence[float], inertia: Sequence[float],
                  lumps: Sequence[Tuple[float, Sequence[float]]],
                  inertia_floor: float = 1e-3) -> RigidBody:
    """The payload (mass kg, com m, 9-number inertia about its com) plus point masses
    (kg, payload-frame position m): a RigidBody about the combined COM.  ``inertia_floor``
    (kg m^2) keeps a point-mass payload's inertia invertible."""
    parts = [(mass, np.asarray(com, float), np.asarray(inertia, float).reshape(3, 3))]
    parts += [(m, np.asarray(r, float), np.zeros((3, 3))) for m, r in lumps]
    M = sum(m for m, _, _ in parts)
    c = sum((m * r for m, r, _ in parts), np.zeros(3)) / M
    I = np.eye(3) * inertia_floor
    for m, r, Ic in parts:
        d = r - c
        I = I + Ic + m * (float(d @ d) * np.eye(3) - np.outer(d, d))
    return RigidBody(float(M), I, (float(c[0]), float(c[1]), float(c[2])))
