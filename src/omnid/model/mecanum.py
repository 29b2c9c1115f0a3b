"""Mecanum-wheel base kinematics: chassis twist <-> wheel speeds, and wheel-encoder odometry.

Frames (REP 103): base_link x forward, y left, z up; odom is the fixed planar frame the pose is
in.  A chassis twist is (v_x, v_y, omega_z): m/s, m/s, rad/s in base_link.  Wheels are ordered
front-left, front-right, rear-left, rear-right; a wheel's angular speed (rad/s) is positive when it
rolls the base forward.  Rollers are the standard X layout (at 45 degrees, each roller's axis
pointing at the chassis centre as seen from above), so with k = l_x + l_y:

    omega_fl = (v_x - v_y - k omega_z) / r        omega_fr = (v_x + v_y + k omega_z) / r
    omega_rl = (v_x + v_y - k omega_z) / r        omega_rr = (v_x - v_y + k omega_z) / r
"""
import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from omnid.errors import OmnidError


class MecanumError(OmnidError):
    """A bad geometry, a twist or wheel-speed vector of the wrong shape, or a non-finite input."""


def _positive(value: float, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise MecanumError("expected {} a number, got {!r}".format(name, value))
    if not math.isfinite(float(value)) or float(value) <= 0.0:
        raise MecanumError("expected {} finite and > 0, got {!r}".format(name, value))
    return float(value)


def _integer(value: int, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise MecanumError("expected {} an integer, got {!r}".format(name, value))
    return int(value)


def _array(values: Sequence[float], n: int, name: str) -> np.ndarray:
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise MecanumError("expected {} {} numbers, got {!r}".format(name, n, values))
    if arr.shape != (n,):
        raise MecanumError("expected {} of shape ({},), got shape {}".format(name, n, arr.shape))
    if not np.all(np.isfinite(arr)):
        raise MecanumError("expected {} finite, got {!r}".format(name, values))
    return arr


@dataclass(frozen=True)
class MecanumGeometry:
    """wheel_radius r (m), half_track l_y (m, half the left-right wheel separation),
    half_wheelbase l_x (m, half the front-rear separation), all > 0; encoder_ticks_per_rev: the
    encoder counts per wheel revolution (after the gearbox and belt), an integer > 0."""

    wheel_radius: float
    half_track: float
    half_wheelbase: float
    encoder_ticks_per_rev: int = 4096

    def __post_init__(self) -> None:
        for name in ("wheel_radius", "half_track", "half_wheelbase"):
            object.__setattr__(self, name, _positive(getattr(self, name), name))
        ticks = _integer(self.encoder_ticks_per_rev, "encoder_ticks_per_rev")
        if ticks <= 0:
            raise MecanumError("expected encoder_ticks_per_rev > 0, got {}".format(ticks))
        object.__setattr__(self, "encoder_ticks_per_rev", ticks)

    def jacobian(self) -> np.ndarray:
        """H (4, 3): wheel speeds (rad/s) = H @ (v_x, v_y, omega_z)."""
        k = self.half_wheelbase + self.half_track
        return np.array([[1.0, -1.0, -k], [1.0, 1.0, k], [1.0, 1.0, -k], [1.0, -1.0, k]]) \
            / self.wheel_radius

    def jacobian_pinv(self) -> np.ndarray:
        """H^+ (3, 4): the least-squares inverse, (r/4) [[1, 1, 1, 1], [-1, 1, 1, -1],
        [-1/k, 1/k, -1/k, 1/k]] (H's columns are orthogonal, so this is exact)."""
        k = self.half_wheelbase + self.half_track
        return (self.wheel_radius / 4.0) * np.array(
            [[1.0, 1.0, 1.0, 1.0], [-1.0, 1.0, 1.0, -1.0], [-1.0 / k, 1.0 / k, -1.0 / k, 1.0 / k]])


def _geometry(geom: MecanumGeometry) -> MecanumGeometry:
    if not isinstance(geom, MecanumGeometry):
        raise MecanumError("expected a MecanumGeometry, got {!r}".format(geom))
    return geom


def wheel_speeds(geom: MecanumGeometry, twist: Sequence[float]) -> np.ndarray:
    """Wheel angular speeds (4,) rad/s [fl, fr, rl, rr] for a chassis twist (3,)
    (v_x m/s, v_y m/s, omega_z rad/s) in base_link."""
    return _geometry(geom).jacobian() @ _array(twist, 3, "twist")


def chassis_twist(geom: MecanumGeometry, wheel_speeds: Sequence[float]) -> np.ndarray:
    """Chassis twist (3,) (v_x m/s, v_y m/s, omega_z rad/s) in base_link from wheel angular speeds
    (4,) rad/s [fl, fr, rl, rr]: the least-squares fit when the four speeds are inconsistent
    (wheel slip)."""
    return _geometry(geom).jacobian_pinv() @ _array(wheel_speeds, 4, "wheel_speeds")


@dataclass(frozen=True)
class Pose2D:
    """A planar pose of base_link in odom: x, y in m, yaw in rad (about z, from odom x)."""

    x: float
    y: float
    yaw: float

    def __post_init__(self) -> None:
        for name in ("x", "y", "yaw"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.integer,
                                                                 np.floating)) \
                    or not math.isfinite(float(value)):
                raise MecanumError("expected Pose2D.{} a finite number, got {!r}"
                                   .format(name, value))
            object.__setattr__(self, name, float(value))


def wrap_angle(angle: float) -> float:
    """``angle`` (rad) wrapped to (-pi, pi]."""
    wrapped = math.fmod(angle + math.pi, 2.0 * math.pi)  # (-2 pi, 2 pi)
    if wrapped <= 0.0:
        wrapped += 2.0 * math.pi  # (0, 2 pi]
    return wrapped - math.pi


def integrate_odometry(geom: MecanumGeometry, pose: Pose2D,
                       tick_deltas: Sequence[int]) -> Pose2D:
    """The pose after one step of wheel-encoder increments (4 ints, [fl, fr, rl, rr], counts,
    positive rolling forward).

    The increments give the wheel angles turned, 2 pi ticks / ticks_per_rev (rad), and through
    H^+ the body displacement (dx, dy, dtheta) in base_link at the start of the step; the pose is
    moved along the exact SE(2) arc of that constant body twist (a straight line when
    dtheta ~ 0).  The new yaw is wrapped to (-pi, pi].
    """
    geom = _geometry(geom)
    if not isinstance(pose, Pose2D):
        raise MecanumError("expected a Pose2D, got {!r}".format(pose))
    if isinstance(tick_deltas, np.ndarray):
        tick_deltas = tick_deltas.tolist()
    try:
        ticks = [_integer(t, "tick_deltas[{}]".format(i)) for i, t in enumerate(tick_deltas)]
    except TypeError:
        raise MecanumError("expected tick_deltas 4 integers, got {!r}".format(tick_deltas))
    if len(ticks) != 4:
        raise MecanumError("expected tick_deltas 4 integers, got {}".format(len(ticks)))
    angles = np.array(ticks, dtype=float) * (2.0 * math.pi / geom.encoder_ticks_per_rev)
    dx, dy, dth = (float(v) for v in geom.jacobian_pinv() @ angles)
    if abs(dth) < 1e-6:  # Taylor series of sin(t)/t and (1 - cos(t))/t: no 0/0
        a, b = 1.0 - dth * dth / 6.0, dth / 2.0 - dth ** 3 / 24.0
    else:
        a, b = math.sin(dth) / dth, (1.0 - math.cos(dth)) / dth
    bx, by = a * dx - b * dy, b * dx + a * dy  # displacement in the start-of-step body frame
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    return Pose2D(pose.x + c * bx - s * by, pose.y + s * bx + c * by, wrap_angle(pose.yaw + dth))


def tick_delta(previous: int, current: int, bits: int = 32) -> int:
    """current - previous of a free-running ``bits``-bit encoder counter, wrap-around safe: the
    result is in [-2^(bits-1), 2^(bits-1)).  Counts may be given unsigned, [0, 2^bits), or
    signed, [-2^(bits-1), 2^(bits-1))."""
    bits = _integer(bits, "bits")
    if not 1 <= bits <= 64:
        raise MecanumError("expected bits in [1, 64], got {}".format(bits))
    span = 1 << bits
    for name, value in (("previous", previous), ("current", current)):
        value = _integer(value, name)
        if not -(span >> 1) <= value < span:
            raise MecanumError("expected {} a {}-bit count in [{}, {}), got {}"
                               .format(name, bits, -(span >> 1), span, value))
    delta = (int(current) - int(previous)) % span
    return delta - span if delta >= (span >> 1) else delta
