"""delta_node's start-up, pure: its payload file read and checked against ``~grasp``, and the
resolved configuration it latches on ``~config`` (a replay converts with it).  No rospy: a bad
value is a ParamError naming its key, which the node makes its one fatal line."""
import os
from typing import Any, Dict, Optional, Tuple

import yaml

from omnid import yamlfile
from omnid.config import CALIBRATION_FILE, payload_from_dict
from omnid.errors import OmnidError
from omnid.model.payload import Payload
from omnid.nodes.delta_params import DeltaParams
from omnid.nodes.params import ParamError


def payload_path(payload: str, config_dir: str) -> str:
    """``~payload``'s file: as given when absolute, else under ``config_dir`` (config/)."""
    return payload if os.path.isabs(payload) else os.path.join(config_dir, payload)


def read_payload(p: DeltaParams, config_dir: str) -> Tuple[Optional[Payload], Any]:
    """``~payload``'s payload and the file's contents, (None, None) for none.  Read once: the
    contents go into ``~config``, so a replay uses the payload of the run, not today's file."""
    if not p.payload:
        return None, None
    path = payload_path(p.payload, config_dir)
    try:
        data = yamlfile.read(path)
        payload = payload_from_dict(data, source=path)
    except (OmnidError, OSError) as e:
        raise ParamError("parameter ~payload: %s" % e) from e
    if p.grasp >= len(payload.grasps):
        raise ParamError("parameter ~grasp: expected < %d (the grasps of %s), got %d"
                         % (len(payload.grasps), payload.name, p.grasp))
    return payload, data


def config_record(p: DeltaParams, payload_data: Any, params_tree: Any,
                  robot_dir: str) -> Dict[str, Any]:
    """What ``~config`` holds: the parameters, the payload file's contents and the private
    parameter tree (as YAML has it), with the calibration the node converts with (the robot
    directory's calibration.yaml when the tree has none): a recording replays with it."""
    tree = yaml.safe_load(yaml.safe_dump(params_tree))
    cal_path = os.path.join(robot_dir, CALIBRATION_FILE) if robot_dir else ""
    if "calibration" not in tree and cal_path and os.path.lexists(cal_path):
        tree["calibration"] = yamlfile.read(cal_path)
    return {"robot": p.robot, "port": p.port, "payload": p.payload, "payload_data": payload_data,
            "grasp": p.grasp, "mode": p.mode, "rate": p.rate, "config": tree}
