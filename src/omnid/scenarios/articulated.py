"""The articulated payload: two bodies on a hinge, folded by the people holding it, carried by the
team (the paper's articulated demonstration)."""
import math
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

from omnid.control.arm_controller import Mode
from omnid.model.manipulability import grasp_force_rank, payload_manipulability
from omnid.scenarios.common import run_for, setup_team, start_float, supports
from omnid.sim.batch import Metrics, Recorder
from omnid.sim.humans import PathTracker
from omnid.sim.rigid import rodrigues
from omnid.sim.team import TeamSim


def assembly_com(sim: TeamSim) -> List[float]:
    """World COM (m) of the payload's bodies with the arms' moving masses lumped on."""
    bodies = sim.physics.bodies
    M = sum(b.mass for b in bodies)
    return [sum(b.mass * b.p[k] for b in bodies) / M for k in range(3)]


def rotation_vector(R) -> List[float]:
    """The rotation vector (rad) of rotation matrix R (angles below pi)."""
    c = max(-1.0, min(1.0, (R[0][0] + R[1][1] + R[2][2] - 1.0) / 2.0))
    a = math.acos(c)
    v = [R[2][1] - R[1][2], R[0][2] - R[2][0], R[1][0] - R[0][1]]
    n = math.sqrt(sum(x * x for x in v))
    return [0.0, 0.0, 0.0] if n < 1e-12 else [a * x / n for x in v]


def relative_rotation(R1, R0) -> List[float]:
    """Rotation vector (rad, world) of R1 R0^T."""
    return rotation_vector([[sum(R1[r][k] * R0[c][k] for k in range(3)) for c in range(3)]
                             for r in range(3)])


def moment_about(line_point, u, point, force) -> float:
    d = [point[k] - line_point[k] for k in range(3)]
    m = [d[1] * force[2] - d[2] * force[1], d[2] * force[0] - d[0] * force[2],
         d[0] * force[1] - d[1] * force[0]]
    return sum(m[k] * u[k] for k in range(3))


