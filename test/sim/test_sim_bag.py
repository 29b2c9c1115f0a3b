"""omnid sim --bag: a scenario recorded tick by tick, read back with the package's reader."""
import pytest

pytest.importorskip("rosbags", reason="rosbags is installed in the project's venvs, not here")

from omnid.bag.record import read_bag  # noqa: E402
from omnid.sim.scenarios import run_scenario  # noqa: E402


def test_a_recorded_scenario_holds_every_tick_of_every_robot(tmp_path):
    path = str(tmp_path / "four.bag")
    m = run_scenario("four_robot_float", duration=0.3, bag=path)
    assert m["bag_failures"] == 0 and m["bag_records"] > 0
    counts = {}
    raws = []
    for msg in read_bag(path):
        counts[msg.topic] = counts.get(msg.topic, 0) + 1
        if msg.topic == "/omnid2/delta/raw":
            raws.append(msg.message)
    ticks = counts["/omnid1/delta/raw"]
    assert ticks == int(round(m["virtual_time_s"] * 100))     # one record per 100 Hz tick
    for robot in ("omnid1", "omnid2", "omnid3", "omnid4"):
        for topic in ("delta/raw", "delta/command", "joint_states", "delta/wrench"):
            assert counts["/%s/%s" % (robot, topic)] == ticks
    assert counts["/payload/truth"] == ticks and counts["/omnid/config"] == 1
    assert sum(counts.values()) == m["bag_records"]
    # The raw telemetry is what the firmware sent: 23-bit ticks, the firmware's clock advancing
    # by one control period (8 firmware ticks of 1250 us) per record.
    assert all(0 <= t < 2 ** 23 for r in raws for t in r.proximal_ticks)
    clocks = [r.firmware_time_us for r in raws]
    assert all(b - a == 10000 for a, b in zip(clocks, clocks[1:]))
