"""Table I of the paper, from config/omnid.yaml: the derived values the robot must show."""
import math

import pytest

from omnid.config import load_robot_config
from omnid.model.delta import workspace_sphere_reachable_fraction
from omnid.model.derived import home_properties


@pytest.fixture(scope="module")
def props():
    cfg = load_robot_config()
    return home_properties(cfg.delta, cfg.sea)


@pytest.fixture(scope="module")
def cfg():
    return load_robot_config()


def test_home_pose(props):
    assert props.home_theta_deg == pytest.approx([36.6] * 3)
    assert props.home_position_m == pytest.approx([0.0, 0.0, 0.420], abs=1e-9)


def test_stiffness_at_home(props):
    kxx, kyy, kzz = props.stiffness_home_N_per_m
    assert kxx == pytest.approx(kyy, rel=1e-9)
    assert kxx == pytest.approx(1396.0, rel=0.04)   # Table I: 1400 (calculated 1396) N/m
    assert kzz == pytest.approx(1985.0, rel=0.04)   # Table I: 2000 (calculated 1985) N/m


def test_max_continuous_force_along_z(props):
    assert props.max_force_z_N == pytest.approx(90.0, rel=0.05)   # 9 Nm per joint


def test_position_resolution(props):
    assert props.position_resolution_um == pytest.approx(0.3, rel=0.15)


def test_force_and_torque_resolution(props):
    assert props.torque_resolution_uNm == pytest.approx(60.1 * 2 * math.pi / 2 ** 23 * 1e6)
    assert props.force_resolution_uN == pytest.approx(500.0, rel=0.15)


def test_workspace_sphere(props, cfg):
    assert props.workspace_sphere_reachable_fraction >= 0.999
    assert workspace_sphere_reachable_fraction(cfg.delta, 0.13) == 1.0