def articulated(spec: dict, duration: Optional[float], robots: Optional[int],
                payload: Optional[str]) -> Metrics:
    """Three Omnids in approximate float under the hinged two-panel payload, two humans (one hand
    per panel, gripping): each of the 7 payload dof moved in turn, then the fold that brings the
    three wrists into line, and a roll about that line which only the humans can drive."""
    sim = setup_team(spec, payload, robots)
    ph = sim.physics
    rec = Recorder(sim)
    reason = start_float(sim, rec, spec.get("startup_timeout", 4.0), Mode.APPROX_FLOAT)
    out = {}  # type: Metrics
    hands = spec["hands"]
    peaks = [0.0 for _ in hands]
    if not reason:
        run_for(sim, rec, spec.get("settle", 0.2))
        rec.set_reference()
        rec.track_forces = True
        dofs = {}  # type: Dict[str, Metrics]

        def watch(s: TeamSim) -> None:
            for i, h in enumerate(ph.humans):
                peaks[i] = max(peaks[i], math.sqrt(sum(f * f for f in h.last_force)))

        def saturated() -> int:
            return sum(l.torque_limit_reports + l.controller.counter.support_scaled
                       + l.controller.counter.other_scaled for l in sim.links)

        for seg in spec["segments"]:
            name, T = seg["dof"], seg.get("duration", spec.get("duration", 2.5))
            sat0 = saturated()
            if duration is not None:
                T = duration
            com0 = assembly_com(sim)
            R0s = [[list(r) for r in b.R] for b in ph.bodies]
            hinge0 = ph.hinges[0].angle(ph.bodies)
            wrists = [ph.bodies[r.body].point(r.grasp) for r in ph.robots]
            t0 = sim.t + 0.01
            humans = []
            for i, hand in enumerate(hands):
                b = ph.bodies[hand["body"]]
                h = b.point(hand["handle"])
                disp, rot = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
                centre = None
                if "move" in seg:
                    disp = list(seg["move"])
                elif "rotate_deg" in seg:
                    rot, centre = [math.radians(x) for x in seg["rotate_deg"]], com0
                elif "fold_to_deg" in seg:  # to an absolute hinge angle
                    if hand["body"] == ph.hinges[0].child:
                        fold = math.radians(fold_target(seg, sim.payload)) - hinge0
                        ax = ph.bodies[ph.hinges[0].parent].R
                        a = ph.hinges[0].axis
                        rot = [fold * sum(ax[r][k] * a[k] for k in range(3)) for r in range(3)]
                        centre = ph.bodies[ph.hinges[0].parent].point(ph.hinges[0].point)
                elif "roll_about_wrists_deg" in seg:
                    a, c = wrists[0], wrists[1]
                    u = [c[k] - a[k] for k in range(3)]
                    n = math.sqrt(sum(x * x for x in u))
                    rot = [math.radians(seg["roll_about_wrists_deg"]) * x / n for x in u]
                    centre = a
                if centre is not None:
                    Rm = rodrigues(rot, 1.0)
                    d = [h[k] - centre[k] for k in range(3)]
                    disp = [sum(Rm[r][k] * d[k] for k in range(3)) - d[r] for r in range(3)]
                humans.append(PathTracker(
                    t0, T, disp, hand["handle"], hands[i].get("kp", 300.0),
                    hands[i].get("kd", 80.0), hands[i].get("max_force", 60.0),
                    release=t0 + T + seg.get("hold", 0.5), kr=hands[i].get("kr", 30.0),
                    dr=hands[i].get("dr", 8.0), max_torque=hands[i].get("max_torque", 10.0),
                    turn=rot, body=hand["body"]))
            ph.humans[:] = humans
            seg_peaks = list(peaks)
            peaks[:] = [0.0 for _ in hands]
            while sim.t < humans[0].release - 1e-9:
                sim.control_step(watch)
                rec.sample(sim)
            com1 = assembly_com(sim)
            res = {"peak_force_N": max(peaks),
                   "moved_m": [com1[k] - com0[k] for k in range(3)],
                   "rotated_deg": [math.degrees(x) for x in
                                   relative_rotation(ph.bodies[0].R, R0s[0])],
                   "hinge_deg": math.degrees(ph.hinges[0].angle(ph.bodies) - hinge0),
                   "hinge_angle_deg": math.degrees(ph.hinges[0].angle(ph.bodies)),
                   "saturation_events": saturated() - sat0}
            if "roll_about_wrists_deg" in seg:
                res["wrist_motion_m"] = max(
                    math.sqrt(sum((ph.bodies[r.body].point(r.grasp)[k] - w[k]) ** 2
                                  for k in range(3))) for r, w in zip(ph.robots, wrists))
            dofs[name] = res
            peaks[:] = [max(a, b) for a, b in zip(peaks, seg_peaks)]
            if name == "hinge":
                out["collinear"] = collinear(sim, payload_manipulability, humans)
        rec.track_forces = False
        ph.humans[:] = []
        out["dofs"] = dofs
    m = rec.metrics()
    m.update(out)
    m["human_force_peaks_N"] = peaks
    m.update({"refused": bool(reason), "reason": reason})
    c = spec.get("claims", {})
    ok = not reason and "dofs" in out
    dofs = out.get("dofs", {})

    def achieved(seg: dict) -> bool:
        r = dofs.get(seg["dof"])
        if r is None:
            return False
        frac = c.get("achieved", 0.8)
        if "move" in seg:
            want = seg["move"]
            k = max(range(3), key=lambda j: abs(want[j]))
            return r["moved_m"][k] / want[k] >= frac
        if "rotate_deg" in seg:
            want = seg["rotate_deg"]
            k = max(range(3), key=lambda j: abs(want[j]))
            return r["rotated_deg"][k] / want[k] >= frac
        if "fold_to_deg" in seg:
            want = fold_target(seg, sim.payload)
            return abs(r["hinge_angle_deg"] - want) <= (1 - frac) * abs(want)
        return True

    col = out.get("collinear", {})
    m["claims"] = {
        "approx_float": not reason,
        "every_dof_moved": ok and all(achieved(seg) for seg in spec["segments"]),
        "human_force_under_20N": ok and max(peaks) < c.get("human_force_N", 20.0),
        "wrists_in_line": ok and bool(col) and col["line_distance_m"] < c.get("line_m", 0.01),
        "rank_drops_in_line": ok and bool(col) and col["force_rank"] < col["force_rank_nominal"]
        and col["rank"] < col["rank_nominal"],
        "line_torque_from_humans": ok and bool(col) and abs(col["robots_moment_Nm"])
        <= 1.1 * col["robots_moment_bound_Nm"] + 0.05
        and abs(col["humans_moment_Nm"] + col["gravity_moment_Nm"] + col["robots_moment_Nm"])
        < 0.1 * abs(col["gravity_moment_Nm"]) + 0.1,
        "support_share": supports(m),
        "no_boundary_contacts": m["boundary_contacts"] == 0,
        "no_saturation": m["saturation_events"] == 0,
    }
    return m


