"""End-effector impedance control: f = K (x_d - x) - D xdot on a simulated point mass.

The plant is m xddot = f (+ an external force), integrated by semi-implicit Euler at dt = 1e-4 s on
simulated time only; its response is compared with the closed-form second-order response.
"""
import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from omnid.control.impedance import ImpedanceConfig, ImpedanceController, ImpedanceError
from omnid.errors import OmnidError

DT = 1e-4  # s
MASS = 2.0  # kg
HOME = np.array([0.0, 0.0, 0.420])  # m, the gimbal centre at home (delta_base)
STEP = np.array([0.006, 0.0, -0.008])  # m: a 1 cm step of the set point


def second_order(t, wn, zeta, e0, ed0):
    """Closed-form e(t) of e'' + 2 zeta wn e' + wn^2 e = 0, e(0) = e0, e'(0) = ed0 (per axis)."""
    t = np.asarray(t, dtype=float)[:, None]
    e0 = np.asarray(e0, dtype=float)[None, :]
    ed0 = np.asarray(ed0, dtype=float)[None, :]
    sigma = zeta * wn
    if abs(zeta - 1.0) < 1e-12:
        return (e0 + (ed0 + wn * e0) * t) * np.exp(-wn * t)
    if zeta < 1.0:
        wd = wn * math.sqrt(1.0 - zeta * zeta)
        return np.exp(-sigma * t) * (e0 * np.cos(wd * t) + (ed0 + sigma * e0) / wd * np.sin(wd * t))
    r1 = -sigma + wn * math.sqrt(zeta * zeta - 1.0)
    r2 = -sigma - wn * math.sqrt(zeta * zeta - 1.0)
    c1 = (ed0 - r2 * e0) / (r1 - r2)
    return c1 * np.exp(r1 * t) + (e0 - c1) * np.exp(r2 * t)


def simulate(controller, x0, duration, external=(0.0, 0.0, 0.0), t0=0.0, v0=(0.0, 0.0, 0.0)):
    """Semi-implicit Euler of MASS xddot = f + external; (t (n+1,), x (n+1, 3), f (n, 3))."""
    n = int(round(duration / DT))
    x = np.array(x0, dtype=float)
    v = np.array(v0, dtype=float)
    external = np.asarray(external, dtype=float)
    ts = t0 + DT * np.arange(n + 1)
    xs = np.empty((n + 1, 3))
    fs = np.empty((n, 3))
    xs[0] = x
    for i in range(n):
        f = controller.step(ts[i], x, v)
        fs[i] = f
        v = v + (f + external) / MASS * DT
        x = x + v * DT
        xs[i + 1] = x
    return ts, xs, fs


# -- the step response ---------------------------------------------------------------------------

@pytest.mark.parametrize("damping, regime", [
    (30.0, "under"),                       # zeta = 30 / (2 sqrt(300 * 2)) = 0.612
    (2.0 * math.sqrt(300.0 * MASS), "critical"),
    (120.0, "over"),                       # zeta = 2.449
])
def test_set_point_step_follows_the_closed_form_second_order_response(damping, regime):
    K, D = 300.0, damping
    wn = math.sqrt(K / MASS)
    zeta = D / (2.0 * math.sqrt(K * MASS))
    assert {"under": zeta < 1, "critical": abs(zeta - 1) < 1e-12, "over": zeta > 1}[regime]
    controller = ImpedanceController(ImpedanceConfig(stiffness=(K, K, K), damping=(D, D, D)))
    assert np.array_equal(controller.step(0.0, HOME, np.zeros(3)), np.zeros(3))  # captures HOME
    controller.set_point(HOME + STEP)
    ts, xs, fs = simulate(controller, HOME, 1.5)
    expected = (HOME + STEP) + second_order(ts, wn, zeta, -STEP, np.zeros(3))
    assert np.max(np.abs(xs - expected)) < 1e-4
    assert np.max(np.linalg.norm(fs, axis=1)) < controller.config.max_force  # linear throughout
    if regime == "under":  # it overshoots by exp(-pi zeta / sqrt(1 - zeta^2)) of the step
        overshoot = np.max(xs[:, 0] - HOME[0]) / STEP[0] - 1.0
        assert overshoot == pytest.approx(math.exp(-math.pi * zeta / math.sqrt(1 - zeta ** 2)),
                                          abs=1e-3)
    else:  # it does not overshoot
        assert np.max(xs[:, 0] - HOME[0]) <= STEP[0]


