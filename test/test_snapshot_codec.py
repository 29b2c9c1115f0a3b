"""The one snapshot codec (omnid.snapshot), over every stateful part of the package.

The property: for any value of a part's state dataclass (hypothesis draws them from the fields'
types), the snapshot dict is plain JSON, and decoding it gives the same state back; restoring it
into the part and taking its snapshot again gives the same dict.  The list of parts is checked
against the source: a class that grows a snapshot()/restore() pair without joining it fails.
Older bags' dicts (fields absent, retired keys present) decode to the documented defaults, and a
wrong value is refused naming its key's path.
"""
import ast
import dataclasses
import enum
import json
import math
import os
import typing

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from omnid.config import load_robot_config
from omnid.control.arm import ArmKinematics
from omnid.control.arm_controller import ArmController, ArmState, CounterState
from omnid.control.impedance import ImpedanceController, ImpedanceState
from omnid.control.motion import MotionController, MotionState
from omnid.control.recenter import Recenterer, RecenterState
from omnid.control.settle import Settle, SettleState
from omnid.control.startup import StartupAverager, StartupState
from omnid.driver.arm import ArmDriver, DriverState
from omnid.safety.constraints import ConstraintStack, StackState
from omnid.safety.drift import DriftGuard, DriftState
from omnid.safety.guards import OscillationObserver, OscillationState
from omnid.safety.spin import SpinGuard, SpinState
from omnid.safety.stop import StopLatch, StopState
from omnid.snapshot import SnapshotError, decode, encode, encode_snapshot
from omnid.tools.layers import package_root

CFG = load_robot_config()
NUMBER = st.floats(allow_nan=False, allow_infinity=False, min_value=-1e6, max_value=1e6)
TEXT = st.text(max_size=12)


FIXED = {(DriverState, "controller"): st.just("driver")}
"""Fields whose check() allows one value: drawn as it, not filtered for."""


def strategy(tp, meta=None):
    """Values of the type ``tp`` as a state dataclass's field holds them."""
    meta = meta or {}
    if tp is typing.Any:
        return st.none() | st.dictionaries(TEXT, NUMBER, max_size=3)
    args = typing.get_args(tp)
    if typing.get_origin(tp) is typing.Union and type(None) in args:
        (inner,) = [a for a in args if a is not type(None)]
        return st.none() | strategy(inner, meta)
    if dataclasses.is_dataclass(tp):
        hints = typing.get_type_hints(tp)
        fields = {f.name: FIXED[tp, f.name] if (tp, f.name) in FIXED
                  else strategy(hints[f.name], f.metadata) for f in dataclasses.fields(tp)}
        built = st.builds(tp, **fields)
        return built.filter(lambda v: not getattr(v, "check", lambda: "")())
    if tp is float:
        return NUMBER
    if tp is int:
        return st.integers(meta.get("low", 0), meta.get("high", 10 ** 6))
    if tp is bool:
        return st.booleans()
    if tp is str:
        return TEXT
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        return st.sampled_from(list(tp))
    if tp is np.ndarray:
        return st.lists(NUMBER, min_size=meta["n"], max_size=meta["n"]).map(np.array)
    origin = typing.get_origin(tp)
    if origin is tuple and not (len(args) == 2 and args[1] is Ellipsis):
        return st.tuples(*(strategy(a) for a in args))
    if origin in (tuple, list):
        n = meta.get("n")
        lists = st.lists(strategy(args[0]), min_size=n or 0, max_size=n or 4)
        return lists.map(tuple) if origin is tuple else lists
    if origin is dict:
        return st.dictionaries(TEXT, strategy(args[1]), max_size=3)
    raise TypeError(tp)


def through_json(value):
    return json.loads(json.dumps(value, allow_nan=False))


def plain(value) -> bool:
    if isinstance(value, dict):
        return all(isinstance(k, str) and plain(v) for k, v in value.items())
    if isinstance(value, list):
        return all(plain(v) for v in value)
    return value is None or type(value) in (str, float, int, bool)


# (the part, a fresh one, its state dataclass, how its snapshot holds that state)
def _arm():
    return ArmController(ArmKinematics(CFG.delta, CFG.masses), CFG.control)


PARTS = {
    "Settle": (lambda: Settle(CFG.control.settle), SettleState),
    "SpinGuard": (lambda: SpinGuard(CFG.control.spin), SpinState),
    "DriftGuard": (lambda: DriftGuard(CFG.control.drift), DriftState),
    "OscillationObserver": (lambda: OscillationObserver(CFG.control.oscillation),
                            OscillationState),
    "ConstraintStack": (lambda: ConstraintStack(19.0, CFG.control.speed), StackState),
    "StopLatch": (StopLatch, StopState),
    "StartupAverager": (lambda: StartupAverager(CFG.control.startup), StartupState),
    "ImpedanceController": (lambda: ImpedanceController(CFG.control.impedance), ImpedanceState),
    "MotionController": (lambda: MotionController(CFG.control.motion), MotionState),
    "Recenterer": (lambda: Recenterer(CFG.recenter), RecenterState),
    "ArmController": (_arm, ArmState),
    "ArmDriver": (lambda: ArmDriver(CFG, _arm()), DriverState),
}
RESTORE = {"ArmDriver": ("driver_snapshot", "restore_driver")}


