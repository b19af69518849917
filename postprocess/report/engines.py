"""Section 4 of the report: the YADE plugin against the fast engine.

results/crosscheck.csv (`make crosscheck`), and every capillary law on the
YADE plugin (sweep report-law-check) against the rows of the study 'models'
the report uses. docs/report.md.
"""
import shutil
from pathlib import Path

import numpy as np
import pandas as pd

from .document import Section, Table
from .models import closed_form_laws

LAW_CHECK = {"full": ("32", "1.1"), "tiny": ("16", "1.05")}   # (n, alpha) in the models grids

COLUMNS = [("alpha_requested", "α", "{:g}"), ("fragments_yade", "fragments (YADE plugin)", "{}"),
           ("same_fragments", "same fragments", "{}"), ("n_broken_yade", "broken", "{}"),
           ("front_velocity_yade", "front velocity (m/s)", "{:.6g}"),
           ("max_rel_diff_front_velocity", "max rel. diff. front velocity (all ε)", "{:.3g}"),
           ("max_rel_diff_rupture_time", "max rel. diff. rupture times", "{:.3g}"),
           ("identical_files", "data files bit-identical", "{}"), ("steps", "steps", "{}"),
           ("wall_s_yade", "wall time YADE (s)", "{:.3g}"),
           ("wall_s_fast", "wall time fast (s)", "{:.3g}"), ("speedup", "speed-up", "{:.0f}×")]


def load(directory):
    path = Path(directory) / "crosscheck.csv"
    if not path.is_file():
        return None, path
    return pd.read_csv(path, float_precision="round_trip"), path


def table(df):
    rows = [[fmt.format(r[c]) for c, _, fmt in COLUMNS] for _, r in df.iterrows()]
    return Table([h for _, h, _ in COLUMNS], rows, "YADE plugin (yade-scripts/chain.py) against "
                 "the fast engine (fast_engine/), same inputs, n = "
                 + ", ".join(str(n) for n in sorted(df["n"].unique())))


def summary(df):
    """A sentence generated from the table."""
    k = len(df)
    same = int(df["same_fragments"].astype(bool).sum())
    ident = int(df["identical_files"].astype(bool).sum())
    dv = float(df["max_rel_diff_front_velocity"].max())
    dt = float(df["max_rel_diff_rupture_time"].max())
    return (f"In {same} of {k} chains the two engines give the same fragments and in {ident} of "
            f"{k} byte-identical data files (events.csv, final.csv and the snapshots); the largest relative "
            f"difference of a front velocity is {dv:.3g} and of a rupture time {dt:.3g}. The fast "
            f"engine is {df['speedup'].min():.0f} to {df['speedup'].max():.0f} times faster, which "
            "is why every sweep of this report runs on it.")


def law_check(ctx):
    """(Table, sentence): every law on the YADE plugin against the study 'models' rows."""
    n, alpha = LAW_CHECK["tiny" if ctx.tiny else "full"]
    laws = list(closed_form_laws())
    yade = ctx.sweep("report-law-check", {"capillary": laws},
                     {"n": n, "alpha": alpha}, engine="yade").df
    fast = ctx.study("models").df
    rows, same = [], 0
    cols = [c for c in yade.columns if c.startswith("front_velocity_eps_")]
    for law in laws:
        y = yade[yade["capillary"] == law]
        f = fast[(fast["capillary"] == law) & (fast["n"] == int(n))
                 & np.isclose(fast["alpha_requested"], float(alpha))]
        if y.empty or f.empty:
            rows.append([law, "—", "—", "missing", "—"])
            continue
        y, f = y.iloc[0], f.iloc[0]
        ok = (str(y["fragment_lengths"]) == str(f["fragment_lengths"])
              and all(y[c] == f[c] or (pd.isna(y[c]) and pd.isna(f[c])) for c in cols))
        same += ok
        rows.append([law, str(y["fragment_lengths"]), str(f["fragment_lengths"]),
                     "yes" if ok else "**NO**",
                     f"{y['front_velocity']:.6g} / {f['front_velocity']:.6g}"])
    table = Table(["capillary law", "fragments, YADE plugin", "fragments, study 'models' (fast)",
                   "identical (fragments and every front velocity)",
                   "front velocity YADE / fast (m/s)"], rows,
                  f"Every capillary law on the YADE plugin against the rows of the study 'models' "
                  f"used in section 2 (n = {n}, α = {alpha})")
    words = (f"For {same} of {len(laws)} capillary laws the YADE plugin reproduces the study's "
             "fast-engine run exactly.")
    if same != len(laws):
        words += " **The others do not: section 2 is suspect for them.**"
    return table, words


def build(ctx):
    sec = Section("engines", "Appendix A. Engines: YADE plugin against the fast engine")
    df, path = load(ctx.crosscheck)
    if df is None or df.empty:
        sec.p(f"**Not available**: no {path}; make it with `make crosscheck` (needs YADE, "
              "about 40 s).")
    else:
        sec.p(f"From {path.name} (`make crosscheck`, postprocess/crosscheck.py).")
        sec.add(table(df))
        sec.p(summary(df))
    if not shutil.which("yade"):
        sec.p("No `yade` on PATH: the per-law spot check against the YADE plugin was not run.")
        return sec
    t, words = law_check(ctx)
    sec.add(t)
    sec.p(words)
    if "do not" in words:
        ctx.summary.append("Engines (appendix A): " + words)
    return sec
