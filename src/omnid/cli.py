"""``python3 -m omnid <command>``: the robot model from the command line.

Commands: params, manipulability, shares, sim, emulate, bench, scenario-table, sim-calibrate,
hostile.  A bad argument or file prints one line on stderr naming the problem and exits with
status 2; nothing prints a traceback for bad input.
"""
import argparse
import json
import math
import os
import re
import sys
from typing import List, NoReturn, Optional, Sequence

import numpy as np

from omnid import yamlfile
from omnid.analysis import robot_calibration
from omnid.analysis.calibrate import main_payload
from omnid.analysis.replay import ReplayError, format_result, replay
from omnid.bag.topics import check_robot
from omnid.bench import runner as bench_runner
from omnid.config import (
    PAYLOAD_MASS,
    ConfigError,
    default_robot_file,
    load_payload,
    load_robot_config,
    merged_tree,
    robot_config_from_dict,
)
from omnid.control.arm import ArmKinematics
from omnid.control.arm_controller import force_capacity
from omnid.errors import OmnidError, one_line
from omnid.link import find_ports
from omnid.model.derived import home_properties
from omnid.model.manipulability import Hinge, payload_manipulability
from omnid.model.payload import ShareStatus, payload_shares, rotation_from_rpy
from omnid.model.urdf import robot_urdf
from omnid.scenarios import SCENARIOS, run_scenario
from omnid.sim import sea_scenarios
from omnid.sim.firmware.runner import BaseEmulator, DeltaEmulator
from omnid.tools import (
    demo,
    diagnostics_config,
    doctor,
    hostile,
    plots,
    scenario_table,
    sim_calibration,
)

EXIT_USAGE = 2
EXIT_GAPS = 4  # replay: every command matched, but the record has a gap or a truncated tail


class _Parser(argparse.ArgumentParser):
    """argparse that fails with one line (not the usage block) and status 2."""

    def error(self, message: str) -> NoReturn:
        # (a type function's message names its option, as argparse's prefix does: once)
        message = re.sub(r"^argument (\S+): \1: ", r"argument \1: ", message)
        sys.stderr.write("%s: error: %s\n" % (self.prog, message))
        sys.exit(EXIT_USAGE)


def _floats(text: str, n: int, what: str) -> List[float]:
    parts = text.split(",")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise argparse.ArgumentTypeError("%s: expected %d comma-separated numbers, got %r"
                                         % (what, n, text))
    if len(values) != n or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError("%s: expected %d comma-separated finite numbers, got %r"
                                         % (what, n, text))
    return values


GRASP_RANGE = 100.0
"""m: a grasp coordinate beyond this is no payload an Omnid team carries."""


def _vec3(text: str) -> List[float]:
    values = _floats(text, 3, "--grasp")
    if any(abs(v) > GRASP_RANGE for v in values):
        raise argparse.ArgumentTypeError("--grasp: expected coordinates within +-%g m, got %r"
                                         % (GRASP_RANGE, text))
    return values


def _hinge(text: str) -> List[float]:
    return _floats(text, 6, "--hinge")


