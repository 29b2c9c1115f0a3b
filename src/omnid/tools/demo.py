"""``omnid demo``: the simulated team's main job, headless, start to finish.

Starts a ROS master on a free port, launches ``team_sim.launch`` (the real-time simulator with its
firmware emulators on ptys, three Omnids floating the PVC assembly, a scripted human push at
``push_at`` s), records the session with ``rosbag record``, stops everything, and summarises the
bag (read with rosbags): drift of the payload while nobody touches it, the human's effort against
the payload's inertial force, each robot's support, and link health.  Every wait is bounded.
"""
import glob
import math
import os
import subprocess
import sys
import tempfile
import time
from typing import Dict, List, Optional, Sequence, Tuple

from omnid.control.types import STARTUP_STROKE
from omnid.sim.humans import LET_GO
from omnid.tools.procs import free_port, stop, tear_down, wait_master, xvfb

WAIT_MARGIN = 90.0
"""s beyond ``push_at`` that the demo waits (wall) for the human's release before it calls the
run failed (a healthy run here: about 19 s in all)."""

RECORDED = ["/payload/truth", "/human/applied", "/sim/support", "/diagnostics"] + [
    "/omnid%d/delta/command" % i for i in (1, 2, 3)]
"""What the demo records for its summary: the ground truth, the human's wrench, the supports,
the diagnostics and each robot's commands (their f_damping)."""
REPLAY = ["/tf_static"] + ["/omnid%d/%s" % (i, t) for i in (1, 2, 3)
                           for t in ("delta/raw", "delta/link", "delta/mode_request",
                                     "delta/snapshot", "delta/input", "delta/gains", "base/gains",
                                     "base/tick", "base/snapshot", "odom", "base/cmd_vel",
                                     "delta_node/config", "base_node/config")]
"""What ``--replay-topics`` records besides: per robot what a replay of its controllers needs
(raw telemetry, link records, mode requests, set points, retunes, snapshots, its configuration;
``omnid replay`` replays it) with the base's odometry and commands.  Off by default: the
recorder's 1800 messages/s of them (and the nodes' publishing to it) took the simulated team
past this 2-core machine's CPU in slow spells, and the robots held on stale telemetry."""


def _logged(log_dir: str, text: str) -> bool:
    """Whether sim_node's log (under ROS_LOG_DIR) has a line with ``text``."""
    for path in glob.glob(os.path.join(log_dir, "*", "sim_node-*.log")):
        with open(path, errors="replace") as f:
            if text in f.read():
                return True
    return False


def run(bag: str, push_at: float = 10.0, after: float = 3.0, log_dir: Optional[str] = None,
        out=sys.stdout, replay_topics: bool = False) -> int:
    """Run the demo, record ``bag`` (with ``replay_topics``, REPLAY too); returns the summary's
    exit status (0: the claims hold)."""
    work = log_dir or tempfile.mkdtemp(prefix="omnid-demo-")
    env = dict(os.environ)
    port = free_port()
    env.update(ROS_MASTER_URI="http://127.0.0.1:%d" % port, ROS_HOSTNAME="127.0.0.1",
               ROS_HOME=work, ROS_LOG_DIR=os.path.join(work, "log"))
    link_dir = os.path.join(work, "links")
    procs = []  # type: List[subprocess.Popen]
    logf = open(os.path.join(work, "demo.log"), "w")
    try:
        core = subprocess.Popen(["roscore", "-p", str(port)], env=env, stdout=logf,
                                stderr=subprocess.STDOUT)
        procs.append(core)
        wait_master(env, 20.0)
        out.write("ROS master on port %d; launching the simulated team (logs in %s)\n"
                  % (port, work))
        launch = subprocess.Popen(["roslaunch", "omnid", "team_sim.launch",
                                   "push_at:=%g" % push_at, "link_dir:=%s" % link_dir],
                                  env=env, stdout=logf, stderr=subprocess.STDOUT)
        procs.append(launch)
        topics = RECORDED + (REPLAY if replay_topics else [])
        record = subprocess.Popen(["rosbag", "record", "-O", bag] + topics, env=env,
                                  stdout=logf, stderr=subprocess.STDOUT)
        procs.append(record)
        out.write("recording %s until %.0f s after the scripted human lets go (it pushes at "
                  "%.0f s of sim time)\n" % (bag, after, push_at))
        out.flush()
        # sim time, not the wall's: the nodes' start-up (seconds on a fresh machine) and a slow
        # spell both put the simulation behind the wall clock, and a recording of fixed length
        # ended mid-push (0.39 m of the 0.5 m move).  The simulator logs the hands' release and
        # the recording goes on `after` s of wall past it (the summary measures the hands-off
        # time it got from the bag).
        deadline = time.monotonic() + push_at + WAIT_MARGIN
        let_go = None  # type: Optional[float]
        while let_go is None or time.monotonic() < let_go + after:
            if launch.poll() is not None:
                raise RuntimeError("roslaunch exited early (%s); see %s" % (
                    launch.returncode, os.path.join(work, "demo.log")))
            if let_go is None:
                if _logged(os.path.join(work, "log"), LET_GO):
                    let_go = time.monotonic()
                elif time.monotonic() > deadline:
                    raise RuntimeError("the scripted human did not let go within %.0f s of the "
                                       "launch; see %s" % (push_at + WAIT_MARGIN, work))
            time.sleep(0.2)
    finally:
        for p in reversed(procs):
            stop(p)
        logf.close()
    return summarize(bag, push_at, out)


