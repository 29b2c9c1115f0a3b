"""payload_calibration's inputs from the robots' messages: pure conversions (messages in, the
routine's inputs out; nothing is subscribed here).

Each robot's Delta node latches its configuration (``delta_node/config``, YAML); the routine is
built from those (routine_of).  Each control tick arrives as four records, one per topic of
RECORDS, in any order; TickJoiner joins them by tick into the routine's Observation.  Pure: no
rospy, so a test hands in plain objects with the messages' fields.
"""
from typing import Any, Dict, List, Optional, Sequence, Tuple

import yaml

from omnid.analysis.calibrate import CalibrationError
from omnid.analysis.replay import RecordedRobot, ReplayError, robot_setup, telemetry_of
from omnid.nodes.payload_calibration_params import LiveError, LiveOptions
from omnid.team import payload_routine as pr

RECORDS = ("delta/command", "delta/raw", "delta/link", "delta/state")
"""A tick's records (each robot's namespace): the command, the telemetry, the link, the state."""
PENDING = 100
"""Ticks a robot may have part of before the oldest are dropped (their other records lost)."""
KEPT = 50
"""The newest ticks kept when they are."""


def config_of(text: str) -> Optional[Dict[str, Any]]:
    """A Delta node's latched ``~config`` (YAML), or None when it is not a mapping."""
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError:
        return None
    return data if isinstance(data, dict) else None


def observation(command: Any, raw: Any, link: Any, state: Any) -> pr.Observation:
    """The routine's view of one tick from its four records (the tick is the command's)."""
    return pr.Observation(int(command.tick), bool(link.fresh), command.mode, command.reason,
                          state.mode, telemetry_of(raw))


class TickJoiner:
    """One robot's records, joined by tick: ``add`` returns the tick's Observation once its
    last record came, else None.  Ticks still missing a record are bounded (PENDING, KEPT)."""

    def __init__(self) -> None:
        self.parts = {}  # type: Dict[int, Dict[str, Any]]

    def add(self, relative: str, msg: Any) -> Optional[pr.Observation]:
        tick = int(msg.tick)
        got = self.parts.setdefault(tick, {})
        got[relative] = msg
        joined = None
        if len(got) == len(RECORDS):
            del self.parts[tick]
            joined = observation(*(got[r] for r in RECORDS))
        if len(self.parts) > PENDING:  # ticks whose other records never came (dropped)
            for t in sorted(self.parts)[:-KEPT]:
                del self.parts[t]
        return joined


def routine_of(options: LiveOptions, configs: Dict[str, Dict[str, Any]],
               config: pr.RoutineConfig) -> Tuple[pr.PayloadRoutine, float]:
    """The routine for ``options``' robots from their latched configurations (``configs``, by
    robot: the configuration, its calibration, grasp and rate), and the team's rate (Hz: the
    slowest robot's).  LiveError when a configuration does not load, the robots' grasps are not
    the payload's (each one once), or the routine refuses them."""
    cfgs, cals = [], []  # type: Tuple[List[Any], List[Any]]
    grasps, rates = [], []  # type: Tuple[List[int], List[float]]
    for i, name in enumerate(options.robots):
        robot = RecordedRobot(name)
        robot.config = configs[name]
        try:
            setup = robot_setup(robot, i, None)
        except ReplayError as e:
            raise LiveError(str(e))
        cfgs.append(setup.cfg)
        grasps.append(setup.grasp)
        cals.append((robot.config.get("config") or {}).get("calibration"))
        rates.append(float(robot.config.get("rate", 100.0)))
    payload = options.payload
    if any(not 0 <= g < len(payload.grasps) for g in grasps) or len(set(grasps)) != len(grasps):
        raise LiveError("the robots hold grasps %s; %s has %d" % (grasps, payload.name,
                                                                  len(payload.grasps)))
    try:
        routine = pr.build(cfgs, payload, grasps, cals, min(rates), config,
                           options.stages, options.robots)
    except CalibrationError as e:
        raise LiveError(str(e))
    return routine, min(rates)


def first_refusal(answers: Sequence[Any]) -> str:
    """The first robot's refusal among set_mode ``answers`` (omnid.nodes.team_mode.Answer), ''
    when every one accepted.  A start-up's own refusal is not one here: the routine sees it in
    the ticks and asks for the step again."""
    return next(("%s: %s" % (a.robot, a.reason) for a in answers
                 if not a.accepted and not a.started), "")
