"""Benchmarks of the YADE plugin and the fast engine: `make bench`.

    /usr/bin/python3 bench/bench.py [--quick] [--reps N] [--only SECTION ...]

Writes bench/results.json (every measurement) and bench/results.md (the
table of the targets, then one table per section). Every claim is a ratio
of things measured interleaved in this run (A B A B ..., medians):

  plugin   YADE plugin vs YADE native (ViscElCapMat, C++ only), per step,
           n = 32 and 256, and where a plugin step goes (statement profile,
           YADE's loop and PyRunner alone, cProfile).
  fast     fast engine vs YADE plugin on the same run (n = 32, alpha = 2, to
           the end, bit-identical outputs checked): kernel alone, with
           output; loading the compiled kernel and its cold compile apart.
  limit    fast engine per sphere-step vs minimal compiled loops (C and
           numba, bench/reference.*) doing the same arithmetic.
  scaling  wall time and peak RSS vs n for both engines, fitted exponents.
  sweep    the paper grid (300 runs) with sweeps/sweep.py on 2 cores, and
           runs per second of the batched fast engine.

The fast engine is fast_engine/kernel.py (through batch.run_batch,
as fast_chain.py and the sweeps run it). YADE runs are subprocesses
(`yade -n -x bench/...`); times are wall-clock unless a column says CPU
(process time, which a loaded machine inflates less). --quick: fewer
repetitions, step caps and a reduced sweep grid.
"""
import argparse
import dataclasses
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

BENCH = Path(__file__).resolve().parent
sys.path.insert(0, str(BENCH.parent))  # bootstrap: layout.py
import layout  # noqa: E402,F401  (puts the project's folders on sys.path)

from bench import numba_cache  # noqa: E402

numba_cache.configure()  # bench's compiled kernels (and this run's subprocesses') cache here

import numpy as np  # noqa: E402

from model import parameters, rundir  # noqa: E402

PY = "/usr/bin/python3"
MARK = "RESULT-JSON:"
SECTIONS = ("plugin", "fast", "limit", "quiet", "long", "scaling", "sweep", "bridges")
BRIDGES_NS = (100, 1000, 4000)
SCALING_NS = (16, 32, 64, 128, 256, 512, 1024)
SNAPSHOT_EVERY = 200  # the default of both command lines
NATIVE_STEPS = {32: 60000, 256: 20000}  # ~0.6 s and ~1.6 s: long enough not to be a load spike


# --- running things -----------------------------------------------------------------------

def log(msg):
    print(f"[bench {time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)


def loadavg():
    return "/".join(f"{x:.2f}" for x in os.getloadavg())


def run_json(cmd, env=None, timeout=3600):
    """Run a command that prints RESULT-JSON:{...}; returns the dict (plus process wall)."""
    t0 = time.perf_counter()
    proc = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, cwd=layout.ROOT,
                          timeout=timeout, env={**os.environ, **(env or {})})
    wall = time.perf_counter() - t0
    for line in proc.stdout.splitlines():
        if line.startswith(MARK):
            out = json.loads(line[len(MARK):])
            out["process_s"] = wall
            return out
    raise RuntimeError(f"{' '.join(map(str, cmd))}: exit {proc.returncode}, no result\n"
                       f"{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}")


def yade(script, *args, **kw):
    return run_json(["yade", "-n", "-x", BENCH / script, *args], **kw)


def plugin(n, alpha=2.0, max_steps=0, extra=(), out=None):
    return yade("yade_plugin.py", "--n", n, "--alpha", alpha, "--max-steps", max_steps, *extra,
                *(["--out", out] if out else []))


def native(n, steps, alpha=2.0):
    return yade("yade_native.py", "--n", n, "--alpha", alpha, "--steps", steps)


def fast(n, alpha=2.0, env=None, out=None):
    return run_json([PY, BENCH / "fast_run.py", "--n", n, "--alpha", alpha,
                     *(["--out", out] if out else [])], env=env)


def interleave(makers, reps):
    """{name: [result, ...]}: run every maker once per round, rounds in turn (A B A B ...)."""
    out = {name: [] for name in makers}
    for r in range(reps):
        for name, make in makers.items():
            log(f"  {name} ({r + 1}/{reps})")
            out[name].append(make())
    return out


def med(results, key):
    return statistics.median(r[key] for r in results)


def fit_exponent(ns, values):
    """Least-squares slope of log(value) against log(n)."""
    ns, values = np.asarray(ns, float), np.asarray(values, float)
    return float(np.polyfit(np.log(ns), np.log(values), 1)[0])


def target(number, name, value, limit, better="lower", unit="", note=""):
    """A row of the targets table; limit None: reported, no goal of its own."""
    met = None if limit is None else bool(value <= limit if better == "lower" else value >= limit)
    return {"number": number, "target": name, "value": value, "limit": limit, "better": better,
            "unit": unit, "met": met, "note": note}


def n_snapshots(steps, every=SNAPSHOT_EVERY):
    """Snapshots of a run of `steps` steps: every `every` steps from 0, and the last step."""
    return steps // every + 1 + (steps % every != 0)


# --- 1. YADE plugin vs YADE native ---------------------------------------------------------

def section_plugin(args):
    """Per-step cost of the plugin scene against YADE's own C++ capillary scene.

    n = 32: whole plugin runs and 60000 native steps. n = 256: whole plugin
    runs (the first 20000 steps with --quick) and 20000 native steps.
    """
    out = {"rows": [], "targets": []}
    for n, reps in ((32, args.reps + 2), (256, max(2, args.reps - 1))):
        cap = 20000 if args.quick and n == 256 else 0
        log(f"plugin vs native, n = {n} (load {loadavg()})")
        res = interleave({
            "plugin": lambda n=n, cap=cap: plugin(n, max_steps=cap),
            "native": lambda n=n: native(n, NATIVE_STEPS[n]),
        }, reps)
        row = {"n": n, "reps": reps, "plugin_steps": res["plugin"][0]["steps"],
               "plugin_capped": bool(cap), "native_steps": res["native"][0]["steps"],
               "native_bridges": res["native"][0]["bridges"]}
        for name, rs in res.items():
            row[f"{name}_us"] = med(rs, "us_per_step")
            row[f"{name}_cpu_us"] = med(rs, "cpu_us_per_step")
        row["ratio"] = row["plugin_us"] / row["native_us"]
        row["ratio_cpu"] = row["plugin_cpu_us"] / row["native_cpu_us"]
        row["raw"] = res
        out["rows"].append(row)
        out["targets"].append(target(
            1, f"YADE plugin / YADE native, µs per step, n = {n}", row["ratio"],
            3.0 if n == 32 else 1.5, unit="x",
            note=f"{row['plugin_us']:.3g} / {row['native_us']:.3g} µs; CPU time "
                 f"{row['ratio_cpu']:.3g}x"))
    out["profile"] = section_profile(args)
    return out


