"""What every YADE monitor of a chain does, whoever computes the forces.

`ChainMonitor` is the base of the plugin engine (bridge_engine.BridgeEngine,
which computes the bridge forces) and of the plain-YADE chain's monitor
(native_chain.NativeMonitor, which reads YADE's). It owns the bookkeeping
both share: numerical guards, events, the front (SPEC.md section 7), the
end of a run, the RunResult, and the rule that no exception may unwind
through YADE's C++ loop. A subclass implements `_step()`; PyRunner calls
`step()` every iteration (scene.attach).
"""
import ctypes
import math
import threading
import time

import numpy as np
import yade
import yade._utils

import chain_energy
from model import chain_rules, parameters
from errors import NumericalError
from model.outcome import RunResult

O = yade.Omega()

_add_reduce = np.add.reduce
_min_reduce = np.minimum.reduce
_count = np.count_nonzero

# --- np.errstate(divide="ignore", invalid="ignore"), without its cost ---------------------
# The context manager costs ~3 us per use; setting the same error mask through numpy
# 1.x's geterrobj/seterrobj costs ~0.2 us. Only warnings differ between error states,
# never values.
if hasattr(np, "geterrobj"):
    _QUIET_BITS = (7 << getattr(np.core.umath, "SHIFT_DIVIDEBYZERO", 0)) | (
        7 << getattr(np.core.umath, "SHIFT_INVALID", 9))

    def quiet():
        """Ignore divide and invalid; returns what restore() needs."""
        old = np.geterrobj()
        np.seterrobj([old[0], old[1] & ~_QUIET_BITS, old[2]])
        return old

    restore = np.seterrobj
else:  # numpy >= 2
    def quiet():
        state = np.errstate(divide="ignore", invalid="ignore")
        state.__enter__()
        return state

    def restore(state):
        state.__exit__(None, None, None)


# --- PyRunner without a new Python thread state per call ----------------------------------
try:
    _GIL_ENSURE = ctypes.PYFUNCTYPE(ctypes.c_int)(("PyGILState_Ensure", ctypes.pythonapi))
    _GIL_RELEASE = ctypes.PYFUNCTYPE(None, ctypes.c_int)(("PyGILState_Release", ctypes.pythonapi))
except (AttributeError, OSError):  # not CPython: nothing to keep
    _GIL_ENSURE = _GIL_RELEASE = None


