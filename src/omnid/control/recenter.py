"""Recentering: the mobile-base controller of payload float mode (the paper's "Mobile Base
Controller for Payload Float Mode").

The base moves to keep the wrist's horizontal offset (x, y) from the workspace centre and the
gimbal yaw alpha_z near zero, so the Delta keeps its full range of motion for force control.  A PD
law turns the offset into a chassis twist that moves the base *toward* the wrist:

    e     = R(mount_yaw) (x, y)              the offset in base_link axes
    e_dz  = dz(e)                            smooth dead zone (below)
    v     = kp_xy e_dz + kd_xy d/dt e_dz     (v_x, v_y) in base_link
    omega = kp_yaw a_dz + kd_yaw d/dt a_dz   a_dz = dz(alpha_z)

so that as the base moves the offset shrinks: the human drags the wrist, the base follows.

The rest target (``rest_speed`` > 0; a departure from the paper's law).  The offset shrinks only
if the wrist stays put while the base moves; a floated payload is weightless, and the Delta's
joint friction (which the springs do not sense) carries the wrist along with the base.  Measured
on the simulated PVC team after a push, the person braking it to a stop and letting go: every
wrist rested 0.6 mm beyond the dead zone's 5 mm edge, the three bases moved at kp_xy x 0.6 mm =
5 mm/s, dragged the payload with them and so never closed the offset (28 mm in 5 s until the
drift guard held two robots); with the feedforward (which adds the base's own velocity back) the
same release ran away to 0.14 m/s.  Following a person and carrying the payload look alike at the
wrist (a steady offset); what differs is whether the wrist moves once the base stops.  So once the
wrist has moved slower than ``rest_speed`` over the ground (odometry plus the offset's rate) and
turned slower than ``rest_yaw_rate`` (the base's yaw rate plus alpha_z's) for ``rest_time`` s,
each channel on its own, the law's offset (gimbal yaw) is that of the pose the wrist then had,
held fixed in the world (carried back by the base's own motion: -v dt, turned by -omega dt);
the base closes on it and
stops, carrying the payload at most the offset's excess over the dead zone.  A person holding the
wrist still while the base recenters is at rest too: the target is then where the hand holds it.
When the wrist is ``rest_release`` m or ``rest_release_yaw`` rad from that pose (a person moves
it), the law takes the measured offset again.  While at rest the feedforward is off.

Measured after that, on pvc_release (pvc_float's moves, then 10 s hands off): closing on the
target still drags the payload.  At the end of the turn the wrists rest 8-12 mm off centre; the
bases, closing the excess over the dead zone at kp_xy x 5 mm, carry their grasps through the
friction (0.6-0.8 N at each wrist, stuck or sliding) and turn the payload with them: 51.8 mm and
4.7 deg after the release, every robot held by its drift guard.  So at rest the base stays put
unless the wrist is ``rest_radius`` m (``rest_radius_yaw`` rad) off centre: a wrist left within
it stays off centre, as far as the person left it, and nothing moves once nobody touches the
payload (0.00 mm, 0.00 deg, every robot floating).  ``rest_relative`` also engages a target when
the wrist is still against a base that moves (a person's push leaves it within rest_release; a
carried wrist does not), so a carry under way when the hands let go stops too: with it a
10 cm COM error in the file still creeps and the drift guards still hold it (at 3 s, after
75 mm; 108 mm without the rest radius).  ``rest_radius`` 0 is the target closed down to the dead
zone (the behaviour before it).

The start yaw (``keep_start_yaw``; a departure from the paper's law, which drives alpha_z to
zero).  A base docked under a wrist turned from it (the payload file's grasp yaw is not the
base's) has alpha_z far from zero when the float begins; the paper's law then turns the base
toward it at omega_max, up to 180 deg, under a payload that floats.  Measured on the random
payloads of omnid.sim.random_payload (bases docked at yaw 0, wrists at any yaw): the turning
base drags its wrist through the Delta's joint friction and its gimbal's, 0.5-1.5 N sideways
on the weightless payload, which then coasts off at 0.1 m/s and turns (seed 1: 0.9 m and 39 deg
after a 20 N shove, held by the guards; seeds 7, 8, 9, 13: 0.4-1.0 m after a guide; 11 of the
18 feasible seeds failed issue 16's release checks on it).  With it the base keeps the yaw
offset it was docked with and turns only as the payload turns from then on (the paper's
purpose, the base following the payload, is kept; what is given up is squaring the base to the
wrist, which the Delta's range of motion does not need: its workspace is about the base's z
axis).  The offset is taken on the first tick after a reset, that is each time the arm turns
compliant.

Smooth dead zone: the dead-zone radius is subtracted from the error's magnitude and its direction
kept, dz(e) = e (|e| - r0) / |e| for |e| > r0 and 0 inside; likewise for the yaw with the
dead-zone angle.  The output is therefore continuous at the edge and no chatter comes from
crossing it.  A channel whose error is inside its dead zone commands exactly zero (before the
limits); the derivative filter keeps running.  Note the consequence of a smooth dead zone on a
kinematic base: the offset converges *onto* the dead-zone edge (the command vanishes there), it
does not have to go inside.

Derivatives are finite differences of the dead-zoned errors through a first-order low-pass of
time constant ``derivative_time_constant`` (backward Euler: rate += dt/(tau + dt) (raw - rate),
stable for any dt); on the first tick the rate is zero.  The yaw difference is wrapped.

Limits (:func:`limit_twist`, shared with the trajectory tracker): the (v_x, v_y) vector is scaled
to at most v_max (direction kept), |omega_z| clipped to omega_max, then the change from the
previous command is limited to a_max dt (on the vector) and alpha_max dt.  The first tick, or a
tick whose time is not after the previous one (dt <= 0), is a zero-length step: the previous
command is output again.

Assumption: the delta_base origin is on base_link's z axis (only its mount yaw is modelled); a
horizontal mount offset is not compensated.

Pure and deterministic: ``step()`` uses the arguments and the attributes the object declares
(``t_prev``, ``error_prev``, ``rate``, ``command``), plain float arithmetic, no clock, no I/O.
"""
import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Dict, Optional, Sequence, Tuple

