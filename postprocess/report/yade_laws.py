"""Section 3b of the report: the chain on YADE's own laws, next to this project's exact chain.

Three rows, on the paper's grid (n = 32, the figure-1b alphas plus 1.05 and 1.01):

* YADE only: yade-scripts/native_chain.py, engine "yade-native" (ViscElCapMat,
  Law2_ScGeom_ViscElCapPhys_Basic, Willett numeric; YADE re-forms bridges),
  sweep report-yade-laws-native;
* YADE + this project's capillarity: chain.py --contact yade-mindlin, engine
  "yade-mindlin" (YADE's collider and Hertz–Mindlin, yade-scripts/capillary_bridges.py
  for the bridges), sweep report-yade-laws-mindlin;
* the exact chain: the fast engine (bit-identical to the YADE plugin), sweep
  report-yade-laws-exact.

Every number of the text is a cell of data/yade-laws.csv (one row per run,
written here from the run directories) or a value of data/yade-laws-numbers.csv,
whose every row carries its source (file, column, row filter, aggregation;
report/sources.py) on data/yade-laws.csv. The helpers `complete_runs` and
`numbers_table` are shared with the LIGGGHTS section.
"""
import json
import math
import shutil
from pathlib import Path

import pandas as pd

from model import engines
import hertz
from model import parameters, rundir

from . import sources as rs
from .claims import Q
from .document import Paragraph, Section, Table

FULL = {"n": 32, "alphas": (1.01, 1.05, 1.15, 1.2, 1.25, 1.5, 2.0, 2.5, 3.0)}
TINY = {"n": 16, "alphas": (1.5, 2.0)}
EPS = "1e-16"
US, NS = 1e6, 1e9
FILE, NUMBERS = "yade-laws", "yade-laws-numbers"
# (row key, engine, sweep, label)
ROWS = (("yade-native", "yade-native", "report-yade-laws-native",
         "YADE only (ViscElCapMat, Willett numeric, bridges re-form)"),
        ("yade-mindlin", "yade-mindlin", "report-yade-laws-mindlin",
         "YADE + this plugin's capillarity on Hertz–Mindlin"),
        ("exact", "fast", "report-yade-laws-exact",
         "this project's exact chain (fast engine = the YADE plugin)"))
# numbers in the text that are not data: exponents, references, the speed 1 m/s
LITERALS = ("ξ^(1/4)", "ξ^(1/2)", "SPEC §6", "SPEC §7", "Bagheri 2024", "1 m/s", "section 3",
            "F_c(0)")


def grid(ctx):
    return TINY if ctx.tiny else FULL


