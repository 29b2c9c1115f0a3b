"""End-effector impedance control (the paper's "Other Controllers"): a spring-damper at the wrist.

The gimbal centre x (delta_base axes, m) behaves as if a spring of stiffness K (N/m, diagonal) held
it at a set point x_d and a damper D (N s/m, diagonal) resisted its velocity:

    f = K (x_d - x) - D xdot,      |f| limited to max_force with its direction kept.

f (3,) N is the force the robot applies to the payload (docs/conventions.md), in delta_base axes.
It is only this controller's term: it **excludes gravity compensation**.  The mode layer adds
f_manip (omnid.model.dynamics.f_manip, the arm's own weight) and any payload terms, and maps the
sum to joint torques tau = J^T f_com.  The force limit applies to f alone.

Without an explicit set point the controller takes the position at its first step as x_d, so
switching in is bumpless: the spring force is zero at that instant (the whole force is zero when
the arm is at rest; a moving arm feels only the damper).

Pure and deterministic: no I/O, no clocks; time is an argument; the state is the attributes
listed on ImpedanceController, and reset() returns it to how it was built.
"""
import math
import numbers
from dataclasses import dataclass, field
from typing import Optional, Tuple

import numpy as np

from omnid.errors import OmnidError
from omnid.snapshot import decode, encode

Vector3 = Tuple[float, float, float]


class ImpedanceError(OmnidError):
    """Bad impedance gains, set point, measurement or time."""


def _triple(owner: str, name: str, value, allow_zero: bool) -> Vector3:
    """value as a tuple of 3 floats, each finite and positive (or >= 0 with allow_zero)."""
    kind = "non-negative" if allow_zero else "positive"
    ok = (not isinstance(value, (str, bytes)) and hasattr(value, "__len__") and len(value) == 3)
    if ok:
        for v in value:
            if (isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Real)
                    or not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero)):
                ok = False
                break
    if not ok:
        raise ImpedanceError("%s.%s: expected 3 %s numbers, got %r" % (owner, name, kind, value))
    return (float(value[0]), float(value[1]), float(value[2]))


def _positive(owner: str, name: str, value) -> float:
    if (isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real)
            or not math.isfinite(value) or value <= 0):
        raise ImpedanceError("%s.%s: expected a positive number, got %r" % (owner, name, value))
    return float(value)


