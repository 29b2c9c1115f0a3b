"""The manipulator controller: float statics, approximate float, start-up, modes and safety."""
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from support import CFG, DT, HOME, KIN, measure, run_startup, started

from omnid.control.arm_controller import ArmControlConfig, ArmController, Mode
from omnid.control.types import ArmMeasurement, ArmMode
from omnid.model.delta import inverse_kinematics
from omnid.model.gimbal import gimbal_angles, rotation_from_rpy
from omnid.model.payload import Body, Grasp, Payload, payload_shares

G = 9.81



def pay_force(ctl, m):
    """The float's f_pay (N) at measurement m: the statics share at the start-up's weight (the
    controller's) + f_const (omnid.control.laws.payload_float)."""
    return np.add(ctl._float_share(m), ctl.f_const)

def random_payload(rng, n):
    angles = np.sort(rng.uniform(0, 2 * math.pi, n))
    radii = rng.uniform(0.4, 1.0, n)
    grasps = tuple(Grasp((float(r * math.cos(a)), float(r * math.sin(a)),
                          float(rng.uniform(-0.05, 0.05)))) for r, a in zip(radii, angles))
    com = (float(rng.uniform(-0.1, 0.1)), float(rng.uniform(-0.1, 0.1)), float(rng.uniform(-0.05, 0.05)))
    return Payload("random", (Body(float(rng.uniform(5, 20)), com),), grasps)


# --- payload float --------------------------------------------------------------------------------

@pytest.mark.parametrize("n, seed", [(3, 1), (3, 2), (5, 3), (5, 4)])
def test_float_forces_of_a_team_balance_the_payload(n, seed):
    rng = np.random.RandomState(seed)
    payload = random_payload(rng, n)
    R0 = rotation_from_rpy(0.05, -0.03, 0.4)
    alpha0 = gimbal_angles(R0)
    truth = payload_shares(payload, R0).forces
    robots = []
    for i in range(n):
        ctl, cmd, t = started(Mode.FLOAT, payload, i, truth[i], alpha0)
        assert ctl.mode is Mode.FLOAT and ctl.running, ctl.reason
        robots.append((ctl, t))
    for trial in range(5):
        R = rotation_from_rpy(rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-3, 3))
        alpha = gimbal_angles(R)
        forces = []
        for i, (ctl, t) in enumerate(robots):
            f_pay = pay_force(ctl, measure(HOME, truth[i], alpha, t))
            forces.append(f_pay)
        forces = np.array(forces)
        W = payload.mass * G
        np.testing.assert_allclose(forces.sum(axis=0), [0, 0, W], atol=1e-6 * W)
        c = np.array(payload.com)
        d = np.array([R @ (np.array(g.position) - c) for g in payload.grasps])
        np.testing.assert_allclose(np.cross(d, forces).sum(axis=0), 0.0, atol=1e-6 * W)


def test_float_with_a_1_cm_com_error_leaves_the_residual_statics_predicts():
    true_com = np.array([0.05, -0.02, 0.0])
    grasps = (Grasp((0.9, 0.0, 0.0)), Grasp((-0.45, 0.75, 0.0)), Grasp((-0.45, -0.75, 0.0)))
    truth = Payload("true", (Body(15.6, tuple(true_com)),), grasps)
    file_com = true_com + [0.01, 0.0, 0.0]
    wrong = Payload("file", (Body(15.6, tuple(file_com)),), grasps)
    W = 15.6 * G
    # Each robot starts up level on the load it really carries; the file's COM is 1 cm off, so
    # each robot's weight estimate is its measured load over the file's (wrong) fraction.
    real = payload_shares(truth, np.eye(3)).forces
    file_level = payload_shares(wrong, np.eye(3)).forces
    robots = [started(Mode.FLOAT, wrong, i, real[i])[0] for i in range(3)]
    weights = [real[i][2] / (file_level[i][2] / W) for i in range(3)]
    assert [ctl.weight for ctl in robots] == pytest.approx(weights, rel=1e-9)

    def forces_at(R):
        return np.array([pay_force(ctl, measure(HOME, real[i], gimbal_angles(R), 2.0))
                         for i, ctl in enumerate(robots)])

    # Level, where they started: exactly the true shares, no residual.
    np.testing.assert_allclose(forces_at(np.eye(3)), real, atol=1e-9)
    # Tilted: each robot's force is the file's statics at its own weight estimate, and the
    # residual force and moment about the true COM are what that statics leaves.
    R = rotation_from_rpy(0.2, 0.1, 0.0)
    forces = forces_at(R)
    predicted = payload_shares(wrong, R).forces * (np.array(weights) / W)[:, None]
    np.testing.assert_allclose(forces, predicted, atol=1e-9)
    d = np.array([R @ (np.array(g.position) - true_com) for g in grasps])
    residual_force = forces.sum(axis=0) - [0, 0, W]
    residual_moment = np.cross(d, forces).sum(axis=0)
    # Small: of order the weight times the COM error over the grasp spread (1 cm / ~0.8 m).
    assert 0 < np.linalg.norm(residual_force) < 0.02 * W
    assert 0 < np.linalg.norm(residual_moment) < 0.02 * W * 0.9


