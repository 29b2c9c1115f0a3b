"""The Delta node's control tick, pure: telemetry -> ArmController -> DeltaCommand.

``ArmDriver.command(TickInput)`` is the DevicePoller's command function (called in the link's
thread, at the configured rate).  It converts the raw telemetry with the robot's calibration,
steps the ArmController, and returns the DeltaCommand; each tick's inputs and outputs go into
``ArmTick`` records that the node publishes from another thread (``on_tick``, which must not
block: the node enqueues).

Mode requests from other threads (a ROS service) are queued with ``request(mode)`` and applied at
the start of the next tick, inside the link thread, so the controller is only ever touched from
one thread and the request is part of that tick's record (a replay applies it at the same tick).
``request`` returns a ``ModeRequest`` whose ``wait(timeout)`` gives (accepted, reason).
``retune(changes)`` (dynamic_reconfigure's gains) goes the same way, in the same queue; within
one tick the mode requests are applied first, then the retunes.
Stale ticks (no fresh telemetry) feed the last telemetry with ``fresh`` False and the firmware
clock advanced by the telemetry's age, so the controller's stale-brake timer runs.
"""
import collections
import math
import threading
from dataclasses import dataclass, field
from typing import Any, Callable, Deque, Dict, List, Optional, Sequence, Tuple, cast

from omnid.config import RobotConfig
from omnid.control.arm import ArmKinematics, ArmKinematicsError
from omnid.control.arm_controller import FLOAT_MODES, TORQUE_MODES, ArmController, Mode
from omnid.control.gains import arm_gains
from omnid.control.motion import CartesianTrajectory
from omnid.control.types import ArmCommand, ArmMeasurement, ArmMode
from omnid.driver.robot_calibration import CalibrationRoutine, RoutineConfig, Step
from omnid.errors import OmnidError
from omnid.link.messages import (
    DELTA_STATUS_BITS,
    CommandFlags,
    DeltaCalibration,
    DeltaCommand,
    DeltaMode,
    DeltaState,
    DeltaStatus,
    DeltaTelemetry,
)
from omnid.link.poller import LinkState, TickInput
from omnid.safety.stop import StopLatch
from omnid.snapshot import decode, encode, older

_MODES = {ArmMode.TORQUE: int(DeltaMode.TORQUE), ArmMode.HOLD: int(DeltaMode.HOLD),
          ArmMode.BRAKE: int(DeltaMode.BRAKE), ArmMode.RELAX: int(DeltaMode.RELAX)}
_ARM_MODES = {v: k for k, v in _MODES.items()}
_BRAKES_ENGAGED = int(DeltaStatus.BRAKES_ENGAGED)
_RELEASE = int(CommandFlags.RELEASE_BRAKES)
BRAKE = DeltaCommand(int(DeltaMode.BRAKE))
Vec3 = Tuple[float, float, float]
Retune = Tuple[Dict[str, float], bool, str, Dict[str, float]]
"""A retune as applied: (changes, accepted, reason, the gains in force after it)."""
Input = Tuple[str, dict, bool, str]
"""A set point or trajectory as applied: (kind, data, accepted, reason)."""


class ModeRequest:
    """A request waiting for the link thread: a mode; with ``changes`` a retune of the gains;
    with ``kind`` an input ('set_point' or 'trajectory', its ``data``).  ``wait`` returns
    (accepted, reason); for a mode, ``wait_entered`` returns the verdict of its start-up too."""

    def __init__(self, mode: Optional[Mode], changes: Optional[Dict[str, float]] = None,
                 kind: str = "", data: Optional[dict] = None) -> None:
        self.mode = mode
        self.changes = changes
        self.kind = kind
        self.data = data
        self.result = None  # type: Optional[Tuple[bool, str]]
        self.cancelled = False
        self._done = threading.Event()
        self._lock = threading.Lock()
        self.entered = None  # type: Optional[Tuple[bool, str]]  # the mode's start-up verdict
        self._entered = threading.Event()

    def resolve(self, accepted: bool, reason: str) -> None:
        self.result = (accepted, reason)
        self._done.set()

    def resolve_entered(self, entered: bool, reason: str) -> None:
        """The mode runs past its start-up (True), or it was refused or left (False, why)."""
        self.entered = (entered, reason)
        self._entered.set()

    def wait_entered(self, timeout: float) -> Tuple[bool, str]:
        """(True, '') once the mode runs past its start-up (the driver's tick sees it), (False,
        why) when it was refused, its start-up refused it, or anything left it before; bounded
        by ``timeout`` (s) after which the request stays in force and is reported undecided."""
        if not self._entered.wait(timeout):
            return False, "%s: its start-up not decided within %.1f s (still starting)" % (
                self.mode.value if self.mode is not None else "request", timeout)
        return self.entered  # type: ignore[return-value]

    def take(self) -> bool:
        """The link thread's claim on the request: False when its asker gave up waiting (it was
        told it was not done, so it must not happen later)."""
        with self._lock:
            return not self.cancelled

    def wait(self, timeout: float) -> Tuple[bool, str]:
        if not self._done.wait(timeout):
            with self._lock:
                if not self._done.is_set():
                    self.cancelled = True
                    return False, ("no control tick within %.2f s (link not running?): "
                                   "withdrawn" % timeout)
        return self.result  # type: ignore[return-value]


