"""The team monitor's core: pose from the wrists, collinearity, stiffness against the bounds."""
import math
import os

import numpy as np
import pytest

from omnid.config import default_config_dir, load_payload, load_robot_config
from omnid.model.gimbal import rotation_from_rpy
from omnid.sim.physics import scalar_ik
from omnid.team.monitor import TeamMonitor, fit_pose

CFG = load_robot_config()
PVC = load_payload(os.path.join(default_config_dir(), "payloads", "pvc_pipes.yaml"))
HOME = list(CFG.delta.home_position)


def test_the_pose_fit_recovers_a_rigid_motion():
    R = rotation_from_rpy(0.05, -0.02, 0.7)
    p = np.array([1.0, -2.0, 0.42])
    model = [g.position for g in PVC.grasps]
    measured = [R @ np.asarray(m) + p for m in model]
    R_, p_, rms = fit_pose(model, measured)
    assert np.allclose(R_, R, atol=1e-9) and np.allclose(p_, p, atol=1e-9) and rms < 1e-12


def test_the_team_at_home_is_fully_manipulable_and_within_its_stiffness_bounds():
    mon = TeamMonitor(CFG, PVC)
    wrists = [list(np.asarray(g.position) + [0.0, 0.0, 0.42]) for g in PVC.grasps]
    theta = scalar_ik(CFG.delta, HOME)
    v = mon.update(wrists, [theta] * 3)
    assert v.robots == 3 and v.position == pytest.approx((0.0, 0.0, 0.42), abs=1e-9)
    assert (v.rank, v.n_p, v.force_rank) == (6, 6, 6)
    assert v.collinearity > 0.1 and not [w for w in v.warnings if "collinear" in w]
    # Table I: the wrist stiffness at home is 2021 N/m at most (along z), under the 2500 bound
    assert max(v.wrist_stiffness) == pytest.approx(2021, rel=0.01)
    # three wrists in parallel: the payload's translational stiffness is three times one's
    assert v.payload_stiffness[0] == pytest.approx(3 * 2021, rel=0.01)
    # about z each wrist adds k_xy r^2 (1356 N/m at home): 1356 (0.9^2 + 2 (0.45^2 + 0.75^2))
    # = 3173 Nm/rad for the PVC layout, over config/omnid.yaml's 2000 Nm/rad bound: the monitor
    # says so, as advice (the hardware's passive stiffness: not a warning that something is wrong)
    rz = sum(g.position[0] ** 2 + g.position[1] ** 2 for g in PVC.grasps)
    assert v.payload_stiffness[1] == pytest.approx(1356 * rz, rel=0.01)
    assert [w for w in v.advice if "rotational" in w and "exceeds the bound 2000" in w]
    assert not [w for w in v.warnings if "stiffness" in w]


def test_wrists_in_a_line_warn_and_drop_the_rank():
    mon = TeamMonitor(CFG, PVC)
    # the third wrist dragged onto the line of the first two (as a folding payload would)
    line = [[0.9, 0.0, 0.42], [-0.45, 0.75, 0.42], [-1.8, 1.5, 0.42]]
    v = mon.update(line, [None] * 3)
    assert v.force_rank == 5 and v.rank == 5
    assert v.collinearity < 1e-6
    assert any("collinear" in w for w in v.warnings)
    assert v.residual > 0.1  # and the pose fit says the grasps no longer match the file


def test_too_few_robots_no_pose():
    v = TeamMonitor(CFG, PVC).update([[0, 0, 0.42], None, None], [None] * 3)
    assert v.position is None and v.rank == 0 and "1 of 3" in v.warnings[0]
    assert math.isnan(v.residual)
