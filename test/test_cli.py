"""python3 -m omnid: params, manipulability, shares, and one-line errors with exit status 2."""
import json
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PAYLOADS = os.path.join(ROOT, "config", "payloads")


def omnid(*args, timeout=60):
    env = dict(os.environ, PYTHONPATH=os.path.join(ROOT, "src"))
    return subprocess.run([sys.executable, "-m", "omnid"] + list(args), cwd=ROOT, env=env,
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                          universal_newlines=True, timeout=timeout)


def ok_json(*args):
    r = omnid(*(args + ("--json",)))
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def test_params_json_matches_table_one():
    d = ok_json("params")
    assert d["home_theta_deg"] == pytest.approx([36.6] * 3)
    assert d["home_position_m"] == pytest.approx([0, 0, 0.42], abs=1e-9)
    kxx, kyy, kzz = d["stiffness_home_N_per_m"]
    assert kxx == pytest.approx(1396, rel=0.04) and kzz == pytest.approx(1985, rel=0.04)
    assert d["max_force_z_N"] == pytest.approx(90, rel=0.05)
    assert d["position_resolution_um"] == pytest.approx(0.3, rel=0.15)
    assert d["force_resolution_uN"] == pytest.approx(500, rel=0.15)
    assert d["torque_resolution_uNm"] == pytest.approx(45.0, rel=0.01)
    assert d["workspace_sphere_reachable_fraction"] >= 0.999


def test_params_text_names_table_one():
    r = omnid("params")
    assert r.returncode == 0
    assert "Table I: 1396, 1396, 1985" in r.stdout


@pytest.mark.parametrize("grasps, rank", [
    (["0,0,0"], 3),
    (["0.5,0,0", "-0.5,0,0"], 5),
    (["0.9,0,0", "-0.45,0.75,0", "-0.45,-0.75,0"], 6),
    (["0.5,0,0", "0,0,0", "-0.5,0,0"], 5),
])
def test_manipulability_table_two(grasps, rank):
    args = ["manipulability"]
    for g in grasps:
        args += ["--grasp", g]
    d = ok_json(*args)
    assert d == {"rank": rank, "n_p": 6}


def test_manipulability_hinged():
    base = ["manipulability", "--hinge", "0,0,0,0,0,1", "--body-of-grasp", "0,0,1"]
    d = ok_json(*(base + ["--grasp", "0.5,0.3,0", "--grasp", "0.5,-0.3,0", "--grasp", "-0.5,0.1,0"]))
    assert d == {"rank": 7, "n_p": 7}
    d = ok_json(*(base + ["--grasp", "0.5,0,0", "--grasp", "0.2,0,0", "--grasp", "-0.5,0,0"]))
    assert d == {"rank": 6, "n_p": 7}


def test_shares_pvc_payload_carries_its_weight():
    d = ok_json("shares", "--payload", os.path.join(PAYLOADS, "pvc_pipes.yaml"), "--rpy", "0.1,-0.05,0.3")
    assert d["weight_N"] == pytest.approx(15.6 * 9.81)
    assert sum(f[2] for f in d["forces_N"]) == pytest.approx(15.6 * 9.81)
    assert len(d["forces_N"]) == 3


def test_shares_single_robot_takes_it_all():
    d = ok_json("shares", "--payload", os.path.join(PAYLOADS, "single_5kg.yaml"))
    assert d["forces_N"] == [pytest.approx([0.0, 0.0, 5.0 * 9.81])]


