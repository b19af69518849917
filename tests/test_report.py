"""postprocess/make_report.py: the report builds in CI from the tiny grids, and it is traceable.

One tiny report is built (module fixture, --tiny, temporary runs root and
output; about half a minute), then checked: every section present in both
renderings, every image exists and is non-empty (and in the HTML every img
src is a data: URI), every number of claims.json recomputed from its CSV
source and every verdict from its tests, a few numbers recomputed by hand
with pandas (independently of report.sources), and the page loaded in
headless Chromium (no console errors, not blank).
"""
import base64
import html
import json
import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from conftest import PY, ROOT, run_cmd

from postprocess import page_check as check
from postprocess.report import build, claims, sources

SCRIPT = str(ROOT / "postprocess" / "make_report.py")
CHECK = str(ROOT / "postprocess" / "check_report.py")
SECTIONS = [("claims", "1. Paper claims, checked"), ("models", "2. Capillary model comparison"),
            ("native", "3. Plain YADE, configured"),
            ("yade-laws", "4. The chain on YADE's own laws"),
            ("liggghts", "5. The chain on LIGGGHTS 3.8.0"), ("contact", "6. Contact"),
            ("theory", "7. Front velocity: theory and the long-chain limit"),
            ("engines", "Appendix A. Engines"), ("numerics", "Appendix B. Numerics"),
            ("appendix", "Appendix C. Every number of the claims"),
            ("provenance", "Appendix D. Parameters, command line and provenance")]
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """A tiny report in tmp: (report dir, runs root, CompletedProcess)."""
    base = tmp_path_factory.mktemp("report")
    out, root = base / "report", base / "runs"
    proc = run_cmd([PY, SCRIPT, "--tiny", "--out", str(out), "--root", str(root),
                    "--jobs", "1"], timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-5000:]
    return out, root, proc


def _claims(out):
    return json.loads((out / "claims.json").read_text())


def test_outputs_exist_and_no_leftovers(tiny):
    out, root, _ = tiny
    for name in ("index.html", "report.md", "claims.json", "data/paper.csv"):
        assert (out / name).stat().st_size > 0, name
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".report")], \
        "staging directory left behind"
    assert not [p for p in out.iterdir() if p.name.startswith(".") and p.name != ".report-dir"]


def test_every_section_present(tiny):
    out, _, _ = tiny
    page = (out / "index.html").read_text()
    md = (out / "report.md").read_text()
    for sid, title in SECTIONS:
        assert f'<section id="{sid}">' in page, sid
        assert re.search(rf"<h2>{re.escape(html.escape(title))}", page), title
        assert re.search(rf"^## {re.escape(title)}", md, re.M), title
    assert "TINY CI MODE" in page and "TINY CI MODE" in md
    assert re.findall(r'<section id="([^"]+)">', page) == [sid for sid, _ in SECTIONS]


def test_sections_share_one_interface():
    """The builder iterates one ordered list of modules, each with build(ctx) -> Section."""
    import inspect
    names = [m.__name__.rsplit(".", 1)[-1] for m in build.SECTIONS]
    assert names == ["paper", "models", "native", "yade_laws", "liggghts", "contact", "theory",
                     "engines", "numerics", "appendix", "provenance"]
    for module in build.SECTIONS:
        assert list(inspect.signature(module.build).parameters) == ["ctx"], module.__name__


def test_images_embedded_and_present(tiny):
    out, _, _ = tiny
    page = (out / "index.html").read_text()
    srcs = re.findall(r'<img\s[^>]*src="([^"]*)"', page)
    assert len(srcs) >= 10
    for src in srcs:
        assert src.startswith("data:image/png;base64,"), src[:60]
        data = base64.b64decode(src.split(",", 1)[1])
        assert data.startswith(PNG) and len(data) > 5000
    assert not re.search(r'(href|src)="https?:', page), "external resource in the page"
    assert "<script" not in page and "<link" not in page
    md = (out / "report.md").read_text()
    refs = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert len(refs) == len(srcs)
    for ref in refs:
        f = out / ref
        assert f.is_file() and f.stat().st_size > 5000 and f.read_bytes().startswith(PNG), ref