class ThreadStateKeeper:
    """Keeps the Python thread state of YADE's simulation thread between PyRunner calls.

    PyRunner enters Python with PyGILState_Ensure/Release from a C++ thread
    that has no Python thread state, so every call creates one and destroys
    it again: about half of PyRunner's cost per step. One extra
    PyGILState_Ensure, held while the run lasts, keeps the thread state;
    release() (on the same thread, when the run ends) gives it back. A run
    paused from outside (the GUI's stop button) keeps one thread state
    (~20 KiB) until the process exits. No computed value depends on this.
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


class ChainMonitor:
    """Events, front, guards and the end of a chain of spheres with body ids 0..n-1.

    params/derived: parameters.ChainParams / parameters.Derived. writer: a
    rundir.RunWriter or None (no files). cut: 0-based bridges cut at t = 0.
    on_finish: callable(monitor), called once in YADE's loop when the run ends.
    """

    keep_thread_state = True

    def __init__(self, params, derived, writer=None, snapshot_every=200, on_finish=None,
                 cut=(0,)):
        self.params, self.derived, self.writer, self.on_finish = params, derived, writer, on_finish
        n = params.n
        self.n = n
        self.states = [O.bodies[i].state for i in range(n)]
        self.cut = tuple(cut)
        self.eps = np.asarray(params.front_eps, dtype=float)
        self.reached = np.zeros((self.eps.size, n - 1), dtype=bool)
        self.front_t = np.full((self.eps.size, n - 1), np.nan)
        self.rupture_t = np.full(n - 1, np.nan)
        self.two_sided = params.front_criterion == "two-sided"
        self.two_r = 2.0 * params.radius
        self.overlap_limit = chain_rules.OVERLAP_LIMIT * params.radius
        self.snapshot_every = snapshot_every
        self.F0 = None
        self.S_prev = None
        self.contact = np.zeros(n - 1, dtype=bool)
        self.n_reformed = 0
        self.done, self.error, self.ended_by, self.exception = False, None, None, None
        self.failed = False
        self.steps = 0
        self.started = None
        self.final_x = self.final_v = None
        self.paper_end_step = None   # first step at which the paper's end rule held
        self.settle = params.end == "settled"
        # front thresholds: eps where a bridge is not reached yet, +inf where it is
        self._front_thr = np.repeat(self.eps[:, None], n - 1, axis=1)
        self._front_done = False     # == self.reached[-1].all(), updated when it changes
        self._keeper = ThreadStateKeeper()

    # -- called by PyRunner --------------------------------------------------------------
    def step(self):
        """One iteration. An exception must not unwind through YADE's C++ loop (it
        aborts the process), so it is kept and the run stopped; result() re-raises it."""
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
        raise NotImplementedError

    # -- shared pieces of a step -------------------------------------------------------
    def velocities(self):
        return np.array([s.vel[0] for s in self.states])

    def gaps(self, k, t):
        """(x, S, min S) at iteration k from YADE's positions (m); None after a numerical
        guard stopped the run (non-finite positions, or an overlap beyond OVERLAP_LIMIT R)."""
        coords = yade._utils.coordsAndDisplacements(0)[0]
        x = np.fromiter(coords, float, len(coords))
        S = chain_rules.gap(x[:-1], x[1:], self.two_r)
        # a finite sum means every S is finite; only a non-finite one needs the full test
        finite = math.isfinite(_add_reduce(S)) or bool(np.all(np.isfinite(S)))
        lo = _min_reduce(S) if finite else math.nan
        if chain_rules.guard_violated(lo, self.overlap_limit):  # on the deepest gap: any bridge
            self.error = chain_rules.guard_message(k, t, self.derived.dt, -lo if finite else None)
            self._stop(k, "error")
            return None
        return x, S, lo

    def gaps_now(self):
        """(k, t, x, S) at the current iteration (gaps), or None after a guard stopped."""
        k = O.iter
        t = k * self.derived.dt
        state = self.gaps(k, t)
        return None if state is None else (k, t, state[0], state[1])

    def event(self, k, t, kind, bridges, x, eps=None):
        if self.writer is not None:
            for b in np.atleast_1d(bridges):
                self.writer.event(k, t, kind, int(b) + 1, eps, x[b], x[b + 1])

    def front(self, k, t, fcap, x):
        """Front events: the first time each bridge's capillary force differs from F0
        by more than eps (SPEC.md section 7), all eps in one comparison."""
        if self._front_done:
            return
        state = quiet()
        try:
            dev = chain_rules.front_deviation(fcap, self.F0, self.two_sided)
        finally:
            restore(state)
        new = dev > self._front_thr  # beyond eps and not reached yet
        if _count(new):
            for e in range(self.eps.size):
                row = new[e]
                if _count(row):
                    self.reached[e] |= row
                    self.front_t[e, row] = t
                    self._front_thr[e, row] = np.inf
                    self.event(k, t, "front", row.nonzero()[0], x, self.eps[e])
            self._front_done = bool(self.reached[-1].all())

    def snapshot(self, k, t, x, v=None):
        """Write a snapshot on the snapshot period; returns the velocities read (or None)."""
        if self.writer is not None and k % self.snapshot_every == 0:
            v = self.velocities() if v is None else v
            self.writer.snapshot(k, t, x, v)
        return v

    def end(self, k, t, x, reason, v=None):
        """Stop the run at iteration k with `reason`; the last snapshot is always written."""
        self.final_x = x
        self.final_v = self.velocities() if v is None else v
        if self.writer is not None and k % self.snapshot_every:
            self.writer.snapshot(k, t, x, self.final_v)
        self._stop(k, reason)

    def end_check(self, k, t, x, S, intact, finished, v=None):
        """End the run at iteration k if its end rule holds (SPEC.md section 7,
        docs/end-rule.md) or t >= t_max; True if it ended. finished: the paper's rule
        holds (no intact bridge is stretched); with --end settled the run goes on until
        chain_energy.settled (no bridge can break any more). S: gaps (m), intact: the
        bridge states, v: the velocities if the caller has them."""
        if finished and self.paper_end_step is None:
            self.paper_end_step = k
        done = finished
        if self.settle:
            d = self.derived
            if done or self.paper_end_step is not None:
                v = self.velocities() if v is None else v
                done = chain_energy.settled(
                    chain_energy.mechanical_energy(S, v, intact, d.mass, d.rho, d.contact_force,
                                                   d.potential, d.S_r),
                    d.work, d.u_min, self.n - 1, parameters.SETTLED_MARGIN)
        if not (done or t >= self.params.t_max):
            return False
        self.end(k, t, np.array(x), ("settled" if self.settle else "collapsed") if done
                 else "time_limit", None if v is None else np.array(v))
        return True

    def _stop(self, k, reason):
        self.done, self.ended_by, self.steps = True, reason, k
        O.pause()

    def result(self, intact):
        """RunResult of a finished run with final bridge states `intact` (NumericalError
        if it stopped on a guard; an exception kept by step() is re-raised)."""
        if self.exception is not None:
            raise self.exception
        if self.error:
            raise NumericalError(self.error)
        return RunResult(steps=self.steps, t_end=self.steps * self.derived.dt,
                         ended_by=self.ended_by, intact=np.array(intact, dtype=bool),
                         x=self.final_x, v=self.final_v, rupture_t=self.rupture_t,
                         front_t=self.front_t, n_reformed=self.n_reformed,
                         wall_time_s=time.perf_counter() - self.started,
                         paper_end_step=self.paper_end_step)
