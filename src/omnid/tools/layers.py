"""The package's shape, measured: its import graph against the layer order the README states, and
the size figures issue 20 asks for.

``python3 -m omnid.tools.layers [--json]`` prints, for src/omnid/:
- ``back_arrows``: imports that run upward (a module importing from a layer above its own), each
  named; the README's "Layers" list is the order (read from it: written once);
- ``private_imports``: a name with a leading underscore imported from another module;
- ``function_level_imports``: the package's own modules imported inside a function, except those
  that need an optional dependency (rosbags, matplotlib, rospy and the ROS messages) the
  importer must not pull in at import time, and the bench runner's registry load;
- ``modules_over_400_lines`` and ``functions_over_80_lines``.
test/test_layers.py holds the first three at zero.  Pure standard library.
"""
import argparse
import ast
import json
import os
import re
import sys
from typing import Any, Dict, List, Optional, Sequence, Set, Tuple

OPTIONAL = ("rosbags", "matplotlib", "rospy", "rosgraph", "roslaunch", "rosbag", "tf2_ros",
            "dynamic_reconfigure", "genpy", "rostest", "rosnode", "rosservice", "hypothesis")
"""The optional dependencies: a module that imports one at its top is imported lazily."""
GENERATED = ("omnid.msg", "omnid.srv", "omnid.cfg")
"""The catkin-generated ROS interfaces (the built workspace's), optional like rospy."""
LAZY_LOADERS = ("omnid.bench.runner",)
"""Modules whose function-level imports are a plugin load (the benchmarks register themselves
with the runner they import), not a hidden dependency."""


def package_root() -> str:
    return os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def repository_root() -> str:
    return os.path.dirname(os.path.dirname(package_root()))


def modules(root: Optional[str] = None) -> Dict[str, str]:
    """Every module of the package: dotted name -> file."""
    root = root or package_root()
    base = os.path.dirname(root)
    out = {}
    for d, _, files in os.walk(root):
        for f in files:
            if f.endswith(".py"):
                path = os.path.join(d, f)
                name = os.path.relpath(path, base)[:-3].replace(os.sep, ".")
                if name.endswith(".__init__"):
                    name = name[:-len(".__init__")]
                out[name] = path
    return out


def read_layers(readme: str) -> List[List[str]]:
    """The README's layer list, bottom first: the numbered lines under the "Layers" heading, each
    a comma-separated list of `package` names (relative to omnid)."""
    text = open(readme, encoding="utf-8").read()
    m = re.search(r"^#+ Layers\b.*?$(.*?)(?=^#)", text + "\n#", re.M | re.S)
    if m is None:
        raise ValueError("%s: no \"Layers\" section" % readme)
    layers = []
    for line in m.group(1).splitlines():
        item = re.match(r"\s*\d+\.\s+(.*)", line)
        if item:
            layers.append(re.findall(r"`([\w.]+)`", item.group(1).split(":")[0]))
    if not layers:
        raise ValueError("%s: the \"Layers\" section lists no layers" % readme)
    return layers


def layer_of(module: str, layers: Sequence[Sequence[str]]) -> Optional[int]:
    """The layer index of a module: its longest listed prefix (omnid.x.y is in x.y's, else x's)."""
    best, rank = -1, None
    parts = module.split(".")[1:] or ["__init__"]
    for i, names in enumerate(layers):
        for n in names:
            p = n.split(".")
            if parts[:len(p)] == p and len(p) > best:
                best, rank = len(p), i
    return rank


class Import:
    def __init__(self, importer: str, target: str, names: List[str], line: int,
                 top: bool) -> None:
        self.importer, self.target, self.names, self.line, self.top = (importer, target, names,
                                                                       line, top)


def imports(mods: Dict[str, str]) -> List[Import]:
    """Every import of the package's own modules (omnid.*), at the top or inside a function."""
    out = []
    for name, path in sorted(mods.items()):
        tree = ast.parse(open(path, encoding="utf-8").read(), path)
        top = set(map(id, tree.body))
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module and not node.level:
                subs = [node.module + "." + a.name for a in node.names
                        if node.module + "." + a.name in mods]  # `from omnid.x import y`, y a module
                targets = subs if len(subs) == len(node.names) else [node.module] + subs
                names = [a.name for a in node.names]
            elif isinstance(node, ast.Import):
                targets, names = [a.name for a in node.names], []
            else:
                continue
            for t in targets:
                if t == "omnid" or t.startswith("omnid."):
                    out.append(Import(name, t, names, node.lineno, id(node) in top))
    return out