def _same(a, b):
    if a is None or b is None or (isinstance(b, float) and math.isnan(b)):
        return (a is None or (isinstance(a, float) and math.isnan(a))) and \
            (b is None or (isinstance(b, float) and math.isnan(b)))
    return math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-15)


def _recompute(block, out):
    values = {}
    for q in block["numbers"]:
        v = sources.evaluate(q["source"], out, values)
        values[q["id"]] = v
        assert _same(q["value"], v), (q["id"], q["value"], v)
        if "derived" not in q["source"]:
            assert (out / q["source"]["file"]).is_file()
            assert q["source"]["column"] in pd.read_csv(out / q["source"]["file"], nrows=0)
    tests = []
    for t in block["tests"]:
        test = claims.Test(t["text"], t["number"], t["op"], t["threshold"])
        test.check(values)
        assert test.passed == t["passed"], t
        tests.append(test)
    assert claims.verdict(tests) == block["verdict"]
    return values


def test_movie_embedded(tiny):
    """The movie of the cascade is in the page (an MP4 data URI) and linked from the Markdown."""
    import shutil
    if not shutil.which("ffmpeg"):
        pytest.skip("ffmpeg is not installed: no movie")
    out, _, _ = tiny
    page = (out / "index.html").read_text()
    assert page.count('<video controls') == 1 and 'src="data:video/mp4;base64,AAAA' in page
    assert "(movie_n32_a1.5.mp4)" in (out / "report.md").read_text() or \
        re.search(r"\(movie_n\d+_a[\d.]+\.mp4\)", (out / "report.md").read_text())


def test_every_claim_number_recomputed_from_its_csv(tiny):
    out, _, _ = tiny
    doc = _claims(out)
    assert [c["id"] for c in doc["claims"]] == ["C1", "C2", "C3", "C4", "C5"]
    for c in doc["claims"]:
        assert c["numbers"] and c["tests"] and c["figure"]
        assert c["verdict"] in ("holds", "partly", "does not hold", "not testable")
        _recompute(c, out)
    assert len(doc["robustness"]) >= 6
    for r in doc["robustness"]:
        _recompute(r, out)
    assert doc["long_chain"]
    for r in doc["long_chain"]:
        _recompute(r, out)
    for key in ("sensitivity", "end_rule", "dissipation"):
        assert doc[key], key
        for r in doc[key]:
            _recompute(r, out)


def test_sensitivity_variants(tiny):
    """Each threshold variant recomputed: same numbers as the claim, its own threshold."""
    out, _, _ = tiny
    doc = _claims(out)
    ids = [c["id"] for c in doc["sensitivity"]]
    assert ids == ["C1[α≤1.12]", "C1[α≤1.15]", "C2[R²≥0.9]", "C2[R²≥0.95]", "C2[R²≥0.99]",
                   "C4[tol=0.03]", "C4[tol=0.05]", "C4[tol=0.08]"]
    main = {c["id"]: c for c in doc["claims"]}
    by = {c["id"]: c for c in doc["sensitivity"]}
    assert by["C2[R²≥0.95]"]["verdict"] == main["C2"]["verdict"]
    assert by["C4[tol=0.03]"]["verdict"] == main["C4"]["verdict"]
    assert by["C1[α≤1.15]"]["verdict"] == main["C1"]["verdict"]
    r2 = next(q["value"] for q in main["C2"]["numbers"] if q["id"] == "C2.r2")
    for t in (0.9, 0.95, 0.99):
        test = next(x for x in by[f"C2[R²≥{t:g}]"]["tests"] if x["number"] == "C2.r2")
        assert test["threshold"] == t and test["passed"] == (r2 >= t)
    off = next(q["value"] for q in main["C4"]["numbers"] if q["id"] == "C4.offset")
    for t in (0.03, 0.05, 0.08):
        test = next(x for x in by[f"C4[tol={t:g}]"]["tests"] if x["number"] == "C4.offset")
        assert test["passed"] == (off <= t)


