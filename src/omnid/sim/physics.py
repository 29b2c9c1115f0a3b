"""Team physics: one rigid payload carried by N Omnids (ball-joint gimbals) and pushed by humans.

Virtual time, fixed step (``DT`` = 1/800 s, the firmware loop).  Frames: ``world`` is z up,
gravity (0, 0, -9.81) m/s^2; each robot's ``base_link`` sits on the floor (z = 0) at (x, y, yaw)
in the world and its ``delta_base`` coincides with it (mount yaw 0, docs/conventions.md).

The payload is one rigid body (pose: COM position p (m) and rotation R, payload frame -> world;
twist: v (m/s) and world angular momentum Lw (kg m^2/s)).  Its mass properties are the *true*
payload's plus each arm's moving mass (omnid.model.dynamics.ArmMasses.moving_mass) lumped at the
grasp point; gravity acts on the payload mass only, at the true COM, because the wrist force each
arm applies is taken net of the arm's own weight (NOTES-modelling.md, "A workable team
simulation"):

    f_i = J^-T (tau_i - dV/dtheta)  = A^T ((tau_i - link_i cos theta_i) / b_i) - m_moving g z

with A, b the differentiated leg constraints at theta_i, which the arm is slaved to: theta_i =
IK(grasp point in delta_base).  A robot with a ``chain`` (omnid.sim.delta_chain.DeltaChain: the
arm as built, each leg's own lengths, solved numerically; what build_team gives every robot)
uses that chain's IK and statics; without one, the drawing's closed form below.  tau_i is the
springs' true torque (RobotState.tau_spring), which the firmware's drive computes with the
springs' sensing errors (omnid.sim.firmware.drive) and hands over through its plant
(omnid.sim.team.ArmPlant).

Per robot also: the gimbal bearings' Coulomb friction per axis (``gimbal_friction``, Nm, against
the payload's rotation relative to the base, regularised below 0.01 rad/s); wrist friction (an
elasto-plastic bristle, 3-D, delta_base axes: stiffness
``bristle_stiffness`` N/m, stiction ``stiction`` N, sliding ``coulomb`` N, so a payload at rest
stays at rest below the deadband) and a stiff damped penalty where the grasp leaves the 0.15 m
workspace sphere (or a joint passes its limit), counted in ``boundary_contacts`` (rising edges).
Bases: first-order lag (``base_lag`` s) of the chassis twist toward the commanded one, unless a
wheel plant drives it (RobotState.wheel_driven: the team runner's base firmware and its wheels).

An articulated payload is several rigid bodies (``bodies``), each with its own gravity load,
joined by ``hinges`` (HingeJoint): a stiff damped penalty holds the hinge point of parent and
child together and their hinge axes aligned, and leaves the rotation about the axis free (a
little viscous hinge friction).  Every body's frame is the payload frame at the nominal pose, so
grasps, handles and hinge points are all given in payload-frame coordinates; each robot and each
human acts on one body (RobotState.body, a human's ``body`` attribute, default 0).

Integration is semi-implicit Euler: v and Lw first, then p and R with the new velocities
(R by Rodrigues' formula, re-orthonormalised every step).  Pure Python floats on the hot path.
"""
import math
from dataclasses import dataclass, field
from typing import Callable, List, Optional, Sequence, Tuple

import numpy as np

from omnid.model.delta import DeltaGeometry
from omnid.model.dynamics import ArmMasses
from omnid.model.rotations import rotation_from_rpy
from omnid.sim.delta_chain import DeltaChain
from omnid.sim.rigid import RigidBody, combined_body, cross, matmul, vec3  # noqa: F401 (re-export)

G = 9.81
"""m/s^2, magnitude of gravity (world -z)."""
DT = 1.0 / 800.0
"""s, the physics step (one firmware loop tick)."""

Vec = List[float]


def scalar_ik(geometry: DeltaGeometry, x: Sequence[float]) -> Optional[Vec]:
    """Closed-form IK (omnid.model.delta.inverse_kinematics, outward knee) in floats: theta (3,)
    rad for the gimbal centre at x (m, delta_base), or None when out of reach."""
    px, py, pz = x[0], x[1], x[2] - geometry.gimbal_offset
    L, l = geometry.proximal_length, geometry.distal_length
    r0 = geometry.base_radius - geometry.platform_radius
    out = []
    for c, s in _LEGS:
        along = px * c + py * s
        across = -px * s + py * c
        a = along - r0
        rho = math.hypot(a, pz)
        if rho < 1e-12:
            return None
        cc = (a * a + across * across + pz * pz + L * L - l * l) / (2.0 * L * rho)
        if abs(cc) > 1.0:
            return None
        t = math.atan2(pz, a) - math.acos(cc)
        out.append((t + math.pi) % (2.0 * math.pi) - math.pi)
    return out


_LEGS = [(math.cos(a), math.sin(a)) for a in (0.0, 2.0 * math.pi / 3, 4.0 * math.pi / 3)]


def wrist_force(geometry: DeltaGeometry, masses: ArmMasses, theta: Sequence[float],
                x: Sequence[float], tau: Sequence[float], g: float = G) -> Vec:
    """f = J^-T (tau - dV/dtheta) (N, delta_base) at theta (rad) with gimbal centre x (m):
    the force the arm applies to the payload beyond holding its own moving parts."""
    L = geometry.proximal_length
    r0 = geometry.base_radius - geometry.platform_radius
    p = (x[0], x[1], x[2] - geometry.gimbal_offset)
    link = g * (masses.proximal_mass * masses.proximal_com_fraction * L + 0.5 * masses.distal_mass * L)
    f = [0.0, 0.0, -g * masses.moving_mass]
    for (c, s), t, tq in zip(_LEGS, theta, tau):
        ct, st = math.cos(t), math.sin(t)
        radial = r0 + L * ct
        r = (p[0] - radial * c, p[1] - radial * s, p[2] - L * st)
        b = r[0] * (-L * st * c) + r[1] * (-L * st * s) + r[2] * (L * ct)
        q = (tq - link * ct) / b
        f[0] += r[0] * q
        f[1] += r[1] * q
        f[2] += r[2] * q
    return f


