"""The YADE plugin's fast paths change no bit (issue #19, target 4).

bridge_engine.BridgeEngine does the arithmetic of a step in one or two compiled calls
(bridge_step) and reads positions and velocities in one call into YADE
(bridge_engine.BulkStates, through YADE's MPI module) instead of coordsAndDisplacements
and one state.vel per sphere. The step it replaced (numpy, one call per operation, the
velocities read one by one) is kept below as the oracle (ORACLE). For every variant the
run directories written by the three (bench/yade_plugin.py --out: the compiled step with
bulk reads, with per-sphere reads, and the oracle) are byte-identical, and equal to the
fast engine's where the fast engine computes the same law with the same functions (the
laws bridge_step.compiles; for willett-numeric and rabinovich numpy's exp, log,
sin and cos differ from libm's in the last bit, so neither the old nor the new plugin
equals the fast engine there). No timings here (CI machines are shared).
"""
import importlib.util
import json

import pytest

from model import rundir
from conftest import ROOT, fast_chain, run_cmd

PLUGIN = ROOT / "bench" / "yade_plugin.py"
MARK = "RESULT-JSON:"
HAVE_MPI = importlib.util.find_spec("mpi4py") is not None

# The plugin's step before issue #19 target 4, verbatim (numpy; velocities one by one),
# as a subclass of today's engine (its state arrays are the same numbers in other places).
ORACLE = r'''
import math, runpy, sys, time
from pathlib import Path
ROOT = Path(sys.argv[1])
sys.path.insert(0, str(ROOT))
import layout  # noqa: F401
import numpy as np
import yade
import bridge_engine, chain_energy, hertz
from model import parameters

O = yade.Omega()
_max_reduce = np.maximum.reduce
_count = np.count_nonzero


class OracleEngine(bridge_engine.BridgeEngine):
    bulk_reads = False

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self._in_contact = False

    def _contact_velocities(self, b):
        states = self.states
        left, right = [], []
        shared, v = -1, 0.0
        for i in b.tolist():
            left.append(v if i == shared else states[i].vel[0])
            v = states[i + 1].vel[0]
            right.append(v)
            shared = i + 1
        both = np.array(left + right)
        return both[:b.size], both[b.size:]

    def _step(self):
        k = O.iter
        d = self.derived
        dt = d.dt
        t = k * dt
        state = self.gaps(k, t)
        if state is None:
            return
        x, S, lo = state
        if k == 0:
            self.started = time.perf_counter()
            self.event(0, 0.0, "cut", np.flatnonzero(~self.intact), x)
            self.S_prev = S.copy()
            self._add_force = O.forces.addF
        touching = bool(lo <= 0)
        contact = S <= 0 if touching else None
        fcap = self.capillary_forces(S, contact)
        if k == 0:
            self.F0 = fcap.copy()
        intact = self.intact
        if _max_reduce(S, initial=-math.inf, where=intact) > d.S_r:
            newly = intact & (S > d.S_r)
            for b in newly.nonzero()[0]:
                frac = (d.S_r - self.S_prev[b]) / (S[b] - self.S_prev[b]) if k else 0.0
                self.rupture_t[b] = (k - 1 + frac) * dt if k else 0.0
                self.event(k, self.rupture_t[b], "rupture", b, x)
            intact &= ~newly
        if self.params.reform_bridges and touching:
            again = ~intact & contact
            if _count(again):
                intact |= again
                self.n_reformed += int(again.sum())
                self.event(k, t, "reform", np.flatnonzero(again), x)
        fcap = np.where(intact, fcap, 0.0)
        self.front(k, t, fcap, x)
        force = fcap
        if touching or self._in_contact:
            if not touching:
                contact = np.zeros_like(self.contact)
            changed = contact != self.contact
            if _count(changed):
                for b in changed.nonzero()[0]:
                    self.event(k, t, "contact_start" if contact[b] else "contact_end", b, x)
                self.contact = contact
            self._in_contact = touching
        if touching:
            b = contact.nonzero()[0]
            v_left, v_right = self._contact_velocities(b)
            xi = -S[b]
            xi_dot = -(v_right - v_left)
            force[b] += hertz.contact_kernel(xi, xi_dot, d.rho, d.damp)
        add = self._add_force
        first, last = force.item(0), force.item(-1)
        if first:
            add(0, (first, 0.0, 0.0))
        for j, f in enumerate((force[1:] - force[:-1]).tolist(), 1):
            if f:
                add(j, (f, 0.0, 0.0))
        if last:
            add(self.n - 1, (-last, 0.0, 0.0))
        self.S_prev = S
        self.snapshot(k, t, x)
        done = finished = self.collapsed(S)
        if finished and self.paper_end_step is None:
            self.paper_end_step = k
        if self.settle:
            done = self.paper_end_step is not None and chain_energy.settled(
                chain_energy.mechanical_energy(S, self.velocities(), intact, d.mass, d.rho,
                                               d.contact_force, d.potential, d.S_r),
                d.work, d.u_min, self.n - 1, parameters.SETTLED_MARGIN)
        if done or t >= self.params.t_max:
            self.end(k, t, x, ("settled" if self.settle else "collapsed") if done
                     else "time_limit")


bridge_engine.BridgeEngine = OracleEngine  # what bench/yade_plugin.py imports
sys.argv = [str(ROOT / "bench" / "yade_plugin.py")] + sys.argv[2:]
runpy.run_path(sys.argv[0])  # not as __main__: YADE writes labels into __main__
'''

