"""The layers of docs/architecture.md hold: imports point down, tools can follow them,
sys.path is edited in one place, pyproject.toml declares the same import roots."""
import ast
import re
import tomllib

import layout


def test_every_import_points_down():
    assert layout.violations() == []


def _fake_tree(tmp_path, monkeypatch, files):
    for folder in layout.FOLDERS:
        (tmp_path / folder).mkdir()
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    monkeypatch.setattr(layout, "ROOT", tmp_path)


def test_the_check_can_fail(tmp_path, monkeypatch):
    """A model module importing an engine module, and a bare import of a package's module."""
    _fake_tree(tmp_path, monkeypatch, {"model/bad.py": "from fast_engine import kernel\n",
                                       "model/rundir.py": "",
                                       "fast_engine/kernel.py": "",
                                       "sweeps/grids.py": "import rundir\n"})
    assert layout.violations() == ["model/bad.py imports fast_engine/ (engines layer)",
                                   "sweeps/grids.py imports rundir by bare name "
                                   "(from model import rundir)"]


def test_import_names_are_unique():
    """Every bare module name and every root-level name (packages, root modules) is one file:
    with one import root per folder, a name seen twice would shadow the other."""
    seen = {}
    roots = [p for p in layout.ROOT.iterdir() if p.suffix == ".py" or (p / "__init__.py").is_file()]
    for path in roots + [p for f in layout.BARE for p in (layout.ROOT / f).glob("*.py")]:
        name = path.stem if path.suffix == ".py" else path.name
        assert name not in seen, f"{path} and {seen[name]}"
        seen[name] = path
    assert set(layout.PACKAGES) <= set(seen)


def _edits_sys_path(path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and node.attr == "path" and \
                isinstance(node.value, ast.Name) and node.value.id == "sys":
            return True
    return False


def test_only_layout_and_bootstrap_lines_touch_sys_path():
    """Library modules never edit sys.path; an entry script has exactly the bootstrap line."""
    bootstrap = re.compile(r"^sys\.path\.insert\(0, str\(.+\)\)  # bootstrap: layout\.py$", re.M)
    for folder in layout.FOLDERS:
        for path in (layout.ROOT / folder).rglob("*.py"):
            text = path.read_text()
            if not _edits_sys_path(path):
                continue
            lines = [ln for ln in text.splitlines() if "sys.path" in ln.split("#")[0]]
            assert len(lines) == 1 and bootstrap.match(lines[0]), f"{path}: {lines}"
            assert "import layout" in text


def test_pythonpath_is_the_root_then_the_bare_folders():
    parts = layout.pythonpath().split(":")
    assert parts == [str(layout.ROOT)] + [str(layout.ROOT / f) for f in layout.BARE]


def test_pyproject_declares_the_same_import_roots():
    """pyright (extraPaths) and pytest (pythonpath) resolve imports from pyproject.toml
    alone; it must say what layout.py says."""
    config = tomllib.loads((layout.ROOT / "pyproject.toml").read_text())["tool"]
    assert config["pyright"]["extraPaths"] == list(layout.BARE)
    assert config["pytest"]["ini_options"]["pythonpath"] == ["."] + list(layout.BARE)


def test_every_package_has_an_init():
    for folder in layout.PACKAGES:
        assert (layout.ROOT / folder / "__init__.py").is_file(), folder
