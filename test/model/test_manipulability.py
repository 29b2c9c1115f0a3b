"""Tests of omnid.model.manipulability against the paper's Table II (manipulability)."""
import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from omnid.errors import OmnidError
from omnid.model.manipulability import (
    RANK_SAFETY_FACTOR,
    Hinge,
    ManipulabilityError,
    ManipulabilityResult,
    RobotInertia,
    payload_manipulability,
)

VERTICAL_HINGE = Hinge(point=(0, 0, 0), axis=(0, 0, 1))


def rank(grasps, **kwargs):
    return payload_manipulability(grasps, **kwargs).rank


# --- Table II -------------------------------------------------------------------------------

@pytest.mark.parametrize("grasp", [(0, 0, 0), (0.7, -0.2, 0.1), (-3.0, 5.0, 1.0)])
def test_one_robot_anywhere_rank_3(grasp):
    result = payload_manipulability([grasp])
    assert result.rank == 3
    assert result.n_p == 6
    assert result.F.shape == (12, 6)
    assert result.F_p.shape == (6, 6)
    assert not result.fully_manipulable


@pytest.mark.parametrize("second", [(1, 0, 0), (0.1, 0.2, -0.3), (0, 0, 0.5)])
def test_two_not_collocated_rank_5(second):
    assert rank([(0, 0, 0), second]) == 5


def test_three_not_collinear_rigid_rank_6():
    result = payload_manipulability([(0.5, 0.3, 0), (0.5, -0.3, 0), (-0.5, 0.1, 0)])
    assert result.rank == 6
    assert result.fully_manipulable


@pytest.mark.parametrize("grasps", [
    [(0, 0, 0), (1, 0, 0), (2, 0, 0)],
    [(0.1, 0.2, 0.3), (0.3, 0.4, 0.5), (-0.1, 0.0, 0.1), (0.6, 0.7, 0.8)],
])
def test_collinear_rigid_rank_5(grasps):
    result = payload_manipulability(grasps)
    assert result.rank == 5
    assert not result.fully_manipulable


@pytest.mark.parametrize("count", [2, 3])
def test_collocated_rank_3_and_finite(count):
    result = payload_manipulability([(0.3, -0.2, 0.1)] * count)
    assert result.rank == 3
    assert np.all(np.isfinite(result.F))
    assert np.all(np.isfinite(result.F_p))
    assert np.all(np.isfinite(result.singular_values))


def test_hinged_payload_fully_manipulable_rank_7():
    result = payload_manipulability(
        [(0.5, 0.3, 0), (0.5, -0.3, 0), (-0.5, 0.1, 0)], hinges=[VERTICAL_HINGE], body_of_grasp=[0, 0, 1])
    assert (result.rank, result.n_p) == (7, 7)
    assert result.F_p.shape == (7, 18)
    assert result.fully_manipulable


def test_hinged_payload_collinear_rank_6():
    result = payload_manipulability(
        [(0.5, 0, 0), (0.2, 0, 0), (-0.5, 0, 0)], hinges=[VERTICAL_HINGE], body_of_grasp=[0, 0, 1])
    assert (result.rank, result.n_p) == (6, 7)


def test_three_robots_two_hinges_chain():
    hinges = [Hinge((0, 0, 0), (0, 0, 1), 0, 1), Hinge((-1, 0, 0), (0, 1, 0), 1, 2)]
    grasps = [(0.5, 0.3, 0), (0.5, -0.3, 0), (-0.5, 0.1, 0), (-1.5, 0.2, 0)]
    result = payload_manipulability(grasps, hinges=hinges, body_of_grasp=[0, 0, 1, 2])
    assert (result.rank, result.n_p) == (8, 8)


# --- physics and numerics -------------------------------------------------------------------