COMPLIANT_MODES = ("gravity_comp", "float", "approx_float")
"""The controller modes (values) in which the wrist moves where people push it."""


@dataclass(frozen=True)
class ArmTick:
    """One control tick: what came in, what the controller decided, where the wrist is.

    tick and time (s, the link's monotonic clock at the tick's start); link state and fresh;
    telemetry (raw, or None before the first) and its SI state; the requests applied before
    the step ((mode value, accepted, reason)); the command; the wrist (gimbal centre, m,
    delta_base) or None; the controller's mode and reason after the step; the retunes applied
    before the step ((changes, accepted, reason, the gains in force after it), after the
    tick's mode requests: a replay applies both at this tick, in that order); the controller's
    snapshot taken before this tick's requests and step, on the ticks ``snapshot_every`` picks
    (None on the others); the step's f_com terms and statics-share conditioning; the age of
    the telemetry the tick used (s, None before any).
    """

    tick: int
    time: float
    link_state: LinkState
    fresh: bool
    telemetry: Optional[DeltaTelemetry]
    state: Optional[DeltaState]
    requests: Tuple[Tuple[str, bool, str], ...]
    command: ArmCommand
    wrist: Optional[Tuple[float, float, float]]
    mode: str
    reason: str
    warning: str
    retunes: Tuple[Retune, ...] = ()
    snapshot: Optional[dict] = None
    terms: Tuple[Tuple[float, float, float], ...] = ()  # the step's f_com terms (TERMS order)
    share_condition: float = float("nan")
    telemetry_age: Optional[float] = None  # s, the age of the telemetry the tick used
    inputs: Tuple[Input, ...] = ()  # set points and trajectories applied before the modes
    missed_ticks: int = 0  # the link's consecutive ticks without fresh telemetry, at this tick
    calibration: Optional[Step] = None  # the robot calibration routine's tick, while it runs
    running: bool = True  # the controller past its start-up (omnid.control.startup: its stroke)
    # N, what the springs carry upward beyond the arm's own weight (ArmController.load; NaN
    # unknown): the base's teleop is refused above control.task_max_load (omnid.driver.base)
    load: float = float("nan")

    @property
    def compliant(self) -> bool:
        """Whether the arm gives way to people: a compliant mode (COMPLIANT_MODES) past its
        start-up (not the start-up stroke's servo) with torque commands flowing.  delta_node reports it on delta/state, and the base recenters only
        under a compliant wrist (omnid.driver.base)."""
        return self.mode in COMPLIANT_MODES and self.command.mode is ArmMode.TORQUE \
            and self.running


INPUT_KINDS = ("set_point", "trajectory", "estop", "team_stop", "resume", "enable",
               "heartbeat", "base_twist")
"""The driver's inputs applied before a tick, as delta/input records them (ArmInputRecord.kind;
``ArmDriver.apply_input``)."""


@dataclass
class DriverState:
    """The driver's inputs kept for a later request, as a snapshot carries them (under the arm
    snapshot's ``driver`` key): the impedance set point (m), the trajectory request (its message's
    dict), the stop latch's state, the mode a resume returns to."""

    controller: str
    set_point: Optional[Tuple[float, float, float]] = field(default=None, metadata=older())
    trajectory: Any = field(default=None, metadata=older())
    stop: Any = field(default=None, metadata=older())
    resume_mode: Optional[Mode] = field(default=None, metadata=older())

    def check(self) -> str:
        return "" if self.controller == "driver" else (
            "key 'controller': expected 'driver', got %r" % (self.controller,))


