"""Section 1 of the report: the paper's claims (SPEC.md section 8), checked.

The paper's figures are drawn by paper_figures.draw from the rows of the study
'paper' (data/paper.csv) into the report directory; the claims come from
claims.check_claims.
"""
import json
import math
import re
from pathlib import Path

import pandas as pd
from .. import fits
from .. import paper_figures as pf

from . import claims as rc
from . import sources as rs
from .claims import Q, Test
from .document import Figure, Movie, Paragraph, Section, Table

PAPER_FIGURES = ("fig1b", "fig2", "fig3", "fig4", "fig5")
CAPTIONS = {
    "fig1b": "Paper fig. 1b: final configurations, n = 32, one row per α; spheres to scale, "
             "one colour per fragment.",
    "fig2": "Paper fig. 2: first fragment length against α for every n (log scale) with the "
            "exponential fit of postprocess/fits.py (every filled point, i.e. every run with "
            "L1 ≤ (n − 1)/2, fitted with equal weight; open points are near the cap "
            "L1 = n − 1); C2 fits one point per α instead: see “Two fits of figure 2's data”.",
    "fig3": "Paper fig. 3: fraction of broken bridges against α for every n; dotted 1/2.",
    "fig4": "Paper fig. 4: front velocity L/t_(n−1) against α, n = 32, one curve per front "
            "threshold ε (two-sided criterion); right: zoom on α ≤ 1.35; red dotted: the "
            "paper's α = 1.12.",
    "fig5": "Paper fig. 5: n = 32 chains for α = 2, 1.1, 1.01 at one common instant, the "
            "front marked by red arrows.",
}


def paper_figures(ctx, data):
    """{figure: png path} drawn by paper_figures.draw from the study's rows (PNG only)."""
    res = pf.Results.load(ctx.out / data.file, data.dir)
    settings = pf.Settings(dense_root=ctx.root)
    made = {}
    for name in PAPER_FIGURES:
        try:
            paths, _ = pf.draw(name, res, ctx.out, settings)
        except pf.Missing as exc:
            print(f"report: {name}: skipped: {exc}")
            continue
        for p in paths:
            if Path(p).suffix == ".pdf":
                Path(p).unlink(missing_ok=True)
        made[name] = ctx.out / f"{pf.STEMS[name]}.png"
    return made


def paper_movie(ctx, data):
    """The movie of the n = 32, alpha = 1.5 chain (MP4 path), or None without ffmpeg/runs."""
    res = pf.Results.load(ctx.out / data.file, data.dir)
    try:
        paths, _ = pf.draw("movie", res, ctx.out, pf.Settings(dense_root=ctx.root))
    except pf.Missing as exc:
        print(f"report: movie: skipped: {exc}")
        return None
    mp4 = [Path(p) for p in paths if Path(p).suffix == ".mp4"]
    for p in paths:
        if Path(p).suffix != ".mp4":
            Path(p).unlink(missing_ok=True)
    return mp4[0] if mp4 else None


# the 2–3 numbers of each claim shown in the claims table (the rest: appendix C)
KEY_NUMBERS = {"C1": ("C1.bf_min", "C1.bf_max", "C1.end_min"),
               "C2": ("C2.r2", "C2.b_low", "C2.b_high"),
               "C3": ("C3.rho_max", "C3.bf_first", "C3.bf_last"),
               "C4": ("C4.vmin", "C4.alpha_min", "C4.rise"),
               "C5": ("C5.n_bad_small", "C5.n_ok_thermal_low", "C5.n_ok_thermal_high")}


def _numbers_cell(claim):
    keys = KEY_NUMBERS.get(claim.id)
    qs = [q for q in claim.quantities if keys is None or q.id in keys]
    lines = [f"{q.label}: **{q.text()}** [{q.id}]" for q in qs]
    rest = len(claim.quantities) - len(qs)
    if rest:
        lines.append(f"({rest} more in appendix C)")
    return "\n".join(lines)


def _tests_cell(claim):
    return "\n".join(f"{t.mark()} {t.text} [{t.number} {t.op} {t.threshold:g}]"
                     for t in claim.tests)


