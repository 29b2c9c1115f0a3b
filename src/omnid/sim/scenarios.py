"""Named team-simulation scenarios (config/scenarios/NAME.yaml) and their metrics.

``run_scenario(name, duration=None, robots=None, payload=None) -> dict``:
- name: a key of ``SCENARIOS`` (the YAML file config/scenarios/NAME.yaml gives its numbers);
- duration (s): the length of the scenario's main phase (pvc_float: the quiet
  float period; single_overload: how long the mass is watched after the refusal; deadband: the
  time allowed per push), default the YAML's;
- robots: how many Omnids (the first grasps of the payload file), default one per grasp;
- payload: a payload file path instead of the YAML's.

Every result has the common metrics (omnid.sim.batch.Recorder.metrics): payload_drift_m,
payload_tilt_deg, human_force_peak_N, inertial_force_peak_N, support_force_N (per robot mean
vertical force on the payload, N), max_joint_torque_Nm, boundary_contacts, brake_events,
saturation_events, real_time_factor, virtual_time_s; plus ``scenario``, ``refused``, ``reason``,
``claims`` (each claim of the scenario -> bool) and scenario-specific keys.
"""
import copy
import dataclasses
import math
import os
import re
from typing import Any, Callable, Dict, List, Optional, Tuple

import numpy as np

from omnid.config import default_config_dir, load_payload, load_robot_config, payload_from_dict
from omnid.control.arm_controller import Mode
from omnid.control.types import ArmMode
from omnid.model.manipulability import grasp_force_rank
from omnid.model.mecanum import wrap_angle
from omnid.sim import plant_errors
from omnid.sim.batch import Recorder, ScenarioError, build_team, tilt_deg
from omnid.sim.humans import PathTracker, RampPush, SteadyPush
from omnid.sim.team import TeamSim


def scenario_file(name: str) -> str:
    return os.path.join(default_config_dir(), "scenarios", name + ".yaml")


def load_spec(name: str) -> dict:
    from omnid.yamlfile import read
    spec = read(scenario_file(name))
    if not isinstance(spec, dict):
        raise ScenarioError("%s: expected a mapping, got %r" % (scenario_file(name), spec))
    return spec


def _payload(spec: dict, override: Optional[str]):
    if override is not None:
        return load_payload(override)
    p = spec["payload"]
    if isinstance(p, dict):
        return payload_from_dict(p, source="scenario %s" % spec.get("name", "?"))
    return load_payload(os.path.join(default_config_dir(), p))


_TAPS = []  # type: List[Callable[[TeamSim], None]]
"""Taps attached to every team built while a scenario runs (run_scenario's ``bag``)."""


def _setup(spec: dict, payload_path: Optional[str], robots: Optional[int], stand: bool = False,
           preload: bool = True, case: Optional[Tuple[Any, Any]] = None):
    """The scenario's team: its payload file (or ``payload_path``) on its plant profile, or
    ``case``'s (payload, plant errors)."""
    cfg = _coupled(load_robot_config(), spec)
    if case is not None:
        payload, errors = case
    else:
        errors = plant_errors.load(os.path.join(default_config_dir(), spec.get(
            "plant", "sim/paper_plant.yaml")))
        payload = _payload(spec, payload_path)
    recenter = dataclasses.replace(cfg.recenter, **spec.get("recenter", {}))
    sim = build_team(cfg, payload, errors, robots, preload=preload, stand=stand,
                     recenter=recenter)
    _lossy(sim, spec.get("reply_loss"))
    sim.taps.extend(_TAPS)
    return sim


def _lossy(sim: TeamSim, loss: Optional[dict]) -> None:
    """The spec's ``reply_loss: {robot: i, fraction: f, seed: s}`` (a variant's key, none
    shipped): robot i's Delta link loses each tick's reply with probability f, seeded, and the
    tick runs as the driver's poller runs a missed one (omnid.sim.team.RobotLink._missed)."""
    if not loss:
        return
    import random
    if not isinstance(loss, dict) or set(loss) - {"robot", "fraction", "seed"}:
        raise ScenarioError("reply_loss: expected {robot, fraction, seed}, got %r" % (loss,))
    i, f = loss.get("robot", 0), loss.get("fraction")
    if not isinstance(i, int) or not 0 <= i < len(sim.links) or not isinstance(
            f, (int, float)) or not 0.0 <= f < 1.0:
        raise ScenarioError("reply_loss: expected a robot index < %d and a fraction in [0, 1), "
                            "got %r" % (len(sim.links), loss))
    sim.links[i].reply_loss = float(f)
    sim.links[i].reply_loss_rng = random.Random(int(loss.get("seed", 1)))


def _coupled(cfg, spec: dict):
    """``cfg`` with team coupling (stop.team, the launch's team:=true) when the scenario asks for
    it (``team: true``): one robot's stop then holds all."""
    if spec.get("team", False):
        cfg = dataclasses.replace(cfg, stop=dataclasses.replace(cfg.stop, team=True))
    return cfg


def _running(sim: TeamSim, mode: Mode) -> bool:
    return all(l.controller.mode is mode and l.controller.running and l.last_command is not None
               and l.last_command.mode is ArmMode.TORQUE for l in sim.links)


def _start_float(sim: TeamSim, rec: Recorder, timeout: float, mode: Mode = Mode.FLOAT) -> str:
    """Request ``mode`` and run until every robot runs it (its start-up done, torque commands
    flowing); '' or the first refusal/reason."""
    sim.control_step(None)
    rec.sample(sim)
    refusals = [r for r in sim.request(mode) if r]  # (its tick: the drivers apply it)
    rec.sample(sim)
    if refusals:
        return refusals[0]
    end = sim.t + timeout
    while sim.t < end:
        sim.control_step(None)
        rec.sample(sim)
        if _running(sim, mode):
            return ""
        for l in sim.links:
            if l.controller.mode is not mode:
                return l.controller.reason or "left %s" % mode.value
    return "%s start-up did not finish within %.1f s" % (mode.value, timeout)


def _supports(m: Dict[str, object], least: float = 0.2) -> bool:
    """No robot's support fell below ``least`` of its static share while the payload was held."""
    mins = m["support_share_min"]
    return all(v is not None and v >= least for v in mins)  # type: ignore[union-attr]


def _run(sim: TeamSim, rec: Recorder, duration: float) -> None:
    end = sim.t + duration
    while sim.t < end - 1e-9:
        sim.control_step(None)
        rec.sample(sim)


RELEASE_BOUNDS = {"release_drift_m": 0.005, "release_yaw_deg": 0.5, "release_tilt_deg": 0.5,
                  "release_speed_m_s": 1e-4}
"""Issue 16's hands-off check (from 1 s to 10 s after the release: drift m, yaw deg, tilt deg,
mean speed over the last 5 s m/s), each below its bound, and every robot still floating."""


HANDS_OFF_MIN = 6.0
"""s: the shortest hands-off watch (its checks run from 1 s on, its speed over the last 5 s)."""

