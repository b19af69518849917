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
from .document import Paragraph, render_html, render_md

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


CLAIM_WORDS = {"C1": "dimers for α ≲ 1.15", "C2": "an exponential first fragment",
               "C3": "a broken fraction falling with α",
               "C4": "a front-velocity minimum near α = 1.12",
               "C5": "outcomes valid for every chain length"}


def _fmt(c, qid, fmt=".3g"):
    v = c.values.get(qid) if c else None
    return "n/a" if v is None or v != v else format(v, fmt)


def summary_text(ctx):
    """The human summary: one paragraph written from the computed verdicts and numbers."""
    f = ctx.facts
    cl = {c.id: c for c in f.get("claims", [])}
    by = {}
    for cid, c in cl.items():
        by.setdefault(c.verdict, []).append(f"{CLAIM_WORDS.get(cid, cid)} ({cid})")
    parts = []
    for v, word in (("holds", "reproduced"), ("partly", "reproduced in part"),
                    ("does not hold", "not reproduced by our tests"),
                    ("not testable", "not testable here")):
        if by.get(v):
            parts.append(f"{word}: {', '.join(by[v])}")
    text = ["**In short.** The paper's figures are empty `\\includegraphics{}` in its LaTeX "
            "source, so every comparison here is against the paper's text, not its plots. Of "
            "its claims as we test them, " + "; ".join(parts) + "."]
    c2, c4, c5 = cl.get("C2"), cl.get("C4"), cl.get("C5")
    if c2 and c2.verdict != "holds":
        text.append(f"The first fragment does grow with α and is the same for every n, but one "
                    f"exponential fits ln L1 only with R² = {_fmt(c2, 'C2.r2')} (one point per α), "
                    f"with slopes {_fmt(c2, 'C2.b_low')} below α = 1.5 and "
                    f"{_fmt(c2, 'C2.b_high')} above: the growth is stepwise.")
    if c4 and c4.verdict != "holds":
        text.append(f"The front velocity's smallest value is at α = {_fmt(c4, 'C4.alpha_min')}, "
                    f"not at the paper's 1.12.")
    end = f.get("end_rule")
    if end is not None:
        v = end.values
        text.append(f"The paper stops a run when the last bridge closes; run on until nothing "
                    f"can break, {_fmt(end, 'E.changed', '.0f')} of "
                    f"{_fmt(end, 'E.total', '.0f')} chains at n = 32 end with other fragments "
                    f"(the large-α broken fraction grows by a factor {_fmt(end, 'E.bf_ratio')}); "
                    "every number of the claims uses the paper's rule.")
    num = f.get("contact")
    if num:
        text.append(f"The paper's A = {num['A']:.3g} s gives a restitution e(1 m/s) = "
                    f"{num['e_paper_A']:.3f} with the clipped force ({num['e_unclipped']:.3f} "
                    f"unclipped), not the stated 0.3, which needs A = {num['A_for_0.3']:.3g} s")
        sets = f.get("dissipation")
        if sets:
            labs = list(sets)
            same = [a.id.split("[")[0] for a, b in zip(sets[labs[0]], sets[labs[1]])
                    if a.verdict == b.verdict]
            diff = [a.id.split("[")[0] for a, b in zip(sets[labs[0]], sets[labs[1]])
                    if a.verdict != b.verdict]
            text[-1] += ("; at n = 32 that A leaves the verdicts of "
                         + (", ".join(same) or "none") + " unchanged"
                         + (f" and changes those of {', '.join(diff)}" if diff else "") + ".")
        else:
            text[-1] += "."
    text.append("Beyond the paper the report compares four capillary laws and the exact "
                "Young–Laplace bridge, runs the chain on plain YADE, checks a compiled engine "
                "against the YADE plugin, and gives a theory of the front velocity.")
    if c5:
        hi, lo = _fmt(c5, "C5.n_ok_thermal_high", ".0f"), _fmt(c5, "C5.n_ok_thermal_low", ".0f")
        amp_lo, amp_hi = _noise(c5, "thermal_low"), _noise(c5, "thermal_high")
        span = f"{hi} … {lo}" if lo != "n/a" else hi
        amps = f"{amp_lo} … {amp_hi}" if amp_lo != "n/a" else amp_hi
        text.append(f"What not to trust: the outcome is decided by the cut only in short "
                    f"chains — a displacement noise of {_noise(c5, 'small')} already decides "
                    f"it from n = {_fmt(c5, 'C5.n_bad_small', '.0f')} on, and at a "
                    f"thermal-motion scale ({amps}) only chains up to n = {span} are decided "
                    "by the cut; the paper's long chains are exact-arithmetic results, not "
                    "physical predictions.")
    return " ".join(text)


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
        "the model of SPEC.md. "
        f"Built {started:%Y-%m-%d %H:%M} UTC from the run directories under `{ctx.root}`. "
        f"Verdicts: {verdicts}."),
        Paragraph(summary_text(ctx)),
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