from omnid.control.checks import ControlConfigError, ControlInputError, check_input
from omnid.control.gains import BASE_GAINS, GainError
from omnid.control.gains import check as check_gains
from omnid.control.gains import values as gain_values
from omnid.control.types import Twist2D
from omnid.model.mecanum import wrap_angle
from omnid.snapshot import SnapshotError, decode_snapshot, encode_snapshot, older
from omnid.validate import check_config

# -- the shared limiter ---------------------------------------------------------------------------

@dataclass(frozen=True)
class TwistLimits:
    """Speed and acceleration bounds of a chassis twist: v_max (m/s, on the (v_x, v_y) vector),
    omega_max (rad/s), a_max (m/s^2, on the vector), alpha_max (rad/s^2); all > 0."""

    v_max: float = 0.5
    omega_max: float = 1.0
    a_max: float = 1.0
    alpha_max: float = 2.0

    RULES = {"v_max": "> 0", "omega_max": "> 0", "a_max": "> 0", "alpha_max": "> 0"}

    def __post_init__(self) -> None:
        check_config(self, ControlConfigError)


def limit_twist(previous: Twist2D, desired: Twist2D, dt: float, limits: TwistLimits) -> Twist2D:
    """The command closest to ``desired`` reachable from ``previous`` in ``dt`` s.

    ``desired``'s (v_x, v_y) is scaled to |v| <= v_max (direction kept) and omega_z clipped to
    [-omega_max, omega_max]; the change from ``previous`` is then limited to |dv| <= a_max dt
    (scaled as a vector, direction kept) and |d omega| <= alpha_max dt.  dt <= 0 (or NaN) is a
    zero-length step: ``previous`` is returned unchanged.  ``limits`` is any object with the four
    attributes of :class:`TwistLimits` (both controller configs have them).  If ``previous`` is
    within the speed limits so is the result (it is on the segment between two points of the
    convex limit set); a result still above v_max by rounding is rescaled onto it.
    """
    if not dt > 0.0:
        return previous
    v_max, w_max = limits.v_max, limits.omega_max
    vx, vy, w = desired.v_x, desired.v_y, desired.omega_z
    speed = math.hypot(vx, vy)
    if speed > v_max:
        k = v_max / speed
        vx, vy = vx * k, vy * k
    if w > w_max:
        w = w_max
    elif w < -w_max:
        w = -w_max
    px, py, pw = previous.v_x, previous.v_y, previous.omega_z
    dvx, dvy = vx - px, vy - py
    dv = math.hypot(dvx, dvy)
    dv_max = limits.a_max * dt
    if dv > dv_max:
        k = dv_max / dv
        vx, vy = px + dvx * k, py + dvy * k
        speed = math.hypot(vx, vy)
        if speed > v_max:  # only by rounding, or a previous command above the limit
            k = v_max / speed
            vx, vy = vx * k, vy * k
    dw_max = limits.alpha_max * dt
    if w - pw > dw_max:
        w = min(pw + dw_max, w_max)
    elif w - pw < -dw_max:
        w = max(pw - dw_max, -w_max)
    return Twist2D(vx, vy, w)


