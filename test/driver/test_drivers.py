"""The drivers' pure cores (what delta_node and base_node run inside their link tick) and the
real-time team simulator they drive, without ROS."""
import math
import os
import re

import numpy as np
import pytest

from omnid.config import default_config_dir, load_payload, load_robot_config
from omnid.control.arm import ArmKinematics
from omnid.control.arm_controller import ArmController, Mode
from omnid.control.recenter import Recenterer
from omnid.control.types import ArmMode
from omnid.driver.arm import ArmDriver
from omnid.driver.base import STOP, BaseDriver
from omnid.link.messages import (
    BaseCommandKind,
    BasePoll,
    BaseTelemetry,
    DeltaCalibration,
    DeltaMode,
    DeltaPoll,
    DeltaTelemetry,
    DeviceKind,
)
from omnid.link.poller import LinkState, TickInput
from omnid.link.serial_link import LinkConfig, SerialLink
from omnid.sim import plant_errors
from omnid.sim.batch import build_team
from omnid.sim.realtime import RealTimeTeam

CFG = load_robot_config()
PVC = load_payload(os.path.join(default_config_dir(), "payloads", "pvc_pipes.yaml"))
PAPER = plant_errors.load(os.path.join(default_config_dir(), "sim", "paper_plant.yaml"))


def braked_telemetry():
    """A real telemetry frame: the first reply of a preloaded team's Delta firmware."""
    sim = build_team(CFG, PVC, PAPER)
    sim.control_step()
    return sim.links[0].last_telemetry


def tick(n, telemetry, fresh=True, state=LinkState.OK, age=0.0, now=None):
    return TickInput(n, now if now is not None else n / 100.0, state, telemetry, fresh, age)


def test_arm_driver_applies_requests_inside_the_tick_and_brakes_without_telemetry():
    ctrl = ArmController(ArmKinematics(CFG.delta, CFG.masses), CFG.control, PVC, 0)
    drv = ArmDriver(CFG, ctrl)
    assert drv.command(tick(1, None, fresh=False, state=LinkState.CONNECTING)).mode == \
        int(DeltaMode.BRAKE)
    assert drv.last.command.reason == "no telemetry yet"
    t = braked_telemetry()
    drv.command(tick(2, t))
    r = drv.request(Mode.GRAVITY_COMP)
    assert r.result is None and ctrl.mode is Mode.BRAKE  # nothing until the next tick
    drv.command(tick(3, t))
    assert r.wait(0.0) == (True, "") and ctrl.mode is Mode.GRAVITY_COMP
    assert drv.last.requests == (("gravity_comp", True, ""),)
    refused = drv.request(Mode.MOTION)
    drv.command(tick(4, t))
    accepted, reason = refused.wait(0.0)  # a third of the PVC assembly is on this wrist
    assert not accepted and "beyond the arm's own weight" in reason
    # its share, 56.7 N by the file, plus what the set-down left its wrist's friction holding
    carried = float(re.search(r"carries ([0-9.]+) N", reason).group(1))
    assert 56.7 - 1.0 < carried < 56.7 + 1.0, reason
    # the wrist is where the kinematics put the gimbal centre: 0.42 m up at home, 2.9 cm lower
    # where the set-down left it (the payload's share on the braked springs)
    assert drv.last.wrist[2] == pytest.approx(0.42 - 0.029, abs=2e-3)
    drv.shut_down()
    cmd = drv.command(tick(5, t))
    assert cmd.mode == int(DeltaMode.BRAKE) and ctrl.mode is Mode.BRAKE


