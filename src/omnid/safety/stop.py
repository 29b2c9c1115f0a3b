"""The stop that holds.

Cutting an Omnid's power removes its gravity cancellation, so a stop never means "motors off":
it means the arm locked where it is with its load on the springs (the controller's hold, the
firmware's brake only if hold fails) and the base stopped, within ``hold_within`` s.

A ``StopLatch`` per robot gathers the stop's sources:

- ``estop``: the e-stop input (a topic and a service on every robot);
- ``enable``: the enabling (dead-man) input, when the configuration requires one: released (or
  never pressed, or not heard from for ``enable_timeout`` s) is a stop;
- ``fault``: the robot's own fault (a guard's trigger, a lost link);
- ``team``: with team coupling on, another robot's stop (propagated), a team-wide e-stop, or the
  team's heartbeat not heard for ``heartbeat_timeout`` s.

Once stopped it stays stopped until an explicit ``resume`` (which the caller grants only after
re-running the start-up checks), and only when no source is still asserting a stop: releasing
the e-stop button does not restart anything by itself.
"""
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

from omnid.snapshot import decode, encode, older

SOURCES = ("estop", "enable", "fault", "team", "heartbeat")
"""What can assert a stop.  estop, enable and heartbeat assert while their condition lasts; a
fault and a team stop assert until the explicit resume."""


@dataclass(frozen=True)
class StopConfig:
    """require_enable: a dead-man input must be held for the robot to move; enable_timeout (s)
    without hearing it counts as released; team: team coupling on (stops propagate, the
    heartbeat is watched); heartbeat_timeout (s); hold_within (s): the bound on reaching the
    hold after a stop."""

    require_enable: bool = False
    enable_timeout: float = 0.25
    team: bool = False
    heartbeat_timeout: float = 0.5
    hold_within: float = 0.1


ARM_SPAN = 2.0
"""The heartbeat guard arms after beats without a gap over the timeout for this many timeouts."""


@dataclass
class StopState:
    """The latch's state as a snapshot carries it (the latch's attributes of the same names; the
    fields marked older are absent from bags recorded before them)."""

    stopped: bool
    reason: str
    since: Optional[float]
    source: str = field(default="", metadata=older())
    asserted: Dict[str, str] = field(default_factory=dict)
    enable_t: Optional[float] = field(default=None, metadata=older())
    enabled: bool = field(default=False, metadata=older())
    heartbeat_t: Optional[float] = field(default=None, metadata=older())
    # (a snapshot from before the arming: the guard watched from the first beat)
    heartbeat_steady_since: Optional[float] = field(
        default=None, metadata=older(lambda r: r["heartbeat_t"]))
    heartbeat_armed: bool = field(
        default=False, metadata=older(lambda r: r["heartbeat_t"] is not None))
    history: List[Tuple[float, str]] = field(default_factory=list, metadata=older())


