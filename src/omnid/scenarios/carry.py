"""The carrying scenarios: releases one robot at a time, a random payload, the PVC float and its
release, the quiet four-robot float, one robot overloaded, the deadband pushes, and walking the
dog (one bare arm led by the wrist)."""
import dataclasses
import math
import os
from typing import Any, Callable, Dict, List, Optional, Tuple

import numpy as np

from omnid.config import default_config_dir, load_robot_config
from omnid.control.arm_controller import Mode
from omnid.scenarios.common import (
    RELEASE_BOUNDS,
    TAPS,
    coupled,
    hands_off,
    path_action,
    run_for,
    setup_team,
    start_float,
    stays,
    supports,
    vertical_shove,
)
from omnid.sim import plant_errors
from omnid.sim.batch import Metrics, Recorder, build_team
from omnid.sim.humans import PathTracker, RampPush
from omnid.sim.random_payload import draw
from omnid.sim.team import TeamSim


def release_each(spec: dict, duration: Optional[float], robots: Optional[int],
                 payload: Optional[str]) -> Metrics:
    """Float; then each of ``actions`` in turn (a path: move, lift, turn, tilt; or a vertical
    ``shove`` of ``force`` N), after each the hands let go for ``hands_off`` s (the last for
    ``last_hands_off``, or ``duration``).  ``releases``: per action its name and the release checks
    (hands_off's; for a shove vertical_shove's as well).  A stop ends the sequence.  Also a
    claim of no boundary contacts, unless the scenario allows them (``boundary_contacts_allowed``:
    table_float's 60 N shove down sinks the table into the band)."""
    sim = setup_team(spec, payload, robots)
    rec = Recorder(sim)
    reason = start_float(sim, rec, spec.get("startup_timeout", 4.0))
    releases = []  # type: List[Metrics]
    actions = spec.get("actions", [])
    if not reason:
        run_for(sim, rec, spec.get("settle", 0.5))
        for i, act in enumerate(actions):
            last = i == len(actions) - 1
            watch = float(spec.get("hands_off", 10.0)) if not last else float(
                duration if duration is not None else spec.get("last_hands_off", 60.0))
            if "force" in act:
                r = vertical_shove(sim, rec, float(act["force"]), float(act.get("duration", 0.5)),
                                   watch)
            else:
                path_action(sim, rec, act, spec.get("hand", {}))
                r = hands_off(sim, rec, watch)
            r["action"], r["watched_s"] = act["name"], watch
            releases.append(r)
            if not r["release_floats"]:
                break
    m = rec.metrics()
    m.update({"refused": bool(reason), "reason": reason, "releases": releases})

    m["claims"] = {"floats": not reason,
                   "every_action": not reason and len(releases) == len(actions),
                   "stays_after_each": not reason and bool(releases) and all(map(stays, releases))}
    if not spec.get("boundary_contacts_allowed", False):  # (a shove that reaches the band may)
        m["claims"]["no_boundary_contacts"] = m["boundary_contacts"] == 0
    return m