def _hands_off(sim: TeamSim, rec: Recorder, seconds: float,
               on_tick: Optional[Callable[[TeamSim], None]] = None) -> Dict[str, object]:
    """Nobody touches the payload for ``seconds`` s after the last hand let go: from 1 s on,
    its drift (m), yaw (deg), tilt (deg), mean speed over the last 5 s (m/s), and whether every
    robot still floats at the end (issue 16's release checks)."""
    if not seconds >= HANDS_OFF_MIN:
        raise ScenarioError("hands off: expected at least %g s, got %r" % (HANDS_OFF_MIN, seconds))
    b = sim.physics.body
    t0 = sim.t
    track = []
    while sim.t < t0 + seconds - 1e-9:
        sim.control_step(None)
        rec.sample(sim)
        if on_tick is not None:
            on_tick(sim)
        if sim.t >= t0 + 1.0:
            track.append((sim.t, list(b.p), math.atan2(b.R[1][0], b.R[0][0]),
                          [list(r) for r in b.R]))
    last = [x for x in track if x[0] >= track[-1][0] - 5.0]
    return {"release_drift_m": max(math.dist(p, track[0][1]) for _, p, _, _ in track),
            "release_yaw_deg": max(abs(math.degrees(wrap_angle(h - track[0][2])))
                                   for _, _, h, _ in track),
            "release_tilt_deg": max(tilt_deg(R, track[0][3]) for _, _, _, R in track),
            "release_speed_m_s": math.dist(last[-1][1], last[0][1]) / max(
                last[-1][0] - last[0][0], 1e-9),
            "release_floats": all(l.controller.mode is Mode.FLOAT for l in sim.links)}


REST_SPEED = 0.002
"""m/s: a payload slower than this vertically is at rest (issue 16: within 1 s of a shove)."""


def vertical_shove(sim: TeamSim, rec: Recorder, force: float, duration: float = 0.5,
                   watch: float = 10.0) -> Dict[str, object]:
    """A hand shoves the floating payload's COM vertically with ``force`` N (up > 0) for
    ``duration`` s and lets go; ``watch`` s hands off.  Heights in m from where the shove began:
    at the release, the lowest after it; ``rest_after_s`` (s after the release from which the
    vertical speed stays under REST_SPEED; None if never), ``support_min_mg`` (the team's summed
    vertical force on the payload over its weight, lowest while it descends after the release;
    None if it never does), the stops (``stopped``: the robots held, with the reason), for a
    stop the distance it travelled before (``detect_m``) and the team's vertical spring
    stiffness then (``k_team_n_m``, sum of K_zz of the wrists), so that a push pressing on the
    held springs for the rest of the shove sinks about detect + F / K; and _hands_off's checks."""
    from omnid.model.stiffness import wrist_stiffness
    b = sim.physics.body
    z0 = b.p[2]
    stop = {}  # type: Dict[str, float]

    def watch_stop(s: TeamSim) -> None:
        if not stop and any(l.controller.mode is Mode.HOLD for l in s.links):
            stop["detect_m"] = b.p[2] - z0
            stop["k_team_n_m"] = float(sum(
                wrist_stiffness(l.controller.kin.geometry, s.physics.k,
                                l.controller._snapshot.theta)[2][2] for l in s.links
                if l.controller._snapshot is not None))

    sim.physics.humans[:] = [SteadyPush(sim.t, duration, (0.0, 0.0, float(force)))]
    end = sim.t + duration
    while sim.t < end - 1e-9:
        sim.control_step(None)
        rec.sample(sim)
        watch_stop(sim)
    sim.physics.humans[:] = []
    released, t_rel = b.p[2] - z0, sim.t
    weight = sim.physics.payload_mass * sim.physics.g
    seen = {"low": released, "moving": t_rel, "support": math.inf}

    def after(s: TeamSim) -> None:
        watch_stop(s)
        seen["low"] = min(seen["low"], b.p[2] - z0)
        if abs(b.v[2]) >= REST_SPEED:
            seen["moving"] = s.t
        if b.v[2] <= -REST_SPEED:
            seen["support"] = min(seen["support"],
                                  sum(r.force[2] for r in s.physics.robots) / weight)

    out = _hands_off(sim, rec, watch, after)  # type: Dict[str, object]
    stops = [(i, l.controller.reason) for i, l in enumerate(sim.links)
             if l.controller.mode is not Mode.FLOAT]
    out.update({"force_n": float(force), "released_m": released, "lowest_m": seen["low"],
                "rest_after_s": (seen["moving"] - t_rel) if seen["moving"] < sim.t - 1.0 else None,
                "support_min_mg": seen["support"] if math.isfinite(seen["support"]) else None,
                "stopped": stops})
    out.update(stop)
    return out


def _path_action(sim: TeamSim, rec: Recorder, act: dict, hand: dict) -> None:
    """A hand moves the payload along one minimum-jerk path (``act``: displacement m and/or
    turn_deg about the world vertical or a rotation vector in deg, duration s; ``hand``: the PD's
    defaults, as float_carry's ``move``), holds the end point ``settle`` s and lets go."""
    get = lambda k, d=None: act.get(k, hand.get(k, d))  # noqa: E731
    turn = get("turn_deg", 0.0)
    turn = [math.radians(a) for a in turn] if isinstance(turn, (list, tuple)) \
        else math.radians(turn)
    t0 = sim.t + 0.01
    human = PathTracker(t0, get("duration"), get("displacement", (0.0, 0.0, 0.0)),
                        get("handle", (0.0, 0.0, 0.0)), get("kp", 150.0), get("kd", 40.0),
                        get("max_force", 40.0), release=t0 + get("duration") + get("settle", 1.0),
                        kr=get("kr", 0.0), dr=get("dr", 0.0), ff_mass=get("ff_mass", 0.0),
                        turn=turn)
    sim.physics.humans[:] = [human]
    _run(sim, rec, human.release - sim.t)
    sim.physics.humans[:] = []


