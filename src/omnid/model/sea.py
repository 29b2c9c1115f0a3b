"""Series-elastic actuators and the arm's absolute encoders.

Each proximal joint is driven through a torsional spring: tau = k (phi - theta), with phi the
actuator (motor-side) angle, theta the proximal joint angle (rad) and k the spring stiffness
(Nm/rad).  Both sides carry 23-bit absolute encoders; the gimbal's three joints carry 12-bit ones.

Encoder ticks are unsigned integers modulo 2**bits.  An angle is ticks minus a calibrated zero,
times 2 pi / 2**bits, wrapped to [-pi, pi): wrapping first, then scaling, keeps the conversion exact
across the counter's roll-over.  Spring deflection is taken from the *tick* difference, also
wrapped, so it is exact to one count even where phi and theta straddle the roll-over.
"""
import math
from dataclasses import dataclass
from typing import Sequence, Union

import numpy as np

from omnid.errors import OmnidError

PROXIMAL_ENCODER_BITS = 23
GIMBAL_ENCODER_BITS = 12
RATED_TORQUE = 9.0
"""Nm: the SEAs' rated continuous torque (the paper's Table I), a ceiling in code: configuration
may lower a torque limit, never raise it past this."""


class EncoderError(OmnidError):
    """A tick count or encoder description that cannot be converted."""


@dataclass(frozen=True)
class SeaParameters:
    """stiffness k (Nm/rad), continuous torque limit (Nm), encoder resolution (bits)."""

    stiffness: float = 60.1
    torque_limit: float = 9.0
    encoder_bits: int = PROXIMAL_ENCODER_BITS

    def __post_init__(self) -> None:
        if not (math.isfinite(self.stiffness) and self.stiffness > 0):
            raise EncoderError("SeaParameters.stiffness: expected a positive number, got %r"
                               % self.stiffness)
        if not (math.isfinite(self.torque_limit) and 0 < self.torque_limit <= RATED_TORQUE):
            raise EncoderError("SeaParameters.torque_limit: expected a positive number at most "
                               "the SEAs' rated %r Nm, got %r" % (RATED_TORQUE, self.torque_limit))
        _check_bits(self.encoder_bits)

    @property
    def angle_resolution(self) -> float:
        """rad per count of the SEA encoders."""
        return counts_to_radians(1, self.encoder_bits)

    @property
    def torque_resolution(self) -> float:
        """Nm: the torque of one count of spring deflection, k * 2 pi / 2**bits."""
        return self.stiffness * self.angle_resolution


def _check_bits(bits: int) -> None:
    if not isinstance(bits, (int, np.integer)) or isinstance(bits, bool) or not 1 <= bits <= 32:
        raise EncoderError("encoder bits: expected an integer in [1, 32], got %r" % (bits,))


def counts_to_radians(counts, bits: int):
    """Scale a (signed) number of counts to rad: counts * 2 pi / 2**bits."""
    _check_bits(bits)
    scale = 2.0 * math.pi / float(1 << bits)
    if np.ndim(counts):
        return np.asarray(counts, dtype=float) * scale
    return float(counts) * scale


def wrap_counts(counts, bits: int):
    """Map an integer count difference into the signed range [-2**(bits-1), 2**(bits-1))."""
    _check_bits(bits)
    modulus = 1 << bits
    half = modulus >> 1
    arr = np.asarray(counts, dtype=np.int64)
    wrapped = (arr + half) % modulus - half
    return wrapped if np.ndim(counts) else int(wrapped)


def _check_ticks(ticks, bits: int) -> np.ndarray:
    arr = np.asarray(ticks)
    if arr.dtype.kind not in "iu":
        if arr.dtype.kind == "f" and np.all(np.isfinite(arr)) and np.all(arr == np.round(arr)):
            arr = arr.astype(np.int64)
        else:
            raise EncoderError("encoder ticks: expected integers, got %r" % (ticks,))
    arr = arr.astype(np.int64)
    if np.any(arr < 0) or np.any(arr >= (1 << bits)):
        raise EncoderError("encoder ticks: expected 0 <= ticks < 2**%d, got %r" % (bits, ticks))
    return arr


def ticks_to_radians(ticks, bits: int, zero_ticks=0, direction: int = 1):
    """Absolute encoder reading (0 <= ticks < 2**bits) to an angle in [-pi, pi) rad.

    zero_ticks: the reading at angle 0 (calibration); direction: +1 or -1 if the encoder counts
    against the joint's positive sense.  Scalars give a float, arrays an array.
    """
    _check_bits(bits)
    if direction not in (1, -1):
        raise EncoderError("encoder direction: expected +1 or -1, got %r" % (direction,))
    t = _check_ticks(ticks, bits)
    z = _check_ticks(zero_ticks, bits)
    rad = counts_to_radians(wrap_counts(direction * (t - z), bits), bits)
    return float(rad) if np.ndim(ticks) == 0 else rad


