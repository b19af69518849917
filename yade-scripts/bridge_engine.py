"""The liquid-bridge plugin: a Python engine in YADE's O.engines.

Every iteration, between ForceResetter and NewtonIntegrator, it reads the
sphere positions from YADE, evaluates the bridge forces of SPEC.md section 6
with the numpy laws of contact-laws/ (capillary.separated_kernel,
hertz.contact_kernel), breaks bridges beyond S_r, detects the front for
every eps, logs events, applies the net force on each sphere with
O.forces.addF and stops the run (SPEC.md section 7). YADE's NewtonIntegrator
moves the spheres.

Time semantics (shared with the fast engine): the forces of iteration k are
evaluated at positions x(t_k), t_k = k dt, with the velocities YADE stores
then (leapfrog, v at t_k - dt/2).

Performance (bench/README.md has the measurements): one iteration is a fixed
number of small numpy calls, so the cost is mostly per call, not per sphere.
The engine therefore skips work that cannot change a value: the contact
branch when no bridge touches, the rupture test when no intact bridge is
beyond S_r, the front test once every bridge is reached (and all eps in one
comparison before that), velocity reads except for spheres in contact, and
addF where the net force is zero. Every value it does compute is computed by
the same floating-point operations, in the same order, as before, so the
fast engine (fast-engine/kernel.py) stays bit-identical. PyRunner's own
cost is halved by keeping the Python thread state of YADE's simulation
thread alive between calls (monitor.ThreadStateKeeper).
"""
import math
import time

import numpy as np
import yade

import capillary
import chain_energy
import hertz
import parameters
from monitor import ChainMonitor, quiet, restore

O = yade.Omega()
_max_reduce = np.maximum.reduce
_count = np.count_nonzero
_COMPUTE = object()  # capillary_forces: work out which bridges touch


class BridgeEngine(ChainMonitor):
    """Bridge forces and events for a chain of spheres with body ids 0..n-1.

    Arguments as monitor.ChainMonitor, plus intact: initial bridge states
    (default: all intact but the cut ones).
    """

    def __init__(self, params, derived, writer=None, intact=None, snapshot_every=200,
                 on_finish=None, cut=(0,)):
        super().__init__(params, derived, writer, snapshot_every, on_finish, cut)
        if intact is None:
            intact = np.ones(params.n - 1, dtype=bool)
            intact[list(self.cut)] = False
        self.intact = np.array(intact, dtype=bool)
        # the law's coefficients as Python floats: the same numbers, cheaper to index
        self._law = (derived.law, tuple(np.asarray(derived.coeffs, float).tolist()), derived.table)
        self._in_contact = False     # == self.contact.any()
        self._add_force = None       # O.forces.addF, taken at step 0
        self.settle = params.end == "settled"

    # -- helpers -------------------------------------------------------------------
    def _contact_velocities(self, b):
        """Velocities (YADE's state.vel) of the left and right spheres of bridges b.

        b ascending; a sphere between two touching bridges is read once.
        """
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

    def capillary_forces(self, S, contact=_COMPUTE):
        """Capillary force of every bridge (N) if intact, from the gaps S (m).

        contact: S <= 0 if the caller has it, None if no bridge touches.
        """
        if contact is _COMPUTE:
            contact = S <= 0
        state = quiet()
        try:
            if contact is None:
                return capillary.separated_kernel(S, *self._law)
            f = capillary.separated_kernel(np.where(contact, 1.0, S), *self._law)
        finally:
            restore(state)
        return np.where(contact, self.derived.contact_force, f)

    def _step(self):
        """Forces at x(t_k), events, addF."""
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
        touching = bool(lo <= 0)  # some bridge in contact
        contact = S <= 0 if touching else None
        fcap = self.capillary_forces(S, contact)
        if k == 0:
            self.F0 = fcap.copy()

        # rupture: the first step with S > S_r; time interpolated in the step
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

        # net force on sphere j: bridge j pulls it to +x, bridge j-1 to -x
        # (f_j = F_j - F_{j-1}; the end spheres feel one bridge each)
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
        if self.settle:  # --end settled: on until no bridge can break (chain_energy)
            done = self.paper_end_step is not None and chain_energy.settled(
                chain_energy.mechanical_energy(S, self.velocities(), intact, d.mass, d.rho,
                                               d.contact_force, d.potential, d.S_r),
                d.work, d.u_min, self.n - 1, parameters.SETTLED_MARGIN)
        if done or t >= self.params.t_max:
            self.end(k, t, x, ("settled" if self.settle else "collapsed") if done
                     else "time_limit")

    def collapsed(self, S):
        """The end of SPEC.md section 7: no intact bridge is stretched (S > 0)."""
        return not _max_reduce(S, initial=-math.inf, where=self.intact) > 0

    def result(self):
        """RunResult of a finished run (NumericalError if it stopped on a guard)."""
        return super().result(self.intact)
