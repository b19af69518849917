"""The fast engine: the chain of SPEC.md integrated by one numba-compiled loop.

Same model and the same arithmetic, in the same order, as the YADE plugin
(yade-scripts/bridge_engine.py) driven by YADE's NewtonIntegrator:

    forces at x(t_k), t_k = k dt, with v(t_k - dt/2):
      S = (x[i+1] - x[i]) - 2R; guards; capillary force (contact-laws);
      F(0) taken at k = 0; rupture (S > S_r, time interpolated in the step);
      re-forming; front for every eps; contact events; clipped Hertz force;
      net force f_j = F_j - F_{j-1}; snapshot; end test
    then leapfrog as YADE does it: v += dt * (f / m); x += v * dt

The force laws are the numpy functions of contact-laws/ compiled by numba
(capillary.separated_kernel, hertz.contact_kernel), so there is one source
of truth. Many chains are integrated in one call (a batch); events and
snapshots go to fixed-size buffers that the Python side flushes to disk
between calls, so memory stays O(n) however long the run.

Speed (none of it changes a value): error_model="numpy" (no ZeroDivision
test before every division, IEEE results as numpy gives them) and the laws
inlined; one pass over the bridges per step, with the events written in the
order above (ruptures in the pass; re-forming, front and contact events,
rare, by short extra passes on the steps that have some); one division per
bridge for the front test, skipped while a force still equals its F(0).
"""
import hashlib
import os
from collections import namedtuple
from pathlib import Path

import capillary
import chain_energy
import hertz


def _cache_dir():
    """Numba's on-disk cache, one directory per version of the compiled sources.

    numba only checks the file of a cached function, not the files of the
    functions it calls; the laws live in contact-laws/, so a changed law must
    not reuse a stale compiled advance(): the directory name hashes all three.
    """
    digest = hashlib.sha256(b"".join(Path(m.__file__).read_bytes()
                                     for m in (capillary, chain_energy, hertz))
                            + Path(__file__).read_bytes()).hexdigest()[:16]
    return str(Path(__file__).resolve().parent / "__pycache__" / f"numba-{digest}")


os.environ.setdefault("NUMBA_CACHE_DIR", _cache_dir())
import numba  # noqa: E402  (after NUMBA_CACHE_DIR)
import numpy as np  # noqa: E402

numba.config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"]  # if numba was imported earlier

OPTS = dict(cache=True, error_model="numpy")
cap_force = numba.njit(inline="always", **OPTS)(capillary.separated_kernel)
contact_force = numba.njit(inline="always", **OPTS)(hertz.contact_kernel)
energy_of = numba.njit(**OPTS)(chain_energy.mechanical_energy)
is_settled = numba.njit(inline="always", **OPTS)(chain_energy.settled)

# The arrays of a batch of chains (sphere arrays concatenated, chain c's spheres at
# s_off[c]:s_off[c+1], its bridges at b_off[c]:b_off[c+1]), as three records:
Chains = namedtuple("Chains", "s_off b_off fpar ipar coeffs tables potentials eps")  # fixed
State = namedtuple("State", "x v intact contact s_prev f0 reached front_t rupture_t "  # evolving
                   "step status n_reformed paper_end work_s work_f")
Buffers = namedtuple("Buffers", "ev_i ev_f snap_i snap_f snap_x snap_v")  # events, snapshots

# chain status
RUNNING, COLLAPSED, TIME_LIMIT, NONFINITE, OVERLAP, SETTLED = range(6)
# event kinds, in the order of rundir.EVENT_KINDS
CUT, RUPTURE, FRONT, CONTACT_START, CONTACT_END, REFORM = range(6)
# per-chain float parameters (columns of `fpar`)
(F_DT, F_TWO_R, F_S_R, F_CONTACT, F_MASS, F_RHO, F_DAMP, F_T_MAX, F_OVERLAP, F_GAP, F_SPACING,
 F_WORK, F_U_MIN, F_MARGIN) = range(14)
N_FPAR = 14
# per-chain int parameters (columns of `ipar`)
I_LAW, I_TWO_SIDED, I_REFORM, I_SNAP_EVERY, I_DISPLACEMENTS, I_SETTLED = range(6)
N_IPAR = 6


@numba.njit(**OPTS)
def _event(ev_i, ev_f, count, chain, step, kind, bridge, eps_index, t, xl, xr):
    ev_i[count, 0] = chain
    ev_i[count, 1] = step
    ev_i[count, 2] = kind
    ev_i[count, 3] = bridge
    ev_i[count, 4] = eps_index
    ev_f[count, 0] = t
    ev_f[count, 1] = xl
    ev_f[count, 2] = xr
    return count + 1


