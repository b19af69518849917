"""The arithmetic of one BridgeEngine step (bridge_engine.py), compiled: one call.

`forces` does a whole step: gaps and guards, the capillary force, F(0) at
step 0, ruptures (time interpolated in the step), re-forming, the intact
mask, the front for every eps, contact starts and ends, the clipped Hertz
force of the bridges in contact, and the net force on every sphere. It
updates the engine's state arrays in place and marks what happened (flags,
per-bridge marks) so that `event_list` can give the step's events in the
order of chain_rules.EVENT_RANK. The spheres with a nonzero net force come
back compacted (ids[:m], fw[VALS][:m]) for O.forces.addF. Without bulk
velocities (bridge_engine.BulkStates) `forces` stops before the Hertz force
on a step with contacts and lists the spheres whose velocities it needs;
`contact_forces` finishes that step.

The laws and rules are the ones the fast engine compiles (kernel.cap_force,
kernel.contact_force, kernel.RULES), with the same operations in the same
order as numpy's (numba, error_model="numpy", no fastmath), so the plugin's
run directories are byte-identical to the fast engine's. A law whose
arithmetic is not + - * / and sqrt only (capillary.Law.bitwise False) is
evaluated by the engine with numpy and passed in (ip[I_HAVE_FORCES]):
numpy's exp, log, sin and cos differ from libm's in the last bit (`compiles`).

State arrays (bridge b joins spheres b and b+1; n spheres, n - 1 bridges, E eps):
    fw float64 (F_ROWS + 2 E, n): S, S_prev, force, F0, rupture_t (bridges:
        [:n-1]), net force, compacted values, velocities (spheres), the front
        thresholds (E rows: eps, +inf once reached), front_t (E rows)
    bw uint8 (B_ROWS + E, n): intact, contact, marks (M_*), reached at every eps
        (bridges), reached (E rows)
    ids int64 (n,): compacted sphere ids
    ev int64 (rows, 3): event_list's rows (kind, bridge, eps index)
    ip int64 (I_COUNT,): the integers of the run (I_*), and the front's state
    par float64 (P_COUNT,): the scalars of the run (P_*)
"""
import numba
import numpy as np

import capillary
from fast_engine import kernel
from model import chain_rules

OPTS = kernel.OPTS  # cache=True, error_model="numpy" (the cache directory is kernel's)
cap_force = kernel.cap_force
contact_force = kernel.contact_force
_gap, _guard = kernel._gap, kernel._guard                       # model/chain_rules.py,
_rupture_time, _deviation = kernel._rupture_time, kernel._deviation  # compiled once



def compiles(law):
    """True if law code `law` is evaluated here: its arithmetic is + - * / and sqrt only
    (capillary.Law.bitwise, the same bits as numpy) and the kernel compiled it."""
    return capillary.law(law).bitwise and law in kernel.COMPILED_LAWS

# rows of fw
S_ROW, S_PREV, FORCE, F0, RUPTURE_T, NET, VALS, VEL = range(8)
F_ROWS = 8  # then E rows of front thresholds, then E rows of front_t
# rows of bw
INTACT, CONTACT, MARKS, ALL_REACHED = range(4)
B_ROWS = 4  # then E rows of reached
# per-bridge marks (bw[MARKS]) of the step
M_RUPTURE, M_REFORM, M_CONTACT, M_FRONT = 1, 2, 4, 8  # M_FRONT: reached at some eps
# ip
I_LAW, I_EPS, I_EPS_NONNEG, I_REFORM, I_TWO_SIDED, I_HAVE_FORCES, I_HAVE_VEL, I_FRONT_DONE = \
    range(8)
I_COUNT = 8
# par
P_TWO_R, P_OVERLAP, P_S_R, P_CONTACT, P_RHO, P_DAMP, P_DT = range(7)
P_COEFFS = 7  # capillary.N_COEFFS coefficients from here
P_COUNT = P_COEFFS + capillary.N_COEFFS
# returned flags
BAD = 1             # a non-finite gap or an overlap beyond the limit: nothing else was done
TOUCHING = 2        # some bridge touches
RUPTURE = 4
REFORM = 8
FRONT = 16          # some bridge reached the front (M_FRONT; at eps e if front_t[e] == t)
CONTACT_CHANGE = 32
STRETCHED = 64      # some intact bridge has S > 0 (the run has not collapsed)
VELOCITIES = 128    # (no ip[I_HAVE_VEL]) read the velocities of ids[:count], call contact_forces
EVENTS = RUPTURE | REFORM | FRONT | CONTACT_CHANGE


