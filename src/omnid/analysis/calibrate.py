"""Payload calibration from a recorded session (``python3 -m omnid calibrate payload BAG
--payload FILE --out FILE``): the payload's mass and centre of mass, with sigmas that include
the error sources, and which COM components the recording observes.

Forces alone fix a grasp layout only up to scale, so the grasp geometry comes from the payload
file (its drawing): p_i, the gimbal centres in the payload frame, and each grasp's rpy.

Segments.  A float or gravity_comp start-up ends with its stroke (omnid.control.startup): each
arm servoes its wrist up by 6 mm and back twice, and averages its force over the second period,
where the payload's momentum is the same at both ends and the wrist's friction slides one way
up and the other way down, so the mean is the load without either.  A *stroke segment* is that
second period, every robot stroking together (``stroke_windows``, ``team_windows``).  Without
strokes, a *hold segment* is the last ``window`` s of a stretch in which every robot held with
fresh telemetry; held still, friction carries whatever the springs do not (up to the wrists'
stiction: the old estimate's blind spot, a lateral COM error under n F_s L / (m g), 14 mm on
the PVC assembly), and its sigma says so (HOLD_FRICTION).

Per robot and tick the arm's force on the payload is f_i = J^-T (tau + c) - f_manip: the
springs' torques, plus the arm weight error c its calibration measured (arm_weight_offset),
less the arm's own weight (delta_base axes); the payload's orientation in that robot's
delta_base is R_i = R_wrist(alpha) R_grasp^T from its gimbal encoders (the bases are level, so
every robot sees the same gravity).  Averaged over the segment and taken into the payload frame
(f_i^P = R_i^T f_i, g^P = R^T (0, 0, -g)), static equilibrium gives, per segment k,

    sum_i f_i^P + m g^P = 0                        (the mass: m_k = -(sum f^P) . g^P / |g|^2)
    sum_i p_i x f_i^P + c x (m g^P) = 0            (two equations on c: the part of c along
                                                     g^P is invisible in that orientation)

so the mass is the mean of the m_k and the COM the least-squares solution of the stacked
-[g^P_k]_x c = -(1/m) sum_i p_i x f_i^P.  Directions the orientations do not observe (a
singular value under g sin(min_tilt_deg)) keep the file's COM.

Sigmas (``estimate``): each error source of ErrorModel -- each robot's force sensing gain, its
arm weight model, the friction residue of each segment and axis, each grasp's position --
propagated through the estimate (its effect at 1 sigma), plus the segments' own scatter; each
source's share is in ``sigma_by_source``.  A COM component with a sigma over OBSERVABLE is not
observed: reported as such (None), the file's value kept.  Checked for calibration on twenty
random payloads (test/analysis/test_calibrate_random.py): the truth within 2 sigma in 20 of 20.

Segments whose forces do not balance the weight across gravity, or whose weight is off the
others' (SEGMENT_FORCE: a hand resting on the payload, a contact), are left out, saying why
(``screen``).  Robots that count their own ticks (a recording of the nodes) are matched in time,
on the bag's clock (their commands' record times).

Refused, with the reason (CalibrationError): no segment, a segment with too few fresh ticks, a
hold in which a wrist moved (``max_motion`` m) or a force changed (``max_spread`` N), a payload
of several bodies, a calibration record that is not one.
"""
import dataclasses
import math
import os
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np
import yaml

from omnid.analysis.replay import (
    ReplayError,
    read_records,
    robot_index,
    robot_setup,
    telemetry_of,
    tick_rate,
)
from omnid.config import ConfigError, load_payload
from omnid.control.arm import ArmKinematics
from omnid.control.types import STARTUP_STROKE
from omnid.errors import OmnidError
from omnid.model.gimbal import rotation_from_rpy
from omnid.model.rotations import rzyx_rows
from omnid.yamlfile import read

G = 9.81


class CalibrationError(OmnidError):
    """The recording does not determine the answer; the message says why."""


HOLD, STROKE = "hold", "stroke"


