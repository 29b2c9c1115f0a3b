"""The bag recorder: a two-robot session written with rosbags, read back with read_bag, and, where
the ROS Python's ``rosbag`` imports, opened with ``rosbag.Bag`` and described by ``rosbag info``."""
import json
import math
import random
import re
import shutil
import subprocess
from pathlib import Path
from typing import Any, Callable, Dict, List, Tuple

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

# The recorder is rosbags, installed in both test venvs (deps/requirements*.txt): a Python
# without it fails here rather than skipping.
from rosbags.rosbag1 import Reader  # noqa: E402

from omnid.bag import topics as T  # noqa: E402
from omnid.bag.record import (  # noqa: E402
    BagReadError,
    BagRecorder,
    BagRecordError,
    make_typestore,
    package_msg_dir,
    read_bag,
    snapshot_state,
    to_ns,
    to_seconds,
)
from omnid.control.types import ArmCommand, ArmMode  # noqa: E402
from omnid.driver.robot_calibration import STAGES, STATES, Step  # noqa: E402
from omnid.link.messages import DeltaTelemetry  # noqa: E402
from omnid.link.poller import LinkState  # noqa: E402

ROBOTS = ["omnid1", "omnid2"]
PER_KIND = 150  # records of each kind per robot (and of each session-wide kind)
CHUNK = 1 << 16  # bytes: the session's bag has several chunks
ROOT = Path(__file__).resolve().parents[2]
CUSTOM = ("ControllerSnapshot", "DeltaRawTelemetry", "DeltaCommandRecord", "DeltaState",
          "GainsRecord", "LinkRecord", "ModeRequestRecord", "TeamState", "ArmInputRecord",
          "BaseTickRecord", "CalibrationStep", "SafetyState", "TeamStop")

# --- a session: every record as (topic, ns, the call that writes it, the fields expected) ------

Record = Tuple[str, int, Callable[[BagRecorder], None], Dict[str, Any]]


