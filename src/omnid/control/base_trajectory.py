"""Mobile-base trajectory tracking (the paper's "Other Controllers": mobile base
trajectory-tracking control).

A trajectory is a time-sorted list of :class:`TrajectoryPoint` in the odom frame: pose (x, y, yaw)
and velocity (vx, vy in odom axes, omega).  At time t the reference is interpolated linearly
between the two points around t (the yaw along the shorter arc, so consecutive points must be
less than pi apart in yaw); before the first point the first pose is held, after the last point
the last pose, both with zero feed-forward velocity.  The command is feed-forward plus
proportional feedback on the odometry pose, rotated into base_link:

    (v_x, v_y) = R(yaw)^T (v_ff + kp_xy (p_d - p))
    omega_z    = omega_ff + kp_yaw wrap(yaw_d - yaw)

then limited as the recentering command is (:func:`omnid.control.recenter.limit_twist`: speed
v_max / omega_max, acceleration a_max / alpha_max from the previous command; the first tick, or a
tick not after the previous one, outputs the previous command).

Pure and deterministic: ``step()`` uses the arguments, the trajectory and the attributes the
object declares (``t_prev``, ``command``, ``last_pose``), plain float arithmetic, no clock.
"""
import bisect
import math
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

from omnid.control.checks import (
    ControlConfigError,
    ControlInputError,
    check_input,
    is_number,
)
from omnid.control.recenter import TwistLimits, limit_twist
from omnid.control.types import Twist2D
from omnid.errors import OmnidError
from omnid.model.mecanum import Pose2D, wrap_angle
from omnid.validate import check_config

__all__ = ["BaseTrajectoryConfig", "BaseTrajectoryTracker", "ControlConfigError",
           "TrajectoryError", "TrajectoryPoint", "validate_trajectory"]


class TrajectoryError(OmnidError):
    """A trajectory that cannot be tracked: empty, unsorted, non-finite; the message says where."""


_POINT_FIELDS = ("t", "x", "y", "yaw", "vx", "vy", "omega")


@dataclass(frozen=True)
class TrajectoryPoint:
    """One sample of a base trajectory in odom: t (s), x, y (m), yaw (rad), vx, vy (m/s, odom
    axes), omega (rad/s); all finite numbers."""

    t: float
    x: float
    y: float
    yaw: float
    vx: float = 0.0
    vy: float = 0.0
    omega: float = 0.0

    def __post_init__(self) -> None:
        for name in _POINT_FIELDS:
            value = getattr(self, name)
            if not is_number(value) or not math.isfinite(float(value)):
                raise TrajectoryError("TrajectoryPoint.%s: expected a finite number, got %r"
                                      % (name, value))
            object.__setattr__(self, name, float(value))


def validate_trajectory(points: Sequence[TrajectoryPoint]) -> Tuple[TrajectoryPoint, ...]:
    """``points`` as a tuple if it is a non-empty sequence of TrajectoryPoint with strictly
    increasing t; else TrajectoryError naming the first bad entry."""
    try:
        points = tuple(points)
    except TypeError:
        raise TrajectoryError("trajectory: expected a sequence of TrajectoryPoint, got %r"
                              % (points,))
    if not points:
        raise TrajectoryError("trajectory: expected at least one TrajectoryPoint, got none")
    for i, p in enumerate(points):
        if not isinstance(p, TrajectoryPoint):
            raise TrajectoryError("trajectory[%d]: expected a TrajectoryPoint, got %r" % (i, p))
        if i and not p.t > points[i - 1].t:
            raise TrajectoryError("trajectory[%d].t: expected strictly increasing times, got %r "
                                  "after %r" % (i, p.t, points[i - 1].t))
    return points


@dataclass(frozen=True)
class BaseTrajectoryConfig:
    """Gains, limits and the done-tolerances of the trajectory tracker (SI units).

    kp_xy (1/s, >= 0): position feedback gain, the same in x and y; kp_yaw (1/s, >= 0): yaw
    feedback gain (0 and 0: feed-forward only); v_max (m/s), omega_max (rad/s), a_max (m/s^2),
    alpha_max (rad/s^2), all > 0; position_tolerance (m, > 0), yaw_tolerance (rad, > 0): what
    :meth:`BaseTrajectoryTracker.done` accepts as arrived.
    """

    kp_xy: float = 1.0
    kp_yaw: float = 1.0
    v_max: float = 0.5
    omega_max: float = 1.0
    a_max: float = 1.0
    alpha_max: float = 2.0
    position_tolerance: float = 0.01
    yaw_tolerance: float = 0.02

    RULES = dict({name: "> 0" for name in (
        "v_max", "omega_max", "a_max", "alpha_max", "position_tolerance", "yaw_tolerance")},
        kp_xy=">= 0", kp_yaw=">= 0")

    def __post_init__(self) -> None:
        check_config(self, ControlConfigError)

    @property
    def limits(self) -> TwistLimits:
        """The speed and acceleration limits as a :class:`TwistLimits`."""
        return TwistLimits(self.v_max, self.omega_max, self.a_max, self.alpha_max)