def release_each(spec: dict, duration: Optional[float], robots: Optional[int],
                 payload: Optional[str]) -> Dict[str, object]:
    """Float; then each of ``actions`` in turn (a path: move, lift, turn, tilt; or a vertical
    ``shove`` of ``force`` N), after each the hands let go for ``hands_off`` s (the last for
    ``last_hands_off``, or ``duration``).  ``releases``: per action its name and the release checks
    (_hands_off's; for a shove vertical_shove's as well).  A stop ends the sequence.  Also a
    claim of no boundary contacts, unless the scenario allows them (``boundary_contacts_allowed``:
    table_float's 60 N shove down sinks the table into the band)."""
    sim = _setup(spec, payload, robots)
    rec = Recorder(sim)
    reason = _start_float(sim, rec, spec.get("startup_timeout", 4.0))
    releases = []  # type: List[Dict[str, object]]
    actions = spec.get("actions", [])
    if not reason:
        _run(sim, rec, spec.get("settle", 0.5))
        for i, act in enumerate(actions):
            last = i == len(actions) - 1
            watch = float(spec.get("hands_off", 10.0)) if not last else float(
                duration if duration is not None else spec.get("last_hands_off", 60.0))
            if "force" in act:
                r = vertical_shove(sim, rec, float(act["force"]), float(act.get("duration", 0.5)),
                                   watch)
            else:
                _path_action(sim, rec, act, spec.get("hand", {}))
                r = _hands_off(sim, rec, watch)
            r["action"], r["watched_s"] = act["name"], watch
            releases.append(r)
            if not r["release_floats"]:
                break
    m = rec.metrics()
    m.update({"refused": bool(reason), "reason": reason, "releases": releases})

    m["claims"] = {"floats": not reason,
                   "every_action": not reason and len(releases) == len(actions),
                   "stays_after_each": not reason and bool(releases) and all(map(_stays, releases))}
    if not spec.get("boundary_contacts_allowed", False):  # (a shove that reaches the band may)
        m["claims"]["no_boundary_contacts"] = m["boundary_contacts"] == 0
    return m


def random_payload(spec: dict, duration: Optional[float], robots: Optional[int],
                   payload: Optional[str]) -> Dict[str, object]:
    """The payload and plant profile of ``seed`` (omnid.sim.random_payload.draw) on one Omnid
    per grasp: the model's verdict (predicted), then the team's.  A feasible case floats, a hand
    guides it 0.3 m (a direction from the seed) turning it 10 deg and lets go, ``hands_off`` s
    (or ``duration``) with nobody touching it, then a 20 N shove up for 0.5 s and hands off
    again: each release's checks (release_each's).  A predicted refusal must be the team's, from
    the robot the model named."""
    from omnid.sim.random_payload import draw
    seed = int(spec.get("seed", 1))
    cfg = load_robot_config()
    case = draw(seed, cfg)
    p = case.payload
    cfg = _coupled(cfg, spec)
    recenter = dataclasses.replace(cfg.recenter, **spec.get("recenter", {}))
    sim = build_team(cfg, p, case.errors, None, recenter=recenter)
    sim.taps.extend(_TAPS)
    rec = Recorder(sim)
    reason = _start_float(sim, rec, spec.get("startup_timeout", 4.0))
    b = sim.physics.body
    body = p.bodies[0]
    watch = float(duration if duration is not None else spec.get("hands_off", 10.0))
    releases = []  # type: List[Dict[str, object]]
    runaway = ""
    if not reason:
        _run(sim, rec, spec.get("settle", 0.5))
        start = list(b.p)
        heading = float(np.random.RandomState(seed + 100).uniform(-math.pi, math.pi))
        izz = body.inertia[8]  # kg m^2 about the vertical
        # pvc_float's hand scaled to the payload, never softer than on the PVC (scaled down to
        # 43 N/m on 3.3 kg, it held the payload still only to 5 cm against the bases' drag)
        hand = {"kp": max(13.0 * body.mass, 200.0), "kd": max(6.0 * body.mass, 90.0),
                "max_force": 40.0, "ff_mass": body.mass, "kr": max(16.0 * izz, 100.0),
                "dr": max(6.5 * izz, 40.0), "settle": 1.0}
        _path_action(sim, rec, {"displacement": [0.3 * math.cos(heading),
                                                 0.3 * math.sin(heading), 0.0],
                                "turn_deg": 10.0, "duration": 3.0}, hand)
        left = list(b.p)
        r = _hands_off(sim, rec, watch)
        r.update({"action": "guide", "moved_m": math.dist(left, start)})
        releases.append(r)
        if r["release_floats"]:
            r = vertical_shove(sim, rec, 20.0, 0.5, watch)
            r["action"] = "shove_up_20N"
            releases.append(r)
        for r in releases:  # a runaway or a drop, without a stop, is the failure to catch
            if r["release_floats"] and (r["release_drift_m"] > 0.05 or  # type: ignore
                                        r["release_speed_m_s"] > 0.01):  # type: ignore
                runaway = "%s: a runaway after the release" % r["action"]
        if start[2] - b.p[2] > 0.02:
            runaway = runaway or "a drop: %.0f mm below the start" % (1e3 * (start[2] - b.p[2]))
    m = rec.metrics()
    pr = case.prediction
    named = any("omnid%d (grasp %d)" % (i + 1, i + 1) in reason for i in pr.over)
    m.update({"refused": bool(reason), "reason": reason, "seed": seed,
              "robots": len(p.grasps), "mass_kg": body.mass, "com_m": list(body.com),
              "shares_N": list(case.shares), "capacities_N": list(case.capacities),
              "predicted": "feasible" if pr.feasible else "refused: robot %d: %s" % (
                  pr.robot, pr.why), "redraws": case.redraws, "releases": releases,
              "runaway": runaway})
    m["claims"] = {
        "verdict_as_predicted": (not reason) if pr.feasible else (bool(reason) and named),
        "stays_after_each": (not pr.feasible) or (
            len(releases) == 2 and all(_stays(r) for r in releases)),
        "no_runaway_or_drop": not runaway}
    return m


_SPEED_STOP = re.compile(r"(stopped: omnid\d+ stopped: )?speed limit:")
"""A robot's own speed-limit stop, or (team coupling) another's, propagated to it."""


def _stays(r: Dict[str, object]) -> bool:
    """Issue 16's release checks on one release (release_each's).  The one exception: a shove
    the monitored speed turned into a stop (every robot that stopped, by the speed limit: its own
    or, with team coupling, another's) holds the payload, never 2 cm below where it began (up)
    or was let go (down), within 5 cm."""
    stops = r.get("stopped") or []
    if "force_n" in r and stops and all(_SPEED_STOP.match(why)  # type: ignore
                                        for _, why in stops):  # type: ignore
        floor = min(0.0, r["released_m"])  # type: ignore[type-var]
        return r["lowest_m"] > floor - 0.02 and r["release_drift_m"] < 0.05  # type: ignore
    ok = all(r[k] < bound for k, bound in RELEASE_BOUNDS.items()) and bool(r["release_floats"])
    if "force_n" in r:  # a shove: at rest within 1 s, never 2 cm below where it began (up)
        # or where it was let go (down), the support >= 0.9 m g while it descends
        floor = min(0.0, r["released_m"])  # type: ignore[type-var]
        ok = ok and r["rest_after_s"] is not None and r["rest_after_s"] < 1.0 \
            and r["lowest_m"] > floor - 0.02 \
            and (r["support_min_mg"] is None or r["support_min_mg"] >= 0.9)
    return ok