def _session() -> List[Record]:
    """PER_KIND records of each kind and robot, at distinct times (ns)."""
    rng = random.Random(7)
    kinds = len(T.ROBOT_TOPICS) * len(ROBOTS) + 2
    times = rng.sample(range(1, 600 * 10 ** 9), kinds * PER_KIND + 1)  # within 600 s, distinct
    records = []  # type: List[Record]

    def f3() -> List[float]:
        return [rng.uniform(-50, 50) for _ in range(3)]

    def add(topic: str, call: Callable[[BagRecorder, float], None], expect: Dict[str, Any]) -> None:
        ns = times.pop()
        records.append((topic, ns, lambda r: call(r, to_seconds(ns)), expect))

    for robot in ROBOTS:
        for _ in range(PER_KIND):
            tel = DeltaTelemetry(tuple(rng.randrange(1 << 23) for _ in range(3)),
                                 tuple(rng.randrange(1 << 23) for _ in range(3)),
                                 tuple(rng.randrange(1 << 12) for _ in range(3)),
                                 tuple(float(np.float32(x)) for x in f3()),
                                 rng.randrange(1 << 7), rng.randrange(1 << 16),
                                 rng.randrange(1 << 32), rng.randrange(1 << 16))
            add(T.robot_topic(robot, T.DELTA_RAW),
                lambda r, t, robot=robot, tel=tel: r.raw_telemetry_of(t, robot, tel),
                {"proximal_ticks": list(tel.proximal_ticks), "actuator_ticks": list(tel.actuator_ticks),
                 "gimbal_ticks": list(tel.gimbal_ticks), "joint_torques": list(tel.joint_torques),
                 "status": tel.status, "applied_sequence": tel.applied_sequence,
                 "firmware_time_us": tel.firmware_time_us, "poll_sequence": tel.poll_sequence})

            cmd = ArmCommand(rng.choice(list(ArmMode)), tuple(f3()), tuple(f3()),
                             rng.choice(["", "start-up: braked until a mode is requested",
                                         "démo ≥ 5 N"]),
                             rng.random() < 0.5)
            seq = rng.randrange(1 << 16)
            add(T.robot_topic(robot, T.DELTA_COMMAND),
                lambda r, t, robot=robot, cmd=cmd, seq=seq: r.command_of(t, robot, cmd, seq),
                {"mode": cmd.mode.value, "torques": list(cmd.torques),
                 "release_brakes": cmd.release_brakes, "f_com": list(cmd.f_com),
                 "reason": cmd.reason, "sequence": seq})

            state, missed, attempts = rng.choice(list(LinkState)), rng.randrange(100), rng.randrange(1, 4)
            error = rng.choice(["", "no telemetry for 0.510 s"])
            add(T.robot_topic(robot, T.DELTA_LINK),
                lambda r, t, robot=robot, a=(state, missed, attempts, error): r.link(t, robot, *a),
                {"state": state.value, "missed_ticks": missed, "attempts": attempts, "error": error})

            theta, phi, alpha, tau = f3(), f3(), f3(), f3()
            add(T.robot_topic(robot, T.JOINT_STATES),
                lambda r, t, robot=robot, a=(theta, phi, alpha, tau): r.joint_states(t, robot, *a),
                {"name": T.joint_names(robot), "position": theta + phi + alpha, "velocity": [],
                 "effort": tau + tau + [0.0, 0.0, 0.0]})

            f = f3()
            add(T.robot_topic(robot, T.DELTA_WRENCH), lambda r, t, robot=robot, f=f: r.wrench(t, robot, f),
                {"frame_id": robot + "/delta_base", "force": f, "torque": [0.0, 0.0, 0.0]})

            v = f3()
            add(T.robot_topic(robot, T.BASE_CMD_VEL), lambda r, t, robot=robot, v=v: r.twist(t, robot, *v),
                {"linear": [v[0], v[1], 0.0], "angular": [0.0, 0.0, v[2]]})

            pose, vel = [rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-math.pi, math.pi)], f3()
            add(T.robot_topic(robot, T.ODOM), lambda r, t, robot=robot, a=pose + vel: r.odom(t, robot, *a),
                {"frame_id": robot + "/odom", "child_frame_id": robot + "/base_link", "pose": pose,
                 "linear": [vel[0], vel[1], 0.0], "angular": [0.0, 0.0, vel[2]]})

            text = rng.choice(["float", "gravity_comp", "impedance", "brake"])
            req = (text, rng.randrange(1 << 32), rng.random() < 0.5,
                   rng.choice(["", "refused float: no payload file"]))
            add(T.robot_topic(robot, T.MODE_REQUEST),
                lambda r, t, robot=robot, req=req: r.mode_request(t, robot, *req),
                {"mode": req[0], "tick": req[1], "accepted": req[2], "reason": req[3]})

            which = rng.choice(T.SNAPSHOT_CONTROLLERS)
            state = {"controller": which, "version": 1, "t_prev": rng.uniform(0, 600),
                     "rate": f3(), "nested": {"n": rng.randrange(100), "done": None,
                                              "mode": rng.choice(["float", "brake"])},
                     "tiny": 5e-324, "negative_zero": -0.0, "flag": rng.random() < 0.5}
            tick = rng.randrange(1 << 32)
            add(T.robot_topic(robot, T.SNAPSHOT),
                lambda r, t, robot=robot, a=(which, state, tick):
                    r.controller_snapshot(t, robot, *a),
                {"controller": which, "state": state, "tick": tick})

            bt = (rng.randrange(1 << 32), rng.uniform(0, 600), "ok", True, "recenter",
                  [rng.uniform(0, 600)] + f3() + [True], None, f3(), f3(), "")
            add(T.robot_topic(robot, T.BASE_TICK),
                lambda r, t, robot=robot, bt=bt: r.base_tick(t, robot, *bt),
                {"tick": bt[0], "tick_time": bt[1], "wrist": bt[5][1:4], "compliant": True,
                 "has_cmd_vel": False, "pose": bt[7], "twist": bt[8]})
            bs = {"controller": "recenter", "version": 1, "t_prev": 1.5, "rate": f3(),
                  "error_prev": f3(), "command": f3(), "gains": {"kp_xy": 1.5}}
            add(T.robot_topic(robot, T.BASE_SNAPSHOT),
                lambda r, t, robot=robot, bs=bs: r.base_snapshot(t, robot, bs, 7),
                {"controller": "recenter", "state": bs, "tick": 7})
            step = Step(rng.randrange(1 << 32), rng.choice(STAGES), rng.uniform(0, 5),
                        rng.choice(STATES), rng.choice(["", "Hang 1.5 kg"]),
                        rng.choice(["", "not still"]))
            add(T.robot_topic(robot, T.DELTA_CALIBRATION),
                lambda r, t, robot=robot, step=step: r.calibration_step(t, robot, step),
                {"tick": step.tick, "stage": step.stage, "load_kg": step.load_kg,
                 "state": step.state, "prompt": step.prompt, "reason": step.reason})
            data = {"point": f3()}
            inp = (rng.randrange(1 << 32), "set_point", data, rng.random() < 0.5, "")
            add(T.robot_topic(robot, T.DELTA_INPUT),
                lambda r, t, robot=robot, inp=inp: r.arm_input(t, robot, *inp),
                {"tick": inp[0], "kind": "set_point", "data": data, "accepted": inp[3],
                 "reason": ""})
            for which, topic in (("arm", T.DELTA_GAINS), ("recenter", T.BASE_GAINS)):
                changes, after = {"kp_xy": rng.uniform(0, 5)}, {"kp_xy": 1.5, "kd_xy": 0.1}
                accepted, reason = rng.random() < 0.5, rng.choice(["", "gain kp_xy: outside"])
                tick = rng.randrange(1 << 32)
                add(T.robot_topic(robot, topic),
                    lambda r, t, robot=robot, a=(which, tick, changes, accepted, reason, after):
                        r.gains_record(t, robot, *a),
                    {"controller": which, "tick": tick, "changes": changes, "accepted": accepted,
                     "reason": reason, "gains": after})

    for _ in range(PER_KIND):
        p, q = f3(), [rng.uniform(-1, 1) for _ in range(4)]
        add(T.PAYLOAD_TRUTH, lambda r, t, p=p, q=q: r.payload_truth(t, p, q),
            {"frame_id": "world", "position": p, "orientation": q})
        f, tq = f3(), f3()
        add(T.HUMAN_WRENCH, lambda r, t, f=f, tq=tq: r.human_wrench(t, f, tq),
            {"frame_id": "world", "force": f, "torque": tq})
    yaml_text = "robot:\n  name: omnid\n  delta: {distal_length: 0.368}\n"
    add(T.CONFIG, lambda r, t: r.config(t, yaml_text), {"data": yaml_text})
    # Written in time order topic by topic, the topics interleaved at random: read_bag must give
    # them in time order.
    queues = {}  # type: Dict[str, List[Record]]
    for r in sorted(records, key=lambda r: r[1]):
        queues.setdefault(r[0], []).append(r)
    order = [topic for topic, queue in queues.items() for _ in queue]
    rng.shuffle(order)
    return [queues[topic].pop(0) for topic in order]