def arm_weight_offset(robot: Any, session: Optional[dict]) -> Optional[Tuple[float, ...]]:
    """Nm per joint: the arm's own weight error its calibration measured (omnid calibrate robot's
    ``fit.arm_weight_offset_Nm``, c of tau_model = k d + c: the model's arm heavier than the arm
    by c), from the robot's recorded calibration; None without one."""
    cal = None
    if robot.config is not None:
        cal = (robot.config.get("config") or {}).get("calibration")
    elif isinstance(session, dict):
        cal = (session.get("calibrations") or {}).get(robot.name)
    return offset_of(cal, robot.name)


def offset_of(cal: Any, name: str) -> Optional[Tuple[float, ...]]:
    """A calibration section's fit.arm_weight_offset_Nm (arm_weight_offset), None without one."""
    fit = cal.get("fit") if isinstance(cal, dict) else None
    c = fit.get("arm_weight_offset_Nm") if isinstance(fit, dict) else None
    if c is None:
        return None
    if not (isinstance(c, list) and len(c) == 3 and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            and abs(v) <= 1.0 for v in c)):
        raise CalibrationError("%s: its calibration's fit.arm_weight_offset_Nm: expected 3 "
                               "numbers within +-1 Nm, got %r" % (name, c))
    return tuple(float(v) for v in c)


class Sampler:
    """One robot's samples, tick by tick: ``kind`` says what a tick is to the estimate (HOLD: it
    held with fresh telemetry; STROKE: a start-up stroke's tick -- the controller's
    friction-cancelling servo, omnid.control.startup, whose command's reason is STARTUP_STROKE;
    a stroke scaled by the torque limit or abandoned is not one; None: neither), ``sample`` what
    it measured: (f (3,) N in delta_base, R (3, 3) payload in delta_base, wrist (3,) m).  The
    recording's reader (``_samples``) and the live routine (omnid.team.payload_routine) use the
    same one.  ``offset`` (Nm, arm_weight_offset): added to the springs' torques, so the force is
    what the payload gets from an arm whose weight the model has right."""

    def __init__(self, cfg: Any, grasp_rpy: Sequence[float],
                 offset: Optional[Sequence[float]] = None) -> None:
        self.kin = ArmKinematics(cfg.delta, cfg.masses)
        self.cal = cfg.delta_calibration()
        self.Rg = np.asarray(rotation_from_rpy(*grasp_rpy), dtype=float)
        self.offset = None if offset is None else tuple(float(c) for c in offset)

    @staticmethod
    def kind(command_mode: str, reason: str, fresh: bool) -> Optional[str]:
        if not fresh:
            return None
        if command_mode == "hold":
            return HOLD
        if command_mode == "torque" and reason == STARTUP_STROKE:  # (not a saturated one)
            return STROKE
        return None

    def sample(self, telemetry: Any) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(f, R, wrist) from one tick's raw telemetry (omnid.link.messages.DeltaTelemetry)."""
        state = telemetry.to_state(self.cal)
        snap = self.kin.evaluate(state.proximal_angles.tolist())
        tau = state.spring_torques.tolist()
        if self.offset is not None:
            tau = [t + c for t, c in zip(tau, self.offset)]
        f = np.asarray(self.kin.carried(snap, tau), dtype=float)
        R = np.asarray(rzyx_rows(state.gimbal_angles.tolist()), dtype=float) @ self.Rg.T
        return f, R, np.asarray(snap.x, dtype=float)


def _samples(robot: Any, setup: Any, payload: Any, grasp: int,
             offset: Optional[Sequence[float]] = None
             ) -> Tuple[Dict[int, Tuple[Any, ...]], Dict[int, Tuple[Any, ...]]]:
    """(hold, stroke): tick -> Sampler.sample for every tick of the recorded robot of that kind
    (Sampler)."""
    sampler = Sampler(setup.cfg, payload.grasps[grasp].rpy, offset)
    hold, stroke = {}, {}  # type: Dict[int, Tuple[Any, ...]], Dict[int, Tuple[Any, ...]]
    for tick, cmd in robot.command.items():
        link, raw = robot.link.get(tick), robot.raw.get(tick)
        if link is None or raw is None:
            continue
        kind = Sampler.kind(cmd.mode, cmd.reason, bool(link.fresh))
        if kind is not None:
            (hold if kind == HOLD else stroke)[tick] = sampler.sample(telemetry_of(raw))
    return hold, stroke