def fmt(x, spec=".4g", unit=""):
    """x formatted, '–' for a missing number."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    return format(x, spec) + (f" {unit}" if unit else "")


def complete_runs(ctx, name, engine, axes, fixed=None, run=True):
    """(Data, {alpha: run directory} of the complete runs, {alpha: reason} of the failed
    ones) of the report sweep `name` on `engine`; nothing is run with run=False."""
    data = ctx.sweep(name, axes, fixed, engine=engine, run=run, strict=False)
    complete = set(data.df["run"]) if len(data.df) else set()
    runs, failed = {}, {}
    for spec in data.specs:
        d = Path(spec.out)
        if d.name in data.failed:
            failed[spec.params.alpha] = data.failed[d.name]
        elif d.name in complete:
            runs[spec.params.alpha] = d
    return data, runs, failed


def numbers_table(ctx, stem, quantities):
    """Evaluate the quantities (sources on the section's CSV) and write them, with their
    sources, as data/<stem>.csv; returns {id: Quantity}."""
    rs.evaluate_all(quantities, ctx.out)
    rows = [{"id": q.id, "label": q.label, "value": q.value, "unit": q.unit,
             "text": q.text(), "source": json.dumps(q.source, sort_keys=True),
             "described": rs.describe(q.source)} for q in quantities]
    ctx.write_data(stem, pd.DataFrame(rows))
    return {q.id: q for q in quantities}


def event_numbers(run_dir):
    """(rupture events, re-form events, last rupture time in s or NaN, first contact time
    in s or NaN) from a run's events.csv."""
    ev = rundir.read_events(run_dir)
    rup = ev[ev["kind"] == "rupture"]
    con = ev[ev["kind"] == "contact_start"]
    return (len(rup), int((ev["kind"] == "reform").sum()),
            float(rup["t_s"].max()) if len(rup) else math.nan,
            float(con["t_s"].min()) if len(con) else math.nan)


def first_ruptures(summary):
    """{bridge: first rupture time (s)}."""
    return {int(b): float(t) for b, t in summary["ruptures"]}


def restitutions(key, s):
    """(restitution at the speed it is matched at, that speed in m/s, restitution at 1 m/s)
    of the contact of a run (summary s)."""
    if key == "yade-mindlin":
        m = s.get("mindlin", {})
        return m.get("e", math.nan), m.get("v_match", math.nan), m.get("e", math.nan)
    if key == "yade-native":
        nat = s.get("native", {})
        return nat.get("en", math.nan), nat.get("v_ref_for_tc_en", math.nan), nat.get(
            "en", math.nan)
    p, _ = parameters.from_mapping(s["params"])
    d = parameters.derive(p)
    return (float(hertz.restitution(p.dissipation, d.v_ref, d.rho, d.m_eff)), d.v_ref,
            float(hertz.restitution(p.dissipation, 1.0, d.rho, d.m_eff)))


def run_row(key, label, engine, run_dir):
    """One row of data/yade-laws.csv (without the comparison with the exact chain)."""
    s = rundir.read_summary(run_dir)
    n_rup, n_ref, t_last, t_contact = event_numbers(run_dir)
    e_ref, v_ref, e_1 = restitutions(key, s)
    p = s["params"]
    first = sorted(first_ruptures(s).items(), key=lambda bt: bt[1])
    return {"row": key, "label": label, "engine": engine, "run": Path(run_dir).name,
            "n": s["n"], "alpha_requested": p["alpha"], "alpha": s["alpha"],
            "capillary": p["capillary"], "rupture": p["rupture"],
            "reform_bridges": int(bool(p["reform_bridges"])),
            "front_eps": " ".join(f"{e:g}" for e in p["front_eps"]),
            "ended_by": s["ended_by"], "steps": s["steps"], "t_end_us": s["t_end"] * US,
            "n_fragments": s["n_fragments"],
            "fragment_lengths": " ".join(map(str, s["fragment_lengths"])),
            "first_fragment_length": s["first_fragment_length"], "n_broken": s["n_broken"],
            "n_ruptures": n_rup, "n_reformed": s["n_reformed"], "n_reform_events": n_ref,
            "t_last_rupture_us": t_last * US, "t_first_contact_us": t_contact * US,
            "ruptured_bridges": " ".join(str(b) for b, _ in first),
            "rupture_times_us": " ".join(f"{t * US:.10g}" for _, t in first),
            "front_velocity": s["front_velocity_by_eps"].get(EPS, math.nan),
            "restitution_matched": e_ref, "restitution_matched_at_m_s": v_ref,
            "restitution_at_1_m_s": e_1, "_summary": s}


def compare(row, exact):
    """The comparison columns of a row against the exact chain's row (same alpha)."""
    if exact is None:
        return {}
    ra, rb = first_ruptures(row["_summary"]), first_ruptures(exact["_summary"])
    common = set(ra) & set(rb)
    dv = 100 * (row["front_velocity"] / exact["front_velocity"] - 1)
    return {"same_fragments_as_exact": int(row["fragment_lengths"] == exact["fragment_lengths"]),
            "same_first_fragment_as_exact": int(row["first_fragment_length"]
                                                == exact["first_fragment_length"]),
            "same_ruptured_bridges_as_exact": int(set(ra) == set(rb)),
            "max_rupture_time_diff_ns": max((abs(ra[b] - rb[b]) * NS for b in common),
                                            default=math.nan),
            "front_velocity_diff_pct": dv, "front_velocity_absdiff_pct": abs(dv)}


COMPARED = ("row", "alpha_requested", "n_fragments", "n_reformed", "restitution_matched",
            "restitution_matched_at_m_s", "restitution_at_1_m_s", "same_fragments_as_exact",
            "same_first_fragment_as_exact", "same_ruptured_bridges_as_exact",
            "max_rupture_time_diff_ns", "front_velocity_diff_pct", "front_velocity_absdiff_pct")


def table_rows(runs):
    """data/yade-laws.csv as a DataFrame from {row key: {alpha: run directory}}."""
    exact = {a: run_row("exact", ROWS[2][3], "fast", d) for a, d in runs.get("exact", {}).items()}
    rows = []
    for key, engine, _, label in ROWS:
        for a, d in sorted(runs.get(key, {}).items()):
            r = exact[a] if key == "exact" else run_row(key, label, engine, d)
            r.update(compare(r, exact.get(a)))
            rows.append(r)
    df = pd.DataFrame([{k: v for k, v in r.items() if k != "_summary"} for r in rows])
    for col in COMPARED:     # present even when the exact chain is missing
        if col not in df:
            df[col] = math.nan
    return df


def quantities(file):
    """The numbers of the text, with their sources on data/yade-laws.csv."""
    out = []
    for key, tag in (("yade-mindlin", "M"), ("yade-native", "N")):
        sel = f"row == '{key}'"
        out += [Q(f"YL.{tag}.runs", f"{key}: chains", "", ".0f", file=file, column="run",
                  agg="count", query=sel),
                Q(f"YL.{tag}.same", f"{key}: chains with the exact chain's fragments", "", ".0f",
                  file=file, column="run", agg="count",
                  query=f"{sel} and same_fragments_as_exact == 1"),
                Q(f"YL.{tag}.same_first", f"{key}: chains with the exact chain's first "
                  "fragment", "", ".0f", file=file, column="run", agg="count",
                  query=f"{sel} and same_first_fragment_as_exact == 1"),
                Q(f"YL.{tag}.same_bridges", f"{key}: chains whose ruptured bridges are the "
                  "exact chain's", "", ".0f", file=file, column="run", agg="count",
                  query=f"{sel} and same_ruptured_bridges_as_exact == 1"),
                Q(f"YL.{tag}.dv", f"{key}: largest |front velocity difference| from the exact "
                  "chain", "%", ".2g", file=file, column="front_velocity_absdiff_pct",
                  agg="max", query=sel),
                Q(f"YL.{tag}.dt", f"{key}: largest difference of a first rupture time from "
                  "the exact chain's", "ns", ".2g", file=file, column="max_rupture_time_diff_ns",
                  agg="max", query=sel),
                Q(f"YL.{tag}.reformed", f"{key}: chains in which bridges re-formed", "", ".0f",
                  file=file, column="run", agg="count", query=f"{sel} and n_reformed > 0"),
                Q(f"YL.{tag}.whole", f"{key}: chains ending in at most two fragments", "", ".0f",
                  file=file, column="run", agg="count", query=f"{sel} and n_fragments <= 2"),
                Q(f"YL.{tag}.e", f"{key}: restitution of its contact", "", ".3f", file=file,
                  column="restitution_matched", agg="max", query=sel),
                Q(f"YL.{tag}.v", f"{key}: the speed it is matched at", "m/s", ".2g",
                  file=file, column="restitution_matched_at_m_s", agg="max", query=sel)]
    out += [Q("YL.X.runs", "exact chain: chains", "", ".0f", file=file, column="run",
              agg="count", query="row == 'exact'"),
            Q("YL.X.whole", "exact chain: chains ending in at most two fragments", "", ".0f",
              file=file, column="run", agg="count", query="row == 'exact' and n_fragments <= 2"),
            Q("YL.X.e1", "exact chain: restitution at 1 m/s", "", ".3f", file=file,
              column="restitution_at_1_m_s", agg="max", query="row == 'exact'"),
            Q("YL.X.e", "exact chain: restitution at the speed YADE's Mindlin is matched at",
              "", ".3f", file=file, column="restitution_matched", agg="max",
              query="row == 'exact'")]
    return out


def cell_tables(df, alphas):
    """The comparison as tables: rows = the three chains, columns = alpha."""
    def cell(key, a, col, spec=None):
        sel = df[(df["row"] == key) & (df["alpha_requested"] == a)] if len(df) else df
        if not len(sel):
            return "–"
        v = sel.iloc[0][col]
        return str(v) if spec is None else fmt(float(v), spec)
    head = ["chain"] + [f"α = {a:g}" for a in alphas]
    labels = [(key, label) for key, _, _, label in ROWS]
    frag = [[label] + [cell(key, a, "fragment_lengths") for a in alphas] for key, label in labels]
    same = ["YADE + plugin = exact chain (fragments)?"]
    for a in alphas:
        v = cell("yade-mindlin", a, "same_fragments_as_exact", ".0f")
        same.append({"1": "**yes**", "0": "**no**"}.get(v, "–"))
    frag.append(same)
    first = [[label] + [cell(key, a, "first_fragment_length", ".0f") for a in alphas]
             for key, label in labels]
    vel = [[label] + [cell(key, a, "front_velocity", ".3f") for a in alphas]
           for key, label in labels]
    rup = [[label] + [f"{cell(key, a, 'n_ruptures', '.0f')} / {cell(key, a, 'n_reformed', '.0f')}"
                      f", {cell(key, a, 'ended_by')}" for a in alphas] for key, label in labels]
    return [Table(head, frag, "Fragments at the end (sphere 1 to n), data/yade-laws.csv "
                  "fragment_lengths"),
            Table(head, first, "First fragment (spheres; first_fragment_length)"),
            Table(head, vel, f"Front velocity (m/s, ε = {EPS}, two-sided; front_velocity)"),
            Table(head, rup, "Ruptures / re-formed bridges, and how the run ended (n_ruptures, "
                  "n_reformed, ended_by)")]


def ruptures_words(row):
    """'bridges 3, 5 at 1.2345, 2.3456 µs' of a row (its first ruptures in time order)."""
    bridges = str(row["ruptured_bridges"]).split() if isinstance(row["ruptured_bridges"],
                                                                 str) else []
    if not bridges:
        return "no bridge"
    times = ", ".join(f"{float(t):.4f}" for t in str(row["rupture_times_us"]).split())
    return (f"bridge{'s' if len(bridges) > 1 else ''} {', '.join(bridges)} at {times} µs")


def differ_words(df, a):
    """Which bridges break at alpha a, on Hertz–Mindlin and in the exact chain."""
    m = df[(df["row"] == "yade-mindlin") & (df["alpha_requested"] == a)]
    x = df[(df["row"] == "exact") & (df["alpha_requested"] == a)]
    if not len(m) or not len(x):
        return ""
    return (f" At α = {a:g} this changes which bridges break: the chain on Hertz–Mindlin "
            f"breaks {ruptures_words(m.iloc[0])}, the exact chain {ruptures_words(x.iloc[0])}.")


def mindlin_words(df, q):
    m = df[df["row"] == "yade-mindlin"] if len(df) else df
    if not len(m):
        return []
    runs = q["YL.M.runs"].text()
    differ = m[m["same_fragments_as_exact"] != 1]["alpha_requested"].tolist()
    where = (f" (they differ at α = {', '.join(f'{a:g}' for a in differ)})" if differ else "")
    dv = q["YL.M.dv"]
    vel = ("the front velocities are identical (every digit of summary.json)" if dv.value == 0
           else f"the front velocities differ by at most {dv.text()}")
    return [f"**YADE + this plugin's capillarity on Hertz–Mindlin** gives the exact chain's "
            f"final fragments in {q['YL.M.same'].text()} of {runs} chains{where}, its first "
            f"fragment in {q['YL.M.same_first'].text()} of {runs} and the same broken bridges "
            f"in {q['YL.M.same_bridges'].text()} of {runs}; {vel}, and the rupture times of "
            f"the bridges that break in both differ by at most {q['YL.M.dt'].text()}. "
            "The capillary forces are "
            "the plugin's, evaluated on the same gaps, so until the first contact both chains "
            "move bit for bit alike. After it only the contact differs: YADE's Hertz–Mindlin "
            "has the same elastic force but a viscous force ∝ ξ^(1/4) (the project's "
            "viscoelastic Hertz: ∝ ξ^(1/2)), which gives one restitution at every impact speed. "
            f"The chain sets it to e = {q['YL.M.e'].text()}, the project's restitution at "
            f"v_ref = {q['YL.M.v'].text()} (one bridge's rupture work as kinetic energy; the "
            f"project's contact gives {q['YL.X.e'].text()} there), while the project's contact "
            f"gives {q['YL.X.e1'].text()} at 1 m/s; against a fixed end sphere YADE also uses "
            "the moving sphere's mass. Collisions at other speeds than v_ref rebound "
            "differently and shift the later ruptures"
            + ("; the front, which runs ahead of every contact, is not affected." if dv.value == 0
               else ".") + "".join(differ_words(df, a) for a in differ)]


def native_words(df, q):
    nat = df[df["row"] == "yade-native"] if len(df) else df
    if not len(nat):
        return []
    runs = q["YL.N.runs"].text()
    return [f"**YADE only** ends with the exact chain's fragments in {q['YL.N.same'].text()} "
            f"of {runs} chains: bridges re-formed in {q['YL.N.reformed'].text()} of {runs}, "
            f"and {q['YL.N.whole'].text()} of {runs} end in at most two fragments (the exact "
            f"chain: {q['YL.X.whole'].text()} of {q['YL.X.runs'].text()}); its front velocity "
            f"is within {q['YL.N.dv'].text()} of the exact chain's. "
            + ("Plain YADE's chain re-assembles: " if q["YL.N.whole"].value == q["YL.N.runs"].value
               else "Why: ")
            + "its law applies no capillary force in contact (the paper keeps "
            "F_c(0), SPEC §6), so a pair that collapses is not held but bounces, and it "
            "re-forms a bridge whenever two spheres touch (this cannot be switched off), so "
            "colliding fragments merge again. It also has another law (Willett numeric: YADE "
            "has no Bagheri 2024) and a linear spring-dashpot contact with one restitution, "
            f"en = {q['YL.N.e'].text()} (the Hertz value at {q['YL.N.v'].text()}), and it "
            "stops by an energy bound, as SPEC §7's end rule is never met for long (section 3 "
            "compares it with the plugin on the same law)."]


def build(ctx):
    sec = Section("yade-laws", "4. The chain on YADE's own laws")
    g = grid(ctx)
    sec.p(f"The same chain (n = {g['n']}, α = {', '.join(f'{a:g}' for a in g['alphas'])}) "
          "three ways: "
          "(1) **YADE only**, YADE's `ViscElCapMat` with its capillary law "
          "(yade-scripts/native_chain.py, engine yade-native); (2) **YADE + this plugin's "
          "capillarity**: YADE's collider and Hertz–Mindlin contact "
          "(`Law2_ScGeom_MindlinPhys_Mindlin`) with the bridges of "
          "yade-scripts/capillary_bridges.py (`chain.py --contact yade-mindlin`, engine "
          "yade-mindlin); (3) **this project's exact chain** (the fast engine, bit-identical "
          "to the YADE plugin). Every number below is a cell of data/yade-laws.csv or a row of "
          "data/yade-laws-numbers.csv (with its source).")
    if not shutil.which("yade"):
        sec.p("**Not available**: no `yade` executable on PATH; this section has no results.")
        return sec
    axes = {"alpha": [repr(a) for a in g["alphas"]], "n": [str(g["n"])]}
    runs, failed = {}, []
    for key, engine, name, label in ROWS:
        if engine not in engines.ENGINES:
            failed.append(f"{label}: engine {engine} is not registered in sweeps/engines.py")
            continue
        is_yade = engine != "fast"
        _, runs[key], bad = complete_runs(ctx, name, engine, axes,
                                          run=ctx.run_yade or not is_yade)
        failed += [f"{label}, α = {a:g}: {m}" for a, m in bad.items()]
    if failed:
        sec.add(Paragraph("**Left out**: " + "; ".join(failed)))
    df = table_rows(runs)
    file = ctx.write_data(FILE, df)
    if not (runs.get("yade-native") or runs.get("yade-mindlin")):
        sec.p("**Not run** (--no-yade) and no earlier runs on disk: the section has no results."
              if not ctx.run_yade else "**No complete YADE run**: the section has no results.")
        return sec
    q = numbers_table(ctx, NUMBERS, quantities(file))
    alphas = sorted(set(df["alpha_requested"]))
    sec.add(*cell_tables(df, alphas))
    for text in mindlin_words(df, q) + native_words(df, q):
        sec.p(text)
    from . import yade_capillarity      # YADE's capillary law with this project's files
    sec.add(*yade_capillarity.blocks(ctx)[0])
    ctx.summary.append(
        f"YADE's own laws (section 4): YADE + this plugin's capillarity on Hertz–Mindlin gives "
        f"the exact chain's fragments in {q['YL.M.same'].text()} of {q['YL.M.runs'].text()} "
        f"chains; YADE alone in {q['YL.N.same'].text()} of {q['YL.N.runs'].text()} (its bridges "
        f"re-form: {q['YL.N.whole'].text()} end in at most two fragments).")
    return sec