def _xyz(v: Any) -> List[float]:
    return [v.x, v.y, v.z]


def _fields(topic: str, msg: Any) -> Dict[str, Any]:
    """The fields of a read message that _session's expectations name, as plain lists."""
    if topic.endswith("/delta/raw"):
        return {k: np.asarray(getattr(msg, k)).tolist() for k in (
            "proximal_ticks", "actuator_ticks", "gimbal_ticks", "joint_torques", "status",
            "applied_sequence", "firmware_time_us", "poll_sequence")}
    if topic.endswith("/delta/calibration"):
        return {k: getattr(msg, k) for k in ("tick", "stage", "load_kg", "state", "prompt",
                                             "reason")}
    if topic.endswith("/delta/input"):
        return {"tick": msg.tick, "kind": msg.kind, "data": json.loads(msg.data_json),
                "accepted": msg.accepted, "reason": msg.reason}
    if topic.endswith("/gains"):
        return {"controller": msg.controller, "tick": msg.tick,
                "changes": json.loads(msg.changes_json), "accepted": msg.accepted,
                "reason": msg.reason, "gains": json.loads(msg.gains_json)}
    if topic.endswith("/base/tick"):
        return {"tick": msg.tick, "tick_time": msg.tick_time, "wrist": msg.wrist.tolist(),
                "compliant": msg.compliant, "has_cmd_vel": msg.has_cmd_vel,
                "pose": msg.pose.tolist(), "twist": msg.twist.tolist()}
    if topic.endswith("/delta/snapshot") or topic.endswith("/base/snapshot"):
        return {"controller": msg.controller, "state": snapshot_state(msg), "tick": msg.tick}
    if topic.endswith("/delta/command"):
        return {"mode": msg.mode, "torques": msg.torques.tolist(), "release_brakes": msg.release_brakes,
                "f_com": msg.f_com.tolist(), "reason": msg.reason, "sequence": msg.sequence}
    if topic.endswith("/delta/link"):
        return {"state": msg.state, "missed_ticks": msg.missed_ticks, "attempts": msg.attempts,
                "error": msg.error}
    if topic.endswith("/joint_states"):
        return {"name": list(msg.name), "position": msg.position.tolist(),
                "velocity": msg.velocity.tolist(), "effort": msg.effort.tolist()}
    if topic.endswith("wrench"):
        return {"frame_id": msg.header.frame_id, "force": _xyz(msg.wrench.force),
                "torque": _xyz(msg.wrench.torque)}
    if topic.endswith("/cmd_vel"):
        return {"linear": _xyz(msg.linear), "angular": _xyz(msg.angular)}
    if topic.endswith("/odom"):
        q, p = msg.pose.pose.orientation, msg.pose.pose.position
        assert p.z == 0.0 and q.x == 0.0 and q.y == 0.0
        assert q.z ** 2 + q.w ** 2 == pytest.approx(1.0)
        return {"frame_id": msg.header.frame_id, "child_frame_id": msg.child_frame_id,
                "pose": [p.x, p.y, 2.0 * math.atan2(q.z, q.w)],
                "linear": _xyz(msg.twist.twist.linear), "angular": _xyz(msg.twist.twist.angular)}
    if topic == T.PAYLOAD_TRUTH:
        q = msg.pose.orientation
        return {"frame_id": msg.header.frame_id, "position": _xyz(msg.pose.position),
                "orientation": [q.x, q.y, q.z, q.w]}
    if topic.endswith("/delta/mode_request"):
        return {"mode": msg.mode, "tick": msg.tick, "accepted": msg.accepted,
                "reason": msg.reason}
    assert topic == T.CONFIG, topic
    return {"data": msg.data}


