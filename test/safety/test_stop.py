"""The stop latch: every source stops, only an explicit resume restarts, and not while a source
still asserts a stop."""
from omnid.safety.stop import StopConfig, StopLatch


def test_an_estop_stops_until_released_and_resumed():
    s = StopLatch()
    assert s.update(0.0) == (False, "")
    s.estop(1.0, True)
    assert s.update(1.01) == (True, "e-stop pressed") and s.since == 1.0
    assert s.source == "estop"
    assert s.resume(1.5) == (False, "cannot resume: e-stop pressed")
    s.estop(2.0, False)
    assert s.update(2.1)[0] is True  # releasing the button restarts nothing
    assert s.resume(2.2) == (True, "") and s.update(2.3) == (False, "")
    assert s.history == [(1.0, "e-stop pressed")]


def test_the_hold_must_come_within_its_bound():
    s = StopLatch(StopConfig(hold_within=0.1))
    s.fault(3.0, "oscillation")
    assert s.held_in_time(3.08) and not s.held_in_time(3.2)


def test_a_required_enabling_input_stops_when_released_or_not_heard():
    s = StopLatch(StopConfig(require_enable=True, enable_timeout=0.25))
    assert s.update(0.0) == (True, "the enabling input is released")
    s.enable(0.1, True)
    assert s.resume(0.15) == (True, "")
    assert s.update(0.3)[0] is False
    assert s.update(0.4) == (True, "the enabling input not heard for 0.30 s")
    s.enable(0.5, True)
    s.resume(0.5)
    s.enable(0.6, False)
    assert s.update(0.6) == (True, "the enabling input is released")
    assert s.resume(0.7)[0] is False


def test_team_stops_and_a_lost_heartbeat_only_with_coupling_on():
    off = StopLatch()
    off.team_stop(0.0, "omnid2 stopped: e-stop pressed")
    assert off.update(0.1)[0] is False  # each robot is safe on its own: no coupling, no stop
    on = StopLatch(StopConfig(team=True, heartbeat_timeout=0.5))
    for k in range(11):  # a second of steady beats arms the guard (ARM_SPAN)
        on.heartbeat(-1.0 + 0.1 * k)
    assert on.heartbeat_armed
    assert on.update(0.4)[0] is False
    assert on.update(0.6) == (True, "the team's heartbeat not heard for 0.60 s")
    assert on.source == "heartbeat"
    assert on.resume(0.7)[0] is False  # still not heard
    on.heartbeat(0.8)
    assert on.resume(0.8) == (True, "")
    on.team_stop(1.0, "omnid2 stopped: e-stop pressed")
    assert on.update(1.0) == (True, "omnid2 stopped: e-stop pressed")
    assert on.source == "team"  # a propagated stop: the node does not propagate it again
    assert on.resume(1.1) == (True, "")  # an explicit resume after the team's stop
