"""Run many chains through the compiled loop of fastchain.py and write their runs.

`run_batch(jobs)` integrates a list of `Job`s (one chain each: parameters,
derived values, output options, run directory) in one compiled loop, streams
their events and snapshots to their RunWriters and commits each directory
when its chain has ended. A chain that fails a numerical guard gets no
directory and is reported in the returned outcomes.
"""
import functools
import time
from dataclasses import dataclass

import numpy as np

import fastchain as fc
import parameters
import runio
import summary as outcome

EVENT_NAMES = runio.EVENT_KINDS
CHUNK_STEPS = 20000
SNAP_ROWS = 1 << 19


@dataclass
class Job:
    params: parameters.ChainParams
    derived: parameters.Derived
    output: parameters.OutputOptions
    out_dir: object


@dataclass
class Outcome:
    job: Job
    summary: dict = None     # None if the chain failed
    error: str = None


def _pack(jobs):
    """Flat arrays of a batch (all chains share one eps list)."""
    n = np.array([j.params.n for j in jobs])
    s_off = np.concatenate([[0], np.cumsum(n)]).astype(np.int64)
    b_off = np.concatenate([[0], np.cumsum(n - 1)]).astype(np.int64)
    fpar = np.zeros((len(jobs), fc.N_FPAR))
    ipar = np.zeros((len(jobs), fc.N_IPAR), dtype=np.int64)
    coeffs = np.zeros((len(jobs), jobs[0].derived.coeffs.size))
    width = max(j.derived.table.shape[1] for j in jobs)
    tables = np.zeros((len(jobs), 2, width))
    tables[:, 0, :] = np.inf  # padding past a table's end reads as its last value
    x = np.zeros(s_off[-1])
    intact = np.ones(b_off[-1], dtype=np.bool_)
    for c, j in enumerate(jobs):
        p, d = j.params, j.derived
        fpar[c, fc.F_DT], fpar[c, fc.F_TWO_R], fpar[c, fc.F_S_R] = d.dt, 2.0 * p.radius, d.S_r
        fpar[c, fc.F_CONTACT], fpar[c, fc.F_MASS], fpar[c, fc.F_RHO] = d.contact_force, d.mass, d.rho
        fpar[c, fc.F_DAMP], fpar[c, fc.F_T_MAX] = d.damp, p.t_max
        fpar[c, fc.F_OVERLAP] = parameters.OVERLAP_LIMIT * p.radius
        ipar[c] = [d.law, p.front_criterion == "two-sided", p.reform_bridges,
                   j.output.snapshot_every]
        coeffs[c] = d.coeffs
        w = d.table.shape[1]
        tables[c, :, :w] = d.table
        x[s_off[c]:s_off[c + 1]] = parameters.initial_positions(p, d)
        intact[b_off[c]] = False  # the cut
    return s_off, b_off, fpar, ipar, coeffs, tables, x, intact


def _flush(writers, sizes, eps, ev_i, ev_f, n_ev, snap_i, snap_f, snap_x, snap_v, n_snap):
    for r in range(n_ev):
        c, k, kind, bridge, e = (int(a) for a in ev_i[r])
        writers[c].event(k, ev_f[r, 0], EVENT_NAMES[kind], bridge + 1,
                         eps[e] if e >= 0 else None, ev_f[r, 1], ev_f[r, 2])
    for r in range(n_snap):
        c, k, row = (int(a) for a in snap_i[r])
        writers[c].snapshot(k, snap_f[r], snap_x[row:row + sizes[c]], snap_v[row:row + sizes[c]])