def float_carry(spec: dict, duration: Optional[float], robots: Optional[int],
                payload: Optional[str]) -> Dict[str, object]:
    """Float start-up; a quiet period (drift, tilt); a human moves the payload along a path."""
    sim = _setup(spec, payload, robots)
    rec = Recorder(sim)
    reason = _start_float(sim, rec, spec.get("startup_timeout", 4.0))
    out = {}  # type: Dict[str, object]
    if not reason:
        _run(sim, rec, spec.get("settle", 0.2))
        rec.set_reference()
        _run(sim, rec, duration if duration is not None else spec["quiet"])
        quiet = (rec.drift, rec.tilt)
        mv = spec["move"]
        segments = mv.get("segments") or [{}]
        b = sim.physics.body
        start, x0 = list(b.p), [b.R[0][0], b.R[1][0]]
        rec.track_forces = True
        for i, seg in enumerate(segments):  # one hand per segment, each from where the last left
            last = i == len(segments) - 1  # (the hand holds the end point after the last only)
            _path_action(sim, rec, dict(seg, settle=mv.get("settle", 1.0) if last else 0.0), mv)
        rec.track_forces = False
        sim.physics.humans[:] = []
        moved = [b.p[k] - start[k] for k in range(3)]
        if spec.get("hands_off"):
            out.update(_hands_off(sim, rec, float(spec["hands_off"])))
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
        "support_share": _supports(m),
        "no_boundary_contacts": m["boundary_contacts"] == 0,
        "no_saturation": m["saturation_events"] == 0,
    }
    if spec.get("hands_off") and not reason and c.get("stays_when_released", False):
        m["claims"]["stays_when_released"] = all(
            m[k] < bound for k, bound in RELEASE_BOUNDS.items()) and bool(m["release_floats"])
    return m


def quiet_float(spec: dict, duration: Optional[float], robots: Optional[int],
                payload: Optional[str]) -> Dict[str, object]:
    """Float start-up, then a quiet period with no human: drift, tilt, and each robot's support
    as a fraction of its capacity at its pose (the most it can add on top of holding itself)."""
    sim = _setup(spec, payload, robots)
    rec = Recorder(sim)
    reason = _start_float(sim, rec, spec.get("startup_timeout", 4.0))
    capacity = [l.controller._vertical_capacity() for l in sim.links]
    quiet = (0.0, 0.0)
    if not reason:
        _run(sim, rec, spec.get("settle", 0.2))
        rec.set_reference()
        _run(sim, rec, duration if duration is not None else spec["quiet"])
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
        "support_share": _supports(m),
        "no_boundary_contacts": m["boundary_contacts"] == 0,
        "no_saturation": m["saturation_events"] == 0,
    }
    return m


def overload(spec: dict, duration: Optional[float], robots: Optional[int],
             payload: Optional[str]) -> Dict[str, object]:
    """One Omnid asked to float a mass resting on a stand: the start-up must refuse."""
    sim = _setup(spec, payload, robots, stand=True, preload=False)
    rec = Recorder(sim)
    rec.set_reference()
    reason = _start_float(sim, rec, spec.get("startup_timeout", 4.0))
    _run(sim, rec, duration if duration is not None else spec.get("watch", 1.0))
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


def _breakaways(spec: dict, duration: Optional[float], robots: Optional[int],
                payload: Optional[str]):
    """The deadband run: float, settle, then each direction's ramped push; (recorder, start-up
    refusal, the breakaway force of each direction (N, None if it never moved))."""
    sim = _setup(spec, payload, robots)
    rec = Recorder(sim)
    reason = _start_float(sim, rec, spec.get("startup_timeout", 4.0))
    forces = []  # type: List[Optional[float]]
    if not reason:
        _run(sim, rec, spec.get("settle", 0.5))
        rec.set_reference()
        per_push = duration if duration is not None else spec.get("push_time", 3.0)
        for d in spec["directions"]:
            push = RampPush(sim.t + 0.01, d, spec.get("rate", 0.5), spec.get("threshold", 6e-4),
                            spec.get("max_force", 3.0))
            sim.physics.humans[:] = [push]
            _run(sim, rec, per_push)
            forces.append(push.breakaway_force)
            sim.physics.humans[:] = []
            _run(sim, rec, spec.get("rest", 0.5))
    return rec, reason, forces


def deadband(spec: dict, duration: Optional[float], robots: Optional[int],
             payload: Optional[str]) -> Dict[str, object]:
    """One Omnid floating a mass: ramped pushes in several directions find the breakaway force.
    (After the set-down the wrist's friction may keep part of the weight the springs took; the
    start-up reads the springs without it and the float under-supports by that part, which shows
    as a vertical asymmetry of the breakaway.)"""
    rec, reason, forces = _breakaways(spec, duration, robots, payload)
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
                 payload: Optional[str]) -> Dict[str, object]:
    """One Omnid, nothing on its wrist, gravity compensation with recentering: a light touch on
    the wrist leads it along a path and the base follows under it."""
    cfg = _coupled(load_robot_config(), spec)
    errors = plant_errors.load(os.path.join(default_config_dir(), spec.get(
        "plant", "sim/paper_plant.yaml")))
    recenter = dataclasses.replace(cfg.recenter, **spec.get("recenter", {}))
    sim = build_team(cfg, None, errors, recenter=recenter)
    sim.taps.extend(_TAPS)
    rec = Recorder(sim)
    reason = _start_float(sim, rec, spec.get("startup_timeout", 4.0), Mode.GRAVITY_COMP)
    out = {}  # type: Dict[str, object]
    if not reason:
        _run(sim, rec, spec.get("settle", 0.2))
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


def _assembly_com(sim: TeamSim) -> List[float]:
    """World COM (m) of the payload's bodies with the arms' moving masses lumped on."""
    bodies = sim.physics.bodies
    M = sum(b.mass for b in bodies)
    return [sum(b.mass * b.p[k] for b in bodies) / M for k in range(3)]


def _rotation_vector(R) -> List[float]:
    """The rotation vector (rad) of rotation matrix R (angles below pi)."""
    c = max(-1.0, min(1.0, (R[0][0] + R[1][1] + R[2][2] - 1.0) / 2.0))
    a = math.acos(c)
    v = [R[2][1] - R[1][2], R[0][2] - R[2][0], R[1][0] - R[0][1]]
    n = math.sqrt(sum(x * x for x in v))
    return [0.0, 0.0, 0.0] if n < 1e-12 else [a * x / n for x in v]


def _relative_rotation(R1, R0) -> List[float]:
    """Rotation vector (rad, world) of R1 R0^T."""
    return _rotation_vector([[sum(R1[r][k] * R0[c][k] for k in range(3)) for c in range(3)]
                             for r in range(3)])


def _moment_about(line_point, u, point, force) -> float:
    d = [point[k] - line_point[k] for k in range(3)]
    m = [d[1] * force[2] - d[2] * force[1], d[2] * force[0] - d[0] * force[2],
         d[0] * force[1] - d[1] * force[0]]
    return sum(m[k] * u[k] for k in range(3))


