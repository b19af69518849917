"""Parameter sweeps: resumable, parallel, on one machine or a Dask cluster.

    /usr/bin/python3 sweeps/sweep.py run NAME [--alphas LIST] [--ns LIST]
        [--grid KEY=LIST ...] [--engine fast|yade|yade-native|liggghts|liggghts-easo] [--jobs N]
        [--executor local|dask --scheduler ADDRESS] [chain options ...]
    /usr/bin/python3 sweeps/sweep.py aggregate NAME     # results/NAME.csv
    /usr/bin/python3 sweeps/sweep.py table NAME [...]   # a yade-batch table of the grid
                                                        # (engine yade unless --engine)

Every grid point is one run directory runs/sweeps/NAME/<engine>-n<N>-a<ALPHA>-<hash>,
the hash covering every input, so a point is done exactly when its directory
is complete (rundir.check_complete). A rerun after Ctrl-C, kill -9 or a lost
worker skips complete points, removes leftovers of dead writers and redoes
the rest. Chain options (e.g. --theta-deg 20) apply to every point.
"""
import os
import shlex
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # bootstrap: layout.py
import layout  # noqa: E402,F401  (puts the project's folders on sys.path)

from sweeps import aggregate  # noqa: E402
from model import command  # noqa: E402
from sweeps import executors, grids  # noqa: E402
from model import options, rundir  # noqa: E402
from sweeps import studies  # noqa: E402
from model import engines  # noqa: E402
from model.engines import ENGINES  # noqa: E402
from errors import ParameterError  # noqa: E402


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
    parser = options.build_parser("sweep.py", "")
    ns = vars(parser.parse_args(extra))
    return {k: v for k, v in ns.items() if v is not None and v is not False}


GRID_SUFFIX = ".grid.txt"   # <root>/NAME.grid.txt: the run directories of sweep NAME's last grid


def _int(text):
    try:
        value = int(text, 10)
    except ValueError:
        raise ParameterError("--jobs", f"not an integer: {text!r}", "integer, 1 <= N <= 256") from None
    if not 1 <= value <= 256:
        raise ParameterError("--jobs", f"got {value}", "integer, 1 <= N <= 256")
    return value


def _owned(name, specs=None):
    """ParameterError if `name` is a committed table that this grid may not write."""
    owner = grids.COMMITTED_TABLES.get(name)
    if owner is None:
        return
    if name == "paper" and specs is not None:
        paper = grids.build_points("paper", "fast", studies.STUDIES["paper"].grid(), {})
        if sorted(Path(s.out).name for s in specs) == sorted(Path(s.out).name for s in paper):
            return
    raise ParameterError("sweep name", f"results/{name}.csv is a committed table, written only "
                         f"by `{owner}` from its own grid", "another name (SWEEP=...), or "
                         "none for an automatic one")


def _grid_of(name, root):
    """The run directory names of sweep `name`'s grid (None if it never recorded one)."""
    if name == "paper":
        return {Path(s.out).name for s in
                grids.build_points("paper", "fast", studies.STUDIES["paper"].grid(), {}, root)}
    try:
        return set((Path(root) / (name + GRID_SUFFIX)).read_text().split())
    except (OSError, UnicodeDecodeError):
        return None


def _check_dir(path, what):
    """ParameterError unless directory `path` exists and is writable, or can be created."""
    problem = rundir.creatable_problem(path)
    if problem is not None:
        raise ParameterError(what, problem, "a writable directory")


