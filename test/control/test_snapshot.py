"""Controller snapshots: snapshot() before tick N, restore() into a fresh one, the same commands.

The property a replay of a recorded session rests on: take a controller running in a team
simulation, snapshot it before tick N, build a fresh controller with the same configuration,
payload and grasp, restore the snapshot (through JSON), and feed both the same requests and
measurements from tick N on: the commands are equal (==, every float) for hundreds of ticks, through
a float start-up in progress, in float while a person moves the payload, and through a second
start-up.  The same for the base's Recenterer, and for impedance, motion and stale telemetry on a
single arm.  A malformed dict is refused with a SnapshotError naming the key, and leaves the
controller as it was.
"""
import copy
import dataclasses
import json
import math
import os

import numpy as np
import pytest

from omnid.config import default_config_dir, load_payload, load_robot_config
from omnid.control.arm import ArmKinematics
from omnid.control.arm_controller import ArmControlConfig, ArmController, Mode
from omnid.control.impedance import ImpedanceController
from omnid.control.motion import CartesianTrajectory, MotionController
from omnid.control.recenter import Recenterer
from omnid.control.startup import StartupAverager
from omnid.control.types import ArmMeasurement, ArmMode, Twist2D
from omnid.errors import OmnidError
from omnid.model.delta import inverse_kinematics
from omnid.sim import plant_errors
from omnid.sim.batch import build_team
from omnid.sim.humans import PathTracker
from omnid.snapshot import SnapshotError

CFG = load_robot_config()
KIN = ArmKinematics(CFG.delta, CFG.masses)
PVC = load_payload(os.path.join(default_config_dir(), "payloads", "pvc_pipes.yaml"))
PAPER = plant_errors.load(os.path.join(default_config_dir(), "sim", "paper_plant.yaml"))
RECENTER = dataclasses.replace(CFG.recenter, kp_xy=8.0, kd_xy=0.2)  # pvc_float's
BRAKES_ENGAGED = 0x01  # omnid.link.messages.DeltaStatus.BRAKES_ENGAGED

STROKE = int(round(2 * CFG.control.startup.stroke_period * 100))  # ticks of the start-up stroke
TICKS = 560 + 2 * STROKE
FLOAT_AFTER, APPROX_AFTER = 0, 420 + STROKE  # the tick after which each mode is requested
PUSH_AT = 120 + STROKE  # in float: a person moves the payload
IN_FLOAT = 200 + STROKE
# the control ticks the snapshots are taken before: braked, the float's window, its stroke, the
# float, the approximate float's window, its stroke
SNAPSHOT_TICKS = (1, 30, 140, IN_FLOAT, 440 + STROKE, APPROX_AFTER + 120)


def through_json(state):
    """What a bag gives back: the dict as standard JSON (no NaN), read again."""
    return json.loads(json.dumps(state, allow_nan=False))


class LoggedRecenterer(Recenterer):
    """A Recenterer that keeps every call (the tick's inputs) and every result."""

    def __init__(self, config, log):
        self.log = log
        super().__init__(config)

    def reset(self, command=Twist2D()):
        self.log.append(("reset", (command,), None))
        super().reset(command)

    def step(self, *args, **kwargs):
        out = super().step(*args, **kwargs)
        self.log.append(("step", (args, kwargs), out))
        return out


