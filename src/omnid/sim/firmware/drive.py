"""The SEA drive as built: motor and gearhead inertia, the firmware's 800 Hz PID, drive friction,
the drive's peak torque, the brake's rating and the springs' travel stop.

Per joint, everything referred to the joint side of the 42.9:1 reduction (the paper: a 25:1
40PE025 planetary gearhead and a 12:7 toothed belt).  The actuator angle phi (before the
springs) obeys

    J phi'' = u - tau_spring - b phi' - f_c sign(phi')        (sticking while |net| <= f_c)

with J = J_motor N^2 + J_yoke, u the motor's torque (clamped to the drive's peak), tau_spring the
springs' true torque on the yoke (k (phi - theta), plus the hard stop beyond the springs' travel),
b and f_c the drive's viscous and Coulomb friction.  The firmware's loops run once per 800 Hz tick
(zero-order hold) on what its encoders read; the mechanics integrate in ``SUBSTEPS`` sub-steps:

- **torque**: u = tau_set + kp e + ki int(e) - kd d(tau_meas)/dt, e = tau_set - tau_meas, with
  tau_meas = k (phi_q - theta_q) from the two 23-bit encoders (nominal k: what the firmware
  knows); the integrator runs only while u is not saturated and |e| is within
  ``integral_band``.
- **hold**: a PID on the actuator angle toward the angle held, with the measured spring torque
  fed forward (the SEA firmware knows it), u = tau_meas + kp_h (phi_h - phi_q) + ki_h int(...)
  - kd_h phi_q'; up to the drive's peak torque, beyond which the springs back-drive the
  actuator.
- **brake**: the brake on the motor shaft holds the actuator while the springs' torque is within
  its rating times the reduction; beyond, it slips (kinetic torque: the rating).

So the step response, the bandwidth, the deadband of a held joint and a brake's slip are results
of these numbers, not inputs.  Each parameter's source is beside it: the paper where it gives
one, else marked an assumption with its reasoning.
"""
import math
from dataclasses import dataclass, fields
from functools import cached_property
from typing import Tuple

from omnid.errors import OmnidError

SUBSTEPS = 1
"""Sub-steps of the drive mechanics per 800 Hz firmware tick."""


@dataclass(frozen=True)
class DriveParameters:
    """One SEA's drive, joint-side units (Nm, rad, kg m^2, s).  See the module docstring."""

    gear_ratio: float = 25.0 * 12.0 / 7.0
    """The paper: a 25:1 planetary gearhead (40PE025) and a 12:7 belt reduction: 42.86:1."""
    motor_inertia: float = 0.065e-4
    """kg m^2 at the motor shaft: rotor, brake and gearhead input.  Assumption: 100 W, 40 mm frame
    servo motors with holding brakes (the class of the paper's J0100-353-3-000) have 0.05-0.07
    kg cm^2 of rotor and brake, the gearhead's input stage about 0.005 kg cm^2."""
    yoke_inertia: float = 1.0e-3
    """kg m^2 at the joint: the SEA's yoke, pulley and spring anchors.  Assumption (a 0.5 kg
    aluminium yoke of about 8 cm radius of gyration would be 3e-3; the belt's output pulley and
    yoke are lighter)."""
    peak_torque: float = 18.0
    """Nm at the joint: the drive's peak (current-limited) torque.  Assumption: servo amplifiers
    deliver 2-3x their continuous current for seconds; 2x the paper's 9 Nm continuous (the SEA's
    torque_limit, where set-points clamp, omnid.model.sea.SeaParameters) is taken."""
    brake_torque: float = 0.32
    """Nm at the motor shaft: the holding brake's rating.  Assumption: the brake option of 100 W
    servo motors is rated at the motor's continuous torque, 0.32 Nm; through the reduction,
    13.7 Nm at the joint."""
    coulomb: float = 0.03
    """Nm at the joint: the drive's Coulomb friction (the gearhead and belt back-driven); the
    robot calibration's relax mode meets the same band.  Assumption, within the 0.01 Nm torque
    precision's reach (the paper: any change of 0.01 Nm is detected)."""
    viscous: float = 0.05
    """Nm s/rad at the joint: the drive's viscous friction.  Assumption (gearhead oil drag
    reflected through 42.9:1)."""
    spring_travel: float = 0.35
    """rad: the springs' deflection before the yoke meets its hard stop (+-20 deg, +-21 Nm at
    k = 60.1 Nm/rad, beyond the drive's peak).  Assumption: the antagonistic extension springs'
    safe stretch."""
    stop_stiffness: float = 3000.0
    """Nm/rad: the hard stop beyond the springs' travel (an aluminium stop with a rubber pad).
    Assumption."""
    kp: float = 3.2
    """The torque loop's proportional gain (Nm/Nm).  Tuned here so that a blocked joint's 5 Nm
    step settles in under 0.1 s and the bandwidth is 20-30 Hz (the paper's measurements)."""
    ki: float = 20.0
    """1/s: the torque loop's integral gain (removes the friction's steady error)."""
    integral_band: float = 0.05
    """Nm: the torque loop integrates only while its error is within this band (the feedforward
    carries a step; the integrator is for the friction's steady error, not the transient)."""
    kd: float = 0.042
    """s: the torque loop's derivative gain, on the measured torque's rate."""
    hold_kp: float = 400.0
    """Nm/rad: the hold loop's stiffness on the actuator angle.  Assumption (with the spring's
    torque fed forward only the drive's friction and inertia deflect it)."""
    hold_ki: float = 1000.0
    """Nm/(rad s): the hold loop's integral gain."""
    hold_kd: float = 3.8
    """Nm s/rad: the hold loop's damping."""

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                    or v < 0.0:
                raise OmnidError("drive.%s: expected a number >= 0, got %r" % (f.name, v))
        for name in ("gear_ratio", "motor_inertia", "peak_torque", "spring_travel"):
            if getattr(self, name) <= 0.0:
                raise OmnidError("drive.%s: expected a positive number, got %r"
                                 % (name, getattr(self, name)))

    # derived once, on the first read (the firmware's tick reads them): the parameters are frozen
    @cached_property
    def inertia(self) -> float:
        """kg m^2: the actuator's inertia at the joint, J_motor N^2 + J_yoke."""
        return self.motor_inertia * self.gear_ratio ** 2 + self.yoke_inertia

    @cached_property
    def brake_joint_torque(self) -> float:
        """Nm at the joint: what the brake holds, its rating times the reduction."""
        return self.brake_torque * self.gear_ratio


