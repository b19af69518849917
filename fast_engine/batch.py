"""Run many chains through the compiled loop of kernel.py and write their runs.

`run_batch(specs)` integrates a list of parameters.RunSpec (one chain each)
in one compiled loop, streams their events and snapshots to their
RunWriters and commits each directory when its chain has ended. A chain
that fails a numerical guard gets no directory and is reported in the
returned outcome.Finished records.
"""
import functools
import time

import numpy as np

from . import kernel
from model import chain_rules, outcome, parameters, provenance, rundir

CHUNK_STEPS = 20000
SNAP_ROWS = 1 << 19


def pack(specs):
    """(kernel.Chains, kernel.State) of a batch at t = 0 (all chains share one eps list)."""
    n = np.array([s.params.n for s in specs])
    s_off = np.concatenate([[0], np.cumsum(n)]).astype(np.int64)
    b_off = np.concatenate([[0], np.cumsum(n - 1)]).astype(np.int64)
    fpar = np.zeros((len(specs), kernel.N_FPAR))
    ipar = np.zeros((len(specs), kernel.N_IPAR), dtype=np.int64)
    coeffs = np.zeros((len(specs), specs[0].derived.coeffs.size))
    width = max(s.derived.table.shape[1] for s in specs)
    tables = np.zeros((len(specs), 2, width))
    tables[:, 0, :] = np.inf  # padding past a table's end reads as its last value
    potentials = np.zeros((len(specs), specs[0].derived.potential.size))
    x = np.zeros(s_off[-1])
    intact = np.ones(b_off[-1], dtype=np.bool_)
    for c, spec in enumerate(specs):
        p, d = spec.params, spec.derived
        fpar[c, kernel.F_DT], fpar[c, kernel.F_TWO_R], fpar[c, kernel.F_S_R] = d.dt, 2.0 * p.radius, d.S_r
        fpar[c, kernel.F_CONTACT], fpar[c, kernel.F_MASS], fpar[c, kernel.F_RHO] = (
            d.contact_force, d.mass, d.rho)
        fpar[c, kernel.F_DAMP], fpar[c, kernel.F_T_MAX] = d.damp, p.t_max
        fpar[c, kernel.F_OVERLAP] = chain_rules.OVERLAP_LIMIT * p.radius
        fpar[c, kernel.F_GAP], fpar[c, kernel.F_SPACING] = d.S0, d.spacing
        fpar[c, kernel.F_WORK], fpar[c, kernel.F_U_MIN] = d.work, d.u_min
        fpar[c, kernel.F_MARGIN] = parameters.SETTLED_MARGIN
        potentials[c] = d.potential
        relative = p.positions == "displacements"
        ipar[c] = [d.law, p.front_criterion == "two-sided", p.reform_bridges,
                   spec.output.snapshot_every, relative, p.end == "settled", 1, 1]
        coeffs[c] = d.coeffs
        w = d.table.shape[1]
        tables[c, :, :w] = d.table
        x[s_off[c]:s_off[c + 1]] = (parameters.initial_displacements(p) if relative
                                    else parameters.initial_positions(p, d))
        intact[b_off[c]] = False  # the cut
    eps = np.asarray(specs[0].params.front_eps, dtype=float)
    nc, nb = len(specs), b_off[-1]
    nb_max = int(np.max(np.diff(b_off)))
    state = kernel.State(
        x=x, v=np.zeros_like(x), intact=intact, contact=np.zeros(nb, dtype=np.bool_),
        s_prev=np.zeros(nb), f0=np.zeros(nb), reached=np.zeros((eps.size, nb), dtype=np.bool_),
        front_t=np.full((eps.size, nb), np.nan), rupture_t=np.full(nb, np.nan),
        step=np.zeros(nc, dtype=np.int64), status=np.zeros(nc, dtype=np.int64),
        n_reformed=np.zeros(nc, dtype=np.int64), paper_end=np.full(nc, -1, dtype=np.int64),
        work_s=np.zeros(nb_max), work_f=np.zeros(nb_max), quiet=n - 1)
    return kernel.Chains(s_off, b_off, fpar, ipar, coeffs, tables, potentials, eps), state