def test_arm_driver_retunes_in_order_with_mode_requests_and_snapshots_on_schedule():
    ctrl = ArmController(ArmKinematics(CFG.delta, CFG.masses), CFG.control, PVC, 0)
    drv = ArmDriver(CFG, ctrl, snapshot_every=100)
    t = braked_telemetry()
    drv.command(tick(1, None, fresh=False, state=LinkState.CONNECTING))
    assert drv.last.snapshot is None  # nothing to snapshot before telemetry
    drv.command(tick(2, t))
    assert drv.last.snapshot is not None and drv.last.snapshot["mode"] == "brake"
    first = drv.request(Mode.GRAVITY_COMP)
    tune = drv.retune({"wrist_damping": 12.5})
    bad = drv.retune({"wrist_damping": 500.0})
    assert ctrl.gains()["wrist_damping"] == CFG.control.wrist_damping  # not before the tick
    drv.command(tick(3, t))
    assert first.wait(0.0) == (True, "") and tune.wait(0.0) == (True, "")
    accepted, reason = bad.wait(0.0)
    assert not accepted and "wrist_damping" in reason and "0..30" in reason
    assert ctrl.gains()["wrist_damping"] == 12.5
    assert drv.last.requests == (("gravity_comp", True, ""),)
    after = dict(ctrl.gains(), wrist_damping=12.5)
    assert drv.last.retunes == (({"wrist_damping": 12.5}, True, "", after),
                                ({"wrist_damping": 500.0}, False, reason, after))
    assert drv.last.snapshot is None
    for n in range(4, 103):
        drv.command(tick(n, t))
        assert (drv.last.snapshot is not None) == (n == 102), n  # every 100 ticks after tick 2
    assert drv.last.snapshot["gains"]["wrist_damping"] == 12.5


def test_base_driver_retunes_its_recentering_gains_inside_the_tick():
    drv = BaseDriver(CFG.base, Recenterer(CFG.recenter))
    r = drv.retune({"kp_xy": 4.0, "kd_xy": 0.2})
    assert drv.recenter.gains()["kp_xy"] == CFG.recenter.kp_xy
    drv.command(tick(1, base_telemetry(), now=1.0))
    assert r.wait(0.0) == (True, "") and drv.recenter.gains()["kp_xy"] == 4.0
    assert drv.last.retunes == (({"kp_xy": 4.0, "kd_xy": 0.2}, True, "",
                                 dict(drv.recenter.gains(), kp_xy=4.0, kd_xy=0.2)),)
    refused = drv.retune({"v_max": 3.0})  # a limit, not a tunable gain
    drv.command(tick(2, base_telemetry(), now=1.01))
    accepted, reason = refused.wait(0.0)
    assert not accepted and "unknown gain 'v_max'" in reason


def test_arm_driver_takes_set_points_and_trajectories_near_the_wrist_when_used():
    import dataclasses
    ctrl = ArmController(ArmKinematics(CFG.delta, CFG.masses), CFG.control)
    drv = ArmDriver(CFG, ctrl)
    bare = build_team(CFG, None, PAPER)  # one Omnid, nothing on its wrist
    bare.control_step()
    t = bare.links[0].last_telemetry

    def at(us):  # the same reply, its firmware clock at ``us``
        return dataclasses.replace(t, firmware_time_us=us)
    drv.command(tick(1, at(1000000)))
    wrist = list(drv.last.wrist)
    home = [float(v) for v in CFG.delta.home_position]
    far = drv.set_point([home[0] + 0.2, home[1], home[2]])  # 20 cm out: past the 15 cm sphere
    step = drv.set_point([wrist[0] + 0.05, wrist[1], wrist[2]])  # inside, but 5 cm away
    drv.command(tick(2, at(1010000)))
    accepted, reason = far.wait(0.0)
    assert not accepted and "outside the 0.15 m workspace sphere" in reason
    assert step.wait(0.0) == (True, "")  # kept for the next impedance request
    r = drv.request(Mode.IMPEDANCE)
    drv.command(tick(3, at(1020000)))
    accepted, reason = r.wait(0.0)  # a 5 cm step of the spring: refused when it would be used
    assert not accepted and "50 mm from the wrist (at most 20 mm" in reason
    near = [wrist[0] + 0.01, wrist[1], wrist[2]]
    drv.set_point(near)
    r = drv.request(Mode.IMPEDANCE)
    drv.command(tick(4, at(1030000)))
    assert r.wait(0.0) == (True, "")
    np.testing.assert_allclose(ctrl.impedance.x_d, near)
    # a trajectory given long before it is used starts when the request takes it
    up = [wrist[0], wrist[1], wrist[2] + 0.03]
    go = drv.follow([(0.0, wrist), (2.0, up)])
    drv.request(Mode.HOLD)
    drv.command(tick(5, at(1040000)))
    assert go.wait(0.0) == (True, "")
    for k in range(6, 50):  # 0.44 s later
        drv.command(tick(k, at(1000000 + 10000 * (k - 1))))
    motion = drv.request(Mode.MOTION)
    drv.command(tick(50, at(1490000)))
    assert motion.wait(0.0) == (True, "")
    traj = ctrl.motion.trajectory
    np.testing.assert_allclose(traj.evaluate(1.49)[0], wrist, atol=1e-9)  # from this tick
    np.testing.assert_allclose(traj.evaluate(3.49)[0], up, atol=1e-12)
    assert drv.request(Mode.MOTION) is not None  # used once: nothing kept for another
    drv.command(tick(51, at(1500000)))
    assert not drv.last.requests[0][1] and "no trajectory" in drv.last.requests[0][2]
    wrong = drv.follow([(0.0, up), (1.0, wrist)])  # in motion: taken now, must start here
    drv.command(tick(52, at(1510000)))
    accepted, reason = wrong.wait(0.0)
    assert not accepted and "first waypoint" in reason and ctrl.motion.trajectory is traj


