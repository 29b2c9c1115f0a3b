"""A team file (config/teams/): the robots of one team, each one's grasp in the payload file and
where its base starts in the team's ``world`` frame, for team_monitor's ``world ->
<robot>/odom`` transforms on a real team (launch/team.launch world_frames:=true; an external
localisation publishes them instead with world_frames:=false).

    payload: payloads/pvc_pipes.yaml        # config-relative or absolute
    robots:
      omnid1: {grasp: 0, start: [0.9, 0.0, 0.0]}   # x, y (m), yaw (rad), REP 103

Every key is checked; a bad one is a ConfigError naming it (the node's one fatal line).
"""
import math
from dataclasses import dataclass
from typing import Any, List, Tuple

from omnid import yamlfile
from omnid.bag.topics import TopicError, check_robot
from omnid.config import ConfigError

_EXTENT = 100.0  # m: a start pose farther from the world origin is a typing error


@dataclass(frozen=True)
class TeamRobot:
    name: str
    grasp: int
    start: Tuple[float, float, float]  # x, y (m), yaw (rad) of its odom frame in world


@dataclass(frozen=True)
class Team:
    payload: str
    robots: Tuple[TeamRobot, ...]

    def robot(self, name: str) -> TeamRobot:
        for r in self.robots:
            if r.name == name:
                return r
        raise ConfigError("no robot %r in the team (it has %s)" % (
            name, ", ".join(r.name for r in self.robots)))


def team_from_dict(data: Any, source: str = "<team>") -> Team:
    def bad(key: str, want: str, got: Any) -> ConfigError:
        return ConfigError("%s: %s: expected %s, got %r" % (source, key, want, got))
    if not isinstance(data, dict):
        raise bad("(top)", "a mapping with payload and robots", data)
    unknown = sorted(set(data) - {"payload", "robots"})
    if unknown:
        raise ConfigError("%s: unknown key %s (known: payload, robots)" % (source, unknown[0]))
    payload = data.get("payload")
    if not isinstance(payload, str) or not payload:
        raise bad("payload", "a payload file", payload)
    robots = data.get("robots")
    if not isinstance(robots, dict) or not robots:
        raise bad("robots", "a mapping of robot name -> {grasp, start}", robots)
    out = []  # type: List[TeamRobot]
    for name, r in robots.items():
        key = "robots.%s" % name
        try:
            check_robot(name)
        except TopicError:
            raise bad("robots", "ROS names (a letter, then letters, digits or _)", name)
        if not isinstance(r, dict):
            raise bad(key, "a mapping with grasp and start", r)
        extra = sorted(set(r) - {"grasp", "start"})
        if extra:
            raise ConfigError("%s: unknown key %s.%s (known: grasp, start)" % (source, key,
                                                                               extra[0]))
        grasp = r.get("grasp")
        if isinstance(grasp, bool) or not isinstance(grasp, int) or grasp < 0:
            raise bad(key + ".grasp", "a grasp index (an integer >= 0)", grasp)
        start = r.get("start")
        if not (isinstance(start, list) and len(start) == 3
                and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                        and math.isfinite(v) for v in start)):
            raise bad(key + ".start", "[x, y, yaw] (m, m, rad), finite numbers", start)
        if math.hypot(start[0], start[1]) > _EXTENT or abs(start[2]) > 2 * math.pi:
            raise bad(key + ".start", "within %.0f m of the origin and |yaw| <= 2 pi" % _EXTENT,
                      start)
        out.append(TeamRobot(name, grasp, (float(start[0]), float(start[1]), float(start[2]))))
    grasps = [r.grasp for r in out]
    if len(set(grasps)) != len(grasps):
        raise ConfigError("%s: robots: two robots hold grasp %d" % (
            source, next(g for g in grasps if grasps.count(g) > 1)))
    return Team(payload, tuple(out))


def load_team(path: str) -> Team:
    try:
        data = yamlfile.read(path)
    except yamlfile.YamlFileError as e:
        raise ConfigError(str(e))
    return team_from_dict(data, source=path)
