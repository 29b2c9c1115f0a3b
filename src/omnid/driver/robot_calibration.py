"""The robot calibration routine the Delta node runs: home jig, relaxed springs, known weights.

What it measures, from raw telemetry only (no calibration is trusted while it runs):

1. ``jig``: the operator pins the arm in the home jig (every proximal link at the home angle, the
   wrist plate level) with nothing on the wrist.  Brakes on; the proximal and gimbal readings over
   a still window give the encoder zeros (``omnid calibrate robot``: zero = reading - home).
2. ``relax_up``, ``relax_down``: still in the jig, each spring is wound by +``preload`` (then
   -preload) Nm and the motors are switched off (DeltaMode.RELAX): each actuator coasts until
   its spring's torque is within the drive's friction.  The (actuator - proximal) reading then
   sits just above (below) the spring's true zero; the two bracket it, their midpoint is the
   zero and their half-gap the friction band.  A proximal joint that moves in the jig means the
   jig is not holding: the routine brakes and aborts.
3. ``load``: the motors hold their actuators (DeltaMode.HOLD) and the operator takes the jig
   away and hangs known masses at the wrist, heavier then lighter (``loads_kg``, the hanger
   included).  At each, once still, the deflection and the proximal angles are sampled: the
   fit of the static joint torques (the model's statics for that mass) against deflection is
   each spring's k, loading and unloading branches together so that joint friction, which
   opposes the motion, cancels between them.

The routine is a pure state machine stepped once per control tick with the tick's telemetry
(None when none is fresh); it gives the Delta command and a ``Step`` record (published on
``delta/calibration``, recorded in the bag).  It waits for ``proceed()`` (the node's
``calibration/next`` service) wherever the operator has to do something, saying what in the
step's prompt.  It never relaxes out of the jig stages and never lets go of a load: an abort
brakes, and the end holds the last load until the operator takes it off.
"""
import math
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

from omnid.link.messages import CommandFlags, DeltaCommand, DeltaMode, DeltaTelemetry
from omnid.model import sea

STAGES = ("jig", "relax_up", "relax_down", "load")
STATES = ("wait", "settle", "sample", "done", "aborted")


@dataclass(frozen=True)
class RoutineConfig:
    """The routine's numbers.  loads_kg: the masses hung at the wrist in turn, hanger included
    (kg), loading; they are then unloaded in reverse; preload: Nm wound into each spring before
    it relaxes; times in s; max_jig_motion: rad a proximal joint may move in the jig;
    max_sample_motion: rad of proximal motion within a sample window still counted as still;
    retries: windows re-sampled while not still before the routine aborts."""

    loads_kg: Tuple[float, ...] = (0.5, 1.5, 2.5, 3.5)
    preload: float = 1.0
    wind_time: float = 0.3
    relax_time: float = 0.8
    brake_settle: float = 0.2
    load_settle: float = 1.5
    window: float = 1.0
    max_jig_motion: float = 0.002
    max_sample_motion: float = 3e-4
    retries: int = 3
    stale_abort: float = 0.5

    def __post_init__(self) -> None:
        if len(self.loads_kg) < 3 or any(not (math.isfinite(m) and m > 0) for m in
                                         self.loads_kg):
            raise ValueError("loads_kg: expected at least 3 positive masses (kg), got %r"
                             % (self.loads_kg,))
        if not 0.0 < self.preload <= 3.0:
            raise ValueError("preload: expected within (0, 3] Nm, got %r" % (self.preload,))


@dataclass(frozen=True)
class Step:
    """One tick of the routine: stage (STAGES), load_kg (the mass on the wrist, 0 in the jig),
    state (STATES), prompt (what the operator is asked, while waiting), reason (why aborted)."""

    tick: int
    stage: str
    load_kg: float
    state: str
    prompt: str = ""
    reason: str = ""


_BRAKE = DeltaCommand(int(DeltaMode.BRAKE))
_RELEASE = int(CommandFlags.RELEASE_BRAKES)