class StopLatch:
    """One robot's stop state; ``update(t)`` each tick returns (stopped, reason)."""

    def __init__(self, config: StopConfig = StopConfig()) -> None:
        self.config = config
        self._asserted = {}  # type: Dict[str, str]  # source -> reason, while it asserts
        self.stopped = False
        self.reason = ""
        self.since = None  # type: Optional[float]
        self.source = ""  # which of SOURCES tripped the stop in force ('' when none)
        self._enable_t = None  # type: Optional[float]
        self._enabled = False
        self._heartbeat_t = None  # type: Optional[float]
        self._steady_since = None  # type: Optional[float]  # beats without a gap since
        self._armed = False  # the heartbeat guard watches (beats steady for ARM_SPAN timeouts)
        self.history = []  # type: List[Tuple[float, str]]

    # -- inputs ---------------------------------------------------------------------------------
    def estop(self, t: float, pressed: bool, who: str = "e-stop") -> None:
        self._set("estop", pressed, "%s pressed" % who, t)

    def enable(self, t: float, held: bool) -> None:
        self._enable_t, self._enabled = t, bool(held)

    def fault(self, t: float, reason: str) -> None:
        """The robot's own fault: a stop until resumed (a fault does not un-assert itself)."""
        self._set("fault", True, reason, t)

    def team_stop(self, t: float, reason: str) -> None:
        """Another robot stopped (propagated) or a team-wide e-stop, with team coupling on."""
        if self.config.team:
            self._set("team", True, reason, t)

    def heartbeat(self, t: float) -> None:
        """A beat of the team's heartbeat.  The float modes are refused until one is heard
        (omnid.driver.arm); the guard arms once the beats have come without a gap over the
        timeout for ARM_SPAN timeouts (1 s): a team layer still starting (its first beat, then
        its first view, on a loaded PC) is not yet a heartbeat to hold on; armed, a gap holds
        the arm."""
        timeout = self.config.heartbeat_timeout
        if self._heartbeat_t is None or (not self._armed and t - self._heartbeat_t > timeout):
            self._steady_since = t
        self._heartbeat_t = t
        if not self._armed and self._steady_since is not None \
                and t - self._steady_since >= ARM_SPAN * timeout:
            self._armed = True

    @property
    def heartbeat_heard(self) -> bool:
        """The team's heartbeat has been heard."""
        return self._heartbeat_t is not None

    @property
    def heartbeat_armed(self) -> bool:
        """The heartbeat guard watches: the beats came steadily for ARM_SPAN timeouts."""
        return self._armed

    def _set(self, source: str, on: bool, reason: str, t: float) -> None:
        if on:
            self._asserted[source] = reason
            self._trip(t, reason, source)
        else:
            self._asserted.pop(source, None)

    def _trip(self, t: float, reason: str, source: str) -> None:
        if not self.stopped:
            self.stopped, self.reason, self.since = True, reason, t
            self.source = source
            self.history.append((t, reason))

    # -- the tick -------------------------------------------------------------------------------
    def update(self, t: float) -> Tuple[bool, str]:
        c = self.config
        if c.require_enable:
            if self._enable_t is None or not self._enabled:
                self._asserted["enable"] = "the enabling input is released"
            elif t - self._enable_t > c.enable_timeout:
                self._asserted["enable"] = ("the enabling input not heard for %.2f s"
                                            % (t - self._enable_t))
            else:
                self._asserted.pop("enable", None)
            if "enable" in self._asserted:
                self._trip(t, self._asserted["enable"], "enable")
        if c.team and self._armed and self._heartbeat_t is not None:
            if t - self._heartbeat_t > c.heartbeat_timeout:
                self._asserted["heartbeat"] = ("the team's heartbeat not heard for %.2f s"
                                               % (t - self._heartbeat_t))
                self._trip(t, self._asserted["heartbeat"], "heartbeat")
            else:
                self._asserted.pop("heartbeat", None)
        return self.stopped, self.reason

    def resume(self, t: float) -> Tuple[bool, str]:
        """An explicit resume: refused while any source still asserts a stop.  The caller then
        re-runs the start-up checks (omnid.control.startup) before anything moves."""
        self.update(t)
        still = [r for s, r in self._asserted.items() if s not in ("fault", "team")]
        if still:
            return False, "cannot resume: %s" % "; ".join(still)
        self._asserted.pop("fault", None)
        self._asserted.pop("team", None)
        self.stopped, self.reason, self.since, self.source = False, "", None, ""
        return True, ""

    def held_in_time(self, t_hold: float) -> bool:
        """Whether a hold reached at ``t_hold`` (s) came within the configured bound."""
        return self.since is not None and t_hold - self.since <= self.config.hold_within + 1e-9

    @property
    def asserted(self) -> Dict[str, str]:
        return dict(self._asserted)

    def snapshot(self) -> dict:
        return encode(StopState(self.stopped, self.reason, self.since, self.source,
                                dict(self._asserted), self._enable_t, self._enabled,
                                self._heartbeat_t, self._steady_since, self._armed,
                                list(self.history)))

    def restore(self, state: dict) -> None:
        """snapshot()'s dict back; SnapshotError (naming the key; nothing changed) when it is not
        one."""
        s = decode(StopState, state, "stop latch state")  # type: StopState
        self.stopped, self.reason, self.since, self.source = s.stopped, s.reason, s.since, s.source
        self._asserted = s.asserted
        self._enable_t, self._enabled = s.enable_t, s.enabled
        self._heartbeat_t, self._steady_since = s.heartbeat_t, s.heartbeat_steady_since
        self._armed = s.heartbeat_armed
        self.history = s.history

