"""team_monitor's "team" status on /diagnostics: the team's view and its robots' safety states in,
(level, message, values) out, in omnid.driver.status's levels (the node makes the
DiagnosticStatus).  Pure: no ROS, tested on numbers.
"""
import math
from typing import Any, Dict, Mapping, Sequence, Tuple

from omnid.driver.status import ERROR, OK, WARN, team_status
from omnid.team.monitor import TeamView

SAFETY_STALE = 3.0
"""s: a robot's <robot>/safety state (sent at least every second) older than this counts as
not heard."""

_RANK = {OK: 0, WARN: 1, ERROR: 2}

Heard = Tuple[str, str, bool, float]
"""A robot's last safety state: level, message, collaborative, when it was heard (monotonic s)."""


def heard(safety: Mapping[str, Heard], now: float,
          stale: float = SAFETY_STALE) -> Dict[str, Tuple[str, str, bool]]:
    """The robots' safety states heard within ``stale`` s of ``now``, as team_status takes them
    (a robot missing is unheard)."""
    return {r: (level, message, collaborative)
            for r, (level, message, collaborative, at) in list(safety.items())
            if now - at <= stale}


def team_diagnostic(view: TeamView, robots: Sequence[str],
                    safety: Mapping[str, Tuple[str, str, bool]]) -> Tuple[str, str, Dict[str, Any]]:
    """The "team" status: the collaborative mode first (team_status), then the view's
    warnings; WARN for a warning or a robot missing from the view, the worse of the two."""
    level = OK if not view.warnings and view.robots >= len(robots) else WARN
    collab_level, collab = team_status(robots, safety)
    level = max(level, collab_level, key=lambda lv: _RANK[lv])
    if collab_level != OK or view.warnings:
        message = "; ".join([collab] + list(view.warnings))
    else:
        message = "%s; %d robots, rank %d of %d" % (collab, view.robots, view.rank, view.n_p)
    values = {"robots": view.robots, "rank": view.rank, "n_p": view.n_p,
              "collaborative": collab,
              "force_rank": view.force_rank, "collinearity": "%.4f" % view.collinearity,
              "pose_residual_m": "%.4f" % view.residual if not math.isnan(view.residual) else "-",
              "payload_translational_stiffness": "%.0f" % view.payload_stiffness[0],
              "payload_rotational_stiffness": "%.0f" % view.payload_stiffness[1],
              "stiffness_advice": "; ".join(view.advice) or "-"}  # type: Dict[str, Any]
    return level, message, values


def advice_kinds(advice: Sequence[str]) -> Tuple[str, ...]:
    """What the stiffness advice is about, not by how much (``"<kind>: ..."``): the node logs
    the advice once each time this changes."""
    return tuple(a.split(":")[0] for a in advice)
