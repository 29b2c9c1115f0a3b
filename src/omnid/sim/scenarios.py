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
import dataclasses
import math
import os
from typing import Callable, Dict, List, Optional

from omnid.config import default_config_dir, load_payload, load_robot_config, payload_from_dict
from omnid.control.arm_controller import Mode
from omnid.control.types import ArmMode
from omnid.sim import plant_errors
from omnid.sim.batch import Recorder, build_team
from omnid.sim.humans import PathTracker, RampPush
from omnid.sim.team import TeamSim


def scenario_file(name: str) -> str:
    return os.path.join(default_config_dir(), "scenarios", name + ".yaml")


def load_spec(name: str) -> dict:
    import yaml
    with open(scenario_file(name)) as f:
        return yaml.safe_load(f)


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
           preload: bool = True):
    cfg = load_robot_config()
    errors = plant_errors.load(os.path.join(default_config_dir(), spec.get(
        "plant", "sim/paper_plant.yaml")))
    recenter = dataclasses.replace(cfg.recenter, **spec.get("recenter", {}))
    payload = _payload(spec, payload_path)
    sim = build_team(cfg, payload, errors, robots, preload=preload, stand=stand,
                     recenter=recenter)
    sim.taps.extend(_TAPS)
    return sim


def _running(sim: TeamSim, mode: Mode) -> bool:
    return all(l.controller.mode is mode and l.last_command is not None
               and l.last_command.mode is ArmMode.TORQUE for l in sim.links)


def _start_float(sim: TeamSim, rec: Recorder, timeout: float, mode: Mode = Mode.FLOAT) -> str:
    """Request ``mode`` and run until every robot runs it (its start-up done, torque commands
    flowing); '' or the first refusal/reason."""
    sim.control_step(None)
    rec.sample(sim)
    refusals = [r for r in sim.request(mode) if r]
    if refusals:
        return refusals[0]
    while sim.t < timeout:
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
            get = lambda k, d=None: seg.get(k, mv.get(k, d))  # noqa: E731
            last = i == len(segments) - 1
            t0 = sim.t + 0.01
            human = PathTracker(t0, get("duration"), get("displacement", (0.0, 0.0, 0.0)),
                                get("handle", (0.0, 0.0, 0.0)), get("kp", 150.0),
                                get("kd", 40.0), get("max_force", 40.0),
                                release=t0 + get("duration") + (mv.get("settle", 1.0) if last
                                                                 else 0.0),
                                kr=get("kr", 0.0), dr=get("dr", 0.0),
                                ff_mass=get("ff_mass", 0.0),
                                turn=math.radians(get("turn_deg", 0.0)))
            sim.physics.humans[:] = [human]
            _run(sim, rec, human.release - sim.t)
        rec.track_forces = False
        sim.physics.humans[:] = []
        moved = [b.p[k] - start[k] for k in range(3)]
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
        "human_force": not reason and m["human_force_peak_N"]
        <= 1.2 * m["inertial_force_peak_N"] + 3.0,
        "peak_speed": not reason and m["payload_speed_peak_m_s"] < c.get("peak_speed", 0.25),
        "support_share": _supports(m),
        "no_boundary_contacts": m["boundary_contacts"] == 0,
        "no_saturation": m["saturation_events"] == 0,
    }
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


def deadband(spec: dict, duration: Optional[float], robots: Optional[int],
             payload: Optional[str]) -> Dict[str, object]:
    """One Omnid floating a mass: ramped pushes in several directions find the breakaway force."""
    sim = _setup(spec, payload, robots)
    rec = Recorder(sim)
    reason = _start_float(sim, rec, spec.get("startup_timeout", 4.0))
    forces = []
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
    if payload is not None or robots not in (None, 1):
        raise ValueError("walk_the_dog: one Omnid and no payload (got robots=%r, payload=%r)"
                         % (robots, payload))
    cfg = load_robot_config()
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


SCENARIOS = {
    "walk_the_dog": walk_the_dog,
    "pvc_float": float_carry,
    "four_robot_float": quiet_float,
    "single_overload": overload,
    "deadband": deadband,
}  # type: Dict[str, Callable[..., Dict[str, object]]]


def run_scenario(name: str, duration: Optional[float] = None, robots: Optional[int] = None,
                 payload: Optional[str] = None, bag: Optional[str] = None) -> Dict[str, object]:
    """Run scenario ``name`` (see the module docstring) and return its metrics.

    bag: a path to record the session to (omnid.sim.bagtap): every control tick's raw telemetry,
    commands, joint states, wrist forces and the payload's ground truth, and the resolved
    scenario once.  The metrics then carry ``bag_records`` and ``bag_failures`` (0: nothing lost).
    """
    if name not in SCENARIOS:
        raise KeyError("unknown scenario %r; known: %s" % (name, ", ".join(sorted(SCENARIOS))))
    spec = load_spec(name)
    tap = None
    if bag is not None:
        import yaml
        from omnid.sim.bagtap import BagTap
        n = robots or len(_payload(spec, payload).grasps)
        tap = BagTap(bag, n, yaml.safe_dump({"scenario": name, "spec": spec}))
        _TAPS.append(tap)
    try:
        m = SCENARIOS[name](spec, duration, robots, payload)
    finally:
        if tap is not None:
            _TAPS.remove(tap)
            tap.close()
    if tap is not None:
        m["bag_records"] = sum(tap.bag.counts.values())
        m["bag_failures"] = sum(tap.bag.failures.values())
    m["scenario"] = name
    return m
