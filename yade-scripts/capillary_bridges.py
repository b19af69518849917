"""Capillary liquid bridges for any YADE scene: a vectorized Python engine.

    bridges = CapillaryBridges(law="bagheri", rupture="willett", volume=1e-19,
                               theta=math.radians(27.5), gamma=0.0728)
    f = bridges.detection_factor(r_min)            # >= 1 + S_r / (2 R_min)
    O.engines = [ForceResetter(),
                 InsertionSortCollider([Bo1_Sphere_Aabb(aabbEnlargeFactor=f)]),
                 InteractionLoop([Ig2_Sphere_Sphere_ScGeom(interactionDetectionFactor=f)],
                                 [Ip2_FrictMat_FrictMat_MindlinPhys(en=0.5)],
                                 [Law2_ScGeom_MindlinPhys_Mindlin(neverErase=True)]),
                 bridges.runner(),                 # a PyRunner calling bridges.step()
                 NewtonIntegrator(gravity=(0, 0, -9.81))]
    bridges.on("ruptured", lambda ev: print(ev.id1, ev.id2, ev.time, ev.gap))

YADE's contact law (here Hertz-Mindlin) does the contact; this engine adds
the capillary force of a pendular bridge along the line of centres of every
sphere pair that has one, with any law of contact-laws/capillary.py
(`capillary.prepare` + `capillary.separated_kernel`, the exact Young-Laplace
bridge tabulated), ruptures bridges per pair (Willett 2000 eq. 15, Lian 1993
or the Young-Laplace fold), forms them at contact or pre-forms them at start,
and emits events to handlers. docs/capillary-engine.md is the manual: the
conventions, the event interface, the cost.

Conventions (SPEC.md sign and units: SI, angles in rad, F > 0 attracts):

* Gap S = |x2 - x1| - r1 - r2; S <= 0 is contact, where the capillary force is
  frozen at its contact value F_c(0) (SPEC.md section 6) and adds to YADE's
  contact force. A bridge breaks at the first step with S > S_r.
* Unequal radii: every law and rupture distance is evaluated with the
  Derjaguin (harmonic) radius R_eff = 2 r1 r2 / (r1 + r2), which is R for
  equal spheres (exactly: r1 == r2 gives R_eff = r1), as YADE's ViscElCapMat.
* Formation: a pair that never had a bridge forms one when its spheres touch
  (YADE's and MercuryDPM's convention; form_at_contact=False switches it off);
  `preform_gap` pre-forms a bridge at the first step for every pair closer
  than that gap; `exclude` pairs start broken (a cut). A broken bridge stays
  broken, also when YADE re-creates the interaction, unless reform=True (then
  it re-forms at the next contact, with its volume).
* Volume: a number (every bridge), or volume(id1, id2, r1, r2) -> m^3, called
  once when a bridge forms; `set_volume` changes one bridge.

Data flow per step: positions from yade._utils.coordsAndDisplacements(axis)
(one call per axis), the pair-index arrays of the real sphere-sphere
interactions (rebuilt only when O.interactions.countReal() differs from what
the engine expects, or instead every `rebuild_every` steps), one vectorized numpy
evaluation, O.forces.addF once per body with a nonzero net force. The
engine erases an interaction without a bridge once its gap exceeds YADE's
detection distance (it would never be dropped otherwise: a real
interaction survives any distance with neverErase=True), and remembers every
pair that had a bridge.

The paper's chain on these bridges and YADE's Hertz-Mindlin contact is
mindlin_chain.py.
"""
import builtins
import dataclasses
import itertools
import math
import sys
import time
import warnings

import numpy as np
import yade
import yade._utils
from yade.wrapper import PyRunner

import capillary
from model import chain_rules
from errors import ExtrapolationWarning, ParameterError
from monitor import ThreadStateKeeper, quiet, restore

O = yade.Omega()

RUPTURES = capillary.RUPTURE_MODELS
EVENT_KINDS = ("formed", "ruptured", "contact_start", "contact_end")
# names on() also accepts
ALIASES = {"form": "formed", "formation": "formed", "reform": "formed", "rupture": "ruptured",
           "*": "*", "all": "*"}
NONE, INTACT, BROKEN = 0, 1, 2     # state of a pair: never had a bridge, bridge, broken bridge
DEFAULT_MARGIN = 1.05              # detection_factor: 5 % beyond the largest rupture gap
TABLE_POINTS = 2001                # points of a Young-Laplace force table (as the chain's)
_SLOT_PREFIX = "_capillary_bridges_"
_serial = itertools.count()