def stroke_windows(stroke: Dict[int, Tuple[Any, ...]], period_ticks: int) -> List[List[int]]:
    """Each start-up stroke's second period (its last ``period_ticks`` ticks), the window the
    controller itself averages (omnid.control.startup): strokes that ran both periods only."""
    out = []
    for r in _runs(sorted(stroke), STROKE_GAP):
        w = stroke_window(r, period_ticks)
        if w is not None:
            out.append(w)
    return out


STROKE_GAP = 3
"""Ticks: a stroke's records may miss this many ticks in a row (a record lost on its way to the
recorder or the live routine) and still be one stroke; a longer gap ends it."""


def stroke_window(ticks: Sequence[int], period_ticks: int) -> Optional[List[int]]:
    """A stroke's second period: its ticks within ``period_ticks`` of its last, if it ran both
    periods (its ticks span 1.9 of them) and at least 0.8 of that window's ticks are there;
    None otherwise."""
    if not ticks or ticks[-1] - ticks[0] + 1 < int(1.9 * period_ticks):
        return None
    w = [t for t in ticks if t > ticks[-1] - period_ticks]
    return w if len(w) >= max(3, int(0.8 * period_ticks)) else None


def _runs(ticks: Sequence[int], gap: int = 0) -> List[List[int]]:
    """The runs of sorted ``ticks`` with at most ``gap`` ticks missing between neighbours
    (0: consecutive)."""
    runs, run = [], []  # type: List[List[int]], List[int]
    for t in ticks:
        if run and t > run[-1] + 1 + gap:
            runs.append(run)
            run = []
        run.append(t)
    if run:
        runs.append(run)
    return runs


def team_windows(windows: List[List[List[int]]], times: Optional[List[Dict[int, float]]],
                 overlap: float = 0.8) -> List[List[List[int]]]:
    """The strokes every robot made together: for each of the first robot's windows, every
    robot's window overlapping it by ``overlap`` of its length (on the team's ticks, or, for
    robots that count their own, on the bag's clock ``times``); [] for a robot without one."""
    def span(i: int, w: List[int]) -> Tuple[float, float]:
        if times is None:
            return float(w[0]), float(w[-1])
        return times[i][w[0]], times[i][w[-1]]
    out = []
    for w0 in windows[0] if windows else []:
        a0, b0 = span(0, w0)
        found = [w0]
        for i, ws in enumerate(windows[1:], 1):
            best = None
            for w in ws:
                a, b = span(i, w)
                if min(b, b0) - max(a, a0) >= overlap * (b0 - a0):
                    best = w
                    break
            if best is None:
                break
            found.append(best)
        if len(found) == len(windows):
            out.append(found)
    return out


def segments(per_robot: List[Dict[int, Tuple[Any, ...]]], ticks: int) -> List[List[int]]:
    """Runs of consecutive ticks held by every robot, at least ``ticks`` long: their last
    ``ticks`` ticks each."""
    common = sorted(set.intersection(*(set(s) for s in per_robot))) if per_robot else []
    return [r[-ticks:] for r in _runs(common) if len(r) >= ticks]


def time_segments(per_robot: List[Dict[int, Tuple[Any, ...]]], times: List[Dict[int, float]],
                  window: float) -> List[List[List[int]]]:
    """For robots that count their own ticks (a recording of the nodes): the stretches of time
    in which every robot held, found from each robot's hold runs (consecutive ticks) placed on
    the bag's clock (each command's record time), at least ``window`` s long; for each, every
    robot's ticks in its last ``window`` s."""
    intervals = []  # per robot: its hold runs as (first, last) times
    for samples, t in zip(per_robot, times):
        runs = []  # type: List[Tuple[float, float]]
        prev = None
        for tick in sorted(samples):
            if tick not in t:
                continue
            if prev is not None and tick == prev + 1:
                runs[-1] = (runs[-1][0], t[tick])
            else:
                runs.append((t[tick], t[tick]))
            prev = tick
        intervals.append(runs)
    common = intervals[0] if intervals else []
    for runs in intervals[1:]:
        common = [(max(a0, b0), min(a1, b1)) for a0, a1 in common for b0, b1 in runs
                  if max(a0, b0) < min(a1, b1)]
    out = []
    for a, b in sorted(common):
        if b - a < window:
            continue
        out.append([sorted(k for k in samples if k in t and b - window < t[k] <= b)
                    for samples, t in zip(per_robot, times)])
    return out