def _norm(v: Sequence[float]) -> float:
    return math.sqrt(sum(x * x for x in v))


def _drift(points: Sequence[Sequence[float]]) -> float:
    """The farthest (m) any of ``points`` is from the first (0 for none)."""
    return max(_norm([a - b for a, b in zip(p, points[0])]) for p in points) if points else 0.0


def _peak_filtered(series, half: int, keep=None) -> float:
    """The largest |moving average| (over 2 half + 1 samples) of a (t, (3,)) series, at the
    samples for which ``keep(t)`` holds (all when None)."""
    best = 0.0
    for i in range(len(series)):
        if keep is not None and not keep(series[i][0]):
            continue
        window = [v for _, v in series[max(0, i - half):i + half + 1]]
        mean = [sum(v[j] for v in window) / len(window) for j in range(3)]
        best = max(best, _norm(mean))
    return best


def summarize(bag: str, push_at: float, out=sys.stdout, robots: int = 3) -> int:
    """The demo's summary of a recorded session (see the module docstring); 0 when every claim
    holds: drift < 5 mm while nobody touches the payload, before the push and from 0.5 s after
    the human lets go (at least 1 s of it); the payload moved 0.5 m within 10 %; while the speed limit's constraint
    stack damps no robot, the human's effort <= 1.2 x the payload's inertial force + 3 N (the
    payload weightless); while it damps, the effort <= 1.2 x (inertial + the damping the robots
    apply, the sum of their |f_damping|) + 3 N (the person feels the inertia and the speed limit,
    nothing else); the support sums to the weight within 3 %; every link healthy and no robot's
    safety status an error."""
    from omnid.bag.record import read_bag
    truth = []  # type: List[Tuple[float, Tuple[float, float, float], float]]
    human = []  # type: List[Tuple[float, Tuple[float, float, float]]]
    support = []  # type: List[List[float]]
    diags = {}  # type: Dict[str, dict]  # each status's values, its _level and _message
    clock = []  # type: List[Tuple[float, float, int, float]]
    ready = None  # type: Optional[float]
    modes = {}  # type: Dict[str, str]
    names = ["omnid%d" % (i + 1) for i in range(robots)]
    damping = {n: [] for n in names}  # type: Dict[str, List[Tuple[float, float]]]
    for m in read_bag(bag, topics=["/payload/truth", "/human/applied", "/sim/support",
                                   "/diagnostics"] + ["/%s/delta/command" % n for n in names]):
        msg = m.message
        if m.topic == "/payload/truth":  # stamped with the simulated instant of the pose
            p = msg.pose.position
            truth.append((msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec,
                          (p.x, p.y, p.z), m.t))
        elif m.topic == "/human/applied":
            f = msg.wrench.force
            human.append((m.t, (f.x, f.y, f.z)))
        elif m.topic == "/sim/support":
            support.append(list(msg.data))
        elif m.topic == "/diagnostics":
            for s in msg.status:
                if s.name == "sim/realtime":
                    v = {kv.key: kv.value for kv in s.values}
                    try:  # another tool's status of that name is not the simulator's timing
                        clock.append((m.t, float(v["lag_max_s"]), int(v["slips"]),
                                      float(v["real_time_factor"])))
                    except (KeyError, ValueError):
                        pass
                diags[s.name] = {kv.key: kv.value for kv in s.values}
                diags[s.name]["_level"] = int(s.level)
                diags[s.name]["_message"] = s.message
        else:  # the team floats once every robot's commands are the float's torques (the
            # start-up stroke's servo commands torques too, under its reason: it lifts the
            # payload 6 mm and back, which a quiet window begun there would count as drift)
            name = m.topic.split("/")[1]
            modes[name] = "stroke" if msg.reason.startswith(STARTUP_STROKE) else msg.mode
            damping[name].append((m.t, _norm(msg.f_damping)))
            if ready is None and len(modes) == robots and \
                    all(v == "torque" for v in modes.values()):
                ready = m.t
    if ready is None or not truth:
        out.write("the team never floated the payload (modes: %s)\n" % modes)
        kept, why = _kept_real_time(clock, diags, -math.inf)
        if not kept:
            out.write("(a void run: %s)\n" % why)
            return VOID
        return 1
    pushed = next((t for t, f in human if _norm(f) > 0.0), None)
    # Two clocks: the truth's stamps are the simulated instants (for its derivatives); every
    # window is cut on the bag's clock, the one the commands and the human's wrench have (a
    # simulation that fell behind the wall offsets the two by its lag)
    quiet = [p for _, p, tb in truth if ready + 0.5 <= tb <= (pushed if pushed else 1e18)]
    drift = _drift(quiet)
    # the inertial force m |a| of the payload and the human's force, both over the same 0.2 s:
    # a from central differences of the 50 Hz truth 5 samples apart, the force's moving average
    mass = 15.6
    acc = []
    k = 5
    for i in range(2 * k, len(truth) - 2 * k):
        def vel(j):
            (ta, pa, _), (tb, pb, _) = truth[j - k], truth[j + k]
            return [(y - x) / (tb - ta) for x, y in zip(pa, pb)] if tb > ta else None
        v0, v1 = vel(i - k), vel(i + k)
        dt = truth[i + k][0] - truth[i - k][0]
        if v0 is not None and v1 is not None and dt > 0:
            acc.append((truth[i][2], [mass * (b_ - a_) / dt for a_, b_ in zip(v0, v1)]))
    # the speed limit's damping: the sum over the robots of |f_damping| (an upper bound on what
    # they apply together), each robot's latest command at time t, the largest over +-0.5 s (the
    # record times of commands and of the human's wrench jitter by tens of ms on a busy machine)
    import bisect
    series = {n: ([t for t, _ in d], [v for _, v in d]) for n, d in damping.items()}

    def damping_at(t: float, half: float = 0.5) -> float:
        total = 0.0
        for ts, vs in series.values():
            lo, hi = bisect.bisect_left(ts, t - half), bisect.bisect_right(ts, t + half)
            total += max(vs[max(0, lo - 1):hi], default=0.0)
        return total
    human_free = _peak_filtered(human, k, lambda t: damping_at(t) == 0.0)
    inertial_free = _peak_filtered(acc, k, lambda t: (pushed is None or t >= pushed)
                                   and damping_at(t) == 0.0)
    human_damped = _peak_filtered(human, k, lambda t: damping_at(t) > 0.0)
    # while damped: the inertial force plus the damping at each sample, their peak
    allowed_damped = 0.0
    for i in range(len(acc)):
        t = acc[i][0]
        d = damping_at(t)
        if d > 0.0:
            window = [v for _, v in acc[max(0, i - k):i + k + 1]]
            mean = [sum(v[j] for v in window) / len(window) for j in range(3)]
            allowed_damped = max(allowed_damped, _norm(mean) + d)
    damping_peak = max((damping_at(t, 0.0) for t, _ in human), default=0.0)
    damped_s = sum(1 for t, _ in human if damping_at(t) > 0.0) / 50.0
    moved = _norm([a - b for a, b in zip(truth[-1][1], quiet[-1])]) if quiet else 0.0
    # hands off: from 0.5 s after the human's last touch to the end
    touched = [t for t, f in human if _norm(f) > 0.0]
    let_go = touched[-1] if touched and human[-1][0] > touched[-1] else None
    after = [p for _, p, tb in truth if let_go is not None and tb >= let_go + 0.5]
    after_drift = _drift(after)
    after_s = truth[-1][2] - let_go - 0.5 if after and let_go is not None else 0.0
    n = len(support)
    means = [sum(s[j] for s in support) / n for j in range(len(support[0]))] if n else []
    ok_free = human_free <= 1.2 * inertial_free + 3.0
    ok_damped = human_damped <= 1.2 * allowed_damped + 3.0
    ok_support = abs(sum(means) - mass * 9.81) <= 0.03 * mass * 9.81 if means else False
    out.write("\nThe team floated the payload %.1f s after the launch.\n" % (ready - truth[0][2]))
    out.write("  payload drift with nobody touching it: %.2f mm over %.1f s (claim: < 5 mm)\n"
              % (1e3 * drift, (pushed or truth[-1][2]) - ready - 0.5))
    if pushed:
        out.write("  the human moved it %.3f m (the script: 0.5 m; claim: within 10 %%)\n"
                  % moved)
        if let_go is None:
            out.write("  the human never let go within the recording\n")
        else:
            out.write("  after the human let go: drift %.2f mm over %.1f s (from 0.5 s after; "
                      "claim: < 5 mm)\n" % (1e3 * after_drift, after_s))
        out.write("    undamped (the speed limit's stack idle on every robot): peak effort %.1f N "
                  "against an inertial force of %.1f N (claim: <= 1.2 x + 3 N)\n"
                  % (human_free, inertial_free))
        out.write("    damped (over 60 %% of the 0.25 m/s limit, %.1f s of the push): peak effort "
                  "%.1f N against inertial + damping %.1f N, the damping up to %.1f N "
                  "(claim: <= 1.2 x + 3 N)\n" % (damped_s, human_damped, allowed_damped,
                                                    damping_peak))
    out.write("  support per robot: %s N (sum %.1f N; the payload weighs %.1f N; claim: within "
              "3 %%)\n" % (", ".join("%.1f" % s for s in means), sum(means), mass * 9.81))
    healthy = True
    for name in sorted(diags):
        values = diags[name]
        if name.endswith("/safety"):  # a robot's guards (omnid.driver.status)
            level = {0: "ok", 1: "warn", 2: "error"}.get(values["_level"], str(values["_level"]))
            out.write("  %-14s %-5s %s\n" % (name, level, values["_message"]))
            healthy = healthy and values["_level"] < 2
            continue
        if name == "sim/realtime":  # the emulated hardware's clock (sim_node), over the run
            lag, slips = _clock_since(clock, ready)
            out.write("  %-14s worst lag behind the wall clock %.1f ms, %d slips from the float "
                      "on (real-time factor %s)\n"
                      % (name, 1e3 * lag, slips, values.get("real_time_factor", "?")[:4]))
            continue
        if "link_state" not in values:  # the team monitor's status: an observer, not a link
            out.write("  %-14s rank %s of %s, force rank %s, payload stiffness %s N/m, %s Nm/rad\n"
                      % (name, values.get("rank"), values.get("n_p"), values.get("force_rank"),
                         values.get("payload_translational_stiffness"),
                         values.get("payload_rotational_stiffness")))
            continue
        extra = ", watchdog trips %s" % values["watchdog_trips"] if "watchdog_trips" in values \
            else ""
        out.write("  %-14s link %-5s frames out %s in %s, timeouts %s, corrupt %s, collector "
                  "pause max %s ms%s\n"
                  % (name, values.get("link_state"), values.get("frames_out"),
                     values.get("frames_in"), values.get("timeouts", "-"),
                     values.get("corrupt_frames"), values.get("gc_pause_max_ms"), extra))
        healthy = healthy and values.get("link_state") == "ok"
    ok_moved = abs(moved - 0.5) <= 0.05 and let_go is not None and after_s >= 1.0 and \
        after_drift < 0.005
    ok = drift < 0.005 and healthy and ok_support and \
        (not pushed or (ok_free and ok_damped and ok_moved))
    kept, why = _kept_real_time(clock, diags, ready)
    out.write("%s\n" % ("every claim holds" if ok else "A CLAIM FAILED"))
    if not ok and not kept:
        out.write("(a void run: %s; the claims are about robots whose hardware runs in real "
                  "time)\n" % why)
        return VOID
    return 0 if ok else 1


