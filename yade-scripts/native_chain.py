"""The cascade-crack chain built only from YADE's own C++ laws (no project plugin).

    yade -n -x yade-scripts/native_chain.py [options of chain.py]

What a YADE user gets without this project: n spheres joined by liquid bridges
of YADE's ViscElCapMat / Law2_ScGeom_ViscElCapPhys_Basic, ends fixed, bridge 1
cut at t = 0, run until the set of bridges can no longer change (the end
rule below); the same options, events and run directory as chain.py (engine
"yade-native"). Exit status: 0 done, 2 bad input (one line on stderr,
nothing written), 3 numerical failure (no summary).

What YADE's law does (pkg/dem/ViscoelasticCapillarPM.cpp, YADE 2023.02):

* A liquid bridge is created only when two spheres touch: the first call of
  the law with penetrationDepth >= 0 sets phys.liqBridgeCreated and the
  C++ member phys.R = 2 r1 r2 / (r1 + r2) (R for equal spheres).
* Separated (penetrationDepth < 0) with a bridge and -penetrationDepth <
  sCrit = (1 + theta/2) (V^1/3 + V^2/3 / (10 R)) (Willett 2000 eq. 15, the
  project's S_r): the capillary force CapFunct(S) is applied, nothing else.
  At S >= sCrit the law returns false and the interaction is erased (rupture).
* In contact (penetrationDepth >= 0) the capillary force is OFF: only the
  ViscEl contact acts, a linear spring-dashpot (kn, cn from tc, en), clipped
  so that it never pulls.
* A bridge re-forms whenever two spheres touch again (any pair, the cut
  bridge included). This cannot be switched off: the summary records
  reform_bridges = true, and --reform-bridges is accepted as a no-op.
* Capillary laws: --capillary willett-numeric (default here), willett-analytic,
  rabinovich -> CapillarType Willett_numeric, Willett_analytic, Rabinovich.
  bagheri and young-laplace do not exist in YADE and are refused (exit 2), as
  is any --rupture other than willett (YADE's sCrit is always eq. 15).

How the chain is set up (native_chain.build_scene):

* Spheres at parameters.initial_positions (the same exact-equilibrium 24-bit
  spacing as chain.py), x the only free DOF, state.mass = derived.mass,
  gravity off, NewtonIntegrator(damping=0), dt = derived.dt.
* Initial bridges. All n - 1 bridges must exist at t = 0 although the
  spheres are separated by S0 > 0, but YADE only creates a bridge at
  contact, and the radius the law uses, phys.R, is a plain C++ member that
  Python cannot set (ViscElCapPhys exposes liqBridgeCreated, sCrit, ... but
  not R; setting liqBridgeCreated alone would leave R uninitialised). So the
  bridges are made the way YADE makes them: the spheres are first put at a
  spacing 2R - 1e-9 m (touching, overlap 1e-9 m), the interactions created
  with utils.createInteraction, and the InteractionLoop called once (no time
  step, O.iter stays 0): the law itself sets liqBridgeCreated, R and sCrit.
  Then the spheres are moved to their equilibrium positions and the
  velocities zeroed; the setup pass's contact forces are discarded (the
  force container is synced first: ForceContainer.reset() does not clear the
  per-thread buffers the law wrote into, and without the sync they came back
  at step 0 as a ~1e-19 N imbalance). The interactions stay real at any distance: a real
  interaction is never dropped by InsertionSortCollider (it only erases
  non-real ones) nor by Ig2_Sphere_Sphere_ScGeom (it skips its distance test
  for real interactions), only by the law at sCrit, so no aabbEnlargeFactor /
  interactionDetectionFactor is needed (with a factor > 1, every separated
  pair without a bridge would get an interaction that the law erases again at
  each step). Bridge 1 is then cut with O.interactions.erase(0, 1).
* Checked at t = 0 (step 0, after YADE's own force computation): the net
  force on every interior sphere but sphere 2 is exactly 0.0 and every bridge
  force equals capillary.force(S0) (the project's copy of YADE's formula);
  summary["native"] reports both. tests/yade_checks/native_t0.py checks the
  uncut chain.
* Contact: linear spring-dashpot from tc and en (YADE cannot do the project's
  viscoelastic Hertz contact in this law). tc = derived.t_contact, the
  elastic Hertz contact time at the reference impact speed v_ref (one
  bridge's work turned into kinetic energy), and en =
  hertz.restitution(A, v_ref), the restitution of the project's Hertz contact
  at v_ref, so one impact at v_ref lasts as long and dissipates as much as in
  the project's model. A linear dashpot gives the same en at every speed,
  Hertz-Brilliantov a speed-dependent one (e.g. 0.32 at v_ref = 8.9 m/s,
  0.44 at 1 m/s for the defaults). kn and cn are YADE's (Pournin 2001) for
  the two-sphere reduced mass m/2; et = 1 and frictionAngle = 0 are
  irrelevant in 1D. Against a fixed end sphere the effective mass is m, so
  that contact lasts sqrt(2) tc and is less damped (YADE computes kn, cn from
  m/2 for every pair).

What the monitor (NativeMonitor, a PyRunner after the InteractionLoop, every
step) records, with the time semantics of chain.py (forces and events of step
k at x(t_k), t_k = k dt): a bridge exists while YADE's interaction is real;
rupture when it disappears (time interpolated to sCrit within the step),
reform when one appears; the front for every eps from the capillary force
YADE applied (|phys.normalForce| while separated, 0 in contact or without a
bridge; two-sided or paper-literal, as chain.py); contact_start/contact_end;
snapshots every --snapshot-every steps.

End rule, and why. Two things of YADE's law decide it. (1) No capillary
attraction in contact: a collapsed pair does not stick, it bounces in a
V-shaped well (F_c(0+) pulls on one side, the spring pushes on the other). In
continuous time the bounces die out geometrically (en per impact); with a
finite step the force switch at S = 0 sustains a micro-chatter for ever
(speeds ~ F_c dt / m_eff ~ 1e-2 m/s; measured for n = 3: |v| <= 8e-3 m/s,
-2e-11 m <= S <= 2e-13 m, period ~ tc), so "every bridge in contact" (SPEC
section 7) holds only at isolated steps. (2) Bridges re-form at every
contact: fragments that drift into each other merge. Every free fragment (one
attached to neither fixed end) keeps its drift until it touches a neighbour,
so the pattern of fragments at the moment the cascade stops is not final: the
chain re-assembles, from the fixed ends inwards. Hence a run stops when the
bridge set can no longer change:

  (i) no rupture is possible: E = kinetic energy + sum over existing bridges
      of U(S) + spring energy of the contacts, U(S) = integral of the
      capillary force from 0 to S. E never grows (a rupture removes
      U(sCrit) = W, a bridge forms at U(0) = 0, contacts only dissipate) and a
      rupture needs one bridge at U = W, so E < W means no more rupture.
      Required: E < W / 2 (the margin covers the leapfrog energy error and the
      half-step velocities);
  (ii) no re-formation is possible: no free fragment is left, and either the
      chain is one fragment or the fragment anchored at sphere 1 cannot reach
      the one anchored at sphere n: with energy E no bridge can be longer than
      S_E, U(S_E) = E, so sphere k (the last of the left fragment) stays left
      of x_1 + (k - 1)(2R + S_E) and sphere k + 1 right of
      x_n - (n - k - 1)(2R + S_E); they cannot touch if these are more than
      2R apart.

Then ended_by is "settled"; else the run ends at --t-max (ended_by
"time_limit", with a note). summary["native"] reports when (i) first held and
how many fragments there were then (the cascade's own outcome, before the
merging), and the first time all existing bridges were in contact at once.
"""
import dataclasses
import inspect
import math
import os
import sys
import time
from pathlib import Path

