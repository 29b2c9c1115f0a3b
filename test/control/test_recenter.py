"""Tests for omnid.control.recenter: the payload-float-mode recentering controller and the shared
twist limiter."""
import dataclasses
import json
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from omnid.control.checks import ControlConfigError, ControlInputError
from omnid.control.recenter import RecenterConfig, Recenterer, TwistLimits, limit_twist
from omnid.control.types import Twist2D
from omnid.errors import OmnidError
from omnid.model.mecanum import Pose2D, wrap_angle

DT = 0.01  # s, the 100 Hz loop
CFG = RecenterConfig()
REL = 1e-9  # rounding slack on the limit checks


# -- a kinematic base holding a world-fixed wrist -------------------------------------------------

def advance(pose: Pose2D, twist: Twist2D, dt: float) -> Pose2D:
    """The pose after dt s of the constant body twist: the exact SE(2) arc."""
    dx, dy, dth = twist.v_x * dt, twist.v_y * dt, twist.omega_z * dt
    if abs(dth) < 1e-9:
        a, b = 1.0 - dth * dth / 6.0, dth / 2.0
    else:
        a, b = math.sin(dth) / dth, (1.0 - math.cos(dth)) / dth
    bx, by = a * dx - b * dy, b * dx + a * dy
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    return Pose2D(pose.x + c * bx - s * by, pose.y + s * bx + c * by, wrap_angle(pose.yaw + dth))


class Scene:
    """A base at ``pose`` and a wrist held still in the world by the human; the Delta mounted at
    base_link's origin with yaw ``mount`` in base_link."""

    def __init__(self, x0: float, y0: float, a0: float, mount: float = 0.0,
                 pose: Pose2D = Pose2D(0.3, -0.2, 0.4)) -> None:
        self.pose, self.mount = pose, mount
        yaw = pose.yaw + mount  # delta_base's yaw in the world
        c, s = math.cos(yaw), math.sin(yaw)
        self.wrist = (pose.x + c * x0 - s * y0, pose.y + s * x0 + c * y0)
        self.wrist_yaw = yaw + a0
        self.direction = (c * x0 - s * y0, s * x0 + c * y0)  # initial offset, world axes

    def offset_world(self):
        return self.wrist[0] - self.pose.x, self.wrist[1] - self.pose.y

    def measure(self):
        """(x, y) in delta_base axes and alpha_z, as the arm would report them."""
        ex, ey = self.offset_world()
        yaw = self.pose.yaw + self.mount
        c, s = math.cos(yaw), math.sin(yaw)
        return c * ex + s * ey, -s * ex + c * ey, wrap_angle(self.wrist_yaw - yaw)


def check_limits(previous: Twist2D, cmd: Twist2D, dt: float, limits) -> None:
    assert math.hypot(cmd.v_x, cmd.v_y) <= limits.v_max * (1 + REL)
    assert abs(cmd.omega_z) <= limits.omega_max * (1 + REL)
    dv = math.hypot(cmd.v_x - previous.v_x, cmd.v_y - previous.v_y)
    assert dv <= limits.a_max * max(dt, 0.0) * (1 + REL) + 1e-15
    assert abs(cmd.omega_z - previous.omega_z) <= limits.alpha_max * max(dt, 0.0) * (1 + REL) \
        + 1e-15


def simulate(scene: Scene, seconds: float, config: RecenterConfig = CFG, lag: float = 0.0):
    """Run the loop at 100 Hz; the base does the commanded twist (through a first-order lag of
    ``lag`` s if > 0).  Returns the per-tick log [(t, x, y, alpha_z, command, along)], along:
    the wrist's world offset from the base projected on the initial offset's direction."""
    ctl = Recenterer(config)
    previous = Twist2D()
    actual = Twist2D()
    log = []
    d = scene.direction
    n = math.hypot(*d) or 1.0
    for k in range(int(round(seconds / DT)) + 1):
        t = k * DT
        x, y, a = scene.measure()
        ex, ey = scene.offset_world()
        cmd = ctl.step(t, x, y, a, scene.mount)
        check_limits(previous, cmd, DT if k else 0.0, ctl.limits)
        previous = cmd
        log.append((t, x, y, a, cmd, (ex * d[0] + ey * d[1]) / n))
        if lag > 0.0:
            b = DT / (lag + DT)
            actual = Twist2D(actual.v_x + b * (cmd.v_x - actual.v_x),
                             actual.v_y + b * (cmd.v_y - actual.v_y),
                             actual.omega_z + b * (cmd.omega_z - actual.omega_z))
        else:
            actual = cmd
        scene.pose = advance(scene.pose, actual, DT)
    return log


# -- configuration --------------------------------------------------------------------------------

