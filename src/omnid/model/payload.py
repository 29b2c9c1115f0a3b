"""Payload statics: each robot's share f_pay of the payload weight (paper, "Payload Gravity
Compensation").

Frames: the payload file's geometry is in the payload frame; each robot's base frame is level,
gravity -z.  R (3, 3) rotates payload-frame vectors into the base frame (yaw does not change a
vertical split).  Forces are what each robot applies TO the payload at its gimbal centre, N, base
frame (support is +z).

The equations (origin at the payload COM c, d_i = R (r_i - c) the i-th gimbal centre):

- rigid: sum f_i = (0, 0, W) and sum d_i x f_i = 0, W = m g;
- per hinge: zero moment about the hinge axis of the loads on the child side (the robot forces on
  child-side bodies and those bodies' weight), with the hinge at the file's geometry (angle 0).

Robots prefer vertical forces f_i = s_i z: three scalar equations (sum, two moments) plus one per
non-vertical hinge, minimum-norm least squares.  A hinged payload whose vertical system is
inconsistent (or ill-conditioned, and worse than the full one) gets full 3-D forces instead: 3N
unknowns, six rigid equations plus the hinge rows, minimum norm.  Rigid payloads stay vertical.

Conditioning: moments are taken about the grasps' centroid and divided by L, L^2 = (sum of the
squared horizontal grasp offsets) / (moment rows * N), so sigma_min/sigma_max is unit-free and
measures the grasp layout alone (1 for an equilateral triangle or a square, 0 for collinear
grasps as seen from above), not where the COM is: a COM outside the support gives large, pulling
shares (``pulls_down``), not a badly posed problem.

SINGULAR results carry the truncated-SVD solution: the directions with sigma < singular_below *
sigma_max are dropped.  For a rigid payload that is the even split mg/N plus only those moment
corrections the grasp layout can make, so the shares still sum exactly to the weight; for
coincident grasps it is the even split mg/N.  Forces are always finite.
"""
import enum
from dataclasses import dataclass
from typing import List, Sequence, Tuple, cast

import numpy as np

from omnid.errors import OmnidError
from omnid.model import gimbal

_Z = np.array([0.0, 0.0, 1.0])
_CONSISTENT_RTOL = 1e-9  # residual of the scaled equations, relative to the weight
_PULL_RTOL = 1e-9  # a share below -1e-9 W pulls down


class PayloadError(OmnidError):
    """A payload description, an orientation or a request the statics cannot answer."""