def section_profile(args):
    """Statement-level CPU profile of one iteration, loop overheads and cProfile top entries."""
    log("profile: statements of BridgeEngine._step (n = 32)")
    stages = yade("stage_profile.py", "--n", 32, "--reps", 1 if args.quick else 3)
    log("profile: cProfile of step() (n = 32)")
    with tempfile.TemporaryDirectory(prefix="bench-prof-") as tmp:
        stats_file = Path(tmp) / "step.pstats"
        run = plugin(32, extra=["--profile", stats_file])
        import pstats
        st = pstats.Stats(str(stats_file))
        top = sorted(st.stats.items(), key=lambda kv: -kv[1][2])[:12]
        calls = st.total_calls
        prof = [{"function": f"{Path(f).name}:{line}({fn})", "ncalls": nc, "tottime_s": tt,
                 "cumtime_s": ct} for (f, line, fn), (cc, nc, tt, ct, _) in top]
    return {"stages": stages, "cprofile_top": prof, "cprofile_total_calls": calls,
            "cprofile_steps": run["steps"]}


# --- 2. fast engine vs YADE plugin -----------------------------------------------------------

def chain_run(engine, out):
    """One run of the real command line (chain.py / fast_chain.py); returns its summary."""
    script = (["yade", "-n", "-x", layout.ROOT / "yade-scripts" / "chain.py"] if engine == "yade"
              else [PY, layout.ROOT / "fast_engine" / "fast_chain.py"])
    t0 = time.perf_counter()
    proc = subprocess.run([str(c) for c in script] + ["--n", "32", "--alpha", "2", "--out",
                                                      str(out)], capture_output=True, text=True,
                          cwd=layout.ROOT)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"{engine}: exit {proc.returncode}\n{proc.stderr[-2000:]}")
    s = rundir.read_summary(out)
    return {"loop_s": s["wall_time_s"], "process_s": wall, "steps": s["steps"]}


def section_fast(args):
    """n = 32, alpha = 2 to the end: the plugin against the fast engine, same run, same bytes.

    Kernel: the plugin's loop (it streams its snapshots and events to disk
    as it goes: its summary's wall_time_s) against the fast engine's compiled
    loop alone (which writes nothing). With output: both plus writing and
    committing the run directory (the fast engine's whole run_batch; the
    plugin's loop plus finalize), so both sides do the same work.
    """
    out = {"rows": [], "targets": []}
    reps = args.reps
    with tempfile.TemporaryDirectory(prefix="bench-fast-") as tmp:
        tmp = Path(tmp)
        counter = iter(range(10 ** 6))
        # compile into bench's cache first (a fresh clone has none), so that every
        # timed run loads the compiled kernel; the cold compile is measured below
        first = fast(16)
        log(f"fast vs plugin, n = 32, alpha = 2 (load {loadavg()})")
        res = interleave({
            "yade-plugin": lambda: plugin(32, out=tmp / f"y{next(counter)}"),
            "fast": lambda: fast(32, out=tmp / f"f{next(counter)}"),
        }, reps)
        # the real command lines of the two engines write the same bytes as the
        # runs timed above
        dirs = [tmp / "chain-yade", tmp / "chain-fast", tmp / "y0", tmp / "f1"]
        chain_run("yade", dirs[0])
        chain_run("fast", dirs[1])
        identical = all(len({(d / name).read_bytes() for d in dirs}) == 1
                        for name in rundir.DATA_FILES)
        log("cold compile of the fast engine (empty NUMBA_CACHE_DIR)")
        cold = fast(32, env={"NUMBA_CACHE_DIR": str(tmp / "numba-cache-cold")})
    ys, rs = res["yade-plugin"], res["fast"]
    row = {"n": 32, "alpha": 2.0, "reps": reps, "steps": rs[0]["steps"],
           "yade_iterations": ys[0]["steps"],
           "yade_loop_s": med(ys, "seconds"), "yade_total_s": med(ys, "total_s"),
           "yade_process_s": med(ys, "process_s"), "outputs_bit_identical": identical,
           "fast_kernel_s": med(rs, "kernel_s"), "fast_total_s": med(rs, "total_s"),
           "fast_process_s": med(rs, "process_s"), "fast_import_s": med(rs, "import_s"),
           "fast_load_s": med(rs, "compile_s"), "fast_cold_compile_s": cold["compile_s"],
           "fast_cold_process_s": cold["process_s"], "fast_first_call_s": first["compile_s"]}
    # ratios of medians and medians of the per-round ratios (A and B of one round)
    row["speedup_kernel"] = row["yade_loop_s"] / row["fast_kernel_s"]
    row["speedup_with_output"] = row["yade_total_s"] / row["fast_total_s"]
    row["speedup_kernel_rounds"] = statistics.median(
        y["seconds"] / f["kernel_s"] for y, f in zip(ys, rs))
    row["speedup_with_output_rounds"] = statistics.median(
        y["total_s"] / f["total_s"] for y, f in zip(ys, rs))
    row["speedup_process"] = row["yade_process_s"] / row["fast_process_s"]
    row["raw"] = res
    out["rows"].append(row)
    out["output_profile"] = output_profile(32, 3 if args.quick else 10)
    out["targets"] += [
        target(2, "fast engine / YADE plugin, n = 32, α = 2 (kernel)", row["speedup_kernel"],
               100, "higher", "x",
               note=f"{row['yade_loop_s']:.3g} s / {row['fast_kernel_s']:.3g} s; "
                    f"bit-identical outputs: {fmt(identical)}"),
        target(2, "fast engine / YADE plugin, n = 32, α = 2 (with output)",
               row["speedup_with_output"], 100, "higher", "x",
               note=f"{row['yade_total_s']:.3g} s / {row['fast_total_s']:.3g} s"),
        target(2, "fast engine: load compiled kernel / cold compile", row["fast_load_s"], None,
               unit="s", note=f"cold compile {row['fast_cold_compile_s']:.3g} s")]
    return out