@dataclass(frozen=True)
class ErrorModel:
    """What the measured forces may be off by, beyond the segments' own scatter (1 sigma):

    gain: each robot's force sensing, a fraction of its force (its springs' k: within 1 % once
    calibrated, omnid calibrate robot, 2 % on the nominal constants); arm_weight (N): each
    robot's own weight model, along its base's vertical in every segment alike (the arms'
    masses, weighed to a few per cent); friction (N, per axis, per segment): what friction adds
    to a segment's mean force -- the residue of the stroke's cancellation, or a hold's whole
    stiction; grasp (m, per axis): each grasp's position against the drawing."""

    gain: float = 0.004
    arm_weight: float = 0.05
    friction: float = 0.1
    grasp: float = 0.001


GAIN_CALIBRATED, GAIN_NOMINAL = 0.004, 0.02
"""Force sensing (1 sigma, a fraction of the force): a spring whose k its robot's calibration
fitted (within 0.04-0.83 % of the true k on the simulated robots, 0.25 % the fits' own
standard errors), or the rating's +-2 % (the paper's sensing accuracy)."""
ARM_WEIGHT_CALIBRATED, ARM_WEIGHT_NOMINAL = 0.05, 0.25
"""N (1 sigma): the arm's own weight at the wrist, once its calibration measured the model's
error (arm_weight_offset, applied to each force), or on the masses as weighed (+-5 %: 0.05-0.26 N
on the simulated robots)."""
HOLD_FRICTION = 1.0
"""N (1 sigma, per axis): what a wrist's stiction may hold in a hold segment (0.3-1 N): held
still, friction carries whatever the springs do not, and nothing cancels it."""

OBSERVABLE = 0.005
"""m: a COM component whose sigma is larger than this is not determined by the recording: it is
not reported, and the file's value is kept."""


def error_model(cfgs: Sequence[Any], offsets: Sequence[Optional[Sequence[float]]]) -> ErrorModel:
    """The force sensing's and arm weights' sigmas for robots with these configurations and
    arm weight offsets: the calibrated ones where every robot has its calibration."""
    calibrated = all(c.calibration is not None for c in cfgs)
    return ErrorModel(gain=GAIN_CALIBRATED if calibrated else GAIN_NOMINAL,
                      arm_weight=ARM_WEIGHT_CALIBRATED if all(
                          o is not None for o in offsets) else ARM_WEIGHT_NOMINAL)


SEGMENT_FORCE = 1.0
"""N: a segment whose forces do not balance the weight to this (across gravity), or whose weight
is this far from the other segments' median, had a hand or a contact on the payload."""


def screen(forces: Sequence[Sequence[Any]], rotations: Sequence[Sequence[Any]]
           ) -> Tuple[List[int], List[str]]:
    """(the segments to keep, why each other one is not): a segment is a static equilibrium of
    the weight and the arms' forces; a force across gravity, or a weight off the others', is
    something else on the payload (a hand resting on it, a contact)."""
    weights, across = [], []
    for fk, Rk in zip(forces, rotations):
        _, gP, m, residual = _statics(fk, Rk)
        weights.append(m * float(np.linalg.norm(gP)))
        across.append(residual)
    median = float(np.median(weights))
    keep, why = [], []
    for k, (w, a) in enumerate(zip(weights, across)):
        if a > SEGMENT_FORCE:
            why.append("segment %d: %.1f N across gravity on the payload (someone touching it?)"
                       % (k + 1, a))
        elif len(weights) >= 3 and abs(w - median) > SEGMENT_FORCE:
            why.append("segment %d: it weighs %.1f N, the others %.1f N (someone touching it?)"
                       % (k + 1, w, median))
        else:
            keep.append(k)
    return keep, why


