"""Payloads nobody wrote a test for: a seeded generator of payload files and plant profiles, and
the model's prediction of each case's verdict.

``draw(seed)`` gives a ``Case``: a payload of 3-6 grasps (one robot each) 0.5-1.0 m from its
centre, at heights within +-5 cm, each wrist turned to any yaw; one rigid body of 3-30 kg whose
COM is anywhere over the grasps' hull (a random convex combination of their positions, pulled a
fifth of the way to their centroid so that no share is ~0) and within +-5 cm of their mean
height, with a slab's inertia; and a plant profile (plant_errors.generate's seed: the seed, plus 1000 per
redraw) with the ranges of
omnid.sim.plant_errors.generate (+-2 % force sensing, 0.3-1 N wrist stiction, +-5 % arm masses,
a 1 cm COM error, 0.08-0.15 s base lag, ...).

``predict(payload, cfg)`` is the verdict the model gives before anything runs: the statics
shares at the start pose (omnid.model.payload.payload_shares, level) against each arm's vertical
capacity at its start pose (the joint-torque limit less the arm's own weight, as ``omnid
shares`` at home; a grasp higher or lower than the first puts its wrist off home):

- refused, naming the robot: a singular grasp layout; a share ~0 (under 0.1 % of the weight:
  nothing for its start-up to weigh); a share more than ``MARGIN`` beyond the capacity (a share
  may be negative with more than three grasps: that arm holds the payload down, which it can);
- refused by the start-up's weight check: the share the plant's true COM (the file's plus the
  profile's 1 cm com_error) puts on a robot off the file's share by more than the check's bound
  (mass_tolerance x share + weight_sensing, + weight_indeterminate over three robots) plus
  WEIGHT_MARGIN;
- feasible: every share at least ``MARGIN`` N below the capacity (the float's working room: the
  plant's 1 cm COM error and +-5 % arm masses, the boundary's and the speed limit's forces) and
  every weight check WEIGHT_MARGIN inside its bound.

A draw with a share within MARGIN of its robot's capacity and none beyond it by more is neither:
the model cannot call it, and ``draw`` draws again from the same stream (``redraws`` counts them), so every seed has a
verdict the test can hold the team to.
"""
import math
from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np

from omnid.config import load_robot_config
from omnid.control.arm import ArmKinematics
from omnid.control.arm_controller import force_capacity
from omnid.model.delta import inverse_kinematics
from omnid.model.payload import Body, Grasp, Payload, ShareStatus, payload_shares
from omnid.sim import plant_errors
from omnid.sim.batch import truth_payload

MARGIN = 10.0
"""N below an arm's capacity that a share must stay for the model to call the case feasible."""

WEIGHT_MARGIN = 1.5
"""N either side of the start-up weight check's bound within which the model cannot call it:
the sensing's gains and biases, the arms' masses, the friction band the stroke measures."""

MAX_DRAWS = 50


@dataclass(frozen=True)
class Prediction:
    """feasible; robot (index: the first beyond its capacity by MARGIN) and why when refused;
    over: every robot that may refuse (its share beyond its capacity less MARGIN)."""

    feasible: bool
    robot: Optional[int] = None
    why: str = ""
    over: Tuple[int, ...] = ()  # every robot whose share is beyond its capacity less MARGIN


@dataclass(frozen=True)
class Case:
    seed: int
    payload: Payload
    errors: plant_errors.PlantErrors
    prediction: Prediction
    shares: tuple          # N, each robot's vertical share at the start pose
    capacities: tuple      # N, each arm's vertical capacity at its start pose
    redraws: int


def _draw_payload(rng: np.random.RandomState, seed: int) -> Payload:
    n = int(rng.randint(3, 7))
    # angles spread round the centre: n sectors, each grasp somewhere in the middle of its own
    base = rng.uniform(0.0, 2.0 * math.pi)
    angles = [base + 2.0 * math.pi * (k + rng.uniform(0.25, 0.75)) / n for k in range(n)]
    radii = rng.uniform(0.5, 1.0, n)
    heights = rng.uniform(-0.05, 0.05, n)
    yaws = rng.uniform(-math.pi, math.pi, n)
    pos = np.array([[r * math.cos(a), r * math.sin(a), h]
                    for r, a, h in zip(radii, angles, heights)])
    w = rng.dirichlet(np.ones(n))
    centroid = pos.mean(axis=0)
    com_xy = 0.8 * (w @ pos)[:2] + 0.2 * centroid[:2]
    com = (float(com_xy[0]), float(com_xy[1]), float(centroid[2] + rng.uniform(-0.05, 0.05)))
    mass = float(rng.uniform(3.0, 30.0))
    # a slab spanning the grasps, 5 cm thick: its inertia about the COM
    span = 2.0 * float(radii.max())
    a = b = span
    c = 0.05
    inertia = (mass * (b * b + c * c) / 12.0, 0.0, 0.0,
               0.0, mass * (a * a + c * c) / 12.0, 0.0,
               0.0, 0.0, mass * (a * a + b * b) / 12.0)
    grasps = tuple(Grasp((float(p[0]), float(p[1]), float(p[2])), 0, (0.0, 0.0, float(y)))
                   for p, y in zip(pos, yaws))
    return Payload("random_%d" % seed, (Body(mass, com, inertia),), grasps)


