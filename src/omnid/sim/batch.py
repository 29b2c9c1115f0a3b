"""Building a team simulation from files, and recording its metrics.

``build_team`` lays the robots out so that every gimbal centre starts at its arm's home position
(payload level, payload frame origin at world height home_z - grasp z) and builds the truth (the
payload file with the profile's COM error; the arm masses scaled; torque-sensing errors and
friction per robot).  With ``preload`` the team starts as robots start: powered on and braked,
each arm's springs carrying its own moving parts, the payload resting on a stand under its true
COM with its grasps at the wrists; then people lower the stand (``SET_DOWN_SPEED``) until the
braked springs take the payload and the stand is away, and the payload rests on the springs
alone for ``SET_DOWN_SETTLE`` s -- firmware and physics only, before any host talks to the
robots.  Whatever load that puts on each robot is what its start-up measures: never the truth's
share by construction.

``Recorder`` samples after every control tick: payload drift and tilt against a reference pose,
the human and inertial force (both through the same 20 ms first-order filter; their peaks, and
their peaks over the ticks the speed limit's constraint stack does not damp on any robot, since
that damping is meant to be felt: ``damped_ticks`` counts the others), support forces, the guards (warning
ticks, stops, the lowest speed scaling and the most damping asked), and at the end the counters (boundary contacts, brakes, saturation, the largest true joint
torque).  Units SI; forces N in world axes; angles reported in degrees only in metric names
ending ``_deg``.
"""
import math
import time
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

from omnid.config import RobotConfig
from omnid.errors import OmnidError
from omnid.model.payload import Body, Payload, PayloadError, ShareStatus, payload_shares
from omnid.sim.delta_chain import DeltaChain
from omnid.sim.physics import G, HingeJoint, RobotState, Stand, TeamPhysics, joint_torques_for
from omnid.sim.plant_errors import PlantErrors
from omnid.sim.rigid import combined_body, vec3
from omnid.sim.team import TeamSim

Metrics = Dict[str, Any]
"""A run's metrics by name (Recorder.metrics, the scenarios' results): numbers, lists of them,
strings or None, each name's kind fixed by the code that writes it and read back by name."""


class ScenarioError(OmnidError):
    """A simulation asked for with arguments it cannot run with (the CLI prints the one line and
    exits 2): too many robots for the payload's grasps, a payload for a bare arm, ..."""


def truth_payload(payload: Payload, errors: PlantErrors) -> Payload:
    """The payload as it really is: the file's bodies, masses, inertias and hinges, body 0's COM
    moved by errors.com_error (not for a single grasp: a point mass hangs under its one ball
    joint)."""
    e = errors.com_error if len(payload.grasps) > 1 else (0.0, 0.0, 0.0)
    bodies = list(payload.bodies)
    b = bodies[0]
    bodies[0] = Body(b.mass, vec3(b.com[k] + e[k] for k in range(3)), b.inertia)
    return Payload(payload.name + "_truth", tuple(bodies), payload.grasps, payload.hinges)