def test_float_start_up_with_a_biased_sensor_leaves_a_payload_at_rest():
    payload = Payload("single", (Body(5.0, (0.0, 0.0, 0.0)),), (Grasp((0.0, 0.0, 0.0)),))
    bias = (1.5, -2.0, 0.8)  # N: what the force sensing gets wrong, constantly
    load = np.add((0.0, 0.0, 5.0 * G), bias)
    ctl, _, t = started(Mode.FLOAT, payload, 0, load)
    cmd = ctl.step(measure(HOME, load, t=t))
    assert cmd.mode is ArmMode.TORQUE
    # The command is what the springs carry now: no net force on the payload at rest.
    m = measure(HOME, load, t=t)
    np.testing.assert_allclose(cmd.torques, m.spring_torques, atol=1e-9)
    assert ctl.weight == pytest.approx(5.0 * G + 0.8, rel=1e-9)
    np.testing.assert_allclose(ctl.f_const, (1.5, -2.0, 0.0), atol=1e-9)


def test_float_refuses_a_payload_file_whose_mass_is_off():
    payload = Payload("single", (Body(5.0, (0.0, 0.0, 0.0)),), (Grasp((0.0, 0.0, 0.0)),))
    ctl, cmd, _ = started(Mode.FLOAT, payload, 0, (0.0, 0.0, 5.6 * G))  # 12 % heavier
    assert ctl.mode is Mode.HOLD and cmd.mode is ArmMode.HOLD
    # in N: 54.9 N measured against the 49.1 N share, 5.9 N off, more than 5 % of the share
    # (2.5 N) + the paper's force sensing (2 % of 90 N) + the wrist's friction (1 N, no stroke)
    assert ctl.reason.startswith("float refused: grasp 1 carries 54.9 N against its share of "
                                 "49.1 N of the payload file's 49.1 N (5.00 kg) here: +5.9 N, "
                                 "beyond the 5.3 N allowed (5 % of the share + 1.8 N force "
                                 "sensing + 1.0 N friction)"), ctl.reason
    ok_ctl, _, _ = started(Mode.FLOAT, payload, 0, (0.0, 0.0, 5.2 * G))  # 4 %: within
    assert ok_ctl.mode is Mode.FLOAT and ok_ctl.reason == ""


def test_the_weight_check_is_in_newtons_so_a_small_share_is_not_amplified():
    # 0.5 kg read 0.6 N light (the sensing's error, 1.2 % of its range): as a weight, measured /
    # fraction, that was "-12.2 %" and a refusal; in N it is within 1.8 N + 1 N, and the robot says
    # how coarse its check is
    payload = Payload("light", (Body(0.5, (0.0, 0.0, 0.0)),), (Grasp((0.0, 0.0, 0.0)),))
    ctl, cmd, _ = started(Mode.FLOAT, payload, 0, (0.0, 0.0, 0.5 * G - 0.6))
    assert ctl.mode is Mode.FLOAT and ctl.reason == ""
    assert ctl.warnings().startswith("grasp 1's share, 4.9 N, is too small to check the "
                                     "payload's weight to 5 %: checked to +-62 %"), ctl.warnings()
    # the note stays while the mode runs, in every command's reason (and the safety diagnostics)
    assert cmd.reason == ctl.warnings()
    ctl.request(Mode.HOLD)
    ctl.step(measure(HOME, (0.0, 0.0, 0.5 * G), t=5.0))
    assert ctl.warnings() == ""  # a new mode: its own checks


