"""One record builder: the fields of each record an arm tick leaves, by the .msg files' names.

``arm_tick_records(tick, ...)`` gives, for one omnid.driver.arm.ArmTick, every record the Delta
node publishes for it (the recording's topics, omnid.bag.topics.TO_RECORD) in the order it does,
each as (topic relative to the robot, plain fields).  The per-record functions build one each.
Three users, one mapping:

- ``omnid.nodes.delta_node`` publishes ``Msg(**fields)`` for each;
- ``omnid.bag.record.BagRecorder`` checks each field against ``SPEC`` (its type, its width, its
  choices: ``checked``) and writes the message into a bag (the simulator records through it);
- ``omnid.analysis.replay`` reads the same names back (omnid.bag.fast).
"""
import json
import math
import numbers
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from omnid.bag import topics as T
from omnid.control.arm_controller import TERMS
from omnid.driver.arm import INPUT_KINDS
from omnid.errors import OmnidError

Fields = Dict[str, Any]
Check = Callable[[object, str], Any]


class BagRecordError(OmnidError):
    """A record that cannot be written: a value of the wrong type or range (the message names the
    field), a topic not of the session, a closed bag, a record out of time order."""


# -- the records' fields ---------------------------------------------------------------------------

def raw_fields(telemetry: Any, tick: int) -> Fields:
    """omnid/DeltaRawTelemetry: one telemetry reply as received (omnid.link.messages
    .DeltaTelemetry's fields, in its order; one without poll_sequence records 0), and the control
    tick that consumed it."""
    return {"proximal_ticks": list(telemetry.proximal_ticks),
            "actuator_ticks": list(telemetry.actuator_ticks),
            "gimbal_ticks": list(telemetry.gimbal_ticks),
            "joint_torques": list(telemetry.joint_torques), "status": int(telemetry.status),
            "applied_sequence": telemetry.applied_sequence,
            "firmware_time_us": telemetry.firmware_time_us,
            "poll_sequence": getattr(telemetry, "poll_sequence", 0), "tick": tick}


def command_fields(mode: Any, torques: Sequence[float], release_brakes: bool,
                   f_com: Sequence[float], reason: str, sequence: int, tick: int,
                   terms: Optional[Sequence[Sequence[float]]] = None) -> Fields:
    """omnid/DeltaCommandRecord: mode ('brake', 'hold', 'torque' or an ArmMode), joint torques
    (3,) Nm, release_brakes, f_com (3,) N, reason, the link sequence number it was sent under, the
    control tick, the terms of f_com (six 3-vectors in arm_controller.TERMS order; None or empty:
    zeros)."""
    rows = [[0.0, 0.0, 0.0]] * len(TERMS) if not terms else [list(v) for v in terms]
    if len(rows) != len(TERMS):
        raise BagRecordError("terms: expected %d vectors (%s), got %r"
                             % (len(TERMS), ", ".join(TERMS), terms))
    out = {"mode": getattr(mode, "value", mode), "torques": list(torques),
           "release_brakes": release_brakes, "f_com": list(f_com), "reason": reason,
           "sequence": sequence, "tick": tick}  # type: Fields
    out.update(zip(TERMS, rows))
    return out


def link_fields(state: Any, missed: int, attempts: int, error: str = "", tick: int = 0,
                tick_time: float = 0.0, fresh: bool = True,
                telemetry_age: Optional[float] = 0.0) -> Fields:
    """omnid/LinkRecord: state ('ok', ... or a LinkState), consecutive missed ticks, polls sent
    this tick, the link's last error; the tick's input: its number, its clock (s), whether its
    telemetry was fresh, that telemetry's age (s; None: no telemetry yet, NaN)."""
    return {"state": getattr(state, "value", state), "missed_ticks": missed,
            "attempts": attempts, "error": error, "tick": tick, "tick_time": tick_time,
            "fresh": fresh, "telemetry_age": math.nan if telemetry_age is None else telemetry_age}


def request_fields(tick: int, mode: str, accepted: bool, reason: str) -> Fields:
    """omnid/ModeRequestRecord: the arm mode asked for (its value), the control tick it was
    applied before, the controller's answer."""
    return {"tick": tick, "mode": mode, "accepted": accepted, "reason": reason}


def input_fields(tick: int, kind: str, data: Dict[str, Any], accepted: bool,
                 reason: str) -> Fields:
    """omnid/ArmInputRecord on delta/input: an input (omnid.driver.arm.INPUT_KINDS) applied
    before control tick ``tick``, its data as JSON (keys sorted)."""
    return {"tick": tick, "kind": kind, "data_json": json.dumps(data, sort_keys=True),
            "accepted": accepted, "reason": reason}