class ArmDriver:
    """cfg: the robot's validated configuration; controller: its ArmController;
    on_tick: called with each ArmTick in the link thread (must return at once);
    snapshot_every: take the controller's snapshot before the first tick with telemetry and
    then every this many ticks (0: never); rate: the link's ticks per second.

    ``calibrate`` runs the robot calibration routine in place of the controller (from brake or
    hold, until ended): mode requests, set points and trajectories are refused meanwhile."""

    def __init__(self, cfg: RobotConfig, controller: ArmController,
                 on_tick: Optional[Callable[[ArmTick], None]] = None,
                 snapshot_every: int = 0, rate: float = 100.0) -> None:
        self.cfg = cfg
        self.rate = float(rate)  # Hz, the link's tick rate (the calibration routine's clock)
        self.controller = controller
        self.on_tick = on_tick
        self.calibration = cfg.delta_calibration()
        # the last conversion (telemetry, calibration, state): a tick handed the reply it was
        # checked on but not the check's result (a replay, a stale tick's last fresh reply)
        # converts it once, not again (DeltaTelemetry and DeltaState are frozen: the same
        # object converts to the same state)
        self._converted = None  # type: Optional[Tuple[DeltaTelemetry, DeltaCalibration, Any]]
        self.kin = ArmKinematics(cfg.delta, cfg.masses)
        self.home = tuple(float(v) for v in cfg.delta.home_position)
        self.last = None  # type: Optional[ArmTick]
        self._requests = collections.deque()  # type: Deque[ModeRequest]
        self._lock = threading.Lock()
        self._shutdown = False
        self.snapshot_every = int(snapshot_every)
        self._next_snapshot = None  # type: Optional[int]
        # an input kept for the next request of its mode (used once): the set point (m) and the
        # trajectory's data (waypoints in s from when it is taken, m); state a replay restores
        self._set_point = None  # type: Optional[Tuple[float, float, float]]
        self._trajectory = None  # type: Optional[dict]
        self.routine = None  # type: Optional[CalibrationRoutine]  # while calibrating
        self.stop = StopLatch(cfg.stop)  # omnid.safety.stop: a stop holds until a resume
        self.torque_refusal = ""  # why every torque mode is refused ('' none: the node sets it)
        self._resume_mode = None  # type: Optional[Mode]  # the mode a stop interrupted
        self._entering = None  # type: Optional[ModeRequest]  # taken, its start-up running
        self._twist = None  # type: Optional[List[float]]  # the base's latest odometry twist
        self._twist_age = 0  # ticks since a twist last arrived
        self.twist_timeout = True  # (a replay turns it off: the zero it gave is recorded)
        self.bad_twists = 0

    def request(self, mode: Mode) -> ModeRequest:
        """Queue a mode request for the next tick (any thread)."""
        r = ModeRequest(mode)
        with self._lock:
            self._requests.append(r)
        return r

    def retune(self, changes: Dict[str, float]) -> ModeRequest:
        """Queue a retune of the controller's gains for the next tick (any thread); its
        ``wait`` gives (accepted, reason) from ArmController.retune."""
        r = ModeRequest(None, dict(changes))
        with self._lock:
            self._requests.append(r)
        return r

    def set_point(self, point: Sequence[float]) -> ModeRequest:
        """Queue an impedance set point (m, delta_base) for the next tick (any thread): taken at
        once in impedance mode, and by the next request for it."""
        r = ModeRequest(None, kind="set_point", data={"point": [float(v) for v in point]})
        with self._lock:
            self._requests.append(r)
        return r

    def follow(self, waypoints: Sequence[Tuple[float, Sequence[float]]],
               shape: str = "minimum_jerk") -> ModeRequest:
        """Queue a trajectory for motion mode: waypoints (s from when it is taken, m in
        delta_base); taken at once in motion mode, else kept for the next request for it, and
        timed from the measurement of the tick that takes it."""
        data = {"waypoints": [[float(t), [float(v) for v in x]] for t, x in waypoints],
                "shape": str(shape)}
        r = ModeRequest(None, kind="trajectory", data=data)
        with self._lock:
            self._requests.append(r)
        return r

    def calibrate(self, action: str, config: Optional[RoutineConfig] = None) -> ModeRequest:
        """Queue a calibration routine action for the next tick (any thread): 'start' (with
        ``config``), 'next' (the operator did what it asked), 'end' (back to the controller, in
        hold).  ``wait`` gives (accepted, reason); the prompt is ``calibration_prompt()``."""
        r = ModeRequest(None, kind="calibration", data={"action": str(action),
                                                        "config": config})
        with self._lock:
            self._requests.append(r)
        return r

    def estop(self, pressed: bool = True, who: str = "e-stop") -> ModeRequest:
        """Queue the e-stop input for the next tick (any thread): pressed, the arm holds where it
        is with its load and stays held (the base stops with it); released, it stays held until
        ``resume``."""
        return self._queue("estop", {"pressed": bool(pressed), "who": str(who)})

    def team_stop(self, reason: str) -> ModeRequest:
        """Another robot's stop, or a team-wide e-stop (team coupling on): the arm holds."""
        return self._queue("team_stop", {"reason": str(reason)})

    def enable(self, held: bool) -> ModeRequest:
        """The enabling (dead-man) input, when the robot's stop requires one: released, or not
        heard for its timeout, is a stop."""
        return self._queue("enable", {"held": bool(held)})

    def heartbeat(self) -> ModeRequest:
        """The team's heartbeat (team coupling on): not heard for its timeout, the arm holds."""
        return self._queue("heartbeat", {})

    def base_twist(self, twist: Sequence[float]) -> None:
        """The base's wheel odometry twist (v_x, v_y m/s, omega_z rad/s, base_link; any thread):
        the latest one is given to the controller before the next tick (its payload velocity,
        for the speed limit) and recorded on delta/input when it differs from the one the
        controller has by more than TWIST_RESOLUTION; the ones it supersedes are not.  One not
        of 3 finite numbers is counted in ``bad_twists`` and dropped.  None heard for
        TWIST_TIMEOUT s (a base_node gone), the controller is given zero, recorded so."""
        try:
            values = [float(v) for v in twist]
        except (TypeError, ValueError):
            values = []
        if len(values) != 3 or not all(map(math.isfinite, values)):
            self.bad_twists += 1  # (counted, dropped: the controller keeps the last good one)
            return
        with self._lock:
            self._twist = values

    def apply_input(self, kind: str, data: Dict[str, Any]) -> Optional[ModeRequest]:
        """An input by the kind and data delta/input records it with (INPUT_KINDS; the named
        methods' arguments as a dict): what a replay gives back for each recorded one, so it
        goes through the same method as the node's callback did.  ValueError on a kind that is
        not one."""
        if kind == "set_point":
            return self.set_point(data["point"])
        if kind == "trajectory":
            return self.follow(data["waypoints"], data.get("shape", "minimum_jerk"))
        if kind == "estop":
            return self.estop(data.get("pressed", True), data.get("who", "e-stop"))
        if kind == "team_stop":
            return self.team_stop(data.get("reason", "team stop"))
        if kind == "resume":
            return self.resume()
        if kind == "enable":
            return self.enable(data.get("held", False))
        if kind == "heartbeat":
            return self.heartbeat()
        if kind == "base_twist":
            self.base_twist(data["twist"])
            return None
        raise ValueError("input kind: expected one of %s, got %r" % (", ".join(INPUT_KINDS), kind))

    def resume(self) -> ModeRequest:
        """The explicit resume after a stop: refused while a source still asserts one; accepted,
        the mode the stop interrupted is asked for again, its start-up checks and all."""
        return self._queue("resume", {})

    def _queue(self, kind: str, data: dict) -> ModeRequest:
        r = ModeRequest(None, kind=kind, data=data)
        with self._lock:
            self._requests.append(r)
        return r

    def _stop_input(self, kind: str, data: dict, t: Optional[float],
                    wrist: Optional[Sequence[float]]) -> Tuple[bool, str]:
        """An e-stop, team stop, enabling input, heartbeat or resume, at this tick's measurement
        time."""
        now = t if t is not None else 0.0
        if kind == "resume":
            ok, why = self.stop.resume(now)
            if not ok:
                return False, why
            mode, self._resume_mode = self._resume_mode, None
            if mode is None or mode in (Mode.BRAKE, Mode.HOLD):
                return True, ""
            return self._request(mode, t, wrist)
        was = self.stop.stopped
        if kind == "estop":
            self.stop.estop(now, bool(data.get("pressed", True)), str(data.get("who", "e-stop")))
        elif kind == "enable":
            self.stop.enable(now, bool(data.get("held", False)))
            self.stop.update(now)
        elif kind == "heartbeat":
            self.stop.heartbeat(now)
        else:
            if not self.stop.config.team:
                return False, "team coupling is off: each robot stops on its own inputs"
            self.stop.team_stop(now, str(data.get("reason", "team stop")))
        self._on_stop(was)
        return True, ""

    def _on_stop(self, was: bool) -> None:
        """A stop that just began: the arm holds where it is (the routine, if calibrating, brakes),
        and the mode it interrupted is kept for the resume."""
        if self.stop.stopped and not was:
            c = self.controller
            if self.routine is not None:  # calibrating: the routine brakes (the load stays up)
                self.routine.abort("stopped: %s" % self.stop.reason)
            if c.mode not in (Mode.BRAKE, Mode.HOLD):
                self._resume_mode = c.mode
                c.request(Mode.HOLD, why="stopped: %s" % self.stop.reason)

    def calibration_prompt(self) -> str:
        routine = self.routine
        return routine.prompt() if routine is not None else ""

    def _calibration(self, data: dict) -> Tuple[bool, str]:
        action, c, routine = data.get("action"), self.controller, self.routine
        if action == "start":
            if routine is not None:
                return False, "the calibration routine is running already"
            if c.mode not in (Mode.BRAKE, Mode.HOLD):
                return False, ("calibration starts from brake or hold (nothing on the wrist), "
                               "not %s" % c.mode.value)
            sea_ = self.cfg.sea
            self.routine = CalibrationRoutine(data.get("config") or RoutineConfig(), self.rate,
                                              sea_.encoder_bits, sea_.torque_limit,
                                              sea_.stiffness)
            c.request(Mode.BRAKE)  # what the controller resumes from is a brake, never a load
            return True, ""
        if routine is None:
            return False, "no calibration routine is running"
        if action == "next":
            return routine.proceed()
        if action == "end":
            self.routine = None
            if routine.state == "aborted":
                return True, ""
            # the routine held the last mass: the controller holds it too (hold servoes the
            # actuators where they are), so ending never lets go of what is on the wrist
            accepted, reason = c.request(Mode.HOLD)
            return True, "" if accepted else reason
        return False, "calibration action: expected start, next or end, got %r" % (action,)

    def _within(self, x: Sequence[float]) -> bool:
        """Inside the workspace sphere the controller's own checks use (its boundary)."""
        b = self.controller.boundary
        return sum((p - c) ** 2 for p, c in zip(x, b.centre)) <= b.radius * b.radius

    def _near(self, x: Sequence[float], wrist: Optional[Sequence[float]]) -> str:
        """'' when x is within MAX_INPUT_STEP of the wrist, else why not."""
        if wrist is None:
            return "no measured wrist position to start from"
        d = math.sqrt(sum((a - b) ** 2 for a, b in zip(x, wrist)))
        if d > MAX_INPUT_STEP:
            return ("%s is %.0f mm from the wrist (at most %.0f mm: move it there in steps or "
                    "along a trajectory)" % (_mm(x), 1e3 * d, 1e3 * MAX_INPUT_STEP))
        return ""

    def _set_point_now(self, p: Tuple[float, float, float],
                       wrist: Optional[Sequence[float]]) -> Tuple[bool, str]:
        far = self._near(p, wrist)
        if far:
            return False, "set point " + far
        self.controller.impedance.set_point(p)
        return True, ""

    def _trajectory_now(self, data: dict, t: Optional[float],
                        wrist: Optional[Sequence[float]]) -> Tuple[bool, str]:
        """The trajectory timed from t (this tick's measurement), its first waypoint at the
        wrist: a trajectory that starts elsewhere would be a step of the motion law."""
        if t is None or wrist is None:
            return False, "trajectory: no measurement to start it from"
        try:
            waypoints = [(t + float(dt), x) for dt, x in data["waypoints"]]
            trajectory = CartesianTrajectory(waypoints, data.get("shape", "minimum_jerk"))
        except (OmnidError, TypeError, ValueError, KeyError) as e:
            return False, "trajectory: %s" % e
        far = self._near(waypoints[0][1], wrist)
        if far:
            return False, "trajectory: its first waypoint " + far
        self.controller.motion.set_trajectory(trajectory)
        return True, ""

    def _apply_input(self, kind: str, data: dict, t: Optional[float],
                     wrist: Optional[Sequence[float]]) -> Tuple[bool, str]:
        """A set point or trajectory: inside the workspace sphere; taken now in its mode (then
        near the wrist), else kept for the next request for its mode."""
        c = self.controller
        radius = c.boundary.radius
        if kind == "set_point":
            p = tuple(data.get("point", ()))
            if len(p) != 3 or not all(isinstance(v, float) and math.isfinite(v) for v in p):
                return False, "set point: expected 3 finite numbers (m), got %r" % (p,)
            if not self._within(p):
                return False, ("set point %s is outside the %.2f m workspace sphere"
                               % (_mm(p), radius))
            if c.mode is Mode.IMPEDANCE:
                return self._set_point_now(p, wrist)
            self._set_point = p
            return True, ""
        try:
            points = [(float(dt), [float(v) for v in x]) for dt, x in data["waypoints"]]
        except (KeyError, TypeError, ValueError) as e:
            return False, "trajectory: expected waypoints [[t, [x, y, z]], ...]: %s" % e
        if any(dt < 0.0 for dt, _ in points):
            return False, "trajectory: a waypoint's time is before the start"
        outside = [x for _, x in points if not self._within(x)]
        if outside:
            return False, ("trajectory: waypoint %s is outside the %.2f m workspace sphere"
                           % (_mm(outside[0]), radius))
        if c.mode is Mode.MOTION:
            return self._trajectory_now(data, t, wrist)
        self._trajectory = dict(data)
        return True, ""

    def waits_for_heartbeat(self, mode: Mode) -> bool:
        """``mode`` is refused until the team's heartbeat is heard: a float mode with team
        coupling on (the guard watches only once a beat was heard)."""
        return mode in FLOAT_MODES and self.stop.config.team and not self.stop.heartbeat_heard

    def shut_down(self) -> None:
        """From now on every tick brakes (the node is stopping): the load stays on the springs."""
        self._shutdown = True

    def _apply_requests(self, t: Optional[float], wrist: Optional[Sequence[float]]
                        ) -> Tuple[List[Input], List[Tuple[str, bool, str]], List[Retune]]:
        """This tick's queued requests, with its measurement time and wrist position (None
        without telemetry)."""
        with self._lock:
            if not self._requests:
                return [], [], []
            pending, self._requests = list(self._requests), collections.deque()
        pending = [r for r in pending if r.take()]
        inputs = []  # type: List[Input]
        modes = []  # type: List[Tuple[str, bool, str]]
        retunes = []  # type: List[Retune]
        # the inputs first, then the mode requests, then the retunes (each in the order made):
        # the order a replay applies a tick's records in, whatever the threads' interleaving was
        for r in pending:
            if r.kind == "calibration":
                accepted, reason = self._calibration(r.data)  # type: ignore[arg-type]
                r.resolve(accepted, reason)
                continue
            if r.kind in _STOP_KINDS:  # before everything: a stop is never refused
                accepted, reason = self._stop_input(r.kind, r.data, t, wrist)  # type: ignore
                inputs.append((r.kind, cast(dict, r.data), accepted, reason))
                r.resolve(accepted, reason)
                continue
            if r.kind and self.routine is not None:
                r.resolve(False, "the calibration routine is running")
                continue
            if r.kind:
                accepted, reason = self._apply_input(r.kind, r.data, t, wrist)  # type: ignore
                inputs.append((r.kind, cast(dict, r.data), accepted, reason))
                r.resolve(accepted, reason)
        for r in pending:
            if r.mode is not None and self.routine is not None:
                r.resolve(False, "the calibration routine is running (end it first)")
                r.resolve_entered(*r.result)  # type: ignore[misc]
                continue
            if r.mode is not None:
                accepted, reason = self._request(r.mode, t, wrist)
                modes.append((r.mode.value, accepted, reason))
                r.resolve(accepted, reason)
                if self._entering is not None:  # a later request supersedes its wait
                    self._entering.resolve_entered(False, "superseded by a request for %s"
                                                   % r.mode.value)
                    self._entering = None
                if not accepted:
                    r.resolve_entered(False, reason)
                else:
                    self._entering = r  # decided by the ticks that follow (_check_entered)
        for r in pending:
            if r.mode is None and not r.kind:
                accepted, reason = self.controller.retune(r.changes)
                retunes.append((dict(cast(Dict[str, float], r.changes)), accepted, reason,
                                self.controller.gains()))
                r.resolve(accepted, reason)
        return inputs, modes, retunes

    def _request(self, mode: Mode, t: Optional[float],
                 wrist: Optional[Sequence[float]]) -> Tuple[bool, str]:
        """A mode request; impedance and motion take (and use up) the input kept for them."""
        c = self.controller
        if self.stop.stopped and mode not in (Mode.BRAKE, Mode.HOLD):
            return False, "refused %s: stopped (%s); resume first" % (mode.value,
                                                                     self.stop.reason)
        if self.torque_refusal and mode in TORQUE_MODES:
            return False, "refused %s: %s" % (mode.value, self.torque_refusal)
        if self.waits_for_heartbeat(mode):
            # the heartbeat guard watches only once a beat was heard: floating before it, a
            # team monitor that never came up would go unnoticed
            return False, ("refused %s: team coupling is on (stop.team) and the team's "
                           "heartbeat (/team/heartbeat, from team_monitor) has not been heard"
                           % mode.value)
        if mode is Mode.MOTION:
            if self._trajectory is None:
                return c.request(mode)  # refused: no trajectory
            data, self._trajectory = self._trajectory, None
            accepted, reason = c.request(mode, trajectory=_HOLD_TRAJECTORY(wrist, t))
            if accepted:
                ok, why = self._trajectory_now(data, t, wrist)
                if not ok:
                    c.request(Mode.HOLD)
                    return False, "refused motion: " + why
            return accepted, reason
        if mode is Mode.IMPEDANCE:
            p, self._set_point = self._set_point, None
            if p is not None:
                far = self._near(p, wrist)
                if far:
                    return False, "refused impedance: its set point " + far
            return c.request(mode, set_point=p)
        return c.request(mode)

    def _wrist(self, state: DeltaState) -> Optional[Tuple[float, float, float]]:
        try:
            return tuple(self.kin.evaluate(state.proximal_angles.tolist()).x)  # type: ignore
        except ArmKinematicsError:
            return None

    def driver_snapshot(self) -> dict:
        """The inputs kept for a later request (a replay restores them with the controller's
        snapshot)."""
        return encode(DriverState("driver", self._set_point, self._trajectory,
                                  self.stop.snapshot(), self._resume_mode))

    def restore_driver(self, state: dict) -> None:
        """``driver_snapshot()``'s dict back; SnapshotError naming the key (nothing changed) when
        it is not one."""
        s = decode(DriverState, state, "ArmDriver.restore_driver")  # type: DriverState
        if s.stop is not None:  # (older bags: not stopped)
            self.stop.restore(s.stop)
        self._resume_mode, self._set_point, self._trajectory = (s.resume_mode, s.set_point,
                                                                 s.trajectory)

    def measurement(self, inp: TickInput, state: DeltaState) -> ArmMeasurement:
        t = state.firmware_time
        if not inp.fresh and inp.telemetry_age is not None:
            t += inp.telemetry_age
        return ArmMeasurement(t, state.proximal_angles, state.actuator_angles,
                              state.gimbal_angles, state.spring_torques, inp.fresh,
                              bool(int(state.status) & _BRAKES_ENGAGED),
                              inp.state is not LinkState.OK)

    def check(self, telemetry: DeltaTelemetry) -> DeltaState:
        """The DevicePoller's check: this reply converted as a tick converts it (the poller hands
        the result to command() in TickInput.converted); raises EncoderError on ticks beyond
        the encoders' range, which the poller counts as a lost reply.  (The ticks are integers
        and the calibration is finite, so the angles are; the controller brakes on a non-finite
        measurement all the same.)  A status with a bit this protocol does not name, or a
        non-finite measured joint torque (the firmware's own estimate: the controller does not
        use it, but it is recorded and shown), raises ValueError: no working firmware of this
        protocol sends one."""
        if telemetry.status & ~DELTA_STATUS_BITS:
            raise ValueError("status 0x%04x: bits no firmware of this protocol sets"
                             % (telemetry.status,))
        t0, t1, t2 = telemetry.joint_torques
        if not (math.isfinite(t0) and math.isfinite(t1) and math.isfinite(t2)):
            raise ValueError("joint torques %r: not finite" % (tuple(telemetry.joint_torques),))
        return self._to_state(telemetry)

    def _to_state(self, telemetry: DeltaTelemetry) -> DeltaState:
        last = self._converted
        if last is not None and last[0] is telemetry and last[1] is self.calibration:
            return last[2]
        state = telemetry.to_state(self.calibration)
        self._converted = (telemetry, self.calibration, state)
        return state

    def command(self, inp: TickInput) -> Optional[DeltaCommand]:
        """The DevicePoller's command function (see the module docstring)."""
        telemetry = cast(Optional[DeltaTelemetry], inp.telemetry)
        snapshot = None
        if self.snapshot_every > 0 and telemetry is not None and inp.fresh and (
                self._next_snapshot is None or inp.tick >= self._next_snapshot):
            # on fresh ticks only: a replay has this tick's telemetry to start from
            snapshot = self.controller.snapshot()
            snapshot["driver"] = self.driver_snapshot()
            self._next_snapshot = inp.tick + self.snapshot_every
        state = m = wrist = None
        if telemetry is not None and not self._shutdown:
            state = inp.converted if isinstance(inp.converted, DeltaState) \
                else self._to_state(telemetry)
            m = self.measurement(inp, state)
        with self._lock:
            pending = bool(self._requests)
            twist, self._twist = self._twist, None
        inputs, modes, retunes = [], [], []  # type: ignore[var-annotated]
        if pending:  # (the wrist before the step only when a request may need it)
            before = self._wrist(state) if state is not None else None
            inputs, modes, retunes = self._apply_requests(None if m is None else m.t, before)
        self._twist_age = 0 if twist is not None else self._twist_age + 1
        if twist is None and self.twist_timeout and self._twist_age > TWIST_TIMEOUT * self.rate \
                and any(self.controller.base_twist):
            twist = [0.0, 0.0, 0.0]  # the base's odometry not heard: not moving, as far as known
        if twist is not None and max(abs(a - b) for a, b in zip(
                twist, self.controller.base_twist)) > TWIST_RESOLUTION:
            self.controller.set_base_twist(twist)  # (within the resolution: the last one kept)
            inputs.append(("base_twist", {"twist": twist}, True, ""))
        requests = tuple(modes)
        if m is not None and (self.stop.config.require_enable or self.stop.config.team):
            was = self.stop.stopped  # the enabling input's and the heartbeat's timeouts
            self.stop.update(m.t)
            self._on_stop(was)
        routine = self.routine
        if routine is not None and not self._shutdown:
            return self._routine_tick(inp, telemetry, state, routine, requests, retunes, inputs)
        if m is None:
            cmd = ArmCommand(ArmMode.BRAKE, reason="shutting down" if self._shutdown
                             else "no telemetry yet")
            if self._shutdown:
                self.controller.request(Mode.BRAKE)
        else:
            cmd = self.controller.step(m)
            trip = self.controller.take_trip()
            if trip is not None:  # a guard's stop: the latch holds it until a resume
                was = self.stop.stopped
                self.stop.fault(m.t, trip[1])
                if not was:
                    self._resume_mode = trip[0]
                self._on_stop(was)
            snap = self.controller._snapshot  # its evaluation of these angles, when it made one
            assert state is not None  # (m is made from it)
            theta = state.proximal_angles.tolist()
            wrist = cast(Vec3, tuple(snap.x)) if snap is not None and list(snap.theta) == theta \
                else self._wrist(state)
        c = self.controller
        if self._entering is not None:
            self._check_entered(self._entering)
        record = ArmTick(inp.tick, inp.now, inp.state, inp.fresh, telemetry, state, requests, cmd,
                         wrist, c.mode.value, c.reason, c.warnings(),
                         tuple(retunes), snapshot, c.terms, c.share_condition,
                         inp.telemetry_age, tuple(inputs), inp.missed_ticks, running=c.running,
                         load=c.load)
        self.last = record
        if self.on_tick is not None:
            self.on_tick(record)
        if not cmd.sent:  # a missed reply inside the stale tier: the firmware keeps the last
            return None
        return to_delta_command(cmd, self.calibration, self.cfg.sea.torque_limit)


    def _check_entered(self, r: ModeRequest) -> None:
        """After the step: the pending request ``r``'s mode runs past its start-up, or was left."""
        c = self.controller
        assert r.mode is not None  # (only a mode request is entering)
        if c.mode is not r.mode:  # the start-up refused it (hold), a stop, a fault, the link
            r.resolve_entered(False, "%s ended in %s%s" % (
                r.mode.value, c.mode.value, ": " + c.reason if c.reason else ""))
            self._entering = None
        elif c.running:
            r.resolve_entered(True, "")
            self._entering = None

    def _routine_tick(self, inp: TickInput, telemetry: Optional[DeltaTelemetry],
                      state: Optional[DeltaState], routine: CalibrationRoutine,
                      requests: tuple, retunes: list, inputs: list) -> DeltaCommand:
        """A tick of the calibration routine: raw telemetry in (fresh only), its command out,
        unconverted (it works in the firmware's own units: no calibration is trusted)."""
        dcmd, step = routine.step(inp.tick, telemetry if inp.fresh else None)
        mode = _ARM_MODES.get(int(dcmd.mode), ArmMode.BRAKE)
        cmd = ArmCommand(mode, cast(Vec3, tuple(dcmd.torques)) if mode is ArmMode.TORQUE
                         else (0.0, 0.0, 0.0),
                         reason="calibration %s: %s" % (step.stage, step.reason or step.state),
                         release_brakes=bool(int(dcmd.flags) & _RELEASE))
        record = ArmTick(inp.tick, inp.now, inp.state, inp.fresh, telemetry, state, requests,
                         cmd, None, "calibration", step.reason, "", tuple(retunes), None, (),
                         float("nan"), inp.telemetry_age, tuple(inputs), inp.missed_ticks, step)
        self.last = record
        if self.on_tick is not None:
            self.on_tick(record)
        return dcmd


