"""End-effector motion control (the paper's "Other Controllers"): computed torque in task space.

A CartesianTrajectory gives the desired gimbal-centre position x_d(t), velocity xdot_d(t) and
acceleration xddot_d(t) (delta_base axes); the MotionController commands

    f = Lambda (xddot_d + Kd (xdot_d - xdot) + Kp (x_d - x)),   |f| limited to max_force,

Lambda (3, 3) kg the task-space inertia at the current pose (omnid.model.dynamics.
task_space_inertia), Kp (1/s^2) and Kd (1/s) diagonal.  With the true Lambda (and the arm's
velocity-product terms negligible at the Omnid's speeds, which this law does not model) the error
e = x_d - x obeys e'' + Kd e' + Kp e = 0 on every axis.

f (3,) N is the force the robot applies to the payload (docs/conventions.md), in delta_base axes.
It is only this controller's term: it **excludes gravity compensation**.  The mode layer adds
f_manip (omnid.model.dynamics.f_manip, the arm's own weight) and any payload terms, and maps the
sum to joint torques tau = J^T f_com.  The force limit applies to f alone, keeping its direction.

Pure and deterministic: no I/O, no clocks; time is an argument (s, the caller's clock, the same
one the trajectory's waypoint times use); the state is the attributes listed on MotionController,
and reset() returns it to how it was built.
"""
import math
import numbers
from dataclasses import dataclass, field
from typing import List, Optional, Sequence, Tuple

import numpy as np

from omnid.control.impedance import limit_force
from omnid.errors import OmnidError
from omnid.snapshot import SnapshotError, decode, encode

Vector3 = Tuple[float, float, float]

MINIMUM_JERK = "minimum_jerk"
CUBIC = "cubic"
SHAPES = (MINIMUM_JERK, CUBIC)


class MotionError(OmnidError):
    """Bad motion gains, inertia, measurement or time, or no trajectory to follow."""


class CartesianTrajectoryError(MotionError):
    """A trajectory that cannot be followed: empty, unsorted, non-finite, misshapen."""


def _is_real(v) -> bool:
    return (not isinstance(v, (bool, np.bool_)) and isinstance(v, numbers.Real)
            and math.isfinite(v))


def _triple(owner: str, name: str, value, allow_zero: bool) -> Vector3:
    """value as a tuple of 3 floats, each finite and positive (or >= 0 with allow_zero)."""
    kind = "non-negative" if allow_zero else "positive"
    ok = (not isinstance(value, (str, bytes)) and hasattr(value, "__len__") and len(value) == 3
          and all(_is_real(v) and (v > 0 or (allow_zero and v == 0)) for v in value))
    if not ok:
        raise MotionError("%s.%s: expected 3 %s numbers, got %r" % (owner, name, kind, value))
    return (float(value[0]), float(value[1]), float(value[2]))


def _vector3(what: str, value, error=MotionError) -> np.ndarray:
    """A fresh float (3,) array of finite values, or ``error`` naming ``what``."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise error("%s: expected 3 finite numbers, got %r" % (what, value))
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise error("%s: expected 3 finite numbers, got %r" % (what, value))
    return arr


def _time(what: str, t, error=MotionError) -> float:
    if not _is_real(t):
        raise error("%s: expected a finite time in s, got %r" % (what, t))
    return float(t)


@dataclass(frozen=True)
class MotionConfig:
    """kp (3,) 1/s^2 and kd (3,) 1/s along delta_base x, y, z: the error dynamics
    e'' + kd e' + kp e = 0 (the defaults are critically damped at 20 rad/s); max_force N, the
    largest magnitude of the controller's own force (gravity compensation not included).

    Sequences are stored as tuples of floats.  kp and max_force must be positive; kd may be zero
    on an axis.
    """

    kp: Vector3 = (400.0, 400.0, 400.0)
    kd: Vector3 = (40.0, 40.0, 40.0)
    max_force: float = 60.0

    def __post_init__(self) -> None:
        owner = type(self).__name__
        object.__setattr__(self, "kp", _triple(owner, "kp", self.kp, False))
        object.__setattr__(self, "kd", _triple(owner, "kd", self.kd, True))
        if not (_is_real(self.max_force) and self.max_force > 0):
            raise MotionError("%s.max_force: expected a positive number, got %r"
                              % (owner, self.max_force))
        object.__setattr__(self, "max_force", float(self.max_force))


def _pchip_velocities(times: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(n, 3) m/s at the waypoints: zero at the two ends; inside, per axis, the shape-preserving
    (Fritsch-Carlson / PCHIP) weighted harmonic mean of the neighbouring chord slopes, zero where
    the path turns back on that axis, so no segment overshoots its waypoints."""
    n = len(times)
    v = np.zeros((n, 3))
    if n < 3:
        return v
    h = np.diff(times)
    delta = np.diff(points, axis=0) / h[:, None]
    for k in range(1, n - 1):
        w1 = 2.0 * h[k] + h[k - 1]
        w2 = h[k] + 2.0 * h[k - 1]
        for j in range(3):
            a, b = delta[k - 1, j], delta[k, j]
            if a * b > 0.0:
                v[k, j] = (w1 + w2) / (w1 / a + w2 / b)
    return v


