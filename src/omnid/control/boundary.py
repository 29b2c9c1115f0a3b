"""Workspace boundary repulsion f_rest (paper: "Workspace Boundary Repulsion").

Inside the inscribed workspace sphere (radius R about home) but within the band of width w at its
boundary, a spring-like force pushes the wrist back toward the centre:

    f_rest = 0                                  for r <= R - w
    f_rest = -k (r - (R - w)) (x - c) / r       for r >  R - w

with r = |x - c|.  It is zero at the band's inner edge (continuous there), grows monotonically
toward and past the boundary, and always points at the centre, so payload gravity compensation
degrades smoothly as an arm nears the edge of its workspace.
"""
import math
from dataclasses import dataclass
from typing import Sequence, Tuple

from omnid.errors import OmnidError

Vec3 = Tuple[float, float, float]


class BoundaryError(OmnidError):
    """A boundary configuration that cannot work."""


@dataclass(frozen=True)
class BoundaryConfig:
    """centre (m, delta_base: the workspace sphere's centre, home), radius R (m), band w (m),
    stiffness k (N/m)."""

    centre: Vec3
    radius: float = 0.15
    band: float = 0.02
    stiffness: float = 1000.0

    def __post_init__(self) -> None:
        if len(self.centre) != 3 or not all(math.isfinite(c) for c in self.centre):
            raise BoundaryError("BoundaryConfig.centre: expected 3 finite m, got %r" % (self.centre,))
        if not (math.isfinite(self.radius) and self.radius > 0):
            raise BoundaryError("BoundaryConfig.radius: expected a positive number, got %r"
                                % (self.radius,))
        if not (math.isfinite(self.band) and 0 < self.band < self.radius):
            raise BoundaryError("BoundaryConfig.band: expected 0 < band < radius, got %r"
                                % (self.band,))
        if not (math.isfinite(self.stiffness) and self.stiffness >= 0):
            raise BoundaryError("BoundaryConfig.stiffness: expected a non-negative number, got %r"
                                % (self.stiffness,))


def boundary_force(config: BoundaryConfig, x: Sequence[float]) -> Vec3:
    """f_rest (N) at wrist position x (m, delta_base)."""
    c = config.centre
    dx, dy, dz = x[0] - c[0], x[1] - c[1], x[2] - c[2]
    r = math.sqrt(dx * dx + dy * dy + dz * dz)
    depth = r - (config.radius - config.band)
    if depth <= 0.0 or r == 0.0:
        return (0.0, 0.0, 0.0)
    s = -config.stiffness * depth / r
    return (s * dx, s * dy, s * dz)
