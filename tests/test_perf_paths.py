"""The fast paths of the fast engine change no bit (issue #19).

* the quiet tail (kernel._quiet_start): spheres at rest that feel exactly 0.0 are not
  evaluated; with and without it the state, events and snapshots are identical, also
  while the front is still inside the chain, with --end settled, --positions
  displacements, and where it must not engage (--noise, --naive-spacing);
* the two-pass step (kernel._gaps_and_flags, kernel._step_forces, the law only between
  the first and last intact stretched bridge): identical to the step pass by pass, on
  whole runs and on random gaps, contacts and bridge states;
* the fast engine still equals the YADE plugin byte for byte on such runs;
* the SIMD C reference (bench/reference_simd.c) ends in the fast engine's final state;
* rundir.RunWriter.snapshot writes the bytes of the per-value formatting it replaced.
No timings here (CI machines are shared).
"""
import io
import shutil

import numpy as np
import pytest

from fast_engine import batch, kernel
from model import parameters, rundir
from conftest import ROOT, chain_yade, fast_chain


def _run(params, skip, chunk, two_pass=True):
    """Whole batch through kernel.advance; (state, every event row, every snapshot row)."""
    specs = [parameters.RunSpec("fast", p, parameters.OutputOptions(snapshot_every=37))
             for p in params]
    chains, state = batch.pack(specs)
    chains.ipar[:, kernel.I_SKIP_QUIET] = int(skip)
    chains.ipar[:, kernel.I_TWO_PASS] = int(two_pass)
    buf = batch.buffers(chains)
    events, snaps, quiet_seen = [], [], []
    while np.any(state.status == kernel.RUNNING):
        n_ev, n_snap, n_rows = kernel.advance(chains, state, buf, chunk)
        events.append((buf.ev_i[:n_ev].copy(), buf.ev_f[:n_ev].copy()))
        snaps.append((buf.snap_i[:n_snap].copy(), buf.snap_f[:n_snap].copy(),
                      buf.snap_x[:n_rows].copy(), buf.snap_v[:n_rows].copy()))
        quiet_seen.append(state.quiet.copy())
    return state, events, snaps, quiet_seen


def _same(a, b):
    return a.shape == b.shape and np.array_equal(a, b, equal_nan=True)


VARIANTS = {
    "front-inside": dict(n=160, alpha=2.0, t_max=2e-6),
    "to-the-end": dict(n=40, alpha=1.5),
    "displacements": dict(n=120, alpha=2.0, t_max=2e-6, positions="displacements"),
    "settled": dict(n=24, alpha=1.3, end="settled"),
    "settled-displacements": dict(n=24, alpha=1.3, end="settled", positions="displacements"),
    "reform": dict(n=40, alpha=1.1, reform_bridges=True),
    "willett": dict(n=60, alpha=2.0, t_max=2e-6, capillary="willett-numeric"),
    "noise": dict(n=60, alpha=2.0, t_max=2e-6, noise=1e-10, seed=3),
    "naive": dict(n=60, alpha=2.0, t_max=2e-6, naive_spacing=True),
}


@pytest.mark.parametrize("name", VARIANTS)
def test_quiet_tail_changes_no_bit(name):
    p = parameters.make(**VARIANTS[name])
    fast, fev, fsn, quiet = _run([p], True, 613)  # resumed often: the tail must persist
    full, eev, esn, _ = _run([p], False, 613)
    for field in kernel.State._fields:
        if field not in ("work_s", "work_f", "quiet"):
            assert _same(getattr(fast, field), getattr(full, field)), field
    for a, b in zip(fev + fsn, eev + esn):
        for x, y in zip(a, b):
            assert _same(x, y)
    skipped = min(int(q[0]) for q in quiet[:1]) < p.n - 1
    if name in ("noise", "naive"):  # nothing provably at rest: no skipping
        assert all(int(q[0]) == p.n - 1 for q in quiet)
    elif name == "front-inside":
        assert skipped and int(fast.quiet[0]) < p.n - 1  # the tail never moved


def _assert_same_runs(a, b):
    (sa, eva, sna, _), (sb, evb, snb, _) = a, b
    for field in kernel.State._fields:
        if field not in ("work_s", "work_f"):
            assert _same(getattr(sa, field), getattr(sb, field)), field
    assert len(eva) == len(evb)
    for x, y in zip(eva + sna, evb + snb):
        for u, w in zip(x, y):
            assert _same(u, w)


TWO_PASS_VARIANTS = dict(VARIANTS, **{
    "scattered": dict(n=200, alpha=1.2),  # intact bridges left behind the front
    "paper-literal": dict(n=60, alpha=2.0, front_criterion="paper-literal",
                          front_eps=(0.3, 0.01, 0.1)),  # unsorted eps
    "alpha-4.5": dict(n=80, alpha=4.5),
})


@pytest.mark.parametrize("name", TWO_PASS_VARIANTS)
def test_two_pass_step_changes_no_bit(name):
    p = parameters.make(**TWO_PASS_VARIANTS[name])
    _assert_same_runs(_run([p], True, 501, two_pass=True), _run([p], True, 501, two_pass=False))