class CartesianTrajectory:
    """Time-sorted waypoints (t_k s, x_k (3,) m, delta_base axes) joined per segment by

    - ``shape="minimum_jerk"`` (default): x_k + (x_{k+1} - x_k) (10 s^3 - 15 s^4 + 6 s^5),
      s = (t - t_k) / (t_{k+1} - t_k): rest-to-rest, zero velocity and acceleration at every
      waypoint, position, velocity and acceleration continuous;
    - ``shape="cubic"``: cubic Hermite, zero velocity at the first and last waypoints, PCHIP
      velocities at the interior ones (passes through without stopping, no overshoot); position
      and velocity continuous, acceleration steps at the waypoints.

    Before the first waypoint the trajectory holds the first position, after the last it holds
    the last, both with zero velocity and acceleration.  Waypoints are exact: evaluate(t_k)
    returns x_k bit for bit.  Immutable.
    """

    def __init__(self, waypoints: Sequence[Tuple[float, Sequence[float]]],
                 shape: str = MINIMUM_JERK) -> None:
        owner = "CartesianTrajectory"
        error = CartesianTrajectoryError
        if shape not in SHAPES:
            raise error("%s.shape: expected one of %s, got %r" % (owner, SHAPES, shape))
        try:
            items = list(waypoints)
        except TypeError:
            raise error("%s.waypoints: expected a sequence of (t, x) pairs, got %r"
                        % (owner, waypoints))
        if not items:
            raise error("%s.waypoints: expected at least one (t, x) waypoint, got none" % owner)
        times = []  # type: List[float]
        points = []  # type: List[np.ndarray]
        for k, item in enumerate(items):
            where = "%s.waypoints[%d]" % (owner, k)
            try:
                t, x = item
            except (TypeError, ValueError):
                raise error("%s: expected a (t, x) pair, got %r" % (where, item))
            t = _time(where + ".t", t, error)
            if times and not t > times[-1]:
                raise error("%s.t: expected times strictly increasing, got %r s after %r s"
                            % (where, t, times[-1]))
            times.append(t)
            points.append(_vector3(where + ".x", x, error))
        self._shape = shape
        self._times = np.array(times, dtype=float)
        self._points = np.array(points, dtype=float).reshape(len(times), 3)
        self._velocities = (_pchip_velocities(self._times, self._points) if shape == CUBIC
                            else np.zeros((len(times), 3)))
        for arr in (self._times, self._points, self._velocities):
            arr.setflags(write=False)

    @property
    def shape(self) -> str:
        return self._shape

    @property
    def times(self) -> np.ndarray:
        """(n,) s, strictly increasing (read-only)."""
        return self._times

    @property
    def points(self) -> np.ndarray:
        """(n, 3) m (read-only)."""
        return self._points

    @property
    def start_time(self) -> float:
        return float(self._times[0])

    @property
    def end_time(self) -> float:
        return float(self._times[-1])

    @property
    def duration(self) -> float:
        return self.end_time - self.start_time

    @property
    def end_position(self) -> np.ndarray:
        """(3,) m, the last waypoint (a fresh array)."""
        return self._points[-1].copy()

    def evaluate(self, t: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x_d (3,) m, xdot_d (3,) m/s, xddot_d (3,) m/s^2) at time t (s), fresh arrays."""
        t = _time("CartesianTrajectory.evaluate t", t, CartesianTrajectoryError)
        times, points = self._times, self._points
        if t <= times[0]:
            return points[0].copy(), np.zeros(3), np.zeros(3)
        if t >= times[-1]:
            return points[-1].copy(), np.zeros(3), np.zeros(3)
        k = int(np.searchsorted(times, t, side="right")) - 1  # times[k] <= t < times[k + 1]
        h = float(times[k + 1] - times[k])
        s = (t - float(times[k])) / h
        x0 = points[k]
        dx = points[k + 1] - x0
        if self._shape == MINIMUM_JERK:
            s2 = s * s
            s3 = s2 * s
            p = s3 * (10.0 + s * (-15.0 + 6.0 * s))
            dp = 30.0 * s2 * (1.0 - s) * (1.0 - s)
            ddp = 60.0 * s * (1.0 + s * (-3.0 + 2.0 * s))
            return x0 + dx * p, dx * (dp / h), dx * (ddp / (h * h))
        # Cubic Hermite in the form x0 + h01(s) dx + h (h10(s) v0 + h11(s) v1): exact at s = 0.
        v0 = self._velocities[k]
        v1 = self._velocities[k + 1]
        s2 = s * s
        h01 = s2 * (3.0 - 2.0 * s)
        h10 = s * (1.0 - s) * (1.0 - s)
        h11 = s2 * (s - 1.0)
        dh01 = 6.0 * s * (1.0 - s)
        dh10 = 1.0 + s * (-4.0 + 3.0 * s)
        dh11 = s * (3.0 * s - 2.0)
        ddh01 = 6.0 - 12.0 * s
        ddh10 = 6.0 * s - 4.0
        ddh11 = 6.0 * s - 2.0
        x = x0 + h01 * dx + h * (h10 * v0 + h11 * v1)
        xd = dh01 / h * dx + dh10 * v0 + dh11 * v1
        xdd = ddh01 / (h * h) * dx + (ddh10 * v0 + ddh11 * v1) / h
        return x, xd, xdd


def _inertia(value) -> np.ndarray:
    """A (3, 3) symmetric positive-definite matrix (kg), or MotionError."""
    what = "MotionController.step Lambda"
    try:
        L = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise MotionError("%s: expected a (3, 3) matrix of finite numbers, got %r" % (what, value))
    if L.shape != (3, 3) or not np.all(np.isfinite(L)):
        raise MotionError("%s: expected a (3, 3) matrix of finite numbers, got %r" % (what, value))
    scale = float(np.max(np.abs(L)))
    if np.max(np.abs(L - L.T)) > 1e-9 * scale:
        raise MotionError("%s: expected a symmetric matrix, got %r" % (what, L))
    try:
        np.linalg.cholesky(L)
    except np.linalg.LinAlgError:
        raise MotionError("%s: expected a positive-definite matrix (kg), got %r" % (what, L))
    return L


@dataclass
class TrajectoryState:
    """A trajectory as a snapshot carries it: its shape and waypoints (t s, x (3,) m)."""

    shape: str
    waypoints: List[Tuple[float, List[float]]]

    def check(self) -> str:
        if self.shape not in SHAPES:
            return "key 'shape': expected one of %s, got %r" % (", ".join(SHAPES), self.shape)
        return ""


_V3 = {"n": 3}


@dataclass
class MotionState:
    """The controller's state as a snapshot carries it (MotionController's attributes)."""

    trajectory: Optional[TrajectoryState]
    last_t: Optional[float]
    x: Optional[np.ndarray] = field(metadata=_V3)
    xdot: Optional[np.ndarray] = field(metadata=_V3)
    x_d: Optional[np.ndarray] = field(metadata=_V3)
    xdot_d: Optional[np.ndarray] = field(metadata=_V3)
    xddot_d: Optional[np.ndarray] = field(metadata=_V3)
    force: np.ndarray = field(metadata=_V3)
    saturated: bool


class MotionController:
    """f = Lambda (xddot_d + Kd (xdot_d - xdot) + Kp (x_d - x)), limited to max_force.

    State (read it, do not write it; use set_trajectory() and reset()):
      trajectory: the CartesianTrajectory followed, or None (step() then refuses);
      last_t: time of the last step (s) or None; steps must not go back in time;
      x, xdot: the last measured position (3,) m and velocity (3,) m/s, or None;
      x_d, xdot_d, xddot_d: the last reference (3,), or None;
      force: the last force returned (3,) N (zeros before the first step);
      saturated: whether the last force was limited to max_force.
    """

    def __init__(self, config: Optional[MotionConfig] = None,
                 trajectory: Optional[CartesianTrajectory] = None) -> None:
        """config defaults to MotionConfig(); trajectory may be given now or by set_trajectory()."""
        if config is None:
            config = MotionConfig()
        if not isinstance(config, MotionConfig):
            raise MotionError("MotionController.config: expected a MotionConfig, got %r"
                              % (config,))
        self._check_trajectory(trajectory, allow_none=True)
        self.config = config
        self._kp = np.array(config.kp, dtype=float)
        self._kd = np.array(config.kd, dtype=float)
        self._initial_trajectory = trajectory
        self.trajectory = None  # type: Optional[CartesianTrajectory]
        self.last_t = None  # type: Optional[float]
        self.x = None  # type: Optional[np.ndarray]
        self.xdot = None  # type: Optional[np.ndarray]
        self.x_d = None  # type: Optional[np.ndarray]
        self.xdot_d = None  # type: Optional[np.ndarray]
        self.xddot_d = None  # type: Optional[np.ndarray]
        self.force = np.zeros(3)
        self.saturated = False
        self.reset()

    @staticmethod
    def _check_trajectory(trajectory, allow_none: bool) -> None:
        if trajectory is None and allow_none:
            return
        if not isinstance(trajectory, CartesianTrajectory):
            raise MotionError("MotionController.trajectory: expected a CartesianTrajectory, got %r"
                              % (trajectory,))

    def reset(self) -> None:
        """Back to the state at construction: the constructor's trajectory (or none), no last
        time, measurement or reference, zero force."""
        self.trajectory = self._initial_trajectory
        self.last_t = None
        self.x = None
        self.xdot = None
        self.x_d = None
        self.xdot_d = None
        self.xddot_d = None
        self.force = np.zeros(3)
        self.saturated = False

    def set_trajectory(self, trajectory: CartesianTrajectory) -> None:
        """Follow ``trajectory`` from the next step on (its times on the caller's clock)."""
        self._check_trajectory(trajectory, allow_none=False)
        self.trajectory = trajectory

    def step(self, t: float, x, xdot, Lambda) -> np.ndarray:
        """The controller's force (3,) N on the payload at time t (s), gimbal centre x (3,) m,
        velocity xdot (3,) m/s and task-space inertia Lambda (3, 3) kg, delta_base axes.
        Excludes gravity compensation (f_manip)."""
        t = _time("MotionController.step t", t)
        if self.last_t is not None and t < self.last_t:
            raise MotionError("MotionController.step t: expected non-decreasing time, got %r s "
                              "after %r s" % (t, self.last_t))
        x = _vector3("MotionController.step x", x)
        xdot = _vector3("MotionController.step xdot", xdot)
        L = _inertia(Lambda)
        if self.trajectory is None:
            raise MotionError("MotionController.step: no trajectory set (set_trajectory() first)")
        x_d, xdot_d, xddot_d = self.trajectory.evaluate(t)
        a = xddot_d + self._kd * (xdot_d - xdot) + self._kp * (x_d - x)
        f, self.saturated = limit_force(L.dot(a), self.config.max_force)
        self.last_t = t
        self.x, self.xdot = x, xdot
        self.x_d, self.xdot_d, self.xddot_d = x_d, xdot_d, xddot_d
        self.force = f.copy()
        return f

    def done(self, t: float, tol: float, speed_tol: Optional[float] = None) -> bool:
        """Whether the motion is over at time t (s): t is at or past the trajectory's end and the
        last measured position (from step()) is within tol m of the final waypoint (and, with
        speed_tol m/s, the last measured speed within it).  False with no trajectory or no step."""
        t = _time("MotionController.done t", t)
        checks = (("tol", tol),) if speed_tol is None else (("tol", tol), ("speed_tol", speed_tol))
        for name, value in checks:
            if not (_is_real(value) and value > 0):
                raise MotionError("MotionController.done %s: expected a positive number, got %r"
                                  % (name, value))
        if self.trajectory is None or self.x is None or t < self.trajectory.end_time:
            return False
        if float(np.linalg.norm(self.x - self.trajectory.end_position)) > tol:
            return False
        if speed_tol is not None and (self.xdot is None  # (restore() takes x without xdot)
                                      or float(np.linalg.norm(self.xdot)) > speed_tol):
            return False
        return True

    # -- snapshots (a replay starts from one; adding them changed nothing above) ----------------
    def snapshot(self) -> dict:
        """The state (the class docstring's attributes) as a JSON-serialisable dict, the
        trajectory as its shape and waypoints; ``restore()`` on a controller of the same config
        makes it step exactly like this one."""
        traj = self.trajectory
        path = None if traj is None else TrajectoryState(
            traj.shape, list(zip(traj.times.tolist(), traj.points.tolist())))
        return encode(MotionState(path, self.last_t, self.x, self.xdot, self.x_d, self.xdot_d,
                                  self.xddot_d, self.force, self.saturated))

    def restore(self, state: dict) -> None:
        """Take the state of ``snapshot()``'s dict.  SnapshotError (naming the key) on a dict that
        is not one, and then nothing has changed."""
        owner = "MotionController.restore"
        s = decode(MotionState, state, owner)  # type: MotionState
        trajectory = None
        if s.trajectory is not None:
            try:
                trajectory = CartesianTrajectory(s.trajectory.waypoints, s.trajectory.shape)
            except MotionError as e:
                raise SnapshotError("%s: key 'trajectory': %s" % (owner, e))
        self.trajectory = trajectory
        self.last_t = s.last_t
        self.x, self.xdot, self.x_d = s.x, s.xdot, s.x_d
        self.xdot_d, self.xddot_d = s.xdot_d, s.xddot_d
        self.force, self.saturated = s.force, s.saturated