def test_a_refusal_names_the_robot_and_its_grasp():
    from omnid.driver.arm import robot_arm_controller
    payload = Payload("single", (Body(5.0, (0.0, 0.0, 0.0)),), (Grasp((0.0, 0.0, 0.0)),))
    ctl = robot_arm_controller(CFG, payload, 0, ArmControlConfig(), robot="omnid3")
    ctl.step(measure(HOME, (0.0, 0.0, 6.0 * G), t=0.0))
    assert ctl.request(Mode.FLOAT)[0]
    run_startup(ctl, HOME, (0.0, 0.0, 6.0 * G), t0=DT)
    assert ctl.mode is Mode.HOLD
    assert ctl.reason.startswith("float refused: omnid3 (grasp 1) carries 58.9 N"), ctl.reason


def test_singular_layout_goes_to_hold_with_the_reason():
    line = Payload("line", (Body(6.0, (0.0, 0.0, 0.0)),),
                   (Grasp((0.5, 0.0, 0.0)), Grasp((0.0, 0.0, 0.0)), Grasp((-0.5, 0.0, 0.0))))
    ctl = ArmController(KIN, ArmControlConfig(), line, 1)
    ctl.step(measure(HOME, (0, 0, 20.0)))
    assert ctl.request(Mode.FLOAT)[0]
    cmd, _ = run_startup(ctl, HOME, (0, 0, 20.0), seconds=1.0, t0=DT)
    assert ctl.mode is Mode.HOLD and cmd.mode is ArmMode.HOLD
    assert "singular grasp layout" in ctl.reason


# --- approximate float ----------------------------------------------------------------------------

def test_approx_float_spring_and_drag_step_by_step():
    cfg = ArmControlConfig()
    load = (0.3, -0.2, 40.0)
    ctl, _, t = started(Mode.APPROX_FLOAT, f_load=load, config=cfg)
    z_home = CFG.delta.home_position[2]
    assert ctl.z0 == pytest.approx(z_home, abs=1e-9)
    np.testing.assert_allclose(ctl.f_pay_prime, load, atol=1e-9)
    eps = cfg.approx_epsilon
    for dz in (0.004, 0.009, 0.015, 0.03, 0.02, 0.0):   # lift the payload, then lower it
        x = CFG.delta.home_position + [0.0, 0.0, dz]
        theta = inverse_kinematics(CFG.delta, x)
        z0_before = ctl.z0
        cmd = ctl.step(measure(theta, load, t=t))
        t += DT
        z = x[2]
        expected_z0 = z0_before
        if z - z0_before > eps:
            expected_z0 = z - eps
        elif z0_before - z > eps:
            expected_z0 = z + eps
        assert ctl.z0 == pytest.approx(expected_z0, abs=1e-12)
        assert abs(ctl.z0 - z) <= eps + 1e-12
        np.testing.assert_allclose(ctl.f_pay_prime, load)  # constant
        assert cmd.mode is ArmMode.TORQUE


def test_approx_float_z0_does_not_drift_inside_the_band():
    ctl, _, t = started(Mode.APPROX_FLOAT, f_load=(0, 0, 30.0))
    z0 = ctl.z0
    for k in range(200):
        dz = 0.009 * math.sin(k / 10.0)
        theta = inverse_kinematics(CFG.delta, CFG.delta.home_position + [0, 0, dz])
        ctl.step(measure(theta, (0, 0, 30.0), t=t))
        t += DT
    assert ctl.z0 == z0


# --- modes and safety -----------------------------------------------------------------------------

def test_starts_braked_and_refuses_unsafe_requests_with_reasons():
    ctl = ArmController(KIN)
    assert ctl.request(Mode.FLOAT) == (False, "refused float: no valid measurement yet")
    cmd = ctl.step(measure(HOME, (0, 0, 0)))
    assert cmd.mode is ArmMode.BRAKE
    ok, why = ctl.request(Mode.FLOAT)
    assert not ok and why == "refused float: no payload file"
    assert ctl.request(Mode.MOTION) == (False, "refused motion: no trajectory")
    far = inverse_kinematics(CFG.delta, CFG.delta.home_position + [0.0, 0.0, 0.16])
    ctl.step(measure(far, (0, 0, 0)))
    ok, why = ctl.request(Mode.GRAVITY_COMP)
    assert not ok and "outside the 0.15 m sphere" in why
    assert ctl.mode is Mode.BRAKE


