"""Tests for omnid.model.payload: each robot's share f_pay of the payload weight."""
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from omnid.errors import OmnidError
from omnid.model.payload import (
    Body,
    Grasp,
    Hinge,
    Payload,
    PayloadError,
    ShareStatus,
    own_share,
    payload_rotation_from_wrist,
    payload_shares,
    rotation_from_rpy,
)

G = 9.81
Z = np.array([0.0, 0.0, 1.0])


def rigid(mass, com, positions, **kwargs):
    return Payload("test", (Body(mass, com),), tuple(Grasp(p) for p in positions), **kwargs)


def triangle(radius=1.0, centre=(0.0, 0.0)):
    return [(centre[0] + radius * math.cos(t), centre[1] + radius * math.sin(t), 0.0)
            for t in (0.0, 2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0)]


def offsets(payload, R):
    c = np.array(payload.com)
    return np.array([R @ (np.array(g.position) - c) for g in payload.grasps])


def assert_equilibrium(payload, R, res, rtol=1e-9):
    """Sum f = (0, 0, W) and zero moment about the COM, relative to the loads and the size."""
    d = offsets(payload, R)
    size = max(1e-3, float(np.max(np.linalg.norm(d, axis=1))))
    scale = res.weight + float(np.sum(np.abs(res.forces)))
    np.testing.assert_allclose(res.forces.sum(axis=0), [0.0, 0.0, res.weight],
                               rtol=0, atol=rtol * scale)
    moment = np.sum(np.cross(d, res.forces), axis=0)
    np.testing.assert_allclose(moment, 0.0, rtol=0, atol=rtol * scale * size)


def hinge_moment(payload, R, forces, k, side, g=G):
    """Moment (N m) about hinge k's axis of the external loads on the given bodies."""
    hinge, c = payload.hinges[k], np.array(payload.com)
    a, q = R @ np.array(hinge.axis), R @ (np.array(hinge.point) - c)
    total = 0.0
    for i, grasp in enumerate(payload.grasps):
        if grasp.body in side:
            total += a @ np.cross(R @ (np.array(grasp.position) - c) - q, forces[i])
    for b in side:
        body = payload.bodies[b]
        total += a @ np.cross(R @ (np.array(body.com) - c) - q, -body.mass * g * Z)
    return float(total)


# --- the simple cases ----------------------------------------------------------------------------

def test_one_robot_carries_the_whole_weight():
    p = rigid(5.0, (0.3, 0.1, -0.2), [(0.0, 0.0, 0.0)])
    res = payload_shares(p, rotation_from_rpy(0.2, -0.1, 2.0))
    np.testing.assert_allclose(res.forces, [[0.0, 0.0, 5.0 * G]])
    assert res.status is ShareStatus.OK and res.message == "" and res.pulls_down == (False,)


def test_two_robots_com_at_midpoint_split_evenly():
    res = payload_shares(rigid(4.0, (1.0, 0.0, 0.0), [(0, 0, 0), (2, 0, 0)]), np.eye(3))
    np.testing.assert_allclose(res.forces, [[0, 0, 2 * G], [0, 0, 2 * G]])
    assert res.status is ShareStatus.OK and res.condition == pytest.approx(1.0)


def test_two_robots_com_at_a_quarter():
    p = rigid(4.0, (0.5, 0.5, 0.0), [(0, 0, 0), (2, 2, 0)])
    res = payload_shares(p, rotation_from_rpy(0.0, 0.0, 0.7))
    np.testing.assert_allclose(res.forces[:, 2], [0.75 * 4 * G, 0.25 * 4 * G])
    np.testing.assert_allclose(res.forces[:, :2], 0.0, atol=1e-12)


def test_two_robots_com_off_the_line_raises():
    p = rigid(4.0, (1.0, 0.2, 0.0), [(0, 0, 0), (2, 0, 0)])
    with pytest.raises(PayloadError, match="got 0.2 m off it: the COM is not over the line"):
        payload_shares(p, np.eye(3))