def test_defaults_are_the_papers_robot():
    assert (CFG.kp_xy, CFG.kd_xy, CFG.kp_yaw, CFG.kd_yaw) == (1.5, 0.1, 1.0, 0.05)
    assert (CFG.v_max, CFG.omega_max, CFG.a_max, CFG.alpha_max) == (0.5, 1.0, 1.0, 2.0)
    assert CFG.dead_zone_radius == 0.005
    assert CFG.dead_zone_yaw == pytest.approx(math.radians(1.0))
    assert CFG.limits == TwistLimits(0.5, 1.0, 1.0, 2.0)


def test_error_classes():
    assert issubclass(ControlConfigError, OmnidError)
    assert issubclass(ControlConfigError, ValueError)
    assert issubclass(ControlInputError, OmnidError)


def test_bad_gain_named_in_the_message():
    with pytest.raises(ControlConfigError,
                       match=r"^RecenterConfig\.kp_xy: expected a positive number, got -1$"):
        RecenterConfig(kp_xy=-1)


@pytest.mark.parametrize("field", ["kp_xy", "kp_yaw", "v_max", "omega_max", "a_max",
                                   "alpha_max"])
@pytest.mark.parametrize("value", [0, -1.0, float("nan"), float("inf"), "1", None, True])
def test_positive_fields_rejected(field, value):
    with pytest.raises(ControlConfigError) as info:
        RecenterConfig(**{field: value})
    assert str(info.value) == "RecenterConfig.%s: expected a positive number, got %r" % (field,
                                                                                          value)


@pytest.mark.parametrize("field", ["kd_xy", "kd_yaw", "derivative_time_constant",
                                   "dead_zone_radius", "dead_zone_yaw"])
@pytest.mark.parametrize("value", [-0.001, float("nan"), "x"])
def test_non_negative_fields_rejected(field, value):
    with pytest.raises(ControlConfigError) as info:
        RecenterConfig(**{field: value})
    assert str(info.value) == "RecenterConfig.%s: expected a non-negative number, got %r" % (
        field, value)


def test_zero_allowed_where_it_makes_sense_and_numbers_become_floats():
    cfg = RecenterConfig(kd_xy=0, kd_yaw=0, derivative_time_constant=0, dead_zone_radius=0,
                         dead_zone_yaw=np.float32(0.0), kp_xy=np.int64(2))
    assert type(cfg.kp_xy) is float and cfg.kp_xy == 2.0 and type(cfg.dead_zone_yaw) is float


def test_dead_zone_yaw_below_pi():
    with pytest.raises(ControlConfigError, match=r"^RecenterConfig\.dead_zone_yaw: expected a number < pi"):
        RecenterConfig(dead_zone_yaw=math.pi)


def test_config_is_frozen_and_controller_wants_one():
    with pytest.raises(Exception):
        CFG.kp_xy = 2.0
    with pytest.raises(ControlConfigError, match="expected a RecenterConfig"):
        Recenterer({"kp_xy": 1.0})


def test_twist_limits_validated():
    with pytest.raises(ControlConfigError,
                       match=r"^TwistLimits\.a_max: expected a positive number, got 0$"):
        TwistLimits(a_max=0)


# -- the limiter ----------------------------------------------------------------------------------

LIM = TwistLimits(v_max=0.5, omega_max=1.0, a_max=1.0, alpha_max=2.0)


def test_speed_scaled_keeping_direction():
    out = limit_twist(Twist2D(0.3, 0.4, 0.0), Twist2D(3.0, 4.0, 0.0), 10.0, LIM)
    assert (out.v_x, out.v_y) == pytest.approx((0.3, 0.4), abs=1e-15)
    assert limit_twist(Twist2D(), Twist2D(0.0, 0.0, -5.0), 10.0, LIM).omega_z == -1.0


def test_acceleration_limited_on_the_vector():
    out = limit_twist(Twist2D(0.1, 0.0, 0.0), Twist2D(0.1, 0.3, 0.0), DT, LIM)
    assert (out.v_x, out.v_y) == pytest.approx((0.1, 0.01), abs=1e-15)
    out = limit_twist(Twist2D(), Twist2D(0.3, 0.4, 0.0), DT, LIM)
    assert (out.v_x, out.v_y) == pytest.approx((0.006, 0.008), abs=1e-15)
    out = limit_twist(Twist2D(0.0, 0.0, 0.5), Twist2D(0.0, 0.0, -0.5), DT, LIM)
    assert out.omega_z == pytest.approx(0.48, abs=1e-15)


def test_reachable_desired_returned_exactly():
    desired = Twist2D(0.101, -0.05, 0.3)
    assert limit_twist(Twist2D(0.1, -0.05, 0.3), desired, DT, LIM) == desired


@pytest.mark.parametrize("dt", [0.0, -0.01, float("nan")])
def test_zero_length_step_outputs_previous(dt):
    previous = Twist2D(0.2, -0.1, 0.3)
    assert limit_twist(previous, Twist2D(-0.4, 0.2, -1.0), dt, LIM) is previous


component = st.floats(-3.0, 3.0, allow_nan=False)
twists = st.builds(Twist2D, component, component, component)