def radians_to_ticks(angle, bits: int, zero_ticks=0, direction: int = 1):
    """Inverse of ticks_to_radians: the nearest reading for ``angle`` (rad, any value)."""
    _check_bits(bits)
    a = np.asarray(angle, dtype=float)
    if not np.all(np.isfinite(a)):
        raise EncoderError("angle: expected finite radians, got %r" % (angle,))
    counts = np.round(a * float(1 << bits) / (2.0 * math.pi)).astype(np.int64)
    t = (direction * counts + _check_ticks(zero_ticks, bits)) % (1 << bits)
    return int(t) if np.ndim(angle) == 0 else t


def spring_torque(params: SeaParameters, actuator_angles, proximal_angles) -> np.ndarray:
    """tau = k (phi - theta) (Nm), deflection wrapped to [-pi, pi) so roll-over is harmless."""
    phi = np.asarray(actuator_angles, dtype=float)
    theta = np.asarray(proximal_angles, dtype=float)
    deflection = (phi - theta + math.pi) % (2.0 * math.pi) - math.pi
    return params.stiffness * deflection


def spring_torque_from_ticks(params: SeaParameters, actuator_ticks, proximal_ticks,
                             zero_deflection_ticks=0) -> np.ndarray:
    """tau (Nm) from raw ticks on both sides of the spring: exact to one count at any reading.

    zero_deflection_ticks: (actuator - proximal) reading with the spring relaxed (calibration).
    """
    phi = _check_ticks(actuator_ticks, params.encoder_bits)
    theta = _check_ticks(proximal_ticks, params.encoder_bits)
    counts = wrap_counts(phi - theta - np.asarray(zero_deflection_ticks, dtype=np.int64),
                         params.encoder_bits)
    return params.stiffness * counts_to_radians(counts, params.encoder_bits)


def actuator_angle_for_torque(params: SeaParameters, proximal_angles, torques) -> np.ndarray:
    """phi = theta + tau / k: the motor-side angle that produces ``torques`` (Nm) at theta."""
    return np.asarray(proximal_angles, dtype=float) + np.asarray(torques, dtype=float) / params.stiffness


def clamp_torques(params: SeaParameters, torques: Union[Sequence[float], np.ndarray]) -> np.ndarray:
    """Limit each joint torque to +-torque_limit (Nm).

    A non-finite torque is a bug upstream, never something to send: it raises EncoderError
    rather than being replaced by a value that could drop the payload.
    """
    tau = np.asarray(torques, dtype=float)
    if not np.all(np.isfinite(tau)):
        raise EncoderError("torques: expected finite Nm, got %r" % (torques,))
    return np.clip(tau, -params.torque_limit, params.torque_limit)


# -- scalar fast paths -------------------------------------------------------------------------
# The same conversions for one joint at a time in plain Python ints and floats (per-call numpy on
# 3-vectors costs far more in dispatch than the arithmetic).  Results are identical to the array
# functions above (the same IEEE operations in the same order; Python's round() and numpy's
# round both round half to even); bad input raises the same EncoderError with the same message,
# by falling back to the array functions.

TWO_PI = 2.0 * math.pi


def wrapped_angle(counts: int, modulus: int, half: int, scale: float) -> float:
    """``counts`` (an int: a reading minus its zero, any range) wrapped to [-half, half) and
    scaled to rad (``scale`` = 2 pi / modulus): the one tick -> radian formula of every scalar
    conversion here and of the link's telemetry (omnid.link.messages)."""
    return float((counts + half) % modulus - half) * scale


def _tick_ok(t, bits: int) -> bool:
    return type(t) is int and 0 <= t < (1 << bits)


def bits_ok(bits) -> bool:
    """An encoder resolution the conversions take: an int from 1 to 32 bits."""
    return type(bits) is int and 1 <= bits <= 32


def ticks_to_radians_scalar(ticks: int, bits: int, zero_ticks: int = 0,
                            direction: int = 1) -> float:
    """ticks_to_radians for one int reading and one int zero: a float in [-pi, pi)."""
    if not (type(bits) is int and 1 <= bits <= 32 and (direction == 1 or direction == -1)
            and type(direction) is int and _tick_ok(ticks, bits) and _tick_ok(zero_ticks, bits)):
        return float(ticks_to_radians(ticks, bits, zero_ticks, direction))
    modulus = 1 << bits
    return wrapped_angle(direction * (ticks - zero_ticks), modulus, modulus >> 1,
                         TWO_PI / float(modulus))