def buffers(chains, events=None, snapshot_rows=None, chunk_steps=CHUNK_STEPS):
    """kernel.Buffers sized for `chains` (or for the given numbers of rows).

    Big enough for the snapshots of one kernel.advance of `chunk_steps` steps
    and for many events, within the caps of before (SNAP_ROWS, 2**16 events):
    a call that would overflow returns early, so the sizes bound the memory,
    not the steps. A few MB of np.zeros cost little but not nothing (freed
    and taken again, their pages fault anew): no more than a chunk needs.
    """
    nb_max = int(np.max(np.diff(chains.b_off)))
    n = np.diff(chains.s_off)
    every = np.maximum(chains.ipar[:, kernel.I_SNAP_EVERY], 1)
    per_chunk = chunk_steps // every + 4  # a chain's snapshots in one chunk, with the last
    ev_cap = events or max(8 * nb_max * (chains.eps.size + 4),
                           min(1 << 16, 64 * int(np.sum(n - 1)) * (chains.eps.size + 4)))
    snap_cap = snapshot_rows or max(4 * int(np.max(n)),
                                    min(SNAP_ROWS, int(np.sum(n * per_chunk))))
    snap_n = max(2 * len(n), min(snap_cap // 2, int(np.sum(per_chunk)) + 2 * len(n)))
    return kernel.Buffers(np.zeros((ev_cap, 5), dtype=np.int64), np.zeros((ev_cap, 3)),
                          np.zeros((snap_n, 3), dtype=np.int64), np.zeros(snap_n),
                          np.zeros(snap_cap), np.zeros(snap_cap))


FLUSH_VALUES = 1 << 14  # sphere rows formatted per RunWriter.snapshots call (bounds memory)


def _flush(writers, sizes, eps, buf, n_ev, n_snap):
    """Hand the rows of one kernel.advance to their chains' writers, column-wise
    (RunWriter.events / snapshots: the bytes of event / snapshot row by row)."""
    if n_ev:
        ev_i, ev_f = buf.ev_i[:n_ev], buf.ev_f[:n_ev]
        eps_or_none = [float(e) for e in eps] + [None]  # eps index -1: no eps
        for c, rows in _by_chain(ev_i[:, 0]):
            i, f = ev_i[rows], ev_f[rows]
            writers[c].events(i[:, 1], f[:, 0], [rundir.EVENT_KINDS[k] for k in i[:, 2].tolist()],
                              i[:, 3] + 1, [eps_or_none[e] for e in i[:, 4].tolist()],
                              f[:, 1], f[:, 2])
    if n_snap:
        snap_i, snap_t = buf.snap_i[:n_snap], buf.snap_f[:n_snap]
        for c, rows in _by_chain(snap_i[:, 0]):
            rows = np.arange(n_snap)[rows]
            # a few snapshots at a time: the text of a whole chunk would be tens of MB
            per_call = max(1, FLUSH_VALUES // int(sizes[c]))
            for part in range(0, rows.size, per_call):
                r = rows[part:part + per_call]
                cells = snap_i[r, 2][:, None] + np.arange(sizes[c])  # (snapshots, spheres)
                writers[c].snapshots(snap_i[r, 1], snap_t[r], buf.snap_x[cells],
                                     buf.snap_v[cells])


def _by_chain(chain):
    """(chain, its row indices in order) for every chain in the column `chain`."""
    if chain.size and chain[0] == chain[-1] and np.all(chain == chain[0]):
        return [(int(chain[0]), slice(None))]
    order = np.argsort(chain, kind="stable")
    cut = np.flatnonzero(np.diff(chain[order])) + 1
    return [(int(chain[r[0]]), r) for r in np.split(order, cut)]


def run_batch(specs, progress=None, chunk_steps=CHUNK_STEPS, draw=None):
    """Integrate `specs` (same front_eps list) to their ends; returns [outcome.Finished].

    progress: optional callable(n_finished) called as chains finish; draw: as
    in outcome.finalize (final.png of every run).
    """
    warm_up()  # compile or load the kernel before any timing
    if any(tuple(s.params.front_eps) != tuple(specs[0].params.front_eps) for s in specs):
        raise ValueError("all chains of a batch need the same front_eps")
    chains, state = pack(specs)
    buf = buffers(chains, chunk_steps=chunk_steps)
    nc = len(specs)
    finished = [outcome.Finished(s) for s in specs]
    writers = []
    try:
        for s in specs:
            writers.append(rundir.RunWriter(s.out, s.output.snapshot_format))
        sizes = np.diff(chains.s_off)
        busy = np.zeros(nc)
        done = set()
        while len(done) < nc:
            before = state.step.copy()
            t0 = time.perf_counter()
            n_ev, n_snap, _ = kernel.advance(chains, state, buf, chunk_steps)
            # share the compiled call's time among chains by the sphere-steps they did
            work = (state.step - before + 1) * sizes
            busy += (time.perf_counter() - t0) * work / max(work.sum(), 1)
            _flush(writers, sizes, chains.eps, buf, n_ev, n_snap)
            for c in np.flatnonzero(state.status != kernel.RUNNING):
                if c in done:
                    continue
                done.add(c)
                finished[c] = _finish(specs[c], writers[c], chains, state, c, busy[c], draw)
                if progress is not None:
                    progress(len(done))
    finally:
        for w in writers:
            if not w.committed:
                w.abort()
    return finished


def _finish(spec, writer, chains, state, c, busy, draw):
    p, d = spec.params, spec.derived
    n, s0, b0 = p.n, chains.s_off[c], chains.b_off[c]
    status, k = state.status[c], state.step[c]
    x = state.x[s0:s0 + n].copy()
    if p.positions == "displacements":
        x = np.arange(n) * d.spacing + x
    if status in (kernel.NONFINITE, kernel.OVERLAP):
        writer.abort()
        overlap = -np.min(x[1:] - x[:-1] - 2.0 * p.radius) if status == kernel.OVERLAP else None
        return outcome.Finished(spec, error=chain_rules.guard_message(k, k * d.dt, d.dt, overlap))
    bridges = slice(b0, b0 + n - 1)
    result = outcome.RunResult(
        steps=int(k), t_end=k * d.dt,
        ended_by={kernel.COLLAPSED: "collapsed", kernel.SETTLED: "settled"}.get(status,
                                                                              "time_limit"),
        intact=state.intact[bridges].copy(), x=x, v=state.v[s0:s0 + n].copy(),
        rupture_t=state.rupture_t[bridges].copy(), front_t=state.front_t[:, bridges].copy(),
        n_reformed=int(state.n_reformed[c]), wall_time_s=float(busy),
        paper_end_step=int(state.paper_end[c]) if state.paper_end[c] >= 0 else None)
    import numba
    summary = outcome.finalize(writer, p, d, "fast", result,
                               provenance.versions(yade=None, numba=numba.__version__), draw)
    return outcome.Finished(spec, summary=summary)


@functools.lru_cache(maxsize=1)
def warm_up():
    """Compile (or load from cache) the kernel on a tiny chain, once; returns seconds."""
    t0 = time.perf_counter()
    p = parameters.make(n=3, alpha=2.0, t_max=1e-9)
    chains, state = pack([parameters.RunSpec("fast", p, parameters.OutputOptions())])
    kernel.advance(chains, state, buffers(chains, 1024, 32), 10)
    return time.perf_counter() - t0