def test_two_robots_tilting_a_hanging_com_off_the_line_raises():
    p = rigid(4.0, (1.0, 0.0, -0.3), [(0, 0, 0), (2, 0, 0)])
    assert payload_shares(p, np.eye(3)).status is ShareStatus.OK
    assert payload_shares(p, rotation_from_rpy(1e-5, 0, 0)).status is ShareStatus.OK
    with pytest.raises(PayloadError, match="not over the line between the two grasps"):
        payload_shares(p, rotation_from_rpy(0.2, 0, 0))


def test_two_grasps_above_one_another():
    above = rigid(4.0, (0.0, 0.0, 0.5), [(0, 0, 0), (0, 0, 1)])
    res = payload_shares(above, np.eye(3))
    assert res.status is ShareStatus.OK
    np.testing.assert_allclose(res.forces[:, 2], [2 * G, 2 * G])
    beside = rigid(4.0, (0.3, 0.0, 0.5), [(0, 0, 0), (0, 0, 1)])
    res = payload_shares(beside, np.eye(3))
    assert res.status is ShareStatus.SINGULAR and res.condition == 0.0
    assert "above one another" in res.message
    np.testing.assert_allclose(res.forces[:, 2], [2 * G, 2 * G])


def test_three_robots_equilateral_triangle():
    p = rigid(9.0, (0.2, -0.1, 0.05), triangle(0.8, centre=(0.2, -0.1)))
    for R in (np.eye(3), rotation_from_rpy(0.0, 0.0, 1.3)):
        res = payload_shares(p, R)
        np.testing.assert_allclose(res.forces[:, 2], [3 * G] * 3)
        assert res.status is ShareStatus.OK and res.condition == pytest.approx(1.0)


def test_four_robots_square_minimum_norm():
    p = rigid(8.0, (0.0, 0.0, 0.0), [(1, 1, 0), (-1, 1, 0), (-1, -1, 0), (1, -1, 0)])
    res = payload_shares(p, np.eye(3))
    np.testing.assert_allclose(res.forces[:, 2], [2 * G] * 4)
    assert res.condition == pytest.approx(1.0)


def test_more_robots_give_the_minimum_norm_solution():
    p = rigid(8.0, (0.2, 0.1, 0.0), [(1, 1, 0), (-1, 1, 0), (-1, -1, 0), (1, -1, 0), (0, 2, 0)])
    R = rotation_from_rpy(0.1, 0.2, 0.3)
    res = payload_shares(p, R)
    d = offsets(p, R)
    A = np.vstack([np.ones(5), d[:, 0], d[:, 1]])
    np.testing.assert_allclose(res.forces[:, 2], np.linalg.pinv(A) @ [8 * G, 0, 0], rtol=1e-9)


def test_pvc_payload_of_the_paper():
    # A 15.6 kg PVC pipe frame, 1.5 m x 1.0 m, held at two corners and the middle of the far side.
    p = rigid(15.6, (0.70, 0.45, 0.10), [(0, 0, 0), (1.5, 0, 0), (0.75, 1.0, 0)])
    res = payload_shares(p, np.eye(3))
    w = 15.6 * G
    np.testing.assert_allclose(res.forces[:, 2], [0.3083333333 * w, 0.2416666667 * w, 0.45 * w])
    assert res.weight == pytest.approx(153.036)
    assert res.status is ShareStatus.OK and not any(res.pulls_down)
    assert np.all(res.forces[:, 2] < 9.0 * G)  # each within one Omnid's 9 kg capacity
    tilted = rotation_from_rpy(0.15, -0.1, 0.5)
    assert_equilibrium(p, tilted, payload_shares(p, tilted))


def test_rotation_from_rpy_composes_z_y_x():
    def rx(a):
        return np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])

    def ry(a):
        return np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])

    def rz(a):
        return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])

    np.testing.assert_allclose(rotation_from_rpy(0.3, -0.5, 2.0), rz(2.0) @ ry(-0.5) @ rx(0.3))