def build_team(cfg: RobotConfig, payload: Optional[Payload], errors: PlantErrors,
               robots: Optional[int] = None, preload: bool = True, stand: bool = False,
               humans: Sequence = (), gravity: bool = True, control=None,
               recenter=None) -> TeamSim:
    """A TeamSim for the payload file (see the module docstring); ``robots`` (default: one per
    grasp) uses the first grasps; ``stand`` puts a stand under the true COM at its start height.
    ``payload`` None: one Omnid with nothing on its wrist (the body is the arm's moving mass at
    the gimbal centre; the controller gets no payload file)."""
    if payload is None:
        return _build_bare(cfg, errors, humans, gravity, control, recenter)
    n = len(payload.grasps) if robots is None else int(robots)
    if not 1 <= n <= len(payload.grasps):
        raise ScenarioError("--robots: expected 1..%d for %s (one per grasp), got %r"
                            % (len(payload.grasps), payload.name, robots))
    if n < len(payload.grasps):
        payload = Payload(payload.name, payload.bodies, payload.grasps[:n], payload.hinges)
    # the team's statics, as `omnid shares` solves them: a layout it refuses is not simulated
    # (two robots at one grasp ran into an oscillation stop and a run that "completed")
    try:
        statics = payload_shares(payload, np.eye(3))
    except PayloadError as refused:  # (two robots, the COM off the line between them)
        raise ScenarioError("payload %s on %d robots: %s" % (payload.name, n, refused))
    if statics.status is ShareStatus.SINGULAR and not payload.hinges:
        raise ScenarioError("payload %s on %d robots: singular grasp layout: %s"
                            % (payload.name, n, statics.message))
    truth = truth_payload(payload, errors)
    home = [float(v) for v in cfg.delta.home_position]
    states = []
    for i, g in enumerate(payload.grasps):
        e = errors.robot(i)
        states.append(RobotState(
            grasp=g.position, body=g.body, x=g.position[0] - home[0],
            y=g.position[1] - home[1], grasp_rpy=g.rpy, masses=e.true_masses(cfg.masses),
            torque_gain_error=e.torque_gain_error, torque_bias=e.torque_bias,
            stiction=e.stiction, coulomb=e.coulomb, chain=DeltaChain.build(cfg.delta, e.geometry),
            gimbal_friction=e.gimbal_friction))
    z0 = home[2] - payload.grasps[0].position[2]
    bodies = []
    for j, tb in enumerate(truth.bodies):  # each body with its robots' moving masses lumped on
        body = combined_body(tb.mass, tb.com, tb.inertia,
                             [(s.masses.moving_mass, s.grasp) for s in states if s.body == j])
        body.p = [body.com[0], body.com[1], body.com[2] + z0]
        bodies.append(body)
    hinges = [HingeJoint(h.parent, h.child, h.point, h.axis)
              for h in truth.hinges]
    st = None
    tb = truth.bodies[0]
    if stand:
        st = Stand(tb.com, tb.com[2] + z0)
    physics = TeamPhysics(bodies, [b.mass for b in truth.bodies], [b.com for b in truth.bodies],
                          cfg.delta, states, cfg.sea.stiffness, errors.base_lag, gravity, st,
                          humans, hinges=hinges)
    phis = None
    if preload and gravity or stand:  # braked at power-on: the springs carry the arm alone
        phis = [_arm_alone_phi(cfg, s) for s in states]
    if preload and gravity and not stand:  # people lower the payload onto the braked arms
        physics.stand = Stand(tb.com, tb.com[2] + z0)
    slips = [errors.robot(i).wheel_slip for i in range(n)]
    zeros = [errors.robot(i).encoder_zero for i in range(n)]
    cals = [errors.calibration(i) for i in range(n)]
    if physics.stand is not None and not stand:
        # the set-down, before any host: its own firmwares, braked from power-on; the team
        # then starts at t = 0 from the actuator angles and the physics it left
        phis = set_down(TeamSim(cfg, payload, physics, phis, control, recenter, slips,
                                encoder_zero=zeros, calibrations=cals))
        physics.t, physics.ticks = 0.0, 0
    return TeamSim(cfg, payload, physics, phis, control, recenter, slips, encoder_zero=zeros,
                   calibrations=cals)


SET_DOWN_SPEED = 0.02
"""m/s: how fast people lower the stand under the payload (a careful two-handed set-down)."""
SET_DOWN_DROP = 0.06
"""m: the stand goes this far below where it began (the springs take the payload within the
first 3 cm: its share over the wrist stiffness) and is then taken away."""
SET_DOWN_SETTLE = 1.0
"""s: the payload rests on the braked springs alone before the scenario begins."""


def set_down(sim: TeamSim, speed: float = SET_DOWN_SPEED, drop: float = SET_DOWN_DROP,
             settle: float = SET_DOWN_SETTLE) -> List[List[float]]:
    """Lower the stand under the payload by ``drop`` m at ``speed`` m/s, take it away, let the
    payload rest for ``settle`` s: firmware and physics ticks only (the robots are powered on
    and braked; no host talks to them yet).  Returns each firmware's actuator angles (rad)
    then: braked, they are where the next power-on finds them."""
    st = sim.physics.stand
    assert st is not None  # (build_team sets one down only under a stand)
    z0 = st.z
    n = int(math.ceil(drop / speed * 800.0))
    for i in range(n):
        st.z = z0 - speed * (i + 1) / 800.0
        sim.advance()
    sim.physics.stand = None
    for _ in range(int(round(settle * 800.0))):
        sim.advance()
    return [[float(v) for v in link.firmware.actuator_angles()] for link in sim.links]


