"""The oscillation observer in the arm controller, on the simulated Omnid (the paper-plant
errors): a damping gain far beyond its stable range makes the loop swing, and the controller
holds with the reason within a few periods; the shipped and tunable gains do not trigger it."""
import dataclasses
import os
import re

import pytest

from omnid.config import default_config_dir, load_robot_config
from omnid.control.arm_controller import Mode
from omnid.sim import plant_errors
from omnid.sim.batch import build_team
from omnid.sim.humans import RampPush

CFG = load_robot_config()
ERRORS = plant_errors.load(os.path.join(default_config_dir(), "sim/paper_plant.yaml"))
STROKE = 2 * CFG.control.startup.stroke_period if CFG.control.startup.stroke else 0.0  # s
TOUCH = 1.5 + STROKE  # s: 1 s after the start-up's window and stroke


def _touch(damping, seconds=4.0 + STROKE):
    """One bare Omnid in gravity compensation, a 2 N touch along x at TOUCH s for 0.2 s."""
    sim = build_team(CFG, None, ERRORS, control=dataclasses.replace(CFG.control,
                                                                     wrist_damping=damping))
    sim.control_step()
    assert sim.request(Mode.GRAVITY_COMP) == [""]
    c = sim.links[0].controller
    held_at = None
    at = int(round(TOUCH * 100))
    for i in range(int(seconds * 100)):
        if i == at:
            sim.physics.humans[:] = [RampPush(sim.t, (1.0, 0.0, 0.0), rate=20.0, threshold=1.0,
                                              max_force=2.0, handle=(0.0, 0.0, 0.0))]
        if i == at + 20:
            sim.physics.humans[:] = []
        sim.control_step()
        if held_at is None and c.mode is Mode.HOLD:
            held_at = sim.t
    return c, held_at, sim


@pytest.mark.parametrize("damping", [0.0, 20.0, 30.0])
def test_the_shipped_and_tunable_gains_do_not_trigger_it(damping):
    c, held_at, _ = _touch(damping)
    assert held_at is None and c.mode is Mode.GRAVITY_COMP and c.reason == ""


def test_a_damping_gain_far_beyond_its_stable_range_swings_and_holds_with_the_reason():
    # b (dt + tau) / m < 1 is the discrete loop's bound (omnid.control.gains: 30 N s/m tunable);
    # with the firmware's torque loop in between it lets go near 1000 N s/m here: a 3 Hz swing
    c, held_at, sim = _touch(1000.0)
    assert c.mode is Mode.HOLD and held_at is not None
    # along z on the calibrated hosts (the touch's x on the nominal constants): a 3 Hz swing
    assert re.match(r"a sustained oscillation of the wrist along [xz]: [23]\.\d Hz", c.reason), \
        c.reason
    assert held_at < TOUCH + 1.5  # within about three periods of the touch that set it off
    # and the hold keeps the arm up: the springs still carry it (no brake, no drop).  Measured:
    # caught mid-swing (1.6 m/s peak), the held arm rings down on its springs and its links'
    # inertia (0.56 m/s at most, at rest 4.5 s on) and comes to rest where its held actuators
    # put it: 10 mm from the wrist's position at the catch (3 mm when caught at another phase)
    z = sim.physics.robots[0].wrist[2]
    sim.run(6.0)
    assert c.mode is Mode.HOLD and z > 0.25
    assert abs(sim.physics.robots[0].wrist[2] - z) < 0.02
    assert max(abs(v) for v in sim.physics.body.v) < 1e-3


def test_the_observer_is_in_the_controllers_snapshot():
    c, _, _ = _touch(20.0, seconds=TOUCH + 0.3)  # just after the touch: the wrist moving
    state = c.snapshot()
    assert state["oscillation"]["axes"][0][0] != 0  # the observer has seen the x motion
    fresh = build_team(CFG, None, ERRORS).links[0].controller
    fresh.restore(state)
    assert fresh.snapshot() == state
    old = dict(state)
    del old["oscillation"]  # an older bag's snapshot: restored with a fresh observer
    fresh.restore(old)
    assert fresh.oscillation.snapshot()["found"] is None