# YADE exec()s this file in its own globals, where __file__ is YADE's launcher
ROOT = Path(inspect.currentframe().f_code.co_filename).resolve().parents[1]
for sub in ("contact-laws", "postprocess", "yade-scripts"):
    if str(ROOT / sub) not in sys.path:
        sys.path.insert(0, str(ROOT / sub))

import numpy as np  # noqa: E402
import yade  # noqa: E402
import yade._utils  # noqa: E402
import yade.config  # noqa: E402
import yade.runtime  # noqa: E402
from yade import utils  # noqa: E402
from yade.wrapper import (Bo1_Sphere_Aabb, ForceResetter, Ig2_Sphere_Sphere_ScGeom,  # noqa: E402
                          InsertionSortCollider, InteractionLoop,
                          Ip2_ViscElCapMat_ViscElCapMat_ViscElCapPhys,
                          Law2_ScGeom_ViscElCapPhys_Basic, NewtonIntegrator, PyRunner,
                          ViscElCapMat, VTKRecorder)

import capillary  # noqa: E402
import fragments  # noqa: E402
import hertz  # noqa: E402
import parameters  # noqa: E402
import runio  # noqa: E402
import summary as outcome  # noqa: E402
import chain  # noqa: E402
from errors import NumericalError, ParameterError  # noqa: E402

