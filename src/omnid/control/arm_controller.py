"""The manipulator controller of one Omnid: its modes, their start-up phases, the safety layer.

Modes (docs/safe_states.md has the table of triggers):
- ``brake``: the motors' brakes on, the springs carry the load (faults, non-finite data).
- ``hold``: the actuators held where they are (firmware hold), the springs keep carrying the
  load (refusals, stale telemetry, singular layouts, stop requests).
- ``gravity_comp``: f_com = f_manip + f_res (the start-up residual)            ("walk the dog")
- ``float``: f_com = f_manip + f_pay + f_rest                           (payload float mode)
- ``approx_float``: f_com = f_manip + f'_pay + f_spring + f_rest   (approximate payload float)
- ``impedance`` / ``motion``: f_com = f_manip + the controller's force.
Every torque mode adds the optional wrist damping -D xdot (zero by default) and passes the safety
layer: the support (f_manip + payload terms) is kept first, the rest scaled down, torques ramped
between ticks (bumpless), never beyond the SEA limit.

The pieces: the laws are pure functions (omnid.control.laws; boundary, impedance, motion in
their own modules), the guards one object (omnid.control.arm_guards.ArmGuards), the config
omnid.control.arm_config; here is the mode machine (``request`` and ``_enter``, its one
transition), the tick (``_step``: the measurement's checks, the brakes, the start-up, the law,
f_rest, the dampings and guards, the torque limits), and the controller's own state, one
dataclass (``ArmState``).

``step(measurement)`` is a function of the measurement and the object's declared state; mode
requests are inputs too (``request``), so a recorded session replays to identical commands.
``snapshot()`` gives that state as a JSON-ready dict and ``restore()`` takes it back, so a replay
can start in the middle of a recording (the simulator's bags carry one every second).
"""
import dataclasses
import enum
import math
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union, cast

from omnid.control import laws
from omnid.control.arm import ArmKinematics, ArmKinematicsError, ArmSnapshot
from omnid.control.arm_config import ArmControlConfig
from omnid.control.arm_guards import ArmGuards, carried_mass, force_capacity
from omnid.control.boundary import BoundaryConfig, boundary_force
from omnid.control.float_check import weight_check
from omnid.control.gains import ARM_GAINS, GainError
from omnid.control.gains import check as check_gains
from omnid.control.gains import values as gain_values
from omnid.control.impedance import ImpedanceController
from omnid.control.laws import add, scale
from omnid.control.limits import (
    TorqueCounter,
    is_finite_command,
    ramp_floats,
    shape_floats,
)
from omnid.control.motion import CartesianTrajectory, MotionController
from omnid.control.settle import Settle
from omnid.control.startup import StartupAverager
from omnid.control.types import STARTUP_STROKE, ArmCommand, ArmMeasurement, ArmMode
from omnid.errors import OmnidError
from omnid.model.dynamics import GRAVITY
from omnid.model.float_share import FloatShare
from omnid.model.payload import Payload, ShareStatus
from omnid.model.rotations import Floats
from omnid.safety.constraints import ConstraintStack, Verdict
from omnid.safety.drift import DriftGuard
from omnid.safety.drift import estimate as drift_estimate
from omnid.safety.guards import OscillationObserver
from omnid.safety.spin import SpinGuard
from omnid.safety.stiffness import mode_stiffness, stiffness_refusal
from omnid.snapshot import SnapshotError, decode, decode_snapshot, encode, encode_snapshot, older

Vec3 = Tuple[float, float, float]
ZERO = (0.0, 0.0, 0.0)


class Mode(enum.Enum):
    BRAKE = "brake"
    HOLD = "hold"
    GRAVITY_COMP = "gravity_comp"
    FLOAT = "float"
    APPROX_FLOAT = "approx_float"
    IMPEDANCE = "impedance"
    MOTION = "motion"


STARTUP_MODES = (Mode.GRAVITY_COMP, Mode.FLOAT, Mode.APPROX_FLOAT)
TORQUE_MODES = STARTUP_MODES + (Mode.IMPEDANCE, Mode.MOTION)
FLOAT_MODES = (Mode.FLOAT, Mode.APPROX_FLOAT)  # the payload's: the speed limit applies
MISSED_REPLY = "a missed reply inside the stale tier: nothing sent (the firmware keeps the last command)"

TERMS = ("f_manip", "f_support", "f_spring", "f_boundary", "f_damping", "f_task")
"""The terms of the wrist force the controller asks for (N, delta_base; ``ArmController.terms``),
before the torque limits shape their sum into f_com: f_manip (the arm's own weight, -Lambda g),
f_support (gravity_comp's residual f_res, float's share f_pay + f_const, approximate float's
f_pay'), f_spring (approximate float's c (z0 - z)), f_boundary (f_rest inside the workspace
band), f_damping (-b xdot), f_task (the impedance or motion law's force).  All zero on a tick
that commands no torque, and on the start-up stroke's (its servo's torques, under the reason
STARTUP_STROKE)."""
ZERO_TERMS = (ZERO,) * len(TERMS)


