"""Issue 19, item 3: a team file names the robots, their grasps and where each base starts in
``world`` (team_monitor's world -> <robot>/odom on a real team); the shipped one puts each base
where the simulator starts it, and a bad key is one error naming it."""
import os

import pytest

from omnid.config import ConfigError, default_config_dir, load_payload, load_robot_config
from omnid.team.team_file import load_team, team_from_dict

TEAM = os.path.join(default_config_dir(), "teams", "pvc_team.yaml")


def test_the_pvc_team_starts_each_base_where_the_simulator_does():
    from omnid.sim import plant_errors
    from omnid.sim.batch import build_team
    team = load_team(TEAM)
    payload = load_payload(os.path.join(default_config_dir(), team.payload))
    assert sorted(r.grasp for r in team.robots) == list(range(len(payload.grasps)))
    sim = build_team(load_robot_config(), payload, plant_errors.load(
        os.path.join(default_config_dir(), "sim", "paper_plant.yaml")))
    for r, body in zip(sorted(team.robots, key=lambda r: r.grasp), sim.physics.robots):
        assert r.start == pytest.approx((body.x, body.y, body.yaw), abs=1e-3), r.name
    assert team.robot("omnid2").grasp == 1
    with pytest.raises(ConfigError, match="no robot 'omnid9' in the team"):
        team.robot("omnid9")


@pytest.mark.parametrize("data, key", [
    ({"robots": {"a": {"grasp": 0, "start": [0, 0, 0]}}}, "payload: expected a payload file"),
    ({"payload": "p.yaml", "robots": {}}, "robots: expected a mapping"),
    ({"payload": "p.yaml", "robots": {"a": {"grasp": -1, "start": [0, 0, 0]}}},
     "robots.a.grasp: expected a grasp index"),
    ({"payload": "p.yaml", "robots": {"a": {"grasp": 0, "start": [0, 0]}}},
     "robots.a.start: expected [x, y, yaw]"),
    ({"payload": "p.yaml", "robots": {"a": {"grasp": 0, "start": [0, float("nan"), 0]}}},
     "robots.a.start: expected [x, y, yaw]"),
    ({"payload": "p.yaml", "robots": {"a": {"grasp": 0, "start": [1e4, 0, 0]}}},
     "robots.a.start: expected within 100 m"),
    ({"payload": "p.yaml", "robots": {"a": {"grasp": 0, "start": [0, 0, 0], "yaw": 1}}},
     "unknown key robots.a.yaw"),
    ({"payload": "p.yaml", "robots": {"a": {"grasp": 0, "start": [0, 0, 0]},
                                      "b": {"grasp": 0, "start": [1, 0, 0]}}},
     "two robots hold grasp 0"),
    ({"payload": "p.yaml", "robots": {"a b": {"grasp": 0, "start": [0, 0, 0]}}},
     "robots: expected ROS names"),
    ({"payload": "p.yaml", "robots": {"a": {"grasp": 0, "start": [0, 0, 0]}}, "pose": 1},
     "unknown key pose"),
])
def test_a_bad_team_file_names_the_key(data, key):
    with pytest.raises(ConfigError) as e:
        team_from_dict(data, "t.yaml")
    assert key in str(e.value) and str(e.value).startswith("t.yaml: ")
