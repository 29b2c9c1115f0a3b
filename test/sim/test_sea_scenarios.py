"""The paper's SEA figures from the Delta firmware emulator: step settling and bandwidth."""
import pytest

from omnid.sim.sea_scenarios import sea_freq, sea_step


def test_sea_step_settles_in_under_a_tenth_of_a_second():
    m = sea_step(step=5.0, duration=0.3)
    assert m["settling_time_s"] < 0.1          # paper, Fig. step
    assert m["final_torque_Nm"] == pytest.approx(5.0, abs=0.01)
    assert m["overshoot_Nm"] < 0.5             # well damped


def test_sea_bandwidth_is_between_20_and_30_hz():
    m = sea_freq(frequencies=(1, 5, 10, 20, 25, 30, 40))
    assert 20.0 <= m["bandwidth_hz"] <= 30.0   # paper, Fig. freq
    assert m["gain"][0] == pytest.approx(1.0, abs=0.02)
    phases = m["phase_deg"]
    assert all(b < a for a, b in zip(phases, phases[1:]))   # lag grows with frequency
    assert len(m["gain"]) == len(m["frequencies_hz"]) == len(phases)
