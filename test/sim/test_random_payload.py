"""Payloads nobody wrote a test for (issue 16 item 2): omnid.sim.random_payload draws a payload
file and a plant profile from a seed and predicts the verdict from the model; the batch team
must reach the same one.

What is checked here: the generator's ranges and determinism, and on a fixed list of 20 seeds
(18 predicted feasible, 2 refused) the float's start-up verdict: each feasible case floats on
every robot, each refused one is refused by a robot the model named.  What is not yet: the
guide and the release checks on every feasible case (``omnid sim --scenario random_payload
--seed N`` runs them and reports each release): measured, 15 of the 18 fail them (seeds 10,
11 and 20 pass; on 10 and 11 the 20 N shove of a 5-8 kg payload is a speed-limit stop that holds,
the one exception).  12 run away, 0.17-1.25 m and up to 48 deg (seeds 2 and 16 still floating):
after the guide on seeds 7, 8, 9 and 13 (bases starting up to 180 deg off their turned wrists
spin under the floating payload; started aligned, seeds 8 and 9 hold still), after the 20 N
shove up on seeds 1, 2, 3, 5, 6, 16, 17 and 19.  Seeds 12, 14 and 18 end in a guard's hold
within 14 mm.
"""
import math

import numpy as np
import pytest

from omnid.control.arm_controller import Mode
from omnid.sim import random_payload
from omnid.sim.batch import Recorder, build_team
from omnid.sim.scenarios import _start_float

SEEDS = list(range(1, 21))


@pytest.fixture(scope="module")
def cases():
    return {s: random_payload.draw(s) for s in SEEDS}


def test_the_generator_draws_within_its_ranges_and_the_same_every_time(cases):
    for seed, c in cases.items():
        p = c.payload
        n = len(p.grasps)
        assert 3 <= n <= 6 and len(c.errors.robots) == n
        body = p.bodies[0]
        assert 3.0 <= body.mass <= 30.0
        pos = np.array([g.position for g in p.grasps])
        assert all(0.5 - 1e-9 <= math.hypot(x, y) <= 1.0 + 1e-9 for x, y, _ in pos)
        assert np.all(np.abs(pos[:, 2]) <= 0.05)
        assert abs(body.com[2] - pos[:, 2].mean()) <= 0.05 + 1e-9
        # the COM over the hull: a convex combination, so on the inner side of every edge of the
        # grasps taken in angle order
        order = np.argsort(np.arctan2(pos[:, 1], pos[:, 0]))
        ring = pos[order, :2]
        for k in range(n):
            a, b = ring[k], ring[(k + 1) % n]
            cross = (b[0] - a[0]) * (body.com[1] - a[1]) - (b[1] - a[1]) * (body.com[0] - a[0])
            assert cross > 0, (seed, k)
        again = random_payload.draw(seed)
        assert again.payload == p and again.errors == c.errors and again.prediction == c.prediction
    assert len({c.payload.grasps[0].rpy[2] for c in cases.values()}) == len(cases)  # any yaw


def test_at_least_15_of_the_20_seeds_are_feasible_and_each_verdict_is_decided(cases):
    feasible = [s for s, c in cases.items() if c.prediction.feasible]
    assert len(feasible) >= 15, feasible
    assert sorted(set(SEEDS) - set(feasible)) == [4, 15]  # the README's "18 feasible"
    for c in cases.values():
        assert c.prediction.feasible or c.prediction.robot in c.prediction.over


@pytest.mark.parametrize("seed", SEEDS)
def test_the_team_reaches_the_verdict_the_model_predicts(cases, seed):
    from omnid.config import load_robot_config
    c = cases[seed]
    sim = build_team(load_robot_config(), c.payload, c.errors)
    reason = _start_float(sim, Recorder(sim), 4.0)
    if c.prediction.feasible:
        assert reason == "", reason
        assert all(l.controller.mode is Mode.FLOAT and l.controller.running for l in sim.links)
    else:  # refused by a robot the model named, with the share and the capacity in N
        assert reason.startswith("float refused: omnid"), reason
        assert any("omnid%d (grasp %d)" % (i + 1, i + 1) in reason for i in c.prediction.over)
        assert "beyond its capacity" in reason or " carries " in reason
        assert all(l.controller.mode is not Mode.FLOAT for l in sim.links
                   if l.controller.reason.startswith("float refused"))