def test_the_inputs_a_driver_keeps_go_with_its_snapshot():
    import dataclasses
    bare = build_team(CFG, None, PAPER)
    bare.control_step()
    t = bare.links[0].last_telemetry
    twins = []
    for _ in range(2):
        ctrl = ArmController(ArmKinematics(CFG.delta, CFG.masses), CFG.control)
        twins.append(ArmDriver(CFG, ctrl, snapshot_every=100))
    a, b = twins
    a.command(tick(1, t))
    wrist = list(a.last.wrist)
    a.follow([(0.0, wrist), (1.0, [wrist[0], wrist[1], wrist[2] + 0.02])])
    a.command(tick(2, t))  # kept for a later motion request
    snap = a.controller.snapshot()
    snap["driver"] = a.driver_snapshot()
    driver_state = snap.pop("driver")
    b.controller.restore(snap)
    b.restore_driver(driver_state)
    for d in twins:
        d.request(Mode.MOTION)
    for k in range(3, 30):
        tk = dataclasses.replace(t, firmware_time_us=t.firmware_time_us + 10000 * k)
        assert a.command(tick(k, tk)) == b.command(tick(k, tk)), k
        if k == 3:  # the restored one took the kept trajectory too
            assert a.last.requests == b.last.requests == (("motion", True, ""),)
            assert list(a.controller.motion.trajectory.evaluate(1.0)[0]) == \
                list(b.controller.motion.trajectory.evaluate(1.0)[0])


def test_a_request_its_asker_gave_up_on_never_happens():
    ctrl = ArmController(ArmKinematics(CFG.delta, CFG.masses), CFG.control, PVC, 0)
    drv = ArmDriver(CFG, ctrl)
    t = braked_telemetry()
    drv.command(tick(1, t))
    late = drv.request(Mode.GRAVITY_COMP)
    accepted, reason = late.wait(0.0)  # nobody ticked: the asker is told no, and it is withdrawn
    assert not accepted and "withdrawn" in reason
    drv.command(tick(2, t))
    assert ctrl.mode is Mode.BRAKE and drv.last.requests == ()


def test_arm_driver_times_stale_ticks_by_the_telemetry_age():
    ctrl = ArmController(ArmKinematics(CFG.delta, CFG.masses), CFG.control, PVC, 0)
    drv = ArmDriver(CFG, ctrl)
    t = braked_telemetry()
    state = t.to_state(drv.calibration)
    m = drv.measurement(tick(9, t, fresh=False, age=0.3), state)
    assert not m.fresh and m.t == pytest.approx(state.firmware_time + 0.3)
    assert m.firmware_braked  # the preloaded team starts braked


def base_telemetry(ticks=(0, 0, 0, 0), speeds=(0.0, 0.0, 0.0, 0.0)):
    return BaseTelemetry(ticks, speeds, 0, 0, 0)