def _ints(text: str) -> List[int]:
    try:
        return [int(p) for p in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError("--body-of-grasp: expected comma-separated integers, "
                                         "got %r" % text)


RPY_RANGE = 2.0 * math.pi
"""rad: an orientation's roll, pitch or yaw beyond one turn is a typing slip, not a pose."""


def _rpy(text: str) -> List[float]:
    values = _floats(text, 3, "--rpy")
    if any(abs(v) > RPY_RANGE for v in values):
        raise argparse.ArgumentTypeError("--rpy: expected angles within +-2 pi rad (one turn), "
                                         "got %r" % text)
    return values


def _print_table(rows: Sequence[Sequence[str]]) -> None:
    width = max(len(r[0]) for r in rows)
    for name, value in rows:
        print("%-*s  %s" % (width, name, value))


def cmd_urdf(args: argparse.Namespace) -> int:
    """The robot's URDF on stdout (or --out), from its parameters (omnid.model.urdf)."""
    check_robot(args.robot)  # (a TopicError: one line, exit 2)
    path = args.config or default_robot_file()

    try:
        data = yamlfile.read(path)
        source = path
        if args.robot_dir:
            if not os.path.isdir(args.robot_dir):  # (as the nodes' ~robot_dir and doctor say)
                raise OmnidError("--robot-dir: %s: no such directory" % args.robot_dir)
            robot_file = os.path.join(args.robot_dir, "robot.yaml")
            if os.path.exists(robot_file):
                data = merged_tree(data, yamlfile.read(robot_file))
                source = "%s + %s" % (path, robot_file)
        cfg = robot_config_from_dict(data, source=source)
    except (yamlfile.YamlFileError, ConfigError) as e:
        raise OmnidError(str(e))
    text = robot_urdf(cfg, args.robot)
    if args.out:
        try:
            with open(args.out, "w") as f:
                f.write(text)
        except OSError as e:
            raise OmnidError("--out: %s" % e)
    else:
        sys.stdout.write(text)
    return 0


def cmd_params(args: argparse.Namespace) -> int:

    cfg = load_robot_config(args.config)
    props = home_properties(cfg.delta, cfg.sea)
    if args.json:
        print(json.dumps(props.as_dict(), indent=2, sort_keys=True))
        return 0
    d = props
    print("omnid '%s' from %s, at home:" % (cfg.name, cfg.source))
    _print_table([
        ("proximal angles", "%.2f deg on every leg" % d.home_theta_deg[0]),
        ("gimbal centre", "(%.4f, %.4f, %.4f) m" % tuple(d.home_position_m)),
        ("gimbal offset above platform", "%.4f m (derived from the home pose)" % d.gimbal_offset_m),
        ("stiffness K_xx, K_yy, K_zz", "%.0f, %.0f, %.0f N/m   (Table I: 1396, 1396, 1985)"
         % tuple(d.stiffness_home_N_per_m)),
        ("max continuous force along z", "%.1f N   (Table I: 90)" % d.max_force_z_N),
        ("position resolution", "%.3f um   (Table I: 0.3)" % d.position_resolution_um),
        ("force resolution", "%.0f uN   (Table I: 500)" % d.force_resolution_uN),
        ("torque resolution", "%.1f uNm   (paper: ~45)" % d.torque_resolution_uNm),
        ("0.15 m sphere reachable", "%.3f %%" % (100.0 * d.workspace_sphere_reachable_fraction)),
    ])
    return 0


def cmd_manipulability(args: argparse.Namespace) -> int:

    grasps = args.grasp or []
    if not grasps:
        raise OmnidError("--grasp: expected at least one X,Y,Z")
    try:
        hinges = [Hinge(point=tuple(h[:3]), axis=tuple(h[3:])) for h in (args.hinge or [])]
    except OmnidError as e:  # (a zero axis: the option named, not the class)
        raise OmnidError("--hinge: %s" % str(e).replace("Hinge.", ""))
    body_of_grasp = args.body_of_grasp
    if hinges and body_of_grasp is None:
        raise OmnidError("--body-of-grasp: expected one body index per grasp with --hinge")
    if body_of_grasp is not None and len(body_of_grasp) != len(grasps):
        raise OmnidError("--body-of-grasp: expected %d indices (one per grasp), got %d"
                         % (len(grasps), len(body_of_grasp)))
    result = payload_manipulability(grasps, hinges=hinges, body_of_grasp=body_of_grasp)
    if args.json:
        print(json.dumps({"rank": int(result.rank), "n_p": int(result.n_p)}))
    else:
        print("payload manipulability rank F_p = %d of n_p = %d (%s)" % (
            result.rank, result.n_p,
            "fully manipulable" if result.rank == result.n_p else "not fully manipulable"))
    return 0


def cmd_shares(args: argparse.Namespace) -> int:
    """Each robot's share of the payload's weight, against what its arm can carry at home: 0,
    or 1 when a share is beyond a robot's capacity (the float would refuse it)."""

    payload = load_payload(args.payload)
    cfg = load_robot_config(args.robot)
    kin = ArmKinematics(cfg.delta, cfg.masses)
    snap = kin.evaluate([cfg.delta.home_theta] * 3)
    f_manip = kin.f_manip(snap)
    limit = cfg.control.limits.torque_limit
    capacity = force_capacity(snap, f_manip, (0.0, 0.0, 1.0), limit)
    roll, pitch, yaw = args.rpy
    result = payload_shares(payload, rotation_from_rpy(roll, pitch, yaw))
    if result.status is ShareStatus.SINGULAR:
        sys.stderr.write("omnid shares: %s: singular grasp layout: %s\n"
                         % (args.payload, result.message))
        return EXIT_USAGE
    if result.message:
        sys.stderr.write("omnid shares: warning: %s\n" % result.message)
    forces = np.asarray(result.forces)
    # the joint torques each share takes on top of the arm's own weight, at the home pose
    torques = [snap.joint_torques([f_manip[k] + float(f[k]) for k in range(3)]) for f in forces]
    over = [float(f[2]) > capacity or max(abs(t) for t in tq) > limit
            for f, tq in zip(forces, torques)]
    if args.json:
        print(json.dumps({"forces_N": [[float(v) for v in f] for f in forces],
                          "weight_N": float(result.weight), "capacity_N": float(capacity),
                          "joint_torques_Nm": [[float(t) for t in tq] for tq in torques],
                          "over_capacity": over}))
    else:
        print("payload '%s', weight %.2f N, rpy (%.3f, %.3f, %.3f) rad; each arm lifts at most "
              "%.1f N at home (the %.0f Nm joint limit less its own weight):"
              % (payload.name, result.weight, roll, pitch, yaw, capacity, limit))
        for i, (f, tq, bad) in enumerate(zip(forces, torques, over)):
            print("  robot %d: f_pay = (%8.3f, %8.3f, %8.3f) N, %5.1f %% of its capacity, joint "
                  "torques up to %.2f Nm%s" % (i, f[0], f[1], f[2], 100.0 * f[2] / capacity
                                               if capacity > 0 else math.inf,
                                               max(abs(t) for t in tq),
                                               "  OVER CAPACITY" if bad else ""))
    for i, (f, bad) in enumerate(zip(forces, over)):
        if bad:
            sys.stderr.write("omnid shares: robot %d's share %.1f N%s is beyond its capacity of "
                             "%.1f N: the float would refuse it\n" % (
                                 i, f[2], " (it would pull the payload down)" if f[2] < 0 else "",
                                 capacity))
    return 1 if any(over) else 0


def cmd_emulate(args: argparse.Namespace) -> int:
    """Serve emulated controllers on ptys until SIGINT/SIGTERM (hardware-free driver runs)."""
    import signal
    import threading


    if not (math.isfinite(args.watchdog) and 0.00125 <= args.watchdog <= 10.0):
        raise OmnidError("--watchdog: expected seconds within 0.00125..10 (one 800 Hz tick to "
                         "10 s), got %r" % args.watchdog)
    if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", args.robot):
        raise OmnidError("--robot: expected a robot name (a ROS namespace: letters, digits, _), "
                         "got %r" % args.robot)
    devices = [d for d in args.devices.split(",") if d]
    unknown = [d for d in devices if d not in ("delta", "base")]
    if unknown or not devices:
        raise OmnidError("--devices: expected delta and/or base, got %r" % args.devices)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    runners = []
    try:
        for i, name in enumerate(devices):
            path = os.path.join(args.dir, args.robot, name)
            make = DeltaEmulator if name == "delta" else BaseEmulator
            runner = make(path, serial_number=args.serial + i,
                          watchdog_ticks=max(1, int(round(args.watchdog * 800))))
            runner.start()
            runners.append(runner)
            print("%s emulator: %s -> %s" % (name, path, os.path.realpath(path)), flush=True)
        stop.wait()
    finally:
        for runner in runners:
            runner.stop()
    return 0


SEA_SCENARIOS = ("sea_step", "sea_freq")


def cmd_sim(args: argparse.Namespace) -> int:
    """Run a scenario in batch (virtual time) and print its metrics."""
    if args.scenario in SEA_SCENARIOS:
        for flag, value in (("--bag", args.bag), ("--payload", args.payload),
                            ("--robots", args.robots), ("--duration", args.duration),
                            ("--seed", args.seed)):
            if value is not None:
                raise OmnidError("%s: the SEA scenarios run one actuator on its bench (no team, "
                                 "no payload, their own duration)" % flag)
        metrics = getattr(sea_scenarios, args.scenario)()
    else:
        if args.bag is not None:
            folder = os.path.dirname(os.path.abspath(args.bag))
            if not os.path.isdir(folder):
                raise OmnidError("--bag: the folder %s %s" % (
                    folder, "is a file" if os.path.lexists(folder) else "does not exist"))
        # (asked before the run, not read off a KeyError: a scenario's own KeyError is a bug
        # to see, and the message said "unknown scenario" twice)
        if args.scenario not in SCENARIOS:
            raise OmnidError("--scenario: unknown scenario %r; known: %s"
                             % (args.scenario, ", ".join(sorted(SCENARIOS))))
        if args.seed is not None and args.scenario != "random_payload":
            raise OmnidError("--seed: only random_payload draws its case from a seed; %s "
                             "takes none" % args.scenario)
        metrics = run_scenario(args.scenario, duration=args.duration, robots=args.robots,
                               payload=args.payload, bag=args.bag,
                               overrides=None if args.seed is None else {"seed": args.seed})
    if args.json:
        print(json.dumps(metrics, indent=2, sort_keys=True, default=float))
    else:
        print("scenario %s:" % args.scenario)
        _print_table([(k, _shown(v)) for k, v in sorted(metrics.items())])
    return 0


def cmd_replay(args: argparse.Namespace) -> int:
    """Replay a bag through the controllers: 0 within the tolerance, 1 beyond it, 2 unusable,
    3 a corrupt record (a non-finite command, state or input: never judged a match), 4 every
    command replayed matched but the record has a gap or a truncated tail (``gaps``)."""
    try:
        if not (math.isfinite(args.tolerance) and 0.0 <= args.tolerance <= 1.0):
            raise ReplayError("--tolerance: expected a number within [0, 1] (N, Nm, m/s: the "
                              "largest difference judged a match), got %r" % (args.tolerance,))
        gains = {}
        for item in args.gain or ():
            name, _, value = item.partition("=")
            try:
                gains[name] = float(value)
            except ValueError:
                raise ReplayError("--gain: expected NAME=VALUE (a number), got %r" % item)
        result = replay(args.bag, robot=args.robot, tolerance=args.tolerance, gains=gains)
    except ReplayError as e:
        sys.stderr.write("omnid replay: %s\n" % e)
        return 2
    if args.json:
        print(json.dumps(result, indent=2, sort_keys=True))
    else:
        print(format_result(result))
    if result.get("corrupt"):
        return 3
    if not result["ok"]:
        return 1  # a command that differs (only that)
    return EXIT_GAPS if result.get("gaps") else 0


def cmd_plot(args: argparse.Namespace) -> int:
    """plot BAG --out DIR, or plot --sea --out DIR: the figures as PNGs."""
    if not args.sea and not args.bag:
        raise OmnidError("plot: give a BAG, or --sea")
    if args.mass is not None and not (math.isfinite(args.mass) and
                                      PAYLOAD_MASS[0] <= args.mass <= PAYLOAD_MASS[1]):
        raise OmnidError("--mass: expected kg within [%g, %g], got %r"
                         % (PAYLOAD_MASS[0], PAYLOAD_MASS[1], args.mass))
    parent = os.path.dirname(os.path.abspath(args.out))
    if not os.path.isdir(parent):
        raise OmnidError("--out: the folder %s does not exist" % parent)
    try:
        figs = plots.plot_sea(args.out) if args.sea else plots.plot_bag(args.bag, args.out,
                                                                         args.mass)
    except (ReplayError, OSError) as e:
        sys.stderr.write("omnid plot: %s\n" % e)
        return 2
    for name, fig in sorted(figs.items()):
        print(fig["path"])
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    """report BAG [--json]: the session's metrics."""
    try:
        r = plots.report(args.bag)
    except (ReplayError, OSError) as e:
        sys.stderr.write("omnid report: %s\n" % e)
        return 2
    print(json.dumps(r, indent=2, sort_keys=True) if args.json else plots.format_report(r))
    return 0


def cmd_calibrate(args: argparse.Namespace) -> int:
    """calibrate payload BAG --payload FILE [--out FILE], calibrate robot BAG [--out FILE]: exit
    2 with the reason when refused."""
    if args.what == "robot":
        if args.serial is not None and not 0 <= args.serial <= 0xFFFFFFFF:
            raise OmnidError("--serial: expected the Delta's serial number, 0..2^32-1, got %d"
                             % args.serial)
        return robot_calibration.main_robot(args.bag, args.out, args.json, args.robot, args.serial)
    if args.live:  # the routine on the running team (a ROS node: ROS's Python)
        if not args.out:
            raise OmnidError("--live: --out FILE is where the calibrated payload file goes")
        try:
            from omnid.nodes import payload_calibration
        except ImportError as e:
            raise OmnidError("--live runs on the robots' ROS: source the workspace's "
                             "devel/setup.bash and run it with ROS's Python (%s)" % e)
        steps = [s for s in args.steps.split(",") if s] if args.steps else None
        robots = [r for r in args.robots.split(",") if r] if args.robots else None
        return payload_calibration.run(args.bag, args.payload, args.out, robots, steps)
    if args.robots or args.steps:
        raise OmnidError("--robots and --steps are --live's")
    return main_payload(args.bag, args.payload, args.out, args.json)


def _shown(value: object) -> str:
    if isinstance(value, float):
        return "%.6g" % value
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_shown(v) for v in value) + "]"
    return str(value)