def test_every_class_with_a_snapshot_and_a_restore_is_in_the_table():
    found = set()
    for d, _, files in os.walk(package_root()):
        for f in files:
            if not f.endswith(".py"):
                continue
            tree = ast.parse(open(os.path.join(d, f), encoding="utf-8").read())
            for node in ast.walk(tree):
                if isinstance(node, ast.ClassDef):
                    methods = {n.name for n in node.body if isinstance(n, ast.FunctionDef)}
                    if {"snapshot", "restore"} <= methods or \
                            {"driver_snapshot", "restore_driver"} <= methods:
                        found.add(node.name)
    assert found == set(PARTS)


STATES = [SettleState, SpinState, DriftState, OscillationState, StackState, StopState,
          StartupState, ImpedanceState, MotionState, RecenterState, ArmState, CounterState,
          DriverState]


@pytest.mark.parametrize("cls", STATES, ids=[c.__name__ for c in STATES])
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.filter_too_much])
@given(data=st.data())
def test_any_state_round_trips_through_json_to_the_same_state(cls, data):
    state = data.draw(strategy(cls))
    encoded = encode(state)
    assert plain(encoded) and through_json(encoded) == encoded
    back = decode(cls, through_json(encoded), cls.__name__)
    assert encode(back) == encoded
    if not any(t is np.ndarray or np.ndarray in typing.get_args(t)
               for t in typing.get_type_hints(cls).values()):
        assert back == state  # (the same types too: tuples stay tuples, lists lists)


def _part_snapshot(name, state, part):
    """The dict ``part``'s snapshot gives for ``state`` (its own, with the arm's parts fresh)."""
    if name == "Recenterer":
        return encode_snapshot("recenter", state, gains=part.gains())
    if name == "ArmController":
        fresh = part.snapshot()
        return dict(fresh, **{k: v for k, v in encode(state).items()})
    return encode(state)


@pytest.mark.parametrize("name", sorted(PARTS))
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.filter_too_much])
@given(data=st.data())
def test_any_state_restored_into_its_part_is_the_snapshot_it_gives(name, data):
    make, cls = PARTS[name]
    state = data.draw(strategy(cls))
    if name == "MotionController":  # (a trajectory restore() builds: a followable one)
        state = dataclasses.replace(state, trajectory=None)
    if name == "ArmDriver":
        state = dataclasses.replace(state, controller="driver", stop=StopLatch().snapshot(),
                                    trajectory=None)
    part = make()
    take, give = RESTORE.get(name, ("snapshot", "restore"))
    expected = through_json(_part_snapshot(name, state, part))
    getattr(part, give)(expected)
    assert getattr(part, take)() == expected


def test_an_older_bag_s_dict_decodes_to_the_documented_defaults():
    stack = decode(StackState, {"over_since": 2.5}, "stack")
    assert (stack.peak, stack.first_over) == (0.0, 2.5)  # first_over: over_since's
    latch = decode(StopState, {"stopped": True, "reason": "e-stop pressed", "since": 1.0,
                               "asserted": {"estop": "e-stop pressed"}, "heartbeat_t": 4.0},
                   "latch")
    assert (latch.source, latch.heartbeat_steady_since, latch.heartbeat_armed,
            latch.history) == ("", 4.0, True, [])
    arm = encode(ArmState())
    for key in ("base_twist", "drift_held", "last_f_com", "boundary_since", "startup_note"):
        del arm[key]
    arm["pending"] = None  # (saved by bags before it was dropped: never set)
    assert decode(ArmState, arm, "arm") == ArmState()


BAD = [
    (SettleState, {"t": None, "v": 0.0, "accel": math.nan, "engaged": False}, "'accel'"),
    (SettleState, {"t": None, "v": 0.0, "accel": 0.0, "engaged": 1}, "'engaged'"),
    (SpinState, dict(encode(SpinState()), found=[1.0, 2.0]), "'found'"),
    (OscillationState, {"axes": [[2, None, 0.0, []]] * 3, "found": None}, "'sign'"),
    (OscillationState, {"axes": [[0, None, 0.0, []]] * 2, "found": None}, "'axes'"),
    (DriftState, dict(encode(DriftState()), since=1.0), "speed > 0"),
    (StackState, {"over_since": 1.0, "first_over": None}, "both or neither"),
    (StartupState, dict(encode(StartupState()), n=-1), "'n'"),
    (ArmState, dict(encode(ArmState()), mode="flying"), "'mode'"),
    (ArmState, dict(encode(ArmState()), velocity=1.0), "'velocity'"),
    (StopState, {"stopped": True, "reason": "x", "since": None, "asserted": {"estop": 3}},
     "'estop'"),
]


@pytest.mark.parametrize("cls, bad, key", BAD, ids=["%s %s" % (b[0].__name__, b[2]) for b in BAD])
def test_a_wrong_value_is_refused_naming_its_key(cls, bad, key):
    with pytest.raises(SnapshotError) as err:
        decode(cls, bad, "here")
    assert str(err.value).startswith("here") and key in str(err.value), str(err.value)
