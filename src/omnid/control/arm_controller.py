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

``step(measurement)`` is a function of the measurement and the object's declared state; mode
requests are inputs too (``request``), so a recorded session replays to identical commands.
``snapshot()`` gives that state as a JSON-ready dict and ``restore()`` takes it back, so a replay
can start in the middle of a recording (the simulator's bags carry one every second).
"""
import dataclasses
import enum
import math
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Sequence, Tuple, cast

from omnid.control.arm import ArmKinematics, ArmKinematicsError, ArmSnapshot
from omnid.control.boundary import BoundaryConfig, boundary_force
from omnid.control.gains import ARM_GAINS, GainError
from omnid.control.gains import check as check_gains
from omnid.control.gains import values as gain_values
from omnid.control.impedance import ImpedanceConfig, ImpedanceController
from omnid.control.limits import (
    LimitsConfig,
    TorqueCounter,
    is_finite_command,
    ramp_torques,
    shape_torques,
)
from omnid.control.motion import CartesianTrajectory, MotionConfig, MotionController
from omnid.control.settle import Settle, SettleConfig
from omnid.control.startup import StartupAverager, StartupConfig
from omnid.control.types import STARTUP_STROKE, ArmCommand, ArmMeasurement, ArmMode
from omnid.errors import OmnidError
from omnid.model.dynamics import GRAVITY
from omnid.model.float_share import FloatShare
from omnid.model.payload import Payload, ShareStatus
from omnid.model.rotations import Floats
from omnid.safety.constraints import ConstraintStack, SpeedLimits, Verdict  # noqa: F401 (type:)
from omnid.safety.drift import DriftConfig, DriftGuard
from omnid.safety.drift import estimate as drift_estimate
from omnid.safety.guards import OscillationConfig, OscillationObserver
from omnid.safety.spin import SpinConfig, SpinGuard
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


class ControlError(OmnidError):
    """A controller configuration that cannot work."""


@dataclass(frozen=True)
class ArmControlConfig:
    """Gains, limits and thresholds of the manipulator controller (config/omnid.yaml: control).

    mass_tolerance (fraction), weight_sensing (N) and weight_friction (N): the float's start-up
    weight check, |measured load - the file's share| <= mass_tolerance x share + the force
    sensing's accuracy (the paper's +-2 % of 90 N) + the wrist's friction band (the stroke's
    measurement of it when it ran, else weight_friction), + weight_indeterminate (N) with more
    than three grasps (the statics is indeterminate there: the springs share the load by their
    compliance and the set-down, not by the file's minimum-norm shares);
    wrist_damping (N s/m); velocity_filter (s) time constant of the wrist velocity estimate;
    approx_spring c (N/m) and approx_epsilon (m) of approximate float; share_warn_below and
    share_hold_below: conditioning thresholds of the statics share (warn and keep the last
    well-conditioned share; go to hold); stale_brake_after (s) of stale telemetry before hold
    gives way to brake; keep_on_missed_reply: a missed reply while the link is not yet stale
    (ArmMeasurement.link_stale False) sends nothing, so the firmware keeps applying the last
    command (False, the schema's: hold at once, as bags recorded before it did); release_ticks:
    ticks allowed for the brakes to report released;
    boundary_hold_after (s, 0: never) and boundary_hold_force (N): a float whose wrist leans on
    the workspace boundary with at least that force for that long holds (a share the payload does
    not have here: a wrong file tipping the payload onto the arms' limits).
    """

    startup: StartupConfig = StartupConfig()
    limits: LimitsConfig = LimitsConfig()
    boundary_stiffness: float = 1000.0
    mass_tolerance: float = 0.05
    wrist_damping: float = 0.0
    velocity_filter: float = 0.02
    approx_spring: float = 200.0
    approx_epsilon: float = 0.01
    share_warn_below: float = 0.05
    share_hold_below: float = 1e-3
    stale_brake_after: float = 0.5
    keep_on_missed_reply: bool = False
    release_ticks: int = 20
    task_max_load: float = 15.0
    boundary_hold_after: float = 0.0
    boundary_hold_force: float = 1.0
    weight_sensing: float = 1.8
    weight_friction: float = 1.0
    weight_indeterminate: float = 0.0
    impedance: ImpedanceConfig = ImpedanceConfig()
    motion: MotionConfig = MotionConfig()
    speed: SpeedLimits = SpeedLimits()
    oscillation: OscillationConfig = OscillationConfig()
    drift: DriftConfig = DriftConfig()
    spin: SpinConfig = SpinConfig()
    settle: SettleConfig = SettleConfig()

    def __post_init__(self) -> None:
        for name in ("boundary_stiffness", "wrist_damping", "boundary_hold_after",
                     "weight_indeterminate"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ControlError("control.%s: expected a non-negative number, got %r" % (name, v))
        for name in ("mass_tolerance", "velocity_filter", "approx_spring", "approx_epsilon",
                     "stale_brake_after", "task_max_load", "boundary_hold_force",
                     "weight_sensing", "weight_friction"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ControlError("control.%s: expected a positive number, got %r" % (name, v))
        if not 0 < self.share_hold_below <= self.share_warn_below < 1:
            raise ControlError("control: expected 0 < share_hold_below <= share_warn_below < 1, "
                               "got %r and %r" % (self.share_hold_below, self.share_warn_below))
        if not (isinstance(self.release_ticks, int) and self.release_ticks >= 1):
            raise ControlError("control.release_ticks: expected a positive integer, got %r"
                               % (self.release_ticks,))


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


def _add(a: Sequence[float], b: Sequence[float]) -> Vec3:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def _scale(v: Sequence[float], s: float) -> Vec3:
    return (v[0] * s, v[1] * s, v[2] * s)


def _floats(v: Floats) -> list:
    """A plain list of floats (numpy arrays become lists once, not element by element)."""
    return v.tolist() if hasattr(v, "tolist") else [float(x) for x in v]


def force_capacity(snap: ArmSnapshot, force: Sequence[float], direction: Sequence[float],
                   limit: float) -> float:
    """The largest force (N) an arm at ``snap`` can add along the unit ``direction`` on top of
    ``force`` (N) with every joint within ``limit`` (Nm): max f with |J^T (force + f u)| <= limit
    (0 when ``force`` alone is beyond it)."""
    base = snap.joint_torques(force)
    per_newton = snap.joint_torques(direction)
    capacity = math.inf
    for t0, c in zip(base, per_newton):
        if c > 0:
            capacity = min(capacity, (limit - t0) / c)
        elif c < 0:
            capacity = min(capacity, (-limit - t0) / c)
    return max(0.0, capacity)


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
        self.oscillation = OscillationObserver(config.oscillation)
        self.speed = ConstraintStack(payload.mass if payload is not None
                                     else kinematics.masses.moving_mass, config.speed) \
            if config.speed.enabled else None
        self.verdict = None  # type: Optional[Verdict]  # the stack's, this mode's last tick
        self.drift = DriftGuard(config.drift)
        self.spin = SpinGuard(config.spin)  # the base turning the payload: a hold
        self.settle = Settle(config.settle)  # the float's vertical settle damping (enabled: on)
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
        self.guard_warning = ""  # the guards' warning, last step (recomputed each step)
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

    @property
    def last_snapshot(self) -> Optional[ArmSnapshot]:
        """The arm's kinematics at the last fresh measurement (None before one, or after a reset)."""
        return self._snapshot

    def warnings(self) -> str:
        """The last step's warnings (the statics share's, the guards'), '' when none."""
        return "; ".join(w for w in (self.state.warning, self.guard_warning, self.state.startup_note) if w)

    # -- requests -------------------------------------------------------------------------------
    def request(self, mode: Mode, trajectory: Optional[CartesianTrajectory] = None,
                set_point: Optional[Sequence[float]] = None,
                why: str = "requested") -> Tuple[bool, str]:
        """Ask for a mode; refused (with the reason, the current mode kept) when unsafe.  ``why``:
        the reason brake and hold report (a stop says which)."""
        if mode in (Mode.BRAKE, Mode.HOLD):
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
            new = check_gains(changes, self.gain_table, "ArmController.retune")  # type: Dict[str, Any]
        except GainError as e:
            return False, str(e)
        if self.state.mode in TORQUE_MODES:  # live: the mode's stiffness with the new gains
            refusal = self._stiffness_refusal(self.state.mode, dataclasses.replace(self.config, **new),
                                              self._snapshot)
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
        self.boundary = dataclasses.replace(self.boundary,
                                            stiffness=self.config.boundary_stiffness)

    def _enter(self, mode: Mode, reason: str) -> None:
        self.oscillation.reset()  # each mode is watched from its own start
        self.state.startup_note = ""
        self.settle.reset()
        self.verdict = None
        if self.speed is not None:
            self.speed.reset()
        if mode is not self.state.mode or mode in STARTUP_MODES:
            self.state.running = mode not in STARTUP_MODES
            self._startup.reset(self.state.last_t or 0.0)
        self.state.mode = mode
        self.state.reason = reason
        if mode in (Mode.BRAKE, Mode.HOLD):
            self.state.previous_torques = None
            self.state.last_f_com = None
            self.state.releasing = 0 if mode is Mode.BRAKE else self.state.releasing
        else:  # a new mode is watched from its own start; a drift's estimate is of its hold
            self.drift.reset()
            self.spin.reset()
            self.state.drift_held = None
        self.state.boundary_since = None

    def _safe(self, mode: Mode, reason: str) -> ArmCommand:
        """Go to hold or brake with the reason, and say so in this tick's command."""
        self._enter(mode, reason)
        return self._hold_or_brake()

    def _hold_or_brake(self, startup: bool = False) -> ArmCommand:
        arm_mode = ArmMode.BRAKE if self.state.mode is Mode.BRAKE else ArmMode.HOLD
        return ArmCommand(arm_mode, ZERO, ZERO, self.state.reason or ("start-up" if startup else ""),
                          release_brakes=self.state.releasing > 0 and arm_mode is ArmMode.HOLD)

    # -- the tick -------------------------------------------------------------------------------
    def step(self, m: ArmMeasurement) -> ArmCommand:
        """One control tick; ``terms`` (and, in float, ``share_condition``) say what went in."""
        self.terms = ZERO_TERMS
        self.guard_warning = ""
        if self.state.mode is not Mode.FLOAT:
            self.share_condition = math.nan
        return self._step(m)

    def _step(self, m: ArmMeasurement) -> ArmCommand:
        cfg = self.config
        th, al, tq = _floats(m.proximal_angles), _floats(m.gimbal_angles), _floats(m.spring_torques)
        if not (len(th) == len(al) == len(tq) == 3
                and all(map(math.isfinite, th + al + tq + [m.t]))):
            self.load = math.nan
            return self._safe(Mode.BRAKE, "non-finite measurement")
        if not m.fresh:
            if self.state.stale_since is None:
                self.state.stale_since = m.t
            if m.t - self.state.stale_since >= cfg.stale_brake_after and self.state.mode is not Mode.BRAKE:
                return self._safe(Mode.BRAKE, "telemetry stale for %.2f s" % (m.t - self.state.stale_since))
            if cfg.keep_on_missed_reply and not m.link_stale:  # the firmware keeps the last
                prev = self.state.previous_torques
                if self.state.mode in TORQUE_MODES and prev is not None:
                    return ArmCommand(ArmMode.TORQUE, tuple(prev),  # type: ignore[arg-type]
                                      self.state.last_f_com or ZERO, MISSED_REPLY, sent=False)
                return ArmCommand(ArmMode.BRAKE if self.state.mode is Mode.BRAKE else ArmMode.HOLD,
                                  reason=MISSED_REPLY, sent=False)
            self.state.previous_torques = None  # resume bumplessly from what the springs carry
            return ArmCommand(ArmMode.BRAKE if self.state.mode is Mode.BRAKE else ArmMode.HOLD, ZERO,
                              ZERO, "stale telemetry")
        self.state.stale_since = None
        try:
            snap = self.kin.evaluate(th)
        except ArmKinematicsError as e:
            self._snapshot = None
            self.load = math.nan
            return self._safe(Mode.BRAKE, "kinematics: %s" % e)
        self._snapshot = snap
        self.state.spring_torques = tq
        self._update_velocity(m.t, snap.x)
        if self.state.releasing:
            if not m.firmware_braked:
                self.state.releasing = 0
            else:
                self.state.releasing -= 1
                if not self.state.releasing:
                    return self._safe(Mode.BRAKE, "the brakes did not release")
        elif m.firmware_braked and self.state.mode is not Mode.BRAKE:
            return self._safe(Mode.BRAKE, "the firmware braked (watchdog or fault)")
        if self.state.mode not in TORQUE_MODES:
            self.load = self.kin.carried(snap, tq)[2]
            if self.state.drift_held is not None and m.t - self.state.drift_held >= cfg.drift.settle:
                self._estimate_drift(snap, tq, m.gimbal_angles)
            return self._hold_or_brake()
        found = self.oscillation.step(m.t, self.state.xdot) if cfg.oscillation.enabled else None
        if found is not None:  # a sustained swing: stop, keep the load
            return self._trip(found.reason())

        f_manip = self.kin.f_manip(snap)
        f_springs = snap.wrist_force(tq)
        f_meas = _add(f_springs, _scale(f_manip, -1.0))
        self.load = f_meas[2]
        if not self.state.running:
            return self._startup_tick(m, snap, f_meas)
        if self.state.mode in (Mode.IMPEDANCE, Mode.MOTION):
            # what the springs carry beyond the arm's weight and the law's own last force: a
            # payload (or a hand pressing down) that these modes would let sink; hold it
            law = self.impedance.force if self.state.mode is Mode.IMPEDANCE else self.motion.force
            carried = f_meas[2] - float(law[2])
            if carried > cfg.task_max_load:
                return self._safe(Mode.HOLD, "%s: the wrist carries %.1f N beyond the arm's own "
                                  "weight and the %s force (at most %.0f N: "
                                  "control.task_max_load); holding" % (
                                      self.state.mode.value, carried, self.state.mode.value,
                                      cfg.task_max_load))

        # the sums below in the order they always had: the terms are recorded beside them
        support, other = f_manip, ZERO
        extra = spring = boundary = damping = task = ZERO
        if self.state.mode is Mode.GRAVITY_COMP:
            extra = self.state.f_res
            support = _add(f_manip, extra)
        elif self.state.mode is Mode.FLOAT:
            f_pay = self._float_share(m)
            if f_pay is None:
                return self._hold_or_brake()
            extra = f_pay
            support = _add(f_manip, f_pay)
        elif self.state.mode is Mode.APPROX_FLOAT:
            z = snap.x[2]
            eps = cfg.approx_epsilon
            if self.state.z0 - z > eps:
                self.state.z0 = z + eps
            elif z - self.state.z0 > eps:
                self.state.z0 = z - eps
            extra = self.state.f_pay_prime
            support = _add(f_manip, extra)
            other = spring = (0.0, 0.0, cfg.approx_spring * (self.state.z0 - z))
        elif self.state.mode in (Mode.IMPEDANCE, Mode.MOTION):
            try:
                if self.state.mode is Mode.IMPEDANCE:
                    f = self.impedance.step(m.t, snap.x, self.state.xdot)
                else:
                    f = self.motion.step(m.t, snap.x, self.state.xdot, self._task_inertia(snap))
            except OmnidError as e:  # e.g. time going backwards: stop, keep the load
                return self._safe(Mode.HOLD, "%s: %s" % (self.state.mode.value, e))
            other = task = (float(f[0]), float(f[1]), float(f[2]))
        if self.state.mode in STARTUP_MODES:
            boundary = boundary_force(self.boundary, snap.x)
            other = _add(other, boundary)
            if self.state.mode is Mode.FLOAT and cfg.boundary_hold_after > 0:
                leaning = math.sqrt(sum(f * f for f in boundary))
                if leaning < cfg.boundary_hold_force:
                    self.state.boundary_since = None
                elif self.state.boundary_since is None:
                    self.state.boundary_since = m.t
                elif m.t - self.state.boundary_since >= cfg.boundary_hold_after:
                    return self._trip(
                        "workspace boundary: the wrist has leaned on the workspace boundary with "
                        "%.1f N (at least %.1f N) for %.1f s in float: the payload's share here is "
                        "not the file's (a COM error tipping it) or a hand holds it at the edge"
                        % (leaning, cfg.boundary_hold_force, m.t - self.state.boundary_since))
        if cfg.wrist_damping:
            damping = _scale(self.state.xdot, -cfg.wrist_damping)
            other = _add(other, damping)
        v_payload = self.payload_velocity(snap.x) if self.state.mode in FLOAT_MODES else ZERO
        if cfg.settle.enabled and self.state.mode in FLOAT_MODES:
            fz, _ = self.settle.step(m.t, v_payload[2], max(0.0, extra[2]) / -GRAVITY)
            damping, other = _add(damping, (0.0, 0.0, fz)), _add(other, (0.0, 0.0, fz))
        if cfg.drift.enabled and self.state.mode in FLOAT_MODES and self.payload is not None:
            last = self.state.last_f_com
            error = math.inf if last is None else math.sqrt(sum(
                (a - b) ** 2 for a, b in zip(f_springs, last)))
            drift = self.drift.step(m.t, v_payload, error)
            if drift is not None:
                self.state.drift_held = m.t
                return self._trip(drift.reason())
        if cfg.spin.enabled and self.state.mode in FLOAT_MODES:
            spin = self.spin.step(m.t, self.state.base_twist[2], al[2])
            if spin is not None:
                return self._trip(spin.reason())
        if self.speed is not None and self.state.mode in FLOAT_MODES:
            limited = self._speed_damping(self.speed, m.t, snap, _add(support, other), v_payload,
                                          max(0.0, extra[2]) / -GRAVITY)
            if isinstance(limited, ArmCommand):
                return limited
            if limited is not None:
                damping, other = _add(damping, limited), _add(other, limited)
        command = self._torque_command(snap, support, other, tq)
        if command.mode is ArmMode.TORQUE:
            self.terms = (f_manip, extra, spring, boundary, damping, task)
        return command

    def _torque_command(self, snap: ArmSnapshot, support: Vec3, other: Vec3,
                        spring_torques: Floats) -> ArmCommand:
        limits = self.config.limits
        shaped = shape_torques(snap.jacobian(), support, other, limits)
        self.counter.record(shaped)
        if not is_finite_command(shaped):
            return self._safe(Mode.BRAKE, "non-finite command")
        previous = self.state.previous_torques
        if previous is None:  # from hold/brake: start from what the springs carry now
            previous = cast(Vec3, tuple(max(-limits.torque_limit, min(limits.torque_limit, t))
                                        for t in spring_torques))
        torques = cast(Vec3, tuple(float(t) for t in ramp_torques(previous, shaped.torques,
                                                                  limits.max_torque_step)))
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

    def _speed_damping(self, stack: ConstraintStack, t: float, snap: ArmSnapshot, force: Vec3,
                       v: Vec3, carried: float = math.inf):
        """The constraint stack's damping force on the payload's velocity ``v`` (None when it
        adds none), or the hold when the payload is faster than the damping holds off;
        ``carried`` (kg): this robot's share of the payload, for the damping's cap."""
        speed = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        headroom = 0.0
        if speed > stack.onset_speed:  # (the headroom only where a scaling can be below 1)
            headroom = self._capacity(snap, force, _scale(v, -1.0 / speed))
        verdict = self.verdict = stack.step(t, v, headroom, carried)
        if verdict.stop:
            return self._trip("speed limit: %s" % verdict.stop)
        if speed > stack.limits.max_speed:
            self.guard_warning = ("payload at %.2f m/s over the %.2f m/s limit: %.0f N s/m of "
                                  "damping" % (speed, stack.limits.max_speed, verdict.damping))
        if verdict.damping <= 0.0:
            return None
        return _scale(v, -verdict.damping)

    def _estimate_drift(self, snap: ArmSnapshot, tq: Floats, alpha: Floats) -> None:
        """Once the held springs have settled after a drift: the error the load they carry now
        points to (omnid.safety.drift.estimate), added to the hold's reason."""
        self.state.drift_held = None
        measured = snap.wrist_force(tq)[2] - self.kin.f_manip(snap)[2]
        share, com, mass = self.drift_estimate = drift_estimate(
            self.payload, self.grasp_index, _floats(alpha), measured)  # type: ignore[arg-type]
        self.state.reason += ("; held, this robot carries %.1f N against its share of %.1f N of the "
                        "file's weight here: as a COM error along the payload's normal %+.0f mm,"
                        " or as a mass error %+.2f kg" % (measured, share, 1e3 * com, mass))

    def _capacity(self, snap: ArmSnapshot, force: Vec3, direction: Vec3) -> float:
        """The largest force (N) the arm can add along the unit ``direction`` on top of ``force``
        with every joint within the torque limit: max f with |J^T (force + f u)| <= limit."""
        return force_capacity(snap, force, direction, self.config.limits.torque_limit)

    # -- pieces ---------------------------------------------------------------------------------
    def _update_velocity(self, t: float, x: Vec3) -> None:
        if self.state.last_t is not None and t > self.state.last_t and self.state.last_x is not None:
            dt = t - self.state.last_t
            a = dt / (self.config.velocity_filter + dt)
            raw = tuple((x[i] - self.state.last_x[i]) / dt for i in range(3))
            self.state.xdot = tuple(self.state.xdot[i] + a * (raw[i] - self.state.xdot[i]) for i in range(3))  # type: ignore
        self.state.last_t, self.state.last_x = t, x

    def _task_inertia(self, snap: ArmSnapshot) -> Tuple[Vec3, Vec3, Vec3]:
        """Lambda = J^-T M J^-1 = I_j J^-T J^-1 + m_moving I (kg), from the snapshot."""
        Jinv = [[snap.A[r][c] / snap.b[r] for c in range(3)] for r in range(3)]
        ij = self.kin.joint_inertia
        m = self.kin.masses.moving_mass
        return tuple(tuple(ij * sum(Jinv[k][r] * Jinv[k][c] for k in range(3)) + (m if r == c else 0.0)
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
            self.state.warning = "ill-conditioned grasp layout: keeping the last well-conditioned share"
            base = self.state.last_share
        else:
            self.state.warning = ""
            base = _scale(force, self.state.weight / self._share.weight)  # type: ignore[union-attr]
            self.state.last_share = base
        return _add(base, self.state.f_const)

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
                support = _add(self.kin.f_manip(snap), self._startup.stroke_force)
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
                    "the arm's own weight)" % (who, force[2], force[2] / 9.81, capacity,
                                               capacity / 9.81, cfg.limits.torque_limit))
        share = force[2]
        if abs(share / file_weight) < 1e-3:
            return ("float refused: %s: this robot's share of the weight is ~0; cannot measure it"
                    % who)
        # forces, not weights: the load measured against the share, within what the sensing and
        # the friction can hide (dividing by the share fraction would amplify them)
        friction = cfg.weight_friction if band is None else band
        spread = cfg.weight_indeterminate if len(self.payload.grasps) > 3 else 0.0  # type: ignore
        allowed = cfg.mass_tolerance * abs(share) + cfg.weight_sensing + friction + spread
        off = f_meas[2] - share
        if abs(off) > allowed:
            return ("float refused: %s carries %.1f N against its share of %.1f N of the payload "
                    "file's %.1f N (%.2f kg) here: %+.1f N, beyond the %.1f N allowed (%.0f %% "
                    "of the share + %.1f N force sensing + %.1f N friction%s%s): the file's mass "
                    "or COM is off, or something else bears on the payload"
                    % (who, f_meas[2], share, file_weight, file_weight / 9.81, off, allowed,
                       100 * cfg.mass_tolerance, cfg.weight_sensing, friction,
                       ", measured" if band is not None else "",
                       " + %.1f N for %d grasps' indeterminate shares"
                       % (spread, len(self.payload.grasps)) if spread else ""))  # type: ignore
        if note and cfg.weight_sensing + friction > cfg.mass_tolerance * abs(share):
            self.state.startup_note = (
                "%s's share, %.1f N, is too small to check the payload's weight to %.0f %%: "
                "checked to +-%.0f %% (%.1f N force sensing + %.1f N friction)"
                % (who, share, 100 * cfg.mass_tolerance, 100 * allowed / abs(share),
                   cfg.weight_sensing, friction))
        measured = f_meas[2] * file_weight / share  # the file's weight as this robot sees it
        self.state.weight = measured
        predicted = _scale(force, measured / file_weight)
        self.state.f_const = _add(f_meas, _scale(predicted, -1.0))
        self.state.last_share = predicted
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
        self.trip, self.verdict, self.drift_estimate = None, None, None  # (per-step outputs)
        self._set_gains(gains)
        self._startup, self.impedance, self.motion = (parts["startup"], parts["impedance"],
                                                      parts["motion"])
        self.oscillation, self.drift, self.spin = (parts["oscillation"], parts["drift"],
                                                   parts["spin"])
        self.settle = parts["settle"]
        if speed is not None:
            self.speed = speed
        (self.counter.ticks, self.counter.other_scaled, self.counter.support_scaled,
         self.counter.nonfinite) = (counter.ticks, counter.other_scaled, counter.support_scaled,
                                    counter.nonfinite)
        self.state = new
        self._snapshot = snap


_PARTS = ("theta", "startup", "impedance", "motion", "counter", "gains")
"""The arm snapshot's keys beside ArmState's: the kinematics' angles, the parts' own states."""
_OLDER_PARTS = ("oscillation", "speed", "drift", "spin", "settle")
"""The parts absent from bags recorded before them (restored fresh then)."""