def fold_target(seg: dict, payload) -> float:
    """The hinge angle (deg) a fold segment asks for: a number, or ``collinear``: the smallest
    fold that brings the child's grasp onto the line through the parent's first two grasps."""
    if seg["fold_to_deg"] != "collinear":
        return float(seg["fold_to_deg"])
    h = payload.hinges[0]
    parent = [g.position for g in payload.grasps if g.body == h.parent][:2]
    child = [g.position for g in payload.grasps if g.body == h.child][0]
    (ax, ay, _), (bx, by, _) = parent
    ux, uy = bx - ax, by - ay
    dx, dy = child[0] - h.point[0], child[1] - h.point[1]

    def side(phi: float) -> float:  # signed distance (times |u|) of the folded grasp from the line
        c, s_ = math.cos(phi), math.sin(phi)
        px, py = h.point[0] + c * dx - s_ * dy, h.point[1] + s_ * dx + c * dy
        return ux * (py - ay) - uy * (px - ax)

    best = None
    for sign in (1.0, -1.0):  # bisect on each side of 0 for the first crossing
        lo, hi = 0.0, None
        for k in range(1, 181):
            if side(0.0) * side(sign * math.radians(k)) <= 0.0:
                hi = sign * math.radians(k)
                lo = sign * math.radians(k - 1)
                break
        if hi is None:
            continue
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if side(lo) * side(mid) <= 0.0:
                hi = mid
            else:
                lo = mid
        if best is None or abs(hi) < abs(best):
            best = hi
    if best is None:
        raise ValueError("fold_to_deg collinear: no fold brings the grasps into line")
    return math.degrees(best)


def collinear(sim: TeamSim, payload_manipulability, hands: Sequence[PathTracker]) -> Metrics:
    """The wrists' line after the fold: how far wrist 3 is off it, the moments about it (robots,
    humans, gravity; Nm) and the manipulability rank there and at the nominal pose."""
    ph = sim.physics
    w = [ph.bodies[r.body].point(r.grasp) for r in ph.robots]
    u = [w[1][k] - w[0][k] for k in range(3)]
    n = math.sqrt(sum(x * x for x in u))
    u = [x / n for x in u]
    d = [w[2][k] - w[0][k] for k in range(3)]
    along = sum(d[k] * u[k] for k in range(3))
    dist = math.sqrt(max(0.0, sum(x * x for x in d) - along * along))
    robots = sum(moment_about(w[0], u, wi, r.force) for wi, r in zip(w, ph.robots))
    humans = 0.0
    for h in hands:  # (the physics' humans)
        b = ph.bodies[h.body]
        humans += moment_about(w[0], u, b.point(h.handle), h.last_force)
        humans += sum(h.last_torque[k] * u[k] for k in range(3))
    gravity = sum(moment_about(w[0], u, b.point(com), (0.0, 0.0, -m * ph.g))
                  for b, (m, com) in zip(ph.bodies, ph.loads))
    pay = sim.payload
    assert pay is not None  # (the hinged payload)
    hinges = pay.hinges
    grasps_now = []  # the grasps in a payload frame that follows body 0 (hinge angle folded in)
    R0 = ph.bodies[0].R
    o = ph.bodies[0].point((0.0, 0.0, 0.0))
    for wi in w:
        dd = [wi[k] - o[k] for k in range(3)]
        grasps_now.append([sum(R0[k][r] * dd[k] for k in range(3)) for r in range(3)])
    kw = dict(hinges=hinges, body_of_grasp=[g.body for g in pay.grasps],
              body_masses=[b.mass for b in pay.bodies], rtol=0.01)
    bodies_of = [g.body for g in pay.grasps]
    line = grasp_force_rank(grasps_now, hinges, bodies_of, rtol=0.01)
    nominal = grasp_force_rank([g.position for g in pay.grasps], hinges, bodies_of, rtol=0.01)
    return {"line_distance_m": dist, "robots_moment_Nm": robots, "humans_moment_Nm": humans,
            "gravity_moment_Nm": gravity,
            # what the robots' forces could add about the line: |f| times wrist 3's offset
            "robots_moment_bound_Nm": dist * math.sqrt(sum(x * x for x in ph.robots[2].force)),
            # rank counting singular values above 1 % of the largest (wrist 3 is mm off the
            # line, not exactly on it), and the smallest singular value relative to the largest
            "force_rank": line[0], "force_rank_nominal": nominal[0],
            "force_sigma_ratio": line[2], "force_sigma_ratio_nominal": nominal[2],
            "rank": payload_manipulability(grasps_now, **kw).rank,
            "rank_nominal": payload_manipulability([g.position for g in pay.grasps], **kw).rank}
