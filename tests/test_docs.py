"""The documentation says what the code does: layer counts, folders, the report's
sections, the registries it names, and every file path it mentions exists."""
import re
import subprocess

import pytest

import layout

DOCS = [layout.ROOT / "README.md"] + sorted((layout.ROOT / "docs").glob("*.md"))
NUMBERS = {"five": 5, "six": 6, "seven": 7, "eight": 8, "nine": 9}
# a path in backquotes, e.g. `model/rundir.py` or `docs/gui.md` (globs and placeholders aside)
PATH = re.compile(r"`((?:[\w.-]+/)+[\w.-]+\.(?:py|md|csv|json|png|toml|c|h|sh|txt))`")


def _text(path):
    return path.read_text(encoding="utf-8")


@pytest.mark.parametrize("doc", ["README.md", "docs/architecture.md"])
def test_layer_count_is_layouts(doc):
    text = _text(layout.ROOT / doc)
    said = {NUMBERS[w] for w in re.findall(r"\b(\w+) (?:one-way )?layers\b", text) if w in NUMBERS}
    assert said == {len(layout.LAYERS)}, f"{doc} says {said} layers, layout.py has " \
                                         f"{len(layout.LAYERS)}"


def test_architecture_draws_every_folder_in_layer_order():
    text = _text(layout.ROOT / "docs" / "architecture.md")
    diagram = text[text.index("```"):text.index("```", text.index("```") + 3)]
    rows = [line.split() for line in diagram.splitlines() if line.split()[:1] and
            line.split()[0] in {name for name, _ in layout.LAYERS}]
    assert [r[0] for r in rows] == [name for name, _ in reversed(layout.LAYERS)]
    for (name, folders), row in zip(reversed(layout.LAYERS), rows):
        assert [f.rstrip("/") for f in row[1:1 + len(folders)]] == list(folders), name


def test_report_sections_are_listed_in_order():
    from postprocess.report import build
    text = _text(layout.ROOT / "docs" / "report.md")
    listed = text[text.index("### The sections"):text.index("### The page check")]
    named = re.findall(r"\(`(\w+)\.py`\)", listed)
    assert named == [m.__name__.rsplit(".", 1)[1] for m in build.SECTIONS]


def test_readme_lists_every_engine():
    from model import engines
    text = _text(layout.ROOT / "README.md")
    for name in engines.ENGINES:
        assert f"`{name}`" in text or f"|{name}|" in text or f"{name}|" in text, name


def _ignored(rel):
    """True for a file git ignores: an output of a make target (e.g. results/theory-runs.csv)."""
    return subprocess.run(["git", "check-ignore", "-q", rel], cwd=layout.ROOT).returncode == 0


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: p.name)
def test_every_path_a_document_names_exists(doc):
    missing = []
    for rel in sorted(set(PATH.findall(_text(doc)))):
        if any(c in rel for c in "*<>{}") or rel.startswith(("runs/", "report/", "/", "~")):
            continue  # a pattern, or a file a command makes
        candidates = [layout.ROOT / rel, doc.parent / rel, layout.ROOT / "postprocess" / rel,
                      layout.ROOT / "postprocess" / "report" / rel]
        if not any(c.exists() for c in candidates) and not _ignored(rel):
            missing.append(rel)
    assert not missing, f"{doc.name} names files that do not exist: {missing}"