def _write(path: Path, records: List[Record]) -> BagRecorder:
    with BagRecorder(path, ROBOTS, chunk_size=CHUNK) as rec:
        for _, _, call, _ in records:
            call(rec)
    return rec


@pytest.fixture(scope="module")
def session(tmp_path_factory: Any) -> Tuple[Path, List[Record], BagRecorder]:
    records = _session()
    path = tmp_path_factory.mktemp("bag") / "session.bag"
    return path, records, _write(path, records)


# --- topics -------------------------------------------------------------------------------------

def test_session_topics_name_every_stream_per_robot():
    topics = T.session_topics(2)
    names = [t.name for t in topics]
    assert names[:15] == ["/omnid1/delta/raw", "/omnid1/delta/command", "/omnid1/delta/link",
                          "/omnid1/joint_states", "/omnid1/delta/wrench", "/omnid1/base/cmd_vel",
                          "/omnid1/odom", "/omnid1/delta/mode_request", "/omnid1/delta/snapshot",
                          "/omnid1/delta/input", "/omnid1/delta/gains", "/omnid1/base/gains",
                          "/omnid1/base/tick", "/omnid1/base/snapshot",
                          "/omnid1/delta/calibration"]
    assert names[15:30] == [n.replace("omnid1", "omnid2") for n in names[:15]]
    assert names[30:] == ["/payload/truth", "/human/wrench", "/omnid/config"]
    types = {t.name: t.msgtype for t in topics}
    assert types["/omnid2/delta/raw"] == "omnid/DeltaRawTelemetry"
    assert types["/omnid2/delta/gains"] == types["/omnid2/base/gains"] == "omnid/GainsRecord"
    assert types["/omnid1/joint_states"] == "sensor_msgs/JointState"
    assert types["/omnid1/odom"] == "nav_msgs/Odometry"
    assert types["/omnid2/delta/snapshot"] == "omnid/ControllerSnapshot"
    assert [t.name for t in topics if t.latched] == ["/omnid/config"]
    assert {t.robot for t in topics} == {"omnid1", "omnid2", None}
    assert T.session_topics(ROBOTS) == topics
    assert T.frame("omnid2", "base_link") == "omnid2/base_link"
    assert T.joint_names("omnid1")[::4] == ["omnid1/theta1", "omnid1/phi2", "omnid1/alpha_z"]
    for bad in (["omnid1", "omnid1"], ["omnid/1"], ["1omnid"], [""]):
        with pytest.raises(T.TopicError):
            T.session_topics(bad)


def test_every_topic_type_is_in_the_typestore():
    store = make_typestore()
    for topic in T.session_topics(1):
        assert topic.typename in store.types, topic
    assert sorted(p.stem for p in package_msg_dir().glob("*.msg")) == sorted(CUSTOM)


# --- time ---------------------------------------------------------------------------------------

@given(st.integers(0, 10 ** 5 * 10 ** 9))
def test_session_times_round_trip_to_the_ns(ns):
    assert to_ns(to_seconds(ns)) == ns


@given(st.integers(1_500_000_000 * 10 ** 9, (2 ** 32 - 1) * 10 ** 9))
def test_wall_clock_times_round_trip_within_half_a_microsecond(ns):
    # A float second near 2^32 s has a resolution of 2^-20 s (0.95 us); today's, 2^-22 s.
    assert abs(to_ns(to_seconds(ns)) - ns) <= 477


@pytest.mark.parametrize("t", [-1e-9, float("nan"), float("inf"), 2.0 ** 32, True, "1.0", None])
def test_times_outside_ros_time_are_refused(t):
    with pytest.raises(BagRecordError):
        to_ns(t)