FIT_SPLIT = 1.5   # the α at which C2 splits its fit (claims.claim_exponential)


def two_fits(df, c2):
    """Figure 2's exponential fit (every run pooled, postprocess/fits.py) and C2's (one point
    per α), side by side, split at α = 1.5 as C2 is, and why their slopes differ: a
    Paragraph and a Table, every number computed here or by the claim."""
    fit, fitted = fits.first_fragment_fit(df)
    alpha = df["alpha"].to_numpy(float)
    L = df["first_fragment_length"].to_numpy(float)
    low = fitted & (df["alpha_requested"].to_numpy(float) <= FIT_SPLIT)
    parts = {}
    for key, sel in (("low", low), ("high", fitted & ~low)):
        try:
            parts[key] = fits.fit_exponential(alpha[sel], L[sel])
        except ValueError:
            parts[key] = None
    per = df[fitted].groupby("alpha_requested")["n"].nunique()
    n_low = float(per[per.index <= FIT_SPLIT].mean()) if (per.index <= FIT_SPLIT).any() \
        else float("nan")
    n_high = float(per[per.index > FIT_SPLIT].mean()) if (per.index > FIT_SPLIT).any() \
        else float("nan")
    v = c2.values

    def b(f):
        return "n/a" if f is None else fits.pm(f["b"], f["b_err"])

    def num(key, fmt=".3f"):
        x = v.get(key)
        return "n/a" if x is None or not math.isfinite(x) else format(x, fmt)
    rows = [["figure 2 (postprocess/fits.py, quoted in the README)",
             f"{fit['n_points']} runs", "each run once: an α counts as often as it has chain "
             "lengths fitted", b(fit), b(parts["low"]), b(parts["high"])],
            ["claim C2", f"{num('C2.points', '.0f')} α", "each α once (the median L1 over n)",
             num("C2.b"), num("C2.b_low"), num("C2.b_high")]]
    table = Table(["fit of ln L1 = ln a + b α", "points", "weights", "b, all α",
                   f"b, α ≤ {FIT_SPLIT:g}", f"b, α > {FIT_SPLIT:g}"], rows,
                  "The two exponential fits of the first fragment length, on the same runs "
                  "(L1 ≤ (n − 1)/2, clear of the cap L1 = n − 1); b ± its standard error")
    def count(x):
        return "n/a" if not math.isfinite(x) else f"{x:.3g}"
    text = ("**Two fits of figure 2's data.** The fit of figure 2 and that of C2 apply the "
            "same model to the same runs and differ only in their weights: figure 2 pools "
            "every run, so an α counts once per chain length fitted there "
            f"({count(n_low)} on average for α ≤ {FIT_SPLIT:g}, {count(n_high)} above, where "
            "the short chains are capped), C2 counts every α once.")
    slopes = [(parts["low"] or {}).get("b"), (parts["high"] or {}).get("b"),
              v.get("C2.b_low"), v.get("C2.b_high")]
    if all(x is not None and math.isfinite(x) for x in slopes):
        steeper = slopes[0] > slopes[1] and slopes[2] > slopes[3]
        text += (" Both find " + ("a steeper growth below α = " if steeper else
                                  "different slopes below and above α = ")
                 + f"{FIT_SPLIT:g} than above (table): L1 grows in steps, not along one "
                 "exponential, so the slope of a single fit over the whole range is an "
                 "average whose value depends on the weights. Neither b is the slope: figure "
                 "2's b is the overall trend the README quotes, and C2 tests one exponential "
                 "by comparing the slopes of the two ranges.")
    else:
        text += (f" These runs do not cover both sides of α = {FIT_SPLIT:g} (n/a in the "
                 "table), so the two ranges cannot be compared here.")
    return [Paragraph(text), table]