def test_every_mode_reachable_and_brake_hold_always():
    for mode in (Mode.GRAVITY_COMP, Mode.APPROX_FLOAT, Mode.IMPEDANCE):
        ctl, cmd, _ = started(mode, f_load=(0, 0, 10.0))
        assert ctl.mode is mode and cmd.mode in (ArmMode.TORQUE, ArmMode.HOLD), ctl.reason
        assert ctl.request(Mode.HOLD) == (True, "")
        assert ctl.step(measure(HOME, (0, 0, 10.0), t=5.0)).mode is ArmMode.HOLD
        assert ctl.request(Mode.BRAKE) == (True, "")
        assert ctl.step(measure(HOME, (0, 0, 10.0), t=5.01)).mode is ArmMode.BRAKE


def test_leaving_brake_asks_the_firmware_to_release_and_brakes_if_it_does_not():
    ctl = ArmController(KIN)
    ctl.step(measure(HOME, (0, 0, 0), braked=True))
    assert ctl.request(Mode.GRAVITY_COMP)[0]
    cmd = ctl.step(measure(HOME, (0, 0, 0), t=DT, braked=True))
    assert cmd.release_brakes and cmd.mode is ArmMode.HOLD
    for k in range(30):
        cmd = ctl.step(measure(HOME, (0, 0, 0), t=(k + 2) * DT, braked=True))
    assert ctl.mode is Mode.BRAKE and ctl.reason == "the brakes did not release"


def test_hold_asked_for_from_brake_releases_into_hold_not_a_false_fault():
    """A hold requested from brake went out without RELEASE_BRAKES: the firmware stayed braked
    and the brake check reported "the firmware braked (watchdog or fault)", so delta_node's
    ~mode:=hold start-up ended in brake with a fault nobody had.  It now releases into hold."""
    ctl = ArmController(KIN)
    ctl.step(measure(HOME, (0, 0, 20.0), braked=True))
    assert ctl.mode is Mode.BRAKE
    assert ctl.request(Mode.HOLD) == (True, "")
    cmd = ctl.step(measure(HOME, (0, 0, 20.0), t=DT, braked=True))
    assert cmd.mode is ArmMode.HOLD and cmd.release_brakes
    for k in range(2, 40):  # the firmware released: hold, and no more RELEASE_BRAKES
        cmd = ctl.step(measure(HOME, (0, 0, 20.0), t=k * DT))
        assert cmd.mode is ArmMode.HOLD and ctl.mode is Mode.HOLD, ctl.reason
    assert not cmd.release_brakes and "firmware braked" not in ctl.reason
    # a firmware that never releases: brake, saying so (never a fault it did not have)
    ctl = ArmController(KIN)
    ctl.step(measure(HOME, (0, 0, 0), braked=True))
    ctl.request(Mode.HOLD)
    for k in range(1, 40):
        cmd = ctl.step(measure(HOME, (0, 0, 0), t=k * DT, braked=True))
    assert ctl.mode is Mode.BRAKE and ctl.reason == "the brakes did not release"
    # out of a torque mode a hold needs no release, and a brake asked for is never released
    ctl, _, t = started(Mode.GRAVITY_COMP)
    ctl.request(Mode.HOLD)
    assert not ctl.step(measure(HOME, (0, 0, 0), t=t)).release_brakes
    ctl.request(Mode.BRAKE)
    assert ctl.request(Mode.BRAKE) == (True, "")
    cmd = ctl.step(measure(HOME, (0, 0, 0), t=t + DT, braked=True))
    assert cmd.mode is ArmMode.BRAKE and not cmd.release_brakes


def test_firmware_brake_while_running_is_followed():
    ctl, _, t = started(Mode.GRAVITY_COMP)
    cmd = ctl.step(measure(HOME, (0, 0, 0), t=t, braked=True))
    assert cmd.mode is ArmMode.BRAKE and "firmware braked" in ctl.reason


