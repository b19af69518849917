"""Where one plugin iteration spends its time: per statement of BridgeEngine._step, in YADE.

    yade -n -x bench/stage_profile.py --n 32 --alpha 2 [--engine-file F] [--reps R]

cProfile cannot see YADE's own Python API (Boost.Python functions such as
O.forces.addF, state.vel or coordsAndDisplacements are not profiled), nor
numpy's ufunc calls, so this script measures the statements themselves: it
writes an instrumented copy of the engine file in which a CPU-time stamp
(time.thread_time_ns, so time the process spends descheduled does not
count) is taken before every top-level statement of _step, runs the chain
with it, and reports microseconds per step for each statement (compound
statements such as an `if` block count as one). The stamps themselves
cost ~0.1-0.3 us each and are included. In the same process it also times
the loop without our engine (ForceResetter + NewtonIntegrator, and with a
PyRunner that calls an empty method, with and without the thread-state
keeper) so the whole step is accounted for, and (`api`) what one call into
YADE costs (addF, state.vel, coordsAndDisplacements, BulkStates.read) and
the compiled step, with the addF calls and spheres in contact per step of a
whole run. Prints `RESULT-JSON:{...}`.
"""
import argparse
import ast
import builtins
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
from model import parameters, rundir  # noqa: E402

O = yade.Omega()
STAMP = "_bench_stamp"


def instrument(source):
    """Source with `_bench_stamp(label)` before every top-level statement of _step."""
    tree = ast.parse(source)
    lines = source.split("\n")
    step = next(node for node in ast.walk(tree)
                if isinstance(node, ast.FunctionDef) and node.name == "_step")
    inserts = []
    for stmt in step.body:
        text = lines[stmt.lineno - 1].strip()
        indent = lines[stmt.lineno - 1][:len(lines[stmt.lineno - 1]) - len(text)]
        label = f"L{stmt.lineno}: {text[:60]}"
        inserts.append((stmt.lineno - 1, f"{indent}{STAMP}({label!r})"))
    last = step.body[-1]
    indent = lines[last.lineno - 1][:len(lines[last.lineno - 1]) - len(lines[last.lineno - 1].lstrip())]
    inserts.append((last.end_lineno, f"{indent}{STAMP}(None)"))
    for index, text in sorted(inserts, reverse=True):
        lines.insert(index, text)
    return f"from bench.stage_timer import stamp as {STAMP}\n" + "\n".join(lines)


def time_loop(n_steps, runner=None):
    """CPU and wall seconds per step of the current scene for n_steps, with `runner`."""
    builtins._bench_noop = runner
    t0, c0 = time.perf_counter(), time.process_time()
    O.run(n_steps, True)
    return (time.process_time() - c0) / n_steps, (time.perf_counter() - t0) / n_steps


class Noop:
    """A PyRunner target that does nothing (optionally keeping the thread state)."""

    def __init__(self, keep):
        import monitor
        self.keeper = monitor.ThreadStateKeeper() if keep else None

    def step(self):
        if self.keeper is not None:
            self.keeper.hold()