VOID = 3
"""summarize's status for a run whose claims failed while this machine could not keep the
simulated hardware in real time (see _kept_real_time): it measured the machine, not the robots."""


def _kept_real_time(clock: Sequence[Tuple[float, float, int, float]], diags: Dict[str, dict],
                    ready: float) -> Tuple[bool, str]:
    """(whether the run kept real time from the team's float on, what went wrong): the simulator
    (sim/realtime, once a second) never slipped or fell more than LAG_VOID behind the wall clock,
    no base firmware's watchdog tripped (a host tick that came too late) and the Delta links'
    polls timed out at most OVERWHELMED of the time."""
    lag, slips = _clock_since(clock, ready)
    trips = sum(int(d.get("watchdog_trips", 0)) for d in diags.values())
    rows = [d for n, d in diags.items() if n.endswith("/delta") and "frames_out" in d]
    sent = sum(int(d["frames_out"]) for d in rows)
    timeouts = sum(int(d["timeouts"]) for d in rows) / sent if sent else 0.0
    why = []
    if not clock:
        why.append("the simulator reported no timing")
    if slips or lag > LAG_VOID:
        why.append("the simulated hardware fell up to %.0f ms behind the wall clock (%d slips)"
                   % (1e3 * lag, slips))
    if trips:
        why.append("%d firmware watchdog trips (host ticks too late)" % trips)
    if timeouts > OVERWHELMED:
        why.append("%.0f %% of the Delta polls timed out" % (100 * timeouts))
    return not why, "; ".join(why)


