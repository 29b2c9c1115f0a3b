"""Payload calibration from a recorded session (``python3 -m omnid calibrate payload BAG
--payload FILE --out FILE``): the payload's mass and centre of mass from quasi-static segments
held in a few orientations.

Forces alone fix a grasp layout only up to scale, so the grasp geometry comes from the payload
file (its drawing): p_i, the gimbal centres in the payload frame, and each grasp's rpy.  A
*segment* is a stretch of at least ``window`` s in which every robot holds (its command mode is
hold) with fresh telemetry; the last ``window`` s of it are used.  Per robot and tick the arm's
force on the payload is f_i = J^-T tau - f_manip (the springs' torques less the arm's own
weight, delta_base axes), and the payload's orientation in that robot's delta_base is
R_i = R_wrist(alpha) R_grasp^T from its gimbal encoders (the bases are level, so every robot
sees the same gravity).  Averaged over the segment and taken into the payload frame
(f_i^P = R_i^T f_i, g^P = R^T (0, 0, -g)), static equilibrium gives, per segment k,

    sum_i f_i^P + m g^P = 0                        (the mass: m_k = -(sum f^P) . g^P / |g|^2)
    sum_i p_i x f_i^P + c x (m g^P) = 0            (two equations on c: the part of c along
                                                     g^P is invisible in that orientation)

so the mass is the mean of the m_k and the COM the least-squares solution of the stacked
-[g^P_k]_x c = -(1/m) sum_i p_i x f_i^P over the segments; two or more orientations whose gravity
directions differ by ``min_tilt_deg`` fix all three components.  Uncertainties: the mass's
standard error over the segments, the COM's from the least-squares residual (sigma^2 (A^T A)^-1).

What friction does to it: the forces measured in hold are what the springs carry; joint stiction
carries the rest without deflecting them.  Before each hold the robots floated the payload with
the file's COM, and stiction holds the moment that the true COM's offset adds: on the simulated
recording (scenario ``payload_calibration``, the paper-plant profile: the plant's COM 9.6 mm off
the file's, stiction 0.5-0.8 N at each wrist, the payload 0.4 kg heavier than its file) the
mass comes out 0.7 % low (the file's is 2.5 % low), the COM's y and z within 3.4 mm, but its x
lands near the file's value, 9.2 mm from the plant's: 10.0 mm in all.  A lateral COM error
smaller than about n F_s L / (m g) (3 x 0.8 N x 0.9 m / 153 N = 14 mm here) is below what hold
segments can see;
the reported uncertainties are statistical and do not include that bias.

Robots that count their own ticks (a recording of the nodes) are matched in time: each robot's
hold runs on the bag's clock (its commands' record times), the segments where all of them held
(``time_segments``).

Refused, with the reason (CalibrationError): fewer than two segments, orientations too similar,
a segment in which a wrist moved (``max_motion`` m) or a force changed (``max_spread`` N), a
payload of several bodies.
"""
import math
import os
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np
import yaml

from omnid.errors import OmnidError

G = 9.81


class CalibrationError(OmnidError):
    """The recording does not determine the answer; the message says why."""


def _samples(robot: Any, setup: Any, payload: Any, grasp: int) -> Dict[int, Tuple[Any, ...]]:
    """tick -> (f (3,) N in delta_base, R (3, 3) payload in delta_base, wrist (3,) m) for every
    tick this robot held with fresh telemetry."""
    from omnid.bag.replay import telemetry_of
    from omnid.control.arm import ArmKinematics
    from omnid.control.float_share import _wrist_rotation
    from omnid.model.gimbal import rotation_from_rpy
    cfg = setup.cfg
    kin = ArmKinematics(cfg.delta, cfg.masses)
    cal = cfg.delta_calibration()
    Rg = np.asarray(rotation_from_rpy(*payload.grasps[grasp].rpy), dtype=float)
    out = {}
    for tick, cmd in robot.command.items():
        link, raw = robot.link.get(tick), robot.raw.get(tick)
        if cmd.mode != "hold" or link is None or not link.fresh or raw is None:
            continue
        state = telemetry_of(raw).to_state(cal)
        snap = kin.evaluate(state.proximal_angles.tolist())
        f = np.asarray(kin.carried(snap, state.spring_torques.tolist()), dtype=float)
        R = np.asarray(_wrist_rotation(state.gimbal_angles.tolist()), dtype=float) @ Rg.T
        out[tick] = (f, R, np.asarray(snap.x, dtype=float))
    return out