@dataclass
class ArmState:
    """The controller's own state, mutable in the loop (the parts hold theirs; the snapshot
    carries both): the mode, its reasons and start-up note, past its start-up (``running``), the
    ticks left for the brakes to report released, the wrist velocity filter (last t, x, xdot),
    the torque ramp's last command, since when telemetry is stale, the start-up results
    (gravity_comp's f_res; float's weight, f_const and last share; approximate float's f_pay' and
    z0), the last fresh spring torques, the base's twist, when a drift's hold began, since when a
    float has leaned on the boundary, the last f_com.  The fields marked older are absent from
    bags recorded before them; ``pending`` (saved by those bags, never set) is dropped."""

    RETIRED = ("pending",)

    mode: Mode = Mode.BRAKE
    reason: str = "start-up: braked until a mode is requested"
    warning: str = ""
    running: bool = False           # past the start-up phase of the current mode
    releasing: int = 0              # ticks left for the brakes to report released
    last_t: Optional[float] = None
    last_x: Optional[Vec3] = None
    xdot: Vec3 = ZERO
    previous_torques: Optional[Vec3] = None
    stale_since: Optional[float] = None
    f_res: Vec3 = ZERO              # gravity_comp residual
    weight: float = 0.0             # float: the payload weight from the start-up (N)
    f_const: Vec3 = ZERO            # float: what the model does not predict, kept constant
    f_pay_prime: Vec3 = ZERO        # approx float: the constant nominal force
    z0: float = 0.0                 # approx float: the set height
    last_share: Optional[Vec3] = None
    spring_torques: Optional[List[float]] = field(default=None, metadata={"n": 3})  # Nm
    # (v_x, v_y m/s, omega_z rad/s) base_link: the wheel odometry's
    base_twist: Vec3 = field(default=ZERO, metadata=older())
    drift_held: Optional[float] = field(default=None, metadata=older())
    last_f_com: Optional[Vec3] = field(default=None, metadata=older())
    boundary_since: Optional[float] = field(default=None, metadata=older())
    startup_note: str = field(default="", metadata=older())  # the start-up's caveat


@dataclass
class CounterState:
    """The torque counter's counts as a snapshot carries them (TorqueCounter.as_dict)."""

    ticks: int
    other_scaled: int
    support_scaled: int
    nonfinite: int




def _floats(v: Floats) -> list:
    """A plain list of floats (numpy arrays become lists once, not element by element)."""
    return v.tolist() if hasattr(v, "tolist") else [float(x) for x in v]


