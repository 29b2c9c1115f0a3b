"""Each node's private parameters, read once in ``main()`` into a frozen, validated object.

A node's params class is a frozen dataclass whose fields are declared with ``ros_param``: the
default, the check and what it expects (the fatal line's words), and the line of its node's
``:ROS Parameters:`` block.  ``read_params(cls, get)`` reads every field (``get(name, default)``:
rospy.get_param of ``~name`` in a node, a dict's get in a test) and checks it; the first value
that fails raises ParamError naming the key (the node's one fatal line at start-up).  Pure: no
rospy here, so the checks are tested without a ROS master.
"""
import dataclasses
import math
import os
from dataclasses import dataclass
from typing import Any, Callable, Dict, Optional, Tuple, Type, TypeVar

from omnid.errors import OmnidError

P = TypeVar("P")


class ParamError(OmnidError):
    """A private parameter whose value the node cannot take; the message names it."""


def ros_param(default: Any, check: Callable[[Any], bool], expected: str, doc: str,
              default_from: Optional[Callable[[], Any]] = None) -> Any:
    """A params field: ``default`` (or ``default_from()`` when the node starts, e.g. from the
    environment), ``check(value)`` true when the node can take it, ``expected`` what it takes,
    ``doc`` its line in the ``:ROS Parameters:`` block."""
    return dataclasses.field(default=default, metadata={
        "check": check, "expected": expected, "doc": doc, "default_from": default_from})


def read_params(cls: Type[P], get: Callable[[str, Any], Any], owner: str = "") -> P:
    """``cls`` with every field read by ``get(name, default)`` and checked: ParamError
    ``"<owner>: parameter ~<name>: expected <what>, got <value>"`` on the first that fails."""
    values = {}  # type: Dict[str, Any]
    for f in dataclasses.fields(cls):  # type: ignore[arg-type]
        make = f.metadata.get("default_from")
        value = get(f.name, make() if make is not None else f.default)
        try:
            ok = bool(f.metadata["check"](value))
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise ParamError("%sparameter ~%s: expected %s, got %r" % (
                owner + ": " if owner else "", f.name, f.metadata["expected"], value))
        values[f.name] = value
    return cls(**values)


def names(cls: type) -> Tuple[str, ...]:
    """The private parameters ``cls`` reads (a node refuses any other: refuse_unknown_params)."""
    return tuple(f.name for f in dataclasses.fields(cls))


def ros_parameters_block(cls: type) -> str:
    """The ``:ROS Parameters:`` block of a node's docstring for ``cls``: one line per field,
    ``~name`` (its default): its doc."""
    lines = [":ROS Parameters:"]
    for f in dataclasses.fields(cls):
        lines.append("    ``~%s`` (%r): %s" % (f.name, f.default, f.metadata["doc"]))
    return "\n".join(lines)


# -- the checks -----------------------------------------------------------------------------------

def is_number(v: Any) -> bool:
    """A real number (int or float), never a bool."""
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def is_text(v: Any) -> bool:
    return isinstance(v, str)


def is_name(v: Any) -> bool:
    return isinstance(v, str) and v.isidentifier()


def is_flag(v: Any) -> bool:
    return isinstance(v, bool)


def is_index(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and v >= 0


def within(low: float, high: float) -> Callable[[Any], bool]:
    return lambda v: is_number(v) and low <= v <= high


def priority(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and 0 <= v <= 99


MODES = ("brake", "hold", "gravity_comp", "float", "approx_float", "impedance", "motion")


@dataclass(frozen=True)
class DeltaParams:
    """delta_node's private parameters (its docstring's ``:ROS Parameters:`` block), besides
    the robot tree (config/omnid.yaml) and the link's (omnid.nodes.common.LinkParams)."""

    robot: str = ros_param(
        "omnid1", is_name, "a robot name",
        "the robot's name: its namespace, frames <robot>/...; $OMNID_ROBOT when set",
        default_from=lambda: os.environ.get("OMNID_ROBOT", "omnid1"))
    port: str = ros_param("/dev/ttyUSB0", lambda v: isinstance(v, str) and v != "", "a port",
                          "the Delta's serial port (it may appear later: the node waits)")
    payload: str = ros_param("", is_text, "a payload file or ''",
                             "a payload file (config/payloads/ when relative), '' for none")
    grasp: int = ros_param(0, is_index, "a grasp index >= 0",
                           "this robot's grasp in the payload file (from 0)")
    mode: str = ros_param("hold", lambda v: v in MODES, "one of " + ", ".join(MODES),
                          "the mode asked for once the link is up (a float mode with team "
                          "coupling once the team's heartbeat is heard)")
    rate: float = ros_param(100.0, within(10.0, 1000.0), "a rate in Hz within 10..1000",
                            "the control rate (Hz)")
    publish_tf: bool = ros_param(True, is_flag, "true or false",
                                 "TF of the mount, platform and gimbal (false where "
                                 "robot_state_publisher draws the robot description)")
    allow_uncalibrated: bool = ros_param(
        False, is_flag, "true or false",
        "without the robot's calibration.yaml every torque mode is refused unless the port is "
        "an emulator's pty; true: they run on the nominal zeros with a WARN (bench testing)")
    rt_priority: int = ros_param(10, priority, "a SCHED_FIFO priority 1..99, or 0 for none",
                                 "the link thread's SCHED_FIFO priority (0: none)")
    robot_dir: str = ros_param("", is_text, "a directory, or ''",
                               "this robot's directory (robot.yaml, calibration.yaml), '' none")