@numba.njit(**OPTS)
def gaps(x, fw, par):
    """S = x[i+1] - x[i] - 2R into fw[S_ROW]; (BAD or 0, min S), min S nan if a gap
    is not finite. BAD if a gap is not finite or deeper than the overlap limit
    (chain_rules.guard_violated)."""
    S = fw[S_ROW]
    two_r = par[P_TWO_R]
    overlap = par[P_OVERLAP]
    bad = False
    finite = True
    lo = np.inf
    for i in range(S.size - 1):
        s = _gap(x[i], x[i + 1], two_r)
        S[i] = s
        bad |= _guard(s, overlap)
        if not abs(s) < np.inf:
            finite = False
        elif s < lo:
            lo = s
    if not finite:
        return BAD, np.nan
    return (BAD if bad else 0), lo


@numba.njit(**OPTS)
def forces(k, x, v, fw, bw, ids, ip, par, table):
    """Step k (see the module docstring); x: positions (m), v: velocities (m/s).

    With ip[I_HAVE_FORCES] the caller has run gaps() and put the capillary forces
    (as if intact) in fw[FORCE]. Without ip[I_HAVE_VEL], v is not read: when some
    bridge touches, the step stops before the contact forces and returns
    VELOCITIES, with the spheres of the bridges in contact (each once, ascending)
    in ids[:count], for contact_forces. Returns (flags, min S, count); unless
    VELOCITIES, ids[:count], fw[VALS][:count] are the nonzero net forces.
    """
    nb = fw.shape[1] - 1
    S = fw[S_ROW, :nb]
    s_prev = fw[S_PREV, :nb]
    force = fw[FORCE, :nb]
    f0 = fw[F0, :nb]
    rupture_t = fw[RUPTURE_T, :nb]
    intact = bw[INTACT, :nb]
    contact = bw[CONTACT, :nb]
    marks = bw[MARKS, :nb]
    n_eps = ip[I_EPS]
    s_r = par[P_S_R]
    dt = par[P_DT]
    t = k * dt
    if ip[I_HAVE_FORCES]:
        flags = 0
        lo = np.inf
        for i in range(nb):
            lo = min(lo, S[i])
    else:
        flags, lo = gaps(x, fw, par)
        if flags:
            return flags, lo, 0
        law = ip[I_LAW]
        f_contact = par[P_CONTACT]
        coeffs = par[P_COEFFS:]
        for i in range(nb):  # capillary force as if intact, the contact value for S <= 0
            s = S[i]
            force[i] = cap_force(s, law, coeffs, table) if s > 0 else f_contact
    touching = lo <= 0
    if touching:
        flags |= TOUCHING
    if k == 0:
        for i in range(nb):
            s_prev[i] = S[i]  # no rupture time at step 0
            f0[i] = force[i]
    for i in range(nb):
        marks[i] = 0
    # rupture: the first step with S > S_r; time interpolated in the step
    for i in range(nb):
        if intact[i] and S[i] > s_r:
            rupture_t[i] = _rupture_time(k, dt, s_prev[i], S[i], s_r)
            intact[i] = 0
            marks[i] |= M_RUPTURE
            flags |= RUPTURE
    for i in range(nb):  # S_prev of the next step
        s_prev[i] = S[i]
    if ip[I_REFORM] and touching:
        for i in range(nb):
            if not intact[i] and S[i] <= 0:
                intact[i] = 1
                marks[i] |= M_REFORM
                flags |= REFORM
    for i in range(nb):
        if not intact[i]:
            force[i] = 0.0
    if not ip[I_FRONT_DONE]:  # the front: |F/F0 - 1| (or |F/F0| - 1) beyond eps, all eps
        thr = fw[F_ROWS:F_ROWS + n_eps, :nb]
        front_t = fw[F_ROWS + n_eps:F_ROWS + 2 * n_eps, :nb]
        reached = bw[B_ROWS:B_ROWS + n_eps, :nb]
        all_reached = bw[ALL_REACHED, :nb]
        two_sided = ip[I_TWO_SIDED]
        # skipped, as they cannot reach any eps: a bridge reached at every eps (its
        # thresholds are +inf), and, with no eps < 0, a bridge whose force is F(0)
        # (F/F0 is 1 or NaN, so the deviation is 0 or NaN)
        same_skips = ip[I_EPS_NONNEG]
        hit = False
        for i in range(nb):
            if all_reached[i] or (same_skips and force[i] == f0[i]):
                continue
            dev = _deviation(force[i], f0[i], two_sided)
            left = 0
            for e in range(n_eps):
                if dev > thr[e, i]:
                    reached[e, i] = 1
                    front_t[e, i] = t
                    thr[e, i] = np.inf
                    marks[i] |= M_FRONT
                    hit = True
                left += not reached[e, i]
            if not left:
                all_reached[i] = 1
        if hit:
            flags |= FRONT
            done = 1
            for i in range(nb):
                if not reached[n_eps - 1, i]:
                    done = 0
            ip[I_FRONT_DONE] = done  # every bridge reached at the last eps: no more tests
    for i in range(nb):
        now = np.uint8(S[i] <= 0)
        if now != contact[i]:
            contact[i] = now
            marks[i] |= M_CONTACT
            flags |= CONTACT_CHANGE
        if intact[i] and S[i] > 0:
            flags |= STRETCHED
    if touching:
        if not ip[I_HAVE_VEL]:  # the spheres of the bridges in contact, each once, ascending
            count = 0
            for i in range(nb):
                if S[i] <= 0:
                    if count == 0 or ids[count - 1] != i:
                        ids[count] = i
                        count += 1
                    ids[count] = i + 1
                    count += 1
            return flags | VELOCITIES, lo, count
        _hertz(fw, v, par)
    return flags, lo, _net(fw, ids)