def articulated(spec: dict, duration: Optional[float], robots: Optional[int],
                payload: Optional[str]) -> Dict[str, object]:
    """Three Omnids in approximate float under the hinged two-panel payload, two humans (one hand
    per panel, gripping): each of the 7 payload dof moved in turn, then the fold that brings the
    three wrists into line, and a roll about that line which only the humans can drive."""
    from omnid.model.manipulability import payload_manipulability
    from omnid.sim.rigid import rodrigues
    sim = _setup(spec, payload, robots)
    ph = sim.physics
    rec = Recorder(sim)
    reason = _start_float(sim, rec, spec.get("startup_timeout", 4.0), Mode.APPROX_FLOAT)
    out = {}  # type: Dict[str, object]
    hands = spec["hands"]
    peaks = [0.0 for _ in hands]
    if not reason:
        _run(sim, rec, spec.get("settle", 0.2))
        rec.set_reference()
        rec.track_forces = True
        dofs = {}  # type: Dict[str, Dict[str, float]]

        def watch(s: TeamSim) -> None:
            for i, h in enumerate(ph.humans):
                peaks[i] = max(peaks[i], math.sqrt(sum(f * f for f in h.last_force)))

        def saturated() -> int:
            return sum(l.torque_limit_reports + l.controller.counter.support_scaled
                       + l.controller.counter.other_scaled for l in sim.links)

        for seg in spec["segments"]:
            name, T = seg["dof"], seg.get("duration", spec.get("duration", 2.5))
            sat0 = saturated()
            if duration is not None:
                T = duration
            com0 = _assembly_com(sim)
            R0s = [[list(r) for r in b.R] for b in ph.bodies]
            hinge0 = ph.hinges[0].angle(ph.bodies)
            wrists = [ph.bodies[r.body].point(r.grasp) for r in ph.robots]
            t0 = sim.t + 0.01
            humans = []
            for i, hand in enumerate(hands):
                b = ph.bodies[hand["body"]]
                h = b.point(hand["handle"])
                disp, rot = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
                centre = None
                if "move" in seg:
                    disp = list(seg["move"])
                elif "rotate_deg" in seg:
                    rot, centre = [math.radians(x) for x in seg["rotate_deg"]], com0
                elif "fold_to_deg" in seg:  # to an absolute hinge angle
                    if hand["body"] == ph.hinges[0].child:
                        fold = math.radians(_fold_target(seg, sim.payload)) - hinge0
                        ax = ph.bodies[ph.hinges[0].parent].R
                        a = ph.hinges[0].axis
                        rot = [fold * sum(ax[r][k] * a[k] for k in range(3)) for r in range(3)]
                        centre = ph.bodies[ph.hinges[0].parent].point(ph.hinges[0].point)
                elif "roll_about_wrists_deg" in seg:
                    a, c = wrists[0], wrists[1]
                    u = [c[k] - a[k] for k in range(3)]
                    n = math.sqrt(sum(x * x for x in u))
                    rot = [math.radians(seg["roll_about_wrists_deg"]) * x / n for x in u]
                    centre = a
                if centre is not None:
                    Rm = rodrigues(rot, 1.0)
                    d = [h[k] - centre[k] for k in range(3)]
                    disp = [sum(Rm[r][k] * d[k] for k in range(3)) - d[r] for r in range(3)]
                humans.append(PathTracker(
                    t0, T, disp, hand["handle"], hands[i].get("kp", 300.0),
                    hands[i].get("kd", 80.0), hands[i].get("max_force", 60.0),
                    release=t0 + T + seg.get("hold", 0.5), kr=hands[i].get("kr", 30.0),
                    dr=hands[i].get("dr", 8.0), max_torque=hands[i].get("max_torque", 10.0),
                    turn=rot, body=hand["body"]))
            ph.humans[:] = humans
            seg_peaks = list(peaks)
            peaks[:] = [0.0 for _ in hands]
            while sim.t < humans[0].release - 1e-9:
                sim.control_step(watch)
                rec.sample(sim)
            com1 = _assembly_com(sim)
            res = {"peak_force_N": max(peaks),
                   "moved_m": [com1[k] - com0[k] for k in range(3)],
                   "rotated_deg": [math.degrees(x) for x in
                                   _relative_rotation(ph.bodies[0].R, R0s[0])],
                   "hinge_deg": math.degrees(ph.hinges[0].angle(ph.bodies) - hinge0),
                   "hinge_angle_deg": math.degrees(ph.hinges[0].angle(ph.bodies)),
                   "saturation_events": saturated() - sat0}
            if "roll_about_wrists_deg" in seg:
                res["wrist_motion_m"] = max(
                    math.sqrt(sum((ph.bodies[r.body].point(r.grasp)[k] - w[k]) ** 2
                                  for k in range(3))) for r, w in zip(ph.robots, wrists))
            dofs[name] = res
            peaks[:] = [max(a, b) for a, b in zip(peaks, seg_peaks)]
            if name == "hinge":
                out["collinear"] = _collinear(sim, payload_manipulability)
        rec.track_forces = False
        ph.humans[:] = []
        out["dofs"] = dofs
    m = rec.metrics()
    m.update(out)
    m["human_force_peaks_N"] = peaks
    m.update({"refused": bool(reason), "reason": reason})
    c = spec.get("claims", {})
    ok = not reason and "dofs" in out
    dofs = out.get("dofs", {})

    def achieved(seg: dict) -> bool:
        r = dofs.get(seg["dof"])
        if r is None:
            return False
        frac = c.get("achieved", 0.8)
        if "move" in seg:
            want = seg["move"]
            k = max(range(3), key=lambda j: abs(want[j]))
            return r["moved_m"][k] / want[k] >= frac
        if "rotate_deg" in seg:
            want = seg["rotate_deg"]
            k = max(range(3), key=lambda j: abs(want[j]))
            return r["rotated_deg"][k] / want[k] >= frac
        if "fold_to_deg" in seg:
            want = _fold_target(seg, sim.payload)
            return abs(r["hinge_angle_deg"] - want) <= (1 - frac) * abs(want)
        return True

    col = out.get("collinear", {})
    m["claims"] = {
        "approx_float": not reason,
        "every_dof_moved": ok and all(achieved(seg) for seg in spec["segments"]),
        "human_force_under_20N": ok and max(peaks) < c.get("human_force_N", 20.0),
        "wrists_in_line": ok and bool(col) and col["line_distance_m"] < c.get("line_m", 0.01),
        "rank_drops_in_line": ok and bool(col) and col["force_rank"] < col["force_rank_nominal"]
        and col["rank"] < col["rank_nominal"],
        "line_torque_from_humans": ok and bool(col) and abs(col["robots_moment_Nm"])
        <= 1.1 * col["robots_moment_bound_Nm"] + 0.05
        and abs(col["humans_moment_Nm"] + col["gravity_moment_Nm"] + col["robots_moment_Nm"])
        < 0.1 * abs(col["gravity_moment_Nm"]) + 0.1,
        "support_share": _supports(m),
        "no_boundary_contacts": m["boundary_contacts"] == 0,
        "no_saturation": m["saturation_events"] == 0,
    }
    return m


