"""The engines a sweep can run, by name: the one place that knows how to run a chain.

Each Engine runs a list of parameters.RunSpec (one task) and returns one
report dict per spec ({"out", "status": "done"|"failed", "ended_by" or
"reason"}). Adding an engine is one entry in ENGINES.
"""
import dataclasses
import os
import socket
import subprocess
import sys

import layout
import options
import parameters
import rundir
import suction_chain

BATCH_MAX = 12
RUN_TIMEOUT = 6 * 3600   # s, one run of a subprocess engine


@dataclasses.dataclass(frozen=True)
class Engine:
    """How to run specs on one engine. batched: many specs in one call (one task);
    adapt(params): the parameters the engine actually runs (e.g. imposed options);
    derive(params): its derived quantities (parameters.derive unless its law differs)."""
    name: str
    run: object
    batched: bool = False
    adapt: object = staticmethod(lambda params: params)
    derive: object = staticmethod(parameters.derive)


def _run_fast(specs):
    import batch
    reports = []
    for done in batch.run_batch(specs):
        if done.error:
            reports.append({"out": done.spec.out, "status": "failed", "reason": done.error})
        else:
            reports.append({"out": done.spec.out, "status": "done",
                            "ended_by": done.summary["ended_by"]})
    return reports


def command_engine(argv_of):
    """An Engine.run that runs the command argv_of(spec) once per spec (a subprocess in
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


def yade_script(script, *extra):
    """An Engine.run: yade -n -x yade-scripts/<script> [extra] [options] per spec."""
    return command_engine(lambda spec: ["yade", "-n", "-x", str(layout.ROOT / "yade-scripts" / script),
                                        *extra, *options.to_argv(spec.params, spec.output)])


def liggghts_script(model):
    """An Engine.run: /usr/bin/python3 yade-scripts/liggghts_chain.py with LIGGGHTS's
    cohesion model `model` (washino or easo) per spec."""
    return command_engine(lambda spec: [sys.executable,
                                        str(layout.ROOT / "yade-scripts" / "liggghts_chain.py"),
                                        "--liggghts-model", model,
                                        *options.to_argv(spec.params, spec.output)])


def _liggghts(params):
    """What liggghts_chain.py runs: LIGGGHTS's own law (--capillary rabinovich stands for
    it), Lian's rupture distance, bridges that re-form (its parse())."""
    return dataclasses.replace(params, capillary="rabinovich", rupture="lian",
                               reform_bridges=True)


def _native(params):
    """What native_chain.py runs: YADE re-forms bridges at every contact, and the law
    defaults to willett-numeric (its parse())."""
    changes = {"reform_bridges": True}
    if params.capillary == "bagheri":
        changes["capillary"] = "willett-numeric"
    return dataclasses.replace(params, **changes)


def _capillarity(params):
    """What chain.py --contact yade-capillarity runs: YADE's capillary files, exact
    Young-Laplace bridges (--capillary young-laplace stands for them; its parse())."""
    return dataclasses.replace(params, capillary=suction_chain.CAPILLARY)


ENGINES = {e.name: e for e in (
    Engine("fast", _run_fast, batched=True),
    Engine("yade", yade_script("chain.py")),
    Engine("yade-native", yade_script("native_chain.py"), adapt=_native),
    Engine("yade-mindlin", yade_script("chain.py", "--contact", "yade-mindlin")),
    Engine("yade-capillarity", yade_script("chain.py", "--contact", "yade-capillarity"),
           adapt=_capillarity, derive=suction_chain.derive),
    Engine("liggghts", liggghts_script("washino"), adapt=_liggghts),
    Engine("liggghts-easo", liggghts_script("easo"), adapt=_liggghts),
)}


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
    return [dict(r, **place) for r in ENGINES[task[0].engine].run(task)]


def make_tasks(specs, jobs):
    """Group specs into tasks: those of a batched engine in batches of similar size
    (same engine, eps list and n), the others one per task; longest first."""
    tasks = []
    batched = {}
    for s in specs:
        if ENGINES[s.engine].batched:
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
