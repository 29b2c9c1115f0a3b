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
from typing import Dict, Tuple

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
    put("a_list", b"- 1\n- 2\n", "expected")
    fifo = os.path.join(folder, "fifo.yaml")
    os.mkfifo(fifo)
    files["fifo"] = (fifo, "a FIFO, not a YAML file")
    directory = os.path.join(folder, "folder.yaml")
    os.mkdir(directory)
    files["folder"] = (directory, "a directory, not a YAML file")
    return files