class Session:
    """A three-robot PVC team simulation with every controller input and output kept, per tick
    and robot, and the snapshots taken before SNAPSHOT_TICKS (through JSON)."""

    def __init__(self):
        sim = build_team(CFG, PVC, PAPER, recenter=RECENTER)
        n = len(sim.links)
        self.measurements = [[] for _ in range(n)]  # per robot, per tick: the ArmMeasurement
        self.commands = [[] for _ in range(n)]
        self.twists = [[] for _ in range(n)]  # the base twist each step used (an input)
        self.recenter_calls = [[] for _ in range(n)]  # per robot, per tick: its calls
        self.snapshots = {}  # tick -> per robot (arm state, recenter state, controller mode)
        self.requests = {}  # tick -> the mode requested just before it
        logs = []
        for link, base in zip(sim.links, sim.bases):
            log = []
            link.recenter = base.driver.recenter = LoggedRecenterer(RECENTER, log)  # one, shared
            logs.append(log)
        sim.taps.append(lambda s: self._tap(s, logs))
        self.sim = sim
        for tick in range(TICKS):
            if tick - 1 in (FLOAT_AFTER, APPROX_AFTER):  # through the drivers: this tick's
                mode = Mode.FLOAT if tick - 1 == FLOAT_AFTER else Mode.APPROX_FLOAT
                assert sim.request(mode) == ["", "", ""]  # (it runs the tick)
                self.requests[tick] = mode
            else:
                sim.control_step()
            if tick == PUSH_AT:  # in float: a person moves the payload 15 cm over 1.5 s
                sim.physics.humans[:] = [PathTracker(sim.t, 1.5, (0.15, 0.05, 0.0),
                                                     max_force=40.0, release=sim.t + 2.0)]

    def _tap(self, sim, logs):
        tick = sim.tick // 8
        for i, link in enumerate(sim.links):
            s = link.last_state
            self.measurements[i].append(ArmMeasurement(
                s.firmware_time, s.proximal_angles, s.actuator_angles, s.gimbal_angles,
                s.spring_torques, True, bool(int(s.status) & BRAKES_ENGAGED)))
            self.commands[i].append(link.last_command)
            self.twists[i].append(link.controller.base_twist)
            self.recenter_calls[i].append(list(logs[i]))
            logs[i][:] = []
        if tick + 1 in SNAPSHOT_TICKS:
            self.snapshots[tick + 1] = [
                (through_json(l.controller.snapshot()), through_json(l.recenter.snapshot()),
                 l.controller) for l in sim.links]

    def fresh_arm(self, i, state):
        ctl = ArmController(ArmKinematics(CFG.delta, CFG.masses), CFG.control, PVC, i)
        ctl.robot = "omnid%d" % (i + 1)  # (its name in messages: the team's, not in the state)
        ctl.restore(state)
        return ctl

    def replay_arm(self, ctl, i, start):
        """The commands of ``ctl`` fed robot i's requests and measurements from tick start on."""
        out = []
        for n in range(start, TICKS):
            if n in self.requests:
                ctl.request(self.requests[n])
            ctl.set_base_twist(self.twists[i][n])
            out.append(ctl.step(self.measurements[i][n]))
        return out


@pytest.fixture(scope="module")
def session():
    return Session()


def test_the_session_goes_through_start_up_float_and_a_second_start_up(session):
    for i in range(3):
        modes = [(c.mode, round(c.f_com[2], 6)) for c in session.commands[i]]
        assert modes[0][0] is ArmMode.BRAKE
        float_ticks = [n for n, c in enumerate(session.commands[i]) if c.mode is ArmMode.TORQUE]
        # the stroke from tick 52 (a 0.5 s window), float after it, approximate float after the
        # second request's window and stroke
        assert 45 <= float_ticks[0] <= 120 and len(float_ticks) >= 400
        assert float_ticks[-1] == TICKS - 1 and APPROX_AFTER + 1 not in float_ticks
        # the bases followed the push: the recenterer stepped, and commanded real speeds
        speeds = [math.hypot(out.v_x, out.v_y) for calls in session.recenter_calls[i]
                  for kind, _, out in calls if kind == "step"]
        assert len(speeds) >= 250 and max(speeds) > 0.05
    by_tick = {n: [(a["mode"], a["running"], a["startup"]["n"]) for a, _, _ in states]
               for n, states in session.snapshots.items()}
    assert [m for m, _, _ in by_tick[1]] == ["brake"] * 3
    assert all(m == "float" and not running and 10 <= n < 40 for m, running, n in by_tick[30])
    assert all(m == "float" and not running for m, running, _ in by_tick[140])
    assert all(a["startup"]["stroke"] is not None for a, _, _ in session.snapshots[140])
    assert all(m == "float" and running for m, running, _ in by_tick[IN_FLOAT])
    assert all(m == "approx_float" and not running and 10 <= n < 40
               for m, running, n in by_tick[440 + STROKE])
    assert all(a["startup"]["stroke"] is not None
               for a, _, _ in session.snapshots[APPROX_AFTER + 120])
    assert [c.controller.mode for c in session.sim.links] == [Mode.APPROX_FLOAT] * 3