def _clock_since(clock: Sequence[Tuple[float, float, int, float]], ready: float
                 ) -> Tuple[float, int]:
    """The simulator's worst lag (s) and its slips from ``ready`` on (its reports count the
    slips from its start)."""
    during = [c for c in clock if c[0] >= ready]
    before = [c for c in clock if c[0] < ready]
    slips = during[-1][2] - (before[-1][2] if before else 0) if during else 0
    return max((c[1] for c in during), default=0.0), slips


LAG_VOID = 0.02
"""s: the simulator's loop this far behind the wall clock (its slip threshold) voids a run."""
OVERWHELMED = 0.03
"""The share of the Delta polls timed out beyond which a run measured the machine (a healthy run
here: under 1 %)."""


def rviz_shot(png: str, wait: float = 14.0, out=sys.stdout) -> int:
    """The simulated team in rviz under Xvfb, screenshotted to ``png`` (ImageMagick's import),
    omnid3 asked to hold and omnid2's stop pressed first (their arms amber and red, labelled);
    its temporary folder removed unless the screenshot failed (the log is there)."""
    work = tempfile.mkdtemp(prefix="omnid-rviz-")
    env = dict(os.environ)
    port = free_port()
    env.update(ROS_MASTER_URI="http://127.0.0.1:%d" % port, ROS_HOSTNAME="127.0.0.1",
               ROS_HOME=work, ROS_LOG_DIR=os.path.join(work, "log"))
    procs = []  # type: List[subprocess.Popen]
    logf = open(os.path.join(work, "rviz.log"), "w")
    ok = False
    try:
        xvfb_proc, display = xvfb(logf)
        procs.append(xvfb_proc)
        env["DISPLAY"] = display
        procs.append(subprocess.Popen(["roscore", "-p", str(port)], env=env, stdout=logf,
                                      stderr=subprocess.STDOUT))
        wait_master(env, 20.0)
        procs.append(subprocess.Popen(["roslaunch", "omnid", "team_sim.launch", "rviz:=true",
                                       "link_dir:=%s" % os.path.join(work, "links")],
                                      env=env, stdout=logf, stderr=subprocess.STDOUT))
        time.sleep(wait * 0.6)  # the team floating: then one robot held, one stopped (their
        for call in (["/omnid3/set_mode", "hold"], ["/omnid2/stop", "press"]):  # colours)
            subprocess.run(["rosservice", "call"] + call, env=env, stdout=logf,
                           stderr=subprocess.STDOUT, timeout=20)
        time.sleep(wait * 0.4)  # rviz draws the team; a fixed settling time before the screenshot
        r = subprocess.run(["import", "-display", display, "-window", "root", png], env=env,
                           stdout=logf, stderr=subprocess.STDOUT, timeout=30)
        if r.returncode != 0 or not os.path.exists(png):
            out.write("the screenshot failed; see %s\n" % os.path.join(work, "rviz.log"))
            return 1
        out.write("rviz screenshot of the simulated team: %s\n" % png)
        ok = True
        return 0
    finally:
        tear_down(procs, logf, work if ok else None)
