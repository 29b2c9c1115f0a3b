"""The arm's own inertia in the team physics (TeamPhysics.arm_inertia): the proximal links turn
with the payload, so a push accelerates the payload, the platform and the links together.

Checked three ways, none of them by the physics' own formula: against the model's task-space
inertia (omnid.model.dynamics.task_space_inertia, J^-T M J^-1) on the nominal geometry; against
finite differences of the chain's joint angles on an arm with manufacturing errors; and by
energy, which stays put only when the configuration-dependent inertia's velocity terms are
right."""
import math

import numpy as np
import pytest

from omnid.config import load_robot_config
from omnid.model import delta, dynamics
from omnid.sim.delta_chain import DeltaChain
from omnid.sim.physics import DT, RobotState, TeamPhysics
from omnid.sim.rigid import combined_body

CFG = load_robot_config()
GEO = CFG.delta
HOME = [float(v) for v in GEO.home_position]
PAYLOAD = 2.0  # kg, a light payload: the arm's share of the inertia is a large part of it
OFF_HOME = [HOME[0] + 0.05, HOME[1] - 0.04, HOME[2] + 0.05]


def _one_arm(x, chain=None, arm_inertia=True):
    """A point payload held at its COM by one robot at the origin, its wrist at x (delta_base),
    gravity off, the springs slack: only the arm's inertia resists a push."""
    m = CFG.masses
    body = combined_body(PAYLOAD, (0.0, 0.0, 0.0), (0.0,) * 9, [(m.moving_mass, (0.0, 0.0, 0.0))])
    body.p = list(x)
    r = RobotState(grasp=(0.0, 0.0, 0.0), masses=m, chain=chain)
    ph = TeamPhysics(body, PAYLOAD, (0.0, 0.0, 0.0), GEO, [r], gravity=False,
                     arm_inertia=arm_inertia)
    return ph, body, r


def _accel(ph, body, force):
    ph.humans = [lambda t, b: (list(force), (0.0, 0.0, 0.0))]
    v0 = list(body.v)
    ph.step(DT)
    return np.array([(body.v[k] - v0[k]) / DT for k in range(3)])


def _joint_inertia(L):
    m = CFG.masses
    return m.proximal_inertia + m.proximal_mass * (m.proximal_com_fraction * L) ** 2 \
        + 0.5 * m.distal_mass * L * L


@pytest.mark.parametrize("x", [HOME, OFF_HOME])
@pytest.mark.parametrize("force", [(6.0, 0.0, 0.0), (0.0, 0.0, 6.0), (2.0, -3.0, 4.0)])
def test_a_push_accelerates_the_payload_with_the_models_task_space_inertia(x, force):
    ph, body, _ = _one_arm(x)
    got = _accel(ph, body, force)
    theta = delta.inverse_kinematics(GEO, np.array(x))
    lam = dynamics.task_space_inertia(GEO, CFG.masses, theta)  # platform, gimbal, links
    want = np.linalg.solve(PAYLOAD * np.eye(3) + lam, np.array(force))
    np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-9)
    # and it is the arm that slows it: the lumped masses alone would give F / (m + m_moving)
    bare = np.array(force) / (PAYLOAD + CFG.masses.moving_mass)
    assert np.linalg.norm(got) < 0.97 * np.linalg.norm(bare)


def test_off_home_the_arms_inertia_is_a_full_matrix():
    """Off the home pose the links' inertia differs by direction (heavier to lift than to slide
    here) and couples them: a sideways push also lifts the payload a little.  Without the arm's
    inertia a push is F / (m + m_moving), along the push."""
    ph, body, _ = _one_arm(OFF_HOME)
    ax = _accel(ph, body, (6.0, 0.0, 0.0))
    ph, body, _ = _one_arm(OFF_HOME)
    az = _accel(ph, body, (0.0, 0.0, 6.0))
    assert 6.0 / az[2] > 1.03 * 6.0 / ax[0]  # kg: the effective mass upward is larger
    assert abs(ax[2]) > 0.005 * abs(ax[0])
    ph, body, _ = _one_arm(OFF_HOME, arm_inertia=False)
    a = _accel(ph, body, (6.0, 0.0, 0.0))
    assert a == pytest.approx([6.0 / (PAYLOAD + CFG.masses.moving_mass), 0.0, 0.0], abs=1e-9)


