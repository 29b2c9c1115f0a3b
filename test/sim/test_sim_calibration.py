"""Each simulated robot runs with the calibration its own simulated routine gave, never the
plant's truth (omnid sim-calibrate, config/sim/paper_plant_calibration/).

The profile's robots have proximal encoders mounted off by up to 0.2 deg (``encoder_zero``) and
springs whose k and zero differ from the rating (``torque_gain_error``, ``torque_bias``); the
firmware reports raw counts, and the host converts them with the robot's calibration file, as the
Delta node does with ``calibration:=FILE``.
"""
import dataclasses
import math
import os

import pytest

from omnid.config import default_config_dir, load_payload, load_robot_config
from omnid.sim import plant_errors
from omnid.sim.batch import build_team

CFG = load_robot_config()
PVC = load_payload(os.path.join(default_config_dir(), "payloads", "pvc_pipes.yaml"))
PROFILE = os.path.join(default_config_dir(), "sim", "paper_plant.yaml")
PAPER = plant_errors.load(PROFILE)


def _angle_errors(errors):
    """Per robot, the largest |host's proximal angle - the plant's| (rad) after a few ticks."""
    sim = build_team(CFG, PVC, errors)
    sim.run(0.1)
    out = []
    for link, r in zip(sim.links, sim.physics.robots):
        theta = link.last_state.proximal_angles
        out.append(max(abs(a - b) for a, b in zip(theta, r.theta)))
    return out


def test_every_robot_of_the_profile_has_its_fitted_calibration_file():
    for i, r in enumerate(PAPER.robots):
        path = plant_errors.calibration_path(PROFILE, i)
        assert os.path.exists(path), path
        cal = PAPER.calibration(i)
        assert cal["robot"] == "omnid%d" % (i + 1)
        # the fitted k within 1 % of the spring's true k (the rating / (1 + gain error))
        for k, g in zip(cal["stiffness"], r.torque_gain_error):
            true_k = CFG.sea.stiffness / (1.0 + g)
            assert k == pytest.approx(true_k, rel=0.01)


def test_the_hosts_read_the_true_angles_through_their_calibration():
    errs = _angle_errors(PAPER)
    assert max(errs) < math.radians(0.01), [math.degrees(e) for e in errs]


def test_without_it_the_encoders_mount_offsets_show():
    # the same robots on the nominal constants: each host off by its encoders' mount offsets
    errs = _angle_errors(dataclasses.replace(PAPER, calibrations=()))
    for e, r in zip(errs, PAPER.robots):
        assert e == pytest.approx(max(abs(z) for z in r.encoder_zero), abs=2e-5)


def test_the_files_are_what_the_routine_fits_today():
    # omnid sim-calibrate --check: robot 1's routine re-run and re-fitted gives its file's numbers
    from omnid.tools.sim_calibration import check
    assert check("sim/paper_plant.yaml", 0) == []
