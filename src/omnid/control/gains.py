"""The gains people tune live, with their bounded ranges: one table, used by the controllers'
``retune``, by the nodes' dynamic_reconfigure servers (cfg/*.cfg builds its parameters from it)
and by the replay of a recorded retune.

Each range is what the robot stays safe and stable with, not merely what the validation of the
configuration file accepts:

- ``wrist_damping`` (N s/m, 0..30): viscous damping -b v of the wrist in the compliant modes.
  The velocity estimate lags by its 20 ms filter plus the 10 ms tick; a damping gain b on a
  lagged velocity stays well damped while b (dt + tau) / m is under 1, m the lightest mass at
  the wrist: the bare arm's platform and gimbal, 1.0 kg (config/omnid.yaml: masses), so
  b < 1.0 kg / 0.03 s = 33 N s/m; 30 N s/m keeps it at 0.9 with no payload on the wrist.
- ``boundary_stiffness`` (N/m, 0..1250) and ``approx_spring`` (c, N/m, 1..1250): both add to the
  end-effector stiffness K_i whose largest eigenvalue the paper's safety conditions bound, and
  in approximate float both act at once inside the band; their upper ends sum to the shipped
  bound ``safety.max_wrist_stiffness`` (2500 N/m), so no tuning can step past it (and a robot
  configured with a lower bound gets ranges scaled to it: ``ranges(max_wrist_stiffness)``).
- ``approx_epsilon`` (epsilon, m, 0.001..0.05): the band of approximate float; under 1 mm the set
  height would chase the sensor noise, over 5 cm the spring pulls on a 2.5 cm workspace margin.
- ``kp_xy`` (1/s, 0.1..10), ``kd_xy`` (s, 0..0.5), ``kp_yaw`` (1/s, 0.1..10), ``kd_yaw``
  (s, 0..0.5): the base's recentering PD (the simulated team walks with kp_xy = 8/s); kp dt stays
  at or under 0.1 per 10 ms tick, and the twist limits (v_max, a_max) hold whatever the gains.

A retune is all-or-nothing: every name is known, every value a finite number inside its range,
or nothing changes and the reason names the first offending key.
"""
import math
from dataclasses import dataclass
from typing import Dict, Mapping, Tuple

from omnid.errors import OmnidError


class GainError(OmnidError):
    """A retune that names an unknown gain or a value outside its range."""


@dataclass(frozen=True)
class Gain:
    """name: the config key (section ``control`` or ``recenter``); unit; low/high: the range,
    inclusive; description: one line for people (and for rqt_reconfigure)."""

    name: str
    unit: str
    low: float
    high: float
    description: str


ARM_GAINS = (
    Gain("wrist_damping", "N s/m", 0.0, 30.0,
         "viscous damping of the wrist in the compliant modes"),
    Gain("boundary_stiffness", "N/m", 0.0, 1250.0,
         "f_rest inside the 2 cm band of the workspace sphere"),
    Gain("approx_spring", "N/m", 1.0, 1250.0,
         "c of f_spring = c (z0 - z), approximate payload float"),
    Gain("approx_epsilon", "m", 0.001, 0.05,
         "epsilon: the set height follows the wrist beyond this band"),
)  # type: Tuple[Gain, ...]

BASE_GAINS = (
    Gain("kp_xy", "1/s", 0.1, 10.0, "recentering: proportional gain on the wrist's x, y offset"),
    Gain("kd_xy", "s", 0.0, 0.5, "recentering: derivative gain on the x, y offset"),
    Gain("kp_yaw", "1/s", 0.1, 10.0, "recentering: proportional gain on the gimbal yaw"),
    Gain("kd_yaw", "s", 0.0, 0.5, "recentering: derivative gain on the gimbal yaw"),
)  # type: Tuple[Gain, ...]

SHIPPED = {"wrist_damping": 0.0, "boundary_stiffness": 1000.0, "approx_spring": 200.0,
           "approx_epsilon": 0.01, "kp_xy": 1.5, "kd_xy": 0.1, "kp_yaw": 1.0, "kd_yaw": 0.05}
"""The shipped configuration's values (config/omnid.yaml), the reconfigure servers' defaults
(cfg/*.cfg cannot read the YAML at build time without the package's loaders; a test pins these
to the file)."""


SHIPPED_MAX_WRIST_STIFFNESS = 2500.0
"""N/m: config/omnid.yaml's safety.max_wrist_stiffness, which ARM_GAINS' stiffness ranges sum to."""


def arm_gains(max_wrist_stiffness: float) -> Tuple[Gain, ...]:
    """ARM_GAINS with the two stiffness ranges scaled to a robot's own bound on K_i (never above
    the shipped ranges): their upper ends sum to ``max_wrist_stiffness``."""
    scale = min(1.0, float(max_wrist_stiffness) / SHIPPED_MAX_WRIST_STIFFNESS)
    return tuple(Gain(g.name, g.unit, g.low, max(g.low, g.high * scale), g.description)
                 if g.name in ("boundary_stiffness", "approx_spring") else g for g in ARM_GAINS)


def values(config, gains: Tuple[Gain, ...]) -> Dict[str, float]:
    """The gains in force in ``config`` (an ArmControlConfig or RecenterConfig), by name."""
    return {g.name: float(getattr(config, g.name)) for g in gains}


def check(changes: Mapping[str, float], gains: Tuple[Gain, ...], owner: str,
          complete: bool = False) -> Dict[str, float]:
    """The changes as floats, or GainError naming the first unknown key or value out of range
    (``complete``: every gain of the table must be there, as in a snapshot)."""
    if not isinstance(changes, Mapping):
        raise GainError("%s: expected a mapping of gain names to numbers, got %r"
                        % (owner, changes))
    by_name = {g.name: g for g in gains}
    out = {}
    for name in sorted(changes):
        g = by_name.get(name)
        if g is None:
            raise GainError("%s: unknown gain %r (tunable: %s)"
                            % (owner, name, ", ".join(sorted(by_name))))
        v = changes[name]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise GainError("%s: gain %s: expected a finite number, got %r" % (owner, name, v))
        if not g.low <= v <= g.high:
            raise GainError("%s: gain %s: %r %s is outside its range %g..%g %s"
                            % (owner, name, v, g.unit, g.low, g.high, g.unit))
        out[name] = float(v)
    if complete:
        missing = sorted(set(by_name) - set(out))
        if missing:
            raise GainError("%s: gain %s missing" % (owner, missing[0]))
    return out