def claims_table(claims, figs):
    rows = []
    for c in claims:
        fig = next((k for k, v in pf.STEMS.items() if v == c.figure), "")
        if not fig:
            fig = c.figure + " (appendix B)" if c.figure else ""
        where = fig + ("" if fig in figs or "appendix" in fig else " (not drawn)")
        rows.append([f"**{c.id}** {c.claim}", _numbers_cell(c), _tests_cell(c),
                     f"**{c.verdict}**\n({sum(t.passed is True for t in c.tests)} of "
                     f"{len(c.tests)} tests pass)", where])
    own = ", ".join(c.id for c in claims if c.id in rc.PROJECT_TESTS)
    return Table([f"claim: the paper's, or this project's test ({own})" if own else
                  "paper's claim", "our numbers [id]", "tests (✓ pass, ✗ fail) [number op "
                  "threshold]", "verdict", "figure"], rows,
                 "The paper's claims (SPEC §8)"
                 + (f" and this project's own test {own}" if own else "")
                 + " against our numbers, every outcome by the "
                 f"paper's end rule. Verdict rule: {rc.VERDICT_RULE}. A test is a threshold "
                 f"on a statistic (a fit's R², a rank correlation, a distance): a failed test "
                 f"says the statistic is outside its threshold, not that the paper is refuted.")


def sources_table(claims):
    rows = []
    for c in claims:
        for q in c.quantities:
            rows.append([c.id, q.id, q.label, q.text(), rs.describe(q.source)])
    return Table(["claim", "id", "number", "value", "source: file (in the report directory), "
                  "column, rows, aggregation"], rows,
                 "Every number of the claims (also in claims.json, which tests/test_report.py "
                 "recomputes from the CSV files)")


def sensitivity_table(sens):
    rows = []
    for cid, what, value, c in sens:
        rows.append([cid, what, value, f"**{c.verdict}**",
                     f"{sum(t.passed is True for t in c.tests)} of {len(c.tests)}"])
    return Table(["claim", "threshold varied", "value", "verdict", "tests passing"], rows,
                 "How each verdict depends on its threshold (every variant recomputed from the "
                 "same CSV; in claims.json as \"sensitivity\", checked by tests/test_report.py)")


HEADLINES = {
    "C1": "dimers (broken fraction {C1.bf_min} … {C1.bf_max}) at every α ≤ 1.15 for every n; "
          "the first α without dimers is {C1.end_min} … {C1.end_max} over n",
    "C1same": "dimers (broken fraction {C1.bf_min} … {C1.bf_max}) at every α ≤ 1.15 for every n; "
              "the first α without dimers is {C1.end_min} for every n",
    "C2": "L1 agrees between all n at a fraction {C2.agree} of the shared α; "
          "L1 = {C2.a}·exp({C2.b} α) with R² = {C2.r2}, but the slope is {C2.b_low} for α ≤ 1.5 "
          "and {C2.b_high} above",
    "C3": "Spearman ρ(α, broken fraction) ≤ {C3.rho_max} for every n",
    "C4": "smallest front velocity {C4.vmin} at α = {C4.alpha_min}; inside the dimer regime a "
          "local minimum {C4.dimer_vmin} at α = {C4.dimer_alpha_min}; {C4.rise} times faster at "
          "α ≤ 1.10",
}


def headline(c):
    """'C1 holds — claim: numbers' for the summary at the top of the page."""
    key = c.id
    if c.id == "C1" and c.values.get("C1.end_spread") == 0:
        key = "C1same"
    text = HEADLINES.get(key, "")
    for q in c.quantities:
        text = text.replace("{" + q.id + "}", q.text())
    text = re.sub(r"(\S+) … \1(?=\s|$)", r"\1", text)  # "1.18 … 1.18" -> "1.18"
    return f"**{c.id} {c.verdict}** — {c.claim}: {text}."


