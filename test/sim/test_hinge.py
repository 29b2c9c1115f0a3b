"""The articulated payload's hinge in the team physics: free about its axis, rigid otherwise,
and the integrator's conservation laws with nothing but the hinge acting."""
import math

import numpy as np
import pytest

from omnid.config import load_robot_config
from omnid.sim.physics import DT, HingeJoint, TeamPhysics
from omnid.sim.rigid import RigidBody, cross

CFG = load_robot_config()


def panel(mass, x0):
    """A 1.0 x 0.4 x 0.02 m panel of ``mass`` kg centred at (x0, 0, 0) (payload frame)."""
    a, b, c = 1.0, 0.4, 0.02
    inertia = np.diag([mass * (b * b + c * c) / 12, mass * (a * a + c * c) / 12,
                       mass * (a * a + b * b) / 12])
    body = RigidBody(mass, inertia, (x0, 0.0, 0.0))
    body.p = [x0, 0.0, 1.0]
    return body


def pair(gravity=False):
    bodies = [panel(7.0, 0.5), panel(7.0, -0.5)]
    hinge = HingeJoint(0, 1, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), friction=0.0)
    ph = TeamPhysics(bodies, [7.0, 7.0], [(0.5, 0, 0), (-0.5, 0, 0)], CFG.delta, [],
                     gravity=gravity, hinges=[hinge])
    return ph, hinge


def momenta(ph):
    P = [sum(b.mass * b.v[k] for b in ph.bodies) for k in range(3)]
    L = [0.0, 0.0, 0.0]
    for b in ph.bodies:
        m = cross(b.p, [b.mass * v for v in b.v])
        L = [L[k] + b.Lw[k] + m[k] for k in range(3)]
    return P, L


def energy(ph):
    return sum(b.kinetic_energy() for b in ph.bodies)


def test_free_about_the_axis_and_momentum_conserved():
    ph, hinge = pair()
    b0, b1 = ph.bodies
    # the child swings about the hinge at 1 rad/s, the parent is at rest: consistent at the hinge
    b1.set_omega([0.0, 0.0, 1.0])
    b1.v = list(cross([0.0, 0.0, 1.0], [-0.5, 0.0, 0.0]))
    P0, L0 = momenta(ph)
    E0 = energy(ph)
    for _ in range(int(2.0 / DT)):
        ph.step()
    P1, L1 = momenta(ph)
    assert np.allclose(P1, P0, atol=1e-9)  # internal forces: equal and opposite
    assert np.allclose(L1, L0, atol=0.01 * np.linalg.norm(L0))
    assert energy(ph) <= E0 * 1.001 and energy(ph) > 0.95 * E0  # no hinge friction: kept
    # the hinge held: same point, same axis; and the panels have folded about it
    sep = np.subtract(b0.point(hinge.point), b1.point(hinge.point))
    assert np.linalg.norm(sep) < 1e-3
    a0 = np.asarray(b0.R) @ [0, 0, 1]
    a1 = np.asarray(b1.R) @ [0, 0, 1]
    assert math.acos(min(1.0, float(a0 @ a1))) < 1e-3
    assert abs(hinge.angle(ph.bodies)) > 0.5


def test_rigid_about_the_other_axes():
    ph, hinge = pair()
    b0, b1 = ph.bodies

    class Twister:  # a pure torque about the panels' common long axis on the child only
        body = 1

        def __call__(self, t, body):
            return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.5, 0.0, 0.0)

    ph.humans.append(Twister())
    for _ in range(int(0.5 / DT)):
        ph.step()
    w0, w1 = b0.omega(), b1.omega()
    # both panels roll together: the hinge carries the torque to the parent
    assert w1[0] > 0.1
    assert w0[0] == pytest.approx(w1[0], rel=0.02)
    assert abs(hinge.angle(ph.bodies)) < 1e-3


def test_held_by_gravity_and_a_hinge_the_child_hangs_on_it():
    # the parent held still by a stiff stand-in (infinite mass), gravity on: the child's weight
    # goes through the hinge, 7 kg x 9.81 up on the child at the hinge plus a moment
    ph, hinge = pair(gravity=True)
    b0 = ph.bodies[0]
    b0.mass = 1e9
    b0.I_inv = [[1e-9, 0, 0], [0, 1e-9, 0], [0, 0, 1e-9]]
    ph.loads[0] = (0.0, ph.loads[0][1])
    for _ in range(int(2.0 / DT)):
        ph.step()
    assert hinge.force[2] == pytest.approx(7.0 * 9.81, rel=0.01)
    # and it sags only by the penalty's compliance: m g / k = 0.7 mm
    sep = np.subtract(b0.point(hinge.point), ph.bodies[1].point(hinge.point))
    assert np.linalg.norm(sep) == pytest.approx(7.0 * 9.81 / hinge.stiffness, rel=0.2)