def test_accelerations_satisfy_the_grasp_constraints():
    """Payload and gimbal accelerations agree at every grasp for every control input."""
    grasps = np.array([(0.5, 0.3, 0.0), (0.5, -0.3, 0.1), (-0.5, 0.1, 0.0)])
    arm = np.array([0.05, -0.02, 0.42])
    result = payload_manipulability(grasps, arm_position=arm)
    f = result.F
    for i, g in enumerate(grasps):
        payload = f[0:3] - np.cross(g, f[3:6], axis=0)  # v_dot + w_dot x g
        r = f[6 + 6 * i:12 + 6 * i]
        gimbal = np.vstack([r[0], r[1], np.zeros(f.shape[1])]) + np.outer(np.cross([0, 0, 1], arm), r[2]) + r[3:6]
        np.testing.assert_allclose(payload, gimbal, atol=1e-12)


def test_default_tolerance_is_scaled_to_the_matrix():
    result = payload_manipulability([(0, 0, 0), (1, 0, 0), (0, 1, 0)])
    expected = result.singular_values[0] * max(result.F_p.shape) * np.finfo(float).eps * RANK_SAFETY_FACTOR
    assert result.tolerance == pytest.approx(expected)
    assert result.rank == int(np.sum(result.singular_values > result.tolerance))
    assert list(result.singular_values) == sorted(result.singular_values, reverse=True)


def test_rtol_overrides_the_tolerance():
    grasps = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
    result = payload_manipulability(grasps, rtol=1.0)
    assert result.tolerance == pytest.approx(result.singular_values[0])
    assert result.rank == 0
    assert payload_manipulability(grasps, rtol=1e-6).rank == 6


def test_rank_independent_of_inertias():
    grasps = [(0.5, 0.3, 0), (0.5, -0.3, 0), (-0.5, 0.1, 0)]
    kwargs = dict(hinges=[VERTICAL_HINGE], body_of_grasp=[0, 0, 1])
    heavy = RobotInertia(base_mass=120.0, base_yaw_inertia=9.0, arm_mass=3.5)
    assert rank(grasps, robot=heavy, body_masses=[5.0, 0.2], **kwargs) == 7
    inertias = [np.diag([0.3, 0.2, 0.1]), [[0.5, 0.1, 0.0], [0.1, 0.4, 0.0], [0.0, 0.0, 0.2]]]
    coms = [(0.2, 0.0, -0.1), (-0.4, 0.0, 0.0)]
    assert rank(grasps, body_coms=coms, body_inertias=inertias, **kwargs) == 7
    assert rank(grasps, arm_position=[(0.1, 0, 0.4), (0, 0.1, 0.45), (0, 0, 0.3)], **kwargs) == 7


def test_value_types():
    hinge = Hinge(point=[1, 2, 3], axis=(0, 0, 5))
    assert hinge.axis == (0.0, 0.0, 1.0)
    assert hinge.point == (1.0, 2.0, 3.0)
    assert RobotInertia() == RobotInertia(40.0, 2.0, 1.0)
    result = payload_manipulability([(0, 0, 0)])
    assert isinstance(result, ManipulabilityResult)
    assert not result.F.flags.writeable
    with pytest.raises(ValueError):
        result.F[0, 0] = 1.0
    assert issubclass(ManipulabilityError, OmnidError) and issubclass(ManipulabilityError, ValueError)


# --- properties -----------------------------------------------------------------------------

coordinate = st.floats(min_value=-2.0, max_value=2.0, allow_nan=False, allow_infinity=False)
point = st.tuples(coordinate, coordinate, coordinate)


def spread(points):
    """Second singular value of the centred points: 0 iff they are collinear (or coincident)."""
    p = np.asarray(points, dtype=float)
    return np.linalg.svd(p - p.mean(axis=0), compute_uv=False)[1]


@given(st.lists(point, min_size=3, max_size=6))
def test_non_collinear_rigid_rank_6(grasps):
    assume(spread(grasps) > 0.05)
    assert rank(grasps) == 6


@st.composite
def articulated_layouts(draw):
    n_hinges = draw(st.integers(0, 3))
    hinges = [Hinge(point=draw(point), axis=draw(point.filter(lambda a: np.linalg.norm(a) > 0.1)),
                    parent=draw(st.integers(0, k)), child=k + 1) for k in range(n_hinges)]
    # A small pool of points makes collocated grasps common.
    pool = draw(st.lists(point, min_size=1, max_size=4))
    n = draw(st.integers(1, 6))
    grasps = [pool[draw(st.integers(0, len(pool) - 1))] for _ in range(n)]
    bodies = [draw(st.integers(0, n_hinges)) for _ in range(n)]
    return grasps, hinges, bodies