O = yade.Omega()
ENGINE = "yade-native"
PROG = "yade -n -x yade-scripts/native_chain.py"
DESCRIPTION = ("The cascade-crack chain with YADE's own ViscElCapMat liquid bridges "
               "(Law2_ScGeom_ViscElCapPhys_Basic), for comparison with chain.py. "
               "Options as chain.py; --capillary: willett-numeric (default), "
               "willett-analytic, rabinovich.")
# project law name -> YADE's ViscElCapMat.CapillarType
YADE_LAWS = {"willett-numeric": "Willett_numeric", "willett-analytic": "Willett_analytic",
             "rabinovich": "Rabinovich"}
DEFAULT_LAW = "willett-numeric"
TOUCH_OVERLAP = 1e-9     # m, overlap at which the initial bridges are created
ENERGY_MARGIN = 0.5      # stop once E < ENERGY_MARGIN * W
U_POINTS = 20001         # grid of the capillary potential U(S) on [0, sCrit]


# --- input ----------------------------------------------------------------------------------

def _user_gave_capillary(argv, environ):
    """True if the command line or the $YADE_BATCH row sets the capillary law."""
    if any(str(a).startswith("--cap") for a in argv):  # argparse accepts prefixes
        return True
    if environ.get("YADE_BATCH"):
        row = parameters.table_row(environ["YADE_BATCH"])
        return any(k.strip().lstrip("-").replace("-", "_") == "capillary" for k in row)
    return False


def parse(argv, environ=os.environ):
    """(ChainParams, OutputOptions) for a native run; ParameterError for bad input.

    As chain.py, but the capillary law defaults to willett-numeric, only the
    laws YADE has are accepted, the rupture distance must be willett, and
    reform_bridges is always true (YADE re-forms bridges at every contact).
    """
    argv = list(argv)
    if not _user_gave_capillary(argv, environ):
        argv = ["--capillary", DEFAULT_LAW] + argv
    params, output = parameters.parse_args(argv, PROG, DESCRIPTION, environ)
    if params.capillary not in YADE_LAWS:
        raise ParameterError("--capillary", f"{params.capillary} is not available in YADE's "
                             "ViscElCapMat", ", ".join(YADE_LAWS))
    if params.rupture != "willett":
        raise ParameterError("--rupture", f"{params.rupture}: YADE's ViscElCapPhys.sCrit is "
                             "always Willett 2000 eq. 15", "willett")
    return dataclasses.replace(params, reform_bridges=True), output


@dataclasses.dataclass(frozen=True)
class Contact:
    """The linear spring-dashpot of ViscElCapMat and why these values."""
    tc: float   # s, contact duration given to YADE
    en: float   # normal restitution given to YADE
    v_ref: float


