"""The manipulator controller's configuration (config/omnid.yaml: control): its gains, limits
and thresholds, and the parts' configs it carries (start-up, limits, impedance, motion, the
guards, the settle damping)."""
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
from omnid.validate import check_config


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

    RULES = {
        "boundary_stiffness": ">= 0", "mass_tolerance": "> 0", "wrist_damping": ">= 0",
        "velocity_filter": "> 0", "approx_spring": "> 0", "approx_epsilon": "> 0",
        # hold below the warning: the share warns first, then holds
        "share_warn_below": "(0, 1)", "share_hold_below": "(0, share_warn_below]",
        "stale_brake_after": "> 0", "release_ticks": "int >= 1", "task_max_load": "> 0",
        "boundary_hold_after": ">= 0", "boundary_hold_force": "> 0", "weight_sensing": "> 0",
        "weight_friction": "> 0", "weight_indeterminate": ">= 0"}

    def __post_init__(self) -> None:
        check_config(self, ControlError)