@pytest.mark.parametrize("start", SNAPSHOT_TICKS)
def test_a_restored_arm_controller_gives_the_same_commands_exactly(session, start):
    for i in range(3):
        arm_state = session.snapshots[start][i][0]
        fresh = session.fresh_arm(i, arm_state)
        assert fresh.snapshot() == arm_state  # nothing lost on the way in
        replayed = session.replay_arm(fresh, i, start)
        recorded = session.commands[i][start:]
        assert len(replayed) == TICKS - start >= 80
        assert replayed == recorded  # ArmCommand ==: mode, every torque, f_com, reason, flags
        assert fresh.snapshot() == through_json(session.sim.links[i].controller.snapshot())


def test_a_controller_never_restored_or_one_key_off_by_1e9_gives_other_commands(session):
    # The equality above is not vacuous: the state restored is what makes the commands.
    i, start = 0, IN_FLOAT
    state = session.snapshots[start][i][0]
    recorded = session.commands[i][start:]
    fresh = ArmController(ArmKinematics(CFG.delta, CFG.masses), CFG.control, PVC, i)
    assert session.replay_arm(fresh, i, start)[:50] != recorded[:50]
    for key, delta in (("f_const", [0.0, 0.0, 1e-9]), ("weight", 1e-9)):
        off = copy.deepcopy(state)
        off[key] = (off[key] + delta if isinstance(delta, float)
                    else [a + b for a, b in zip(off[key], delta)])
        replayed = session.replay_arm(session.fresh_arm(i, off), i, start)
        assert replayed[0].torques != recorded[0].torques, key
    # mid start-up: 1e-9 N more in the averager's sum changes every float command after it
    off = copy.deepcopy(session.snapshots[30][i][0])
    off["startup"]["sum"][2] += 1e-9
    replayed = session.replay_arm(session.fresh_arm(i, off), i, 30)
    recorded = session.commands[i][30:]
    differ = [n for n, (a, b) in enumerate(zip(replayed, recorded)) if a != b]
    # (the window's sum feeds the stroke's servo; the stroke's own mean then takes over)
    assert len(differ) >= 150 and replayed[:differ[0]] == recorded[:differ[0]]


@pytest.mark.parametrize("start", SNAPSHOT_TICKS)
def test_a_restored_recenterer_gives_the_same_twists_exactly(session, start):
    for i in range(3):
        fresh = Recenterer(RECENTER)
        state = session.snapshots[start][i][1]
        fresh.restore(state)
        assert fresh.snapshot() == state
        steps = 0
        for calls in session.recenter_calls[i][start:]:
            for kind, args, out in calls:
                if kind == "reset":
                    fresh.reset(*args)
                else:
                    assert fresh.step(*args[0], **args[1]) == out
                    steps += 1
        assert steps >= (200 if start < APPROX_AFTER else 80)
        assert fresh.snapshot() == session.sim.links[i].recenter.snapshot()


# --- single arm: impedance, motion, stale telemetry, damping ------------------------------------

def measure(theta, f_load, t, fresh=True, alpha=(0.0, 0.0, 0.0)):
    snap = KIN.evaluate(theta)
    tau = snap.joint_torques(np.add(KIN.f_manip(snap), f_load))
    theta = np.asarray(theta, dtype=float)
    return ArmMeasurement(t, theta, theta + np.asarray(tau) / CFG.sea.stiffness,
                          np.asarray(alpha, dtype=float), np.asarray(tau), fresh)