def _arm_alone_phi(cfg: RobotConfig, s: RobotState,
                   force: Sequence[float] = (0.0, 0.0, 0.0)) -> List[float]:
    """The actuator angles (rad) at which this robot's springs carry its own moving parts at its
    current pose, and ``force`` (N, on the payload) beyond them, as the firmware's
    k (phi - theta) reads them (its sensing errors included)."""
    if s.chain is not None:  # the arm as built: its own statics
        links, moving = TeamPhysics._chain_terms_of(s, G)
        tau = s.chain.joint_torques(s.theta, s.wrist, list(force), links, moving)
        assert tau is not None  # (a start pose is regular)
    else:
        tau = joint_torques_for(cfg.delta, s.masses, s.theta, s.wrist, list(force))
    return [s.theta[k] + ((1.0 + s.torque_gain_error[k]) * tau[k] + s.torque_bias[k])
            / cfg.sea.stiffness for k in range(3)]


def _build_bare(cfg: RobotConfig, errors: PlantErrors, humans: Sequence, gravity: bool,
                control, recenter) -> TeamSim:
    """One Omnid, no payload: the springs start carrying the arm's own moving parts."""
    home = [float(v) for v in cfg.delta.home_position]
    e = errors.robot(0)
    state = RobotState(grasp=(0.0, 0.0, 0.0), x=-home[0], y=-home[1],
                       masses=e.true_masses(cfg.masses),
                       torque_gain_error=e.torque_gain_error,
                       torque_bias=e.torque_bias, stiction=e.stiction, coulomb=e.coulomb,
                       chain=DeltaChain.build(cfg.delta, e.geometry),
                       gimbal_friction=e.gimbal_friction)
    body = combined_body(0.0, (0.0, 0.0, 0.0), [0.0] * 9, [(state.masses.moving_mass,
                                                           (0.0, 0.0, 0.0))])
    body.p = [0.0, 0.0, home[2]]
    physics = TeamPhysics(body, 0.0, (0.0, 0.0, 0.0), cfg.delta, [state], cfg.sea.stiffness,
                          errors.base_lag, gravity, None, humans)
    return TeamSim(cfg, None, physics, [_arm_alone_phi(cfg, state)], control, recenter,
                   [e.wheel_slip], encoder_zero=[e.encoder_zero],
                   calibrations=[errors.calibration(0)])


def tilt_deg(R, R0) -> float:
    """Angle (deg) between the payload's z axis now and in the reference pose."""
    c = sum(R[k][2] * R0[k][2] for k in range(3))
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