def capacity(cfg, dz: float = 0.0) -> float:
    """N: an arm's vertical capacity with its wrist ``dz`` m above home (the joint-torque limit
    less its own weight there: ArmController's check at the float's start-up)."""
    kin = ArmKinematics(cfg.delta, cfg.masses)
    theta = inverse_kinematics(cfg.delta, np.asarray(cfg.delta.home_position) + [0.0, 0.0, dz])
    snap = kin.evaluate(theta.tolist())
    return float(force_capacity(snap, kin.f_manip(snap), (0.0, 0.0, 1.0),
                                cfg.control.limits.torque_limit))


def capacities(payload: Payload, cfg) -> Tuple[float, ...]:
    """Each robot's capacity (N) at its start pose: the team is set up with the first grasp's
    wrist at home (omnid.sim.batch.build_team), so grasp i's wrist sits g_i.z - g_0.z above it."""
    z0 = payload.grasps[0].position[2]
    return tuple(capacity(cfg, g.position[2] - z0) for g in payload.grasps)


def predict(payload: Payload, cfg, errors: Optional[plant_errors.PlantErrors] = None
            ) -> Prediction:
    """The model's verdict for ``payload`` on robots of config ``cfg`` (module docstring), with
    the plant's COM error when ``errors`` are given; ``Prediction(False, None, 'undecided: ...')``
    when a share is within MARGIN of its robot's capacity, or a weight check within
    WEIGHT_MARGIN of its bound."""
    caps = capacities(payload, cfg)
    result = payload_shares(payload, np.eye(3))
    if result.status is ShareStatus.SINGULAR:
        return Prediction(False, 0, "singular grasp layout: %s" % result.message)
    shares = [float(f[2]) for f in result.forces]
    for i, s in enumerate(shares):
        if abs(s) < 1e-3 * result.weight:
            return Prediction(False, i, "share %.3f N ~0: nothing to weigh" % s)
    clear = [i for i, (s, cap) in enumerate(zip(shares, caps)) if s > cap + MARGIN]
    near = [i for i, (s, cap) in enumerate(zip(shares, caps)) if s > cap - MARGIN]
    if clear:  # refused for certain; the robots that may say so: every one near or over
        i = clear[0]
        return Prediction(False, i, "share %.1f N beyond its capacity of %.1f N"
                          % (shares[i], caps[i]), tuple(near))
    if near:  # (the plant's errors could tip it either way)
        i = near[0]
        return Prediction(False, None, "undecided: robot %d's share %.1f N within %.0f N of "
                          "its capacity %.1f N" % (i, shares[i], MARGIN, caps[i]))
    if errors is not None:  # the start-up's weight check: the load each robot really carries
        true = [float(f[2]) for f in payload_shares(truth_payload(payload, errors),
                                                    np.eye(3)).forces]
        c = cfg.control
        spread = c.weight_indeterminate if len(shares) > 3 else 0.0
        off = [abs(t - s) - (c.mass_tolerance * abs(s) + c.weight_sensing + spread)
               for t, s in zip(true, shares)]  # N past the bound (with no friction band)
        wrong = [i for i, d in enumerate(off) if d > -WEIGHT_MARGIN]
        if any(d > WEIGHT_MARGIN for d in off):
            i = next(i for i, d in enumerate(off) if d > WEIGHT_MARGIN)
            return Prediction(False, i, "carries %.1f N against its share of %.1f N: the plant's "
                              "COM error, beyond the weight check's bound by %.1f N"
                              % (true[i], shares[i], off[i]), tuple(wrong))
        if wrong:
            i = wrong[0]
            return Prediction(False, None, "undecided: robot %d's weight check within %.1f N of "
                              "its bound" % (i, WEIGHT_MARGIN))
    return Prediction(True)


def draw(seed: int, cfg=None) -> Case:
    """The case of ``seed`` (module docstring): identical on numpy 1.17 and later."""
    if cfg is None:
        cfg = load_robot_config()
    rng = np.random.RandomState(seed)
    for k in range(MAX_DRAWS):
        payload = _draw_payload(rng, seed)
        errors = plant_errors.generate(seed + 1000 * k, robots=len(payload.grasps))
        prediction = predict(payload, cfg, errors)
        if prediction.feasible or prediction.robot is not None:
            break
    else:  # (50 undecided draws in a row: not for these ranges)
        raise ValueError("seed %d: no decidable draw in %d" % (seed, MAX_DRAWS))
    shares = tuple(float(f[2]) for f in payload_shares(payload, np.eye(3)).forces)
    return Case(seed, payload, errors, prediction, shares, capacities(payload, cfg), k)
