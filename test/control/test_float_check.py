"""The float's start-up weight check (omnid.control.float_check), on numbers worked by hand."""
import pytest

from omnid.control.arm_config import ArmControlConfig
from omnid.control.float_check import weight_check

CFG = ArmControlConfig()  # mass_tolerance 5 %, weight_sensing 1.8 N, weight_friction 1.0 N
W = 150.0  # N: the file's weight; this robot's share of it 50 N, straight up


def test_a_load_within_the_allowance_gives_the_weight_this_robot_sees():
    # allowed = 0.05 x 50 + 1.8 + 1.0 = 5.3 N; measured 51 N: 1 N over the share
    check = weight_check(CFG, "r1", (0.0, 0.0, 50.0), W, (0.2, 0.0, 51.0), None, 3)
    assert check.refusal == ""
    # 2.8 N of sensing and friction is more than 5 % of 50 N: checked to 5.3 / 50 = +-11 %
    assert "checked to +-11 %" in check.note
    assert check.weight == pytest.approx(51.0 * W / 50.0)
    assert check.share == pytest.approx((0.0, 0.0, 51.0))
    assert check.f_const == pytest.approx((0.2, 0.0, 0.0))  # what the statics does not predict


def test_a_share_large_enough_is_checked_to_the_mass_tolerance_without_a_note():
    # 100 N: 5 % is 5 N, more than the 2.8 N; allowed 7.8 N
    check = weight_check(CFG, "r1", (0.0, 0.0, 100.0), W, (0.0, 0.0, 107.7), None, 3)
    assert check.refusal == "" and check.note == ""
    assert "7.8 N allowed" in weight_check(CFG, "r1", (0.0, 0.0, 100.0), W, (0.0, 0.0, 107.9),
                                           None, 3).refusal


def test_a_load_beyond_it_is_refused_with_the_numbers():
    check = weight_check(CFG, "r1", (0.0, 0.0, 50.0), W, (0.0, 0.0, 55.4), None, 3)
    assert check.refusal.startswith("float refused: r1 carries 55.4 N against its share of 50.0 N")
    assert "+5.4 N, beyond the 5.3 N allowed" in check.refusal


def test_the_stroke_s_measured_friction_and_a_fourth_grasp_widen_it():
    cfg = ArmControlConfig(weight_indeterminate=2.0)
    # measured band 0.4 N, 4 grasps: allowed = 2.5 + 1.8 + 0.4 + 2.0 = 6.7 N
    assert weight_check(cfg, "r1", (0.0, 0.0, 50.0), W, (0.0, 0.0, 56.6), 0.4, 4).refusal == ""
    refused = weight_check(cfg, "r1", (0.0, 0.0, 50.0), W, (0.0, 0.0, 56.8), 0.4, 4).refusal
    assert "6.7 N allowed" in refused and "measured" in refused and "4 grasps" in refused


def test_a_small_share_is_checked_to_what_the_sensing_allows_and_says_so():
    # share 10 N: 5 % is 0.5 N, less than the 2.8 N sensing + friction: checked to +-33 %
    check = weight_check(CFG, "r2", (0.0, 0.0, 10.0), W, (0.0, 0.0, 11.0), None, 3)
    assert check.refusal == "" and "checked to +-33 %" in check.note
    assert "~0" in weight_check(CFG, "r2", (0.0, 0.0, 0.1), W, (0.0, 0.0, 0.1), None, 3).refusal
