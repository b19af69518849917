"""The chain on the project's LIGGGHTS models against the fast engine (bit-identical to the
YADE plugin): the figure-1b alphas, both end rules.

    /usr/bin/python3 liggghts/agreement.py [--n 32] [--alphas 1.15,1.2,...] [--ranks 1,2]
                                           [--out results/liggghts_agreement.csv]

For every (alpha, end rule) it runs liggghts/liggghts_chain.py --liggghts-model bagheri
(on each number of MPI ranks) and fast_engine/fast_chain.py with the same options, and
compares: fragments, the bridges that ruptured and their times, every front time of
every eps (events.csv), how and when the run ended. One CSV row per comparison; a
table on stdout. `make liggghts-agreement` runs it; tests/test_liggghts_bagheri.py
runs a subset. Exit 0 if every comparison agrees (fragments equal, times within 1e-6
relative), 1 otherwise, 2 on bad options.
"""
import argparse
import csv
import io
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # bootstrap: layout.py
import layout  # noqa: E402

from model import rundir  # noqa: E402

from liggghts import build  # noqa: E402

PY = "/usr/bin/python3"
ALPHAS = (1.15, 1.2, 1.25, 1.5, 2.0, 2.5, 3.0)
ENDS = ("paper", "settled")
TOLERANCE = 1e-6
COLUMNS = ("n", "alpha", "end", "ranks", "fragments", "same_fragments", "same_ruptures",
           "n_ruptures", "max_rel_rupture_time_diff", "n_front_times", "front_times_equal",
           "max_rel_front_time_diff", "ended_by", "same_end", "steps", "steps_fast",
           "agree", "build")  # no wall times: the same code gives the same table


def front_times(out):
    ev = rundir.read_events(out)
    return {(int(r.bridge), float(r.eps)): float(r.t_s) for r in ev.itertuples()
            if r.kind == "front"}


def compare(lig, fast):
    """The agreement figures of a LIGGGHTS run directory and a fast-engine one (dict)."""
    a, b = rundir.check_complete(lig), rundir.check_complete(fast)
    ra, rb = dict(map(tuple, a["ruptures"])), dict(map(tuple, b["ruptures"]))
    d_rup = max((abs(ra[k] / rb[k] - 1) for k in rb if k in ra and rb[k] > 0), default=0.0)
    fa, fb = front_times(lig), front_times(fast)
    keys = sorted(set(fa) & set(fb))
    d_front = max((abs(fa[k] / fb[k] - 1) for k in keys if fb[k] > 0), default=0.0)
    same_end = (a["ended_by"] == b["ended_by"] and a["steps"] == b["steps"])
    row = {"fragments": " ".join(map(str, a["fragment_lengths"])),
           "same_fragments": a["fragment_lengths"] == b["fragment_lengths"],
           "same_ruptures": sorted(ra) == sorted(rb), "n_ruptures": len(rb),
           "max_rel_rupture_time_diff": d_rup, "n_front_times": len(fb),
           "front_times_equal": sum(fa[k] == fb[k] for k in keys) if set(fa) == set(fb) else -1,
           "max_rel_front_time_diff": d_front, "ended_by": a["ended_by"], "same_end": same_end,
           "steps": a["steps"], "steps_fast": b["steps"], "build": a["liggghts"]["build_hash"]}
    row["agree"] = bool(row["same_fragments"] and row["same_ruptures"] and set(fa) == set(fb)
                        and d_rup < TOLERANCE and d_front < TOLERANCE)
    return row


def run(cmd):
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=layout.ROOT)
    if proc.returncode != 0:
        lines = [ln for ln in proc.stderr.splitlines() if ln.startswith("error")]
        raise RuntimeError(lines[-1] if lines else f"exit {proc.returncode}")


def _floats(text, name):
    try:
        values = [float(v) for v in text.replace(",", " ").split()]
    except ValueError:
        values = []
    if not values or not all(v > 1 for v in values):
        print(f"error: {name}: {text!r} (valid: a comma-separated list of numbers > 1)",
              file=sys.stderr)
        sys.exit(2)
    return values


def main(argv=None):
    ap = argparse.ArgumentParser(prog="/usr/bin/python3 liggghts/agreement.py",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", default="32", help="spheres in the chain (default 32)")
    ap.add_argument("--alphas", default=",".join(f"{a:g}" for a in ALPHAS),
                    help="alpha values (default: the paper's figure 1b)")
    ap.add_argument("--ranks", default="1,2", help="MPI ranks of the LIGGGHTS runs (default 1,2)")
    ap.add_argument("--out", default=str(layout.RESULTS / "liggghts_agreement.csv"),
                    help="CSV file written (atomically)")
    args = ap.parse_args(argv)
    alphas = _floats(args.alphas, "--alphas")
    try:
        n = int(args.n)
        ranks = [int(r) for r in args.ranks.split(",")]
        if n < 3 or not ranks or min(ranks) < 1 or max(ranks) > n:
            raise ValueError
    except ValueError:
        print(f"error: --n/--ranks: {args.n!r}, {args.ranks!r} (valid: n >= 3, ranks 1..n)",
              file=sys.stderr)
        return 2
    if build.binary() is None:
        print("error: liggghts: the project's LIGGGHTS build is not built (valid: make "
              "liggghts-bagheri)", file=sys.stderr)
        return 1
    out = Path(args.out)
    rows = []
    work = Path(tempfile.mkdtemp(prefix="liggghts-agreement-"))
    try:
        from tqdm import tqdm
        cases = [(a, e) for a in alphas for e in ENDS]
        for alpha, end in tqdm(cases, desc="alpha x end rule", file=sys.stderr, ascii=True):
            opts = ["--n", str(n), "--alpha", repr(alpha), "--end", end]
            fast = work / f"fast-{alpha:g}-{end}"
            run([PY, str(layout.ROOT / "fast_engine" / "fast_chain.py"), *opts, "--out", str(fast)])
            for r in ranks:
                lig = work / f"lig-{alpha:g}-{end}-{r}"
                run([PY, str(layout.ROOT / "liggghts" / "liggghts_chain.py"), "--liggghts-model",
                     "bagheri", "--liggghts-ranks", str(r), *opts, "--out", str(lig)])
                rows.append({"n": n, "alpha": alpha, "end": end, "ranks": r,
                             **compare(lig, fast)})
    except RuntimeError as exc:
        print(f"error: run: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted: nothing written", file=sys.stderr)
        return 130
    finally:
        shutil.rmtree(work, ignore_errors=True)
    text = io.StringIO()
    w = csv.DictWriter(text, COLUMNS, lineterminator="\n")
    w.writeheader()
    for row in rows:
        w.writerow({k: (f"{v:.3g}" if isinstance(v, float) and k.startswith("max_") else v)
                    for k, v in row.items()})
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp-{os.getpid()}")
    tmp.write_text(text.getvalue())
    os.replace(tmp, out)
    print(f"{'alpha':>6} {'end':8} {'ranks':5} {'fragments':36} {'ruptures':8} "
          f"{'d_rup':>8} {'fronts equal':>13} {'d_front':>8} agree")
    for r in rows:
        print(f"{r['alpha']:6g} {r['end']:8} {r['ranks']:5d} {r['fragments']:36} "
              f"{r['n_ruptures']:8d} {r['max_rel_rupture_time_diff']:8.2g} "
              f"{r['front_times_equal']:6d}/{r['n_front_times']:<6d} "
              f"{r['max_rel_front_time_diff']:8.2g} {r['agree']}")
    print(f"written: {out}")
    return 0 if all(r["agree"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