# --- the session, through rosbags ---------------------------------------------------------------

def test_counts_of_the_session(session):
    path, records, rec = session
    expected = {}  # type: Dict[str, int]
    for topic, _, _, _ in records:
        expected[topic] = expected.get(topic, 0) + 1
    assert rec.counts == expected
    assert len(expected) == len(T.session_topics(ROBOTS))
    assert all(n == PER_KIND for topic, n in expected.items() if topic != T.CONFIG)
    assert expected[T.CONFIG] == 1
    assert rec.failures == {} and rec.closed
    assert "%d records on %d topics, 0 failed" % (len(records), len(expected)) in rec.summary()


def test_read_bag_gives_every_record_in_time_order_with_its_values(session):
    path, records, _ = session
    expected = sorted(records, key=lambda r: r[1])
    read = list(read_bag(path))
    assert [(m.topic, m.t) for m in read] == [(topic, to_seconds(ns)) for topic, ns, _, _ in expected]
    seqs = {}  # type: Dict[str, List[int]]
    for m, (topic, ns, _, expect) in zip(read, expected):
        got = _fields(topic, m.message)
        if topic.endswith("/odom"):
            assert got.pop("pose") == pytest.approx(expect["pose"], abs=1e-12)
            expect = {k: v for k, v in expect.items() if k != "pose"}
        assert got == expect, topic
        header = getattr(m.message, "header", None)
        if header is not None:
            assert (header.stamp.sec, header.stamp.nanosec) == divmod(ns, 10 ** 9)
            seqs.setdefault(topic, []).append(header.seq)
    # header.seq counts each topic's records from 1.
    # Twist and String have no header: cmd_vel (2 robots), config.
    assert len(seqs) == len(T.session_topics(ROBOTS)) - 3
    for topic, got in seqs.items():
        assert got == list(range(1, len(got) + 1)), topic
    with Reader(path) as reader:
        assert len(reader.chunk_infos) > 3


def test_read_bag_filters_topics(session):
    path, records, _ = session
    wanted = ["/omnid2/joint_states", T.CONFIG]
    read = list(read_bag(path, topics=wanted))
    assert {m.topic for m in read} == set(wanted)
    assert len(read) == PER_KIND + 1
    assert [m.t for m in read] == sorted(m.t for m in read)
    with pytest.raises(BagReadError):
        list(read_bag(path, topics=["/omnid3/odom"]))


# --- failures -----------------------------------------------------------------------------------

def test_a_record_that_cannot_be_written_is_counted_and_raised(tmp_path):
    path = tmp_path / "failures.bag"
    with BagRecorder(path, ROBOTS) as rec:
        rec.link(1.0, "omnid1", "ok", 0, 1)
        rec.config(0.5, "a: 1\n")
        bad = [
            (lambda: rec.link(2.0, "omnid3", "ok", 0, 1), "/omnid3/delta/link"),  # not a robot here
            (lambda: rec.link(-1.0, "omnid1", "ok", 0, 1), "/omnid1/delta/link"),  # before 1970
            (lambda: rec.link(2.0, "omnid1", "ok", -1, 1), "/omnid1/delta/link"),  # negative count
            (lambda: rec.raw_telemetry(2.0, "omnid2", [1, 2], [1, 2, 3], [1, 2, 3], [0, 0, 0], 0, 0, 0),
             "/omnid2/delta/raw"),  # two ticks for three joints
            (lambda: rec.raw_telemetry(2.0, "omnid2", [1, 2, 3], [1, 2, 3], [1, 2, 1 << 16], [0, 0, 0],
                                       0, 0, 0), "/omnid2/delta/raw"),  # beyond uint16
            (lambda: rec.command(2.0, "omnid1", "torque", [0, 0, 0], 1, [0, 0, 0], "", 0),
             "/omnid1/delta/command"),  # release_brakes must be a bool
            (lambda: rec.joint_states(2.0, "omnid1", [0] * 3, [0] * 3, "abc", [0] * 3),
             "/omnid1/joint_states"),
            (lambda: rec.config(3.0, "a: 2\n"), T.CONFIG),  # once per session
            (lambda: rec.link(0.9, "omnid1", "ok", 0, 1), "/omnid1/delta/link"),  # before t=1.0
        ]
        for call, topic in bad:
            with pytest.raises(BagRecordError) as err:
                call()
            assert err.value.args[0].startswith(topic), err.value
            assert rec.last_error == err.value.args[0]
        rec.link(1.0, "omnid1", "ok", 0, 2)  # the same time again is in order
        rec.link(0.9, "omnid2", "ok", 0, 1)  # another topic: its own order
        rec.link(4.0, "omnid1", LinkState.STALE, 3, 3, "no reply")  # still recording
    assert rec.failures == {"/omnid3/delta/link": 1, "/omnid1/delta/link": 3, "/omnid2/delta/raw": 2,
                            "/omnid1/delta/command": 1, "/omnid1/joint_states": 1, T.CONFIG: 1}
    assert rec.counts == {"/omnid1/delta/link": 3, "/omnid2/delta/link": 1, T.CONFIG: 1}
    read = list(read_bag(path))
    assert [(m.topic, m.t) for m in read] == [
        (T.CONFIG, 0.5), ("/omnid2/delta/link", 0.9), ("/omnid1/delta/link", 1.0),
        ("/omnid1/delta/link", 1.0), ("/omnid1/delta/link", 4.0)]
    assert [m.message.attempts for m in read[2:4]] == [1, 2]  # equal times: in write order
    assert (read[4].message.state, read[4].message.missed_ticks, read[4].message.error) == (
        "stale", 3, "no reply")
    with pytest.raises(BagRecordError):
        rec.link(5.0, "omnid1", "ok", 0, 1)  # closed
    assert rec.failures["/omnid1/delta/link"] == 4


