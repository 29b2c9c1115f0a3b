"""``omnid calibrate payload --live BAG --payload FILE --out FILE``: the payload calibration
routine (omnid.team.payload_routine) on the running team, with the operator at the terminal.

It reads each robot's configuration from its Delta node (``/<robot>/delta_node/config``,
latched: its calibration, grasp and rate), listens to every robot's ticks (``delta/command``,
``delta/raw``, ``delta/link``, ``delta/state``, joined by tick), asks the robots for the modes
the routine wants (``/<robot>/set_mode``; each robot's in the order asked, an abort's hold never
before the start-up asked just before it: omnid.team.mode_requests, told by each robot's
``delta/mode_request`` when a request was taken) and prints each prompt and each segment's
verdict.  The subscriptions and the bag are omnid.nodes.payload_calibration_live's, the
messages' conversions omnid.nodes.payload_calibration_messages's.
The operator answers with a line on standard input: empty (or ``next``) when the prompt's step
is done, ``end`` to finish with the segments kept, ``abort`` (or end of input, or Ctrl-C) to
stop: the robots are asked to hold, the payload stays supported
(omnid.nodes.payload_calibration_operator).  Everything it used is recorded in BAG (a ROS 1
bag: ``omnid calibrate payload BAG --payload FILE`` reproduces the estimate from it); when the
routine is done it writes the payload file with the estimate, its sigmas, the bag and the date
(omnid.analysis.calibrate.write_payload).

:ROS Parameters:
    none: an anonymous node; its inputs are the command line's, checked before ROS is touched
    (omnid.nodes.payload_calibration_params.LiveOptions).

Exit status: 0 when the file is written, 2 when the routine was aborted or cannot start (the
reason on standard error, in one line).
"""
import queue
import sys
import threading
import time
from typing import List, Optional, Sequence

import rospy

from omnid.analysis.calibrate import format_result, write_payload
from omnid.nodes.payload_calibration_live import LiveTeam
from omnid.nodes.payload_calibration_messages import first_refusal, routine_of
from omnid.nodes.payload_calibration_operator import (
    FINISHED,
    Transcript,
    answer,
    ending,
    hold_refusal,
)
from omnid.nodes.payload_calibration_params import LiveError, LiveOptions, live_options
from omnid.nodes.team_mode import ANSWER_WAIT, ask
from omnid.team import payload_routine as pr
from omnid.team.mode_requests import ModeRequests

CONFIG_WAIT = 10.0
"""s: how long each robot's Delta node has to be heard (its latched configuration)."""
TICK_WAIT = 5.0
"""s: how long each robot then has for its first whole tick (before the first prompt)."""
REQUEST_BOUND = ANSWER_WAIT + 10.0
"""s: a set_mode unanswered (and unrecorded) this long no longer holds the robot's next one
back (team_mode.ask answers within ANSWER_WAIT and its service wait)."""


def _fail(why: str) -> int:
    sys.stderr.write("omnid calibrate payload --live: %s\n" % why)
    return 2


def _say(lines: List[str]) -> None:
    for line in lines:
        print(line, flush=True)


def _stdin_lines(into: "queue.Queue") -> None:
    for line in sys.stdin:
        into.put(line.strip().lower())
    into.put(None)  # end of input


def _requests(robots: Sequence[str], refusals: "queue.Queue") -> ModeRequests:
    """Each robot's requests (team_mode.ask of it alone) sent in the order asked, on its own
    worker (omnid.team.mode_requests): the loop keeps reading ticks while the robots start up,
    an abort's hold never overtakes a start-up's request (it supersedes those not sent yet),
    and each refusal goes on ``refusals``."""
    return ModeRequests(robots, lambda robot, mode: first_refusal(ask([robot], mode)), refusals,
                        REQUEST_BOUND)


def run(bag_path: str, payload_path: str, out: str, robots: Optional[Sequence[str]],
        steps: Optional[Sequence[str]], config: pr.RoutineConfig = pr.RoutineConfig()) -> int:
    try:
        options = live_options(bag_path, payload_path, out, robots, steps)
    except LiveError as e:
        return _fail(str(e))
    import rosgraph
    if not rosgraph.is_master_online():  # (init_node would wait for one without end)
        return _fail("no ROS master at %s: is the team up?" % rosgraph.get_master_uri())
    rospy.init_node("payload_calibration", anonymous=True, disable_signals=True)
    live = LiveTeam(options.robots, options.bag)
    try:
        deadline = time.monotonic() + CONFIG_WAIT
        while len(live.configs) < len(options.robots) and time.monotonic() < deadline:
            time.sleep(0.05)  # polling the subscriber's result; bounded by the deadline
        missing = [r for r in options.robots if r not in live.configs]
        if missing:
            return _fail("no configuration from %s within %.0f s (is each robot's delta_node "
                         "running?)" % (", ".join("/%s/delta_node/config" % r for r in missing),
                                        CONFIG_WAIT))
        try:
            routine, rate = routine_of(options, live.configs, config)
        except LiveError as e:
            return _fail(str(e))
        return _operate(live, routine, options, rate)
    finally:
        live.close()


def _operate(live: LiveTeam, routine: pr.PayloadRoutine, options: LiveOptions,
             rate: float) -> int:
    deadline = time.monotonic() + TICK_WAIT
    while routine.unheard and time.monotonic() < deadline:  # before the first prompt
        try:
            routine.observe(*live.ticks.get(timeout=0.05))
        except queue.Empty:
            pass
    if routine.unheard:
        return _fail("no tick from %s within %.0f s (their delta/command, delta/raw, "
                     "delta/link and delta/state, joined by tick)" % (
                         ", ".join(options.robots[i] for i in routine.unheard), TICK_WAIT))
    lines = queue.Queue()  # type: queue.Queue
    refusals = queue.Queue()  # type: queue.Queue  # from the robots' set_mode answers
    threading.Thread(target=_stdin_lines, args=(lines,), daemon=True).start()
    requests = live.requests = _requests(options.robots, refusals)
    shown = Transcript()
    try:
        while routine.state not in FINISHED and not rospy.is_shutdown():
            try:
                while True:
                    routine.observe(*live.ticks.get_nowait())
            except queue.Empty:
                pass
            asked = routine.update(time.monotonic(), rate)
            if asked is not None:
                requests.ask(asked)
            try:
                routine.refused(refusals.get_nowait())
            except queue.Empty:
                pass
            _say(shown.lines(routine))
            try:
                line = lines.get(timeout=0.01)  # (the loop's pace: 100 Hz)
            except queue.Empty:
                continue
            note = answer(routine, line)
            if note:
                _say(["  " + note])
    except KeyboardInterrupt:
        routine.abort("interrupted")
    if rospy.is_shutdown() and routine.state not in FINISHED:
        routine.abort("ROS shut down")
    asked = routine.update(time.monotonic(), rate)  # (hold: the payload stays supported)
    # sent after the requests asked before it (a hold drops those not sent yet), and every one
    # asked waited for (bounded): this process must not end with a hold still queued
    tickets = requests.ask(asked) if asked is not None else []
    requests.wait_all(REQUEST_BOUND + ANSWER_WAIT + 10.0)
    refusal = hold_refusal(tickets, asked)
    requests.close()
    _say(shown.lines(routine))
    live.close()
    if routine.state != "done":
        return _fail(ending(routine.message, refusal, options.bag))
    result = routine.result
    assert result is not None  # (done: the routine's estimate)
    write_payload(options.payload_path, result, options.out, options.bag)
    _say([format_result(result), "wrote %s (recorded in %s)" % (options.out, options.bag)])
    return 0
