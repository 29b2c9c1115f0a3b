"""The float's vertical settle damping (omnid.control.settle): a payload left coasting up or down
comes to rest; a hand guiding it feels only the low rate.

A point mass M carried by n robots (M/n each), each applying the settle force to the same
vertical velocity at 100 Hz (the controller's tick), integrated exactly per tick.
"""
import math

import pytest

from omnid.control.settle import Settle, SettleConfig, SettleError

ON = SettleConfig(enabled=True)
DT = 0.01


def _coast(v0, mass=19.0, robots=3, seconds=2.0, human=0.0, config=ON):
    """(times, velocities, positions) of a mass given v0 and left to the team's settle force
    (plus a steady ``human`` N)."""
    settles = [Settle(config) for _ in range(robots)]
    t, v, z = 0.0, v0, 0.0
    out = []
    for _ in range(int(round(seconds / DT))):
        f = sum(s.step(t, v, mass / robots)[0] for s in settles) + human
        a = f / mass
        z += v * DT + 0.5 * a * DT * DT
        v += a * DT
        t += DT
        out.append((t, v, z))
    return out


@pytest.mark.parametrize("v0", [0.25, -0.25, 0.15, -0.13])
def test_a_payload_let_go_moving_vertically_is_at_rest_within_1_s(v0):
    trace = _coast(v0)
    late = [v for t, v, _ in trace if t >= 1.0]
    assert max(abs(v) for v in late) < 0.002  # at rest: under rest_speed
    # the distance it travels is about v0 over the high rate (10/s), never more than the low
    # rate's v0 / 1 s: measured 28 mm from 0.25 m/s
    travel = abs(trace[-1][2])
    assert travel < abs(v0) / ON.rate_high * 1.5
    assert all(math.copysign(1.0, z) == math.copysign(1.0, v0) for _, _, z in trace[5:])  # no rebound


def test_a_slow_motion_let_go_slows_at_the_low_rate_only():
    # under trigger_speed (a lift at walking speeds): the paper's float but for rate_low, so a
    # payload left at 0.1 m/s travels v0 / rate_low = 0.2 m before it rests (in 12 s: 95 %)
    trace = _coast(0.1, seconds=12.0)
    assert trace[-1][2] == pytest.approx(0.1 / ON.rate_low, rel=0.06)
    assert all(v > 0 for _, v, _ in trace)


def test_a_steady_lift_costs_only_the_low_rate():
    # a hand holding 0.1 m/s: the force it needs is M rate_low v = 0.95 N for 19 kg
    settles = [Settle(ON) for _ in range(3)]
    forces = [sum(s.step(0.01 * k, 0.1, 19.0 / 3)[0] for s in settles) for k in range(100)]
    assert forces[-1] == pytest.approx(-19.0 * ON.rate_low * 0.1, rel=1e-9)
    assert all(s.scaling == 0.0 for s in settles)


def test_a_push_along_the_motion_keeps_the_low_damping():
    settles = Settle(ON)
    for k in range(50):  # accelerating upward at 0.5 m/s^2
        settles.step(0.01 * k, 0.005 * k + 0.01, 6.0)
    assert settles.scaling == 0.0 and settles.state.accel == pytest.approx(0.5, rel=0.05)


def test_slowing_on_its_own_engages_the_high_damping():
    s = Settle(ON)
    v = 0.2
    for k in range(30):  # slowing at the low rate: a coast with nobody pushing
        s.step(0.01 * k, v, 6.0)
        v *= math.exp(-ON.rate_low * 0.01)
    force, scaling = s.step(0.30, v, 6.0)
    assert scaling == 1.0 and force == pytest.approx(-6.0 * ON.rate_high * v, rel=1e-9)


def test_at_rest_it_adds_nothing_but_the_low_rate():
    s = Settle(ON)
    assert s.step(0.0, 0.001, 6.0) == (pytest.approx(-6.0 * ON.rate_low * 0.001), 0.0)


def test_snapshot_restores_the_same_forces():
    a, b = Settle(ON), Settle(ON)
    for k in range(10):
        a.step(0.01 * k, 0.2 - 0.01 * k, 6.0)
    b.restore(a.snapshot())
    assert [a.step(0.1 + 0.01 * k, 0.1, 6.0) for k in range(5)] == \
        [b.step(0.1 + 0.01 * k, 0.1, 6.0) for k in range(5)]
    with pytest.raises(ValueError, match="settle state"):
        b.restore({"t": 0.0, "v": "x", "accel": 0.0})


@pytest.mark.parametrize("bad", [{"rate_low": 0.0}, {"rate_high": 0.4}, {"accel_filter": math.nan},
                                 {"rest_speed": -1.0}, {"rate_low": math.inf}])
def test_bad_settle_keys_are_refused_naming_the_key(bad):
    key = next(iter(bad))
    with pytest.raises(SettleError, match="^%s: expected" % key):
        SettleConfig(**bad)


@pytest.mark.parametrize("v", [0.0, 5e-324, -1e-310, 1e-300])
def test_a_velocity_at_or_near_zero_is_at_rest_not_a_division(v):
    s = Settle(ON)
    s.step(0.0, 0.2, 6.0)
    force, scaling = s.step(0.01, v, 6.0)
    assert scaling == 0.0 and math.isfinite(force) and abs(force) < 1e-6
