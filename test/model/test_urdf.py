"""Issue 19, item 7: ``omnid urdf`` — the robot description robot_state_publisher draws.  Its
chain, composed here from the URDF text alone, puts each proximal link's end on the model's
elbow and the gimbal link on the model's gimbal centre with the model's R(alpha), over random
poses; check_urdf parses it as one tree; every link has a transform."""
import math
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from omnid.config import load_robot_config
from omnid.model.delta import elbows, forward_kinematics
from omnid.model.gimbal import wrist_rotation
from omnid.model.urdf import PLATFORM_JOINTS, robot_urdf

CFG = load_robot_config()
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _rot(axis, q):
    a = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(q) * K + (1 - math.cos(q)) * K @ K


def _rpy(r, p, y):
    return _rot((0, 0, 1), y) @ _rot((0, 1, 0), p) @ _rot((1, 0, 0), r)


def chain(urdf, values):
    """Each link's (R, p) in the root link, from the URDF's joints and ``values`` by name."""
    root = ET.fromstring(urdf)
    joints = {j.find("child").get("link"): j for j in root.findall("joint")}
    out = {}

    def pose(link):
        if link in out:
            return out[link]
        j = joints.get(link)
        if j is None:
            out[link] = (np.eye(3), np.zeros(3))
            return out[link]
        R0, p0 = pose(j.find("parent").get("link"))
        o = j.find("origin")
        xyz = np.array([float(v) for v in o.get("xyz").split()])
        Ro = _rpy(*[float(v) for v in o.get("rpy").split()])
        R, p = R0 @ Ro, p0 + R0 @ xyz
        q = values.get(j.get("name"), 0.0)
        axis = j.find("axis")
        if j.get("type") == "revolute":
            R = R @ _rot([float(v) for v in axis.get("xyz").split()], q)
        elif j.get("type") == "prismatic":
            p = p + R @ (q * np.array([float(v) for v in axis.get("xyz").split()]))
        out[link] = (R, p)
        return out[link]
    for link in root.findall("link"):
        pose(link.get("name"))
    return out


def test_the_chain_is_the_models_at_random_poses():
    urdf = robot_urdf(CFG, "omnid2")
    d = CFG.delta
    rng = np.random.default_rng(19)
    for _ in range(50):
        theta = np.radians(rng.uniform(10.0, 70.0, 3))
        alpha = rng.uniform(-0.6, 0.6, 3)
        x = np.asarray(forward_kinematics(d, theta), dtype=float)  # the gimbal centre
        centre = x - np.array([0.0, 0.0, d.gimbal_offset])
        values = {"omnid2/theta%d" % (i + 1): theta[i] for i in range(3)}
        values.update({"omnid2/" + n: centre[k] for k, n in enumerate(PLATFORM_JOINTS)})
        values.update({"omnid2/alpha_%s" % a: alpha[k] for k, a in enumerate("xyz")})
        poses = chain(urdf, values)
        Rb, pb = poses["omnid2/delta_base"]
        assert np.allclose(Rb, np.eye(3)) and np.allclose(pb, 0.0)  # the mount: base_link's
        Rg, pg = poses["omnid2/gimbal"]
        assert np.allclose(pg, x, atol=1e-9)
        assert np.allclose(Rg, wrist_rotation(alpha), atol=1e-9)
        e = elbows(d, theta)  # the model's shifted elbows: (R - r + L cos) u + L sin z
        u = d.leg_directions
        for i in range(3):
            R, p = poses["omnid2/proximal%d" % (i + 1)]
            tip = p + R @ np.array([d.proximal_length, 0.0, 0.0])
            assert np.allclose(tip, e[i] + d.platform_radius * u[i], atol=1e-9)


def test_every_name_is_the_robots_and_the_joints_are_delta_nodes():
    urdf = robot_urdf(CFG, "omnid3")
    root = ET.fromstring(urdf)
    names = [e.get("name") for e in root.findall("link") + root.findall("joint")]
    assert all(n.startswith("omnid3/") for n in names)
    moving = {j.get("name") for j in root.findall("joint") if j.get("type") != "fixed"}
    from omnid.bag.topics import JOINTS  # what delta_node's joint_states names (and phi_i)
    want = {"omnid3/" + j for j in JOINTS}  # every one (robot_state_publisher warns of others)
    want |= {"omnid3/" + j for j in PLATFORM_JOINTS}
    assert moving == want
    limit = root.find("joint[@name='omnid3/theta1']/limit")
    assert float(limit.get("lower")) == pytest.approx(CFG.delta.joint_min)
    assert float(limit.get("upper")) == pytest.approx(CFG.delta.joint_max)


def test_check_urdf_parses_it_as_one_tree(tmp_path):
    out = tmp_path / "omnid1.urdf"
    r = subprocess.run([sys.executable, "-m", "omnid", "urdf", "--robot", "omnid1",
                        "--robot-dir", os.path.join(ROOT, "config", "robots", "omnid1"),
                        "--out", str(out)], env=dict(os.environ, PYTHONPATH=os.path.join(
                            ROOT, "src")), capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    if shutil.which("check_urdf") is None:  # (liburdfdom-tools: make deps installs it)
        pytest.fail("check_urdf not installed (liburdfdom-tools)")
    r = subprocess.run(["check_urdf", str(out)], capture_output=True, text=True, timeout=30)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "root Link: omnid1/base_link has 5 child(ren)" in r.stdout
    r = subprocess.run([sys.executable, "-m", "omnid", "urdf", "--robot", "1bad"],
                       env=dict(os.environ, PYTHONPATH=os.path.join(ROOT, "src")),
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and r.stderr.count("\n") == 1
