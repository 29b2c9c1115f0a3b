"""Issue 20: the package's import graph keeps the README's layer order (omnid.tools.layers reads
the "Layers" list there: the order is written once).  Each check is shown failing on a made-up
package first, so a zero here means the graph, not a blind checker."""
import os

import pytest

from omnid.tools import layers as L

README = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "README.md")


@pytest.fixture(scope="module")
def got():
    return L.measure(README)


def test_every_module_is_in_a_listed_layer(got):
    assert got["unlisted"] == []
    assert len(got["layers"]) >= 10 and got["layers"][0] == ["errors", "yamlfile", "snapshot", "validate"]


def test_no_import_runs_upward(got):
    assert got["back_arrows"] == []


def test_no_module_imports_another_modules_private_name(got):
    assert got["private_imports"] == []


def test_the_packages_own_imports_are_at_the_top_unless_they_need_an_optional_dependency(got):
    assert got["function_level_imports"] == []


def _package(tmp_path, files):
    root = tmp_path / "omnid"
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    readme = tmp_path / "README.md"
    readme.write_text("# x\n\n### Layers\n\n1. `model`: low\n2. `control`: high\n"
                      "3. `__init__`, `sim`: top\n\n## next\n")
    return str(root), str(readme)


def test_the_checker_finds_an_upward_import_a_private_name_and_a_hidden_import(tmp_path):
    root, readme = _package(tmp_path, {
        "__init__.py": "",
        "model/__init__.py": "",
        "model/a.py": "from omnid.control.b import law\n",        # upward: model -> control
        "control/__init__.py": "",
        "control/b.py": "from omnid.model.c import _secret\n"      # a private name
                        "def law():\n    from omnid.model import c\n    return c\n",
        "model/c.py": "_secret = 1\n",
        "sim/__init__.py": "",
        "sim/d.py": "def run():\n    import rosbags\n",
        "sim/e.py": "import rosbags\n",
        "sim/f.py": "def g():\n    from omnid.sim import e\n    return e\n",  # optional: lazy ok
    })
    got = L.measure(readme, root)
    assert got["unlisted"] == []
    assert got["back_arrows"] == ["omnid.model.a:1 imports omnid.control.b (layer 2 above 1)"]
    assert got["private_imports"] == ["omnid.control.b:1 imports omnid.model.c._secret"]
    assert got["function_level_imports"] == [
        "omnid.control.b:3 imports omnid.model.c inside a function"]


def test_a_readme_without_the_list_is_an_error(tmp_path):
    p = tmp_path / "README.md"
    p.write_text("# nothing here\n")
    with pytest.raises(ValueError, match="Layers"):
        L.read_layers(str(p))


def missing_attributes(files, package="omnid"):
    """Each ``alias.name`` read in ``files`` where alias is one of ``package``'s modules (bound by
    ``from package... import module`` or ``import package.x as alias``) that has no ``name``:
    "file:line alias.name".  A moved function leaves such a call behind, and neither pyflakes
    nor the import graph sees it (sim_node called scenarios.setup_team after the move)."""
    import ast
    import importlib
    bad = []
    for path in files:
        tree = ast.parse(open(path, encoding="utf-8").read(), path)
        alias = {}
        for n in ast.walk(tree):
            names = []
            if isinstance(n, ast.ImportFrom) and n.level == 0 and n.module and (
                    n.module == package or n.module.startswith(package + ".")):
                names = [(a.asname or a.name, n.module + "." + a.name) for a in n.names]
            elif isinstance(n, ast.Import):
                names = [(a.asname, a.name) for a in n.names
                         if a.asname and a.name.startswith(package + ".")]
            for bound, full in names:
                try:
                    alias[bound] = importlib.import_module(full)
                except ImportError:  # a name, not a module (or an optional dependency's)
                    pass
        bad.extend("%s:%d %s.%s" % (os.path.relpath(path), n.lineno, n.value.id, n.attr)
                   for n in ast.walk(tree)
                   if isinstance(n, ast.Attribute) and isinstance(n.value, ast.Name)
                   and n.value.id in alias and not hasattr(alias[n.value.id], n.attr))
    return sorted(bad)


def test_every_attribute_read_from_one_of_the_packages_modules_exists():
    """The nodes' files included: they are read, not imported (a module that needs the built
    workspace's messages is left out of the names checked, where it cannot be imported)."""
    files = sorted(L.modules().values())  # the layer check's own list of the package's files
    assert len(files) > 100 and any(f.endswith(os.path.join("nodes", "sim_node.py"))
                                    for f in files)
    assert missing_attributes(files) == []


def test_the_attribute_check_finds_a_call_left_behind_by_a_move(tmp_path, monkeypatch):
    pkg = tmp_path / "movedpkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "common.py").write_text("def setup_team():\n    return 1\n")
    (pkg / "node.py").write_text("from movedpkg import common\n"
                                 "import movedpkg.common as c2\n\n"
                                 "def run():\n    common.setup_team()\n"
                                 "    return common.setup(), c2.gone\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    got = missing_attributes([str(pkg / "node.py")], package="movedpkg")
    assert [g.split(" ", 1)[1] for g in got] == ["c2.gone", "common.setup"]