def spring_torque(k: float, travel: float, stop: float, deflection: float) -> float:
    """The springs' torque (Nm) at ``deflection`` = phi - theta (rad): k d within the travel,
    plus the hard stop's stop (|d| - travel) beyond it."""
    if deflection > travel:
        return k * deflection + stop * (deflection - travel)
    if deflection < -travel:
        return k * deflection + stop * (deflection + travel)
    return k * deflection


def advance(p: DriveParameters, k: float, dt: float, u: float, braked: bool, phi: float,
            phi_dot: float, theta: float, gain: float, bias: float) -> Tuple[float, float, float]:
    """The actuator's mechanics over one firmware tick of ``dt`` s with the motor torque ``u``
    (Nm, joint side, already clamped) held: (phi, phi_dot, the springs' true torque at the end).
    theta: the proximal angle (rad, held over the tick); gain, bias: the springs' sensing errors
    (the firmware's k (phi - theta) is (1 + gain) tau_true + bias, so the true zero is bias / k
    from the firmware's and the true stiffness k / (1 + gain)).  ``braked``: the motor shaft is
    locked while the springs' torque is within the brake's rating, slipping against it beyond."""
    h = dt / SUBSTEPS
    J = p.inertia
    kt = k / (1.0 + gain)
    zero = bias / k
    travel, stop = p.spring_travel, p.stop_stiffness
    fc, b = p.coulomb, p.viscous
    brake = p.brake_joint_torque
    for _ in range(SUBSTEPS):
        tau = spring_torque(kt, travel, stop, phi - theta - zero)
        if braked:
            hold = brake
            drive = -tau
        else:
            hold = fc
            drive = u - tau - b * phi_dot
        if phi_dot == 0.0 and -hold <= drive <= hold:
            continue  # static friction (or the brake) holds
        friction = hold if phi_dot > 0.0 or (phi_dot == 0.0 and drive > 0.0) else -hold
        new_dot = phi_dot + h * (drive - friction) / J
        if phi_dot != 0.0 and (new_dot > 0.0) != (phi_dot > 0.0):
            new_dot = 0.0  # friction stops it within the sub-step; it sticks
        phi_dot = new_dot
        phi += h * phi_dot
    return phi, phi_dot, spring_torque(kt, travel, stop, phi - theta - zero)


def clamp(u: float, limit: float) -> float:
    return -limit if u < -limit else (limit if u > limit else u)