# --- properties ----------------------------------------------------------------------------------

coord = st.floats(-1.5, 1.5, allow_nan=False)
height = st.floats(-0.3, 0.3, allow_nan=False)
tilt = st.floats(-math.pi / 6, math.pi / 6, allow_nan=False)
point = st.tuples(coord, coord, height)


@st.composite
def payloads(draw, n_min=3, n_max=8):
    bodies = tuple(Body(draw(st.floats(0.5, 20.0)), draw(point))
                   for _ in range(draw(st.integers(1, 3))))
    grasps = tuple(Grasp(draw(point), draw(st.integers(0, len(bodies) - 1)))
                   for _ in range(draw(st.integers(n_min, n_max))))
    return Payload("random", bodies, grasps)


orientations = st.builds(rotation_from_rpy, tilt, tilt, st.floats(-math.pi, math.pi))


@given(payloads(), orientations)
def test_shares_balance_weight_and_moment(payload, R):
    res = payload_shares(payload, R)
    assert res.forces.shape == (len(payload.grasps), 3) and np.all(np.isfinite(res.forces))
    assert 0.0 <= res.condition <= 1.0 + 1e-12
    np.testing.assert_allclose(res.forces[:, :2], 0.0)  # rigid payloads: vertical shares
    np.testing.assert_allclose(res.forces[:, 2].sum(), res.weight, rtol=1e-9)
    if res.status is not ShareStatus.SINGULAR:
        assert_equilibrium(payload, R, res)
    assert res.pulls_down == tuple(bool(f < -1e-9 * res.weight) for f in res.forces[:, 2])
    assert (res.message == "") == (res.status is ShareStatus.OK and not any(res.pulls_down))


@given(payloads(), orientations, st.data())
def test_own_share_is_the_team_solution(payload, R, data):
    i = data.draw(st.integers(0, len(payload.grasps) - 1))
    mine = own_share(payload, R, i)
    team = payload_shares(payload, R)
    np.testing.assert_allclose(mine.force, team.forces[i])
    assert mine.status is team.status and mine.pulls_down == team.pulls_down[i]


def test_own_share_from_the_wrist_orientation():
    positions = triangle(1.0)
    grasps = tuple(Grasp(p, rpy=(0.1 * k, -0.2, 1.0 + k)) for k, p in enumerate(positions))
    p = Payload("wrists", (Body(6.0, (0.2, 0.1, 0.0)),), grasps)
    R = rotation_from_rpy(0.2, 0.1, -0.4)
    team = payload_shares(p, R)
    for i, grasp in enumerate(grasps):
        wrist = R @ rotation_from_rpy(*grasp.rpy)
        np.testing.assert_allclose(payload_rotation_from_wrist(p, i, wrist), R, atol=1e-12)
        np.testing.assert_allclose(own_share(p, wrist, i).force, team.forces[i], atol=1e-9)


# --- singular and ill-conditioned layouts --------------------------------------------------------

@given(st.integers(3, 8), st.floats(-1.0, 1.0), orientations)
def test_collinear_grasps_are_singular_with_finite_forces(n, com_y, R):
    positions = [(x, 0.5 * x, 0.2 * x) for x in np.linspace(-1.0, 1.0, n)]
    res = payload_shares(rigid(5.0, (0.3, com_y, 0.0), positions), R)
    assert res.status is ShareStatus.SINGULAR and res.condition < 1e-3
    assert np.all(np.isfinite(res.forces)) and "singular" in res.message
    assert res.forces[:, 2].sum() == pytest.approx(5.0 * G)


def test_coincident_grasps_give_the_even_split():
    res = payload_shares(rigid(6.0, (0.5, 0.0, 0.0), [(0, 0, 0)] * 3), np.eye(3))
    assert res.status is ShareStatus.SINGULAR
    np.testing.assert_allclose(res.forces[:, 2], [2 * G] * 3)


