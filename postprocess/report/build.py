"""Build the report: every module of SECTIONS in order, then the page, the Markdown and
claims.json, staged next to `out` and renamed onto it when complete."""
import datetime
import json
import os
import shutil
import time
import uuid

from .. import paper_figures
from model import provenance  # model/provenance.py
from model import rundir

from . import (appendix, claims, contact, engines, liggghts, models, native, numerics, paper,
               theory, yade_laws)
from . import provenance as provenance_section
from .context import Context, log
from .document import Items, Paragraph, Table, render_html, render_md

TITLE = "Cascade crack in a chain of beads: model comparison report"
MARKER = ".report-dir"      # marks a directory the builder made (safe to replace)
# the sections in page order: each module's build(ctx) returns a document.Section. The
# claims, then the model comparisons, then the theory; engines, numerics, every number of
# the claims, parameters/CLI/provenance as appendices (appendix reads what paper found).
SECTIONS = (paper, models, native, yade_laws, liggghts, contact, theory, engines, numerics,
            appendix, provenance_section)


def check_out(out):
    """Refuse to replace a directory the builder did not make."""
    if out.exists() and (not out.is_dir() or (any(out.iterdir())
                                              and not (out / MARKER).exists())):
        raise SystemExit(f"error: --out: {out} exists and is not a report directory "
                         f"(no {MARKER}); choose another --out")


CLAIM_WORDS = {"C1": "the paper: for α ≲ 1.15 about half the bridges break (dimers), "
                     "independent of n",
               "C2": "the paper: the first fragment grows nearly exponentially with α, "
                     "independent of n",
               "C3": "the paper: the broken fraction falls with α",
               "C4": "the paper: the front velocity falls from α = 2 to a minimum near "
                     "α = 1.12 and rises sharply below",
               "C5": "this project's test (not a claim of the paper): the cut, not the "
                     "initial noise, decides the outcome for every n up to 256"}
# one line per claim for the summary table: {quantity id} -> its value with unit
ONE_LINE = {"C1": "broken fraction {C1.bf_min} … {C1.bf_max} at every α ≤ 1.15; dimers end at "
                  "α = {C1.end_min} … {C1.end_max} over n",
            "C2": "the same L1 for every n at a fraction {C2.agree} of the α; but slope "
                  "b = {C2.b_low} below α = 1.5, {C2.b_high} above: stepwise growth",
            "C3": "rank correlation of the broken fraction with α ≤ {C3.rho_max} for every n",
            "C4": "smallest velocity {C4.vmin} at α = {C4.alpha_min}; {C4.rise} times faster "
                  "at α ≤ 1.10",
            "C5": "a noise of {small} decides the outcome from n = {C5.n_bad_small} on; "
                  "thermal noise ({thermal}) only up to n = {span}"}
VERDICT_WORDS = (("holds", "hold"), ("partly", "hold in part"),
                 ("does not hold", "do not hold"), ("not testable", "cannot be tested"))


def _fmt(c, qid, fmt=".3g"):
    v = c.values.get(qid) if c else None
    return "n/a" if v is None or v != v else format(v, fmt)


def one_line(c):
    """The summary table's line of claim c, its numbers from the claim's quantities."""
    import re
    text = ONE_LINE.get(c.id, "")
    if c.id == "C5":
        hi, lo = _fmt(c, "C5.n_ok_thermal_high", ".0f"), _fmt(c, "C5.n_ok_thermal_low", ".0f")
        amp_lo, amp_hi = _noise(c, "thermal_low"), _noise(c, "thermal_high")
        text = (text.replace("{small}", _noise(c, "small"))
                .replace("{thermal}", f"{amp_lo} … {amp_hi}" if amp_lo != "n/a" else amp_hi)
                .replace("{span}", f"{hi} … {lo}" if lo != "n/a" else hi))
    for q in c.quantities:
        text = text.replace("{" + q.id + "}", q.text())
    return re.sub(r"(\S+) … \1(?=[\s;,:)]|$)", r"\1", text)   # "1.18 … 1.18" -> "1.18"