def contact_parameters(params, derived):
    """tc: Hertz contact time at v_ref; en: restitution of the project's Hertz contact at v_ref."""
    en = float(hertz.restitution(params.dissipation, derived.v_ref, derived.rho, derived.m_eff))
    return Contact(tc=float(derived.t_contact), en=min(en, 1.0), v_ref=float(derived.v_ref))


def capillary_potential(params, derived, s_max, points=U_POINTS):
    """(grid, U): U(S) = integral of the capillary force from 0 to S (J), S in [0, s_max]."""
    grid = np.linspace(0.0, s_max, points)
    f = capillary.force(grid, params.capillary, params.volume, params.radius, derived.theta,
                        params.gamma)
    U = np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(grid))])
    return grid, U


# --- the scene ------------------------------------------------------------------------------

def build_scene(params, derived, x0, contact, cut=(0,), vtk_every=0, vtk_prefix=None):
    """Reset YADE and build the native chain with all bridges but `cut` (0-based) at t = 0.

    Returns the InteractionLoop. The bridges are created by YADE's law at a
    touching configuration, then the spheres moved to x0 (module docstring).
    """
    O.reset()
    mat = O.materials.append(ViscElCapMat(
        density=params.density, Capillar=True, CapillarType=YADE_LAWS[params.capillary],
        Vb=params.volume, gamma=params.gamma, theta=params.theta_deg,
        tc=contact.tc, en=contact.en, et=1.0, frictionAngle=0.0))
    n, R = params.n, params.radius
    last = n - 1
    touch = 2.0 * R - TOUCH_OVERLAP
    for i in range(n):
        body = utils.sphere((i * touch, 0.0, 0.0), R, material=mat, fixed=i in (0, last))
        body.state.blockedDOFs = "xyzXYZ" if i in (0, last) else "yzXYZ"
        body.state.mass = derived.mass  # before the interactions: YADE's kn, cn use it
        O.bodies.append(body)
    loop = InteractionLoop([Ig2_Sphere_Sphere_ScGeom()],
                           [Ip2_ViscElCapMat_ViscElCapMat_ViscElCapPhys()],
                           [Law2_ScGeom_ViscElCapPhys_Basic(label="capLaw")], label="interactions")
    O.dt = derived.dt
    engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb()]), loop,
               PyRunner(command=chain.ENGINE_SLOT + ".step()", iterPeriod=1, initRun=True,
                        label="monitor"),
               NewtonIntegrator(damping=0.0, gravity=(0, 0, 0))]
    if vtk_every:
        engines.append(VTKRecorder(iterPeriod=vtk_every, fileName=str(vtk_prefix),
                                   recorders=["spheres", "velocity"]))
    O.engines = engines  # createInteraction takes its functors from O.engines
    for i in range(n - 1):
        utils.createInteraction(i, i + 1)
    loop()  # one pass of YADE's law at contact: liqBridgeCreated, R, sCrit (no time step)
    for i in range(n - 1):
        I = O.interactions[i, i + 1]
        if not (I.isReal and I.phys.liqBridgeCreated):
            raise NumericalError(f"YADE did not create bridge {i + 1} at contact")
        I.phys.shearForce = (0.0, 0.0, 0.0)
    for i, x in enumerate(x0):
        st = O.bodies[i].state
        st.pos = (float(x), 0.0, 0.0)
        st.vel = (0.0, 0.0, 0.0)
    # Discard the setup pass's contact forces. ForceContainer.reset() clears only the summed
    # forces, not the per-thread buffers the law wrote into (sync() empties those), so sync
    # first: without it the setup forces would reappear at the first sync of step 0.
    O.forces.f(0, True)
    O.forces.reset()
    for b in cut:
        O.interactions.erase(b, b + 1)
    return loop


# --- the monitor ----------------------------------------------------------------------------

