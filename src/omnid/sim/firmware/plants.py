"""The mechanics the emulated firmware drives: the Delta's proximal joints and the base's wheels.

Delta plants take the three spring torques tau = k (phi - theta) (Nm, positive lifts the leg,
docs/conventions.md) and report the proximal angles theta (rad) and the gimbal angles
alpha = (alpha_x, alpha_y, alpha_z) (rad).  Any object with

    proximal_angles() -> (3,)    gimbal_angles() -> (3,)    step(dt, spring_torques (3,))

will do (the team physics implements the same interface: DeltaPlant).  Wheel plants take the
commanded wheel speeds (4,) rad/s [fl, fr, rl, rr] and report speeds (rad/s) and integrated
angles (rad):

    speeds() -> (4,)    angles() -> (4,)    step(dt, commanded_speeds (4,))

so slip or a motor model can replace the first-order wheels later (WheelPlant).
"""
import math
from typing import Callable, Optional, Protocol, Sequence, Union

import numpy as np

from omnid.errors import OmnidError

GravityTorque = Callable[[np.ndarray], np.ndarray]
"""theta (3,) rad -> the torque gravity exerts on each proximal joint (3,) Nm (+ lifts)."""
Floats = Union[Sequence[float], np.ndarray]
"""n numbers: a list or tuple of floats, or a numpy array (what a plant returns and is given)."""


class DeltaPlant(Protocol):
    """What the Delta firmware drives (the module docstring)."""

    def proximal_angles(self) -> Floats:
        """theta (3,) rad."""

    def gimbal_angles(self) -> Floats:
        """alpha (3,) rad, (x, y, z)."""

    def step(self, dt: float, spring_torques: Floats) -> None:
        """Advance dt s under the springs' torques (3,) Nm."""


class WheelPlant(Protocol):
    """What the base firmware drives (the module docstring)."""

    def speeds(self) -> Floats:
        """Wheel speeds (4,) rad/s [fl, fr, rl, rr]."""

    def angles(self) -> Floats:
        """Integrated wheel angles (4,) rad [fl, fr, rl, rr]."""

    def step(self, dt: float, commanded_speeds: Floats) -> None:
        """Advance dt s toward the commanded wheel speeds (4,) rad/s."""


class PlantError(OmnidError):
    """A plant built or stepped with a bad argument (shape, non-finite, non-positive)."""


def _vector(values, n: int, name: str) -> np.ndarray:
    try:
        arr = np.array(values, dtype=float)
    except (TypeError, ValueError):
        raise PlantError("%s: expected %d numbers, got %r" % (name, n, values))
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise PlantError("%s: expected shape (%d,), got %s" % (name, n, arr.shape))
    if not np.all(np.isfinite(arr)):
        raise PlantError("%s: expected finite numbers, got %r" % (name, values))
    return arr


def _positive_vector(values, n: int, name: str, allow_zero: bool = False) -> np.ndarray:
    arr = _vector(values, n, name)
    if np.any(arr < 0.0) or (not allow_zero and np.any(arr == 0.0)):
        raise PlantError("%s: expected %s, got %r" % (name, ">= 0" if allow_zero else "> 0",
                                                      values))
    return arr


def _dt(dt: float) -> float:
    if isinstance(dt, bool) or not isinstance(dt, (int, float, np.integer, np.floating)) \
            or not math.isfinite(float(dt)) or float(dt) <= 0.0:
        raise PlantError("dt: expected a positive number of seconds, got %r" % (dt,))
    return float(dt)


class BlockedJoints:
    """Proximal joints held fixed at theta (3,) rad, as on the paper's blocked-SEA test stand.

    The spring torques do no work; the last ones are kept in ``last_spring_torques`` (Nm).
    """

    def __init__(self, theta: Floats, gimbal: Floats = (0.0, 0.0, 0.0)) -> None:
        self._theta = _vector(theta, 3, "BlockedJoints.theta")
        self._gimbal = _vector(gimbal, 3, "BlockedJoints.gimbal")
        self.last_spring_torques = np.zeros(3)

    def proximal_angles(self) -> np.ndarray:
        """theta (3,) rad."""
        return self._theta.copy()

    def gimbal_angles(self) -> np.ndarray:
        """alpha (3,) rad, (x, y, z)."""
        return self._gimbal.copy()

    def set_proximal_angles(self, theta: Sequence[float]) -> None:
        """Move the blocked joints to theta (3,) rad (e.g. to test the encoders)."""
        self._theta = _vector(theta, 3, "theta")

    def set_gimbal_angles(self, alpha: Sequence[float]) -> None:
        """alpha (3,) rad, (x, y, z)."""
        self._gimbal = _vector(alpha, 3, "alpha")

    def step(self, dt: float, spring_torques: Floats) -> None:
        _dt(dt)
        self.last_spring_torques = _vector(spring_torques, 3, "spring_torques")


