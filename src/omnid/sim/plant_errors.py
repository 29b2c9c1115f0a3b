"""Plant-error profiles: how the simulated truth differs from what the controllers are told.

A profile (config/sim/*.yaml) gives, per robot (cycled when a scenario has more robots):
- ``torque_bias`` (3,) Nm and ``torque_gain_error`` (3,) (fraction): the sensed spring torque is
  (1 + gain) tau_true + bias (up to +-2 % of the 9 Nm full scale = 0.18 Nm, and +-2 %);
- ``stiction`` N and ``coulomb`` N: the wrist friction deadband (0.3-1 N) and its sliding level;
- ``mass_scale`` (6,): factors on ArmMasses' fields in declaration order (+-5 %);
- ``wheel_slip`` (fraction): the chassis moves (1 - slip) times what its wheels roll, so wheel
  odometry over-reports its travel by that fraction (0-3 %; drawn from its own stream, seed + 1,
  so adding it left the other numbers of a seed unchanged);
- ``geometry`` (13,) m: the arm as built (omnid.sim.delta_chain.DeltaChain.build): per leg the
  base-joint radius, proximal and distal lengths and platform radius off the drawing, uniform
  within +-0.5 mm (assumption: machined and assembled parts, a half-millimetre tolerance), then
  the gimbal offset within +-1 mm (assumption: the gimbal's stack-up);
- ``gimbal_friction`` (3,) Nm: the gimbal bearings' Coulomb friction per axis (x, y, z), uniform
  in 0.005-0.03 Nm (assumption: sealed ball bearings of about 10 mm bore, 0.5-3 N mm each);
  both drawn from their own stream (seed + 2), so the earlier numbers of a seed are unchanged;
- ``encoder_zero`` (3,) rad: each proximal encoder's mount offset, uniform within +-0.2 deg
  (assumption: an encoder fitted to its shaft by hand), from its own stream (seed + 3): the
  firmware's readings are off by it until a calibration finds it;
and for the team: ``com_error`` (3,) m, the true payload COM minus the payload file's (|e| = 1 cm),
and ``base_lag`` s, the bases' first-order time constant.

A profile may have its robots' directories beside it, the layout of config/robots/:
``<profile>_robots/omnidN/calibration.yaml``, what ``omnid calibrate robot`` fitted from each
robot's own simulated routine (``omnid sim-calibrate`` writes them), with the serial number of
the emulated Delta it was measured on, and ``robot.yaml``, the emulated devices' serial numbers
(team_sim.launch's ``robots_dir``).  ``load`` reads them into ``calibrations``; the batch team's hosts then convert
their telemetry with them, never with the plant's truth.

``generate(seed)`` draws a profile from a fixed seed (numpy.random.RandomState, identical on
numpy 1.17 and later); ``load``/``save`` read and write the YAML.  The controllers never see these
numbers: they act only through the physics and the firmware's telemetry.
"""
import dataclasses
import math
import os
from dataclasses import dataclass
from typing import List, Optional, Tuple

import numpy as np
import yaml

from omnid.errors import OmnidError
from omnid.model.dynamics import ArmMasses
from omnid.sim.rigid import vec3
from omnid.yamlfile import read

FULL_SCALE = 9.0
"""Nm, the SEA's continuous torque, the full scale of the torque-sensing errors."""
MASS_FIELDS = ("proximal_mass", "proximal_com_fraction", "proximal_inertia", "distal_mass",
               "platform_mass", "gimbal_mass")


class PlantProfileError(OmnidError):
    """A plant profile file that cannot be read as one (naming the file)."""


@dataclass(frozen=True)
class RobotErrors:
    """One robot's errors (see the module docstring)."""

    torque_bias: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    torque_gain_error: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    stiction: float = 0.0
    coulomb: float = 0.0
    mass_scale: Tuple[float, ...] = (1.0,) * 6
    wheel_slip: float = 0.0
    geometry: Tuple[float, ...] = (0.0,) * 13
    gimbal_friction: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    encoder_zero: Tuple[float, float, float] = (0.0, 0.0, 0.0)

    def true_masses(self, nominal: ArmMasses) -> ArmMasses:
        """The arm's true masses: the nominal ones scaled (the COM fraction capped at 1)."""
        values = {}
        for name, s in zip(MASS_FIELDS, self.mass_scale):
            v = getattr(nominal, name) * s
            values[name] = min(v, 1.0) if name == "proximal_com_fraction" else v
        return ArmMasses(**values)


@dataclass(frozen=True)
class PlantErrors:
    """The team's errors: per-robot entries (cycled), the payload COM error (m), base lag (s)."""

    robots: Tuple[RobotErrors, ...] = (RobotErrors(),)
    com_error: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    base_lag: float = 0.1
    seed: int = -1
    calibrations: Tuple[Optional[dict], ...] = ()  # per robot, cycled: a calibration section

    def calibration(self, i: int) -> Optional[dict]:
        """Robot i's calibration section (a file omnid calibrate robot wrote), or None."""
        return self.calibrations[i % len(self.calibrations)] if self.calibrations else None

    def robot(self, i: int) -> RobotErrors:
        return self.robots[i % len(self.robots)]