def robot_arm_controller(cfg: RobotConfig, payload=None, grasp: int = 0,
                         control=None, robot: str = "") -> ArmController:
    """The ArmController of a robot: its kinematics, its control config (or ``control``), the
    payload and grasp, the tunable gains' ranges scaled to its safety bound on K_i, and the
    safety section's stiffness bounds (checked at every mode start and retune); ``robot``: its
    name in the refusals (with its grasp's number)."""
    sf = cfg.safety
    ctl = ArmController(ArmKinematics(cfg.delta, cfg.masses), control or cfg.control, payload,
                        grasp, arm_gains(sf.max_wrist_stiffness),
                        (sf.max_wrist_stiffness, sf.max_payload_stiffness,
                         sf.max_payload_rotational_stiffness))
    ctl.robot = robot
    return ctl


_STOP_KINDS = ("estop", "team_stop", "resume", "enable", "heartbeat")
"""The inputs of the stop (omnid.safety.stop), recorded on delta/input like set points."""

TWIST_TIMEOUT = 0.2
"""s without a base twist (base_node's odom at 100 Hz) before the controller is given zero."""

TWIST_RESOLUTION = 1e-4
"""m/s (and rad/s): a base twist this close to the one the controller has is not given to it
(nor recorded): the payload's speed to 0.1 mm/s, and a base at rest costs nothing."""