def test_safety_triggers_lead_to_hold_or_brake_with_reasons():
    ctl, _, t = started(Mode.GRAVITY_COMP)
    m = measure(HOME, (0, 0, 0), t=t)
    stale = ArmMeasurement(m.t, m.proximal_angles, m.actuator_angles, m.gimbal_angles,
                           m.spring_torques, fresh=False)
    cmd = ctl.step(stale)
    assert cmd.mode is ArmMode.HOLD and cmd.reason == "stale telemetry"
    assert ctl.mode is Mode.GRAVITY_COMP  # kept: resumes by itself
    assert ctl.step(measure(HOME, (0, 0, 0), t=t + DT)).mode is ArmMode.TORQUE
    # Stale past the bound: brake.
    for k in range(60):
        cmd = ctl.step(ArmMeasurement(t + (k + 2) * DT, m.proximal_angles, m.actuator_angles,
                                      m.gimbal_angles, m.spring_torques, fresh=False))
    assert cmd.mode is ArmMode.BRAKE and "stale for" in ctl.reason
    # Non-finite data and impossible kinematics: brake.
    ctl, _, t = started(Mode.GRAVITY_COMP)
    bad = ArmMeasurement(t, np.array([np.nan, 0.6, 0.6]), m.actuator_angles, m.gimbal_angles,
                         m.spring_torques)
    assert ctl.step(bad).mode is ArmMode.BRAKE and ctl.reason == "non-finite measurement"
    ctl, _, t = started(Mode.GRAVITY_COMP)
    cmd = ctl.step(ArmMeasurement(t, np.array([-1.5, -1.5, -1.5]) * 2, m.actuator_angles,
                                  m.gimbal_angles, m.spring_torques))
    assert cmd.mode is ArmMode.BRAKE and ctl.reason.startswith("kinematics:")


def test_start_up_refused_while_the_arm_moves():
    cfg = ArmControlConfig()
    ctl = ArmController(KIN, cfg)
    ctl.step(measure(HOME, (0, 0, 0)))
    assert ctl.request(Mode.GRAVITY_COMP)[0]
    t = DT
    for k in range(int(cfg.startup.timeout / DT) + 20):
        dz = 0.02 * math.sin(2 * math.pi * 1.0 * t)   # 1 Hz, 2 cm: up to 0.13 m/s
        theta = inverse_kinematics(CFG.delta, CFG.delta.home_position + [0, 0, dz])
        cmd = ctl.step(measure(theta, (0, 0, 0), t=t))
        t += DT
    assert ctl.mode is Mode.HOLD and "start-up refused" in ctl.reason
    assert cmd.mode is ArmMode.HOLD


def test_switching_is_bumpless():
    cfg = ArmControlConfig()
    ctl, cmd, t = started(Mode.GRAVITY_COMP, f_load=(0, 0, 0), config=cfg)
    previous = None
    load = (0.0, 0.0, 45.0)  # a payload appears: approximate float starts up and takes it over
    ctl.request(Mode.APPROX_FLOAT)
    steps = []
    for k in range(200):
        cmd = ctl.step(measure(HOME, load, t=t))
        t += DT
        if cmd.mode is ArmMode.TORQUE:
            if previous is not None:
                steps.append(max(abs(a - b) for a, b in zip(cmd.torques, previous)))
            previous = cmd.torques
        else:
            previous = tuple(measure(HOME, load).spring_torques)
    assert steps and max(steps) <= cfg.limits.max_torque_step + 1e-12


finite_or_not = st.one_of(st.floats(-1e6, 1e6), st.sampled_from([np.nan, np.inf, -np.inf, 1e300]))


@given(st.tuples(*[st.floats(-0.2, 1.6)] * 3), st.tuples(*[finite_or_not] * 3),
       st.tuples(*[finite_or_not] * 3), st.sampled_from(list(Mode)))
def test_no_command_ever_exceeds_the_torque_limit(theta, torques, alpha, mode):
    ctl, _, t = started(Mode.GRAVITY_COMP) if mode is not Mode.BRAKE else (ArmController(KIN), None, 0.0)
    m = ArmMeasurement(t, np.array(theta), np.array(theta), np.array(alpha), np.array(torques))
    for k in range(3):
        cmd = ctl.step(ArmMeasurement(t + k * DT, m.proximal_angles, m.actuator_angles,
                                      m.gimbal_angles, m.spring_torques))
        assert all(math.isfinite(v) and abs(v) <= 9.0 + 1e-9 for v in cmd.torques)
        if cmd.mode is not ArmMode.TORQUE:
            assert cmd.reason or ctl.mode in (Mode.BRAKE, Mode.HOLD)


