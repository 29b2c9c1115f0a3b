"""The payload calibration routine people run (omnid.team.payload_routine), scripted on the
simulated team."""
import dataclasses
import math
import os
from typing import Any, Callable, Dict, List, Optional, Tuple

import numpy as np

from omnid.config import default_config_dir, load_robot_config
from omnid.control.arm_controller import Mode
from omnid.scenarios.common import scenario_payload, setup_team
from omnid.sim import plant_errors
from omnid.sim.batch import Metrics, Recorder
from omnid.sim.humans import PathTracker, RampPush, SteadyPush
from omnid.sim.random_payload import draw
from omnid.sim.rigid import vec3
from omnid.sim.team import TICKS_PER_CONTROL, TeamSim
from omnid.team import payload_routine as pr


def calibration_case(spec: dict, payload: Optional[str]) -> Tuple[Any, Any]:
    """(payload file, plant profile) of a calibration run: the spec's (or ``payload``), or with
    ``seed`` a random payload (omnid.sim.random_payload.draw: 3-6 grasps, 3-30 kg) whose true
    COM is off its file's by up to ``com_offset_m`` (a seeded direction, 40-100 % of it),
    carried by the profile's robots (cycled past its four), each with the calibration its own
    routine gave: a payload nobody measured, on robots a lab has calibrated."""
    errors = plant_errors.load(os.path.join(default_config_dir(), spec.get(
        "plant", "sim/paper_plant.yaml")))
    seed = spec.get("seed")
    if seed is None:
        return scenario_payload(spec, payload), errors
    case = draw(int(seed), load_robot_config())
    rng = np.random.RandomState(int(seed) + 2000)
    d = rng.normal(size=3)
    d[2] *= 0.3  # (a payload's COM is off its drawing mostly sideways)
    d *= float(spec.get("com_offset_m", 0.05)) * rng.uniform(0.4, 1.0) / np.linalg.norm(d)
    return case.payload, dataclasses.replace(errors, com_error=vec3(float(v) for v in d))


def calibration_holds(spec: dict, duration: Optional[float], robots: Optional[int],
                      payload: Optional[str]) -> Metrics:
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
    calibration_case) its file as ``payload_file``."""
    p, errors = calibration_case(spec, payload)
    mode = Mode(spec.get("mode", "float"))
    sim = setup_team(spec, payload, robots, case=(p, errors))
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
    tilts = [vec3(float(a) for a in t) for t in spec.get("tilts_deg", ())]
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
    touch = spec.get("touch") or {}  # (a hand resting on the payload at one step, or none)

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
        m["payload_file"] = payload_dict(p)
    m["claims"] = {"held_every_orientation": not reason and len(reached) == len(tilts) + 1
                   and not routine.rejected}
    return m


def payload_dict(p: Any) -> dict:
    """A one-body payload as its file's YAML tree (config/payloads/'s keys)."""
    b = p.bodies[0]
    return {"name": p.name, "mass": b.mass, "com": list(b.com), "inertia": list(b.inertia),
            "grasps": [{"position": list(g.position), "rpy": list(g.rpy)} for g in p.grasps]}
