"""The paper's payload laws, each one pure function of its inputs (no state, no config object).

Each returns the payload term it adds and the support f_manip + that term, which the torque
limits keep first (omnid.control.limits); f_rest, the workspace boundary's repulsion, is
``omnid.control.boundary.boundary_force`` and is added by the caller to the other terms, as are
the wrist damping and the guards' (omnid.control.arm_guards).  The remaining laws have their own
modules: impedance (``omnid.control.impedance``) and motion (``omnid.control.motion``).

- gravity compensation ("walk the dog"): f_com = f_manip + f_res          (``gravity_comp``)
- payload float, the paper's Eq. (float): f_com = f_manip + f_pay + f_rest   (``payload_float``)
- approximate payload float, Eq. (approxfloat):
  f_com = f_manip + f'_pay + f_spring + f_rest, f_spring = c (z0 - z)       (``approx_float``)

The sums are written in the order the controller always made them, so a refactor changes no
command (the recorded bags replay bit-exact).
"""
from typing import Sequence, Tuple

Vec3 = Tuple[float, float, float]


def add(a: Sequence[float], b: Sequence[float]) -> Vec3:
    """a + b, 3-vectors (the laws' sums and the controller's; scalar, for the tick's speed)."""
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def scale(v: Sequence[float], s: float) -> Vec3:
    """s v, a 3-vector."""
    return (v[0] * s, v[1] * s, v[2] * s)


def gravity_comp(f_manip: Vec3, f_res: Vec3) -> Tuple[Vec3, Vec3]:
    """(f_res, f_manip + f_res): the start-up's residual f_res (N) held constant on top of the
    arm's own weight, so the payload's measured share at the start-up stays carried."""
    return f_res, add(f_manip, f_res)


def payload_float(f_manip: Vec3, share: Vec3, f_const: Vec3) -> Tuple[Vec3, Vec3]:
    """(f_pay, f_manip + f_pay): f_pay = this robot's share of the payload's weight (N, the
    statics of omnid.model.float_share at the gimbal's orientation, scaled to the weight the
    start-up measured) + f_const, what the start-up measured that the model does not predict."""
    f_pay = add(share, f_const)
    return f_pay, add(f_manip, f_pay)


def approx_float(f_manip: Vec3, f_pay_prime: Vec3, z: float, z0: float, spring: float,
                 epsilon: float) -> Tuple[float, Vec3, Vec3, Vec3]:
    """(z0', f'_pay, f_manip + f'_pay, f_spring): the set height dragged to within ``epsilon``
    (m) of the wrist's height ``z`` (the paper: |z0 - z| <= epsilon, "dragging an object over a
    surface with Coulomb friction by pulling with a spring"), the start-up's constant nominal
    force f'_pay (N), and f_spring = c (z0' - z) with c = ``spring`` (N/m)."""
    if z0 - z > epsilon:
        z0 = z + epsilon
    elif z - z0 > epsilon:
        z0 = z - epsilon
    return z0, f_pay_prime, add(f_manip, f_pay_prime), (0.0, 0.0, spring * (z0 - z))
