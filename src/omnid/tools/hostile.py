"""Hostile inputs for the package's loaders and CLIs (issue 17): ``corpus(folder)`` writes them.

Each is a file a user, a script or an attacker may hand a loader: one that is not UTF-8, a YAML
alias bomb, 10 000 levels of nesting, a file over omnid.yamlfile's bound, an integer past a
double's range, a mass of 1e-300 kg and a COM a kilometre off, YAML that does not parse, a list
where a mapping belongs, a FIFO (which would block an open) and a directory.  Every loader and
every CLI that reads a file must answer each with one line naming the file (exit 2 from a CLI),
never a traceback or a hang: test/test_hostile_files.py runs them.
"""
import os
import re
from typing import Any, Dict, List, Optional, Tuple

from omnid.config import default_config_dir
from omnid.yamlfile import MAX_BYTES


def corpus(folder: str) -> Dict[str, Tuple[str, str]]:
    """Write the corpus under ``folder`` (which must exist): {name: (path, what the error on
    a payload file says)}."""
    with open(os.path.join(default_config_dir(), "payloads", "pvc_pipes.yaml")) as f:
        payload = f.read()
    files = {}  # type: Dict[str, Tuple[str, str]]

    def put(name: str, data: bytes, says: str) -> None:
        path = os.path.join(folder, name + ".yaml")
        with open(path, "wb") as out:
            out.write(data)
        files[name] = (path, says)
    put("latin1", payload.replace("name:", "# caf\xe9\nname:").encode("latin-1"),
        "not UTF-8 text (byte")
    put("alias_bomb", b"a: &a [x, x, x, x, x, x, x, x, x]\nb: &b [*a, *a, *a, *a, *a, *a]\n"
        b"c: &c [*b, *b, *b, *b, *b, *b]\nd: [*c, *c, *c, *c, *c, *c]\n",
        "aliases and anchors are refused")
    put("deep", b"[" * 10000 + b"]" * 10000, "nested deeper than 32 levels")
    put("huge", b"x" * (MAX_BYTES + 1), "more than the")
    def with_line(key: str, value: str) -> bytes:  # the payload with one top-level key's value
        changed = re.sub(r"^%s:.*$" % key, "%s: %s" % (key, value), payload, count=1, flags=re.M)
        assert changed != payload, key
        return changed.encode()
    put("big_integer", with_line("mass", "1" + "0" * 400),
        "expected a finite number, got an integer of")
    put("tiny_mass", with_line("mass", "1.0e-300"), "mass: expected within [0.01, 1000.0]")
    put("far_com", with_line("com", "[1000.0, 0.0, 0.0]"), "expected each within +-20 m")
    put("broken", b"mass: [1, 2\n", "not valid YAML")
    put("duplicate_key", (payload + "\nmass: 20.0\n").encode(),
        "key 'mass' given twice in one mapping")
    put("a_list", b"- 1\n- 2\n", "expected")
    fifo = os.path.join(folder, "fifo.yaml")
    os.mkfifo(fifo)
    files["fifo"] = (fifo, "a FIFO, not a YAML file")
    directory = os.path.join(folder, "folder.yaml")
    os.mkdir(directory)
    files["folder"] = (directory, "a directory, not a YAML file")
    return files


# -- the attack: every CLI on every hostile input --------------------------------------------

BAD_NUMBERS = ("nan", "inf", "-inf", "-1", "0", "1e308", "1" + "0" * 400)
"""The worst case of a number argument: not finite, negative, zero, past any range."""


