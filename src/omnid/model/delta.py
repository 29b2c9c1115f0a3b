"""Kinematics of the Omnid's Delta arm: forward, inverse, Jacobian, limits and workspace.

Frame ``delta_base`` (docs/conventions.md): origin at the centre of the three proximal joints,
z up (away from the mobile base), x through leg 1's proximal joint; legs 2 and 3 follow at
+120 deg and +240 deg about z.  Leg i has the horizontal unit vector u_i = (cos phi_i, sin phi_i, 0).

Proximal angle theta_i (rad) is measured from the base plane, outward-and-up positive: the elbow of
leg i sits at  R u_i + L (cos theta_i u_i + sin theta_i z).  The platform joints sit at
p + r u_i, where p is the platform centre, so each leg constrains

    | p - e_i(theta_i) | = l,    e_i(theta_i) = (R - r + L cos theta_i) u_i + L sin theta_i z

(R base radius, r platform radius, L proximal length, l distal length, all m).  Only R - r enters.
The Delta translates without rotating, so the gimbal centre x = p + d z sits a constant offset d
above the platform centre and its Jacobian equals the platform's.

The arm hangs its platform *above* the proximal joints: forward kinematics keeps the intersection
of the three distal spheres with the larger z, inverse kinematics keeps the outward knee (the
elbow outside the line from joint to platform joint), the branch the lab's arm runs in.
"""
import math
from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np

from omnid.errors import OmnidError

Vector3 = Tuple[float, float, float]


class KinematicsError(OmnidError):
    """A pose the Delta cannot reach, or joint angles outside the arm's limits."""


class UnreachableError(KinematicsError):
    """No real solution: the target is outside the reach of the distal links."""


class JointLimitError(KinematicsError):
    """A solution exists but needs a proximal angle outside [theta_min, theta_max]."""