def _statics(fk: Sequence[Any], Rk: Sequence[Any]) -> Tuple[np.ndarray, np.ndarray, float, float]:
    """One segment's statics: (the forces in the payload frame, gravity there, the mass the
    forces carry, the force left across gravity)."""
    fP = np.array([np.asarray(R).T @ np.asarray(f) for f, R in zip(fk, Rk)])
    gP = np.mean([np.asarray(R).T @ np.array([0.0, 0.0, -G]) for R in Rk], axis=0)
    total = fP.sum(axis=0)
    m = -float(total @ gP) / float(gP @ gP)
    return fP, gP, m, float(np.linalg.norm(total + m * gP))


def _solve(forces: Sequence[Sequence[Any]], rotations: Sequence[Sequence[Any]],
           p: np.ndarray, reference: np.ndarray, min_sv: float
           ) -> Tuple[float, np.ndarray, np.ndarray, Dict[str, Any]]:
    """(mass, COM, the observable directions' projector, details): the statics of the
    segments; the COM's part along directions the orientations do not observe (a singular
    value under ``min_sv``) is the reference's."""
    gs, masses, rows, rhs, force_res = [], [], [], [], []
    for fk, Rk in zip(forces, rotations):
        fP, gP, m, residual = _statics(fk, Rk)
        masses.append(m)
        gs.append(gP)
        force_res.append(residual)
        moment = np.cross(p, fP).sum(axis=0)
        gx = np.array([[0.0, -gP[2], gP[1]], [gP[2], 0.0, -gP[0]], [-gP[1], gP[0], 0.0]])
        rows.append(-gx)
        rhs.append(-moment / max(m, 1e-9))
    A, b = np.vstack(rows), np.concatenate(rhs)
    _, sv, vt = np.linalg.svd(A, full_matrices=False)
    keep = sv >= min_sv
    V = vt[keep].T  # the observed directions
    if V.shape[1]:
        coef = np.linalg.lstsq(A @ V, b - A @ reference, rcond=None)[0]
        com = reference + V @ coef
    else:
        com = reference.copy()
    r = A @ com - b
    return float(np.mean(masses)), com, V @ V.T, {
        "masses": masses, "gs": gs, "force_res": force_res, "A": A, "r": r, "sv": sv,
        "rank": int(keep.sum())}