def test_shares_refuses_a_singular_layout(tmp_path):
    p = tmp_path / "line.yaml"
    p.write_text("mass: 3.0\ncom: [0, 0, 0]\ngrasps:\n  - {position: [0.5, 0, 0]}\n"
                 "  - {position: [0, 0, 0]}\n  - {position: [-0.5, 0, 0]}\n")
    r = omnid("shares", "--payload", str(p))
    assert r.returncode == 2
    assert "singular grasp layout" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("args, message", [
    (["manipulability", "--grasp", "1,2"], "--grasp: expected 3 comma-separated"),
    (["manipulability"], "--grasp: expected at least one"),
    (["manipulability", "--grasp", "0,0,0", "--hinge", "0,0,0,0,0,1"], "--body-of-grasp: expected"),
    (["manipulability", "--grasp", "0,0,0", "--grasp", "1,0,0", "--hinge", "0,0,0,0,0,0",
      "--body-of-grasp", "0,1"], "--hinge: expected axis a nonzero vector"),
    (["sim", "--scenario", "nope"], "--scenario: unknown scenario 'nope'; known: articulated"),
    (["sim", "--scenario", "pvc_float", "--robots", "2"],
     "payload pvc_pipes on 2 robots: expected the COM over the line between the two grasps"),
    (["shares", "--payload", "/nonexistent.yaml"], "cannot read"),
    (["shares", "--payload", os.path.join(PAYLOADS, "pvc_pipes.yaml"), "--rpy", "a,b,c"], "--rpy: expected 3"),
    (["params", "--config", "/nonexistent.yaml"], "cannot read"),
    (["fly"], "invalid choice"),
    ([], "usage"),
])
def test_bad_arguments_are_one_line_and_exit_2(args, message):
    r = omnid(*args)
    assert r.returncode == 2, r.stdout
    assert message in r.stderr
    assert "Traceback" not in r.stderr
    if args:
        assert len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_bad_config_value_names_key(tmp_path):
    src = open(os.path.join(ROOT, "config", "omnid.yaml")).read()
    p = tmp_path / "bad.yaml"
    p.write_text(src.replace("stiffness: 60.1", "stiffness: -60.1"))
    r = omnid("params", "--config", str(p))
    assert r.returncode == 2
    assert "sea.stiffness: expected a positive number, got -60.1" in r.stderr


def test_emulate_serves_both_controllers_until_terminated(tmp_path):
    import signal
    import time

    from omnid.link.messages import DeviceKind
    from omnid.link.serial_link import LinkConfig, SerialLink

    env = dict(os.environ, PYTHONPATH=os.path.join(ROOT, "src"))
    proc = subprocess.Popen([sys.executable, "-m", "omnid", "emulate", "--dir", str(tmp_path),
                             "--robot", "omnid2"], cwd=ROOT, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, universal_newlines=True)
    try:
        paths = {k: str(tmp_path / "omnid2" / k) for k in ("delta", "base")}
        deadline = time.monotonic() + 20.0
        while not all(os.path.exists(p) for p in paths.values()):
            assert proc.poll() is None, proc.stderr.read()
            assert time.monotonic() < deadline, "the emulator links never appeared"
            time.sleep(0.02)  # polling for the links, bounded by the deadline
        for kind, address, name in ((DeviceKind.DELTA, 0x10, "delta"), (DeviceKind.BASE, 0x20, "base")):
            link = SerialLink(LinkConfig(port=paths[name], address=address, kind=kind))
            link.open()
            assert link.handshake().device_kind == kind
            link.close()
    finally:
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=20)
    assert proc.returncode == 0, err
    assert "delta emulator: %s" % paths["delta"] in out
    assert not os.path.exists(paths["delta"])  # links removed on the way out


def test_sim_sea_step_json():
    d = ok_json("sim", "--scenario", "sea_step")
    assert d["settling_time_s"] < 0.1


@pytest.mark.parametrize("args, names", [
    (("--scenario", "pvc_float", "--robots", "9"), "--robots: pvc_float's payload pvc_pipes has 3"),
    (("--scenario", "pvc_float", "--robots", "0"), "--robots: expected a whole number"),
    (("--scenario", "deadband", "--robots", "2"), "has 1 grasps"),
    (("--scenario", "walk_the_dog", "--payload", "config/payloads/pvc_pipes.yaml"),
     "--payload: walk_the_dog runs one Omnid"),
    (("--scenario", "walk_the_dog", "--robots", "3"), "--robots: walk_the_dog runs one Omnid"),
    (("--scenario", "robot_calibration", "--duration", "5"), "--duration: robot_calibration"),
    (("--scenario", "pvc_float", "--duration", "-1"), "--duration: expected seconds within (0, 3600]"),
    (("--scenario", "pvc_float", "--duration", "nan"), "--duration: expected seconds within (0, 3600]"),
    (("--scenario", "pvc_float", "--payload", "no/such.yaml"), "no/such.yaml"),
    (("--scenario", "sea_step", "--robots", "3"), "--robots: the SEA scenarios"),
    (("--scenario", "sea_freq", "--payload", "config/payloads/pvc_pipes.yaml"),
     "--payload: the SEA scenarios"),
    (("--scenario", "no_such_scenario"), "unknown scenario"),
    (("--scenario", "pvc_float", "--seed", "3"), "--seed: only random_payload"),
    (("--scenario", "sea_step", "--seed", "3"), "--seed: the SEA scenarios"),
    (("--scenario", "random_payload", "--robots", "3"), "--robots: random_payload draws"),
    (("--scenario", "random_payload", "--payload", "config/payloads/pvc_pipes.yaml"),
     "--payload: random_payload draws"),
    (("--scenario", "random_payload", "--seed", "-1"), "--seed: expected a whole number"),
    (("--scenario", "random_payload", "--duration", "2"), "--duration: random_payload"),
    (("--scenario", "release_each", "--duration", "3"), "--duration: release_each"),
    (("--scenario", "table_float", "--duration", "3"), "--duration: table_float"),
])
def test_every_sim_argument_that_cannot_run_is_one_line_and_exit_2(args, names):
    r = omnid("sim", *args)
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    assert names in lines[0], lines[0]