def test_the_steady_state_is_exactly_the_set_point():
    controller = ImpedanceController(x_d=HOME + STEP)
    # The equilibrium: at the set point and at rest the force is exactly zero.
    assert np.array_equal(controller.step(0.0, HOME + STEP, np.zeros(3)), np.zeros(3))
    controller.reset()
    ts, xs, fs = simulate(controller, HOME, 4.0)
    assert np.max(np.abs(xs[-1] - (HOME + STEP))) < 1e-12
    assert np.max(np.abs(fs[-1])) < 1e-9


def test_a_constant_external_force_gives_the_static_deflection_f_over_k():
    K = np.array([300.0, 500.0, 800.0])
    F = np.array([2.0, -1.5, 3.0])  # N pushing on the payload
    controller = ImpedanceController(ImpedanceConfig(stiffness=tuple(K)), x_d=HOME)
    # Algebraically: displaced by F / K and at rest, the spring balances F.
    np.testing.assert_allclose(controller.step(0.0, HOME + F / K, np.zeros(3)), -F, atol=1e-12)
    controller.reset()
    ts, xs, fs = simulate(controller, HOME, 4.0, external=F)
    np.testing.assert_allclose(xs[-1] - HOME, F / K, atol=1e-9)
    np.testing.assert_allclose(fs[-1], -F, atol=1e-6)


# -- the force limit -------------------------------------------------------------------------------

def test_force_limit_scales_the_force_down_and_keeps_its_direction():
    config = ImpedanceConfig(stiffness=(300.0, 600.0, 900.0), damping=(30.0, 30.0, 30.0),
                             max_force=40.0)
    controller = ImpedanceController(config, x_d=HOME + 0.1)
    xdot = np.array([0.2, -0.1, 0.05])
    raw = np.array(config.stiffness) * 0.1 - np.array(config.damping) * xdot
    assert np.linalg.norm(raw) > 40.0
    f = controller.step(0.0, HOME, xdot)
    assert np.linalg.norm(f) == pytest.approx(40.0, rel=1e-12)
    np.testing.assert_allclose(f / np.linalg.norm(f), raw / np.linalg.norm(raw), atol=1e-12)
    assert controller.saturated
    # Below the limit the force is the law itself, untouched.
    small = controller.step(0.1, HOME + 0.09, np.zeros(3))
    np.testing.assert_allclose(small, np.array(config.stiffness) * 0.01, rtol=1e-9)
    assert not controller.saturated


def test_force_limit_holds_through_a_large_step():
    controller = ImpedanceController(x_d=HOME + np.array([0.1, -0.1, 0.05]))
    ts, xs, fs = simulate(controller, HOME, 2.0)
    magnitudes = np.linalg.norm(fs, axis=1)
    assert magnitudes[0] == pytest.approx(40.0, rel=1e-12)  # 300 * 0.15 = 45 N asked for
    assert np.max(magnitudes) <= 40.0 * (1 + 1e-12)
    np.testing.assert_allclose(xs[-1], controller.x_d, atol=1e-6)


finite = st.floats(-10.0, 10.0)
vectors = st.tuples(finite, finite, finite)


@given(vectors, vectors, vectors)
def test_the_force_never_exceeds_the_limit_and_points_where_the_law_does(x_d, x, xdot):
    config = ImpedanceConfig()
    controller = ImpedanceController(config, x_d=x_d)
    f = controller.step(0.0, x, xdot)
    raw = (np.array(config.stiffness) * (np.array(x_d) - np.array(x))
           - np.array(config.damping) * np.array(xdot))
    assert np.linalg.norm(f) <= config.max_force * (1 + 1e-12)
    if np.linalg.norm(raw) > config.max_force:
        np.testing.assert_allclose(f, raw * (config.max_force / np.linalg.norm(raw)), rtol=1e-12,
                                   atol=1e-12)
    else:
        assert np.array_equal(f, raw)


