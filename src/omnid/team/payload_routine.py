"""The payload calibration routine people run (``omnid calibrate payload --live``), and the
simulator's payload_calibration scenario runs: it tells the operator each step, drives the
robots' modes, checks each segment as it is recorded, and says when the answer is determined.

Steps (``Stage``; DEFAULT_STAGES): the payload set down on the wrists, then turned about x,
about y and the other way about y, each held there.  At each the robots hold (their brakes-on
mode: the payload is supported while nobody holds it), the operator lets go, the routine waits
until every wrist is still and every force steady (``still_window``: the wrists moved under
``max_motion``, the forces changed under ``max_spread``; a hand on it shows), then starts the
robots' mode (``mode``, gravity_comp: each supports what it measures) whose start-up strokes
every arm up and back twice (omnid.control.startup): the slow back-and-forth whose second
period cancels the wrists' friction, and the segment the estimate uses
(omnid.analysis.calibrate).  As each start-up ends the segment is checked:

- every robot stroked both periods (a stroke cut short by a limit or a failed start-up is none);
- turned enough: a step that asks for a turn must be ``min_tilt_deg`` from every segment so far;
- its forces are the payload's weight alone (omnid.analysis.calibrate.screen: a hand resting on it,
  a contact, is seen as a force across gravity or a weight off the others');

and the estimate so far (omnid.analysis.calibrate.estimate, with its sigmas) says which COM
components the segments determine.  A segment that fails says why, and the step is asked again.
After the last step (or ``end`` once it is determined) the routine is done: ``result`` is the
estimate in ``calibrate_payload``'s form, which omnid.analysis.calibrate.write_payload writes.

A failed start-up leaves the arms holding, or braked (the brakes did not release, the firmware
braked): neither lets the payload be turned by hand, and a braked arm gives no hold ticks to
wait on.  So a turning step's prompt then says which robots are stiff and why, and ``next``
starts the mode again (hands off) before the turn; a set-down with any arm braked goes straight
to the start-up, as from power-on.

Pure: the adapter feeds every robot's ticks (``observe``), calls ``update`` with its clock, sends
the mode ``update`` returns to every robot and reports a refusal (``refused``: the routine
aborts, asking every robot to hold).  Every wait is bounded (``still_timeout``,
``startup_timeout``): a step that does not complete goes back to the operator, saying why.
"""
import math
from dataclasses import dataclass
from typing import Any, Dict, List, NamedTuple, Optional, Sequence, Tuple

import numpy as np

from omnid.analysis.calibrate import (
    HOLD,
    OBSERVABLE,
    STROKE,
    STROKE_GAP,
    CalibrationError,
    ErrorModel,
    Sampler,
    error_model,
    estimate,
    offset_of,
    screen,
    stroke_window,
)

STATES = ("wait", "let_go", "still", "start", "done", "aborted")
"""wait: for the operator to do the step's prompt; let_go: for the operator to take their hands
off (the robots hold); still: for the payload to come to rest; start: the robots' start-up
strokes; done; aborted."""


@dataclass(frozen=True)
class Stage:
    """A step: its name, the turn it asks for (a rotation vector, deg, world axes, from where
    the payload is; zeros: none) and what the operator is told."""

    name: str
    turn_deg: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    prompt: str = ""

    @property
    def turns(self) -> bool:
        return any(abs(a) > 0.0 for a in self.turn_deg)


DEFAULT_STAGES = (
    Stage("set_down", (0.0, 0.0, 0.0),
          "set the payload down on the wrists, about level, and take your hands off it"),
    Stage("tilt_x", (7.0, 0.0, 0.0),
          "hold the payload and tilt it about x (roll) by about 7 deg, and keep it there"),
    Stage("tilt_y", (-7.0, 7.0, 0.0),
          "hold the payload, roll it back level and tilt it about y (pitch) by about 7 deg, "
          "and keep it there"),
    Stage("tilt_y_back", (0.0, -14.0, 0.0),
          "hold the payload and tilt it about y the other way, about 7 deg past level, and "
          "keep it there"),
)