def test_sim_runs_any_random_payload_seed_and_reports_the_verdicts():
    # seed 4: five robots under 26.4 kg, the model refuses it (robot 1's 112.5 N beyond its
    # 73.2 N) and the team does: a second's run
    d = ok_json("sim", "--scenario", "random_payload", "--seed", "4")
    assert d["seed"] == 4 and d["robots"] == 5 and d["refused"]
    assert d["predicted"].startswith("refused: robot 1: share 112.5 N beyond its capacity")
    assert "omnid2 (grasp 2)" in d["reason"] and d["claims"]["verdict_as_predicted"]


def test_shares_reports_each_robot_against_its_capacity_and_exits_1_over_it(tmp_path):
    import yaml
    with open(os.path.join(ROOT, "config", "payloads", "pvc_pipes.yaml")) as f:
        heavy = yaml.safe_load(f)
    heavy["mass"] = 30.0  # 109 N on robot 0, 93 N on the others: each arm lifts 74.4 N at home
    path = tmp_path / "heavy.yaml"
    path.write_text(yaml.safe_dump(heavy))
    r = omnid("shares", "--payload", str(path), "--json")
    assert r.returncode == 1, r.stderr
    d = json.loads(r.stdout)
    assert d["capacity_N"] == pytest.approx(74.4, abs=0.1)
    assert d["over_capacity"] == [True, True, True]
    assert all(max(abs(t) for t in tq) > 9.0 for tq in d["joint_torques_Nm"])
    assert "robot 0's share 109.0 N is beyond its capacity of 74.4 N" in r.stderr
    ok = omnid("shares", "--payload", os.path.join(ROOT, "config", "payloads", "pvc_pipes.yaml"))
    assert ok.returncode == 0 and "76.2 % of its capacity" in ok.stdout, ok.stdout


@pytest.mark.parametrize("args, message", [
    # issue 17's tracebacks
    (["sim", "--scenario", "pvc_float", "--duration", "1", "--bag", "/nonexistent/dir/x.bag"],
     "--bag: the folder /nonexistent/dir does not exist"),
    (["emulate", "--watchdog", "nan"], "--watchdog: expected seconds within"),
    (["emulate", "--watchdog", "-1"], "--watchdog: expected seconds within"),
    (["manipulability", "--grasp", "1e308,0,0", "--grasp", "-1e308,0,0"],
     "--grasp: expected coordinates within +-100 m"),
])
def test_arguments_that_cannot_run_are_one_line_and_exit_2(args, message):
    r = omnid(*args, timeout=60)
    assert r.returncode == 2, (r.returncode, r.stderr[-300:])
    assert message in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_a_python_without_rosbags_is_told_so_not_a_traceback_nor_exit_1(monkeypatch, capsys):
    """Issue 19: /usr/bin/python3 -m omnid replay (no rosbags there) ended in a traceback and
    exit 1, which is replay's "the commands differ".  Now exit 2, naming the module and the
    remedy."""
    for name in [m for m in sys.modules if m == "rosbags" or m.startswith("rosbags.")] + [
            "rosbags", "rosbags.rosbag1", "rosbags.typesys"]:
        monkeypatch.setitem(sys.modules, name, None)  # (importing it now fails)
    from omnid.cli import main
    bag = os.path.join(os.path.dirname(__file__), "data", "float.bag")
    assert main(["replay", bag]) == 2
    err = capsys.readouterr().err
    assert err.startswith("omnid replay: needs the Python module rosbags, which ")
    assert "pip install 'rosbags>=0.9.23,<0.12'" in err
