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

Speed (none of it changes a value; tests/test_perf_paths.py): error_model="numpy"
(no ZeroDivision test before every division, IEEE results as numpy gives them)
and the laws inlined; the loops over the bridges have no branch, so the compiler
vectorizes them (flags as uint8 views of the bool arrays: numba's bool loads do
not vectorize; selects instead of ifs; loops that index from 0: numba's
negative-index wrap stops vectorization). The common step (Bagheri law, k > 0, no
rupture, no re-forming) is two passes (_gaps_and_flags, _step_forces) and the law
is evaluated only from the first to the last intact stretched bridge: behind the
front nearly every bridge touches or is broken, where its two divisions would be
thrown away. Other steps go pass by pass (the order of SPEC.md above). Ruptures,
re-forming, contacts and their events only on the steps that have some; the front
test from the first bridge not reached at the last eps, one division per bridge
only once its force has left F(0); the leapfrog is branch-free (f == 0.0 adds
+0.0 to a velocity that is never -0.0). The quiet tail (_quiet_start): with exact
equilibrium the spheres ahead of the disturbance are bit-for-bit at rest and
feel exactly 0.0; they and their bridges are not evaluated until their
neighbour moves (never with --noise or --naive-spacing: their forces are not
0.0). bench/reference_simd.c is the same step in C.
"""
import hashlib
import math
import os
import types
from collections import namedtuple
from pathlib import Path

import capillary
import chain_energy
import hertz
from model import chain_rules


def _cache_dir():
    """Numba's on-disk cache, one directory per version of the compiled sources.

    numba only checks the file of a cached function, not the files of the
    functions it calls; the laws live in contact-laws/, so a changed law must
    not reuse a stale compiled advance(): the directory name hashes all three
    files and the law registry (every law's name and the bytecode of its force).
    """
    laws = repr([(entry.name, entry.compiles, entry.force.__code__.co_code,
                  entry.force.__code__.co_consts) for entry in capillary.LAWS]).encode()
    digest = hashlib.sha256(b"".join(Path(m.__file__).read_bytes()
                                     for m in (capillary, chain_energy, hertz, chain_rules))
                            + Path(__file__).read_bytes() + laws).hexdigest()[:16]
    return str(Path(__file__).resolve().parent / "__pycache__" / f"numba-{digest}")


os.environ.setdefault("NUMBA_CACHE_DIR", _cache_dir())
import numba  # noqa: E402  (after NUMBA_CACHE_DIR)
import numpy as np  # noqa: E402

numba.config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"]  # if numba was imported earlier

OPTS = dict(cache=True, error_model="numpy")


def _compiled_dispatch():
    """capillary.separated_kernel compiled: an if-chain over the registry's compiling laws
    (capillary.dispatch_source), each law's own force compiled. Returns it and the codes."""
    codes = tuple(i for i, entry in enumerate(capillary.LAWS) if entry.compiles)
    namespace = {"math": math, **{f"_force_{i}": numba.njit(inline="always", **OPTS)(
        capillary.LAWS[i].force) for i in codes}}
    exec(capillary.dispatch_source(codes), namespace)  # noqa: S102  (source made above)
    # inlined into every caller, so it needs no cache of its own (it has no source file)
    dispatch = numba.njit(inline="always", error_model=OPTS["error_model"])
    return dispatch(namespace["separated_kernel"]), codes


# the laws this engine runs (capillary.Law.compiles when the engine was loaded)
cap_force, COMPILED_LAWS = _compiled_dispatch()
contact_force = numba.njit(inline="always", **OPTS)(hertz.contact_kernel)


def _compiled_rules(names):
    """{name: compiled function} of the functions `names` of model/chain_rules.py, each
    calling the compiled versions of the others (numba reads a function's globals at
    compile time: they are rebound to a scope that holds the compiled ones)."""
    scope = dict(vars(chain_rules))
    for name in names:
        f = getattr(chain_rules, name)
        scope[name] = numba.njit(inline="always", **OPTS)(
            types.FunctionType(f.__code__, scope, name, f.__defaults__))
    return {name: scope[name] for name in names}


RULES = _compiled_rules(("gap", "guard_violated", "crossing_fraction", "rupture_time",
                         "front_deviation"))
_gap, _guard = RULES["gap"], RULES["guard_violated"]
_rupture_time, _deviation = RULES["rupture_time"], RULES["front_deviation"]


# The Bagheri law and the Hertz force typed once: numba's IR inlining of the whole
# multi-law function at every call site costs seconds of compile time; LLVM still
# inlines these into the vectorized loops.
_bagheri_force = numba.njit(inline="always", **OPTS)(capillary.law("bagheri").force)


@numba.njit(**OPTS)
def _bagheri(s, ct, table):
    return _bagheri_force(s, ct, table)


@numba.njit(**OPTS)
def _hertz(xi, xi_dot, rho, damp):
    return contact_force(xi, xi_dot, rho, damp)
energy_of = numba.njit(**OPTS)(chain_energy.mechanical_energy)
is_settled = numba.njit(inline="always", **OPTS)(chain_energy.settled)

# The arrays of a batch of chains (sphere arrays concatenated, chain c's spheres at
# s_off[c]:s_off[c+1], its bridges at b_off[c]:b_off[c+1]), as three records:
Chains = namedtuple("Chains", "s_off b_off fpar ipar coeffs tables potentials eps")  # fixed
# State.quiet: per chain, the first sphere of the quiet tail (n - 1: none; _quiet_start)
State = namedtuple("State", "x v intact contact s_prev f0 reached front_t rupture_t "  # evolving
                   "step status n_reformed paper_end work_s work_f quiet")
Buffers = namedtuple("Buffers", "ev_i ev_f snap_i snap_f snap_x snap_v")  # events, snapshots

# chain status
RUNNING, COLLAPSED, TIME_LIMIT, NONFINITE, OVERLAP, SETTLED = range(6)
# event kinds (chain_rules.EVENT_KINDS)
CUT, RUPTURE, FRONT, CONTACT_START, CONTACT_END, REFORM = (
    chain_rules.CUT, chain_rules.RUPTURE, chain_rules.FRONT, chain_rules.CONTACT_START,
    chain_rules.CONTACT_END, chain_rules.REFORM)
# per-chain float parameters (columns of `fpar`)
(F_DT, F_TWO_R, F_S_R, F_CONTACT, F_MASS, F_RHO, F_DAMP, F_T_MAX, F_OVERLAP, F_GAP, F_SPACING,
 F_WORK, F_U_MIN, F_MARGIN) = range(14)
N_FPAR = 14
# per-chain int parameters (columns of `ipar`)
(I_LAW, I_TWO_SIDED, I_REFORM, I_SNAP_EVERY, I_DISPLACEMENTS, I_SETTLED, I_SKIP_QUIET,
 I_TWO_PASS) = range(8)
N_IPAR = 8  # I_SKIP_QUIET, I_TWO_PASS: 1 lets the kernel skip the quiet tail, take the
#             two-pass step (exact, so always 1 but to measure or test them)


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
def _gaps(xc, S, m, displacements, gap, two_r, overlap_limit):
    """S of bridges 0..m-1 from positions (or displacements); True if one is non-finite
    or deeper than the overlap limit (the guards)."""
    bad = False
    # with displacements S = (u[i+1] - u[i]) + S0, i.e. the gap rule with 2R -> -S0
    offset = -gap if displacements else two_r
    for i in range(m):
        s_i = _gap(xc[i], xc[i + 1], offset)
        S[i] = s_i
        bad |= _guard(s_i, overlap_limit)
    return bad


@numba.njit(**OPTS)
def _bagheri_forces(S, force, m, ct, table, f_contact):
    """The Bagheri force of bridges 0..m-1 as if intact (contact value for S <= 0).

    Branch-free (a select), so the compiler vectorizes it; same operations as
    capillary.separated_kernel, so the same bits.
    """
    for i in range(m):
        s_i = S[i]
        fb = _bagheri(s_i, ct, table)
        force[i] = fb if s_i > 0 else f_contact


@numba.njit(**OPTS)
def _gaps_and_flags(xc, S, icu, cnu, m, offset, overlap_limit, s_r):
    """S of bridges 0..m-1, S = (x[i+1] - x[i]) - offset (offset 2R, or -S0 with
    displacements: the arithmetic of _gaps), and the flags
    of the step over them: (bad, breaking, touching_any, contact_change, stretched) and
    the first and last intact stretched bridge (lo, hi; m, -1 if none).

    Branch-free, one pass (vectorized); with _step_forces, the common step in two
    passes instead of five. Two loops and not one: with more arrays in it, the
    compiler's run-time aliasing checks give up and it stays scalar.
    """
    bad = np.uint8(0)
    breaking = np.uint8(0)
    touching_any = np.uint8(0)
    contact_change = np.uint8(0)
    stretched = np.uint8(0)
    lo = m  # the first and last intact stretched bridge
    hi = -1
    for i in range(m):
        s_i = _gap(xc[i], xc[i + 1], offset)
        S[i] = s_i
        bad |= np.uint8(_guard(s_i, overlap_limit))
        touches = np.uint8(s_i <= 0)
        intact_i = icu[i]
        breaking |= intact_i & np.uint8(s_i > s_r)
        touching_any |= touches
        contact_change |= touches ^ cnu[i]
        pulls = intact_i & np.uint8(s_i > 0)
        stretched |= pulls
        lo = min(lo, i if pulls != 0 else m)
        hi = max(hi, i if pulls != 0 else -1)
    return bad, breaking, touching_any, contact_change, stretched, lo, hi


@numba.njit(**OPTS)
def _step_forces(S, force, icu, vc, lo, hi, m, ct, table, f_contact, rho, damp):
    """Net bridge force of bridges 0..m-1 with the Bagheri law on a step without
    ruptures or re-forming: capillary force masked by intact, plus the clipped Hertz
    force where S <= 0. The operations of _bagheri_forces, the intact mask and
    _contact_forces in turn (same bits), branch-free (vectorized). The law is
    evaluated only from the first to the last intact stretched bridge (lo, hi): behind
    the front nearly every bridge touches or is broken, and there its two divisions
    would be thrown away.
    """
    lo = min(lo, m)
    hi = max(hi + 1, lo)
    # slices, so that the loops index from 0 (numba's negative-index wrap stops vectorizing)
    _contact_only(S[:lo], force[:lo], icu[:lo], vc[:lo + 1], f_contact, rho, damp)
    _with_law(S[lo:hi], force[lo:hi], icu[lo:hi], vc[lo:hi + 1], ct, table, f_contact, rho,
              damp)
    _contact_only(S[hi:m], force[hi:m], icu[hi:m], vc[hi:m + 1], f_contact, rho, damp)


@numba.njit(**OPTS)
def _with_law(S, force, icu, vc, ct, table, f_contact, rho, damp):
    for i in range(S.size):
        s_i = S[i]
        fb = _bagheri(s_i, ct, table)
        fcap = fb if s_i > 0 else f_contact
        fcap = fcap if icu[i] != 0 else 0.0
        fh = fcap + _hertz(-s_i, -(vc[i + 1] - vc[i]), rho, damp)
        force[i] = fh if s_i <= 0 else fcap


@numba.njit(**OPTS)
def _contact_only(S, force, icu, vc, f_contact, rho, damp):
    """_with_law where no bridge is intact and stretched: the same values without the
    law (0.0 for S > 0; for S <= 0 the contact value or 0.0, plus Hertz)."""
    for i in range(S.size):
        s_i = S[i]
        fcap = f_contact if (icu[i] != 0) & (s_i <= 0) else 0.0
        fh = fcap + _hertz(-s_i, -(vc[i + 1] - vc[i]), rho, damp)
        force[i] = fh if s_i <= 0 else fcap


@numba.njit(**OPTS)
def _contact_forces(S, force, vc, m, rho, damp):
    """Add the clipped Hertz force to the bridges 0..m-1 in contact (S <= 0).

    Branch-free (a select; where S > 0 the sqrt of a negative overlap is computed and
    discarded), so the compiler vectorizes it: behind the front most bridges touch.
    """
    for i in range(m):
        s_i = S[i]
        fi = force[i]
        fh = fi + _hertz(-s_i, -(vc[i + 1] - vc[i]), rho, damp)
        force[i] = fh if s_i <= 0 else fi


@numba.njit(**OPTS)
def _leapfrog(xc, vc, force, top, dt, mass):
    """YADE's leapfrog on spheres 1..top-1: v += dt * (f / m); x += v * dt.

    f == 0.0 adds +0.0 to a v that is never -0.0 (it starts +0.0 and a sum is -0.0
    only if both terms are), so no test is needed: branch-free, vectorized.
    """
    for j in range(1, top):
        vj = vc[j] + dt * ((force[j] - force[j - 1]) / mass)
        vc[j] = vj
        xc[j] = xc[j] + vj * dt


@numba.njit(**OPTS)
def _quiet_start(x, v, intact, S, force, s0, b0, n, s_r):
    """First sphere q of the chain's quiet tail after the forces of step 0, or n - 1.

    Sphere j (interior) belongs to it when it is at rest (v == 0), feels exactly 0.0
    (force[j] - force[j - 1]) and its right bridge j is intact with 0 < S <= S_r, and
    so does every sphere after it. Such a tail stays bit-for-bit at rest until its first
    sphere feels a force: its bridges keep their gaps, hence their forces F(0) and
    their states, so the kernel neither evaluates them nor moves the spheres (exact:
    with --noise or --naive-spacing the forces are not 0.0 and the tail is empty).
    """
    q = n - 1
    for j in range(n - 2, 0, -1):
        if (v[s0 + j] == 0.0 and force[j] - force[j - 1] == 0.0 and intact[b0 + j]
                and S[j] > 0.0 and S[j] <= s_r):
            q = j
        else:
            break
    return q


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
     paper_end, work_s, work_f, quiet) = state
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
        # the coefficients as scalars: loads the compiler can hoist out of the bridge loop
        ct = (cc[0], cc[1], cc[2], cc[3], cc[4], cc[5])
        table = tables[c]
        S = work_s[:nb]
        force = work_f[:nb]
        reform = ipar[c, I_REFORM] != 0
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
        bagheri = law == capillary.BAGHERI
        two_pass = bagheri and ipar[c, I_TWO_PASS] != 0
        two_sided = ipar[c, I_TWO_SIDED] != 0
        snap_every = ipar[c, I_SNAP_EVERY]
        # --positions displacements: x holds u = x - j d, and S = (u[i+1] - u[i]) + S0
        displacements = ipar[c, I_DISPLACEMENTS] != 0
        gap = fpar[c, F_GAP]
        spacing = fpar[c, F_SPACING]
        # --end settled: after the paper's stop, run on until no bridge can break any more
        settle = ipar[c, I_SETTLED] != 0
        unreached = 0  # bridges not reached at the last eps
        first_unreached = nb  # with ascending eps, bridges before it need no front test
        for i in range(nb):
            if not reached[last, b0 + i]:
                unreached += 1
                first_unreached = min(first_unreached, i)
        if not ascending:
            first_unreached = 0
        xc = x[s0:s0 + n]
        vc = v[s0:s0 + n]
        ic = intact[b0:b0 + nb]
        cn = contact[b0:b0 + nb]
        # the same bytes as uint8: flag loops on them vectorize (on numba's bools they do not)
        icu = ic.view(np.uint8)
        cnu = cn.view(np.uint8)
        sp = s_prev[b0:b0 + nb]
        f0c = f0[b0:b0 + nb]
        for _ in range(max_steps):
            if (n_ev + nb * (n_eps + 4) > ev_i.shape[0] or n_snap + 2 > snap_i.shape[0]
                    or n_rows + 2 * n > snap_x.size):
                return n_ev, n_snap, n_rows
            k = step[c]
            t = k * dt
            q = quiet[c]  # spheres q..n-2 at rest, bridges q+1.. untouched (_quiet_start)
            m = min(nb, q + 1)  # bridges evaluated this step
            fused = False
            if two_pass and k > 0:  # the common step in two passes
                bad, breaking, touching_any, contact_change, stretched, lo, hi = _gaps_and_flags(
                    xc, S, icu, cnu, m, -gap if displacements else two_r, overlap_limit, s_r)
                stretched |= np.uint8(m < nb)  # the quiet bridges are intact and stretched
                fused = bad == 0 and breaking == 0 and not (reform and touching_any != 0)
                if fused:
                    _step_forces(S, force, icu, vc, lo, hi, m, ct, table, f_contact, rho, damp)
            if not fused:  # step 0, a rupture, re-forming, a guard, another law: pass by pass
                # gaps, and flags over them (every loop below without a branch vectorizes)
                if _gaps(xc, S, m, displacements, gap, two_r, overlap_limit):  # the last offending bridge decides the status
                    for i in range(m):
                        if not np.isfinite(S[i]):
                            status[c] = NONFINITE
                        elif -S[i] > overlap_limit:
                            status[c] = OVERLAP
                    break
                if k == 0:
                    for i in range(nb):
                        if not ic[i]:
                            n_ev = _event(ev_i, ev_f, n_ev, c, k, CUT, i, -1, 0.0,
                                          *_ends(x, s0, i, spacing, displacements))
                        sp[i] = S[i]
                breaking = np.uint8(0)
                touching_any = np.uint8(0)
                contact_change = np.uint8(0)
                for i in range(m):
                    s_i = S[i]
                    touches = np.uint8(s_i <= 0)
                    breaking |= icu[i] & np.uint8(s_i > s_r)
                    touching_any |= touches
                    contact_change |= touches ^ cnu[i]
                # the capillary force of every bridge as if intact (contact value for S <= 0)
                if bagheri:
                    _bagheri_forces(S, force, m, ct, table, f_contact)
                else:
                    for i in range(m):
                        s_i = S[i]
                        force[i] = cap_force(s_i, law, cc, table) if s_i > 0 else f_contact
                if k == 0:
                    for i in range(nb):
                        f0c[i] = force[i]
                if breaking != 0:  # rupture: the first step with S > S_r; time interpolated in the step
                    for i in range(m):
                        s_i = S[i]
                        if ic[i] and s_i > s_r:
                            rupture_t[b0 + i] = _rupture_time(k, dt, sp[i], s_i, s_r)
                            ic[i] = False
                            n_ev = _event(ev_i, ev_f, n_ev, c, k, RUPTURE, i, -1, rupture_t[b0 + i],
                                          *_ends(x, s0, i, spacing, displacements))
                if reform and touching_any != 0:  # after every rupture of the step
                    for i in range(m):
                        if not ic[i] and S[i] <= 0:
                            ic[i] = True
                            n_reformed[c] += 1
                            n_ev = _event(ev_i, ev_f, n_ev, c, k, REFORM, i, -1, t,
                                          *_ends(x, s0, i, spacing, displacements))
                stretched = np.uint8(m < nb)  # the quiet bridges are intact and stretched
                for i in range(m):
                    intact_i = icu[i]
                    force[i] = force[i] if intact_i != 0 else 0.0
                    stretched |= intact_i & np.uint8(S[i] > 0)
                if touching_any != 0:  # clipped Hertz force on the bridges in contact
                    _contact_forces(S, force, vc, m, rho, damp)
            if unreached > 0:  # the front, for every eps (from the capillary force)
                front_hit = False
                scan = first_unreached
                for i in range(scan, m):
                    # the capillary force: without the Hertz part, the contact value for S <= 0
                    fcap = force[i] if S[i] > 0 else (f_contact if ic[i] else 0.0)
                    if fcap != f0c[i] and not (ascending and reached[last, b0 + i]):
                        dev = _deviation(fcap, f0c[i], two_sided)
                        if dev > eps_min:
                            for e in range(n_eps):
                                if not reached[e, b0 + i] and dev > eps[e]:
                                    reached[e, b0 + i] = True
                                    front_t[e, b0 + i] = t
                                    front_hit = True
                                    if e == last:
                                        unreached -= 1
                if ascending:
                    while first_unreached < nb and reached[last, b0 + first_unreached]:
                        first_unreached += 1
                if front_hit:  # events by eps, then bridge
                    for e in range(n_eps):
                        for i in range(scan, m):
                            if reached[e, b0 + i] and front_t[e, b0 + i] == t:
                                n_ev = _event(ev_i, ev_f, n_ev, c, k, FRONT, i, e, t,
                                              *_ends(x, s0, i, spacing, displacements))
            if contact_change != 0:
                for i in range(m):
                    touching = S[i] <= 0
                    if touching != cn[i]:
                        cn[i] = touching
                        n_ev = _event(ev_i, ev_f, n_ev, c, k,
                                      CONTACT_START if touching else CONTACT_END, i, -1, t,
                                      *_ends(x, s0, i, spacing, displacements))
            if k % snap_every == 0:
                n_snap, n_rows = _snapshot(snap_i, snap_f, snap_x, snap_v, n_snap, n_rows, c, k,
                                           t, x, v, s0, n, spacing, displacements)
            finished = stretched == 0
            if finished and paper_end[c] < 0:
                paper_end[c] = k
            done = finished
            if settle:
                done = paper_end[c] >= 0 and is_settled(
                    energy_of(S, vc, ic, mass, rho, f_contact, potentials[c], s_r),
                    fpar[c, F_WORK], fpar[c, F_U_MIN], nb, fpar[c, F_MARGIN])
            if done or t >= t_max:
                status[c] = (SETTLED if settle else COLLAPSED) if done else TIME_LIMIT
                if k % snap_every != 0:
                    n_snap, n_rows = _snapshot(snap_i, snap_f, snap_x, snap_v, n_snap, n_rows, c,
                                               k, t, x, v, s0, n, spacing, displacements)
                break
            if k == 0 and ipar[c, I_SKIP_QUIET] != 0:
                quiet[c] = q = _quiet_start(x, v, intact, S, force, s0, b0, n, s_r)
            _leapfrog(xc, vc, force, min(n - 1, q + 1), dt, mass)  # the quiet spheres stay
            if q < n - 1 and vc[q] != 0.0:
                quiet[c] = q + 1
            for i in range(m):
                sp[i] = S[i]
            step[c] = k + 1
    return n_ev, n_snap, n_rows
