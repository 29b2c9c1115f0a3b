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


@dataclasses.dataclass(frozen=True)
class NoParams:
    """The params of a node that reads no private parameter of its own (robot_params: only the
    robot tree, which its loader checks)."""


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