def _array(value: object, shape: Tuple[int, ...], name: str, what: str) -> np.ndarray:
    """``value`` as a finite float array of ``shape``, or PayloadError naming ``name``."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        arr = np.zeros(0)
    if arr.shape != shape or not np.all(np.isfinite(arr)):
        raise PayloadError("expected {} {}, got {!r}".format(name, what, value))
    return arr


def _vector(value: Sequence[float], n: int, name: str) -> Tuple[float, ...]:
    arr = _array(value, (n,), name, "to be {} finite numbers".format(n))
    return tuple(float(v) for v in arr)


def _set(obj: object, **values: object) -> None:
    for key, value in values.items():
        object.__setattr__(obj, key, value)  # frozen dataclass: store the normalised value


def _index(value: int, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise PayloadError("expected {} to be an integer >= 0, got {!r}".format(name, value))
    return int(value)


@dataclass(frozen=True)
class Body:
    """One rigid body of the payload.  mass: kg, > 0.  com: (3,) m, its centre of mass in the
    payload frame.  inertia: 9 numbers, row-major 3x3 about its COM in payload-frame axes, kg m^2,
    symmetric positive semi-definite (zeros allowed: a point mass), each principal moment at most
    the sum of the other two (the triangle inequality every real mass distribution keeps)."""

    mass: float
    com: Tuple[float, float, float]
    inertia: Tuple[float, ...] = (0.0,) * 9

    def __post_init__(self) -> None:
        mass = _vector([self.mass], 1, "Body.mass")[0]
        if mass <= 0.0:
            raise PayloadError("expected Body.mass > 0 kg, got {!r}".format(self.mass))
        inertia = np.array(_vector(self.inertia, 9, "Body.inertia")).reshape(3, 3)
        tol = 1e-9 * max(1.0, float(np.max(np.abs(inertia))))
        if np.max(np.abs(inertia - inertia.T)) > tol:
            raise PayloadError("expected Body.inertia symmetric, got {!r}".format(self.inertia))
        moments = np.linalg.eigvalsh(inertia)  # (ascending: the principal moments)
        if moments[0] < -tol:
            raise PayloadError("expected Body.inertia positive semi-definite, got {!r}"
                               .format(self.inertia))
        if moments[2] > moments[0] + moments[1] + tol:  # (I_zz = sum m (x^2 + y^2) <= I_xx + I_yy)
            raise PayloadError("expected Body.inertia a body's (each principal moment at most the "
                               "sum of the other two), got principal moments {}".format(
                                   tuple(round(float(v), 6) for v in moments)))
        _set(self, mass=mass, com=_vector(self.com, 3, "Body.com"),
             inertia=tuple(float(v) for v in inertia.ravel()))


@dataclass(frozen=True)
class Grasp:
    """Where one robot holds the payload.  position: (3,) m, the gimbal centre in the payload
    frame.  body: index of the body it holds.  rpy: (roll, pitch, yaw) rad, orientation of the
    wrist (gimbal) frame relative to the payload frame, as in :func:`rotation_from_rpy`."""

    position: Tuple[float, float, float]
    body: int = 0
    rpy: Tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        _set(self, position=_vector(self.position, 3, "Grasp.position"),
             body=_index(self.body, "Grasp.body"), rpy=_vector(self.rpy, 3, "Grasp.rpy"))


@dataclass(frozen=True)
class Hinge:
    """A revolute joint between two bodies: point (3,) m and axis (3,) in the payload frame (the
    axis is stored normalised), joining body ``parent`` to body ``child``."""

    point: Tuple[float, float, float]
    axis: Tuple[float, float, float]
    parent: int = 0
    child: int = 1

    def __post_init__(self) -> None:
        axis = np.array(_vector(self.axis, 3, "Hinge.axis"))
        norm = float(np.linalg.norm(axis))
        if norm < 1e-12:
            raise PayloadError("expected Hinge.axis a nonzero vector, got {!r}".format(self.axis))
        parent, child = _index(self.parent, "Hinge.parent"), _index(self.child, "Hinge.child")
        if parent == child:
            raise PayloadError("expected Hinge.parent != Hinge.child, got both {}".format(parent))
        _set(self, point=_vector(self.point, 3, "Hinge.point"), parent=parent, child=child,
             axis=tuple(float(v) for v in axis / norm))


SOLID_KINDS = ("box", "cylinder", "sphere")
SOLID_SIZE_MAX = 40.0  # m: an extent of one solid (twice the payload file's coordinate range)


@dataclass(frozen=True)
class Solid:
    """One solid of the payload's drawn shape (rviz only: no statics use it).  kind: one of
    SOLID_KINDS.  size: (3,) m, each in (0, SOLID_SIZE_MAX]: a box's extents along its own axes,
    a cylinder's diameters (x, y) and length (z, its axis), a sphere's diameters.  position:
    (3,) m, its centre in the payload frame; rpy: (roll, pitch, yaw) rad, its axes relative to
    the payload frame (:func:`rotation_from_rpy`).  body: the index of the body it belongs to
    (it moves with that body)."""

    kind: str
    size: Tuple[float, float, float]
    position: Tuple[float, float, float]
    rpy: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    body: int = 0

    def __post_init__(self) -> None:
        if self.kind not in SOLID_KINDS:
            raise PayloadError("expected Solid.kind one of {}, got {!r}"
                               .format(", ".join(SOLID_KINDS), self.kind))
        size = _vector(self.size, 3, "Solid.size")
        if not all(0.0 < s <= SOLID_SIZE_MAX for s in size):
            raise PayloadError("expected Solid.size each in (0, {:g}] m, got {!r}"
                               .format(SOLID_SIZE_MAX, self.size))
        _set(self, size=size, position=_vector(self.position, 3, "Solid.position"),
             rpy=_vector(self.rpy, 3, "Solid.rpy"), body=_index(self.body, "Solid.body"))

    @classmethod
    def between(cls, start: Sequence[float], end: Sequence[float], diameter: float,
                body: int = 0) -> "Solid":
        """A cylinder of ``diameter`` (m) from ``start`` to ``end`` (payload frame, m): its
        centre midway, its z axis along end - start (a pipe, a rod)."""
        a = np.array(_vector(start, 3, "Solid start"))
        b = np.array(_vector(end, 3, "Solid end"))
        d = b - a
        length = float(np.linalg.norm(d))
        if not length > 1e-9:
            raise PayloadError("expected a cylinder's ends apart, got both {!r}"
                               .format(tuple(float(v) for v in a)))
        u = d / length
        # z onto u: Rz(yaw) Ry(pitch) takes z to (cos yaw sin pitch, sin yaw sin pitch, cos pitch)
        pitch = float(np.arccos(np.clip(u[2], -1.0, 1.0)))
        yaw = float(np.arctan2(u[1], u[0])) if np.hypot(u[0], u[1]) > 1e-12 else 0.0
        dia = _vector([diameter], 1, "Solid diameter")[0]
        return cls("cylinder", (dia, dia, length),
                   cast("Tuple[float, float, float]", tuple(float(v) for v in (a + b) / 2.0)),
                   (0.0, pitch, yaw), body)


@dataclass(frozen=True)
class Payload:
    """A payload: bodies (rigidly joined unless hinges are given, in which case the hinges must
    join all bodies in a tree), the N >= 1 grasps and the hinges; ``shape``, the solids rviz
    draws it with (empty: omnid.model.visual's default from the bodies and grasps)."""

    name: str
    bodies: Tuple[Body, ...]
    grasps: Tuple[Grasp, ...]
    hinges: Tuple[Hinge, ...] = ()
    shape: Tuple[Solid, ...] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.name, str):
            raise PayloadError("expected Payload.name a string, got {!r}".format(self.name))
        for field, kind, least in (("bodies", Body, 1), ("grasps", Grasp, 1), ("hinges", Hinge, 0),
                                   ("shape", Solid, 0)):
            items = getattr(self, field)
            items = tuple(items) if isinstance(items, (tuple, list)) else ()
            if len(items) < least or not all(isinstance(x, kind) for x in items):
                raise PayloadError("expected Payload.{} at least {} {}, got {!r}"
                                   .format(field, least, kind.__name__, getattr(self, field)))
            _set(self, **{field: items})
        n_bodies = len(self.bodies)
        for k, grasp in enumerate(self.grasps):
            if grasp.body >= n_bodies:
                raise PayloadError("expected grasps[{}].body < {} (the number of bodies), got {}"
                                   .format(k, n_bodies, grasp.body))
        for k, hinge in enumerate(self.hinges):
            if max(hinge.parent, hinge.child) >= n_bodies:
                raise PayloadError("expected hinges[{}] to join bodies < {}, got {} and {}"
                                   .format(k, n_bodies, hinge.parent, hinge.child))
        for k, solid in enumerate(self.shape):
            if solid.body >= n_bodies:
                raise PayloadError("expected shape[{}].body < {} (the number of bodies), got {}"
                                   .format(k, n_bodies, solid.body))
        if not self.hinges:
            return
        child, parent = set(self.child_bodies(0)), set(self._side(0, self.hinges[0].parent))
        if len(self.hinges) != n_bodies - 1 or child & parent or len(child | parent) != n_bodies:
            raise PayloadError("expected hinges joining the {} bodies in a tree ({} hinges, no "
                               "loops), got {} hinges".format(n_bodies, n_bodies - 1,
                                                              len(self.hinges)))

    def _side(self, hinge: int, start: int) -> Tuple[int, ...]:
        """Bodies reached from ``start`` through hinges other than ``hinge``."""
        side, grown = {start}, True
        while grown:
            grown = False
            for k, h in enumerate(self.hinges):
                if k != hinge and (h.parent in side) != (h.child in side):
                    side, grown = side | {h.parent, h.child}, True
        return tuple(sorted(side))

    def child_bodies(self, hinge: int) -> Tuple[int, ...]:
        """Indices of the bodies on the child side of hinge number ``hinge``."""
        return self._side(hinge, self.hinges[hinge].child)

    @property
    def mass(self) -> float:
        """Total mass, kg."""
        return float(sum(b.mass for b in self.bodies))

    @property
    def com(self) -> Tuple[float, float, float]:
        """Mass-weighted centre of mass, m, payload frame."""
        c = cast(np.ndarray, sum(b.mass * np.array(b.com) for b in self.bodies) / self.mass)
        return (float(c[0]), float(c[1]), float(c[2]))

    def weight(self, g: float = 9.81) -> float:
        """Weight m g, N, for gravity g in m/s^2."""
        return self.mass * g