def cmd_demo(args: argparse.Namespace) -> int:
    if args.rviz_shot:
        return demo.rviz_shot(args.rviz_shot)
    if args.summary_only:
        return demo.summarize(args.bag, args.push_at)
    return demo.run(args.bag, args.push_at, replay_topics=args.replay_topics)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="omnid", description="Omnid mocobot model tools (SI units, radians).")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser)
    p = sub.add_parser("params", help="the robot's derived quantities at home (Table I)")
    p.add_argument("--config", help="robot parameter file (default: config/omnid.yaml)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=cmd_params)

    p = sub.add_parser("urdf", help="the robot's URDF from its parameters (robot_state_publisher "
                       "draws it; omnid.launch loads it as robot_description)")
    p.add_argument("--robot", default="omnid1", help="its namespace: every link and joint "
                   "prefixed (default omnid1)")
    p.add_argument("--config", help="robot file (default config/omnid.yaml)")
    p.add_argument("--robot-dir", help="the robot's directory: its robot.yaml over the config")
    p.add_argument("--out", help="write here (default: stdout)")
    p.set_defaults(func=cmd_urdf)
    p = sub.add_parser("manipulability", help="rank of F_p for a grasp layout (Table II)")
    p.add_argument("--grasp", type=_vec3, action="append", metavar="X,Y,Z",
                   help="a gimbal centre in the payload frame (m); repeat per robot")
    p.add_argument("--hinge", type=_hinge, action="append", metavar="PX,PY,PZ,AX,AY,AZ",
                   help="a revolute hinge: point (m) and axis in the payload frame")
    p.add_argument("--body-of-grasp", type=_ints, metavar="0,0,1",
                   help="the body each grasp holds (with --hinge)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=cmd_manipulability)

    p = sub.add_parser("emulate", help="serve emulated Delta/base controllers on ptys until "
                       "interrupted")
    p.add_argument("--dir", default="/tmp/omnid", help="where the stable links go (default "
                   "/tmp/omnid)")
    p.add_argument("--robot", default="omnid1", help="robot namespace (default omnid1)")
    p.add_argument("--devices", default="delta,base", help="delta,base (default both)")
    p.add_argument("--watchdog", type=float, default=0.05, help="firmware watchdog, s (default "
                   "0.05)")
    p.add_argument("--serial", type=int, default=1, help="serial number of the first device")
    p.set_defaults(func=cmd_emulate)

    p = sub.add_parser("sim", help="run a scenario in batch (virtual time) and print its metrics")
    p.add_argument("--scenario", required=True, help="scenario name (config/scenarios/, or "
                   "sea_step, sea_freq)")
    p.add_argument("--payload", help="payload file (default: the scenario's)")
    p.add_argument("--robots", type=int, help="number of robots (default: the scenario's)")
    p.add_argument("--duration", type=float,
                   help="s of virtual time of the scenario's main phase (pvc_float: the quiet "
                        "hold after its move; the set-down and the move come before it; "
                        "default: the scenario's)")
    p.add_argument("--seed", type=int, help="random_payload: the case to draw (default: its file's)")
    p.add_argument("--bag", help="record the session to this ROS 1 bag")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=cmd_sim)

    p = sub.add_parser("demo", help="the simulated team through ROS: roscore, team_sim.launch "
                       "with a scripted push, rosbag record, a summary (needs the built workspace)")
    p.add_argument("--bag", default="/tmp/omnid_demo.bag", help="where the session goes "
                   "(default /tmp/omnid_demo.bag)")
    p.add_argument("--push-at", type=float, default=10.0, help="s of sim time before the "
                   "human moves the payload (default 10)")
    p.add_argument("--summary-only", action="store_true", help="summarise an existing --bag")
    p.add_argument("--replay-topics", action="store_true", help="record what `omnid replay` "
                   "needs too (raw telemetry, links, snapshots, ...: a heavier recording)")
    p.add_argument("--rviz-shot", metavar="PNG", help="instead: render the team in rviz under "
                   "Xvfb to PNG")
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser("replay", help="replay a recorded bag through the controllers and compare "
                       "the commands: exit 0 within the tolerance, 1 beyond it, 2 unusable bag, "
                       "3 a corrupt record, 4 every command matched but the record has a gap "
                       "or a truncated tail")
    p.add_argument("bag", help="a ROS 1 bag (rosbag record of the nodes, or omnid sim --bag)")
    p.add_argument("--robot", help="only this robot (omnid1, ...)")
    p.add_argument("--tolerance", type=float, default=1e-9,
                   help="Nm, N and m/s: the largest difference that counts as the same "
                   "(default 1e-9: a bag of this version replays exactly)")
    p.add_argument("--gain", action="append", metavar="NAME=VALUE",
                   help="replay with this arm gain instead (omnid.control.gains: wrist_damping, "
                   "boundary_stiffness, approx_spring, approx_epsilon); repeatable")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=cmd_replay)

    p = sub.add_parser("plot", help="the session's figures as PNGs (support, workspace "
                       "margin, link health, payload trajectory, human vs inertial force), or "
                       "--sea: the SEA's step and frequency response")
    p.add_argument("bag", nargs="?", help="a ROS 1 bag")
    p.add_argument("--out", required=True, help="directory for the PNGs")
    p.add_argument("--sea", action="store_true", help="the SEA figures instead of a bag's")
    p.add_argument("--mass", type=float, help="kg: the payload's mass, for its inertial force")
    p.set_defaults(func=cmd_plot)

    p = sub.add_parser("report", help="a recorded session's metrics, as text or JSON")
    p.add_argument("bag", help="a ROS 1 bag")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=cmd_report)

    p = sub.add_parser("calibrate", help="calibrations from a recorded session: calibrate "
                       "payload BAG --payload FILE --out FILE, calibrate robot BAG --out FILE")
    csub = p.add_subparsers(dest="what", required=True)
    q = csub.add_parser("payload", help="the payload's mass and COM from the start-up strokes "
                        "(or holds) in a few orientations (the grasp geometry from --payload); "
                        "--live: the routine on the running team, step by step")
    q.add_argument("bag", help="a ROS 1 bag (rosbag record of the nodes, or omnid sim --bag); "
                   "with --live, the bag the routine records (a new file)")
    q.add_argument("--payload", required=True, help="the payload file (its grasps, its drawing)")
    q.add_argument("--out", help="write the updated payload file here")
    q.add_argument("--json", action="store_true", help="print JSON")
    q.add_argument("--live", action="store_true", help="run the routine on the team (prompts on "
                   "the terminal; answer with Enter, end or abort)")
    q.add_argument("--robots", help="--live: the robots' namespaces, comma-separated (default "
                   "omnid1..N for the payload's grasps)")
    q.add_argument("--steps", help="--live: the steps, comma-separated, of set_down, tilt_x, "
                   "tilt_y, tilt_y_back (default all four)")
    q.set_defaults(func=cmd_calibrate)
    q = csub.add_parser("robot", help="an arm's encoder zeros, spring zeros and spring "
                        "stiffnesses from its recorded calibration routine")
    q.add_argument("bag", help="a ROS 1 bag of the routine (rosbag record of the Delta node, or "
                   "omnid sim robot_calibration --bag)")
    q.add_argument("--out", help="write the robot's calibration file here")
    q.add_argument("--robot", help="the robot (namespace), when the bag holds several routines")
    q.add_argument("--serial", type=int, help="the Delta's serial number (its <robot>/delta "
                   "diagnostics' device): the file names it, and the node then refuses another")
    q.add_argument("--json", action="store_true", help="print JSON")
    q.set_defaults(func=cmd_calibrate)

    sub.add_parser("bench", help="the benchmarks, p50/p99 on this machine: bench [NAME ...] "
                   "[--json] [--quick] [--list]")
    sub.add_parser("hostile", help="every CLI on every hostile input, each to exit 2 with one "
                   "line within a time bound: hostile [--json] (the counts; exit 1 on a failure)")
    sub.add_parser("sim-calibrate", help="fit each simulated robot's calibration from its own "
                   "routine, beside its plant profile: sim-calibrate [--plant FILE] [--check N]")
    sub.add_parser("find-ports", help="which Omnid controller answers on which serial port, and "
                   "the udev rule naming them: find-ports [--port PATH ...] [--json]")
    sub.add_parser("doctor", help="a read-only check of this robot PC before a session: serials, "
                   "adapter latency, real-time priority, the team's clocks: doctor [--robot NAME] "
                   "[--robot-dir DIR] [--delta-port P] [--base-port P] [--ros|--no-ros] [--json]")
    sub.add_parser("team-mode", help="every robot of the running team one mode at once, or "
                   "all back to hold: team-mode MODE [--robots a,b,c] [--timeout S]")
    sub.add_parser("diagnostics-config", help="diagnostic_aggregator's groups (one per robot, "
                   "the team, the simulator) for a team: diagnostics-config [--robots a,b,c] "
                   "[--out FILE]")
    sub.add_parser("scenario-table", help="run every scenario and print docs/results.md's table: "
                   "scenario-table [--write [FILE]] [--check [FILE]]")

    p = sub.add_parser("shares", help="each robot's share f_pay of the payload weight, against "
                       "its arm's capacity (exit 1 when one is over)")
    p.add_argument("--payload", required=True, help="payload file (see config/payloads/)")
    p.add_argument("--rpy", type=_rpy, default=[0.0, 0.0, 0.0], metavar="R,P,Y",
                   help="payload roll, pitch, yaw in rad (default 0,0,0)")
    p.add_argument("--robot", help="robot file for the arms' capacity (default "
                   "config/omnid.yaml)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=cmd_shares)
    return parser


def _team_mode(argv: Sequence[str]) -> int:
    p = argparse.ArgumentParser(prog="omnid team-mode", description="every robot of the running "
                                "team asked for one mode at once; every verdict waited for; any "
                                "refusal returns them all to hold (exit 0 entered, 1 refused, "
                                "2 no team)")
    p.add_argument("mode", choices=("brake", "hold", "gravity_comp", "float", "approx_float"))
    p.add_argument("--robots", help="the robots' namespaces, comma-separated (default: every "
                   "delta_node's set_mode on the master)")
    p.add_argument("--timeout", type=float, default=15.0, help="s to wait for each verdict "
                   "(default 15: a start-up's still window and strokes)")
    args = p.parse_args(list(argv))
    if not (math.isfinite(args.timeout) and 0.5 <= args.timeout <= 120.0):
        sys.stderr.write("omnid team-mode: --timeout: expected 0.5..120 s, got %r\n"
                         % args.timeout)
        return EXIT_USAGE
    try:
        from omnid.nodes.team_mode import run
    except ImportError as e:  # rospy and the built messages: the workspace's Python
        sys.stderr.write("omnid team-mode: runs on the robots' ROS (%s): source the "
                         "workspace's devel/setup.bash\n" % one_line(e))
        return EXIT_USAGE
    return run(args.mode, [r for r in args.robots.split(",") if r] if args.robots else None,
               args.timeout)


_VECTOR_OPTIONS = ("--grasp", "--hinge", "--rpy", "--body-of-grasp")


def _join_negative_vectors(argv: Sequence[str]) -> List[str]:
    """``--grasp -0.5,0,0`` -> ``--grasp=-0.5,0,0``: argparse would take the value for an option."""
    out = []  # type: List[str]
    i = 0
    while i < len(argv):
        a = argv[i]
        nxt = argv[i + 1] if i + 1 < len(argv) else ""
        if a in _VECTOR_OPTIONS and len(nxt) > 1 and nxt[0] == "-" and (nxt[1].isdigit() or nxt[1] == "."):
            out.append("%s=%s" % (a, nxt))
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def main(argv: Optional[Sequence[str]] = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["bench"]:  # the bench runner parses its own options
        return bench_runner.main(argv[1:])
    if argv[:1] == ["scenario-table"]:  # docs/results.md's scenario table, from a run
        return scenario_table.main(argv[1:])
    if argv[:1] == ["sim-calibrate"]:  # each simulated robot's calibration, from its routine
        return sim_calibration.main(argv[1:])
    if argv[:1] == ["find-ports"]:  # which controller answers on which port; the udev rule
        return find_ports.main(argv[1:])
    if argv[:1] == ["doctor"]:  # this robot PC's check before a session (serials, latency, RT,
        # the team's clocks)
        return doctor.main(argv[1:])
    if argv[:1] == ["team-mode"]:  # every robot one mode, or all back to hold (a ROS node)
        return _team_mode(argv[1:])
    if argv[:1] == ["diagnostics-config"]:  # diagnostic_aggregator's groups for a team
        return diagnostics_config.main(argv[1:])
    if argv[:1] == ["hostile"]:  # every CLI on every hostile input (issue 17)
        return hostile.main(argv[1:])
    parser = build_parser()
    args = parser.parse_args(_join_negative_vectors(argv))
    if not getattr(args, "command", None):
        parser.print_usage(sys.stderr)
        return EXIT_USAGE
    try:
        return args.func(args)
    except OmnidError as e:
        sys.stderr.write("omnid %s: %s\n" % (args.command, e))
        return EXIT_USAGE
    except ModuleNotFoundError as e:  # (not a command's own answer: replay's 1 is "differs")
        top = (e.name or "").split(".")[0]
        hint = {"rosbags": "pip install 'rosbags>=0.9.23,<0.12' (rosdep: python3-rosbags-pip), "
                           "or run the workspace's .ws/venv/bin/python -m omnid"}.get(
            top, "install it, or run the workspace's .ws/venv/bin/python -m omnid")
        sys.stderr.write("omnid %s: needs the Python module %s, which %s lacks: %s\n"
                         % (args.command, top or e, sys.executable, hint))
        return EXIT_USAGE
