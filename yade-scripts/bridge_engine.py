"""The liquid-bridge plugin: a Python engine in YADE's O.engines.

Every iteration, between ForceResetter and NewtonIntegrator, it reads the
sphere positions from YADE, evaluates the bridge forces of SPEC.md section 6
with the laws of contact-laws/, breaks bridges beyond S_r, detects the front
for every eps, logs events, applies the net force on each sphere with
O.forces.addF and stops the run (SPEC.md section 7). YADE's NewtonIntegrator
moves the spheres.

Time semantics (shared with the fast engine): the forces of iteration k are
evaluated at positions x(t_k), t_k = k dt, with the velocities YADE stores
then (leapfrog, v at t_k - dt/2).

The step's arithmetic is one compiled call (bridge_step.forces), the same
operations as the fast engine's, so both write byte-identical run
directories. Positions and velocities of all spheres come in one call into
YADE (BulkStates: YADE's MPI Subdomain.mpiSendStates, sent to this very
process), checked against state.pos/state.vel at step 0; where MPI is missing
the engine reads them one by one. Forces go through O.forces.addF, once per
sphere with a nonzero net force: YADE has no bulk force call. Costs:
bench/README.md.
"""
import math
import operator
import os
import time

import numpy as np
import yade
import yade._utils

import bridge_step as bs
import capillary
from model import chain_rules
from monitor import ChainMonitor, quiet, restore

O = yade.Omega()
_max_reduce = np.maximum.reduce
_coords = yade._utils.coordsAndDisplacements
_vel = operator.attrgetter("vel")
_x_of = operator.itemgetter(0)
_COMPUTE = object()  # capillary_forces: work out which bridges touch
_STATE_TAG = 177     # the MPI tag of Subdomain.mpiSendStates
_COMM = []           # this process's own MPI communicator, once made
_POLLS = 10000       # MPI_Test calls before BulkStates gives up on a read


class BulkStates:
    """Position and velocity of the bodies 0..n-1 in one call into YADE.

    YADE's MPI module (Subdomain, for domain decomposition) packs the states of
    a list of bodies (pos, vel, angVel, ori: 13 numbers each) in C++ and sends
    them with MPI_Send; here it sends them to this very process, an MPI
    singleton, where mpi4py receives them straight into a numpy array. This
    replaces coordsAndDisplacements (a Python list) and one state.vel per
    sphere (two Boost.Python calls). Subdomain refuses to send to the
    subdomain the scene belongs to, and a singleton has only rank 0, so the
    scene is set to subdomain 1 for the duration of the call only. The numbers
    are copied, never computed, so they are YADE's own bits; the engine checks
    them against state.pos and state.vel at step 0 and keeps the per-sphere
    reads if anything is amiss. MPI is started without a daemon
    (OMPI_MCA_ess_singleton_isolated), about 0.3 s once per process.
    """

    def __init__(self, n):
        os.environ.setdefault("OMPI_MCA_ess_singleton_isolated", "1")  # no orted
        from mpi4py import MPI
        from yade.wrapper import Subdomain
        if not _COMM:
            _COMM.append(MPI.COMM_SELF.Dup())
        comm = _COMM[0]
        self.n = n
        self.sender = Subdomain()
        self.sender.comm = comm
        self.sender.intersections = [list(range(n))]
        self.buf = np.zeros((n, 13))
        self.x, self.v = self.buf[:, 0], self.buf[:, 3]  # views: filled by read()
        self._recv = comm.Recv_init(self.buf, source=0, tag=_STATE_TAG)
        self._status = MPI.Status()
        self._count = 13 * n
        self._double = MPI.DOUBLE
        self._scene = None

    def read(self):
        """Fill self.x and self.v (views of one buffer, overwritten by the next read)."""
        scene = self._scene
        if scene is None:
            scene = self._scene = O._sceneObj
        self._recv.Start()
        own = scene.subdomain
        scene.subdomain = 1
        try:
            self.sender.mpiSendStates(0)
        finally:
            scene.subdomain = own
        # MPI_Send to a posted receive of this process has filled it when it returns;
        # poll rather than wait, so that a YADE that sent nothing fails instead of hanging
        for _ in range(_POLLS):
            if self._recv.Test(self._status):
                break
        else:
            self._recv.Cancel()
            raise RuntimeError("BulkStates: YADE sent no states (Subdomain.mpiSendStates)")
        if self._status.Get_count(self._double) != self._count:  # never stale numbers
            raise RuntimeError("BulkStates: YADE sent no states (Subdomain.mpiSendStates)")

    def matches(self, states):
        """True if the last read equals coordsAndDisplacements and every state.vel."""
        coords = _coords(0)[0]
        return (len(coords) >= self.n
                and np.array_equal(self.x, np.asarray(coords[:self.n], float), equal_nan=True)
                and np.array_equal(self.v, [s.vel[0] for s in states], equal_nan=True))


