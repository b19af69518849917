"""Benchmark run of the plugin scene (yade-scripts/chain.py + BridgeEngine) inside YADE.

    yade -n -x bench/yade_plugin.py --n 32 --alpha 2 [--max-steps K] [--param KEY=VALUE ...]
                                    [--reads bulk|boost] [--cut B ...] [--profile STATS] [--out DIR]

Builds the scene exactly as chain.py does (scene.build_chain, scene.attach),
runs O.run() to the end of the cascade (or K steps) with a RunWriter, and
prints one line `RESULT-JSON:{...}` with the steps, the wall time of the
loop, microseconds per step (wall and CPU) and the peak RSS of the
process. --profile wraps every step() call in cProfile (slower;
use it for the breakdown, not for the timing). --out keeps the run
directory (summary, events, snapshots) instead of discarding it, and adds
the time of committing it (final.csv, summary.json, fsyncs) to the result:
`total_s` is the loop (which streams the snapshots and events) plus that. A
run stopped by a numerical guard writes nothing and reports `error`.
--reads boost reads positions and velocities with coordsAndDisplacements
and state.vel instead of bridge_engine.BulkStates (the result says which
was used); --cut B cuts bridge B (0-based; default 0) at t = 0. The setup
outside the timed loop is reported too: `import_s` (importing the engine:
numba, the compiled module) and `setup_s` (building the engine: MPI, the
compiled functions loaded from numba's cache).
"""
import argparse
import inspect
import json
import sys
import tempfile
import time
from pathlib import Path

BENCH = Path(inspect.currentframe().f_code.co_filename).resolve().parent
sys.path.insert(0, str(BENCH.parent))  # bootstrap: layout.py
import layout  # noqa: E402,F401  (puts the project's folders on sys.path)

import yade  # noqa: E402

import scene  # noqa: E402

_t_import = time.perf_counter()
from bridge_engine import BridgeEngine  # noqa: E402
IMPORT_S = time.perf_counter() - _t_import
from model import parameters, provenance, rundir  # noqa: E402
from bench.rss import peak_rss_kb  # noqa: E402
from model import outcome  # noqa: E402

O = yade.Omega()


class Profiled:
    """Stands in for the engine in PyRunner: every step() runs under cProfile.

    PyRunner may give each call a fresh Python thread state, so the profiler
    is enabled and disabled around every call rather than once.
    """

    def __init__(self, engine):
        import cProfile
        self.engine = engine
        self.profile = cProfile.Profile()

    def step(self):
        self.profile.enable()
        try:
            self.engine.step()
        finally:
            self.profile.disable()


def run(args):
    """Build, run and time one plugin chain; returns the result dict."""
    extra = dict(kv.split("=", 1) for kv in args.param)
    p = parameters.make(n=args.n, alpha=args.alpha, t_max=args.t_max, **extra)
    d = parameters.derive(p)
    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="bench-yade-")) / "run"
    writer = rundir.RunWriter(out)
    scene.build_chain(p, d, parameters.initial_positions(p, d))
    BridgeEngine.bulk_reads = args.reads == "bulk"
    t_setup = time.perf_counter()
    engine = BridgeEngine(p, d, writer, snapshot_every=args.snapshot_every, cut=args.cut)
    setup_s = time.perf_counter() - t_setup
    runner = Profiled(engine) if args.profile else engine
    scene.attach(runner)
    t0, c0 = time.perf_counter(), time.process_time()
    if args.max_steps:
        O.run(args.max_steps, True)
    else:
        O.run()
        O.wait()
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    steps = O.iter
    result = {"engine": "yade-plugin", "n": args.n, "alpha": args.alpha, "steps": steps,
              "seconds": seconds, "us_per_step": seconds / steps * 1e6,
              "cpu_seconds": cpu, "cpu_us_per_step": cpu / steps * 1e6,
              "ended_by": engine.ended_by if engine.done else "step_cap",
              "reads": "bulk" if engine._bulk is not None else "boost",
              "import_s": IMPORT_S, "setup_s": setup_s, "peak_rss_kb": peak_rss_kb()}
    if engine.error or engine.exception is not None:  # a numerical guard, or a bug
        result["error"] = engine.error or repr(engine.exception)
    if engine.done and args.out and "error" not in result:
        t1 = time.perf_counter()
        outcome.finalize(writer, p, d, "yade", engine.result(),
                         provenance.versions(yade=yade.config.version))
        result["finalize_s"] = time.perf_counter() - t1
        result["total_s"] = seconds + result["finalize_s"]
    else:
        writer.abort()
        if not args.out:
            out.parent.rmdir()
    if args.profile:
        runner.profile.dump_stats(args.profile)
    return result


def main(argv):
    ap = argparse.ArgumentParser(prog="yade -n -x bench/yade_plugin.py",
                                 description=__doc__.split("\n\n")[1])
    ap.add_argument("--n", type=int, default=32, help="spheres in the chain")
    ap.add_argument("--alpha", type=float, default=2.0, help="S_r / S0")
    ap.add_argument("--t-max", type=float, default=2e-4, help="simulated time limit (s)")
    ap.add_argument("--max-steps", type=int, default=0, help="stop after K steps (0: run to the end)")
    ap.add_argument("--snapshot-every", type=int, default=200, help="snapshot period (steps)")
    ap.add_argument("--param", action="append", default=[], metavar="KEY=VALUE",
                    help="another chain parameter (parameters.make), e.g. reform_bridges=1")
    ap.add_argument("--reads", choices=("bulk", "boost"), default="bulk",
                    help="positions and velocities: BulkStates (MPI, if there) or one call each")
    ap.add_argument("--cut", type=int, nargs="+", default=[0], metavar="B",
                    help="bridges cut at t = 0 (0-based)")
    ap.add_argument("--profile", default=None, help="write cProfile stats of step() here")
    ap.add_argument("--out", default=None, help="keep the run directory here")
    args = ap.parse_args(argv)
    print("RESULT-JSON:" + json.dumps(run(args)), flush=True)


main(sys.argv[1:])