def test_base_driver_recenters_only_under_a_fresh_compliant_wrist():
    drv = BaseDriver(CFG.base, Recenterer(CFG.recenter))
    tel = base_telemetry()
    assert drv.command(tick(1, tel, now=1.0)) == STOP
    assert drv.last.reason == "no recent wrist state from the Delta"
    drv.set_wrist(1.0, 0.05, 0.0, 0.0, compliant=False)
    assert drv.command(tick(2, tel, now=1.01)) == STOP and "not compliant" in drv.last.reason
    drv.set_wrist(1.02, 0.05, 0.0, 0.0, compliant=True)
    drv.command(tick(3, tel, now=1.03))  # the recenterer's first step: its clock starts
    drv.set_wrist(1.03, 0.05, 0.0, 0.0, compliant=True)
    cmd = drv.command(tick(4, tel, now=1.04))
    assert cmd.kind == int(BaseCommandKind.TWIST) and cmd.values[0] > 0  # toward the wrist
    assert cmd.values[0] <= CFG.recenter.a_max * 0.01 + 1e-12  # within the acceleration limit
    assert drv.command(tick(5, tel, now=1.5)) == STOP  # that wrist state is 0.47 s old
    drv.set_wrist(1.5, 0.05, 0.0, 0.0, compliant=True)
    assert drv.command(tick(6, tel, state=LinkState.STALE, now=1.51)) == STOP
    assert drv.last.reason == "link stale"


def test_base_driver_limits_cmd_vel_and_stops_when_it_goes_stale():
    drv = BaseDriver(CFG.base, Recenterer(CFG.recenter), source="cmd_vel")
    tel = base_telemetry()
    drv.set_cmd_vel(0.0, 3.0, 4.0, 9.0)  # 5 m/s and 9 rad/s asked
    cmd = drv.command(tick(1, tel, now=0.1))
    vx, vy, wz = cmd.values[:3]
    assert math.hypot(vx, vy) == pytest.approx(CFG.recenter.v_max, rel=1e-6)
    assert vx / vy == pytest.approx(0.75, rel=1e-6)  # the direction kept
    assert wz == pytest.approx(CFG.recenter.omega_max, rel=1e-6)
    assert drv.command(tick(2, tel, now=0.61)) == STOP and drv.last.reason == "no recent cmd_vel"


def test_base_driver_follows_a_trajectory_from_when_it_takes_it():
    from omnid.control.base_trajectory import BaseTrajectoryTracker, TrajectoryPoint
    drv = BaseDriver(CFG.base, Recenterer(CFG.recenter), source="trajectory",
                     tracker=BaseTrajectoryTracker(CFG.base_trajectory))
    tel = base_telemetry()
    assert drv.command(tick(1, tel, now=5.0)) == STOP and drv.last.reason == "no trajectory"
    r = drv.follow([TrajectoryPoint(0.0, 0.0, 0.0, 0.0, 0.1, 0.0, 0.0),
                    TrajectoryPoint(2.0, 0.2, 0.0, 0.0, 0.1, 0.0, 0.0)])
    drv.command(tick(2, tel, now=5.01))
    assert r.wait(0.0) == (True, "")
    assert drv.tracker.times == [5.01, 7.01]  # from the tick that took it
    for k in range(3, 40):
        cmd = drv.command(tick(k, tel, now=5.0 + 0.01 * (k - 1)))
    assert drv.last.reason == "" and cmd.kind == int(BaseCommandKind.TWIST)
    assert 0.1 < cmd.values[0] <= CFG.base_trajectory.v_max  # feed-forward plus the lag
    bad = drv.follow([TrajectoryPoint(1.0, 0.0, 0.0, 0.0), TrajectoryPoint(0.5, 0.1, 0.0, 0.0)])
    drv.command(tick(40, tel, now=5.4))
    accepted, reason = bad.wait(0.0)
    assert not accepted and reason.startswith("trajectory:")
    assert drv.tracker.times == [5.01, 7.01]  # the old one kept


