"""A ROS message as plain values: what the nodes' pure builders return, and ``fill``, which sets
them on the message a node made.

A message's values are a dict nested like the message (``{"header": {"stamp": ..., "frame_id":
...}, "pose": {...}}``), so a conversion is a function of numbers, tested without ROS or its
message packages (the Python 3.8 run has neither).  ``LEVELS``: omnid.driver.status's levels
as diagnostic_msgs/DiagnosticStatus's bytes (OK 0, WARN 1, ERROR 2, fixed by the message's
definition) and omnid/SafetyState's ``level``.
"""
from typing import Any, Dict

from omnid.driver.status import ERROR, OK, WARN

Values = Dict[str, Any]

LEVELS = {OK: 0, WARN: 1, ERROR: 2}
LEVEL_NAMES = {v: k for k, v in LEVELS.items()}


def fill(msg: Any, values: Values) -> Any:
    """``msg`` with ``values`` set on it, a nested dict into the sub-message of its key."""
    for key, value in values.items():
        if isinstance(value, dict):
            fill(getattr(msg, key), value)
        else:
            setattr(msg, key, value)
    return msg
