"""Boundary repulsion f_rest: zero inside the band, continuous, monotone, pointing home."""
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from omnid.control.boundary import BoundaryConfig, BoundaryError, boundary_force

HOME = (0.0, 0.0, 0.42)
CFG = BoundaryConfig(HOME, radius=0.15, band=0.02, stiffness=1000.0)
directions = st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda v: np.linalg.norm(v) > 0.1)


def at(direction, r):
    u = np.array(direction) / np.linalg.norm(direction)
    return np.array(HOME) + r * u, u


@given(directions, st.floats(0.0, 0.13))
def test_zero_strictly_inside_the_inner_edge(direction, r):
    x, _ = at(direction, r)
    assert boundary_force(CFG, x) == (0.0, 0.0, 0.0)


@given(directions, st.floats(0.1301, 0.2))
def test_points_to_the_centre_and_grows_toward_the_boundary(direction, r):
    x, u = at(direction, r)
    f = np.array(boundary_force(CFG, x))
    assert np.linalg.norm(np.cross(f, u)) <= 1e-9 * max(1.0, np.linalg.norm(f))
    assert f @ u < 0   # toward the centre
    assert np.linalg.norm(f) == pytest.approx(1000.0 * (r - 0.13), rel=1e-9)
    x2, _ = at(direction, r + 0.001)
    assert np.linalg.norm(boundary_force(CFG, x2)) > np.linalg.norm(f)   # monotone


def test_continuous_at_the_band_edge_and_20_N_at_the_sphere():
    for eps in (1e-6, 1e-9):
        x, _ = at((1, 2, -1), 0.13 + eps)
        assert np.linalg.norm(boundary_force(CFG, x)) == pytest.approx(1000.0 * eps, rel=1e-6)
    x, _ = at((0, 0, -1), 0.15)
    assert boundary_force(CFG, x) == pytest.approx((0.0, 0.0, 20.0))


@pytest.mark.parametrize("kwargs, message", [
    (dict(centre=(0, 0)), "centre: expected 3 finite m"),
    (dict(centre=HOME, radius=-1), "radius: expected a positive number"),
    (dict(centre=HOME, band=0.2), "band: expected 0 < band < radius"),
    (dict(centre=HOME, stiffness=math.nan), "stiffness: expected a non-negative number"),
])
def test_bad_config_by_message(kwargs, message):
    with pytest.raises(BoundaryError, match=message):
        BoundaryConfig(**kwargs)
