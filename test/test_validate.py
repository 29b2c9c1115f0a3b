"""One config check (omnid.validate): each rule in its words, each failure naming its field, and
every config class's RULES naming only its own fields."""
import dataclasses
import math

import pytest

from omnid.control.arm_config import ArmControlConfig, ControlError
from omnid.control.base_trajectory import BaseTrajectoryConfig
from omnid.control.recenter import RecenterConfig, TwistLimits
from omnid.errors import OmnidError
from omnid.link.poller import PollerConfig
from omnid.model.dynamics import ArmMasses
from omnid.safety.constraints import SpeedLimits
from omnid.sim.firmware.faults import FaultConfig
from omnid.validate import check_config, check_value

CASES = [
    ("> 0", 1e-9, True, "a positive number"), ("> 0", 0.0, False, "a positive number"),
    (">= 0", 0, True, "a non-negative number"), (">= 0", -1e-12, False, "a non-negative number"),
    ("[0, 1)", 0.0, True, "a fraction in [0, 1)"), ("[0, 1)", 1.0, False, "a fraction in [0, 1)"),
    ("(0, 1]", 1, True, "a fraction in (0, 1]"), ("[0, 3600]", 3600.5, False,
                                                   "a number in [0, 3600]"),
    ("int >= 1", 1, True, "an integer >= 1"), ("int >= 1", 1.0, False, "an integer >= 1"),
    ("< pi", math.pi, False, "a number < pi"), ("finite", -1e300, True, "a finite number"),
]


@pytest.mark.parametrize("rule, value, ok, words", CASES)
def test_a_rule_says_what_it_expects(rule, value, ok, words):
    assert check_value(rule, value) == (ok, words)


@pytest.mark.parametrize("value", [math.nan, math.inf, True, "1", None])
def test_nothing_but_a_finite_number_passes_a_number_rule(value):
    for rule in ("> 0", ">= 0", "[0, 1]", "finite", "< pi", "int >= 0"):
        assert not check_value(rule, value)[0]


def test_a_bound_may_be_another_field():
    @dataclasses.dataclass(frozen=True)
    class Band:
        RULES = {"low": ">= 0", "high": ">= low"}
        low: float = 1.0
        high: float = 2.0

        def __post_init__(self):
            check_config(self)

    assert Band(1, 3).low == 1.0 and isinstance(Band(1, 3).low, float)  # stored as a float
    with pytest.raises(OmnidError, match=r"^Band.high: expected a number >= low \(1.5\), "
                                         r"got 1.0$"):
        Band(1.5, 1.0)


CONFIGS = [ArmMasses, SpeedLimits, PollerConfig, FaultConfig, TwistLimits, RecenterConfig,
           BaseTrajectoryConfig, ArmControlConfig]


@pytest.mark.parametrize("cls", CONFIGS, ids=[c.__name__ for c in CONFIGS])
def test_each_config_s_rules_name_its_fields_and_its_defaults_keep_them(cls):
    names = {f.name for f in dataclasses.fields(cls)}
    assert set(cls.RULES) <= names
    cls()  # the defaults pass
    for name in cls.RULES:  # and NaN fails on every ruled field, naming it
        with pytest.raises(OmnidError, match=r"^%s\.%s: expected " % (cls.__name__, name)):
            cls(**{name: math.nan})


def test_the_arm_controller_s_share_thresholds_keep_their_order():
    """The share warns before it holds: share_hold_below <= share_warn_below < 1."""
    ArmControlConfig(share_warn_below=0.2, share_hold_below=0.2)
    with pytest.raises(ControlError, match=r"^ArmControlConfig.share_hold_below: expected a "
                                           r"fraction in \(0, share_warn_below \(0.05\)\], got 0.1$"):
        ArmControlConfig(share_hold_below=0.1)
    with pytest.raises(ControlError, match=r"^ArmControlConfig.share_warn_below: expected a "
                                           r"fraction in \(0, 1\), got 1.0$"):
        ArmControlConfig(share_warn_below=1.0)
    with pytest.raises(ControlError, match=r"^ArmControlConfig.release_ticks: expected an "
                                           r"integer >= 1, got 2.5$"):
        ArmControlConfig(release_ticks=2.5)
