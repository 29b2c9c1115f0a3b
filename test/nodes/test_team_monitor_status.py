"""team_monitor's "team" status (omnid.nodes.team_monitor_status): led by the team's collaborative
mode, WARN for a view's warning or a robot missing from it, a robot's safety state unheard once
stale.  Pure: no ROS."""
import math

from omnid.driver.status import ERROR, OK, WARN
from omnid.nodes.team_monitor_status import SAFETY_STALE, advice_kinds, heard, team_diagnostic
from omnid.team.monitor import TeamView

ROBOTS = ("omnid1", "omnid2", "omnid3")
ALL_WELL = {r: (OK, "collaborative: every guard watching", True) for r in ROBOTS}


def view(robots=3, warnings=(), advice=(), residual=0.00123):
    return TeamView(robots=robots, position=(0.0, 0.0, 1.0), rotation=None, residual=residual,
                    rank=6, n_p=6, force_rank=6, collinearity=0.41234,
                    wrist_stiffness=(900.0, 910.0, 920.0), payload_stiffness=(2712.4, 301.6),
                    warnings=tuple(warnings), advice=tuple(advice))


def test_all_well_is_ok_with_the_rank_and_the_figures():
    level, message, values = team_diagnostic(view(), ROBOTS, ALL_WELL)
    assert level == OK
    assert message == "collaborative: 3 robots, every guard watching; 3 robots, rank 6 of 6"
    assert values == {"robots": 3, "rank": 6, "n_p": 6,
                      "collaborative": "collaborative: 3 robots, every guard watching",
                      "force_rank": 6, "collinearity": "0.4123", "pose_residual_m": "0.0012",
                      "payload_translational_stiffness": "2712",
                      "payload_rotational_stiffness": "302", "stiffness_advice": "-"}


def test_a_warning_or_a_robot_missing_from_the_view_warns():
    level, message, _ = team_diagnostic(view(warnings=["wrists collinear"]), ROBOTS, ALL_WELL)
    assert (level, message) == (
        WARN, "collaborative: 3 robots, every guard watching; wrists collinear")
    level, message, values = team_diagnostic(view(robots=2, residual=math.nan), ROBOTS,
                                             ALL_WELL)
    assert level == WARN and message.endswith("; 2 robots, rank 6 of 6")
    assert values["pose_residual_m"] == "-"


def test_the_collaborative_mode_leads_and_the_worse_level_wins():
    stopped = dict(ALL_WELL, omnid2=(ERROR, "not collaborative: stopped (estop)", False))
    level, message, _ = team_diagnostic(view(warnings=["w"]), ROBOTS, stopped)
    assert (level, message) == (ERROR, "not collaborative: omnid2 stopped (estop); w")
    unheard = {r: s for r, s in ALL_WELL.items() if r != "omnid3"}
    level, message, _ = team_diagnostic(view(), ROBOTS, unheard)
    assert (level, message) == (
        WARN, "collaborative status unknown: no safety status from omnid3")


def test_a_safety_state_older_than_stale_is_unheard():
    safety = {"omnid1": (OK, "fine", True, 100.0), "omnid2": (WARN, "slow", True, 97.5)}
    assert heard(safety, 100.0 + SAFETY_STALE) == {"omnid1": (OK, "fine", True)}
    assert heard(safety, 100.0) == {"omnid1": (OK, "fine", True),
                                    "omnid2": (WARN, "slow", True)}


def test_the_advice_is_said_by_kind_not_by_how_much():
    assert advice_kinds(["translational: 3100 N/m over 2500", "rotational: 400 over 350"]) == (
        "translational", "rotational")
    assert advice_kinds(["translational: 3200 N/m over 2500"]) == advice_kinds(
        ["translational: 3100 N/m over 2500"])
    _, _, values = team_diagnostic(view(advice=["a: 1", "b: 2"]), ROBOTS, ALL_WELL)
    assert values["stiffness_advice"] == "a: 1; b: 2"