class CalibrationRoutine:
    """Stepped once per control tick at ``rate_hz``; bits: the SEA encoders' resolution."""

    def __init__(self, config: RoutineConfig = RoutineConfig(), rate_hz: float = 100.0,
                 bits: int = sea.PROXIMAL_ENCODER_BITS, torque_limit: float = 9.0,
                 stiffness: float = 60.1) -> None:
        self.config = config
        self.rate = float(rate_hz)
        self.bits = int(bits)
        self.torque_limit = float(torque_limit)
        self.stiffness = float(stiffness)
        c = config
        loads = list(c.loads_kg) + list(reversed(c.loads_kg[:-1]))
        # the plan: (stage, load, action) with action 'wait' (prompt), 'brake', 'wind+', 'wind-',
        # 'relax', 'hold' (settle time, then sample)
        self._plan = [("jig", 0.0, "wait", "Pin the arm in the home jig (every proximal link at "
                       "home, the wrist plate level) with nothing on the wrist, then continue."),
                      ("jig", 0.0, "brake", ""),
                      ("relax_up", 0.0, "wind+", ""), ("relax_up", 0.0, "relax", ""),
                      ("relax_down", 0.0, "wind-", ""), ("relax_down", 0.0, "relax", "")]
        for i, m in enumerate(loads):
            first = ("Take the jig away and hang the hanger with %.3g kg in all at the wrist, "
                     "then continue." % m)
            change = "Make the mass at the wrist %.3g kg in all (hanger included), then continue." % m
            self._plan.append(("load", m, "wait", first if i == 0 else change))
            self._plan.append(("load", m, "hold", ""))
        self._first_hold = next(i for i, p in enumerate(self._plan) if p[0] == "load")
        self._index = 0
        self._ticks = 0          # ticks spent in the current action
        self._proceed = False
        self._window = []        # type: List[Sequence[int]]
        self._tries = 0
        self._jig_ticks = None   # type: Optional[Sequence[int]]
        self._stale = 0
        self._released = False
        self.state = "wait"
        self.reason = ""
        self._last_command = _BRAKE

    # -- the operator ---------------------------------------------------------------------------
    @property
    def waiting(self) -> bool:
        return self.state == "wait"

    @property
    def finished(self) -> bool:
        return self.state in ("done", "aborted")

    def current(self) -> Tuple[str, float]:
        """The stage and the mass (kg) the routine is at (or ends at)."""
        stage, load = self._plan[min(self._index, len(self._plan) - 1)][:2]
        return stage, load

    def prompt(self) -> str:
        if self.state == "done":
            return "Calibration recorded; the arm holds the last mass: take it off."
        if self.state == "aborted":
            return "Calibration aborted (%s); the arm is braked." % self.reason
        return self._plan[self._index][3] if self.waiting else ""

    def proceed(self) -> Tuple[bool, str]:
        """The operator has done what the prompt asked (any thread; taken at the next tick)."""
        if not self.waiting:
            return False, "not waiting for the operator (state %s)" % self.state
        self._proceed = True
        return True, ""

    def abort(self, reason: str) -> None:
        if not self.finished:
            self.state, self.reason = "aborted", reason

    # -- the tick -------------------------------------------------------------------------------
    def _counts(self, a: int, b: int) -> int:
        return sea.wrap_counts(int(a) - int(b), self.bits)

    def _command(self, mode: DeltaMode, torques: Tuple[float, float, float] = (0.0, 0.0, 0.0)
                 ) -> DeltaCommand:
        flags = _RELEASE if mode != DeltaMode.BRAKE else 0
        return DeltaCommand(int(mode), torques, flags)

    def _advance(self) -> None:
        self._index += 1
        self._ticks = 0
        self._window = []
        self._tries = 0
        if self._index >= len(self._plan):
            self.state = "done"
        else:
            self.state = "wait" if self._plan[self._index][2] == "wait" else "settle"

    def step(self, tick: int, telemetry: Optional[DeltaTelemetry]) -> Tuple[DeltaCommand, Step]:
        """This tick's command and record; telemetry None when the link had none fresh."""
        c = self.config
        if self.finished:
            cmd = _BRAKE if self.state == "aborted" else self._command(DeltaMode.HOLD)
            return cmd, self._record(tick)
        if telemetry is None:
            self._stale += 1
            if self._stale > c.stale_abort * self.rate:
                self.abort("no telemetry for %.1f s" % c.stale_abort)
                return _BRAKE, self._record(tick)
            return self._last_command, self._record(tick)
        self._stale = 0
        stage, load, action, _ = self._plan[self._index]
        deflection = [self._counts(a, p) for a, p in zip(telemetry.actuator_ticks,
                                                         telemetry.proximal_ticks)]
        scale = 2.0 * math.pi / float(1 << self.bits)
        worst = max(abs(d) * scale * self.stiffness for d in deflection)
        if worst > self.torque_limit:
            self.abort("a spring carries %.1f Nm, beyond the %.1f Nm limit" % (worst,
                                                                                self.torque_limit))
            return _BRAKE, self._record(tick)
        if stage in ("relax_up", "relax_down") and self._jig_ticks is not None:
            moved = max(abs(self._counts(p, q)) for p, q in zip(telemetry.proximal_ticks,
                                                                 self._jig_ticks)) * scale
            if moved > c.max_jig_motion:
                self.abort("a proximal joint moved %.1f mrad in the jig: it is not holding the "
                           "arm" % (1e3 * moved))
                return _BRAKE, self._record(tick)
        cmd = self._act(action, load, telemetry)
        self._last_command = cmd
        return cmd, self._record(tick, stage, load)

    def _act(self, action: str, load: float, telemetry: DeltaTelemetry) -> DeltaCommand:
        c = self.config
        # waiting: braked in the jig; once the springs are relaxed, the actuators held (hold) so
        # the jig can go and the masses be hung
        hold = self._command(DeltaMode.HOLD) if self._index >= self._first_hold else _BRAKE
        if action == "wait":
            if self._proceed:
                self._proceed = False
                self._advance()
            return hold
        self._ticks += 1
        if action in ("wind+", "wind-"):
            tau = c.preload if action == "wind+" else -c.preload
            if self._ticks >= int(round(c.wind_time * self.rate)):
                self._advance()
            return self._command(DeltaMode.TORQUE, (tau, tau, tau))
        mode = {"brake": DeltaMode.BRAKE, "relax": DeltaMode.RELAX,
                "hold": DeltaMode.HOLD}[action]
        settle = {"brake": c.brake_settle, "relax": c.relax_time, "hold": c.load_settle}[action]
        n_settle = int(round(settle * self.rate))
        n_window = int(round(c.window * self.rate))
        if self._ticks > n_settle:
            self.state = "sample"
            self._window.append(tuple(telemetry.proximal_ticks))
            if len(self._window) >= n_window:
                first = self._window[0]
                motion = max(abs(self._counts(p[j], first[j])) for p in self._window
                             for j in range(3)) * 2.0 * math.pi / float(1 << self.bits)
                if motion > c.max_sample_motion:
                    self._tries += 1
                    if self._tries > c.retries:
                        self.abort("the arm did not keep still at %.3g kg (%.2f mrad within a "
                                   "%.1f s window)" % (load, 1e3 * motion, c.window))
                        return _BRAKE
                    self._window = []
                    self._ticks = n_settle  # sample a fresh window
                    self.state = "settle"
                else:
                    if action == "brake":
                        self._jig_ticks = self._window[-1]
                    self._advance()
        else:
            self.state = "settle"
        return self._command(mode)

    def _record(self, tick: int, stage: Optional[str] = None,
                load: Optional[float] = None) -> Step:
        if stage is None:
            stage, load = self.current()
        state = self.state
        return Step(int(tick), stage, float(load or 0.0), state, self.prompt(),
                    self.reason if state == "aborted" else "")