def test_a_path_becomes_points_timed_from_its_stamp_with_central_differences():
    from omnid.driver.base import path_points

    def q(yaw):
        return (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
    pts = path_points([(0.0, 0.0, 0.0) + q(0.0), (1.0, 0.1, 0.0) + q(0.2),
                       (2.0, 0.3, 0.1) + q(0.4)])
    assert [p.t for p in pts] == [0.0, 1.0, 2.0]
    assert pts[1].yaw == pytest.approx(0.2, abs=1e-12)
    assert (pts[1].vx, pts[1].vy, pts[1].omega) == pytest.approx((0.15, 0.05, 0.2), abs=1e-12)
    assert (pts[0].vx, pts[2].vx) == (0.0, 0.0)  # at rest at both ends
    for bad in ([], [(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)]):
        with pytest.raises(ValueError):
            path_points(bad)


def test_a_tripped_base_watchdog_is_cleared_by_the_next_twist_and_counted():
    from omnid.link.messages import BaseStatus, CommandFlags
    drv = BaseDriver(CFG.base, Recenterer(CFG.recenter), source="cmd_vel")
    drv.set_cmd_vel(1.0, 0.1, 0.0, 0.0)
    assert drv.command(tick(1, base_telemetry(), now=1.0)).flags == 0
    tripped = BaseTelemetry((0, 0, 0, 0), (0.0,) * 4,
                            int(BaseStatus.WATCHDOG | BaseStatus.STOPPED), 0, 0)
    cmd = drv.command(tick(2, tripped, now=1.01))
    assert cmd.kind == int(BaseCommandKind.TWIST)
    assert cmd.flags == int(CommandFlags.RELEASE_BRAKES) and drv.watchdog_trips == 1
    drv.command(tick(3, tripped, now=1.02))  # still latched (the clearing command in flight)
    assert drv.watchdog_trips == 1  # one trip, counted once
    assert drv.command(tick(4, base_telemetry(), now=1.03)).flags == 0  # cleared


def test_base_driver_odometry_from_the_counters():
    drv = BaseDriver(CFG.base, Recenterer(CFG.recenter), source="stop")
    drv.command(tick(1, base_telemetry((0, 0, 0, 0))))
    n = CFG.base.encoder_ticks_per_rev  # one revolution of every wheel: straight ahead 2 pi r
    drv.command(tick(2, base_telemetry((n, n, n, n))))
    assert drv.last.pose.x == pytest.approx(2 * math.pi * CFG.base.wheel_radius, rel=1e-9)
    assert drv.last.pose.y == pytest.approx(0.0, abs=1e-12)


def test_the_real_time_team_serves_every_firmware_and_injects_faults(tmp_path):
    sim = build_team(CFG, PVC, PAPER)
    team = RealTimeTeam(sim, str(tmp_path))
    with team:
        delta = SerialLink(LinkConfig(port=team.link_path(1, "delta"), address=0x10,
                                      kind=DeviceKind.DELTA, reply_timeout=0.05))
        base = SerialLink(LinkConfig(port=team.link_path(2, "base"), address=0x20,
                                     kind=DeviceKind.BASE, reply_timeout=0.05))
        for link in (delta, base):
            link.open()
            link.handshake()
        try:
            assert delta.request(DeltaPoll(), DeltaTelemetry) is not None
            assert base.request(BasePoll(), BaseTelemetry) is not None
            team.stop_device(1, "delta")
            assert delta.request(DeltaPoll(), DeltaTelemetry) is None  # silence
            team.start_device(1, "delta")
            assert delta.request(DeltaPoll(), DeltaTelemetry) is not None
            team.garble(1, "delta", 1)
            assert delta.request(DeltaPoll(), DeltaTelemetry) is None  # the CRC catches it
            assert delta.stats.snapshot()["errors"]["crc"] == 1
            assert delta.request(DeltaPoll(), DeltaTelemetry) is not None
        finally:
            delta.close()
            base.close()
        truth = team.truth()
    # the braked, preloaded team held the payload while it ran in real time
    assert sum(truth["support"]) == pytest.approx(15.6 * 9.81, rel=5e-3)
    assert truth["t"] > 0.0
    with pytest.raises(ValueError):
        team.stop_device(3, "delta")


def test_the_real_time_team_counts_a_watchdog_trip_and_when_it_came(tmp_path):
    """A Delta commanded once and then left: its watchdog trips 50 ms (40 loop ticks) after the
    command on its own clock, recorded with the wall clock's gap (sim_node's sim/realtime)."""
    from support import wait_until

    from omnid.link.messages import DeltaCommand
    team = RealTimeTeam(build_team(CFG, PVC, PAPER), str(tmp_path))
    with team:
        delta = SerialLink(LinkConfig(port=team.link_path(0, "delta"), address=0x10,
                                      kind=DeviceKind.DELTA, reply_timeout=0.05))
        delta.open()
        try:
            delta.handshake()
            assert team.trips == [] and team.timing()["watchdog_trips"] == 0
            delta.send(DeltaCommand(int(DeltaMode.HOLD)))
            wait_until(lambda: team.trips, 5.0, "the watchdog's trip")
        finally:
            delta.close()
    (trip,) = team.trips
    assert (trip.robot, trip.device) == (0, "delta")
    assert trip.firmware_s == pytest.approx(0.05, abs=1e-9)
    assert trip.wall_s >= 0.045  # (more when the loop fell behind meanwhile)
    assert team.timing()["watchdog_trips"] == 1


def test_the_robots_stop_stops_the_base_whatever_its_source():
    drv = BaseDriver(CFG.base, Recenterer(CFG.recenter), source="cmd_vel")
    tel = base_telemetry()
    drv.set_cmd_vel(0.0, 0.2, 0.0, 0.0)
    assert drv.command(tick(1, tel, now=0.1)) != STOP
    drv.set_stopped(True)  # its Delta node's stop (DeltaState.stopped)
    assert drv.command(tick(2, tel, now=0.2)) == STOP
    assert (drv.last.source, drv.last.reason) == ("stop", "stopped")  # recorded as such
    drv.set_stopped(False)
    drv.set_cmd_vel(0.25, 0.2, 0.0, 0.0)
    assert drv.command(tick(3, tel, now=0.3)) != STOP and drv.last.source == "cmd_vel"


def test_base_driver_feeds_its_odometry_forward_and_records_the_twist_it_used():
    # the base already moving at 0.2 m/s with the wrist at rest 5 cm ahead: with feedforward 0.9
    # the command adds 0.9 x 0.2 m/s to the PD's, within the acceleration limit from 0.2 m/s
    import dataclasses

    from omnid.control.recenter import Twist2D
    ff = dataclasses.replace(CFG.recenter, feedforward=0.9, a_max=100.0)
    out = {}
    for name, config in (("pd", dataclasses.replace(ff, feedforward=0.0)), ("ff", ff)):
        drv = BaseDriver(CFG.base, Recenterer(config))
        drv.recenter.reset(Twist2D(0.2, 0.0, 0.0))
        drv.odometry.twist = (0.2, 0.0, 0.0)  # (no fresh telemetry: the odometry is kept)
        drv.set_wrist(1.0, 0.05, 0.0, 0.0, compliant=True)
        drv.command(tick(1, None, fresh=False, now=1.0))  # the recenterer's clock starts
        drv.set_wrist(1.01, 0.05, 0.0, 0.0, compliant=True)
        drv.command(tick(2, None, fresh=False, now=1.01))
        out[name] = (drv.last.command[0], drv.last.odom_twist)
    assert out["ff"][0] - out["pd"][0] == pytest.approx(0.9 * 0.2, abs=1e-12)
    assert out["ff"][1] == (0.2, 0.0, 0.0)  # what base/tick records, and a replay sets back


def test_a_base_twist_not_heard_for_0_2_s_is_zero_to_the_controller_and_recorded():
    from omnid.driver.arm import ArmDriver
    ctrl = ArmController(ArmKinematics(CFG.delta, CFG.masses), CFG.control, PVC, 0)
    drv = ArmDriver(CFG, ctrl)
    tel = braked_telemetry()
    drv.base_twist((0.2, 0.0, 0.0))
    drv.command(tick(1, tel))
    assert ctrl.base_twist == (0.2, 0.0, 0.0)
    assert drv.last.inputs == (("base_twist", {"twist": [0.2, 0.0, 0.0]}, True, ""),)
    drv.base_twist((0.2, float("nan"), 0.0))  # counted and dropped
    drv.base_twist((0.2,))
    assert drv.bad_twists == 2
    for n in range(2, 22):  # 0.2 s of ticks without one: the last kept
        drv.command(tick(n, tel))
    assert ctrl.base_twist == (0.2, 0.0, 0.0)
    drv.command(tick(22, tel))  # then zero, recorded (a replay applies it from the record)
    assert ctrl.base_twist == (0.0, 0.0, 0.0)
    assert drv.last.inputs == (("base_twist", {"twist": [0.0, 0.0, 0.0]}, True, ""),)


def test_a_restored_controller_keeps_its_configured_oscillation_observer():
    import dataclasses

    from omnid.safety.guards import OscillationConfig
    config = dataclasses.replace(CFG.control, oscillation=OscillationConfig(min_amplitude=0.05,
                                                                            periods=5))
    a = ArmController(ArmKinematics(CFG.delta, CFG.masses), config, PVC, 0)
    b = ArmController(ArmKinematics(CFG.delta, CFG.masses), config, PVC, 0)
    b.restore(a.snapshot())
    assert b.oscillation.config == config.oscillation


def test_the_drivers_check_refuses_a_crc_valid_reply_they_cannot_convert():
    """Issue 17: an out-of-range encoder reading in a CRC-valid frame raised through the poller;
    each driver's check (DevicePoller's ``check``) now refuses it, and the poller counts it as a
    lost reply (test/link/test_poller.py)."""
    import dataclasses

    from omnid.model.sea import EncoderError
    drv = ArmDriver(CFG, ArmController(ArmKinematics(CFG.delta, CFG.masses), CFG.control, PVC, 0))
    good = braked_telemetry()
    state = drv.check(good)
    assert np.allclose(state.proximal_angles, good.to_state(drv.calibration).proximal_angles)
    for bad, error in ((dataclasses.replace(good, proximal_ticks=(1 << 23, 0, 0)), EncoderError),
                       (dataclasses.replace(good, gimbal_ticks=(0, 4096, 0)), EncoderError),
                       (dataclasses.replace(good, actuator_ticks=(0, 0, -1)), EncoderError),
                       (dataclasses.replace(good, status=0x0100), ValueError)):
        with pytest.raises(error):
            drv.check(bad)
    drv.check(dataclasses.replace(good, status=0xFF))  # (every bit the protocol names)
    # a NaN or infinite measured torque in a CRC-valid reply reached the record and the bag
    for torques in ((math.nan, 0.0, 0.0), (0.0, math.inf, 0.0), (0.0, 0.0, -math.inf)):
        with pytest.raises(ValueError, match="joint torques .*: not finite"):
            drv.check(dataclasses.replace(good, joint_torques=torques))
    drv.check(dataclasses.replace(good, joint_torques=(9.0, -9.0, 1e30)))  # (finite: recorded)
    base = BaseDriver(CFG.base, Recenterer(CFG.recenter))
    base.check(base_telemetry())
    with pytest.raises(ValueError, match="non-finite"):
        base.check(base_telemetry(speeds=(0.0, math.nan, 0.0, 0.0)))
    with pytest.raises(ValueError, match="0x0020: bits no firmware"):
        base.check(dataclasses.replace(base_telemetry(), status=0x20))


def test_a_missed_reply_inside_the_stale_tier_puts_nothing_on_the_wire():
    """The driver's answer to a missed reply while the link is OK (omnid.yaml's
    keep_on_missed_reply): None, which the poller sends nothing for; once stale, the hold."""
    from omnid.scenarios import common as S
    from omnid.sim.batch import Recorder
    assert CFG.control.keep_on_missed_reply
    sim = build_team(CFG, PVC, PAPER)
    assert S.start_float(sim, Recorder(sim), 4.0) == ""
    link = sim.links[0]
    drv, tel = link.driver, link.last_telemetry
    assert drv.last.command.mode is ArmMode.TORQUE
    n = drv.last.tick + 1
    assert drv.command(TickInput(n, n / 100.0, LinkState.OK, tel, False, 0.01, 1)) is None
    assert not drv.last.command.sent and "nothing sent" in drv.last.command.reason
    held = drv.command(TickInput(n + 1, (n + 1) / 100.0, LinkState.STALE, tel, False, 0.02, 3))
    assert held is not None and held.mode == int(DeltaMode.HOLD)


def test_an_uncalibrated_arm_refuses_every_torque_mode_and_holds():
    """Issue 19, item 4: without a calibration a real arm ran its torque modes on the nominal
    zeros.  delta_node sets the driver's torque_refusal then (unless the port is an emulator's
    pty or ~allow_uncalibrated): every torque mode is refused with it, hold and brake are not."""
    ctrl = ArmController(ArmKinematics(CFG.delta, CFG.masses), CFG.control, PVC, 0)
    drv = ArmDriver(CFG, ctrl)
    drv.torque_refusal = "omnid1 has no calibration (x)"
    t = braked_telemetry()
    drv.command(tick(1, t))
    for n, mode in enumerate((Mode.GRAVITY_COMP, Mode.FLOAT, Mode.APPROX_FLOAT,
                              Mode.IMPEDANCE, Mode.MOTION)):
        r = drv.request(mode)
        drv.command(tick(2 + n, t))
        assert r.wait(0.0) == (False, "refused %s: omnid1 has no calibration (x)" % mode.value)
    r = drv.request(Mode.HOLD)
    drv.command(tick(10, t))
    assert r.wait(0.0) == (True, "")  # (a braked arm stays braked until a mode releases it)
    drv.torque_refusal = ""
    r = drv.request(Mode.GRAVITY_COMP)
    drv.command(tick(11, t))
    assert r.wait(0.0) == (True, "")


def test_an_emulators_port_is_a_pty_and_an_adapter_is_not(tmp_path):
    from omnid.link.serial_link import emulated_port
    master, slave = os.openpty()
    try:
        link = tmp_path / "delta"
        link.symlink_to(os.ttyname(slave))  # the emulators' stable names are links to ptys
        assert emulated_port(os.ttyname(slave)) and emulated_port(str(link))
    finally:
        os.close(master)
        os.close(slave)
    assert not emulated_port("/dev/null") and not emulated_port(str(tmp_path / "absent"))


def test_no_set_point_on_the_wire_exceeds_the_torque_limit_after_the_calibration():
    """The controller holds its torques within sea.torque_limit in the springs' true units; a
    calibration's gain and zero (a spring 10 % softer, a zero 2000 counts off) turned a 9 Nm
    command into a 10.09 Nm set-point.  The wire is now held within the limit, and a NaN still
    reaches the encoder (which refuses it: the poller brakes), never a clamped -9 Nm."""
    from omnid.control.types import ArmCommand
    from omnid.driver.arm import to_delta_command
    from omnid.model import sea
    limit = CFG.sea.torque_limit
    soft = tuple(0.9 * CFG.sea.stiffness for _ in range(3))
    cal = DeltaCalibration((0, 0, 0), (2000, 2000, (1 << 23) - 2000), spring=CFG.sea,
                           joint_stiffness=soft)
    assert not cal.nominal
    over = cal.firmware_torques((limit, limit, -limit))
    assert over[0] > limit + 1.0 and over[2] < -limit  # (the case as it went out before)
    for torques in ((limit, limit, -limit), (-limit, 0.5 * limit, limit), (1.0, -2.0, 3.0)):
        sent = to_delta_command(ArmCommand(ArmMode.TORQUE, torques), cal, limit)
        assert all(abs(t) <= limit for t in sent.torques), sent.torques
        inside = cal.firmware_torques(torques)
        assert sent.torques == tuple(max(-limit, min(limit, t)) for t in inside)
    # within the limit nothing changes, calibrated or nominal
    assert to_delta_command(ArmCommand(ArmMode.TORQUE, (1.0, -2.0, 3.0)), cal, limit).torques \
        == cal.firmware_torques((1.0, -2.0, 3.0))
    assert to_delta_command(ArmCommand(ArmMode.TORQUE, (8.0, -9.0, 3.0)), None, limit).torques \
        == (8.0, -9.0, 3.0)
    nan = to_delta_command(ArmCommand(ArmMode.TORQUE, (math.nan, 0.0, 0.0)), cal, limit)
    assert math.isnan(nan.torques[0])
    assert to_delta_command(ArmCommand(ArmMode.BRAKE, (9.0, 9.0, 9.0)), cal, limit).torques == (
        0.0, 0.0, 0.0)
    assert sea.RATED_TORQUE >= limit
