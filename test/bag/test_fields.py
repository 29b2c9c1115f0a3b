"""One record builder (omnid.bag.fields): the node's messages and the bag's records, one mapping.

Each record type's fields are the .msg file's, in its order; every record of a simulated team's
arm ticks (a float start-up, a set point refused, a retune, a snapshot) passes the recorder's
checks, and written with ``BagRecorder.arm_tick`` it reads back field for field; the driver's
``apply_input`` takes each recorded input kind to the same request its named method queues.
"""
import math
import os
import re

import numpy as np
import pytest

from omnid.bag import fields as F
from omnid.bag import topics as T
from omnid.bag.record import BagRecorder, read_bag
from omnid.config import default_config_dir, load_payload, load_robot_config
from omnid.control.arm_controller import Mode
from omnid.driver.arm import INPUT_KINDS
from omnid.sim import plant_errors
from omnid.sim.batch import build_team
from omnid.tools.layers import repository_root

CFG = load_robot_config()
PVC = load_payload(os.path.join(default_config_dir(), "payloads", "pvc_pipes.yaml"))
PAPER = plant_errors.load(os.path.join(default_config_dir(), "sim", "paper_plant.yaml"))
TYPES = {topic: typename for topic, typename, _ in T.ROBOT_TOPICS}


def msg_fields(typename):
    """The field names of ``omnid/X``'s .msg file, in order, without the header."""
    path = os.path.join(repository_root(), "msg", typename.split("/")[-1] + ".msg")
    names = []
    for line in open(path, encoding="utf-8"):
        line = line.split("#")[0].strip()
        if line and "=" not in line:
            names.append(line.split()[1])
    return [n for n in names if n != "header"]


@pytest.mark.parametrize("msgtype", sorted(F.SPEC))
def test_each_record_s_fields_are_its_msg_file_s(msgtype):
    assert [name for name, _ in F.SPEC[msgtype]] == msg_fields(msgtype.replace("/msg/", "/"))


@pytest.fixture(scope="module")
def ticks():
    """Robot 1's arm ticks of a PVC team: idle, a float request, a refused set point, a retune."""
    sim = build_team(CFG, PVC, PAPER)
    sim.links[0].driver.snapshot_every = 50
    out = []
    for k in range(160):
        if k == 5:
            sim.request(Mode.FLOAT)
        else:
            if k == 20:
                sim.links[0].driver.set_point((5.0, 0.0, 0.0))  # outside the workspace: refused
            if k == 30:
                sim.links[0].driver.retune({"wrist_damping": 2.0})
            sim.control_step()
        out.append(sim.links[0].driver.last)
    return out


def test_every_record_of_a_team_s_ticks_passes_the_recorder_s_checks(ticks):
    seen = set()
    for r in ticks:
        records = F.arm_tick_records(r, 7, 1, "")
        assert [topic for topic, _ in records][-2:] == [T.DELTA_COMMAND, T.DELTA_LINK]
        for topic, fields in records:
            F.checked(TYPES[topic].replace("/", "/msg/"), fields)
            seen.add(topic)
    assert {T.DELTA_RAW, T.DELTA_COMMAND, T.DELTA_LINK, T.MODE_REQUEST, T.DELTA_INPUT,
            T.DELTA_GAINS, T.SNAPSHOT} <= seen
    refused = [f for r in ticks for topic, f in F.arm_tick_records(r, 7, 1, "")
               if topic == T.DELTA_INPUT]
    assert refused and not refused[0]["accepted"] and "outside" in refused[0]["reason"]


def test_a_bag_of_them_reads_back_field_for_field(ticks, tmp_path):
    path = str(tmp_path / "ticks.bag")
    rec = BagRecorder(path, ["omnid1"])
    expected = []
    for k, r in enumerate(ticks):
        rec.arm_tick(0.01 * k, "omnid1", r, sequence=k, attempts=1, error="")
        expected += [("/omnid1/" + topic, f) for topic, f in F.arm_tick_records(r, k, 1, "")]
    rec.close()
    got = [(m.topic, m.message) for m in read_bag(path)]
    key = sorted(range(len(expected)), key=lambda i: expected[i][0])
    assert sorted(t for t, _ in got) == sorted(t for t, _ in expected)
    by_topic = {}
    for topic, msg in got:
        by_topic.setdefault(topic, []).append(msg)
    for topic, fields in (expected[i] for i in key):
        msg = by_topic[topic].pop(0)
        for name, value in fields.items():
            back = getattr(msg, name)
            if isinstance(back, np.ndarray):
                assert np.array_equal(back, np.asarray(value, dtype=back.dtype)), name
            elif isinstance(value, float) and math.isnan(value):
                assert math.isnan(back)
            else:
                assert back == value, (topic, name)
    assert not any(by_topic.values())  # (and nothing more)


def test_a_wrong_field_is_refused_naming_it():
    fields = F.command_fields("torque", (0.0, 0.0), False, (0.0, 0.0, 0.0), "", 1, 2)
    with pytest.raises(F.BagRecordError, match="torques: expected 3 values"):
        F.checked("omnid/msg/DeltaCommandRecord", fields)
    with pytest.raises(F.BagRecordError, match="kind: expected one of"):
        F.checked("omnid/msg/ArmInputRecord", F.input_fields(1, "jump", {}, True, ""))
    with pytest.raises(F.BagRecordError, match="tick: expected an integer 0..4294967295"):
        F.checked("omnid/msg/ModeRequestRecord", F.request_fields(-1, "float", True, ""))


RECORDED = {"set_point": {"point": [0.01, 0.0, 0.3]},
            "trajectory": {"waypoints": [[0.0, [0.0, 0.0, 0.3]], [1.0, [0.01, 0.0, 0.3]]],
                           "shape": "cubic"},
            "estop": {"pressed": True, "who": "the stop service"},
            "team_stop": {"reason": "omnid2 stopped"}, "resume": {}, "enable": {"held": True},
            "heartbeat": {}, "base_twist": {"twist": [0.1, 0.0, 0.05]}}


@pytest.mark.parametrize("kind", INPUT_KINDS)
def test_apply_input_queues_what_the_named_method_queues(kind):
    assert set(RECORDED) == set(INPUT_KINDS)
    data = RECORDED[kind]
    sim = build_team(CFG, PVC, PAPER)
    a, b = sim.links[0].driver, sim.links[1].driver
    got = a.apply_input(kind, data)
    named = {"set_point": lambda: b.set_point(data["point"]),
             "trajectory": lambda: b.follow(data["waypoints"], data["shape"]),
             "estop": lambda: b.estop(data["pressed"], data["who"]),
             "team_stop": lambda: b.team_stop(data["reason"]), "resume": b.resume,
             "enable": lambda: b.enable(data["held"]), "heartbeat": b.heartbeat,
             "base_twist": lambda: b.base_twist(data["twist"])}[kind]()
    if kind == "base_twist":
        assert got is None and named is None and a._twist == b._twist == data["twist"]
    else:
        assert (got.kind, got.data) == (named.kind, named.data) and got.data == data


def test_apply_input_refuses_a_kind_that_is_not_one():
    sim = build_team(CFG, PVC, PAPER)
    with pytest.raises(ValueError, match=re.escape("expected one of set_point")):
        sim.links[0].driver.apply_input("calibration", {})