def random_payload(spec: dict, duration: Optional[float], robots: Optional[int],
                   payload: Optional[str]) -> Metrics:
    """The payload and plant profile of ``seed`` (omnid.sim.random_payload.draw) on one Omnid
    per grasp: the model's verdict (predicted), then the team's.  A feasible case floats, a hand
    guides it 0.3 m (a direction from the seed) turning it 10 deg and lets go, ``hands_off`` s
    (or ``duration``) with nobody touching it, then a 20 N shove up for 0.5 s and hands off
    again: each release's checks (release_each's).  A predicted refusal must be the team's, from
    the robot the model named."""
    seed = int(spec.get("seed", 1))
    cfg = load_robot_config()
    case = draw(seed, cfg)
    p = case.payload
    cfg = coupled(cfg, spec)
    recenter = dataclasses.replace(cfg.recenter, **spec.get("recenter", {}))
    sim = build_team(cfg, p, case.errors, None, recenter=recenter)
    sim.taps.extend(TAPS)
    rec = Recorder(sim)
    reason = start_float(sim, rec, spec.get("startup_timeout", 4.0))
    b = sim.physics.body
    body = p.bodies[0]
    watch = float(duration if duration is not None else spec.get("hands_off", 10.0))
    releases = []  # type: List[Metrics]
    runaway = ""
    if not reason:
        run_for(sim, rec, spec.get("settle", 0.5))
        start = list(b.p)
        heading = float(np.random.RandomState(seed + 100).uniform(-math.pi, math.pi))
        izz = body.inertia[8]  # kg m^2 about the vertical
        # pvc_float's hand scaled to the payload, never softer than on the PVC (scaled down to
        # 43 N/m on 3.3 kg, it held the payload still only to 5 cm against the bases' drag)
        hand = {"kp": max(13.0 * body.mass, 200.0), "kd": max(6.0 * body.mass, 90.0),
                "max_force": 40.0, "ff_mass": body.mass, "kr": max(16.0 * izz, 100.0),
                "dr": max(6.5 * izz, 40.0), "settle": 1.0}
        path_action(sim, rec, {"displacement": [0.3 * math.cos(heading),
                                                 0.3 * math.sin(heading), 0.0],
                                "turn_deg": 10.0, "duration": 3.0}, hand)
        left = list(b.p)
        r = hands_off(sim, rec, watch)
        r.update({"action": "guide", "moved_m": math.dist(left, start)})
        releases.append(r)
        if r["release_floats"]:
            r = vertical_shove(sim, rec, 20.0, 0.5, watch)
            r["action"] = "shove_up_20N"
            releases.append(r)
        for r in releases:  # a runaway or a drop, without a stop, is the failure to catch
            if r["release_floats"] and (r["release_drift_m"] > 0.05 or
                                        r["release_speed_m_s"] > 0.01):
                runaway = "%s: a runaway after the release" % r["action"]
        if start[2] - b.p[2] > 0.02:
            runaway = runaway or "a drop: %.0f mm below the start" % (1e3 * (start[2] - b.p[2]))
    m = rec.metrics()
    pr = case.prediction
    named = any("omnid%d (grasp %d)" % (i + 1, i + 1) in reason for i in pr.over)
    predicted = "feasible"
    if not pr.feasible:
        assert pr.robot is not None  # (a refusal names its robot)
        predicted = "refused: robot %d: %s" % (pr.robot, pr.why)
    m.update({"refused": bool(reason), "reason": reason, "seed": seed,
              "robots": len(p.grasps), "mass_kg": body.mass, "com_m": list(body.com),
              "shares_N": list(case.shares), "capacities_N": list(case.capacities),
              "predicted": predicted, "redraws": case.redraws, "releases": releases,
              "runaway": runaway})
    m["claims"] = {
        "verdict_as_predicted": (not reason) if pr.feasible else (bool(reason) and named),
        "stays_after_each": (not pr.feasible) or (
            len(releases) == 2 and all(stays(r) for r in releases)),
        "no_runaway_or_drop": not runaway}
    return m


def float_carry(spec: dict, duration: Optional[float], robots: Optional[int],
                payload: Optional[str]) -> Metrics:
    """Float start-up; a quiet period (drift, tilt); a human moves the payload along a path."""
    sim = setup_team(spec, payload, robots)
    rec = Recorder(sim)
    reason = start_float(sim, rec, spec.get("startup_timeout", 4.0))
    out = {}  # type: Metrics
    if not reason:
        run_for(sim, rec, spec.get("settle", 0.2))
        rec.set_reference()
        run_for(sim, rec, duration if duration is not None else spec["quiet"])
        quiet = (rec.drift, rec.tilt)
        mv = spec["move"]
        segments = mv.get("segments") or [{}]
        b = sim.physics.body
        start, x0 = list(b.p), [b.R[0][0], b.R[1][0]]
        rec.track_forces = True
        for i, seg in enumerate(segments):  # one hand per segment, each from where the last left
            last = i == len(segments) - 1  # (the hand holds the end point after the last only)
            path_action(sim, rec, dict(seg, settle=mv.get("settle", 1.0) if last else 0.0), mv)
        rec.track_forces = False
        sim.physics.humans[:] = []
        moved = [b.p[k] - start[k] for k in range(3)]
        if spec.get("hands_off"):
            out.update(hands_off(sim, rec, float(spec["hands_off"])))
        out["moved_m"] = sum(x * x for x in moved) ** 0.5
        out["moved_xy_m"] = math.hypot(moved[0], moved[1])
        out["lifted_m"] = moved[2]
        out["turned_deg"] = math.degrees(math.atan2(x0[0] * b.R[1][0] - x0[1] * b.R[0][0],
                                                    x0[0] * b.R[0][0] + x0[1] * b.R[1][0]))
        out["base_travel_m"] = [((r.x - l.home[0] - r.grasp[0]) ** 2 + (r.y - r.grasp[1]) ** 2)
                                ** 0.5 for r, l in zip(sim.physics.robots, sim.links)]
    m = rec.metrics()
    if not reason:
        m["payload_drift_m"], m["payload_tilt_deg"] = quiet
    m.update(out)
    m.update({"refused": bool(reason), "reason": reason})
    c = spec.get("claims", {})
    m["claims"] = {
        "floats": not reason,
        "drift": not reason and m["payload_drift_m"] < c.get("drift_m", 0.005),
        "tilt": not reason and m["payload_tilt_deg"] < c.get("tilt_deg", 0.5),
        "human_force": not reason and m["human_force_peak_undamped_N"]
        <= 1.2 * m["inertial_force_peak_undamped_N"] + 3.0,
        "peak_speed": not reason and m["payload_speed_peak_m_s"] < c.get("peak_speed", 0.25),
        "support_share": supports(m),
        "no_boundary_contacts": m["boundary_contacts"] == 0,
        "no_saturation": m["saturation_events"] == 0,
    }
    if spec.get("hands_off") and not reason and c.get("stays_when_released", False):
        m["claims"]["stays_when_released"] = all(
            m[k] < bound for k, bound in RELEASE_BOUNDS.items()) and bool(m["release_floats"])
    return m


