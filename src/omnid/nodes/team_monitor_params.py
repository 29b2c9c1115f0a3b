"""team_monitor's private parameters, and the team they name, read once in ``main()``.

TeamMonitorParams holds the values as given; team_setup then reads the files they name (the
team file, the payload) and settles what depends on them: the payload's default is the team
file's, the robots' default its robots by grasp (or omnid1..N), and their number must be the
payload's grasps.  Every problem is a ParamError naming its key (the node's one fatal line).
Pure: no rospy, so it is tested on the repository's config files without a ROS master.
"""
import os
from dataclasses import dataclass
from typing import Any, List, NamedTuple, Optional, Tuple

from omnid.bag.topics import TopicError, check_robot
from omnid.config import ConfigError, Payload, default_config_dir, load_payload
from omnid.nodes.params import ParamError, is_flag, is_text, ros_param, within
from omnid.team.team_file import Team, load_team

DEFAULT_PAYLOAD = "payloads/pvc_pipes.yaml"
"""The payload without ~payload or a team file: the PVC assembly."""


def _payload_file(v: Any) -> bool:
    return v is None or (isinstance(v, str) and v != "")


def _namespace(v: Any) -> bool:
    try:
        check_robot(v)
    except TopicError:
        return False
    return True


def _namespaces(v: Any) -> bool:
    return v is None or (isinstance(v, list) and all(_namespace(r) for r in v))


@dataclass(frozen=True)
class TeamMonitorParams:
    """team_monitor's private parameters (its docstring's ``:ROS Parameters:`` block), besides
    the robot tree (config/omnid.yaml).  None: from the team file (team_setup)."""

    team_file: str = ros_param("", is_text, "a team file or ''",
                               "a team file (config/ when relative: teams/...), '' for none: "
                               "its robots by grasp and its payload are ~robots' and "
                               "~payload's defaults")
    world_frames: bool = ros_param(False, is_flag, "true or false",
                                   "true: publish the static world -> <robot>/odom from the team "
                                   "file's start poses; false: the simulator or an external "
                                   "localisation does")
    payload: Optional[str] = ros_param(None, _payload_file, "a payload file",
                                       "the payload file (config/ when relative); None: the "
                                       "team file's, else " + DEFAULT_PAYLOAD)
    robots: Optional[List[str]] = ros_param(
        None, _namespaces, "a list of robot namespaces (one per grasp)",
        "the robots' namespaces, one per grasp in grasp order; None: the team file's, else "
        "omnid1..N for the payload's N grasps")
    rate: float = ros_param(10.0, within(0.5, 100.0), "0.5..100 Hz",
                            "the rate of the team's view (Hz)")


class TeamSetup(NamedTuple):
    """What the parameters name: the team file (None without), the payload and its file, and
    the robots' namespaces in grasp order."""

    team: Optional[Team]
    payload: Payload
    payload_file: str
    robots: Tuple[str, ...]


def config_path(path: str) -> str:
    """``path``, config/-relative unless absolute."""
    return path if os.path.isabs(path) else os.path.join(default_config_dir(), path)


def team_setup(p: TeamMonitorParams, owner: str = "") -> TeamSetup:
    """The files ``p`` names, read and checked against each other: ParamError
    ``"<owner>: parameter ~<name>: <why>"`` on the first problem."""
    def bad(name: str, why: str) -> ParamError:
        return ParamError("%sparameter ~%s: %s" % (owner + ": " if owner else "", name, why))
    team = None  # type: Optional[Team]
    if p.team_file:
        try:
            team = load_team(config_path(p.team_file))
        except (ConfigError, OSError) as e:
            raise bad("team_file", str(e))
    if p.world_frames and team is None:
        raise bad("world_frames", "true needs ~team_file (the start poses)")
    path = p.payload if p.payload is not None else (
        team.payload if team is not None else DEFAULT_PAYLOAD)
    try:
        payload = load_payload(config_path(path))
    except (ConfigError, OSError) as e:
        raise bad("payload", str(e))
    n = len(payload.grasps)
    if team is not None:
        outside = [r.name for r in team.robots if r.grasp >= n]
        if outside:
            raise bad("team_file", "robot %s's grasp is not in %s (%d grasps)"
                      % (outside[0], path, n))
        if len(team.robots) != n:
            raise bad("team_file", "%d robots for the %d grasps of %s"
                      % (len(team.robots), n, path))
    robots = p.robots
    if robots is None:
        robots = [r.name for r in sorted(team.robots, key=lambda r: r.grasp)] \
            if team is not None else ["omnid%d" % (i + 1) for i in range(n)]
    elif len(robots) != n:
        raise bad("robots", "expected a list of %d robot namespaces (one per grasp), got %r"
                  % (n, robots))
    return TeamSetup(team, payload, path, tuple(robots))
