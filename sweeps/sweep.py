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
    """Is process `pid` running here? A zombie (killed, not yet reaped) is not."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return True
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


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
    """Where a task ran: host, pid and the Dask worker's address if any.

    distributed is only asked when it is already imported (a Dask worker has
    it), so local runs never pay for importing it.
    """
    info = {"host": socket.gethostname(), "pid": os.getpid()}
    if "distributed" in sys.modules:
        try:
            from distributed import get_worker
            info["worker"] = get_worker().address
        except (ImportError, ValueError):  # ValueError: not inside a Dask worker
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


def _scheduler_address(scheduler, wait=60.0):
    """tcp://host:port of `scheduler`: an address (host:port works too) or the path of
    a scheduler file (`dask scheduler --scheduler-file`), waited for up to `wait` s."""
    import json
    if not scheduler:
        raise ValueError("the dask executor needs a scheduler: tcp://host:port or a "
                         "scheduler file (--scheduler / $DASK_SCHEDULER)")
    scheduler = str(scheduler)
    if "://" in scheduler or not (scheduler.endswith(".json") or os.path.isfile(scheduler)):
        return scheduler
    deadline = time.monotonic() + wait
    while True:
        try:
            return json.loads(Path(scheduler).read_text())["address"]
        except (OSError, ValueError, KeyError):  # not there yet, or being written
            if time.monotonic() > deadline:
                raise OSError(f"no readable Dask scheduler file {scheduler} after "
                              f"{wait:.0f} s") from None
            time.sleep(0.2)


def _dask_client(scheduler):
    """A distributed Client (not the default one) connected to `scheduler`."""
    from distributed import Client
    address = _scheduler_address(scheduler)
    try:
        return Client(address, timeout="30s", set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise OSError(f"cannot reach the Dask scheduler {address}: {exc}") from None


def _task_key(task):
    """Stable Dask key of a task: its first run directory's name (parameter hash in it),
    plus a digest of the others for a batch, so different batches never share a key."""
    import hashlib
    names = [Path(p.out).name for p in task]
    key = f"chain-task-{names[0]}"
    if len(names) > 1:
        digest = hashlib.sha256("\n".join(sorted(names)).encode()).hexdigest()[:8]
        key += f"-and-{len(names) - 1}-{digest}"
    return key


def _worker_probe(sweep_dir, token_name, token):
    """Runs on each Dask worker: where it is, and whether it reads the token file the
    client just wrote into the sweep directory (i.e. shares the filesystem)."""
    info = dict(where(), root=str(ROOT))
    try:
        os.listdir(sweep_dir)  # revalidate a network filesystem's directory cache
        info["shared"] = (Path(sweep_dir) / token_name).read_text() == token
    except OSError:
        info["shared"] = False
    return info


def _check_workers(client, sweep_dir):
    """{worker address: probe} of the connected workers; RuntimeError, naming the
    workers, if one cannot import this code or does not see the sweep directory."""
    import uuid
    token = uuid.uuid4().hex
    token_file = Path(sweep_dir) / f".dask-probe-{token[:12]}"
    runio.atomic_write_text(token_file, token)
    try:
        answers = client.run(_worker_probe, str(sweep_dir), token_file.name, token,
                             on_error="return")
    finally:
        token_file.unlink(missing_ok=True)
    paths = os.pathsep.join(str(ROOT / d) for d in
                            ("sweeps", "contact-laws", "postprocess", "fast-engine"))
    bad = []
    for addr, a in sorted(answers.items()):
        if isinstance(a, BaseException):
            bad.append(f"{addr} cannot run the sweep code ({type(a).__name__}: {a}); start "
                       f"the workers with PYTHONPATH={paths}")
        elif not a["shared"]:
            bad.append(f"{addr} (host {a['host']}) does not see {sweep_dir}: the run "
                       f"directories must be on a filesystem shared by client and workers")
    if bad:
        raise RuntimeError("Dask workers not usable (see docs/cluster.md):\n  "
                           + "\n  ".join(bad))
    other = sorted({a["root"] for a in answers.values()} - {str(ROOT)})
    if other:
        print(f"sweep: warning: Dask workers run the code of {', '.join(other)}, this client "
              f"that of {ROOT}: make sure it is the same version", file=sys.stderr)
    return answers


def _dask_failure(exc, retries):
    """The reason reported for a task that never returned a result."""
    name = type(exc).__name__
    if name == "KilledWorker":
        n = getattr(exc, "allowed_failures", None)
        last = getattr(getattr(exc, "last_worker", None), "address", "?")
        times = f"{n + 1} times" if isinstance(n, int) else "too often"
        return (f"KilledWorker: the workers running it died {times} "
                f"(distributed.scheduler.allowed-failures = {n}), the last was {last}")
    if name == "CancelledError":
        return "CancelledError: the task was cancelled (scheduler lost or restarted?)"
    return f"{name}: {exc} (tried {retries + 1} times)"


def _given_up(point, exc, retries):
    """Report for a point of a task that never returned a result: done if its run
    directory is complete anyway (finished before its worker died), else failed."""
    try:
        summary = runio.check_complete(point.out)
    except runio.IncompleteRun:
        return {"out": point.out, "status": "failed", "reason": _dask_failure(exc, retries)}
    report = {"out": point.out, "status": "done", "ended_by": summary.get("ended_by")}
    last = getattr(getattr(exc, "last_worker", None), "address", None)
    if last:  # KilledWorker names the last worker that ran it: the likely writer
        report["worker"] = last
    return report


def _execute_dask(points, scheduler, on_done, jobs=1, sweep_dir=None, retries=DASK_RETRIES):
    """Run `points` as tasks on a Dask cluster; returns what ran where.

    A task is one run_task call (one YADE run or a batch of fast-engine runs)
    keyed by _task_key. An exception inside a task is retried `retries`
    times; a task whose worker dies is rescheduled by the scheduler (it
    fails with KilledWorker once distributed.scheduler.allowed-failures
    workers died running it). Finished runs are safe in their run
    directories whatever happens to the workers later.
    """
    from distributed import as_completed
    with _dask_client(scheduler) as client:
        if not client.scheduler_info()["workers"]:
            print(f"sweep: waiting for Dask workers to connect to {scheduler} ...",
                  file=sys.stderr)
            client.wait_for_workers(1)
        probe = _check_workers(client, sweep_dir) if sweep_dir is not None else {}
        hosts = {addr: p["host"] for addr, p in probe.items()}
        threads = sum(client.nthreads().values())
        tasks = make_tasks(points, max(jobs, threads))  # about 4 tasks per worker thread
        futures = {client.submit(run_task, t, key=_task_key(t), retries=retries, pure=False): t
                   for t in tasks}
        try:
            for f in as_completed(futures, loop=client.loop):  # not the default client
                try:
                    reports = f.result()
                except Exception as exc:  # kept failing, or kept killing its workers
                    reports = [_given_up(p, exc, retries) for p in futures[f]]
                for r in reports:
                    if r.get("worker") and r.get("host"):
                        hosts[r["worker"]] = r["host"]
                f.release()
                on_done(reports)
        except KeyboardInterrupt:
            client.cancel(list(futures))
            raise
        alive = set(client.scheduler_info()["workers"])
        return {"scheduler": client.scheduler.address, "workers": hosts, "threads": threads,
                "lost_workers": sorted(set(hosts) - alive)}


def _placement(report):
    """Where a report's run ran: the Dask worker address, else the host (None: nowhere)."""
    return report.get("worker") or report.get("host")


