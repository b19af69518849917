"""The comparison report: one self-contained HTML page and the same content as Markdown.

    /usr/bin/python3 postprocess/report.py [--tiny] [--out report] [--jobs 2]
        [--root runs/sweeps] [--results results]

Builds, from results on disk (running what is missing through the sweep
machinery: sweeps/studies.py `ensure`, the report's own small sweeps, and
YADE for the plain-YADE chains),

    <out>/index.html     self-contained: images as data: URIs, inline CSS, no scripts
    <out>/report.md      the same content, PNGs next to it
    <out>/*.png          every figure
    <out>/claims.json    every number of the claims and robustness tables with its
                         source (CSV file, column, row filter, aggregation), the
                         tests and verdicts; tests/test_report.py recomputes them
    <out>/data/*.csv     the rows of every study the report used (the files the
                         sources refer to)

Sections: 1 paper claims, 2 capillary models, 3 plain YADE, 4 engines,
5 numerics, 6 contact, 7 parameters and provenance. --tiny uses the
studies' tiny CI grids in a temporary runs root (unless --root is given) and
says so on the page. The output directory is built next to --out and
renamed into place when complete, so --out is always a whole report (it
must be a report directory or not exist).
"""
import argparse
import datetime
import json
import os
import shutil
import sys
import tempfile
import time
import uuid
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for sub in ("contact-laws", "postprocess", "fast-engine", "sweeps"):
    if str(ROOT / sub) not in sys.path:
        sys.path.insert(0, str(ROOT / sub))

import runio  # noqa: E402
from report_context import Context, log  # noqa: E402
from report_doc import Items, Paragraph, render_html, render_md  # noqa: E402

TITLE = "Cascade crack in a chain of beads: model comparison report"
MARKER = ".report-dir"      # marks a directory this script made (safe to replace)
REBUILD = "make report    # = /usr/bin/python3 postprocess/report.py --jobs 2"
SECTION_BUILDERS = ("report_paper", "report_models", "report_native", "report_engines",
                    "report_numerics", "report_contact", "report_provenance")


def build_parser():
    ap = argparse.ArgumentParser(
        prog="postprocess/report.py",
        description="Build the comparison report (report/index.html, self-contained, and "
                    "report/report.md with its PNGs) from the studies' results, running "
                    "what is missing.",
        epilog="Tiny mode (--tiny) is for CI: the studies' tiny grids, a temporary runs root, "
               "one short plain-YADE chain. Rebuild the full page with: make report")
    ap.add_argument("--tiny", action="store_true",
                    help="use the tiny CI grids of every study (seconds, not minutes)")
    ap.add_argument("--out", type=Path, default=None,
                    help="output directory (default: report/ of the project; replaced as a "
                         "whole, must be a report directory or not exist)")
    ap.add_argument("--jobs", type=int, default=2, help="parallel workers (default: 2)")
    ap.add_argument("--root", type=Path, default=None,
                    help="directory of the sweeps' run directories (default: runs/sweeps; "
                         "with --tiny a new temporary directory)")
    ap.add_argument("--results", type=Path, default=None,
                    help="directory of the studies' aggregate CSVs (default: results/; with "
                         "--tiny the runs root's sibling 'results')")
    ap.add_argument("--crosscheck", type=Path, default=ROOT / "results",
                    help="directory holding crosscheck.csv and convergence.csv (default: "
                         "results/, made by `make crosscheck`)")
    ap.add_argument("--no-yade", action="store_true",
                    help="do not run YADE for section 3 (the section then says so)")
    return ap


def resolve_dirs(args, scratch=None):
    """(out, root, results) with the defaults of the mode; scratch: a temporary directory
    for the tiny mode's runs when --root is not given."""
    out = args.out or ROOT / "report"
    if args.tiny and args.root is None:
        args.root = Path(scratch) / "runs"
    root = args.root or ROOT / "runs" / "sweeps"
    results = args.results or (root.parent / f"{root.name}-results" if args.tiny
                               else ROOT / "results")
    return Path(out).resolve(), Path(root).resolve(), Path(results).resolve()


def check_out(out):
    """Refuse to replace a directory this script did not make."""
    if out.exists() and (not out.is_dir() or (any(out.iterdir())
                                              and not (out / MARKER).exists())):
        raise SystemExit(f"error: --out: {out} exists and is not a report directory "
                         f"(no {MARKER}); choose another --out")