def comment(claims):
    """A few generated sentences interpreting the numbers (no hand-written numbers)."""
    by = {c.id: c for c in claims}
    out = []
    c4, c1 = by.get("C4"), by.get("C1")
    if c4:
        v = c4.values
        if all(math.isfinite(v.get(k, math.nan)) for k in ("C4.alpha_min", "C4.dimer_alpha_min")):
            end = c1.values.get("C1.end_min", math.nan) if c1 else math.nan
            where = ""
            if math.isfinite(end):
                where = (f", {'at or above' if v['C4.alpha_min'] >= end else 'below'} the end of "
                         f"the dimer regime (α = {end:.3g})")
            near = abs(v["C4.dimer_alpha_min"] - rc.PAPER_FRONT_MINIMUM) <= 0.03
            out.append(
                f"Front velocity (C4): over 1.01 ≤ α ≤ 2 the smallest velocity, "
                f"{c4.quantity('C4.vmin').text()}, is at α = {v['C4.alpha_min']:.3g}{where}. "
                f"Inside the dimer regime the velocity has its own minimum, "
                f"{c4.quantity('C4.dimer_vmin').text()} at α = {v['C4.dimer_alpha_min']:.3g}, "
                + ("within 0.03 of" if near else "not within 0.03 of")
                + f" the paper's ≈ {rc.PAPER_FRONT_MINIMUM}. From the overall minimum down to "
                f"α ≤ {rc.PAPER_FRONT_MINIMUM - 0.02:.2f} the velocity rises by a factor "
                f"{v['C4.rise']:.3g}.")
    c2 = by.get("C2")
    if c2:
        v = c2.values
        if math.isfinite(v.get("C2.b_ratio", math.nan)):
            out.append(
                f"First fragment (C2): L1 is the same for every n wherever several n can be "
                f"compared (fraction {v['C2.agree']:.3g}); one exponential describes it only "
                f"roughly (R² = {v['C2.r2']:.3g}): it grows in steps, with a slope "
                f"b = {v['C2.b_low']:.3g} below α = 1.5 and {v['C2.b_high']:.3g} above "
                "(figure 2's own fit: next paragraph).")
    return out


# --- the end rule ------------------------------------------------------------------------------

END_N = 32


def end_rule_rows(ctx, paper_df):
    """Data of the settled-rule sweep at n = 32 (the paper's α grid) with, per run, the
    fragments the paper's rule gives (summary.json paper_end) and those of the settled end."""
    from sweeps import grids
    from sweeps import studies
    alphas = studies.TINY_ALPHAS if ctx.tiny else grids.PAPER_ALPHAS
    data = ctx.sweep("report-settled", {"alpha": grids.expand(alphas), "n": [str(END_N)]},
                     {"end": "settled"})
    study = {round(float(r["alpha_requested"]), 9): str(r["fragment_lengths"])
             for _, r in paper_df[paper_df["n"] == END_N].iterrows()}
    rows = []
    for _, r in data.df.sort_values("alpha").iterrows():
        summ = json.loads((data.run_dir(r["run"]) / "summary.json").read_text())
        pe = summ.get("paper_end") or {}
        frag = pe.get("fragment_lengths")
        n = int(r["n"])
        paper_frag = " ".join(map(str, frag)) if frag is not None else ""
        key = round(float(r["alpha_requested"]), 9)
        rows.append({"run": r["run"], "n": n, "alpha_requested": r["alpha_requested"],
                     "alpha": r["alpha"], "ended_by": summ.get("ended_by"),
                     "settled_fragment_lengths": str(r["fragment_lengths"]),
                     "settled_broken_fraction": float(r["broken_fraction"]),
                     "settled_first_fragment_length": int(r["first_fragment_length"]),
                     "paper_fragment_lengths": paper_frag,
                     "paper_broken_fraction": (pe["n_broken"] / (n - 1)
                                               if pe.get("n_broken") is not None else math.nan),
                     "paper_first_fragment_length": (frag[1] if len(frag) > 1 else frag[0])
                     if frag else math.nan,
                     "changed": int(paper_frag != str(r["fragment_lengths"])),
                     "paper_rule_as_study": (int(study[key] == paper_frag) if key in study
                                             else math.nan)})
    df = pd.DataFrame(rows)
    return ctx.write_data("end_rules", df), df