def test_two_pass_forces_equal_the_passes_one_by_one():
    """_gaps_and_flags + _step_forces against _gaps, the flags, _bagheri_forces, the intact
    mask and _contact_forces on random chains: every bit, every flag, lo/hi."""
    rng = np.random.default_rng(19)
    d = parameters.derive(parameters.make(n=8, alpha=2.0))
    ct = tuple(float(c) for c in d.coeffs[:6])
    table = np.zeros((2, 2))
    two_r, s_r, overlap = 2e-6, d.S_r, 0.5e-6
    for trial in range(400):
        m = int(rng.integers(1, 70))
        S0 = rng.choice([-1e-8, -1e-9, 0.0, 1e-9, 0.5 * s_r, 0.99 * s_r, 1.01 * s_r], m + 1)
        S0 = S0 * (1 + 0.1 * rng.normal(size=m + 1)) if trial % 2 else S0
        x = np.concatenate([[0.0], np.cumsum(two_r + S0[:m])])
        v = rng.normal(size=m + 1) * rng.choice([0.0, 1e-3, 1.0])
        intact = rng.random(m) < rng.choice([0.0, 0.1, 0.5, 1.0])
        contact = rng.random(m) < 0.5
        S = np.zeros(m)
        flags = kernel._gaps_and_flags(x, S, intact.view(np.uint8), contact.view(np.uint8),
                                       m, two_r, overlap, s_r)
        bad, breaking, touching, change, stretched, lo, hi = flags
        S_ref = np.zeros(m)
        assert bool(bad) == kernel._gaps(x, S_ref, m, False, 0.0, two_r, overlap)
        assert np.array_equal(S, S_ref)
        assert bool(breaking) == bool(np.any(intact & (S > s_r)))
        assert bool(touching) == bool(np.any(S <= 0))
        assert bool(change) == bool(np.any((S <= 0) != contact))
        pulls = np.flatnonzero(intact & (S > 0))
        assert bool(stretched) == (pulls.size > 0)
        assert (lo, hi) == ((pulls[0], pulls[-1]) if pulls.size else (m, -1))
        force = np.full(m, np.nan)
        kernel._step_forces(S, force, intact.view(np.uint8), v, lo, hi, m, ct, table,
                            d.contact_force, d.rho, d.damp)
        ref = np.zeros(m)
        kernel._bagheri_forces(S, ref, m, ct, table, d.contact_force)
        ref = np.where(intact, ref, 0.0)
        kernel._contact_forces(S, ref, v, m, d.rho, d.damp)
        assert np.array_equal(force.view(np.int64), ref.view(np.int64)), trial  # -0.0 too


def test_quiet_tail_in_a_batch():
    params = [parameters.make(**VARIANTS[k]) for k in ("front-inside", "noise", "to-the-end")]
    fast, fev, fsn, _ = _run(params, True, 997)
    full, eev, esn, _ = _run(params, False, 997)
    assert _same(fast.x, full.x) and _same(fast.v, full.v) and _same(fast.front_t, full.front_t)
    for a, b in zip(fev + fsn, eev + esn):
        for x, y in zip(a, b):
            assert _same(x, y)


@pytest.mark.parametrize("args", [("--n", 48, "--alpha", 2, "--t-max", 1.5e-6),
                                  ("--n", 16, "--alpha", 1.3, "--end", "settled")],
                         ids=["front-inside", "settled"])
def test_fast_equals_plugin_with_quiet_tail(tmp_path, args):
    for engine, run in (("yade", chain_yade), ("fast", fast_chain)):
        proc = run(*args, "--snapshot-every", 50, "--out", tmp_path / engine)
        assert proc.returncode == 0, proc.stderr
    for name in rundir.DATA_FILES:
        assert (tmp_path / "yade" / name).read_bytes() == (tmp_path / "fast" / name).read_bytes()


@pytest.mark.skipif(shutil.which("gcc") is None, reason="no gcc")
@pytest.mark.parametrize("n", [5, 33, 200])
def test_simd_reference_ends_in_the_fast_state(tmp_path, n):
    from bench import reference
    fn, report = reference.build_simd(tmp_path)
    assert any("vectorized" in line for line in report)
    p = parameters.make(n=n, alpha=2.0)
    d = parameters.derive(p)
    ref = reference.run_simd(fn, p, d)
    chains, state = batch.pack([parameters.RunSpec("fast", p, parameters.OutputOptions())])
    buf = batch.buffers(chains)
    while state.status[0] == kernel.RUNNING:
        kernel.advance(chains, state, buf, 5000)
    assert ref.steps == state.step[0]
    assert np.array_equal(ref.x, state.x) and np.array_equal(ref.v, state.v)
    assert np.array_equal(ref.intact, state.intact)
    assert _same(ref.front_t, state.front_t) and _same(ref.rupture_t, state.rupture_t)


class _Capture:
    snapshot_format = "csv"  # RunWriter.snapshot's text rows

    def __init__(self):
        self._snap = io.StringIO()


def test_snapshot_rows_are_per_value_reprs():
    rng = np.random.default_rng(7)
    specials = np.array([0.0, -0.0, 1e16, 1e22, 1.5e-5, 1e-7, 5e-324, 123456789012345678.0,
                         np.inf, -np.inf, np.nan, 2.0 ** 60, 0.1, 1 / 3])
    for trial in range(500):
        n = int(rng.integers(1, 40))
        x = rng.normal(size=n) * 10.0 ** rng.integers(-30, 30, n)
        v = rng.choice(specials, n) if trial % 3 == 0 else rng.normal(size=n) * 1e-3
        if trial % 5 == 0:
            x = np.round(x)
        t = np.float64(trial * 1.8511e-10)
        w = _Capture()
        rundir.RunWriter.snapshot(w, trial, t, x, v)
        reference = "".join(f"{trial},{float(t)!r},{i},{a!r},{b!r}\n" for i, (a, b)
                            in enumerate(zip(x.tolist(), v.tolist()), start=1))
        assert w._snap.getvalue() == reference
