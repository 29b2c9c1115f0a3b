"""payload_calibration's view of the running team: every robot's subscriptions, each message
recorded in the bag as it arrives.

Per robot: its Delta node's latched configuration (``/<robot>/delta_node/config``), its tick's
records (``delta/command``, ``delta/raw``, ``delta/link``, ``delta/state``, joined by tick into
the routine's observations on ``ticks``: omnid.nodes.payload_calibration_messages) and
``delta/mode_request`` (a request taken: ``requests`` may send that robot's next).
"""
import queue
import threading
from typing import Any, Dict, List, Optional, Sequence, Tuple

import rosbag
import rospy
from std_msgs.msg import String

from omnid.msg import (
    DeltaCommandRecord,
    DeltaRawTelemetry,
    DeltaState,
    LinkRecord,
    ModeRequestRecord,
)
from omnid.nodes.payload_calibration_messages import RECORDS, TickJoiner, config_of
from omnid.team.mode_requests import ModeRequests

KINDS = dict(zip(RECORDS, (DeltaCommandRecord, DeltaRawTelemetry, LinkRecord, DeltaState)))
"""Each tick record's message type."""
TICKS = 10000
"""Observations the routine may lag behind by before more are dropped (counted: ``dropped``)."""


class LiveTeam:
    """The subscriptions and the bag, from construction until ``close``."""

    def __init__(self, robots: Sequence[str], bag_path: str) -> None:
        self.robots = list(robots)
        self.bag = rosbag.Bag(bag_path, "w")  # type: Optional[rosbag.Bag]
        self.lock = threading.Lock()
        self.configs = {}  # type: Dict[str, Dict[str, Any]]
        self.joiners = [TickJoiner() for _ in self.robots]
        self.ticks = queue.Queue(maxsize=TICKS)  # type: queue.Queue
        self.dropped = 0
        self.subs = []  # type: List[Any]
        self.requests: Optional[ModeRequests] = None  # told of each request taken
        for i, r in enumerate(self.robots):
            self.subs.append(rospy.Subscriber("/%s/delta_node/config" % r, String,
                                              self._config, callback_args=r, queue_size=1))
            self.subs.append(rospy.Subscriber("/%s/delta/mode_request" % r, ModeRequestRecord,
                                              self._taken, callback_args=r, queue_size=50))
            for rel in RECORDS:
                self.subs.append(rospy.Subscriber("/%s/%s" % (r, rel), KINDS[rel], self._tick,
                                                  callback_args=(i, rel), queue_size=200))

    def _record(self, topic: str, msg: Any) -> None:
        with self.lock:
            if self.bag is not None:
                self.bag.write(topic, msg, rospy.Time.now())

    def _config(self, msg: String, robot: str) -> None:
        self._record("/%s/delta_node/config" % robot, msg)
        data = config_of(msg.data)
        if data is not None:
            self.configs[robot] = data

    def _taken(self, msg: ModeRequestRecord, robot: str) -> None:
        requests = self.requests  # (the node applied a mode request: the next may be sent)
        if requests is not None:
            requests.taken(robot, msg.mode)

    def _tick(self, msg: Any, where: Tuple[int, str]) -> None:
        i, rel = where
        self._record("/%s/%s" % (self.robots[i], rel), msg)
        obs = self.joiners[i].add(rel, msg)
        if obs is not None:
            try:
                self.ticks.put_nowait((i, obs))
            except queue.Full:
                self.dropped += 1

    def close(self) -> None:
        subs, self.subs = self.subs, []
        for s in subs:
            s.unregister()
        with self.lock:
            if self.bag is not None:
                self.bag.close()
                self.bag = None
