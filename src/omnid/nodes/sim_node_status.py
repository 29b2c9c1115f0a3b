"""sim_node's sim/realtime status on /diagnostics, a second at a time: whether the emulated
hardware kept the wall clock, and every emulated firmware's watchdog trip since the last report
(which device, how long after its last command).  Pure: no ROS, tested on numbers.
"""
from typing import Any, Dict, Mapping, Sequence, Tuple

from omnid.sim.realtime import Trip

LAG_WARN = 0.005
"""s behind the wall clock past which a second of the simulator's loop counts as late (the
drivers wait 4 ms for a reply)."""


class RealtimeStatus:
    """Each second's status from RealTimeTeam's figures; it remembers the slips and trips it has
    reported, so each is said in the second it happened."""

    def __init__(self, names: Sequence[str]) -> None:
        self.names = list(names)  # the robots, by index (a Trip's robot)
        self.slips_reported = 0
        self.trips_reported = 0

    def __call__(self, timing: Mapping[str, Any], trips: Sequence[Trip], scheduling: str,
                 sim_time: float) -> Tuple[bool, str, Dict[str, Any]]:
        """(warn, message, values) for ``timing`` (RealTimeTeam.timing()), every trip so far,
        the loop's scheduling and the simulated time (s): warn for a second in which the loop
        slipped or lagged past LAG_WARN, or a watchdog tripped."""
        slipped = timing["slips"] > self.slips_reported
        self.slips_reported = timing["slips"]
        late = slipped or timing["lag_max_s"] > LAG_WARN
        msg = ("behind the wall clock (the machine is short of CPU): worst lag %.1f ms%s"
               % (1e3 * timing["lag_max_s"], ", slipped" if slipped else "")) if late \
            else "real time"
        new = list(trips[self.trips_reported:])
        self.trips_reported += len(new)
        if new:  # an emulated device's watchdog: its host left it without a command
            msg += "; watchdog tripped: %s" % ", ".join(
                "%s/%s %.0f ms after its last command (%.0f ms on the wall clock)"
                % (self.names[tr.robot], tr.device, 1e3 * tr.firmware_s, 1e3 * tr.wall_s)
                for tr in new)
        values = dict(timing, scheduling=scheduling, sim_time_s=round(sim_time, 3))
        if trips:  # the last trip: which device, how long after its last command
            tr = trips[-1]
            values.update(last_trip="%s/%s" % (self.names[tr.robot], tr.device),
                          last_trip_after_command_ms=round(1e3 * tr.firmware_s, 1),
                          last_trip_after_command_wall_ms=round(1e3 * tr.wall_s, 1))
        return late or bool(new), msg, values
