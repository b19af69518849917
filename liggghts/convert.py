"""From LIGGGHTS's per-step dumps to the run directory: events, snapshots, the end.

`Converter` for LIGGGHTS's own models (a bridge is a pair LIGGGHTS lists;
cgs), `BagheriConverter` for the project's models (a bridge is a pair whose
history says intact; SI), which applies every rule of the other engines as
fast-engine/kernel.py does: ruptures interpolated in the step, the front on
the capillary force, contact events, the paper's end rule and --end settled
(contact-laws/chain_energy.py). docs/liggghts.md, "From dumps to the run
directory".
"""
import math

import numpy as np

import chain_energy
from errors import NumericalError
from model import chain_rules, fragments, outcome, parameters

from . import laws
from .dumps import bridge_table, chain_pairs
from .laws import CM, DYN
from .process import LiggghtsError

KIND_ORDER = chain_rules.EVENT_RANK


def lost_atoms_message(step, dt):
    """The guard's message for a step at which LIGGGHTS lost atoms (they left the box)."""
    return (f"step {step}, t = {step * dt:.6g} s: atoms left LIGGGHTS's box (lost); beyond "
            f"the small overlaps of Hertz's law: the time step dt = {dt:.4g} s is too large "
            "for this impact or the spheres are too soft")