def wander(k):
    """The wrist's path, tick k: a slow circle about home, so velocities and springs are live."""
    home = CFG.delta.home_position
    x = home + [0.02 * math.sin(0.03 * k), 0.015 * math.cos(0.02 * k) - 0.015,
                0.01 * math.sin(0.05 * k)]
    return inverse_kinematics(CFG.delta, x)


def single_arm_session(config, request, ticks=400, snapshot_at=(1, 57, 150, 260), stale=(),
                       request_after=(0,)):
    """One arm fed ``wander``; ``request(ctl)`` after the ticks ``request_after``; the ticks in
    ``stale`` not fresh.  Returns the measurements, the commands and the snapshots (through
    JSON) by the tick they were taken before."""
    ctl = ArmController(KIN, config)
    ms = [measure(wander(k), (0.0, 0.0, 0.0), 0.01 * k, k not in stale) for k in range(ticks)]
    cmds, snaps = [], {}
    for k, m in enumerate(ms):
        if k in snapshot_at:
            snaps[k] = through_json(ctl.snapshot())
        cmds.append(ctl.step(m))
        if k in request_after:
            assert request(ctl) == (True, "")
    return ms, cmds, snaps


def check_single_arm_replays(config, request, ms, cmds, snaps, request_after=(0,)):
    for start, state in snaps.items():
        fresh = ArmController(KIN, config)
        fresh.restore(state)
        out = []
        for k in range(start, len(ms)):
            out.append(fresh.step(ms[k]))
            if k in request_after:
                request(fresh)
        assert out == cmds[start:], start


def test_impedance_with_damping_and_stale_telemetry_round_trips():
    config = ArmControlConfig(wrist_damping=2.0)
    home = CFG.delta.home_position
    request = lambda c: c.request(Mode.IMPEDANCE, set_point=home + [0.0, 0.0, 0.01])  # noqa: E731
    stale = set(range(100, 130)) | set(range(200, 280))  # the second one brakes after 0.5 s
    again = (0, 300)  # impedance asked for again once the brakes are on
    ms, cmds, snaps = single_arm_session(config, request, stale=stale, request_after=again,
                                         snapshot_at=(0, 1, 57, 110, 150, 230, 290, 305))
    modes = [c.mode for c in cmds]
    assert modes[1:100].count(ArmMode.TORQUE) == 99 and modes[110] is ArmMode.HOLD
    braked = [k for k, c in enumerate(cmds) if c.reason.startswith("telemetry stale for")]
    assert braked[0] == 250 and modes[250:301] == [ArmMode.BRAKE] * 51
    assert modes[301:].count(ArmMode.TORQUE) == 99
    assert snaps[110]["stale_since"] == 1.0 and snaps[57]["impedance"]["x_d"] is not None
    check_single_arm_replays(config, request, ms, cmds, snaps, again)


def test_motion_along_a_cubic_trajectory_round_trips():
    home = CFG.delta.home_position
    traj = CartesianTrajectory([(0.5, home), (1.5, home + [0.02, 0.0, 0.01]),
                                (2.5, home + [0.0, 0.02, -0.01]), (3.0, home)], shape="cubic")
    request = lambda c: c.request(Mode.MOTION, trajectory=traj)  # noqa: E731
    ms, cmds, snaps = single_arm_session(ArmControlConfig(), request)
    assert [c.mode for c in cmds[1:]].count(ArmMode.TORQUE) == 399
    assert snaps[150]["motion"]["trajectory"]["shape"] == "cubic"
    assert len(snaps[150]["motion"]["trajectory"]["waypoints"]) == 4
    check_single_arm_replays(ArmControlConfig(), request, ms, cmds, snaps)


