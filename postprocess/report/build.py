"""Build the report: every module of SECTIONS in order, then the page, the Markdown and
claims.json, staged next to `out` and renamed onto it when complete."""
import datetime
import json
import os
import shutil
import time
import uuid

import paper_figures
import provenance  # model/provenance.py
import rundir

from . import claims, contact, engines, models, native, numerics, paper, theory
from . import provenance as provenance_section
from .context import Context, log
from .document import Items, Paragraph, render_html, render_md

TITLE = "Cascade crack in a chain of beads: model comparison report"
MARKER = ".report-dir"      # marks a directory the builder made (safe to replace)
# the sections in page order: each module's build(ctx) returns a document.Section
SECTIONS = (paper, models, theory, native, engines, numerics, contact, provenance_section)


def check_out(out):
    """Refuse to replace a directory the builder did not make."""
    if out.exists() and (not out.is_dir() or (any(out.iterdir())
                                              and not (out / MARKER).exists())):
        raise SystemExit(f"error: --out: {out} exists and is not a report directory "
                         f"(no {MARKER}); choose another --out")


def intro(ctx, verdicts, started):
    mode = ("**TINY CI MODE**: every study ran on its tiny grid (a handful of runs, n = 16 "
            "for most); the numbers below check the machinery, not the physics. "
            if ctx.tiny else "")
    return [Paragraph(
        f"{mode}Reproduction of Bagheri & Pöschel, *Cascade Crack in Chain of Beads*, with "
        "the model of SPEC.md: what holds of the paper's claims, how much depends on the "
        "capillary law, what plain YADE gives, and how far the numbers can be trusted. "
        f"Built {started:%Y-%m-%d %H:%M} UTC from the run directories under `{ctx.root}`. "
        f"Verdicts: {verdicts}."),
        Paragraph("**Summary** (generated from the sections below):"), Items(ctx.summary),
        Paragraph("Every number of the claims and robustness tables carries its source "
                  "(file in data/, column, row filter, aggregation; see claims.json); sentences "
                  "that interpret numbers are generated from them by the rules stated next to "
                  "them.")]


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
