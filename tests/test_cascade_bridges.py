"""A user's own YADE script: `from cascade_bridges import ...` never shadows the user's
modules (layout.isolated_import), the engine still computes the right force, and the
engine's import closure has no function-level imports of project modules."""
import ast
import json
import math
import shutil

import pytest

import capillary
import layout
from conftest import CHECKS, RESULT_MARK, ROOT, run_cmd

def _modules_of_cascade():
    tree = ast.parse((ROOT / "cascade_bridges.py").read_text())
    for node in tree.body:
        if isinstance(node, ast.Assign) and getattr(node.targets[0], "id", "") == "MODULES":
            return list(ast.literal_eval(node.value))
    raise AssertionError("cascade_bridges.py has no MODULES")


def _source(name, root=ROOT):
    """The file of project module `name` (dotted), or None for a module not of the project."""
    top = name.split(".")[0]
    folder = layout.module_folders().get(top)
    if folder is None:
        return None
    if folder in layout.BARE:
        return root / folder / f"{top}.py"
    path = root.joinpath(*name.split("."))
    return path / "__init__.py" if path.is_dir() else path.with_suffix(".py")


def _imported(node, package):
    """Dotted names an import statement can load (relative ones resolved in `package`)."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    if isinstance(node, ast.ImportFrom):
        base = node.module or ""
        if node.level:
            pkg = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
            base = pkg + ("." + base if base else "")
        return [base] + [f"{base}.{a.name}" for a in node.names]
    return []


def lazy_imports(roots, source=_source, project=None):
    """{module: [(function, imported name)]} of project imports inside functions, over the
    closure of the module-level imports of `roots` (project: the project's top-level
    names, default layout.top_level_names())."""
    project = layout.top_level_names() if project is None else project
    seen, todo, found = set(), list(roots), {}
    while todo:
        name = todo.pop()
        path = source(name)
        if name in seen or path is None or not path.is_file():
            continue
        seen.add(name)
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        tree = ast.parse(path.read_text())
        for node in tree.body:
            todo += [n for n in _imported(node, package) if n.split(".")[0] in project]
        for fn in ast.walk(tree):
            if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
                for node in ast.walk(fn):
                    hits = [n for n in _imported(node, package) if n.split(".")[0] in project]
                    if hits:
                        found.setdefault(name, []).append((getattr(fn, "name", "lambda"),
                                                           hits[0]))
    return found, seen


def test_the_engines_closure_imports_nothing_lazily():
    found, seen = lazy_imports(_modules_of_cascade())
    assert {"capillary_bridges", "capillary", "monitor", "young_laplace", "model.chain_rules",
            "scene_record", "model.paraview"} <= seen
    assert found == {}, f"function-level imports of project modules: {found}"


def test_the_lazy_import_check_can_fail(tmp_path):
    (tmp_path / "a.py").write_text("import b\n")
    (tmp_path / "b.py").write_text("def f():\n    import scene\n    return scene\n")
    found, _ = lazy_imports(["a"], source=lambda n: tmp_path / f"{n}.py"
                            if n in ("a", "b") else None, project={"a", "b", "scene"})
    assert found == {"b": [("f", "scene")]}


def test_every_name_the_project_provides_is_known():
    names = layout.top_level_names()
    assert {"scene", "monitor", "errors", "capillary", "model", "layout", "make_entry",
            "cascade_bridges", "scene_record"} <= names
    assert "tests" not in names


def _decoy_folder(tmp_path):
    """A user's folder: a decoy module for every project name, and the user's script."""
    user = tmp_path / "my project"
    user.mkdir()
    names = sorted(layout.top_level_names() - {"cascade_bridges"})
    for name in names:
        (user / f"{name}.py").write_text(f'DECOY = "{name}"\n')
    (user / "decoy_names.json").write_text(json.dumps(names))
    shutil.copy(CHECKS / "user_scene.py", user / "user_scene.py")
    return user, names


@pytest.mark.yade
def test_a_users_script_gets_its_own_modules_and_a_working_engine(tmp_path):
    user, names = _decoy_folder(tmp_path)
    proc = run_cmd(["yade", "-n", "-x", str(user / "user_scene.py"), str(ROOT),
                    str(tmp_path / "out")], timeout=300, cwd=tmp_path)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith(RESULT_MARK)]
    assert proc.returncode == 0 and lines, proc.stdout[-3000:] + proc.stderr[-3000:]
    res = json.loads(lines[0][len(RESULT_MARK):])
    # every name resolves to the user's file, also the one imported before the engine
    assert res["seen"] == {**{n: n for n in names}, "scene (first import)": "scene"}
    assert res["modules_left"] == []
    # the user's sys.path order is kept, the project's roots are appended once each
    roots = [str(p) for p in layout.import_roots()]
    assert res["path_after"] == res["path_before"] + roots
    # the engine: the Bagheri force at the gap, and it is what YADE got
    two = res["two"]
    (gap,), (force,) = two["gap"], two["force"]
    expected = float(capillary.bagheri_force(gap, two["V"], two["R"],
                                             math.radians(two["theta_deg"]), two["gamma"]))
    assert abs(gap - 2e-5) < 1e-15
    assert force == pytest.approx(expected, rel=1e-14, abs=0)
    assert two["fx0"] == pytest.approx(force, rel=1e-14)
    # the facet-box bed: bridges, clusters and ParaView files (read in test_paraview.py)
    assert res["facets"] == 10 and res["spheres"] == 18
    assert res["bridges_now"] > 0 and res["stats_steps"] == [0, 20, 40]
    assert res["history_bridges"][-1] == res["stats_bridges"][-1] == res["bridges_now"]
    assert len(set(res["clusters"])) < res["spheres"]
    assert (tmp_path / "out" / "vtk" / "spheres.pvd").is_file()
    assert (tmp_path / "out" / "vtk" / "bridges-000000040.vtp").is_file()