def test_gravity_comp_and_approx_float_start_ups_round_trip_mid_window():
    for mode in (Mode.GRAVITY_COMP, Mode.APPROX_FLOAT):
        request = lambda c, mode=mode: c.request(mode)  # noqa: E731
        # the wrist holds still for the start-up's window, then wanders
        ctl = ArmController(KIN)
        ms = [measure(wander(0 if k < 80 else k - 80), (0.0, 0.0, 5.0), 0.01 * k)
              for k in range(300)]
        cmds, snaps = [], {}
        for k, m in enumerate(ms):
            if k in (1, 30, 55, 120):
                snaps[k] = through_json(ctl.snapshot())
            cmds.append(ctl.step(m))
            if k == 0:
                assert request(ctl) == (True, "")
        assert snaps[30]["startup"]["n"] == 29 and not snaps[30]["running"]
        assert snaps[120]["running"] and cmds[120].mode is ArmMode.TORQUE
        check_single_arm_replays(ArmControlConfig(), request, ms, cmds, snaps)


def test_snapshot_is_plain_json_and_restoring_it_into_itself_changes_nothing(session):
    ctl = session.sim.links[1].controller
    state = ctl.snapshot()
    assert json.loads(json.dumps(state, allow_nan=False)) == state
    kinds = set()

    def walk(v):
        kinds.add(type(v))
        if isinstance(v, dict):
            assert all(isinstance(k, str) for k in v)
            for x in v.values():
                walk(x)
        elif isinstance(v, list):
            for x in v:
                walk(x)
    walk(state)
    assert kinds <= {dict, list, str, float, int, bool, type(None)}
    ctl.restore(copy.deepcopy(state))
    assert ctl.snapshot() == state == ctl.snapshot()
    assert (state["controller"], state["version"], state["mode"]) == ("arm", 1, "approx_float")


# --- malformed snapshots ------------------------------------------------------------------------

def _set(path, value):
    """A change to a snapshot: the value at path (keys) set to value."""
    def change(state):
        *parents, last = path
        inner = state
        for p in parents:
            inner = inner[p]
        inner[last] = value
        return state
    return change


def _delete(path):
    """A change to a snapshot: the key at path removed."""
    def change(state):
        *parents, last = path
        inner = state
        for p in parents:
            inner = inner[p]
        del inner[last]
        return state
    return change


BAD_ARM = [
    ("not a dict", lambda s: None, "expected a dict"),
    ("missing mode", _delete(["mode"]), "'mode'"),
    ("missing xdot", _delete(["xdot"]), "'xdot'"),
    ("unknown key", _set(["velocity_limit"], 1.0), "'velocity_limit'"),
    ("speed not a dict", _set(["speed"], 1.0), "'speed'"),
    ("a mode that does not exist", _set(["mode"], "flying"), "'mode'"),
    ("mode as an enum name", _set(["mode"], "FLOAT"), "'mode'"),
    ("another controller's", _set(["controller"], "recenter"), "'controller'"),
    ("another layout", _set(["version"], 2), "'version'"),
    ("negative release ticks", _set(["releasing"], -1), "'releasing'"),
    ("release ticks as a float", _set(["releasing"], 3.0), "'releasing'"),
    ("running as an int", _set(["running"], 1), "'running'"),
    ("two components", _set(["xdot"], [0.0, 0.0]), "'xdot'"),
    ("a string time", _set(["last_t"], "1.0"), "'last_t'"),
    ("a NaN weight", _set(["weight"], float("nan")), "'weight'"),
    ("an infinite z0", _set(["z0"], float("inf")), "'z0'"),
    ("a boolean in a vector", _set(["f_const"], [0.0, True, 0.0]), "'f_const'"),
    ("f_res None", _set(["f_res"], None), "'f_res'"),
    ("a reason that is not text", _set(["reason"], 3), "'reason'"),
    ("angles past the joint limits", _set(["theta"], [3.0, 3.0, 3.0]), "'theta'"),
    ("startup not a dict", _set(["startup"], []), "'startup'"),
    ("startup count negative", _set(["startup", "n"], -2), "'n'"),
    ("startup sum of three", _set(["startup", "sum"], [0.0, 0.0, 0.0]), "'sum'"),
    ("startup done without samples", _set(["startup", "done"], {"force": [0, 0, 1], "height": 0.3}),
     "'samples'"),
    ("impedance set point of two", _set(["impedance", "x_d"], [0.0, 0.1]), "'x_d'"),
    ("impedance missing force", _delete(["impedance", "force"]), "'force'"),
    ("motion trajectory shape",
     _set(["motion", "trajectory"], {"shape": "zigzag", "waypoints": []}), "'shape'"),
    ("motion trajectory not sorted", _set(["motion", "trajectory"], {
        "shape": "cubic", "waypoints": [[1.0, [0, 0, 0.3]], [0.5, [0, 0, 0.3]]]}), "'trajectory'"),
    ("counter missing ticks", _delete(["counter", "ticks"]), "'ticks'"),
    ("counter negative", _set(["counter", "nonfinite"], -1), "'nonfinite'"),
]