def effective_radius(r1, r2):
    """Derjaguin (harmonic) radius 2 r1 r2 / (r1 + r2) of two spheres (m); r1 where r1 == r2.

    The radius every law and rupture distance of this engine is evaluated with."""
    r1, r2 = np.asarray(r1, float), np.asarray(r2, float)
    with np.errstate(all="ignore"):
        out = np.where(r1 == r2, r1, 2.0 * r1 * r2 / (r1 + r2))
    return out[()] if out.ndim == 0 else out


def detection_factor(gap, r_min, margin=DEFAULT_MARGIN):
    """The aabbEnlargeFactor / interactionDetectionFactor f that makes YADE create an
    interaction for every pair of spheres (radii >= r_min) closer than `gap`:
    f = 1 + margin * gap / (2 r_min)."""
    for name, value in (("gap", gap), ("r_min", r_min)):
        if not (math.isfinite(value) and value > 0):
            raise ParameterError(name, f"got {value!r}", "finite, > 0 m")
    if not (math.isfinite(margin) and margin >= 1):
        raise ParameterError("margin", f"got {margin!r}", "finite, >= 1")
    return 1.0 + margin * gap / (2.0 * r_min)


@dataclasses.dataclass(frozen=True)
class BridgeEvent:
    """What a handler receives. kind: formed, ruptured, contact_start, contact_end.

    step: O.iter; time (s): O.time, for a rupture interpolated in the step (the
    moment S crossed S_r, linear in the gap); id1 < id2 the bodies; pos1, pos2
    their centres (m, at the step); gap (m) S = |x2 - x1| - r1 - r2 at the step;
    volume (m^3) of the bridge (None for a pair without one); reformed: a
    formed bridge that had broken before; preformed: formed by preform_gap
    or form() rather than at contact.
    """
    kind: str
    step: int
    time: float
    id1: int
    id2: int
    pos1: tuple
    pos2: tuple
    gap: float
    volume: float = None
    reformed: bool = False
    preformed: bool = False


class _Record:
    """What the engine remembers of a pair that has or had a bridge (dict value)."""
    __slots__ = ("state", "col", "volume", "formed", "ruptured")

    def __init__(self, state, col=-1, volume=None):
        self.state, self.col, self.volume = state, col, volume
        self.formed = self.ruptured = 0


def _check_number(name, value, valid, ok):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, f"not a number: {value!r}", valid) from None
    if not (math.isfinite(v) and ok(v)):
        raise ParameterError(name, f"got {value!r}", valid)
    return v