def main(argv):
    ap = options.Parser(prog="sweeps/sweep.py", description=__doc__.split("\n\n")[0],
                        usage="%(prog)s {run,aggregate,table,list} [NAME] [options]",
                        epilog="NAME, right after the command: the sweep's directory "
                               "runs/sweeps/NAME and its table results/NAME.csv (default for "
                               "run, table and list: sweep-<hash of the grid>)")
    ap.add_argument("command", choices=("run", "aggregate", "table", "list"),
                    help="run the missing points; rebuild results/NAME.csv; write a yade-batch "
                         "table of the grid; list the run directories")
    ap.add_argument("--alphas", default=grids.PAPER_ALPHAS,
                    help="alpha values (a list; a:b:step for ranges); default: the paper's grid")
    ap.add_argument("--ns", default=grids.PAPER_NS, help="chain lengths n (a list)")
    ap.add_argument("--grid", action="append", metavar="KEY=LIST",
                    help="another swept option, e.g. theta_deg=10,20,30 (repeatable)")
    ap.add_argument("--engine", choices=tuple(ENGINES), default=None,
                    help="which engine runs the points (default: fast; for table: yade, "
                         "a table is run by YADE)")
    ap.add_argument("--jobs", default=None,
                    help="parallel local workers (default: N of make -jN, else 1)")
    ap.add_argument("--executor", choices=("local", "dask"), default="local",
                    help="local processes, or a Dask distributed cluster")
    ap.add_argument("--scheduler", default=os.environ.get("DASK_SCHEDULER"),
                    help="Dask scheduler: tcp://host:8786 or a scheduler file (or $DASK_SCHEDULER)")
    ap.add_argument("--root", default=os.environ.get("SWEEP_ROOT") or str(grids.RUNS_ROOT),
                    help="directory holding the sweeps' run directories (or $SWEEP_ROOT)")
    ap.add_argument("--results", default=os.environ.get("SWEEP_RESULTS") or str(layout.RESULTS),
                    help="directory for the aggregate NAME.csv (or $SWEEP_RESULTS)")
    ap.add_argument("--table", default=None, help="with 'table': output path")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    command.handle_signals()
    try:
        argv = list(argv)
        # the name, if any, is the word right after the command: never a chain option's value
        named = len(argv) > 1 and not str(argv[1]).startswith("-")
        args, extra = ap.parse_known_args(argv[:1] + argv[2 if named else 1:])
        args.name = argv[1] if named else None
        if args.engine is None:
            args.engine = "yade" if args.command == "table" else "fast"
        if args.command == "table":
            batch_script(args.engine)
        _check_dir(args.results, "--results")
        _check_dir(args.root, "--root")
        if args.command == "aggregate":
            if args.name is None:
                raise ParameterError("sweep name", "missing", "the name of a sweep (SWEEP=...)")
            grids.check_name(args.name)
            wanted = _grid_of(args.name, args.root)
            if wanted is None and args.name in grids.COMMITTED_TABLES:
                _owned(args.name)
            df = aggregate.rebuild(args.name, args.root, args.results, names=wanted)
            print(f"{Path(args.results) / (args.name + '.csv')}: {len(df)} runs")
            return 0
        name = args.name or "unnamed"
        points = grids.build_points(name, args.engine, _axes(args), _fixed(extra), args.root)
        if args.name is None:
            name = grids.adhoc_name(points)
            points = grids.build_points(name, args.engine, _axes(args), _fixed(extra), args.root)
        if args.command in ("run", "table"):
            _owned(name, points)
        if args.table is not None:
            _check_dir(Path(args.table).parent, "--table")
        if args.executor == "dask" and not args.scheduler:
            raise ParameterError("--scheduler", "missing for --executor dask",
                                 "tcp://host:port or $DASK_SCHEDULER")
        jobs = _int(args.jobs) if args.jobs is not None else executors.jobs_from_makeflags() or 1
    except ParameterError as exc:
        options.fail(exc)
        return 2
    try:
        return _do(args, name, points, jobs)
    except KeyboardInterrupt as exc:
        command.interrupted(exc)
        print(f"sweep {name}: finished runs are kept, rerun to resume", file=sys.stderr)
        return 128 + getattr(exc, "signum", 2)
    except (OSError, RuntimeError, ValueError) as exc:  # e.g. no scheduler, unusable workers
        print(f"error: sweep {name}: {exc}; finished runs are kept, rerun to resume",
              file=sys.stderr)
        return 1


def batch_script(engine):
    """The script yade-batch runs a table of `engine` with (a path relative to the root);
    ParameterError for an engine that is not a YADE script's default (a table row cannot
    carry a selector option such as --contact)."""
    record = engines.engine(engine)
    script = record.command[-1]
    family = engines.family(script)
    usable = [e.name for e in ENGINES.values() if e.command[:1] == ("yade",)
              and engines.family(e.command[-1])[0] is e]
    if record.command[:1] != ("yade",) or family[0] is not record:
        raise ParameterError("--engine", f"{engine}: a yade-batch table runs a YADE script with "
                             "its default engine", ", ".join(usable))
    return script


def batch_command(table, script, log_dir):
    """The yade-batch command line that runs `table` (logs in log_dir, which must exist:
    Debian's yade-batch does not create it, and hangs when a job cannot write its log)."""
    return " ".join(shlex.quote(str(a)) for a in (
        "yade-batch", "--job-threads=1", "--log", f"{log_dir}/@.log", table,
        layout.ROOT / script))


def _do(args, name, points, jobs):
    if args.command == "list":
        print("\n".join(p.out for p in points))
        return 0
    if args.command == "table":
        path = args.table or str(Path(args.results) / f"{name}.table")
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        aggregate.write_batch_table(points, path)
        log_dir = Path(args.root) / name
        log_dir.mkdir(parents=True, exist_ok=True)   # the logs go beside the run directories
        print(f"{path}: {len(points)} rows ({args.engine} engine); run with:\n"
              f"  {batch_command(path, batch_script(args.engine), log_dir)}")
        return 0
    sweep_dir = Path(args.root) / name
    sweep_dir.mkdir(parents=True, exist_ok=True)
    rundir.atomic_write_text(Path(args.root) / (name + GRID_SUFFIX),
                             "".join(Path(p.out).name + "\n" for p in points))
    rep = executors.run_sweep(name, points, jobs, args.executor, args.scheduler,
                              progress=not args.no_progress, root=args.root)
    aggregate.rebuild(name, args.root, args.results, points)
    print(executors.report_line(rep))
    return 1 if rep["failed"] else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