def test_tilting_towards_collinear_projection():
    # Grasp 2 sits 1 m above the line of grasps 0-1 and 0.5 m to the side: rolling by atan(0.5)
    # puts it over the line, as seen from above.
    p = rigid(10.0, (0.2, 0.15, 0.3), [(-1, 0, 0), (1, 0, 0), (0.3, 0.5, 1.0)])
    critical = math.atan(0.5)
    conditions = []
    for phi in np.linspace(0.0, critical, 30)[:-1]:
        res = payload_shares(p, rotation_from_rpy(phi, 0, 0))
        assert np.all(np.isfinite(res.forces))
        conditions.append(res.condition)
        if res.status is not ShareStatus.SINGULAR:
            assert_equilibrium(p, rotation_from_rpy(phi, 0, 0), res)
    assert all(b < a for a, b in zip(conditions, conditions[1:]))
    assert payload_shares(p, np.eye(3)).status is ShareStatus.OK
    near = payload_shares(p, rotation_from_rpy(critical - 0.01, 0, 0))
    assert near.status is ShareStatus.ILL_CONDITIONED and "ill-conditioned" in near.message
    for phi in (critical - 1e-5, critical):
        res = payload_shares(p, rotation_from_rpy(phi, 0, 0))
        assert res.status is ShareStatus.SINGULAR and np.all(np.isfinite(res.forces))
        assert res.forces[:, 2].sum() == pytest.approx(10.0 * G)


def test_thresholds_set_the_status():
    p = rigid(10.0, (0.0, 0.0, 0.0), [(-1, 0, 0), (1, 0, 0), (0, 0.05, 0)])
    res = payload_shares(p, np.eye(3))
    assert res.status is ShareStatus.ILL_CONDITIONED
    assert payload_shares(p, np.eye(3), warn_below=res.condition / 2).status is ShareStatus.OK
    assert payload_shares(p, np.eye(3), singular_below=res.condition * 2,
                          warn_below=0.5).status is ShareStatus.SINGULAR


def test_com_outside_the_support_pulls_down():
    p = rigid(10.0, (1.5, 0.0, 0.0), triangle(1.0))
    res = payload_shares(p, np.eye(3))
    assert res.status is ShareStatus.OK
    assert res.pulls_down == (False, True, True) and "pull the payload down" in res.message
    assert np.all(res.forces[1:, 2] < 0) and res.forces[0, 2] > 10.0 * G
    assert_equilibrium(p, np.eye(3), res)


# --- articulated payloads ------------------------------------------------------------------------

def two_bodies(axis, positions, sides):
    bodies = (Body(5.0, (-0.5, 0.1, 0.0)), Body(3.0, (0.6, -0.1, 0.05)))
    grasps = tuple(Grasp(pos, body) for pos, body in zip(positions, sides))
    return Payload("hinged", bodies, grasps, (Hinge((0.0, 0.0, 0.0), axis),))


def test_vertical_hinge_keeps_total_equilibrium():
    p = two_bodies((0, 0, 2.0), [(-1, -0.5, 0), (-0.8, 0.6, 0), (1, 0.3, 0)], [0, 0, 1])
    assert p.hinges[0].axis == (0.0, 0.0, 1.0)
    R = rotation_from_rpy(0.0, 0.0, 0.8)
    res = payload_shares(p, R)
    assert res.status is ShareStatus.OK
    np.testing.assert_allclose(res.forces[:, :2], 0.0)
    assert_equilibrium(p, R, res)
    rigid_res = payload_shares(Payload("rigid", p.bodies, p.grasps), R)
    np.testing.assert_allclose(res.forces, rigid_res.forces)