class ShareStatus(enum.Enum):
    """OK; ILL_CONDITIONED (forces sensitive to geometry and orientation errors); SINGULAR (no
    unique static solution: finite fallback forces, see the module docstring)."""

    OK = "ok"
    ILL_CONDITIONED = "ill_conditioned"
    SINGULAR = "singular"


@dataclass(frozen=True)
class ShareResult:
    """forces: (N, 3) N, base frame, applied by robot i to the payload.  condition: reciprocal
    condition number in [0, 1] of the scaled equations (1 best).  pulls_down[i]: robot i must pull
    the payload down (f_z < 0).  weight: N.  message: '' when OK and nothing pulls, else words."""

    forces: np.ndarray
    status: ShareStatus
    condition: float
    pulls_down: Tuple[bool, ...]
    weight: float
    message: str


@dataclass(frozen=True)
class OwnShare:
    """One robot's share: force (3,) N in its own base frame; the rest as in ShareResult."""

    force: np.ndarray
    status: ShareStatus
    condition: float
    pulls_down: bool
    weight: float
    message: str


def rotation_from_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Rz(yaw) Ry(pitch) Rx(roll), (3, 3), for angles in rad (checked finite)."""
    r, p, y = _vector([roll, pitch, yaw], 3, "roll, pitch, yaw")
    return gimbal.rotation_from_rpy(r, p, y)


def _rotation(R: np.ndarray, name: str = "R") -> np.ndarray:
    arr = _array(R, (3, 3), name, "a finite 3x3 rotation matrix")
    err = float(np.max(np.abs(arr.T @ arr - np.eye(3))))
    det = float(np.linalg.det(arr))
    if err > 1e-6 or abs(det - 1.0) > 1e-6:
        raise PayloadError("expected {} orthonormal with det +1 (within 1e-6), got |R^T R - I| = "
                           "{:.3g}, det = {:.6g}".format(name, err, det))
    return arr


def payload_rotation_from_wrist(payload: Payload, index: int,
                                wrist_rotation: np.ndarray) -> np.ndarray:
    """Payload orientation R (3, 3) from robot ``index``'s wrist (gimbal) frame orientation in
    its base frame (Delta + gimbal encoders) and the grasp's rpy: R = R_wrist Rg^T."""
    _check_index(payload, index)
    grasp = payload.grasps[int(index)]
    return _rotation(wrist_rotation, "wrist_rotation") @ rotation_from_rpy(*grasp.rpy).T