class ArmController:
    """One robot's manipulator controller (see the module docstring)."""

    def __init__(self, kinematics: ArmKinematics, config: ArmControlConfig = ArmControlConfig(),
                 payload: Optional[Payload] = None, grasp_index: int = 0,
                 gain_table: Tuple = ARM_GAINS,
                 stiffness_bounds: Optional[Tuple[float, float, float]] = None) -> None:
        self.kin = kinematics
        # the paper's safety conditions on the modes' stiffness (omnid.safety.stiffness): each
        # wrist's (N/m), the team's translational (N/m) and rotational (Nm/rad); None: unchecked
        self.stiffness_bounds = stiffness_bounds
        self.gain_table = gain_table  # the tunable gains' ranges (gains.arm_gains(the bound))
        self.config = config
        self.payload = payload
        self.grasp_index = grasp_index
        g = kinematics.geometry
        self.boundary = BoundaryConfig(cast(Vec3, tuple(float(v) for v in g.home_position)),
                                       g.workspace_radius,
                                       g.boundary_band, config.boundary_stiffness)
        self.counter = TorqueCounter()
        # omnid.safety: a sustained swing holds; the payload's speed and energy add damping
        # omnid.safety's parts behind one object: a sustained swing holds; in a float the
        # payload's speed and energy add damping, a drift or a spin holds
        self.guards = ArmGuards(config, payload.mass if payload is not None
                                else kinematics.masses.moving_mass)
        self.drift_estimate = None  # type: Optional[Tuple[float, float, float]]  # drift.estimate
        self.trip = None  # type: Optional[Tuple[Mode, str]]  # a guard's stop: the mode it ended
        self.impedance = ImpedanceController(config.impedance)
        self.motion = MotionController(config.motion)
        self.robot = ""  # this robot's name in messages (who()), set by the driver's owner
        self._startup = StartupAverager(config.startup)
        self.state = ArmState()  # the controller's own state (the parts hold theirs)
        self._snapshot = None  # type: Optional[ArmSnapshot]
        self._share = None  # type: Optional[FloatShare]  # (a cache of the payload file)
        self.terms = ZERO_TERMS  # the last step's, in TERMS order (not state: recomputed each step)
        self.share_condition = math.nan  # float: the statics share's conditioning, last step
        # N, what the springs carried upward beyond the arm's own weight at the last step whose
        # kinematics held (a payload's share, a hand pressing down), in every mode; NaN before
        self.load = math.nan

    # the state a reader names (ArmState's fields; the mode is set by request(), a test's too)
    @property
    def mode(self) -> Mode:
        return self.state.mode

    @mode.setter
    def mode(self, mode: Mode) -> None:
        self.state.mode = mode

    @property
    def reason(self) -> str:
        return self.state.reason

    @property
    def warning(self) -> str:
        return self.state.warning

    @property
    def startup_note(self) -> str:
        return self.state.startup_note

    @property
    def weight(self) -> float:
        return self.state.weight

    @property
    def f_res(self) -> Vec3:
        return self.state.f_res

    @property
    def f_const(self) -> Vec3:
        return self.state.f_const

    @property
    def f_pay_prime(self) -> Vec3:
        return self.state.f_pay_prime

    @property
    def z0(self) -> float:
        return self.state.z0

    # the guards' parts, by their names (ArmGuards owns them)
    @property
    def oscillation(self) -> OscillationObserver:
        return self.guards.oscillation

    @property
    def speed(self) -> Optional[ConstraintStack]:
        return self.guards.speed

    @property
    def drift(self) -> DriftGuard:
        return self.guards.drift

    @property
    def spin(self) -> SpinGuard:
        return self.guards.spin

    @property
    def settle(self) -> Settle:
        return self.guards.settle

    @property
    def verdict(self) -> Optional[Verdict]:
        """The speed stack's, this mode's last tick (None before one)."""
        return self.guards.verdict

    @property
    def guard_warning(self) -> str:
        """The guards' warning, last step (recomputed each step)."""
        return self.guards.warning

    @property
    def last_snapshot(self) -> Optional[ArmSnapshot]:
        """The arm's kinematics at the last fresh measurement (None before one, or after a
        reset)."""
        return self._snapshot

    def warnings(self) -> str:
        """The last step's warnings (the statics share's, the guards'), '' when none."""
        st = self.state
        if not (st.warning or self.guards.warning or st.startup_note):
            return ""  # (the tick's usual answer, without building a join)
        return "; ".join(w for w in (st.warning, self.guards.warning, st.startup_note) if w)

    # -- requests -------------------------------------------------------------------------------
    def request(self, mode: Mode, trajectory: Optional[CartesianTrajectory] = None,
                set_point: Optional[Sequence[float]] = None,
                why: str = "requested") -> Tuple[bool, str]:
        """Ask for a mode; refused (with the reason, the current mode kept) when unsafe.  ``why``:
        the reason brake and hold report (a stop says which)."""
        if mode in (Mode.BRAKE, Mode.HOLD):
            if mode is Mode.HOLD and self.state.mode is Mode.BRAKE:
                # Out of a brake only RELEASE_BRAKES moves the firmware (docs/protocol.md): a hold
                # asked for from brake releases into hold, the actuators servoed where they are.
                # Without it the firmware stayed braked and the brake check called that a fault
                # ("the firmware braked (watchdog or fault)"), and ~mode:=hold never held.  A
                # stop or a guard holds through _safe, never here: it never releases a brake.
                self.state.releasing = self.config.release_ticks
            self._enter(mode, why)
            return True, ""
        snap = self._snapshot
        if snap is None:
            return False, "refused %s: no valid measurement yet" % mode.value
        home = self.boundary.centre
        r = math.sqrt(sum((a - b) ** 2 for a, b in zip(snap.x, home)))
        if r > self.boundary.radius:
            return False, ("refused %s: the wrist is %.3f m from the workspace centre, outside the "
                           "%.2f m sphere" % (mode.value, r, self.boundary.radius))
        if mode is Mode.FLOAT and self.payload is None:
            return False, "refused float: no payload file"
        if (mode is Mode.FLOAT and self.payload is not None
                and not 0 <= self.grasp_index < len(self.payload.grasps)):
            return False, "refused float: grasp %d not in the payload file" % self.grasp_index
        if mode in (Mode.IMPEDANCE, Mode.MOTION) and self.state.spring_torques is not None:
            # impedance and motion support the arm's own weight, not a payload's: entered with
            # one on the wrist they would let it sink by its weight over the spring
            load = self.kin.carried(snap, self.state.spring_torques)
            size = math.sqrt(sum(v * v for v in load))
            if size > self.config.task_max_load:
                return False, ("refused %s: the wrist carries %.1f N beyond the arm's own weight "
                               "(at most %.0f N: control.task_max_load); %s does not support a "
                               "payload: use float or approx_float" % (
                                   mode.value, size, self.config.task_max_load, mode.value))
        refusal = self._stiffness_refusal(mode, self.config, snap)
        if refusal:
            return False, "refused %s: %s" % (mode.value, refusal)
        if mode is Mode.MOTION:
            if trajectory is None:
                return False, "refused motion: no trajectory"
            self.motion.reset()
            self.motion.set_trajectory(trajectory)
        if mode is Mode.IMPEDANCE:
            self.impedance.reset()
            if set_point is not None:
                self.impedance.set_point(set_point)
        if self.state.mode is Mode.BRAKE:
            self.state.releasing = self.config.release_ticks
        self._enter(mode, "")
        return True, ""

    def retune(self, changes) -> Tuple[bool, str]:
        """Change tunable gains (omnid.control.gains.ARM_GAINS: wrist damping, boundary
        stiffness, approximate-float c and epsilon) from the next step on; all or nothing,
        refused with the reason (naming the key) when a name is unknown or a value is outside
        its range.  The mode and its start-up results are kept: a gain is not a mode change."""
        try:
            new = check_gains(changes, self.gain_table,
                              "ArmController.retune")  # type: Dict[str, Any]
        except GainError as e:
            return False, str(e)
        if self.state.mode in TORQUE_MODES:  # live: the mode's stiffness with the new gains
            refusal = self._stiffness_refusal(
                self.state.mode, dataclasses.replace(self.config, **new), self._snapshot)
            if refusal:
                return False, "retune refused in %s: %s" % (self.state.mode.value, refusal)
        self._set_gains(new)
        return True, ""

    def _stiffness_refusal(self, mode: Mode, config: ArmControlConfig,
                           snap: Optional[ArmSnapshot]) -> str:
        """'' or why ``mode`` under ``config`` is stiffer than the safety bounds allow."""
        if self.stiffness_bounds is None or mode not in TORQUE_MODES:
            return ""
        inertia = self._task_inertia(snap) if mode is Mode.MOTION and snap is not None else None
        K = mode_stiffness(mode.value, config, inertia)
        team = self.payload if mode in FLOAT_MODES else None
        return stiffness_refusal(K, self.stiffness_bounds, team, config.boundary_stiffness
                                 if mode in STARTUP_MODES else 0.0)

    def gains(self) -> dict:
        """The tunable gains in force, by name (SI units)."""
        return gain_values(self.config, self.gain_table)

    def _set_gains(self, new: dict) -> None:
        self.config = dataclasses.replace(self.config, **new)
        self.guards.config = self.config
        self.boundary = dataclasses.replace(self.boundary,
                                            stiffness=self.config.boundary_stiffness)

    def _enter(self, mode: Mode, reason: str) -> None:
        """The mode machine's one transition: into ``mode`` with ``reason``.  Each mode is watched
        from its own start; a start-up mode (re-)runs its start-up; a hold or brake drops the
        torque ramp (the next torque mode starts from what the springs carry)."""
        st = self.state
        holding = mode in (Mode.BRAKE, Mode.HOLD)
        self.guards.enter(torque_mode=not holding)
        st.startup_note = ""
        if mode is not st.mode or mode in STARTUP_MODES:
            st.running = mode not in STARTUP_MODES
            self._startup.reset(st.last_t or 0.0)
        st.mode = mode
        st.reason = reason
        if holding:
            st.previous_torques = None
            st.last_f_com = None
            st.releasing = 0 if mode is Mode.BRAKE else st.releasing
        else:  # a drift's estimate is of its hold
            st.drift_held = None
        st.boundary_since = None

    def _safe(self, mode: Mode, reason: str) -> ArmCommand:
        """Go to hold or brake with the reason, and say so in this tick's command."""
        self._enter(mode, reason)
        return self._hold_or_brake()

    def _hold_or_brake(self, startup: bool = False) -> ArmCommand:
        arm_mode = ArmMode.BRAKE if self.state.mode is Mode.BRAKE else ArmMode.HOLD
        st = self.state
        return ArmCommand(arm_mode, ZERO, ZERO, st.reason or ("start-up" if startup else ""),
                          release_brakes=st.releasing > 0 and arm_mode is ArmMode.HOLD)

    # -- the tick -------------------------------------------------------------------------------
    def step(self, m: ArmMeasurement) -> ArmCommand:
        """One control tick; ``terms`` (and, in float, ``share_condition``) say what went in."""
        self.terms = ZERO_TERMS
        self.guards.warning = ""
        if self.state.mode is not Mode.FLOAT:
            self.share_condition = math.nan
        return self._step(m)

    def _step(self, m: ArmMeasurement) -> ArmCommand:
        cfg, st = self.config, self.state
        th, al, tq = _floats(m.proximal_angles), _floats(m.gimbal_angles), _floats(m.spring_torques)
        if not (len(th) == len(al) == len(tq) == 3
                and all(map(math.isfinite, th + al + tq + [m.t]))):
            self.load = math.nan
            return self._safe(Mode.BRAKE, "non-finite measurement")
        if not m.fresh:
            return self._stale_tick(m)
        st.stale_since = None
        try:
            snap = self.kin.evaluate(th)
        except ArmKinematicsError as e:
            self._snapshot = None
            self.load = math.nan
            return self._safe(Mode.BRAKE, "kinematics: %s" % e)
        self._snapshot = snap
        st.spring_torques = tq
        self._update_velocity(m.t, snap.x)
        braked = self._brakes(m.firmware_braked)
        if braked is not None:
            return braked
        if st.mode not in TORQUE_MODES:
            self.load = self.kin.carried(snap, tq)[2]
            if st.drift_held is not None and m.t - st.drift_held >= cfg.drift.settle:
                self._estimate_drift(snap, tq, m.gimbal_angles)
            return self._hold_or_brake()
        swing = self.guards.swing(m.t, st.xdot)
        if swing:  # a sustained swing: stop, keep the load
            return self._trip(swing)

        f_manip = self.kin.f_manip(snap)
        f_springs = snap.wrist_force(tq)
        f_meas = add(f_springs, scale(f_manip, -1.0))
        self.load = f_meas[2]
        if not st.running:
            return self._startup_tick(m, snap, f_meas)
        if st.mode in (Mode.IMPEDANCE, Mode.MOTION):
            overload = self._task_overload(f_meas)
            if overload:
                return self._safe(Mode.HOLD, overload)
        law = self._law(m, snap, f_manip)
        if isinstance(law, ArmCommand):
            return law
        # the sums below in the order they always had: the terms are recorded beside them
        support, extra, spring, task, other = law
        boundary = damping = ZERO
        if st.mode in STARTUP_MODES:  # f_rest
            boundary = boundary_force(self.boundary, snap.x)
            other = add(other, boundary)
            if st.mode is Mode.FLOAT and cfg.boundary_hold_after > 0:
                st.boundary_since, lean = self.guards.lean(m.t, boundary, st.boundary_since)
                if lean:
                    return self._trip(lean)
        if cfg.wrist_damping:
            damping = scale(st.xdot, -cfg.wrist_damping)
            other = add(other, damping)
        if st.mode in FLOAT_MODES:
            guard, why, damping, other = self.guards.payload(
                m.t, snap, support, other, damping, carried_mass(extra),
                self.payload_velocity(snap.x), f_springs, st.last_f_com, st.base_twist[2], al[2],
                watch_drift=self.payload is not None)
            if guard == "drift":
                st.drift_held = m.t  # (its estimate once the held springs settle)
            if guard:
                return self._trip(why)
        command = self._torque_command(snap, support, other, tq)
        if command.mode is ArmMode.TORQUE:
            self.terms = (f_manip, extra, spring, boundary, damping, task)
        return command

    def _law(self, m: ArmMeasurement, snap: ArmSnapshot,
             f_manip: Vec3) -> Union[ArmCommand, Tuple[Vec3, Vec3, Vec3, Vec3, Vec3]]:
        """The running mode's law (omnid.control.laws; impedance, motion): (the support, its
        payload term, f_spring, f_task, the other terms so far), or the hold it gives way to."""
        st, cfg = self.state, self.config
        if st.mode is Mode.GRAVITY_COMP:
            extra, support = laws.gravity_comp(f_manip, st.f_res)
            return support, extra, ZERO, ZERO, ZERO
        if st.mode is Mode.FLOAT:
            share = self._float_share(m)
            if share is None:
                return self._hold_or_brake()
            extra, support = laws.payload_float(f_manip, share, st.f_const)
            return support, extra, ZERO, ZERO, ZERO
        if st.mode is Mode.APPROX_FLOAT:
            st.z0, extra, support, spring = laws.approx_float(
                f_manip, st.f_pay_prime, snap.x[2], st.z0, cfg.approx_spring, cfg.approx_epsilon)
            return support, extra, spring, ZERO, spring
        try:
            if st.mode is Mode.IMPEDANCE:
                f = self.impedance.step(m.t, snap.x, st.xdot)
            else:
                f = self.motion.step(m.t, snap.x, st.xdot, self._task_inertia(snap))
        except OmnidError as e:  # e.g. time going backwards: stop, keep the load
            return self._safe(Mode.HOLD, "%s: %s" % (st.mode.value, e))
        task = (float(f[0]), float(f[1]), float(f[2]))
        return f_manip, ZERO, ZERO, task, task

    def _stale_tick(self, m: ArmMeasurement) -> ArmCommand:
        """A tick without fresh telemetry: hold (or keep the firmware's last command while the
        link is not yet stale, with keep_on_missed_reply), brake once stale_brake_after passed."""
        cfg, st = self.config, self.state
        if st.stale_since is None:
            st.stale_since = m.t
        if m.t - st.stale_since >= cfg.stale_brake_after and st.mode is not Mode.BRAKE:
            return self._safe(Mode.BRAKE, "telemetry stale for %.2f s" % (m.t - st.stale_since))
        held = ArmMode.BRAKE if st.mode is Mode.BRAKE else ArmMode.HOLD
        if cfg.keep_on_missed_reply and not m.link_stale:  # the firmware keeps the last
            prev = st.previous_torques
            if st.mode in TORQUE_MODES and prev is not None:
                return ArmCommand(ArmMode.TORQUE, prev, st.last_f_com or ZERO, MISSED_REPLY,
                                  sent=False)
            return ArmCommand(held, reason=MISSED_REPLY, sent=False)
        st.previous_torques = None  # resume bumplessly from what the springs carry
        return ArmCommand(held, ZERO, ZERO, "stale telemetry")

    def _brakes(self, firmware_braked: bool) -> Optional[ArmCommand]:
        """The brakes' report: counting down their release after a brake, or the firmware's own
        brake (its watchdog, a fault) outside one; the brake it gives, or None."""
        st = self.state
        if st.releasing:
            if not firmware_braked:
                st.releasing = 0
            else:
                st.releasing -= 1
                if not st.releasing:
                    return self._safe(Mode.BRAKE, "the brakes did not release")
        elif firmware_braked and st.mode is not Mode.BRAKE:
            return self._safe(Mode.BRAKE, "the firmware braked (watchdog or fault)")
        return None

    def _task_overload(self, f_meas: Vec3) -> str:
        """'' or why impedance or motion holds: what the springs carry beyond the arm's weight and
        the law's own last force, a payload (or a hand pressing down) these modes would let
        sink."""
        mode = self.state.mode
        law = self.impedance.force if mode is Mode.IMPEDANCE else self.motion.force
        carried = f_meas[2] - float(law[2])
        if carried <= self.config.task_max_load:
            return ""
        return ("%s: the wrist carries %.1f N beyond the arm's own weight and the %s force (at "
                "most %.0f N: control.task_max_load); holding"
                % (mode.value, carried, mode.value, self.config.task_max_load))

    def _torque_command(self, snap: ArmSnapshot, support: Vec3, other: Vec3,
                        spring_torques: Floats) -> ArmCommand:
        # The limits' unchecked forms (shape_floats, ramp_floats): every value here is a float
        # the tick made, and the limits were checked when configured.
        limits = self.config.limits
        shaped = shape_floats(snap.jacobian_flat(), support, other, limits)
        finite = is_finite_command(shaped)
        self.counter.record(shaped, finite)
        if not finite:
            return self._safe(Mode.BRAKE, "non-finite command")
        previous = self.state.previous_torques
        if previous is None:  # from hold/brake: start from what the springs carry now
            lim = limits.torque_limit
            t0, t1, t2 = (float(t) for t in spring_torques)
            previous = (max(-lim, min(lim, t0)), max(-lim, min(lim, t1)), max(-lim, min(lim, t2)))
        r0, r1, r2 = ramp_floats(previous, shaped.torques, limits.max_torque_step)
        torques = (float(r0), float(r1), float(r2))
        self.state.previous_torques = torques
        f_com = snap.wrist_force(torques)
        self.state.last_f_com = f_com
        return ArmCommand(ArmMode.TORQUE, torques, f_com,
                          shaped.reason if shaped.limited else self.warnings(),
                          release_brakes=self.state.releasing > 0)

    # -- the guards (omnid.safety) --------------------------------------------------------------
    def set_base_twist(self, twist: Sequence[float]) -> None:
        """The base's wheel odometry (v_x, v_y m/s, omega_z rad/s; base_link, which delta_base's
        axes are): with the wrist's own velocity, the payload's at the grasp.  An input, held
        until the next (ArmDriver.base_twist records each on delta/input)."""
        vx, vy, wz = (float(v) for v in twist)
        if all(map(math.isfinite, (vx, vy, wz))):
            self.state.base_twist = (vx, vy, wz)

    @property
    def base_twist(self) -> Vec3:
        """The base's twist last given (set_base_twist)."""
        return self.state.base_twist

    def payload_velocity(self, x: Sequence[float]) -> Vec3:
        """The grasp point's velocity (m/s, base_link axes, over the ground): the base's twist
        at the wrist's position plus the wrist's velocity relative to the base."""
        vx, vy, wz = self.state.base_twist
        d = self.state.xdot
        return (vx - wz * x[1] + d[0], vy + wz * x[0] + d[1], d[2])

    def _trip(self, reason: str) -> ArmCommand:
        """A guard's stop: hold with the reason, and note it for the driver's stop latch (a fault:
        held until an explicit resume, propagated to the team when coupled)."""
        self.trip = (self.state.mode, reason)
        return self._safe(Mode.HOLD, reason)

    def take_trip(self) -> Optional[Tuple[Mode, str]]:
        """The guard stop of the last step (the mode it ended, the reason), once."""
        trip, self.trip = self.trip, None
        return trip

    def _estimate_drift(self, snap: ArmSnapshot, tq: Floats, alpha: Floats) -> None:
        """Once the held springs have settled after a drift: the error the load they carry now
        points to (omnid.safety.drift.estimate), added to the hold's reason."""
        self.state.drift_held = None
        measured = snap.wrist_force(tq)[2] - self.kin.f_manip(snap)[2]
        share, com, mass = self.drift_estimate = drift_estimate(
            self.payload, self.grasp_index, _floats(alpha), measured)  # type: ignore[arg-type]
        self.state.reason += (
            "; held, this robot carries %.1f N against its share of %.1f N of the file's weight "
            "here: as a COM error along the payload's normal %+.0f mm, or as a mass error "
            "%+.2f kg" % (measured, share, 1e3 * com, mass))

    def _capacity(self, snap: ArmSnapshot, force: Vec3, direction: Vec3) -> float:
        """The largest force (N) the arm can add along the unit ``direction`` on top of ``force``
        with every joint within the torque limit: max f with |J^T (force + f u)| <= limit."""
        return force_capacity(snap, force, direction, self.config.limits.torque_limit)

    # -- pieces ---------------------------------------------------------------------------------
    def _update_velocity(self, t: float, x: Vec3) -> None:
        st = self.state
        if st.last_t is not None and t > st.last_t and st.last_x is not None:
            dt = t - st.last_t
            a = dt / (self.config.velocity_filter + dt)
            last, v = st.last_x, st.xdot
            raw0, raw1, raw2 = ((x[0] - last[0]) / dt, (x[1] - last[1]) / dt,
                                (x[2] - last[2]) / dt)
            st.xdot = (v[0] + a * (raw0 - v[0]), v[1] + a * (raw1 - v[1]),
                       v[2] + a * (raw2 - v[2]))
        st.last_t, st.last_x = t, x

    def _task_inertia(self, snap: ArmSnapshot) -> Tuple[Vec3, Vec3, Vec3]:
        """Lambda = J^-T M J^-1 = I_j J^-T J^-1 + m_moving I (kg), from the snapshot."""
        Jinv = [[snap.A[r][c] / snap.b[r] for c in range(3)] for r in range(3)]
        ij = self.kin.joint_inertia
        m = self.kin.masses.moving_mass
        return tuple(tuple(ij * sum(Jinv[k][r] * Jinv[k][c] for k in range(3))
                           + (m if r == c else 0.0)
                           for c in range(3)) for r in range(3))  # type: ignore[return-value]

    def _share_at_file_weight(self, m: ArmMeasurement) -> Tuple[Vec3, ShareStatus, str]:
        """This robot's share at the file's weight, from its own gimbal encoders only (the base
        is level, so the wrist orientation in delta_base gives the payload's, through the
        grasp's rpy): no communication with the other robots."""
        if self._share is None:
            self._share = FloatShare(self.payload, self.grasp_index,  # type: ignore[arg-type]
                                     self.config.share_warn_below, self.config.share_hold_below)
        force, status, condition, message = self._share.share(m.gimbal_angles)
        self.share_condition = condition
        return force, status, message

    def _float_share(self, m: ArmMeasurement) -> Optional[Vec3]:
        force, status, message = self._share_at_file_weight(m)
        if status is ShareStatus.SINGULAR:
            self._enter(Mode.HOLD, "singular grasp layout: %s" % message)
            return None
        if status is ShareStatus.ILL_CONDITIONED and self.state.last_share is not None:
            self.state.warning = ("ill-conditioned grasp layout: keeping the last "
                                  "well-conditioned share")
            base = self.state.last_share
        else:
            self.state.warning = ""
            base = scale(force, self.state.weight / self._share.weight)  # type: ignore[union-attr]
            self.state.last_share = base
        return base

    def _startup_tick(self, m: ArmMeasurement, snap: ArmSnapshot, f_meas: Vec3) -> ArmCommand:
        band = None  # type: Optional[float]  # N, the friction the stroke measured (this tick)
        speed = math.sqrt(sum(v * v for v in self.state.xdot))
        if math.sqrt(sum(v * v for v in f_meas)) > self.config.limits.max_force:
            speed = math.inf  # an implausible reading: the window starts again
        self._startup.add(m.t, f_meas, snap.x[2], speed)
        if self._startup.refused:
            return self._safe(Mode.HOLD, "%s: %s" % (self.state.mode.value, self._startup.refused))
        if self._startup.stroking:  # the friction-cancelling stroke (omnid.control.startup)
            if not self._startup.stroke_begun and self.state.mode is Mode.FLOAT:
                # the float's checks on the still window's reading first: a payload beyond the
                # arm's capacity or far off its file is refused before the arm pushes on it
                refusal = self._float_startup(m, self._startup.stroke_force, note=False)
                if refusal:
                    return self._safe(Mode.HOLD, refusal)
            still = self._startup.stroke_force
            moved = max(0.0, still[2]) / -GRAVITY + self.kin.masses.moving_mass
            servo = self._startup.stroke(m.t, f_meas, snap.x, self.state.xdot, moved)
            if servo is None and not self._startup.stroke_note and self._startup.done:
                # the stroke's reading against the still window's: what the friction held
                band = abs(still[2] - self._startup.done.force[2])
            if servo is not None:
                support = add(self.kin.f_manip(snap), self._startup.stroke_force)
                command = self._torque_command(snap, support, servo, m.spring_torques)
                if command.mode is ArmMode.TORQUE:
                    reason = STARTUP_STROKE + (": " + command.reason if command.reason else "")
                    return ArmCommand(ArmMode.TORQUE, command.torques, command.f_com, reason,
                                      release_brakes=command.release_brakes)
                return command
            if self._startup.stroke_note:
                self.state.warning = self._startup.stroke_note
        result = self._startup.done
        if result is None:
            return self._hold_or_brake(startup=True)
        if self.state.mode is Mode.GRAVITY_COMP:
            self.state.f_res = result.force
        elif self.state.mode is Mode.APPROX_FLOAT:
            self.state.f_pay_prime, self.state.z0 = result.force, result.height
        elif self.state.mode is Mode.FLOAT:
            refusal = self._float_startup(m, result.force, band)
            if refusal:
                return self._safe(Mode.HOLD, refusal)
        self.state.running = True
        self.state.reason = ""
        self.state.previous_torques = None
        return self._hold_or_brake()

    def weight_check_residual(self) -> Optional[float]:
        """N: the float start-up's weight check, the load this robot measured less its share of
        the payload file's weight (None before a float start-up): what the file's mass and COM
        got wrong here, with the sensing and the friction (a calibrated file shrinks it)."""
        if self.state.mode is not Mode.FLOAT or not self.state.running or self._share is None \
                or self.state.last_share is None or not self.state.weight:
            return None
        return self.state.last_share[2] * (1.0 - self._share.weight / self.state.weight)

    @property
    def running(self) -> bool:
        """Past the start-up of the current mode (its measurements taken, its law running)."""
        return bool(self.state.running)

    def _vertical_capacity(self) -> float:
        """The largest upward force (N) the arm can add at this pose, on top of holding itself,
        with every joint within the torque limit: max f with |J^T (f_manip + f z)| <= limit."""
        snap = self._snapshot
        return self._capacity(snap, self.kin.f_manip(snap), (0.0, 0.0, 1.0))  # type: ignore

    def who(self) -> str:
        """This robot in messages: its name (``robot``, set by its driver's owner) and its grasp's
        number in the payload file (from 1)."""
        grasp = "grasp %d" % (self.grasp_index + 1)
        return "%s (%s)" % (self.robot, grasp) if self.robot else grasp

    def _float_startup(self, m: ArmMeasurement, f_meas: Vec3,
                       band: Optional[float] = None, note: bool = True) -> str:
        """The float's checks on the measured load ``f_meas`` (N) and this robot's share; '' or
        the refusal.  ``band`` (N): the friction band the stroke measured, if it did; ``note``:
        keep the caveat of a share too small to check (the final check, not the stroke's)."""
        cfg = self.config
        self.state.startup_note = ""
        force, status, message = self._share_at_file_weight(m)
        who = self.who()
        if status is ShareStatus.SINGULAR:
            return "float refused: %s: singular grasp layout: %s" % (who, message)
        file_weight = self._share.weight  # type: ignore[union-attr]
        capacity = self._vertical_capacity()
        if force[2] > capacity:
            return ("float refused: %s: this robot's share of the payload, %.1f N (%.2f kg), is "
                    "beyond its capacity of %.1f N (%.2f kg) here (the %.0f Nm joint limit less "
                    "the arm's own weight)" % (who, force[2], force[2] / -GRAVITY, capacity,
                                               capacity / -GRAVITY, cfg.limits.torque_limit))
        check = weight_check(cfg, who, force, file_weight, f_meas, band,
                             len(self.payload.grasps))  # type: ignore[union-attr]
        if check.refusal:
            return check.refusal
        if note:
            self.state.startup_note = check.note
        self.state.weight, self.state.f_const = check.weight, check.f_const
        self.state.last_share = check.share
        return ""

    # -- snapshots (a replay starts from one; adding them changed nothing above) ----------------
    def snapshot(self) -> dict:
        """Everything ``step()`` and ``request()`` depend on besides the constructor's arguments,
        as a JSON-serialisable dict (omnid.snapshot's codec): ArmState's fields, the parts'
        states (the start-up averager, the impedance and motion controllers, the guards, the
        settle damping, the limit counters) under their keys, and the tunable gains in force
        (``gains``: a retune may have changed them).  The last kinematic evaluation is kept as
        its proximal angles (``theta``) and evaluated again on restore; the statics share is a
        cache of the payload file, rebuilt when needed.

        A fresh controller of the same kinematics, config, payload and grasp that ``restore()``s
        this dict gives exactly (==) the commands this one would from here on, for the same
        requests and measurements."""
        snap = self._snapshot
        return encode_snapshot(
            "arm", self.state, theta=None if snap is None else encode(snap.theta, Vec3),
            startup=self._startup.snapshot(), impedance=self.impedance.snapshot(),
            motion=self.motion.snapshot(), counter=self.counter.as_dict(), gains=self.gains(),
            oscillation=self.oscillation.snapshot(),
            speed=None if self.speed is None else self.speed.snapshot(),
            drift=self.drift.snapshot(), spin=self.spin.snapshot(), settle=self.settle.snapshot())

    def restore(self, state: dict) -> None:
        """Take the state of ``snapshot()``'s dict (module docstring: the replay of a recorded
        session from its middle).  A dict that is not one (a key missing, unknown or of the
        wrong type, a mode that does not exist, angles the kinematics reject) raises
        SnapshotError naming the key, and then nothing of this controller has changed: every
        value is checked, the parts restored into scratch copies first, before any is taken."""
        owner = "ArmController.restore"
        new, raw = decode_snapshot(ArmState, state, owner, "arm", _PARTS, _OLDER_PARTS)
        theta = decode(Optional[Vec3], raw["theta"], owner + ": key 'theta'")
        snap = None
        if theta is not None:
            try:
                snap = self.kin.evaluate(theta)
            except ArmKinematicsError as e:
                raise SnapshotError("%s: key 'theta': %s" % (owner, e))
        try:
            gains = check_gains(raw["gains"], self.gain_table, owner + ": key 'gains'",
                                complete=True)
        except GainError as e:
            raise SnapshotError(str(e))
        counter = decode(CounterState, raw["counter"], owner + ": key 'counter'")
        c = self.config
        speed = None if self.speed is None else ConstraintStack(self.speed.mass,
                                                                self.speed.limits)
        parts = {"startup": StartupAverager(c.startup),
                 "impedance": ImpedanceController(c.impedance),
                 "motion": MotionController(c.motion), "oscillation": OscillationObserver(
                     c.oscillation), "drift": DriftGuard(c.drift), "spin": SpinGuard(c.spin),
                 "settle": Settle(c.settle), "speed": speed}  # type: Dict[str, Any]
        for key, part in parts.items():  # (scratch parts: restore checks before anything is taken)
            if raw.get(key) is None or part is None:  # (absent in older bags: from scratch)
                continue
            try:
                part.restore(raw[key])
            except OmnidError as e:
                raise SnapshotError("%s: key %r: %s" % (owner, key, e))
        # Every value checked: from here on nothing can fail.
        self.trip, self.guards.verdict, self.drift_estimate = None, None, None  # (per-step outputs)
        self._set_gains(gains)
        self._startup, self.impedance, self.motion = (parts["startup"], parts["impedance"],
                                                      parts["motion"])
        g = self.guards
        g.oscillation, g.drift, g.spin = parts["oscillation"], parts["drift"], parts["spin"]
        g.settle = parts["settle"]
        if speed is not None:
            g.speed = speed
        (self.counter.ticks, self.counter.other_scaled, self.counter.support_scaled,
         self.counter.nonfinite) = (counter.ticks, counter.other_scaled, counter.support_scaled,
                                    counter.nonfinite)
        self.state = new
        self._snapshot = snap


_PARTS = ("theta", "startup", "impedance", "motion", "counter", "gains")
"""The arm snapshot's keys beside ArmState's: the kinematics' angles, the parts' own states."""
_OLDER_PARTS = ("oscillation", "speed", "drift", "spin", "settle")
"""The parts absent from bags recorded before them (restored fresh then)."""