# -- recentering ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class RecenterConfig:
    """Gains, filter, dead zone and limits of the recentering controller (SI units).

    kp_xy (1/s, > 0), kd_xy (s, >= 0): PD gains on the (x, y) offset; kp_yaw (1/s, > 0), kd_yaw
    (s, >= 0): on alpha_z; derivative_time_constant (s, >= 0): the derivative's low-pass (0: raw
    finite difference); dead_zone_radius (m, >= 0), dead_zone_yaw (rad, >= 0, < pi); v_max (m/s),
    omega_max (rad/s), a_max (m/s^2), alpha_max (rad/s^2), all > 0; feedforward (in [0, 1)):
    the fraction of the wrist's own ground velocity (the base's odometry plus the offset's rate)
    added to the command, so the base keeps up with a moving payload (a P law alone lags it by
    v / kp_xy: 3 cm at 0.25 m/s for kp_xy = 8/s, where the arm's force headroom along the push
    is a quarter of what it is at the centre); the lag becomes (1 - feedforward) v / kp_xy.
    feedforward_lead_only: the feedforward only while the wrist leads the base along its
    ground velocity (scaled by the cosine between them), none to a base that has overshot.
    rest_speed (m/s, >= 0; 0, the default: the paper's law), rest_yaw_rate (rad/s), rest_time (s),
    rest_release (m), rest_release_yaw (rad): the rest target (see the module docstring): after
    the wrist has moved over the ground slower than rest_speed and turned slower than
    rest_yaw_rate for rest_time s, the base recenters on the pose the wrist then had, held fixed
    in the world, until the wrist is rest_release m or rest_release_yaw rad from it;
    rest_relative: a wrist still against a moving base engages it too; rest_radius (m, >= 0),
    rest_radius_yaw (rad, >= 0, < pi): at rest, the dead zones widened to these, so the base
    stays put unless the wrist is that far off (0: the target is closed down to the dead zone;
    see the module docstring).  keep_start_yaw (False, the default: the paper's law): the yaw
    channel drives alpha_z to the gimbal yaw it had when the recentering engaged (its first tick
    after a reset), not to zero (see the module docstring).
    """

    kp_xy: float = 1.5
    kd_xy: float = 0.1
    kp_yaw: float = 1.0
    kd_yaw: float = 0.05
    derivative_time_constant: float = 0.05
    dead_zone_radius: float = 0.005
    dead_zone_yaw: float = math.radians(1.0)
    v_max: float = 0.5
    omega_max: float = 1.0
    a_max: float = 1.0
    alpha_max: float = 2.0
    feedforward: float = 0.0
    feedforward_lead_only: bool = False
    rest_speed: float = 0.0
    rest_time: float = 0.3
    rest_release: float = 0.003
    rest_yaw_rate: float = 0.02
    rest_release_yaw: float = 0.035
    rest_relative: bool = False
    rest_radius: float = 0.0
    rest_radius_yaw: float = 0.0
    keep_start_yaw: bool = False

    RULES = dict({name: "> 0" for name in (
        "kp_xy", "kp_yaw", "v_max", "omega_max", "a_max", "alpha_max", "rest_time",
        "rest_release", "rest_yaw_rate", "rest_release_yaw")}, **{name: ">= 0" for name in (
            "kd_xy", "kd_yaw", "derivative_time_constant", "dead_zone_radius", "rest_speed",
            "rest_radius")}, feedforward="[0, 1)", dead_zone_yaw=(">= 0", "< pi"),
        rest_radius_yaw=(">= 0", "< pi"))

    def __post_init__(self) -> None:
        check_config(self, ControlConfigError)

    @property
    def limits(self) -> TwistLimits:
        """The speed and acceleration limits as a :class:`TwistLimits`."""
        return TwistLimits(self.v_max, self.omega_max, self.a_max, self.alpha_max)