@pytest.mark.parametrize("positions, sides", [
    ([(-1, -0.5, 0), (-0.7, 0.6, 0), (1, 0.5, 0), (0.6, -0.5, 0.1)], [0, 0, 1, 1]),  # vertical
    ([(-1, -0.5, 0), (-0.7, 0.6, 0.2), (1, 0.3, 0.1)], [0, 0, 1]),  # 3-D fallback
])
@pytest.mark.parametrize("rpy", [(0, 0, 0), (0.1, -0.15, 1.0), (0.01, 0, 0)])
def test_horizontal_hinge_balances_each_side(positions, sides, rpy):
    p = two_bodies((0, 1.0, 0), positions, sides)
    R = rotation_from_rpy(*rpy)
    res = payload_shares(p, R)
    assert res.status is not ShareStatus.SINGULAR, res.message
    assert_equilibrium(p, R, res, rtol=1e-8)
    scale = res.weight + float(np.sum(np.abs(res.forces)))
    assert abs(hinge_moment(p, R, res.forces, 0, (1,))) < 1e-8 * scale
    assert abs(hinge_moment(p, R, res.forces, 0, (0,))) < 1e-8 * scale
    if len(positions) == 4:
        np.testing.assert_allclose(res.forces[:, :2], 0.0, atol=1e-9)
    else:
        assert np.max(np.abs(res.forces[:, :2])) > 1e-6  # needs horizontal forces


def test_slightly_tilted_vertical_hinge_is_continuous():
    p = two_bodies((0, 0, 1.0), [(-1, -0.5, 0), (-0.8, 0.6, 0), (1, 0.3, 0)], [0, 0, 1])
    level = payload_shares(p, np.eye(3))
    tilted = payload_shares(p, rotation_from_rpy(1e-4, 0, 0))
    np.testing.assert_allclose(tilted.forces, level.forces, atol=1e-2)
    assert abs(hinge_moment(p, rotation_from_rpy(1e-4, 0, 0), tilted.forces, 0, (1,))) < 1e-7


@st.composite
def hinged_payloads(draw, grid=False):
    n_bodies = draw(st.integers(2, 3))
    pt = st.tuples(*[st.sampled_from([-1.0, 0.0, 1.0])] * 2 + [st.just(0.0)]) if grid else point
    bodies = tuple(Body(draw(st.floats(0.5, 20.0)), draw(pt)) for _ in range(n_bodies))
    hinges = tuple(Hinge(draw(pt), draw(pt.filter(lambda v: any(abs(x) > 0.1 for x in v))),
                         draw(st.integers(0, k - 1)), k) for k in range(1, n_bodies))
    grasps = tuple(Grasp(draw(pt), draw(st.integers(0, n_bodies - 1)))
                   for _ in range(draw(st.integers(3 if not grid else 1, 8))))
    return Payload("hinged", bodies, grasps, hinges)


@given(hinged_payloads(), orientations)
def test_hinged_shares_balance_every_hinge(payload, R):
    res = payload_shares(payload, R)
    assert np.all(np.isfinite(res.forces)) and 0.0 <= res.condition <= 1.0 + 1e-12
    if res.status is not ShareStatus.SINGULAR:
        assert_equilibrium(payload, R, res, rtol=1e-8)
        scale = (res.weight + float(np.sum(np.abs(res.forces)))) * 3.0
        for k in range(len(payload.hinges)):
            assert abs(hinge_moment(payload, R, res.forces, k, payload.child_bodies(k))) \
                < 1e-8 * scale


@given(st.one_of(hinged_payloads(grid=True),
                 payloads(1, 8)), orientations)
def test_degenerate_layouts_never_blow_up(payload, R):
    try:
        res = payload_shares(payload, R)
    except PayloadError as err:  # only two grasps with the COM off their line may raise
        assert len(payload.grasps) == 2 and "not over the line" in str(err)
        return
    assert np.all(np.isfinite(res.forces)) and np.isfinite(res.condition)
    assert res.status is ShareStatus.OK or res.message


