"""The Makefile's one entry point: make variables become a command line, as data.

    make chain ENGINE=yade N=32 ALPHA=1.5 OUT=runs/x ARGS="--theta-deg 20"

Every recipe that takes a variable runs `/usr/bin/python3 make_entry.py TARGET`.
make passes its variables in the environment, never in the text of a shell
command; this file reads them, checks what only it can check, and replaces
itself with the target's command (os.execv: the exit status, the signals and
the output are the command's own). ARGS and DASK_ARGS are split into words as
a shell would split them (shlex), but nothing is ever run by a shell, so any
character in any variable is data: a `$` in OUT is a `$` in a directory name.
An engine's command is its record's (model/engines.py). A bad variable: exit
2 and one line `error: <VARIABLE>: <what> (valid: ...)`.
"""
import os
import shlex
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # bootstrap: layout.py
import layout  # noqa: E402  (the import roots: model.engines)

ROOT = layout.ROOT
PY = sys.executable or "/usr/bin/python3"
YADE = ("yade", "-n", "-x")


class VariableError(ValueError):
    def __init__(self, name, problem, valid):
        super().__init__(f"{name}: {problem} (valid: {valid})")


def var(name, env):
    """The value of make variable `name`, or None when it is not set or empty."""
    value = env.get(name, "")
    return value if value.strip() else None


def words(name, env):
    """A variable holding options, split into words as a shell would (no shell runs)."""
    value = var(name, env)
    if value is None:
        return []
    try:
        return shlex.split(value)
    except ValueError as exc:
        raise VariableError(name, f"{exc}: {value!r}", "options as on a command line, "
                            "quotes balanced") from None


def jobs(env):
    """JOBS, a positive integer (default: the number of cores)."""
    value = var("JOBS", env)
    if value is None:
        return str(os.cpu_count() or 2)
    if not (value.strip().isdigit() and 1 <= int(value) <= 1024):
        raise VariableError("JOBS", f"got {value!r}", "an integer, 1 <= JOBS <= 1024")
    return str(int(value))


def given(flag, name, env):
    """[flag, value] if the variable is set, else []."""
    value = var(name, env)
    return [] if value is None else [flag, value]


def chain(env):
    from errors import ParameterError
    from model import engines
    try:
        record = engines.engine(var("ENGINE", env) or "fast")
    except ParameterError as exc:
        raise VariableError("ENGINE", exc.problem, exc.valid) from None
    return [record.argv(ROOT) + given("--n", "N", env) + given("--alpha", "ALPHA", env)
            + given("--out", "OUT", env) + words("ARGS", env)]


def sweep_args(command, env):
    grid = []
    for item in (var("GRID", env) or "").split():
        grid += ["--grid", item]
    name = var("SWEEP", env)
    return ([PY, str(ROOT / "sweeps" / "sweep.py"), command] + ([name] if name else [])
            + given("--engine", "ENGINE", env) + given("--alphas", "ALPHAS", env)
            + given("--ns", "NS", env) + grid + given("--executor", "EXECUTOR", env)
            + given("--scheduler", "DASK_SCHEDULER", env) + given("--jobs", "JOBS", env)
            + words("ARGS", env))


def aggregate(env):
    name = var("SWEEP", env)
    if name is None:
        raise VariableError("SWEEP", "missing", "the name of a sweep, SWEEP=NAME")
    return [[PY, str(ROOT / "sweeps" / "sweep.py"), "aggregate", name]]


def dask_target(env):
    scheduler = var("DASK_SCHEDULER", env)
    if scheduler is None:
        return ["--scheduler-file", dask_file(env)]
    return ["--scheduler-file", scheduler] if scheduler.endswith(".json") else [scheduler]


def dask_file(env):
    return var("DASK_FILE", env) or str(ROOT / "runs" / "dask-scheduler.json")


def dask_scheduler(env):
    Path(dask_file(env)).parent.mkdir(parents=True, exist_ok=True)
    return [["/usr/bin/dask", "scheduler", "--no-dashboard", "--scheduler-file", dask_file(env)]]