def output_profile(n, reps):
    """Where the fast engine's time "with output" goes: cProfile of run_batch, in this process.

    The kernel (kernel.advance, a compiled call cProfile does not see)
    is the runs' wall_time_s; it is inside run_batch's own time, which is
    reported without it. Milliseconds per run, largest first.
    """
    import cProfile
    import pstats
    from fast_engine import batch
    log(f"fast engine: profile of a run with output, n = {n}")
    p = parameters.make(n=n, alpha=2.0)
    batch.warm_up()
    with tempfile.TemporaryDirectory(prefix="bench-outprof-") as tmp:
        jobs = lambda i: [parameters.RunSpec(  # noqa: E731
            "fast", p, parameters.OutputOptions(out=str(Path(tmp) / f"r{i}")))]
        batch.run_batch(jobs("warm"))
        prof, kernel = cProfile.Profile(), 0.0
        t0 = time.perf_counter()
        prof.enable()
        for i in range(reps):
            (o,) = batch.run_batch(jobs(i))
            kernel += o.summary["wall_time_s"]
        prof.disable()
        total = time.perf_counter() - t0
    rows = []
    for (f, line, fn), (cc, nc, tt, ct, _) in pstats.Stats(prof).stats.items():
        name = f"{Path(f).name}:{line}({fn})"
        if fn == "run_batch" and Path(f).name == "batch.py":
            tt -= kernel
            name += " without the kernel"
        rows.append({"function": name, "ms_per_run": tt / reps * 1e3, "calls_per_run": nc / reps})
    rows.sort(key=lambda r: -r["ms_per_run"])
    return {"n": n, "reps": reps, "ms_per_run": total / reps * 1e3,
            "kernel_ms_per_run": kernel / reps * 1e3, "top": rows[:10]}


# --- 3. against the limit --------------------------------------------------------------------

def final_state(run_dir):
    rows = (Path(run_dir) / "final.csv").read_text().splitlines()[1:]
    cols = [r.split(",") for r in rows]
    return np.array([float(c[1]) for c in cols]), np.array([float(c[2]) for c in cols])


def section_limit(args):
    """ns per sphere-step: fast engine vs the C and numba reference loops, whole alpha = 2 runs."""
    from fast_engine import batch
    from bench import reference
    out = {"rows": [], "targets": []}
    build = Path(tempfile.mkdtemp(prefix="bench-build-"))
    try:
        c_fn = reference.build_c(build)  # loaded: the file may go
    except (OSError, subprocess.CalledProcessError) as exc:
        log(f"no C reference ({exc}); the numba reference is the limit")
        c_fn = None
    try:
        simd_fn, simd_report = reference.build_simd(build)
    except (OSError, subprocess.CalledProcessError) as exc:
        log(f"no SIMD C reference ({exc})")
        simd_fn, simd_report = None, []
    finally:
        shutil.rmtree(build, ignore_errors=True)
    out["simd_vectorization_report"] = simd_report
    batch.warm_up()
    reference.warm_up()

    def kernel(p, d, tmp):
        (res,) = batch.run_batch([parameters.RunSpec("fast", p, parameters.OutputOptions(out=str(tmp)))])
        x, v = final_state(tmp)
        shutil.rmtree(tmp)
        return {"seconds": res.summary["wall_time_s"], "steps": res.summary["steps"], "x": x, "v": v}

    with tempfile.TemporaryDirectory(prefix="bench-warm-") as warm:
        p4 = parameters.make(n=4, alpha=2.0)
        kernel(p4, parameters.derive(p4), Path(warm) / "w")
    ref = "ref-c" if c_fn else "ref-numba"
    sizes = ((32, 5 * args.reps), (256, args.reps + 2), (1024, args.reps))  # n = 32: ~6 ms runs
    for n, reps in sizes:
        p = parameters.make(n=n, alpha=2.0)
        d = parameters.derive(p)
        tmp = Path(tempfile.mkdtemp(prefix="bench-limit-"))
        counter = iter(range(10 ** 6))
        log(f"limit, n = {n} (load {loadavg()})")
        makers = {"fast": lambda: kernel(p, d, tmp / f"r{next(counter)}")}
        if c_fn:
            makers["ref-c"] = lambda: vars(reference.run_c(c_fn, p, d))
        if simd_fn:
            makers["ref-simd"] = lambda: vars(reference.run_simd(simd_fn, p, d))
        if n <= 256:  # the numba reference is as slow as the old kernel: not needed beyond
            makers["ref-numba"] = lambda: vars(reference.run_numba(p, d))
        res = interleave(makers, reps)
        shutil.rmtree(tmp, ignore_errors=True)
        steps = res["fast"][0]["steps"]
        same = {name: bool(rs[0]["steps"] == steps
                           and np.array_equal(rs[0]["x"], res["fast"][0]["x"])
                           and np.array_equal(rs[0]["v"], res["fast"][0]["v"]))
                for name, rs in res.items() if name != "fast"}
        row = {"n": n, "steps": steps, "reps": reps, "reference": ref,
               "same_final_state_as_fast": same}
        for name, rs in res.items():
            row[f"{name}_ns"] = statistics.median(r["seconds"] for r in rs) / ((steps + 1) * n) * 1e9
        row["fast_over_ref"] = row["fast_ns"] / row[f"{ref}_ns"]
        if "ref-numba_ns" in row:
            row["ref-numba_over_ref"] = row["ref-numba_ns"] / row[f"{ref}_ns"]
        if simd_fn:
            row["fast_over_simd"] = row["fast_ns"] / row["ref-simd_ns"]
            out["targets"].append(target(
                3, f"fast engine / SIMD C reference, per sphere-step, n = {n}",
                row["fast_over_simd"], 1.5 if n == 1024 else None, unit="x",
                note=f"{row['fast_ns']:.3g} / {row['ref-simd_ns']:.3g} ns; same final bits: "
                     f"{fmt(same.get('ref-simd'))}"))
        if n == 1024:
            out["targets"].append(target(3, "fast engine, ns per sphere-step, n = 1024",
                                         row["fast_ns"], 4.0, unit="ns"))
        out["rows"].append(row)
        note = f"{row['fast_ns']:.3g} / {row[f'{ref}_ns']:.3g} ns; same final bits: " \
               f"{fmt(all(same.values()))}"
        out["targets"].append(target(3, f"fast engine / {'C' if c_fn else 'numba'} reference loop, "
                                        f"per sphere-step, n = {n}", row["fast_over_ref"],
                                     2.0 if n == 256 else None, unit="x", note=note))
        if n == 256:
            out["targets"].append(target(3, "fast engine, ns per sphere-step, n = 256",
                                         row["fast_ns"], 20.0, unit="ns"))
    return out