def gains_fields(controller: str, tick: int, changes: Dict[str, float], accepted: bool,
                 reason: str, gains: Dict[str, float]) -> Fields:
    """omnid/GainsRecord on delta/gains (controller 'arm') or base/gains ('recenter'): a retune
    applied before control tick ``tick`` (omnid.driver's Retune), the dicts as JSON."""
    for what, d in (("changes", changes), ("gains", gains)):
        if not (isinstance(d, dict) and all(isinstance(k, str) for k in d)):
            raise BagRecordError("%s: expected a dict of gain names, got %r" % (what, d))
    return {"controller": controller, "tick": tick,
            "changes_json": json.dumps(changes, sort_keys=True), "accepted": bool(accepted),
            "reason": reason, "gains_json": json.dumps(gains, sort_keys=True)}


def snapshot_fields(controller: str, tick: int, state: Any) -> Fields:
    """omnid/ControllerSnapshot: a controller's ``snapshot()`` dict (or its JSON text), taken
    before control tick ``tick``, written as JSON with its keys sorted and every float exactly
    (non-finite ones as NaN and Infinity, which Python's json reads back)."""
    if isinstance(state, str):
        if not isinstance(json.loads(state), dict):
            raise BagRecordError("state: expected the JSON of a snapshot dict, got %r" % (state,))
        text = state
    elif isinstance(state, dict):
        text = json.dumps(state, sort_keys=True)
    else:
        raise BagRecordError("state: expected a snapshot dict or its JSON, got %r" % (state,))
    return {"controller": controller, "state_json": text, "tick": tick}


def calibration_fields(step: Any) -> Fields:
    """omnid/CalibrationStep on delta/calibration: one tick of the robot calibration routine (an
    omnid.driver.robot_calibration.Step)."""
    return {"tick": step.tick, "stage": step.stage, "load_kg": step.load_kg,
            "state": step.state, "prompt": step.prompt, "reason": step.reason}


def arm_tick_records(r: Any, sequence: int, attempts: int,
                     error: str) -> List[Tuple[str, Fields]]:
    """Every record of the arm tick ``r`` (an ArmTick), in the order the node publishes them:
    the calibration routine's step, the inputs, the snapshot, the mode requests, the retunes,
    the fresh telemetry, the command (sent under link ``sequence``) and the link's tick
    (``attempts`` polls, its last ``error``, recorded only while it is not ok)."""
    out = []  # type: List[Tuple[str, Fields]]
    if r.calibration is not None:
        out.append((T.DELTA_CALIBRATION, calibration_fields(r.calibration)))
    for kind, data, accepted, reason in r.inputs:
        out.append((T.DELTA_INPUT, input_fields(r.tick, kind, data, accepted, reason)))
    if r.snapshot is not None:
        out.append((T.SNAPSHOT, snapshot_fields("arm", r.tick, r.snapshot)))
    for mode, accepted, reason in r.requests:
        out.append((T.MODE_REQUEST, request_fields(r.tick, mode, accepted, reason)))
    for changes, accepted, reason, after in r.retunes:
        out.append((T.DELTA_GAINS, gains_fields("arm", r.tick, changes, accepted, reason, after)))
    if r.telemetry is not None and r.fresh:
        out.append((T.DELTA_RAW, raw_fields(r.telemetry, r.tick)))
    c = r.command
    out.append((T.DELTA_COMMAND, command_fields(c.mode, c.torques, c.release_brakes, c.f_com,
                                                c.reason, sequence, r.tick, r.terms)))
    state = r.link_state.value
    out.append((T.DELTA_LINK, link_fields(state, r.missed_ticks, attempts,
                                          error if state != "ok" else "", r.tick, r.time,
                                          r.fresh, r.telemetry_age)))
    return out


# -- the fields' checks (the recorder's; every record type's, these in SPEC) ---------------------

def _is_int(v: object) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_))


def _is_real(v: object) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_))


def check_uint(value: object, bits: int, what: str) -> int:
    if not _is_int(value) or not 0 <= value < (1 << bits):  # type: ignore[operator]
        raise BagRecordError("%s: expected an integer 0..%d, got %r"
                             % (what, (1 << bits) - 1, value))
    return int(value)  # type: ignore[call-overload]


def check_real(value: object, what: str) -> float:
    if not _is_real(value):
        raise BagRecordError("%s: expected a number, got %r" % (what, value))
    return float(value)  # type: ignore[arg-type]


