"""payload_calibration's dialogue (omnid.nodes.payload_calibration_operator): each answer's
effect on the routine and the note shown, the terminal's lines (each log line once, each prompt
when it changes, none once the routine is over), the final hold's refusal and the last line.
Pure: a stand-in routine and tickets, no ROS master."""
import threading
from types import SimpleNamespace

import pytest

from omnid.nodes import payload_calibration_operator as O


class Routine:
    """The routine's side the dialogue uses; ``proceed`` and ``end`` answer ``verdict``."""

    def __init__(self, verdict=(True, "")):
        self.verdict, self.calls, self.log = verdict, [], []
        self.state, self.prompt = "wait", "step 1 of 4 (set_down): set it down; then next"

    def proceed(self):
        self.calls.append("proceed")
        return self.verdict

    def end(self):
        self.calls.append("end")
        return self.verdict

    def abort(self, reason):
        self.calls.append("abort: " + reason)


@pytest.mark.parametrize("line, call", [("", "proceed"), ("next", "proceed"), ("n", "proceed"),
                                        ("end", "end"),
                                        ("abort", "abort: the operator aborted"),
                                        ("q", "abort: the operator aborted"),
                                        ("quit", "abort: the operator aborted"),
                                        (None, "abort: the operator's input ended")])
def test_each_answer_does_one_thing(line, call):
    r = Routine()
    assert O.answer(r, line) == "" and r.calls == [call]


def test_a_refused_answer_says_why_and_an_unknown_one_what_the_answers_are():
    r = Routine((False, "the robots are measuring"))
    assert O.answer(r, "") == "(the robots are measuring)"
    assert O.answer(r, "end") == "(the robots are measuring)"
    assert O.answer(r, "yes") == "(answer with an empty line or next, end, abort)"
    assert r.calls == ["proceed", "end"]


def test_each_log_line_is_shown_once_and_each_prompt_when_it_changes():
    r, shown = Routine(), O.Transcript()
    assert shown.lines(r) == ["> step 1 of 4 (set_down): set it down; then next"]
    assert shown.lines(r) == []
    r.log += ["segment 1 kept (3 robots, 512 ticks)", "measuring"]
    r.prompt = "hands off: waiting for the payload to come to rest"
    assert shown.lines(r) == ["  segment 1 kept (3 robots, 512 ticks)", "  measuring",
                              "> hands off: waiting for the payload to come to rest"]
    r.log.append("aborted: the operator aborted")
    r.state, r.prompt = "aborted", "aborted"  # over: its last lines, no prompt
    assert shown.lines(r) == ["  aborted: the operator aborted"] and shown.said == 3


def ticket(robot, refusal="", done=True):
    t = SimpleNamespace(robot=robot, refusal=refusal, done=threading.Event())
    if done:
        t.done.set()
    return t


def test_the_hold_s_refusal_is_the_first_robot_s_that_refused_or_did_not_answer():
    assert O.hold_refusal([], None) == ""
    assert O.hold_refusal([ticket("omnid1"), ticket("omnid2")], "hold") == ""
    assert O.hold_refusal([ticket("omnid1"), ticket("omnid2", done=False),
                           ticket("omnid3", "omnid3: stopped")], "hold") == \
        "omnid2: no answer to hold"
    assert O.hold_refusal([ticket("omnid3", "omnid3: stopped")], "hold") == "omnid3: stopped"


def test_the_last_line_says_the_robots_hold_and_where_it_was_recorded():
    assert O.ending("the operator aborted", "", "/tmp/a.bag") == \
        "the operator aborted (the robots hold; recorded in /tmp/a.bag)"
    assert O.ending("interrupted", "omnid2: stopped", "a.bag") == \
        "interrupted (the robots hold: omnid2: stopped; recorded in a.bag)"
