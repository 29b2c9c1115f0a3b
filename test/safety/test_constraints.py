"""The constraint stack on the PVC assembly's numbers (15.6 kg, three arms): scalings, the damping
they ask for within the force headroom, the steady speed of a push, the stop on an excess."""
import math

import pytest

from omnid.safety.constraints import ConstraintError, ConstraintStack, SpeedLimits

MASS = 15.6  # kg, the PVC assembly's file
HEADROOM = 23.0  # N an arm has left after carrying a third of it (74 N capacity less 51 N)
FULL = SpeedLimits(damping_share=1.0)  # the damping may spend the whole headroom


def test_a_smaller_share_keeps_part_of_the_headroom_for_the_support():
    s = ConstraintStack(MASS, SpeedLimits(damping_share=0.5))
    at = s.step(0.0, (0.25, 0.0, 0.0), HEADROOM)
    assert at.damping * 0.25 == pytest.approx(0.5 * HEADROOM)
    assert s.steady_speed(0.6 * HEADROOM + 0.1, HEADROOM) == math.inf  # 1.2 x half of it
    assert SpeedLimits().damping_share == 1.0  # by default all of it


def test_below_the_onset_nothing_scales_and_no_damping_is_added():
    s = ConstraintStack(MASS, FULL)
    v = s.step(0.0, (0.1, 0.1, 0.0), HEADROOM)  # 0.141 m/s < 0.6 x 0.25
    assert v.scaling == 1.0 and v.damping == 0.0 and v.active() == [] and v.stop == ""
    assert [c.name for c in v.constraints] == ["velocity", "kinetic_energy"]
    assert v.constraints[1].value == pytest.approx(0.5 * MASS * 0.02)  # E = 1/2 m v^2


def test_the_velocity_constraint_binds_for_the_payloads_own_energy_bound():
    s = ConstraintStack(MASS, FULL)
    assert s.max_energy == pytest.approx(0.5 * MASS * 0.25 ** 2)  # 0.4875 J
    v = s.step(0.0, (0.2, 0.0, 0.0), HEADROOM)
    vel, energy = v.constraints
    assert vel.scaling == pytest.approx(0.5)                 # (0.25 - 0.2) / (0.25 - 0.15)
    assert energy.scaling == pytest.approx((0.0625 - 0.04) / (0.0625 * 0.64))  # 0.5625
    assert v.scaling == vel.scaling
    assert v.damping == pytest.approx(0.5 * HEADROOM / 0.25)  # 46 N s/m


def test_a_lower_energy_bound_binds_first_and_is_reported_with_its_value():
    s = ConstraintStack(MASS, SpeedLimits(max_energy=0.2, damping_share=1.0))
    v = s.step(0.0, (0.0, 0.15, 0.0), HEADROOM)  # E = 0.1755 J, within 0.36 x 0.2 .. 0.2
    assert v.scaling == v.constraints[1].scaling == pytest.approx((0.2 - 0.1755) / (0.2 * 0.64))
    assert [c.name for c in v.active()] == ["kinetic_energy"]


def test_damping_rises_with_speed_and_at_the_limit_spends_exactly_the_headroom():
    s = ConstraintStack(MASS, FULL)
    speeds = [0.10 + 0.01 * i for i in range(20)]
    b = [s.step(0.0, (v, 0.0, 0.0), HEADROOM).damping for v in speeds]
    assert all(b2 >= b1 for b1, b2 in zip(b, b[1:])) and b[-1] > b[0]
    at = s.step(0.0, (0.25, 0.0, 0.0), HEADROOM)
    assert at.scaling == 0.0 and at.damping * 0.25 == pytest.approx(HEADROOM)
    assert s.step(0.0, (0.25, 0.0, 0.0), -5.0).damping == 0.0  # no headroom: no damping


def test_steady_speed_of_a_push_solves_force_equals_damping_times_speed():
    s = ConstraintStack(MASS, FULL)
    # per arm, a third of the push: F = (v - 0.15) / 0.1 x (23 / 0.25) x v
    for push, want in ((5.0, 0.1801), (10.0, 0.2034)):
        a, b = 920.0, -138.0
        closed = (-b + math.sqrt(b * b + 4 * a * push)) / (2 * a)
        assert closed == pytest.approx(want, abs=1e-4)
        assert s.steady_speed(push, HEADROOM) == pytest.approx(closed, abs=1e-9)
    # beyond the headroom at the stop's bound (1.2 x 23 N): no steady speed holds it
    assert s.steady_speed(1.2 * HEADROOM + 0.1, HEADROOM) == math.inf