def test_child_bodies_of_a_chain():
    bodies = tuple(Body(1.0, (float(k), 0, 0)) for k in range(3))
    hinges = (Hinge((0.5, 0, 0), (0, 1, 0), 0, 1), Hinge((1.5, 0, 0), (0, 1, 0), 1, 2))
    p = Payload("chain", bodies, (Grasp((0, 0, 0)),), hinges)
    assert p.child_bodies(0) == (1, 2) and p.child_bodies(1) == (2,)
    assert p.mass == 3.0 and p.com == (1.0, 0.0, 0.0) and p.weight(10.0) == 30.0


# --- errors --------------------------------------------------------------------------------------

@pytest.mark.parametrize("make, match", [
    (lambda: Body(0.0, (0, 0, 0)), r"expected Body.mass > 0 kg, got 0.0"),
    (lambda: Body(float("nan"), (0, 0, 0)), r"expected Body.mass to be 1 finite"),
    (lambda: Body(1.0, (0, 0)), r"expected Body.com to be 3 finite numbers"),
    (lambda: Body(1.0, "abc"), r"expected Body.com to be 3 finite numbers, got 'abc'"),
    (lambda: Body(1.0, (0, 0, 0), (1, 2, 0, 0, 1, 0, 0, 0, 1)), r"expected Body.inertia symm"),
    (lambda: Body(1.0, (0, 0, 0), (-1, 0, 0, 0, 1, 0, 0, 0, 1)), r"positive semi-definite"),
    # I_zz = sum m (x^2 + y^2) = I_xx + I_yy - 2 sum m z^2: no body has I_zz > I_xx + I_yy
    (lambda: Body(1.0, (0, 0, 0), (1, 0, 0, 0, 1, 0, 0, 0, 100)), r"at most the sum of the other"),
    (lambda: Body(1.0, (0, 0, 0), (2, 0, 0, 0, 0, 0, 0, 0, 0)), r"at most the sum of the other"),
    (lambda: Grasp((0, float("inf"), 0)), r"expected Grasp.position to be 3 finite"),
    (lambda: Grasp((0, 0, 0), body=-1), r"expected Grasp.body to be an integer >= 0, got -1"),
    (lambda: Grasp((0, 0, 0), body=True), r"expected Grasp.body to be an integer"),
    (lambda: Grasp((0, 0, 0), rpy=(0, 0)), r"expected Grasp.rpy to be 3 finite"),
    (lambda: Hinge((0, 0, 0), (0, 0, 0)), r"expected Hinge.axis a nonzero vector"),
    (lambda: Hinge((0, 0, 0), (0, 0, 1), 1, 1), r"expected Hinge.parent != Hinge.child"),
    (lambda: Payload(3, (Body(1, (0, 0, 0)),), (Grasp((0, 0, 0)),)), r"expected Payload.name"),
    (lambda: Payload("p", (), (Grasp((0, 0, 0)),)), r"expected Payload.bodies at least 1 Body"),
    (lambda: Payload("p", None, (Grasp((0, 0, 0)),)), r"at least 1 Body, got None"),
    (lambda: Payload("p", (Body(1, (0, 0, 0)), "b"), (Grasp((0, 0, 0)),)), r"1 Body, got \("),
    (lambda: Payload("p", (Body(1, (0, 0, 0)),), ()), r"expected Payload.grasps at least 1"),
    (lambda: Payload("p", (Body(1, (0, 0, 0)),), (Grasp((0, 0, 0), 1),)),
     r"expected grasps\[0\].body < 1 \(the number of bodies\), got 1"),
    (lambda: Payload("p", (Body(1, (0, 0, 0)),) * 2, (Grasp((0, 0, 0)),),
                     (Hinge((0, 0, 0), (0, 1, 0), 0, 2),)), r"expected hinges\[0\] to join"),
    (lambda: Payload("p", (Body(1, (0, 0, 0)),) * 3, (Grasp((0, 0, 0)),),
                     (Hinge((0, 0, 0), (0, 1, 0), 0, 1), Hinge((0, 0, 0), (0, 1, 0), 1, 0))),
     r"expected hinges joining the 3 bodies in a tree"),
    (lambda: Payload("p", (Body(1, (0, 0, 0)),) * 3, (Grasp((0, 0, 0)),),
                     (Hinge((0, 0, 0), (0, 1, 0), 0, 1),)), r"in a tree \(2 hinges, no loops\)"),
])
def test_bad_descriptions_raise(make, match):
    with pytest.raises(PayloadError, match=match):
        make()