def segments(per_robot: List[Dict[int, Tuple[Any, ...]]], ticks: int) -> List[List[int]]:
    """Runs of consecutive ticks held by every robot, at least ``ticks`` long: their last
    ``ticks`` ticks each."""
    common = sorted(set.intersection(*(set(s) for s in per_robot))) if per_robot else []
    runs, run = [], []  # type: List[List[int]], List[int]
    for t in common:
        if run and t != run[-1] + 1:
            runs.append(run)
            run = []
        run.append(t)
    if run:
        runs.append(run)
    return [r[-ticks:] for r in runs if len(r) >= ticks]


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


def estimate(forces: Sequence[Sequence[Any]], rotations: Sequence[Sequence[Any]],
             grasps: Sequence[Sequence[float]], min_tilt_deg: float = 3.0) -> Dict[str, Any]:
    """Mass and COM from per-segment, per-robot mean forces f[k][i] (delta_base_i) and payload
    rotations R[k][i] (payload in delta_base_i), grasps p_i (payload frame)."""
    K = len(forces)
    if K < 2:
        raise CalibrationError("%d segment(s) held still in hold; at least 2 orientations are "
                               "needed (hold the payload still in each for the window)" % K)
    p = np.asarray(grasps, dtype=float)
    down = np.array([0.0, 0.0, -G])
    gs, masses, rows, rhs, force_res = [], [], [], [], []
    for k in range(K):
        fP = np.array([np.asarray(R).T @ np.asarray(f) for f, R in zip(forces[k], rotations[k])])
        gP = np.mean([np.asarray(R).T @ down for R in rotations[k]], axis=0)
        total = fP.sum(axis=0)
        m = -float(total @ gP) / float(gP @ gP)
        if not m > 0.1:
            raise CalibrationError("segment %d: the arms carry %.3f kg: no payload on them"
                                   % (k + 1, m))
        masses.append(m)
        gs.append(gP)
        force_res.append(float(np.linalg.norm(total + m * gP)))
        moment = np.cross(p, fP).sum(axis=0)
        gx = np.array([[0.0, -gP[2], gP[1]], [gP[2], 0.0, -gP[0]], [-gP[1], gP[0], 0.0]])
        rows.append(-gx)
        rhs.append(-moment / m)
    spread = max(math.degrees(math.acos(max(-1.0, min(1.0, float(a @ b) / (np.linalg.norm(a)
                                                                          * np.linalg.norm(b))))))
                 for a in gs for b in gs)
    if spread < min_tilt_deg:
        raise CalibrationError("the %d orientations are too similar: gravity's directions in the "
                               "payload frame are within %.2f deg of each other (at least %.1f "
                               "deg apart needed to see the COM's height)"
                               % (K, spread, min_tilt_deg))
    A, b = np.vstack(rows), np.concatenate(rhs)
    com, _, rank, sv = np.linalg.lstsq(A, b, rcond=None)
    if rank < 3:
        raise CalibrationError("the orientations do not fix the COM (rank %d of 3)" % rank)
    r = A @ com - b
    dof = max(1, 2 * K - 3)
    cov = (float(r @ r) / dof) * np.linalg.inv(A.T @ A)
    mass = float(np.mean(masses))
    return {"mass_kg": mass,
            "mass_sigma_kg": float(np.std(masses, ddof=1) / math.sqrt(K)),
            "com_m": com.tolist(), "com_sigma_m": np.sqrt(np.diag(cov)).tolist(),
            "segments": K, "tilt_spread_deg": spread,
            "force_residual_N": max(force_res),
            "moment_residual_Nm": float(np.sqrt(float(r @ r) / len(r))) * mass,
            "segment_masses_kg": masses}


