"""One fast-engine chain in its own process, for timings and peak memory.

    /usr/bin/python3 bench/fast_run.py --n 32 --alpha 2 [--out DIR]

Imports the fast engine, compiles or loads its kernel (batch.warm_up,
timed: set NUMBA_CACHE_DIR to an empty directory for a cold compile), runs
the chain with batch.run_batch as fast_engine/fast_chain.py does, and
prints `RESULT-JSON:{...}`: the compile/load time, the kernel time (the
summary's wall_time_s), the run time including output, the step count,
the peak RSS of the process (VmHWM, bench/rss.py) and the size of the
snapshot file.

What a process pays once for all its runs is timed apart, as the kernel's
load is: `setup_s` is the provenance every summary carries (`git describe`
and the hash of the run code, computed once per process and cached), taken
before the run; `total_s` is the run itself, output included.
"""
import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

BENCH = Path(__file__).resolve().parent
sys.path.insert(0, str(BENCH.parent))  # bootstrap: layout.py
import layout  # noqa: E402,F401  (puts the project's folders on sys.path)

from bench import numba_cache  # noqa: E402
from model import parameters, provenance, rundir  # noqa: E402
from bench.rss import peak_rss_kb  # noqa: E402

numba_cache.configure()  # before kernel is imported


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=32)
    ap.add_argument("--alpha", type=float, default=2.0)
    ap.add_argument("--snapshot-every", type=int, default=200)
    ap.add_argument("--out", default=None, help="keep the run directory here")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    from fast_engine import batch
    imported = time.perf_counter() - t0
    compile_s = batch.warm_up()
    t0 = time.perf_counter()
    provenance.versions()  # once per process (cached): git describe, code hash
    setup_s = time.perf_counter() - t0
    p = parameters.make(n=args.n, alpha=args.alpha)
    with tempfile.TemporaryDirectory(prefix="bench-fast-") as tmp:
        out = Path(args.out) if args.out else Path(tmp) / "run"
        t0 = time.perf_counter()
        (res,) = batch.run_batch([parameters.RunSpec("fast", p, parameters.OutputOptions(
            out=str(out), snapshot_every=args.snapshot_every))])
        total = time.perf_counter() - t0
        if res.error:
            raise SystemExit(res.error)
        snap_bytes = rundir.snapshot_file(out).stat().st_size
    s = res.summary
    print("RESULT-JSON:" + json.dumps({
        "engine": "fast", "n": args.n, "alpha": args.alpha, "steps": s["steps"],
        "import_s": imported, "compile_s": compile_s, "setup_s": setup_s,
        "kernel_s": s["wall_time_s"], "total_s": total, "ended_by": s["ended_by"],
        "snapshot_bytes": snap_bytes, "peak_rss_kb": peak_rss_kb()}), flush=True)


if __name__ == "__main__":
    main()
