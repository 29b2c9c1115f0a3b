"""The one snapshot codec: a stateful part's state dataclass <-> plain JSON values.

Every controller and guard keeps its state in a dataclass (mutable in the loop); ``encode`` turns
one into plain values (floats, ints, strings, booleans, lists, dicts, None) by its fields' types,
and ``decode`` reads them back into a new one, each value checked against its type, every failure
a SnapshotError naming the key's path (and then nothing has been taken).  Field metadata
(``dataclasses.field(metadata=...)``):

- ``older``: the field may be absent (bags recorded before it existed): True for the field's
  default, or a function of the fields read before it (``older()`` makes it);
- ``low`` and ``high``: an integer's bounds (``low`` 0 unless given);
- ``n``: a list's length.

A state dataclass may define ``check(self) -> str`` for what spans its fields ('' when it holds)
and ``RETIRED``, the keys older bags saved that nothing reads.  Classes registered with
``positional`` are written as lists in field order (compact records), not dicts.

``SNAPSHOT_VERSION`` is the layout of the controllers' top-level snapshots (``encode_snapshot``):
restore() refuses any other.
"""
import dataclasses
import enum
import math
import typing
from typing import Any, Dict, Tuple, TypeVar, Union

import numpy as np

from omnid.errors import OmnidError

SNAPSHOT_VERSION = 1
"""The layout of the controllers' snapshot() dicts; restore() refuses any other."""


class SnapshotError(OmnidError):
    """A state that restore() cannot take: not a snapshot() dict, a key missing or unknown, a
    value of the wrong type or out of range; the message names the key.  Nothing of the part has
    been changed when it is raised."""


def is_number(value) -> bool:
    """A real number: int, float or numpy's, never a bool."""
    return not isinstance(value, bool) and isinstance(value, (int, float, np.integer, np.floating))


_POSITIONAL = set()  # type: set
_HINTS = {}  # type: Dict[type, Dict[str, Any]]

T = TypeVar("T")


def positional(cls: T) -> T:
    """Register a dataclass to be written as a list of its fields in order (a compact record)."""
    _POSITIONAL.add(cls)
    return cls


def _hints(cls: type) -> Dict[str, Any]:
    hints = _HINTS.get(cls)
    if hints is None:
        hints = _HINTS[cls] = typing.get_type_hints(cls)
    return hints


def _optional_of(tp: Any) -> Any:
    """X for Optional[X], else None."""
    if typing.get_origin(tp) is Union:
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) == 1 and len(typing.get_args(tp)) == 2:
            return args[0]
    return None


def encode(value: Any, tp: Any = None) -> Any:
    """``value`` (a state dataclass, or a value of type ``tp``) as plain JSON values."""
    if value is None:
        return None
    if tp is None:
        tp = type(value)
    if tp is Any:  # (plain values already: a request's message kept as it came)
        return value
    inner = _optional_of(tp)
    if inner is not None:
        return encode(value, inner)
    if isinstance(tp, type) and dataclasses.is_dataclass(tp):
        hints = _hints(tp)
        items = [(f.name, encode(getattr(value, f.name), hints[f.name]))
                 for f in dataclasses.fields(tp)]
        if tp in _POSITIONAL:
            return [v for _, v in items]
        return dict(items)
    if tp is float:
        return float(value)
    if tp is bool:
        return bool(value)
    if tp is int:
        return int(value)
    if tp is str:
        return str(value)
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        return value.value
    if tp is np.ndarray:
        return [float(v) for v in value.tolist()]
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin in (tuple, list):
        values = value.tolist() if hasattr(value, "tolist") else value
        if origin is tuple and not (len(args) == 2 and args[1] is Ellipsis):
            return [encode(v, a) for v, a in zip(values, args)]
        return [encode(v, args[0]) for v in values]
    if origin is dict:
        return {str(k): encode(v, args[1]) for k, v in value.items()}
    raise TypeError("encode: no rule for the type %r" % (tp,))


def _key(where: str, key: Any) -> str:
    return "%s: key %r" % (where, key)


def _fail(where: str, expected: str, value: Any) -> SnapshotError:
    return SnapshotError("%s: expected %s, got %r" % (where, expected, value))


