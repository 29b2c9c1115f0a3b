"""The real-time simulator's clock on a machine short of CPU, and the demo's verdict on such a run.

RealTimeTeam._advance is driven with a made-up wall clock (no thread, no pty): behind the wall,
it steps at most ``catch_up`` ticks before it looks at the ports again; past ``max_lag`` it slips;
timing() reports the lag, the slips and the real-time factor.  omnid.tools.demo._kept_real_time
turns sim_node's reports and the drivers' diagnostics into "this run measured the machine".
"""
import os

import pytest

from omnid.config import default_config_dir, load_payload, load_robot_config
from omnid.sim import plant_errors
from omnid.sim.batch import build_team
from omnid.sim.realtime import RealTimeTeam
from omnid.tools.demo import LAG_VOID, VOID, _clock_since, _kept_real_time


@pytest.fixture
def team(tmp_path_factory):
    cfg = load_robot_config()
    payload = load_payload(os.path.join(default_config_dir(), "payloads", "pvc_pipes.yaml"))
    errors = plant_errors.load(os.path.join(default_config_dir(), "sim", "paper_plant.yaml"))
    return RealTimeTeam(build_team(cfg, payload, errors), str(tmp_path_factory.mktemp("links")))


def test_behind_the_wall_it_steps_a_chunk_then_looks_at_the_ports(team):
    hz = team.loop_hz
    start = team.tick
    team._t0 = 0.0
    now = (start + 10.5) / hz  # ten ticks due: 12.5 ms, under max_lag (20 ms = 16 ticks)
    assert team._advance(now) is True  # still behind after its chunk
    assert team.tick - start == team.catch_up == 2
    calls = 2
    while team._advance(now):
        calls += 1
    assert team.tick - start == 10 and calls == 5  # five chunks of two, the ports after each
    assert team.slips == 0
    assert team.lag_max == pytest.approx(10 / hz)


def test_past_max_lag_the_clock_slips_instead_of_bunching(team):
    hz = team.loop_hz
    start = team.tick
    team._t0 = 0.0
    now = (start + 100.5) / hz  # 125 ms behind: past the 20 ms max_lag
    assert team._advance(now) is False  # one tick, and the clock moved up to it
    assert team.tick - start == 1 and team.slips == 1
    assert team.slipped == pytest.approx(99 / hz)
    assert int((now - team._t0) * hz) == 1  # the wall clock's tick is the simulator's again


def test_timing_reports_the_window_lag_and_the_real_time_factor(team, monkeypatch):
    import omnid.sim.realtime as rt
    team._wall0, team._sim0, team.lag_max = 100.0, team.tick - 400, 0.004
    monkeypatch.setattr(rt.time, "monotonic", lambda: 101.0)  # 1 s of wall for 0.5 s simulated
    t = team.timing()
    assert t["real_time_factor"] == pytest.approx(0.5)
    assert t["lag_max_s"] == 0.004
    assert team.lag_max == 0.0  # the window restarts


LINKS = {"omnid%d/delta" % i: {"frames_out": "1000", "timeouts": "5"} for i in (1, 2, 3)}


def test_a_run_that_kept_real_time_is_not_void():
    clock = [(t, 0.004, 7 if t < 10 else 7, 1.0) for t in range(5, 30)]  # slips at start only
    kept, why = _kept_real_time(clock, dict(LINKS, **{"omnid1/base": {"watchdog_trips": "0"}}),
                                ready=10.0)
    assert kept and why == ""
    assert _clock_since(clock, 10.0) == (0.004, 0)


@pytest.mark.parametrize("change, words", [
    ("slip", "behind the wall clock (3 slips)"),
    ("lag", "fell up to 30 ms behind"),
    ("watchdog", "2 firmware watchdog trips"),
    ("timeouts", "10 % of the Delta polls timed out"),
    ("silent", "reported no timing"),
])
def test_each_sign_of_a_starved_machine_voids_the_run(change, words):
    clock = [(float(t), 0.004, 0, 1.0) for t in range(5, 30)]
    diags = {k: dict(v) for k, v in LINKS.items()}
    diags["omnid2/base"] = {"watchdog_trips": "0"}
    if change == "slip":
        clock[-1] = (29.0, 0.004, 3, 0.98)
    elif change == "lag":
        clock[10] = (15.0, LAG_VOID + 0.01, 0, 0.99)
    elif change == "watchdog":
        diags["omnid2/base"]["watchdog_trips"] = "2"
    elif change == "timeouts":
        for d in diags.values():
            if "timeouts" in d:
                d["timeouts"] = "100"
    else:
        clock = []
    kept, why = _kept_real_time(clock, diags, ready=10.0)
    assert not kept and words in why, why
    assert VOID not in (0, 1)


def test_the_loop_thread_asks_for_sched_fifo_where_allowed(team):
    import threading
    assert team.realtime == "off"  # sim_node's default: the drivers' priority
    from omnid.link.poller import sched_fifo
    got = []
    th = threading.Thread(target=lambda: got.append(sched_fifo(5)))  # its own thread, never the test's
    th.start()
    th.join(5.0)
    assert got == ["SCHED_FIFO 5"] or "SCHED_FIFO refused" in got[0]
