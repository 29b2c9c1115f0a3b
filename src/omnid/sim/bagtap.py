"""Record a simulated session into a bag, tick by tick (``omnid sim --bag OUT.bag``).

A BagTap is called by the team simulator after every control tick.  Per robot it records what a
replay needs and what the real nodes publish: the raw telemetry the controller consumed, the
command it sent (with the frame's sequence number), the joint states and the wrist force; for the
session, the payload's ground truth, the humans' wrench, and the resolved configuration once.
"""
import math
from typing import List, Optional

import numpy as np

from omnid.bag.record import BagRecorder
from omnid.bag.topics import robot_names


def _quaternion_xyzw(R) -> List[float]:
    m = np.asarray(R, dtype=float)
    w = math.sqrt(max(0.0, 1.0 + m[0, 0] + m[1, 1] + m[2, 2])) / 2.0
    x = math.copysign(math.sqrt(max(0.0, 1.0 + m[0, 0] - m[1, 1] - m[2, 2])) / 2.0, m[2, 1] - m[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1.0 - m[0, 0] + m[1, 1] - m[2, 2])) / 2.0, m[0, 2] - m[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1.0 - m[0, 0] - m[1, 1] + m[2, 2])) / 2.0, m[1, 0] - m[0, 1])
    return [x, y, z, w]


class BagTap:
    """tap(sim) after each control tick; close() when done (or use ``with``)."""

    def __init__(self, path: str, robots: int, config_yaml: Optional[str] = None) -> None:
        self.names = robot_names(robots)
        self.bag = BagRecorder(path, self.names)
        self._config = config_yaml
        self.ticks = 0

    def __call__(self, sim) -> None:
        t = float(sim.t)
        if self._config is not None:
            self.bag.config(t, self._config)
            self._config = None
        for name, link in zip(self.names, sim.links):
            raw = getattr(link, "last_telemetry", None)
            if raw is not None:
                self.bag.raw_telemetry_of(t, name, raw)
            state = link.last_state
            if state is not None:
                self.bag.joint_states(t, name, state.proximal_angles, state.actuator_angles,
                                      state.gimbal_angles, state.spring_torques)
            cmd = link.last_command
            if cmd is not None:
                self.bag.command_of(t, name, cmd, getattr(link, "last_command_sequence", 0))
                self.bag.wrench(t, name, cmd.f_com)
        body = sim.physics.body
        self.bag.payload_truth(t, list(body.p), _quaternion_xyzw(body.R))
        self.ticks += 1

    def close(self) -> None:
        self.bag.close()

    def __enter__(self) -> "BagTap":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
