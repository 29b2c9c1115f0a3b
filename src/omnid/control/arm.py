"""The Delta's kinematics for the control tick, in scalar closed forms.

The same mathematics as omnid.model.delta (which stays the reference and is what the tests check
this against), written with floats and tuples: on 3x3 problems per-call numpy costs more in
dispatch than the arithmetic, and this runs every tick.  Measured here (Python 3.11): one
``evaluate`` with J and J^-1 about 6 us, against about 60 us through the numpy model.

The leg constraints |p - e_i(theta_i)| = l differentiate to A dx = B dtheta, with A's rows the
distal-link vectors p - e_i and B = diag(b_i), b_i = (p - e_i) . de_i/dtheta_i, so
    J = A^-1 B,   J^-1 = B^-1 A,   J^T f = B A^-T f,   J^-T tau = A^T B^-1 tau
and the one 3x3 inverse, of A, is taken once per snapshot.
"""
import math
from dataclasses import dataclass
from typing import Optional, Sequence, Tuple

from omnid.errors import OmnidError
from omnid.model.delta import DeltaGeometry
from omnid.model.dynamics import GRAVITY, ArmMasses, joint_inertia
from omnid.model.rotations import Floats

Vec3 = Tuple[float, float, float]
Mat3 = Tuple[Vec3, Vec3, Vec3]


class ArmKinematicsError(OmnidError):
    """The arm's configuration has no regular kinematics (out of reach or singular)."""


@dataclass(frozen=True, init=False)
class ArmSnapshot:
    """The arm at one configuration: gimbal centre x (m, delta_base), the constraint rows A
    (distal-link vectors, m) and diagonal b (m^2/rad), and the singularity measure in [0, 1]."""

    theta: Vec3
    x: Vec3
    A: Mat3
    b: Vec3
    regularity: float
    A_inv: Mat3
    cos_theta: Optional[Vec3] = None  # cos theta_i, as evaluate() took them (the gravity torques')

    def __init__(self, theta: Vec3, x: Vec3, A: Mat3, b: Vec3, regularity: float, A_inv: Mat3,
                 cos_theta: Optional[Vec3] = None) -> None:
        # One per tick: the fields set at once (a frozen dataclass's own __init__ sets each
        # through object.__setattr__, which was a few per cent of the tick).
        self.__dict__.update(theta=theta, x=x, A=A, b=b, regularity=regularity, A_inv=A_inv,
                             cos_theta=cos_theta)

    def jacobian(self) -> Mat3:
        """J = A^-1 B (m/rad)."""
        (i00, i01, i02), (i10, i11, i12), (i20, i21, i22) = self.A_inv
        b0, b1, b2 = self.b
        return ((i00 * b0, i01 * b1, i02 * b2), (i10 * b0, i11 * b1, i12 * b2),
                (i20 * b0, i21 * b1, i22 * b2))

    def jacobian_flat(self) -> Tuple[float, float, float, float, float, float, float, float,
                                     float]:
        """J as 9 floats row-major, J[row][column] at 3 row + column (the torque limits' form:
        omnid.control.limits.shape_floats)."""
        (i00, i01, i02), (i10, i11, i12), (i20, i21, i22) = self.A_inv
        b0, b1, b2 = self.b
        return (i00 * b0, i01 * b1, i02 * b2, i10 * b0, i11 * b1, i12 * b2,
                i20 * b0, i21 * b1, i22 * b2)

    def joint_torques(self, f: Sequence[float]) -> Vec3:
        """tau = J^T f (Nm) for a wrist force f (N)."""
        inv = self.A_inv  # (A^T)^-1 = (A^-1)^T
        y0 = inv[0][0] * f[0] + inv[1][0] * f[1] + inv[2][0] * f[2]
        y1 = inv[0][1] * f[0] + inv[1][1] * f[1] + inv[2][1] * f[2]
        y2 = inv[0][2] * f[0] + inv[1][2] * f[1] + inv[2][2] * f[2]
        return (self.b[0] * y0, self.b[1] * y1, self.b[2] * y2)

    def wrist_force(self, tau: Floats) -> Vec3:
        """f = J^-T tau (N): the wrist force whose joint torques are tau."""
        A, b = self.A, self.b
        s0, s1, s2 = tau[0] / b[0], tau[1] / b[1], tau[2] / b[2]
        return (A[0][0] * s0 + A[1][0] * s1 + A[2][0] * s2,
                A[0][1] * s0 + A[1][1] * s1 + A[2][1] * s2,
                A[0][2] * s0 + A[1][2] * s1 + A[2][2] * s2)

    def wrist_velocity(self, theta_dot: Sequence[float]) -> Vec3:
        """xdot = J thetadot (m/s)."""
        inv, b = self.A_inv, self.b
        v = (b[0] * theta_dot[0], b[1] * theta_dot[1], b[2] * theta_dot[2])
        return tuple(inv[r][0] * v[0] + inv[r][1] * v[1] + inv[r][2] * v[2]  # type: ignore
                     for r in range(3))