def decode(tp: Any, value: Any, where: str, meta: Any = None) -> Any:
    """The value of type ``tp`` that ``encode`` gave ``value`` for, checked: a SnapshotError whose
    message starts with ``where`` (its keys' path) when it is not one.  ``meta``: the field's
    metadata (``low``, ``n``)."""
    meta = meta or {}
    if tp is Any:
        return value
    inner = _optional_of(tp)
    if inner is not None:
        return None if value is None else decode(inner, value, where, meta)
    if dataclasses.is_dataclass(tp):
        return _decode_dataclass(tp, value, where)
    if tp is float:
        if not is_number(value) or not math.isfinite(value):
            raise _fail(where, "a finite number", value)
        return float(value)
    if tp is bool:
        if not isinstance(value, (bool, np.bool_)):
            raise _fail(where, "true or false", value)
        return bool(value)
    if tp is int:
        low, high = meta.get("low", 0), meta.get("high")
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low \
                or (high is not None and value > high):
            raise _fail(where, "an integer >= %d" % low if high is None
                        else "an integer in %d..%d" % (low, high), value)
        return int(value)
    if tp is str:
        if not isinstance(value, str):
            raise _fail(where, "a string", value)
        return value
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        choices = [m.value for m in tp]
        if value not in choices or not isinstance(value, type(choices[0])):
            raise _fail(where, "one of %s" % ", ".join(map(str, choices)), value)
        return tp(value)
    if tp is np.ndarray:
        return np.array(decode(Tuple[float, ...], value, where, meta), dtype=float)
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin in (tuple, list):
        fixed = origin is tuple and not (len(args) == 2 and args[1] is Ellipsis)
        n = len(args) if fixed else meta.get("n")
        if not isinstance(value, (list, tuple)) or (n is not None and len(value) != n):
            what = "a list" if n is None else "a list of %d" % n
            raise _fail(where, what, value)
        types = args if fixed else (args[0],) * len(value)
        try:
            out = [decode(a, v, where) for a, v in zip(types, value)]
        except SnapshotError:
            if all(a is float for a in types):  # (a vector: said as one)
                raise _fail(where, "a list of %s finite numbers" % (
                    n if n is not None else "any number of"), value)
            raise
        return tuple(out) if origin is tuple else out
    if origin is dict:
        if not isinstance(value, dict) or not all(isinstance(k, str) for k in value):
            raise _fail(where, "a dict with string keys", value)
        return {k: decode(args[1], v, _key(where, k)) for k, v in value.items()}
    raise TypeError("decode: no rule for the type %r" % (tp,))


def _decode_dataclass(cls: Any, value: Any, where: str) -> Any:
    fields = dataclasses.fields(cls)
    hints = _hints(cls)
    names = [f.name for f in fields]
    if cls in _POSITIONAL:
        if not isinstance(value, (list, tuple)) or len(value) != len(fields):
            raise _fail(where, "a list of %d (%s)" % (len(fields), ", ".join(names)), value)
        value = dict(zip(names, value))
    elif not isinstance(value, dict):
        raise _fail(where, "a dict", value)
    retired = getattr(cls, "RETIRED", ())  # (keys older bags saved that nothing reads)
    unknown = sorted(set(value) - set(names) - set(retired), key=repr)
    if unknown:
        raise SnapshotError("%s: key %r is unknown (the keys: %s)"
                            % (where, unknown[0], ", ".join(sorted(names))))
    read = {}  # type: Dict[str, Any]
    for f in fields:  # (a retired key is dropped: not a field)
        if f.name in value:
            read[f.name] = decode(hints[f.name], value[f.name], _key(where, f.name), f.metadata)
            continue
        older = f.metadata.get("older")
        if older is None:
            raise SnapshotError("%s: key %r missing from the snapshot" % (where, f.name))
        if callable(older):
            read[f.name] = older(read)
        elif f.default is not dataclasses.MISSING:
            read[f.name] = f.default
        elif f.default_factory is not dataclasses.MISSING:
            read[f.name] = f.default_factory()
        else:  # (older=True on a field without a default: the class's own mistake)
            raise TypeError("%s.%s: older=True needs a default" % (cls.__name__, f.name))
    state = cls(**read)
    check = getattr(state, "check", None)
    problem = check() if check is not None else ""
    if problem:
        raise SnapshotError("%s: %s" % (where, problem))
    return state


def older(default: Any = True) -> Dict[str, Any]:
    """A field's metadata: absent from bags recorded before it (``default``: True for the field's
    own default, or a function of the fields read before it)."""
    return {"older": default}


def encode_snapshot(controller: str, state: Any, **extra: Any) -> dict:
    """A controller's snapshot: whose (``controller``), the layout version, then ``state``'s
    fields and the ``extra`` (already plain) values."""
    out = {"controller": controller, "version": SNAPSHOT_VERSION}  # type: Dict[str, Any]
    out.update(encode(state))
    out.update(extra)
    return out


def decode_snapshot(cls: Any, data: Any, owner: str, controller: str,
                    extra: Tuple[str, ...] = (), older_extra: Tuple[str, ...] = ()
                    ) -> Tuple[Any, Dict[str, Any]]:
    """``encode_snapshot``'s dict back: the state and the raw values of the ``extra`` keys (each
    required) and of the ``older_extra`` ones present (absent from older bags), every failure a
    SnapshotError naming the key, starting with ``owner``."""
    if not isinstance(data, dict):
        raise SnapshotError("%s: expected a dict from snapshot(), got %r" % (owner, data))
    for key in ("controller", "version") + extra:
        if key not in data:
            raise SnapshotError("%s: key %r missing from the snapshot" % (owner, key))
    if data["controller"] != controller:
        raise SnapshotError("%s: key 'controller': expected %r, got %r"
                            % (owner, controller, data["controller"]))
    version = data["version"]
    if not (type(version) is int and version == SNAPSHOT_VERSION):
        raise SnapshotError("%s: key 'version': expected %d, got %r"
                            % (owner, SNAPSHOT_VERSION, version))
    skip = {"controller", "version"} | set(extra) | set(older_extra)
    state = _decode_dataclass(cls, {k: v for k, v in data.items() if k not in skip}, owner)
    return state, {k: data[k] for k in extra + older_extra if k in data}