# --- the quiet tail, a long chain ------------------------------------------------------------

END_T_MAX = 1e-3  # s: long enough for every chain of this file to reach its end


def kernel_run(n, alpha=2.0, skip=True, t_max=END_T_MAX):
    """One chain through kernel.advance alone (no output), in-process, to its end (the
    default t_max would stop n >= 4096 early); seconds, steps, state."""
    from fast_engine import batch
    from fast_engine import kernel
    p = parameters.make(n=n, alpha=alpha, t_max=t_max)
    chains, state = batch.pack([parameters.RunSpec("fast", p, parameters.OutputOptions())])
    chains.ipar[:, kernel.I_SKIP_QUIET] = int(skip)
    buf = batch.buffers(chains)
    t0, c0 = time.perf_counter(), time.thread_time()
    while state.status[0] == kernel.RUNNING:
        kernel.advance(chains, state, buf, batch.CHUNK_STEPS)
    seconds, cpu = time.perf_counter() - t0, time.thread_time() - c0
    return {"seconds": seconds, "cpu_s": cpu, "steps": int(state.step[0]), "x": state.x.copy(),
            "v": state.v.copy(), "status": int(state.status[0])}


def section_quiet(args):
    """The kernel with and without skipping the quiet tail (exact: same final bits), interleaved."""
    from fast_engine import batch
    batch.warm_up()
    out = {"rows": [], "targets": []}
    sizes = ((256, args.reps + 2), (1024, args.reps)) + (() if args.quick else ((4096, 1),))
    for n, reps in sizes:
        log(f"quiet tail, n = {n} (load {loadavg()})")
        res = interleave({"skip": lambda n=n: kernel_run(n, skip=True),
                          "full": lambda n=n: kernel_run(n, skip=False)}, reps)
        a, b = res["skip"][0], res["full"][0]
        same = bool(a["steps"] == b["steps"] and np.array_equal(a["x"], b["x"])
                    and np.array_equal(a["v"], b["v"]))
        row = {"n": n, "reps": reps, "steps": a["steps"], "same_final_state": same,
               "skip_s": med(res["skip"], "seconds"), "full_s": med(res["full"], "seconds")}
        row["saved"] = 1.0 - row["skip_s"] / row["full_s"]
        out["rows"].append(row)
        out["targets"].append(target(
            6, f"quiet tail skipped: time saved, n = {n}", 100 * row["saved"], None,
            unit="%", note=f"{row['skip_s']:.3g} s / {row['full_s']:.3g} s; same final bits: "
                           f"{fmt(same)}"))
    return out


def section_long(args):
    """One chain of n = 8192, alpha = 2, to the end (t_max 1e-3), kernel alone, one core."""
    from fast_engine import batch
    batch.warm_up()
    n = 1024 if args.quick else 8192
    log(f"long chain, n = {n} (load {loadavg()})")
    from fast_engine import kernel
    r = kernel_run(n)
    row = {"n": n, "steps": r["steps"], "seconds": r["seconds"], "cpu_s": r["cpu_s"],
           "status": r["status"], "sphere_steps_per_s": (r["steps"] + 1) * n / r["seconds"]}
    ended = r["status"] == kernel.COLLAPSED  # the end of the cascade, not the time limit
    out = {"rows": [row], "targets": [target(
        7, f"one chain, n = {n}, α = 2, to the end, kernel wall time", r["seconds"],
        60.0 if n == 8192 else None, unit="s",
        note=f"{r['steps']} steps, {row['sphere_steps_per_s']:.3g} sphere-steps/s, one core "
             f"(CPU {r['cpu_s']:.3g} s); reached the end: {fmt(ended)}")]}
    if not ended:
        out["targets"][0]["met"] = False
    return out


# --- 4. scaling -------------------------------------------------------------------------------