# -- switching in, set points, reset -------------------------------------------------------------------

def test_switching_in_is_bumpless_the_first_position_becomes_the_set_point():
    controller = ImpedanceController()
    assert controller.x_d is None
    x0 = np.array([0.01, -0.02, 0.43])
    f = controller.step(5.0, x0, np.zeros(3))
    assert np.array_equal(f, np.zeros(3))
    assert np.array_equal(controller.x_d, x0)
    # Afterwards the spring pulls back to where it switched in.
    f = controller.step(5.01, x0 + np.array([0.001, 0.0, -0.002]), np.zeros(3))
    np.testing.assert_allclose(f, [-0.3, 0.0, 0.6], atol=1e-12)


def test_switching_in_while_moving_gives_only_the_damper():
    controller = ImpedanceController()
    xdot = np.array([0.1, 0.0, -0.05])
    f = controller.step(0.0, HOME, xdot)
    assert np.array_equal(f, -np.array(controller.config.damping) * xdot)


def test_a_set_point_given_before_the_first_step_is_kept():
    controller = ImpedanceController()
    controller.set_point(HOME)
    f = controller.step(0.0, HOME - np.array([0.0, 0.0, 0.01]), np.zeros(3))
    np.testing.assert_allclose(f, [0.0, 0.0, 3.0], atol=1e-12)
    assert np.array_equal(controller.x_d, HOME)


def test_reset_returns_to_the_constructed_state():
    captured = ImpedanceController()
    captured.step(0.0, HOME, np.zeros(3))
    captured.step(0.1, HOME + 0.01, np.ones(3))
    captured.reset()
    assert captured.x_d is None and captured.last_t is None and not captured.saturated
    assert np.array_equal(captured.force, np.zeros(3))
    given_x_d = ImpedanceController(x_d=HOME)
    given_x_d.set_point(HOME + 0.05)
    given_x_d.step(1.0, HOME, np.zeros(3))
    given_x_d.reset()
    assert np.array_equal(given_x_d.x_d, HOME)
    given_x_d.step(0.0, HOME, np.zeros(3))  # time may start again after a reset


def test_state_arrays_are_not_aliased_to_the_callers():
    x_d = HOME.copy()
    controller = ImpedanceController(x_d=x_d)
    x_d[0] = 1.0
    assert controller.x_d[0] == 0.0
    with pytest.raises(ValueError):
        controller.x_d[0] = 1.0  # read-only: move it with set_point()
    f = controller.step(0.0, HOME + 0.01, np.zeros(3))
    f[0] = 99.0
    assert controller.force[0] != 99.0


# -- determinism -------------------------------------------------------------------------------------

def test_same_inputs_give_bit_identical_outputs():
    rng = np.random.RandomState(7)
    inputs = [(0.001 * i, HOME + 0.05 * rng.randn(3), 0.5 * rng.randn(3)) for i in range(200)]

    def run(controller):
        return b"".join(controller.step(t, x, v).tobytes() for t, x, v in inputs)

    config = ImpedanceConfig(stiffness=(250.0, 310.0, 420.0), damping=(12.0, 30.0, 41.0))
    first = ImpedanceController(config)
    a = run(first)
    b = run(ImpedanceController(config))
    first.reset()
    c = run(first)
    assert a == b == c


# -- bad input ----------------------------------------------------------------------------------------

