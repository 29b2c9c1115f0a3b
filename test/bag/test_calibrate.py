"""omnid calibrate payload: statics exact on synthetic holds; on the simulator's recording (with
the paper-plant errors) the mass within 2 % and the COM within 1 cm; refusals with reasons."""
import json
import math
import re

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
    assert abs(r["mass_kg"] - true_mass) < 0.01 * true_mass  # measured: 15.871 kg, 0.8 %
    # (15.887 kg before the speed limit's damping slowed the people's 14 deg tilt, where the
    # grasps 0.75 m out move at up to 0.17 m/s: the holds are at slightly different poses)
    assert abs(r["mass_kg"] - true_mass) < 0.35 * abs(file_mass - true_mass)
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
    assert "segment 2" in err and "hold the payload still" in err
    moved = float(re.search(r"wrist moved ([0-9.]+) mm", err).group(1))
    assert 2.0 < moved < 3.5, err  # 2.5-2.6 mm measured
    # and with a looser motion bound, the forces it changed give it away
    with pytest.raises(CalibrationError, match="segment 2 .* force changed by .* nobody may"):
        calibrate_payload(bag, PVC, max_motion=0.01)
    assert main(["calibrate", "payload", bag, "--payload", PVC + ".missing"]) == 2
    assert "--payload" in capsys.readouterr().err


def _as_the_nodes_record_it(batch_bag, out):
    """The batch recording as `rosbag record` of the nodes would hold it: each robot its own tick
    count (offset by 1000 x its number) and link clock, its records arriving a few ms apart from
    the others', its configuration on its own delta_node/config (no session spec)."""
    import yaml
    from rosbags.rosbag1 import Reader, Writer

    from omnid.bag.record import make_typestore
    store = make_typestore()
    tree, cals = None, {}
    with Reader(batch_bag) as reader, Writer(out) as writer:
        conns = {}
        for c in reader.connections:
            if c.topic == "/omnid/config":
                session = yaml.safe_load(store.deserialize_ros1(
                    next(reader.messages(connections=[c]))[2], c.msgtype).data)
                tree, cals = session["robot"], session.get("calibrations") or {}
        for i, name in enumerate(("omnid1", "omnid2", "omnid3")):
            topic = "/%s/delta_node/config" % name
            conns[topic] = writer.add_connection(topic, "std_msgs/msg/String", typestore=store)
            # its parameters: the robot file and, under calibration, its calibration file
            mine = dict(tree, calibration=cals[name]) if name in cals else tree
            text = yaml.safe_dump({"config": mine, "payload": "payloads/pvc_pipes.yaml",
                                   "grasp": i, "rate": 100})
            writer.write(conns[topic], 1, store.serialize_ros1(
                store.types["std_msgs/msg/String"](data=text), "std_msgs/msg/String"))
        keep = [c for c in reader.connections
                if c.topic.split("/")[-2:] in (["delta", "raw"], ["delta", "command"],
                                               ["delta", "link"])]
        for c in keep:
            conns[c.topic] = writer.add_connection(c.topic, c.msgtype, typestore=store)
        for c, ns, raw in reader.messages(connections=keep):
            i = int(c.topic.split("/")[1][len("omnid"):]) - 1
            m = store.deserialize_ros1(raw, c.msgtype)
            m.tick += 1000 * (i + 1)
            if hasattr(m, "tick_time"):
                m.tick_time += 37.0 * (i + 1)
            writer.write(conns[c.topic], ns + 1000000 * (3, 6, 1)[i],
                         store.serialize_ros1(m, c.msgtype))


def test_a_recording_of_the_nodes_matches_the_robots_holds_in_time(recording, tmp_path):
    bag, _ = recording
    nodes = str(tmp_path / "nodes.bag")
    _as_the_nodes_record_it(bag, nodes)
    batch = calibrate_payload(bag, PVC)
    r = calibrate_payload(nodes, PVC)
    assert r["segments"] == batch["segments"] == 4
    # the same holds found on the bag's clock: the same estimate, within what a tick or two of
    # a 100-tick window changes
    assert r["mass_kg"] == pytest.approx(batch["mass_kg"], abs=0.005)
    np.testing.assert_allclose(r["com_m"], batch["com_m"], atol=5e-4)
    assert [t for t, _ in r["segment_ticks"]][0] > 1000  # robot 1's own numbering


def test_a_recording_of_the_nodes_without_holds_is_refused_with_the_reason(capsys):
    import os
    node_bag = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data",
                            "float.bag")
    assert main(["calibrate", "payload", node_bag, "--payload", PVC]) == 2
    assert "0 segment(s) held still in hold" in capsys.readouterr().err