def test_determinism_same_inputs_same_commands():
    def session():
        payload = Payload("p", (Body(8.0, (0.0, 0.0, 0.0)),),
                          (Grasp((0.5, 0.0, 0.0)), Grasp((-0.25, 0.43, 0.0)), Grasp((-0.25, -0.43, 0.0))))
        truth = payload_shares(payload, np.eye(3)).forces
        ctl, _, t = started(Mode.FLOAT, payload, 0, truth[0])
        out = []
        for k in range(100):
            x = CFG.delta.home_position + [0.01 * math.sin(k / 7), 0.005 * k / 100, 0.0]
            theta = inverse_kinematics(CFG.delta, x)
            out.append(ctl.step(measure(theta, truth[0], (0.01 * k / 100, 0.0, 0.1), t + k * DT)))
        return out
    a, b = session(), session()
    assert [c.torques for c in a] == [c.torques for c in b]
    assert [c.mode for c in a] == [c.mode for c in b]


def test_motion_mode_tracks_a_trajectory_and_impedance_holds_a_set_point():
    from omnid.control.motion import CartesianTrajectory
    ctl = ArmController(KIN)
    ctl.step(measure(HOME, (0, 0, 0)))
    home = CFG.delta.home_position
    traj = CartesianTrajectory([(0.0, home), (1.0, home + [0.0, 0.0, 0.03])])
    assert ctl.request(Mode.MOTION, trajectory=traj) == (True, "")
    cmd = ctl.step(measure(HOME, (0, 0, 0), t=0.5))
    # Half way along the move the controller pushes up, on top of holding the arm.
    f_manip = KIN.f_manip(KIN.evaluate(HOME))
    assert cmd.mode is ArmMode.TORQUE and cmd.f_com[2] > f_manip[2]
    # Time going backwards is refused by the motion controller: hold, with the reason.
    cmd = ctl.step(measure(HOME, (0, 0, 0), t=0.2))
    assert cmd.mode is ArmMode.HOLD and ctl.reason.startswith("motion:")
    # Impedance about a set point 1 cm above: the wrist is pulled up by K * 1 cm = 3 N.
    ctl = ArmController(KIN)
    ctl.step(measure(HOME, (0, 0, 0)))
    assert ctl.request(Mode.IMPEDANCE, set_point=home + [0, 0, 0.01]) == (True, "")
    cmd = ctl.step(measure(HOME, (0, 0, 0), t=0.01))
    np.testing.assert_allclose(np.subtract(cmd.f_com, f_manip), [0, 0, 3.0], atol=0.2)


def test_over_the_limit_the_support_keeps_its_direction():
    # Approximate float with a 120 N load: more than the 90 N the arm has at home.
    load = (10.0, -5.0, 120.0)
    cfg = ArmControlConfig()
    ctl, _, t = started(Mode.APPROX_FLOAT, f_load=load, config=cfg)
    assert ctl.mode is Mode.APPROX_FLOAT, ctl.reason
    for k in range(100):
        cmd = ctl.step(measure(HOME, load, t=t + k * DT))
    assert cmd.mode is ArmMode.TORQUE
    assert max(abs(v) for v in cmd.torques) == pytest.approx(9.0, abs=1e-9)
    support = np.add(KIN.f_manip(KIN.evaluate(HOME)), load)
    f = np.array(cmd.f_com)
    assert np.linalg.norm(np.cross(f, support)) <= 1e-6 * np.linalg.norm(support) * np.linalg.norm(f)
    assert f @ support > 0 and "support exceeds the torque limit" in cmd.reason
    assert ctl.counter.support_scaled > 0