@pytest.mark.parametrize("kwargs, message", [
    ({"stiffness": (300, -1, 300)},
     r"ImpedanceConfig\.stiffness: expected 3 positive numbers, got \(300, -1, 300\)"),
    ({"stiffness": (300, 300)}, r"ImpedanceConfig\.stiffness: expected 3 positive numbers"),
    ({"stiffness": 300.0}, r"ImpedanceConfig\.stiffness: expected 3 positive numbers"),
    ({"stiffness": (0, 300, 300)}, r"ImpedanceConfig\.stiffness: expected 3 positive numbers"),
    ({"stiffness": "abc"}, r"ImpedanceConfig\.stiffness: expected 3 positive numbers"),
    ({"stiffness": (300, float("nan"), 300)}, r"ImpedanceConfig\.stiffness: expected 3 positive"),
    ({"damping": (30, 30, -0.1)}, r"ImpedanceConfig\.damping: expected 3 non-negative numbers"),
    ({"damping": (30, True, 30)}, r"ImpedanceConfig\.damping: expected 3 non-negative numbers"),
    ({"damping": (30, 30, float("inf"))}, r"ImpedanceConfig\.damping: expected 3 non-negative"),
    ({"max_force": 0.0}, r"ImpedanceConfig\.max_force: expected a positive number, got 0\.0"),
    ({"max_force": float("inf")}, r"ImpedanceConfig\.max_force: expected a positive number"),
    ({"max_force": "40"}, r"ImpedanceConfig\.max_force: expected a positive number"),
])
def test_bad_configs_are_refused_naming_the_field(kwargs, message):
    with pytest.raises(ImpedanceError, match=message):
        ImpedanceConfig(**kwargs)


def test_config_is_frozen_normalised_and_zero_damping_allowed():
    assert issubclass(ImpedanceError, OmnidError)
    config = ImpedanceConfig(stiffness=[100, 200, 300], damping=np.zeros(3), max_force=10)
    assert config.stiffness == (100.0, 200.0, 300.0) and config.damping == (0.0, 0.0, 0.0)
    assert all(type(v) is float for v in config.stiffness + config.damping + (config.max_force,))
    assert ImpedanceConfig() == ImpedanceConfig(stiffness=(300, 300, 300), damping=(30, 30, 30),
                                                max_force=40)
    with pytest.raises(dataclasses.FrozenInstanceError):
        config.max_force = 20.0


@pytest.mark.parametrize("call, message", [
    (lambda c: c.set_point([0.0, 0.0]), r"ImpedanceController\.x_d: expected 3 finite numbers"),
    (lambda c: c.set_point([0.0, float("nan"), 0.4]), r"ImpedanceController\.x_d: expected 3"),
    (lambda c: c.step(0.0, [0.0, 0.0, "a"], np.zeros(3)), r"ImpedanceController\.step x: "),
    (lambda c: c.step(0.0, HOME, np.zeros(4)), r"ImpedanceController\.step xdot: expected 3"),
    (lambda c: c.step(float("nan"), HOME, np.zeros(3)),
     r"ImpedanceController\.step t: expected a finite time in s, got nan"),
    (lambda c: c.step(None, HOME, np.zeros(3)), r"ImpedanceController\.step t: expected a finite"),
])
def test_bad_set_points_and_measurements_are_refused(call, message):
    with pytest.raises(ImpedanceError, match=message):
        call(ImpedanceController())


def test_time_going_back_is_refused_and_the_state_is_unchanged():
    controller = ImpedanceController(x_d=HOME)
    f = controller.step(1.0, HOME + 0.01, np.zeros(3))
    with pytest.raises(ImpedanceError, match=r"step t: expected non-decreasing time, got 0\.5 s "
                                             r"after 1\.0 s"):
        controller.step(0.5, HOME, np.zeros(3))
    assert controller.last_t == 1.0 and np.array_equal(controller.force, f)
    controller.step(1.0, HOME, np.zeros(3))  # the same time again is fine


def test_bad_constructor_arguments_are_refused():
    with pytest.raises(ImpedanceError, match=r"ImpedanceController\.config: expected an "
                                             r"ImpedanceConfig"):
        ImpedanceController({"stiffness": (1, 2, 3)})
    with pytest.raises(ImpedanceError, match=r"ImpedanceController\.x_d"):
        ImpedanceController(x_d=[1.0, 2.0])
