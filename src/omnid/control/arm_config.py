"""The manipulator controller's configuration (config/omnid.yaml: control): its gains, limits
and thresholds, and the parts' configs it carries (start-up, limits, impedance, motion, the
guards, the settle damping)."""
import math
from dataclasses import dataclass

from omnid.control.impedance import ImpedanceConfig
from omnid.control.limits import LimitsConfig
from omnid.control.motion import MotionConfig
from omnid.control.settle import SettleConfig
from omnid.control.startup import StartupConfig
from omnid.errors import OmnidError
from omnid.safety.constraints import SpeedLimits
from omnid.safety.drift import DriftConfig
from omnid.safety.guards import OscillationConfig
from omnid.safety.spin import SpinConfig


class ControlError(OmnidError):
    """A controller configuration that cannot work."""


@dataclass(frozen=True)
class ArmControlConfig:
    """Gains, limits and thresholds of the manipulator controller (config/omnid.yaml: control).

    mass_tolerance (fraction), weight_sensing (N) and weight_friction (N): the float's start-up
    weight check, |measured load - the file's share| <= mass_tolerance x share + the force
    sensing's accuracy (the paper's +-2 % of 90 N) + the wrist's friction band (the stroke's
    measurement of it when it ran, else weight_friction), + weight_indeterminate (N) with more
    than three grasps (the statics is indeterminate there: the springs share the load by their
    compliance and the set-down, not by the file's minimum-norm shares);
    wrist_damping (N s/m); velocity_filter (s) time constant of the wrist velocity estimate;
    approx_spring c (N/m) and approx_epsilon (m) of approximate float; share_warn_below and
    share_hold_below: conditioning thresholds of the statics share (warn and keep the last
    well-conditioned share; go to hold); stale_brake_after (s) of stale telemetry before hold
    gives way to brake; keep_on_missed_reply: a missed reply while the link is not yet stale
    (ArmMeasurement.link_stale False) sends nothing, so the firmware keeps applying the last
    command (False, the schema's: hold at once, as bags recorded before it did); release_ticks:
    ticks allowed for the brakes to report released;
    boundary_hold_after (s, 0: never) and boundary_hold_force (N): a float whose wrist leans on
    the workspace boundary with at least that force for that long holds (a share the payload does
    not have here: a wrong file tipping the payload onto the arms' limits).
    """

    startup: StartupConfig = StartupConfig()
    limits: LimitsConfig = LimitsConfig()
    boundary_stiffness: float = 1000.0
    mass_tolerance: float = 0.05
    wrist_damping: float = 0.0
    velocity_filter: float = 0.02
    approx_spring: float = 200.0
    approx_epsilon: float = 0.01
    share_warn_below: float = 0.05
    share_hold_below: float = 1e-3
    stale_brake_after: float = 0.5
    keep_on_missed_reply: bool = False
    release_ticks: int = 20
    task_max_load: float = 15.0
    boundary_hold_after: float = 0.0
    boundary_hold_force: float = 1.0
    weight_sensing: float = 1.8
    weight_friction: float = 1.0
    weight_indeterminate: float = 0.0
    impedance: ImpedanceConfig = ImpedanceConfig()
    motion: MotionConfig = MotionConfig()
    speed: SpeedLimits = SpeedLimits()
    oscillation: OscillationConfig = OscillationConfig()
    drift: DriftConfig = DriftConfig()
    spin: SpinConfig = SpinConfig()
    settle: SettleConfig = SettleConfig()

    def __post_init__(self) -> None:
        for name in ("boundary_stiffness", "wrist_damping", "boundary_hold_after",
                     "weight_indeterminate"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ControlError("control.%s: expected a non-negative number, got %r" % (name, v))
        for name in ("mass_tolerance", "velocity_filter", "approx_spring", "approx_epsilon",
                     "stale_brake_after", "task_max_load", "boundary_hold_force",
                     "weight_sensing", "weight_friction"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ControlError("control.%s: expected a positive number, got %r" % (name, v))
        if not 0 < self.share_hold_below <= self.share_warn_below < 1:
            raise ControlError("control: expected 0 < share_hold_below <= share_warn_below < 1, "
                               "got %r and %r" % (self.share_hold_below, self.share_warn_below))
        if not (isinstance(self.release_ticks, int) and self.release_ticks >= 1):
            raise ControlError("control.release_ticks: expected a positive integer, got %r"
                               % (self.release_ticks,))