def overheads(p, d, n_steps, reps):
    """Per-step cost of YADE's loop alone and of an empty PyRunner (medians of reps)."""
    from yade.wrapper import PyRunner
    x0 = parameters.initial_positions(p, d)
    rows = {"yade_loop": [], "pyrunner_noop": [], "pyrunner_noop_kept": []}
    for _ in range(reps):
        for name in rows:
            scene.build_chain(p, d, x0)
            if name == "yade_loop":
                O.engines = [O.engines[0], O.engines[-1]]
                runner = None
            else:
                engines = list(O.engines)
                engines[1] = PyRunner(command="_bench_noop.step()", iterPeriod=1)
                O.engines = engines
                runner = Noop(keep=name.endswith("kept"))
            rows[name].append(time_loop(n_steps, runner))
    return {name: {"cpu_us": 1e6 * sorted(c for c, _ in v)[len(v) // 2],
                   "wall_us": 1e6 * sorted(w for _, w in v)[len(v) // 2]}
            for name, v in rows.items()}


def api_costs(p, d, reps=2000):
    """What a step calls into YADE: microseconds per call (timeit, best of 5, main thread)
    and calls per step of a whole run (counted in a separate, untimed run)."""
    import timeit
    import numpy as np
    import yade._utils
    import bridge_engine
    import bridge_step as bs

    class Counted(bridge_engine.BridgeEngine):
        """Counts addF calls and spheres in contact (untimed)."""
        add_calls = contact_spheres = 0

        def _step(self):
            super()._step()
            if self._add_force is not None and not hasattr(self, "_real_add"):
                self._real_add = self._add_force
                self._add_force = self._counted_add
            touching = np.concatenate(([False], self._S <= 0, [False]))
            self.contact_spheres += int(np.count_nonzero(touching[1:] | touching[:-1]))

        def _counted_add(self, j, f):
            self.add_calls += 1
            self._real_add(j, f)

    scene.build_chain(p, d, parameters.initial_positions(p, d))
    engine = Counted(p, d)
    engine.keep_thread_state = False  # paused and resumed below
    scene.attach(engine)
    O.run()
    O.wait()
    steps = O.iter
    states, add, coords = engine.states, O.forces.addF, yade._utils.coordsAndDisplacements
    bulk = bridge_engine.bulk_states(p.n)
    x = np.asarray(coords(0)[0], float)
    fw, bw, ids, ip, par, table = (np.array(a) for a in engine._args)
    ip[bs.I_FRONT_DONE] = 1  # the front is done after most of a run's steps
    ip[bs.I_HAVE_VEL] = 1
    v = fw[bs.VEL]
    tests = {
        "addF": lambda: add(3, (1e-12, 0.0, 0.0)),
        "state.vel[0]": lambda: states[3].vel[0],
        "coordsAndDisplacements + fromiter": lambda: np.fromiter(coords(0)[0], float, p.n),
        "bridge_step.forces": lambda: bs.forces(steps, x, v, fw, bw, ids, ip, par, table),
    }
    if bulk is not None:
        tests["BulkStates.read"] = bulk.read
    per_call = {name: 1e6 * min(timeit.repeat(fn, number=reps, repeat=5)) / reps
                for name, fn in tests.items()}
    return {"us_per_call": per_call, "addF_per_step": engine.add_calls / steps,
            "contact_spheres_per_step": engine.contact_spheres / steps}


def main(argv):
    ap = argparse.ArgumentParser(prog="yade -n -x bench/stage_profile.py",
                                 description=__doc__.split("\n\n")[1])
    ap.add_argument("--n", type=int, default=32)
    ap.add_argument("--alpha", type=float, default=2.0)
    ap.add_argument("--engine-file", default=str(layout.ROOT / "yade-scripts" / "bridge_engine.py"))
    ap.add_argument("--overhead-steps", type=int, default=5000)
    ap.add_argument("--reps", type=int, default=3)
    args = ap.parse_args(argv)
    import importlib.util
    from bench import stage_timer
    p = parameters.make(n=args.n, alpha=args.alpha)
    d = parameters.derive(p)
    with tempfile.TemporaryDirectory(prefix="stage-profile-") as tmp:
        path = Path(tmp) / "bridge_engine_instrumented.py"
        path.write_text(instrument(Path(args.engine_file).read_text()))
        spec = importlib.util.spec_from_file_location("bridge_engine_instrumented", path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        writer = rundir.RunWriter(Path(tmp) / "run")
        scene.build_chain(p, d, parameters.initial_positions(p, d))
        engine = module.BridgeEngine(p, d, writer)
        scene.attach(engine)
        t0, c0 = time.perf_counter(), time.process_time()
        O.run()
        O.wait()
        cpu, wall = time.process_time() - c0, time.perf_counter() - t0
        writer.abort()
    steps = O.iter
    stages = stage_timer.totals()
    loop = overheads(p, d, args.overhead_steps, args.reps)
    api = api_costs(p, d)
    print("RESULT-JSON:" + json.dumps({
        "n": p.n, "alpha": args.alpha, "steps": steps,
        "cpu_us_per_step": cpu / steps * 1e6, "wall_us_per_step": wall / steps * 1e6,
        "stages_us_per_step": {k: v / steps / 1e3 for k, v in stages.items()},
        "loop_us_per_step": loop, "api": api}), flush=True)


main(sys.argv[1:])