def test_ill_conditioned_layout_keeps_the_last_good_share_then_holds_when_singular():
    # Two grasps on the x axis and a third 0.3 m below, 3 cm off the axis: level, the three
    # are nearly collinear seen from above; rolled by -0.3 rad the third swings out of line.
    payload = Payload("p", (Body(6.0, (0.1, 0.01, 0.0)),),
                      (Grasp((0.5, 0.0, 0.0)), Grasp((-0.5, 0.0, 0.0)), Grasp((0.0, 0.03, -0.3))))
    good = gimbal_angles(rotation_from_rpy(0.3, 0.0, 0.0))
    truth = payload_shares(payload, rotation_from_rpy(0.3, 0.0, 0.0)).forces
    ctl, _, t = started(Mode.FLOAT, payload, 0, truth[0], alpha=good)
    assert ctl.mode is Mode.FLOAT and ctl.reason == ""
    kept = pay_force(ctl, measure(HOME, truth[0], good, t))
    level = pay_force(ctl, measure(HOME, truth[0], (0.0, 0.0, 0.0), t + DT))
    assert "ill-conditioned" in ctl.warning
    fresh_level = payload_shares(payload, np.eye(3)).forces[0]
    assert abs(fresh_level[2] - kept[2]) > 0.5          # the statics at level would differ...
    np.testing.assert_allclose(level, kept)             # ...but the last good share is kept
    # Rolled to where the third grasp is exactly in line with the other two: singular -> hold.
    roll = -math.atan(0.03 / 0.3)
    cmd = ctl.step(measure(HOME, truth[0], gimbal_angles(rotation_from_rpy(roll, 0, 0)), t + 2 * DT))
    assert cmd.mode is ArmMode.HOLD and ctl.mode is Mode.HOLD
    assert "singular grasp layout" in ctl.reason


def test_float_refuses_a_payload_beyond_one_arms_capacity():
    # The paper: 15.6 kg is "significantly more than a single Omnid's 9 kg capacity" at home.
    heavy = Payload("pvc on one", (Body(15.6, (0.0, 0.0, 0.0)),), (Grasp((0.0, 0.0, 0.0)),))
    ctl, cmd, _ = started(Mode.FLOAT, heavy, 0, (0.0, 0.0, 0.0))
    assert ctl.mode is Mode.HOLD and cmd.mode is ArmMode.HOLD
    assert "share of the payload, 153.0 N (15.60 kg), is beyond its capacity" in ctl.reason
    capacity = ctl._vertical_capacity()
    f_manip = KIN.f_manip(KIN.evaluate(HOME))[2]
    assert capacity == pytest.approx(90.4 - f_manip, abs=0.5)     # (90 N - |f_manip|)
    assert 7.0 < capacity / G < 9.0


def test_impedance_and_motion_are_refused_with_a_payload_on_the_wrist():
    from omnid.control.motion import CartesianTrajectory
    home = CFG.delta.home_position
    traj = CartesianTrajectory([(0.0, home), (1.0, home + [0.0, 0.0, 0.03])])
    for load, ok in (((0.0, 0.0, 50.0), False), ((0.0, 0.0, 10.0), True)):
        ctl = ArmController(KIN)
        ctl.step(measure(HOME, load))
        for mode, kw in ((Mode.IMPEDANCE, {}), (Mode.MOTION, {"trajectory": traj})):
            accepted, reason = ctl.request(mode, **kw)
            assert accepted is ok, reason
            if not ok:  # 50 N beyond the arm's own weight: it would sink 17 cm on 300 N/m
                assert "carries 50.0 N beyond the arm's own weight" in reason
                assert ctl.mode is Mode.BRAKE
            ctl.request(Mode.BRAKE)


def test_a_payload_put_on_the_wrist_in_impedance_is_held_not_let_sink():
    ctl = ArmController(KIN)
    ctl.step(measure(HOME, (0.0, 0.0, 0.0)))
    assert ctl.request(Mode.IMPEDANCE, set_point=CFG.delta.home_position) == (True, "")
    t = 0.01
    for _ in range(20):
        assert ctl.step(measure(HOME, (0.0, 0.0, 2.0), t=t)).mode is ArmMode.TORQUE  # 2 N: a touch
        t += DT
    cmd = ctl.step(measure(HOME, (0.0, 0.0, 40.0), t=t))  # 40 N laid on it
    assert cmd.mode is ArmMode.HOLD and ctl.mode is Mode.HOLD
    assert "carries 40.0 N beyond the arm's own weight" in ctl.reason


# --- the boundary hold (control.boundary_hold_after) ----------------------------------------------