class _Geo:
    """A DeltaGeometry's numbers for the unrolled per-tick kinematics below (geometry is frozen)."""

    def __init__(self, geometry: DeltaGeometry) -> None:
        self.geometry = geometry
        self.L, self.l = geometry.proximal_length, geometry.distal_length
        self.r0 = geometry.base_radius - geometry.platform_radius
        self.goff = geometry.gimbal_offset
        self.L2, self.l2 = self.L * self.L, self.l * self.l


def _ik3(gc: _Geo, px: float, py: float, z: float) -> Optional[Vec]:
    """scalar_ik written out for the three legs (the same operations in the same order)."""
    pz = z - gc.goff
    L, r0, L2, l2 = gc.L, gc.r0, gc.L2, gc.l2
    pz2 = pz * pz
    two_pi, pi = 2.0 * math.pi, math.pi
    out = []
    for c, s in _LEGS:
        a = (px * c + py * s) - r0
        across = -px * s + py * c
        rho = math.hypot(a, pz)
        if rho < 1e-12:
            return None
        cc = (a * a + across * across + pz2 + L2 - l2) / (2.0 * L * rho)
        if abs(cc) > 1.0:
            return None
        t = math.atan2(pz, a) - math.acos(cc)
        out.append((t + pi) % two_pi - pi)
    return out


def _wrist_force3(gc: _Geo, link: float, moving_weight: float, theta: Sequence[float],
                  x: Sequence[float], tau: Sequence[float], rates: Optional[list] = None) -> Vec:
    """wrist_force written out (link = g (m_p c_p L + m_d L / 2), moving_weight = g m_moving);
    ``rates`` gets each leg's d theta / dx (rad/m, delta_base), as DeltaChain.wrist_force's."""
    L, r0 = gc.L, gc.r0
    p0, p1, p2 = x[0], x[1], x[2] - gc.goff
    f0, f1, f2 = 0.0, 0.0, -moving_weight
    for (c, s), t, tq in zip(_LEGS, theta, tau):
        ct, st = math.cos(t), math.sin(t)
        radial = r0 + L * ct
        r_0, r_1, r_2 = p0 - radial * c, p1 - radial * s, p2 - L * st
        b = r_0 * (-L * st * c) + r_1 * (-L * st * s) + r_2 * (L * ct)
        q = (tq - link * ct) / b
        f0 += r_0 * q
        f1 += r_1 * q
        f2 += r_2 * q
        if rates is not None:
            rates.append((r_0 / b, r_1 / b, r_2 / b))
    return [f0, f1, f2]


def _spd_inverse(A: Sequence[Sequence[float]]) -> List[List[float]]:
    """The inverse of a symmetric positive definite matrix given by its upper triangle (A[p][q],
    q >= p), by Cholesky (A = L L^T) in plain floats: no BLAS call on the 800 Hz path (a numpy
    inverse there cost milliseconds a step in the ROS sim node, against its other threads)."""
    n = len(A)
    L = [[0.0] * n for _ in range(n)]
    for j in range(n):
        Lj = L[j]
        acc = A[j][j]
        for k in range(j):
            acc -= Lj[k] * Lj[k]
        d = math.sqrt(acc)
        Lj[j] = d
        for i in range(j + 1, n):
            Li = L[i]
            acc = A[j][i]
            for k in range(j):
                acc -= Li[k] * Lj[k]
            Li[j] = acc / d
    # L^-1 (lower), then A^-1 = L^-T L^-1
    Linv = [[0.0] * n for _ in range(n)]
    for i in range(n):
        Linv[i][i] = 1.0 / L[i][i]
        for j in range(i):
            acc = 0.0
            for k in range(j, i):
                acc -= L[i][k] * Linv[k][j]
            Linv[i][j] = acc / L[i][i]
    return [[sum(Linv[k][p] * Linv[k][q] for k in range(max(p, q), n)) for q in range(n)]
            for p in range(n)]


def joint_torques_for(geometry: DeltaGeometry, masses: ArmMasses, theta: Sequence[float],
                      x: Sequence[float], f: Sequence[float], g: float = G) -> Vec:
    """Inverse of wrist_force: tau = J^T f + dV/dtheta (Nm) for a wrist force f (N)."""
    base = wrist_force(geometry, masses, theta, x, (0.0, 0.0, 0.0), g)  # = -J^-T dV/dtheta
    # tau = J^T (f - base) with J^T = B A^-T: solve A^T s = (f - base), tau_i = b_i s_i.
    L = geometry.proximal_length
    r0 = geometry.base_radius - geometry.platform_radius
    p = (x[0], x[1], x[2] - geometry.gimbal_offset)
    rows, bs = [], []
    for (c, s), t in zip(_LEGS, theta):
        ct, st = math.cos(t), math.sin(t)
        radial = r0 + L * ct
        r = (p[0] - radial * c, p[1] - radial * s, p[2] - L * st)
        rows.append(r)
        bs.append(r[0] * (-L * st * c) + r[1] * (-L * st * s) + r[2] * (L * ct))
    s_ = np.linalg.solve(np.array(rows).T, np.array(f, float) - np.array(base))
    return [float(bs[k] * s_[k]) for k in range(3)]


