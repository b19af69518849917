"""The cascade-crack chain built only from YADE's own C++ laws (no project plugin).

    yade -n -x yade-scripts/native_chain.py [options of chain.py]

What a YADE user gets without this project: n spheres joined by liquid bridges
of YADE's ViscElCapMat / Law2_ScGeom_ViscElCapPhys_Basic, ends fixed, bridge 1
cut at t = 0, run until the set of bridges can no longer change ("settled");
the same options, events and run directory as chain.py (engine
"yade-native"). What YADE's law does, how the bridges are made at t = 0 and
why the end rule is what it is: docs/native-chain.md. Exit status as chain.py.
"""
import dataclasses
import inspect
import math
import os
import sys
import time
from pathlib import Path

# YADE exec()s this file in its own globals, where __file__ is YADE's launcher
HERE = Path(inspect.currentframe().f_code.co_filename).resolve().parent
sys.path.insert(0, str(HERE.parent))  # bootstrap: layout.py
import layout  # noqa: E402,F401  (puts the project's folders on sys.path)

import numpy as np  # noqa: E402
import yade  # noqa: E402
import yade.config  # noqa: E402
from yade import utils  # noqa: E402
from yade.wrapper import (Bo1_Sphere_Aabb, Ig2_Sphere_Sphere_ScGeom,  # noqa: E402
                          InsertionSortCollider, InteractionLoop,
                          Ip2_ViscElCapMat_ViscElCapMat_ViscElCapPhys,
                          Law2_ScGeom_ViscElCapPhys_Basic, ViscElCapMat)

import capillary  # noqa: E402
from model import chain_rules, command, engines, fragments  # noqa: E402
import hertz  # noqa: E402
from model import options, outcome, parameters, provenance, rundir  # noqa: E402
import scene  # noqa: E402
from errors import NumericalError  # noqa: E402
from monitor import ChainMonitor  # noqa: E402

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
TOUCH_OVERLAP = 1e-9     # m, overlap at which the initial bridges are created
ENERGY_MARGIN = 0.5      # stop once E < ENERGY_MARGIN * W
U_POINTS = 20001         # grid of the capillary potential U(S) on [0, sCrit]


# --- input ----------------------------------------------------------------------------------