@given(articulated_layouts())
def test_rank_bounded_and_F_finite(layout):
    grasps, hinges, bodies = layout
    result = payload_manipulability(grasps, hinges=hinges, body_of_grasp=bodies)
    assert result.n_p == 6 + len(hinges)
    assert 0 <= result.rank <= min(result.n_p, 3 * len(grasps))
    assert np.all(np.isfinite(result.F))
    assert result.F.shape == (result.n_p + 6 * len(grasps), 6 * len(grasps))


# --- errors ---------------------------------------------------------------------------------

@pytest.mark.parametrize("grasps, match", [
    ([], "grasps"),
    (np.zeros((0, 3)), "at least 1 grasp"),
    ([(0, 0)], "grasps"),
    ([(0, 0, 0), (1, 0)], "grasps"),
    ([(0, 0, float("nan"))], "finite"),
    ([(0, float("inf"), 0)], "finite"),
    ([("a", "b", "c")], "grasps"),
    ([(True, False, True)], "grasps"),
    (None, "grasps"),
])
def test_bad_grasps(grasps, match):
    with pytest.raises(ManipulabilityError, match=match):
        payload_manipulability(grasps)


@pytest.mark.parametrize("kwargs, match", [
    (dict(body_of_grasp=[0, 0]), "length 1"),
    (dict(body_of_grasp=[1]), r"in \[0, 0\]"),
    (dict(body_of_grasp=[-1]), "non-negative int"),
    (dict(body_of_grasp=[0.0]), "non-negative int"),
    (dict(body_of_grasp=0), "body_of_grasp a sequence"),
    (dict(hinges=[(0, 0, 0)]), "Hinge"),
    (dict(hinges=None), "Hinge"),
    (dict(hinges=VERTICAL_HINGE), "Hinge"),
    (dict(hinges=[Hinge((0, 0, 0), (0, 0, 1), 0, 2)]), "hinge 0 child"),
    (dict(hinges=[Hinge((0, 0, 0), (0, 0, 1), 1, 0)]), "child != 0"),
    (dict(hinges=[Hinge((0, 0, 0), (0, 0, 1), 0, 1), Hinge((0, 0, 0), (1, 0, 0), 0, 1)]), "child of one"),
    (dict(hinges=[Hinge((0, 0, 0), (0, 0, 1), 2, 1), Hinge((0, 0, 0), (1, 0, 0), 1, 2)]), "cycle"),
    (dict(robot=None), "RobotInertia"),
    (dict(body_masses=[1.0, 2.0]), "body_masses"),
    (dict(body_masses=[0.0]), "> 0"),
    (dict(body_masses=[float("nan")]), "finite"),
    (dict(body_coms=[(0, 0)]), "body_coms"),
    (dict(body_inertias=[np.eye(3), np.eye(3)]), "body_inertias"),
    (dict(body_inertias=[-np.eye(3)]), "positive definite"),
    (dict(body_inertias=[[[1, 1, 0], [0, 1, 0], [0, 0, 1]]]), "symmetric"),
    (dict(arm_position=(0, 0)), "arm_position"),
    (dict(arm_position=[(0, 0, 0.4), (0, 0, 0.4)]), "arm_position"),
    (dict(rtol=-1.0), "rtol"),
    (dict(rtol=float("nan")), "rtol"),
    (dict(rtol=True), "rtol"),
])
def test_bad_arguments(kwargs, match):
    with pytest.raises(ManipulabilityError, match=match):
        payload_manipulability([(0.1, 0.2, 0.0)], **kwargs)


@pytest.mark.parametrize("kwargs", [
    dict(base_mass=0.0), dict(base_yaw_inertia=-2.0), dict(arm_mass=float("nan")),
    dict(arm_mass=float("inf")), dict(base_mass="40"), dict(arm_mass=True),
])
def test_bad_robot_inertia(kwargs):
    with pytest.raises(ManipulabilityError, match="expected .* positive finite number, got"):
        RobotInertia(**kwargs)
