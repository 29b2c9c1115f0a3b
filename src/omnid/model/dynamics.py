"""Manipulator mass matrix and the wrist force that holds the arm's own moving parts.

Lumped model (masses in kg, configurable in config/omnid.yaml):
- each proximal link: mass m_prox with its centre of mass a fraction c of the way to the elbow,
  plus its rotational inertia about that centre; it turns with theta_i;
- each distal parallelogram pair: mass m_dist, half lumped at the elbow, half at the platform
  (the usual Delta approximation);
- platform and gimbal: m_plat and m_gimbal, carried with the gimbal centre.  A point-mass gimbal
  makes the 3x3 translational mass independent of alpha; the argument is kept so a richer gimbal
  model can slot in.

Joint-space mass matrix (3, 3) kg m^2:
    M(theta) = diag(I_prox + m_prox (c L)^2 + m_dist/2 L^2) + m_moving J^T J,
    m_moving = m_plat + m_gimbal + 3 m_dist / 2.
Task-space inertia Lambda = J^-T M J^-1 (kg).  The paper's f_manip = -Lambda [0, 0, g]^T with the
signed g = -9.81 m/s^2 is exact only for mass carried by the platform (Lambda = m_moving I); with
link masses the exact holding force is the gradient of the arm's potential energy V(theta):
    f_manip = J^-T dV/dtheta,
the wrist force whose joint torques J^T f balance gravity.  Both are provided; the controllers use
the gradient form.
"""
from dataclasses import dataclass

import numpy as np

from omnid.errors import OmnidError
from omnid.model.delta import DeltaGeometry, forward_kinematics, inverse_jacobian, jacobian
from omnid.validate import check_config

GRAVITY = -9.81
"""Signed gravitational acceleration along delta_base / base_link z (m/s^2)."""


class DynamicsError(OmnidError):
    """Bad mass parameters."""


@dataclass(frozen=True)
class ArmMasses:
    """Lumped moving masses of the Delta (kg) and the proximal links' inertia (kg m^2)."""

    proximal_mass: float = 0.35
    proximal_com_fraction: float = 0.5
    proximal_inertia: float = 0.0012
    distal_mass: float = 0.15
    platform_mass: float = 0.45
    gimbal_mass: float = 0.55

    RULES = {"proximal_mass": ">= 0", "proximal_com_fraction": "[0, 1]",
             "proximal_inertia": ">= 0", "distal_mass": ">= 0", "platform_mass": ">= 0",
             "gimbal_mass": ">= 0"}

    def __post_init__(self) -> None:
        check_config(self, DynamicsError)

    @property
    def moving_mass(self) -> float:
        """kg carried with the gimbal centre: platform, gimbal, half of each distal pair."""
        return self.platform_mass + self.gimbal_mass + 1.5 * self.distal_mass


def joint_inertia(geometry: DeltaGeometry, masses: ArmMasses) -> float:
    """kg m^2 about one proximal joint: the link, plus half its distal pair at the elbow."""
    L = geometry.proximal_length
    c = masses.proximal_com_fraction * L
    return masses.proximal_inertia + masses.proximal_mass * c * c + 0.5 * masses.distal_mass * L * L


def mass_matrix(geometry: DeltaGeometry, masses: ArmMasses, theta, alpha=None) -> np.ndarray:
    """Joint-space mass matrix M(theta, alpha) (3, 3) kg m^2 (see the module docstring)."""
    J = jacobian(geometry, theta)
    return joint_inertia(geometry, masses) * np.eye(3) + masses.moving_mass * J.T @ J


def task_space_inertia(geometry: DeltaGeometry, masses: ArmMasses, theta, alpha=None) -> np.ndarray:
    """Lambda = J^-T M J^-1 (3, 3) kg at the gimbal centre, delta_base axes."""
    Jinv = inverse_jacobian(geometry, theta)
    return Jinv.T @ mass_matrix(geometry, masses, theta, alpha) @ Jinv


def potential_energy(geometry: DeltaGeometry, masses: ArmMasses, theta, g: float = GRAVITY) -> float:
    """V(theta) (J) of the arm's moving parts, zero at the base plane: V = -g sum m z."""
    theta = np.asarray(theta, dtype=float)
    L = geometry.proximal_length
    c = masses.proximal_com_fraction * L
    link_heights = (masses.proximal_mass * c + 0.5 * masses.distal_mass * L) * np.sin(theta)
    z = forward_kinematics(geometry, theta, check_limits=False)[2]
    return float(-g * (np.sum(link_heights) + masses.moving_mass * z))


def gravity_torque(geometry: DeltaGeometry, masses: ArmMasses, theta, g: float = GRAVITY) -> np.ndarray:
    """dV/dtheta (3,) Nm: the joint torques that hold the arm still against gravity."""
    theta = np.asarray(theta, dtype=float)
    L = geometry.proximal_length
    c = masses.proximal_com_fraction * L
    links = -g * (masses.proximal_mass * c + 0.5 * masses.distal_mass * L) * np.cos(theta)
    J = jacobian(geometry, theta)
    return links + (-g) * masses.moving_mass * J[2, :]


def f_manip(geometry: DeltaGeometry, masses: ArmMasses, theta, g: float = GRAVITY) -> np.ndarray:
    """Wrist force (3,) N, delta_base axes, that holds the arm's own moving parts: J^-T dV/dtheta."""
    return inverse_jacobian(geometry, theta).T @ gravity_torque(geometry, masses, theta, g)


def f_manip_paper(geometry: DeltaGeometry, masses: ArmMasses, theta, alpha=None,
                  g: float = GRAVITY) -> np.ndarray:
    """The paper's form -Lambda [0, 0, g]^T (N): exact for platform-carried mass only."""
    return -task_space_inertia(geometry, masses, theta, alpha) @ np.array([0.0, 0.0, g])
