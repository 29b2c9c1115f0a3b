"""A ROS message as plain values (omnid.nodes.values): ``fill`` sets nested values on a message,
and the levels are diagnostic_msgs/DiagnosticStatus's."""
import importlib
from types import SimpleNamespace as NS

import pytest

from omnid.driver.status import ERROR, OK, WARN
from omnid.nodes.values import LEVEL_NAMES, LEVELS, fill


def test_fill_sets_nested_values_on_the_message_and_returns_it():
    msg = NS(header=NS(stamp=None, frame_id=""), data=None)
    assert fill(msg, {"header": {"stamp": 3, "frame_id": "f"}, "data": [1, 2]}) is msg
    assert (msg.header.stamp, msg.header.frame_id, msg.data) == (3, "f", [1, 2])
    with pytest.raises(AttributeError):  # a field the message does not have is not invented
        fill(NS(header=None), {"head": {"stamp": 1}})


def test_the_levels_both_ways():
    assert [LEVELS[lv] for lv in (OK, WARN, ERROR)] == [0, 1, 2]
    assert {LEVEL_NAMES[n] for n in (0, 1, 2)} == {OK, WARN, ERROR}
    assert LEVEL_NAMES[LEVELS[WARN]] == WARN


@pytest.mark.ros_python  # diagnostic_msgs: the ROS Python's (deselected in the Python 3.8 run)
def test_the_levels_are_diagnostic_msgs_bytes():
    status = importlib.import_module("diagnostic_msgs.msg").DiagnosticStatus
    assert [LEVELS[lv] for lv in (OK, WARN, ERROR)] == [status.OK, status.WARN, status.ERROR]