def bulk_states(n):
    """A BulkStates for n bodies, or None where YADE or mpi4py has no MPI."""
    try:
        return BulkStates(n)
    except Exception:  # ImportError, no MPI in this YADE, MPI failing to start
        return None


class BridgeEngine(ChainMonitor):
    """Bridge forces and events for a chain of spheres with body ids 0..n-1.

    Arguments as monitor.ChainMonitor, plus intact: initial bridge states
    (default: all intact but the cut ones).
    """

    bulk_reads = True  # positions and velocities through BulkStates where MPI is there

    def __init__(self, params, derived, writer=None, intact=None, snapshot_every=200,
                 on_finish=None, cut=(0,)):
        super().__init__(params, derived, writer, snapshot_every, on_finish, cut)
        n, nb, n_eps = self.n, self.n - 1, self.eps.size
        if intact is None:
            intact = np.ones(nb, dtype=bool)
            intact[list(self.cut)] = False
        # the law's coefficients as Python floats: the same numbers, cheaper to index
        self._law = (derived.law, tuple(np.asarray(derived.coeffs, float).tolist()), derived.table)
        self._add_force = None       # O.forces.addF, taken at step 0
        # the state, in the arrays bridge_step works on; the attributes are views of them
        fw = self._fw = np.zeros((bs.F_ROWS + 2 * n_eps, n))
        bw = self._bw = np.zeros((bs.B_ROWS + n_eps, n), dtype=np.uint8)
        self._ids = np.zeros(n, dtype=np.int64)
        self._ev = np.zeros((nb * (n_eps + 3), 3), dtype=np.int64)  # events of one step
        self.intact = bw[bs.INTACT, :nb].view(bool)
        self.intact[:] = np.asarray(intact, dtype=bool)
        self.contact = bw[bs.CONTACT, :nb].view(bool)
        self.reached = bw[bs.B_ROWS:, :nb].view(bool)
        self.rupture_t = fw[bs.RUPTURE_T, :nb]
        self.rupture_t[:] = np.nan
        self._front_thr = fw[bs.F_ROWS:bs.F_ROWS + n_eps, :nb]
        self._front_thr[:] = self.eps[:, None]
        self.front_t = fw[bs.F_ROWS + n_eps:, :nb]
        self.front_t[:] = np.nan
        self._S = fw[bs.S_ROW, :nb]
        self._vals = fw[bs.VALS]
        self._numpy_law = not bs.compiles(derived.law)
        ip = self._ip = np.zeros(bs.I_COUNT, dtype=np.int64)
        ip[[bs.I_LAW, bs.I_EPS, bs.I_EPS_NONNEG, bs.I_REFORM, bs.I_TWO_SIDED,
            bs.I_HAVE_FORCES]] = (derived.law, n_eps, not np.any(self.eps < 0),
                                  bool(params.reform_bridges), self.two_sided, self._numpy_law)
        self._dt = derived.dt
        par = self._par = np.zeros(bs.P_COUNT)
        par[[bs.P_TWO_R, bs.P_OVERLAP, bs.P_S_R, bs.P_CONTACT, bs.P_RHO, bs.P_DAMP, bs.P_DT]] = (
            self.two_r, self.overlap_limit, derived.S_r, derived.contact_force, derived.rho,
            derived.damp, derived.dt)
        coeffs = np.asarray(derived.coeffs, float)
        par[bs.P_COEFFS:bs.P_COEFFS + coeffs.size] = coeffs
        self._args = (fw, bw, self._ids, ip, par, np.ascontiguousarray(derived.table, float))
        self._bulk = bulk_states(n) if self.bulk_reads else None
        ip[bs.I_HAVE_VEL] = self._bulk is not None
        # a subclass may redefine collapsed(); this class's rule is the STRETCHED flag
        self._own_collapsed = type(self).collapsed is not BridgeEngine.collapsed
        self._load_compiled()

    def _load_compiled(self):
        """Load the compiled step from numba's cache now (~0.1 s), not in the first
        iteration: each function runs once on scratch copies of the state, with the
        argument types of the run."""
        fw, bw, ids, ip, par, table = (np.array(a) for a in self._args)
        x, v = ((self._bulk.x, self._bulk.v) if self._bulk is not None
                else (np.zeros(self.n), fw[bs.VEL]))
        bs.gaps(x, fw, par)
        bs.forces(0, x, v, fw, bw, ids, ip, par, table)
        bs.event_list(fw, bw, np.array(self._ev), self.eps.size, 0.0)
        if self._bulk is None:
            bs.contact_forces(fw, v, ids, par, 0)

    def capillary_forces(self, S, contact=_COMPUTE):
        """Capillary force of every bridge (N) if intact, from the gaps S (m), with numpy.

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
        bulk = self._bulk
        if bulk is not None:
            bulk.read()
            if k == 0 and not bulk.matches(self.states):  # YADE's bits or nothing
                bulk = self._no_bulk()
        if bulk is not None:
            x, v = bulk.x, bulk.v
        else:
            coords = _coords(0)[0]
            x, v = np.fromiter(coords, float, len(coords)), self._fw[bs.VEL]
        if k == 0:
            cut = np.flatnonzero(~self.intact)
        if self._numpy_law:  # the capillary force with numpy (bridge_step.compiles)
            flags, lo = bs.gaps(x, self._fw, self._par)
            if not flags:
                S = self._S
                self._fw[bs.FORCE, :-1] = self.capillary_forces(S, S <= 0 if lo <= 0 else None)
                flags, lo, count = bs.forces(k, x, v, *self._args)
        else:
            flags, lo, count = bs.forces(k, x, v, *self._args)
        t = k * self._dt
        if flags & bs.BAD:  # non-finite positions, or an overlap beyond OVERLAP_LIMIT R
            self.error = chain_rules.guard_message(k, t, self._dt, -lo if lo == lo else None)
            self._stop(k, "error")
            return
        if k == 0:
            self.started = time.perf_counter()
            self.event(0, 0.0, "cut", cut, x)
            self.F0 = self._fw[bs.F0, :-1]
            self.S_prev = self._fw[bs.S_PREV, :-1]
            self._add_force = O.forces.addF
        if flags & bs.EVENTS:
            self._events(k, t, flags, x)
        ids = self._ids
        if flags & bs.VELOCITIES:  # velocities of the spheres in contact, one by one
            self._vals[:count] = list(map(_x_of, map(_vel, map(self.states.__getitem__,
                                                                 ids[:count].tolist()))))
            count = bs.contact_forces(self._fw, v, ids, self._par, count)
        add = self._add_force
        for j, f in zip(ids[:count].tolist(), self._vals[:count].tolist()):
            add(j, (f, 0.0, 0.0))

        if k % self.snapshot_every == 0:
            self.snapshot(k, t, x, None if bulk is None else v)
        finished = (self.collapsed(self._S) if self._own_collapsed
                    else not flags & bs.STRETCHED)
        self.end_check(k, t, x, self._S, self.intact, finished, None if bulk is None else v)

    def _no_bulk(self):
        """Back to coordsAndDisplacements and state.vel (BulkStates did not give YADE's bits)."""
        self._bulk = None
        self._ip[bs.I_HAVE_VEL] = 0
        self._load_compiled()
        return None

    def _events(self, k, t, flags, x):
        """The events of step k that bridge_step.forces marked, in the order of the step:
        ruptures, re-formed bridges, front (by eps, then bridge), contact starts and ends."""
        count = bs.event_list(self._fw, self._bw, self._ev, self.eps.size, t)
        rupture_t, eps = self.rupture_t, self.eps
        for kind, b, e in self._ev[:count].tolist():
            if kind == bs.E_RUPTURE:
                self.event(k, rupture_t[b], "rupture", b, x)
            else:
                if kind == bs.E_REFORM:
                    self.n_reformed += 1
                self.event(k, t, chain_rules.EVENT_KINDS[kind], b, x,
                           eps[e] if kind == bs.E_FRONT else None)
        if flags & bs.FRONT:
            self._front_done = bool(self._ip[bs.I_FRONT_DONE])

    def collapsed(self, S):
        """The end of SPEC.md section 7: no intact bridge is stretched (S > 0)."""
        return not _max_reduce(S, initial=-math.inf, where=self.intact) > 0

    def result(self):
        """RunResult of a finished run (NumericalError if it stopped on a guard)."""
        return super().result(self.intact)