def _float_at_depth(depths, config):
    """One arm floating 5 kg on its own grasp, started at home; then the wrist held still at
    home - z for each (z, seconds) of ``depths`` (the workspace sphere's band begins at R - w =
    0.13 m; f_rest = 1000 N/m x the depth past it).  The commands' modes and reasons."""
    payload = Payload("one", (Body(5.0, (0.0, 0.0, 0.0)),), (Grasp((0.0, 0.0, 0.0)),))
    f = (0.0, 0.0, 5.0 * G)
    ctl, cmd, t = started(Mode.FLOAT, payload, 0, f, config=config)
    assert ctl.running and cmd.mode is ArmMode.TORQUE
    out = []
    for z, seconds in depths:
        theta = inverse_kinematics(CFG.delta, CFG.delta.home_position + [0.0, 0.0, -z])
        for _ in range(int(round(seconds / DT))):
            cmd = ctl.step(measure(theta, f, t=t))
            t += DT
            out.append((round(t, 2), cmd.mode, ctl.reason))
    return ctl, out


def test_a_float_leaning_on_the_workspace_boundary_for_3_s_holds():
    cfg = ArmControlConfig(boundary_hold_after=3.0)
    ctl, out = _float_at_depth([(0.133, 3.5)], cfg)  # 3 mm into the band: f_rest 3 N
    held = [t for t, mode, _ in out if mode is ArmMode.HOLD]
    assert held and 2.95 <= held[0] - out[0][0] <= 3.05  # 3 s after it began to lean
    assert ctl.mode is Mode.HOLD and ctl.reason.startswith(
        "workspace boundary: the wrist has leaned on the workspace boundary with 3.0 N")
    assert ctl.take_trip() is not None  # a guard's stop: latched by the driver


def test_leaning_lightly_or_by_moments_never_holds():
    cfg = ArmControlConfig(boundary_hold_after=3.0)
    # 0.5 mm into the band (0.5 N < 1 N) for 5 s; then 3 N twice for 2 s with a break between
    _, out = _float_at_depth([(0.1305, 5.0), (0.133, 2.0), (0.12, 0.1), (0.133, 2.0)], cfg)
    assert all(mode is ArmMode.TORQUE for _, mode, _ in out)
    # and off by default (the paper's law): the same lean for 5 s floats on
    _, out = _float_at_depth([(0.133, 5.0)], ArmControlConfig())
    assert all(mode is ArmMode.TORQUE for _, mode, _ in out)


def test_a_missed_reply_inside_the_stale_tier_sends_nothing_and_the_float_goes_on():
    """Issue 17: every single missed tick commanded hold, below the link's 3-tick stale tier (a
    15 ms stall already held; 20 % of ticks lost put a wrist on its hard stop 5 times).  With
    keep_on_missed_reply (omnid.yaml's) the controller answers a missed reply with nothing sent,
    so the firmware keeps applying the last torques, and holds only once the link is stale."""
    config = ArmControlConfig(keep_on_missed_reply=True)
    ctl, last, t = started(Mode.GRAVITY_COMP, config=config)
    assert last.mode is ArmMode.TORQUE and last.sent
    m = measure(HOME, (0, 0, 0), t=t)

    def missed(t, link_stale):
        return ArmMeasurement(t, m.proximal_angles, m.actuator_angles, m.gimbal_angles,
                              m.spring_torques, fresh=False, link_stale=link_stale)
    for k in range(2):  # two missed replies: the link is still OK
        cmd = ctl.step(missed(t + k * DT, False))
        assert not cmd.sent and cmd.mode is ArmMode.TORQUE
        assert cmd.torques == last.torques and "nothing sent" in cmd.reason
    assert ctl.mode is Mode.GRAVITY_COMP
    after = ctl.step(measure(HOME, (0, 0, 0), t=t + 2 * DT))
    assert after.sent and after.mode is ArmMode.TORQUE
    assert np.allclose(after.torques, last.torques, atol=1e-9)  # nothing moved meanwhile
    # the third: the link is stale, the hold is sent
    cmd = ctl.step(missed(t + 3 * DT, True))
    assert cmd.sent and cmd.mode is ArmMode.HOLD and cmd.reason == "stale telemetry"
    # and past stale_brake_after, the brake, whatever the link says
    cmds = [ctl.step(missed(t + (k + 4) * DT, False)) for k in range(60)]
    braked = [c for c in cmds if c.mode is ArmMode.BRAKE]
    assert braked and braked[0].sent and "stale for" in ctl.reason  # (sent once, then kept)
    # the schema's default is the old behaviour (bags recorded before replay as they ran)
    old, _, t = started(Mode.GRAVITY_COMP)
    cmd = old.step(missed(t, False))
    assert cmd.sent and cmd.mode is ArmMode.HOLD and cmd.reason == "stale telemetry"
