"""delta_node's /diagnostics: ``<robot>/delta`` (the mode and the link) and ``<robot>/safety``
(the stop and the guards, as the SafetyState published with it says).  Pure: the statuses'
values (diagnostic_msgs/DiagnosticStatus's fields, ``values`` as (key, value) pairs), which the
node publishes."""
from typing import Any, Dict, List, Optional

from omnid.driver.status import WARN, robot_status
from omnid.nodes.values import LEVELS, Values


def delta_diagnostics(robot: str, port: str, controller: Any, last_tick: Optional[int],
                      link_state: str, last_error: str, link_level: int, link: Dict[str, Any],
                      safety: Values) -> List[Values]:
    """The two statuses.  ``<robot>/delta``: the link's level (``link_level``:
    omnid.nodes.common.link_level), raised to WARN when a fault, not a request, braked or held
    the arm; its values the link's (``link``: common.link_values), the mode, the reason and the
    last tick.  ``<robot>/safety``: the SafetyState values ``safety``'s
    (omnid.nodes.delta_messages.safety_state)."""
    c = controller
    msg = "mode %s, link %s" % (c.mode.value, link_state) + (": " + c.reason if c.reason else "")
    if link_state != "ok" and last_error:
        msg += " (link: %s)" % last_error
    level = link_level
    if c.mode.value in ("brake", "hold") and c.reason not in ("", "requested"):
        level = max(level, LEVELS[WARN])  # braked or held by a fault, not asked
    values = dict(link, mode=c.mode.value, reason=c.reason, last_tick=last_tick)
    return [{"level": level, "name": robot_status(robot, "delta"), "message": msg,
             "hardware_id": port, "values": [(str(k), str(v)) for k, v in values.items()]},
            {"level": safety["level"], "name": robot_status(robot, "safety"),
             "message": safety["message"], "hardware_id": port, "values": safety["values"]}]
