"""Parameter sweeps: resumable, parallel, on one machine or a Dask cluster.

    /usr/bin/python3 sweeps/sweep.py run NAME [--alphas LIST] [--ns LIST]
        [--grid KEY=LIST ...] [--engine fast|yade] [--jobs N]
        [--executor local|dask --scheduler ADDRESS] [chain options ...]
    /usr/bin/python3 sweeps/sweep.py aggregate NAME     # results/NAME.csv
    /usr/bin/python3 sweeps/sweep.py table NAME [...]   # a yade-batch table of the grid

Every grid point is one run directory runs/sweeps/NAME/<engine>-n<N>-a<ALPHA>-<hash>,
the hash covering every input, so a point is done exactly when its directory
is complete (runio.check_complete). A rerun after Ctrl-C, kill -9 or a lost
worker skips complete points, removes leftovers of dead writers and redoes
the rest. Chain options (e.g. --theta-deg 20) apply to every point.
"""
import argparse
import dataclasses
import os
import re
import shutil
import socket
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for sub in ("contact-laws", "postprocess", "fast-engine", "sweeps"):
    if str(ROOT / sub) not in sys.path:
        sys.path.insert(0, str(ROOT / sub))

import grids  # noqa: E402
import parameters  # noqa: E402
import runio  # noqa: E402
from errors import ParameterError  # noqa: E402

RUNS_ROOT = ROOT / "runs" / "sweeps"
RESULTS = ROOT / "results"
SWEEP_SNAPSHOT_EVERY = 1000
BATCH_MAX = 12
YADE_TIMEOUT = 6 * 3600
DASK_RETRIES = 2


@dataclasses.dataclass
class Point:
    """One grid point: validated parameters and its run directory."""
    params: parameters.ChainParams
    output: parameters.OutputOptions
    engine: str

    @property
    def out(self):
        return self.output.out


def build_points(name, engine, axes, fixed, root=RUNS_ROOT):
    """Validated Points of a sweep (ParameterError names the first bad value)."""
    out = []
    for mapping in grids.points(axes, fixed):
        mapping = dict(mapping)
        mapping.setdefault("snapshot_every", SWEEP_SNAPSHOT_EVERY)
        mapping.pop("out", None)
        p, o = parameters.from_mapping(mapping)
        parameters.derive(p)  # dt and table checks too, before anything runs
        run_dir = Path(root) / name / runio.run_name(p.to_dict(), engine)
        out.append(Point(p, dataclasses.replace(o, out=str(run_dir)), engine))
    return out


def _pid_alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def clean_leftovers(sweep_dir):
    """Remove temporary directories of writers that died on this host."""
    removed = 0
    if not Path(sweep_dir).is_dir():
        return removed
    host = socket.gethostname()
    for entry in Path(sweep_dir).iterdir():
        parsed = runio.parse_temp_name(entry.name)
        if parsed and parsed[1] == host and not _pid_alive(parsed[2]):
            shutil.rmtree(entry, ignore_errors=True)
            removed += 1
    return removed


def pending(points):
    """(points still to run, number already complete); incomplete directories are removed."""
    todo, done = [], 0
    for pt in points:
        path = Path(pt.out)
        if path.exists():
            if runio.is_complete(path):
                done += 1
                continue
            shutil.rmtree(path, ignore_errors=True)  # partial or corrupted: redo
        todo.append(pt)
    return todo, done