@given(twists, twists, st.floats(1e-4, 1.0))
def test_limiter_respects_every_bound(desired, raw_previous, dt):
    # A previous command within the speed limits (as any of the controllers' outputs is).
    previous = limit_twist(Twist2D(), raw_previous, 1e9, LIM)
    out = limit_twist(previous, desired, dt, LIM)
    check_limits(previous, out, dt, LIM)


# -- the control law ------------------------------------------------------------------------------

def settle(ctl: Recenterer, x: float, y: float, a: float, mount: float = 0.0,
           ticks: int = 400) -> Twist2D:
    """The command after ``ticks`` ticks of a constant measurement (the base not moving)."""
    out = Twist2D()
    for k in range(ticks):
        out = ctl.step(k * DT, x, y, a, mount)
    return out


def test_first_tick_outputs_the_previous_command():
    ctl = Recenterer()
    assert ctl.step(0.0, 0.2, 0.1, 0.3) == Twist2D()
    ctl.reset(Twist2D(0.1, 0.0, 0.2))
    assert ctl.step(5.0, 0.2, 0.1, 0.3) == Twist2D(0.1, 0.0, 0.2)
    assert ctl.rate == (0.0, 0.0, 0.0)  # no derivative on a first tick


def test_base_moves_toward_the_offset():
    out = settle(Recenterer(), 0.1, -0.05, 0.2)
    r = math.hypot(0.1, -0.05)
    k = CFG.kp_xy * (r - CFG.dead_zone_radius) / r
    assert (out.v_x, out.v_y) == pytest.approx((k * 0.1, k * -0.05), abs=1e-12)
    assert out.omega_z == pytest.approx(CFG.kp_yaw * (0.2 - CFG.dead_zone_yaw), abs=1e-12)
    out = settle(Recenterer(), -0.1, 0.0, -0.2)
    assert out.v_x < 0 and out.v_y == 0 and out.omega_z < 0


def test_mount_yaw_rotates_the_offset_into_base_link():
    out = settle(Recenterer(), 0.1, 0.0, 0.0, mount=math.pi / 2)
    assert out.v_x == pytest.approx(0.0, abs=1e-12)
    assert out.v_y == pytest.approx(CFG.kp_xy * (0.1 - CFG.dead_zone_radius), abs=1e-12)


def test_derivative_term_acts_on_a_moving_offset():
    cfg = RecenterConfig(derivative_time_constant=0.0, a_max=100.0, v_max=10.0)
    ctl = Recenterer(cfg)
    ctl.step(0.0, 0.1, 0.0, 0.0)
    out = ctl.step(DT, 0.101, 0.0, 0.0)  # the offset grows at 0.1 m/s
    assert out.v_x == pytest.approx(cfg.kp_xy * 0.096 + cfg.kd_xy * 0.1, abs=1e-12)
    # Filtered: a step in the rate is followed with the time constant.
    ctl = Recenterer(RecenterConfig(a_max=100.0, v_max=10.0))
    ctl.step(0.0, 0.1, 0.0, 0.0)
    ctl.step(DT, 0.101, 0.0, 0.0)
    beta = DT / (CFG.derivative_time_constant + DT)
    assert ctl.rate[0] == pytest.approx(beta * 0.1, abs=1e-12)


def test_yaw_derivative_wraps_at_pi():
    ctl = Recenterer(RecenterConfig(dead_zone_yaw=0.0, derivative_time_constant=0.0))
    ctl.step(0.0, 0.0, 0.0, math.pi - 0.001)
    ctl.step(DT, 0.0, 0.0, -math.pi + 0.001)  # turned +0.002 rad, not -2 pi
    assert ctl.rate[2] == pytest.approx(0.2, abs=1e-9)


# -- dead zone ------------------------------------------------------------------------------------

@pytest.mark.parametrize("x, y, a", [(0.0, 0.0, 0.0), (0.004, 0.0, 0.0), (-0.003, 0.0035, 0.017),
                                     (0.0, -0.005, -math.radians(1.0))])
def test_zero_output_inside_the_dead_zone(x, y, a):
    ctl = Recenterer()
    for k in range(200):
        assert ctl.step(k * DT, x, y, a) == Twist2D(0.0, 0.0, 0.0)


def test_zero_output_for_a_wrist_moving_inside_the_dead_zone():
    ctl = Recenterer()
    for k in range(500):
        t = k * DT
        cmd = ctl.step(t, 0.0034 * math.cos(3 * t), 0.0034 * math.sin(5 * t),
                       math.radians(0.9) * math.sin(7 * t))
        assert cmd == Twist2D(0.0, 0.0, 0.0)


def test_each_channel_has_its_own_dead_zone():
    out = settle(Recenterer(), 0.002, 0.0, 0.3)
    assert out.v_x == 0.0 and out.v_y == 0.0 and out.omega_z > 0
    out = settle(Recenterer(), 0.05, 0.0, 0.01)
    assert out.v_x > 0 and out.omega_z == 0.0