def _fold_target(seg: dict, payload) -> float:
    """The hinge angle (deg) a fold segment asks for: a number, or ``collinear``: the smallest
    fold that brings the child's grasp onto the line through the parent's first two grasps."""
    if seg["fold_to_deg"] != "collinear":
        return float(seg["fold_to_deg"])
    h = payload.hinges[0]
    parent = [g.position for g in payload.grasps if g.body == h.parent][:2]
    child = [g.position for g in payload.grasps if g.body == h.child][0]
    (ax, ay, _), (bx, by, _) = parent
    ux, uy = bx - ax, by - ay
    dx, dy = child[0] - h.point[0], child[1] - h.point[1]

    def side(phi: float) -> float:  # signed distance (times |u|) of the folded grasp from the line
        c, s_ = math.cos(phi), math.sin(phi)
        px, py = h.point[0] + c * dx - s_ * dy, h.point[1] + s_ * dx + c * dy
        return ux * (py - ay) - uy * (px - ax)

    best = None
    for sign in (1.0, -1.0):  # bisect on each side of 0 for the first crossing
        lo, hi = 0.0, None
        for k in range(1, 181):
            if side(0.0) * side(sign * math.radians(k)) <= 0.0:
                hi = sign * math.radians(k)
                lo = sign * math.radians(k - 1)
                break
        if hi is None:
            continue
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if side(lo) * side(mid) <= 0.0:
                hi = mid
            else:
                lo = mid
        if best is None or abs(hi) < abs(best):
            best = hi
    if best is None:
        raise ValueError("fold_to_deg collinear: no fold brings the grasps into line")
    return math.degrees(best)


def _collinear(sim: TeamSim, payload_manipulability) -> Dict[str, object]:
    """The wrists' line after the fold: how far wrist 3 is off it, the moments about it (robots,
    humans, gravity; Nm) and the manipulability rank there and at the nominal pose."""
    ph = sim.physics
    w = [ph.bodies[r.body].point(r.grasp) for r in ph.robots]
    u = [w[1][k] - w[0][k] for k in range(3)]
    n = math.sqrt(sum(x * x for x in u))
    u = [x / n for x in u]
    d = [w[2][k] - w[0][k] for k in range(3)]
    along = sum(d[k] * u[k] for k in range(3))
    dist = math.sqrt(max(0.0, sum(x * x for x in d) - along * along))
    robots = sum(_moment_about(w[0], u, wi, r.force) for wi, r in zip(w, ph.robots))
    humans = 0.0
    for h in ph.humans:
        b = ph.bodies[h.body]
        humans += _moment_about(w[0], u, b.point(h.handle), h.last_force)
        humans += sum(h.last_torque[k] * u[k] for k in range(3))
    gravity = sum(_moment_about(w[0], u, b.point(com), (0.0, 0.0, -m * ph.g))
                  for b, (m, com) in zip(ph.bodies, ph.loads))
    pay = sim.payload
    hinges = pay.hinges
    grasps_now = []  # the grasps in a payload frame that follows body 0 (hinge angle folded in)
    R0 = ph.bodies[0].R
    o = ph.bodies[0].point((0.0, 0.0, 0.0))
    for wi in w:
        dd = [wi[k] - o[k] for k in range(3)]
        grasps_now.append([sum(R0[k][r] * dd[k] for k in range(3)) for r in range(3)])
    kw = dict(hinges=hinges, body_of_grasp=[g.body for g in pay.grasps],
              body_masses=[b.mass for b in pay.bodies], rtol=0.01)
    bodies_of = [g.body for g in pay.grasps]
    line = grasp_force_rank(grasps_now, hinges, bodies_of, rtol=0.01)
    nominal = grasp_force_rank([g.position for g in pay.grasps], hinges, bodies_of, rtol=0.01)
    return {"line_distance_m": dist, "robots_moment_Nm": robots, "humans_moment_Nm": humans,
            "gravity_moment_Nm": gravity,
            # what the robots' forces could add about the line: |f| times wrist 3's offset
            "robots_moment_bound_Nm": dist * math.sqrt(sum(x * x for x in ph.robots[2].force)),
            # rank counting singular values above 1 % of the largest (wrist 3 is mm off the
            # line, not exactly on it), and the smallest singular value relative to the largest
            "force_rank": line[0], "force_rank_nominal": nominal[0],
            "force_sigma_ratio": line[2], "force_sigma_ratio_nominal": nominal[2],
            "rank": payload_manipulability(grasps_now, **kw).rank,
            "rank_nominal": payload_manipulability([g.position for g in pay.grasps], **kw).rank}


def _calibration_case(spec: dict, payload: Optional[str]) -> Tuple[Any, Any]:
    """(payload file, plant profile) of a calibration run: the spec's (or ``payload``), or with
    ``seed`` a random payload (omnid.sim.random_payload.draw: 3-6 grasps, 3-30 kg) whose true
    COM is off its file's by up to ``com_offset_m`` (a seeded direction, 40-100 % of it),
    carried by the profile's robots (cycled past its four), each with the calibration its own
    routine gave: a payload nobody measured, on robots a lab has calibrated."""
    errors = plant_errors.load(os.path.join(default_config_dir(), spec.get(
        "plant", "sim/paper_plant.yaml")))
    seed = spec.get("seed")
    if seed is None:
        return _payload(spec, payload), errors
    from omnid.sim.random_payload import draw
    case = draw(int(seed), load_robot_config())
    rng = np.random.RandomState(int(seed) + 2000)
    d = rng.normal(size=3)
    d[2] *= 0.3  # (a payload's COM is off its drawing mostly sideways)
    d *= float(spec.get("com_offset_m", 0.05)) * rng.uniform(0.4, 1.0) / np.linalg.norm(d)
    return case.payload, dataclasses.replace(errors, com_error=tuple(float(v) for v in d))


