"""The Delta node's calibration routine through its driver (omnid.driver.arm.ArmDriver.calibrate):
started only from brake or hold, in place of the controller until ended, every other request
refused meanwhile, and ended into hold so the mass on the wrist stays up."""
import math

from omnid.config import load_robot_config
from omnid.control.arm_controller import Mode
from omnid.control.types import ArmMode
from omnid.driver.arm import ArmDriver, robot_arm_controller
from omnid.link.codec import CobsCrcCodec
from omnid.link.messages import DeltaMode, DeltaPoll, DeltaTelemetry
from omnid.link.poller import LinkState, TickInput
from omnid.sim.firmware.delta import DELTA_ADDRESS, DeltaFirmware
from omnid.sim.firmware.plants import BlockedJoints

CFG = load_robot_config()


class Bench:
    """A driver and an emulated Delta in the home jig, ticked at 100 Hz."""

    def __init__(self) -> None:
        self.controller = robot_arm_controller(CFG)
        self.driver = ArmDriver(CFG, self.controller, rate=100.0)
        self.fw = DeltaFirmware(plant=BlockedJoints((CFG.delta.home_theta,) * 3),
                                spring_bias=(0.1, -0.1, 0.05))
        self.codec = CobsCrcCodec()
        self.decoder = self.codec.decoder()
        self.tick = 0
        self.seq = 0

    def step(self):
        self.tick += 1
        reply = self.fw.receive(self.codec.encode(DELTA_ADDRESS, self.seq, DeltaPoll()),
                                self.tick * 8)
        self.seq += 1
        tel = [p.message for p in self.decoder.feed(reply)
               if isinstance(p.message, DeltaTelemetry)][-1]
        cmd = self.driver.command(TickInput(self.tick, self.tick / 100.0, LinkState.OK, tel,
                                            True, 0.0))
        self.fw.receive(self.codec.encode(DELTA_ADDRESS, self.seq, cmd), self.tick * 8)
        self.seq += 1
        self.fw.advance_to(self.tick * 8 + 8)
        return cmd, self.driver.last

    def ask(self, request):
        """A request from another thread, answered by the next tick."""
        self.step()
        return request.result


def test_start_runs_the_routine_in_place_of_the_controller_and_refuses_other_requests():
    b = Bench()
    b.step()
    r = b.driver.calibrate("start")
    assert b.ask(r) == (True, "")
    cmd, tick = b.step()
    assert tick.calibration is not None and tick.calibration.stage == "jig"
    assert tick.mode == "calibration" and cmd.mode == int(DeltaMode.BRAKE)
    assert "home jig" in b.driver.calibration_prompt()
    assert b.ask(b.driver.request(Mode.FLOAT))[0] is False
    assert b.ask(b.driver.set_point(CFG.delta.home_position))[1] == \
        "the calibration routine is running"
    assert b.ask(b.driver.calibrate("start")) == (False, "the calibration routine is running "
                                                         "already")
    assert b.ask(b.driver.calibrate("next")) == (True, "")
    modes = set()
    for _ in range(800):  # brake window, wind +, relax, wind -, relax: 5.4 s
        cmd, tick = b.step()
        modes.add(cmd.mode)
        if tick.calibration.stage == "load":
            break
    assert modes == {int(DeltaMode.BRAKE), int(DeltaMode.TORQUE), int(DeltaMode.RELAX),
                     int(DeltaMode.HOLD)}  # the last: the first load stage's wait, in hold
    assert tick.command.mode is ArmMode.HOLD and b.fw.mode == DeltaMode.HOLD
    # the spring relaxed within the drive's friction: the routine commanded the firmware's units
    true = [t - bias for t, bias in zip(b.fw.spring_torques(), (0.1, -0.1, 0.05))]
    # (then the hold servo takes the actuator: it settles within its friction, 0.01 Nm)
    assert max(abs(abs(t) - 0.03) for t in true) < 0.01
    assert b.ask(b.driver.calibrate("end")) == (True, "")
    cmd, tick = b.step()
    assert b.driver.routine is None and b.controller.mode is Mode.HOLD
    assert cmd.mode == int(DeltaMode.HOLD) and tick.calibration is None


def test_start_is_refused_out_of_a_compliant_mode_and_end_without_a_routine():
    b = Bench()
    b.step()
    b.controller.mode = Mode.GRAVITY_COMP  # as if it were floating the arm
    accepted, reason = b.ask(b.driver.calibrate("start"))
    assert not accepted and reason == ("calibration starts from brake or hold (nothing on the "
                                       "wrist), not gravity_comp")
    b.controller.mode = Mode.BRAKE
    assert b.ask(b.driver.calibrate("end")) == (False, "no calibration routine is running")
    assert b.ask(b.driver.calibrate("dance"))[0] is False
    assert math.isfinite(b.tick)


def test_an_estop_during_the_routine_aborts_it_braked():
    b = Bench()
    b.step()
    assert b.ask(b.driver.calibrate("start")) == (True, "")
    assert b.ask(b.driver.calibrate("next")) == (True, "")
    for _ in range(150):  # into the springs' winding
        b.step()
    assert b.ask(b.driver.estop(True)) == (True, "")
    cmd, tick = b.step()
    assert cmd.mode == int(DeltaMode.BRAKE) and tick.calibration.state == "aborted"
    assert tick.calibration.reason == "stopped: e-stop pressed"