def test_output_continuous_at_the_dead_zone_edge():
    r0, a0 = CFG.dead_zone_radius, CFG.dead_zone_yaw
    radii = np.linspace(r0 - 1e-3, r0 + 1e-3, 41)
    speeds = []
    for r in radii:
        out = settle(Recenterer(), r * math.cos(0.7), r * math.sin(0.7), 0.0)
        speeds.append(math.hypot(out.v_x, out.v_y))
        assert speeds[-1] == pytest.approx(CFG.kp_xy * max(r - r0, 0.0), abs=1e-12)
    # Lipschitz with constant kp: no jump anywhere, in particular not at the edge.
    assert np.all(np.abs(np.diff(speeds)) <= CFG.kp_xy * np.diff(radii) * (1 + 1e-9) + 1e-15)
    just_out = settle(Recenterer(), r0 + 1e-9, 0.0, a0 + 1e-9)
    assert abs(just_out.v_x) < 2e-9 and abs(just_out.omega_z) < 2e-9


def test_no_chatter_for_a_wrist_dithering_across_the_edge():
    ctl = Recenterer()
    r0 = CFG.dead_zone_radius
    for k in range(400):
        sign = 1 if k % 2 else -1
        cmd = ctl.step(k * DT, r0 + sign * 1e-5, 0.0, 0.0)
        # rate of a +-10 um square wave at 50 Hz through the filter: a few hundredths of a mm/s
        assert abs(cmd.v_x) < 2e-4 and cmd.v_y == 0.0


# -- closed loop on a kinematic base --------------------------------------------------------------

CASES = [
    (0.1, 0.0, 0.0, 0.0),
    (0.12 / math.sqrt(2), 0.12 / math.sqrt(2), 0.0, 0.0),
    (0.0, 0.0, math.radians(20), 0.0),
    (-0.06, 0.09, math.radians(-20), 0.0),
    (0.1, -0.05, math.radians(20), 1.0),  # the Delta mounted turned by 1 rad
    (0.5, 0.3, math.radians(60), 0.0),  # large: saturates v_max
]


@pytest.mark.parametrize("lag", [0.0, 0.1])
@pytest.mark.parametrize("x0, y0, a0, mount", CASES)
def test_recentering_converges_without_overshoot(x0, y0, a0, mount, lag):
    scene = Scene(x0, y0, a0, mount)
    log = simulate(scene, 15.0, lag=lag)
    r0, th0 = CFG.dead_zone_radius, CFG.dead_zone_yaw
    # The smooth dead zone makes the command vanish at its edge, so the offset converges onto
    # the edge: "inside" here is within 0.1 mm / 0.1 mrad of it, reached within 12 s.
    inside = [math.hypot(e[1], e[2]) <= r0 + 1e-4 and abs(e[3]) <= th0 + 1e-4 for e in log]
    first = inside.index(True)
    assert log[first][0] <= 12.0
    assert all(inside[first:])
    t, x, y, a, cmd, _ = log[-1]
    assert math.hypot(x, y) <= r0 + 1e-6 and abs(a) <= th0 + 1e-6
    assert math.hypot(cmd.v_x, cmd.v_y) < 1e-5 and abs(cmd.omega_z) < 1e-5
    # No overshoot: the wrist stays on the side of the base it started on (along the initial
    # offset, world axes) to within 1 mm, and alpha_z keeps its sign to within 0.1 deg.
    if x0 or y0:
        assert min(e[5] for e in log) >= -1e-3
    if a0:
        assert min(math.copysign(1.0, a0) * e[3] for e in log) >= -math.radians(0.1)


def test_large_offset_runs_at_v_max():
    log = simulate(Scene(0.5, 0.3, 0.0), 3.0)
    assert max(math.hypot(e[4].v_x, e[4].v_y) for e in log) == pytest.approx(CFG.v_max, rel=1e-9)


def test_following_a_dragged_wrist():
    # The human walks the wrist away at 0.1 m/s: the base follows with a bounded lag.
    ctl = Recenterer()
    pose = Pose2D(0.0, 0.0, 0.0)
    for k in range(1001):
        t = k * DT
        wrist = (0.1 * t, 0.05 * t)
        x, y = wrist[0] - pose.x, wrist[1] - pose.y
        cmd = ctl.step(t, x, y, 0.0)
        pose = advance(pose, cmd, DT)
    # v = kp (|e| - r0) at the walking speed: the wrist trails by 0.112/1.5 m + 5 mm.
    assert math.hypot(x, y) == pytest.approx(math.hypot(0.1, 0.05) / CFG.kp_xy + 0.005, abs=1e-4)
    assert cmd.v_x == pytest.approx(0.1, abs=1e-3) and cmd.v_y == pytest.approx(0.05, abs=1e-3)


# -- purity ---------------------------------------------------------------------------------------