def end_rule_claim(file):
    high = 2.5
    qs = [Q("E.total", f"runs, n = {END_N}, run on to the settled end", "", ".0f", file=file,
            column="changed", agg="count"),
          Q("E.changed", "runs whose fragments differ between the two rules", "", ".0f",
            file=file, column="changed", agg="count", query="changed == 1"),
          Q("E.first_changed", "smallest α whose fragments differ", "", ".3g", file=file,
            column="alpha", agg="min", query="changed == 1"),
          Q("E.first_changed_L1", "runs whose first fragment differs", "", ".0f", file=file,
            column="changed", agg="count",
            query="settled_first_fragment_length != paper_first_fragment_length"),
          Q("E.bf_paper", f"mean broken fraction for α ≥ {high}, the paper's rule", "", ".3f",
            file=file, column="paper_broken_fraction", agg="mean",
            query=f"alpha_requested >= {high}"),
          Q("E.bf_settled", f"mean broken fraction for α ≥ {high}, settled", "", ".3f",
            file=file, column="settled_broken_fraction", agg="mean",
            query=f"alpha_requested >= {high}"),
          Q("E.bf_ratio", f"mean broken fraction for α ≥ {high}, settled / the paper's rule", "", ".3g", derived="ratio",
            of=["E.bf_settled", "E.bf_paper"]),
          Q("E.as_study", "runs whose paper-rule fragments equal those of the study paper "
            "(a consistency check)", "", ".0f", file=file, column="changed", agg="count",
            query="paper_rule_as_study == 1")]
    tests = [Test("the outcome does not depend on when the run stops: no run's fragments "
                  "change from the paper's rule to the settled end", "E.changed", "==", 0),
             Test(f"the broken fraction for α ≥ {high} changes by less than 10 %",
                  "E.bf_ratio", "<=", 1.1)]
    return rc.Claim("E1", "the paper's end rule (stop when the last bridge's spheres touch, or "
                    "every gap has closed) gives the final fragments", qs, tests,
                    figure="fig1b_final_configurations")


def end_rule_blocks(ctx, paper_df):
    from sweeps import grids
    file, df = end_rule_rows(ctx, paper_df)
    claim = end_rule_claim(file).evaluate(ctx.out)
    v = claim.values
    blocks = [Paragraph(
        "**End rule.** The paper stops a run when the spheres of the last bridge touch "
        "(the paper's rule, used for every number above); `--end settled` runs on until no "
        "bridge can break any more (docs/end-rule.md). The same chains at n = "
        f"{END_N} under both rules (sweep report-settled, data/end_rules.csv): "
        f"{v['E.changed']:.0f} of {v['E.total']:.0f} runs [E.changed, E.total] end with other "
        "fragments when run on"
        + (f", the first at α = {v['E.first_changed']:.3g} [E.first_changed]"
           if math.isfinite(v.get("E.first_changed", math.nan)) else "")
        + f"; the first fragment changes in {v['E.first_changed_L1']:.0f} [E.first_changed_L1]; "
        f"for α ≥ 2.5 the mean broken fraction is {v['E.bf_paper']:.3f} under the paper's "
        f"rule and {v['E.bf_settled']:.3f} settled, a factor {v['E.bf_ratio']:.3g} "
        "[E.bf_ratio]. The paper's rule is what the paper reports, so the claims above use "
        "it; the settled fragments are what the chain ends as.")]
    fig1b = {round(a, 9) for a in grids.FIG1B_ALPHAS}
    rows = []
    for _, r in df.iterrows():
        if round(float(r["alpha_requested"]), 9) in fig1b or r["changed"]:
            rows.append([f"{r['alpha_requested']:g}" + (" (fig. 1b)" if round(float(
                r["alpha_requested"]), 9) in fig1b else ""),
                "[" + ", ".join(str(r["paper_fragment_lengths"]).split()) + "]",
                "[" + ", ".join(str(r["settled_fragment_lengths"]).split()) + "]",
                f"{r['paper_broken_fraction']:.3f} → {r['settled_broken_fraction']:.3f}",
                "**changed**" if r["changed"] else "same"])
    blocks.append(Table(["α", "fragments, the paper's rule", "fragments, settled",
                         "broken fraction (paper's → settled)", ""], rows,
                        f"n = {END_N}: the α of the paper's fig. 1b and every α whose "
                        "fragments change"))
    blocks.append(Table(["test", "result"], [[t.text, f"{t.mark()} [{t.number} {t.op} "
                                              f"{t.threshold:g}]"] for t in claim.tests],
                        f"Does the paper's end rule give the final fragments? Verdict: "
                        f"{claim.verdict}"))
    return blocks, claim