def intro(ctx, claims_summary, started):
    mode = ("**TINY CI MODE**: every study ran on its tiny grid (a handful of runs, n = 16 "
            "for most); the numbers below check the machinery, not the physics. "
            if ctx.tiny else "")
    return [Paragraph(
        f"{mode}Reproduction of Bagheri & Pöschel, *Cascade Crack in Chain of Beads*, with "
        "the model of SPEC.md: what holds of the paper's claims, how much depends on the "
        "capillary law, what plain YADE gives, and how far the numbers can be trusted. "
        f"Built {started:%Y-%m-%d %H:%M} UTC from the run directories under `{ctx.root}`. "
        f"Verdicts: {claims_summary}."),
        Paragraph("**Summary** (generated from the sections below):"), Items(ctx.summary),
        Paragraph("Every number of the claims and robustness tables carries its source "
                  "(file in data/, column, row filter, aggregation; see claims.json); sentences "
                  "that interpret numbers are generated from them by the rules stated next to "
                  "them.")]


def build_sections(ctx, args):
    """Run every section builder; returns (sections, json extras, claims summary)."""
    import figures  # noqa: F401  (sets the shared figure style, fonts >= 10 pt)
    import report_contact
    import report_engines
    import report_models
    import report_native
    import report_numerics
    import report_paper
    import report_provenance
    sections, extra = [], {}
    t0 = time.perf_counter()
    sec, claims = report_paper.section(ctx)
    sections.append(sec)
    ctx.timings["section 1"] = time.perf_counter() - t0
    steps = [("models", lambda: report_models.section(ctx)),
             ("native", lambda: (report_native.section(ctx, run_yade=not args.no_yade), None)),
             ("engines", lambda: (report_engines.section(ctx, args.crosscheck), None)),
             ("numerics", lambda: (report_numerics.section(ctx, args.crosscheck), None)),
             ("contact", lambda: (report_contact.section(ctx), None)),
             ]
    for name, step in steps:
        t0 = time.perf_counter()
        sec, payload = step()
        sections.append(sec)
        if name == "models":
            extra["robustness"] = [r.to_json() for r in payload]
        ctx.timings[f"section {name}"] = time.perf_counter() - t0
        log(f"section {name}: {time.perf_counter() - t0:.1f} s")
    sections.append(report_provenance.section(ctx, REBUILD if not ctx.tiny else
                                              "/usr/bin/python3 postprocess/report.py --tiny"))
    import report_claims
    return sections, claims, extra, report_paper.summary_line(claims), report_claims


def write_outputs(stage, sections, claims, extra, summary, rc, ctx, started):
    """index.html, report.md, claims.json into the staging directory."""
    head = intro(ctx, summary, started)
    runio.atomic_write_text(stage / "index.html", render_html(TITLE, head, sections))
    runio.atomic_write_text(stage / "report.md", render_md(TITLE, head, sections))
    doc = rc.claims_json(claims, dict(extra, tiny=ctx.tiny, built=started.isoformat(),
                                      version=runio.project_version()))
    runio.atomic_write_text(stage / "claims.json", json.dumps(doc, indent=2) + "\n")
    (stage / MARKER).write_text("made by postprocess/report.py\n")


def swap_into_place(stage, out):
    """Rename the complete staging directory onto out (the old one removed)."""
    old = None
    if out.exists():
        old = out.with_name(f".{out.name}.old-{os.getpid()}-{uuid.uuid4().hex[:8]}")
        os.rename(out, old)
    os.rename(stage, out)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def main(argv=None):
    args = build_parser().parse_args(argv)
    if args.jobs < 1:
        print("error: --jobs: must be >= 1", file=sys.stderr)
        return 2
    scratch = None
    if args.tiny and args.root is None:
        scratch = tempfile.TemporaryDirectory(prefix="report-tiny-")
    try:
        return build(args, *resolve_dirs(args, scratch.name if scratch else None))
    finally:
        if scratch is not None:
            scratch.cleanup()


def build(args, out, root, results):
    """Build the whole report into a staging directory and rename it onto `out`."""
    check_out(out)
    started = datetime.datetime.now(datetime.timezone.utc)
    t0 = time.perf_counter()
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = out.with_name(f".{out.name}.tmp-{os.getpid()}-{uuid.uuid4().hex[:8]}")
    stage.mkdir()
    try:
        ctx = Context(stage, root, results, tiny=args.tiny, jobs=args.jobs)
        sections, claims, extra, summary, rc = build_sections(ctx, args)
        ctx.timings["total"] = time.perf_counter() - t0
        extra["timings_s"] = ctx.timings
        write_outputs(stage, sections, claims, extra, summary, rc, ctx, started)
        swap_into_place(stage, out)
    finally:
        if stage.exists():
            shutil.rmtree(stage, ignore_errors=True)
    log(f"{out}/index.html, report.md, claims.json: {time.perf_counter() - t0:.1f} s; "
        f"verdicts: {summary}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