def test_an_arm_as_built_has_the_inertia_of_its_own_legs():
    """With the profile's size of manufacturing errors, the inertia is the chain's own: checked
    against central differences of the chain's solved joint angles, d theta_j / dx."""
    errors = [0.0005, -0.0004, 0.0003, 0.0005, -0.0005, 0.0002, -0.0003, 0.0004,
              0.0004, 0.0005, -0.0005, -0.0002, 0.0008]
    chain = DeltaChain.build(GEO, errors)
    x = OFF_HOME
    theta = chain.solve(x, [GEO.home_theta] * 3)
    h = 1e-6
    grads = np.zeros((3, 3))  # row j: d theta_j / dx
    for k in range(3):
        xp, xm = list(x), list(x)
        xp[k] += h
        xm[k] -= h
        grads[:, k] = (np.array(chain.solve(xp, theta))
                       - np.array(chain.solve(xm, theta))) / (2 * h)
    lam = sum(_joint_inertia(leg.proximal) * np.outer(grads[j], grads[j])
              for j, leg in enumerate(chain.legs))
    force = np.array([3.0, 4.0, -5.0])
    want = np.linalg.solve((PAYLOAD + CFG.masses.moving_mass) * np.eye(3) + lam, force)
    ph, body, _ = _one_arm(x, chain=chain)
    np.testing.assert_allclose(_accel(ph, body, force), want, rtol=1e-5)


def _kinetic(ph):
    """The payload's and the links' kinetic energy (J): 1/2 m v^2 + 1/2 w.L + sum 1/2 I theta'^2,
    the joint rates from the chain's solved angles a step apart (not from the physics' rates)."""
    body = ph.body
    e = body.kinetic_energy()
    for r in ph.robots:
        e += 0.5 * sum(_joint_inertia(leg.proximal) * w * w
                       for leg, w in zip(r.chain.legs, r.joint_rate))
    return e


def _track_joint_rates(ph):
    before = [list(r.theta) for r in ph.robots]
    ph.step(DT)
    for r, t0 in zip(ph.robots, before):
        r.joint_rate = [(a - b) / DT for a, b in zip(r.theta, t0)]


def test_a_coasting_payload_keeps_its_energy_while_the_links_inertia_changes():
    """A payload coasting across the workspace, and spinning, under three grasps: the links'
    inertia changes with the pose (by tens of per cent here), the energy of payload and links
    together stays (the velocity terms of a configuration-dependent inertia do that)."""
    m = CFG.masses
    radius = 0.45
    grasps = [(radius * math.cos(a), radius * math.sin(a), 0.0)
              for a in (0.0, 2 * math.pi / 3, 4 * math.pi / 3)]
    body = combined_body(PAYLOAD, (0.0, 0.0, 0.0), (0.05, 0, 0, 0, 0.05, 0, 0, 0, 0.1),
                         [(m.moving_mass, g) for g in grasps])
    body.p = [0.0, 0.0, HOME[2] - 0.04]
    robots = [RobotState(grasp=g, x=g[0] - HOME[0], y=g[1] - HOME[1], masses=m,
                         chain=DeltaChain.build(GEO)) for g in grasps]
    ph = TeamPhysics(body, PAYLOAD, (0.0, 0.0, 0.0), GEO, robots, gravity=False)
    body.v = [0.12, 0.05, 0.15]
    body.set_omega([0.0, 0.0, 0.25])
    _track_joint_rates(ph)
    e0 = _kinetic(ph)
    lam0 = [list(r.rates) for r in robots]
    for _ in range(int(0.5 / DT)):
        _track_joint_rates(ph)
        assert not any(r.in_contact for r in robots)
    e1 = _kinetic(ph)
    links0 = sum(0.5 * _joint_inertia(GEO.proximal_length) * np.dot(g, g) for r in lam0 for g in r)
    links1 = sum(0.5 * _joint_inertia(GEO.proximal_length) * np.dot(g, g)
                 for r in robots for g in r.rates)
    assert abs(links1 - links0) > 0.1 * links0  # the inertia did change along the way
    assert e1 == pytest.approx(e0, rel=1e-3)  # 3e-4 here; 9e-3 without the velocity terms
