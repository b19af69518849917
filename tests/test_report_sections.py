"""The report sections 3b (the chain on YADE's own laws) and 3c (the chain on LIGGGHTS).

Both are built once (module fixture) on their tiny grids with a Context in tiny
mode (a temporary runs root and report directory; real YADE and LIGGGHTS runs,
about half a minute on two cores), then checked: the section interface, the
tables and their columns, the CSV files the sections write, every number of
data/<section>-numbers.csv recomputed from its source, every number of the
text found in the section's CSV files, and a few numbers recomputed by hand
from the run directories.
"""
import inspect
import json
import math
import re
import shutil
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import layout

from postprocess.report import document, liggghts, sources, yade_capillarity, yade_laws
from postprocess.report.context import Context

HAVE_YADE = shutil.which("yade") is not None
HAVE_LIGGGHTS = liggghts.available()
NUMBER = re.compile(r"(?<![\w.])[-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")
NUMBER_LIST = re.compile(r"[-+0-9.eE ]+")      # a text cell that is a list of numbers


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """{"ctx", "yade-laws", "liggghts", "seconds"}: both sections built in tiny mode."""
    from postprocess import paper_figures
    base = tmp_path_factory.mktemp("sections")
    ctx = Context(base / "report", base / "runs", base / "results", layout.RESULTS, tiny=True,
                  jobs=2)
    paper_figures.use_style()
    out = {"ctx": ctx, "seconds": {}}
    for key, module in (("yade-laws", yade_laws), ("liggghts", liggghts)):
        t0 = time.perf_counter()
        out[key] = module.build(ctx)
        out["seconds"][key] = time.perf_counter() - t0
    return out


def need(tool):
    if tool == "yade" and not HAVE_YADE:
        pytest.skip("yade is not installed")
    if tool == "liggghts" and not HAVE_LIGGGHTS:
        pytest.skip("LIGGGHTS is not installed")


def blocks(sec, kind):
    return [b for b in sec.blocks if isinstance(b, kind)]


def texts(sec):
    """Every piece of text of a section: paragraphs, items, table headers, cells, captions."""
    out = []
    for b in sec.blocks:
        if isinstance(b, document.Paragraph):
            out.append(b.text)
        elif isinstance(b, document.Items):
            out += list(b.items)
        elif isinstance(b, document.Table):
            out += [b.caption] + list(map(str, b.header)) + [str(c) for r in b.rows for c in r]
        elif isinstance(b, document.Figure):
            out.append(b.caption)
    return out


def csv_values(paths):
    """Every number of the CSV files: numeric cells and text cells that are lists of numbers
    (fragment lengths, front thresholds); labels, run names and sources are not searched."""
    vals = []
    for path in paths:
        df = pd.read_csv(path, float_precision="round_trip")
        for col in df.columns:
            s = df[col]
            if pd.api.types.is_numeric_dtype(s):
                vals += [float(v) for v in s.dropna()]
            else:
                for cell in s.dropna().astype(str):
                    if NUMBER_LIST.fullmatch(cell):
                        vals += [float(t) for t in NUMBER.findall(cell)]
    return np.abs(np.asarray(vals, dtype=float))


def token_tolerance(token):
    """Half a unit in the last written digit of a number token."""
    mant, _, exp = token.lower().lstrip("+-").partition("e")
    decimals = len(mant.partition(".")[2])
    return 0.5 * 10.0 ** (-decimals) * 10.0 ** (int(exp) if exp else 0) * (1 + 1e-9)


def untraced_numbers(sec, literals, paths):
    """Number tokens of the section's text (literals removed) not found in the CSVs."""
    vals = csv_values(paths)
    missing = []
    for text in texts(sec):
        for lit in literals:
            text = re.sub(r"(?<![\w.])" + re.escape(lit), " ", text)
        for tok in NUMBER.findall(text):
            x = abs(float(tok))
            if not np.any(np.abs(vals - x) <= token_tolerance(tok)):
                missing.append((tok, text[:100]))
    return missing


def section_csvs(ctx, stems):
    return [ctx.out / "data" / f"{s}.csv" for s in stems]


def recompute_numbers(ctx, stem):
    """Every row of data/<stem>.csv recomputed from its source; returns {id: value}."""
    nums = pd.read_csv(ctx.out / "data" / f"{stem}.csv")
    assert len(nums) >= 10
    values = {}
    for _, row in nums.iterrows():
        src = json.loads(row["source"])
        v = sources.evaluate(src, ctx.out, values)
        values[row["id"]] = v
        assert (math.isnan(v) and math.isnan(row["value"])) or math.isclose(
            v, row["value"], rel_tol=1e-12, abs_tol=1e-15), (row["id"], v, row["value"])
        assert (ctx.out / src["file"]).is_file()
    return values


