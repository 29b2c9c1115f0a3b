"""The payload float's start-up weight check, a pure function (the paper: "On startup, each
Omnid measures the force it supports ... to solve a statics problem to continually calculate its
own f_pay").

The load a robot measured at the start-up is checked against its share of the payload file's
weight (forces, not weights: dividing by the share's fraction would amplify the sensing and the
friction), within mass_tolerance x the share + the force sensing's accuracy + the wrist's
friction band (measured by the start-up stroke when it ran) + the indeterminate statics' spread
with more than three grasps.  When it holds, the weight this robot sees, the constant f_const
(what the measurement has that the statics does not predict) and the share at that weight
follow.
"""
from typing import NamedTuple, Optional, Sequence, Tuple

from omnid.control.arm_config import ArmControlConfig
from omnid.model.dynamics import GRAVITY

Vec3 = Tuple[float, float, float]


class WeightCheck(NamedTuple):
    refusal: str          # '' when the load is the file's share within what is allowed
    note: str             # the caveat of a share too small to check to mass_tolerance, or ''
    weight: float         # N: the file's weight as this robot measured it
    f_const: Vec3         # N: the measured load less the statics' share at that weight
    share: Vec3           # N: the statics' share at that weight


def weight_check(cfg: ArmControlConfig, who: str, force: Sequence[float], file_weight: float,
                 f_meas: Sequence[float], band: Optional[float], grasps: int) -> WeightCheck:
    """The check of the load ``f_meas`` (N) robot ``who`` measured against its share ``force``
    (N, the statics at the file's weight ``file_weight`` N); ``band`` (N): the friction band the
    stroke measured (None: the config's weight_friction); ``grasps``: the payload's count."""
    zero = (0.0, 0.0, 0.0)
    share = force[2]
    if abs(share / file_weight) < 1e-3:
        return WeightCheck("float refused: %s: this robot's share of the weight is ~0; cannot "
                           "measure it" % who, "", 0.0, zero, zero)
    friction = cfg.weight_friction if band is None else band
    spread = cfg.weight_indeterminate if grasps > 3 else 0.0
    allowed = cfg.mass_tolerance * abs(share) + cfg.weight_sensing + friction + spread
    off = f_meas[2] - share
    if abs(off) > allowed:
        return WeightCheck(
            "float refused: %s carries %.1f N against its share of %.1f N of the payload file's "
            "%.1f N (%.2f kg) here: %+.1f N, beyond the %.1f N allowed (%.0f %% of the share + "
            "%.1f N force sensing + %.1f N friction%s%s): the file's mass or COM is off, or "
            "something else bears on the payload"
            % (who, f_meas[2], share, file_weight, file_weight / -GRAVITY, off, allowed,
               100 * cfg.mass_tolerance, cfg.weight_sensing, friction,
               ", measured" if band is not None else "",
               " + %.1f N for %d grasps' indeterminate shares" % (spread, grasps)
               if spread else ""), "", 0.0, zero, zero)
    note = ""
    if cfg.weight_sensing + friction > cfg.mass_tolerance * abs(share):
        note = ("%s's share, %.1f N, is too small to check the payload's weight to %.0f %%: "
                "checked to +-%.0f %% (%.1f N force sensing + %.1f N friction)"
                % (who, share, 100 * cfg.mass_tolerance, 100 * allowed / abs(share),
                   cfg.weight_sensing, friction))
    measured = f_meas[2] * file_weight / share  # the file's weight as this robot sees it
    s = measured / file_weight
    predicted = (force[0] * s, force[1] * s, force[2] * s)
    f_const = (f_meas[0] - predicted[0], f_meas[1] - predicted[1], f_meas[2] - predicted[2])
    return WeightCheck("", note, measured, f_const, predicted)
