"""Running a sweep's missing points: locally (processes) or on a Dask cluster.

`run_sweep(name, specs)` skips complete run directories, removes the
leftovers of writers that died, runs the rest as tasks (engines.run_task)
and returns a report; `report_line` is its one-line summary. Local and Dask
sweeps write the same run directories, so either resumes the other.
"""
import os
import re
import shutil
import sys
import time
from collections import Counter
from pathlib import Path

from model import command
import layout
from model import rundir
from sweeps.runners import make_tasks, run_task, where
from sweeps.grids import RUNS_ROOT

DASK_RETRIES = 2


def pending(points):
    """(points still to run, number already complete); incomplete directories are removed."""
    todo, done = [], 0
    for pt in points:
        path = Path(pt.out)
        if path.exists():
            if rundir.is_complete(path):
                done += 1
                continue
            shutil.rmtree(path, ignore_errors=True)  # partial or corrupted: redo
        todo.append(pt)
    return todo, done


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
    with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=die_with_parent,
                             initargs=(os.getpid(),)) as pool:
        futures = [pool.submit(_run_in_pool, t) for t in tasks]
        try:
            for f in as_completed(futures):
                on_done(f.result())
        except KeyboardInterrupt:
            for f in futures:
                f.cancel()
            raise


def _run_in_pool(task):
    """run_task in a pool worker; SIGTERM (the sweep died) ends the worker once the task
    has cleaned up, instead of letting it wait for work that never comes."""
    try:
        return run_task(task)
    except command.Terminated as exc:
        os._exit(128 + exc.signum)


def die_with_parent(parent):
    """Pool-worker initializer: the worker gets SIGTERM when the sweep process dies
    (even by kill -9: Linux's PR_SET_PDEATHSIG), and SIGTERM aborts the run it is
    writing as Ctrl-C does, so no orphan keeps running and nothing half-written stays."""
    import ctypes
    import signal
    command.handle_signals()
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGTERM))  # 1: PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # not Linux: orphans finish their task, then exit
        pass
    if os.getppid() != parent:  # the sweep died before the line above
        os.kill(os.getpid(), signal.SIGTERM)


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


def _path_setup(paths):
    """A worker set-up function (Client.register_worker_callbacks) that puts the code's
    folders `paths` first on the worker's sys.path, so a bare `dask worker` (no
    PYTHONPATH, any working directory) can import the tasks. It is a closure, so
    cloudpickle sends it by value: the worker needs none of this code to run it."""
    def setup(dask_worker=None):
        import sys as worker_sys
        for path in reversed(paths):
            if path not in worker_sys.path:
                worker_sys.path.insert(0, path)
    return setup


def _worker_probe(sweep_dir, token_name, token):
    """Runs on each Dask worker: imports the real task code (both engines' modules),
    says where it is, and whether it reads the token file the client just wrote into
    the sweep directory (i.e. shares the filesystem)."""
    from fast_engine import batch
    from sweeps import runners as task_code
    info = dict(where(), root=str(layout.ROOT), code=[batch.__file__, task_code.__file__])
    try:
        os.listdir(sweep_dir)  # revalidate a network filesystem's directory cache
        info["shared"] = (Path(sweep_dir) / token_name).read_text() == token
    except OSError:
        info["shared"] = False
    return info


def _check_workers(client, sweep_dir):
    """{worker address: probe} of the connected workers, after making the code
    importable on every worker (now and later ones); RuntimeError, naming the workers,
    if one cannot import it or does not see the sweep directory."""
    import uuid
    client.register_worker_callbacks(_path_setup(layout.pythonpath().split(os.pathsep)))
    token = uuid.uuid4().hex
    token_file = Path(sweep_dir) / f".dask-probe-{token[:12]}"
    rundir.atomic_write_text(token_file, token)
    try:
        answers = client.run(_worker_probe, str(sweep_dir), token_file.name, token,
                             on_error="return")
    finally:
        token_file.unlink(missing_ok=True)
    paths = layout.pythonpath()
    bad = []
    for addr, a in sorted(answers.items()):
        if isinstance(a, BaseException):
            bad.append(f"{addr} cannot import the sweep code from {paths} ({type(a).__name__}: "
                       f"{a}): the checkout must be on a filesystem the workers share, at "
                       "the same path")
        elif not a["shared"]:
            bad.append(f"{addr} (host {a['host']}) does not see {sweep_dir}: the run "
                       f"directories must be on a filesystem shared by client and workers")
    if bad:
        raise RuntimeError("Dask workers not usable (see docs/cluster.md):\n  "
                           + "\n  ".join(bad))
    other = sorted({a["root"] for a in answers.values()} - {str(layout.ROOT)})
    if other:
        print(f"sweep: warning: Dask workers run the code of {', '.join(other)}, this client "
              f"that of {layout.ROOT}: make sure it is the same version", file=sys.stderr)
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
        summary = rundir.check_complete(point.out)
    except rundir.IncompleteRun:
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
    cleaned = rundir.clean_leftovers(sweep_dir)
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
