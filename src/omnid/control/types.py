"""What the controllers take and give: one tick's measurements and one tick's commands.

Units SI, angles rad, frames per docs/conventions.md: positions and forces in delta_base axes
(z up, gravity -z), wrench sign = the force the robot applies to the payload.
"""
import enum
from dataclasses import dataclass
from typing import Tuple

import numpy as np


class ArmMode(enum.Enum):
    """What the Delta firmware is told to do this tick (docs/protocol.md)."""

    BRAKE = "brake"    # motor brakes on: the springs carry the load
    HOLD = "hold"      # actuators servoed where they are: the springs carry the load, motors on
    TORQUE = "torque"  # track the joint torque set-points
    RELAX = "relax"    # motors off, brakes released: the robot calibration routine only, in the
                       # home jig (omnid.driver.robot_calibration); never a controller's output


@dataclass(frozen=True, init=False)
class ArmMeasurement:
    """One tick of the Delta's sensors, in SI units.

    t: time (s, the caller's clock, e.g. the firmware's or the bag's); proximal_angles theta (3,),
    actuator_angles phi (3,), gimbal_angles alpha (3,) (x, y, z) rad; spring_torques tau (3,) Nm
    (k (phi - theta)); fresh: False when the link had no new telemetry this tick (stale data);
    firmware_braked: the firmware reports its brakes engaged (status BRAKES_ENGAGED);
    link_stale: with fresh False, whether the link is past its stale tier (3 missed ticks): a
    missed reply inside the tier is answered with nothing sent (the firmware keeps applying the
    last command), one past it with hold.
    """

    t: float
    proximal_angles: np.ndarray
    actuator_angles: np.ndarray
    gimbal_angles: np.ndarray
    spring_torques: np.ndarray
    fresh: bool = True
    firmware_braked: bool = False
    link_stale: bool = True

    def __init__(self, t: float, proximal_angles: np.ndarray, actuator_angles: np.ndarray,
                 gimbal_angles: np.ndarray, spring_torques: np.ndarray, fresh: bool = True,
                 firmware_braked: bool = False, link_stale: bool = True) -> None:
        # One per tick: the fields set at once (a frozen dataclass's own __init__ sets each
        # through object.__setattr__, several times slower)
        self.__dict__.update(t=t, proximal_angles=proximal_angles,
                             actuator_angles=actuator_angles, gimbal_angles=gimbal_angles,
                             spring_torques=spring_torques, fresh=fresh,
                             firmware_braked=firmware_braked, link_stale=link_stale)


STARTUP_STROKE = "start-up stroke"
"""The reason of the start-up stroke's torque commands (omnid.control.startup): the arm servoes
its wrist then, it does not give way to people."""


@dataclass(frozen=True, init=False)
class ArmCommand:
    """mode; torques (3,) Nm (used in TORQUE mode, zeros otherwise); f_com (3,) N the wrist force
    they realise; reason: why this command (a refusal, a safety trigger), '' in normal running;
    release_brakes: ask the firmware to release its brakes (only after an explicit request out
    of brake)."""

    mode: ArmMode
    torques: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    f_com: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    reason: str = ""
    release_brakes: bool = False
    sent: bool = True  # False: nothing goes on the wire this tick (a missed reply in the tier)

    def __init__(self, mode: ArmMode, torques: Tuple[float, float, float] = (0.0, 0.0, 0.0),
                 f_com: Tuple[float, float, float] = (0.0, 0.0, 0.0), reason: str = "",
                 release_brakes: bool = False, sent: bool = True) -> None:
        # One per tick: as ArmMeasurement's
        self.__dict__.update(mode=mode, torques=torques, f_com=f_com, reason=reason,
                             release_brakes=release_brakes, sent=sent)


@dataclass(frozen=True)
class Twist2D:
    """Chassis twist in base_link (REP 103): v_x, v_y m/s, omega_z rad/s."""

    v_x: float = 0.0
    v_y: float = 0.0
    omega_z: float = 0.0
