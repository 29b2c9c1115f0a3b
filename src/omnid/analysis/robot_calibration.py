"""Robot calibration from a recorded routine (``python3 -m omnid calibrate robot BAG --out FILE``):
each arm's encoder zeros, spring zeros and spring stiffnesses.

The recording is the Delta node's calibration routine (omnid.driver.robot_calibration; the
``robot_calibration`` scenario records one in simulation): its ``delta/calibration`` ticks say
which stage and mass each tick belongs to, and which ticks it sampled.  Only the raw telemetry
of those ticks is used, averaged per window (the last sampled run of each stage and mass):

- **encoder zeros**, from the home jig: proximal zero = mean reading - home_theta in counts; the
  gimbal zero = the mean reading (the jig holds the wrist plate level, alpha = 0).
- **spring zeros**, from the two relaxed readings in the jig: an unpowered actuator coasts until
  its spring's torque is within the drive's friction, so relaxing from +preload stops just above
  the zero and from -preload just below.  The zero is their midpoint (in counts of the raw
  actuator - proximal reading) and k x half their gap is the friction band (Nm).  A symmetric
  Coulomb friction cancels exactly; what is left is its asymmetry and one count (0.75 urad).  A
  single relaxed reading would be off by up to the band / k (0.5 mrad for 0.03 Nm).
- **stiffness**, from the hung masses: at each, the static joint torques are the model's statics
  for that mass at the measured (zero-corrected) angles, tau = J^T (0, 0, m g) + the arm's own
  weight (omnid.control.arm), and the least-squares fit of tau = k d + c + s f against the
  deflection d (rad from the spring zero) gives k.  Its intercept c is the arm's weight error
  (the mass model's, which cancels from k).  f is the joint friction (lumped at the wrist in
  the simulator): it holds part of the load in the direction opposite to the last motion, so
  the springs carry f less while loading (s = +1) and f more while unloading (s = -1).  Left out
  of the fit it would tilt the line: the heaviest mass is only ever reached loading, so with
  0.8 N of wrist friction a two-parameter line comes out 0.9 % stiff on the simulated routine;
  with f in the fit the error is under 0.1 %.

Refused, with the reason (CalibrationError): an aborted routine (its reason), a stage missing,
fewer than three distinct masses, masses spanning less than 1 kg, a spring whose relaxed
readings are the wrong way round or further apart than ``max_band`` Nm, a fitted k more than
25 % from the spring's rating (omnid.config.STIFFNESS_TOLERANCE).

The output is the robot's calibration file: the ``calibration`` section of its robot tree
(omnid.config), loaded with ``rosparam load FILE <node>/calibration`` (the launch files'
``calibration`` argument) or ``omnid.config.load_robot_config(calibration=FILE)``.
"""
import math
import os
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np
import yaml

from omnid.analysis.calibrate import CalibrationError, G
from omnid.analysis.replay import ReplayError, read_records, robot_index, robot_setup
from omnid.config import STIFFNESS_TOLERANCE
from omnid.control.arm import ArmKinematics, ArmKinematicsError
from omnid.model.sea import wrap_counts


def _windows(robot: Any) -> List[Tuple[str, float, List[int]]]:
    """(stage, load, ticks) of every sampled window, in order.  The routine's ticks fall into
    blocks of one stage and mass; in each, the last run of consecutive sample ticks is the
    window (the routine re-samples a window that was not still, after a settle tick)."""
    blocks = []  # type: List[Tuple[str, float, List[int]]]  # the last run so far of each block
    prev = None
    for tick in sorted(robot.calibration):
        m = robot.calibration[tick]
        if m.state == "aborted":
            raise CalibrationError("the routine aborted at tick %d: %s" % (tick, m.reason))
        key = (m.stage, float(m.load_kg))
        if not blocks or key != (blocks[-1][0], blocks[-1][1]):
            blocks.append((m.stage, float(m.load_kg), []))
        if m.state == "sample":
            run = blocks[-1][2]
            if run and prev != tick - 1:
                run.clear()  # a new run within the block: keep the last one only
            run.append(tick)
            prev = tick
    return [b for b in blocks if b[2]]