def test_end_rule_table(tiny):
    """data/end_rules.csv: settled runs at n = 32, paper-rule fragments as the study's."""
    out, _, _ = tiny
    df = pd.read_csv(out / "data" / "end_rules.csv")
    assert (df["n"] == 32).all() and (df["ended_by"] == "settled").all()
    assert (df["paper_rule_as_study"] == 1).all()
    changed = df["paper_fragment_lengths"] != df["settled_fragment_lengths"]
    assert (changed.astype(int) == df["changed"]).all()
    same = df[df["changed"] == 0]
    assert (same["paper_first_fragment_length"] == same["settled_first_fragment_length"]).all()
    page = (out / "index.html").read_text()
    assert "the paper&#x27;s rule" in page or "the paper's rule" in page


def test_summary_is_prose(tiny):
    out, _, _ = tiny
    md = (out / "report.md").read_text()
    head = md.split("\n## ")[0]
    assert "**In short.**" in head and "includegraphics" in head and "3.218" in head
    assert "leapfrog" in head and "24 significant bits" in head
    assert not re.search(r"\bC\d\.\w+", head), "test ids in the summary"
    assert "(1)–(3)" not in head


def test_restitution_conventions():
    from postprocess.report import contact
    num = contact.numbers()
    assert num["e_paper_A"] == pytest.approx(0.441, abs=1e-3)
    assert num["e_unclipped"] == pytest.approx(0.391, abs=1e-3)
    assert num["A_for_0.3"] == pytest.approx(4.15e-9, rel=1e-2)


def test_provenance_says_dirty_or_clean(tiny):
    out, _, _ = tiny
    md = (out / "report.md").read_text()
    assert "Working tree: **clean**" in md or "Working tree: **dirty**" in md


def test_claim_numbers_shown_on_the_page(tiny):
    out, _, _ = tiny
    page = (out / "index.html").read_text()
    for c in _claims(out)["claims"]:
        assert f"<strong>{c['verdict']}</strong>" in page
        for q in c["numbers"]:
            assert f"[{q['id']}]" in page, q["id"]


def test_some_numbers_by_hand(tiny):
    """Independent of report.sources: plain pandas on data/paper.csv."""
    out, _, _ = tiny
    vals = {q["id"]: q["value"] for c in _claims(out)["claims"] for q in c["numbers"]}
    df = pd.read_csv(out / "data" / "paper.csv")
    low = df[df["alpha_requested"] <= 1.15]
    assert vals["C1.nondimer"] == int((low["first_fragment_length"] != 2).sum())
    assert vals["C1.bf_max"] == pytest.approx(low["broken_fraction"].max())
    d = df[(df["n"] == 32) & (df["alpha_requested"] <= 2)]
    col = "front_velocity_eps_1e-16"
    assert vals["C4.vmin"] == pytest.approx(d[col].min())
    assert vals["C4.alpha_min"] == pytest.approx(d.loc[d[col].idxmin(), "alpha"])
    sel = df[df["first_fragment_length"] <= 0.5 * (df["n"] - 1)]
    per = sel.groupby("alpha_requested").agg(alpha=("alpha", "median"),
                                             L1=("first_fragment_length", "median"))
    b, _ = np.polyfit(per["alpha"], np.log(per["L1"]), 1)
    assert vals["C2.b"] == pytest.approx(b)
    assert vals["C2.points"] == len(per)