def estimate(forces: Sequence[Sequence[Any]], rotations: Sequence[Sequence[Any]],
             grasps: Sequence[Sequence[float]], min_tilt_deg: float = 3.0,
             reference: Optional[Sequence[float]] = None,
             errors: ErrorModel = ErrorModel()) -> Dict[str, Any]:
    """Mass and COM from per-segment, per-robot mean forces f[k][i] (delta_base_i) and payload
    rotations R[k][i] (payload in delta_base_i), grasps p_i (payload frame).

    One orientation fixes the mass and the COM across gravity; the COM along gravity needs
    orientations ``min_tilt_deg`` apart (a direction whose singular value is under g sin of
    it is not observed: it keeps ``reference``'s value, the file's).  The sigmas propagate
    ``errors`` (each source's effect on the estimate, by finite differences: the estimate is
    linear in the forces but for the mass's reciprocal) plus the segments' scatter; a COM
    component with sigma over OBSERVABLE is reported as not observed (None)."""
    K = len(forces)
    if K < 1:
        raise CalibrationError("no segment: hold the payload still in each orientation for the "
                               "window, or let each robot's start-up stroke run")
    p = np.asarray(grasps, dtype=float)
    n = len(p)
    ref = np.zeros(3) if reference is None else np.asarray(reference, dtype=float)
    min_sv = G * math.sin(math.radians(min_tilt_deg))
    f0 = [[np.asarray(f, dtype=float) for f in fk] for fk in forces]
    R0 = [[np.asarray(R, dtype=float) for R in Rk] for Rk in rotations]
    mass, com, proj, d = _solve(f0, R0, p, ref, min_sv)
    for k, m in enumerate(d["masses"]):
        if not m > 0.1:
            raise CalibrationError("segment %d: the arms carry %.3f kg: no payload on them"
                                   % (k + 1, m))
    gs = d["gs"]
    spread = max(math.degrees(math.acos(max(-1.0, min(1.0, float(a @ b) / float(
        np.linalg.norm(a) * np.linalg.norm(b)))))) for a in gs for b in gs)

    # each error source's effect (a 1-sigma perturbation, the estimate's change)
    effects = {name: [] for name in ("gain", "arm_weight", "friction", "grasp")
               }  # type: Dict[str, List[np.ndarray]]

    def effect(source: str, fk: Any = None, pk: Any = None) -> None:
        m1, c1, _, _ = _solve(fk if fk is not None else f0, R0, pk if pk is not None else p,
                              ref, min_sv)
        effects[source].append(np.concatenate([[m1 - mass], c1 - com]))
    z = np.array([0.0, 0.0, 1.0])
    for i in range(n):
        effect("gain", fk=[[f * (1.0 + errors.gain) if j == i else f for j, f in enumerate(fk)]
                           for fk in f0])
        effect("arm_weight", fk=[[f + errors.arm_weight * z if j == i else f
                                  for j, f in enumerate(fk)] for fk in f0])
        for axis in range(3):
            e = np.zeros(3)
            e[axis] = 1.0
            for k in range(K):
                effect("friction", fk=[[f + errors.friction * e if (kk, j) == (k, i) else f
                                        for j, f in enumerate(fk)] for kk, fk in enumerate(f0)])
            pk = p.copy()
            pk[i] = pk[i] + errors.grasp * e
            effect("grasp", pk=pk)
    by_source = {name: np.sqrt(np.sum([v * v for v in vs], axis=0)) for name, vs in effects.items()}
    sigma = np.sqrt(np.sum([v * v for v in by_source.values()], axis=0))
    # the segments' own scatter, where there are more equations than unknowns
    A, r = d["A"], d["r"]
    dof = 2 * K - d["rank"]
    m_sigma = math.sqrt(sigma[0] ** 2 + (float(np.var(d["masses"], ddof=1)) / K if K > 1 else 0.0))
    c_var = sigma[1:] ** 2
    if dof > 0 and d["rank"]:
        V = np.linalg.svd(proj)[0][:, :d["rank"]]
        AV = A @ V
        c_var = c_var + np.diag(V @ ((float(r @ r) / dof) * np.linalg.inv(AV.T @ AV)) @ V.T)
    c_sigma = np.sqrt(c_var)
    in_view = [bool(proj[k, k] > 0.9) for k in range(3)]  # (else: the file's, no sigma)
    observed = [bool(v and c_sigma[k] <= OBSERVABLE) for k, v in enumerate(in_view)]
    return {"mass_kg": mass, "mass_sigma_kg": m_sigma,
            "com_m": [float(c) if ok else float(rf) for c, rf, ok in zip(com, ref, observed)],
            "com_sigma_m": [float(s) if ok else None for s, ok in zip(c_sigma, observed)],
            "com_observed": observed,
            "com_estimate_m": com.tolist(),
            "com_estimate_sigma_m": [float(v) if ok else None for v, ok in zip(c_sigma, in_view)],
            "segments": K, "tilt_spread_deg": spread,
            "force_residual_N": max(d["force_res"]),
            "moment_residual_Nm": float(np.sqrt(float(r @ r) / len(r))) * mass,
            "segment_masses_kg": d["masses"],
            "error_model": dataclasses.asdict(errors),
            # each source's share of the sigmas: [mass kg, com x, y, z m]
            "sigma_by_source": {k: v.tolist() for k, v in by_source.items()}}


