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
"""
import math
import time

import numpy as np
import yade
import yade._utils

import capillary
import hertz
import parameters
from errors import NumericalError
from summary import RunResult

O = yade.Omega()


class BridgeEngine:
    """Bridge forces and events for a chain of spheres with body ids 0..n-1.

    params/derived: parameters.ChainParams / parameters.Derived. writer: a
    runio.RunWriter or None (no files). intact: initial bridge states
    (default: all intact but bridge 1, the cut). snapshot_every: steps.
    """

    def __init__(self, params, derived, writer=None, intact=None, snapshot_every=200,
                 on_finish=None):
        self.p, self.d, self.writer, self.on_finish = params, derived, writer, on_finish
        self.states = [O.bodies[i].state for i in range(params.n)]
        n = params.n
        if intact is None:
            intact = np.ones(n - 1, dtype=bool)
            intact[0] = False
        self.intact = np.array(intact, dtype=bool)
        self.eps = np.asarray(params.front_eps, dtype=float)
        self.reached = np.zeros((self.eps.size, n - 1), dtype=bool)
        self.front_t = np.full((self.eps.size, n - 1), np.nan)
        self.rupture_t = np.full(n - 1, np.nan)
        self.two_sided = params.front_criterion == "two-sided"
        self.two_r = 2.0 * params.radius
        self.overlap_limit = parameters.OVERLAP_LIMIT * params.radius
        self.snapshot_every = snapshot_every
        self.F0 = None
        self.S_prev = None
        self.contact = np.zeros(n - 1, dtype=bool)
        self.n_reformed = 0
        self.done, self.error, self.ended_by = False, None, None
        self.exception = None
        self.steps = 0
        self.applied = np.zeros(n)
        self.started = None

    # -- helpers -------------------------------------------------------------------
    def _velocities(self):
        return np.array([s.vel[0] for s in self.states])

    def _event(self, k, t, kind, bridges, x, eps=None):
        if self.writer is not None:
            for b in np.atleast_1d(bridges):
                self.writer.event(k, t, kind, int(b) + 1, eps, x[b], x[b + 1])

    def capillary_forces(self, S):
        """Capillary force of every bridge (N) if intact, from the gaps S (m)."""
        d = self.d
        sep = S > 0
        with np.errstate(divide="ignore", invalid="ignore"):
            f = capillary.separated_kernel(np.where(sep, S, 1.0), d.law, d.coeffs, d.table)
        return np.where(sep, f, d.contact_force)

    def _stop(self, k, reason):
        self.done, self.ended_by, self.steps = True, reason, k
        O.pause()

    # -- the engine ----------------------------------------------------------------
    def step(self):
        """One iteration: forces at x(t_k), events, addF. Called by PyRunner.

        An exception must not unwind through YADE's C++ loop (it aborts the
        process), so it is kept and the run stopped; result() re-raises it.
        """
        if self.done:
            return
        try:
            self._step()
        except Exception as exc:  # re-raised by result()
            self.exception = exc
            self._stop(O.iter, "error")
        if self.done and self.on_finish is not None:
            self.on_finish(self)

    def _step(self):
        k = O.iter
        dt = self.d.dt
        t = k * dt
        x = np.array(yade._utils.coordsAndDisplacements(0)[0])
        S = x[1:] - x[:-1] - self.two_r
        if not np.all(np.isfinite(S)) or -S.min() > self.overlap_limit:
            self.error = (f"step {k}, t = {t:.6g} s: "
                          + ("non-finite positions" if not np.all(np.isfinite(S)) else
                             f"overlap {-S.min():.3g} m > {parameters.OVERLAP_LIMIT} R")
                          + f"; the time step dt = {dt:.4g} s is too large for this impact")
            self._stop(k, "error")
            return
        if k == 0:
            self.started = time.perf_counter()
            self._event(0, 0.0, "cut", np.flatnonzero(~self.intact), x)
            self.S_prev = S.copy()
        fcap = self.capillary_forces(S)
        if k == 0:
            self.F0 = fcap.copy()

        # rupture: the first step with S > S_r; time interpolated in the step
        newly = self.intact & (S > self.d.S_r)
        if newly.any():
            for b in np.flatnonzero(newly):
                frac = (self.d.S_r - self.S_prev[b]) / (S[b] - self.S_prev[b]) if k else 0.0
                self.rupture_t[b] = (k - 1 + frac) * dt if k else 0.0
                self._event(k, self.rupture_t[b], "rupture", b, x)
            self.intact &= ~newly
        contact = S <= 0
        if self.p.reform_bridges:
            again = ~self.intact & contact
            if again.any():
                self.intact |= again
                self.n_reformed += int(again.sum())
                self._event(k, t, "reform", np.flatnonzero(again), x)
        fcap = np.where(self.intact, fcap, 0.0)

        # front: first time the capillary force of a bridge differs from its initial value
        if not self.reached[-1].all():
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = fcap / self.F0
            dev = np.abs(ratio - 1.0) if self.two_sided else np.abs(ratio) - 1.0
            for e in range(self.eps.size):
                new = ~self.reached[e] & (dev > self.eps[e])
                if new.any():
                    self.reached[e] |= new
                    self.front_t[e, new] = t
                    self._event(k, t, "front", np.flatnonzero(new), x, self.eps[e])

        force = fcap
        changed = contact != self.contact
        if changed.any():
            for b in np.flatnonzero(changed):
                self._event(k, t, "contact_start" if contact[b] else "contact_end", b, x)
            self.contact = contact
        if contact.any():
            b = np.flatnonzero(contact)
            v = self._velocities()
            xi = -S[b]
            xi_dot = -(v[b + 1] - v[b])
            force = fcap.copy()
            force[b] += hertz.contact_kernel(xi, xi_dot, self.d.rho, self.d.damp)

        # net force on sphere j: bridge j pulls it to +x, bridge j-1 to -x
        net = np.zeros(self.p.n)
        net[:-1] += force
        net[1:] -= force
        add = O.forces.addF
        for j in np.flatnonzero(net).tolist():
            add(j, (net[j], 0.0, 0.0))
        self.S_prev = S

        if self.writer is not None and k % self.snapshot_every == 0:
            self.writer.snapshot(k, t, x, self._velocities())
        finished = self.collapsed(S)
        if finished or t >= self.p.t_max:
            self.final_x, self.final_v = x, self._velocities()
            if self.writer is not None and k % self.snapshot_every:
                self.writer.snapshot(k, t, x, self.final_v)
            self._stop(k, "collapsed" if finished else "time_limit")

    def collapsed(self, S):
        """The end of SPEC.md section 7: no intact bridge is stretched (S > 0)."""
        return not np.any(S[self.intact] > 0)

    def result(self):
        """RunResult of a finished run (NumericalError if it stopped on a guard)."""
        if self.exception is not None:
            raise self.exception
        if self.error:
            raise NumericalError(self.error)
        return RunResult(steps=self.steps, t_end=self.steps * self.d.dt, ended_by=self.ended_by,
                         intact=self.intact.copy(), x=self.final_x, v=self.final_v,
                         rupture_t=self.rupture_t, front_t=self.front_t,
                         n_reformed=self.n_reformed,
                         wall_time_s=time.perf_counter() - self.started)
