"""The lockstep team runner: firmware bytes, preload equilibrium, the plant adapter."""
import dataclasses
import math
import os

import pytest

from omnid.config import default_config_dir, load_payload, load_robot_config
from omnid.control.arm_controller import Mode
from omnid.sim import plant_errors
from omnid.sim.batch import build_team

CFG = load_robot_config()
PVC = load_payload(os.path.join(default_config_dir(), "payloads", "pvc_pipes.yaml"))
PAPER = plant_errors.load(os.path.join(default_config_dir(), "sim", "paper_plant.yaml"))


def test_paper_plant_is_the_seeded_profile():
    # (the calibrations beside it are fitted from the robots' routines: omnid sim-calibrate)
    assert dataclasses.replace(PAPER, calibrations=()) == plant_errors.generate(PAPER.seed)
    assert len(PAPER.calibrations) == len(PAPER.robots)
    assert all(c is not None for c in PAPER.calibrations)
    for r in PAPER.robots:
        assert max(abs(b) for b in r.torque_bias) <= 0.02 * 9.0
        assert max(abs(g) for g in r.torque_gain_error) <= 0.02
        assert 0.3 <= r.stiction <= 1.0
        assert all(abs(s - 1.0) <= 0.05 for s in r.mass_scale)
        assert max(abs(z) for z in r.encoder_zero) <= math.radians(0.2)
    assert sum(e * e for e in PAPER.com_error) ** 0.5 == pytest.approx(0.01, abs=1e-5)


def test_preloaded_braked_team_stays_put():
    sim = build_team(CFG, PVC, PAPER)
    p0 = list(sim.physics.body.p)
    sim.run(0.5)
    assert all(l.controller.mode is Mode.BRAKE for l in sim.links)
    assert all(l.firmware.brakes_engaged for l in sim.links)
    drift = sum((a - b) ** 2 for a, b in zip(sim.physics.body.p, p0)) ** 0.5
    assert drift < 1e-6
    # the springs carry the payload's true weight (plus nothing else)
    support = sum(r.force[2] for r in sim.physics.robots)
    assert support == pytest.approx(15.6 * 9.81, rel=2e-3)


def test_springs_carry_the_weight_from_the_first_physics_tick():
    # the firmware reads its power-on actuator angles once; its first loop tick already sees the
    # arm's true angles, so the preloaded springs hold the payload (no free-fall tick at start)
    sim = build_team(CFG, PVC, PAPER)
    supports = []
    sim.control_step(lambda s: supports.append(sum(r.force[2] for r in s.physics.robots)))
    assert len(supports) == 8
    for f in supports:
        assert f == pytest.approx(15.6 * 9.81, abs=1e-6)


def test_float_start_up_goes_through_the_link():
    sim = build_team(CFG, PVC, PAPER)
    sim.control_step()
    assert sim.request(Mode.FLOAT) == ["", "", ""]
    sim.run(1.0)
    for link in sim.links:
        assert link.controller.mode is Mode.FLOAT
        assert not link.firmware.brakes_engaged
        # a poll and a command per tick: the first, the request's (the drivers apply it at the
        # next tick, which request() runs) and 100 more
        assert link.firmware.frames_received == 2 * 102
        assert link.firmware.rx_errors() == {k: 0 for k in link.firmware.rx_errors()}
        assert link.decoder.error_counts() == {k: 0 for k in link.decoder.error_counts()}


def test_bases_run_through_their_firmware_and_odometry_over_reports_by_the_slip():
    from omnid.scenarios.carry import walk_the_dog
    from omnid.scenarios.common import load_spec
    spec = load_spec("walk_the_dog")
    cfg = CFG
    sim = build_team(cfg, None, PAPER)
    slip = PAPER.robot(0).wheel_slip
    assert 0.0 < slip < 0.03
    # braked: the host commands stop, the base firmware reports it, nothing moves
    sim.run(0.2)
    base = sim.bases[0]
    assert base.firmware.stopped and base.firmware.frames_received == 2 * 20
    assert base.decoder.error_counts() == {k: 0 for k in base.decoder.error_counts()}
    assert (base.odom.x, base.odom.y) == (0.0, 0.0)
    # walk the dog: the base follows the wrist; its odometry integrates the wheel encoders
    m = walk_the_dog(spec, None, None, None)
    assert m["base_travel_m"][0] > 0.95
    # a steady twist on a bare team: the truth moves (1 - slip) of what the wheels report
    sim = build_team(cfg, None, PAPER)
    robot = sim.physics.robots[0]
    x0 = robot.x
    for _ in range(200):  # 2 s at 0.2 m/s forward, past the wheels' 0.1 s lag
        sim.bases[0].drive(sim.tick, (0.2, 0.0, 0.0))
        for _ in range(8):
            sim.tick += 1
            sim.bases[0].firmware.advance_to(sim.tick)
            sim.physics.step()
    sim.bases[0].drive(sim.tick, None)  # a last poll: odometry up to now (then stop)
    travelled = robot.x - x0
    odom = sim.bases[0].odom.x
    assert travelled == pytest.approx((1.0 - slip) * odom, rel=1e-3)
    assert odom == pytest.approx(0.2 * (2.0 - 0.097), rel=0.02)  # less the lag's 0.1 s
    assert sim.bases[0].odom_twist[0] == pytest.approx(0.2, rel=1e-3)


def test_a_layout_the_statics_refuse_is_not_simulated():
    """`omnid shares` refused two robots at one grasp as singular; the simulator ran it into an
    oscillation stop and a run that "completed".  It now refuses what the statics refuse."""
    from omnid.model.payload import Payload
    from omnid.sim.batch import ScenarioError
    same = Payload(PVC.name, PVC.bodies, (PVC.grasps[0], PVC.grasps[0], PVC.grasps[2]))
    with pytest.raises(ScenarioError, match="payload pvc_pipes on 3 robots: singular grasp"):
        build_team(CFG, same, PAPER)
    with pytest.raises(ScenarioError, match="on 2 robots: expected the COM over the line"):
        build_team(CFG, PVC, PAPER, robots=2)
    assert len(build_team(CFG, PVC, PAPER, robots=1).physics.robots) == 1  # (it hangs: fine)