def parse(argv, environ=os.environ):
    """(ChainParams, OutputOptions) of a native command line; ParameterError for bad
    input. The constraints (YADE's laws, Willett's rupture distance, bridges that
    re-form, its own end rule) are the engine record's (model/engines.py)."""
    params, output, _ = options.parse_args(argv, PROG, DESCRIPTION, environ,
                                           family=[engines.engine(ENGINE)])
    return params, output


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
    touching configuration, then the spheres moved to x0 (docs/native-chain.md).
    """
    O.reset()
    mat = O.materials.append(ViscElCapMat(
        density=params.density, Capillar=True, CapillarType=YADE_LAWS[params.capillary],
        Vb=params.volume, gamma=params.gamma, theta=params.theta_deg,
        tc=contact.tc, en=contact.en, et=1.0, frictionAngle=0.0))
    n = params.n
    touch = 2.0 * params.radius - TOUCH_OVERLAP
    # the masses are set before the interactions: YADE's kn, cn use them
    scene.add_spheres(params, derived, [i * touch for i in range(n)], mat)
    loop = InteractionLoop([Ig2_Sphere_Sphere_ScGeom()],
                           [Ip2_ViscElCapMat_ViscElCapMat_ViscElCapPhys()],
                           [Law2_ScGeom_ViscElCapPhys_Basic(label="capLaw")], label="interactions")
    # createInteraction takes its functors from O.engines
    scene.set_engines(derived, [InsertionSortCollider([Bo1_Sphere_Aabb()]), loop],
                      vtk_every=vtk_every, vtk_prefix=vtk_prefix)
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

class NativeMonitor(ChainMonitor):
    """Reads YADE's bridges every step: events, front, t = 0 checks, end rule."""

    def __init__(self, params, derived, contact, writer=None, snapshot_every=200,
                 on_finish=None, cut=(0,)):
        super().__init__(params, derived, writer, snapshot_every, on_finish, cut)
        self.contact_law = contact
        n = params.n
        self.free = np.ones(n, dtype=bool)
        self.free[[0, n - 1]] = False
        self.exists = None
        self.n_ruptures = self.n_contact_events = 0
        self.t0 = {}
        self.sCrit = self.kn = self.cn = None
        self.grid = self.U = None
        self.W = None
        self.energy = math.nan
        self.energy_max = 0.0
        self.t_all_contact = None
        self.t_no_rupture = None
        self.fragments_no_rupture = None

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

    def _first_step(self, x, S, exists, fcap):
        self.started = time.perf_counter()
        I = next(I for I in O.interactions if I.isReal)
        self.sCrit, self.kn, self.cn = float(I.phys.sCrit), float(I.phys.kn), float(I.phys.cn)
        self.sCrit_guard = self.sCrit * (1.0 - 1e-9)
        self.grid, self.U = capillary_potential(self.params, self.derived, self.sCrit)
        self.W = float(self.U[-1])
        self.event(0, 0.0, "cut", np.array(self.cut, dtype=int), x)
        # t = 0 checks: YADE's forces at the exact-equilibrium positions
        f = np.array([O.forces.f(i, True)[0] for i in range(self.n)])
        interior = np.ones(self.n, dtype=bool)
        interior[[0, self.n - 1]] = False
        for b in self.cut:  # spheres next to a cut feel it
            interior[[b, b + 1]] = False
        expected = capillary.force(S, self.params.capillary, self.params.volume, self.params.radius,
                                   self.derived.theta, self.params.gamma)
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
        kinetic = 0.5 * self.derived.mass * float(np.dot(v[self.free], v[self.free]))
        sep = exists & (S > 0)
        potential = float(np.interp(S[sep], self.grid, self.U).sum()) if sep.any() else 0.0
        xi = -S[S < 0]
        spring = 0.5 * self.kn * float(np.dot(xi, xi))
        return kinetic + potential + spring

    def _step(self):
        state = self.gaps_now()
        if state is None:
            return
        k, t, x, S = state
        if k == 0 or not self._front_done:  # the front needs every force YADE applies
            exists, fcap = self.read_bridges()
        else:
            exists, fcap = self.update_bridges(S), None
        if k == 0:
            self._first_step(x, S, exists, fcap)
        # ruptures (YADE erased the interaction at S >= sCrit) and re-formed bridges
        gone = self.exists & ~exists
        for b in gone.nonzero()[0]:
            tr = chain_rules.rupture_time(k, self.derived.dt, self.S_prev[b], S[b], self.sCrit)
            if not math.isfinite(self.rupture_t[b]):
                self.rupture_t[b] = tr
            self.n_ruptures += 1
            self.event(k, tr, "rupture", b, x)
        new = exists & ~self.exists
        if k and new.any():
            self.n_reformed += int(new.sum())
            self.event(k, t, "reform", new.nonzero()[0], x)
        self.exists = exists

        # front: first time the capillary force YADE applies differs from its initial value
        self.front(k, t, fcap, x)

        contact = S <= 0
        changed = contact != self.contact
        if changed.any():
            for b in changed.nonzero()[0]:
                self.event(k, t, "contact_start" if contact[b] else "contact_end", b, x)
            self.n_contact_events += int(changed.sum())
            self.contact = contact
        self.S_prev = S

        v = self.snapshot(k, t, x)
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
        if settled or t >= self.params.t_max:
            self.end(k, t, x, "settled" if settled else "time_limit", v)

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
        return super().result(self.exists)

    def native_info(self):
        """The summary["native"] block: the setup and what YADE did."""
        c = self.contact_law
        return {
            "law": "Law2_ScGeom_ViscElCapPhys_Basic",
            "capillar_type": YADE_LAWS[self.params.capillary],
            "tc": c.tc, "en": c.en, "v_ref_for_tc_en": c.v_ref, "et": 1.0,
            "kn": self.kn, "cn": self.cn, "sCrit": self.sCrit,
            "sCrit_minus_S_r": self.sCrit - self.derived.S_r,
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
    c = monitor.contact_law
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


def start(params, derived, output, out, contact):
    """Build the native scene, attach the monitor and run it; the exit status."""
    print(command.header(derived, f"YADE CapillarType {YADE_LAWS[params.capillary]}, "
                                  f"tc = {contact.tc:.6g} s, en = {contact.en:.6g}"), flush=True)
    writer = rundir.RunWriter(out, output.snapshot_format)
    build_scene(params, derived, parameters.initial_positions(params, derived), contact,
                vtk_every=output.vtk_every,
                vtk_prefix=writer.vtk_dir / "chain-" if output.vtk_every else None)
    versions = provenance.versions(yade=yade.config.version)
    draw = command.drawer(output)

    def finalize(monitor):
        return outcome.finalize(writer, params, derived, ENGINE, monitor.result(), versions, draw,
                                notes=native_notes(params, monitor),
                                extra={"native": monitor.native_info()})

    monitor = NativeMonitor(params, derived, contact, writer, snapshot_every=output.snapshot_every)
    return scene.run(monitor, writer, scene.finisher(writer, out, finalize, outcome.describe))


def main(argv):
    return command.main(argv, PROG, DESCRIPTION, {ENGINE: start},
                        prepare=lambda params, derived, _output, _engine:
                        contact_parameters(params, derived))


if __name__ == "__main__":
    status = main(sys.argv[1:])
    if status is not None:
        sys.exit(status)
