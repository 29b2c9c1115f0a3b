"""The controllers' value checks: a configuration value (check_number: a ControlConfigError
naming owner.field; a whole config's fields: omnid.validate.check_config) and a measurement
handed to a step (check_input: a ControlInputError naming it)."""
import math
from typing import Tuple

from omnid.errors import OmnidError
from omnid.snapshot import is_number


class ControlConfigError(OmnidError):
    """A controller configuration value out of range; the message names the field."""


class ControlInputError(OmnidError):
    """A controller was handed a non-finite or mistyped measurement; the message names it."""


def check_number(owner: str, name: str, value, low: float = 0.0, strict: bool = True) -> float:
    """``value`` as a float if it is a finite number > low (``strict``) or >= low, else raise
    ControlConfigError "owner.name: expected a positive number, got -1" (or "... a non-negative
    number ...")."""
    what = "a positive number" if (strict and low == 0.0) else \
        "a non-negative number" if low == 0.0 else \
        "a number > %r" % (low,) if strict else "a number >= %r" % (low,)
    if not is_number(value) or not math.isfinite(float(value)):
        raise ControlConfigError("%s.%s: expected %s, got %r" % (owner, name, what, value))
    v = float(value)
    if (strict and not v > low) or (not strict and not v >= low):
        raise ControlConfigError("%s.%s: expected %s, got %r" % (owner, name, what, value))
    return v


def check_input(owner: str, name: str, value) -> float:
    """``value`` as a float if it is a finite number, else raise ControlInputError."""
    if not is_number(value) or not math.isfinite(value):
        raise ControlInputError("%s: %s: expected a finite number, got %r" % (owner, name, value))
    return float(value)