def _means(robot: Any, ticks: Sequence[int], bits: int, gbits: int) -> Dict[str, Any]:
    """Per joint over the window: the proximal reading (unwrapped about its first), the raw
    deflection (actuator - proximal, signed counts), the gimbal reading; and the motion."""
    raws = [robot.raw[t] for t in ticks if t in robot.raw]
    if len(raws) < max(5, len(ticks) // 2):
        raise CalibrationError("ticks %d-%d: %d of %d sampled ticks have telemetry"
                               % (ticks[0], ticks[-1], len(raws), len(ticks)))
    p0 = [int(v) for v in raws[0].proximal_ticks]
    g0 = [int(v) for v in raws[0].gimbal_ticks]
    prox = np.array([[p0[j] + wrap_counts(int(r.proximal_ticks[j]) - p0[j], bits)
                      for j in range(3)] for r in raws], dtype=float)
    defl = np.array([[wrap_counts(int(r.actuator_ticks[j]) - int(r.proximal_ticks[j]), bits)
                      for j in range(3)] for r in raws], dtype=float)
    gim = np.array([[g0[j] + wrap_counts(int(r.gimbal_ticks[j]) - g0[j], gbits)
                     for j in range(3)] for r in raws], dtype=float)
    return {"proximal": prox.mean(axis=0), "deflection": defl.mean(axis=0),
            "gimbal": gim.mean(axis=0), "motion": float((prox.max(axis=0)
                                                         - prox.min(axis=0)).max()),
            "n": len(raws), "ticks": [int(ticks[0]), int(ticks[-1])]}


def fit_robot(robot: Any, setup: Any, max_band: float = 0.2) -> Dict[str, Any]:
    """The calibration of one robot's recorded routine (see the module docstring)."""
    if not robot.calibration:
        raise CalibrationError("%s: no calibration routine in the bag (no delta/calibration "
                               "records)" % robot.name)
    cfg = setup.cfg
    bits, gbits = cfg.sea.encoder_bits, cfg.gimbal_encoder_bits
    modulus = 1 << bits
    scale = 2.0 * math.pi / float(modulus)
    k_nom = cfg.sea.stiffness
    windows = _windows(robot)
    by_stage = {}  # type: Dict[str, List[Tuple[float, Dict[str, Any]]]]
    for stage, load, ticks in windows:
        by_stage.setdefault(stage, []).append((load, _means(robot, ticks, bits, gbits)))
    for stage in ("jig", "relax_up", "relax_down", "load"):
        if stage not in by_stage:
            raise CalibrationError("%s: the routine's %s stage is not in the recording (did it "
                                   "finish?)" % (robot.name, stage))
    jig = by_stage["jig"][-1][1]
    home_counts = cfg.delta.home_theta / scale
    proximal_zero = [int(round(jig["proximal"][j] - home_counts)) % modulus for j in range(3)]
    gimbal_zero = [int(round(v)) % (1 << gbits) for v in jig["gimbal"]]
    up = by_stage["relax_up"][-1][1]["deflection"]
    down = by_stage["relax_down"][-1][1]["deflection"]
    zero = (up + down) / 2.0
    band = (up - down) / 2.0 * scale * k_nom
    for j in range(3):
        if band[j] < 0:
            raise CalibrationError("joint %d: relaxed from +preload it reads %.0f counts, below "
                                   "its reading from -preload (%.0f): not a relaxed spring"
                                   % (j + 1, up[j], down[j]))
        if band[j] > max_band:
            raise CalibrationError("joint %d: its relaxed readings are %.3f Nm apart (friction "
                                   "band), more than %.2f Nm: the actuator does not coast freely"
                                   % (j + 1, 2 * band[j], 2 * max_band))
    spring_zero = [int(round(z)) for z in zero]
    loads = by_stage["load"]
    masses = sorted(set(round(m, 6) for m, _ in loads))
    if len(masses) < 3:
        raise CalibrationError("%d distinct masses were hung (at least 3 are needed for a line "
                               "and its residual)" % len(masses))
    if masses[-1] - masses[0] < 1.0:
        raise CalibrationError("the masses span %.2f kg (at least 1 kg is needed)"
                               % (masses[-1] - masses[0]))
    kin = ArmKinematics(cfg.delta, cfg.masses)
    rows = []  # (load, branch, theta, deflection rad (3,), static torque (3,))
    previous = None
    for load, w in loads:
        theta = [float(((w["proximal"][j] - proximal_zero[j] + modulus / 2) % modulus
                        - modulus / 2) * scale) for j in range(3)]
        try:
            snap = kin.evaluate(theta)
        except ArmKinematicsError as e:
            raise CalibrationError("at %.3g kg: %s" % (load, e))
        hold_up = kin.gravity_torques(snap)
        hung = snap.joint_torques((0.0, 0.0, load * G))
        tau = [hold_up[j] + hung[j] for j in range(3)]
        d = [(w["deflection"][j] - zero[j]) * scale for j in range(3)]
        branch = "unloading" if previous is not None and load < previous else "loading"
        previous = load
        rows.append((load, branch, theta, d, tau))
    signs = np.array([1.0 if r[1] == "loading" else -1.0 for r in rows])
    both = bool(np.any(signs > 0) and np.any(signs < 0))
    k, c, residual, stderr, friction = [], [], [], [], []
    for j in range(3):
        dj = np.array([r[3][j] for r in rows])
        tauj = np.array([r[4][j] for r in rows])
        # tau_static = k d + c + s f: s = +1 loading (friction holds f of the load), -1 unloading
        columns = [dj, np.ones_like(dj)] + ([signs] if both else [])
        A = np.stack(columns, axis=1)
        sol, _, _, _ = np.linalg.lstsq(A, tauj, rcond=None)
        res = tauj - A @ sol
        dof = max(1, len(dj) - A.shape[1])
        sigma2 = float(res @ res) / dof
        cov = sigma2 * np.linalg.inv(A.T @ A)
        k.append(float(sol[0]))
        c.append(float(sol[1]))
        friction.append(float(sol[2]) if both else float("nan"))
        residual.append(float(np.sqrt(np.mean(res ** 2))))
        stderr.append(float(np.sqrt(cov[0, 0])))
    for j, kj in enumerate(k):
        if not abs(kj / k_nom - 1.0) <= STIFFNESS_TOLERANCE:
            raise CalibrationError("joint %d: fitted k = %.2f Nm/rad, more than %.0f %% from the "
                                   "spring's %.1f: check the masses and the jig"
                                   % (j + 1, kj, 100 * STIFFNESS_TOLERANCE, k_nom))
    return {
        "robot": robot.name,
        "proximal_zero": proximal_zero, "spring_zero": spring_zero, "gimbal_zero": gimbal_zero,
        "stiffness": k, "stiffness_stderr": stderr,
        "spring_zero_rad": [float(z * scale) for z in zero],
        "friction_band_Nm": [float(b) for b in band],
        "spring_zero_friction_bound_rad": [float(b / kj) for b, kj in zip(band, k)],
        "fit_residual_Nm": residual, "joint_friction_Nm": friction,
        "arm_weight_offset_Nm": c,
        "loads_kg": [r[0] for r in rows], "branches": [r[1] for r in rows],
        "deflection_rad": [r[3] for r in rows], "static_torque_Nm": [r[4] for r in rows],
        "jig_motion_counts": jig["motion"],
    }


def calibrate_robot(bag: str, only: Optional[str] = None) -> Dict[str, Any]:
    """The calibration of the robot whose routine the bag holds (``only``: which, when several
    did)."""
    try:
        robots, session = read_records(bag, only)
    except ReplayError as e:
        raise CalibrationError(str(e))
    names = sorted(n for n, r in robots.items() if r.calibration)
    if only is not None and only not in robots:
        raise CalibrationError("%s: no robot %s in the bag" % (bag, only))
    if not names:
        raise CalibrationError("%s: no calibration routine in the bag (no delta/calibration "
                               "records)" % bag)
    if only is None and len(names) > 1:
        raise CalibrationError("%s: routines of %s: choose one with --robot" % (bag,
                                                                                ", ".join(names)))
    name = only or names[0]
    try:
        setup = robot_setup(robots[name], robot_index(name), session)
    except ReplayError as e:
        raise CalibrationError(str(e))
    return fit_robot(robots[name], setup)


def write_calibration(result: Dict[str, Any], out: str, bag: str) -> None:
    """The robot's calibration file: omnid.config's ``calibration`` section, the fit's record
    under ``fit``."""
    data = {"robot": result["robot"]}  # type: Dict[str, Any]
    if result.get("serial") is not None:  # the Delta it was measured on: the node pins it
        data["serial"] = int(result["serial"])
    data.update({
        "proximal_zero": [int(v) for v in result["proximal_zero"]],
        "spring_zero": [int(v) for v in result["spring_zero"]],
        "gimbal_zero": [int(v) for v in result["gimbal_zero"]],
        "stiffness": [round(float(v), 4) for v in result["stiffness"]],
        "fit": {"bag": os.path.basename(bag),
                "stiffness_stderr": [round(v, 4) for v in result["stiffness_stderr"]],
                "fit_residual_Nm": [round(v, 5) for v in result["fit_residual_Nm"]],
                "friction_band_Nm": [round(v, 5) for v in result["friction_band_Nm"]],
                "joint_friction_Nm": [round(v, 5) for v in result["joint_friction_Nm"]],
                "arm_weight_offset_Nm": [round(v, 5) for v in result["arm_weight_offset_Nm"]],
                "loads_kg": [round(v, 4) for v in result["loads_kg"]]}})
    head = ("# Robot calibration of %s by `omnid calibrate robot` from %s.\n"
            "# Raw encoder counts: proximal_zero is each proximal encoder's reading at theta = 0,\n"
            "# spring_zero the (actuator - proximal) reading of each relaxed spring; stiffness in\n"
            "# Nm/rad.  Load it as the robot's `calibration` parameters (the launch files'\n"
            "# calibration:=FILE).\n" % (result["robot"], os.path.basename(bag)))
    with open(out, "w") as f:
        f.write(head)
        yaml.safe_dump(data, f, sort_keys=False, default_flow_style=None)


def format_result(r: Dict[str, Any]) -> str:
    lines = ["robot %s" % r["robot"]]
    for j in range(3):
        lines.append("joint %d: k %.3f +- %.3f Nm/rad (fit residual %.4f Nm, friction %.4f Nm); "
                     "spring zero %+.3f mrad (friction band +-%.4f Nm = +-%.3f mrad); proximal "
                     "zero %d" % (j + 1, r["stiffness"][j], r["stiffness_stderr"][j],
                                  r["fit_residual_Nm"][j], r["joint_friction_Nm"][j],
                                  1e3 * r["spring_zero_rad"][j], r["friction_band_Nm"][j],
                                  1e3 * r["spring_zero_friction_bound_rad"][j],
                                  r["proximal_zero"][j]))
    lines.append("gimbal zero %s; %d masses hung (%s kg)" % (
        r["gimbal_zero"], len(r["loads_kg"]), ", ".join("%.3g" % m for m in r["loads_kg"])))
    return "\n".join(lines)


def main_robot(bag: str, out: Optional[str], as_json: bool, robot: Optional[str] = None,
               serial: Optional[int] = None) -> int:
    import json
    import sys
    try:
        result = calibrate_robot(bag, robot)
        if serial is not None:
            result["serial"] = int(serial)
        if out:
            write_calibration(result, out, bag)
    except (CalibrationError, OSError) as e:
        sys.stderr.write("omnid calibrate robot: %s\n" % e)
        return 2
    print(json.dumps(result, indent=2, sort_keys=True) if as_json else format_result(result))
    return 0