def section_scaling(args, earlier=None):
    """Wall time and peak RSS against n, both engines; fitted exponents.

    Fast engine: medians of interleaved rounds over n (a subprocess each);
    YADE: one run per n. earlier: the results so far; the whole n = 256
    plugin run of section `plugin` is reused rather than repeated.
    """
    ns = [n for n in SCALING_NS if not args.quick or n <= 256]
    yade_full = 128 if args.quick else 256
    yade_cap = 5000 if args.quick else 10000
    out = {"rows": [], "targets": [], "yade_full_up_to": yade_full, "yade_step_cap": yade_cap}
    fast(16)  # compile/load once before the measurements
    fast_reps = max(2, args.reps)
    log(f"scaling: fast engine, n = {ns}, {fast_reps} rounds (load {loadavg()})")
    res = interleave({n: (lambda n=n: fast(n)) for n in ns}, fast_reps)
    for n in ns:
        rs = res[n]
        row = {"n": n, "steps": rs[0]["steps"], "fast_kernel_s": med(rs, "kernel_s"),
               "fast_total_s": med(rs, "total_s"), "fast_rss_mb": med(rs, "peak_rss_kb") / 1024,
               "snapshot_mb": rs[0]["snapshot_bytes"] / 2 ** 20}
        row["snapshot_in_memory_mb"] = n_snapshots(row["steps"]) * n * 16 / 2 ** 20
        row["fast_ns_per_sphere_step"] = row["fast_kernel_s"] / ((row["steps"] + 1) * n) * 1e9
        cap = 0 if n <= yade_full else yade_cap
        log(f"scaling: YADE plugin, n = {n}{f', first {cap} steps' if cap else ''}")
        y = _earlier_plugin_run(earlier, n) if not cap else None
        y = y or plugin(n, max_steps=cap)
        row["yade_measured_steps"] = y["steps"]
        row["yade_us_per_step"] = y["us_per_step"]
        row["yade_rss_mb"] = y["peak_rss_kb"] / 1024
        row["yade_wall_s"] = y["seconds"] if not cap else y["us_per_step"] * 1e-6 * (row["steps"] + 1)
        row["yade_extrapolated"] = bool(cap)
        row["raw_fast"] = rs
        out["rows"].append(row)
    big = [r for r in out["rows"] if r["n"] >= 64]
    whole = [r for r in big if not r["yade_extrapolated"]]  # YADE: whole runs only
    fit_ns, yade_ns = [r["n"] for r in big], [r["n"] for r in whole]
    out["exponents"] = {
        "steps": fit_exponent(fit_ns, [r["steps"] for r in big]),
        "fast_kernel": fit_exponent(fit_ns, [r["fast_kernel_s"] for r in big]),
        "fast_total": fit_exponent(fit_ns, [r["fast_total_s"] for r in big]),
        "yade_wall": fit_exponent(yade_ns, [r["yade_wall_s"] for r in whole]),
        "yade_per_step": fit_exponent(yade_ns, [r["yade_us_per_step"] for r in whole]),
        "fit_range": f"n = {fit_ns[0]} .. {fit_ns[-1]}",
        "yade_fit_range": f"n = {yade_ns[0]} .. {yade_ns[-1]}, whole runs",
    }
    first, last = out["rows"][0], out["rows"][-1]
    last_whole = whole[-1] if whole else last
    out["memory"] = {
        "fast_rss_growth_mb": last["fast_rss_mb"] - first["fast_rss_mb"],
        "yade_rss_growth_mb": last["yade_rss_mb"] - first["yade_rss_mb"],
        "yade_rss_growth_whole_mb": last_whole["yade_rss_mb"] - first["yade_rss_mb"],
        "snapshot_mb_largest": last["snapshot_mb"],
        "snapshot_in_memory_mb_largest": last["snapshot_in_memory_mb"],
        "snapshot_in_memory_mb_largest_whole": last_whole["snapshot_in_memory_mb"],
        "n_range": f"{first['n']} .. {last['n']}",
        "yade_whole_n_range": f"{first['n']} .. {last_whole['n']}"}
    e, m = out["exponents"], out["memory"]
    # O(n) memory: had the snapshots (n x steps values) been kept in memory, peak RSS
    # would grow by at least their float64 size between the smallest and largest n.
    # With --quick (n <= 256) the runs are too short for that to tell: the fast
    # engine's buffers hold up to 20000 steps of snapshots (a fifth of an n = 256 run)
    full = not args.quick
    out["targets"] += [
        target(4, f"fast engine wall ∝ n^p ({e['fit_range']})", e["fast_kernel"], None,
               note=f"steps ∝ n^{e['steps']:.3g}; with output n^{e['fast_total']:.3g}"),
        target(4, f"YADE plugin wall ∝ n^p ({e['yade_fit_range']})", e["yade_wall"], None,
               note=f"per step n^{e['yade_per_step']:.3g}"),
        target(4, f"fast engine peak RSS growth, n = {m['n_range']} (< snapshots' size: "
                  f"streamed)", m["fast_rss_growth_mb"],
               m["snapshot_in_memory_mb_largest"] if full else None,
               unit="MB", note=f"snapshots of n = {last['n']}: "
                               f"{m['snapshot_in_memory_mb_largest']:.3g} MB as float64, "
                               f"{m['snapshot_mb_largest']:.3g} MB on disk"),
        target(4, f"YADE plugin peak RSS growth, n = {m['yade_whole_n_range']}, whole runs "
                  f"(< snapshots' size: streamed)", m["yade_rss_growth_whole_mb"],
               m["snapshot_in_memory_mb_largest_whole"] if full else None, unit="MB",
               note=f"n = {m['n_range']}: {m['yade_rss_growth_mb']:.3g} MB")]
    return out


def _earlier_plugin_run(earlier, n):
    for row in (earlier or {}).get("plugin", {}).get("rows", []):
        if row["n"] == n and not row["plugin_capped"]:
            return row["raw"]["plugin"][0]
    return None


# --- 5. sweep throughput ------------------------------------------------------------------------