# name: (chain parameters, yade_plugin.py options, compare with the fast engine, what the
# run must show: an event kind in events.csv or how it ended)
VARIANTS = {
    "contacts": ({"n": 12, "alpha": 1.05}, [], True, ",contact_end,"),
    "reform": ({"n": 16, "alpha": 1.2, "reform_bridges": 1}, [], True, ",reform,"),
    "settled": ({"n": 16, "alpha": 1.3, "end": "settled"}, [], True, "settled"),
    "one-sided": ({"n": 12, "alpha": 1.5, "front_criterion": "paper-literal"}, [], True,
                  ",front,"),
    "eps": ({"n": 12, "alpha": 1.5, "front_eps": "1e-3,1e-10,0.5"}, [], True, ",front,"),
    "time-limit": ({"n": 40, "alpha": 2}, ["--t-max", "1e-6"], True, "time_limit"),
    "noise": ({"n": 16, "alpha": 1.5, "noise": 1e-10, "seed": 3}, [], True, ",rupture,"),
    "willett-analytic": ({"n": 10, "alpha": 1.5, "capillary": "willett-analytic"}, [], True,
                         ",rupture,"),
    "young-laplace": ({"n": 10, "alpha": 1.5, "capillary": "young-laplace",
                       "rupture": "young-laplace"}, [], True, ",contact_start,"),
    "willett-numeric": ({"n": 20, "alpha": 1.2, "capillary": "willett-numeric",
                         "reform_bridges": 1}, [], False, ",reform,"),
    "rabinovich": ({"n": 12, "alpha": 1.5, "capillary": "rabinovich"}, [], False, ",rupture,"),
    "cut-elsewhere": ({"n": 14, "alpha": 1.5}, ["--cut", "5", "9"], False, ",cut,10,"),
}


def _plugin(out, params, options, reads="bulk", oracle=None):
    cmd = ["yade", "-n", "-x"] + ([str(oracle), str(ROOT)] if oracle else [str(PLUGIN)])
    cmd += ["--n", str(params["n"]), "--alpha", str(params["alpha"]), "--snapshot-every", "50",
            "--reads", reads, "--out", str(out)] + options
    cmd += [f"--param={k}={v}" for k, v in params.items() if k not in ("n", "alpha")]
    proc = run_cmd(cmd)
    for line in proc.stdout.splitlines():
        if line.startswith(MARK):
            return json.loads(line[len(MARK):])
    raise AssertionError(f"exit {proc.returncode}:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")


