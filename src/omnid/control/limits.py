"""The safety layer every arm command passes: torque and force limits, support first.

The wrist force the controllers ask for is the sum of two parts (docs/conventions.md: the force
the robot applies to the payload, delta_base axes, N):

- ``f_support``: what holds the payload and the arm up, the gravity terms f_manip + f_pay;
- ``f_other``: everything else, boundary repulsion f_rest, springs, damping, impedance.

The joints realise f_com through tau = J^T f_com (J the Delta Jacobian, m/rad).  The SEAs give
+-``torque_limit`` continuous (9 Nm, Table I) and the wrist force is bounded by ``max_force``.
People hold the payload these robots support, so when the demand J^T (f_support + f_other) is
over a limit the support is kept and only the other terms give way:

    f_com = f_support + s f_other,   s = the largest value in [0, 1] that satisfies every limit.

Each joint constraint |a_i + s b_i| <= torque_limit (a = J^T f_support, b = J^T f_other) is an
interval in s, and so is the force constraint |f_support + s f_other| <= max_force (a quadratic);
all contain s = 0 when the support fits, so the answer is the smallest of their upper ends, solved
in closed form.  Nothing is ever clipped joint by joint: clipping one joint turns f_com (J^-T mixes
the joints), so it would push the payload sideways and could cut the support itself.  When even
the support alone is over a limit it is scaled, direction kept, by the largest factor that fits,
the other terms are dropped, and ``reason`` says so ("support exceeds the torque limit: scaled
to 0.9").  The only joint-wise clamp left is a rounding guard of a few ulp, so the torques handed
on are within +-torque_limit exactly.

Non-finite input (NaN or inf anywhere in J or the forces) raises nothing: the result has zero
torques, ``limited`` True and reason "non-finite input".  **Zero torques are not a stop**: in
TORQUE mode they let the payload fall.  A caller must test :func:`is_finite_command` and, when it
is False, command ``ArmMode.BRAKE`` (the motor brakes hold the actuators and the springs keep
carrying the load), never TORQUE with these zeros::

    shaped = shape_torques(J, f_support, f_other, limits)
    counter.record(shaped)
    if not is_finite_command(shaped):
        return ArmCommand(ArmMode.BRAKE, reason=shaped.reason)
    torques = ramp_torques(last_torques, shaped.torques, limits.max_torque_step)

:func:`ramp_torques` is the per-tick rate limit for bumpless switching (e.g. from HOLD, starting
from the measured spring torques, into TORQUE): the change is scaled as a whole, its direction
kept, so its largest joint step is at most ``max_torque_step``.

Pure: math and numpy only, no ROS, no I/O, no clocks.  :func:`shape_torques` runs every control
tick (100 Hz to 1 kHz), so its common path (the demand within limits) is a handful of scalar
float operations on the 3-vectors and the 3x3 matrix, which may be nested sequences or numpy
arrays; the limited path adds a few dozen more, still without numpy.
"""
import math
from dataclasses import dataclass
from typing import Dict, Optional, Tuple

import numpy as np

from omnid.errors import OmnidError
from omnid.model.sea import RATED_TORQUE

Vector3 = Tuple[float, float, float]
_Matrix3 = Tuple[float, float, float, float, float, float, float, float, float]

# The one reason of an unusable result: NaN or inf in the input, or finite input so large that
# J^T f leaves the float range (e.g. a Jacobian of 1e308 m/rad), which is no more usable.
REASON_NONFINITE_INPUT = "non-finite input"

# ramp_torques: a remaining change within this fraction of a step is finished in one step, so
# rounding drift never adds a sliver of a step at the end.
_RAMP_SLACK = 1e-9
_ZERO3 = (0.0, 0.0, 0.0)


class LimitsError(OmnidError):
    """A limits setting that cannot be used, or an argument of the wrong shape."""