def quiet_float(spec: dict, duration: Optional[float], robots: Optional[int],
                payload: Optional[str]) -> Metrics:
    """Float start-up, then a quiet period with no human: drift, tilt, and each robot's support
    as a fraction of its capacity at its pose (the most it can add on top of holding itself)."""
    sim = setup_team(spec, payload, robots)
    rec = Recorder(sim)
    reason = start_float(sim, rec, spec.get("startup_timeout", 4.0))
    capacity = [l.controller._vertical_capacity() for l in sim.links]
    quiet = (0.0, 0.0)
    if not reason:
        run_for(sim, rec, spec.get("settle", 0.2))
        rec.set_reference()
        run_for(sim, rec, duration if duration is not None else spec["quiet"])
        quiet = (rec.drift, rec.tilt)
    m = rec.metrics()
    m["payload_drift_m"], m["payload_tilt_deg"] = quiet
    fractions = [f / c if c > 0 else float("inf") for f, c in zip(m["support_force_N"], capacity)]
    m.update({"refused": bool(reason), "reason": reason, "capacity_N": capacity,
              "support_fraction": fractions})
    c = spec.get("claims", {})
    m["claims"] = {
        "floats": not reason,
        "drift": not reason and m["payload_drift_m"] < c.get("drift_m", 0.005),
        "tilt": not reason and m["payload_tilt_deg"] < c.get("tilt_deg", 0.5),
        "support_within_capacity": not reason and all(
            c.get("support_min", 0.2) <= f <= c.get("support_max", 0.9) for f in fractions),
        "support_share": supports(m),
        "no_boundary_contacts": m["boundary_contacts"] == 0,
        "no_saturation": m["saturation_events"] == 0,
    }
    return m


def overload(spec: dict, duration: Optional[float], robots: Optional[int],
             payload: Optional[str]) -> Metrics:
    """One Omnid asked to float a mass resting on a stand: the start-up must refuse."""
    sim = setup_team(spec, payload, robots, stand=True, preload=False)
    rec = Recorder(sim)
    rec.set_reference()
    reason = start_float(sim, rec, spec.get("startup_timeout", 4.0))
    run_for(sim, rec, duration if duration is not None else spec.get("watch", 1.0))
    m = rec.metrics()
    ctrl = sim.links[0].controller
    refused = bool(reason) and ctrl.mode is not Mode.FLOAT and "refused" in reason
    st = sim.physics.stand
    m.update({"refused": refused, "reason": reason, "controller_mode": ctrl.mode.value,
              "stand_force_N": st.force[2] if st is not None else 0.0})
    m["claims"] = {"refused": refused, "weight_in_reason": refused and "N" in reason,
                   "on_stand": m["payload_drift_m"] < spec.get("claims", {}).get("drift_m", 0.002)
                   and m["stand_force_N"] > 0.0}
    return m


def breakaways(spec: dict, duration: Optional[float], robots: Optional[int],
                payload: Optional[str]):
    """The deadband run: float, settle, then each direction's ramped push; (recorder, start-up
    refusal, the breakaway force of each direction (N, None if it never moved))."""
    sim = setup_team(spec, payload, robots)
    rec = Recorder(sim)
    reason = start_float(sim, rec, spec.get("startup_timeout", 4.0))
    forces = []  # type: List[Optional[float]]
    if not reason:
        run_for(sim, rec, spec.get("settle", 0.5))
        rec.set_reference()
        per_push = duration if duration is not None else spec.get("push_time", 3.0)
        for d in spec["directions"]:
            push = RampPush(sim.t + 0.01, d, spec.get("rate", 0.5), spec.get("threshold", 6e-4),
                            spec.get("max_force", 3.0))
            sim.physics.humans[:] = [push]
            run_for(sim, rec, per_push)
            forces.append(push.breakaway_force)
            sim.physics.humans[:] = []
            run_for(sim, rec, spec.get("rest", 0.5))
    return rec, reason, forces


