"""sim_node's sim/realtime status (omnid.nodes.sim_node_status): real time, or late in a second
that slipped or lagged past LAG_WARN; each watchdog trip said in the second it came, the last
one kept in the values.  Pure: no ROS."""
from omnid.nodes.sim_node_status import LAG_WARN, RealtimeStatus
from omnid.sim.realtime import Trip

NAMES = ["omnid1", "omnid2"]


def timing(slips=0, lag=0.001):
    return {"slips": slips, "slipped_s": 0.0, "lag_max_s": lag, "watchdog_trips": 0,
            "real_time_factor": 1.0}


def test_a_second_that_kept_the_wall_clock_is_real_time():
    status = RealtimeStatus(NAMES)
    warn, msg, values = status(timing(), [], "SCHED_FIFO 10", 12.34567)
    assert (warn, msg) == (False, "real time")
    assert values == dict(timing(), scheduling="SCHED_FIFO 10", sim_time_s=12.346)


def test_a_lag_past_lag_warn_or_a_slip_warns_once():
    status = RealtimeStatus(NAMES)
    warn, msg, _ = status(timing(lag=LAG_WARN + 0.0012), [], "off", 1.0)
    assert warn and msg == ("behind the wall clock (the machine is short of CPU): worst lag "
                            "6.2 ms")
    warn, msg, _ = status(timing(slips=1), [], "off", 2.0)
    assert warn and msg == ("behind the wall clock (the machine is short of CPU): worst lag "
                            "1.0 ms, slipped")
    warn, msg, _ = status(timing(slips=1), [], "off", 3.0)  # the same slip: said once
    assert (warn, msg) == (False, "real time")


def test_each_watchdog_trip_is_said_in_its_second_and_the_last_kept():
    status = RealtimeStatus(NAMES)
    trips = [Trip(1, "delta", 0.0504, 0.0621)]
    warn, msg, values = status(timing(), trips, "off", 1.0)
    assert warn and msg == ("real time; watchdog tripped: omnid2/delta 50 ms after its last "
                            "command (62 ms on the wall clock)")
    assert (values["last_trip"], values["last_trip_after_command_ms"],
            values["last_trip_after_command_wall_ms"]) == ("omnid2/delta", 50.4, 62.1)
    warn, msg, values = status(timing(), trips, "off", 2.0)  # no new trip: OK, the last kept
    assert (warn, msg, values["last_trip"]) == (False, "real time", "omnid2/delta")
    trips.append(Trip(0, "base", 0.051, 0.07))
    warn, msg, values = status(timing(), trips, "off", 3.0)
    assert warn and msg.endswith("omnid1/base 51 ms after its last command (70 ms on the "
                                 "wall clock)") and "omnid2" not in msg
    assert values["last_trip"] == "omnid1/base"