class NativeMonitor:
    """Reads YADE's bridges every step: events, front, t = 0 checks, end rule."""

    def __init__(self, params, derived, contact, writer=None, snapshot_every=200,
                 on_finish=None, cut=(0,)):
        self.p, self.d, self.c = params, derived, contact
        self.writer, self.on_finish = writer, on_finish
        n = params.n
        self.n = n
        self.states = [O.bodies[i].state for i in range(n)]
        self.free = np.ones(n, dtype=bool)
        self.free[[0, n - 1]] = False
        self.cut = tuple(cut)
        self.eps = np.asarray(params.front_eps, dtype=float)
        self._eps_column = self.eps[:, None]
        self.reached = np.zeros((self.eps.size, n - 1), dtype=bool)
        self.front_t = np.full((self.eps.size, n - 1), np.nan)
        self.rupture_t = np.full(n - 1, np.nan)
        self.two_sided = params.front_criterion == "two-sided"
        self.two_r = 2.0 * params.radius
        self.overlap_limit = parameters.OVERLAP_LIMIT * params.radius
        self.snapshot_every = snapshot_every
        self.exists = None
        self.contact = np.zeros(n - 1, dtype=bool)
        self.S_prev = None
        self.F0 = None
        self.n_reformed = self.n_ruptures = self.n_contact_events = 0
        self.done, self.error, self.ended_by, self.exception = False, None, None, None
        self.steps = 0
        self.started = None
        self.t0 = {}
        self.sCrit = self.kn = self.cn = None
        self.grid = self.U = None
        self.W = None
        self.energy = math.nan
        self.energy_max = 0.0
        self.t_all_contact = None
        self.t_no_rupture = None
        self.fragments_no_rupture = None
        self._front_done = False
        self.failed = False

    def _event(self, k, t, kind, bridges, x, eps=None):
        if self.writer is not None:
            for b in np.atleast_1d(bridges):
                self.writer.event(k, t, kind, int(b) + 1, eps, x[b], x[b + 1])

    def _stop(self, k, reason):
        self.done, self.ended_by, self.steps = True, reason, k
        O.pause()

    def velocities(self):
        return np.array([s.vel[0] for s in self.states])

    def read_bridges(self):
        """(exists, capillary force, kn, cn) per bridge from YADE's real interactions."""
        m = self.n - 1
        exists = np.zeros(m, dtype=bool)
        fcap = np.zeros(m)
        for I in O.interactions:
            if not I.isReal:
                continue
            a, b = I.id1, I.id2
            if a > b:
                a, b = b, a
            if b != a + 1:
                continue  # in 1D only neighbours touch
            phys = I.phys
            if not phys.liqBridgeCreated:
                continue
            exists[a] = True
            if I.geom.penetrationDepth < 0:  # separated: YADE applies the capillary force
                fcap[a] = abs(phys.normalForce[0])
        return exists, fcap

    @staticmethod
    def has_bridge(b):
        """True if YADE has the liquid bridge b (0-based: spheres b, b + 1)."""
        if not O.interactions.has(b, b + 1, True):
            return False
        return bool(O.interactions[b, b + 1].phys.liqBridgeCreated)

    def update_bridges(self, S):
        """Which bridges exist, asking YADE only where one can have changed.

        YADE erases a bridge only at S >= sCrit and creates one only at S <= 0
        (-penetrationDepth is S exactly for spheres on the x axis); the guard
        asks a little earlier, and YADE's answer decides.
        """
        exists = self.exists.copy()
        for b in ((exists & (S >= self.sCrit_guard)) | (~exists & (S <= 0))).nonzero()[0]:
            exists[b] = self.has_bridge(int(b))
        return exists

    def step(self):
        """One PyRunner call; an exception must not unwind into YADE's C++ loop."""
        if self.done:
            return
        try:
            self._step()
        except Exception as exc:  # re-raised by result()
            self.exception = exc
            self._stop(O.iter, "error")
        if self.done and self.on_finish is not None:
            self.on_finish(self)

    def _first_step(self, x, S, exists, fcap):
        self.started = time.perf_counter()
        I = next(I for I in O.interactions if I.isReal)
        self.sCrit, self.kn, self.cn = float(I.phys.sCrit), float(I.phys.kn), float(I.phys.cn)
        self.sCrit_guard = self.sCrit * (1.0 - 1e-9)
        self.grid, self.U = capillary_potential(self.p, self.d, self.sCrit)
        self.W = float(self.U[-1])
        self._event(0, 0.0, "cut", np.array(self.cut, dtype=int), x)
        # t = 0 checks: YADE's forces at the exact-equilibrium positions
        f = np.array([O.forces.f(i, True)[0] for i in range(self.n)])
        interior = np.ones(self.n, dtype=bool)
        interior[[0, self.n - 1]] = False
        for b in self.cut:  # spheres next to a cut feel it
            interior[[b, b + 1]] = False
        expected = capillary.force(S, self.p.capillary, self.p.volume, self.p.radius,
                                   self.d.theta, self.p.gamma)
        rel = np.abs(fcap[exists] / expected[exists] - 1.0)
        self.t0 = {"max_abs_interior_net_force_N": float(np.max(np.abs(f[interior]), initial=0.0)),
                   "bridge_force_N": float(fcap[exists][0]) if exists.any() else None,
                   "bridge_force_expected_N": float(expected[exists][0]) if exists.any() else None,
                   "max_rel_bridge_force_error": float(np.max(rel, initial=0.0)),
                   "n_bridges": int(exists.sum())}
        self.F0 = np.where(exists, fcap, expected)  # a cut bridge: the force it would have had
        self.exists = exists.copy()
        self.S_prev = S.copy()

    def mechanical_energy(self, S, exists, v):
        """Kinetic + capillary potential of the existing bridges + spring energy (J)."""
        kinetic = 0.5 * self.d.mass * float(np.dot(v[self.free], v[self.free]))
        sep = exists & (S > 0)
        potential = float(np.interp(S[sep], self.grid, self.U).sum()) if sep.any() else 0.0
        xi = -S[S < 0]
        spring = 0.5 * self.kn * float(np.dot(xi, xi))
        return kinetic + potential + spring

    def _step(self):
        k = O.iter
        dt = self.d.dt
        t = k * dt
        x = np.array(yade._utils.coordsAndDisplacements(0)[0])
        S = x[1:] - x[:-1] - self.two_r
        if not np.all(np.isfinite(S)) or -S.min() > self.overlap_limit:
            finite = bool(np.all(np.isfinite(S)))
            self.error = parameters.guard_message(k, t, dt, -S.min() if finite else None)
            self._stop(k, "error")
            return
        if k == 0 or not self._front_done:  # the front needs every force YADE applies
            exists, fcap = self.read_bridges()
        else:
            exists, fcap = self.update_bridges(S), None
        if k == 0:
            self._first_step(x, S, exists, fcap)
        # ruptures (YADE erased the interaction at S >= sCrit) and re-formed bridges
        gone = self.exists & ~exists
        for b in gone.nonzero()[0]:
            dS = S[b] - self.S_prev[b]
            frac = (self.sCrit - self.S_prev[b]) / dS if dS > 0 else 1.0
            tr = (k - 1 + min(max(frac, 0.0), 1.0)) * dt
            if not math.isfinite(self.rupture_t[b]):
                self.rupture_t[b] = tr
            self.n_ruptures += 1
            self._event(k, tr, "rupture", b, x)
        new = exists & ~self.exists
        if k and new.any():
            self.n_reformed += int(new.sum())
            self._event(k, t, "reform", new.nonzero()[0], x)
        self.exists = exists

        # front: first time the capillary force YADE applies differs from its initial value
        if not self._front_done:
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = fcap / self.F0
            dev = np.abs(ratio - 1.0) if self.two_sided else np.abs(ratio) - 1.0
            newly = (dev > self._eps_column) & ~self.reached
            if newly.any():
                for e in range(self.eps.size):
                    row = newly[e]
                    if row.any():
                        self.reached[e] |= row
                        self.front_t[e, row] = t
                        self._event(k, t, "front", row.nonzero()[0], x, self.eps[e])
                self._front_done = bool(self.reached[-1].all())

        contact = S <= 0
        changed = contact != self.contact
        if changed.any():
            for b in changed.nonzero()[0]:
                self._event(k, t, "contact_start" if contact[b] else "contact_end", b, x)
            self.n_contact_events += int(changed.sum())
            self.contact = contact
        self.S_prev = S

        v = None
        if self.writer is not None and k % self.snapshot_every == 0:
            v = self.velocities()
            self.writer.snapshot(k, t, x, v)
        if v is None:
            v = self.velocities()
        self.energy = self.mechanical_energy(S, exists, v)
        self.energy_max = max(self.energy_max, self.energy)
        if self.t_all_contact is None and not np.any(S[exists] > 0):
            self.t_all_contact = t
        settled = False
        if self.energy < ENERGY_MARGIN * self.W:
            if self.t_no_rupture is None:
                self.t_no_rupture = t
                self.fragments_no_rupture = fragments.fragment_lengths(exists)
            settled = not self.can_reform(x, exists)
        if settled or t >= self.p.t_max:
            self.final_x, self.final_v = x, v
            if self.writer is not None and k % self.snapshot_every:
                self.writer.snapshot(k, t, x, v)
            self._stop(k, "settled" if settled else "time_limit")

    def can_reform(self, x, exists):
        """False if no bridge can form again with the energy E (end rule (ii))."""
        ids = fragments.fragment_ids(exists)
        if ids[0] == ids[-1]:
            return False  # one fragment
        if ids[-1] - ids[0] > 1:
            return True   # a free fragment drifts until it touches a neighbour
        a = int(np.count_nonzero(ids == ids[0])) - 1  # last sphere of the left fragment
        S_E = float(np.interp(self.energy, self.U, self.grid))  # U is increasing
        step = self.two_r + S_E
        reach_left = x[0] + a * step
        reach_right = x[-1] - (self.n - a - 2) * step
        return reach_right - reach_left <= self.two_r

    def result(self):
        """RunResult of a finished run (NumericalError if it stopped on a guard)."""
        if self.exception is not None:
            raise self.exception
        if self.error:
            raise NumericalError(self.error)
        return outcome.RunResult(steps=self.steps, t_end=self.steps * self.d.dt,
                                 ended_by=self.ended_by, intact=self.exists.copy(),
                                 x=self.final_x, v=self.final_v, rupture_t=self.rupture_t,
                                 front_t=self.front_t, n_reformed=self.n_reformed,
                                 wall_time_s=time.perf_counter() - self.started)

    def native_info(self):
        """The summary["native"] block: the setup and what YADE did."""
        c = self.c
        return {
            "law": "Law2_ScGeom_ViscElCapPhys_Basic",
            "capillar_type": YADE_LAWS[self.p.capillary],
            "tc": c.tc, "en": c.en, "v_ref_for_tc_en": c.v_ref, "et": 1.0,
            "kn": self.kn, "cn": self.cn, "sCrit": self.sCrit,
            "sCrit_minus_S_r": self.sCrit - self.d.S_r,
            "initial_bridges": f"created by YADE's law at overlap {TOUCH_OVERLAP:g} m, "
                               "then spheres moved to the equilibrium positions",
            "t0_check": self.t0,
            "end_rule": f"settled: kinetic + capillary potential + spring energy E < "
                        f"{ENERGY_MARGIN:g} W (W = work to break one bridge: no rupture "
                        "possible) and no free fragment left nor reachable gap (no "
                        "re-formation possible)",
            "t_no_rupture_possible": self.t_no_rupture,
            "fragment_lengths_when_no_rupture_possible": self.fragments_no_rupture,
            "rupture_work_W": self.W,
            "energy_end": self.energy, "energy_max": self.energy_max,
            "t_all_bridges_in_contact_first": self.t_all_contact,
            "n_ruptures_total": self.n_ruptures,
            "n_contact_events": self.n_contact_events,
        }


