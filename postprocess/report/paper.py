"""Section 1 of the report: the paper's claims (SPEC.md section 8), checked.

The paper's figures are drawn by paper_figures.draw from the rows of the study
'paper' (data/paper.csv) into the report directory; the claims come from
claims.check_claims.
"""
import math
import re
from pathlib import Path

import paper_figures as pf

from . import claims as rc
from . import sources as rs
from .document import Figure, Paragraph, Section, Table

PAPER_FIGURES = ("fig1b", "fig2", "fig3", "fig4", "fig5")
CAPTIONS = {
    "fig1b": "Paper fig. 1b: final configurations, n = 32, one row per α; spheres to scale, "
             "one colour per fragment.",
    "fig2": "Paper fig. 2: first fragment length against α for every n (log scale) with the "
            "exponential fit of postprocess/fits.py (filled points fitted; open points have "
            "L1 > (n − 1)/2 and are near the cap L1 = n − 1).",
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


def _numbers_cell(claim):
    lines = []
    for q in claim.quantities:
        lines.append(f"{q.label}: **{q.text()}** [{q.id}]")
    return "\n".join(lines)


def _tests_cell(claim):
    return "\n".join(f"{t.mark()} {t.text} [{t.number} {t.op} {t.threshold:g}]"
                     for t in claim.tests)


def claims_table(claims, figs):
    rows = []
    for c in claims:
        fig = next((k for k, v in pf.STEMS.items() if v == c.figure), "")
        where = fig + ("" if fig in figs else " (not drawn)")
        rows.append([f"**{c.id}** {c.claim}", _numbers_cell(c), _tests_cell(c),
                     f"**{c.verdict}**\n({sum(t.passed is True for t in c.tests)} of "
                     f"{len(c.tests)} tests pass)", where])
    return Table(["paper's claim", "our numbers [id]", "tests (✓ pass, ✗ fail) [number op "
                  "threshold]", "verdict", "figure"], rows,
                 f"The paper's claims (SPEC §8) against our numbers. Verdict rule: "
                 f"{rc.VERDICT_RULE}.")


def sources_table(claims):
    rows = []
    for c in claims:
        for q in c.quantities:
            rows.append([q.id, q.text(), rs.describe(q.source)])
    return Table(["id", "value", "source: file (in the report directory), column, rows, "
                  "aggregation"], rows,
                 "Where every number of the claims table comes from (also in claims.json, "
                 "which tests/test_report.py recomputes from the CSV files)")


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
                f"b = {v['C2.b_low']:.3g} below α = 1.5 and {v['C2.b_high']:.3g} above.")
    return out


def build(ctx):
    """Section 1; its claims go to claims.json as "claims"."""
    data = ctx.study("paper")
    df = data.df
    ns = sorted(int(n) for n in df["n"].unique())
    claims = rc.check_claims(data.file, ctx.out, ns)
    figs = paper_figures(ctx, data)
    sec = Section("claims", "1. Paper claims, checked", claims={"claims": claims})
    sec.p(f"From the study *paper* ({len(df)} runs on the fast engine, bit-identical to the "
          f"YADE plugin, section 4): n = {', '.join(map(str, ns))}, "
          f"{df['alpha_requested'].nunique()} values of α from {df['alpha'].min():.3g} to "
          f"{df['alpha'].max():.3g}; default model (Bagheri law, Willett rupture distance, "
          "two-sided front criterion with ε = 1e-16, no re-forming bridges). "
          "α is the effective value S_r/S0 after the spacing is rounded for exact "
          "equilibrium (SPEC §2).")
    sec.add(claims_table(claims, figs))
    for text in comment(claims):
        sec.add(Paragraph(text))
    for name in PAPER_FIGURES:
        if name in figs:
            sec.add(Figure(figs[name], CAPTIONS[name]))
    sec.add(sources_table(claims))
    ctx.summary += [headline(c) for c in claims]
    return sec
