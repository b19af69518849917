"""The layers of docs/architecture.md hold: imports point down, sys.path is edited in one place."""
import ast
import re

import layout


def test_every_import_points_down():
    assert layout.violations() == []


def test_the_check_can_fail(tmp_path, monkeypatch):
    """A model module importing an engine module is reported."""
    fake = tmp_path / "model"
    fake.mkdir()
    (fake / "bad.py").write_text("import kernel\n")
    (tmp_path / "fast-engine").mkdir()
    (tmp_path / "fast-engine" / "kernel.py").write_text("")
    for folder in layout.FOLDERS:
        (tmp_path / folder).mkdir(exist_ok=True)
    monkeypatch.setattr(layout, "ROOT", tmp_path)
    assert layout.violations() == ["model/bad.py imports fast-engine/ (engines layer)"]


def test_module_names_are_unique_across_folders():
    seen = {}
    for folder in layout.FOLDERS:
        for path in (layout.ROOT / folder).glob("*.py"):
            assert path.stem not in seen, f"{path} and {seen[path.stem]}"
            seen[path.stem] = path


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


def test_pythonpath_lists_every_folder_once():
    parts = layout.pythonpath().split(":")
    assert parts[0] == str(layout.ROOT)
    assert parts[1:] == [str(layout.ROOT / f) for f in layout.FOLDERS]
