"""This robot's share of a rigid payload's weight, per tick, in scalar closed form.

The statics are omnid.model.payload's (which stays the reference, and which this falls back to
for hinged payloads, fewer than three grasps, and singular layouts): vertical forces s_i z at the
grasps, sum W, zero moment about the COM, minimum norm.  Taking moments about the grasps'
centroid o makes the moment rows orthogonal to the sum row, so with rel_i = d_i - o (horizontal
grasp offsets in the base frame) and the 2x2 moment Gram matrix M = [[Syy, -Sxy], [-Sxy, Sxx]],

    s_i = W / N + [rel_y,i, -rel_x,i] M^-1 [-W o_y, W o_x]

and the conditioning (sigma_min / sigma_max of the reference's scaled system) follows from N and
the two eigenvalues of M / L^2 with L^2 = (Sxx + Syy) / 2N — no SVD, no numpy per tick.
"""
import math
from typing import Sequence, Tuple

import numpy as np

from omnid.model.gimbal import rotation_from_rpy
from omnid.model.payload import Payload, ShareStatus, own_share
from omnid.model.rotations import Floats, rzyx_rows

Vec3 = Tuple[float, float, float]


class FloatShare:
    """share(alpha) -> (force (3,) N at the file's weight, status, condition, message)."""

    def __init__(self, payload: Payload, index: int, warn_below: float = 0.05,
                 singular_below: float = 1e-3) -> None:
        self.payload = payload
        self.index = index
        self.warn_below = warn_below
        self.singular_below = singular_below
        self.weight = payload.weight()
        c = payload.com
        self.fast = not payload.hinges and len(payload.grasps) >= 3
        self._offsets = [tuple(g.position[k] - c[k] for k in range(3)) for g in payload.grasps]
        Rg = rotation_from_rpy(*payload.grasps[index].rpy)
        self._grasp_t = tuple(tuple(float(Rg[c2][r]) for c2 in range(3)) for r in range(3))

    def _payload_rotation(self, alpha: Floats) -> Tuple[Vec3, Vec3]:
        w, v, _ = rzyx_rows(alpha)
        # R_payload = R_wrist Rg^T; only its two horizontal rows matter
        (g00, g01, g02), (g10, g11, g12), (g20, g21, g22) = self._grasp_t
        return ((w[0] * g00 + w[1] * g10 + w[2] * g20, w[0] * g01 + w[1] * g11 + w[2] * g21,
                 w[0] * g02 + w[1] * g12 + w[2] * g22),
                (v[0] * g00 + v[1] * g10 + v[2] * g20, v[0] * g01 + v[1] * g11 + v[2] * g21,
                 v[0] * g02 + v[1] * g12 + v[2] * g22))

    def share(self, alpha: Floats) -> Tuple[Vec3, ShareStatus, float, str]:
        if not self.fast:
            return self._reference(alpha)
        (r00, r01, r02), (r10, r11, r12) = self._payload_rotation(alpha)
        offsets = self._offsets
        n = len(offsets)
        # (list comprehensions and sum() over lists: the generators' sums, in their order)
        xs = [r00 * d[0] + r01 * d[1] + r02 * d[2] for d in offsets]
        ys = [r10 * d[0] + r11 * d[1] + r12 * d[2] for d in offsets]
        ox, oy = sum(xs) / n, sum(ys) / n
        rx = [x - ox for x in xs]
        ry = [y - oy for y in ys]
        sxx = sum([v * v for v in rx])
        syy = sum([v * v for v in ry])
        sxy = sum([a * b for a, b in zip(rx, ry)])
        trace = sxx + syy
        if trace <= 0.0:
            return self._reference(alpha)
        half = 0.5 * trace
        root = math.sqrt(max(0.0, (0.5 * (sxx - syy)) ** 2 + sxy * sxy))
        scale = 2.0 * n / trace  # 1 / L^2
        eigs = (n, (half + root) * scale, (half - root) * scale)
        condition = math.sqrt(max(0.0, min(eigs)) / max(eigs))
        if condition < self.singular_below:
            return self._reference(alpha)
        det = sxx * syy - sxy * sxy
        W = self.weight
        mx, my = -W * oy, W * ox
        # M^-1 [mx, my] with M = [[syy, -sxy], [-sxy, sxx]]
        ux = (sxx * mx + sxy * my) / det
        uy = (sxy * mx + syy * my) / det
        i = self.index
        s = W / n + ry[i] * ux - rx[i] * uy
        if condition < self.warn_below:
            return ((0.0, 0.0, s), ShareStatus.ILL_CONDITIONED, condition,
                    "the grasp layout is ill-conditioned (reciprocal condition %.3g < %.3g)"
                    % (condition, self.warn_below))
        return (0.0, 0.0, s), ShareStatus.OK, condition, ""

    def _reference(self, alpha: Floats) -> Tuple[Vec3, ShareStatus, float, str]:
        res = own_share(self.payload, np.array(rzyx_rows(alpha), dtype=float), self.index,
                        warn_below=self.warn_below, singular_below=self.singular_below)
        f = res.force
        return (float(f[0]), float(f[1]), float(f[2])), res.status, res.condition, res.message