def _det(M: Sequence[Sequence[float]]) -> float:
    return (M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1])
            - M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0])
            + M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0]))


def _inverse(M: Mat3, d: Optional[float] = None) -> Mat3:
    """M^-1; ``d``: det M when the caller has it (the same value _det gives)."""
    if d is None:
        d = _det(M)
    if d == 0.0:
        raise ArmKinematicsError("singular constraint matrix")
    i = 1.0 / d
    return ((i * (M[1][1] * M[2][2] - M[1][2] * M[2][1]), i * (M[0][2] * M[2][1] - M[0][1] * M[2][2]),
             i * (M[0][1] * M[1][2] - M[0][2] * M[1][1])),
            (i * (M[1][2] * M[2][0] - M[1][0] * M[2][2]), i * (M[0][0] * M[2][2] - M[0][2] * M[2][0]),
             i * (M[0][2] * M[1][0] - M[0][0] * M[1][2])),
            (i * (M[1][0] * M[2][1] - M[1][1] * M[2][0]), i * (M[0][1] * M[2][0] - M[0][0] * M[2][1]),
             i * (M[0][0] * M[1][1] - M[0][1] * M[1][0])))


class ArmKinematics:
    """Forward kinematics, Jacobian products and the arm's gravity holding force, per tick."""

    def __init__(self, geometry: DeltaGeometry, masses: Optional[ArmMasses] = None,
                 min_regularity: float = 1e-3, limit_margin: float = math.radians(2.0)) -> None:
        self.geometry = geometry
        self._low = geometry.joint_min - limit_margin
        self._high = geometry.joint_max + limit_margin
        self.masses = masses or ArmMasses()
        self.min_regularity = min_regularity
        self._u = [(math.cos(a), math.sin(a)) for a in (0.0, 2.0 * math.pi / 3, 4.0 * math.pi / 3)]
        self._radial0 = geometry.base_radius - geometry.platform_radius
        self._L = geometry.proximal_length
        self._l = geometry.distal_length
        m = self.masses
        # dV/dtheta_i = -g (m_prox c L + m_dist/2 L) cos theta_i + (-g) m_moving J[2, i]
        self._link_gravity = -GRAVITY * (m.proximal_mass * m.proximal_com_fraction * self._L
                                         + 0.5 * m.distal_mass * self._L)
        self._moving_weight = -GRAVITY * m.moving_mass
        self._gimbal_offset = geometry.gimbal_offset
        self.joint_inertia = joint_inertia(geometry, self.masses)

    def evaluate(self, theta: Sequence[float]) -> ArmSnapshot:
        """The snapshot at proximal angles theta (rad); ArmKinematicsError when irregular."""
        L, l = self._L, self._l
        t0, t1, t2 = float(theta[0]), float(theta[1]), float(theta[2])
        if not (math.isfinite(t0) and math.isfinite(t1) and math.isfinite(t2)):
            raise ArmKinematicsError("proximal angles: expected finite radians, got %r" % (theta,))
        low, high = self._low, self._high
        if not (low <= t0 <= high and low <= t1 <= high and low <= t2 <= high):
            for k, t in enumerate((t0, t1, t2)):
                # Past the hard stops (plus a calibration margin) the encoder or its zero is wrong.
                if not low <= t <= high:
                    raise ArmKinematicsError("proximal angle %d: %.1f deg is outside the joint "
                                             "limits" % (k + 1, math.degrees(t)))
        # Written out per leg, each cos and sin taken once (the values, and the order of every
        # sum, are the loop's this replaced: the recorded bags replay bit-exact).
        (c0, s0), (c1, s1), (c2, s2) = self._u
        ct0, st0, ct1, st1, ct2, st2 = (math.cos(t0), math.sin(t0), math.cos(t1), math.sin(t1),
                                        math.cos(t2), math.sin(t2))
        radial = self._radial0 + L * ct0
        p1 = (radial * c0, radial * s0, L * st0)
        radial = self._radial0 + L * ct1
        p2 = (radial * c1, radial * s1, L * st1)
        radial = self._radial0 + L * ct2
        p3 = (radial * c2, radial * s2, L * st2)
        ex = (p2[0] - p1[0], p2[1] - p1[1], p2[2] - p1[2])
        d = math.sqrt(ex[0] * ex[0] + ex[1] * ex[1] + ex[2] * ex[2])
        ex = (ex[0] / d, ex[1] / d, ex[2] / d)
        a = (p3[0] - p1[0], p3[1] - p1[1], p3[2] - p1[2])
        i = ex[0] * a[0] + ex[1] * a[1] + ex[2] * a[2]
        ey = (a[0] - i * ex[0], a[1] - i * ex[1], a[2] - i * ex[2])
        en = math.sqrt(ey[0] * ey[0] + ey[1] * ey[1] + ey[2] * ey[2])
        if en < 1e-12:
            raise ArmKinematicsError("forward kinematics: the elbows are collinear")
        ey = (ey[0] / en, ey[1] / en, ey[2] / en)
        ez = (ex[1] * ey[2] - ex[2] * ey[1], ex[2] * ey[0] - ex[0] * ey[2], ex[0] * ey[1] - ex[1] * ey[0])
        if ez[2] < 0.0:
            ez = (-ez[0], -ez[1], -ez[2])
        j = ey[0] * a[0] + ey[1] * a[1] + ey[2] * a[2]
        xx = d / 2.0
        yy = (i * i + j * j - 2.0 * i * xx) / (2.0 * j)
        z2 = l * l - xx * xx - yy * yy
        if z2 < 0.0:
            raise ArmKinematicsError("forward kinematics: out of reach at theta = %r" % (theta,))
        zz = math.sqrt(z2)
        px = p1[0] + xx * ex[0] + yy * ey[0] + zz * ez[0]
        py = p1[1] + xx * ex[1] + yy * ey[1] + zz * ez[1]
        pz = p1[2] + xx * ex[2] + yy * ey[2] + zz * ez[2]
        # row i: the distal link p - e_i; b_i = row i . de_i/dtheta_i,
        # de_i/dtheta_i = (-L sin t_i c_i, -L sin t_i s_i, L cos t_i)
        r0 = (px - p1[0], py - p1[1], pz - p1[2])
        r1 = (px - p2[0], py - p2[1], pz - p2[2])
        r2 = (px - p3[0], py - p3[1], pz - p3[2])
        b0 = r0[0] * (-L * st0 * c0) + r0[1] * (-L * st0 * s0) + r0[2] * (L * ct0)
        b1 = r1[0] * (-L * st1 * c1) + r1[1] * (-L * st1 * s1) + r1[2] * (L * ct1)
        b2 = r2[0] * (-L * st2 * c2) + r2[1] * (-L * st2 * s2) + r2[2] * (L * ct2)
        A = (r0, r1, r2)
        # Regularity: |det A| / l^3 (the direct singularity, 1 for orthogonal links) and the
        # smallest |b_i| / (l L) (the inverse one), whichever is worse.
        det = _det(A)
        regularity = min(abs(det) / (l * l * l), min(abs(b0), abs(b1), abs(b2)) / (l * L))
        if regularity < self.min_regularity:
            raise ArmKinematicsError("singular configuration (regularity %.2e) at theta = %r"
                                     % (regularity, (t0, t1, t2)))
        x = (px, py, pz + self._gimbal_offset)
        return ArmSnapshot((t0, t1, t2), x, A, (b0, b1, b2), regularity, _inverse(A, det),
                           (ct0, ct1, ct2))

    def gravity_torques(self, snap: ArmSnapshot) -> Vec3:
        """dV/dtheta (Nm): the joint torques that hold the arm's own moving parts."""
        # The moving mass's share: (-g) m J[2, i] = J^T (0, 0, -g m) -> b_i (A^-T e_z)_i m (-g).
        up = snap.joint_torques((0.0, 0.0, self._moving_weight))
        k = self._link_gravity
        c = snap.cos_theta
        if c is None:
            t = snap.theta
            c = (math.cos(t[0]), math.cos(t[1]), math.cos(t[2]))
        return (k * c[0] + up[0], k * c[1] + up[1], k * c[2] + up[2])

    def f_manip(self, snap: ArmSnapshot) -> Vec3:
        """The wrist force (N) that holds the arm against gravity: J^-T dV/dtheta."""
        return snap.wrist_force(self.gravity_torques(snap))

    def carried(self, snap: ArmSnapshot, spring_torques: Sequence[float]) -> Vec3:
        """What the springs carry beyond the arm's own weight (N, on the payload): the wrist
        force of the spring torques less f_manip."""
        f, m = snap.wrist_force(spring_torques), self.f_manip(snap)
        return (f[0] - m[0], f[1] - m[1], f[2] - m[2])
