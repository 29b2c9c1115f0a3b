"""One way to check a frozen config: each field's rule declared once, checked by one function.

A config dataclass lists its rules as a class attribute and calls ``check_config`` in its
``__post_init__``::

    RULES = {"max_speed": "> 0", "onset": "[0, 1)", "max_attempts": "int >= 1",
             "reconnect_max": ">= reconnect_interval", "dead_zone_yaw": (">= 0", "< pi")}

A rule is an optional ``int`` (an integer, never a bool) then one bound (``> a``, ``>= a``,
``< a``, ``<= a``) or an interval (``[a, b]``, ``[a, b)``, ``(a, b]``, ``(a, b)``); a bound is a
number, ``pi``, ``inf`` or another field's name.  ``finite`` alone asks only a finite number.
Every number must be finite (a NaN never passes); a float field is stored as a float.  The
first value that fails raises the config's own error: ``"<Class>.<field>: expected <what>, got
<value>"`` (what: "a positive number", "a non-negative number", "a fraction in [0, 1)",
"an integer >= 1", "a number >= reconnect_interval (0.25)", ...).
"""
import math
import re
from typing import Any, Dict, Optional, Tuple, Type, Union

import numpy as np

from omnid.errors import OmnidError
from omnid.snapshot import is_number

_BOUND = re.compile(r"^(int\s+)?(>=|<=|>|<)\s*(\S+)$")
_INTERVAL = re.compile(r"^(int\s+)?([\[(])\s*([^,]+?)\s*,\s*([^\])]+?)\s*([\])])$")
_CONSTANTS = {"pi": math.pi, "inf": math.inf, "-inf": -math.inf}


def _bound(text: str, obj: Any) -> Tuple[float, str]:
    """A bound's value and how the message says it (a field's: its name and value); an
    integer's exactly."""
    if text in _CONSTANTS:
        return _CONSTANTS[text], text
    try:
        return (int(text) if re.match(r"^-?\d+$", text) else float(text)), text
    except ValueError:
        other = getattr(obj, text)  # (a rule naming no field is the class's bug: AttributeError)
        return float(other), "%s (%r)" % (text, other)


def check_value(rule: str, value: Any, obj: Any = None) -> Tuple[bool, str]:
    """(whether ``value`` keeps ``rule``, what the rule expects in words)."""
    integer = rule.startswith("int ")
    kind = "an integer" if integer else "a number"
    typed = is_number(value) and (not integer or isinstance(value, (int, np.integer)))
    ok = typed and math.isfinite(float(value))
    if rule == "finite":
        return ok, "a finite number"
    m = _BOUND.match(rule)
    if m:
        op, (limit, said) = m.group(2), _bound(m.group(3), obj)
        if said == "0" and op in (">", ">=") and not integer:
            words = "a positive number" if op == ">" else "a non-negative number"
        else:
            words = "%s %s %s" % (kind, op, said)
        if ok:
            v = value if integer else float(value)
            ok = {">": v > limit, ">=": v >= limit, "<": v < limit, "<=": v <= limit}[op]
        return ok, words
    m = _INTERVAL.match(rule)
    if not m:
        raise ValueError("check_config: a rule it cannot read: %r" % (rule,))
    (low, low_said), (high, high_said) = _bound(m.group(3), obj), _bound(m.group(4), obj)
    if not integer and low >= 0 and high <= 1:
        kind = "a fraction"
    words = "%s in %s%s, %s%s" % (kind, m.group(2), low_said, high_said, m.group(5))
    if ok:
        v = value if integer else float(value)
        ok = (v >= low if m.group(2) == "[" else v > low) and (
            v <= high if m.group(5) == "]" else v < high)
    return ok, words


def finite_numbers(values: Any) -> bool:
    """Every number in ``values`` finite: a number, or nested lists, tuples, dicts (their values)
    and arrays of them; text, flags and integers (always finite) pass, and a NaN or an infinity
    anywhere fails.  The one test of "is every number in it finite" for the configs, the
    controllers' inputs and replay's records.  Iterative, with a flat sequence of numbers taken in
    one ``map``: replay runs it on every record of every tick."""
    todo = [values]
    pop, extend, isfinite = todo.pop, todo.extend, math.isfinite
    while todo:
        v = pop()
        if isinstance(v, (list, tuple)):
            try:
                if not all(map(isfinite, v)):
                    return False
            except (TypeError, OverflowError):  # (a nested one, text, or an int past floats)
                extend(v)
        elif isinstance(v, float):  # (a float subclass too: numpy's float64)
            if not isfinite(v):
                return False
        elif isinstance(v, dict):
            extend(v.values())
        elif isinstance(v, np.ndarray):
            extend(v.tolist() if v.ndim else [v.item()])
    return True


Rules = Dict[str, Union[str, Tuple[str, ...]]]


def check_config(obj: Any, error: Type[Exception] = OmnidError,
                 rules: Optional[Rules] = None) -> None:
    """Check every field of the frozen dataclass ``obj`` its rules name (``rules``, else the
    class's ``RULES``; a field's rules a string or a tuple of them, checked in order), in their
    order; the first that fails raises ``error`` naming it.  A float field's value is stored as
    a float."""
    owner = type(obj).__name__
    for name, field_rules in (rules if rules is not None else type(obj).RULES).items():
        value = getattr(obj, name)
        for rule in (field_rules,) if isinstance(field_rules, str) else field_rules:
            ok, words = check_value(rule, value, obj)
            if not ok:
                raise error("%s.%s: expected %s, got %r" % (owner, name, words, value))
        if not any(r.startswith("int ") for r in ((field_rules,) if isinstance(
                field_rules, str) else field_rules)):
            object.__setattr__(obj, name, float(value))