def test_data_rows_are_the_studies_rows(tiny):
    """data/<study>.csv are rows of the study's aggregate (results of the tiny sweep)."""
    out, root, _ = tiny
    results = root.parent / f"{root.name}-results"
    data = pd.read_csv(out / "data" / "paper.csv")
    full = pd.read_csv(results / "paper-tiny.csv")
    assert set(data["run"]) <= set(full["run"]) and len(data) == 18
    for run in data["run"]:
        assert (root / "paper-tiny" / run / "summary.json").is_file()


def test_page_in_headless_chromium(tiny):
    import shutil
    if not shutil.which("chromium") and not Path("/usr/bin/chromium").exists():
        pytest.skip("chromium is not installed")
    out, _, _ = tiny
    res = check.check_page(out / "index.html", out / "screenshot.png", timeout=90)
    assert res["ok"], res["problems"]
    assert res["images"] >= 10 and len(res["sections"]) == len(SECTIONS)
    assert res["screenshot_nonwhite"] > check.MIN_NONWHITE
    proc = run_cmd([PY, CHECK, "--page", str(out / "index.html"), "--screenshot",
                    str(out / "screenshot.png")], timeout=120)
    assert proc.returncode == 0 and "OK" in proc.stdout, proc.stdout + proc.stderr


def test_check_catches_a_bad_page(tmp_path):
    import shutil
    if not shutil.which("chromium") and not Path("/usr/bin/chromium").exists():
        pytest.skip("chromium is not installed")
    page = tmp_path / "bad.html"
    page.write_text('<!DOCTYPE html><html><body><img src="missing.png" alt="m">'
                    '<script>undefinedFunction();</script></body></html>')
    res = check.check_page(page, None, timeout=90)
    text = "\n".join(res["problems"])
    assert not res["ok"]
    assert "Uncaught" in text and "not a data: URI" in text and "blank" in text


def test_help_and_refusal(tmp_path):
    for script in (SCRIPT, CHECK):
        proc = run_cmd([PY, script, "--help"], timeout=60)
        assert proc.returncode == 0 and "usage" in proc.stdout
    other = tmp_path / "not-a-report"
    other.mkdir()
    (other / "keep.txt").write_text("mine")
    proc = run_cmd([PY, SCRIPT, "--tiny", "--out", str(other)], timeout=60)
    assert proc.returncode != 0 and "not a report directory" in proc.stderr
    assert (other / "keep.txt").read_text() == "mine"


def test_sources_aggregations():
    """report.sources on a small table: every aggregation and derived operation."""
    import tempfile
    df = pd.DataFrame({"n": [16, 16, 32, 32], "alpha": [1.0, 2.0, 1.0, 2.0],
                       "L": [2, 8, 2, 8], "v": [5.0, 3.0, 4.0, 6.0]})
    with tempfile.TemporaryDirectory() as d:
        df.to_csv(Path(d) / "t.csv", index=False)
        ev = lambda **s: sources.evaluate(dict(file="t.csv", **s), d)  # noqa: E731
        assert ev(column="v", agg="min") == 3.0
        assert ev(column="v", agg="max", query="n == 16") == 5.0
        assert ev(column="v", agg="count", query="alpha > 1") == 2
        assert ev(column="v", agg="argmin", **{"return": "n"}) == 16
        assert ev(column="L", agg="all_equal", group_by="alpha") == 1.0
        assert ev(column="v", agg="all_equal", group_by="alpha") == 0.0
        assert ev(column="L", agg="expfit_b", x="alpha") == pytest.approx(math.log(4))
        assert ev(column="L", agg="expfit_r2", x="alpha") == pytest.approx(1.0)
        with pytest.raises(sources.SourceError):
            ev(column="v", agg="first")
        vals = {"a": 2.0, "b": 8.0}
        assert sources.derive({"derived": "ratio", "of": ["b", "a"]}, vals) == 4.0
        assert sources.derive({"derived": "absdiff", "of": ["a"], "const": 2.5}, vals) == 0.5
        assert sources.derive({"derived": "abslogratio", "of": ["a", "b"]}, vals) == \
            pytest.approx(math.log(4))
