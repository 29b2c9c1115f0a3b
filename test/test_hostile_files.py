"""Hostile files through every loader and the CLIs that read them (issue 17, item 6): each is a
one-line error naming the file, exit 2 from a CLI, never a traceback and never a hang (every run
bounded by a subprocess timeout).

The corpus is the package's (omnid.tools.hostile.corpus): a file that is not UTF-8, a YAML alias
bomb, 10 000 levels of nesting, a FIFO, a directory, a file over the 4 MiB bound, an integer past
a double's range, a mass of 1e-300 kg, a COM a kilometre off, YAML that does not parse, and a list
where a mapping belongs."""
import os
import re
import subprocess
import sys

import pytest

from omnid import yamlfile
from omnid.config import ConfigError, load_payload, load_robot_config
from omnid.errors import OmnidError
from omnid.sim import plant_errors
from omnid.tools.hostile import corpus

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(scope="module")
def hostile(tmp_path_factory):
    return corpus(str(tmp_path_factory.mktemp("hostile")))  # (the package's own generator)


def _one_line(e):
    text = str(e)
    assert "\n" not in text and len(text) < 400, text
    return text


@pytest.mark.parametrize("loader", [load_payload, load_robot_config, plant_errors.load,
                                    yamlfile.read])
def test_every_loader_refuses_every_hostile_file_in_one_line(hostile, loader):
    for name, (path, says) in hostile.items():
        if loader is yamlfile.read and name in ("big_integer", "a_list", "tiny_mass", "far_com"):
            assert yamlfile.read(path) is not None  # (valid YAML: the schema's to refuse)
            continue
        with pytest.raises(OmnidError) as e:
            loader(path)
        text = _one_line(e.value)
        assert path in text, (name, text)
        if loader in (load_payload, yamlfile.read) or name not in (
                "big_integer", "a_list", "tiny_mass", "far_com"):
            assert says in text, (name, text)


def test_an_exponent_without_a_point_is_a_number_and_its_range_is_checked(tmp_path):
    """YAML 1.1 read ``mass: 1e308`` as text: "expected a number, got '1e308'" for what is a
    number.  The package's reader takes YAML 1.2's exponent floats; the range check then speaks."""
    text = open(os.path.join(ROOT, "config", "payloads", "pvc_pipes.yaml")).read()
    assert yamlfile.loads("a: 1e308\nb: -5E-3\nc: 12\nd: 1_0e2\ne: 1e\n", "t") == {
        "a": 1e308, "b": -0.005, "c": 12, "d": 1000.0, "e": "1e"}
    for value, says in (("1e308", "mass: expected within [0.01, 1000.0], got 1e+308"),
                        ("1e-300", "mass: expected within [0.01, 1000.0], got 1e-300")):
        bad = tmp_path / "exp.yaml"
        bad.write_text(re.sub(r"^mass:.*$", "mass: " + value, text, count=1, flags=re.M))
        with pytest.raises(ConfigError, match=re.escape(says)):
            load_payload(str(bad))
    good = tmp_path / "good.yaml"
    good.write_text(re.sub(r"^mass:.*$", "mass: 156e-1", text, count=1, flags=re.M))
    assert load_payload(str(good)).mass == pytest.approx(15.6)


def test_a_key_twice_is_refused_at_any_depth_naming_its_line():
    with pytest.raises(yamlfile.YamlFileError, match="f.yaml: line 4: key 'k' given twice"):
        yamlfile.loads("a:\n  b: [1, 2]\n  k: 1\n  k: 2\n", "f.yaml")
    assert yamlfile.loads("- {k: 1}\n- {k: 2}\n", "f.yaml") == [{"k": 1}, {"k": 2}]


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


def test_the_attack_on_every_cli_finds_no_traceback_hang_multi_line_error_or_silent_accept(
        tmp_path):
    """Issue 17's measure, re-run by ``omnid hostile``: every CLI on the corpus and on the worst
    case of every number, count, vector and folder argument (167 runs), each bounded."""
    from omnid.tools.hostile import attack
    result = attack(str(tmp_path), os.path.join(ROOT, "test", "data"), timeout=60.0)
    assert result["failures"] == [], result["failures"]
    assert result["runs"] >= 165
    answers = result["answers"]
    # each refusal names what it refused
    assert "--duration: expected seconds within (0, 3600]" in answers["sim --duration inf"]
    assert "--robot: expected a robot name" in answers["emulate --robot a path"]
    assert "--tolerance: expected a number within [0, 1]" in answers["replay --tolerance nan"]
    assert "--mass: expected kg within [0.01, 1000]" in answers["plot --mass 0"]
    assert "does not exist" in answers["plot --out a missing folder"]
    # ... in the words of the problem, its option named once
    assert "a directory, not a bag" in answers["replay folder"]
    assert "a directory, not a bag" in answers["report folder"]
    assert "key 'mass' given twice" in answers["sim --payload duplicate_key"]
    assert "cannot make the link there" in answers["emulate --dir a file"]
    assert "--robot-dir: " in answers["urdf --robot-dir a missing folder"]
    assert "no such directory" in answers["urdf --robot-dir a file"]
    assert "argument --rpy: expected angles within +-2 pi rad" in answers["shares --rpy 7"]
    assert "argument --rpy: expected 3 comma-separated finite" in answers["shares --rpy nan"]
    assert "argument --grasp: expected" in answers["manipulability --grasp nan"]
