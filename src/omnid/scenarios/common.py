"""What every scenario shares: its spec (config/scenarios/NAME.yaml), the team it builds, the
float it starts, the hands-off watch after a release, a vertical shove, and the bag taps a run
records through."""
import dataclasses
import math
import os
import re
from typing import Any, Callable, Dict, List, Optional, Tuple

from omnid.config import default_config_dir, load_payload, load_robot_config, payload_from_dict
from omnid.control.arm_controller import Mode
from omnid.control.types import ArmMode
from omnid.model.mecanum import wrap_angle
from omnid.model.stiffness import wrist_stiffness
from omnid.sim import plant_errors
from omnid.sim.batch import Metrics, Recorder, ScenarioError, build_team, tilt_deg
from omnid.sim.humans import PathTracker, SteadyPush
from omnid.sim.team import TeamSim
from omnid.yamlfile import read


def scenario_file(name: str) -> str:
    return os.path.join(default_config_dir(), "scenarios", name + ".yaml")


def load_spec(name: str) -> dict:
    spec = read(scenario_file(name))
    if not isinstance(spec, dict):
        raise ScenarioError("%s: expected a mapping, got %r" % (scenario_file(name), spec))
    return spec


def scenario_payload(spec: dict, override: Optional[str]):
    if override is not None:
        return load_payload(override)
    p = spec["payload"]
    if isinstance(p, dict):
        return payload_from_dict(p, source="scenario %s" % spec.get("name", "?"))
    return load_payload(os.path.join(default_config_dir(), p))


TAPS = []  # type: List[Callable[[TeamSim], None]]
"""Taps attached to every team built while a scenario runs (run_scenario's ``bag``)."""


def setup_team(spec: dict, payload_path: Optional[str], robots: Optional[int], stand: bool = False,
           preload: bool = True, case: Optional[Tuple[Any, Any]] = None):
    """The scenario's team: its payload file (or ``payload_path``) on its plant profile, or
    ``case``'s (payload, plant errors)."""
    cfg = coupled(load_robot_config(), spec)
    if case is not None:
        payload, errors = case
    else:
        errors = plant_errors.load(os.path.join(default_config_dir(), spec.get(
            "plant", "sim/paper_plant.yaml")))
        payload = scenario_payload(spec, payload_path)
    recenter = dataclasses.replace(cfg.recenter, **spec.get("recenter", {}))
    sim = build_team(cfg, payload, errors, robots, preload=preload, stand=stand,
                     recenter=recenter)
    lossy(sim, spec.get("reply_loss"))
    sim.taps.extend(TAPS)
    return sim


def lossy(sim: TeamSim, loss: Optional[dict]) -> None:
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


def coupled(cfg, spec: dict):
    """``cfg`` with team coupling (stop.team, the launch's team:=true) when the scenario asks for
    it (``team: true``): one robot's stop then holds all."""
    if spec.get("team", False):
        cfg = dataclasses.replace(cfg, stop=dataclasses.replace(cfg.stop, team=True))
    return cfg


def running(sim: TeamSim, mode: Mode) -> bool:
    return all(l.controller.mode is mode and l.controller.running and l.last_command is not None
               and l.last_command.mode is ArmMode.TORQUE for l in sim.links)


def start_float(sim: TeamSim, rec: Recorder, timeout: float, mode: Mode = Mode.FLOAT) -> str:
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
        if running(sim, mode):
            return ""
        for l in sim.links:
            if l.controller.mode is not mode:
                return l.controller.reason or "left %s" % mode.value
    return "%s start-up did not finish within %.1f s" % (mode.value, timeout)


def supports(m: Metrics, least: float = 0.2) -> bool:
    """No robot's support fell below ``least`` of its static share while the payload was held."""
    mins = m["support_share_min"]
    return all(v is not None and v >= least for v in mins)


def run_for(sim: TeamSim, rec: Recorder, duration: float) -> None:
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

def hands_off(sim: TeamSim, rec: Recorder, seconds: float,
               on_tick: Optional[Callable[[TeamSim], None]] = None) -> Metrics:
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
                   watch: float = 10.0) -> Metrics:
    """A hand shoves the floating payload's COM vertically with ``force`` N (up > 0) for
    ``duration`` s and lets go; ``watch`` s hands off.  Heights in m from where the shove began:
    at the release, the lowest after it; ``rest_after_s`` (s after the release from which the
    vertical speed stays under REST_SPEED; None if never), ``support_min_mg`` (the team's summed
    vertical force on the payload over its weight, lowest while it descends after the release;
    None if it never does), the stops (``stopped``: the robots held, with the reason), for a
    stop the distance it travelled before (``detect_m``) and the team's vertical spring
    stiffness then (``k_team_n_m``, sum of K_zz of the wrists), so that a push pressing on the
    held springs for the rest of the shove sinks about detect + F / K; and hands_off's checks."""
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

    out = hands_off(sim, rec, watch, after)  # type: Metrics
    stops = [(i, l.controller.reason) for i, l in enumerate(sim.links)
             if l.controller.mode is not Mode.FLOAT]
    out.update({"force_n": float(force), "released_m": released, "lowest_m": seen["low"],
                "rest_after_s": (seen["moving"] - t_rel) if seen["moving"] < sim.t - 1.0 else None,
                "support_min_mg": seen["support"] if math.isfinite(seen["support"]) else None,
                "stopped": stops})
    out.update(stop)
    return out


def path_action(sim: TeamSim, rec: Recorder, act: dict, hand: dict) -> None:
    """A hand moves the payload along one minimum-jerk path (``act``: displacement m and/or
    turn_deg about the world vertical or a rotation vector in deg, duration s; ``hand``: the PD's
    defaults, as float_carry's ``move``), holds the end point ``settle`` s and lets go."""
    def get(k: str, d: Any = None) -> Any:  # (a spec's value: its kind is the spec's)
        return act.get(k, hand.get(k, d))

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
    run_for(sim, rec, human.release - sim.t)
    sim.physics.humans[:] = []


SPEED_STOP = re.compile(r"(stopped: omnid\d+ stopped: )?speed limit:")
"""A robot's own speed-limit stop, or (team coupling) another's, propagated to it."""


def stays(r: Metrics) -> bool:
    """Issue 16's release checks on one release (release_each's).  The one exception: a shove
    the monitored speed turned into a stop (every robot that stopped, by the speed limit: its own
    or, with team coupling, another's) holds the payload, never 2 cm below where it began (up)
    or was let go (down), within 5 cm."""
    stops = r.get("stopped") or []
    if "force_n" in r and stops and all(SPEED_STOP.match(why)
                                        for _, why in stops):
        floor = min(0.0, r["released_m"])
        return r["lowest_m"] > floor - 0.02 and r["release_drift_m"] < 0.05
    ok = all(r[k] < bound for k, bound in RELEASE_BOUNDS.items()) and bool(r["release_floats"])
    if "force_n" in r:  # a shove: at rest within 1 s, never 2 cm below where it began (up)
        # or where it was let go (down), the support >= 0.9 m g while it descends
        floor = min(0.0, r["released_m"])
        ok = ok and r["rest_after_s"] is not None and r["rest_after_s"] < 1.0 \
            and r["lowest_m"] > floor - 0.02 \
            and (r["support_min_mg"] is None or r["support_min_mg"] >= 0.9)
    return ok
