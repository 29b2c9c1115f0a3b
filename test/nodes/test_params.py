"""The params helpers every node's params object is built with (omnid.nodes.params): a field's
default (or one from the environment), its check and its words; the first bad value one line
naming its key; the ``:ROS Parameters:`` block from the fields.  Pure: a made-up params class."""
import dataclasses
import math
from dataclasses import dataclass

import pytest

from omnid.nodes.params import (
    ParamError,
    is_flag,
    is_index,
    is_name,
    is_number,
    is_text,
    names,
    priority,
    read_params,
    ros_param,
    ros_parameters_block,
    within,
)


@dataclass(frozen=True)
class Made:
    """A params class with one field of each kind."""

    name: str = ros_param("a", is_name, "a name", "its name")
    gain: float = ros_param(2.5, within(0.0, 10.0), "0..10", "a gain (N/m)",
                            default_from=lambda: 4.0)
    count: int = ros_param(1, is_index, "an index", "how many")


def reader(values):
    return lambda name, default: values.get(name, default)


def test_the_fields_are_read_with_their_defaults_and_frozen():
    p = read_params(Made, reader({"name": "b"}))
    assert (p.name, p.gain, p.count) == ("b", 4.0, 1)  # gain: default_from's, not the field's
    assert names(Made) == ("name", "gain", "count")
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.count = 2  # type: ignore[misc]


def test_the_first_bad_value_is_one_line_naming_its_key():
    with pytest.raises(ParamError) as err:
        read_params(Made, reader({"gain": 11.0, "count": -1}), "/node")
    assert str(err.value) == "/node: parameter ~gain: expected 0..10, got 11.0"
    with pytest.raises(ParamError) as err:  # no owner: the line starts at the parameter
        read_params(Made, reader({"count": "3"}))
    assert str(err.value) == "parameter ~count: expected an index, got '3'"


def test_a_check_that_raises_is_a_bad_value():
    @dataclass(frozen=True)
    class Strict:
        x: int = ros_param(0, lambda v: int(v) >= 0, "an integer >= 0", "x")
    with pytest.raises(ParamError, match=r"~x: expected an integer >= 0, got 'x'"):
        read_params(Strict, reader({"x": "x"}))


def test_the_block_is_one_line_a_field_with_its_default():
    assert ros_parameters_block(Made) == (":ROS Parameters:\n"
                                          "    ``~name`` ('a'): its name\n"
                                          "    ``~gain`` (2.5): a gain (N/m)\n"
                                          "    ``~count`` (1): how many")


def test_the_checks():
    assert [is_number(v) for v in (1, 2.5, -0.0, True, math.nan, math.inf, "1", None)] == [
        True, True, True, False, False, False, False, False]
    assert [within(1.0, 2.0)(v) for v in (1, 1.5, 2.0, 0.999, 2.001, False)] == [
        True, True, True, False, False, False]
    assert [is_index(v) for v in (0, 7, -1, 1.0, True)] == [True, True, False, False, False]
    assert [priority(v) for v in (0, 99, 100, -1, 5.0)] == [True, True, False, False, False]
    assert [is_name(v) for v in ("omnid1", "omnid 1", "1x", "", 3)] == [
        True, False, False, False, False]
    assert [is_flag(v) for v in (True, False, 1, "true")] == [True, True, False, False]
    assert [is_text(v) for v in ("", "a", None, 1)] == [True, True, False, False]
