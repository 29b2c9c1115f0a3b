"""``omnid team-mode MODE [--robots a,b,c] [--timeout S]``: every robot of the running team
asked for one mode at once (each Delta node's ``set_mode``, which answers a compliant mode only
once its start-up has decided), every verdict waited for (bounded), and, when any robot refuses
a mode other than hold, every robot asked for hold again: a team floats together or not at all.

Exit 0: every robot entered the mode; 1: a robot refused (the verdicts printed, every robot
asked to hold); 2: no master, no such robot, a service that did not answer.
"""
import sys
import threading
from typing import List, NamedTuple, Optional, Sequence

import rospy

from omnid.srv import SetMode

MODES = ("brake", "hold", "gravity_comp", "float", "approx_float")
ANSWER_WAIT = 15.0  # s: a start-up (the still window, the strokes) answers within this


def robots_of_master() -> List[str]:
    """The namespaces whose delta_node offers set_mode, from the master's service list."""
    import rosgraph
    _, _, services = rosgraph.Master("/omnid_team_mode").getSystemState()
    return sorted(name.split("/")[1] for name, _ in services
                  if name.endswith("/set_mode") and name.count("/") == 2)


class Answer(NamedTuple):
    """A robot's set_mode verdict; ``started``: the request was taken and its start-up ran (a
    refusal is then the start-up's)."""
    robot: str
    accepted: bool
    reason: str
    started: bool = False


def ask(robots: Sequence[str], mode: str, timeout: float = ANSWER_WAIT) -> List[Answer]:
    """Every robot asked at once, each on its own thread (a set_mode of a compliant mode
    answers once its start-up decided): the answers in ``robots``' order."""
    answers = [Answer(r, False, "no answer within %.0f s" % timeout) for r in robots]

    def one(i: int, r: str) -> None:
        name = "/%s/set_mode" % r
        try:
            rospy.wait_for_service(name, timeout=min(timeout, 5.0))
            a = rospy.ServiceProxy(name, SetMode)(mode)
            answers[i] = Answer(r, bool(a.accepted), a.reason, bool(a.started))
        except (rospy.ROSException, rospy.ServiceException) as e:
            answers[i] = Answer(r, False, "%s: %s" % (name, e))
    threads = [threading.Thread(target=one, args=(i, r), daemon=True)
               for i, r in enumerate(robots)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout + 5.0)
    return answers


def run(mode: str, robots: Optional[Sequence[str]], timeout: float = ANSWER_WAIT,
        out=sys.stdout) -> int:
    def fail(why: str) -> int:
        sys.stderr.write("omnid team-mode: %s\n" % why)
        return 2
    if mode not in MODES:
        return fail("mode: expected one of %s, got %r" % (", ".join(MODES), mode))
    import rosgraph
    if not rosgraph.is_master_online():  # (init_node would wait for one without end)
        return fail("no ROS master at %s: is the team up?" % rosgraph.get_master_uri())
    found = robots_of_master()
    names = list(robots) if robots else found
    if not names:
        return fail("no robot's set_mode on the master (is each delta_node running?)")
    missing = [r for r in names if r not in found]
    if missing:
        return fail("no set_mode service for %s (the master has: %s)" % (
            ", ".join(missing), ", ".join(found) or "none"))
    rospy.init_node("omnid_team_mode", anonymous=True, disable_signals=True)
    answers = ask(names, mode, timeout)
    for a in answers:
        out.write("%s: %s\n" % (a.robot, "%s entered" % mode if a.accepted
                                 else "refused: " + a.reason))
    refused = [a.robot for a in answers if not a.accepted]
    if not refused:
        out.write("every robot (%d) in %s\n" % (len(names), mode))
        return 0
    if mode != "hold":
        back = ask(names, "hold", timeout)
        out.write("%s refused %s: every robot asked to hold (%s)\n" % (
            ", ".join(refused), mode, "; ".join("%s %s" % (a.robot, "holds" if a.accepted else
                                                          "did not answer hold: " + a.reason)
                                               for a in back)))
    return 1