@pytest.mark.parametrize("what, change, key", BAD_ARM, ids=[b[0] for b in BAD_ARM])
def test_a_malformed_arm_snapshot_is_refused_naming_the_key_and_changes_nothing(session, what,
                                                                               change, key):
    # The controller restored into is mid-float; the bad dict is a start-up one (every value
    # differs), so anything half-restored would show.
    ctl = session.fresh_arm(0, session.snapshots[IN_FLOAT][0][0])
    before = ctl.snapshot()
    bad = change(copy.deepcopy(session.snapshots[30][0][0]))
    with pytest.raises(SnapshotError) as err:
        ctl.restore(bad)
    assert isinstance(err.value, OmnidError)
    message = str(err.value)
    assert message.startswith("ArmController.restore: ") and key in message, message
    assert ctl.snapshot() == before
    # and it still steps exactly like the original from there
    assert session.replay_arm(ctl, 0, IN_FLOAT)[:100] == \
        session.commands[0][IN_FLOAT:IN_FLOAT + 100]


BAD_RECENTER = [
    ("not a dict", "nope", "expected a dict"),
    ("missing rate", {"controller": "recenter", "version": 1, "t_prev": None,
                      "error_prev": [0.0, 0.0, 0.0], "command": [0.0, 0.0, 0.0]}, "'rate'"),
    ("an arm's", {"controller": "arm", "version": 1, "t_prev": None, "rate": [0.0] * 3,
                  "error_prev": [0.0] * 3, "command": [0.0] * 3}, "'controller'"),
    ("a NaN rate", {"controller": "recenter", "version": 1, "t_prev": 1.0,
                    "rate": [0.0, float("nan"), 0.0], "error_prev": [0.0] * 3,
                    "command": [0.1, 0.0, 0.0]}, "'rate'"),
    ("a command of two", {"controller": "recenter", "version": 1, "t_prev": 2.0,
                          "rate": [0.0] * 3, "error_prev": [0.0] * 3, "command": [0.1, 0.0]},
     "'command'"),
    ("a string time", {"controller": "recenter", "version": 1, "t_prev": "2.0",
                       "rate": [0.0] * 3, "error_prev": [0.0] * 3, "command": [0.1, 0.0, 0.0]},
     "'t_prev'"),
]


_GAINS = {"kp_xy": 1.5, "kd_xy": 0.1, "kp_yaw": 1.0, "kd_yaw": 0.05}
BAD_RECENTER = [(what, dict(bad, gains=dict(_GAINS)) if isinstance(bad, dict) else bad, key)
                for what, bad, key in BAD_RECENTER] + [
    ("a gain out of range", {"controller": "recenter", "version": 1, "t_prev": 2.0,
                             "rate": [0.0] * 3, "error_prev": [0.0] * 3,
                             "command": [0.1, 0.0, 0.0], "gains": dict(_GAINS, kp_xy=50.0)},
     "kp_xy"),
    ("an unknown gain", {"controller": "recenter", "version": 1, "t_prev": 2.0,
                         "rate": [0.0] * 3, "error_prev": [0.0] * 3,
                         "command": [0.1, 0.0, 0.0], "gains": dict(_GAINS, ki_xy=1.0)},
     "ki_xy"),
]