def test_a_snapshot_that_cannot_be_written_is_counted_and_raised(tmp_path):
    class Broken:
        def snapshot(self):
            raise RuntimeError("no state")

    path = tmp_path / "snapshots.bag"
    topic = "/omnid1/delta/snapshot"
    with BagRecorder(path, ROBOTS) as rec:
        rec.controller_snapshot(1.0, "omnid1", "arm", {"controller": "arm"}, 7)
        bad = [
            lambda: rec.controller_snapshot(2.0, "omnid1", "base", {"a": 1}, 8),  # not a controller
            lambda: rec.controller_snapshot(2.0, "omnid1", "arm", "[1, 2]", 8),  # not an object
            lambda: rec.controller_snapshot(2.0, "omnid1", "arm", "{'a': 1}", 8),  # not JSON
            lambda: rec.controller_snapshot(2.0, "omnid1", "arm", [("a", 1)], 8),  # not a dict
            lambda: rec.controller_snapshot(2.0, "omnid1", "arm", {"a": object()}, 8),
            lambda: rec.controller_snapshot(2.0, "omnid1", "arm", {"a": 1}, 1 << 32),  # tick
            lambda: rec.controller_snapshot(2.0, "omnid1", "arm", {"a": 1}, -1),
            lambda: rec.controller_snapshot_of(2.0, "omnid1", "recenter", Broken(), 8),
        ]
        for call in bad:
            with pytest.raises(BagRecordError) as err:
                call()
            assert err.value.args[0].startswith(topic + " at t=2.0: "), err.value
        rec.controller_snapshot(3.0, "omnid1", "recenter", '{"b": [0.5, null]}', 9)
    assert rec.failures == {topic: len(bad)} and rec.counts == {topic: 2}
    read = [(m.t, m.message.controller, snapshot_state(m.message), m.message.tick)
            for m in read_bag(path)]
    assert read == [(1.0, "arm", {"controller": "arm"}, 7), (3.0, "recenter", {"b": [0.5, None]}, 9)]


def test_a_controller_snapshot_read_back_restores_the_controller_exactly(tmp_path):
    from omnid.config import load_robot_config
    from omnid.control.arm import ArmKinematics
    from omnid.control.arm_controller import ArmController, Mode
    from omnid.control.types import ArmMeasurement

    cfg = load_robot_config()
    kin = ArmKinematics(cfg.delta, cfg.masses)
    theta = np.array(cfg.delta.home_angles, dtype=float)
    snap = kin.evaluate(theta)
    tau = np.array(snap.joint_torques(np.add(kin.f_manip(snap), (0.0, 0.0, 7.0))))

    def m(k):
        th = theta + 1e-4 * math.sin(0.1 * k)
        return ArmMeasurement(0.01 * k, th, th + tau / cfg.sea.stiffness, np.zeros(3), tau)

    ctl = ArmController(kin, cfg.control)
    ctl.step(m(0))
    assert ctl.request(Mode.GRAVITY_COMP) == (True, "")
    for k in range(1, 40):  # the start-up's window is 0.5 s: in progress
        ctl.step(m(k))
    path = tmp_path / "one.bag"
    with BagRecorder(path, ["omnid1"]) as rec:
        rec.controller_snapshot_of(0.39, "omnid1", "arm", ctl, 40)
    (msg,) = read_bag(path)
    assert (msg.topic, msg.t, msg.message.controller, msg.message.tick) == (
        "/omnid1/delta/snapshot", 0.39, "arm", 40)
    assert msg.message.header.stamp.sec == 0 and msg.message.header.stamp.nanosec == 390000000
    fresh = ArmController(ArmKinematics(cfg.delta, cfg.masses), cfg.control)
    fresh.restore(snapshot_state(msg.message))
    assert fresh.snapshot() == ctl.snapshot()
    assert [fresh.step(m(k)) for k in range(40, 200)] == [ctl.step(m(k)) for k in range(40, 200)]
    assert ctl.mode is Mode.GRAVITY_COMP and ctl.running