@pytest.fixture(scope="module")
def oracle(tmp_path_factory):
    path = tmp_path_factory.mktemp("oracle") / "oracle_plugin.py"
    path.write_text(ORACLE)
    return path


@pytest.mark.parametrize("name", VARIANTS)
def test_plugin_paths_write_the_same_bytes(name, oracle, tmp_path):
    params, options, vs_fast, shows = VARIANTS[name]
    runs = {"bulk": _plugin(tmp_path / "bulk", params, options),
            "boost": _plugin(tmp_path / "boost", params, options, reads="boost"),
            "oracle": _plugin(tmp_path / "oracle", params, options, reads="boost",
                              oracle=oracle)}
    assert runs["boost"]["reads"] == "boost"
    if HAVE_MPI:
        assert runs["bulk"]["reads"] == "bulk"  # MPI there: the bulk path was taken
    assert len({(r["steps"], r["ended_by"]) for r in runs.values()}) == 1, runs
    assert (shows == runs["oracle"]["ended_by"]
            or shows in (tmp_path / "oracle" / "events.csv").read_text())  # the path was taken
    for fname in rundir.DATA_FILES:
        want = (tmp_path / "oracle" / fname).read_bytes()
        for path in ("bulk", "boost"):
            assert (tmp_path / path / fname).read_bytes() == want, (path, fname)
    if vs_fast:
        args = [f"--{k.replace('_', '-')}" if k == "reform_bridges" else
                f"--{k.replace('_', '-')}={v}" for k, v in params.items()] + options
        proc = fast_chain(*args, "--snapshot-every", 50, "--out", tmp_path / "fast")
        assert proc.returncode == 0, proc.stderr
        for fname in rundir.DATA_FILES:
            assert ((tmp_path / "fast" / fname).read_bytes()
                    == (tmp_path / "oracle" / fname).read_bytes()), ("fast", fname)


def test_numerical_guard_same_step_and_message(oracle, tmp_path):
    """Soft spheres overlap beyond the guard: the compiled step stops where the oracle does,
    with the same message, and nothing is written."""
    params = {"n": 16, "alpha": 2, "young": 1e6}
    runs = [_plugin(tmp_path / "bulk", params, []),
            _plugin(tmp_path / "boost", params, [], reads="boost"),
            _plugin(tmp_path / "oracle", params, [], reads="boost", oracle=oracle)]
    assert "overlap" in runs[0]["error"]
    assert len({(r["steps"], r["error"]) for r in runs}) == 1, runs
    assert not list(tmp_path.iterdir())


@pytest.mark.skipif(not HAVE_MPI, reason="no mpi4py")
def test_bulk_states_are_yades_bits(tmp_path):
    """BulkStates returns state.pos and state.vel of every body, bit for bit, mid-run."""
    script = tmp_path / "bulk_states_check.py"
    script.write_text(r'''
import sys; sys.path.insert(0, sys.argv[1]); import layout  # noqa
import json, numpy as np, yade, scene, bridge_engine
from model import parameters
O = yade.Omega()
p = parameters.make(n=24, alpha=1.1); d = parameters.derive(p)
scene.build_chain(p, d, parameters.initial_positions(p, d))
e = bridge_engine.BridgeEngine(p, d)
e.keep_thread_state = False  # the run is paused and resumed below
scene.attach(e)
same = []
for _ in range(6):
    O.run(700, True)
    e._bulk.read()
    same.append(bool(np.array_equal(e._bulk.x, [b.state.pos[0] for b in O.bodies])
                     and np.array_equal(e._bulk.v, [b.state.vel[0] for b in O.bodies])
                     and np.any(e._bulk.v != 0)))
print("RESULT-JSON:" + json.dumps({"same": same, "bulk": e._bulk is not None}))
''')
    proc = run_cmd(["yade", "-n", "-x", str(script), str(ROOT)])
    line = next((ln for ln in proc.stdout.splitlines() if ln.startswith(MARK)), None)
    assert line, proc.stdout[-2000:] + proc.stderr[-2000:]
    res = json.loads(line[len(MARK):])
    assert res["bulk"] and all(res["same"]), res