# kinds of the rows of event_list (chain_rules.EVENT_KINDS)
E_RUPTURE, E_REFORM, E_FRONT, E_CONTACT_START, E_CONTACT_END = (
    chain_rules.RUPTURE, chain_rules.REFORM, chain_rules.FRONT, chain_rules.CONTACT_START,
    chain_rules.CONTACT_END)


@numba.njit(**OPTS)
def event_list(fw, bw, ev, n_eps, t):
    """The events forces() marked, into ev[:count] as (kind E_*, bridge, eps index) rows,
    in the order of the step: ruptures, re-formed bridges, front (by eps, then
    bridge), contact starts and ends; returns count. t: the step's time (s)."""
    nb = fw.shape[1] - 1
    marks = bw[MARKS]
    contact = bw[CONTACT]
    count = 0
    for kind, mark in ((E_RUPTURE, M_RUPTURE), (E_REFORM, M_REFORM)):
        for i in range(nb):
            if marks[i] & mark:
                ev[count, 0] = kind
                ev[count, 1] = i
                ev[count, 2] = -1
                count += 1
    front_t = fw[F_ROWS + n_eps:F_ROWS + 2 * n_eps]
    for e in range(n_eps):
        for i in range(nb):
            if marks[i] & M_FRONT and front_t[e, i] == t:
                ev[count, 0] = E_FRONT
                ev[count, 1] = i
                ev[count, 2] = e
                count += 1
    for i in range(nb):
        if marks[i] & M_CONTACT:
            ev[count, 0] = E_CONTACT_START if contact[i] else E_CONTACT_END
            ev[count, 1] = i
            ev[count, 2] = -1
            count += 1
    return count


@numba.njit(**OPTS)
def contact_forces(fw, v, ids, par, count):
    """Add the clipped Hertz force of the bridges in contact to fw[FORCE] from the
    sphere velocities v (m/s, by sphere); then the net forces: returns m, with
    ids[:m], fw[VALS][:m] the nonzero ones.

    count > 0: v holds only the velocities of the spheres ids[:count] (as forces()
    listed them), compacted in fw[VALS][:count]; they are put in place first."""
    if count:
        vals = fw[VALS]
        for c in range(count):
            v[ids[c]] = vals[c]
    _hertz(fw, v, par)
    return _net(fw, ids)


@numba.njit(**OPTS)
def _hertz(fw, v, par):
    """fw[FORCE] += the clipped Hertz force of every bridge in contact (S <= 0)."""
    S = fw[S_ROW]
    force = fw[FORCE]
    rho = par[P_RHO]
    damp = par[P_DAMP]
    for i in range(fw.shape[1] - 1):
        s = S[i]
        if s <= 0:
            force[i] = force[i] + contact_force(-s, -(v[i + 1] - v[i]), rho, damp)


@numba.njit(**OPTS)
def _net(fw, ids):
    """Net force on every sphere into fw[NET] (sphere j: bridge j pulls it to +x, bridge
    j-1 to -x; the end spheres feel one bridge each); the nonzero ones compacted into
    ids, fw[VALS]. Returns their number."""
    nb = fw.shape[1] - 1
    force = fw[FORCE]
    net = fw[NET]
    vals = fw[VALS]
    net[0] = force[0]
    for j in range(1, nb):
        net[j] = force[j] - force[j - 1]
    net[nb] = -force[nb - 1]
    m = 0
    for j in range(nb + 1):
        if net[j] != 0.0:  # NaN too, as `if f:` did
            ids[m] = j
            vals[m] = net[j]
            m += 1
    return m