def _check_index(payload: Payload, index: int) -> None:
    if not isinstance(payload, Payload):
        raise PayloadError("expected a Payload, got {!r}".format(payload))
    n = len(payload.grasps)
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or not 0 <= index < n:
        raise PayloadError("expected index an integer in [0, {}), got {!r}".format(n, index))


def _solve(A: np.ndarray, b: np.ndarray, singular_below: float) -> Tuple[np.ndarray, float, float]:
    """Truncated-SVD minimum-norm least squares: (x, reciprocal condition, residual norm)."""
    try:
        u, sv, vt = np.linalg.svd(A, full_matrices=False)
    except np.linalg.LinAlgError:  # not expected for finite input; never let it escape
        sv = np.zeros(0)
    if sv.size == 0 or not sv[0] > 0.0:
        return np.zeros(A.shape[1]), 0.0, float(np.linalg.norm(b))
    keep = sv >= max(singular_below, 1e-13) * sv[0]
    x = vt[keep].T @ ((u[:, keep].T @ b) / sv[keep])
    return x, float(sv[-1] / sv[0]), float(np.linalg.norm(A @ x - b))


def _system(d: np.ndarray, loads: List[Tuple[np.ndarray, float]], axes: Sequence[np.ndarray],
            hinges: List[Tuple[np.ndarray, np.ndarray, np.ndarray, float]], weight: float,
            vertical: bool) -> Tuple[np.ndarray, np.ndarray]:
    """Unscaled equilibrium rows for forces at d (N, 3): force (z only if vertical), moment about
    the grasps' centroid along each unit axis, one per hinge (axis, point, child-grasp mask, child
    gravity moment).  Columns: 3N, or the N z components if vertical."""
    o = d.mean(axis=0)
    rel = d - o
    rel -= rel.mean(axis=0)  # exactly centred: the moment rows stay orthogonal to the sum row
    gravity_moment = sum(np.cross(c - o, mg * _Z) for c, mg in loads)
    rows = [np.kron(np.ones(len(d)), e) for e in ([_Z] if vertical else np.eye(3))]
    rhs = [weight] if vertical else [0.0, 0.0, weight]
    for a in axes:  # a . ((d_i - o) x f_i) = f_i . (a x (d_i - o))
        rows.append(np.cross(a, rel).ravel())
        rhs.append(float(a @ gravity_moment))
    for a, q, mask, moment in hinges:
        rows.append((np.cross(a, d - q) * mask[:, None]).ravel())
        rhs.append(moment)
    A = np.array(rows)
    return (A[:, 2::3] if vertical else A), np.array(rhs)