class CapillaryBridges:
    """Capillary bridges between the spheres of the current YADE scene.

    law: a registered law (capillary.LAWS: bagheri, willett-numeric, willett-analytic,
    rabinovich, young-laplace, ...); rupture: willett, lian or young-laplace;
    volume: m^3, or callable(id1, id2, r1, r2) -> m^3; theta (rad) or
    theta_deg; gamma (N/m). preform_gap (m or None): at the first step, bridge
    every pair closer than this. exclude: pairs (id1, id2) that start broken.
    form_at_contact: a pair without a bridge forms one when it touches.
    reform: a broken bridge re-forms at contact. rebuild_every: 0 (default)
    rebuilds the pair arrays when O.interactions.countReal() changes (checked
    every step, ~5 ns per interaction, potential ones included); k > 0
    rebuilds every k steps instead, without the check (new interactions are
    then seen up to k steps late; the engine's own erasures at once).
    allow_extrapolation: run the Bagheri law outside its fit domain with a
    warning (else ParameterError). radius: a typical sphere
    radius (m), to check the inputs now rather than at the first step.
    table_points: points of a Young-Laplace force table. keep_thread_state:
    keep the simulation thread's Python state between PyRunner calls
    (monitor.ThreadStateKeeper; ~10 us per step less, ~20 KiB per O.run kept).
    """

    def __init__(self, law="bagheri", rupture="willett", volume=1e-19, theta=None, gamma=0.0728,
                 theta_deg=None, preform_gap=None, exclude=(), form_at_contact=True,
                 reform=False, rebuild_every=0, allow_extrapolation=False, radius=None,
                 table_points=TABLE_POINTS, keep_thread_state=False, label=None):
        capillary.code(law)  # ParameterError for a law that is not registered
        if rupture not in RUPTURES:
            raise ParameterError("rupture", f"unknown rupture model {rupture!r}",
                                 ", ".join(RUPTURES))
        if theta is not None and theta_deg is not None:
            raise ParameterError("theta", "both theta and theta_deg given", "one of them")
        if theta_deg is not None:
            theta = math.radians(_check_number("theta_deg", theta_deg, "0 <= theta_deg < 90",
                                               lambda v: 0 <= v < 90))
        elif theta is None:
            theta = math.radians(27.5)
        self.theta = _check_number("theta", theta, "0 <= theta < pi/2 rad (theta_deg= for "
                                   "degrees)", lambda v: 0 <= v < math.pi / 2)
        self.gamma = _check_number("gamma", gamma, "finite, > 0 N/m", lambda v: v > 0)
        if callable(volume):
            self.volume = volume
        else:
            self.volume = _check_number("volume", volume, "finite, > 0 m^3, or "
                                        "callable(id1, id2, r1, r2)", lambda v: v > 0)
        if preform_gap is not None:
            preform_gap = _check_number("preform_gap", preform_gap, "None or finite, >= 0 m",
                                        lambda v: v >= 0)
        if not (isinstance(rebuild_every, int) and rebuild_every >= 0):
            raise ParameterError("rebuild_every", f"got {rebuild_every!r}", "integer >= 0")
        if not (isinstance(table_points, int) and table_points >= 2):
            raise ParameterError("table_points", f"got {table_points!r}", "integer >= 2")
        self.law, self.rupture = law, rupture
        self.code = capillary.code(law)
        self._tabulated = capillary.law(law).tabulated
        self.preform_gap, self.form_at_contact, self.reform = preform_gap, bool(form_at_contact), \
            bool(reform)
        self.rebuild_every, self.allow_extrapolation = rebuild_every, bool(allow_extrapolation)
        self.table_points = table_points
        self.exclude = [tuple(sorted((int(a), int(b)))) for a, b in exclude]
        self.label = label or f"capillaryBridges{next(_serial)}"
        self.slot = _SLOT_PREFIX + self.label
        setattr(builtins, self.slot, self)
        self.keep_thread_state = bool(keep_thread_state)
        self._keeper = ThreadStateKeeper()
        self._handlers = {k: [] for k in EVENT_KINDS}
        self._records = {}       # (id1, id2) -> _Record, every pair that has or had a bridge
        self._keys = {}          # (V, R_eff) -> column of the coefficient table
        self._cols = []          # per column: (c (6,), f_contact, S_r, table)
        self._tables_dirty = False
        self.error = None
        self.started = False
        self.n_formed = self.n_preformed = self.n_reformed = self.n_ruptured = 0
        self.n_contact_events = self.n_erased = self.n_rebuilds = 0
        self.wall_time = 0.0
        self._empty()
        self._n_real = -1
        self._last_rebuild = 0
        self._radius = np.zeros(0)
        self._gap_detect = 0.0   # (f - 1): interactions exist for S < (f - 1)(r1 + r2)
        if radius is not None:   # check the inputs now
            r = _check_number("radius", radius, "finite, > 0 m", lambda v: v > 0)
            if not callable(self.volume):
                self._column(self.volume, r, (None, None))

    # -- configuration ----------------------------------------------------------------------
    def runner(self, label=None):
        """The PyRunner that calls this engine every step: put it after the InteractionLoop
        (the forces of a step are those of the positions YADE's contact law saw)."""
        return PyRunner(command=f"{self.slot}.step()", iterPeriod=1, initRun=True,
                        label=label or self.label)

    def on(self, kind, fn):
        """Call fn(event) on every event of `kind` (formed, ruptured, contact_start,
        contact_end; 'rupture', 'form', 'reform', 'contact' (both contact kinds) and
        '*' (all) are accepted); returns fn, so it works as a decorator factory's target."""
        kinds = self._kinds(kind)
        for k in kinds:
            self._handlers[k].append(fn)
        return fn

    def off(self, kind, fn):
        """Remove a handler registered with on()."""
        for k in self._kinds(kind):
            if fn in self._handlers[k]:
                self._handlers[k].remove(fn)

    @staticmethod
    def _kinds(kind):
        k = ALIASES.get(kind, kind)
        if k == "*":
            return EVENT_KINDS
        if kind == "contact":
            return ("contact_start", "contact_end")
        if k not in EVENT_KINDS:
            raise ParameterError("kind", f"unknown event kind {kind!r}",
                                 ", ".join(EVENT_KINDS) + ", *")
        return (k,)

    def rupture_distance(self, r1, r2=None, volume=None):
        """S_r (m) of a bridge of `volume` (default: the engine's) between radii r1, r2."""
        r2 = r1 if r2 is None else r2
        V = self._volume_of(None, None, r1, r2) if volume is None else volume
        return self._cols[self._column(V, float(effective_radius(r1, r2)), (None, None))][2]

    def detection_factor(self, r_min, volume=None, margin=DEFAULT_MARGIN):
        """aabbEnlargeFactor = interactionDetectionFactor for spheres of radius >= r_min:
        every bridge (and every pair within preform_gap) has a YADE interaction until
        it breaks. f = 1 + margin * max(S_r(r_min, r_min), preform_gap) / (2 r_min)."""
        gap = max(self.rupture_distance(r_min, r_min, volume), self.preform_gap or 0.0)
        return detection_factor(gap, r_min, margin)

    def form(self, id1, id2, volume=None):
        """Give the pair a bridge now (creating YADE's interaction if there is none)."""
        a, b = sorted((int(id1), int(id2)))
        if not O.interactions.has(a, b, True):
            yade._utils.createInteraction(a, b)
        rec = self._records.get((a, b))
        if rec is None:
            rec = self._records[(a, b)] = _Record(NONE)
        r1, r2 = O.bodies[a].shape.radius, O.bodies[b].shape.radius
        V = volume if volume is not None else (rec.volume or self._volume_of(a, b, r1, r2))
        rec.col, rec.volume = self._column(V, float(effective_radius(r1, r2)), (a, b)), V
        rec.state = INTACT
        self._n_real = -1   # rebuild at the next step

    def set_volume(self, id1, id2, volume):
        """Change the liquid volume (m^3) of the bridge between id1 and id2."""
        a, b = sorted((int(id1), int(id2)))
        rec = self._records.get((a, b))
        if rec is None:
            raise ParameterError("id1, id2", f"no bridge between {a} and {b}", "a bridged pair")
        V = _check_number("volume", volume, "finite, > 0 m^3", lambda v: v > 0)
        ra, rb = O.bodies[a].shape.radius, O.bodies[b].shape.radius
        rec.col, rec.volume = self._column(V, float(effective_radius(ra, rb)), (a, b)), V
        self._n_real = -1

    def refresh(self):
        """Rebuild everything at the next step (after changing radii or bodies)."""
        self._n_real = -1
        self._radius = np.zeros(0)

    # -- introspection ----------------------------------------------------------------------
    def state(self, id1, id2):
        """'intact', 'broken' or None (never had a bridge) for the pair."""
        rec = self._records.get(tuple(sorted((int(id1), int(id2)))))
        return None if rec is None or rec.state == NONE else ("intact" if rec.state == INTACT
                                                              else "broken")

    def bridged_pairs(self):
        """(k, 2) int array of the pairs with an intact bridge."""
        pairs = [k for k, r in self._records.items() if r.state == INTACT]
        return np.array(pairs, dtype=np.int64).reshape(-1, 2)

    def pair_forces(self):
        """(id1, id2, gap, force) arrays over YADE's current real sphere-sphere
        interactions, as at the last step: force (N, >= 0) is the capillary force
        applied (0 without an intact bridge)."""
        return self.id1.copy(), self.id2.copy(), self.S.copy(), self.force.copy()

    def stats(self):
        """Counters and the current numbers of pairs, bridges and contacts."""
        return {"step": O.iter, "pairs": int(self.id1.size),
                "bridges": int(np.count_nonzero(self.pstate == INTACT)),
                "contacts": int(np.count_nonzero(self.contact)),
                "broken_remembered": sum(r.state == BROKEN for r in self._records.values()),
                "formed": self.n_formed, "preformed": self.n_preformed,
                "reformed": self.n_reformed, "ruptured": self.n_ruptured,
                "contact_events": self.n_contact_events, "erased": self.n_erased,
                "rebuilds": self.n_rebuilds, "wall_time_s": self.wall_time}

    def check(self):
        """Re-raise an exception a step kept (an exception must not unwind into YADE)."""
        if self.error is not None:
            raise self.error

    # -- coefficients -----------------------------------------------------------------------
    def _volume_of(self, a, b, r1, r2):
        if callable(self.volume):
            V = self.volume(a, b, r1, r2)
            return _check_number("volume", V, f"volume({a}, {b}, {r1}, {r2}) must be finite, "
                                 "> 0 m^3", lambda v: v > 0)
        return self.volume

    def _column(self, V, R, pair):
        """Column of the coefficient table for volume V and effective radius R."""
        key = (float(V), float(R))
        col = self._keys.get(key)
        if col is not None:
            return col
        where = f" (bodies {pair[0]} and {pair[1]})" if pair[0] is not None else ""
        if self.law == "bagheri" and not capillary.in_bagheri_domain(V, R, self.theta):
            if not self.allow_extrapolation:
                raise ParameterError("volume", f"Bagheri law outside its fit domain: V/R_eff^3 "
                                     f"= {V / R ** 3:.4g}, theta = {math.degrees(self.theta):.4g}"
                                     f" deg{where}; pass allow_extrapolation=True to run anyway",
                                     "1e-6 <= V/R_eff^3 <= 0.1 and theta <= 50 deg")
            capillary.check_bagheri_domain(V, R, self.theta)
        try:
            s_r = float(capillary.rupture_distance(V, R, self.theta, self.rupture))
            table = capillary.table(self.law, V, R, self.theta, self.gamma, s_r, self.table_points)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ExtrapolationWarning)
                _, c, f_contact, table = capillary.prepare(self.law, V, R, self.theta,
                                                           self.gamma, table)
        except ParameterError as exc:
            if where and where not in exc.problem:
                raise ParameterError(exc.param, exc.problem + where, exc.valid) from None
            raise
        col = len(self._cols)
        self._cols.append((np.asarray(c, float), float(f_contact), s_r, table))
        self._keys[key] = col
        self._tables_dirty = True      # _tables() rebuilds the arrays once, when needed
        return col

    def _tables(self):
        """(6, columns) coefficients, contact forces and S_r of every column."""
        if self._tables_dirty:
            self._ctab = np.array([c for c, *_ in self._cols]).T
            self._fctab = np.array([f for _, f, *_ in self._cols])
            self._srtab = np.array([s for _, _, s, _ in self._cols])
            self._tables_dirty = False
        return self._ctab, self._fctab, self._srtab

    # -- the pair arrays ----------------------------------------------------------------------
    def _empty(self):
        z = np.zeros(0, dtype=np.int64)
        self.id1 = self.id2 = self.s1 = self.s2 = z
        self.rsum = self.S = self.S_prev = self.force = self.limit = np.zeros(0)
        self.pstate = np.zeros(0, dtype=np.int8)
        self.col = z
        self.contact = self.formable = np.zeros(0, dtype=bool)
        self._bi = self._s1b = self._s2b = z
        self._all_intact = False
        self._n_slots = -1
        self._uniform = None

    def _scan_scene(self):
        """Detection factor and the checks of the scene, at the first step."""
        if O.periodic:
            raise ParameterError("scene", "periodic cells are not supported by "
                                 "CapillaryBridges", "an aperiodic scene")
        f_ig = f_bo = 1.0
        for e in O.engines:
            name = type(e).__name__
            if name == "InteractionLoop":
                for g in e.geomDispatcher.functors:
                    if type(g).__name__ == "Ig2_Sphere_Sphere_ScGeom":
                        f_ig = float(g.interactionDetectionFactor)
                for law in e.lawDispatcher.functors:
                    if hasattr(law, "neverErase") and not law.neverErase:
                        raise ParameterError(f"{type(law).__name__}.neverErase", "False erases "
                                             "every interaction whose spheres do not touch, "
                                             "and with it every separated bridge",
                                             "neverErase=True")
            elif "Collider" in name and hasattr(e, "boundDispatcher"):
                for b in e.boundDispatcher.functors:
                    if type(b).__name__ == "Bo1_Sphere_Aabb":
                        f_bo = float(b.aabbEnlargeFactor if b.aabbEnlargeFactor > 0 else 1.0)
        if f_bo + 1e-12 < f_ig:
            warnings.warn(f"Bo1_Sphere_Aabb.aabbEnlargeFactor = {f_bo:g} is below "
                          f"Ig2_Sphere_Sphere_ScGeom.interactionDetectionFactor = {f_ig:g}: "
                          "YADE creates interactions only within the smaller", stacklevel=2)
        self._gap_detect = min(f_ig, f_bo) - 1.0

    def _radii(self):
        """radius[id] of every body (NaN: not a sphere), read when bodies change."""
        n = len(O.bodies)
        if self._radius.size != n:
            rad = np.full(n, np.nan)
            for b in O.bodies:
                shape = b.shape
                if type(shape).__name__ == "Sphere":
                    rad[b.id] = shape.radius
            self._radius = rad
            ids = np.array([b.id for b in O.bodies], dtype=np.int64)
            self._slot_of = np.full(n, -1, dtype=np.int64)
            self._slot_of[ids] = np.arange(ids.size)
            self._id_of_slot = ids
            self._n_slots = ids.size
        return self._radius

    def _rebuild(self):
        """Pair arrays of the real sphere-sphere interactions, carrying per-pair state."""
        self.n_rebuilds += 1
        self._last_rebuild = O.iter
        rad = self._radii()
        a, b = [], []
        for inter in O.interactions:
            if inter.isReal:
                a.append(inter.id1)
                b.append(inter.id2)
        self._n_real = len(a)
        a = np.array(a, dtype=np.int64)
        b = np.array(b, dtype=np.int64)
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        keep = np.isfinite(rad[lo]) & np.isfinite(rad[hi]) if lo.size else lo.astype(bool)
        lo, hi = lo[keep], hi[keep]
        order = np.lexsort((hi, lo))
        lo, hi = lo[order], hi[order]
        old = dict(zip(zip(self.id1.tolist(), self.id2.tolist()), range(self.id1.size)))
        m = lo.size
        state = np.zeros(m, dtype=np.int8)
        col = np.zeros(m, dtype=np.int64)
        S_prev = np.full(m, np.nan)
        contact = np.zeros(m, dtype=bool)
        records = self._records
        for k, key in enumerate(zip(lo.tolist(), hi.tolist())):
            rec = records.get(key)
            if rec is not None:
                state[k] = rec.state
                col[k] = rec.col
            j = old.get(key)
            if j is not None:
                S_prev[k] = self.S_prev[j]
                contact[k] = self.contact[j]
        self.id1, self.id2 = lo, hi
        self.s1, self.s2 = self._slot_of[lo], self._slot_of[hi]
        self.rsum = rad[lo] + rad[hi]
        self.pstate, self.col, self.S_prev, self.contact = state, col, S_prev, contact
        self.S = np.zeros(m)
        self.force = np.zeros(m)
        self._refresh()

    def _refresh(self):
        """Arrays that follow from the pair states (after a rebuild or an event)."""
        intact = self.pstate == INTACT
        ctab, fctab, srtab = self._tables() if self._cols else (None, None, None)
        # the gap beyond which something happens: S_r for a bridge (rupture); for a pair
        # without one YADE's detection distance (1 + 1e-9: no erase/re-create churn at
        # YADE's own threshold), beyond which the engine erases the interaction
        self.limit = np.where(intact, srtab[self.col] if self._cols else np.inf,
                              self._gap_detect * self.rsum * (1 + 1e-9))
        self.formable = ((self.pstate == NONE) & self.form_at_contact) | (
            (self.pstate == BROKEN) & self.reform)
        bi = np.flatnonzero(intact)
        self._bi = bi
        self._all_intact = bi.size == self.id1.size
        self._s1b, self._s2b = self.s1[bi], self.s2[bi]
        cols = self.col[bi]
        if bi.size and np.all(cols == cols[0]):
            c, fc, _, table = self._cols[int(cols[0])]
            self._uniform = (tuple(c.tolist()), fc, table)
        else:
            self._uniform = None
            self._cb = ctab[:, cols] if bi.size else None
            self._fcb = fctab[cols] if bi.size else None
            self._colsb = cols

    def _compact(self, keep):
        """Drop the pairs where keep is False (after erasing their interactions)."""
        for name in ("id1", "id2", "s1", "s2", "rsum", "pstate", "col", "S_prev", "contact",
                     "S", "force"):
            setattr(self, name, getattr(self, name)[keep])
        self._refresh()

    # -- the step ---------------------------------------------------------------------------
    def step(self):
        """One engine call (PyRunner). An exception never unwinds into YADE's C++ loop
        (that aborts the process): it is kept in self.error, printed on one line and
        the run paused; check() re-raises it."""
        if self.error is not None:
            return
        if self.keep_thread_state:
            self._keeper.hold()
        t0 = time.perf_counter()
        try:
            self._step()
        except Exception as exc:  # noqa: BLE001 - kept and re-raised by check()
            self.error = exc
            print(f"error: CapillaryBridges at step {O.iter}: {type(exc).__name__}: {exc}",
                  file=sys.stderr, flush=True)
            O.pause()
        self.wall_time += time.perf_counter() - t0

    def _positions(self):
        """(X, Y, Z) of every body, indexed by slot (the body's place in O.bodies)."""
        cad = yade._utils.coordsAndDisplacements
        xs = [cad(axis)[0] for axis in (0, 1, 2)]
        n = len(xs[0])
        if n != self._n_slots:
            self._radius = np.zeros(0)     # bodies were added or erased: re-read radii
            self._n_real = -1
            self._radii()
        return [np.fromiter(x, float, n) for x in xs]

    def _step(self):
        k = O.iter
        if not self.started:
            self._scan_scene()
        P = self._positions()
        if self._n_real < 0 or (
                k - self._last_rebuild >= self.rebuild_every if self.rebuild_every
                else O.interactions.countReal() != self._n_real):
            self._rebuild()
        if not self.started:
            self.started = True
            self._start(P, k)
        if not self.id1.size:
            return
        s1, s2 = self.s1, self.s2
        X, Y, Z = P
        dx, dy, dz = X.take(s2) - X.take(s1), Y.take(s2) - Y.take(s1), Z.take(s2) - Z.take(s1)
        dist = np.sqrt(dx * dx + dy * dy + dz * dz)
        S = dist - self.rsum
        self.S = S
        contact = S <= 0.0
        changed = contact != self.contact
        if np.count_nonzero(changed):
            self._contact_events(np.flatnonzero(changed), contact, P, S, k)
        events = False
        new = self.formable & contact          # formation at contact (and re-formation)
        if np.count_nonzero(new):
            self._form(np.flatnonzero(new), P, S, k, preformed=False)
            events = True
        hit = S > self.limit                   # intact: S > S_r; no bridge: beyond detection
        if np.count_nonzero(hit):
            intact = self.pstate == INTACT
            broken = hit & intact
            if np.count_nonzero(broken):       # rupture: the first step with S > S_r
                self._rupture(np.flatnonzero(broken), P, S, k)
                events = True
            gone = hit & ~intact
            if np.count_nonzero(gone):         # YADE would keep them real forever: erase
                idx = np.flatnonzero(gone)
                erase = O.interactions.erase
                for a, b in zip(self.id1[idx].tolist(), self.id2[idx].tolist()):
                    erase(a, b)
                self.n_erased += idx.size
                self._n_real -= idx.size
                keep = ~gone
                self.contact = contact
                self._compact(keep)
                dx, dy, dz, dist, S, contact = (a[keep] for a in (dx, dy, dz, dist, S, contact))
                self.S = S
                events = False                 # _compact refreshed
        if events:
            self._refresh()
        self.contact = contact
        self.S_prev = S
        self._apply(dx, dy, dz, dist, S, contact)

    def _start(self, P, k):
        """First step: the excluded (cut) pairs and the pre-formed bridges."""
        for key in self.exclude:
            self._records.setdefault(key, _Record(BROKEN)).state = BROKEN
        if self.exclude:
            self._rebuild()
        if self.preform_gap is not None and self.id1.size:
            X, Y, Z = P
            s1, s2 = self.s1, self.s2
            S = np.sqrt((X[s2] - X[s1]) ** 2 + (Y[s2] - Y[s1]) ** 2 + (Z[s2] - Z[s1]) ** 2) \
                - self.rsum
            idx = np.flatnonzero((S < self.preform_gap) & (self.pstate == NONE))
            if idx.size:
                self._form(idx, P, S, k, preformed=True)
                self._refresh()

    def _event(self, kind, i, P, S, k, t, **extra):
        s1, s2 = self.s1[i], self.s2[i]
        X, Y, Z = P
        return BridgeEvent(kind=kind, step=k, time=t, id1=int(self.id1[i]), id2=int(self.id2[i]),
                           pos1=(float(X[s1]), float(Y[s1]), float(Z[s1])),
                           pos2=(float(X[s2]), float(Y[s2]), float(Z[s2])),
                           gap=float(S[i]), **extra)

    def _contact_events(self, idx, contact, P, S, k):
        self.n_contact_events += idx.size
        starts, ends = self._handlers["contact_start"], self._handlers["contact_end"]
        if not (starts or ends):
            return
        t = O.time
        for i in idx.tolist():
            kind, fns = ("contact_start", starts) if contact[i] else ("contact_end", ends)
            if fns:
                rec = self._records.get((int(self.id1[i]), int(self.id2[i])))
                ev = self._event(kind, i, P, S, k, t,
                                 volume=rec.volume if rec and rec.state == INTACT else None)
                for fn in fns:
                    fn(ev)

    def _form(self, idx, P, S, k, preformed):
        t = O.time
        rad = self._radius
        fns = self._handlers["formed"]
        for i in idx.tolist():
            a, b = int(self.id1[i]), int(self.id2[i])
            rec = self._records.get((a, b))
            reformed = rec is not None and rec.state == BROKEN
            if rec is None:
                rec = self._records[(a, b)] = _Record(NONE)
            if rec.volume is None:
                rec.volume = self._volume_of(a, b, float(rad[a]), float(rad[b]))
            rec.col = self._column(rec.volume, float(effective_radius(rad[a], rad[b])), (a, b))
            rec.state = INTACT
            rec.formed += 1
            self.pstate[i], self.col[i] = INTACT, rec.col
            self.n_formed += 1
            self.n_preformed += preformed
            self.n_reformed += reformed
            if fns:
                ev = self._event("formed", i, P, S, k, t, volume=rec.volume, reformed=reformed,
                                 preformed=preformed)
                for fn in fns:
                    fn(ev)

    def _rupture(self, idx, P, S, k):
        dt, now = O.dt, O.time
        fns = self._handlers["ruptured"]
        for i in idx.tolist():
            a, b = int(self.id1[i]), int(self.id2[i])
            rec = self._records[(a, b)]
            rec.state = BROKEN
            rec.ruptured += 1
            self.pstate[i] = BROKEN
            self.n_ruptured += 1
            if fns:
                s_prev, s_r = self.S_prev[i], self.limit[i]
                frac = chain_rules.crossing_fraction(s_prev, S[i], s_r)
                ev = self._event("ruptured", i, P, S, k, now - dt + frac * dt if k else now,
                                 volume=rec.volume)
                for fn in fns:
                    fn(ev)

    def _forces(self, S, contact):
        """Capillary force (N) of the intact bridges at gaps S (m); contact = S <= 0."""
        state = quiet()
        try:
            u = self._uniform
            if u is not None:
                c, fc, table = u
                touching = np.count_nonzero(contact)
                if not touching:
                    return capillary.separated_kernel(S, self.code, c, table)
                if touching == S.size:
                    return np.full(S.size, fc)
                return np.where(contact, fc, capillary.separated_kernel(
                    np.where(contact, 1.0, S), self.code, c, table))
            Sx = np.where(contact, 1.0, S)
            if self._tabulated:
                f = np.empty(S.size)
                for col in np.unique(self._colsb).tolist():
                    sel = self._colsb == col
                    c, fc, _, table = self._cols[col]
                    f[sel] = capillary.separated_kernel(Sx[sel], self.code, c, table)
            else:
                f = capillary.separated_kernel(Sx, self.code, self._cb, None)
            return np.where(contact, self._fcb, f)
        finally:
            restore(state)

    def _apply(self, dx, dy, dz, dist, S, contact):
        """Net capillary force of every body, one addF per body with a nonzero one."""
        bi = self._bi
        if not bi.size:
            self.force = np.zeros(S.size)
            return
        if self._all_intact:
            f = self._forces(S, contact)
            self.force = f
            s1, s2 = self.s1, self.s2
        else:
            f = self._forces(S.take(bi), contact.take(bi))
            self.force = np.zeros(S.size)
            self.force[bi] = f
            dx, dy, dz, dist = dx.take(bi), dy.take(bi), dz.take(bi), dist.take(bi)
            s1, s2 = self._s1b, self._s2b
        size = self._n_slots
        bc = np.bincount
        # on body 1 F n (towards body 2), on body 2 -F n; n = d/|d| (exactly +-1 on an axis)
        net = []
        for d in (dx, dy, dz):
            fa = d / dist * f
            net.append(bc(s1, fa, size) - bc(s2, fa, size))
        nx, ny, nz = net
        bodies = np.flatnonzero((nx != 0.0) | (ny != 0.0) | (nz != 0.0))
        add = O.forces.addF
        for body, a, b, c in zip(self._id_of_slot.take(bodies).tolist(), nx.take(bodies).tolist(),
                                 ny.take(bodies).tolist(), nz.take(bodies).tolist()):
            add(body, (a, b, c))
