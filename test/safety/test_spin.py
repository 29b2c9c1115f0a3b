"""The spin guard (omnid.safety.spin): a base that turns the payload is held within persist; a
person turning it, a payload coasting round, a base turning under a still payload are not.

The plant here is one Omnid's yaw axis: the payload (I_zz) on the gimbal, whose bearing friction
(Coulomb, mu Nm) acts on the relative rotation; the base turns at the recentering law's rate
(kp_yaw on alpha_z towards a target, at most omega_max), as omnid.yaml's recentering."""
import math

import pytest

from omnid.safety.spin import SpinConfig, SpinError, SpinGuard

DT = 0.01
KP, OMEGA_MAX = 1.0, 1.0  # omnid.yaml's recenter.kp_yaw (1/s) and omega_max (rad/s)


def _run(seconds, alpha0=0.0, target=0.0, izz=1.0, mu=0.5, omega_p0=0.0, hand=None,
         guard=None):
    """(the guard, the payload's turn over the run, rad, the time of the detection or None).
    ``hand(t) -> (yaw, rate)`` prescribes the payload's yaw (a person turning it) instead of
    the friction's dynamics."""
    guard = guard or SpinGuard()
    psi_b, psi_p, w_p = 0.0, alpha0, omega_p0
    t = 0.0
    found = None
    while t < seconds and found is None:
        alpha = psi_p - psi_b
        w_b = max(-OMEGA_MAX, min(OMEGA_MAX, KP * (alpha - target)))
        if hand is not None:
            psi_p, w_p = hand(t)
            psi_p += alpha0
        else:
            rel = w_b - w_p
            torque = mu * max(-1.0, min(1.0, rel / 0.01))  # regularised below 0.01 rad/s
            w_p += torque / izz * DT
            psi_p += w_p * DT
        psi_b += w_b * DT
        t += DT
        found = guard.step(t, w_b, math.remainder(psi_p - psi_b, 2 * math.pi))
    return guard, psi_p - alpha0, None if found is None else t


def _min_jerk(angle, duration):
    def hand(t):
        s = min(1.0, t / duration)
        shape = 10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5
        rate = (30 * s ** 2 - 60 * s ** 3 + 30 * s ** 4) / duration if t < duration else 0.0
        return angle * shape, angle * rate
    return hand


def test_a_base_turning_to_its_wrist_drags_the_payload_and_is_held_within_persist():
    # the paper's law on a wrist docked 90 deg off: the base turns at omega_max, the gimbal's
    # 0.5 Nm turns a 1 kg m^2 payload with it
    guard, turned, at = _run(10.0, alpha0=math.radians(90.0))
    assert at is not None and at <= guard.config.persist + 0.5
    assert "spin guard: the base turned the payload" in guard.found.reason()
    assert abs(turned) > math.radians(0.5)
    assert guard.found.lead >= guard.config.min_lead
    # unguarded the same base turns it far further (the table spun at 6.4 deg/s)
    _, free_turn, _ = _run(10.0, alpha0=math.radians(90.0),
                           guard=SpinGuard(SpinConfig(persist=1e9)))
    assert abs(free_turn) > 3 * abs(turned)


@pytest.mark.parametrize("angle_deg, seconds", [(20.0, 3.0), (-20.0, 3.0), (90.0, 3.0),
                                                (10.0, 1.0), (180.0, 6.0)])
def test_a_person_turning_the_payload_with_the_base_following_is_not_a_spin(angle_deg, seconds):
    guard, turned, at = _run(seconds + 8.0, hand=_min_jerk(math.radians(angle_deg), seconds))
    assert at is None and guard.found is None
    assert turned == pytest.approx(math.radians(angle_deg))


def test_a_payload_coasting_round_after_a_push_while_the_base_follows_is_not_a_spin():
    guard, turned, at = _run(15.0, omega_p0=0.3, mu=0.05)
    assert at is None
    assert abs(turned) > math.radians(5.0)  # it did coast round


def test_a_base_turning_under_a_payload_that_stays_still_is_not_a_spin():
    # a heavy payload the bearings' friction cannot turn: recentering doing its job
    guard, turned, at = _run(10.0, alpha0=math.radians(90.0), izz=1e6)
    assert at is None and abs(turned) < math.radians(0.5)


def test_a_restored_guard_detects_when_the_original_would():
    base = SpinGuard()
    _, _, at = _run(10.0, alpha0=math.radians(90.0), guard=base)
    half = SpinGuard()
    t, psi_b, psi_p, w_p = 0.0, 0.0, math.radians(90.0), 0.0
    copy = None
    found = None
    while found is None and t < 10.0:
        w_b = max(-1.0, min(1.0, psi_p - psi_b))
        w_p += 0.5 * max(-1.0, min(1.0, (w_b - w_p) / 0.01)) * DT
        psi_p += w_p * DT
        psi_b += w_b * DT
        t += DT
        g = copy or half
        found = g.step(t, w_b, math.remainder(psi_p - psi_b, 2 * math.pi))
        if copy is None and t >= 1.0:
            copy = SpinGuard()
            copy.restore(half.snapshot())
    assert t == pytest.approx(at)
    again = SpinGuard()
    again.restore(copy.snapshot())
    assert again.found == copy.found


@pytest.mark.parametrize("state", [{}, {"last_t": 1.0}, "x",
                                   dict(SpinGuard().snapshot(), yaw_rate=math.nan),
                                   dict(SpinGuard().snapshot(), found=[1.0, 2.0])])
def test_a_bad_state_is_refused_and_changes_nothing(state):
    g = SpinGuard()
    g.step(0.0, 0.0, 0.0)
    before = g.snapshot()
    with pytest.raises(ValueError, match="spin guard state"):
        g.restore(state)
    assert g.snapshot() == before


def test_keep_is_a_fraction():
    for bad in (0.0, 1.5, math.nan):
        with pytest.raises(SpinError, match="^keep: expected a fraction"):
            SpinConfig(keep=bad)


@pytest.mark.parametrize("key", ["min_rate", "min_lead", "persist", "smoothing"])
@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf])
def test_a_config_that_cannot_work_names_its_key(key, value):
    with pytest.raises(SpinError, match="^%s: expected a positive number" % key):
        SpinConfig(**{key: value})