def _line_axes(d: np.ndarray, tol: float, notes: List[str]) -> List[np.ndarray]:
    """N = 2: the horizontal moment axis across the grasp line (none if the grasps are above one
    another); PayloadError if the COM (the origin) is more than tol (m) off that line."""
    span = d[1, :2] - d[0, :2]
    if np.linalg.norm(span) <= tol:
        off = float(np.linalg.norm(d[0, :2]))
        if off > tol:
            notes.append("the two grasps are above one another and the COM is {:.3g} m to the "
                         "side of them: no static solution".format(off))
        return []
    e = span / np.linalg.norm(span)
    off = abs(float(e[0] * d[0, 1] - e[1] * d[0, 0]))  # |e x (c - p_0)|, c = 0
    if off > tol:
        raise PayloadError("expected the COM over the line between the two grasps (within {:.3g} "
                           "m), got {:.3g} m off it: the COM is not over the line between the two "
                           "grasps".format(tol, off))
    return [np.array([-e[1], e[0], 0.0])]


def payload_shares(payload: Payload, R: np.ndarray, g: float = 9.81, warn_below: float = 0.05,
                   singular_below: float = 1e-3, line_tolerance: float = 1e-3) -> ShareResult:
    """Each robot's share of the payload weight, for payload orientation R (3, 3).

    g: m/s^2 (> 0).  warn_below / singular_below: thresholds on the reciprocal condition number.
    line_tolerance: for N = 2, how far the COM may lie off the grasp line, as a fraction of the
    payload size (the largest distance of a grasp or body COM from the COM).
    N = 1: the whole weight at the wrist (the gimbal is a ball joint: the payload hangs from it).
    N = 2: vertical shares; PayloadError if the COM is not over the line between the grasps;
    SINGULAR (even split) if the grasps are above one another and the COM is not.  N >= 3: see
    the module docstring.  PayloadError only for bad arguments and that N = 2 case.
    """
    if not isinstance(payload, Payload):
        raise PayloadError("expected a Payload, got {!r}".format(payload))
    R = _rotation(R)
    g, warn_below, singular_below, line_tolerance = (_vector([v], 1, k)[0] for v, k in (
        (g, "g"), (warn_below, "warn_below"), (singular_below, "singular_below"),
        (line_tolerance, "line_tolerance")))
    if g <= 0.0 or line_tolerance < 0.0:
        raise PayloadError("expected g > 0 m/s^2 and line_tolerance >= 0, got {!r} and {!r}"
                           .format(g, line_tolerance))
    if not 0.0 <= singular_below <= warn_below <= 1.0:
        raise PayloadError("expected 0 <= singular_below <= warn_below <= 1, got {!r} and {!r}"
                           .format(singular_below, warn_below))
    n, weight = len(payload.grasps), payload.weight(g)
    if n == 1:
        return ShareResult(np.array([[0.0, 0.0, weight]]), ShareStatus.OK, 1.0, (False,),
                           weight, "")
    c = np.array(payload.com)
    d = np.array([R @ (np.array(gr.position) - c) for gr in payload.grasps])
    loads = [(R @ (np.array(b.com) - c), b.mass * g) for b in payload.bodies]
    size = max(float(np.max(np.linalg.norm(d, axis=1))),
               max(float(np.linalg.norm(x)) for x, _ in loads)) or 1.0
    notes = []  # type: List[str]
    axes = _line_axes(d, line_tolerance * size, notes) if n == 2 else list(np.eye(3)[:2])
    forced_singular = bool(notes)
    hinge_rows = []
    for k, hinge in enumerate(payload.hinges):
        a, q = R @ np.array(hinge.axis), R @ (np.array(hinge.point) - c)
        side = payload.child_bodies(k)
        mask = np.array([1.0 if gr.body in side else 0.0 for gr in payload.grasps])
        moment = sum(float(a @ np.cross(loads[b][0] - q, loads[b][1] * _Z)) for b in side)
        hinge_rows.append((a, q, mask, moment))
    # A vertical hinge (|a_h| ~ 0) gives an identically zero row for vertical forces: drop it.
    vertical_hinges = [h for h in hinge_rows if np.hypot(h[0][0], h[0][1]) > 1e-12]
    A, b = _system(d, loads, axes, vertical_hinges, weight, vertical=True)
    length = float(np.sqrt(np.sum(A[1:1 + len(axes)] ** 2) / (max(len(axes), 1) * n)))
    length = length if length > 1e-12 * size else size
    scale = np.r_[1.0, np.full(len(b) - 1, 1.0 / length)]
    s, condition, residual = _solve(A * scale[:, None], b * scale, singular_below)
    forces = np.outer(s, _Z)
    if hinge_rows and not (residual <= _CONSISTENT_RTOL * weight and condition >= warn_below):
        axes3 = list(np.eye(3))
        if n == 2 and np.linalg.norm(d[1] - d[0]) > 1e-12 * size:
            # Forces through both grasps never turn the payload about their line: drop that row.
            axes3 = list(np.linalg.svd((d[1] - d[0])[None, :])[2][1:])
        A3, b3 = _system(d, loads, axes3, hinge_rows, weight, vertical=False)
        scale3 = np.r_[np.ones(3), np.full(len(b3) - 3, 1.0 / length)]
        f3, cond3, res3 = _solve(A3 * scale3[:, None], b3 * scale3, singular_below)
        if residual > _CONSISTENT_RTOL * weight or cond3 > condition:
            forces, condition, residual = f3.reshape(n, 3), cond3, res3
    if forced_singular:
        status, condition = ShareStatus.SINGULAR, 0.0
    elif condition < singular_below or residual > _CONSISTENT_RTOL * weight:
        status = ShareStatus.SINGULAR
        notes.append("the grasp layout is singular (reciprocal condition {:.3g} < {:.3g}; grasps "
                     "collinear as seen from above?)".format(condition, singular_below)
                     if condition < singular_below else "no static equilibrium: the equations "
                     "leave a residual of {:.3g} N".format(residual))
    elif condition < warn_below:
        status = ShareStatus.ILL_CONDITIONED
        notes.append("the grasp layout is ill-conditioned (reciprocal condition {:.3g} < {:.3g}): "
                     "the shares are sensitive to geometry and orientation errors"
                     .format(condition, warn_below))
    else:
        status = ShareStatus.OK
    pulls = tuple(bool(fz < -_PULL_RTOL * weight) for fz in forces[:, 2])
    if any(pulls):
        notes.append("robot(s) {} must pull the payload down: the COM is outside the support"
                     .format(", ".join(str(i) for i, p in enumerate(pulls) if p)))
    return ShareResult(forces, status, condition, pulls, weight, "; ".join(notes))


def own_share(payload: Payload, wrist_rotation: np.ndarray, index: int, g: float = 9.81,
              warn_below: float = 0.05, singular_below: float = 1e-3,
              line_tolerance: float = 1e-3) -> OwnShare:
    """What robot ``index`` computes alone from its wrist (gimbal frame) orientation in its base
    frame (3, 3), measured by its Delta and gimbal encoders, and the shared payload file.

    R = R_wrist Rg^T, Rg from the grasp's rpy (for rpy = 0, pass the payload orientation itself).
    The force (3,) N is in this robot's base frame.  Arguments and errors as in payload_shares.
    """
    R = payload_rotation_from_wrist(payload, index, wrist_rotation)
    res = payload_shares(payload, R, g, warn_below, singular_below, line_tolerance)
    i = int(index)
    return OwnShare(res.forces[i].copy(), res.status, res.condition, res.pulls_down[i],
                    res.weight, res.message)
