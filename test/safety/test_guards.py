"""The oscillation observer: a sustained swing found within three periods with its frequency; a
small, a dying, or a hand-guided motion is not one."""
import math

import pytest

from omnid.safety.guards import OscillationObserver

DT = 0.01  # s, the control tick


def _run(signal, seconds):
    o = OscillationObserver()
    for i in range(int(round(seconds / DT))):
        t = i * DT
        found = o.step(t, signal(t))
        if found:
            return found
    return None


def test_a_sustained_five_hertz_swing_is_found_within_three_periods():
    found = _run(lambda t: (0.02 * math.sin(2 * math.pi * 5.0 * t), 0.0, 0.0), 5.0)
    assert found is not None and found.axis == 0
    assert found.frequency == pytest.approx(5.0, rel=0.05)
    assert found.detected_at <= 3.5 / 5.0   # three periods and the first half-period's start
    assert found.amplitude == pytest.approx(0.02, rel=0.1)
    assert found.reason().startswith("a sustained oscillation of the wrist along x: 5.0 Hz")


def test_a_swing_below_the_amplitude_or_one_that_dies_out_is_not():
    assert _run(lambda t: (0.0, 0.005 * math.sin(2 * math.pi * 5.0 * t), 0.0), 5.0) is None
    assert _run(lambda t: (0.0, 0.0, 0.05 * math.exp(-6.0 * t)
                           * math.sin(2 * math.pi * 5.0 * t)), 5.0) is None


def test_guiding_by_hand_is_not_an_oscillation():
    def guided(t):  # a 0.3 m minimum-jerk push in 2 s, a pause, back again, then sideways
        def mj_speed(s, d, T):
            s = min(max(s / T, 0.0), 1.0)
            return d / T * 30 * s ** 2 * (1 - s) ** 2
        return (mj_speed(t, 0.3, 2.0) - mj_speed(t - 3.0, 0.3, 2.0), mj_speed(t - 6.0, 0.2, 1.5),
                0.0)
    assert _run(guided, 9.0) is None