def check_values(values: object, n: int, what: str) -> List[object]:
    if isinstance(values, (str, bytes)):
        raise BagRecordError("%s: expected %d values, got %r" % (what, n, values))
    try:
        out = list(values)  # type: ignore[call-overload]
    except TypeError:
        raise BagRecordError("%s: expected %d values, got %r" % (what, n, values))
    if len(out) != n:
        raise BagRecordError("%s: expected %d values, got %d: %r" % (what, n, len(out), values))
    return out


def check_uints(values: object, n: int, bits: int, what: str, dtype: Any) -> np.ndarray:
    return np.array([check_uint(v, bits, what) for v in check_values(values, n, what)],
                    dtype=dtype)


def check_reals(values: object, n: int, what: str, dtype: Any = np.float64) -> np.ndarray:
    return np.array([check_real(v, what) for v in check_values(values, n, what)], dtype=dtype)


def check_text(value: object, what: str) -> str:
    # An enum (ArmMode, LinkState) is recorded by its string value.
    value = getattr(value, "value", value)
    if not isinstance(value, str):
        raise BagRecordError("%s: expected a string, got %r" % (what, value))
    return value


def check_flag(value: object, what: str) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise BagRecordError("%s: expected True or False, got %r" % (what, value))
    return bool(value)


def _choice(options: Sequence[str]) -> Check:
    def check(value: object, what: str) -> str:
        name = check_text(value, what)
        if name not in options:
            raise BagRecordError("%s: expected one of %s, got %r"
                                 % (what, ", ".join(options), name))
        return name
    return check


def _uint(bits: int) -> Check:
    return lambda v, what: check_uint(v, bits, what)


def _uints(n: int, bits: int, dtype: Any) -> Check:
    return lambda v, what: check_uints(v, n, bits, what, dtype)


def _reals(n: int, dtype: Any = np.float64) -> Check:
    return lambda v, what: check_reals(v, n, what, dtype)


def _flag_of_any(value: object, what: str) -> bool:
    return bool(value)  # (GainsRecord.accepted: as the recorder always took it)


U32, V3 = _uint(32), _reals(3)
SPEC = {
    "omnid/msg/DeltaRawTelemetry": (
        ("proximal_ticks", _uints(3, 32, np.uint32)),
        ("actuator_ticks", _uints(3, 32, np.uint32)), ("gimbal_ticks", _uints(3, 16, np.uint16)),
        ("joint_torques", _reals(3, np.float32)), ("status", _uint(16)),
        ("applied_sequence", U32), ("firmware_time_us", U32), ("poll_sequence", U32),
        ("tick", U32)),
    "omnid/msg/DeltaCommandRecord": (
        ("mode", check_text), ("torques", V3), ("release_brakes", check_flag), ("f_com", V3),
        ("reason", check_text), ("sequence", U32), ("tick", U32))
    + tuple((k, V3) for k in TERMS),
    "omnid/msg/LinkRecord": (
        ("state", check_text), ("missed_ticks", U32), ("attempts", _uint(16)),
        ("error", check_text), ("tick", U32), ("tick_time", check_real), ("fresh", check_flag),
        ("telemetry_age", check_real)),
    "omnid/msg/ModeRequestRecord": (
        ("tick", U32), ("mode", check_text), ("accepted", check_flag), ("reason", check_text)),
    "omnid/msg/ArmInputRecord": (
        ("tick", U32), ("kind", _choice(INPUT_KINDS)), ("data_json", check_text),
        ("accepted", check_flag), ("reason", check_text)),
    "omnid/msg/GainsRecord": (
        ("controller", _choice(T.SNAPSHOT_CONTROLLERS)), ("tick", U32),
        ("changes_json", check_text), ("accepted", _flag_of_any), ("reason", check_text),
        ("gains_json", check_text)),
    "omnid/msg/ControllerSnapshot": (
        ("controller", _choice(T.SNAPSHOT_CONTROLLERS)), ("state_json", check_text),
        ("tick", U32)),
    "omnid/msg/CalibrationStep": (
        ("tick", U32), ("stage", check_text), ("load_kg", check_real), ("state", check_text),
        ("prompt", check_text), ("reason", check_text)),
}  # type: Dict[str, Tuple[Tuple[str, Check], ...]]
"""Each record type's fields, in the .msg file's order, with the check that converts one."""


def checked(msgtype: str, fields: Fields) -> Fields:
    """``fields`` of a ``msgtype`` record checked and converted for the bag (integers in their
    width, vectors as numpy arrays of the message's dtype); BagRecordError names the field."""
    spec = SPEC[msgtype]
    missing = [name for name, _ in spec if name not in fields]
    extra = sorted(set(fields) - {name for name, _ in spec})
    if missing or extra:
        raise BagRecordError("%s: fields %s missing, %s unknown" % (msgtype, missing, extra))
    return {name: check(fields[name], name) for name, check in spec}