class Recorder:
    """Metrics of one run (see the module docstring); call ``sample(sim)`` per control tick."""

    def __init__(self, sim: TeamSim, filter_tc: float = 0.02) -> None:
        self.sim = sim
        self.filter_tc = filter_tc
        self.wall_start = time.perf_counter()
        self.virtual_start = sim.t
        self.reference = None  # type: Optional[tuple]
        self.drift = 0.0
        self.tilt = 0.0
        self.human_peak = 0.0
        self.inertial_peak = 0.0
        self.human_torque_peak = 0.0
        self.inertial_torque_peak = 0.0
        self.speed_peak = 0.0
        self._v_prev = None  # type: Optional[List[float]]
        self._L_prev = None  # type: Optional[List[float]]
        self._fh = [0.0, 0.0, 0.0]
        self._fi = [0.0, 0.0, 0.0]
        self._th = [0.0, 0.0, 0.0]
        self._ti = [0.0, 0.0, 0.0]
        self.support = [[] for _ in sim.physics.robots]  # type: List[List[float]]
        self.track_forces = False
        # each robot's static share of the payload file's weight at the start pose (N, up): the
        # support is watched against it from set_reference() on (the payload is held)
        self.shares = [0.0] * len(sim.physics.robots)
        if sim.payload is not None:
            self.shares = [float(f[2]) for f in payload_shares(sim.payload, np.eye(3)).forces]
        self.share_min = [math.inf] * len(self.shares)
        # the guards (omnid.safety): warning ticks (any robot), the first one's text, the lowest
        # speed scaling and the most damping the constraint stack asked of any robot
        self.guard_warnings = 0
        self.guard_warning_first = ""
        self.scaling_min = 1.0
        self.damping_peak = 0.0
        self.damped_ticks = 0  # ticks the constraint stack damped on some robot
        self.human_free = self.inertial_free = 0.0  # the peaks over the other ticks

    def set_reference(self) -> None:
        """Drift and tilt are measured from the pose now."""
        b = self.sim.physics.body
        self.reference = (list(b.p), [list(r) for r in b.R])
        self.drift = self.tilt = 0.0

    def sample(self, sim: TeamSim) -> None:
        ph = sim.physics
        b = ph.body
        if self.reference is not None:
            p0, R0 = self.reference
            self.drift = max(self.drift, math.sqrt(sum((b.p[k] - p0[k]) ** 2 for k in range(3))))
            self.tilt = max(self.tilt, tilt_deg(b.R, R0))
        dt = 0.01
        a = dt / (self.filter_tc + dt)
        v_prev, L_prev = self._v_prev, self._L_prev
        if v_prev is not None and L_prev is not None:  # (both kept from the first sample on)
            acc = [(b.v[k] - v_prev[k]) / dt for k in range(3)]
            f_acc = [b.mass * x for x in acc]
            self._fi = [self._fi[k] + a * (f_acc[k] - self._fi[k]) for k in range(3)]
            ti = [(b.Lw[k] - L_prev[k]) / dt for k in range(3)]  # dL/dt about the COM
            self._ti = [self._ti[k] + a * (ti[k] - self._ti[k]) for k in range(3)]
        self._v_prev = list(b.v)
        self._L_prev = list(b.Lw)
        self._fh = [self._fh[k] + a * (ph.human_force[k] - self._fh[k]) for k in range(3)]
        self._th = [self._th[k] + a * (ph.human_torque[k] - self._th[k]) for k in range(3)]
        damped = False
        warned = ""
        for link in sim.links:  # the guards: warnings, and the constraint stack's verdicts
            last = link.driver.last
            if last is not None and last.warning and not warned:
                warned = last.warning
            v = link.controller.verdict
            if v is not None:
                damped = damped or v.scaling < 1.0
                self.scaling_min = min(self.scaling_min, v.scaling)
                self.damping_peak = max(self.damping_peak, v.damping)
        if warned:
            self.guard_warnings += 1
            self.guard_warning_first = self.guard_warning_first or warned
        if damped:
            self.damped_ticks += 1
        if self.track_forces:
            fh = math.sqrt(sum(x * x for x in self._fh))
            fi = math.sqrt(sum(x * x for x in self._fi))
            self.human_peak, self.inertial_peak = max(self.human_peak, fh), \
                max(self.inertial_peak, fi)
            if not damped:  # (the speed limit's damping is felt on purpose)
                self.human_free = max(self.human_free, fh)
                self.inertial_free = max(self.inertial_free, fi)
            self.human_torque_peak = max(self.human_torque_peak,
                                         math.sqrt(sum(x * x for x in self._th)))
            self.inertial_torque_peak = max(self.inertial_torque_peak,
                                            math.sqrt(sum(x * x for x in self._ti)))
        if self.track_forces:
            self.speed_peak = max(self.speed_peak, math.sqrt(sum(x * x for x in b.v)))
        for i, r in enumerate(ph.robots):
            self.support[i].append(r.force[2])
            if self.reference is not None and self.shares[i] > 0.0:
                self.share_min[i] = min(self.share_min[i], r.force[2] / self.shares[i])

    def metrics(self) -> Metrics:
        """The common metric dict (see omnid.scenarios)."""
        sim = self.sim
        wall = time.perf_counter() - self.wall_start
        virtual = sim.t - self.virtual_start
        links = sim.links
        sat = sum(l.torque_limit_reports + l.controller.counter.support_scaled
                  + l.controller.counter.other_scaled for l in links)
        return {
            "payload_drift_m": self.drift,
            "payload_tilt_deg": self.tilt,
            "human_force_peak_N": self.human_peak,
            "inertial_force_peak_N": self.inertial_peak,
            "human_torque_peak_Nm": self.human_torque_peak,
            "inertial_torque_peak_Nm": self.inertial_torque_peak,
            "payload_speed_peak_m_s": self.speed_peak,
            "support_force_N": [float(np.mean(s)) if s else 0.0 for s in self.support],
            "support_share_min": [v if math.isfinite(v) else None for v in self.share_min],
            "max_joint_torque_Nm": max(r.max_torque for r in sim.physics.robots),
            "boundary_contacts": sum(r.contacts for r in sim.physics.robots),
            "lost_replies": [l.lost_replies for l in links],  # (a lossy link's: reply_loss)
            "brake_events": sum(l.brake_commands + sum(1 for e in l.firmware.events()
                                                       if e.name == "brake") for l in links),
            "saturation_events": sat,
            "warning_ticks": self.guard_warnings,
            "first_warning": self.guard_warning_first,
            "stops": [list(h) for l in links for h in l.driver.stop.history],
            "speed_scaling_min": self.scaling_min,
            "damped_ticks": self.damped_ticks,
            "human_force_peak_undamped_N": self.human_free,
            "inertial_force_peak_undamped_N": self.inertial_free,
            "speed_damping_peak_N_s_m": self.damping_peak,
            "real_time_factor": virtual / wall if wall > 0 else float("inf"),
            "virtual_time_s": virtual,
        }