def make_tasks(points, jobs):
    """Group points into tasks: fast-engine points in batches of similar size."""
    tasks = []
    yade = [p for p in points if p.engine == "yade"]
    tasks += [[p] for p in yade]
    fast = sorted((p for p in points if p.engine == "fast"),
                  key=lambda p: (p.params.front_eps, p.params.n, p.params.alpha))
    size = max(1, min(BATCH_MAX, -(-len(fast) // max(1, 4 * jobs))))
    group = []
    for p in fast:
        if group and (len(group) >= size or p.params.front_eps != group[0].params.front_eps
                      or p.params.n != group[0].params.n):
            tasks.append(group)
            group = []
        group.append(p)
    if group:
        tasks.append(group)
    # longest first, so the slow chains do not trail at the end
    return sorted(tasks, key=lambda t: -sum(p.params.n ** 2 for p in t))


def where():
    """Where a task ran: host, pid and the Dask worker if any."""
    info = {"host": socket.gethostname(), "pid": os.getpid()}
    try:
        from distributed import get_worker
        info["worker"] = get_worker().address
    except (ImportError, ValueError):
        pass
    return info


def run_task(task):
    """Run one task (a list of Points); returns one report dict per point."""
    engine = task[0].engine
    place = where()
    if engine == "fast":
        import fastbatch
        jobs = [fastbatch.Job(p.params, parameters.derive(p.params), p.output, p.out)
                for p in task]
        reports = []
        for res in fastbatch.run_batch(jobs):
            if res.error:
                reports.append({"out": res.job.out_dir, "status": "failed", "reason": res.error})
            else:
                reports.append({"out": res.job.out_dir, "status": "done",
                                "ended_by": res.summary["ended_by"]})
        return [dict(r, **place) for r in reports]
    reports = []
    for p in task:
        cmd = ["yade", "-n", "-x", str(ROOT / "yade-scripts" / "chain.py"),
               *parameters.to_argv(p.params, p.output)]
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=YADE_TIMEOUT)
        if proc.returncode == 0 and runio.is_complete(p.out, verify=False):
            reports.append({"out": p.out, "status": "done",
                            "ended_by": runio.read_summary(p.out)["ended_by"]})
        else:
            lines = [ln for ln in proc.stderr.splitlines() if ln.startswith("error")]
            reports.append({"out": p.out, "status": "failed",
                            "reason": lines[-1] if lines else f"yade exit {proc.returncode}"})
    return [dict(r, **place) for r in reports]


def jobs_from_makeflags(environ=os.environ):
    """N of `make -jN`, read from MAKEFLAGS (None when make was not given -j N)."""
    m = re.search(r"(?:^|\s)-j\s*(\d+)", environ.get("MAKEFLAGS", ""))
    return int(m.group(1)) if m else None


def _execute_local(tasks, jobs, on_done):
    if jobs <= 1:
        for t in tasks:
            on_done(run_task(t))
        return
    from concurrent.futures import ProcessPoolExecutor, as_completed
    import multiprocessing
    ctx = multiprocessing.get_context("spawn")  # numba and YADE dislike fork
    with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
        futures = [pool.submit(run_task, t) for t in tasks]
        try:
            for f in as_completed(futures):
                on_done(f.result())
        except KeyboardInterrupt:
            for f in futures:
                f.cancel()
            raise


def _execute_dask(tasks, scheduler, on_done, retries=DASK_RETRIES):
    from distributed import Client, as_completed
    with Client(scheduler, timeout="30s") as client:
        futures = {client.submit(run_task, t, retries=retries, pure=False,
                                 key=f"chain-task-{Path(t[0].out).name}"): t for t in tasks}
        for f in as_completed(futures):
            try:
                on_done(f.result())
            except Exception as exc:  # a task that kept failing (or killed its workers)
                on_done([{"out": p.out, "status": "failed",
                          "reason": f"{type(exc).__name__}: {exc}"} for p in futures[f]])


def run_sweep(name, points, jobs=1, executor="local", scheduler=None, progress=True,
              root=RUNS_ROOT):
    """Run every missing point; returns a report dict (counts, failures, placement)."""
    t0 = time.perf_counter()
    sweep_dir = Path(root) / name
    sweep_dir.mkdir(parents=True, exist_ok=True)
    cleaned = clean_leftovers(sweep_dir)
    todo, skipped = pending(points)
    tasks = make_tasks(todo, jobs)
    reports = []
    bar = None
    if progress and todo:
        from tqdm import tqdm
        bar = tqdm(total=len(todo), unit="run", desc=f"sweep {name}", file=sys.stderr)

    def on_done(rs):
        reports.extend(rs)
        if bar is not None:
            bar.update(len(rs))
            bar.set_postfix(failed=sum(r["status"] == "failed" for r in reports))

    try:
        if executor == "dask":
            _execute_dask(tasks, scheduler, on_done)
        else:
            _execute_local(tasks, jobs, on_done)
    finally:
        if bar is not None:
            bar.close()
    return {"name": name, "points": len(points), "skipped": skipped, "cleaned": cleaned,
            "done": sum(r["status"] == "done" for r in reports),
            "failed": [r for r in reports if r["status"] == "failed"],
            "time_limit": sum(r.get("ended_by") == "time_limit" for r in reports),
            "placement": Counter(r.get("worker", r["host"]) for r in reports),
            "seconds": time.perf_counter() - t0, "executor": executor, "jobs": jobs}


def report_line(rep):
    """The one-line summary printed at the end of a sweep (plus one line per failure)."""
    where_ran = ", ".join(f"{k}: {v}" for k, v in sorted(rep["placement"].items()))
    line = (f"sweep {rep['name']}: {rep['points']} points: {rep['done']} run, "
            f"{rep['skipped']} skipped (complete), {len(rep['failed'])} failed, "
            f"{rep['time_limit']} hit the time limit; {rep['seconds']:.1f} s, "
            f"{rep['executor']}" + (f" x{rep['jobs']}" if rep["executor"] == "local" else "")
            + (f" [{where_ran}]" if where_ran else ""))
    return "\n".join([line] + [f"  failed: {Path(r['out']).name}: {r['reason']}"
                               for r in rep["failed"]])


# --- aggregate ------------------------------------------------------------------------------

SUMMARY_COLUMNS = ("alpha", "S0", "S_r", "dt", "steps", "t_end", "ended_by", "n_broken",
                   "broken_fraction", "n_fragments", "first_fragment_length", "front_velocity",
                   "n_reformed", "extrapolated", "wall_time_s", "schema_version")


def summary_row(run_dir, s):
    """One aggregate row: every input and the summary figures of a run."""
    row = {"run": Path(run_dir).name, "engine": s["engine"], "params_hash": s["params_hash"]}
    for k, v in s["params"].items():
        row[k if k != "alpha" else "alpha_requested"] = (
            " ".join(f"{e:g}" for e in v) if k == "front_eps" else v)
    for k in SUMMARY_COLUMNS:
        row[k] = s.get(k)
    row["fragment_lengths"] = " ".join(map(str, s["fragment_lengths"]))
    for e, v in s["front_velocity_by_eps"].items():
        row[f"front_velocity_eps_{e}"] = v
    for e, t in s["front_time_by_eps"].items():
        row[f"front_time_eps_{e}"] = t
    row["version"] = s["versions"]["project"]
    return row


def aggregate(name, root=RUNS_ROOT, results=RESULTS):
    """Rebuild results/NAME.csv from the complete run directories of a sweep.

    Rows are sorted by their inputs, so the file does not depend on the order
    in which runs finished. Returns the DataFrame.
    """
    import pandas as pd
    rows = []
    sweep_dir = Path(root) / name
    for d in sorted(sweep_dir.iterdir()) if sweep_dir.is_dir() else []:
        if d.name.startswith(".") or not d.is_dir():
            continue
        try:
            rows.append(summary_row(d, runio.check_complete(d)))
        except runio.IncompleteRun:
            continue
    df = pd.DataFrame(rows)
    if len(df):
        keys = [c for c in ("engine", "capillary", "rupture", "front_criterion", "reform_bridges",
                            "n", "alpha_requested", "dt", "noise", "seed", "theta_deg", "volume")
                if c in df]
        df = df.sort_values(keys + ["run"], kind="stable").reset_index(drop=True)
    Path(results).mkdir(parents=True, exist_ok=True)
    runio.atomic_write_text(Path(results) / f"{name}.csv", df.to_csv(index=False))
    return df


def write_batch_table(points, path):
    """A yade-batch table of the points (description = run directory name)."""
    names = [f.name for f in dataclasses.fields(parameters.ChainParams)]
    lines = ["description " + " ".join(names) + " out snapshot_every"]
    for p in points:
        d = p.params.to_dict()
        cells = [Path(p.out).name] + [",".join(repr(e) for e in d[k]) if k == "front_eps"
                                      else ("auto" if d[k] is None else str(d[k])) for k in names]
        lines.append(" ".join(cells + [p.out, str(p.output.snapshot_every)]))
    runio.atomic_write_text(path, "\n".join(lines) + "\n")


# --- command line ---------------------------------------------------------------------------

def _axes(args):
    axes = {}
    if args.alphas:
        axes["alpha"] = grids.expand(args.alphas, "--alphas")
    if args.ns:
        axes["n"] = grids.expand(args.ns, "--ns")
    for spec in args.grid or []:
        key, sep, values = spec.partition("=")
        if not sep or not values:
            raise ParameterError("--grid", f"not KEY=LIST: {spec!r}", "e.g. theta_deg=10,20,30")
        axes[key.strip().lstrip("-").replace("-", "_")] = grids.expand(values, "--grid")
    return axes


def _fixed(extra):
    """Chain options given after the sweep's own options, as a mapping of strings."""
    parser = parameters.build_parser("sweep.py", "")
    ns = vars(parser.parse_args(extra))
    return {k: v for k, v in ns.items() if v is not None and v is not False}


def main(argv):
    ap = argparse.ArgumentParser(prog="sweeps/sweep.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("command", choices=("run", "aggregate", "table", "list"),
                    help="run the missing points; rebuild results/NAME.csv; write a yade-batch "
                         "table of the grid; list the run directories")
    ap.add_argument("name", help="sweep name: its directory runs/sweeps/NAME and results/NAME.csv")
    ap.add_argument("--alphas", default=grids.PAPER_ALPHAS,
                    help="alpha values (a list; a:b:step for ranges); default: the paper's grid")
    ap.add_argument("--ns", default=grids.PAPER_NS, help="chain lengths n (a list)")
    ap.add_argument("--grid", action="append", metavar="KEY=LIST",
                    help="another swept option, e.g. theta_deg=10,20,30 (repeatable)")
    ap.add_argument("--engine", choices=("fast", "yade"), default="fast",
                    help="which engine runs the points")
    ap.add_argument("--jobs", type=int, default=None,
                    help="parallel local workers (default: N of make -jN, else 1)")
    ap.add_argument("--executor", choices=("local", "dask"), default="local",
                    help="local processes, or a Dask distributed cluster")
    ap.add_argument("--scheduler", default=os.environ.get("DASK_SCHEDULER"),
                    help="Dask scheduler address, e.g. tcp://host:8786 (or $DASK_SCHEDULER)")
    ap.add_argument("--table", default=None, help="with 'table': output path")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    try:
        args, extra = ap.parse_known_args(argv)
        if args.command == "aggregate":
            df = aggregate(args.name)
            print(f"results/{args.name}.csv: {len(df)} runs")
            return 0
        points = build_points(args.name, args.engine, _axes(args), _fixed(extra))
        if args.executor == "dask" and not args.scheduler:
            raise ParameterError("--scheduler", "missing for --executor dask",
                                 "tcp://host:port or $DASK_SCHEDULER")
        jobs = args.jobs or jobs_from_makeflags() or 1
        if jobs < 1:
            raise ParameterError("--jobs", f"got {jobs}", "integer >= 1")
    except ParameterError as exc:
        parameters.fail(exc)
        return 2
    if args.command == "list":
        print("\n".join(p.out for p in points))
        return 0
    if args.command == "table":
        path = args.table or str(RESULTS / f"{args.name}.table")
        write_batch_table(points, path)
        print(f"{path}: {len(points)} rows; run with: yade-batch --log '{RUNS_ROOT}/{args.name}/"
              f"@.log' {path} yade-scripts/chain.py")
        return 0
    try:
        rep = run_sweep(args.name, points, jobs, args.executor, args.scheduler,
                        progress=not args.no_progress)
    except KeyboardInterrupt:
        print(f"sweep {args.name}: interrupted; finished runs are kept, rerun to resume",
              file=sys.stderr)
        return 130
    aggregate(args.name)
    print(report_line(rep))
    return 1 if rep["failed"] else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