def calibration_holds(spec: dict, duration: Optional[float], robots: Optional[int],
                      payload: Optional[str]) -> Dict[str, object]:
    """The payload calibration routine people run (omnid.team.payload_routine), with scripted
    people following its prompts: the payload set down (the robots hold, then start ``mode``,
    gravity_comp: each supports what it measured, no file's share to check, so a payload far
    off its file calibrates); then for each of ``tilts_deg`` the people turn the payload by that
    rotation vector (from where it is) while the robots run ``mode``, the robots hold when they
    say so, they let go, and once it is at rest (``hold`` s of stillness) the robots start
    ``mode`` again: its start-up, with its friction-cancelling stroke, at each orientation, each
    segment checked by the routine as it ends.  The recording is what ``omnid calibrate
    payload`` reads.  Metrics: the orientations reached, the routine's log, result and prompts,
    and the plant's true mass and COM to compare with; with ``seed`` (a random payload,
    _calibration_case) its file as ``payload_file``."""
    from omnid.sim.team import TICKS_PER_CONTROL
    from omnid.team import payload_routine as pr
    p, errors = _calibration_case(spec, payload)
    mode = Mode(spec.get("mode", "float"))
    sim = _setup(spec, payload, robots, case=(p, errors))
    extra = float(spec.get("extra_mass_kg", 0.0))  # the payload heavier than its file says
    if extra:  # at its COM (a tool left on it)
        sim.physics.add_mass(extra)
    rec = Recorder(sim)
    hand = dict(spec.get("hand", {}))
    if spec.get("seed") is not None:  # random_payload's hand, scaled to the payload
        body = p.bodies[0]
        izz = body.inertia[8]
        hand.update({"kp": max(13.0 * body.mass, 200.0), "kd": max(6.0 * body.mass, 90.0),
                     "ff_mass": body.mass, "kr": max(16.0 * izz, 100.0),
                     "dr": max(6.5 * izz, 40.0)})
    tilts = [tuple(float(a) for a in t) for t in spec.get("tilts_deg", ())]
    stages = [pr.DEFAULT_STAGES[0]] + [
        pr.Stage("turn %s" % pr.turn_text(t), t, "hold the payload, turn it by %s (a rotation "
                 "vector, world axes) and keep it there" % pr.turn_text(t)) if any(t) else
        pr.Stage("again", t, "leave the payload where it is, hands off") for t in tilts]
    n = len(sim.links)
    config = pr.RoutineConfig(mode=mode.value, still_window=float(spec.get("hold", 1.0)),
                              startup_timeout=float(spec.get("startup_timeout", 4.0)))
    routine = pr.build([l.cfg for l in sim.links], sim.payload, list(range(n)),
                       [errors.calibration(i) for i in range(n)], 100.0, config, stages)

    def observe(s: TeamSim) -> None:  # what each Delta node records of its tick
        tick = s.tick // TICKS_PER_CONTROL
        for i, l in enumerate(s.links):
            last, cmd = l.driver.last, l.last_command
            if last is not None and cmd is not None:
                routine.observe(i, pr.Observation(tick, bool(last.fresh), cmd.mode.value,
                                                  cmd.reason, l.controller.mode.value,
                                                  l.last_telemetry))
    sim.taps.append(observe)
    prompts = []  # type: List[str]

    def step() -> None:
        """One control tick, the routine's transition and the mode it asks for sent."""
        asked = routine.update(sim.t)
        if asked is not None:
            refusals = [r for r in sim.request(Mode(asked)) if r]
            if refusals:
                routine.refused(refusals[0])
        else:
            sim.control_step(None)
        rec.sample(sim)

    def run(seconds: float) -> None:
        end = sim.t + seconds
        while sim.t < end - 1e-9:
            step()

    def proceed() -> None:
        prompts.append(routine.prompt)
        routine.proceed()
        step()

    def until(states: Tuple[str, ...], on_start: Optional[Callable[[], None]] = None) -> None:
        """Run until the routine waits for the operator (bounded by its own timeouts)."""
        end = sim.t + config.still_timeout + config.startup_timeout + 2.0
        started = False
        while routine.state not in states and sim.t < end:
            step()
            if routine.state == "start" and not started:
                started = True
                if on_start is not None:
                    on_start()

    reached = []  # type: List[List[float]]
    touch = spec.get("touch")

    def orientation() -> None:
        R = sim.physics.body.R
        reached.append([math.degrees(math.atan2(R[2][1], R[2][2])),
                        math.degrees(-math.asin(max(-1.0, min(1.0, R[2][0]))))])
    waiting = ("wait", "let_go", "done", "aborted")
    run(0.05)  # the routine hears every robot before the first step
    k, touched = 0, False
    while routine.state == "wait" and k <= 2 * len(tilts) + 1:  # (each step may be asked again)
        st = routine.stages[routine.stage]
        touching = bool(touch) and not touched and touch.get("hold") == routine.stage - 1
        touched = touched or touching  # (once: the hand is not there when the step is redone)
        if routine.stage >= 1:
            run(spec.get("settle", 0.5))
        if st.turns:
            t0 = sim.t + 0.01
            turn = hand.get("duration", 2.0)
            human = PathTracker(t0, turn, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0),
                                hand.get("kp", 200.0), hand.get("kd", 90.0),
                                hand.get("max_force", 40.0),
                                release=t0 + turn + 0.3,
                                kr=hand.get("kr", 100.0), dr=hand.get("dr", 40.0),
                                ff_mass=hand.get("ff_mass", 0.0),
                                turn=[math.radians(a) for a in st.turn_deg])
            sim.physics.humans[:] = [human]
            run(t0 + turn + 0.1 - sim.t)
            proceed()  # the robots hold while the hands still hold it
            run(human.release - sim.t)
            sim.physics.humans[:] = []
        if routine.stage >= 1:  # the people look: is it at rest?
            run(spec.get("rest", 0.8))
        proceed()  # (let go) / (hands off: measure here)
        if touching and touch.get("during", "hold") == "hold":  # a hand pushes while it rests
            sim.physics.humans[:] = [RampPush(sim.t + touch.get("after", 0.6),
                                              touch.get("direction", (1.0, 0.0, 0.0)),
                                              rate=touch.get("rate", 20.0), threshold=1.0,
                                              max_force=touch.get("force_N", 10.0),
                                              handle=touch.get("handle", (0.0, 0.0, 0.0)))]

        def on_start() -> None:
            orientation()
            sim.physics.humans[:] = []
            if touching and touch.get("during") == "stroke":  # a hand resting on it throughout
                d = touch.get("direction", (1.0, 0.0, 0.0))
                sim.physics.humans[:] = [SteadyPush(sim.t + touch.get("after", 0.0), 10.0, [
                    touch.get("force_N", 10.0) * v / math.sqrt(sum(x * x for x in d))
                    for v in d], handle=touch.get("handle", (0.0, 0.0, 0.0)))]
        until(waiting, on_start)
        sim.physics.humans[:] = []
        if routine.state == "let_go":  # it did not come to rest: the people let go again
            proceed()
            until(waiting)
        k += 1
    if routine.state == "wait":  # a step left after every try: end with what is kept
        routine.end()
    step()  # the routine's last request (hold) sent
    run(spec.get("settle", 0.5))
    reason = routine.message if routine.state == "aborted" else ""
    if routine.state != "done" and not reason:
        reason = "the routine did not finish: %s" % routine.state
    m = rec.metrics()
    com = p.bodies[0].com
    e = errors.com_error if len(p.grasps) > 1 else (0.0, 0.0, 0.0)
    result = routine.result or {}
    m.update({"refused": bool(reason), "reason": reason, "orientations_deg": reached,
              "true_mass_kg": sum(b.mass for b in p.bodies) + extra,
              "true_com_m": [c + v for c, v in zip(com, e)],
              "file_com_m": list(com), "robots": len(p.grasps),
              "routine": {"state": routine.state, "log": list(routine.log), "prompts": prompts,
                          "rejected": list(routine.rejected),
                          "determined": bool(result.get("determined", False)),
                          "segments": len(routine.forces),
                          "result": {k: result[k] for k in (
                              "mass_kg", "mass_sigma_kg", "com_m", "com_sigma_m",
                              "com_observed", "segment_ticks") if k in result}}})
    if spec.get("seed") is not None:
        m["payload_file"] = _payload_dict(p)
    m["claims"] = {"held_every_orientation": not reason and len(reached) == len(tilts) + 1
                   and not routine.rejected}
    return m