def _inputs(seed: int, n: int = 600):
    rng = np.random.RandomState(seed)
    t = 0.0
    out = []
    for _ in range(n):
        t += float(rng.choice([DT, DT, DT, 0.0, -0.02, 0.013]))  # repeats and a backwards jump
        out.append((t, float(rng.normal(0.0, 0.08)), float(rng.normal(0.0, 0.08)),
                    float(rng.uniform(-math.pi, math.pi)), float(rng.uniform(-1.0, 1.0))))
    return out


def test_deterministic_bit_identical():
    inputs = _inputs(1)
    a, b = Recenterer(), Recenterer()
    run_a = [a.step(*i) for i in inputs]
    run_b = [b.step(*i) for i in inputs]
    a.reset()
    run_c = [a.step(*i) for i in inputs]
    hexes = [tuple(float.hex(v) for v in (c.v_x, c.v_y, c.omega_z)) for c in run_a]
    assert hexes == [tuple(float.hex(v) for v in (c.v_x, c.v_y, c.omega_z)) for c in run_b]
    assert run_a == run_c and run_a[0] == Twist2D()


def test_every_command_within_limits_for_arbitrary_input():
    ctl = Recenterer()
    previous, t_prev = Twist2D(), None
    for i in _inputs(2):
        cmd = ctl.step(*i)
        dt = 0.0 if t_prev is None else i[0] - t_prev
        check_limits(previous, cmd, dt, ctl.limits)
        previous, t_prev = cmd, i[0]


def test_zero_length_tick_repeats_the_command_and_backwards_time_reanchors():
    ctl = Recenterer()
    for k in range(50):
        cmd = ctl.step(k * DT, 0.2, 0.0, 0.0)
    assert ctl.step(49 * DT, 0.3, 0.0, 0.0) == cmd  # dt = 0
    assert ctl.step(0.0, 0.3, 0.0, 0.0) == cmd  # the clock went back: dt < 0
    assert ctl.t_prev == 0.0
    assert ctl.step(DT, 0.3, 0.0, 0.0) != cmd  # and runs on from the new time


@pytest.mark.parametrize("args, name", [((float("nan"), 0.0, 0.0, 0.0), "t"),
                                        ((0.0, float("inf"), 0.0, 0.0), "x"),
                                        ((0.0, 0.0, None, 0.0), "y"),
                                        ((0.0, 0.0, 0.0, "0"), "alpha_z"),
                                        ((0.0, 0.0, 0.0, 0.0, float("nan")), "mount_yaw")])
def test_bad_measurement_refused_and_state_kept(args, name):
    ctl = Recenterer()
    ctl.step(0.0, 0.1, 0.0, 0.0)
    before = (ctl.t_prev, ctl.error_prev, ctl.rate, ctl.command)
    with pytest.raises(ControlInputError,
                       match=r"^Recenterer\.step: %s: expected a finite" % name):
        ctl.step(*args)
    assert (ctl.t_prev, ctl.error_prev, ctl.rate, ctl.command) == before


def test_reset_returns_to_the_initial_state():
    ctl = Recenterer()
    fresh = vars(Recenterer()).copy()
    for i in _inputs(3, 50):
        ctl.step(*i)
    ctl.reset()
    assert vars(ctl) == fresh


# -- the rest target: a wrist the base carries ----------------------------------------------------

REST8 = RecenterConfig(kp_xy=8.0, feedforward_lead_only=True, rest_speed=0.01, rest_yaw_rate=0.02,
                       rest_time=0.3, rest_release=0.003, rest_release_yaw=0.035)
"""config/omnid.yaml's rest targets with pvc_float's kp_xy (the schema's default is the paper's
law: no rest targets)."""

def _carried(config: RecenterConfig, seconds: float, offset=(0.0056, 0.0)):
    """The base's travel (m) and last command when the wrist moves with the base (the joints'
    friction carrying a weightless payload): the offset never changes; odometry = the command."""
    ctl = Recenterer(config)
    pose, cmd = Pose2D(0.0, 0.0, 0.0), Twist2D()
    for k in range(int(round(seconds / DT)) + 1):
        cmd = ctl.step(k * DT, offset[0], offset[1], 0.0, base_velocity=(cmd.v_x, cmd.v_y))
        pose = advance(pose, cmd, DT)
    return math.hypot(pose.x, pose.y), cmd


def test_the_papers_law_creeps_with_a_carried_wrist():
    # the cause, measured on the simulated team after a release: 0.6 mm beyond the 5 mm dead
    # zone, the base runs at kp_xy x 0.6 mm for as long as the friction carries the wrist
    paper = dataclasses.replace(REST8, rest_speed=0.0)
    travel, cmd = _carried(paper, 10.0)
    assert cmd.v_x == pytest.approx(8.0 * 0.0006, rel=1e-6)
    assert travel == pytest.approx(10.0 * 8.0 * 0.0006, rel=0.01)  # 48 mm in 10 s


def test_the_rest_target_stops_a_base_that_carries_its_wrist():
    cfg = REST8
    travel, cmd = _carried(cfg, 10.0)
    # rest_time of the paper's creep, then at most the offset's excess over the dead zone
    assert travel <= (cfg.rest_time + 0.02) * 8.0 * 0.0006 + 0.0006 + 1e-6  # 2.0 mm, not 48
    assert math.hypot(cmd.v_x, cmd.v_y) < 1e-4