def calibrate_payload(bag: str, payload_path: str, window: float = 1.0,
                      max_motion: float = 0.001, max_spread: float = 3.0,
                      min_tilt_deg: float = 3.0) -> Dict[str, Any]:
    """The estimate (``estimate``'s dict) from the bag's hold segments, robots by grasp."""
    try:
        payload = load_payload(payload_path)
    except (ConfigError, OSError) as e:
        raise CalibrationError("--payload: %s" % e)
    if len(payload.bodies) != 1:
        raise CalibrationError("%s has %d bodies: only a rigid payload (one body) is calibrated"
                               % (payload.name, len(payload.bodies)))
    try:
        robots, session = read_records(bag)
    except ReplayError as e:
        raise CalibrationError(str(e))
    names = sorted(n for n, r in robots.items() if r.command)
    if len(names) != len(payload.grasps):
        raise CalibrationError("%s holds %d robots' records; %s has %d grasps"
                               % (bag, len(names), payload.name, len(payload.grasps)))
    per_robot, strokes, grasps, cfgs, offsets = [], [], [], [], []
    batch = True  # one tick count for the team (omnid sim --bag), else each robot its own
    for name in names:
        try:
            setup = robot_setup(robots[name], robot_index(name), session)
        except ReplayError as e:
            raise CalibrationError(str(e))
        batch = batch and setup.batch
        grasp = setup.grasp if setup.payload is not None else robot_index(name)
        if not 0 <= grasp < len(payload.grasps):
            raise CalibrationError("%s held grasp %d; %s has %d grasps"
                                   % (name, grasp, payload.name, len(payload.grasps)))
        offset = arm_weight_offset(robots[name], session)
        offsets.append(offset)
        hold, stroke = _samples(robots[name], setup, payload, grasp, offset)
        per_robot.append(hold)
        strokes.append(stroke)
        cfgs.append(setup.cfg)
        grasps.append(payload.grasps[grasp].position)  # each robot's own grasp, in its order
    rate = min(tick_rate(robots[n]) for n in names)  # the node's ~rate, whatever it was
    times = None if batch else [{k: ns * 1e-9 for k, ns in robots[n].command_ns.items()}
                                for n in names]
    errors = error_model(cfgs, offsets)
    period = min(c.control.startup.stroke_period for c in cfgs)
    segs = team_windows([stroke_windows(st, int(round(period * rate))) for st in strokes], times)
    source = STROKE
    if len(segs) >= 1:
        samples_of = strokes
    else:  # no stroke: the holds, whose friction nothing cancels
        source, samples_of = HOLD, per_robot
        errors = dataclasses.replace(errors, friction=HOLD_FRICTION)
        if batch:
            segs = [[seg] * len(names) for seg in segments(per_robot, int(round(window * rate)))]
        else:  # the nodes: each robot's ticks placed on the bag's clock
            assert times is not None  # (kept whenever not batch)
            segs = time_segments(per_robot, times, window)
    forces, rotations = [], []
    for k, per in enumerate(segs):
        fs, Rs = [], []
        for name, samples, seg in zip(names, samples_of, per):
            need = max(3, int(0.8 * (period if source == STROKE else window) * rate))
            if len(seg) < need:
                raise CalibrationError("segment %d: %s has %d fresh ticks in it (at least %d)"
                                       % (k + 1, name, len(seg), need))
            f = np.array([samples[t][0] for t in seg])
            x = np.array([samples[t][2] for t in seg])
            if source == HOLD:
                moved = float(np.max(x.max(axis=0) - x.min(axis=0)))
                if moved > max_motion:
                    raise CalibrationError("segment %d (ticks %d..%d): %s's wrist moved %.1f mm "
                                           "(at most %.1f mm: hold the payload still)"
                                           % (k + 1, seg[0], seg[-1], name, 1e3 * moved,
                                              1e3 * max_motion))
                change = float(np.max(f.max(axis=0) - f.min(axis=0)))
                if change > max_spread:
                    raise CalibrationError("segment %d (ticks %d..%d): %s's force changed by "
                                           "%.1f N (at most %.1f N: nobody may touch the payload)"
                                           % (k + 1, seg[0], seg[-1], name, change, max_spread))
            fs.append(f.mean(axis=0))
            Rs.append(np.mean([samples[t][1] for t in seg], axis=0))
        forces.append(fs)
        rotations.append(Rs)
    if not segs:
        raise CalibrationError("0 segment(s): no start-up stroke all the robots made together, "
                               "and no hold of %.1f s by all of them (hold the payload still "
                               "in each orientation, or start a float or gravity_comp there)"
                               % window)
    keep, rejected = screen(forces, rotations)
    if not keep:
        raise CalibrationError("no segment left: %s" % "; ".join(rejected))
    forces, rotations = [forces[k] for k in keep], [rotations[k] for k in keep]
    segs = [segs[k] for k in keep]
    result = estimate(forces, rotations, grasps, min_tilt_deg,
                      reference=payload.bodies[0].com, errors=errors)
    result["rejected"] = rejected
    result["source"] = source
    result["grasps_m"] = [list(map(float, g)) for g in grasps]
    result["segment_forces_N"] = [[f.tolist() for f in fs] for fs in forces]  # delta_base_i
    result["segment_rotations"] = [[R.tolist() for R in Rs] for Rs in rotations]
    result["segment_ticks"] = [[per[0][0], per[0][-1]] for per in segs]  # the first robot's
    result["file_mass_kg"] = sum(b.mass for b in payload.bodies)
    result["file_com_m"] = list(payload.bodies[0].com)
    return result