def generate(seed: int = 2024, robots: int = 4, torque_fraction: float = 0.02,
             gain: float = 0.02, deadband: Tuple[float, float] = (0.3, 1.0),
             com_error: float = 0.01, mass_fraction: float = 0.05,
             base_lag: Tuple[float, float] = (0.08, 0.15),
             wheel_slip: Tuple[float, float] = (0.0, 0.03), length_tolerance: float = 0.0005,
             gimbal_tolerance: float = 0.001,
             gimbal_friction: Tuple[float, float] = (0.005, 0.03),
             encoder_zero: float = math.radians(0.2)) -> PlantErrors:
    """A profile drawn from ``seed``: biases uniform within +-torque_fraction * 9 Nm, gains within
    +-gain, stiction uniform in ``deadband`` (N) with coulomb 0.8 of it, mass scales within
    +-mass_fraction, the COM error a random direction of length ``com_error`` (m) kept within
    15 deg of horizontal, base lag uniform in ``base_lag`` (s)."""
    rng = np.random.RandomState(seed)
    out = []  # type: List[RobotErrors]
    for _ in range(robots):
        bias = rng.uniform(-1, 1, 3) * torque_fraction * FULL_SCALE
        g = rng.uniform(-1, 1, 3) * gain
        st = rng.uniform(*deadband)
        ms = 1.0 + rng.uniform(-1, 1, 6) * mass_fraction
        out.append(RobotErrors(vec3(round(float(v), 5) for v in bias),
                               vec3(round(float(v), 5) for v in g), round(float(st), 4),
                               round(0.8 * float(st), 4), tuple(round(float(v), 5) for v in ms)))
    slips = np.random.RandomState(seed + 1).uniform(*wheel_slip, robots)
    out = [dataclasses.replace(r, wheel_slip=round(float(sl), 4)) for r, sl in zip(out, slips)]
    built = np.random.RandomState(seed + 2)
    made = []
    for r in out:
        geo = list(built.uniform(-1, 1, 12) * length_tolerance) + \
            [float(built.uniform(-1, 1)) * gimbal_tolerance]
        gf = built.uniform(gimbal_friction[0], gimbal_friction[1], 3)
        made.append(dataclasses.replace(r, geometry=tuple(round(float(v), 7) for v in geo),
                                        gimbal_friction=vec3(round(float(v), 5) for v in gf)))
    zeros = np.random.RandomState(seed + 3).uniform(-1, 1, (robots, 3)) * encoder_zero
    out = [dataclasses.replace(r, encoder_zero=vec3(round(float(v), 7) for v in z))
           for r, z in zip(made, zeros)]
    az = rng.uniform(-math.pi, math.pi)
    el = rng.uniform(-1, 1) * math.radians(15.0)
    e = com_error * np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az),
                              math.sin(el)])
    return PlantErrors(tuple(out), vec3(round(float(v), 6) for v in e),
                       round(float(rng.uniform(*base_lag)), 4), seed)


def to_dict(errors: PlantErrors) -> dict:
    return {"seed": errors.seed, "com_error": list(errors.com_error), "base_lag": errors.base_lag,
            "robots": [{k: (list(v) if isinstance(v, tuple) else v)
                        for k, v in dataclasses.asdict(r).items()} for r in errors.robots]}


def from_dict(data: dict) -> PlantErrors:
    robots = tuple(RobotErrors(vec3(r["torque_bias"]), vec3(r["torque_gain_error"]),
                               float(r["stiction"]), float(r["coulomb"]), tuple(r["mass_scale"]),
                               float(r.get("wheel_slip", 0.0)),
                               tuple(float(v) for v in r.get("geometry", (0.0,) * 13)),
                               vec3(float(v) for v in r.get("gimbal_friction", (0.0,) * 3)),
                               vec3(float(v) for v in r.get("encoder_zero", (0.0,) * 3)))
                   for r in data["robots"])
    return PlantErrors(robots, vec3(data["com_error"]), float(data["base_lag"]),
                       int(data.get("seed", -1)))


def robots_dir(path: str) -> str:
    """The robots' directories of the profile at ``path`` (see the module docstring)."""
    return os.path.splitext(path)[0] + "_robots"


def calibration_path(path: str, i: int) -> str:
    """Where robot i's calibration of the profile at ``path`` lives (see the module docstring)."""
    return os.path.join(robots_dir(path), "omnid%d" % (i + 1), "calibration.yaml")


def load(path: str) -> PlantErrors:
    """Read a profile YAML (config/sim/paper_plant.yaml) and its robots' calibrations, if any."""
    data = read(path)
    try:
        errors = from_dict(data)
    except (KeyError, TypeError, ValueError, OverflowError, AttributeError) as e:
        raise PlantProfileError("%s: not a plant profile: %s %s" % (
            path, type(e).__name__, " ".join(str(e).split())[:120]))
    found = []  # type: List[Optional[dict]]
    for i in range(len(errors.robots)):
        p = calibration_path(path, i)
        if os.path.exists(p):
            found.append(read(p))
        else:
            found.append(None)
    if any(c is not None for c in found):
        errors = dataclasses.replace(errors, calibrations=tuple(found))
    return errors


def save(errors: PlantErrors, path: str) -> None:
    header = ("# Plant-error profile drawn by omnid.sim.plant_errors.generate(seed=%d): the truth the\n"
              "# simulated robots differ from their own model by.  SI units (Nm, N, m, s); gains and\n"
              "# mass scales are fractions.  Regenerate, do not hand-edit.\n" % errors.seed)
    with open(path, "w") as f:
        f.write(header)
        yaml.safe_dump(to_dict(errors), f, default_flow_style=None, sort_keys=False)