def dask_worker(env):
    workers = var("DASK_WORKERS", env) or str(os.cpu_count() or 2)
    if not (workers.isdigit() and int(workers) >= 1):
        raise VariableError("DASK_WORKERS", f"got {workers!r}", "an integer >= 1")
    local = os.path.join(env.get("TMPDIR") or "/tmp", f"dask-worker-{os.getuid()}")
    return [["/usr/bin/dask", "worker", *dask_target(env), "--nworkers", workers, "--nthreads",
             "1", "--local-directory", local]]


def example_out(args):
    """The --out the wet-agglomerate example writes (its default, runs/wet-agglomerate)."""
    import argparse
    ap = argparse.ArgumentParser(add_help=False)
    ap.add_argument("--out", default=str(layout.RUNS / "wet-agglomerate"))
    return ap.parse_known_args(args)[0].out


def script(*parts):
    return str(ROOT.joinpath(*parts))


# target -> the commands it runs, in order (the last one replaces this process)
TARGETS = {
    "run": lambda env: [[*YADE, script("yade-scripts", "chain.py"), "--n", "32", "--alpha",
                         "1.5", "--picture", *words("ARGS", env)]],
    "chain": chain,
    "sweep": lambda env: [sweep_args("run", env)],
    "batch-table": lambda env: [sweep_args("table", env)],
    "aggregate": aggregate,
    "paper": lambda env: [[PY, script("sweeps", "sweep.py"), "run", "paper", "--jobs", jobs(env)],
                          [PY, script("postprocess", "figures.py"), "--sweep", "paper", "--out",
                           script("figures")]],
    "figures": lambda env: [[PY, script("postprocess", "figures.py"), "--sweep", "paper", "--out",
                             script("figures")]],
    "crosscheck": lambda env: [[PY, script("postprocess", "crosscheck.py"), "--jobs", jobs(env)]],
    "report": lambda env: [[PY, script("postprocess", "make_report.py"), "--jobs", jobs(env),
                            *words("ARGS", env)]],
    "report-check": lambda env: [[PY, script("postprocess", "check_report.py"), "--page",
                                  script("report", "index.html")]],
    "theory": lambda env: [[PY, script("postprocess", "front_study.py"), "--jobs", jobs(env),
                            *words("ARGS", env)]],
    "bridges-example": lambda env: [
        [*YADE, script("yade-scripts", "examples", "wet_agglomerate.py"), *words("ARGS", env)],
        [PY, script("yade-scripts", "examples", "plot_wet_agglomerate.py"),
         example_out(words("ARGS", env))]],
    "bridges-bench": lambda env: [[*YADE, script("bench", "bridges_bench.py"),
                                   *words("ARGS", env)]],
    "bench": lambda env: [[PY, script("bench", "bench.py"), *words("ARGS", env)]],
    # THETA and DIR are read by the command itself (--from-environment), so that its
    # errors name them
    "yade-capillary-files": lambda env: [[PY, script("model", "yade_capillary_files.py"),
                                          "--from-environment"]],
    "yade-capillary-oracle": lambda env: [[PY, script("postprocess", "capillary_oracle.py"),
                                           *words("ARGS", env)]],
    "capillarity-bench": lambda env: [[*YADE, script("bench", "capillarity_bench.py"),
                                       *words("ARGS", env)]],
    "dask-scheduler": dask_scheduler,
    "dask-worker": dask_worker,
}


def commands(target, env):
    """The argv lists `target` runs with the make variables of `env`."""
    if target not in TARGETS:
        raise VariableError("target", f"unknown target {target!r}", ", ".join(TARGETS))
    return TARGETS[target](env)


def main(argv, env=os.environ):
    if len(argv) != 1:
        print("usage: make_entry.py TARGET (make variables in the environment)", file=sys.stderr)
        return 2
    try:
        todo = commands(argv[0], env)
    except VariableError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    os.chdir(ROOT)
    for argv_ in todo[:-1]:
        status = subprocess.run(argv_).returncode
        if status:
            return status
    last = todo[-1]
    try:
        os.execvp(last[0], last)
    except OSError as exc:
        print(f"error: {last[0]}: cannot run it ({exc.strerror or exc})", file=sys.stderr)
        return 127


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