# (The checks below are inline, in this order: bits an int in 1..32 (bits_ok), three plain
# ints in [0, 2**bits), three finite plain floats; so
# that anything unusual reaches the same fallback, or raises the same exception, as before.)

def ticks_to_radians3(ticks: Sequence[int], bits: int, zero_ticks: Sequence[int]) -> list:
    """ticks_to_radians for three readings and three zeros (direction +1): three floats."""
    if type(bits) is int and 1 <= bits <= 32 and len(ticks) == 3:
        modulus = 1 << bits
        t0, t1, t2 = ticks
        if (type(t0) is int and type(t1) is int and type(t2) is int
                and 0 <= t0 < modulus and 0 <= t1 < modulus and 0 <= t2 < modulus
                and len(zero_ticks) == 3):
            z0, z1, z2 = zero_ticks
            if (type(z0) is int and type(z1) is int and type(z2) is int
                    and 0 <= z0 < modulus and 0 <= z1 < modulus and 0 <= z2 < modulus):
                half = modulus >> 1
                scale = TWO_PI / float(modulus)
                return [wrapped_angle(t0 - z0, modulus, half, scale),
                        wrapped_angle(t1 - z1, modulus, half, scale),
                        wrapped_angle(t2 - z2, modulus, half, scale)]
    return [float(v) for v in ticks_to_radians(np.asarray(ticks), bits, np.asarray(zero_ticks))]


def radians_to_ticks3(angles: Sequence[float], bits: int, zero_ticks: Sequence[int]) -> list:
    """radians_to_ticks for three finite float angles and three int zeros: three ints."""
    if type(bits) is int and 1 <= bits <= 32 and len(angles) == 3 and len(zero_ticks) == 3:
        modulus = 1 << bits
        z0, z1, z2 = zero_ticks
        if (type(z0) is int and type(z1) is int and type(z2) is int
                and 0 <= z0 < modulus and 0 <= z1 < modulus and 0 <= z2 < modulus):
            a0, a1, a2 = angles
            isfinite = math.isfinite
            if (type(a0) is float and type(a1) is float and type(a2) is float
                    and isfinite(a0) and isfinite(a1) and isfinite(a2)):
                counts_per_rad = float(modulus)
                return [(round(a0 * counts_per_rad / TWO_PI) + z0) % modulus,
                        (round(a1 * counts_per_rad / TWO_PI) + z1) % modulus,
                        (round(a2 * counts_per_rad / TWO_PI) + z2) % modulus]
    return [int(t) for t in radians_to_ticks(np.asarray(angles, dtype=float), bits,
                                             np.asarray(zero_ticks))]


def spring_torques_from_ticks3(params: SeaParameters, actuator_ticks: Sequence[int],
                               proximal_ticks: Sequence[int],
                               zero_deflection_ticks: Sequence[int]) -> list:
    """spring_torque_from_ticks for three int readings per side and three int zeros: floats."""
    bits = params.encoder_bits
    if type(bits) is int and 1 <= bits <= 32 and len(actuator_ticks) == 3:
        modulus = 1 << bits
        a0, a1, a2 = actuator_ticks
        if (type(a0) is int and type(a1) is int and type(a2) is int
                and 0 <= a0 < modulus and 0 <= a1 < modulus and 0 <= a2 < modulus
                and len(proximal_ticks) == 3):
            p0, p1, p2 = proximal_ticks
            if (type(p0) is int and type(p1) is int and type(p2) is int
                    and 0 <= p0 < modulus and 0 <= p1 < modulus and 0 <= p2 < modulus
                    and len(zero_deflection_ticks) == 3):
                z0, z1, z2 = zero_deflection_ticks
                if type(z0) is int and type(z1) is int and type(z2) is int:
                    half = modulus >> 1
                    scale = TWO_PI / float(modulus)
                    k = params.stiffness
                    return [k * wrapped_angle(a0 - p0 - z0, modulus, half, scale),
                            k * wrapped_angle(a1 - p1 - z1, modulus, half, scale),
                            k * wrapped_angle(a2 - p2 - z2, modulus, half, scale)]
    return [float(v) for v in spring_torque_from_ticks(
        params, np.asarray(actuator_ticks), np.asarray(proximal_ticks),
        np.asarray(zero_deflection_ticks, dtype=np.int64))]
