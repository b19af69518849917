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
fast engine (fast-engine/fastchain.py) stays bit-identical. PyRunner's own
cost is halved by keeping the Python thread state of YADE's simulation
thread alive between calls (_ThreadStateKeeper).
"""
import ctypes
import math
import threading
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

_add_reduce = np.add.reduce
_max_reduce = np.maximum.reduce
_min_reduce = np.minimum.reduce
_count = np.count_nonzero
_COMPUTE = object()  # capillary_forces: work out which bridges touch

# --- np.errstate(divide="ignore", invalid="ignore"), without its cost ---------------------
# The context manager costs ~3 us per use (twice a step); setting the same error
# mask through numpy 1.x's geterrobj/seterrobj costs ~0.2 us. Only warnings differ
# between error states, never values.
if hasattr(np, "geterrobj"):
    _QUIET_BITS = (7 << getattr(np.core.umath, "SHIFT_DIVIDEBYZERO", 0)) | (
        7 << getattr(np.core.umath, "SHIFT_INVALID", 9))

    def _quiet():
        """Ignore divide and invalid; returns what _restore needs."""
        old = np.geterrobj()
        np.seterrobj([old[0], old[1] & ~_QUIET_BITS, old[2]])
        return old

    _restore = np.seterrobj
else:  # numpy >= 2
    def _quiet():
        state = np.errstate(divide="ignore", invalid="ignore")
        state.__enter__()
        return state

    def _restore(state):
        state.__exit__(None, None, None)


# --- PyRunner without a new Python thread state per call ----------------------------------
try:
    _GIL_ENSURE = ctypes.PYFUNCTYPE(ctypes.c_int)(("PyGILState_Ensure", ctypes.pythonapi))
    _GIL_RELEASE = ctypes.PYFUNCTYPE(None, ctypes.c_int)(("PyGILState_Release", ctypes.pythonapi))
except (AttributeError, OSError):  # not CPython: nothing to keep
    _GIL_ENSURE = _GIL_RELEASE = None


class _ThreadStateKeeper:
    """Keeps the Python thread state of YADE's simulation thread between PyRunner calls.

    PyRunner enters Python with PyGILState_Ensure/Release from a C++ thread
    that has no Python thread state, so every call creates one and destroys
    it again (with an mmap/munmap of its frame stack): about half of
    PyRunner's cost per step. One extra PyGILState_Ensure, held while the
    run lasts, keeps the thread state; release() (called on the same thread
    when the run ends) gives it back, so the next call frees it as before.
    A run paused from outside (O.pause(), the GUI's stop button) ends its
    thread with the state held: one thread state (~20 KiB) stays allocated
    until the process exits. No computed value depends on any of this.
    """

    def __init__(self):
        self.thread = None
        self.token = None

    def hold(self):
        tid = threading.get_ident()
        if tid != self.thread and _GIL_ENSURE is not None:
            self.token = _GIL_ENSURE()
            self.thread = tid

    def release(self):
        if self.thread is not None and self.thread == threading.get_ident():
            _GIL_RELEASE(self.token)
        self.thread = self.token = None


class BridgeEngine:
    """Bridge forces and events for a chain of spheres with body ids 0..n-1.

    params/derived: parameters.ChainParams / parameters.Derived. writer: a
    runio.RunWriter or None (no files). intact: initial bridge states
    (default: all intact but bridge 1, the cut). snapshot_every: steps.
    """

    # keep the simulation thread's Python thread state between calls (see _ThreadStateKeeper)
    keep_thread_state = True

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
        # cached for the per-step work
        # front thresholds: eps where a bridge is not reached yet, +inf where it is
        self._front_thr = np.repeat(self.eps[:, None], n - 1, axis=1)
        self._front_done = False     # == self.reached[-1].all(), updated when it changes
        # the law's coefficients as Python floats: the same numbers, cheaper to index
        self._law = (derived.law, tuple(np.asarray(derived.coeffs, float).tolist()), derived.table)
        self._in_contact = False     # == self.contact.any()
        self._add_force = None       # O.forces.addF, taken at step 0
        self._keeper = _ThreadStateKeeper()

    # -- helpers -------------------------------------------------------------------
    def _velocities(self):
        return np.array([s.vel[0] for s in self.states])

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

    def _event(self, k, t, kind, bridges, x, eps=None):
        if self.writer is not None:
            for b in np.atleast_1d(bridges):
                self.writer.event(k, t, kind, int(b) + 1, eps, x[b], x[b + 1])

    def capillary_forces(self, S, contact=_COMPUTE):
        """Capillary force of every bridge (N) if intact, from the gaps S (m).

        contact: S <= 0 if the caller has it, None if no bridge touches.
        """
        if contact is _COMPUTE:
            contact = S <= 0
        quiet = _quiet()
        try:
            if contact is None:
                return capillary.separated_kernel(S, *self._law)
            f = capillary.separated_kernel(np.where(contact, 1.0, S), *self._law)
        finally:
            _restore(quiet)
        return np.where(contact, self.d.contact_force, f)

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
        if self.keep_thread_state:
            self._keeper.hold()
        try:
            self._step()
        except Exception as exc:  # re-raised by result()
            self.exception = exc
            self._stop(O.iter, "error")
        if self.done:
            self._keeper.release()
            if self.on_finish is not None:
                self.on_finish(self)

    def _step(self):
        k = O.iter
        d = self.d
        dt = d.dt
        t = k * dt
        coords = yade._utils.coordsAndDisplacements(0)[0]
        x = np.fromiter(coords, float, len(coords))
        S = x[1:] - x[:-1] - self.two_r
        # a finite sum means every S is finite; only a non-finite one needs the full test
        finite = math.isfinite(_add_reduce(S)) or bool(np.all(np.isfinite(S)))
        lo = _min_reduce(S) if finite else math.nan
        if not finite or -lo > self.overlap_limit:
            self.error = parameters.guard_message(k, t, dt, -lo if finite else None)
            self._stop(k, "error")
            return
        if k == 0:
            self.started = time.perf_counter()
            self._event(0, 0.0, "cut", np.flatnonzero(~self.intact), x)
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
                self._event(k, self.rupture_t[b], "rupture", b, x)
            intact &= ~newly
        if self.p.reform_bridges and touching:
            again = ~intact & contact
            if _count(again):
                intact |= again
                self.n_reformed += int(again.sum())
                self._event(k, t, "reform", np.flatnonzero(again), x)
        fcap = np.where(intact, fcap, 0.0)

        # front: first time the capillary force of a bridge differs from its initial value
        if not self._front_done:
            quiet = _quiet()
            try:
                ratio = fcap / self.F0
            finally:
                _restore(quiet)
            dev = np.abs(ratio - 1.0) if self.two_sided else np.abs(ratio) - 1.0
            new = dev > self._front_thr  # beyond eps and not reached yet, all eps at once
            if _count(new):
                for e in range(self.eps.size):
                    row = new[e]
                    if _count(row):
                        self.reached[e] |= row
                        self.front_t[e, row] = t
                        self._front_thr[e, row] = np.inf
                        self._event(k, t, "front", row.nonzero()[0], x, self.eps[e])
                self._front_done = bool(self.reached[-1].all())

        force = fcap
        if touching or self._in_contact:
            if not touching:
                contact = np.zeros_like(self.contact)
            changed = contact != self.contact
            if _count(changed):
                for b in changed.nonzero()[0]:
                    self._event(k, t, "contact_start" if contact[b] else "contact_end", b, x)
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
            add(self.p.n - 1, (-last, 0.0, 0.0))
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
        return not _max_reduce(S, initial=-math.inf, where=self.intact) > 0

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