def test_an_excess_that_lasts_without_coming_down_is_a_stop_a_brief_one_is_not():
    s = ConstraintStack(MASS, FULL)  # the bound: 0.25 x 1.2 = 0.30 m/s, for 0.1 s
    assert s.limits.stop_after == 0.1
    assert s.step(0.0, (0.31, 0.0, 0.0), HEADROOM).stop == ""
    assert s.step(0.05, (0.31, 0.0, 0.0), HEADROOM).stop == ""
    assert s.step(0.08, (0.2, 0.0, 0.0), HEADROOM).stop == ""   # back under: the clock restarts
    assert s.step(0.1, (0.31, 0.0, 0.0), HEADROOM).stop == ""
    assert s.step(0.19, (0.33, 0.0, 0.0), HEADROOM).stop == ""
    stop = s.step(0.2, (0.33, 0.0, 0.0), HEADROOM).stop
    assert stop.startswith("payload speed 0.33 m/s beyond 0.30 m/s (the 0.25 m/s limit + 20 %) "
                           "for 0.10 s")


def test_an_excess_coming_down_is_the_damping_holding_it_off_not_a_stop():
    s = ConstraintStack(MASS, FULL)
    # over the bound for 0.3 s, but from its 0.34 m/s peak falling: each 1 cm/s fall restarts it
    speeds = [0.32, 0.34, 0.329, 0.323, 0.318, 0.312, 0.307, 0.301]
    for k, v in enumerate(speeds):
        assert s.step(0.05 * k, (v, 0.0, 0.0), HEADROOM).stop == "", k
    # a plateau does not come down: a stop 0.1 s on
    s = ConstraintStack(MASS, FULL)
    assert [s.step(0.05 * k, (0.32, 0.0, 0.0), HEADROOM).stop != "" for k in range(4)] == \
        [False, False, True, True]


@pytest.mark.parametrize("kw", [{"max_speed": 0.0}, {"onset": 1.0}, {"max_energy": -1.0},
                                {"damping_share": 0.0}, {"stop_margin": -0.1}])
def test_bad_limits_are_refused(kw):
    with pytest.raises(ConstraintError):
        SpeedLimits(**kw)
    with pytest.raises(ConstraintError):
        ConstraintStack(0.0)


def test_a_rippling_excess_is_still_a_stop_within_five_stop_afters():
    # twice the limit with a 6 mm/s ripple at 50 Hz: it comes down 1 cm/s from a peak over and
    # over, but it never goes under the bound: a stop once 5 x 0.1 s over it in a row
    s = ConstraintStack(MASS, FULL)
    stops = [s.step(0.01 * k, (0.5 + (0.006 if k % 2 else -0.006) + (0.012 if k % 4 == 1
                                                                      else 0.0), 0.0, 0.0),
                    HEADROOM).stop for k in range(80)]
    first = next(k for k, why in enumerate(stops) if why)
    assert first == 50  # 0.5 s over the bound


def test_a_state_that_is_not_finite_is_refused():
    s = ConstraintStack(MASS)
    with pytest.raises(ValueError, match="constraint stack state"):
        s.restore({"over_since": float("nan"), "peak": 0.3, "first_over": 0.0})
    with pytest.raises(ValueError, match="both or neither"):
        s.restore({"over_since": 1.0, "peak": 0.3, "first_over": None})
    with pytest.raises(ConstraintError):
        SpeedLimits(stop_after=float("inf"))


def test_the_damping_is_capped_per_kg_carried_so_its_loop_stays_stable():
    # vertically an arm has hundreds of N of headroom: headroom / v_max alone gave ~1600 N s/m
    # over a 19 kg team (80/s), which overshoots through the 10 ms tick and the 20 ms velocity
    # filter; damping_rate 15/s caps it at 15 m
    s = ConstraintStack(MASS, SpeedLimits(damping_rate=15.0))
    assert s.b_max(400.0, carried=6.0) == pytest.approx(90.0)
    assert s.b_max(10.0, carried=6.0) == pytest.approx(10.0 / s.limits.max_speed)  # headroom binds
    v = s.limits.max_speed
    assert s.step(0.0, (0.0, 0.0, v), 400.0, carried=6.0).damping == pytest.approx(90.0)
    # uncapped by default (the law before): the headroom alone
    assert ConstraintStack(MASS).b_max(400.0, carried=6.0) == pytest.approx(400.0 / v)
    # a steady push against the cap: F = b(v) v with b_max = 90 N s/m
    want = s.steady_speed(20.0, 400.0, carried=6.0)
    lo = s.limits.onset * v
    assert (want - lo) / (v - lo) * 90.0 * want == pytest.approx(20.0, rel=1e-6)
    with pytest.raises(ConstraintError, match="damping_rate"):
        SpeedLimits(damping_rate=-1.0)