def run_sweep(name, points, jobs=1, executor="local", scheduler=None, progress=True,
              root=RUNS_ROOT):
    """Run every missing point; returns a report dict (counts, failures, placement).

    executor "local": `jobs` processes on this machine; "dask": the workers of
    the Dask scheduler `scheduler` (tcp://host:port or a scheduler file),
    which must share the run directories' filesystem. Both write the same
    run directories, so a sweep can be resumed with either.
    """
    t0 = time.perf_counter()
    sweep_dir = Path(root) / name
    sweep_dir.mkdir(parents=True, exist_ok=True)
    cleaned = clean_leftovers(sweep_dir)
    todo, skipped = pending(points)
    reports = []
    cluster = {}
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
            if todo:  # nothing to do needs no cluster
                cluster = _execute_dask(todo, scheduler, on_done, jobs, sweep_dir)
        else:
            _execute_local(make_tasks(todo, jobs), jobs, on_done)
    finally:
        if bar is not None:
            bar.close()
    return {"name": name, "points": len(points), "skipped": skipped, "cleaned": cleaned,
            "done": sum(r["status"] == "done" for r in reports),
            "failed": [r for r in reports if r["status"] == "failed"],
            "time_limit": sum(r.get("ended_by") == "time_limit" for r in reports),
            "placement": Counter(p for p in map(_placement, reports) if p),
            "seconds": time.perf_counter() - t0, "executor": executor, "jobs": jobs,
            "scheduler": cluster.get("scheduler", scheduler),
            "workers": cluster.get("workers", {}), "threads": cluster.get("threads"),
            "lost_workers": cluster.get("lost_workers", [])}


