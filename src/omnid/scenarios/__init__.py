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
import math
import os
from typing import Callable, Dict, Optional

import yaml

from omnid.config import default_config_dir, default_robot_file, load_robot_config
from omnid.scenarios.articulated import articulated
from omnid.scenarios.calibration import calibration_holds
from omnid.scenarios.carry import (
    deadband,
    float_carry,
    overload,
    quiet_float,
    random_payload,
    release_each,
    walk_the_dog,
)
from omnid.scenarios.common import HANDS_OFF_MIN, TAPS, load_spec, scenario_payload
from omnid.sim import plant_errors
from omnid.sim import robot_calibration as robot_routine
from omnid.sim.batch import Metrics, ScenarioError
from omnid.sim.random_payload import draw
from omnid.yamlfile import read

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
}  # type: Dict[str, Optional[Callable[..., Metrics]]]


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
        if robots is not None and robots != 1:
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
    p = scenario_payload(spec if spec is not None else load_spec(name), payload)
    if robots is not None and robots > len(p.grasps):
        raise ScenarioError("--robots: %s's payload %s has %d grasps (one robot each), got %d"
                            % (name, p.name, len(p.grasps), robots))


def run_scenario(name: str, duration: Optional[float] = None, robots: Optional[int] = None,
                 payload: Optional[str] = None, bag: Optional[str] = None,
                 overrides: Optional[Dict[str, object]] = None) -> Metrics:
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
        return robot_routine.run(spec, bag)
    tap = None
    if bag is not None:
        from omnid.sim.bagtap import BagTap  # (rosbags: only when recording)
        robot_tree = read(default_robot_file())  # the robot tree the team is built from
        seeded = name in ("random_payload", "payload_calibration") and "seed" in spec
        if seeded:  # a random payload: one robot per grasp
            n = robots or len(draw(int(spec["seed"]), load_robot_config()).payload.grasps)
        else:
            n = robots or (len(scenario_payload(spec, payload).grasps)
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
        TAPS.append(tap)
    try:
        run = SCENARIOS[name]
        assert run is not None  # (robot_calibration returned above)
        m = run(spec, duration, robots, payload)
    finally:
        if tap is not None:
            TAPS.remove(tap)
            tap.close()
    if tap is not None:
        m["bag_records"] = sum(tap.bag.counts.values())
        m["bag_failures"] = sum(tap.bag.failures.values())
    m["scenario"] = name
    return m
