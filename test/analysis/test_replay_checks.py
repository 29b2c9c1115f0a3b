"""The replay's per-tick checks on numbers: a record is corrupt when any number in it is not
finite, and a NaN on either side of a comparison is never a match, wherever it stands."""
import math

import numpy as np
import pytest

from omnid.analysis.replay import _diff
from omnid.validate import finite_numbers

INF, NAN = math.inf, math.nan


@pytest.mark.parametrize("values", [
    [], (1.0, -2.5, 0.0), [1, 2, 10 ** 400], {"a": [1.0, (2.0, {"b": 3.0})]},
    ["text", True, None, b"raw"], np.float64(1.5), [np.float64(2.0), 3.0],
    1e308, [-1e308, 5e-324], np.array([[1.0, 2.0], [3.0, 4.0]]), np.float64(7.0).reshape(()),
])
def test_finite_numbers_text_flags_and_integers_pass(values):
    assert finite_numbers(values)


@pytest.mark.parametrize("values", [
    INF, NAN, [1.0, 2.0, -INF], (0.0, (1.0, (2.0, NAN))), {"gains": {"k": INF}},
    [{"a": 1.0}, {"b": [3.0, NAN]}], np.float64(np.inf), [1.0, np.float64(np.nan)],
    [10 ** 400, "text", (1.0, NAN)], np.array([1.0, np.nan]), {"k": np.array([[0.0], [INF]])},
])
def test_a_non_finite_float_anywhere_is_found(values):
    assert not finite_numbers(values)


def test_the_largest_difference_of_two_vectors():
    assert _diff((1.0, 2.0, 3.0), (1.5, 2.0, 1.0)) == 2.0
    assert _diff([0.0, 0.0, 0.0], (0.0, 0.0, 0.0)) == 0.0
    assert _diff(np.array([1.0, -1.0, 0.0]), [1.0, 1.0, 0.0]) == 2.0


@pytest.mark.parametrize("where", [0, 1, 2])
@pytest.mark.parametrize("side", ["replayed", "recorded"])
def test_a_nan_in_any_place_on_either_side_never_matches(where, side):
    a, b = [1.0, 2.0, 3.0], [1.0, 2.0, 3.0]
    (a if side == "replayed" else b)[where] = NAN
    assert _diff(a, b) == INF
    a[(where + 1) % 3] += 5.0  # a larger difference elsewhere does not hide it
    assert _diff(a, b) == INF