def section_sweep(args):
    """The paper grid through sweeps/sweep.py (2 workers), and the batched fast engine."""
    from fast_engine import batch
    from sweeps import grids
    from sweeps import runners
    from sweeps import executors
    import layout
    alphas = "1.05:1.3:0.05 1.5 2 3 4.5" if args.quick else grids.PAPER_ALPHAS
    ns = "16 32 64" if args.quick else grids.PAPER_NS
    axes = {"alpha": grids.expand(alphas), "n": grids.expand(ns)}
    root = Path(tempfile.mkdtemp(prefix=".sweep-", dir=BENCH))  # never runs/sweeps/paper
    jobs = 2
    out = {"grid": {"alphas": alphas, "ns": ns}, "jobs": jobs, "targets": []}
    try:
        name = "bench-paper-grid"
        points = grids.build_points(name, "fast", axes, {}, root=root)
        log(f"sweep: {len(points)} runs, sweeps/sweep.py with {jobs} workers (load {loadavg()})")
        t0 = time.perf_counter()
        rep = executors.run_sweep(name, points, jobs=jobs, progress=False, root=root)
        wall = time.perf_counter() - t0
        out.update({"runs": len(points), "done": rep["done"], "failed": len(rep["failed"]),
                    "time_limit": rep["time_limit"], "sweep_wall_s": wall,
                    "sweep_runs_per_s": len(points) / wall})
        shutil.rmtree(root / name, ignore_errors=True)
        # the batched engine alone: one process, the sweep's own batches, same grid
        batch.warm_up()
        log(f"sweep: {len(points)} runs through run_batch in one process")
        busy, t0 = 0.0, time.perf_counter()
        sphere_steps = 0
        for task in runners.make_tasks(points, 1):
            specs = [dataclasses.replace(pt, output=dataclasses.replace(
                pt.output, out=str(root / "batch" / Path(pt.out).name))) for pt in task]
            for o in batch.run_batch(specs):
                if o.summary:
                    busy += o.summary["wall_time_s"]
                    sphere_steps += (o.summary["steps"] + 1) * o.spec.params.n
            shutil.rmtree(root / "batch", ignore_errors=True)
        wall1 = time.perf_counter() - t0
        out.update({"batch_wall_s": wall1, "batch_kernel_s": busy,
                    "batch_runs_per_s": len(points) / wall1,
                    "batch_kernel_runs_per_s": len(points) / busy,
                    "batch_sphere_steps": sphere_steps,
                    "batch_ns_per_sphere_step": busy / sphere_steps * 1e9})
    finally:
        shutil.rmtree(root, ignore_errors=True)
    out["targets"] += [
        target(5, f"sweep: {out['runs']} runs, sweeps/sweep.py, {jobs} workers",
               out["sweep_runs_per_s"], None, unit="runs/s",
               note=f"{out['sweep_wall_s']:.3g} s; {out['done']} done, {out['failed']} failed"),
        target(5, "batched fast engine (run_batch, one process, same grid)",
               out["batch_runs_per_s"], None, unit="runs/s",
               note=f"{out['batch_wall_s']:.3g} s, of which {out['batch_kernel_s']:.3g} s in "
                    f"the kernel ({out['batch_kernel_runs_per_s']:.3g} runs/s)")]
    return out


def section_bridges(args):
    """CapillaryBridges on Hertz-Mindlin vs ViscElCapMat, per step, N = 100, 1000, 4000."""
    res = yade("bridges_bench.py", "--ns", *BRIDGES_NS, "--reps", 1 if args.quick else args.reps,
               "--steps-per-n", 100000 if args.quick else 400000)
    out = {"rows": [row for scene in res["scenes"].values() for row in scene.values()],
           "targets": []}
    for row in out["rows"]:
        row.pop("runs", None)
        if row["n"] >= 1000:
            out["targets"].append(target(
                6, f"CapillaryBridges + Hertz-Mindlin / YADE native, µs per step, N = {row['n']}, "
                f"{row['scene']}", row["ratio_engine_native"], 2.0, unit="x",
                note=f"{row['engine_us']:.4g} / {row['native_us']:.4g} µs; CPU "
                     f"{row['ratio_engine_native_cpu']:.3g}x; Mindlin alone {row['mindlin_us']:.4g} µs"))
    return out


# --- report ------------------------------------------------------------------------------------

def fmt(x, digits=3):
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (int, np.integer)):
        return str(x)
    return f"{x:.{digits}g}"