@dataclass(frozen=True)
class RoutineConfig:
    """mode: what the robots run at each orientation (its start-up's strokes are the
    segments); still_window (s), max_motion (m), max_spread (N): at rest is every wrist moving
    under max_motion and every force changing under max_spread over the last still_window of
    holding; still_timeout, startup_timeout (s): the bounds on those waits; min_tilt_deg: how
    far a turning step's orientation must be from every other segment's."""

    mode: str = "gravity_comp"
    still_window: float = 1.0
    max_motion: float = 0.001
    max_spread: float = 3.0
    still_timeout: float = 10.0
    startup_timeout: float = 6.0
    min_tilt_deg: float = 3.0

    def __post_init__(self) -> None:
        if self.mode not in ("gravity_comp", "float"):
            raise ValueError("mode: expected gravity_comp or float, got %r" % (self.mode,))
        for name in ("still_window", "max_motion", "max_spread", "still_timeout",
                     "startup_timeout", "min_tilt_deg"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (
                    math.isfinite(v) and v > 0):
                raise ValueError("%s: expected a positive number, got %r" % (name, v))


class Observation(NamedTuple):
    """One robot's control tick, as its Delta node records it: tick; fresh (its telemetry);
    command_mode and reason (delta/command: brake, hold or torque, and why); controller_mode
    (delta/state's mode); telemetry (delta/raw, omnid.link.messages.DeltaTelemetry, or None)."""

    tick: int
    fresh: bool
    command_mode: str
    reason: str
    controller_mode: str
    telemetry: Any


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    c = float(a @ b) / float(np.linalg.norm(a) * np.linalg.norm(b))
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def turn_text(turn_deg: Sequence[float]) -> str:
    return "(%s) deg" % ", ".join("%.0f" % a for a in turn_deg)


class PayloadRoutine:
    """The routine (module docstring).  samplers: each robot's Sampler (its grasp's rpy, its
    calibration); grasps: each robot's grasp position (payload frame, m); reference_com: the
    file's COM (kept for what is not observed); period_ticks: a start-up stroke's period in
    control ticks (control.startup.stroke_period x rate); file_mass: the file's, reported."""

    def __init__(self, samplers: Sequence[Sampler], grasps: Sequence[Sequence[float]],
                 reference_com: Sequence[float], period_ticks: int,
                 errors: ErrorModel = ErrorModel(), config: RoutineConfig = RoutineConfig(),
                 stages: Sequence[Stage] = DEFAULT_STAGES, file_mass: float = float("nan")
                 ) -> None:
        if len(samplers) != len(grasps) or len(samplers) < 1:
            raise ValueError("one sampler per grasp, got %d and %d" % (len(samplers),
                                                                     len(grasps)))
        if not stages:
            raise ValueError("stages: at least one")
        self.samplers = list(samplers)
        self.grasps = [list(map(float, g)) for g in grasps]
        self.reference = [float(c) for c in reference_com]
        self.period = int(period_ticks)
        self.errors = errors
        self.cfg = config
        self.stages = list(stages)
        self.file_mass = float(file_mass)
        self.n = len(self.samplers)
        self._modes = [""] * self.n  # each robot's controller mode, as last observed
        self._reasons = [""] * self.n  # and the reason its command gave
        self.stage = 0
        self.state = "wait"
        self.message = ""
        self.log = []  # type: List[str]
        self.forces = []  # type: List[List[np.ndarray]]  # the kept segments'
        self.rotations = []  # type: List[List[np.ndarray]]
        self.ticks = []  # type: List[List[Tuple[int, int]]]  # each kept segment's per robot
        self.rejected = []  # type: List[str]
        self.current = None  # type: Optional[Dict[str, Any]]  # the estimate so far
        self.result = None  # type: Optional[Dict[str, Any]]
        self._since = None  # type: Optional[float]  # when the present wait began (s)
        self._pending = None  # type: Optional[str]  # the mode to ask every robot for
        self._reset_samples()

    # --- the operator ---------------------------------------------------------------------
    @property
    def prompt(self) -> str:
        st = self.stages[self.stage] if self.stage < len(self.stages) else None
        if self.state == "wait" and st is not None:
            stiff = self._not_compliant() if st.turns else []
            if stiff:  # held or braked arms do not let the payload turn: start the mode first
                return "step %d of %d (%s): %s cannot be turned by hand (%s): hands off and " \
                    "say next to start %s again" % (
                        self.stage + 1, len(self.stages), st.name,
                        "the payload" if len(stiff) == self.n else "robot(s) %s" % ", ".join(
                            str(i + 1) for i in stiff),
                        "; ".join(self._state_of(i) for i in stiff), self.cfg.mode)
            return "step %d of %d (%s): %s; then next" % (self.stage + 1, len(self.stages),
                                                          st.name, st.prompt)
        if self.state == "let_go":
            return "let go: take your hands off the payload (the robots hold it); then next"
        if self.state == "still":
            return "hands off: waiting for the payload to come to rest"
        if self.state == "start":
            return "hands off: the robots are measuring (their start-up strokes)"
        if self.state == "done":
            return "done: %s" % ("every COM component determined" if self.determined
                                 else "not determined: %s" % self._unseen())
        return "aborted: %s" % self.message

    @property
    def unheard(self) -> List[int]:
        """The robots (0-based) no tick has been observed from yet."""
        return [i for i, m in enumerate(self._modes) if not m]

    @property
    def determined(self) -> bool:
        return self.current is not None and all(self.current["com_observed"])

    def _unseen(self) -> str:
        if self.current is None:
            return "no segment yet"
        return "COM %s not observed (sigma over %.0f mm): the file's kept" % (
            ", ".join(a for a, ok in zip("xyz", self.current["com_observed"]) if not ok),
            1e3 * OBSERVABLE)

    def proceed(self) -> Tuple[bool, str]:
        """The operator has done what the prompt asked: (accepted, why not)."""
        if self.state == "wait":
            st = self.stages[self.stage]
            if self.unheard:
                return False, "no tick heard from robot(s) %s yet" % ", ".join(
                    str(i + 1) for i in self.unheard)
            if not st.turns and any(m == "brake" for m in self._modes):
                # braked (at power-on, after a stop or a failed start-up): nothing moves, and a
                # braked arm gives no hold ticks to wait on; the start-up's own window checks
                # that the payload is still before it strokes
                self._say("step %d: the robots start %s from brake" % (self.stage + 1,
                                                                       self.cfg.mode))
                self._pending = self.cfg.mode
                self._go("start", None)
                return True, ""
            stiff = self._not_compliant() if st.turns else []
            if stiff:  # (the prompt said so): the mode again, hands off, then the turn
                self._say("step %d: %s; the robots start %s again" % (
                    self.stage + 1, "; ".join(self._state_of(i) for i in stiff), self.cfg.mode))
                self._pending = self.cfg.mode
                return True, ""
            self._pending = "hold"  # the robots hold while the hands let go
            self._go("let_go" if st.turns else "still", None)
            return True, ""
        if self.state == "let_go":
            self._go("still", None)
            return True, ""
        if self.state in ("still", "start"):
            return False, "the robots are measuring: wait for the next prompt"
        return False, "the routine has ended (%s)" % self.state

    def end(self) -> Tuple[bool, str]:
        """Finish with the segments kept so far (at a prompt): (accepted, why not)."""
        if self.state not in ("wait", "let_go"):
            return False, ("the routine has ended (%s)" % self.state if self.state in (
                "done", "aborted") else "the robots are measuring: end at the next prompt")
        if not self.forces:
            self.abort("ended before any segment was kept")
            return True, ""
        self._finish()
        return True, ""

    def abort(self, reason: str) -> None:
        """Stop the routine: every robot asked to hold (the payload stays supported)."""
        if self.state in ("done", "aborted"):
            return
        self.message = reason
        self._say("aborted: " + reason)
        self.state = "aborted"
        self._pending = "hold"

    def refused(self, reason: str) -> None:
        """A robot refused the mode the routine asked for: the routine aborts, saying why."""
        self.abort("a robot refused: %s" % reason)

    # --- the robots -------------------------------------------------------------------------
    def observe(self, robot: int, obs: Observation) -> None:
        """One of robot ``robot``'s control ticks (each robot its own tick numbering)."""
        self._modes[robot] = obs.controller_mode
        self._reasons[robot] = obs.reason
        if self.state not in ("still", "start"):
            return
        kind = Sampler.kind(obs.command_mode, obs.reason, bool(obs.fresh))
        if self.state == "start":
            self._mode_seen[robot] = self._mode_seen[robot] or (
                obs.controller_mode == self.cfg.mode)
            if self._mode_seen[robot] and obs.controller_mode != self.cfg.mode:
                self._failed[robot] = "%s (it left %s)" % (obs.reason or obs.controller_mode,
                                                          self.cfg.mode)
            run = self._run[robot]
            if kind == STROKE and obs.telemetry is not None:
                if run and obs.tick > run[-1][0] + 1 + STROKE_GAP:
                    run.clear()  # a longer gap than lost records make: not one stroke
                if not self._done[robot]:
                    run.append((obs.tick,) + self.samplers[robot].sample(obs.telemetry))
            elif run and not self._done[robot]:
                window = stroke_window([s[0] for s in run], self.period)
                if window is not None:  # the stroke ended after both periods
                    self._done[robot] = True
                    del run[:len(run) - len(window)]
                else:  # cut short (a limit scaled it, the start-up gave up)
                    self._failed[robot] = self._failed[robot] or (
                        "its stroke stopped after %d of %d ticks%s" % (
                            run[-1][0] - run[0][0] + 1, 2 * self.period,
                            " (%s)" % obs.reason if obs.reason else ""))
        elif kind == HOLD and obs.telemetry is not None:
            held = self._held[robot]
            if held and obs.tick > held[-1][0] + 1 + STROKE_GAP:
                held.clear()  # (a few lost records are not a break in the hold)
            held.append((obs.tick,) + self.samplers[robot].sample(obs.telemetry))
            width = int(round(self.cfg.still_window * self._rate))
            while held[0][0] <= obs.tick - width:
                del held[0]

    def update(self, t: float, rate: float = 100.0) -> Optional[str]:
        """The routine's transitions at time ``t`` (s, the adapter's clock); the mode every
        robot is to be asked for now (brake/hold/gravity_comp/float), or None."""
        self._rate = float(rate)
        if self._since is None:
            self._since = t
        if self.state == "still":
            self._check_still(t)
        elif self.state == "start":
            self._check_start(t)
        mode, self._pending = self._pending, None
        return mode

    # --- internals ----------------------------------------------------------------------------
    _rate = 100.0

    def _not_compliant(self) -> List[int]:
        """The robots (0-based) whose arm holds or brakes, not in the routine's mode."""
        return [i for i, m in enumerate(self._modes) if m in ("brake", "hold")]

    def _state_of(self, robot: int) -> str:
        m, why = self._modes[robot], self._reasons[robot]
        return "robot %d in %s%s" % (robot + 1, m, ": " + why if why else "")

    def _say(self, line: str) -> None:
        self.log.append(line)

    def _go(self, state: str, t: Optional[float]) -> None:
        self.state = state
        self._since = t
        self._reset_samples()

    def _reset_samples(self) -> None:
        self._held = [[] for _ in range(self.n)]  # type: List[List[Tuple[Any, ...]]]
        self._run = [[] for _ in range(self.n)]  # type: List[List[Tuple[Any, ...]]]
        self._done = [False] * self.n
        self._failed = [""] * self.n
        self._mode_seen = [False] * self.n

    def _check_still(self, t: float) -> None:
        window = int(round(self.cfg.still_window * self._rate))
        why = ""
        for i, held in enumerate(self._held):
            span = held[-1][0] - held[0][0] + 1 if held else 0
            if span < int(0.9 * window) or len(held) < max(3, int(0.8 * window)):
                why = "robot %d has held for %.2f s (of %.1f s)" % (
                    i + 1, span / self._rate, self.cfg.still_window)
                break
            x = np.array([h[3] for h in held])
            f = np.array([h[1] for h in held])
            moved = float(np.max(x.max(axis=0) - x.min(axis=0)))
            change = float(np.max(f.max(axis=0) - f.min(axis=0)))
            if moved > self.cfg.max_motion:
                why = "robot %d's wrist moved %.1f mm in the last %.1f s (at most %.1f mm)" % (
                    i + 1, 1e3 * moved, self.cfg.still_window, 1e3 * self.cfg.max_motion)
                break
            if change > self.cfg.max_spread:
                why = ("robot %d's force changed by %.1f N in the last %.1f s (at most %.1f N: "
                       "is someone touching the payload?)" % (
                           i + 1, change, self.cfg.still_window, self.cfg.max_spread))
                break
        if not why:
            self._say("step %d: at rest; the robots start %s" % (self.stage + 1, self.cfg.mode))
            self._pending = self.cfg.mode
            self._go("start", t)
            return
        assert self._since is not None  # (update sets it first)
        if t - self._since > self.cfg.still_timeout:
            self._retry("the payload did not come to rest in %.0f s: %s"
                        % (self.cfg.still_timeout, why), "let_go")

    def _retry(self, why: str, state: str) -> None:
        self.message = "step %d: %s" % (self.stage + 1, why)
        self._say(self.message + "; the step again")
        self._pending = "hold"
        self._go(state, None)

    def _check_start(self, t: float) -> None:
        failed = [(i, w) for i, w in enumerate(self._failed) if w]
        if failed:
            self._retry("robot %d's start-up: %s" % (failed[0][0] + 1, failed[0][1]), "wait")
            return
        assert self._since is not None  # (update sets it first)
        if not all(self._done):
            if t - self._since > self.cfg.startup_timeout:
                late = [i + 1 for i, d in enumerate(self._done) if not d]
                self._retry("robot(s) %s did not finish the start-up stroke in %.0f s"
                            % (", ".join(map(str, late)), self.cfg.startup_timeout), "wait")
            return
        self._check_segment()

    def _check_segment(self) -> None:
        fs, Rs, ticks = [], [], []
        for w in self._run:  # (each cut to its second period as it ended)
            fs.append(np.mean([s[1] for s in w], axis=0))
            Rs.append(np.mean([s[2] for s in w], axis=0))
            ticks.append((w[0][0], w[-1][0]))
        st = self.stages[self.stage]
        gP = np.mean([R.T @ np.array([0.0, 0.0, -1.0]) for R in Rs], axis=0)
        if st.turns and self.rotations:
            nearest = min(_angle_deg(gP, np.mean([R.T @ np.array([0.0, 0.0, -1.0]) for R in
                                                  Rk], axis=0)) for Rk in self.rotations)
            if nearest < self.cfg.min_tilt_deg:
                self._reject("turned only %.1f deg from an earlier orientation (at least %.1f "
                             "deg): turn it further" % (nearest, self.cfg.min_tilt_deg))
                return
        keep, why = screen(self.forces + [fs], self.rotations + [Rs])
        if len(self.forces) not in keep:
            mine = [w for w in why if w.startswith("segment %d:" % (len(self.forces) + 1))]
            self._reject(mine[0].split(": ", 1)[1] if mine else "its forces do not balance")
            return
        try:
            current = estimate(self.forces + [fs], self.rotations + [Rs], self.grasps,
                               self.cfg.min_tilt_deg, reference=self.reference,
                               errors=self.errors)
        except CalibrationError as e:
            self._reject(str(e))
            return
        self.forces.append(fs)
        self.rotations.append(Rs)
        self.ticks.append(ticks)
        self.current = current
        shown = ", ".join("%s %.1f +- %.1f mm" % (a, 1e3 * c, 1e3 * s) if s is not None
                          else "%s not observed" % a for a, c, s in zip(
                              "xyz", current["com_m"], current["com_sigma_m"]))
        self.message = ("step %d: segment %d kept: mass %.3f +- %.3f kg; COM %s%s" % (
            self.stage + 1, len(self.forces), current["mass_kg"], current["mass_sigma_kg"],
            shown, "; determined" if self.determined else ""))
        self._say(self.message)
        self.stage += 1
        if self.stage >= len(self.stages):
            self._finish()
        else:
            self._go("wait", None)

    def _reject(self, why: str) -> None:
        self.rejected.append("step %d (%s): %s" % (self.stage + 1, self.stages[self.stage].name,
                                                   why))
        self._retry("segment left out: %s" % why, "wait")

    def _finish(self) -> None:
        r = dict(self.current or {})
        r.update({"source": STROKE, "rejected": list(self.rejected),
                  "grasps_m": self.grasps,
                  "segment_forces_N": [[f.tolist() for f in fs] for fs in self.forces],
                  "segment_rotations": [[R.tolist() for R in Rs] for Rs in self.rotations],
                  "segment_ticks": [list(t[0]) for t in self.ticks],
                  "file_mass_kg": self.file_mass, "file_com_m": list(self.reference),
                  "determined": self.determined, "log": list(self.log)})
        self.result = r
        self._say("done: " + ("determined" if self.determined else self._unseen()))
        self.state = "done"
        self._pending = "hold"


def build(cfgs: Sequence[Any], payload: Any, grasps: Sequence[int],
          calibrations: Sequence[Any], rate: float, config: RoutineConfig = RoutineConfig(),
          stages: Sequence[Stage] = DEFAULT_STAGES, names: Optional[Sequence[str]] = None
          ) -> PayloadRoutine:
    """The routine for robots with configurations ``cfgs`` (each with its calibration applied)
    holding ``payload``'s (a one-body payload file's) grasps ``grasps``, each robot's calibration
    section (``calibrations``: its fit's arm weight offset, or None) and control rate (Hz)."""
    if len(payload.bodies) != 1:
        raise CalibrationError("%s has %d bodies: only a rigid payload (one body) is calibrated"
                               % (payload.name, len(payload.bodies)))
    names = list(names) if names is not None else ["robot %d" % (i + 1) for i in
                                                   range(len(cfgs))]
    offsets = [offset_of(c, n) for c, n in zip(calibrations, names)]
    samplers = [Sampler(c, payload.grasps[g].rpy, o) for c, g, o in zip(cfgs, grasps, offsets)]
    period = min(c.control.startup.stroke_period for c in cfgs)
    return PayloadRoutine(samplers, [payload.grasps[g].position for g in grasps],
                          payload.bodies[0].com, int(round(period * rate)),
                          error_model(cfgs, offsets), config, stages,
                          file_mass=sum(b.mass for b in payload.bodies))