def test_a_wrist_at_rest_engages_the_target_only_after_rest_time():
    ctl = Recenterer(REST8)
    for k in range(int(round(0.25 / DT))):
        ctl.step(k * DT, 0.0056, 0.0, 0.0, base_velocity=(0.0, 0.0))
    assert ctl.rest_target is None
    for k in range(25, 40):
        ctl.step(k * DT, 0.0056, 0.0, 0.0, base_velocity=(0.0, 0.0))
    assert ctl.rest_target == pytest.approx((0.0056, 0.0), abs=1e-4)
    assert ctl.rest_yaw == pytest.approx(0.0, abs=1e-9)
    # no odometry (base_velocity None), no rest target: the paper's law
    ctl.step(0.5, 0.0056, 0.0, 0.0)
    assert ctl.rest_target is None


def _walk(config: RecenterConfig, speed: float, seconds: float, rest_first: float = 1.0):
    """The human holds the wrist 6 mm off for rest_first s, then walks it along x at speed;
    the base does its command.  Returns the offsets (x) after the first second of the walk."""
    ctl = Recenterer(config)
    pose, cmd = Pose2D(0.0, 0.0, 0.0), Twist2D()
    offsets = []
    for k in range(int(round((rest_first + seconds) / DT)) + 1):
        t = k * DT
        wx = 0.006 + speed * max(0.0, t - rest_first)
        x, y = wx - pose.x, -pose.y
        cmd = ctl.step(t, x, y, 0.0, base_velocity=(cmd.v_x, cmd.v_y))
        pose = advance(pose, cmd, DT)
        if t > rest_first + 1.0:
            offsets.append(x)
    return offsets, cmd


def test_a_person_moving_a_wrist_at_rest_is_followed_as_by_the_papers_law():
    rest = REST8
    paper = dataclasses.replace(rest, rest_speed=0.0)
    # a steady walk holds the wrist still against the base too: the target engages each
    # rest_time and the wrist leaves it within rest_release; the lag stays the paper's within
    # that (measured: 17.7 mm mean against 17.5 at 0.1 m/s, 36.3 against 36.3 at 0.25 m/s)
    for speed in (0.02, 0.1, 0.25):
        got, cmd = _walk(rest, speed, 5.0)
        want, _ = _walk(paper, speed, 5.0)
        assert cmd.v_x == pytest.approx(speed, rel=0.15)
        assert want[-1] == pytest.approx(speed / 8.0 + 0.005, abs=1e-4)  # 0.1/8 + 5 mm
        assert max(got) <= max(want) + rest.rest_release
        assert sum(got) / len(got) == pytest.approx(sum(want) / len(want), abs=1e-3)


def test_a_slow_guide_below_rest_speed_is_still_followed():
    # 5 mm/s: the base stops on its rest target and starts again each time the wrist is
    # rest_release from it; the wrist stays within the dead zone plus that, never further
    offsets, _ = _walk(REST8, 0.005, 20.0)
    assert max(offsets) <= 0.005 + 0.003 + 1e-3
    assert offsets[-1] > 0.0


def test_the_feedforward_goes_to_a_base_that_follows_never_to_one_that_overshot():
    cfg = dataclasses.replace(REST8, feedforward=0.9, rest_speed=0.0, a_max=100.0)
    ctl = Recenterer(cfg)
    # the wrist 1 cm ahead along +x, the base moving +x at 0.1 m/s: the feedforward adds 0.09
    ctl.step(0.0, 0.01, 0.0, 0.0, base_velocity=(0.1, 0.0))
    lead = ctl.step(DT, 0.01, 0.0, 0.0, base_velocity=(0.1, 0.0))
    assert lead.v_x == pytest.approx(8.0 * 0.005 + 0.9 * 0.1, abs=2e-3)
    # overshot: the wrist 1 cm behind the base that still moves +x: the P term alone, -0.04,
    # where the whole feedforward would have kept it going forward at +0.05
    for lead_only, want in ((True, -8.0 * 0.005), (False, -8.0 * 0.005 + 0.9 * 0.1)):
        ctl = Recenterer(dataclasses.replace(cfg, feedforward_lead_only=lead_only))
        ctl.step(0.0, -0.01, 0.0, 0.0, base_velocity=(0.1, 0.0))
        back = ctl.step(DT, -0.01, 0.0, 0.0, base_velocity=(0.1, 0.0))
        assert back.v_x == pytest.approx(want, abs=1e-9)


def test_rest_keys_are_validated():
    for field in ("rest_time", "rest_release"):
        with pytest.raises(ControlConfigError, match=field):
            RecenterConfig(**{field: 0.0})
    with pytest.raises(ControlConfigError, match="rest_speed"):
        RecenterConfig(rest_speed=-0.01)