def cases(folder: str, data_dir: str) -> List[Tuple[str, List[str]]]:
    """(name, argv after ``omnid``) for every CLI and every hostile input: the corpus through
    each argument that names a file (a payload, a robot file, a bag), and the worst case of
    each argument that is a number, a count, a vector or a folder.  Each must exit 2 with one
    line on stderr (``attack``).  ``data_dir``: a folder with a session bag (test/data)."""
    files = corpus(folder)
    bag = os.path.join(data_dir, "float.bag")
    # (absolute: the attack runs in ``folder``, where a relative path names nothing, and every
    # case that used one failed on the missing file, not on the value it was there to try)
    pvc = os.path.join(default_config_dir(), "payloads", "pvc_pipes.yaml")
    missing = os.path.join(folder, "no_such_folder", "out")
    out = []  # type: List[Tuple[str, List[str]]]
    for name, (path, _) in sorted(files.items()):
        out += [("params --config %s" % name, ["params", "--config", path]),
                ("shares --payload %s" % name, ["shares", "--payload", path]),
                ("shares --robot %s" % name, ["shares", "--payload", pvc,
                                              "--robot", path]),
                ("sim --payload %s" % name, ["sim", "--scenario", "pvc_float", "--duration",
                                             "0.5", "--payload", path]),
                ("calibrate payload --payload %s" % name, ["calibrate", "payload", bag,
                                                           "--payload", path]),
                ("replay %s" % name, ["replay", path]),
                ("report %s" % name, ["report", path]),
                ("calibrate robot %s" % name, ["calibrate", "robot", path])]
    for v in BAD_NUMBERS:
        out += [("sim --duration %s" % v, ["sim", "--scenario", "pvc_float", "--duration", v]),
                ("emulate --watchdog %s" % v, ["emulate", "--dir", folder, "--watchdog", v]),
                ("replay --tolerance %s" % v, ["replay", bag, "--tolerance", v]) if v != "0"
                else ("replay --tolerance 2", ["replay", bag, "--tolerance", "2"]),
                ("replay --gain %s" % v, ["replay", bag, "--gain", "kp=%s" % v]),
                ("plot --mass %s" % v, ["plot", bag, "--out", folder, "--mass", v]),
                ("shares --rpy %s" % (v if v not in ("-1", "0") else "7"),  # (-1, 0: angles;
                 ["shares", "--payload", pvc, "--rpy",                   # 7 rad: past a turn)
                  "%s,0,0" % (v if v not in ("-1", "0") else "7")])]
    for v in ("nan", "inf", "1e308", "1" + "0" * 400):  # (0 and -1 are grasps like any other)
        out += [("manipulability --grasp %s" % v, ["manipulability", "--grasp", "%s,0,0" % v,
                                                   "--grasp", "-1,0,0", "--grasp", "0,1,0"])]
    for v in ("0", "-1", "1000000000", "2.5", "x"):
        out += [("sim --robots %s" % v, ["sim", "--scenario", "pvc_float", "--robots", v])]
    for v in ("-1", "4294967296", "x"):
        out += [("emulate --serial %s" % v, ["emulate", "--dir", folder, "--serial", v]),
                ("calibrate robot --serial %s" % v, ["calibrate", "robot", bag, "--serial", v])]
    out += [("sim --scenario unknown", ["sim", "--scenario", "no_such_scenario"]),
            ("sim --bag into a missing folder", ["sim", "--scenario", "pvc_float", "--duration",
                                                 "0.5", "--bag", missing + ".bag"]),
            ("sim --seed -1", ["sim", "--scenario", "random_payload", "--seed", "-1"]),
            ("plot --out a missing folder", ["plot", bag, "--out", missing]),
            ("calibrate payload --out a missing folder",
             ["calibrate", "payload", bag, "--payload", pvc, "--out",
              missing + ".yaml"]),
            ("emulate --devices unknown", ["emulate", "--dir", folder, "--devices", "arm"]),
            ("emulate --robot a path", ["emulate", "--dir", folder, "--robot", "../x"]),
            ("replay --robot unknown", ["replay", bag, "--robot", "omnid99"]),
            ("manipulability --hinge nan", ["manipulability", "--grasp", "1,0,0", "--grasp",
                                            "-1,0,0", "--grasp", "0,1,0", "--hinge",
                                            "0,0,0,nan,0,1"]),
            ("sim --duration past an hour", ["sim", "--scenario", "pvc_float", "--duration",
                                             "3601"]),
            ("bench unknown", ["bench", "no_such_benchmark"]),
            ("emulate --dir a file", ["emulate", "--dir", files["broken"][0]]),
            ("urdf --robot-dir a missing folder", ["urdf", "--robot-dir", missing]),
            ("urdf --robot-dir a file", ["urdf", "--robot-dir", files["broken"][0]])]
    return out


def attack(folder: str, data_dir: str, timeout: float = 60.0, jobs: int = 2,
           python: Optional[str] = None) -> Dict[str, Any]:
    """Run every case (``cases``) as ``python -m omnid ...``, ``jobs`` at a time, each bounded
    by ``timeout`` s; the counts (tracebacks, hangs, multi-line errors, silent accepts: a case
    that exits 0, or other than 2) and each failing case with what it printed."""
    import subprocess
    import sys
    from concurrent.futures import ThreadPoolExecutor
    src = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    env = dict(os.environ, PYTHONPATH=src + os.pathsep + os.environ.get("PYTHONPATH", ""))
    work = cases(folder, data_dir)

    def one(case: Tuple[str, List[str]]) -> Tuple[str, str, str]:
        name, argv = case
        try:
            r = subprocess.run([python or sys.executable, "-m", "omnid"] + argv, env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               stdin=subprocess.DEVNULL, universal_newlines=True,
                               timeout=timeout, cwd=folder)
        except subprocess.TimeoutExpired:
            return name, "hang", "no answer within %g s" % timeout
        err = r.stderr.strip()
        if "Traceback" in r.stderr:
            return name, "traceback", err.splitlines()[-1] if err else ""
        if r.returncode == 0:
            return name, "silent_accept", (r.stdout.strip().splitlines() or [""])[-1][:200]
        if r.returncode != 2:
            return name, "other_exit", "exit %d: %s" % (r.returncode, err[-200:])
        if len(err.splitlines()) != 1:
            return name, "multi_line", err[-300:]
        return name, "ok", err

    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        results = list(pool.map(one, work))
    counts = {k: 0 for k in ("ok", "traceback", "hang", "multi_line", "silent_accept",
                             "other_exit")}
    for _, kind, _ in results:
        counts[kind] += 1
    return {"runs": len(results), "counts": counts,
            "failures": [{"case": n, "kind": k, "said": s} for n, k, s in results if k != "ok"],
            "answers": {n: s for n, k, s in results if k == "ok"}}


def main(argv: Optional[List[str]] = None) -> int:
    """``omnid hostile [--json]``: the attack on a fresh corpus; exit 1 when any case fails."""
    import argparse
    import json
    import tempfile
    p = argparse.ArgumentParser(prog="omnid hostile", description="every CLI on every hostile "
                                "input: each must exit 2 with one line, within a time bound")
    p.add_argument("--data", default=os.path.join(os.path.dirname(default_config_dir()), "test",
                                                  "data"),
                   help="a folder with a session bag, float.bag (default test/data)")
    p.add_argument("--timeout", type=float, default=60.0, help="s each run may take (60)")
    p.add_argument("--json", action="store_true", help="print JSON")
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="omnid-hostile-") as folder:
        result = attack(folder, os.path.abspath(args.data), timeout=args.timeout)
    if args.json:
        print(json.dumps(result, indent=1, sort_keys=True))
    else:
        print("%d runs: %s" % (result["runs"], ", ".join(
            "%s %d" % kv for kv in result["counts"].items())))
        for f in result["failures"]:
            print("  %s: %s: %s" % (f["case"], f["kind"], f["said"]))
    return 1 if result["failures"] else 0
