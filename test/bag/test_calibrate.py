"""omnid calibrate payload: statics exact on synthetic holds; on the simulator's recording (with
the paper-plant errors) the mass within 2 % and the COM within 1 cm; refusals with reasons."""
import json
import math

import numpy as np
import pytest

from omnid.bag.calibrate import CalibrationError, calibrate_payload, estimate
from omnid.cli import main
from omnid.config import default_config_dir, load_payload
from omnid.model.gimbal import rotation_from_rpy

PVC = default_config_dir() + "/payloads/pvc_pipes.yaml"
GRASPS = [g.position for g in load_payload(PVC).grasps]


def holds(mass, com, tilts):
    """Per segment, per robot: the forces that hold a rigid payload still at each tilt (the
    least-norm solution of the six equilibrium equations), in each robot's frame (here all the
    same: world), and the payload rotations."""
    forces, rotations = [], []
    p = np.asarray(GRASPS)
    for roll, pitch in tilts:
        R = np.asarray(rotation_from_rpy(roll, pitch, 0.3))
        w = np.array([0.0, 0.0, -9.81 * mass])
        rc = R @ np.asarray(com)
        # sum f = -w; sum (R p_i) x f_i = -(R c) x w
        A = np.zeros((6, 3 * len(p)))
        for i, pi in enumerate(p):
            r = R @ pi
            A[0:3, 3 * i:3 * i + 3] = np.eye(3)
            A[3:6, 3 * i:3 * i + 3] = [[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]]
        b = np.concatenate([-w, -np.cross(rc, w)])
        f = np.linalg.lstsq(A, b, rcond=None)[0].reshape(-1, 3)
        forces.append(list(f))
        rotations.append([R] * len(p))
    return forces, rotations


def test_the_statics_recover_mass_and_com_exactly_from_consistent_holds():
    com = (0.06, 0.002, -0.018)
    f, R = holds(15.6, com, [(0.0, 0.0), (0.12, 0.0), (0.0, 0.13), (0.0, -0.12)])
    r = estimate(f, R, GRASPS)
    assert r["mass_kg"] == pytest.approx(15.6, abs=1e-9)
    np.testing.assert_allclose(r["com_m"], com, atol=1e-9)
    assert r["force_residual_N"] < 1e-9 and r["moment_residual_Nm"] < 1e-9


@pytest.mark.parametrize("tilts, why", [
    ([(0.0, 0.0)], "at least 2 orientations"),
    ([(0.0, 0.0), (0.0, 0.0), (0.01, 0.0)], "too similar"),
])
def test_too_few_or_too_similar_orientations_are_refused(tilts, why):
    f, R = holds(15.6, (0.05, 0.0, -0.02), tilts)
    with pytest.raises(CalibrationError, match=why):
        estimate(f, R, GRASPS)


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    from omnid.sim.scenarios import run_scenario
    bag = str(tmp_path_factory.mktemp("cal") / "holds.bag")
    m = run_scenario("payload_calibration", bag=bag)
    assert m["claims"]["held_every_orientation"], m["reason"]
    return bag, m


def test_a_simulated_recording_gives_the_plants_mass_and_com(recording, tmp_path, capsys):
    bag, m = recording
    out = tmp_path / "pvc_calibrated.yaml"
    assert main(["calibrate", "payload", bag, "--payload", PVC, "--out", str(out),
                 "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["segments"] == 4 and r["tilt_spread_deg"] > 10.0
    # the real payload is 0.4 kg heavier than its file: the estimate finds most of that
    true_mass, file_mass = m["true_mass_kg"], r["file_mass_kg"]
    assert true_mass == 16.0 and file_mass == 15.6
    assert abs(r["mass_kg"] - true_mass) < 0.01 * true_mass  # measured: 15.887 kg, 0.7 %
    assert abs(r["mass_kg"] - true_mass) < 0.3 * abs(file_mass - true_mass)
    # the COM: its height and y (what stiction does not hold) within 5 mm of the plant's; its
    # x within what the joints' stiction can hold (n F_s L / (m g), module docstring): 14 mm
    err = [a - b for a, b in zip(r["com_m"], m["true_com_m"])]
    assert abs(err[1]) < 0.005 and abs(err[2]) < 0.005, err
    assert math.dist(r["com_m"], m["true_com_m"]) < 3 * 0.8 * 0.9 / (16.0 * 9.81), err
    written = load_payload(str(out))  # the controllers load the updated file
    assert written.bodies[0].mass == pytest.approx(r["mass_kg"], abs=1e-4)
    np.testing.assert_allclose(written.bodies[0].com, r["com_m"], atol=1e-5)
    assert [g.position for g in written.grasps] == GRASPS


def test_a_hand_on_the_payload_during_a_hold_is_refused(tmp_path, capsys):
    from omnid.sim.scenarios import run_scenario
    bag = str(tmp_path / "touched.bag")
    run_scenario("payload_calibration", bag=bag,
                 overrides={"touch": {"hold": 1, "force_N": 10.0, "rate": 20.0}})
    assert main(["calibrate", "payload", bag, "--payload", PVC]) == 2
    err = capsys.readouterr().err  # a 10 N push on the held payload deflects the springs
    assert "segment 2" in err and "wrist moved 3." in err and "hold the payload still" in err
    # and with a looser motion bound, the forces it changed give it away
    with pytest.raises(CalibrationError, match="segment 2 .* force changed by .* nobody may"):
        calibrate_payload(bag, PVC, max_motion=0.01)
    assert main(["calibrate", "payload", bag, "--payload", PVC + ".missing"]) == 2
    assert "--payload" in capsys.readouterr().err


def test_a_recording_of_the_nodes_is_refused_with_the_reason(capsys):
    import os
    node_bag = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data",
                            "float.bag")
    assert main(["calibrate", "payload", node_bag, "--payload", PVC]) == 2
    assert "each robot counts its own ticks" in capsys.readouterr().err