def summary_blocks(ctx):
    """The summary at the top: a few short sentences, the table of verdicts, then one
    line per further finding; written from the computed verdicts and numbers."""
    from .claims import PROJECT_TESTS
    f = ctx.facts
    cl = {c.id: c for c in f.get("claims", [])}
    paper = [c for c in cl.values() if c.id not in PROJECT_TESTS]
    counts = [f"{sum(c.verdict == v for c in paper)} {word}" for v, word in VERDICT_WORDS
              if any(c.verdict == v for c in paper)]
    own = [c for c in cl.values() if c.id in PROJECT_TESTS]
    lead = ["**In short.** The paper's figures are empty `\\includegraphics{}` in its LaTeX "
            "source, so every comparison here is against its text.",
            f"Of its {len(paper)} claims, by our tests, " + ", ".join(counts) + "."]
    if own:
        lead.append("This project adds its own test of the paper's “validity verified for "
                    "all results” (" + ", ".join(f"{c.id}: {c.verdict}" for c in own) + ").")
    lead.append("One line each below; section 1 has every test and number.")
    table = Table(["", "claim", "verdict", "in one line"],
                  [[f"**{c.id}**", CLAIM_WORDS.get(c.id, c.claim), f"**{c.verdict}**",
                    one_line(c)] for c in cl.values()],
                  "The claims checked (section 1; every number with its source in appendix C)")
    items = []
    c4 = cl.get("C4")
    if c4 and c4.verdict != "holds":
        items.append(f"The front velocity's smallest value is at α = {_fmt(c4, 'C4.alpha_min')}, "
                     "not at the paper's 1.12.")
    end = f.get("end_rule")
    if end is not None:
        items.append(f"Run on until nothing can break (`--end settled`) instead of the paper's "
                     f"stop, {_fmt(end, 'E.changed', '.0f')} of {_fmt(end, 'E.total', '.0f')} "
                     "chains at n = 32 end with other fragments; the claims use the paper's "
                     "rule.")
    num = f.get("contact")
    if num:
        line = (f"The paper's A = {num['A']:.3g} s gives a restitution e(1 m/s) = "
                f"{num['e_paper_A']:.3f} with the clipped force ({num['e_unclipped']:.3f} "
                f"unclipped), not the stated 0.3 (that needs A = {num['A_for_0.3']:.3g} s)")
        sets = f.get("dissipation")
        if sets:
            labs = list(sets)
            same = [a.id.split("[")[0] for a, b in zip(sets[labs[0]], sets[labs[1]])
                    if a.verdict == b.verdict]
            diff = [a.id.split("[")[0] for a, b in zip(sets[labs[0]], sets[labs[1]])
                    if a.verdict != b.verdict]
            line += ("; at n = 32 that A leaves the verdicts of " + (", ".join(same) or "none")
                     + " unchanged" + (f" and changes those of {', '.join(diff)}" if diff
                                       else ""))
        items.append(line + ".")
    c5 = cl.get("C5")
    if c5:
        items.append("What not to trust: the paper's long chains are exact-arithmetic results, "
                     "not physical predictions (C5).")
    items.append("Beyond the paper: four capillary laws and the exact Young–Laplace bridge, "
                 "the chain on plain YADE and on LIGGGHTS, a compiled engine checked against "
                 "the YADE plugin, a theory of the front velocity.")
    return [Paragraph(" ".join(lead)), table, Items(items)]


def _noise(c5, key):
    q = next((q for q in c5.quantities if q.id == f"C5.n_ok_{key}"), None)
    if q is None:
        return "n/a"
    return q.source["query"].split("==")[1].strip() + " m"


def method_text():
    """The method, stated once: integrator, time step, contact time, initial spacing."""
    from model import parameters
    d = parameters.derive(parameters.ChainParams())
    return ("**Method.** Every run integrates the chain with YADE's leapfrog scheme (the YADE "
            "plugin, and the compiled fast engine, which agrees with it bit for bit): forces at "
            "x(t_k) with velocities v(t_k − dt/2). The time step is the Hertz contact time at "
            "the fastest impact divided by 50, t_c = 3.218 (m_eff²/(ρ² v))^(1/5) (the 2.87 of "
            "SPEC §10 belongs to the same law written with E* and R); at the defaults "
            f"v_ref = {d.v_ref:.3g} m/s, t_c = {d.t_contact:.3g} s, dt = {d.dt:.3g} s. The "
            "initial spacing is rounded to 24 significant bits so that every interior sphere "
            "feels exactly zero force before the cut.")