def run_batch(jobs, progress=None, chunk_steps=CHUNK_STEPS):
    """Integrate `jobs` (same front_eps list) to their ends; returns [Outcome].

    progress: optional callable(n_finished) called as chains finish.
    """
    warm_up()  # compile or load the kernel before any timing
    eps = np.asarray(jobs[0].params.front_eps, dtype=float)
    if any(tuple(j.params.front_eps) != tuple(eps) for j in jobs):
        raise ValueError("all chains of a batch need the same front_eps")
    s_off, b_off, fpar, ipar, coeffs, tables, x, intact = _pack(jobs)
    nc, nb_all = len(jobs), b_off[-1]
    v = np.zeros_like(x)
    contact = np.zeros(nb_all, dtype=np.bool_)
    s_prev, f0, rupture_t = np.zeros(nb_all), np.zeros(nb_all), np.full(nb_all, np.nan)
    reached = np.zeros((eps.size, nb_all), dtype=np.bool_)
    front_t = np.full((eps.size, nb_all), np.nan)
    step = np.zeros(nc, dtype=np.int64)
    status = np.zeros(nc, dtype=np.int64)
    n_reformed = np.zeros(nc, dtype=np.int64)
    nb_max = int(np.max(np.diff(b_off)))
    work_s, work_f = np.zeros(nb_max), np.zeros(nb_max)
    ev_cap = max(1 << 16, 8 * nb_max * (eps.size + 4))
    ev_i, ev_f = np.zeros((ev_cap, 5), dtype=np.int64), np.zeros((ev_cap, 3))
    snap_cap = max(SNAP_ROWS, 4 * int(np.max(np.diff(s_off))))
    snap_i, snap_f = np.zeros((snap_cap // 2, 3), dtype=np.int64), np.zeros(snap_cap // 2)
    snap_x, snap_v = np.zeros(snap_cap), np.zeros(snap_cap)

    outcomes = [Outcome(j) for j in jobs]
    writers = []
    try:
        for j in jobs:
            writers.append(runio.RunWriter(j.out_dir))
        sizes = np.diff(s_off)
        busy = np.zeros(nc)
        done = set()
        while len(done) < nc:
            before = step.copy()
            t0 = time.perf_counter()
            n_ev, n_snap, _ = fc.advance(s_off, b_off, fpar, ipar, coeffs, tables, eps,
                                         x, v, intact, contact, s_prev, f0, reached, front_t,
                                         rupture_t, step, status, n_reformed, work_s, work_f,
                                         ev_i, ev_f, snap_i, snap_f, snap_x, snap_v,
                                         chunk_steps)
            # share the compiled call's time among chains by the sphere-steps they did
            work = (step - before + 1) * sizes
            busy += (time.perf_counter() - t0) * work / max(work.sum(), 1)
            _flush(writers, sizes, eps, ev_i, ev_f, n_ev, snap_i, snap_f, snap_x, snap_v, n_snap)
            for c in np.flatnonzero(status != fc.RUNNING):
                if c in done:
                    continue
                done.add(c)
                outcomes[c] = _finish(jobs[c], writers[c], status[c], step[c], x, v, intact,
                                      rupture_t, front_t, n_reformed[c], busy[c],
                                      s_off[c], b_off[c])
                if progress is not None:
                    progress(len(done))
    finally:
        for w in writers:
            if not w.committed:
                w.abort()
    return outcomes


def _finish(job, writer, status, k, x, v, intact, rupture_t, front_t, n_reformed, busy, s0, b0):
    p, d = job.params, job.derived
    n = p.n
    if status in (fc.NONFINITE, fc.OVERLAP):
        writer.abort()
        overlap = None
        if status == fc.OVERLAP:
            overlap = -np.min(x[s0 + 1:s0 + n] - x[s0:s0 + n - 1] - 2.0 * p.radius)
        return Outcome(job, error=parameters.guard_message(k, k * d.dt, d.dt, overlap))
    result = outcome.RunResult(
        steps=int(k), t_end=k * d.dt,
        ended_by="collapsed" if status == fc.COLLAPSED else "time_limit",
        intact=intact[b0:b0 + n - 1].copy(), x=x[s0:s0 + n].copy(), v=v[s0:s0 + n].copy(),
        rupture_t=rupture_t[b0:b0 + n - 1].copy(), front_t=front_t[:, b0:b0 + n - 1].copy(),
        n_reformed=int(n_reformed), wall_time_s=float(busy))
    import numba
    s = outcome.finalize(writer, p, d, "fast", result,
                         runio.versions(yade=None, numba=numba.__version__), job.output.picture)
    return Outcome(job, summary=s)


@functools.lru_cache(maxsize=1)
def warm_up():
    """Compile (or load from cache) the kernel on a tiny chain, once; returns seconds."""
    t0 = time.perf_counter()
    p = parameters.make(n=3, alpha=2.0, t_max=1e-9)
    d = parameters.derive(p)
    arrays = _pack([Job(p, d, parameters.OutputOptions(), None)])
    s_off, b_off, fpar, ipar, coeffs, tables, x, intact = arrays
    nb = 2
    eps = np.asarray(p.front_eps)
    fc.advance(s_off, b_off, fpar, ipar, coeffs, tables, eps, x, np.zeros(3), intact,
               np.zeros(nb, np.bool_), np.zeros(nb), np.zeros(nb), np.zeros((eps.size, nb), np.bool_),
               np.zeros((eps.size, nb)), np.zeros(nb), np.zeros(1, np.int64), np.zeros(1, np.int64),
               np.zeros(1, np.int64), np.zeros(nb), np.zeros(nb),
               np.zeros((1024, 5), np.int64), np.zeros((1024, 3)), np.zeros((16, 3), np.int64),
               np.zeros(16), np.zeros(64), np.zeros(64), 10)
    return time.perf_counter() - t0