def deadband(spec: dict, duration: Optional[float], robots: Optional[int],
             payload: Optional[str]) -> Metrics:
    """One Omnid floating a mass: ramped pushes in several directions find the breakaway force.
    (After the set-down the wrist's friction may keep part of the weight the springs took; the
    start-up reads the springs without it and the float under-supports by that part, which shows
    as a vertical asymmetry of the breakaway.)"""
    rec, reason, forces = breakaways(spec, duration, robots, payload)
    m = rec.metrics()
    found = [f for f in forces if f is not None]
    band = max(found) if found else None  # the largest over directions (the measure)
    m.update({"refused": bool(reason), "reason": reason, "deadband_N": band,
              "deadband_mean_N": sum(found) / len(found) if found else None,
              "breakaway_forces_N": forces})
    m["claims"] = {"floats": not reason, "all_found": bool(forces) and len(found) == len(forces),
                   "deadband": band is not None and 0.2 <= band < 1.0}
    return m


def walk_the_dog(spec: dict, duration: Optional[float], robots: Optional[int],
                 payload: Optional[str]) -> Metrics:
    """One Omnid, nothing on its wrist, gravity compensation with recentering: a light touch on
    the wrist leads it along a path and the base follows under it."""
    cfg = coupled(load_robot_config(), spec)
    errors = plant_errors.load(os.path.join(default_config_dir(), spec.get(
        "plant", "sim/paper_plant.yaml")))
    recenter = dataclasses.replace(cfg.recenter, **spec.get("recenter", {}))
    sim = build_team(cfg, None, errors, recenter=recenter)
    sim.taps.extend(TAPS)
    rec = Recorder(sim)
    reason = start_float(sim, rec, spec.get("startup_timeout", 4.0), Mode.GRAVITY_COMP)
    out = {}  # type: Metrics
    if not reason:
        run_for(sim, rec, spec.get("settle", 0.2))
        rec.set_reference()
        w = spec["walk"]
        T = duration if duration is not None else w["duration"]
        touch = PathTracker(sim.t + 0.01, T, w["displacement"], (0.0, 0.0, 0.0), w["kp"],
                            w["kd"], w["max_force"], release=sim.t + 0.01 + T + w["settle"],
                            axes=(0, 1))
        sim.physics.humans[:] = [touch]
        peak = [0.0]
        r = sim.physics.robots[0]
        start_wrist, start_base = list(sim.physics.body.p), (r.x, r.y)
        offsets = []

        def watch(s: TeamSim) -> None:
            peak[0] = max(peak[0], math.sqrt(sum(f * f for f in touch.last_force)))

        rec.track_forces = True
        end = touch.release
        while sim.t < end - 1e-9:
            sim.control_step(watch)
            rec.sample(sim)
            home = sim.links[0].home
            offsets.append(math.hypot(r.wrist[0] - home[0], r.wrist[1] - home[1]))
        rec.track_forces = False
        p = sim.physics.body.p
        out.update({
            "touch_force_peak_N": peak[0],
            "wrist_travel_m": math.hypot(p[0] - start_wrist[0], p[1] - start_wrist[1]),
            "base_travel_m": [math.hypot(r.x - start_base[0], r.y - start_base[1])],
            "wrist_offset_peak_m": max(offsets),
            "wrist_offset_final_m": offsets[-1],
        })
    m = rec.metrics()
    m.update(out)
    m.update({"refused": bool(reason), "reason": reason})
    c = spec.get("claims", {})
    m["claims"] = {
        "gravity_comp": not reason,
        "light_touch": not reason and m["touch_force_peak_N"] < c.get("touch_N", 1.0),
        "wrist_moved": not reason and m["wrist_travel_m"] >= c.get("travel_m", 1.0) - 0.02,
        "base_followed": not reason and m["base_travel_m"][0] >= c.get("travel_m", 1.0) - 0.05
        and m["wrist_offset_final_m"] < c.get("final_offset_m", 0.02),
        "no_boundary_contacts": m["boundary_contacts"] == 0,
        "no_saturation": m["saturation_events"] == 0,
    }
    return m