def test_a_rest_yaw_target_stops_a_base_that_turns_its_gimbal_along():
    # the gimbal's bearing friction turns the payload with the base: alpha_z never changes
    cfg = dataclasses.replace(REST8, kp_yaw=1.0)
    excess = math.radians(0.5)  # beyond the 1 deg dead zone
    # rest_time of the paper's turn, then at most the excess: 0.0115 rad, not 0.087
    bound = (cfg.rest_time + 0.02) * cfg.kp_yaw * excess + excess + 1e-6
    for rest_speed, most in ((0.0, None), (cfg.rest_speed, bound)):
        ctl = Recenterer(dataclasses.replace(cfg, rest_speed=rest_speed))
        cmd, turned = Twist2D(), 0.0
        for k in range(1001):
            cmd = ctl.step(k * DT, 0.0, 0.0, math.radians(1.5),
                           base_velocity=(cmd.v_x, cmd.v_y, cmd.omega_z))
            turned += cmd.omega_z * DT
        if most is None:  # the paper's law turns on at kp_yaw x 0.5 deg for as long as it lasts
            assert turned == pytest.approx(10.0 * math.radians(0.5), rel=0.02)
        else:
            assert abs(turned) < most and abs(cmd.omega_z) < 1e-4


def test_the_rest_state_round_trips_and_an_older_snapshot_restores():
    ctl = Recenterer(REST8)
    for k in range(60):
        ctl.step(k * DT, 0.0056, 0.001, 0.02, base_velocity=(0.0, 0.0, 0.0))
    assert ctl.rest_target is not None
    twin = Recenterer(REST8)
    twin.restore(json.loads(json.dumps(ctl.snapshot())))
    for k in range(60, 120):
        a = ctl.step(k * DT, 0.0056 + 1e-4 * k, 0.001, 0.02, base_velocity=(0.001, 0.0, 0.0))
        b = twin.step(k * DT, 0.0056 + 1e-4 * k, 0.001, 0.02, base_velocity=(0.001, 0.0, 0.0))
        assert a == b
    old = {k: v for k, v in ctl.snapshot().items()
           if k not in ("raw_prev", "raw_rate", "rest_target", "rest_yaw",
                         "rest_timer")}
    twin.restore(old)  # a bag recorded before the rest target
    assert twin.rest_target is None and twin.rest_yaw is None and twin.rest_timer == (0.0, 0.0)


def test_rest_relative_stops_a_carry_already_under_way():
    # the bases chasing their wrists at 2 cm/s when the hands let go (pvc_float after its turn):
    # over the ground the wrist is never still, so only rest_relative's probe stops the carry
    def carry(config):
        ctl = Recenterer(config)
        cmd, travel = Twist2D(0.02, 0.0, 0.0), 0.0
        ctl.reset(cmd)
        for k in range(501):
            cmd = ctl.step(k * DT, 0.0075, 0.0, 0.0, base_velocity=(cmd.v_x, cmd.v_y, 0.0))
            travel += cmd.v_x * DT
        return travel, cmd
    travel, cmd = carry(REST8)
    assert cmd.v_x == pytest.approx(8.0 * 0.0025, rel=1e-3)  # carried on at kp x 2.5 mm
    assert travel == pytest.approx(0.1, rel=0.02)
    travel, cmd = carry(dataclasses.replace(REST8, rest_relative=True))
    assert travel < 0.02 and abs(cmd.v_x) < 1e-4


def _closing(config: RecenterConfig, offset: float, seconds: float = 5.0) -> float:
    """The base's travel (m) when the wrist rests at ``offset`` (m, x) on a payload that stays
    where it is (a person holds it, or nothing drags it): the offset shrinks as the base moves."""
    ctl = Recenterer(config)
    pose, cmd = Pose2D(0.0, 0.0, 0.0), Twist2D()
    for k in range(int(round(seconds / DT)) + 1):
        cmd = ctl.step(k * DT, offset - pose.x, -pose.y, 0.0,
                       base_velocity=(cmd.v_x, cmd.v_y, cmd.omega_z))
        pose = advance(pose, cmd, DT)
    return pose.x


def test_at_rest_the_base_stays_within_the_rest_radius():
    # pvc_release's cause: a wrist resting 12 mm off; closing on its target the base moves 7 mm
    # (down to the dead zone's edge) and through the friction carries the payload with it; with
    # the rest radius it moves only for rest_time, before the target engages
    radius = dataclasses.replace(REST8, kp_xy=1.5, rest_radius=0.03)
    closed = _closing(dataclasses.replace(radius, rest_radius=0.0), 0.012)
    assert closed == pytest.approx(0.012 - 0.005, abs=2e-4)
    kept = _closing(radius, 0.012)
    assert kept < (REST8.rest_time + 0.05) * 1.5 * 0.007  # 3.7 mm, then never again
    assert kept < closed / 2
    # beyond the radius it closes on the target down to the radius, not to the dead zone
    far = _closing(radius, 0.05, seconds=10.0)
    assert 0.05 - far == pytest.approx(0.03, abs=1e-3)