@dataclass
class RobotState:
    """One Omnid in the physics.  Base pose x, y (m), yaw (rad) in the world; twist (v_x, v_y
    m/s, omega_z rad/s, base_link) actual and commanded; grasp (payload-frame point, m) and
    grasp_rpy; the true arm masses; the springs' sensing errors, torque gain (1 + gain) and bias
    (Nm) of the sensed spring torque (the team's firmware is built with them: the physics itself
    is given true torques); friction parameters (N, N/m, N s/m)."""

    grasp: Tuple[float, float, float]
    body: int = 0
    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0
    grasp_rpy: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    masses: ArmMasses = ArmMasses()
    torque_gain_error: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    torque_bias: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    stiction: float = 0.0
    coulomb: float = 0.0
    bristle_stiffness: float = 3000.0
    bristle_damping: float = 200.0
    twist: Vec = field(default_factory=lambda: [0.0, 0.0, 0.0])
    twist_cmd: Vec = field(default_factory=lambda: [0.0, 0.0, 0.0])
    # derived each step
    theta: Vec = field(default_factory=lambda: [0.0, 0.0, 0.0])
    wrist: Vec = field(default_factory=lambda: [0.0, 0.0, 0.0])
    tau_spring: Vec = field(default_factory=lambda: [0.0, 0.0, 0.0])  # Nm, true (the firmware's)
    anchor: Optional[Vec] = None
    force: Vec = field(default_factory=lambda: [0.0, 0.0, 0.0])
    in_contact: bool = False
    contacts: int = 0
    max_torque: float = 0.0
    wheel_driven: bool = False  # the twist is set by a wheel plant (omnid.sim.team.BasePlant)
    # the arm as built (omnid.sim.delta_chain.DeltaChain: each leg's own lengths, solved as a
    # closed chain); None: the drawing's closed form below
    chain: Optional[DeltaChain] = None
    # Nm, per axis (delta_base x, y, z): the gimbal's bearings' Coulomb friction on the payload
    gimbal_friction: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    # the arm's inertia (TeamPhysics.arm_inertia), derived each step: each leg's d theta / dx
    # (rad/m, delta_base) now and a step ago, the grasp's velocity relative to the base (m/s,
    # delta_base), the base's velocity under the grasp (m/s, world x, y) now and a step ago, and
    # the grasp point (m, world)
    rates: Optional[list] = None
    rates_prev: Optional[list] = None
    vrel: Vec = field(default_factory=lambda: [0.0, 0.0, 0.0])
    vbase: Optional[Tuple[float, float]] = None
    vbase_prev: Optional[Tuple[float, float]] = None
    grasp_world: Sequence[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])


Wrench = Callable[[float, RigidBody], Tuple[Sequence[float], ...]]
"""A human: (t s, payload) -> (force (3,) N world, payload-frame point (3,) m where it acts[,
torque (3,) Nm world])."""


@dataclass
class Stand:
    """A floor stand under payload-frame ``point`` (m): unilateral penalty below world height
    ``z`` (m), ``stiffness`` N/m, ``damping`` N s/m, plus horizontal viscous grip (N s/m)."""

    point: Tuple[float, float, float]
    z: float
    stiffness: float = 1.0e6
    damping: float = 4.0e3
    grip: float = 2.0e3
    force: Vec = field(default_factory=lambda: [0.0, 0.0, 0.0])


@dataclass
class HingeJoint:
    """A hinge between bodies ``parent`` and ``child`` at payload-frame ``point`` (m) about the
    payload-frame unit ``axis``: point penalty ``stiffness`` N/m and ``damping`` N s/m, axis
    alignment penalty ``angular_stiffness`` Nm/rad and ``angular_damping`` Nm s/rad, viscous
    ``friction`` Nm s/rad about the axis.  ``force`` (N, world): what the hinge applies to the
    child (the parent gets its opposite), for inspection."""

    parent: int
    child: int
    point: Tuple[float, float, float]
    axis: Tuple[float, float, float] = (0.0, 0.0, 1.0)
    stiffness: float = 1.0e5
    damping: float = 800.0
    angular_stiffness: float = 2.0e3
    angular_damping: float = 60.0
    friction: float = 0.05
    force: Vec = field(default_factory=lambda: [0.0, 0.0, 0.0])

    def angle(self, bodies: Sequence[RigidBody]) -> float:
        """The hinge angle (rad): the child's rotation about the axis relative to the parent,
        0 at the nominal pose."""
        Rp, Rc = bodies[self.parent].R, bodies[self.child].R
        a = self.axis
        # a reference direction perpendicular to the axis, in payload coordinates
        ref = (1.0, 0.0, 0.0) if abs(a[0]) < 0.9 else (0.0, 1.0, 0.0)
        d = sum(ref[k] * a[k] for k in range(3))
        u = [ref[k] - d * a[k] for k in range(3)]
        up = [sum(Rp[r][k] * u[k] for k in range(3)) for r in range(3)]
        uc = [sum(Rc[r][k] * u[k] for k in range(3)) for r in range(3)]
        aw = [sum(Rp[r][k] * a[k] for k in range(3)) for r in range(3)]
        cr = cross(up, uc)
        return math.atan2(sum(cr[k] * aw[k] for k in range(3)), sum(up[k] * uc[k] for k in range(3)))