def test_interface():
    for module in (yade_laws, liggghts):
        assert list(inspect.signature(module.build).parameters) == ["ctx"]


def test_build_time(built):
    """Both tiny sections within the time budget (2 busy cores)."""
    assert sum(built["seconds"].values()) < 150, built["seconds"]


# --- section 4 -------------------------------------------------------------------------------

def test_yade_laws_tables(built):
    need("yade")
    sec, ctx = built["yade-laws"], built["ctx"]
    assert (sec.id, sec.title) == ("yade-laws", "4. The chain on YADE's own laws")
    tables = blocks(sec, document.Table)
    assert len(tables) == 5     # the fifth: YADE's capillary law (report/yade_capillarity.py)
    tables = tables[:4]
    alphas = yade_laws.TINY["alphas"]
    labels = [label for *_, label in yade_laws.ROWS]
    for t in tables:
        assert t.header == ["chain"] + [f"α = {a:g}" for a in alphas]
        assert [r[0] for r in t.rows[:3]] == labels
    assert tables[0].rows[3][0].startswith("YADE + plugin = exact chain")
    df = pd.read_csv(ctx.out / "data" / "yade-laws.csv")
    for col in ("row", "engine", "alpha_requested", "fragment_lengths", "first_fragment_length",
                "front_velocity", "same_fragments_as_exact", "n_reformed", "n_ruptures"):
        assert col in df, col
    assert len(df) == 3 * len(alphas)
    assert sorted(set(df["engine"])) == ["fast", "yade-mindlin", "yade-native"]
    assert (df["n"] == yade_laws.TINY["n"]).all()
    # the cells are the CSV's
    for k, (key, *_rest) in enumerate(yade_laws.ROWS):
        for j, a in enumerate(alphas):
            r = df[(df["row"] == key) & (df["alpha_requested"] == a)].iloc[0]
            assert tables[0].rows[k][j + 1] == r["fragment_lengths"]
            assert tables[1].rows[k][j + 1] == f"{r['first_fragment_length']:.0f}"
            assert tables[2].rows[k][j + 1] == f"{r['front_velocity']:.3f}"


def test_yade_laws_by_hand(built):
    """The comparison columns, recomputed from the run directories."""
    need("yade")
    ctx = built["ctx"]
    df = pd.read_csv(ctx.out / "data" / "yade-laws.csv")
    exact = df[df["row"] == "exact"].set_index("alpha_requested")
    sweeps = {key: name for key, _, name, _ in yade_laws.ROWS}
    for _, r in df.iterrows():
        s = json.loads((ctx.root / f"{sweeps[r['row']]}-tiny" / r["run"] / "summary.json")
                       .read_text())
        assert r["fragment_lengths"] == " ".join(map(str, s["fragment_lengths"]))
        assert r["front_velocity"] == pytest.approx(s["front_velocity_by_eps"]["1e-16"])
        x = exact.loc[r["alpha_requested"]]
        assert r["same_fragments_as_exact"] == int(r["fragment_lengths"] == x["fragment_lengths"])
    mind = df[df["row"] == "yade-mindlin"]
    assert np.allclose(mind["restitution_matched"], 0.3153, atol=1e-3)
    nat = df[df["row"] == "yade-native"]
    assert (nat["capillary"] == "willett-numeric").all() and (nat["reform_bridges"] == 1).all()


def test_yade_laws_numbers_traced(built):
    need("yade")
    ctx = built["ctx"]
    values = recompute_numbers(ctx, yade_laws.NUMBERS)
    df = pd.read_csv(ctx.out / "data" / "yade-laws.csv")
    assert values["YL.M.runs"] == (df["row"] == "yade-mindlin").sum()
    missing = untraced_numbers(built["yade-laws"], yade_laws.LITERALS + yade_capillarity.LITERALS,
                               section_csvs(ctx, (yade_laws.FILE, yade_laws.NUMBERS)
                                            + yade_capillarity.FILES))
    assert not missing, missing


# --- section 5 -------------------------------------------------------------------------------