def write_payload(payload_path: str, result: Dict[str, Any], out: str, bag: str,
                  date: Optional[str] = None) -> None:
    """The payload file with the estimated mass and the observed COM components (the others
    the file's), and the estimate's record under ``calibration``: its sigmas, which components
    were observed, the source bag and the date (UTC, ISO 8601)."""
    import datetime
    data = read(payload_path)
    if not isinstance(data, dict) or "mass" not in data or "com" not in data:
        raise CalibrationError("%s: expected a one-body payload file with mass and com keys"
                               % payload_path)
    data["mass"] = round(result["mass_kg"], 4)
    data["com"] = [round(c, 5) for c in result["com_m"]]
    when = date or datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    data["calibration"] = {
        "bag": os.path.abspath(bag), "date": when, "source": result.get("source", ""),
        "segments": int(result["segments"]),
        "tilt_spread_deg": round(float(result["tilt_spread_deg"]), 2),
        "mass_sigma": round(result["mass_sigma_kg"], 5),
        "com_sigma": [None if v is None else round(v, 5) for v in result["com_sigma_m"]],
        "com_observed": list(result["com_observed"])}
    head = ("# Calibrated by `omnid calibrate payload` from %s (%s):\n# %s\n"
            "# (a COM component not observed keeps the file's value)\n"
            % (os.path.basename(bag), when, "\n# ".join(format_result(result).splitlines())))
    with open(out, "w") as f:
        f.write(head)
        yaml.safe_dump(data, f, sort_keys=False, default_flow_style=None)


def _v(v: Sequence[Optional[float]]) -> str:
    return "[%s]" % ", ".join("-" if x is None else "%.4f" % x for x in v)


def format_result(r: Dict[str, Any]) -> str:
    observed = r.get("com_observed", [True] * 3)
    shown = [c if ok else None for c, ok in zip(r["com_m"], observed)]
    unseen = [a for a, ok in zip("xyz", observed) if not ok]
    return ("mass %.3f +- %.4f kg (file %.3f kg)\ncom  %s +- %s m (file %s)%s\n"
            "%d %s segments, orientations up to %.1f deg apart; force residual <= %.2f N, moment "
            "residual %.3f Nm rms"
            % (r["mass_kg"], r["mass_sigma_kg"], r["file_mass_kg"], _v(shown),
               _v(r["com_sigma_m"]), _v(r["file_com_m"]),
               "; not observed: %s (sigma over %.0f mm: the file's kept)"
               % (", ".join(unseen), 1e3 * OBSERVABLE) if unseen else "",
               r["segments"], r.get("source", HOLD), r["tilt_spread_deg"], r["force_residual_N"],
               r["moment_residual_Nm"])) + "".join("\nleft out: " + w for w in r.get("rejected", ()))


def main_payload(bag: str, payload: str, out: Optional[str], as_json: bool) -> int:
    import json
    try:
        result = calibrate_payload(bag, payload)
        if out:
            write_payload(payload, result, out, bag)
    except (CalibrationError, OSError) as e:
        import sys
        sys.stderr.write("omnid calibrate payload: %s\n" % e)
        return 2
    print(json.dumps(result, indent=2, sort_keys=True) if as_json else format_result(result))
    return 0
