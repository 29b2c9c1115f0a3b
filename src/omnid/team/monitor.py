"""The team monitor's core: the payload pose from the wrists, live manipulability and
collinearity, the team's passive stiffness against the paper's safety bounds.

``TeamMonitor.update(wrists, thetas)`` takes each robot's gimbal centre in ``world`` (m; None for
a robot not heard from) and its proximal angles (rad; for its wrist stiffness) and returns a
``TeamView``:
- the payload pose: the rigid transform (Kabsch least squares) taking the payload file's grasp
  points onto the measured gimbal centres (at least three robots, not collinear), with the fit's
  RMS residual (m): the team's payload frame, estimated by the monitor alone;
- the manipulability rank (omnid.model.manipulability, counting singular values above ``rtol`` of
  the largest) of the grasps where they are measured, in the estimated payload frame, and the
  force rank of omnid.model.manipulability.grasp_force_rank with its smallest-to-largest singular
  value ratio: it falls toward 0 as the wrists approach a line; below ``collinear_warn`` the view
  carries a warning (the torque about that line must come from the people);
- the largest eigenvalue of each wrist's stiffness K_i and of the payload's translational and
  rotational stiffness, each against its bound (config safety), with advice when exceeded (the
  springs' passive stiffness at this pose: a property of the hardware and the layout, reported
  as a value, not a standing warning).
"""
import math
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

import numpy as np

from omnid.config import RobotConfig
from omnid.model.manipulability import grasp_force_rank, payload_manipulability
from omnid.model.payload import Payload
from omnid.model.stiffness import (
    check_payload_stiffness,
    check_wrist_stiffness,
    payload_stiffness,
    wrist_stiffness,
)


@dataclass(frozen=True)
class TeamView:
    robots: int                      # robots heard from
    position: Optional[Tuple[float, float, float]]    # payload frame origin in world (m)
    rotation: Optional[np.ndarray]   # (3, 3) payload frame -> world
    residual: float                  # m, RMS of the pose fit (NaN without a pose)
    rank: int                        # manipulability rank (0 without a pose)
    n_p: int                         # payload dof
    force_rank: int
    collinearity: float              # sigma_min / sigma_max of the grasp force map
    wrist_stiffness: Tuple[float, ...]   # N/m, largest eigenvalue of each K_i
    payload_stiffness: Tuple[float, float]  # N/m and Nm/rad, largest eigenvalues
    warnings: Tuple[str, ...]        # what is wrong now (collinear wrists, robots unheard)
    advice: Tuple[str, ...] = ()     # the passive stiffness over its bounds: the hardware's


def fit_pose(model: Sequence[Sequence[float]], measured: Sequence[Sequence[float]]
             ) -> Tuple[np.ndarray, np.ndarray, float]:
    """R, p, rms: measured ~ R model + p (Kabsch, proper rotation)."""
    A = np.asarray(model, dtype=float)
    B = np.asarray(measured, dtype=float)
    ca, cb = A.mean(axis=0), B.mean(axis=0)
    H = (A - ca).T @ (B - cb)
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(Vt.T @ U.T))
    R = Vt.T @ np.diag([1.0, 1.0, d]) @ U.T
    p = cb - R @ ca
    rms = float(np.sqrt(np.mean(np.sum((A @ R.T + p - B) ** 2, axis=1))))
    return R, p, rms


class TeamMonitor:
    """cfg: the robots' configuration (geometry, springs, safety bounds); payload: the payload
    file (grasp i is robot i's); rtol: rank tolerance; collinear_warn: the force-map singular
    value ratio below which the wrists count as nearly collinear."""

    def __init__(self, cfg: RobotConfig, payload: Payload, rtol: float = 0.01,
                 collinear_warn: float = 0.02) -> None:
        self.cfg = cfg
        self.payload = payload
        self.rtol = float(rtol)
        self.collinear_warn = float(collinear_warn)

    def update(self, wrists: Sequence[Optional[Sequence[float]]],
               thetas: Sequence[Optional[Sequence[float]]]) -> TeamView:
        grasps = self.payload.grasps
        heard = [(i, w) for i, w in enumerate(wrists[:len(grasps)]) if w is not None]
        have = [i for i, _ in heard]
        warnings = []  # type: List[str]
        advice = []  # type: List[str]
        position = rotation = None
        residual = math.nan
        rank, force_rank, ratio = 0, 0, 0.0
        n_p = 6 + len(self.payload.hinges)
        if len(have) >= 3:
            model = [grasps[i].position for i in have]
            measured = [w for _, w in heard]
            R, p, residual = fit_pose(model, measured)
            position, rotation = (float(p[0]), float(p[1]), float(p[2])), R
            local = [list(R.T @ (np.asarray(w, dtype=float) - p)) for w in measured]
            bodies = [grasps[i].body for i in have]
            fr = grasp_force_rank(local, self.payload.hinges, bodies, rtol=self.rtol)
            force_rank, ratio = fr[0], fr[2]
            rank = payload_manipulability(local, self.payload.hinges, bodies,
                                          body_masses=[b.mass for b in self.payload.bodies],
                                          rtol=self.rtol).rank
            if ratio < self.collinear_warn:
                warnings.append("wrists nearly collinear (force-map singular value ratio %.4f < "
                                "%.4f): the torque about their line must come from the people"
                                % (ratio, self.collinear_warn))
        elif have:
            warnings.append("%d of %d robots heard from: no payload pose" % (len(have),
                                                                            len(grasps)))
        safety = self.cfg.safety
        Ks, peaks = [], []
        for i in have:
            th = thetas[i] if i < len(thetas) else None
            if th is None:
                continue
            K = wrist_stiffness(self.cfg.delta, self.cfg.sea.stiffness, th)
            c = check_wrist_stiffness(K, safety.max_wrist_stiffness)
            Ks.append((grasps[i].position, K))
            peaks.append(c.max_eigenvalue)
            if not c.ok:
                advice.append("robot %d: %s" % (i + 1, c.message))
        pk = (math.nan, math.nan)
        if Ks:
            K6 = payload_stiffness([r for r, _ in Ks], [K for _, K in Ks])
            tv, tw = check_payload_stiffness(K6, safety.max_payload_stiffness,
                                             safety.max_payload_rotational_stiffness)
            pk = (tv.max_eigenvalue, tw.max_eigenvalue)
            advice.extend(c.message for c in (tv, tw) if not c.ok)
        return TeamView(len(have), position, rotation, residual, rank, n_p, force_rank, ratio,
                        tuple(peaks), pk, tuple(warnings), tuple(advice))