def test_liggghts_table(built):
    need("liggghts")
    sec, ctx = built["liggghts"], built["ctx"]
    assert (sec.id, sec.title) == ("liggghts", "5. The chain on LIGGGHTS 3.8.0")
    tables = blocks(sec, document.Table)
    assert len(tables) == 1
    t = tables[0]
    assert t.header[:2] == ["α", "model"] and len(t.header) == 10
    alphas = liggghts.TINY["alphas"]
    assert len(t.rows) == len(liggghts.MODELS) * len(alphas)
    assert [r[1] for r in t.rows[:4]] == [label for *_, label in liggghts.MODELS]
    assert "LIGGGHTS + this project's models" in [r[1] for r in t.rows]
    df = pd.read_csv(ctx.out / "data" / "liggghts.csv")
    for col in ("model", "alpha_requested", "n_ruptures", "n_bridges_broken", "n_reformed",
                "n_reform_events", "fragments_during_cascade", "t_last_rupture_us",
                "fragment_lengths", "front_velocity_1e-16", "same_cascade_as_paper",
                "events_agree_with_summary"):
        assert col in df, col
    assert sorted(set(df["model"])) == ["bagheri", "easo", "paper", "washino"]
    assert list(df["alpha_requested"]) == sorted(df["alpha_requested"])
    lig = df[df["model"] != "paper"]
    assert (lig["ended_by"] == "settled").all()
    assert (lig["n_reformed"] == lig["n_reform_events"]).all()
    assert (lig["events_agree_with_summary"] == 1).all()
    ours = df[df["model"] == "bagheri"]
    assert len(ours) == len(alphas) and (ours["n_reformed"] == 0).all()
    assert (ours["same_cascade_as_paper"] == 1).all()
    # the fragments last: those at the end are those of the cascade
    assert (ours["fragment_lengths"] == ours["fragments_during_cascade"]).all()
    assert len(blocks(sec, document.Figure)) == 1
    assert Path(blocks(sec, document.Figure)[0].path).stat().st_size > 5000


def test_liggghts_by_hand(built):
    """Fragments during the cascade, rebuilt here from events.csv (plain pandas)."""
    need("liggghts")
    ctx = built["ctx"]
    df = pd.read_csv(ctx.out / "data" / "liggghts.csv", keep_default_na=False)
    sweeps = {m: name for m, _, name, _, _ in liggghts.MODELS}
    for _, r in df.iterrows():
        d = ctx.root / f"{sweeps[r['model']]}-tiny" / r["run"]
        ev = pd.read_csv(d / "events.csv")
        n = int(r["n"])
        rup = ev[ev["kind"] == "rupture"]
        t = rup["t_s"].max() if len(rup) else 0.0
        intact = np.ones(n - 1, dtype=bool)
        for _, e in ev[ev["kind"].isin(("cut", "rupture", "reform")) & (ev["t_s"] <= t)] \
                .sort_values("t_s", kind="stable").iterrows():
            intact[int(e["bridge"]) - 1] = e["kind"] == "reform"
        cuts = np.flatnonzero(~intact)
        frag = np.diff(np.concatenate([[0], cuts + 1, [n]]))
        assert r["fragments_during_cascade"] == " ".join(map(str, frag)), r["run"]
        assert int(r["n_ruptures"]) == len(rup)


def test_liggghts_numbers_traced(built):
    need("liggghts")
    ctx = built["ctx"]
    values = recompute_numbers(ctx, liggghts.NUMBERS)
    assert values["LG.angle_effective"] == pytest.approx(27.5, rel=1e-9)
    assert values["LG.easo_ratio"] == pytest.approx(1 - math.sqrt(0.75), rel=1e-6)
    missing = untraced_numbers(built["liggghts"], liggghts.LITERALS,
                               section_csvs(ctx, (liggghts.FILE, liggghts.NUMBERS)))
    assert not missing, missing


def test_summary_lines(built):
    lines = [s for s in built["ctx"].summary if "(section 4)" in s or "(section 5)" in s]
    assert len(lines) == HAVE_YADE + HAVE_LIGGGHTS


def test_untraced_number_is_caught(built):
    """The check itself: a number that is in no CSV is reported."""
    need("liggghts")
    ctx = built["ctx"]
    sec = document.Section("x", "x").p("a made-up 123.456789 m/s")
    assert untraced_numbers(sec, (), section_csvs(ctx, (liggghts.FILE,)))


def test_without_yade(tmp_path):
    """--no-yade and no earlier runs: the section says so (only the fast engine runs)."""
    need("yade")
    ctx = Context(tmp_path / "report", tmp_path / "runs", tmp_path / "results", layout.RESULTS,
                  tiny=True, jobs=1, run_yade=False)
    sec = yade_laws.build(ctx)
    assert any("**Not run**" in b.text for b in blocks(sec, document.Paragraph))
    assert not blocks(sec, document.Table)