class Converter:
    """LIGGGHTS's own models (washino, easo): turns LIGGGHTS's per-step states into the run directory's events and snapshots, and
    decides when the run ends (docs/liggghts.md: the end rule)."""

    def __init__(self, params, setup, writer, snapshot_every):
        self.p, self.s, self.writer, self.every = params, setup, writer, snapshot_every
        n = params.n
        self.n = n
        self.two_r = 2.0 * setup.R
        self.eps = np.asarray(params.front_eps, dtype=float)
        self.two_sided = params.front_criterion == "two-sided"
        self.reached = np.zeros((self.eps.size, n - 1), dtype=bool)
        self.front_t = np.full((self.eps.size, n - 1), np.nan)
        self.rupture_t = np.full(n - 1, np.nan)
        self.last_step = -1
        self.exists = self.S = self.contact = self.F0 = None
        self.n_ruptures = self.n_reformed = self.n_contact_events = 0
        self.t_last_rupture = None
        self.fragments_last_rupture = None
        self.first_ruptures = {}
        self.t0 = {}
        self.other_pairs = 0
        self.x = self.v = None
        self.end = None  # (step, ended_by)
        self.settle = params.end == "settled"
        self.paper_end_step = None
        self.fragments_paper_end = None

    # -- per chunk -----------------------------------------------------------------------
    def feed(self, steps, X, V, FA, counts, id1, id2, fx):
        """Process one chunk of dumped steps; returns the end (step, ended_by) or None."""
        keep = steps > self.last_step  # a chunk repeats the step it starts at
        steps, X, V = steps[keep], X[keep], V[keep]
        FA = None if FA is None else FA[keep]
        exists, F, others = bridge_table(counts, id1, id2, fx, self.n)
        exists, F = exists[keep], F[keep]
        self.other_pairs += others
        if steps.size == 0:
            return None
        if not np.array_equal(np.diff(steps), np.ones(steps.size - 1, dtype=np.int64)) or (
                self.last_step >= 0 and steps[0] != self.last_step + 1):
            raise LiggghtsError(f"dumps skip steps between {self.last_step} and {steps[-1]}")
        dx = X[:, 1:] - X[:, :-1]
        rsq = dx * dx
        S = np.sqrt(rsq) - self.two_r            # LIGGGHTS's dist = r - (r_i + r_j)
        contact = rsq < self.two_r * self.two_r  # LIGGGHTS's contact test
        self._guard(steps, X, S)
        if self.last_step < 0:
            self._first(steps[0], X[0], FA[0], exists[0], F[0], S[0])
        end_row, ended_by = self._find_end(steps, V, exists, contact)
        last = steps.size if end_row is None else end_row + 1
        steps, X, V, exists, F, S, contact = (a[:last] for a in
                                              (steps, X, V, exists, F, S, contact))
        self._events(steps, X, exists, F, S, contact)
        self._snapshots(steps, X, V, end_row is not None)
        self.last_step = int(steps[-1])
        self.exists, self.S, self.contact = exists[-1].copy(), S[-1].copy(), contact[-1].copy()
        self.x, self.v = X[-1] / CM, V[-1] / CM
        if end_row is not None:
            self.end = (int(steps[-1]), ended_by)
        return self.end

    def _guard(self, steps, X, S):
        bad = ~np.all(np.isfinite(X), axis=1)
        over = np.any(chain_rules.guard_violated(S, chain_rules.OVERLAP_LIMIT * self.s.R), axis=1)
        rows = np.nonzero(bad | over)[0]
        if rows.size:
            r = rows[0]
            k = int(steps[r])
            overlap = None if bad[r] else float(-S[r].min()) / CM
            raise NumericalError(chain_rules.guard_message(k, k * self.s.dt, self.s.dt, overlap))

    def _first(self, step, x, fa, exists, F, S):
        if step != 0:
            raise LiggghtsError(f"the first dump is of step {step}, not 0")
        n = self.n
        want = np.ones(n - 1, dtype=bool)
        want[0] = False
        if not np.array_equal(exists, want):
            missing = [b + 1 for b in np.nonzero(want & ~exists)[0]]
            extra = [b + 1 for b in np.nonzero(~want & exists)[0]]
            raise LiggghtsError(f"bridges at t = 0: missing {missing}, unexpected {extra}")
        law = laws.LAWS[self.s.model]
        expected = law(S / CM, self.s.bridge_volume, self.p.radius, self.s.theta_eff,
                       self.p.gamma) * DYN
        F0 = F.copy()
        F0[0] = expected[0]  # the force the cut bridge would have had
        self.F0 = F0
        interior = np.ones(n, dtype=bool)
        interior[[0, 1, n - 1]] = False  # sphere 2 feels the cut
        rel = np.abs(F[1:] / expected[1:] - 1.0)
        self.t0 = {"max_abs_interior_net_force_N": float(np.max(np.abs(fa[interior]),
                                                               initial=0.0)) / DYN,
                   "sphere2_net_force_N": float(fa[1]) / DYN,
                   "bridge_force_N": float(F[1]) / DYN,
                   "bridge_force_expected_N": float(expected[1]) / DYN,
                   "max_rel_bridge_force_error": float(np.max(rel, initial=0.0)),
                   "n_bridges": int(exists.sum())}
        self.exists, self.S = exists.copy(), S.copy()
        self.contact = np.zeros(n - 1, dtype=bool)  # contacts from step 0 on are events
        self._emit([(0, 0.0, "cut", 0, None, x)])

    def _find_end(self, steps, V, exists, contact):
        """(row, ended_by) of the first step that ends the run in this chunk, or (None, None).

        The paper's rule holds when every bridge LIGGGHTS has is in contact; with
        --end paper the run ends there (collapsed). With --end settled it goes on until,
        in addition, no broken bridge is closing: the centre-of-mass velocities of the
        fragments on its two sides (0 for a fragment held by a fixed end) do not
        approach, so no bridge can re-form (settled). time_limit: t >= t_max.
        """
        limit = np.nonzero(steps >= self.s.k_max)[0]
        stop = limit[0] + 1 if limit.size else steps.size
        paper = ~np.any(exists & ~contact, axis=1) & (steps > 0)
        for r in np.nonzero(paper[:stop])[0]:
            if self.paper_end_step is None:
                self.paper_end_step = int(steps[r])
                self.fragments_paper_end = fragments.fragment_lengths(exists[r])
            if not self.settle:
                return int(r), "collapsed"
            if not self._closing(exists[r], V[r]):
                return int(r), "settled"
        if limit.size:
            return int(limit[0]), "time_limit"
        return None, None

    def _closing(self, exists, v):
        ids = fragments.fragment_ids(exists)
        counts = np.bincount(ids)
        vf = np.bincount(ids, weights=v) / np.maximum(counts, 1)
        vf[ids[0]] = vf[ids[-1]] = 0.0  # held by a fixed end sphere
        broken = np.nonzero(~exists)[0]
        return bool(np.any(vf[ids[broken + 1]] - vf[ids[broken]] < 0.0))

    def _events(self, steps, X, exists, F, S, contact):
        dt = self.s.dt
        ex = np.vstack([self.exists, exists])
        SS = np.vstack([self.S, S])
        ct = np.vstack([self.contact, contact])
        events = []
        gone = ex[:-1] & ~ex[1:]
        for r, b in zip(*np.nonzero(gone)):
            k = int(steps[r])
            tr = chain_rules.rupture_time(k, dt, SS[r, b], SS[r + 1, b], self.s.S_r)
            events.append((k, tr, "rupture", b, None, X[r]))
            if not math.isfinite(self.rupture_t[b]):
                self.rupture_t[b] = tr
                self.first_ruptures[int(b)] = (tr, 0.5 * (X[r, b] + X[r, b + 1]) / CM)
            self.n_ruptures += 1
            self.t_last_rupture = tr
            self.fragments_last_rupture = fragments.fragment_lengths(exists[r])
        new = ~ex[:-1] & ex[1:]
        for r, b in zip(*np.nonzero(new)):
            events.append((int(steps[r]), int(steps[r]) * dt, "reform", b, None, X[r]))
            self.n_reformed += 1
        # front: the first step at which the force LIGGGHTS applies leaves F0 by > eps
        if not self.reached.all():
            with np.errstate(divide="ignore", invalid="ignore"):
                dev = chain_rules.front_deviation(F, self.F0, self.two_sided)
            for e, eps in enumerate(self.eps):
                hit = (dev > eps) & ~self.reached[e]
                cols = np.nonzero(hit.any(axis=0))[0]
                for b in cols:
                    r = int(np.argmax(hit[:, b]))
                    t = int(steps[r]) * dt
                    self.reached[e, b] = True
                    self.front_t[e, b] = t
                    events.append((int(steps[r]), t, "front", b, float(eps), X[r]))
        changed = ct[:-1] != ct[1:]
        for r, b in zip(*np.nonzero(changed)):
            kind = "contact_start" if ct[r + 1, b] else "contact_end"
            events.append((int(steps[r]), int(steps[r]) * dt, kind, b, None, X[r]))
            self.n_contact_events += 1
        # in time order: by step, then kind, then the time (ruptures are interpolated)
        events.sort(key=lambda ev: (ev[0], KIND_ORDER[ev[2]], ev[1],
                                    -1.0 if ev[4] is None else ev[4], ev[3]))
        self._emit(events)

    def _emit(self, events):
        for k, t, kind, b, eps, x in events:
            self.writer.event(k, t, kind, int(b) + 1, eps, x[b] / CM, x[b + 1] / CM)

    def _snapshots(self, steps, X, V, ends):
        rows = list(np.nonzero(steps % self.every == 0)[0])
        if ends and (not rows or rows[-1] != steps.size - 1):
            rows.append(steps.size - 1)
        for r in rows:
            k = int(steps[r])
            self.writer.snapshot(k, k * self.s.dt, X[r] / CM, V[r] / CM)

    # -- the end ---------------------------------------------------------------------------
    def result(self, wall):
        k, ended_by = self.end
        more = {}
        more["paper_end_step"] = self.paper_end_step
        return outcome.RunResult(steps=k, t_end=k * self.s.dt, ended_by=ended_by,
                                 intact=self.exists.copy(), x=self.x, v=self.v,
                                 rupture_t=self.rupture_t, front_t=self.front_t,
                                 n_reformed=self.n_reformed, wall_time_s=wall, **more)

    def rupture_sequence_velocity(self):
        """m/s: slope of a least-squares line through (first rupture time, bridge midpoint),
        the speed at which the ruptures run down the chain (None with fewer than 3)."""
        if len(self.first_ruptures) < 3:
            return None
        t, x = np.array(list(self.first_ruptures.values())).T
        return float(np.polyfit(t, x, 1)[0])