def _module_of(target: str, mods: Dict[str, str]) -> str:
    while target not in mods and "." in target:
        target = target.rsplit(".", 1)[0]
    return target


def needs_optional(mods: Dict[str, str]) -> Set[str]:
    """The modules that import an optional dependency at their top, directly or through the
    package's own top-level imports."""
    direct = {}  # type: Dict[str, Set[str]]
    needs = set()
    for name, path in mods.items():
        tree = ast.parse(open(path, encoding="utf-8").read(), path)
        deps = set()  # type: Set[str]
        for node in tree.body:
            for n in ast.walk(node):
                if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    break
                if isinstance(n, ast.Import):
                    deps.update(a.name for a in n.names)
                elif isinstance(n, ast.ImportFrom) and n.module and not n.level:
                    deps.add(n.module)
        if any(d.split(".")[0] in OPTIONAL or d.split(".")[0].endswith("_msgs")
               or d.startswith(GENERATED) for d in deps):
            needs.add(name)
        direct[name] = {_module_of(d, mods) for d in deps if d.startswith("omnid.")
                        and not d.startswith(GENERATED)}
    grew = True
    while grew:
        grew = False
        for name, deps in direct.items():
            if name not in needs and deps & needs:
                needs.add(name)
                grew = True
    return needs


def measure(readme: Optional[str] = None, root: Optional[str] = None) -> Dict[str, Any]:
    """The figures (module docstring) of the package at ``root`` (default: this one): "modules"
    a count, "layers" the README's list, each other key a list of lines."""
    mods = modules(root)
    layers = read_layers(readme or os.path.join(repository_root(), "README.md"))
    graph = imports(mods)
    optional = needs_optional(mods)
    unlisted = sorted(m for m in mods if layer_of(m, layers) is None)
    back, private, lazy = [], [], []
    for imp in graph:
        if imp.target.startswith(GENERATED):
            continue
        target = _module_of(imp.target, mods)
        a, b = layer_of(imp.importer, layers), layer_of(target, layers)
        where = "%s:%d" % (imp.importer, imp.line)
        if a is not None and b is not None and b > a:
            back.append("%s imports %s (layer %d above %d)" % (where, imp.target, b + 1, a + 1))
        if target != imp.importer:
            private += ["%s imports %s.%s" % (where, imp.target, n) for n in imp.names
                        if n.startswith("_") and not n.startswith("__")]
        if not imp.top and target not in optional and imp.importer not in LAZY_LOADERS:
            lazy.append("%s imports %s inside a function" % (where, imp.target))
    big, long_functions = [], []
    for name, path in sorted(mods.items()):
        text = open(path, encoding="utf-8").read()
        n = len(text.splitlines())
        if n > 400:
            big.append("%s: %d lines" % (name, n))
        for node in ast.walk(ast.parse(text, path)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                end = getattr(node, "end_lineno", None)
                length = end - node.lineno + 1 if end is not None else 0
                if length > 80:
                    long_functions.append("%s.%s: %d lines" % (name, node.name, length))
    return {"modules": len(mods), "layers": layers, "unlisted": unlisted,
            "back_arrows": back, "private_imports": private, "function_level_imports": lazy,
            "modules_over_400_lines": big, "functions_over_80_lines": long_functions}


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="python3 -m omnid.tools.layers", description=__doc__.split(
        "\n\n")[0])
    ap.add_argument("--json", action="store_true", help="the lists as JSON")
    ap.add_argument("--root", help="another checkout's src/omnid (default: this package)")
    ap.add_argument("--readme", help="the README whose Layers list to use (default: this one's)")
    args = ap.parse_args(argv)
    got = measure(args.readme, args.root)
    if args.json:
        print(json.dumps(got, indent=1))
        return 0
    print("%d modules in %d layers" % (got["modules"], len(got["layers"])))
    for key in ("unlisted", "back_arrows", "private_imports", "function_level_imports",
                "modules_over_400_lines", "functions_over_80_lines"):
        items = got[key]  # type: List[str]
        print("%s: %d" % (key, len(items)))
        for item in items:
            print("  " + item)
    return 0


if __name__ == "__main__":
    sys.exit(main())