@numba.njit(inline="always", **OPTS)
def _position(x, s0, j, spacing, displacements):
    """Position (m) of sphere j of the chain at s0: x itself, or j d + u with displacements."""
    return j * spacing + x[s0 + j] if displacements else x[s0 + j]


@numba.njit(inline="always", **OPTS)
def _ends(x, s0, i, spacing, displacements):
    """Positions (m) of the two spheres of bridge i."""
    return (_position(x, s0, i, spacing, displacements),
            _position(x, s0, i + 1, spacing, displacements))


@numba.njit(**OPTS)
def _snapshot(snap_i, snap_f, snap_x, snap_v, n_snap, n_rows, c, k, t, x, v, s0, n, spacing,
              displacements):
    snap_i[n_snap, 0] = c
    snap_i[n_snap, 1] = k
    snap_i[n_snap, 2] = n_rows
    snap_f[n_snap] = t
    for j in range(n):
        snap_x[n_rows + j] = _position(x, s0, j, spacing, displacements)
        snap_v[n_rows + j] = v[s0 + j]
    return n_snap + 1, n_rows + n


@numba.njit(**OPTS)
def advance(chains, state, buffers, max_steps):
    """Advance every running chain of the batch by up to `max_steps` steps.

    chains, state, buffers: a Chains, State and Buffers (arrays updated in
    place). Returns (events written, snapshots written, sphere rows
    written). It returns early, with every state consistent, when a buffer
    could overflow in the next step; call again to continue.
    """
    s_off, b_off, fpar, ipar, coeffs, tables, potentials, eps = chains
    (x, v, intact, contact, s_prev, f0, reached, front_t, rupture_t, step, status, n_reformed,
     paper_end, work_s, work_f) = state
    ev_i, ev_f, snap_i, snap_f, snap_x, snap_v = buffers
    n_eps = eps.size
    last = n_eps - 1
    ascending = True
    for e in range(1, n_eps):
        if not eps[e] > eps[e - 1]:
            ascending = False
    eps_min = eps[0]
    for e in range(n_eps):
        eps_min = min(eps_min, eps[e])
    n_ev = 0
    n_snap = 0
    n_rows = 0
    for c in range(s_off.size - 1):
        if status[c] != RUNNING:
            continue
        s0 = s_off[c]
        b0 = b_off[c]
        n = s_off[c + 1] - s0
        nb = n - 1
        cc = coeffs[c]
        table = tables[c]
        S = work_s[:nb]
        force = work_f[:nb]
        reform = ipar[c, I_REFORM] != 0
        reformed = np.empty(nb if reform else 0, np.int64)  # bridges re-formed in a step
        dt = fpar[c, F_DT]
        two_r = fpar[c, F_TWO_R]
        s_r = fpar[c, F_S_R]
        f_contact = fpar[c, F_CONTACT]
        mass = fpar[c, F_MASS]
        rho = fpar[c, F_RHO]
        damp = fpar[c, F_DAMP]
        t_max = fpar[c, F_T_MAX]
        overlap_limit = fpar[c, F_OVERLAP]
        law = ipar[c, I_LAW]
        two_sided = ipar[c, I_TWO_SIDED] != 0
        snap_every = ipar[c, I_SNAP_EVERY]
        # --positions displacements: x holds u = x - j d, and S = (u[i+1] - u[i]) + S0
        displacements = ipar[c, I_DISPLACEMENTS] != 0
        gap = fpar[c, F_GAP]
        spacing = fpar[c, F_SPACING]
        # --end settled: after the paper's stop, run on until no bridge can break any more
        settle = ipar[c, I_SETTLED] != 0
        unreached = 0  # bridges not reached at the last eps
        for i in range(nb):
            if not reached[last, b0 + i]:
                unreached += 1
        for _ in range(max_steps):
            if (n_ev + nb * (n_eps + 4) > ev_i.shape[0] or n_snap + 2 > snap_i.shape[0]
                    or n_rows + 2 * n > snap_x.size):
                return n_ev, n_snap, n_rows
            k = step[c]
            t = k * dt
            bad = False
            if displacements:
                for i in range(nb):
                    S[i] = (x[s0 + i + 1] - x[s0 + i]) + gap
                    bad |= not (np.isfinite(S[i]) and -S[i] <= overlap_limit)
            else:
                for i in range(nb):
                    S[i] = x[s0 + i + 1] - x[s0 + i] - two_r
                    bad |= not (np.isfinite(S[i]) and -S[i] <= overlap_limit)
            if bad:  # the last offending bridge decides the status
                for i in range(nb):
                    if not np.isfinite(S[i]):
                        status[c] = NONFINITE
                    elif -S[i] > overlap_limit:
                        status[c] = OVERLAP
                break
            if k == 0:
                for i in range(nb):
                    if not intact[b0 + i]:
                        n_ev = _event(ev_i, ev_f, n_ev, c, k, CUT, i, -1, 0.0,
                                      *_ends(x, s0, i, spacing, displacements))
                    s_prev[b0 + i] = S[i]
            front_active = unreached > 0
            n_reform = 0
            front_hit = False
            contact_change = False
            finished = True
            for i in range(nb):
                bi = b0 + i
                s_i = S[i]
                fcap = cap_force(s_i, law, cc, table) if s_i > 0 else f_contact
                if k == 0:
                    f0[bi] = fcap
                if intact[bi] and s_i > s_r:
                    if k > 0:
                        frac = (s_r - s_prev[bi]) / (s_i - s_prev[bi])
                        rupture_t[bi] = (k - 1 + frac) * dt
                    else:
                        rupture_t[bi] = 0.0
                    intact[bi] = False
                    n_ev = _event(ev_i, ev_f, n_ev, c, k, RUPTURE, i, -1, rupture_t[bi],
                                  *_ends(x, s0, i, spacing, displacements))
                elif reform and not intact[bi] and s_i <= 0:
                    intact[bi] = True
                    n_reformed[c] += 1
                    reformed[n_reform] = i
                    n_reform += 1
                if not intact[bi]:
                    fcap = 0.0
                if front_active and fcap != f0[bi] and not (ascending and reached[last, bi]):
                    ratio = fcap / f0[bi]
                    dev = abs(ratio - 1.0) if two_sided else abs(ratio) - 1.0
                    if dev > eps_min:
                        for e in range(n_eps):
                            if not reached[e, bi] and dev > eps[e]:
                                reached[e, bi] = True
                                front_t[e, bi] = t
                                front_hit = True
                                if e == last:
                                    unreached -= 1
                touching = s_i <= 0
                if touching != contact[bi]:
                    contact_change = True
                if touching:
                    fcap = fcap + contact_force(-s_i, -(v[s0 + i + 1] - v[s0 + i]), rho, damp)
                elif intact[bi]:
                    finished = False
                force[i] = fcap
            for r in range(n_reform):  # after every rupture of the step
                i = reformed[r]
                n_ev = _event(ev_i, ev_f, n_ev, c, k, REFORM, i, -1, t,
                              *_ends(x, s0, i, spacing, displacements))
            if front_hit:  # events by eps, then bridge
                for e in range(n_eps):
                    for i in range(nb):
                        if reached[e, b0 + i] and front_t[e, b0 + i] == t:
                            n_ev = _event(ev_i, ev_f, n_ev, c, k, FRONT, i, e, t,
                                          *_ends(x, s0, i, spacing, displacements))
            if contact_change:
                for i in range(nb):
                    bi = b0 + i
                    touching = S[i] <= 0
                    if touching != contact[bi]:
                        contact[bi] = touching
                        n_ev = _event(ev_i, ev_f, n_ev, c, k,
                                      CONTACT_START if touching else CONTACT_END, i, -1, t,
                                      *_ends(x, s0, i, spacing, displacements))
            if k % snap_every == 0:
                n_snap, n_rows = _snapshot(snap_i, snap_f, snap_x, snap_v, n_snap, n_rows, c, k,
                                           t, x, v, s0, n, spacing, displacements)
            if finished and paper_end[c] < 0:
                paper_end[c] = k
            done = finished
            if settle:
                done = paper_end[c] >= 0 and is_settled(
                    energy_of(S, v[s0:s0 + n], intact[b0:b0 + nb], mass, rho, f_contact,
                              potentials[c], s_r),
                    fpar[c, F_WORK], fpar[c, F_U_MIN], nb, fpar[c, F_MARGIN])
            if done or t >= t_max:
                status[c] = (SETTLED if settle else COLLAPSED) if done else TIME_LIMIT
                if k % snap_every != 0:
                    n_snap, n_rows = _snapshot(snap_i, snap_f, snap_x, snap_v, n_snap, n_rows, c,
                                               k, t, x, v, s0, n, spacing, displacements)
                break
            for j in range(1, n - 1):
                f = force[j] - force[j - 1]
                if f != 0.0:
                    v[s0 + j] = v[s0 + j] + dt * (f / mass)
                x[s0 + j] = x[s0 + j] + v[s0 + j] * dt
            for i in range(nb):
                s_prev[b0 + i] = S[i]
            step[c] = k + 1
    return n_ev, n_snap, n_rows