def markdown(results):
    """The targets table and one table per section, from the results dict."""
    env = results["environment"]
    loads = "; ".join(f"{k} {v}" for k, v in results.get("load", {}).items())
    lines = [f"Benchmarks (`make bench`, {env['when']}, {env['cpu']}, {env['cores']} cores; "
             f"{'quick mode; ' if results['quick'] else ''}medians of interleaved runs; "
             f"{fmt(results.get('seconds'))} s in all). Load average (1/5/15 min) at the start "
             f"of each section: {loads}.", ""]
    targets = [t for s in results["sections"].values() for t in s.get("targets", [])]
    targets.sort(key=lambda t: t.get("number", 0))
    if targets:
        lines += ["| # | target | measured | goal | met | |", "|---|---|---|---|---|---|"]
        for t in targets:
            goal = ("-" if t["limit"] is None else
                    ("≤ " if t["better"] == "lower" else "≥ ") + fmt(t["limit"]) + " " + t["unit"])
            met = "-" if t["met"] is None else ("yes" if t["met"] else "**no**")
            lines.append(f"| {t.get('number', '')} | {t['target']} | {fmt(t['value'])} {t['unit']} "
                         f"| {goal} | {met} | {t.get('note', '')} |")
        lines.append("")
    s = results["sections"]
    if "plugin" in s:
        lines += ["YADE plugin vs YADE native (µs per step; CPU = process time):", "",
                  "| n | plugin | plugin CPU | native | native CPU | ratio | ratio CPU |",
                  "|---|---|---|---|---|---|---|"]
        for r in s["plugin"]["rows"]:
            capped = f" (first {r['plugin_steps']} steps)" if r["plugin_capped"] else ""
            lines.append(f"| {r['n']} | {fmt(r['plugin_us'])}{capped} | {fmt(r['plugin_cpu_us'])} | "
                         f"{fmt(r['native_us'])} | {fmt(r['native_cpu_us'])} | {fmt(r['ratio'])} | "
                         f"{fmt(r['ratio_cpu'])} |")
        prof = s["plugin"].get("profile")
        if prof:
            st = prof["stages"]
            loop = st["loop_us_per_step"]
            lines += ["", f"Where a plugin step goes (n = 32, CPU µs per step, "
                          f"total {fmt(st['cpu_us_per_step'])} with the stamps): YADE's own loop "
                          f"{fmt(loop['yade_loop']['cpu_us'])}, an empty PyRunner "
                          f"{fmt(loop['pyrunner_noop']['cpu_us'] - loop['yade_loop']['cpu_us'])} "
                          f"(with the thread state kept, as the engine does, "
                          f"{fmt(loop['pyrunner_noop_kept']['cpu_us'] - loop['yade_loop']['cpu_us'])}"
                          f"); the statements of `_step`, largest first:", "",
                      "| µs | statement |", "|---|---|"]
            for label, us in sorted(st["stages_us_per_step"].items(), key=lambda kv: -kv[1])[:10]:
                lines.append(f"| {fmt(us, 2)} | `{label}` |")
            steps = prof.get("cprofile_steps") or s["plugin"]["rows"][0]["plugin_steps"]
            lines += ["", "cProfile of `step()` (n = 32, largest own time; it does not see "
                          "Boost.Python calls such as addF or state.vel, nor ufunc calls, which "
                          "count as their caller's own time):", "",
                      "| own µs per step | calls per step | function |", "|---|---|---|"]
            for e in prof["cprofile_top"][:6]:
                lines.append(f"| {fmt(e['tottime_s'] / steps * 1e6, 2)} | "
                             f"{fmt(e['ncalls'] / steps, 2)} | `{e['function']}` |")
    if "fast" in s:
        r = s["fast"]["rows"][0]
        lines += ["", f"Fast engine vs YADE plugin, n = 32, α = 2 to the end ({r['steps']} steps; "
                      f"outputs of chain.py, fast_chain.py and the timed runs bit-identical: "
                      f"{fmt(r['outputs_bit_identical'])}). The plugin's run streams its "
                      f"snapshots and events to disk, the fast kernel writes nothing; "
                      f"\"with output\" is both plus writing and committing the run directory "
                      f"(medians of the per-round ratios: {fmt(r['speedup_kernel_rounds'])}, "
                      f"{fmt(r['speedup_with_output_rounds'])}):", "",
                  "| engine | run (s) | speed-up | with output (s) | speed-up | process (s) | "
                  "load compiled (s) | cold compile (s) |", "|---|---|---|---|---|---|---|---|",
                  f"| YADE plugin | {fmt(r['yade_loop_s'])} | 1 | {fmt(r['yade_total_s'])} | 1 | "
                  f"{fmt(r['yade_process_s'])} | - | - |",
                  f"| fast engine | {fmt(r['fast_kernel_s'])} | {fmt(r['speedup_kernel'])} | "
                  f"{fmt(r['fast_total_s'])} | {fmt(r['speedup_with_output'])} | "
                  f"{fmt(r['fast_process_s'])} | {fmt(r['fast_load_s'])} | "
                  f"{fmt(r['fast_cold_compile_s'])} |"]
        op = s["fast"].get("output_profile")
        if op:
            lines += ["", f"Where a fast-engine run with output goes (n = {op['n']}, cProfile, "
                          f"in-process, {op['reps']} runs): {fmt(op['ms_per_run'])} ms per run "
                          f"under the profiler, of which {fmt(op['kernel_ms_per_run'])} ms in the "
                          f"kernel; largest own times:", "",
                      "| ms per run | calls per run | function |", "|---|---|---|"]
            for e in op["top"][:8]:
                lines.append(f"| {fmt(e['ms_per_run'], 2)} | {fmt(e['calls_per_run'], 3)} | "
                             f"`{e['function']}` |")
    if "limit" in s:
        lines += ["", "Against the limit (ns per sphere-step, α = 2 to the end):", "",
                  "| n | fast engine | C reference | SIMD C reference | numba reference | "
                  "fast / C | fast / SIMD | same final state |", "|---|---|---|---|---|---|---|---|"]
        for r in s["limit"]["rows"]:
            same = all(r["same_final_state_as_fast"].values())
            lines.append(f"| {r['n']} | {fmt(r['fast_ns'])} | {fmt(r.get('ref-c_ns'))} | "
                         f"{fmt(r.get('ref-simd_ns'))} | {fmt(r.get('ref-numba_ns'))} | "
                         f"{fmt(r['fast_over_ref'])} | {fmt(r.get('fast_over_simd'))} | {fmt(same)} |")
        rep = s["limit"].get("simd_vectorization_report") or []
        if rep:
            lines += ["", "gcc's vectorization report for reference_simd.c (-fopt-info-vec-optimized): "
                      + "; ".join(rep)]
    if "quiet" in s:
        lines += ["", "The quiet tail (kernel alone, α = 2 to the end; spheres at rest ahead of the "
                      "disturbance not evaluated, exact):", "",
                  "| n | steps | skipping (s) | every sphere (s) | saved | same final state |",
                  "|---|---|---|---|---|---|"]
        for r in s["quiet"]["rows"]:
            lines.append(f"| {r['n']} | {r['steps']} | {fmt(r['skip_s'])} | {fmt(r['full_s'])} | "
                         f"{fmt(100 * r['saved'])} % | {fmt(r['same_final_state'])} |")
    if "long" in s:
        for r in s["long"]["rows"]:
            lines += ["", f"Long chain: n = {r['n']}, α = 2, t_max = 1e-3 s, kernel alone on one "
                          f"core: {fmt(r['seconds'])} s for {r['steps']} steps, "
                          f"{fmt(r['sphere_steps_per_s'])} sphere-steps/s."]
    if "scaling" in s:
        sc = s["scaling"]
        lines += ["", f"Scaling (α = 2 to the end; YADE runs beyond n = {sc['yade_full_up_to']} "
                      f"are timed over their first {sc['yade_step_cap']} steps only, marked ≥: "
                      f"that per-step cost times the run's step count is a lower bound, the "
                      f"later steps have more contacts):", "",
                  "| n | steps | fast (s) | fast ns/sphere-step | fast with output (s) | "
                  "YADE plugin (s) | YADE µs/step | fast RSS (MB) | YADE RSS (MB) | "
                  "snapshots on disk (MB) |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for r in sc["rows"]:
            bound = "≥ " if r["yade_extrapolated"] else ""
            lines.append(f"| {r['n']} | {r['steps']} | {fmt(r['fast_kernel_s'])} | "
                         f"{fmt(r['fast_ns_per_sphere_step'])} | {fmt(r['fast_total_s'])} | "
                         f"{bound}{fmt(r['yade_wall_s'])} | {fmt(r['yade_us_per_step'])} | "
                         f"{fmt(r['fast_rss_mb'])} | {fmt(r['yade_rss_mb'])} | "
                         f"{fmt(r['snapshot_mb'])} |")
        e, m = sc["exponents"], sc["memory"]
        lines += ["", f"Fitted exponents (wall ∝ n^p, {e['fit_range']}): steps {fmt(e['steps'])}, "
                      f"fast engine {fmt(e['fast_kernel'])} (with output {fmt(e['fast_total'])}); "
                      f"YADE plugin {fmt(e['yade_wall'])} (per step {fmt(e['yade_per_step'])}; "
                      f"{e['yade_fit_range']}). Peak RSS grows by {fmt(m['fast_rss_growth_mb'])} MB "
                      f"(fast) and {fmt(m['yade_rss_growth_mb'])} MB (YADE) from n = {m['n_range']}, "
                      f"while the snapshots of the largest run are {fmt(m['snapshot_in_memory_mb_largest'])} "
                      f"MB as float64 ({fmt(m['snapshot_mb_largest'])} MB on disk): "
                      f"snapshots stream to disk."]
    if "sweep" in s and "runs" in s["sweep"]:
        w = s["sweep"]
        lines += ["", f"Sweep: {w['runs']} runs (α {w['grid']['alphas']}; n {w['grid']['ns']}) "
                      f"with `sweeps/sweep.py --jobs {w['jobs']}`: {fmt(w['sweep_wall_s'])} s, "
                      f"{fmt(w['sweep_runs_per_s'])} runs/s ({w['done']} done, {w['failed']} failed, "
                      f"{w['time_limit']} at the time limit). Batched fast engine in one process "
                      f"(run_batch, the sweep's batches, same grid): {fmt(w['batch_wall_s'])} s, "
                      f"{fmt(w['batch_runs_per_s'])} runs/s ({fmt(w['batch_kernel_s'])} s in the "
                      f"kernel, {fmt(w['batch_ns_per_sphere_step'])} ns per sphere-step; the rest "
                      f"is writing the run directories)."]
    if "bridges" in s:
        lines += ["", "3D capillary engine vs YADE native (µs per step):", "",
                  "| scene | N | interactions | native | engine | Mindlin alone | own | ratio | "
                  "ratio CPU | µs/interaction |", "|---|---|---|---|---|---|---|---|---|---|"]
        for r in s["bridges"]["rows"]:
            lines.append(f"| {r['scene']} | {r['n']} | {r['interactions']} | {fmt(r['native_us'])} | "
                         f"{fmt(r['engine_us'])} | {fmt(r['mindlin_us'])} | {fmt(r['engine_own_us'])} | "
                         f"{fmt(r['ratio_engine_native'])} | {fmt(r['ratio_engine_native_cpu'])} | "
                         f"{fmt(r['python_us_per_interaction'])} |")
    for name, err in results.get("errors", {}).items():
        lines += ["", f"Section {name} failed: {err}"]
    return "\n".join(lines) + "\n"


def environment():
    cpu = platform.processor() or "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numba
    return {"when": time.strftime("%Y-%m-%d %H:%M"), "cpu": cpu, "cores": os.cpu_count(),
            "python": sys.version.split()[0], "numpy": np.__version__,
            "numba": numba.__version__}


def main(argv=None):
    ap = argparse.ArgumentParser(prog="bench/bench.py",
                                 description=__doc__.split("\n\n", 2)[2],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true",
                    help="short version: fewer repetitions, step caps, small sweep grid")
    ap.add_argument("--reps", type=int, default=None,
                    help="repetitions of each interleaved measurement (default 3, quick 2)")
    ap.add_argument("--only", nargs="+", choices=SECTIONS, default=None, help="run these sections")
    ap.add_argument("--out", default=str(BENCH / "results.json"), help="results file (JSON)")
    ap.add_argument("--md", default=str(BENCH / "results.md"), help="table file (markdown)")
    ap.add_argument("--report-only", action="store_true",
                    help="measure nothing: rewrite the markdown table from the results file")
    args = ap.parse_args(argv)
    if args.report_only:
        Path(args.md).write_text(markdown(json.loads(Path(args.out).read_text())))
        print(Path(args.md).read_text())
        return 0
    args.reps = args.reps or (2 if args.quick else 3)
    sections = [name for name in SECTIONS if name in (args.only or SECTIONS)]
    results = {"quick": args.quick, "reps": args.reps, "environment": environment(),
               "load": {}, "sections": {}, "errors": {}}
    t0 = time.perf_counter()
    runners = {"plugin": section_plugin, "fast": section_fast, "limit": section_limit,
               "quiet": section_quiet, "long": section_long,
               "scaling": lambda a: section_scaling(a, results["sections"]),
               "sweep": section_sweep, "bridges": section_bridges}
    for name in sections:
        results["load"][name] = loadavg()
        log(f"section {name} (load {results['load'][name]})")
        t1 = time.perf_counter()
        try:
            results["sections"][name] = runners[name](args)
            results["sections"][name]["seconds"] = time.perf_counter() - t1
        except Exception as exc:  # keep the other sections; the table says what failed
            results["errors"][name] = f"{type(exc).__name__}: {exc}"
            log(f"section {name} failed: {exc}")
    results["load"]["end"] = loadavg()
    results["seconds"] = time.perf_counter() - t0
    Path(args.out).write_text(json.dumps(results, indent=1, default=float) + "\n")
    Path(args.md).write_text(markdown(results))
    print(Path(args.md).read_text())
    log(f"done in {results['seconds']:.0f} s: {args.out}, {args.md}")
    return 1 if results["errors"] else 0


if __name__ == "__main__":
    sys.exit(main())