class BagheriConverter:
    """The project's models: LIGGGHTS's per-step states into the run directory, with the
    rules of fast-engine/kernel.py (module docstring). SI throughout.

    Per step k (t_k = k dt): x(t_k) and LIGGGHTS's velocity-Verlet v(t_k) and net force
    f(t_k) of every atom; per listed pair its bridgeState and bridgeForce (the capillary
    force applied at the step, from the pair's history). A bridge is intact when its pair
    is listed with state 1; the velocities of the energy test are the half-step ones the
    forces saw, v(t_k - dt/2) = v(t_k) - (dt/2) f/m (one rounding).
    """

    INTACT = 1  # bridgeState of an intact bridge (cohesion_model_bagheri.h)

    def __init__(self, params, setup, writer, snapshot_every):
        self.p, self.s, self.writer, self.every = params, setup, writer, snapshot_every
        d = setup.derived
        n = params.n
        self.n, self.nb = n, n - 1
        self.two_r = 2.0 * params.radius
        self.eps = np.asarray(params.front_eps, dtype=float)
        self.two_sided = params.front_criterion == "two-sided"
        self.reached = np.zeros((self.eps.size, n - 1), dtype=bool)
        self.front_t = np.full((self.eps.size, n - 1), np.nan)
        self.rupture_t = np.full(n - 1, np.nan)
        self.overlap_limit = chain_rules.OVERLAP_LIMIT * params.radius
        self.last_step = -1
        self.intact = self.S = self.contact = self.F0 = None
        self.n_reformed = self.n_ruptures = 0
        self.t0 = {}
        self.other_pairs = 0
        self.x = self.v = None
        self.end = None
        self.settle = params.end == "settled"
        self.paper_end_step = None
        self.half_dt_over_m = 0.5 * setup.dt / d.mass
        self.states_seen = set()

    def feed(self, steps, X, V, FA, counts, table):
        """Process one chunk of dumped steps (table: id1 id2 fx state force per listed
        pair); returns the end (step, ended_by) or None."""
        id1, id2 = table[:, 0].astype(np.int64), table[:, 1].astype(np.int64)
        listed, (state, fcap), others, _ = chain_pairs(counts, id1, id2, self.n,
                                                       table[:, 3], table[:, 4])
        keep = steps > self.last_step  # a chunk repeats the step it starts at
        steps, X, V, FA = steps[keep], X[keep], V[keep], FA[keep]
        listed, state, fcap = listed[keep], state[keep], fcap[keep]
        self.other_pairs += others
        if steps.size == 0:
            return None
        if not np.array_equal(np.diff(steps), np.ones(steps.size - 1, dtype=np.int64)) or (
                self.last_step >= 0 and steps[0] != self.last_step + 1):
            raise LiggghtsError(f"dumps skip steps between {self.last_step} and {steps[-1]}")
        self.states_seen.update(np.unique(state[listed]).astype(int).tolist())
        intact = listed & (state == self.INTACT)
        S = chain_rules.gap(X[:, :-1], X[:, 1:], self.two_r)  # as every engine computes them
        contact = S <= 0
        self._guard(steps, X, S)
        if self.last_step < 0:
            self._first(steps[0], X[0], FA[0], listed[0], state[0], intact[0], fcap[0], S[0])
        V_half = V - self.half_dt_over_m * FA       # v(t_k - dt/2), what the forces saw
        end_row, ended_by = self._find_end(steps, S, V_half, intact)
        last = steps.size if end_row is None else end_row + 1
        steps, X, V, intact, fcap, S, contact = (a[:last] for a in
                                                 (steps, X, V, intact, fcap, S, contact))
        self._events(steps, X, intact, fcap, S, contact)
        self._snapshots(steps, X, V, end_row is not None)
        self.last_step = int(steps[-1])
        self.intact, self.S, self.contact = intact[-1].copy(), S[-1].copy(), contact[-1].copy()
        self.x, self.v = X[-1].copy(), V[-1].copy()
        if end_row is not None:
            self.end = (int(steps[-1]), ended_by)
        return self.end

    def _guard(self, steps, X, S):
        bad = ~np.all(np.isfinite(X), axis=1)
        over = np.any(chain_rules.guard_violated(S, self.overlap_limit), axis=1)
        rows = np.nonzero(bad | over)[0]
        if rows.size:
            r = rows[0]
            k = int(steps[r])
            overlap = None if bad[r] else float(-S[r].min())
            raise NumericalError(chain_rules.guard_message(k, k * self.s.dt, self.s.dt, overlap))

    def lost(self, step):
        """LIGGGHTS lost atoms at `step` (after every earlier step passed the guards)."""
        raise NumericalError(lost_atoms_message(step, self.s.dt))

    def _first(self, step, x, fa, listed, state, intact, fcap, S):
        if step != 0:
            raise LiggghtsError(f"the first dump is of step {step}, not 0")
        nb = self.nb
        want = np.ones(nb, dtype=bool)
        want[0] = False
        if not np.array_equal(intact, want):
            missing = [b + 1 for b in np.nonzero(want & ~intact)[0]]
            extra = [b + 1 for b in np.nonzero(~want & intact)[0]]
            raise LiggghtsError(f"bridges at t = 0: missing {missing}, unexpected {extra}")
        d = self.s.derived
        expected = capillary_forces(self.p, d, S)
        F0 = fcap.copy()
        F0[0] = expected[0]  # the force the cut bridge would have had (the kernel's f0)
        self.F0 = F0
        n = self.n
        interior = np.ones(n, dtype=bool)
        interior[[0, 1, n - 1]] = False  # sphere 2 feels the cut
        rel = np.abs(fcap[1:] / expected[1:] - 1.0)
        self.t0 = {"max_abs_interior_net_force_N": float(np.max(np.abs(fa[interior]),
                                                               initial=0.0)),
                   "sphere2_net_force_N": float(fa[1]),
                   "bridge_force_N": float(fcap[1]),
                   "bridge_force_expected_N": float(expected[1]),
                   "max_rel_bridge_force_error": float(np.max(rel, initial=0.0)),
                   "n_bridges": int(intact.sum()),
                   # bridge 1's state as LIGGGHTS lists it (None: not listed, no force)
                   "cut_state": int(state[0]) if listed[0] else None}
        self.intact, self.S = intact.copy(), S.copy()
        self.contact = np.zeros(nb, dtype=bool)  # contacts from step 0 on are events
        self.writer.event(0, 0.0, "cut", 1, None, x[0], x[1])

    def _find_end(self, steps, S, V_half, intact):
        """(row, ended_by) of the first step that ends the run in this chunk, else (None, None):
        the kernel's end test at every step (after the step's forces): the paper's rule
        (no intact bridge stretched), with --end settled the energy bound after it, and
        the time limit."""
        d, p = self.s.derived, self.p
        stretched = np.any(intact & (S > 0), axis=1)
        for r in range(steps.size):
            k = int(steps[r])
            finished = not stretched[r]
            if finished and self.paper_end_step is None:
                self.paper_end_step = k
            done = finished
            if self.settle:
                done = self.paper_end_step is not None and chain_energy.settled(
                    chain_energy.mechanical_energy(S[r], V_half[r], intact[r], d.mass, d.rho,
                                                   d.contact_force, d.potential, d.S_r),
                    d.work, d.u_min, self.nb, parameters.SETTLED_MARGIN)
            if done:
                return r, ("settled" if self.settle else "collapsed")
            if k * self.s.dt >= p.t_max:
                return r, "time_limit"
        return None, None

    def _events(self, steps, X, intact, fcap, S, contact):
        dt, s_r = self.s.dt, self.s.derived.S_r
        ex = np.vstack([self.intact, intact])
        SS = np.vstack([self.S, S])
        ct = np.vstack([self.contact, contact])
        events = []
        for r, b in zip(*np.nonzero(ex[:-1] & ~ex[1:])):
            k = int(steps[r])
            tr = chain_rules.rupture_time(k, dt, SS[r, b], SS[r + 1, b], s_r)
            events.append((k, tr, "rupture", b, None, X[r]))
            if not math.isfinite(self.rupture_t[b]):
                self.rupture_t[b] = tr
            self.n_ruptures += 1
        for r, b in zip(*np.nonzero(~ex[:-1] & ex[1:])):
            k = int(steps[r])
            events.append((k, k * dt, "reform", b, None, X[r]))
            self.n_reformed += 1
        if not self.reached.all():  # the front: the capillary force leaves F0 by > eps
            with np.errstate(divide="ignore", invalid="ignore"):
                dev = chain_rules.front_deviation(fcap, self.F0, self.two_sided)
            dev = np.where(fcap != self.F0, dev, -np.inf)
            for e, eps in enumerate(self.eps):
                hit = (dev > eps) & ~self.reached[e]
                for b in np.nonzero(hit.any(axis=0))[0]:
                    r = int(np.argmax(hit[:, b]))
                    self.reached[e, b] = True
                    self.front_t[e, b] = int(steps[r]) * dt
                    events.append((int(steps[r]), int(steps[r]) * dt, "front", b, float(eps), X[r]))
        for r, b in zip(*np.nonzero(ct[:-1] != ct[1:])):
            kind = "contact_start" if ct[r + 1, b] else "contact_end"
            events.append((int(steps[r]), int(steps[r]) * dt, kind, b, None, X[r]))
        # the kernel's order: by step, kind, then eps and bridge
        events.sort(key=lambda ev: (ev[0], KIND_ORDER[ev[2]],
                                    -1.0 if ev[4] is None else ev[4], ev[3]))
        for k, t, kind, b, eps, x in events:
            self.writer.event(k, t, kind, int(b) + 1, eps, x[b], x[b + 1])

    def _snapshots(self, steps, X, V, ends):
        rows = list(np.nonzero(steps % self.every == 0)[0])
        if ends and (not rows or rows[-1] != steps.size - 1):
            rows.append(steps.size - 1)
        for r in rows:
            k = int(steps[r])
            self.writer.snapshot(k, k * self.s.dt, X[r], V[r])

    def result(self, wall):
        k, ended_by = self.end
        return outcome.RunResult(steps=k, t_end=k * self.s.dt, ended_by=ended_by,
                                 intact=self.intact.copy(), x=self.x, v=self.v,
                                 rupture_t=self.rupture_t, front_t=self.front_t,
                                 n_reformed=self.n_reformed, wall_time_s=wall,
                                 paper_end_step=self.paper_end_step)


def capillary_forces(params, derived, S):
    """The project's capillary force (N) at gaps S (m) as if every bridge were intact:
    the law of the run for S > 0, the contact value for S <= 0 (what the kernel's
    first step computes)."""
    import capillary
    return np.where(S > 0, capillary.force(np.where(S > 0, S, 1.0), params.capillary,
                                           params.volume, params.radius, derived.theta,
                                           params.gamma, derived.table), derived.contact_force)