def _payload_dict(p: Any) -> dict:
    """A one-body payload as its file's YAML tree (config/payloads/'s keys)."""
    b = p.bodies[0]
    return {"name": p.name, "mass": b.mass, "com": list(b.com), "inertia": list(b.inertia),
            "grasps": [{"position": list(g.position), "rpy": list(g.rpy)} for g in p.grasps]}


SCENARIOS = {
    "articulated": articulated,
    "walk_the_dog": walk_the_dog,
    "pvc_float": float_carry,
    "pvc_release": float_carry,
    "release_each": release_each,
    "table_float": release_each,
    "random_payload": random_payload,
    "four_robot_float": quiet_float,
    "single_overload": overload,
    "deadband": deadband,
    "payload_calibration": calibration_holds,
    "robot_calibration": None,  # omnid.sim.robot_calibration.run (see run_scenario)
}  # type: Dict[str, Optional[Callable[..., Dict[str, object]]]]


BARE_ARM = ("walk_the_dog", "robot_calibration")
"""The scenarios of one Omnid with nothing on its wrist: no payload file, one robot."""


MAX_DURATION = 3600.0
"""s: the longest scenario run (an hour of virtual time, about half an hour on this PC)."""


def check_arguments(name: str, duration: Optional[float], robots: Optional[int],
                    payload: Optional[str], spec: Optional[dict] = None) -> None:
    """ScenarioError (one line naming the argument) unless scenario ``name`` can run with these
    arguments; the payload file is loaded (ConfigError naming it when it cannot be)."""
    if duration is not None and not (isinstance(duration, (int, float)) and math.isfinite(duration)
                                     and 0 < duration <= MAX_DURATION):
        raise ScenarioError("--duration: expected seconds within (0, %g] of virtual time, got %r"
                            % (MAX_DURATION, duration))
    if robots is not None and not (isinstance(robots, int) and robots >= 1):
        raise ScenarioError("--robots: expected a whole number of robots, at least 1, got %r"
                            % (robots,))
    if name in BARE_ARM:
        if payload is not None:
            raise ScenarioError("--payload: %s runs one Omnid with nothing on its wrist; it takes "
                                "no payload file" % name)
        if robots not in (None, 1):
            raise ScenarioError("--robots: %s runs one Omnid, got %d" % (name, robots))
        if name == "robot_calibration" and duration is not None:
            raise ScenarioError("--duration: robot_calibration runs its routine to its end; it "
                                "takes no duration")
        return
    if name == "random_payload":
        for flag, value in (("--payload", payload), ("--robots", robots)):
            if value is not None:
                raise ScenarioError("%s: random_payload draws its payload and its robots from "
                                    "its seed (--seed); it takes no %s" % (flag, flag))
        seed = (spec or {}).get("seed", 1)
        if not (isinstance(seed, int) and not isinstance(seed, bool) and 0 <= seed < 2 ** 31):
            raise ScenarioError("--seed: expected a whole number in 0..2^31-1, got %r" % (seed,))
        if duration is not None and duration < HANDS_OFF_MIN:
            raise ScenarioError("--duration: random_payload watches each release from 1 s on "
                                "and its speed over the last 5 s: at least %g s, got %r"
                                % (HANDS_OFF_MIN, duration))
        return
    if SCENARIOS.get(name) is release_each and duration is not None \
            and duration < HANDS_OFF_MIN:
        raise ScenarioError("--duration: %s watches the last release from 1 s on and "
                            "its speed over the last 5 s: at least %g s, got %r"
                            % (name, HANDS_OFF_MIN, duration))
    p = _payload(spec if spec is not None else load_spec(name), payload)
    if robots is not None and robots > len(p.grasps):
        raise ScenarioError("--robots: %s's payload %s has %d grasps (one robot each), got %d"
                            % (name, p.name, len(p.grasps), robots))


def run_scenario(name: str, duration: Optional[float] = None, robots: Optional[int] = None,
                 payload: Optional[str] = None, bag: Optional[str] = None,
                 overrides: Optional[Dict[str, object]] = None) -> Dict[str, object]:
    """Run scenario ``name`` (see the module docstring) and return its metrics.  ``overrides``:
    top-level keys of its spec replaced (a test's variant; recorded in the bag's spec).

    bag: a path to record the session to (omnid.sim.bagtap): every control tick's raw telemetry,
    commands, joint states, wrist forces and the payload's ground truth, and the resolved
    scenario once.  The metrics then carry ``bag_records`` and ``bag_failures`` (0: nothing lost).
    """
    if name not in SCENARIOS:
        raise KeyError("unknown scenario %r; known: %s" % (name, ", ".join(sorted(SCENARIOS))))
    spec = load_spec(name)
    spec.update(overrides or {})
    check_arguments(name, duration, robots, payload, spec)
    if name == "robot_calibration":  # one arm and its own recorder (no team, no BagTap)
        from omnid.sim.robot_calibration import run
        return run(spec, bag)
    tap = None
    if bag is not None:
        import yaml
        from omnid.sim.bagtap import BagTap
        from omnid.config import default_robot_file
        from omnid.yamlfile import read
        robot_tree = read(default_robot_file())  # the robot tree the team is built from
        seeded = name in ("random_payload", "payload_calibration") and "seed" in spec
        if seeded:  # a random payload: one robot per grasp
            from omnid.sim.random_payload import draw
            n = robots or len(draw(int(spec["seed"]), load_robot_config()).payload.grasps)
        else:
            n = robots or (len(_payload(spec, payload).grasps)
                           if "payload" in spec or payload is not None else 1)
        cals = {}  # type: Dict[str, object]
        if not (seeded and name == "random_payload"):  # (its robots: a generated profile)
            # each robot's calibration, as its Delta node records it under its ~config
            profile = plant_errors.load(os.path.join(default_config_dir(), spec.get(
                "plant", "sim/paper_plant.yaml")))
            # (copies: a robot past the profile's four shares one's, and YAML would alias it)
            cals = {"omnid%d" % (i + 1): copy.deepcopy(profile.calibration(i)) for i in range(n)
                    if profile.calibration(i) is not None}
        tap = BagTap(bag, n, yaml.safe_dump({"scenario": name, "spec": spec,
                                              "robot": robot_tree, "calibrations": cals}))
        _TAPS.append(tap)
    try:
        m = SCENARIOS[name](spec, duration, robots, payload)  # type: ignore[misc]
    finally:
        if tap is not None:
            _TAPS.remove(tap)
            tap.close()
    if tap is not None:
        m["bag_records"] = sum(tap.bag.counts.values())
        m["bag_failures"] = sum(tap.bag.failures.values())
    m["scenario"] = name
    return m
