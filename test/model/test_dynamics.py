"""Manipulator mass matrix and f_manip: the paper's -Lambda g against the energy gradient."""
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from omnid.model.delta import DeltaGeometry, inverse_kinematics, jacobian
from omnid.model.dynamics import (
    GRAVITY,
    ArmMasses,
    DynamicsError,
    f_manip,
    f_manip_paper,
    gravity_torque,
    mass_matrix,
    potential_energy,
    task_space_inertia,
)

GEOM = DeltaGeometry(gimbal_offset=0.06028386409129022)
MASSES = ArmMasses()
PLATFORM_ONLY = ArmMasses(proximal_mass=0.0, proximal_inertia=0.0, distal_mass=0.0,
                          platform_mass=0.45, gimbal_mass=0.55)
offsets = st.tuples(*[st.floats(-0.12, 0.12) for _ in range(3)]).filter(
    lambda v: np.linalg.norm(v) <= 0.12)


def theta_at(offset):
    return inverse_kinematics(GEOM, GEOM.home_position + np.array(offset))


def test_gravity_points_down_the_base_z():
    assert GRAVITY == -9.81


@given(offsets)
def test_forms_agree_for_platform_carried_mass(offset):
    theta = theta_at(offset)
    expected = np.array([0.0, 0.0, 1.0 * 9.81])  # 1 kg on the platform, held up
    np.testing.assert_allclose(f_manip(GEOM, PLATFORM_ONLY, theta), expected, atol=1e-9)
    np.testing.assert_allclose(f_manip_paper(GEOM, PLATFORM_ONLY, theta), expected, atol=1e-9)
    np.testing.assert_allclose(task_space_inertia(GEOM, PLATFORM_ONLY, theta), np.eye(3), atol=1e-9)


def test_forms_differ_for_link_masses_and_the_gradient_holds_the_arm():
    theta = GEOM.home_angles
    exact = f_manip(GEOM, MASSES, theta)
    paper = f_manip_paper(GEOM, MASSES, theta)
    assert exact[2] > 0 and paper[2] > 0
    assert abs(exact[2] - paper[2]) > 0.5  # N: the inertia form misses the links' lever arms
    # The joint torques J^T f_manip balance gravity exactly: dV/dtheta.
    np.testing.assert_allclose(jacobian(GEOM, theta).T @ exact,
                               gravity_torque(GEOM, MASSES, theta), atol=1e-12)


@given(offsets)
def test_gravity_torque_is_the_gradient_of_potential_energy(offset):
    theta = theta_at(offset)
    h = 1e-6
    grad = np.empty(3)
    for i in range(3):
        d = np.zeros(3)
        d[i] = h
        grad[i] = (potential_energy(GEOM, MASSES, theta + d)
                   - potential_energy(GEOM, MASSES, theta - d)) / (2 * h)
    np.testing.assert_allclose(gravity_torque(GEOM, MASSES, theta), grad, atol=1e-6)


@given(offsets)
def test_mass_matrix_symmetric_positive_definite(offset):
    M = mass_matrix(GEOM, MASSES, theta_at(offset))
    np.testing.assert_allclose(M, M.T, atol=1e-12)
    assert np.min(np.linalg.eigvalsh(M)) > 0


def test_bad_masses_by_message():
    with pytest.raises(DynamicsError, match="platform_mass: expected a non-negative number"):
        ArmMasses(platform_mass=-1.0)
    with pytest.raises(DynamicsError, match=r"proximal_com_fraction: expected a fraction in \[0, 1\]"):
        ArmMasses(proximal_com_fraction=1.5)