Vec3 = Tuple[float, float, float]


@dataclass
class RecenterState:
    """The recenterer's state as a snapshot carries it (Recenterer's attributes, the command as
    (v_x, v_y, omega_z); the fields marked older are absent from bags before the rest target)."""

    t_prev: Optional[float]
    error_prev: Vec3
    rate: Vec3
    command: Vec3
    raw_prev: Optional[Vec3] = field(default=None, metadata=older())
    raw_rate: Vec3 = field(default=(0.0, 0.0, 0.0), metadata=older())
    rest_target: Optional[Tuple[float, float]] = field(default=None, metadata=older())
    rest_yaw: Optional[float] = field(default=None, metadata=older())
    rest_timer: Tuple[float, float] = field(default=(0.0, 0.0), metadata=older())
    yaw_start: Optional[float] = field(default=None, metadata=older())

    def check(self) -> str:
        if min(self.rest_timer) < 0:
            return "key 'rest_timer': expected two numbers >= 0, got %r" % (self.rest_timer,)
        return ""


class Recenterer:
    """The recentering PD controller; one ``step()`` per tick.

    State (all of it): ``t_prev`` (s, None before the first tick), ``error_prev`` (the dead-zoned
    (e_x, e_y, alpha_z) of the previous tick), ``rate`` (their filtered derivatives), ``command``
    (the last output), the rest targets' (``raw_prev``, ``raw_rate``, ``rest_target``,
    ``rest_yaw``, ``rest_timer``), ``yaw_start`` (keep_start_yaw's offset, None until taken), and
    the PD gains in ``config`` (``retune`` changes them; the filter, dead zones and ``limits`` are
    constant).
    """

    def __init__(self, config: Optional[RecenterConfig] = None) -> None:
        if config is None:
            config = RecenterConfig()
        if not isinstance(config, RecenterConfig):
            raise ControlConfigError("Recenterer: expected a RecenterConfig, got %r" % (config,))
        self.config = config
        self.limits = config.limits
        self.t_prev = None  # type: Optional[float]
        self.error_prev = (0.0, 0.0, 0.0)  # type: Tuple[float, float, float]
        self.rate = (0.0, 0.0, 0.0)  # type: Tuple[float, float, float]
        self.command = Twist2D()
        self.raw_prev = None  # type: Optional[Tuple[float, float, float]]
        self.raw_rate = (0.0, 0.0, 0.0)  # type: Tuple[float, float, float]
        self.rest_target = None  # type: Optional[Tuple[float, float]]
        self.rest_yaw = None  # type: Optional[float]
        self.rest_timer = (0.0, 0.0)  # type: Tuple[float, float]
        self.yaw_start = None  # type: Optional[float]
        self.reset()

    def reset(self, command: Twist2D = Twist2D()) -> None:
        """Forget the past: the next tick is a first tick.  ``command`` is the twist the base is
        taken to be doing now (the acceleration limit starts from it); zero by default."""
        if not isinstance(command, Twist2D):
            raise ControlInputError("Recenterer.reset: command: expected a Twist2D, got %r"
                                    % (command,))
        self.t_prev = None
        self.error_prev = (0.0, 0.0, 0.0)
        self.rate = (0.0, 0.0, 0.0)
        self.yaw_start = None
        self.raw_prev = None
        self.raw_rate = (0.0, 0.0, 0.0)
        self.rest_target = None
        self.rest_yaw = None
        self.rest_timer = (0.0, 0.0)
        self.command = Twist2D(check_input("Recenterer.reset", "command.v_x", command.v_x),
                               check_input("Recenterer.reset", "command.v_y", command.v_y),
                               check_input("Recenterer.reset", "command.omega_z",
                                           command.omega_z))

    def step(self, t: float, x: float, y: float, alpha_z: float,
             mount_yaw: float = 0.0,
             base_velocity: Optional[Sequence[float]] = None) -> Twist2D:
        """The chassis twist (base_link) for this tick.

        t: time (s, the caller's clock); x, y: the gimbal centre's offset from the workspace
        centre in delta_base axes (m); alpha_z: the gimbal yaw (rad); mount_yaw: the yaw of
        delta_base in base_link (rad); base_velocity: the base's (v_x, v_y[, omega_z]) m/s
        (rad/s) from its wheel odometry (base_link), for the feedforward and the rest target
        (None: neither; without omega_z the rest target takes the last command's).  Raises
        ControlInputError on a non-finite input (state unchanged).
        """
        t = check_input("Recenterer.step", "t", t)
        x = check_input("Recenterer.step", "x", x)
        y = check_input("Recenterer.step", "y", y)
        alpha_z = check_input("Recenterer.step", "alpha_z", alpha_z)
        mount_yaw = check_input("Recenterer.step", "mount_yaw", mount_yaw)
        if base_velocity is not None:
            base_velocity = tuple(check_input("Recenterer.step", "base_velocity[%d]" % k,
                                              base_velocity[k])
                                  for k in range(min(3, len(base_velocity))))
        cfg = self.config
        if cfg.keep_start_yaw:  # the yaw the base was docked with is its zero (docstring)
            if self.yaw_start is None:
                self.yaw_start = wrap_angle(alpha_z)
            alpha_z = wrap_angle(alpha_z - self.yaw_start)

        # The offset in base_link axes, through the smooth dead zones.
        c, s = math.cos(mount_yaw), math.sin(mount_yaw)
        ex, ey = c * x - s * y, s * x + c * y
        dt = 0.0 if self.t_prev is None else t - self.t_prev
        resting = self._rest(dt, ex, ey, wrap_angle(alpha_z), base_velocity)
        if self.rest_target is not None:
            ex, ey = self.rest_target
        if self.rest_yaw is not None:
            alpha_z = self.rest_yaw
        r = math.hypot(ex, ey)
        r0 = cfg.dead_zone_radius
        if self.rest_target is not None and cfg.rest_radius > r0:
            r0 = cfg.rest_radius  # at rest: the base stays unless the wrist is this far off
        inside_xy = not r > r0
        if inside_xy:
            ex = ey = 0.0
        else:
            k = (r - r0) / r
            ex, ey = ex * k, ey * k
        ea = wrap_angle(alpha_z)
        a0 = cfg.dead_zone_yaw
        if self.rest_yaw is not None and cfg.rest_radius_yaw > a0:
            a0 = cfg.rest_radius_yaw
        inside_yaw = not abs(ea) > a0
        ea = 0.0 if inside_yaw else ea - math.copysign(a0, ea)

        # Filtered finite differences; zero on the first tick, unchanged on a dt <= 0 tick.
        if self.t_prev is None:
            dt = 0.0
            rx = ry = ra = 0.0
        else:
            dt = t - self.t_prev
            rx, ry, ra = self.rate
            if dt > 0.0:
                px, py, pa = self.error_prev
                beta = dt / (cfg.derivative_time_constant + dt)
                rx += beta * ((ex - px) / dt - rx)
                ry += beta * ((ey - py) / dt - ry)
                ra += beta * (wrap_angle(ea - pa) / dt - ra)

        if inside_xy:
            vx = vy = 0.0
        else:
            vx = cfg.kp_xy * ex + cfg.kd_xy * rx
            vy = cfg.kp_xy * ey + cfg.kd_xy * ry
        if cfg.feedforward and base_velocity is not None and not resting and not inside_xy:
            # the wrist's ground velocity (the base's plus the offset's rate), while the wrist
            # leads along it: a base that has overshot (the wrist behind it) gets none, or its
            # own velocity fed back would carry the payload on through the joints' friction
            wx, wy = base_velocity[0] + rx, base_velocity[1] + ry
            if not cfg.feedforward_lead_only:  # the whole of it (before the rest target)
                vx += cfg.feedforward * wx
                vy += cfg.feedforward * wy
            elif ex * wx + ey * wy > 0.0:
                ff = cfg.feedforward * (ex * wx + ey * wy) / (math.hypot(ex, ey)
                                                               * math.hypot(wx, wy))
                vx += ff * wx
                vy += ff * wy
        w = 0.0 if inside_yaw else cfg.kp_yaw * ea + cfg.kd_yaw * ra

        command = limit_twist(self.command, Twist2D(vx, vy, w), dt, self.limits)
        self.t_prev = t
        self.error_prev = (ex, ey, ea)
        self.rate = (rx, ry, ra)
        self.command = command
        return command

    def _rest(self, dt: float, ex: float, ey: float, ea: float,
              base_velocity: Optional[Sequence[float]]) -> bool:
        """Update the raw offsets' rates and the rest targets (module docstring; the offset's
        and the gimbal yaw's, each on its own) for the measured offset (ex, ey) (base_link) and
        gimbal yaw ea; whether the offset's target is in use (the feedforward is then off)."""
        cfg = self.config
        if not cfg.rest_speed > 0.0:  # the paper's law: nothing to keep (the config is fixed)
            return False
        if self.raw_prev is not None and dt > 0.0:
            beta = dt / (cfg.derivative_time_constant + dt)
            qx, qy, qa = self.raw_rate
            px, py, pa = self.raw_prev
            self.raw_rate = (qx + beta * ((ex - px) / dt - qx), qy + beta * ((ey - py) / dt - qy),
                             qa + beta * (wrap_angle(ea - pa) / dt - qa))
        self.raw_prev = (ex, ey, ea)
        if base_velocity is None:
            self.rest_target, self.rest_yaw, self.rest_timer = None, None, (0.0, 0.0)
            return False
        if not dt > 0.0:
            return self.rest_target is not None
        # the base's yaw rate: its odometry's when given, else its last command
        w = float(base_velocity[2]) if len(base_velocity) > 2 else self.command.omega_z
        wt = -w * dt  # a pose fixed in the world, seen from the moving base, turns by -w dt
        qx, qy, qa = self.raw_rate
        timer_xy, timer_yaw = self.rest_timer
        if self.rest_target is not None:
            tx = self.rest_target[0] - base_velocity[0] * dt
            ty = self.rest_target[1] - base_velocity[1] * dt
            cw, sw = math.cos(wt), math.sin(wt)
            self.rest_target = (cw * tx - sw * ty, sw * tx + cw * ty)
            if math.hypot(ex - self.rest_target[0], ey - self.rest_target[1]) > cfg.rest_release:
                self.rest_target, timer_xy = None, 0.0  # a person moves it
        else:
            # still over the ground (the base's motion plus the wrist's against it), or (with
            # rest_relative) still against a base that moves: the base carries it, or a person
            # walks it as fast (then the wrist leaves the target and the law follows it again)
            if math.hypot(base_velocity[0] + qx, base_velocity[1] + qy) < cfg.rest_speed \
                    or (cfg.rest_relative and math.hypot(qx, qy) < cfg.rest_speed):
                timer_xy += dt
            else:
                timer_xy = 0.0
            if timer_xy >= cfg.rest_time:
                self.rest_target = (ex, ey)
        if self.rest_yaw is not None:
            self.rest_yaw = wrap_angle(self.rest_yaw + wt)
            if abs(wrap_angle(ea - self.rest_yaw)) > cfg.rest_release_yaw:
                self.rest_yaw, timer_yaw = None, 0.0
        else:
            if abs(w + qa) < cfg.rest_yaw_rate or (cfg.rest_relative
                                                   and abs(qa) < cfg.rest_yaw_rate):
                timer_yaw += dt
            else:
                timer_yaw = 0.0
            if timer_yaw >= cfg.rest_time:
                self.rest_yaw = ea
        self.rest_timer = (timer_xy, timer_yaw)
        return self.rest_target is not None

    # -- snapshots (a replay starts from one; adding them changed nothing above) ----------------

    def retune(self, changes) -> Tuple[bool, str]:
        """Change the PD gains (omnid.control.gains.BASE_GAINS) from the next step on; all or
        nothing, refused with the reason naming the key when unknown or out of range."""
        try:
            new = check_gains(changes, BASE_GAINS, "Recenterer.retune")  # type: Dict[str, Any]
        except GainError as e:
            return False, str(e)
        self.config = dataclasses.replace(self.config, **new)
        return True, ""

    def gains(self) -> dict:
        """The PD gains in force, by name."""
        return gain_values(self.config, BASE_GAINS)

    def snapshot(self) -> dict:
        """The state (the class docstring's attributes) as a JSON-serialisable dict, with the
        gains in force; ``restore()`` on a Recenterer of the same config makes it step exactly
        like this one."""
        c = self.command
        return encode_snapshot("recenter", RecenterState(
            self.t_prev, self.error_prev, self.rate, (c.v_x, c.v_y, c.omega_z), self.raw_prev,
            self.raw_rate, self.rest_target, self.rest_yaw, self.rest_timer, self.yaw_start),
            gains=self.gains())

    def restore(self, state: dict) -> None:
        """Take the state of ``snapshot()``'s dict.  SnapshotError (naming the key) on a dict that
        is not one, and then nothing has changed."""
        owner = "Recenterer.restore"
        s, extra = decode_snapshot(RecenterState, state, owner, "recenter", ("gains",))
        try:
            gains = check_gains(extra["gains"], BASE_GAINS, owner + ": key 'gains'",
                                complete=True)  # type: Dict[str, Any]
        except GainError as e:
            raise SnapshotError(str(e))
        self.config = dataclasses.replace(self.config, **gains)
        self.t_prev, self.error_prev, self.rate = s.t_prev, s.error_prev, s.rate
        self.command = Twist2D(*s.command)
        self.raw_prev, self.raw_rate = s.raw_prev, s.raw_rate
        self.rest_target, self.rest_yaw, self.rest_timer = s.rest_target, s.rest_yaw, s.rest_timer
        self.yaw_start = s.yaw_start