def _where_ran(rep, max_workers=8):
    """'place: N runs, ...': per Dask worker (with its host), per host beyond max_workers."""
    hosts = rep.get("workers") or {}
    placement = rep["placement"]
    if len(placement) <= max_workers:
        items = {(f"{k} on {hosts[k]}" if k in hosts else k): v for k, v in placement.items()}
    else:
        items, count = Counter(), Counter()
        for k, v in placement.items():
            items[hosts.get(k, k)] += v
            count[hosts.get(k, k)] += 1
        items = {f"{h} ({count[h]} workers)": v for h, v in items.items()}
    return ", ".join(f"{k}: {v} run{'' if v == 1 else 's'}" for k, v in sorted(items.items()))


def report_line(rep):
    """The one-line summary printed at the end of a sweep (plus one line per failure):
    counts, time, executor, workers lost, and how many runs ran where."""
    if rep["executor"] == "dask":
        how = f"dask {rep.get('scheduler')}"
        if rep.get("threads"):
            n = len(rep.get("workers") or {})
            how += f", {n} worker{'' if n == 1 else 's'}"
        lost = rep.get("lost_workers") or []
        if lost:
            how += (f", {len(lost)} lost during the sweep ({', '.join(lost)}; "
                    f"their unfinished tasks were rescheduled)")
    else:
        how = f"{rep['executor']} x{rep['jobs']}"
    where_ran = _where_ran(rep)
    line = (f"sweep {rep['name']}: {rep['points']} points: {rep['done']} run, "
            f"{rep['skipped']} skipped (complete), {len(rep['failed'])} failed, "
            f"{rep['time_limit']} hit the time limit; {rep['seconds']:.1f} s, {how}"
            + (f" [{where_ran}]" if where_ran else ""))
    fails = []
    for r in rep["failed"]:
        on = _placement(r)
        fails.append(f"  failed: {Path(r['out']).name}" + (f" (on {on})" if on else "")
                     + f": {r['reason']}")
    return "\n".join([line] + fails)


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


def aggregate(name, root=RUNS_ROOT, results=RESULTS, points=None):
    """Rebuild results/NAME.csv from the complete run directories of a sweep.

    With `points`, only their run directories (a sweep directory may also hold
    runs of an earlier grid or code version); without, every complete run in
    it. Rows are sorted by their inputs, so the file does not depend on the
    order in which runs finished. Returns the DataFrame.
    """
    import pandas as pd
    rows = []
    sweep_dir = Path(root) / name
    wanted = None if points is None else {Path(p.out).name for p in points}
    for d in sorted(sweep_dir.iterdir()) if sweep_dir.is_dir() else []:
        if d.name.startswith(".") or not d.is_dir() or (wanted is not None and d.name not in wanted):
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
                    help="Dask scheduler: tcp://host:8786 or a scheduler file (or $DASK_SCHEDULER)")
    ap.add_argument("--root", default=os.environ.get("SWEEP_ROOT", str(RUNS_ROOT)),
                    help="directory holding the sweeps' run directories (or $SWEEP_ROOT)")
    ap.add_argument("--results", default=os.environ.get("SWEEP_RESULTS", str(RESULTS)),
                    help="directory for the aggregate NAME.csv (or $SWEEP_RESULTS)")
    ap.add_argument("--table", default=None, help="with 'table': output path")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    try:
        args, extra = ap.parse_known_args(argv)
        if args.command == "aggregate":
            df = aggregate(args.name, args.root, args.results)
            print(f"{Path(args.results) / (args.name + '.csv')}: {len(df)} runs")
            return 0
        points = build_points(args.name, args.engine, _axes(args), _fixed(extra), args.root)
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
        path = args.table or str(Path(args.results) / f"{args.name}.table")
        write_batch_table(points, path)
        print(f"{path}: {len(points)} rows; run with: yade-batch --log '{args.root}/{args.name}/"
              f"@.log' {path} yade-scripts/chain.py")
        return 0
    try:
        rep = run_sweep(args.name, points, jobs, args.executor, args.scheduler,
                        progress=not args.no_progress, root=args.root)
    except KeyboardInterrupt:
        print(f"sweep {args.name}: interrupted; finished runs are kept, rerun to resume",
              file=sys.stderr)
        return 130
    except (OSError, RuntimeError, ValueError) as exc:  # e.g. no scheduler, unusable workers
        print(f"error: sweep {args.name}: {exc}; finished runs are kept, rerun to resume",
              file=sys.stderr)
        return 1
    aggregate(args.name, args.root, args.results, points)
    print(report_line(rep))
    return 1 if rep["failed"] else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