@dataclass(frozen=True)
class DeltaGeometry:
    """Dimensions of the Delta (m, rad).

    base_radius, platform_radius: distance of the proximal joints / platform joints from the
    centre of their plate; proximal_length, distal_length: link lengths; gimbal_offset: height of
    the gimbal centre above the platform-joint plane; joint_min, joint_max: proximal limits;
    workspace_radius: the sphere about ``home_position`` inscribed in the workspace;
    boundary_band: width of the band inside that sphere where boundary repulsion acts.
    """

    base_radius: float = 0.18
    platform_radius: float = 0.062
    proximal_length: float = 0.200
    distal_length: float = 0.368
    gimbal_offset: float = 0.0603
    joint_min: float = math.radians(-15.0)
    joint_max: float = math.radians(100.0)
    home_theta: float = math.radians(36.6)
    workspace_radius: float = 0.15
    boundary_band: float = 0.02

    def __post_init__(self) -> None:
        for name in ("base_radius", "platform_radius", "proximal_length", "distal_length",
                     "workspace_radius"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise KinematicsError("DeltaGeometry.%s: expected a positive number, got %r"
                                      % (name, value))
        for name in ("gimbal_offset", "joint_min", "joint_max", "home_theta", "boundary_band"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise KinematicsError("DeltaGeometry.%s: expected a finite number, got %r"
                                      % (name, value))
        if self.base_radius <= self.platform_radius:
            raise KinematicsError("DeltaGeometry: expected base_radius > platform_radius, got "
                                  "%r <= %r" % (self.base_radius, self.platform_radius))
        if not self.joint_min < self.joint_max:
            raise KinematicsError("DeltaGeometry: expected joint_min < joint_max, got %r >= %r"
                                  % (self.joint_min, self.joint_max))
        if not self.joint_min <= self.home_theta <= self.joint_max:
            raise KinematicsError("DeltaGeometry.home_theta: expected within the joint limits, "
                                  "got %r" % self.home_theta)
        if not 0.0 <= self.boundary_band < self.workspace_radius:
            raise KinematicsError("DeltaGeometry.boundary_band: expected 0 <= band < "
                                  "workspace_radius, got %r" % self.boundary_band)

    @property
    def leg_directions(self) -> np.ndarray:
        """(3, 3) array, row i the horizontal unit vector u_i of leg i in delta_base."""
        angles = np.radians([0.0, 120.0, 240.0])
        return np.stack([np.cos(angles), np.sin(angles), np.zeros(3)], axis=1)

    @property
    def home_angles(self) -> np.ndarray:
        """(3,) rad: the home pose, every leg at home_theta."""
        return np.full(3, self.home_theta)

    @property
    def home_position(self) -> np.ndarray:
        """(3,) m: gimbal centre at home, in delta_base."""
        return forward_kinematics(self, self.home_angles, check_limits=False)


def gimbal_offset_from_home(base_radius: float, platform_radius: float, proximal_length: float,
                            distal_length: float, home_theta: float, home_height: float) -> float:
    """Height (m) of the gimbal centre above the platform-joint plane implied by the paper's home.

    The paper gives theta = home_theta on every leg with the gimbal centre at (0, 0, home_height).
    With all legs equal the platform centre is on the axis, a horizontal distance
    rho = R - r + L cos theta from each elbow, which is at height L sin theta, so the platform
    plane is at L sin theta + sqrt(l^2 - rho^2); the offset is what remains up to home_height.
    """
    rho = base_radius - platform_radius + proximal_length * math.cos(home_theta)
    if rho >= distal_length:
        raise KinematicsError("home pose: expected R - r + L cos(theta) < distal length, got "
                              "%.4f >= %.4f m" % (rho, distal_length))
    platform_z = proximal_length * math.sin(home_theta) + math.sqrt(distal_length ** 2 - rho ** 2)
    return home_height - platform_z


def _as_vector3(value, what: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (3,):
        raise KinematicsError("%s: expected shape (3,), got %s" % (what, arr.shape))
    if not np.all(np.isfinite(arr)):
        raise KinematicsError("%s: expected finite values, got %s" % (what, arr))
    return arr


def elbows(geometry: DeltaGeometry, theta) -> np.ndarray:
    """(3, 3) m: row i the shifted elbow e_i(theta_i) = (R - r + L cos) u_i + L sin z."""
    theta = _as_vector3(theta, "proximal angles")
    u = geometry.leg_directions
    radial = geometry.base_radius - geometry.platform_radius + geometry.proximal_length * np.cos(theta)
    e = u * radial[:, None]
    e[:, 2] = geometry.proximal_length * np.sin(theta)
    return e


def check_joint_limits(geometry: DeltaGeometry, theta) -> None:
    """Raise JointLimitError naming the first leg whose angle is outside the limits."""
    theta = _as_vector3(theta, "proximal angles")
    for i, t in enumerate(theta):
        if not geometry.joint_min <= t <= geometry.joint_max:
            raise JointLimitError(
                "proximal angle %d: expected within [%.1f, %.1f] deg, got %.3f deg"
                % (i + 1, math.degrees(geometry.joint_min), math.degrees(geometry.joint_max),
                   math.degrees(t)))


def forward_kinematics(geometry: DeltaGeometry, theta, check_limits: bool = True) -> np.ndarray:
    """Gimbal-centre position x = h(theta) (3,) m in delta_base, from proximal angles (3,) rad.

    Closed form: the intersection of the three spheres of radius l about the shifted elbows,
    the upper of its two points.  Raises UnreachableError when the spheres do not meet.
    """
    theta = _as_vector3(theta, "proximal angles")
    if check_limits:
        check_joint_limits(geometry, theta)
    p1, p2, p3 = elbows(geometry, theta)
    l = geometry.distal_length
    # Trilateration in the frame spanned by the three elbows.
    ex = p2 - p1
    d = np.linalg.norm(ex)
    if d < 1e-12:
        raise UnreachableError("forward kinematics: elbows 1 and 2 coincide")
    ex = ex / d
    a = p3 - p1
    i = float(np.dot(ex, a))
    ey = a - i * ex
    ey_norm = np.linalg.norm(ey)
    if ey_norm < 1e-12:
        raise UnreachableError("forward kinematics: the three elbows are collinear")
    ey = ey / ey_norm
    ez = np.cross(ex, ey)
    j = float(np.dot(ey, a))
    # Equal sphere radii simplify the usual formulas.
    x = d / 2.0
    y = (i * i + j * j - 2.0 * i * x) / (2.0 * j)
    z2 = l * l - x * x - y * y
    if z2 < 0.0:
        raise UnreachableError("forward kinematics: distal spheres do not intersect at theta = "
                               "%s deg" % np.round(np.degrees(theta), 3))
    z = math.sqrt(z2)
    if ez[2] < 0.0:
        ez = -ez
    platform = p1 + x * ex + y * ey + z * ez
    return platform + np.array([0.0, 0.0, geometry.gimbal_offset])


def inverse_kinematics(geometry: DeltaGeometry, position, check_limits: bool = True) -> np.ndarray:
    """Proximal angles theta (3,) rad that put the gimbal centre at ``position`` (3,) m.

    Closed form per leg: with the platform centre p written in the leg's own frame as
    (a + R - r, y', z), the constraint reduces to  a cos(theta) + z sin(theta) = E  with
    E = (a^2 + y'^2 + z^2 + L^2 - l^2) / (2 L); theta = psi - acos(E / rho) is the outward knee,
    psi = atan2(z, a), rho = sqrt(a^2 + z^2).
    """
    x = _as_vector3(position, "position")
    p = x - np.array([0.0, 0.0, geometry.gimbal_offset])
    u = geometry.leg_directions
    L, l = geometry.proximal_length, geometry.distal_length
    theta = np.empty(3)
    for k in range(3):
        along = float(np.dot(p, u[k]))
        across = float(-p[0] * u[k, 1] + p[1] * u[k, 0])
        a = along - (geometry.base_radius - geometry.platform_radius)
        z = float(p[2])
        rho = math.hypot(a, z)
        if rho < 1e-12:
            raise UnreachableError("inverse kinematics: leg %d degenerate at %s m" % (k + 1, x))
        c = (a * a + across * across + z * z + L * L - l * l) / (2.0 * L * rho)
        if abs(c) > 1.0:
            raise UnreachableError("inverse kinematics: position %s m is out of reach of leg %d"
                                   % (np.round(x, 4).tolist(), k + 1))
        t = math.atan2(z, a) - math.acos(c)
        theta[k] = (t + math.pi) % (2.0 * math.pi) - math.pi
    if check_limits:
        check_joint_limits(geometry, theta)
    return theta


def _constraint_matrices(geometry: DeltaGeometry, theta, position) -> Tuple[np.ndarray, np.ndarray]:
    """A (3,3) and the diagonal of B (3,) with A dx = B dtheta (differentiated leg constraints)."""
    p = position - np.array([0.0, 0.0, geometry.gimbal_offset])
    e = elbows(geometry, theta)
    u = geometry.leg_directions
    L = geometry.proximal_length
    de = -L * np.sin(theta)[:, None] * u
    de[:, 2] = L * np.cos(theta)
    A = p[None, :] - e
    b = np.einsum("ij,ij->i", A, de)
    return A, b


def _regular_constraints(geometry: DeltaGeometry, theta, what: str) -> Tuple[np.ndarray, np.ndarray]:
    """A and diag(B) at theta, or KinematicsError naming ``what`` at a singular configuration."""
    theta = _as_vector3(theta, "proximal angles")
    if singularity_measure(geometry, theta) < 1e-9:
        raise KinematicsError("%s: singular configuration at theta = %s deg"
                              % (what, np.round(np.degrees(theta), 3)))
    x = forward_kinematics(geometry, theta, check_limits=False)
    return _constraint_matrices(geometry, theta, x)


def jacobian(geometry: DeltaGeometry, theta) -> np.ndarray:
    """J(theta) = dh/dtheta (3, 3) m/rad, column i the gimbal-centre velocity per rad/s of leg i."""
    A, b = _regular_constraints(geometry, theta, "jacobian")
    return np.linalg.solve(A, np.diag(b))


def inverse_jacobian(geometry: DeltaGeometry, theta) -> np.ndarray:
    """J^-1(theta) (3, 3) rad/m, computed directly as B^-1 A (no matrix inversion)."""
    A, b = _regular_constraints(geometry, theta, "inverse_jacobian")
    return A / b[:, None]


def singularity_measure(geometry: DeltaGeometry, theta) -> float:
    """Distance from singularity in [0, 1]: the smaller of the two kinds of Delta singularity.

    Direct (platform gains a freedom): reciprocal condition number of A, whose rows are the unit
    distal-link directions.  Inverse (a leg loses one): min_i |cos| of the angle between distal
    link and proximal-link velocity, i.e. |B_ii| / (l L).  1 is ideal, 0 is singular.
    """
    theta = _as_vector3(theta, "proximal angles")
    try:
        x = forward_kinematics(geometry, theta, check_limits=False)
    except UnreachableError:
        return 0.0
    A, b = _constraint_matrices(geometry, theta, x)
    s = np.linalg.svd(A / geometry.distal_length, compute_uv=False)
    direct = float(s[-1] / s[0]) if s[0] > 0 else 0.0
    inverse = float(np.min(np.abs(b)) / (geometry.distal_length * geometry.proximal_length))
    return min(direct, inverse)


def in_workspace_sphere(geometry: DeltaGeometry, position) -> bool:
    """True when ``position`` (m) lies inside the inscribed workspace sphere about home."""
    x = _as_vector3(position, "position")
    return bool(np.linalg.norm(x - geometry.home_position) <= geometry.workspace_radius)


def boundary_depth(geometry: DeltaGeometry, position) -> float:
    """How far (m) ``position`` has entered the boundary band: 0 inside the inner sphere of
    radius workspace_radius - boundary_band, growing to boundary_band on the sphere, beyond."""
    x = _as_vector3(position, "position")
    r = float(np.linalg.norm(x - geometry.home_position))
    return max(0.0, r - (geometry.workspace_radius - geometry.boundary_band))


def is_reachable(geometry: DeltaGeometry, position) -> bool:
    """True when IK succeeds within the joint limits."""
    try:
        inverse_kinematics(geometry, position)
    except KinematicsError:
        return False
    return True


def inverse_kinematics_many(geometry: DeltaGeometry, positions) -> Tuple[np.ndarray, np.ndarray]:
    """Vectorised IK for workspace studies: positions (n, 3) m -> (theta (n, 3) rad, ok (n,) bool).

    ``ok`` is False where a leg is out of reach or a joint limit is exceeded; theta is NaN-free
    (zeros) there, so callers can mask without checking for NaN.
    """
    x = np.asarray(positions, dtype=float)
    if x.ndim != 2 or x.shape[1] != 3:
        raise KinematicsError("positions: expected shape (n, 3), got %s" % (x.shape,))
    finite = np.all(np.isfinite(x), axis=1)
    p = np.where(finite[:, None], x, 0.0) - np.array([0.0, 0.0, geometry.gimbal_offset])
    u = geometry.leg_directions
    L, l = geometry.proximal_length, geometry.distal_length
    along = p @ u.T                                                # (n, 3)
    across = -p[:, 0:1] * u[:, 1] + p[:, 1:2] * u[:, 0]
    a = along - (geometry.base_radius - geometry.platform_radius)
    z = np.repeat(p[:, 2:3], 3, axis=1)
    rho = np.hypot(a, z)
    with np.errstate(divide="ignore", invalid="ignore"):
        c = (a * a + across * across + z * z + L * L - l * l) / (2.0 * L * rho)
    ok_leg = np.isfinite(c) & (np.abs(c) <= 1.0)
    c = np.clip(np.where(ok_leg, c, 0.0), -1.0, 1.0)
    theta = np.arctan2(z, a) - np.arccos(c)
    theta = (theta + np.pi) % (2.0 * np.pi) - np.pi
    ok_leg &= (theta >= geometry.joint_min) & (theta <= geometry.joint_max)
    ok = np.all(ok_leg, axis=1) & finite
    return np.where(ok[:, None], theta, 0.0), ok


def workspace_sphere_reachable_fraction(geometry: DeltaGeometry, radius: Optional[float] = None,
                                        spacing: float = 0.005) -> float:
    """Fraction of a regular grid (``spacing`` m) filling the sphere of ``radius`` (m, default
    workspace_radius) about home whose points the arm reaches within its joint limits."""
    radius = geometry.workspace_radius if radius is None else radius
    n = int(math.ceil(radius / spacing))
    axis = np.arange(-n, n + 1) * spacing
    grid = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)
    grid = grid[np.linalg.norm(grid, axis=1) <= radius]
    _, ok = inverse_kinematics_many(geometry, grid + geometry.home_position)
    return float(np.mean(ok))


def link_segments(geometry: DeltaGeometry, theta, position) -> list:
    """The closed chain's segments for drawing, m, delta_base: per leg (proximal joint, elbow) and
    (elbow, platform joint), then (platform joint, platform centre) spokes and (platform centre,
    gimbal centre).  ``position``: the gimbal centre (from forward kinematics at theta)."""
    theta = _as_vector3(theta, "proximal angles")
    x = _as_vector3(position, "gimbal centre")
    u = geometry.leg_directions
    R, r, L = geometry.base_radius, geometry.platform_radius, geometry.proximal_length
    centre = x - np.array([0.0, 0.0, geometry.gimbal_offset])
    out = []
    for i in range(3):
        joint = R * u[i]
        elbow = (R + L * math.cos(theta[i])) * u[i] + np.array([0.0, 0.0, L * math.sin(theta[i])])
        platform_joint = centre + r * u[i]
        out += [(joint, elbow), (elbow, platform_joint), (platform_joint, centre)]
    out.append((centre, x))
    return [(tuple(float(v) for v in a), tuple(float(v) for v in b)) for a, b in out]
