"""What delta_node says: its console lines, as notes ((level, line) pairs, level "info" or
"warn"), and its services' refusals of a request it cannot even pass to the driver.  Pure: the
node logs and answers them (omnid.nodes.delta_publishers.say, delta_services), a test reads them."""
import os
from typing import Any, List, Optional, Tuple

from omnid.config import CALIBRATION_FILE, ROBOT_FILE
from omnid.driver.arm import ArmTick
from omnid.nodes.delta_params import MODES, DeltaParams

Note = Tuple[str, str]

STOP_ACTIONS = ("press", "release", "resume")


def startup_notes(p: DeltaParams, robot_dir: str, calibrated: bool, serial: int,
                  port_there: bool) -> Tuple[str, List[Note]]:
    """The torque refusal the driver starts with ('' none) and the lines said before the link
    starts: the port missing (the node waits for it), the arm uncalibrated, the Delta unpinned.

    Without a calibration every torque mode is refused (a real arm on nominal zeros would float
    a payload on wrong forces) unless ``~allow_uncalibrated``, or the port turns out to be an
    emulator's once the link is up (the node lifts the refusal then)."""
    robot, port = p.robot, p.port
    notes = [("info", "%s: Delta on %s at %.0f Hz, asking for %s"
              % (robot, port, float(p.rate), p.mode))]
    if not port_there:
        notes.append(("warn", "%s: %s is not there (yet): waiting for it" % (robot, port)))
    where = os.path.join(robot_dir or "<robot_dir>", CALIBRATION_FILE)
    refusal = ""
    if not calibrated and p.allow_uncalibrated:
        notes.append(("warn", "%s: uncalibrated: torque modes on the nominal encoder zeros and "
                      "spring constants (~allow_uncalibrated, for bench testing; omnid "
                      "calibrate robot writes %s)" % (robot, where)))
    elif not calibrated:
        refusal = ("%s has no calibration (%s: omnid calibrate robot writes it; "
                   "allow_uncalibrated:=true for bench testing)" % (robot, where))
        notes.append(("warn", "%s: uncalibrated: every torque mode is refused unless %s is an "
                      "emulator's (%s)" % (robot, port, refusal)))
    if not serial:
        notes.append(("warn", "%s: the Delta is not pinned: any Delta on %s is accepted (set "
                      "devices/delta_serial in %s)" % (
                          robot, port, os.path.join(robot_dir or "<robot_dir>", ROBOT_FILE))))
    else:
        notes.append(("info", "%s: the Delta pinned to serial %d%s"
                      % (robot, serial, ", its calibration's" if calibrated else "")))
    return refusal, notes


def mode_note(robot: str, mode: str, reason: str) -> Note:
    """A change of mode or reason: a warning when a fault braked or held the arm."""
    level = "warn" if reason and mode in ("hold", "brake") else "info"
    return level, "%s: %s%s" % (robot, mode, ": " + reason if reason else "")


def tick_notes(robot: str, r: ArmTick) -> List[Note]:
    """Tick ``r``'s refused inputs (set points, trajectories) and its mode requests, each
    accepted (with the tick that applied it) or refused (with why)."""
    notes = [("warn", "%s: %s refused: %s" % (robot, kind, reason))
             for kind, _, accepted, reason in r.inputs if not accepted]
    for mode, accepted, reason in r.requests:
        notes.append(("info" if accepted else "warn", "%s: mode %s %s" % (
            robot, mode, "(tick %d)" % r.tick if accepted else "refused: " + reason)))
    return notes


def unknown_mode(name: str) -> Optional[str]:
    """set_mode's refusal of a mode the controller does not have (None: a known one)."""
    return None if name in MODES else "unknown mode %r; known: %s" % (name, ", ".join(MODES))


def unknown_stop_action(action: str) -> Optional[str]:
    """stop's refusal of an action other than press, release or resume (None: one of them)."""
    return None if action in STOP_ACTIONS else (
        "action: expected press, release or resume, got %r" % (action,))


def startup_bound(startup: Any) -> float:
    """s: how long set_mode waits for a compliant mode's start-up (omnid.control.startup's
    config) to decide: its still window, two strokes, a margin."""
    return startup.timeout + 2 * startup.stroke_period + 2.0