# --- output ---------------------------------------------------------------------------------

def native_notes(params, monitor):
    c = monitor.c
    notes = [
        "YADE-native chain: ViscElCapMat + Law2_ScGeom_ViscElCapPhys_Basic "
        f"(CapillarType {YADE_LAWS[params.capillary]}), no project plugin; the capillary force "
        "acts only while separated (off in contact), bridges re-form whenever two spheres touch "
        "(YADE's behaviour, not an option), the cut bridge included",
        f"contact: YADE's linear spring-dashpot, tc = {c.tc:.4g} s (Hertz contact time at "
        f"v_ref = {c.v_ref:.3g} m/s), en = {c.en:.4f} (restitution of the project's Hertz "
        f"contact at v_ref), kn = {monitor.kn:.4g} N/m, cn = {monitor.cn:.4g} N s/m; not the "
        "project's viscoelastic Hertz contact",
        "initial bridges created by YADE's law at contact (overlap "
        f"{TOUCH_OVERLAP:g} m), spheres then moved to the exact-equilibrium positions; t = 0: "
        f"max interior net force {monitor.t0.get('max_abs_interior_net_force_N')!r} N, bridge "
        f"force rel. error {monitor.t0.get('max_rel_bridge_force_error')!r}",
        "end rule (ended_by settled): the bridge set cannot change any more: kinetic + "
        f"capillary + spring energy < {ENERGY_MARGIN:g} x the work W = {monitor.W:.4g} J needed "
        "to break one bridge (no rupture possible), no free fragment left and the two anchored "
        "fragments out of reach (no re-formation possible); SPEC's all-in-contact rule does not "
        "apply to YADE's law (collapsed pairs rebound and chatter, drifting fragments merge)",
    ]
    if monitor.t_no_rupture is not None:
        later = monitor.fragments_no_rupture != fragments.fragment_lengths(monitor.exists)
        notes.append(f"no rupture possible from t = {monitor.t_no_rupture:.4g} s; fragments then: "
                     + " ".join(map(str, monitor.fragments_no_rupture))
                     + (", merged later as bridges re-formed" if later else ""))
    if monitor.n_reformed:
        notes.append(f"{monitor.n_reformed} bridges re-formed and {monitor.n_ruptures} ruptures "
                     "in all: fragments and broken fraction are those of the final state")
    return notes