def test_at_rest_the_base_turns_only_outside_the_rest_yaw_radius():
    cfg = dataclasses.replace(REST8, kp_yaw=1.0, rest_radius_yaw=math.radians(5.0))
    for alpha, turns in ((math.radians(3.0), False), (math.radians(8.0), True)):
        ctl = Recenterer(cfg)
        cmd, turned = Twist2D(), 0.0
        for k in range(1001):  # the payload stays: the gimbal turns back as the base turns
            cmd = ctl.step(k * DT, 0.0, 0.0, alpha - turned,
                           base_velocity=(cmd.v_x, cmd.v_y, cmd.omega_z))
            turned += cmd.omega_z * DT
        if turns:  # down to the rest radius, then stays
            assert alpha - turned == pytest.approx(math.radians(5.0), abs=math.radians(0.3))
        else:  # rest_time of the paper's turn, then none
            assert abs(turned) < (cfg.rest_time + 0.05) * (alpha - cfg.dead_zone_yaw)
        assert abs(cmd.omega_z) < 1e-4


def test_the_rest_radii_are_validated():
    for field, bad in (("rest_radius", -0.01), ("rest_radius_yaw", -0.1),
                       ("rest_radius_yaw", math.pi)):
        with pytest.raises(ControlConfigError, match=field):
            RecenterConfig(**{field: bad})


# -- keep_start_yaw: the base keeps the yaw it was docked with ------------------------------------

KEEP = dataclasses.replace(CFG, keep_start_yaw=True)


def _turns(config: RecenterConfig, a0: float, turn: float = 0.0, seconds: float = 6.0):
    """A wrist at the workspace centre docked ``a0`` rad of gimbal yaw from its base, held by
    the human; at 1 s the human turns the payload by ``turn`` rad.  The base's total turn
    (rad) and the last alpha_z."""
    scene = Scene(0.0, 0.0, a0, pose=Pose2D(0.0, 0.0, 0.0))
    ctl, turned = Recenterer(config), 0.0
    for k in range(int(round(seconds / DT)) + 1):
        if k == 100:
            scene.wrist_yaw += turn
        x, y, a = scene.measure()
        cmd = ctl.step(k * DT, x, y, a)
        before = scene.pose.yaw
        scene.pose = advance(scene.pose, cmd, DT)
        turned += wrap_angle(scene.pose.yaw - before)
    return turned, scene.measure()[2]


def test_the_papers_law_turns_a_base_docked_149_deg_off_its_wrist_to_face_it():
    turned, a = _turns(CFG, math.radians(149.0), seconds=10.0)
    assert turned == pytest.approx(math.radians(148.0), abs=math.radians(0.2))  # to the dead zone
    assert abs(a) == pytest.approx(CFG.dead_zone_yaw, abs=math.radians(0.2))


def test_keep_start_yaw_leaves_the_docked_yaw_and_follows_the_payload_as_it_turns():
    turned, a = _turns(KEEP, math.radians(149.0))
    assert turned == 0.0 and a == pytest.approx(math.radians(149.0))
    # the person turns the payload 20 deg: the base follows it to within the dead zone
    turned, a = _turns(KEEP, math.radians(149.0), math.radians(20.0))
    assert turned == pytest.approx(math.radians(19.0), abs=math.radians(0.2))
    assert wrap_angle(a - math.radians(149.0)) == pytest.approx(KEEP.dead_zone_yaw,
                                                                abs=math.radians(0.2))
    # across the wrap (-170 deg docked, turned -20 deg: through +-180) the same
    turned, a = _turns(KEEP, math.radians(-170.0), math.radians(-20.0))
    assert turned == pytest.approx(math.radians(-19.0), abs=math.radians(0.2))


def test_keep_start_yaw_takes_the_offset_again_after_a_reset_and_snapshots_it():
    ctl = Recenterer(KEEP)
    assert ctl.step(0.0, 0.0, 0.0, 1.0).omega_z == 0.0 and ctl.yaw_start == 1.0
    assert ctl.step(0.01, 0.0, 0.0, 1.2).omega_z > 0.0  # turned from it: the base follows
    twin = Recenterer(KEEP)
    twin.restore(json.loads(json.dumps(ctl.snapshot())))
    assert twin.yaw_start == 1.0
    assert twin.step(0.02, 0.0, 0.0, 1.2) == ctl.step(0.02, 0.0, 0.0, 1.2)
    ctl.reset()  # the arm stopped and turned compliant again: the offset is that of now
    assert ctl.yaw_start is None
    ctl.step(1.0, 0.0, 0.0, -0.5)
    assert ctl.yaw_start == -0.5
    old = {k: v for k, v in ctl.snapshot().items() if k != "yaw_start"}  # a bag before it
    twin.restore(old)
    assert twin.yaw_start is None
    paper = Recenterer(CFG)
    paper.step(0.0, 0.0, 0.0, 1.0)
    assert paper.yaw_start is None