def intro(ctx, verdicts, started):
    mode = ("**TINY CI MODE**: every study ran on its tiny grid (a handful of runs, n = 16 "
            "for most); the numbers below check the machinery, not the physics. "
            if ctx.tiny else "")
    return [Paragraph(
        f"{mode}Reproduction of Bagheri & Pöschel, *Cascade Crack in Chain of Beads*, with "
        "the model of docs/model.md (numbered as the issue giver's specification). "
        f"Built {started:%Y-%m-%d %H:%M} UTC from the run directories under `{ctx.root}`."),
        *summary_blocks(ctx),
        Paragraph(method_text()),
        Paragraph("Every number of the claims and robustness tables carries its source "
                  "(file in data/, column, row filter, aggregation; appendix C and "
                  "claims.json); sentences that interpret numbers are generated from them by "
                  "the rules stated next to them.")]


def build_sections(ctx):
    """build(ctx) of every module of SECTIONS, in order, timed."""
    sections = []
    for module in SECTIONS:
        t0 = time.perf_counter()
        sec = module.build(ctx)
        sections.append(sec)
        ctx.timings[f"section {sec.id}"] = time.perf_counter() - t0
        log(f"section {sec.id}: {time.perf_counter() - t0:.1f} s")
    return sections


def write_outputs(stage, sections, ctx, started):
    """index.html, report.md, claims.json and the marker into the staging directory;
    returns the verdicts line."""
    claim_sets = {k: v for sec in sections for k, v in sec.claims.items()}
    verdicts = claims.summary_line(claim_sets.get("claims", []))
    head = intro(ctx, verdicts, started)
    rundir.atomic_write_text(stage / "index.html", render_html(TITLE, head, sections))
    rundir.atomic_write_text(stage / "report.md", render_md(TITLE, head, sections))
    doc = claims.claims_json(claim_sets, {"timings_s": ctx.timings, "tiny": ctx.tiny,
                                          "built": started.isoformat(),
                                          "version": provenance.project_version()})
    rundir.atomic_write_text(stage / "claims.json", json.dumps(doc, indent=2) + "\n")
    (stage / MARKER).write_text("made by postprocess/make_report.py\n")
    return verdicts


def swap_into_place(stage, out):
    """Rename the complete staging directory onto out (the old one removed)."""
    old = None
    if out.exists():
        old = out.with_name(f".{out.name}.old-{os.getpid()}-{uuid.uuid4().hex[:8]}")
        os.rename(out, old)
    os.rename(stage, out)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def build(out, root, results, crosscheck, tiny=False, jobs=2, run_yade=True, rebuild=""):
    """Build the whole report into a staging directory and rename it onto `out`
    (the other arguments: those of Context)."""
    check_out(out)
    started = datetime.datetime.now(datetime.timezone.utc)
    t0 = time.perf_counter()
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = out.with_name(f".{out.name}.tmp-{os.getpid()}-{uuid.uuid4().hex[:8]}")
    stage.mkdir()
    try:
        ctx = Context(stage, root, results, crosscheck, tiny=tiny, jobs=jobs,
                      run_yade=run_yade, rebuild=rebuild)
        paper_figures.use_style()
        sections = build_sections(ctx)
        ctx.timings["total"] = time.perf_counter() - t0
        verdicts = write_outputs(stage, sections, ctx, started)
        swap_into_place(stage, out)
    finally:
        if stage.exists():
            shutil.rmtree(stage, ignore_errors=True)
    log(f"{out}/index.html, report.md, claims.json: {time.perf_counter() - t0:.1f} s; "
        f"verdicts: {verdicts}")
    return 0