P3 = rigid(3.0, (0, 0, 0), triangle())


@pytest.mark.parametrize("R, match", [
    (np.eye(2), r"expected R a finite 3x3 rotation matrix, got array"),
    (np.full((3, 3), np.nan), r"expected R a finite 3x3"),
    ("R", r"expected R a finite 3x3 rotation matrix, got 'R'"),
    (np.diag([1.0, 1.0, -1.0]), r"expected R orthonormal with det \+1 .*det = -1"),
    (2.0 * np.eye(3), r"expected R orthonormal with det \+1"),
    (np.eye(3) + 1e-5, r"\|R\^T R - I\|"),
])
def test_bad_orientation_raises(R, match):
    with pytest.raises(PayloadError, match=match):
        payload_shares(P3, R)
    with pytest.raises(PayloadError, match=match.replace("expected R", "expected wrist_rotation")):
        own_share(P3, R, 0)


def test_nearly_orthonormal_orientation_is_accepted():
    assert payload_shares(P3, np.eye(3) + 1e-8).status is ShareStatus.OK


@pytest.mark.parametrize("call, match", [
    (lambda: own_share(P3, np.eye(3), 3), r"expected index an integer in \[0, 3\), got 3"),
    (lambda: own_share(P3, np.eye(3), -1), r"expected index an integer in \[0, 3\), got -1"),
    (lambda: own_share(P3, np.eye(3), 1.0), r"expected index an integer"),
    (lambda: payload_rotation_from_wrist(P3, 5, np.eye(3)), r"expected index an integer"),
    (lambda: own_share("p", np.eye(3), 0), r"expected a Payload, got 'p'"),
    (lambda: payload_shares("p", np.eye(3)), r"expected a Payload, got 'p'"),
    (lambda: payload_shares(P3, np.eye(3), g=0.0), r"expected g > 0 m/s\^2 and line_tolerance >= 0, got 0.0 and 0.001"),
    (lambda: payload_shares(P3, np.eye(3), g=float("nan")), r"expected g to be 1 finite"),
    (lambda: payload_shares(P3, np.eye(3), warn_below=0.01, singular_below=0.1),
     r"expected 0 <= singular_below <= warn_below <= 1, got 0.1 and 0.01"),
    (lambda: payload_shares(P3, np.eye(3), warn_below=2.0), r"warn_below <= 1"),
    (lambda: payload_shares(P3, np.eye(3), line_tolerance=-1.0), r"line_tolerance >= 0, got 9.81 and -1.0"),
    (lambda: rotation_from_rpy(0.0, float("nan"), 0.0), r"expected roll, pitch, yaw to be 3"),
])
def test_bad_arguments_raise(call, match):
    with pytest.raises(PayloadError, match=match):
        call()


def test_payload_error_is_an_omnid_value_error():
    assert issubclass(PayloadError, OmnidError) and issubclass(PayloadError, ValueError)


@pytest.mark.parametrize("moments", [(1.0, 1.0, 2.0), (0.0, 0.0, 0.0), (0.0, 1.0, 1.0),
                                     (4.0, 6.5, 9.8), (3.0, 3.0, 3.0)])
def test_a_body_on_the_triangle_inequality_is_a_body(moments):
    """A flat plate (I_zz = I_xx + I_yy), a point mass, a rod: the edge cases are real."""
    a, b, c = moments
    assert Body(1.0, (0, 0, 0), (a, 0, 0, 0, b, 0, 0, 0, c)).inertia[8] == c