def finalize(writer, params, derived, monitor, versions, picture=False):
    """summary.finalize with the native notes and block; returns the summary dict."""
    return outcome.finalize(writer, params, derived, ENGINE, monitor.result(), versions, picture,
                            notes=native_notes(params, monitor),
                            extra={"native": monitor.native_info()})


def main(argv):
    try:
        params, output = parse(argv)
        derived = parameters.derive(params)
        out = Path(output.out) if output.out else outcome.default_out(params, ENGINE)
        parameters.check_writable(out)
        contact = contact_parameters(params, derived)
    except ParameterError as exc:
        parameters.fail(exc)
        return 2
    print(f"time step dt = {derived.dt:.6g} s, effective alpha = {derived.alpha:.9g}, "
          f"YADE CapillarType {YADE_LAWS[params.capillary]}, tc = {contact.tc:.6g} s, "
          f"en = {contact.en:.6g}", flush=True)
    writer = runio.RunWriter(out)
    build_scene(params, derived, parameters.initial_positions(params, derived), contact,
                vtk_every=output.vtk_every,
                vtk_prefix=writer.vtk_dir / "chain-" if output.vtk_every else None)
    versions = runio.versions(yade=yade.config.version)
    finish = chain.finisher(writer, out, lambda monitor: finalize(
        writer, params, derived, monitor, versions, output.picture))
    monitor = NativeMonitor(params, derived, contact, writer, snapshot_every=output.snapshot_every)
    return chain.run_to_end(monitor, writer, finish)


if __name__ == "__main__":
    status = main(sys.argv[1:])
    if status is not None:
        sys.exit(status)
