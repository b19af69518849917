"""Recompute a run's outcome from its raw files, not from summary.json.

    /usr/bin/python3 postprocess/extract.py RUN_DIR [RUN_DIR ...] [--csv FILE]

From events.csv (cut, rupture, reform and front rows), final.csv and the
first snapshot (the initial positions) it rebuilds: which bridges are broken
at the end, the fragments, the first fragment, the broken fraction, the
rupture times, the front arrival time of every bridge for every eps and the
front velocity L / t_{n-1} with L = x_n - x_1 at t = 0 (SPEC.md sections 7
and 8). Works on any run directory of a known schema version, whichever
engine wrote it.
"""
import gzip
import json
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # bootstrap: layout.py
import layout  # noqa: E402,F401  (puts the project's folders on sys.path)

from model import fragments, options, rundir  # noqa: E402
from errors import ParameterError  # noqa: E402

# Schema versions this module reads, and the event/snapshot column names of each.
# (2 adds the summary's own hash; 3 binary snapshots, snapshots.npy, or the CSV of 1 and 2.)
READABLE_SCHEMAS = {1: {"t": "t_s", "x": "x_m"}, 2: {"t": "t_s", "x": "x_m"},
                    3: {"t": "t_s", "x": "x_m"}}


def _schema(run_dir):
    """The column names of a run directory's schema, after checking it is intact: every
    data file has its recorded SHA-256 (and, from schema 2, summary.json its own)."""
    try:
        summary = rundir.read_summary(run_dir)
    except rundir.IncompleteRun as exc:
        raise ParameterError("RUN_DIR", str(exc), "a complete run directory") from None
    version = summary.get("schema_version") if isinstance(summary, dict) else None
    if version not in READABLE_SCHEMAS:
        raise ParameterError("RUN_DIR", f"{run_dir}: unknown or missing schema version "
                             f"{version!r}", "a run directory of schema " +
                             ", ".join(map(str, READABLE_SCHEMAS)))
    try:
        if version == rundir.SUMMARY_SCHEMA_VERSION:
            rundir.check_complete(run_dir)
        else:
            rundir.check_files(run_dir, summary)
    except rundir.IncompleteRun as exc:
        raise ParameterError("RUN_DIR", f"{exc}: refused", "an intact run directory") from None
    return READABLE_SCHEMAS[version]


def initial_positions(run_dir, cols):
    """Sphere positions (m) of the first snapshot, read from the head of the file only."""
    path = rundir.snapshot_file(run_dir)
    if path.suffix == ".npy":
        snaps = np.load(path, mmap_mode="r", allow_pickle=False)
        if not len(snaps) or snaps["step"][0] != 0:
            raise ValueError(f"{path}: the first snapshot is not of step 0")
        return np.array(snaps["x_m"][0], dtype=float)
    x = []
    with gzip.open(path, "rt") as f:
        head = f.readline().strip().split(",")
        i_step, i_x = head.index("step"), head.index(cols["x"])
        for line in f:
            cells = line.split(",")
            if int(cells[i_step]) != 0:
                break
            x.append(float(cells[i_x]))
    return np.array(x)


def recompute(run_dir):
    """The outcome of a run from its raw files, as a dict named like summary.json."""
    cols = _schema(run_dir)
    events = rundir.read_events(run_dir)
    final = rundir.read_final(run_dir)
    x0 = initial_positions(run_dir, cols)
    n = len(final)
    if x0.size != n:
        raise ParameterError("RUN_DIR", f"{run_dir}: first snapshot has {x0.size} spheres, "
                             f"final.csv {n}", "a complete run directory")
    intact = np.ones(n - 1, dtype=bool)
    ruptures = {}
    for kind, bridge, t in zip(events.kind, events.bridge, events[cols["t"]]):
        b = int(bridge) - 1
        if kind in ("cut", "rupture"):
            intact[b] = False
            if kind == "rupture":
                ruptures.setdefault(int(bridge), float(t))
        elif kind == "reform":
            intact[b] = True
    front = events[events.kind == "front"]
    length = x0[-1] - x0[0]
    by_eps, t_last = {}, {}
    for eps, rows in front.groupby("eps"):
        first = rows.groupby("bridge")[cols["t"]].min()
        t = float(first.get(n - 1, math.nan))
        key = f"{eps:g}"
        t_last[key] = t if math.isfinite(t) else None
        by_eps[key] = length / t if math.isfinite(t) and t > 0 else None
    ids = fragments.fragment_ids(intact)
    return {
        "n": n,
        "length": length,
        "n_broken": int(np.count_nonzero(~intact)),
        "broken_fraction": fragments.broken_fraction(intact),
        "fragment_lengths": fragments.fragment_lengths(intact),
        "first_fragment_length": fragments.first_fragment_length(intact),
        "fragments_match_final_csv": bool(np.array_equal(ids, final.fragment.to_numpy())),
        "ruptures": sorted(([b, t] for b, t in ruptures.items()), key=lambda r: (r[1], r[0])),
        "front_time_by_eps": t_last,
        "front_velocity_by_eps": by_eps,
    }


def main(argv):
    ap = options.Parser(prog="postprocess/extract.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", metavar="RUN_DIR", help="run directories")
    ap.add_argument("--csv", help="write one row per run to this CSV file instead of JSON lines")
    try:
        args = ap.parse_args(argv)
        if args.csv is not None:
            problem = ("is a directory" if Path(args.csv).is_dir()
                       else rundir.creatable_problem(Path(args.csv).parent))
            if problem:
                raise ParameterError("--csv", f"{args.csv}: {problem}", "a file path in a "
                                     "writable directory")
        results = []
        for r in args.runs:
            try:
                results.append(dict(run=str(r), **recompute(r)))
            except OSError as exc:
                raise ParameterError("RUN_DIR", f"{r}: cannot read {exc.filename or r}: "
                                     f"{exc.strerror or exc}", "a complete run directory") from None
            except (ValueError, KeyError, IndexError, EOFError) as exc:  # damaged content
                if isinstance(exc, ParameterError):
                    raise
                raise ParameterError("RUN_DIR", f"{r}: unreadable data ({type(exc).__name__}: "
                                     f"{exc})", "an intact run directory") from None
    except ParameterError as exc:
        options.fail(exc)
        return 2
    if args.csv:
        import pandas as pd
        rows = []
        for r in results:
            row = {k: v for k, v in r.items() if not isinstance(v, (dict, list))}
            row["fragment_lengths"] = " ".join(map(str, r["fragment_lengths"]))
            row.update({f"front_velocity_eps_{e}": v for e, v in r["front_velocity_by_eps"].items()})
            rows.append(row)
        try:
            rundir.atomic_write_text(args.csv, pd.DataFrame(rows).to_csv(index=False))
        except OSError as exc:
            print(f"error: --csv: cannot write {args.csv}: {exc.strerror or exc}",
                  file=sys.stderr)
            return 1
    else:
        for r in results:
            print(json.dumps(r))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
