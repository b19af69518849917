"""Where the project's code lives: the one place that knows the folders.

The folders are listed once, in layer order; a module may import from its
own layer and the layers before it, never after (docs/architecture.md).
The repository root is the import root: the folders that can be packages
are (`from model import rundir`, relative imports inside a package); the two
whose names the design fixes with a hyphen (contact-laws/, yade-scripts/)
cannot be, and their modules are imported by bare name (`import capillary`).
pyproject.toml declares the same paths for tools (pyright, pytest);
tests/test_layout.py keeps it equal to this file.

Importing this module puts the root and the bare folders on sys.path. It is
the only module that edits sys.path; every entry script starts with one
bootstrap line that makes this file importable:

    import sys, pathlib; sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1])); import layout  # noqa: E401,E702

    /usr/bin/python3 layout.py --pythonpath   # the import roots as a PYTHONPATH (Dask workers, tools)
    /usr/bin/python3 layout.py --graph        # the folder-level import graph (Graphviz dot)
    /usr/bin/python3 layout.py --check        # exit 1 if an import points up the layers
"""
import ast
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent

# (layer, folders), lowest first. Folders of one layer do not import each other.
LAYERS = (
    ("laws", ("contact-laws",)),
    ("model", ("model",)),
    ("engines", ("fast_engine", "liggghts")),
    ("yade", ("yade-scripts",)),
    ("sweeps", ("sweeps",)),
    ("analysis", ("postprocess",)),
    ("tools", ("bench",)),
)
FOLDERS = tuple(f for _, folders in LAYERS for f in folders)
# folders whose modules are imported by bare name (a hyphen: they cannot be packages)
BARE = ("contact-laws", "yade-scripts")
PACKAGES = tuple(f for f in FOLDERS if f not in BARE)
# the code that computes a run's numbers and files: a change anywhere in these
# folders makes every run new (provenance.code_hash), so sweeps never reuse stale runs
RUN_CODE = ("contact-laws", "model", "fast_engine", "liggghts", "yade-scripts")
RUNS = ROOT / "runs"          # default home of run directories
RESULTS = ROOT / "results"    # committed tables


def import_roots():
    """The directories imports are resolved from: the root, then the bare folders."""
    return [ROOT] + [ROOT / f for f in BARE]


def activate():
    """Put the import roots first on sys.path (idempotent), and drop a package folder
    that Python put there because a script inside it was run by its path (its modules
    are imported through the package, never by bare name). Called on import."""
    inside = {str(ROOT / f) for f in PACKAGES}
    sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) not in inside]
    for path in reversed([str(p) for p in import_roots()]):
        if path in sys.path:
            sys.path.remove(path)
        sys.path.insert(0, path)


def pythonpath():
    """The import roots as a PYTHONPATH string."""
    return os.pathsep.join(str(p) for p in import_roots())


def top_level_names():
    """Every top-level import name the import roots provide: the modules of the bare
    folders, the packages and the modules at the root (layout, make_entry, ...)."""
    names = set(module_folders())
    names.update(p.stem for p in ROOT.glob("*.py"))
    return names


def _ours(module):
    """True if `module` was loaded from this checkout."""
    where = getattr(module, "__file__", None) or ""
    paths = list(getattr(module, "__path__", None) or ()) + ([where] if where else [])
    root = str(ROOT) + os.sep
    return any(os.path.abspath(p).startswith(root) for p in paths)