MAX_INPUT_STEP = 0.02
"""m: how far from the wrist a set point or a trajectory's first waypoint may be when it is
taken (the impedance spring pulls 6 N at 2 cm; the motion law starts from where the arm is)."""


def _HOLD_TRAJECTORY(wrist: Optional[Sequence[float]], t: Optional[float]) -> Any:
    """A one-point trajectory at the wrist: what motion mode is entered with before the
    requested trajectory is set (so a refused one leaves nothing to follow)."""
    return CartesianTrajectory([(t or 0.0, list(wrist) if wrist is not None else [0.0] * 3)])


def _mm(x: Sequence[float]) -> str:
    return "(%s) mm" % ", ".join("%.0f" % (1e3 * v) for v in x)


def _within(t: float, limit: float) -> float:
    """``t`` clamped to +-``limit``; a NaN stays NaN (the encoder refuses it and the poller
    sends the brake: a NaN clamped by min/max would go out as a full -limit torque)."""
    return limit if t > limit else -limit if t < -limit else t


def to_delta_command(cmd: ArmCommand, calibration: Optional[DeltaCalibration] = None,
                     limit: float = math.inf) -> DeltaCommand:
    """The firmware's command for an ArmCommand (torques only in TORQUE mode), its torques
    turned into the firmware's set-points by the arm's calibration (unchanged when nominal) and
    held within +-``limit`` (Nm in the firmware's units: sea.torque_limit, where the firmware
    clamps).  The controller keeps its torques within the limit in the springs' true units; a
    calibration's gain and zero offset can carry a set-point past it (a spring 10 % softer with
    a 2000-count zero: 9 Nm went out as 10.09), and no command on the wire exceeds the limit."""
    torques = cast(Vec3, tuple(cmd.torques)) if cmd.mode is ArmMode.TORQUE else (0.0, 0.0, 0.0)
    if cmd.mode is ArmMode.TORQUE:
        if calibration is not None and not calibration.nominal:
            torques = calibration.firmware_torques(torques)
        torques = (_within(torques[0], limit), _within(torques[1], limit),
                   _within(torques[2], limit))
    return DeltaCommand(_MODES[cmd.mode], torques, _RELEASE if cmd.release_brakes else 0)