# --- C5, noise -----------------------------------------------------------------------------------

def noise_claim(ctx):
    """C5 from the noise study (numerics.noise_sets / noise_decisions / longest_decided)."""
    from . import numerics
    sets, alpha = numerics.noise_sets(ctx)
    dec = numerics.noise_decisions(sets)
    ctx.facts["noise"] = (sets, alpha, dec)
    longest = numerics.longest_decided(dec)
    rows = []
    for a, (n_ok, n_min, n_max) in sorted(longest.items()):
        g = dec[(dec["noise"] == a) & ~dec["decided_by_cut"]]
        rows.append({"noise": a, "alpha": float(alpha),
                     "longest_decided_n": n_ok if n_ok else math.nan,
                     "first_undecided_n": float(g["n"].min()) if len(g) else math.nan,
                     "n_min_tested": n_min, "n_max_tested": n_max})
    file = ctx.write_data("noise_longest", pd.DataFrame(rows))
    return rc.claim_noise(file, sorted(longest)).evaluate(ctx.out)


def build(ctx):
    """Section 1; its claims go to claims.json as "claims"."""
    data = ctx.study("paper")
    df = data.df
    ns = sorted(int(n) for n in df["n"].unique())
    per_alpha = ctx.write_data("paper_per_alpha", rc.per_alpha_table(df))
    claims = rc.check_claims(data.file, ctx.out, ns, per_alpha)
    claims.append(noise_claim(ctx))
    by = {c.id: c for c in claims}
    sens = rc.sensitivity(data.file, ctx.out, ns, per_alpha,
                          by["C4"].values.get("C4.alpha_min"))
    figs = paper_figures(ctx, data)
    end_blocks, end_claim = end_rule_blocks(ctx, df)
    sec = Section("claims", "1. Paper claims, checked",
                  claims={"claims": claims, "sensitivity": [c for *_, c in sens],
                          "end_rule": [end_claim]})
    sec.p(f"From the study *paper* ({len(df)} runs on the fast engine, bit-identical to the "
          f"YADE plugin, appendix A): n = {', '.join(map(str, ns))}, "
          f"{df['alpha_requested'].nunique()} values of α from {df['alpha'].min():.3g} to "
          f"{df['alpha'].max():.3g}; default model (Bagheri law, Willett rupture distance, "
          "two-sided front criterion with ε = 1e-16, no re-forming bridges, the paper's end "
          "rule). α is the effective value S_r/S0 after the spacing is rounded for exact "
          "equilibrium (SPEC §2). C2 is fitted with one point per α (the median L1 over n, "
          "data/paper_per_alpha.csv), so that α with more chain lengths do not weigh more "
          "(figure 2's fit weighs every run: both are compared below the table). C5 is not a "
          "claim of the paper but this project's test of its “validity verified for all "
          "results”, from the noise study (appendix B).")
    sec.add(claims_table(claims, figs))
    for text in comment(claims):
        sec.add(Paragraph(text))
    sec.add(*two_fits(df, by["C2"]))
    sec.add(sensitivity_table(sens))
    sec.add(*end_blocks)
    for name in PAPER_FIGURES:
        if name in figs:
            sec.add(Figure(figs[name], CAPTIONS[name]))
    movie = paper_movie(ctx, data)
    if movie is not None:
        sec.add(Movie(movie, "The cascade of the n = 32, α = 1.5 chain (the paper's end rule), "
                             "to scale: spheres coloured by fragment, intact bridges in blue, the "
                             "front arrow at ε = 1e-16 (`make figures`: figures/"
                             f"{movie.name})."))
    ctx.facts["claims"] = claims
    ctx.facts["sensitivity"] = sens
    ctx.facts["end_rule"] = end_claim
    ctx.facts["end_rule_rows"] = df
    return sec