def _vector3(what: str, value) -> np.ndarray:
    """A fresh float (3,) array of finite values, or ImpedanceError naming ``what``."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ImpedanceError("%s: expected 3 finite numbers, got %r" % (what, value))
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ImpedanceError("%s: expected 3 finite numbers, got %r" % (what, value))
    return arr


def _time(what: str, t, last_t: Optional[float]) -> float:
    if (isinstance(t, (bool, np.bool_)) or not isinstance(t, numbers.Real)
            or not math.isfinite(t)):
        raise ImpedanceError("%s: expected a finite time in s, got %r" % (what, t))
    t = float(t)
    if last_t is not None and t < last_t:
        raise ImpedanceError("%s: expected non-decreasing time, got %r s after %r s"
                             % (what, t, last_t))
    return t


def limit_force(f: np.ndarray, max_force: float) -> Tuple[np.ndarray, bool]:
    """(f scaled down to magnitude max_force if it is larger, direction kept; whether it was)."""
    magnitude = float(np.linalg.norm(f))
    if magnitude > max_force:
        return f * (max_force / magnitude), True
    return f, False


@dataclass(frozen=True)
class ImpedanceConfig:
    """stiffness K (3,) N/m and damping D (3,) N s/m along delta_base x, y, z; max_force N, the
    largest magnitude of the controller's own force (gravity compensation not included).

    Sequences are stored as tuples of floats.  Stiffness and max_force must be positive; damping
    may be zero on an axis (a pure spring).
    """

    stiffness: Vector3 = (300.0, 300.0, 300.0)
    damping: Vector3 = (30.0, 30.0, 30.0)
    max_force: float = 40.0

    def __post_init__(self) -> None:
        owner = type(self).__name__
        object.__setattr__(self, "stiffness", _triple(owner, "stiffness", self.stiffness, False))
        object.__setattr__(self, "damping", _triple(owner, "damping", self.damping, True))
        object.__setattr__(self, "max_force", _positive(owner, "max_force", self.max_force))


@dataclass
class ImpedanceState:
    """The controller's state as a snapshot carries it (ImpedanceController's attributes)."""

    x_d: Optional[np.ndarray] = field(metadata={"n": 3})
    last_t: Optional[float]
    force: np.ndarray = field(metadata={"n": 3})
    saturated: bool


class ImpedanceController:
    """f = K (x_d - x) - D xdot, limited to max_force (see the module docstring).

    State (read it, do not write it; use set_point() and reset()):
      x_d: the set point (3,) m, read-only array, or None until set or captured at the first step;
      last_t: time of the last step (s) or None; steps must not go back in time;
      force: the last force returned (3,) N (zeros before the first step);
      saturated: whether the last force was limited to max_force.
    """

    def __init__(self, config: Optional[ImpedanceConfig] = None, x_d=None) -> None:
        """config defaults to ImpedanceConfig(); x_d (3,) m, or None to take the first step's x."""
        if config is None:
            config = ImpedanceConfig()
        if not isinstance(config, ImpedanceConfig):
            raise ImpedanceError("ImpedanceController.config: expected an ImpedanceConfig, got %r"
                                 % (config,))
        self.config = config
        self._K = np.array(config.stiffness, dtype=float)
        self._D = np.array(config.damping, dtype=float)
        self._initial_x_d = (None if x_d is None
                             else self._frozen(_vector3("ImpedanceController.x_d", x_d)))
        self.x_d = None  # type: Optional[np.ndarray]
        self.last_t = None  # type: Optional[float]
        self.force = np.zeros(3)
        self.saturated = False
        self.reset()

    @staticmethod
    def _frozen(arr: np.ndarray) -> np.ndarray:
        arr.setflags(write=False)
        return arr

    def reset(self) -> None:
        """Back to the state at construction: the constructor's x_d (or none, so the next step
        captures one), no last time, zero force."""
        self.x_d = self._initial_x_d
        self.last_t = None
        self.force = np.zeros(3)
        self.saturated = False

    def set_point(self, x_d) -> None:
        """Move the spring's rest position to x_d (3,) m, delta_base axes."""
        self.x_d = self._frozen(_vector3("ImpedanceController.x_d", x_d))

    def step(self, t: float, x, xdot) -> np.ndarray:
        """The controller's force (3,) N on the payload at time t (s), gimbal centre x (3,) m and
        its velocity xdot (3,) m/s, delta_base axes.  Excludes gravity compensation (f_manip)."""
        t = _time("ImpedanceController.step t", t, self.last_t)
        x = _vector3("ImpedanceController.step x", x)
        xdot = _vector3("ImpedanceController.step xdot", xdot)
        if self.x_d is None:
            self.x_d = self._frozen(x.copy())  # bumpless: no spring force at the switch-in
        f = self._K * (self.x_d - x) - self._D * xdot
        f, self.saturated = limit_force(f, self.config.max_force)
        self.last_t = t
        self.force = f.copy()
        return f

    # -- snapshots (a replay starts from one; adding them changed nothing above) ----------------
    def snapshot(self) -> dict:
        """The state (the class docstring's attributes) as a JSON-serialisable dict; ``restore()``
        on a controller of the same config makes it step exactly like this one."""
        return encode(ImpedanceState(self.x_d, self.last_t, self.force, self.saturated))

    def restore(self, state: dict) -> None:
        """Take the state of ``snapshot()``'s dict.  SnapshotError (naming the key) on a dict that
        is not one, and then nothing has changed."""
        s = decode(ImpedanceState, state, "ImpedanceController.restore")  # type: ImpedanceState
        self.x_d = None if s.x_d is None else self._frozen(s.x_d)
        self.last_t, self.force, self.saturated = s.last_t, s.force, s.saturated
