"""sim_node's private parameters, and the scenario's team they name, read once in ``main()``.

SimParams holds the values as given; sim_team then reads the scenario and settles what depends
on it: the robots' default is one per grasp of its payload, and no more than its grasps.  Every
problem is a ParamError naming its key (the node's one fatal line).  Pure: no rospy, so it is
tested on the repository's scenarios without a ROS master.
"""
from dataclasses import dataclass
from typing import Any, Optional, Tuple

from omnid.nodes.params import ParamError, is_number, priority, ros_param
from omnid.scenarios import SCENARIOS
from omnid.scenarios.common import load_spec, scenario_payload


def _count(v: Any) -> bool:
    return v is None or (isinstance(v, int) and not isinstance(v, bool))


@dataclass(frozen=True)
class SimParams:
    """sim_node's private parameters (its docstring's ``:ROS Parameters:`` block): no robot tree
    (the scenario's team is built on config/omnid.yaml, as the batch scenarios' is)."""

    scenario: str = ros_param("pvc_float", lambda v: isinstance(v, str) and v in SCENARIOS,
                              "one of " + ", ".join(sorted(SCENARIOS)),
                              "the scenario: its payload file and plant-error profile, and "
                              "its scripted human move")
    robots: Optional[int] = ros_param(None, _count, "1..N robots (the grasps of the payload)",
                                      "how many robots, 1..N for the N grasps of the "
                                      "scenario's payload; None: N")
    link_dir: str = ros_param("/tmp/omnid", lambda v: isinstance(v, str) and v != "",
                              "a directory",
                              "where the emulators' links go: <link_dir>/<robot>/delta, .../base")
    push_at: float = ros_param(-1.0, is_number, "a time in s (< 0: none)",
                               "s of sim time: the scenario's scripted human move starts "
                               "then; < 0: none")
    human_hold: float = ros_param(0.5, lambda v: is_number(v) and 0 < v <= 10, "s (0 < s <= 10)",
                                  "s each /human/wrench message is held for")
    rt_priority: int = ros_param(0, priority, "a SCHED_FIFO priority 1..99, or 0 for none",
                                 "the simulator loop's SCHED_FIFO priority (0: none)")


def sim_team(p: SimParams, owner: str = "") -> Tuple[dict, int]:
    """The scenario's spec and how many robots to simulate: ParamError
    ``"<owner>: parameter ~<name>: <why>"`` when the scenario has no payload, or ~robots is not
    within 1..its grasps."""
    def bad(name: str, why: str) -> ParamError:
        return ParamError("%sparameter ~%s: %s" % (owner + ": " if owner else "", name, why))
    spec = load_spec(p.scenario)
    if "payload" not in spec:
        raise bad("scenario", "%s has no payload to simulate a team with" % p.scenario)
    n_max = len(scenario_payload(spec, None).grasps)
    robots = n_max if p.robots is None else p.robots
    if not 1 <= robots <= n_max:
        raise bad("robots", "expected 1..%d robots (the grasps of the payload), got %r"
                  % (n_max, robots))
    return spec, robots