def calibrate_payload(bag: str, payload_path: str, window: float = 1.0,
                      max_motion: float = 0.001, max_spread: float = 3.0,
                      min_tilt_deg: float = 3.0) -> Dict[str, Any]:
    """The estimate (``estimate``'s dict) from the bag's hold segments, robots by grasp."""
    from omnid.bag.replay import ReplayError, robot_index, read_records, robot_setup, tick_rate
    from omnid.config import ConfigError, load_payload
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
    per_robot, grasps = [], []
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
        per_robot.append(_samples(robots[name], setup, payload, grasp))
        grasps.append(payload.grasps[grasp].position)  # each robot's own grasp, in its order
    rate = min(tick_rate(robots[n]) for n in names)  # the node's ~rate, whatever it was
    if batch:
        segs = [[seg] * len(names) for seg in segments(per_robot, int(round(window * rate)))]
    else:  # the nodes: each robot's ticks placed on the bag's clock
        segs = time_segments(per_robot, [{k: ns * 1e-9 for k, ns in robots[n].command_ns.items()}
                                         for n in names], window)
    forces, rotations = [], []
    for k, per in enumerate(segs):
        fs, Rs = [], []
        for name, samples, seg in zip(names, per_robot, per):
            if len(seg) < max(3, int(0.8 * window * rate)):
                raise CalibrationError("segment %d: %s has %d fresh hold ticks in its last %.1f s"
                                       % (k + 1, name, len(seg), window))
            f = np.array([samples[t][0] for t in seg])
            x = np.array([samples[t][2] for t in seg])
            moved = float(np.max(x.max(axis=0) - x.min(axis=0)))
            if moved > max_motion:
                raise CalibrationError("segment %d (ticks %d..%d): %s's wrist moved %.1f mm "
                                       "(at most %.1f mm: hold the payload still)"
                                       % (k + 1, seg[0], seg[-1], name, 1e3 * moved,
                                          1e3 * max_motion))
            change = float(np.max(f.max(axis=0) - f.min(axis=0)))
            if change > max_spread:
                raise CalibrationError("segment %d (ticks %d..%d): %s's force changed by %.1f N "
                                       "(at most %.1f N: nobody may touch the payload)"
                                       % (k + 1, seg[0], seg[-1], name, change, max_spread))
            fs.append(f.mean(axis=0))
            Rs.append(np.mean([samples[t][1] for t in seg], axis=0))
        forces.append(fs)
        rotations.append(Rs)
    result = estimate(forces, rotations, grasps, min_tilt_deg)
    result["segment_ticks"] = [[per[0][0], per[0][-1]] for per in segs]  # the first robot's
    result["file_mass_kg"] = sum(b.mass for b in payload.bodies)
    result["file_com_m"] = list(payload.bodies[0].com)
    return result


def write_payload(payload_path: str, result: Dict[str, Any], out: str, bag: str) -> None:
    """The payload file with the estimated mass and COM, the estimate's numbers as comments."""
    from omnid.yamlfile import read
    data = read(payload_path)
    if not isinstance(data, dict) or "mass" not in data or "com" not in data:
        raise CalibrationError("%s: expected a one-body payload file with mass and com keys"
                               % payload_path)
    data["mass"] = round(result["mass_kg"], 4)
    data["com"] = [round(c, 5) for c in result["com_m"]]
    head = ("# Calibrated by `omnid calibrate payload` from %s (%d segments, orientations %.1f deg "
            "apart)\n# mass %.3f +- %.3f kg (file: %.3f); com %s +- %s m (file: %s)\n"
            "# largest force residual %.2f N, moment residual (rms) %.3f Nm\n"
            % (os.path.basename(bag), result["segments"], result["tilt_spread_deg"],
               result["mass_kg"], result["mass_sigma_kg"], result["file_mass_kg"],
               _v(result["com_m"]), _v(result["com_sigma_m"]), _v(result["file_com_m"]),
               result["force_residual_N"], result["moment_residual_Nm"]))
    with open(out, "w") as f:
        f.write(head)
        yaml.safe_dump(data, f, sort_keys=False)


def _v(v: Sequence[float]) -> str:
    return "[%s]" % ", ".join("%.4f" % x for x in v)


def format_result(r: Dict[str, Any]) -> str:
    return ("mass %.3f +- %.4f kg (file %.3f kg)\ncom  %s +- %s m (file %s)\n"
            "%d segments, orientations up to %.1f deg apart; force residual <= %.2f N, moment "
            "residual %.3f Nm rms" % (r["mass_kg"], r["mass_sigma_kg"], r["file_mass_kg"],
                                      _v(r["com_m"]), _v(r["com_sigma_m"]), _v(r["file_com_m"]),
                                      r["segments"], r["tilt_spread_deg"], r["force_residual_N"],
                                      r["moment_residual_Nm"]))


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