class FreeJoints:
    """Three independent proximal joints: I theta'' = tau - b theta' + g(theta).

    inertia I (kg m^2) and damping b (Nm s/rad): scalars or (3,); gravity_torque: theta (3,) ->
    (3,) Nm, or None.  Integrated by semi-implicit (symplectic) Euler: theta' first, then theta.
    """

    def __init__(self, theta0: Sequence[float], inertia, damping,
                 gravity_torque: Optional[GravityTorque] = None,
                 gimbal: Sequence[float] = (0.0, 0.0, 0.0)) -> None:
        self._theta = _vector(theta0, 3, "FreeJoints.theta0")
        self._omega = np.zeros(3)
        self._inertia = _positive_vector(inertia, 3, "FreeJoints.inertia")
        self._damping = _positive_vector(damping, 3, "FreeJoints.damping", allow_zero=True)
        if gravity_torque is not None and not callable(gravity_torque):
            raise PlantError("FreeJoints.gravity_torque: expected a callable or None, got %r"
                             % (gravity_torque,))
        self._gravity = gravity_torque
        self._gimbal = _vector(gimbal, 3, "FreeJoints.gimbal")

    def proximal_angles(self) -> np.ndarray:
        """theta (3,) rad."""
        return self._theta.copy()

    def proximal_velocities(self) -> np.ndarray:
        """theta' (3,) rad/s."""
        return self._omega.copy()

    def gimbal_angles(self) -> np.ndarray:
        """alpha (3,) rad, (x, y, z)."""
        return self._gimbal.copy()

    def set_gimbal_angles(self, alpha: Sequence[float]) -> None:
        self._gimbal = _vector(alpha, 3, "alpha")

    def step(self, dt: float, spring_torques: Floats) -> None:
        h = _dt(dt)
        tau = _vector(spring_torques, 3, "spring_torques")
        total = tau - self._damping * self._omega
        if self._gravity is not None:
            total = total + _vector(self._gravity(self._theta.copy()), 3, "gravity_torque(theta)")
        self._omega = self._omega + h * total / self._inertia
        self._theta = self._theta + h * self._omega


class FirstOrderWheels:
    """Four wheels in velocity control: omega' = (omega_cmd - omega) / T, no slip.

    time_constant T (s).  Stepped exactly for a command held over the step (zero-order hold), so
    speeds and integrated angles are exact at every tick.
    """

    def __init__(self, time_constant: float = 0.05,
                 initial_speeds: Sequence[float] = (0.0, 0.0, 0.0, 0.0)) -> None:
        self.time_constant = float(_positive_vector(time_constant, 1,
                                                    "FirstOrderWheels.time_constant")[0])
        self._speeds = _vector(initial_speeds, 4, "FirstOrderWheels.initial_speeds")
        self._angles = np.zeros(4)

    def speeds(self) -> np.ndarray:
        """Wheel speeds (4,) rad/s [fl, fr, rl, rr]."""
        return self._speeds.copy()

    def angles(self) -> np.ndarray:
        """Integrated wheel angles (4,) rad since start, unbounded [fl, fr, rl, rr]."""
        return self._angles.copy()

    def step(self, dt: float, commanded_speeds: Floats) -> None:
        h = _dt(dt)
        cmd = _vector(commanded_speeds, 4, "commanded_speeds")
        decay = math.exp(-h / self.time_constant)
        error = self._speeds - cmd
        # omega(t) = cmd + e exp(-t/T); its integral over the step:
        self._angles = self._angles + cmd * h + error * self.time_constant * (1.0 - decay)
        self._speeds = cmd + error * decay