@pytest.mark.parametrize("what, bad, key", BAD_RECENTER, ids=[b[0] for b in BAD_RECENTER])
def test_a_malformed_recenter_snapshot_is_refused_naming_the_key_and_leaves_it(what, bad, key):
    r = Recenterer(RECENTER)
    r.step(0.0, 0.05, 0.02, 0.1)
    r.step(0.01, 0.051, 0.021, 0.1)
    before = r.snapshot()
    assert before["t_prev"] == 0.01 and before["command"][0] > 0.0
    with pytest.raises(SnapshotError) as err:
        r.restore(bad)
    assert str(err.value).startswith("Recenterer.restore: ") and key in str(err.value)
    assert r.snapshot() == before


def test_the_parts_round_trip_on_their_own():
    avg = StartupAverager(CFG.control.startup)
    for k in range(30):
        avg.add(0.01 * k, (1.0, 2.0, 30.0 + 0.01 * k), 0.3, 0.0)
    twin = StartupAverager(CFG.control.startup)
    twin.restore(through_json(avg.snapshot()))
    for k in range(30, 80):
        for a in (avg, twin):
            a.add(0.01 * k, (1.0, 2.0, 30.0 + 0.01 * k), 0.3, 0.0)
    assert avg.stroking and twin.stroking and twin.snapshot() == avg.snapshot()
    for k in range(80, 260):  # the stroke, restored once more half-way
        if k == 150:
            twin = StartupAverager(CFG.control.startup)
            twin.restore(through_json(avg.snapshot()))
        args = (0.01 * k, (1.0, 2.0, 30.0 + 0.01 * k), (0.0, 0.0, 0.3 + 1e-5 * k),
                (0.0, 0.0, 1e-3), 4.0)
        assert avg.stroke(*args) == twin.stroke(*args)
    assert avg.done is not None and twin.done == avg.done and twin.snapshot() == avg.snapshot()

    imp = ImpedanceController(CFG.control.impedance)
    imp.step(0.0, [0.0, 0.0, 0.3], [0.0, 0.0, 0.0])
    twin_i = ImpedanceController(CFG.control.impedance)
    twin_i.restore(through_json(imp.snapshot()))
    assert not twin_i.x_d.flags.writeable  # read-only, like the original's
    for k in range(1, 50):
        x, v = [0.01 * math.sin(0.1 * k), 0.0, 0.3], [0.1 * math.cos(0.1 * k), 0.0, 0.0]
        assert imp.step(0.01 * k, x, v).tolist() == twin_i.step(0.01 * k, x, v).tolist()

    traj = CartesianTrajectory([(0.0, [0.0, 0.0, 0.3]), (1.0, [0.02, 0.01, 0.32])])
    mot = MotionController(CFG.control.motion)
    mot.set_trajectory(traj)
    L = np.diag([1.5, 1.5, 1.5])
    mot.step(0.1, [0.0, 0.0, 0.3], [0.0, 0.0, 0.0], L)
    twin_m = MotionController(CFG.control.motion)
    twin_m.restore(through_json(mot.snapshot()))
    for k in range(2, 60):
        x = [0.0, 0.0, 0.3 + 0.0003 * k]
        assert mot.step(0.05 * k, x, [0.0, 0.0, 0.006], L).tolist() == \
            twin_m.step(0.05 * k, x, [0.0, 0.0, 0.006], L).tolist()
    assert twin_m.done(3.0, 0.05) == mot.done(3.0, 0.05)
    with pytest.raises(SnapshotError, match="'trajectory'"):
        twin_m.restore(dict(mot.snapshot(), trajectory={"shape": "cubic", "waypoints": []}))
    assert twin_m.snapshot() == mot.snapshot()
