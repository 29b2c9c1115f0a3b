"""``omnid calibrate payload --live``'s inputs, checked once before ROS is touched.

The node is anonymous and reads no private parameter (PayloadCalibrationParams has no field:
its ``:ROS Parameters:`` block says so); what it runs on is the command line's, checked here
into a frozen LiveOptions.  Each refusal is LiveError, its message the tool's one line on
standard error (less the ``omnid calibrate payload --live:`` its caller puts first).  Pure: no
rospy, so the checks are tested without a ROS master.
"""
import os
from dataclasses import dataclass
from typing import Optional, Sequence, Tuple

from omnid.config import ConfigError, Payload, load_payload
from omnid.errors import OmnidError
from omnid.team import payload_routine as pr


class LiveError(OmnidError):
    """Why the routine cannot start, or stopped: one line, the tool's exit status 2."""


@dataclass(frozen=True)
class PayloadCalibrationParams:
    """payload_calibration's private parameters: none.  It starts as an anonymous node (no two
    operators' tools collide), so no launch file could set one; its inputs are LiveOptions."""


@dataclass(frozen=True)
class LiveOptions:
    """The routine's inputs: the bag it records (never one already there), the payload file it
    starts from, where the calibrated file goes, the robots (one per grasp, in grasp order) and
    the steps."""

    bag: str
    payload_path: str
    out: str
    payload: Payload
    robots: Tuple[str, ...]
    stages: Tuple[pr.Stage, ...]


def live_options(bag_path: str, payload_path: str, out: str, robots: Optional[Sequence[str]],
                 steps: Optional[Sequence[str]]) -> LiveOptions:
    """The command line's options, checked in the order the tool always checked them: the
    bag, ``--out``'s directory, ``--payload``, ``--robots`` (omnid1.. by default) against the
    payload's grasps, ``--steps`` (omnid.team.payload_routine.DEFAULT_STAGES by default)."""
    if os.path.lexists(bag_path):
        raise LiveError("%s exists already: a bag is never overwritten" % bag_path)
    parent = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(parent):
        raise LiveError("--out: %s: no such directory" % parent)
    try:
        payload = load_payload(payload_path)
    except (ConfigError, OSError) as e:
        raise LiveError("--payload: %s" % e)
    names = list(robots) if robots else ["omnid%d" % (i + 1) for i in range(len(payload.grasps))]
    if len(names) != len(payload.grasps):
        raise LiveError("%d robots for %s's %d grasps" % (len(names), payload.name,
                                                          len(payload.grasps)))
    stages = list(pr.DEFAULT_STAGES)
    if steps:
        known = {s.name: s for s in pr.DEFAULT_STAGES}
        bad = [s for s in steps if s not in known]
        if bad:
            raise LiveError("--steps: unknown %s (known: %s)" % (", ".join(bad),
                                                                 ", ".join(known)))
        stages = [known[s] for s in steps]
    return LiveOptions(bag_path, payload_path, out, payload, tuple(names), tuple(stages))