def _positive(value, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise LimitsError("%s: expected a positive number, got %r" % (what, value))
    number = float(value)
    if not (math.isfinite(number) and number > 0.0):
        raise LimitsError("%s: expected a positive finite number, got %r" % (what, value))
    return number


@dataclass(frozen=True)
class LimitsConfig:
    """torque_limit: Nm, per joint, |tau_i| <= torque_limit (the SEAs' continuous 9 Nm);
    max_force: N, |f_com| <= max_force; max_torque_step: Nm per tick, the largest joint change
    between consecutive commands (:func:`ramp_torques`).  All positive and finite."""

    torque_limit: float = 9.0
    max_force: float = 150.0
    max_torque_step: float = 1.0

    def __post_init__(self) -> None:
        for name in ("torque_limit", "max_force", "max_torque_step"):
            object.__setattr__(self, name, _positive(getattr(self, name), "LimitsConfig." + name))
        if self.torque_limit > RATED_TORQUE:  # a ceiling in code, not a default
            raise LimitsError("LimitsConfig.torque_limit: expected at most the SEAs' rated %r Nm, "
                             "got %r" % (RATED_TORQUE, self.torque_limit))


@dataclass(frozen=True, init=False)
class ShapedTorques:
    """One tick's shaped command.

    torques: Nm (3,), J^T f_com, within +-torque_limit; f_com: N (3,), the wrist force they
    realise, |f_com| <= max_force; other_scale: the factor s applied to f_other (1 = untouched,
    0 = dropped); support_scale: the factor applied to f_support (1 unless the support alone was
    over a limit); limited: True when anything was scaled (or the input was unusable); reason:
    '' or a line for the log.  Use :func:`is_finite_command` before sending it.
    """

    torques: Vector3
    f_com: Vector3
    other_scale: float
    support_scale: float
    limited: bool
    reason: str

    def __init__(self, torques: Vector3, f_com: Vector3, other_scale: float,
                 support_scale: float, limited: bool, reason: str) -> None:
        # One per tick: the fields set at once (a frozen dataclass's own __init__ sets each
        # through object.__setattr__, several times slower)
        self.__dict__.update(torques=torques, f_com=f_com, other_scale=other_scale,
                             support_scale=support_scale, limited=limited, reason=reason)


_NONFINITE_INPUT = ShapedTorques(_ZERO3, _ZERO3, 0.0, 0.0, True, REASON_NONFINITE_INPUT)


def _vector3(value, what: str) -> Vector3:
    if isinstance(value, np.ndarray):
        if value.shape != (3,):
            raise LimitsError("%s: expected shape (3,), got %s" % (what, value.shape))
        value = value.tolist()
    try:
        x, y, z = value
        return float(x), float(y), float(z)
    except (TypeError, ValueError):
        raise LimitsError("%s: expected 3 numbers, got %r" % (what, value)) from None


def _matrix3(value) -> _Matrix3:
    """The 3x3 Jacobian as 9 floats, row-major: J[row][column]."""
    if isinstance(value, np.ndarray):
        if value.shape != (3, 3):
            raise LimitsError("J: expected shape (3, 3), got %s" % (value.shape,))
        value = value.tolist()
    try:
        (j00, j01, j02), (j10, j11, j12), (j20, j21, j22) = value
        return (float(j00), float(j01), float(j02), float(j10), float(j11), float(j12),
                float(j20), float(j21), float(j22))
    except (TypeError, ValueError):
        raise LimitsError("J: expected a 3x3 matrix of numbers, got %r" % (value,)) from None


def shape_torques(J, f_support, f_other, config: LimitsConfig) -> ShapedTorques:
    """Joint torques tau = J^T f_com for f_com = f_support + f_other, brought within the limits
    support first (module docstring).

    J: (3, 3) m/rad, J[row][column] = d x_row / d theta_column, a numpy array or nested
    sequences; f_support, f_other: (3,) N.  Never raises on non-finite values (see
    :func:`is_finite_command`); raises LimitsError only on a wrong shape or a non-number.
    """
    return shape_floats(_matrix3(J), _vector3(f_support, "f_support"),
                        _vector3(f_other, "f_other"), config)


def shape_floats(j: _Matrix3, f_support: Vector3, f_other: Vector3,
                 config: LimitsConfig) -> ShapedTorques:
    """:func:`shape_torques` for inputs already in its working form, the control tick's: ``j``
    J as 9 floats row-major (J[row][column] at 3 row + column: ArmSnapshot.jacobian_flat),
    the forces as 3 floats each.  Unchecked (the tick's values are floats by construction, and
    checking them again every tick was a tenth of its time)."""
    s0, s1, s2 = f_support
    o0, o1, o2 = f_other
    limit = config.torque_limit
    max_force = config.max_force
    # Common path: the demand fits as it is, and is passed on exactly.
    c0 = s0 + o0
    c1 = s1 + o1
    c2 = s2 + o2
    j00, j01, j02, j10, j11, j12, j20, j21, j22 = j
    t0 = j00 * c0 + j10 * c1 + j20 * c2
    t1 = j01 * c0 + j11 * c1 + j21 * c2
    t2 = j02 * c0 + j12 * c1 + j22 * c2
    # Written so that NaN fails every test and takes the careful path.
    if (-limit <= t0 <= limit and -limit <= t1 <= limit and -limit <= t2 <= limit
            and c0 * c0 + c1 * c1 + c2 * c2 <= max_force * max_force):
        return ShapedTorques((t0, t1, t2), (c0, c1, c2), 1.0, 1.0, False, "")
    return _shape_limited(j, (s0, s1, s2), (o0, o1, o2), limit, max_force)


def _joint_torques(j: _Matrix3, f0: float, f1: float, f2: float) -> Vector3:
    """J^T f."""
    return (j[0] * f0 + j[3] * f1 + j[6] * f2,
            j[1] * f0 + j[4] * f1 + j[7] * f2,
            j[2] * f0 + j[5] * f1 + j[8] * f2)


def _all_finite(values) -> bool:
    for v in values:
        if not math.isfinite(v):
            return False
    return True


def _shape_limited(j: _Matrix3, f_s: Vector3, f_o: Vector3, limit: float,
                   max_force: float) -> ShapedTorques:
    """The demand is over a limit (or not finite): scale the other terms, else the support."""
    if not (_all_finite(j) and _all_finite(f_s) and _all_finite(f_o)):
        return _NONFINITE_INPUT
    s0, s1, s2 = f_s
    o0, o1, o2 = f_o

    # 1. Does the support fit on its own?  Worked on f_support / max|f_support_i| so that any
    #    finite force, up to 1e308 N, neither overflows nor turns into NaN.
    m_s = max(abs(s0), abs(s1), abs(s2))
    if m_s > 0.0:
        u0, u1, u2 = s0 / m_s, s1 / m_s, s2 / m_s
        ua = _joint_torques(j, u0, u1, u2)
        if not _all_finite(ua):
            return _NONFINITE_INPUT
        # Largest multiple k of u that fits: k |ua_i| <= limit and k |u| <= max_force.
        k_torque = math.inf
        for a in ua:
            if a != 0.0:
                k_torque = min(k_torque, limit / abs(a))
        k_force = max_force / math.hypot(u0, u1, u2)
        k = min(k_torque, k_force)
        if k < m_s:
            # The support alone is over a limit: f_com = k u = (k / m_s) f_support, others dropped.
            scale = k / m_s
            reason = "support exceeds the %s limit: scaled to %.3g" % (
                "torque" if k_torque <= k_force else "force", scale)
            return _finish(j, (k * u0, k * u1, k * u2), 0.0, scale, reason, limit)

    # 2. The support fits: find the largest s in [0, 1] with f_support + s f_other within every
    #    limit.  Again on w = f_other / max|f_other_i|, s = s_w / m_o.
    m_o = max(abs(o0), abs(o1), abs(o2))
    if m_o == 0.0:
        # No other terms: the demand was the support, over a limit by rounding only.
        s = 1.0
        binding = "torque"
    else:
        w0, w1, w2 = o0 / m_o, o1 / m_o, o2 / m_o
        wb = _joint_torques(j, w0, w1, w2)
        if not _all_finite(wb):
            return _NONFINITE_INPUT
        sa = _joint_torques(j, s0, s1, s2)
        s_w = math.inf
        binding = "torque"
        for a, b in zip(sa, wb):
            # |a + s_w b| <= limit, with |a| <= limit: the upper end of the interval.
            if b > 0.0:
                bound = max(0.0, limit - a) / b
            elif b < 0.0:
                bound = max(0.0, limit + a) / -b
            else:
                continue
            if bound < s_w:
                s_w = bound
        # |f_s + t e| <= max_force along the unit vector e = w / |w|: the larger root of
        # t^2 + 2 c t - D = 0 with c = f_s . e, D = max_force^2 - |f_s|^2 >= 0, written without
        # cancellation.
        n_w = math.hypot(w0, w1, w2)
        c = (s0 * w0 + s1 * w1 + s2 * w2) / n_w
        n_s = math.hypot(s0, s1, s2)
        d = max(0.0, (max_force - n_s) * (max_force + n_s))
        root = math.sqrt(d + c * c)
        t = d / (c + root) if c > 0.0 else root - c
        bound = t / n_w
        if bound < s_w:
            s_w = bound
            binding = "force"
        s = min(1.0, s_w / m_o)
    reason = "demand exceeds the %s limit: other terms scaled to %.3g" % (binding, s)
    return _finish(j, (s0 + s * o0, s1 + s * o1, s2 + s * o2), s, 1.0, reason, limit)


def _finish(j: _Matrix3, f_com: Vector3, other_scale: float, support_scale: float, reason: str,
            limit: float) -> ShapedTorques:
    torques = _joint_torques(j, f_com[0], f_com[1], f_com[2])
    if not (_all_finite(torques) and _all_finite(f_com)):
        return _NONFINITE_INPUT
    # f_com was chosen to fit; this only removes the few ulp of excess rounding can leave.
    t0, t1, t2 = torques
    clamped = (min(limit, max(-limit, t0)), min(limit, max(-limit, t1)),
               min(limit, max(-limit, t2)))
    return ShapedTorques(clamped, f_com, other_scale, support_scale, True, reason)


def is_finite_command(shaped: ShapedTorques) -> bool:
    """True when ``shaped`` is a command the arm may track in TORQUE mode.

    False when :func:`shape_torques` met non-finite input (reason "non-finite input", also
    given when finite input overflows J^T f): its zero torques are
    a placeholder, not a stop.  The caller must then command ``ArmMode.BRAKE`` (brakes on, the
    springs keep carrying the payload), never TORQUE with zeros, which would drop the payload.
    """
    if shaped.reason == REASON_NONFINITE_INPUT:
        return False
    return _all_finite(shaped.torques) and _all_finite(shaped.f_com)


def ramp_torques(previous, target, max_step: float) -> Vector3:
    """One tick of a rate-limited move from ``previous`` toward ``target`` (Nm, (3,) each).

    The change target - previous is scaled as a whole, so its direction is kept and its largest
    joint component is at most ``max_step`` (Nm); once within a step the target is returned
    exactly, so a change of largest component m arrives in ceil(m / max_step) ticks.
    Both within +-torque_limit, every point on the way is too.

    Non-finite values raise nothing: a non-finite target keeps ``previous`` (hold the last good
    command); a non-finite ``previous`` (no baseline) jumps to ``target``; both give zeros, and
    the caller must already be braking (:func:`is_finite_command`).
    """
    step = _positive(max_step, "max_step")
    return ramp_floats(_vector3(previous, "previous"), _vector3(target, "target"), step)


def ramp_floats(previous: Vector3, target: Vector3, step: float) -> Vector3:
    """:func:`ramp_torques` for inputs already floats and a ``step`` already checked positive
    (the control tick's: its limits were checked when configured)."""
    p0, p1, p2 = previous
    g0, g1, g2 = target
    target_ok = math.isfinite(g0) and math.isfinite(g1) and math.isfinite(g2)
    previous_ok = math.isfinite(p0) and math.isfinite(p1) and math.isfinite(p2)
    if not target_ok:
        return (p0, p1, p2) if previous_ok else _ZERO3
    if not previous_ok:
        return (g0, g1, g2)
    d0, d1, d2 = g0 - p0, g1 - p1, g2 - p2
    largest = max(abs(d0), abs(d1), abs(d2))
    if largest <= step * (1.0 + _RAMP_SLACK):
        return (g0, g1, g2)
    k = step / largest
    return (p0 + k * d0, p1 + k * d1, p2 + k * d2)


class TorqueCounter:
    """How often the limits acted, for diagnostics: counts of ticks recorded.

    ticks: every recorded result; other_scaled: the other terms were scaled down (support kept);
    support_scaled: the support itself was scaled (the other terms dropped); nonfinite: the input
    was unusable (the caller braked).  Each tick counts in at most one of the last three.
    """

    def __init__(self) -> None:
        self.ticks = 0
        self.other_scaled = 0
        self.support_scaled = 0
        self.nonfinite = 0

    def record(self, shaped: ShapedTorques, finite: Optional[bool] = None) -> None:
        """Count one tick's result of :func:`shape_torques`; ``finite``: its
        :func:`is_finite_command`, when the caller has it already."""
        self.ticks += 1
        if not (is_finite_command(shaped) if finite is None else finite):
            self.nonfinite += 1
        elif shaped.support_scale < 1.0:
            self.support_scaled += 1
        elif shaped.other_scale < 1.0:
            self.other_scaled += 1

    def as_dict(self) -> Dict[str, int]:
        """The counts by name, for a log line or a diagnostics message."""
        return {"ticks": self.ticks, "other_scaled": self.other_scaled,
                "support_scaled": self.support_scaled, "nonfinite": self.nonfinite}