class TeamPhysics:
    """The payload, the robots, the humans and an optional stand, stepped in virtual time.

    body: the combined RigidBody, or a list of them (an articulated payload, joined by
    ``hinges``); payload_mass (kg) and payload_com (payload frame, m): where gravity acts (per
    body when a list); geometry, stiffness (k, Nm/rad): the Delta and its springs; base_lag (s);
    gravity: False for free-flight tests; boundary_stiffness (N/m), boundary_damping (N s/m):
    the hard-stop penalty; limit_stiffness (Nm/rad) at the joint limits.
    """

    def __init__(self, body, payload_mass, payload_com,
                 geometry: DeltaGeometry, robots: Sequence[RobotState], stiffness: float = 60.1,
                 base_lag: float = 0.1, gravity: bool = True, stand: Optional[Stand] = None,
                 humans: Sequence[Wrench] = (), boundary_stiffness: float = 2.0e4,
                 boundary_damping: float = 300.0, limit_stiffness: float = 300.0,
                 hinges: Sequence[HingeJoint] = (), arm_inertia: bool = True) -> None:
        if isinstance(body, RigidBody):
            body, payload_mass, payload_com = [body], [payload_mass], [payload_com]
        self.bodies = list(body)  # type: List[RigidBody]
        self.body = self.bodies[0]
        self.loads = [(float(m), tuple(float(c) for c in com))
                      for m, com in zip(payload_mass, payload_com)]
        if len(self.loads) != len(self.bodies):
            raise ValueError("payload_mass/payload_com: one per body (%d), got %d"
                             % (len(self.bodies), len(self.loads)))
        self.payload_mass = sum(m for m, _ in self.loads)
        self.payload_com = self.loads[0][1]
        self.hinges = list(hinges)
        self.geometry = geometry
        self.home = [float(v) for v in geometry.home_position]
        self.robots = list(robots)
        self.k = float(stiffness)
        self.base_lag = float(base_lag)
        self.g = G if gravity else 0.0
        self.stand = stand
        self.humans = list(humans)
        self.kb, self.cb, self.kl = boundary_stiffness, boundary_damping, limit_stiffness
        self.arm_inertia = bool(arm_inertia)
        self.arm_refresh = 8  # steps between inversions of the arms' inertia (a control tick)
        self._arm_cache = {}  # type: dict
        self.t = 0.0
        self.ticks = 0
        self.human_force = [0.0, 0.0, 0.0]   # N, world: the humans' total force
        self.human_torque = [0.0, 0.0, 0.0]  # Nm, world, about the body's COM
        self._gc = None  # type: Optional[_Geo]
        self._mass_terms_cache = {}  # type: dict
        self.update_kinematics()

    def _geo(self) -> _Geo:
        """The geometry's numbers for the unrolled kinematics (rebuilt if geometry is replaced)."""
        gc = self._gc
        if gc is None or gc.geometry is not self.geometry:
            gc = self._gc = _Geo(self.geometry)
        return gc

    def _mass_terms(self, masses: ArmMasses) -> Tuple[float, float]:
        """(link, moving_weight) of wrist_force for these masses and the current g and geometry."""
        key = id(masses)
        g, L = self.g, self.geometry.proximal_length
        hit = self._mass_terms_cache.get(key)
        if hit is None or hit[0] is not masses or hit[1] != g or hit[2] != L:
            link = g * (masses.proximal_mass * masses.proximal_com_fraction * L
                        + 0.5 * masses.distal_mass * L)
            hit = (masses, g, L, link, g * masses.moving_mass)
            self._mass_terms_cache[key] = hit
        return hit[3], hit[4]

    @staticmethod
    def _chain_terms_of(r: RobotState, g: float) -> Tuple[List[float], float]:
        """(each leg's link weight, the moving weight) of a robot's chain and masses at g."""
        m, chain = r.masses, r.chain
        assert chain is not None  # (asked for robots with a chain only)
        links = [g * (m.proximal_mass * m.proximal_com_fraction * leg.proximal
                      + 0.5 * m.distal_mass * leg.proximal)
                 for leg in chain.legs]
        return links, g * m.moving_mass

    def _chain_terms(self, r: RobotState) -> Tuple[List[float], float]:
        """(each leg's link weight g (m_p c_p L_i + m_d L_i / 2), moving weight g m_moving) for a
        robot's own chain and masses."""
        key = ("chain", id(r))
        g = self.g
        hit = self._mass_terms_cache.get(key)
        if hit is None or hit[0] is not r.masses or hit[1] is not r.chain or hit[2] != g:
            links, moving = self._chain_terms_of(r, g)
            hit = (r.masses, r.chain, g, links, moving)
            self._mass_terms_cache[key] = hit
        return hit[3], hit[4]

    def _joint_inertias(self, r: RobotState) -> Tuple[float, float, float]:
        """kg m^2 about each proximal joint of robot r: the link's own inertia about its axis
        (proximal_inertia about its COM, moved to the joint) and half its distal pair at the
        knee, with each leg's own length when the robot has a chain."""
        key = ("inertia", id(r))
        hit = self._mass_terms_cache.get(key)
        if hit is None or hit[0] is not r.masses or hit[1] is not r.chain \
                or hit[2] is not self.geometry:
            m = r.masses
            lengths = [leg.proximal for leg in r.chain.legs] if r.chain is not None \
                else [self.geometry.proximal_length] * 3
            inertias = vec3(m.proximal_inertia
                            + m.proximal_mass * (m.proximal_com_fraction * L) ** 2
                            + 0.5 * m.distal_mass * L * L for L in lengths)
            hit = (r.masses, r.chain, self.geometry, inertias)
            self._mass_terms_cache[key] = hit
        return hit[3]

    def _gimbal_torque(self, r: RobotState, w: Sequence[float]) -> Optional[Vec]:
        """The gimbal bearings' friction torque (Nm, world) on the payload: per delta_base axis a
        Coulomb torque against the payload's rotation relative to the base, regularised over
        0.01 rad/s (so a payload at rest is not chattered); None when frictionless."""
        gf = r.gimbal_friction
        if not (gf[0] or gf[1] or gf[2]):
            return None
        c, s = math.cos(r.yaw), math.sin(r.yaw)
        wz = w[2] - r.twist[2]
        wx, wy = c * w[0] + s * w[1], -s * w[0] + c * w[1]  # world -> delta_base
        t = [-gf[0] * max(-1.0, min(1.0, wx / 0.01)), -gf[1] * max(-1.0, min(1.0, wy / 0.01)),
             -gf[2] * max(-1.0, min(1.0, wz / 0.01))]
        return [c * t[0] - s * t[1], s * t[0] + c * t[1], t[2]]

    # -- kinematics ------------------------------------------------------------------------------
    def _to_delta(self, r: RobotState, w: Sequence[float]) -> Vec:
        c, s = math.cos(r.yaw), math.sin(r.yaw)
        dx, dy = w[0] - r.x, w[1] - r.y
        return [c * dx + s * dy, -s * dx + c * dy, w[2]]

    def _rel_velocity(self, r: RobotState, gw: Sequence[float], w: Sequence[float]) -> Vec:
        """Velocity (m/s, delta_base) of the grasp point relative to the robot's base."""
        b = self.body
        vg = cross(w, [gw[0] - b.p[0], gw[1] - b.p[1], gw[2] - b.p[2]])
        c, s = math.cos(r.yaw), math.sin(r.yaw)
        vbx = c * r.twist[0] - s * r.twist[1] - r.twist[2] * (gw[1] - r.y)
        vby = s * r.twist[0] + c * r.twist[1] + r.twist[2] * (gw[0] - r.x)
        rx, ry = b.v[0] + vg[0] - vbx, b.v[1] + vg[1] - vby
        return [c * rx + s * ry, -s * rx + c * ry, b.v[2] + vg[2]]

    def update_kinematics(self) -> None:
        """theta and the wrist position of every robot from the current poses."""
        geo = self.geometry
        gc = self._geo()
        ws = geo.workspace_radius
        h0, h1, h2 = self.home
        bodies = self.bodies
        for r in self.robots:
            w = bodies[r.body].point(r.grasp)
            c, s = math.cos(r.yaw), math.sin(r.yaw)  # _to_delta, written out
            dx, dy = w[0] - r.x, w[1] - r.y
            x = [c * dx + s * dy, -s * dx + c * dy, w[2]]
            r.wrist = x
            d0, d1, d2 = x[0] - h0, x[1] - h1, x[2] - h2
            dist = math.sqrt(d0 ** 2 + d1 ** 2 + d2 ** 2)
            xs = x if dist <= ws else [h0 + d0 * ws / dist, h1 + d1 * ws / dist,
                                       h2 + d2 * ws / dist]
            chain = r.chain
            theta = _ik3(gc, xs[0], xs[1], xs[2]) if chain is None \
                else chain.solve(xs, r.theta)
            if theta is not None:
                r.theta = theta
            if r.anchor is None:
                r.anchor = list(x)

    def add_mass(self, kg: float) -> None:
        """``kg`` more at body 0's load point (a tool left on the payload, a mass hung at a bare
        wrist; negative takes it off): the weight gravity pulls and the body's inertial mass."""
        m0, com0 = self.loads[0]
        self.loads[0] = (m0 + kg, com0)
        self.payload_mass += kg
        self.body.mass += kg

    def gimbal_angles(self, i: int) -> Vec:
        """alpha (x, y, z) rad of robot i: R_delta_wrist = Rz(-yaw) R_payload R(grasp_rpy)."""
        r = self.robots[i]
        W = self.bodies[r.body].R
        if any(r.grasp_rpy):
            W = matmul(W, rotation_from_rpy(*r.grasp_rpy).tolist())
        c, s = math.cos(r.yaw), math.sin(r.yaw)
        Wa, _, W2 = W
        w00 = c * Wa[0] + s * W[1][0]  # W0[0] and W1[0]; the other entries are not used
        w10 = -s * Wa[0] + c * W[1][0]
        ay = math.asin(max(-1.0, min(1.0, -W2[0])))
        return [math.atan2(W2[1], W2[2]), ay, math.atan2(w10, w00)]

    # -- forces ----------------------------------------------------------------------------------
    @staticmethod
    def _apply(b: RigidBody, F: Vec, T: Vec, force: Sequence[float],
               point_w: Sequence[float]) -> Vec:
        """Add a world force at a world point to body b's net force F and torque T (about its
        COM); returns the force's moment (Nm)."""
        m = cross([point_w[k] - b.p[k] for k in range(3)], force)
        for k in range(3):
            F[k] += force[k]
            T[k] += m[k]
        return m

    def _hinge(self, j: HingeJoint, ws: Sequence[Vec], Fs: List[Vec], Ts: List[Vec]) -> None:
        """The hinge's penalty forces and torques on its parent and child."""
        bp, bc = self.bodies[j.parent], self.bodies[j.child]
        wp, wc = ws[j.parent], ws[j.child]
        pp, pc = bp.point(j.point), bc.point(j.point)
        rp = [pp[k] - bp.p[k] for k in range(3)]
        rc = [pc[k] - bc.p[k] for k in range(3)]
        vp = [bp.v[k] + cross(wp, rp)[k] for k in range(3)]
        vc = [bc.v[k] + cross(wc, rc)[k] for k in range(3)]
        f = [-j.stiffness * (pc[k] - pp[k]) - j.damping * (vc[k] - vp[k]) for k in range(3)]
        j.force = f
        self._apply(bc, Fs[j.child], Ts[j.child], f, pc)
        self._apply(bp, Fs[j.parent], Ts[j.parent], [-x for x in f], pp)
        a = j.axis
        ap = [sum(bp.R[r][k] * a[k] for k in range(3)) for r in range(3)]
        ac = [sum(bc.R[r][k] * a[k] for k in range(3)) for r in range(3)]
        wr = [wc[k] - wp[k] for k in range(3)]
        along = sum(wr[k] * ap[k] for k in range(3))
        e = cross(ac, ap)  # turns the child's axis toward the parent's
        tau = [j.angular_stiffness * e[k] - j.angular_damping * (wr[k] - along * ap[k])
               - j.friction * along * ap[k] for k in range(3)]
        for k in range(3):
            Ts[j.child][k] += tau[k]
            Ts[j.parent][k] -= tau[k]

    def true_torques(self, r: RobotState) -> Vec:
        """The physical spring torques (Nm): what the firmware's drive gave the plant."""
        return list(r.tau_spring)

    def _robot_force(self, r: RobotState, w: Sequence[float],
                     gw: Optional[Sequence[float]] = None) -> Vec:
        """World force (N) robot r applies to the payload at its grasp: springs, friction, stops.
        ``gw``: the grasp point in the world (m), when the caller has it already."""
        geo = self.geometry
        tau = list(r.tau_spring)
        r.max_torque = max(r.max_torque, max(abs(tau[0]), abs(tau[1]), abs(tau[2])))
        contact = False
        jmin, jmax = geo.joint_min, geo.joint_max
        theta = r.theta
        for k in range(3):  # joint hard stops
            t = theta[k]
            if t < jmin:
                tau[k] += self.kl * (jmin - t)
                contact = True
            elif t > jmax:
                tau[k] -= self.kl * (t - jmax)
                contact = True
        x = r.wrist
        rates = [] if self.arm_inertia else None  # type: Optional[list]
        if r.chain is not None:
            f = r.chain.wrist_force(theta, x, tau, *self._chain_terms(r), rates=rates)
        else:
            link, moving_weight = self._mass_terms(r.masses)
            gc = self._gc
            if gc is None or gc.geometry is not geo:
                gc = self._geo()
            f = _wrist_force3(gc, link, moving_weight, theta, x, tau, rates)
        b = self.bodies[r.body]
        if gw is None:
            gw = b.point(r.grasp)
        # _rel_velocity, written out (same operations, same order)
        bp, bv = b.p, b.v
        a0, a1, a2 = gw[0] - bp[0], gw[1] - bp[1], gw[2] - bp[2]
        w0, w1, w2 = w[0], w[1], w[2]
        vg0, vg1, vg2 = w1 * a2 - w2 * a1, w2 * a0 - w0 * a2, w0 * a1 - w1 * a0
        c, s = math.cos(r.yaw), math.sin(r.yaw)
        tw0, tw1, tw2 = r.twist
        vbx = c * tw0 - s * tw1 - tw2 * (gw[1] - r.y)
        vby = s * tw0 + c * tw1 + tw2 * (gw[0] - r.x)
        rx, ry = bv[0] + vg0 - vbx, bv[1] + vg1 - vby
        vrel = [c * rx + s * ry, -s * rx + c * ry, bv[2] + vg2]
        if rates is not None:  # what _arm_inertia reads; nothing to keep with it off
            r.rates_prev, r.rates = r.rates, rates
            r.vrel, r.grasp_world = vrel, gw
            r.vbase_prev, r.vbase = r.vbase, (vbx, vby)
        home = self.home
        d = [x[0] - home[0], x[1] - home[1], x[2] - home[2]]
        dist = math.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
        if dist > geo.workspace_radius:  # the workspace hard stop
            n = [v / dist for v in d]
            vn = sum(vrel[k] * n[k] for k in range(3))
            mag = max(0.0, self.kb * (dist - geo.workspace_radius) + self.cb * vn)
            f = [f[k] - mag * n[k] for k in range(3)]
            contact = True
        if contact and not r.in_contact:
            r.contacts += 1
        r.in_contact = contact
        if r.stiction > 0.0:  # elasto-plastic bristle friction
            # breakaway on the bristle's deflection; damping only while it sticks; |f| <= stiction
            kb, a = r.bristle_stiffness, r.anchor
            assert a is not None  # (update_kinematics sets it)
            fs = [-kb * (x[0] - a[0]), -kb * (x[1] - a[1]), -kb * (x[2] - a[2])]
            mag = math.sqrt(fs[0] ** 2 + fs[1] ** 2 + fs[2] ** 2)
            if mag > r.stiction:
                ft = [v * r.coulomb / mag for v in fs]
                r.anchor = [x[k] + ft[k] / kb for k in range(3)]
            else:
                bd = r.bristle_damping
                ft = [fs[0] - bd * vrel[0], fs[1] - bd * vrel[1], fs[2] - bd * vrel[2]]
                mag = math.sqrt(ft[0] ** 2 + ft[1] ** 2 + ft[2] ** 2)
                if mag > r.stiction:
                    ft = [v * r.stiction / mag for v in ft]
            f = [f[0] + ft[0], f[1] + ft[1], f[2] + ft[2]]
        fw = [c * f[0] - s * f[1], s * f[0] + c * f[1], f[2]]
        r.force = fw
        return fw

    def _arm_inertia(self, i: int, b: RigidBody, w: Sequence[float], F: Vec, T: Vec,
                     h: float) -> None:
        """Replace body i's net force F and torque T (about its COM) with what the body gets once
        the proximal links of its robots turn with it (the arms are rigidly grasped, so their
        joints accelerate with the payload).

        Each leg's joint turns at theta_j' = g_j . v_rel (g_j = d theta_j / dx, v_rel the grasp's
        velocity relative to the base) and takes I_j theta_j'' = I_j (g_j . a_rel + g_j' . v_rel)
        to accelerate, which by virtual work is the wrist force -g_j I_j theta_j''.  Summed over
        the legs, the arm's force on the payload is -Lambda a_rel + e, with Lambda = sum I_j g_j
        g_j^T (kg, configuration-dependent; the platform's, gimbal's and distal links' mass is
        lumped on the body already) and e = -sum g_j I_j (g_j' . v_rel), g_j' by the difference
        over the last step.  a_rel = a - d x alpha + omega x (omega x d) - a_base for the body's
        (a, alpha), the grasp's lever d from the COM and the base's acceleration under the grasp
        (its velocity's difference over the last step; the base frame's own rotation rate in
        a_rel is left out, a few mm/s^2 at the bases' 0.2 rad/s).  Newton-Euler in (a, alpha) is
        then A (a, alpha) = rhs with A = blkdiag(m 1, I_world) + sum_j I_j u_j u_j^T, u_j = (g_j,
        d x g_j) in world axes: symmetric positive definite, inverted every ``arm_refresh``
        steps (the pose moves millimetres in that time) and applied every step.
        The body then gets F = m a and T = I_world alpha + omega x L."""
        cache = self._arm_cache.get(i, False)  # False: not built yet; None: no arm on this body
        if cache is False or self.ticks % self.arm_refresh == 0:
            robots = [r for r in self.robots if r.body == i and r.rates]
            cache = self._arm_factor(b, robots) if robots else None
            self._arm_cache[i] = cache
        if cache is None:
            return
        P, parts = cache
        Lw = b.Lw
        w0, w1, w2 = w
        g0 = w1 * Lw[2] - w2 * Lw[1]
        g1 = w2 * Lw[0] - w0 * Lw[2]
        g2 = w0 * Lw[1] - w1 * Lw[0]
        r0, r1, r2, r3, r4, r5 = F[0], F[1], F[2], T[0] - g0, T[1] - g1, T[2] - g2
        for r, (d0, d1, d2), legs in parts:
            vb, vq = r.vbase, r.vbase_prev
            if vq is not None:
                ab0, ab1 = (vb[0] - vq[0]) / h, (vb[1] - vq[1]) / h
            else:
                ab0 = ab1 = 0.0
            wd0, wd1, wd2 = w1 * d2 - w2 * d1, w2 * d0 - w0 * d2, w0 * d1 - w1 * d0
            q0 = ab0 - (w1 * wd2 - w2 * wd1)
            q1 = ab1 - (w2 * wd0 - w0 * wd2)
            q2 = w1 * wd0 - w0 * wd1
            g, gp = r.rates, r.rates_prev
            v0, v1, v2 = r.vrel
            E0 = E1 = E2 = 0.0
            for j in range(3):
                Ij, (u0, u1, u2, _, _, _) = legs[j]
                k = u0 * q0 + u1 * q1 + u2 * q2
                if gp:
                    gx, gy, gz = g[j]
                    px, py, pz = gp[j]
                    k -= ((gx - px) * v0 + (gy - py) * v1 + (gz - pz) * v2) / h
                k *= Ij
                E0 += k * u0
                E1 += k * u1
                E2 += k * u2
            r0 += E0
            r1 += E1
            r2 += E2
            r3 += d1 * E2 - d2 * E1
            r4 += d2 * E0 - d0 * E2
            r5 += d0 * E1 - d1 * E0
        # (F, T - omega x L) = blkdiag(m 1, I_world) A^-1 rhs, P cached with the factor
        out = [row[0] * r0 + row[1] * r1 + row[2] * r2 + row[3] * r3 + row[4] * r4 + row[5] * r5
               for row in P]
        F[0], F[1], F[2] = out[0], out[1], out[2]
        T[0], T[1], T[2] = out[3] + g0, out[4] + g1, out[5] + g2

    def _arm_factor(self, b: RigidBody, robots: Sequence[RobotState]) -> tuple:
        """(blkdiag(m 1, I_world) A^-1, per robot (robot, lever d, [(I_j, u_j)])) for
        _arm_inertia, at the current pose."""
        m = b.mass
        R = b.R
        I = b.I
        RI = [[R[p][0] * I[0][k] + R[p][1] * I[1][k] + R[p][2] * I[2][k] for k in range(3)]
              for p in range(3)]
        Iw = [[RI[p][0] * R[q][0] + RI[p][1] * R[q][1] + RI[p][2] * R[q][2] for q in range(3)]
              for p in range(3)]
        A = [[m, 0.0, 0.0, 0.0, 0.0, 0.0], [0.0, m, 0.0, 0.0, 0.0, 0.0],
             [0.0, 0.0, m, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0] + Iw[0], [0.0, 0.0, 0.0] + Iw[1],
             [0.0, 0.0, 0.0] + Iw[2]]
        bp = b.p
        parts = []
        for r in robots:
            inertias = self._joint_inertias(r)
            c, s = math.cos(r.yaw), math.sin(r.yaw)  # delta_base -> world: Rz(yaw)
            gw = r.grasp_world
            d0, d1, d2 = gw[0] - bp[0], gw[1] - bp[1], gw[2] - bp[2]
            legs = []
            rates = r.rates
            assert rates is not None  # (_arm_inertia passes the robots with rates only)
            for j in range(3):
                Ij = inertias[j]
                gx, gy, gz = rates[j]
                ux, uy = c * gx - s * gy, s * gx + c * gy
                u = (ux, uy, gz, d1 * gz - d2 * uy, d2 * ux - d0 * gz, d0 * uy - d1 * ux)
                legs.append((Ij, u))
                for p in range(6):  # the upper triangle
                    ip = Ij * u[p]
                    row = A[p]
                    for q in range(p, 6):
                        row[q] += ip * u[q]
            parts.append((r, (d0, d1, d2), legs))
        inv = _spd_inverse(A)  # symmetric positive definite: the mass and inertia are > 0
        P = [[m * v for v in inv[p]] for p in range(3)]
        P += [[Iw[p][0] * inv[3][q] + Iw[p][1] * inv[4][q] + Iw[p][2] * inv[5][q]
               for q in range(6)] for p in range(3)]
        return P, parts

    def step(self, h: float = DT) -> None:
        """Advance everything by h (s): forces at the current state, then integrate."""
        bodies = self.bodies
        if len(bodies) == 1:
            b = bodies[0]
            w = b.omega()
            bp = b.p
            m, com = self.loads[0]
            F = [0.0, 0.0, -m * self.g]
            gp = b.point(com)
            T = cross([gp[0] - bp[0], gp[1] - bp[1], gp[2] - bp[2]], F)
            robot_force = self._robot_force
            for r in self.robots:
                gw = b.point(r.grasp)
                f0, f1, f2 = robot_force(r, w, gw)
                F[0] += f0
                F[1] += f1
                F[2] += f2
                d0, d1, d2 = gw[0] - bp[0], gw[1] - bp[1], gw[2] - bp[2]
                T[0] += d1 * f2 - d2 * f1
                T[1] += d2 * f0 - d0 * f2
                T[2] += d0 * f1 - d1 * f0
                tg = self._gimbal_torque(r, w)
                if tg is not None:
                    T[0] += tg[0]
                    T[1] += tg[1]
                    T[2] += tg[2]
            Fs, Ts, ws = [F], [T], [w]
        else:
            ws = [b.omega() for b in bodies]
            Fs, Ts = [], []
            for b, (m, com) in zip(bodies, self.loads):
                F = [0.0, 0.0, -m * self.g]
                gp = b.point(com)
                Fs.append(F)
                Ts.append(cross([gp[k] - b.p[k] for k in range(3)], F))
            for r in self.robots:
                b = bodies[r.body]
                gw = b.point(r.grasp)
                self._apply(b, Fs[r.body], Ts[r.body], self._robot_force(r, ws[r.body], gw), gw)
                tg = self._gimbal_torque(r, ws[r.body])
                if tg is not None:
                    for k in range(3):
                        Ts[r.body][k] += tg[k]
            for j in self.hinges:
                self._hinge(j, ws, Fs, Ts)
        hf = [0.0, 0.0, 0.0]
        ht = [0.0, 0.0, 0.0]
        for human in self.humans:
            i = getattr(human, "body", 0)
            b = bodies[i]
            wrench = human(self.t, b)
            fh = wrench[0]
            pw = b.point(wrench[1])
            mh = self._apply(b, Fs[i], Ts[i], fh, pw)
            if len(wrench) > 2:  # a pure torque (Nm, world) from a gripping human
                for k in range(3):
                    Ts[i][k] += wrench[2][k]
                    mh[k] += wrench[2][k]
            hf = [hf[k] + fh[k] for k in range(3)]
            ht = [ht[k] + mh[k] for k in range(3)]
        self.human_force, self.human_torque = hf, ht
        st = self.stand
        if st is not None:
            b, w = bodies[0], ws[0]
            sp = b.point(st.point)
            vs = [b.v[k] + cross(w, [sp[j] - b.p[j] for j in range(3)])[k] for k in range(3)]
            fz = st.stiffness * (st.z - sp[2]) - st.damping * vs[2] if sp[2] < st.z else 0.0
            fz = max(0.0, fz)
            st.force = [-st.grip * vs[0], -st.grip * vs[1], fz] if fz > 0.0 else [0.0, 0.0, 0.0]
            self._apply(b, Fs[0], Ts[0], st.force, sp)
        if self.arm_inertia:
            for i, b in enumerate(bodies):
                self._arm_inertia(i, b, ws[i], Fs[i], Ts[i], h)
        for b, F, T in zip(bodies, Fs, Ts):
            b.step(h, F, T)
        a = 1.0 - math.exp(-h / self.base_lag)
        for r in self.robots:
            tw, tc = r.twist, r.twist_cmd
            if not r.wheel_driven:
                tw[0] += a * (tc[0] - tw[0])
                tw[1] += a * (tc[1] - tw[1])
                tw[2] += a * (tc[2] - tw[2])
            c, s = math.cos(r.yaw), math.sin(r.yaw)
            r.x += h * (c * tw[0] - s * tw[1])
            r.y += h * (s * tw[0] + c * tw[1])
            r.yaw += h * tw[2]
        self.t += h
        self.ticks += 1
        self.update_kinematics()