def test_an_existing_file_is_never_overwritten(tmp_path):
    path = tmp_path / "kept.bag"
    path.write_bytes(b"not yours")
    with pytest.raises(BagRecordError):
        BagRecorder(path, ROBOTS)
    assert path.read_bytes() == b"not yours"


def test_leaving_on_an_exception_keeps_what_was_recorded(tmp_path):
    path = tmp_path / "crash.bag"
    with pytest.raises(RuntimeError):
        with BagRecorder(path, ["omnid1"]) as rec:
            rec.mode_request(1.0, "omnid1", "float")
            raise RuntimeError("the node died")
    assert [(m.topic, m.message.mode) for m in read_bag(path)] == [
        ("/omnid1/delta/mode_request", "float")]


# --- reading bags of other definitions ----------------------------------------------------------

def test_a_bag_of_another_definition_is_refused_not_misread(tmp_path):
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC)
    store.register(get_types_from_msg("uint16 status\n", "omnid/msg/DeltaRawTelemetry"))
    store.register(get_types_from_msg("std_msgs/Header header\nfloat64 level\n",
                                      "other_pkg/msg/Gauge"))
    path = tmp_path / "other.bag"
    writer = Writer(path)
    writer.open()
    gauge = writer.add_connection("/gauge", "other_pkg/msg/Gauge", typestore=store)
    ty = store.types
    msg = ty["other_pkg/msg/Gauge"](header=ty["std_msgs/msg/Header"](
        seq=1, stamp=ty["builtin_interfaces/msg/Time"](sec=3, nanosec=0), frame_id="g"), level=0.5)
    writer.write(gauge, 3 * 10 ** 9, bytes(store.serialize_ros1(msg, "other_pkg/msg/Gauge")))
    old = writer.add_connection("/omnid1/delta/raw", "omnid/msg/DeltaRawTelemetry", typestore=store)
    writer.write(old, 4 * 10 ** 9, bytes(store.serialize_ros1(
        ty["omnid/msg/DeltaRawTelemetry"](status=1), "omnid/msg/DeltaRawTelemetry")))
    writer.close()
    # A type the package does not define is read with the definition the bag carries.
    (m,) = read_bag(path, topics=["/gauge"])
    assert (m.t, m.message.level, m.message.header.frame_id) == (3.0, 0.5, "g")
    # One of the package's types, recorded with another definition, is refused.
    with pytest.raises(BagReadError, match="md5sum"):
        list(read_bag(path))


# --- the ROS side -------------------------------------------------------------------------------

def _genmsg_md5(name: str) -> str:
    """The md5sum catkin's message generation gives omnid/<name> (what the built class has)."""
    import genmsg
    import genmsg.gentools
    import genmsg.msg_loader
    import rospkg

    search = {"omnid": [str(package_msg_dir())],
              "std_msgs": [str(Path(rospkg.RosPack().get_path("std_msgs")) / "msg")]}
    ctx = genmsg.MsgContext.create_default()
    spec = genmsg.msg_loader.load_msg_by_type(ctx, "omnid/" + name, search)
    genmsg.msg_loader.load_depends(ctx, spec, search)
    return genmsg.gentools.compute_md5(ctx, spec)


def _devel_classes() -> Dict[str, Any]:
    """The omnid message classes catkin built in .ws/devel (those it has built), by type name."""
    import importlib.util

    out = {}
    devel = ROOT / ".ws" / "devel" / "lib" / "python3" / "dist-packages" / "omnid" / "msg"
    for name in CUSTOM:
        source = devel / ("_%s.py" % name)
        if source.is_file():
            spec = importlib.util.spec_from_file_location("omnid_devel_msg_" + name, str(source))
            module = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(module)  # type: ignore[union-attr]
            out["omnid/" + name] = getattr(module, name)
    return out


