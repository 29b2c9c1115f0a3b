"""payload_calibration's dialogue with the operator: each answer applied to the routine, what the
terminal is shown, and the line the tool ends with.  Pure: the routine and the requests' tickets
come in (omnid.team.payload_routine, omnid.team.mode_requests), lines of text go out.
"""
from typing import Any, List, Optional, Sequence

FINISHED = ("done", "aborted")
"""The routine's states it leaves no more (the loop ends)."""
NEXT, END, ABORT = ("", "next", "n"), ("end",), ("abort", "q", "quit")
"""The operator's answers (lower case, stripped): the step is done; finish; stop (hold)."""
HELP = "(answer with an empty line or next, end, abort)"


def answer(routine: Any, line: Optional[str]) -> str:
    """``line`` (None: the input ended, an abort) applied to ``routine``; the note the operator
    is shown (an answer refused and why, or what the answers are), '' for none."""
    if line is None:
        routine.abort("the operator's input ended")
    elif line in NEXT or line in END:
        ok, why = routine.proceed() if line in NEXT else routine.end()
        return "" if ok else "(%s)" % why
    elif line in ABORT:
        routine.abort("the operator aborted")
    else:
        return HELP
    return ""


class Transcript:
    """What the terminal has shown: each of the routine's log lines once (indented), and its
    prompt (``> ``) each time it changes while the routine runs."""

    def __init__(self) -> None:
        self.said = 0
        self.shown = ""

    def lines(self, routine: Any) -> List[str]:
        """The lines not shown yet."""
        out = ["  " + line for line in routine.log[self.said:]]
        self.said = len(routine.log)
        if routine.state not in FINISHED and routine.prompt != self.shown:
            self.shown = routine.prompt
            out.append("> " + self.shown)
        return out


def hold_refusal(tickets: Sequence[Any], mode: Optional[str]) -> str:
    """The first robot whose request for ``mode`` (the final hold) was refused or is still
    unanswered, and why; '' when each took it."""
    return next((t.refusal if t.done.is_set() else "%s: no answer to %s" % (t.robot, mode)
                 for t in tickets if t.refusal or not t.done.is_set()), "")


def ending(message: str, refusal: str, bag: str) -> str:
    """The tool's last line when the routine did not finish: why, that the robots hold (or
    which refused to), and the bag that recorded it."""
    return "%s (the robots hold%s; recorded in %s)" % (message, ": " + refusal if refusal else "",
                                                       bag)
