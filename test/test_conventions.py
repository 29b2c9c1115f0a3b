"""Pins every convention of docs/conventions.md."""
import math

import numpy as np
import pytest

from omnid.config import load_payload, load_robot_config
from omnid.model import dynamics, mecanum
from omnid.model.delta import forward_kinematics, jacobian
from omnid.model.gimbal import gimbal_angles, rotation_from_rpy, wrist_rotation
from omnid.model.payload import payload_shares
from omnid.model.sea import ticks_to_radians

CFG = load_robot_config()
GEOM = CFG.delta


def test_units_are_si():
    # Lengths in m, angles in rad in the loaded configuration.
    assert GEOM.distal_length == 0.368
    assert GEOM.joint_max == pytest.approx(math.radians(100))
    assert GEOM.home_theta == pytest.approx(math.radians(36.6))


def test_delta_base_legs():
    u = GEOM.leg_directions
    np.testing.assert_allclose(u[0], [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(u[1], [math.cos(2 * math.pi / 3), math.sin(2 * math.pi / 3), 0])
    # The platform is above the proximal joints.
    assert GEOM.home_position[2] > 0


def test_gravity_is_minus_z():
    assert dynamics.GRAVITY == -9.81
    f = dynamics.f_manip_paper(GEOM, CFG.masses, GEOM.home_angles)
    assert f[2] > 0  # -Lambda [0, 0, g] points up


def test_positive_torque_lifts_the_leg():
    # tau = J^T f with f up: every joint torque is positive, i.e. lifting.
    tau = jacobian(GEOM, GEOM.home_angles).T @ np.array([0, 0, 10.0])
    assert np.all(tau > 0)
    up = forward_kinematics(GEOM, GEOM.home_angles + 0.01)
    assert up[2] > GEOM.home_position[2]


def test_gimbal_axis_nearest_the_platform_is_yaw():
    R = wrist_rotation([0.2, -0.1, 0.8])
    np.testing.assert_allclose(R, rotation_from_rpy(0.2, -0.1, 0.8), atol=1e-12)
    np.testing.assert_allclose(wrist_rotation([0, 0, 0.8]) @ [0, 0, 1], [0, 0, 1], atol=1e-12)


def test_wrench_is_force_on_the_payload():
    payload = load_payload(str(CFG.source).replace("omnid.yaml", "payloads/single_5kg.yaml"))
    f = payload_shares(payload, np.eye(3)).forces[0]
    assert f[2] == pytest.approx(5.0 * 9.81)  # holding up is +z


def test_angle_ranges():
    assert ticks_to_radians((1 << 23) // 2, 23) == -math.pi
    a = gimbal_angles(wrist_rotation([math.pi - 1e-9, 0.3, -math.pi + 1e-9]))
    assert -math.pi <= a[0] < math.pi and -math.pi / 2 <= a[1] <= math.pi / 2
    assert -math.pi <= a[2] < math.pi


def test_mecanum_wheel_order():
    w = mecanum.wheel_speeds(CFG.base, [1.0, 0.0, 0.0])
    assert np.all(w > 0)
    w = mecanum.wheel_speeds(CFG.base, [0.0, 0.0, 1.0])
    assert w[0] < 0 < w[1] and w[2] < 0 < w[3]  # turning left: left wheels back
