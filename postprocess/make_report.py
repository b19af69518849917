"""The comparison report: one self-contained HTML page and the same content as Markdown.

    /usr/bin/python3 postprocess/make_report.py [--tiny] [--out report] [--jobs 2]
        [--root runs/sweeps] [--results results] [--crosscheck results] [--no-yade]

Writes <out>/index.html (self-contained), report.md with its PNGs, claims.json
(every traced number with its source, tests and verdicts) and data/*.csv
(the rows used), running what is missing through the sweep machinery. --tiny
uses the studies' tiny CI grids in a temporary runs root. What the report
holds and how it is built: docs/report.md.
"""
import argparse
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # bootstrap: layout.py
import layout  # noqa: E402,F401  (puts the project's folders on sys.path)

from postprocess.report import build  # noqa: E402

REBUILD = "make report    # = /usr/bin/python3 postprocess/make_report.py --jobs 2"
REBUILD_TINY = "/usr/bin/python3 postprocess/make_report.py --tiny"


def build_parser():
    ap = argparse.ArgumentParser(
        prog="postprocess/make_report.py",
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
    ap.add_argument("--crosscheck", type=Path, default=layout.RESULTS,
                    help="directory holding crosscheck.csv and convergence.csv (default: "
                         "results/, made by `make crosscheck`)")
    ap.add_argument("--no-yade", action="store_true",
                    help="do not run YADE for section 3 (the section then says so)")
    return ap


def resolve_dirs(args, scratch=None):
    """(out, root, results) with the defaults of the mode; scratch: a temporary directory
    for the tiny mode's runs when --root is not given."""
    out = args.out or layout.ROOT / "report"
    root = args.root or (Path(scratch) / "runs" if args.tiny and scratch else
                         layout.RUNS / "sweeps")
    results = args.results or (root.parent / f"{root.name}-results" if args.tiny
                               else layout.RESULTS)
    return Path(out).resolve(), Path(root).resolve(), Path(results).resolve()


def main(argv=None):
    args = build_parser().parse_args(argv)
    if args.jobs < 1:
        print("error: --jobs: must be >= 1", file=sys.stderr)
        return 2
    scratch = None
    if args.tiny and args.root is None:
        scratch = tempfile.TemporaryDirectory(prefix="report-tiny-")
    try:
        out, root, results = resolve_dirs(args, scratch.name if scratch else None)
        return build.build(out, root, results, args.crosscheck.resolve(), tiny=args.tiny,
                           jobs=args.jobs, run_yade=not args.no_yade,
                           rebuild=REBUILD_TINY if args.tiny else REBUILD)
    finally:
        if scratch is not None:
            scratch.cleanup()


if __name__ == "__main__":
    sys.exit(main())
