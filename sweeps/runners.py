"""How a sweep runs its tasks on the engines of model/engines.py.

A task is a list of parameters.RunSpec of one engine; `run_task` runs it and
returns one report dict per spec ({"out", "status": "done"|"failed",
"ended_by" or "reason"}, and where it ran). The engines themselves, and what
each can run, are model/engines.py's records.
"""
import os
import socket
import subprocess
import sys

import layout
from model import engines, options, rundir

BATCH_MAX = 12
RUN_TIMEOUT = 6 * 3600   # s, one run of a subprocess engine


def _run_fast(specs):
    from fast_engine import batch
    reports = []
    for done in batch.run_batch(specs):
        if done.error:
            reports.append({"out": done.spec.out, "status": "failed", "reason": done.error})
        else:
            reports.append({"out": done.spec.out, "status": "done",
                            "ended_by": done.summary["ended_by"]})
    return reports


def command_engine(argv_of):
    """A runner that runs the command argv_of(spec) once per spec (a subprocess in
    the project's root) and reads the run directory it wrote."""
    def run(specs):
        reports = []
        for spec in specs:
            proc = subprocess.run(argv_of(spec), capture_output=True, text=True,
                                  timeout=RUN_TIMEOUT, cwd=layout.ROOT)
            if proc.returncode == 0 and rundir.is_complete(spec.out, verify=False):
                reports.append({"out": spec.out, "status": "done",
                                "ended_by": rundir.read_summary(spec.out)["ended_by"]})
            else:
                lines = [ln for ln in proc.stderr.splitlines() if ln.startswith("error")]
                reports.append({"out": spec.out, "status": "failed",
                                "reason": lines[-1] if lines else f"exit {proc.returncode}"})
        return reports
    return run


def runner(name):
    """How a sweep runs specs of engine `name` (model/engines.py): the fast engine in
    batches in this process, every other engine by its command, once per spec."""
    record = engines.engine(name)
    if record.batched:
        return _run_fast
    return command_engine(lambda spec: [*record.argv(layout.ROOT),
                                        *options.to_argv(spec.params, spec.output)])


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
    """Run one task (a list of RunSpecs of one engine); returns one report dict per spec."""
    place = where()
    return [dict(r, **place) for r in runner(task[0].engine)(task)]


def make_tasks(specs, jobs):
    """Group specs into tasks: those of a batched engine in batches of similar size
    (same engine, eps list and n), the others one per task; longest first."""
    tasks = []
    batched = {}
    for s in specs:
        if engines.engine(s.engine).batched:
            batched.setdefault(s.engine, []).append(s)
        else:
            tasks.append([s])
    for group_specs in batched.values():
        group_specs.sort(key=lambda s: (s.params.front_eps, s.params.n, s.params.alpha))
        size = max(1, min(BATCH_MAX, -(-len(group_specs) // max(1, 4 * jobs))))
        group = []
        for s in group_specs:
            if group and (len(group) >= size or s.params.front_eps != group[0].params.front_eps
                          or s.params.n != group[0].params.n):
                tasks.append(group)
                group = []
            group.append(s)
        if group:
            tasks.append(group)
    # longest first, so the slow chains do not trail at the end
    return sorted(tasks, key=lambda t: -sum(s.params.n ** 2 for s in t))
