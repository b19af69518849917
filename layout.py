"""Where the project's code lives: the one place that knows the folders.

The folders are listed once, in layer order; a module may import from its
own layer and the layers before it, never after (docs/architecture.md).
Importing this module puts the folders on sys.path. It is the only module
that edits sys.path; every entry script starts with one bootstrap line that
makes this file importable:

    import sys, pathlib; sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1])); import layout  # noqa: E401,E702

    /usr/bin/python3 layout.py --pythonpath   # the folders as a PYTHONPATH (Dask workers, tools)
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
    ("engines", ("fast-engine", "liggghts")),
    ("yade", ("yade-scripts",)),
    ("sweeps", ("sweeps",)),
    ("analysis", ("postprocess",)),
    ("tools", ("bench",)),
)
FOLDERS = tuple(f for _, folders in LAYERS for f in folders)
# the code that computes a run's numbers and files: a change anywhere in these
# folders makes every run new (provenance.code_hash), so sweeps never reuse stale runs
RUN_CODE = ("contact-laws", "model", "fast-engine", "liggghts", "yade-scripts")
RUNS = ROOT / "runs"          # default home of run directories
RESULTS = ROOT / "results"    # committed tables


def activate():
    """Put every folder on sys.path (idempotent). Called on import."""
    for folder in reversed(FOLDERS):
        path = str(ROOT / folder)
        if path not in sys.path:
            sys.path.insert(0, path)


def pythonpath():
    """The folders as a PYTHONPATH string, lowest layer first, plus the root."""
    return os.pathsep.join([str(ROOT)] + [str(ROOT / f) for f in FOLDERS])


def layer_of(folder):
    """Index of `folder`'s layer (None for tests and other folders)."""
    for i, (_, folders) in enumerate(LAYERS):
        if folder in folders:
            return i
    return None


def module_folders():
    """{module name: folder} of every module and package in the layer folders."""
    found = {}
    for folder in FOLDERS:
        for path in sorted((ROOT / folder).iterdir()):
            if path.suffix == ".py":
                found[path.stem] = folder
            elif (path / "__init__.py").is_file():
                found[path.name] = folder
    return found


def imports(path):
    """Top-level module names imported anywhere in the file `path` (any depth)."""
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


def violations():
    """Imports that point to a later layer, or between folders of the same layer."""
    bad = []
    for (src, dst), files in sorted(edges().items()):
        if layer_of(dst) >= layer_of(src):
            bad += [f"{f} imports {dst}/ ({LAYERS[layer_of(dst)][0]} layer)" for f in files]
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
    group.add_argument("--pythonpath", action="store_true", help="print the folders as PYTHONPATH")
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