@pytest.mark.ros_python
def test_ros_rosbag_reads_the_session(session):
    # ROS's rosbag comes with the ROS Python's site-packages (the venv made from it): this test
    # runs in that run of the suite; the Python 3.8 run deselects the ros_python marker.
    import rosbag
    import roslib.message
    path, records, rec = session
    bag = rosbag.Bag(str(path))
    try:
        info = bag.get_type_and_topic_info()
        assert {topic: (i.msg_type, i.message_count) for topic, i in info.topics.items()} == {
            topic.name: (topic.msgtype, rec.counts[topic.name]) for topic in T.session_topics(ROBOTS)}
        # Every type's md5sum is the one ROS gives it: the installed classes' for ROS's types,
        # catkin's message generation's for omnid's (what the built classes have).
        for msgtype, md5sum in info.msg_types.items():
            if msgtype.startswith("omnid/"):
                assert md5sum == _genmsg_md5(msgtype.split("/")[1]), msgtype
            else:
                assert md5sum == roslib.message.get_message_class(msgtype)._md5sum, msgtype

        expected = sorted(records, key=lambda r: r[1])
        first = {}  # type: Dict[str, Tuple[int, Dict[str, Any]]]
        for topic, ns, _, expect in expected:
            first.setdefault(topic, (ns, expect))
        joint_topic, raw_topic = "/omnid2/joint_states", "/omnid1/delta/raw"
        # Deserialised by rosbag with the definitions the bag carries (no built messages needed).
        msgs = {}  # type: Dict[str, Any]
        for topic, msg, t in bag.read_messages(topics=[joint_topic, raw_topic]):
            if topic not in msgs:
                msgs[topic] = msg
                assert t.to_nsec() == first[topic][0] == msg.header.stamp.to_nsec()
        js, expect = msgs[joint_topic], first[joint_topic][1]
        assert list(js.name) == expect["name"]
        assert list(js.position) == expect["position"] and list(js.effort) == expect["effort"]
        assert list(js.velocity) == []
        raw, raw_expect = msgs[raw_topic], first[raw_topic][1]
        assert [list(raw.proximal_ticks), list(raw.actuator_ticks), list(raw.gimbal_ticks)] == [
            raw_expect["proximal_ticks"], raw_expect["actuator_ticks"], raw_expect["gimbal_ticks"]]
        assert list(raw.joint_torques) == raw_expect["joint_torques"]  # float32 values, exactly
        assert (raw.status, raw.applied_sequence, raw.firmware_time_us, raw.poll_sequence) == (
            raw_expect["status"], raw_expect["applied_sequence"], raw_expect["firmware_time_us"],
            raw_expect["poll_sequence"])
        assert raw._md5sum == _genmsg_md5("DeltaRawTelemetry")

        # The classes catkin built (in .ws/devel, for the types it has built) read the same bytes.
        built = _devel_classes()
        read = {}  # type: Dict[str, int]
        for topic, (datatype, data, md5sum, _, _), _ in bag.read_messages(raw=True):
            if datatype in built:
                cls = built[datatype]
                assert md5sum == cls._md5sum, datatype
                msg = cls().deserialize(data)
                read[datatype] = read.get(datatype, 0) + 1
                if topic == raw_topic and msg.header.stamp.to_nsec() == first[raw_topic][0]:
                    assert list(msg.proximal_ticks) == raw_expect["proximal_ticks"]
        expected_counts = {datatype: sum(rec.counts[t.name] for t in T.session_topics(ROBOTS)
                                         if t.msgtype == datatype) for datatype in built}
        assert read == {k: v for k, v in expected_counts.items() if v}  # DeltaState: not recorded
    finally:
        bag.close()

    rosbag_cmd = shutil.which("rosbag")
    assert rosbag_cmd, "rosbag (the command) is not on PATH"
    out = subprocess.run([rosbag_cmd, "info", str(path)], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, universal_newlines=True, timeout=30)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert "messages:    %d" % len(records) in lines, out.stdout
    rows = {}  # type: Dict[str, Tuple[int, str]]
    for line in lines[[i for i, line in enumerate(lines) if line.startswith("topics:")][0]:]:
        m = re.match(r"^(?:topics:)?\s+(\S+)\s+(\d+) msgs?\s+:\s+(\S+)", line)
        assert m, (line, out.stdout)
        rows[m.group(1)] = (int(m.group(2)), m.group(3))
    assert rows == {topic.name: (rec.counts[topic.name], topic.msgtype)
                    for topic in T.session_topics(ROBOTS)}, out.stdout


def test_the_command_record_names_the_controllers_terms():
    from omnid.bag.record import TERM_FIELDS
    from omnid.control.arm_controller import TERMS
    assert TERM_FIELDS == TERMS
