"""Hostile files through every loader and the CLIs that read them (issue 17, item 6): each is a
one-line error naming the file, exit 2 from a CLI, never a traceback and never a hang (every run
bounded by a subprocess timeout).

The corpus (``corpus(dir)``): a file that is not UTF-8, a YAML alias bomb, 10 000 levels of
nesting, a FIFO, a directory, a file over the 4 MiB bound, an integer past a double's range, a
YAML that does not parse, and a file that is a list instead of a mapping."""
import os
import subprocess
import sys

import pytest

from omnid import yamlfile
from omnid.config import ConfigError, load_payload, load_robot_config
from omnid.errors import OmnidError
from omnid.sim import plant_errors

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PAYLOAD = open(os.path.join(ROOT, "config", "payloads", "pvc_pipes.yaml")).read()


def corpus(d):
    """{name: (path, what its error says)} of hostile files written under ``d``."""
    files = {}

    def put(name, data, says):
        p = os.path.join(d, name + ".yaml")
        with open(p, "wb") as f:
            f.write(data)
        files[name] = (p, says)
    put("latin1", PAYLOAD.replace("name:", "# caf\xe9\nname:").encode("latin-1"),
        "not UTF-8 text (byte")
    put("alias_bomb", b"a: &a [x, x, x, x, x, x, x, x, x]\nb: &b [*a, *a, *a, *a, *a, *a]\n"
        b"c: &c [*b, *b, *b, *b, *b, *b]\nd: [*c, *c, *c, *c, *c, *c]\n",
        "aliases and anchors are refused")
    put("deep", b"[" * 10000 + b"]" * 10000, "nested deeper than 32 levels")
    put("huge", b"x" * (yamlfile.MAX_BYTES + 1), "more than the")
    put("big_integer", PAYLOAD.replace("mass: 15.6", "mass: 1" + "0" * 400).encode(),
        "expected a finite number, got an integer of")
    put("broken", b"mass: [1, 2\n", "not valid YAML")
    put("a_list", b"- 1\n- 2\n", "expected")
    fifo = os.path.join(d, "fifo.yaml")
    os.mkfifo(fifo)
    files["fifo"] = (fifo, "a FIFO, not a YAML file")
    folder = os.path.join(d, "folder.yaml")
    os.mkdir(folder)
    files["folder"] = (folder, "a directory, not a YAML file")
    return files


@pytest.fixture(scope="module")
def hostile(tmp_path_factory):
    return corpus(str(tmp_path_factory.mktemp("hostile")))


def _one_line(e):
    text = str(e)
    assert "\n" not in text and len(text) < 400, text
    return text


@pytest.mark.parametrize("loader", [load_payload, load_robot_config, plant_errors.load,
                                    yamlfile.read])
def test_every_loader_refuses_every_hostile_file_in_one_line(hostile, loader):
    for name, (path, says) in hostile.items():
        if loader is yamlfile.read and name in ("big_integer", "a_list"):
            assert yamlfile.read(path) is not None  # (valid YAML: the schema's to refuse)
            continue
        with pytest.raises(OmnidError) as e:
            loader(path)
        text = _one_line(e.value)
        assert path in text, (name, text)
        if loader in (load_payload, yamlfile.read) or name not in ("big_integer", "a_list"):
            assert says in text, (name, text)


def test_a_loader_error_is_a_config_error():
    with pytest.raises(ConfigError):
        load_payload("/nonexistent/payload.yaml")


def omnid(*args, timeout=60):
    env = dict(os.environ, PYTHONPATH=os.path.join(ROOT, "src"))
    return subprocess.run([sys.executable, "-m", "omnid"] + list(args), cwd=ROOT, env=env,
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                          universal_newlines=True, timeout=timeout)


@pytest.mark.parametrize("command", [("shares", "--payload"), ("params", "--config"),
                                     ("sim", "--scenario", "pvc_float", "--duration", "1",
                                      "--payload")])
def test_every_cli_that_reads_a_file_answers_a_hostile_one_with_exit_2_in_one_line(hostile,
                                                                                    command):
    for name, (path, says) in hostile.items():
        r = omnid(*(command + (path,)))
        assert r.returncode == 2, (name, r.returncode, r.stderr[-500:])
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in r.stderr, (name, r.stderr[-500:])
        assert path in lines[0], (name, lines[0])