class BaseTrajectoryTracker:
    """Feed-forward plus feedback tracking of a base trajectory; one ``step()`` per tick.

    State (all of it): ``t_prev`` (s, None before the first tick), ``command`` (the last output),
    ``last_pose`` (the pose of the last step, for :meth:`done`).  The trajectory (``trajectory``,
    with its ``times``) is the goal, replaced by :meth:`set_trajectory` and kept by
    :meth:`reset`; ``config`` and ``limits`` are constant.
    """

    def __init__(self, config: Optional[BaseTrajectoryConfig] = None,
                 trajectory: Optional[Sequence[TrajectoryPoint]] = None) -> None:
        if config is None:
            config = BaseTrajectoryConfig()
        if not isinstance(config, BaseTrajectoryConfig):
            raise ControlConfigError("BaseTrajectoryTracker: expected a BaseTrajectoryConfig, "
                                     "got %r" % (config,))
        self.config = config
        self.limits = config.limits
        self.trajectory = ()  # type: Tuple[TrajectoryPoint, ...]
        self.times = []  # type: List[float]
        self.t_prev = None  # type: Optional[float]
        self.command = Twist2D()
        self.last_pose = None  # type: Optional[Pose2D]
        if trajectory is not None:
            self.set_trajectory(trajectory)

    def set_trajectory(self, points: Sequence[TrajectoryPoint]) -> None:
        """Track ``points`` from now on (validated: TrajectoryError, the old one kept).  The
        previous command is kept, so the acceleration limit holds across the switch."""
        points = validate_trajectory(points)
        self.trajectory = points
        self.times = [p.t for p in points]

    def reset(self, command: Twist2D = Twist2D()) -> None:
        """Forget the past (the trajectory stays): the next tick is a first tick.  ``command`` is
        the twist the base is taken to be doing now (the acceleration limit starts from it)."""
        if not isinstance(command, Twist2D):
            raise ControlInputError("BaseTrajectoryTracker.reset: command: expected a Twist2D, "
                                    "got %r" % (command,))
        owner = "BaseTrajectoryTracker.reset"
        self.command = Twist2D(check_input(owner, "command.v_x", command.v_x),
                               check_input(owner, "command.v_y", command.v_y),
                               check_input(owner, "command.omega_z", command.omega_z))
        self.t_prev = None
        self.last_pose = None

    def reference(self, t: float) -> TrajectoryPoint:
        """The reference at time t (s): pose and feed-forward velocity, t as given."""
        t = check_input("BaseTrajectoryTracker.reference", "t", t)
        if not self.trajectory:
            raise TrajectoryError("BaseTrajectoryTracker: no trajectory set")
        return TrajectoryPoint(t, *self._reference(t))

    def _reference(self, t: float) -> Tuple[float, float, float, float, float, float]:
        """(x, y, yaw, vx, vy, omega) at t, plain floats (no per-tick validation)."""
        points = self.trajectory
        i = bisect.bisect_right(self.times, t)  # times[i - 1] <= t < times[i]
        if i == 0:
            p = points[0]
            return p.x, p.y, p.yaw, 0.0, 0.0, 0.0
        if i == len(points):
            p = points[-1]
            if t == p.t:
                return p.x, p.y, p.yaw, p.vx, p.vy, p.omega
            return p.x, p.y, p.yaw, 0.0, 0.0, 0.0
        a, b = points[i - 1], points[i]
        s = (t - a.t) / (b.t - a.t)
        return (a.x + s * (b.x - a.x), a.y + s * (b.y - a.y),
                wrap_angle(a.yaw + s * wrap_angle(b.yaw - a.yaw)),
                a.vx + s * (b.vx - a.vx), a.vy + s * (b.vy - a.vy),
                a.omega + s * (b.omega - a.omega))

    def step(self, t: float, pose: Pose2D) -> Twist2D:
        """The chassis twist (base_link) for this tick, given the time t (s) and the odometry
        pose of base_link in odom.  Without a trajectory the command is brought to zero within
        the acceleration limits.  Raises ControlInputError on a bad input (state unchanged)."""
        t = check_input("BaseTrajectoryTracker.step", "t", t)
        if not isinstance(pose, Pose2D):
            raise ControlInputError("BaseTrajectoryTracker.step: pose: expected a Pose2D, got %r"
                                    % (pose,))
        if self.trajectory:
            x, y, yaw, vx, vy, omega = self._reference(t)
            cfg = self.config
            wx = vx + cfg.kp_xy * (x - pose.x)
            wy = vy + cfg.kp_xy * (y - pose.y)
            c, s = math.cos(pose.yaw), math.sin(pose.yaw)
            desired = Twist2D(c * wx + s * wy, -s * wx + c * wy,
                              omega + cfg.kp_yaw * wrap_angle(yaw - pose.yaw))
        else:
            desired = Twist2D()
        dt = 0.0 if self.t_prev is None else t - self.t_prev
        command = limit_twist(self.command, desired, dt, self.limits)
        self.t_prev = t
        self.command = command
        self.last_pose = pose
        return command

    def errors(self, t: float, pose: Optional[Pose2D] = None) -> Tuple[float, float]:
        """(position error m, |yaw error| rad) of ``pose`` (default: the last step's) from the
        reference at t."""
        pose = self.last_pose if pose is None else pose
        if not isinstance(pose, Pose2D):
            raise ControlInputError("BaseTrajectoryTracker.errors: pose: expected a Pose2D, got "
                                    "%r" % (pose,))
        ref = self.reference(t)
        return (math.hypot(ref.x - pose.x, ref.y - pose.y), abs(wrap_angle(ref.yaw - pose.yaw)))

    def done(self, t: float, pose: Optional[Pose2D] = None) -> bool:
        """True when t is at or past the last point's time and ``pose`` (default: the pose of the
        last step; False if there was none) is within position_tolerance and yaw_tolerance of
        the last point.  False without a trajectory."""
        t = check_input("BaseTrajectoryTracker.done", "t", t)
        pose = self.last_pose if pose is None else pose
        if not self.trajectory or pose is None or t < self.times[-1]:
            return False
        position, yaw = self.errors(t, pose)
        return position <= self.config.position_tolerance and yaw <= self.config.yaw_tolerance