def isolated_import(names, user_path, keep=(), held=None):
    """Import the modules `names` (and what they import) with the project's import roots
    first on sys.path, then give the importing program its own names back; returns the
    modules, in the order of `names`. For a user's script (cascade_bridges.py):

    * `user_path`: sys.path as the user had it; afterwards sys.path is that list, in
      that order, with the import roots appended at its end (once each);
    * a module of one of the project's names (top_level_names()) that the user had
      imported from elsewhere (their own scene.py) is set aside during the import and
      put back after it; `held`: more such modules the caller already set aside;
    * the project's modules under those names (and their submodules) are removed from
      sys.modules afterwards, except `keep` (e.g. "cascade_bridges"), so a later
      `import scene` resolves to the user's file. The imported modules keep their
      references to each other, so they work as imported: which is why nothing they
      import may be imported lazily inside a function (tests/test_cascade_bridges.py).
    """
    import importlib
    project = top_level_names()
    stash = dict(held or {})
    for key in list(sys.modules):
        if key.split(".")[0] in project and not _ours(sys.modules[key]):
            stash[key] = sys.modules.pop(key)
    try:
        activate()
        modules = [importlib.import_module(name) for name in names]
    finally:
        roots = [str(p) for p in import_roots()]
        inside = {os.path.abspath(r) for r in roots + [str(ROOT / f) for f in PACKAGES]}
        sys.path[:] = [p for p in user_path if os.path.abspath(p or os.curdir) not in inside] \
            + roots
        for key in list(sys.modules):
            if key.split(".")[0] in project and key.split(".")[0] not in keep \
                    and _ours(sys.modules[key]):
                del sys.modules[key]
        sys.modules.update(stash)
    return modules


def layer_of(folder):
    """Index of `folder`'s layer (None for tests and other folders)."""
    for i, (_, folders) in enumerate(LAYERS):
        if folder in folders:
            return i
    return None


def module_folders():
    """{top-level import name: folder}: the modules of the bare folders, the packages."""
    found = {f: f for f in PACKAGES}
    for folder in BARE:
        for path in sorted((ROOT / folder).iterdir()):
            if path.suffix == ".py":
                found[path.stem] = folder
    return found


def imports(path):
    """Top-level names imported anywhere in the file `path` (any depth; relative
    imports stay inside the file's package and are left out)."""
    tree = ast.parse(Path(path).read_text(), str(path))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


def edges():
    """{(from folder, to folder): [importing files]} between different folders."""
    owner = module_folders()
    out = {}
    for folder in FOLDERS:
        for path in sorted((ROOT / folder).rglob("*.py")):
            for name in imports(path):
                target = owner.get(name)
                if target is not None and target != folder:
                    out.setdefault((folder, target), []).append(str(path.relative_to(ROOT)))
    return out


def package_modules():
    """{module name: package} of the modules inside the packages (never bare names)."""
    return {p.stem: folder for folder in PACKAGES for p in sorted((ROOT / folder).glob("*.py"))
            if p.stem != "__init__"}


def violations():
    """Imports that point to a later layer, or between folders of the same layer, and
    bare imports of a package's module (tools resolve `from model import rundir`)."""
    bad = []
    for (src, dst), files in sorted(edges().items()):
        if layer_of(dst) >= layer_of(src):
            bad += [f"{f} imports {dst}/ ({LAYERS[layer_of(dst)][0]} layer)" for f in files]
    inside, owner = package_modules(), module_folders()
    for folder in FOLDERS:
        for path in sorted((ROOT / folder).rglob("*.py")):
            for name in sorted(imports(path) & (set(inside) - set(owner))):
                bad.append(f"{path.relative_to(ROOT)} imports {name} by bare name "
                           f"(from {inside[name]} import {name})")
    return bad


def _dot():
    lines = ["digraph layers {", "  rankdir=BT; node [shape=box];"]
    for i, (name, folders) in enumerate(LAYERS):
        lines.append(f"  subgraph cluster_{i} {{ label=\"{name}\"; "
                     + " ".join(f'"{f}";' for f in folders) + " }")
    for (src, dst), files in sorted(edges().items()):
        lines.append(f'  "{src}" -> "{dst}" [label="{len(files)}"];')
    return "\n".join(lines + ["}"])


activate()

if __name__ == "__main__":
    import argparse
    ap = argparse.ArgumentParser(prog="layout.py", description=__doc__.split("\n\n")[0])
    group = ap.add_mutually_exclusive_group(required=True)
    group.add_argument("--pythonpath", action="store_true", help="print the import roots as PYTHONPATH")
    group.add_argument("--graph", action="store_true", help="print the import graph (dot)")
    group.add_argument("--check", action="store_true",
                       help="list imports that point up the layers; exit 1 if any")
    args = ap.parse_args()
    if args.pythonpath:
        print(pythonpath())
    elif args.graph:
        print(_dot())
    else:
        bad = violations()
        print("\n".join(bad) if bad else "layers: every import points down")
        sys.exit(1 if bad else 0)
