"""The paper's chain on YADE's own capillary law (engine "yade-capillarity").

    yade -n -x yade-scripts/chain.py --contact yade-capillarity [options of chain.py]

Scholtes's Law2_ScGeom_CapillaryPhys_Capillarity on Hertz-Mindlin
(Ip2_FrictMat_FrictMat_MindlinCapillaryPhys, Law2_ScGeom_MindlinPhys_Mindlin),
with capillary files written for the run by contact-laws/capillary_files.py.
The law is pressure-controlled: the suction is the one that gives the paper's
volume at S0 (model/suction_chain.py); the bridges break where the files end
at that suction (its stability limit), not at Willett's S_r, which still sets
the initial gaps (alpha). Bridges exist at t = 0 between the separated spheres
(createDistantMeniscii for the first step); the cut bridge and, without
--reform-bridges, every broken one carry isBroken (YADE's law would form a
bridge at every contact). --capillary must be young-laplace (what the files
hold; the default), --rupture willett (model/engines.py refuses the rest).
The run directory, events and exit status are chain.py's
(docs/capillary-engine.md, section 10).
"""
import hashlib
import os
import shutil
import time

import numpy as np
import yade
import yade.config
from yade.wrapper import (Bo1_Sphere_Aabb, FrictMat, Ig2_Sphere_Sphere_ScGeom,
                          InsertionSortCollider, InteractionLoop,
                          Ip2_FrictMat_FrictMat_MindlinCapillaryPhys,
                          Law2_ScGeom_CapillaryPhys_Capillarity, Law2_ScGeom_MindlinPhys_Mindlin,
                          PyRunner)

import front_linear
import scene
from mindlin_chain import mindlin_contact
from model import chain_rules, command, outcome, parameters, provenance, rundir, suction_chain
from monitor import ChainMonitor

O = yade.Omega()
ENGINE = "yade-capillarity"        # its record, with what it refuses: model/engines.py
FILES_DIR = ".capillary-files"   # in the run's temporary directory, removed once loaded
V0_RTOL = 1e-9                   # YADE's initial volumes must be the paper's this closely


# --- the scene ------------------------------------------------------------------------------

def write_files(directory, setup):
    """Write the run's ten capillary files into `directory` (created)."""
    directory.mkdir(parents=True, exist_ok=True)
    for name, text in setup.files.items():
        (directory / name).write_text(text, encoding="ascii")


def make_law(files_dir, setup, gamma):
    """Law2_ScGeom_CapillaryPhys_Capillarity at the chain's suction, constructed in
    `files_dir` (YADE reads M(r=...) from the working directory when the law is made),
    with createDistantMeniscii for the first step."""
    here = os.getcwd()
    os.chdir(files_dir)
    try:
        return Law2_ScGeom_CapillaryPhys_Capillarity(
            capillaryPressure=setup.suction, surfaceTension=gamma, createDistantMeniscii=True,
            label="capillarity")
    finally:
        os.chdir(here)


def build_scene(params, derived, x0, law, contact, vtk_every=0, vtk_prefix=None):
    """Reset YADE and build the chain at x0 (m) on Hertz-Mindlin with capillarity:
    ForceResetter, collider, InteractionLoop, the monitor's guard (isBroken for the
    broken bridges), the capillary law, the monitor, NewtonIntegrator."""
    O.reset()
    mat = O.materials.append(FrictMat(density=params.density, young=params.young,
                                      poisson=params.poisson, frictionAngle=0.0))
    scene.add_spheres(params, derived, x0, mat)
    f = contact.factor
    loop = InteractionLoop([Ig2_Sphere_Sphere_ScGeom(interactionDetectionFactor=f)],
                           [Ip2_FrictMat_FrictMat_MindlinCapillaryPhys(betan=contact.betan)],
                           [Law2_ScGeom_MindlinPhys_Mindlin(neverErase=True)],
                           label="interactions")
    guard = PyRunner(command=scene.MONITOR_SLOT + ".guard()", iterPeriod=1, initRun=True,
                     label="guard")
    scene.set_engines(derived, [InsertionSortCollider([Bo1_Sphere_Aabb(aabbEnlargeFactor=f)]),
                                loop, guard, law], vtk_every=vtk_every, vtk_prefix=vtk_prefix)


# --- the monitor ----------------------------------------------------------------------------

class CapillarityMonitor(ChainMonitor):
    """Events, front and end of the chain on YADE's capillary law.

    As monitor.ChainMonitor, plus `setup` (suction_chain.Setup) and `law`. Each step
    it reads every neighbour interaction's MindlinCapillaryPhys: a bridge exists
    while the interaction is real with a meniscus of positive volume. A bridge
    breaks when YADE's table ends (S >= setup.S_r_yade: YADE erases the
    interaction), at a time interpolated in the step; volumes_at_rupture holds
    the last volume YADE gave it. guard() runs before the law each step.
    """

    def __init__(self, params, derived, setup, law, writer=None, snapshot_every=200,
                 on_finish=None, cut=(0,)):
        super().__init__(params, derived, writer, snapshot_every, on_finish, cut)
        nb = self.n - 1
        self.setup, self.law = setup, law
        self.intact = np.ones(nb, dtype=bool)
        self.intact[list(self.cut)] = False
        self.reform = bool(params.reform_bridges)
        self.fcap = np.zeros(nb)
        self.volume = np.zeros(nb)
        self.volume_t0 = None
        self.volumes_at_rupture = np.full(nb, np.nan)
        self.n_guarded = 0
        self._pairs = [(b, b + 1) for b in range(nb)]

    def guard(self):
        """Before the capillary law: the broken bridges' interactions get isBroken, so
        that YADE's law forms no bridge there (at t = 0: the cut ones; later, without
        --reform-bridges, every broken one, also when its spheres touch)."""
        if self.done or (self.reform and O.iter > 0):
            return
        try:
            has, inter = O.interactions.has, O.interactions
            for b in np.flatnonzero(~self.intact).tolist():
                if has(b, b + 1, True):
                    phys = inter[b, b + 1].phys
                    if not phys.isBroken:
                        phys.isBroken = True
                        self.n_guarded += 1
        except Exception as exc:  # in YADE's loop: keep it, stop (result() re-raises)
            self.exception = exc
            self._stop(O.iter, "error")

    def read_bridges(self):
        """(force N, volume m^3, bridge?) of every neighbour pair, from YADE's physics."""
        has, inter = O.interactions.has, O.interactions
        f, vol = self.fcap, self.volume
        exists = np.zeros(f.size, dtype=bool)
        for b, (i, j) in enumerate(self._pairs):
            if has(i, j, True):
                phys = inter[i, j].phys
                v = phys.vMeniscus
                if phys.meniscus and v > 0:
                    exists[b] = True
                    f[b], vol[b] = -phys.fCap[0], v   # fCap pulls sphere i+1 towards -x
                    continue
            f[b], vol[b] = 0.0, 0.0
        return f, vol, exists

    def _step(self):
        state = self.gaps_now()
        if state is None:
            return
        k, t, x, S = state
        last_volume = self.volume.copy()
        f, vol, exists = self.read_bridges()
        if k == 0:
            self.law.createDistantMeniscii = False   # the first step only
            self.started = time.perf_counter()
            self.event(0, 0.0, "cut", np.array(self.cut, dtype=int), x)
            expected = self.intact
            if not np.array_equal(exists, expected) or not np.allclose(
                    vol[expected], self.setup.V0, rtol=V0_RTOL, atol=0):
                raise RuntimeError(
                    f"YADE's capillary law made bridges {np.flatnonzero(exists) + 1} with volumes "
                    f"{vol[exists]} m^3 at t = 0, not every bridge but the cut one with "
                    f"{self.setup.V0:.6g} m^3: the capillary files were not loaded")
            self.F0 = f.copy()
            self.volume_t0 = vol.copy()
            self.S_prev = S.copy()
        broke = self.intact & ~exists
        formed = ~self.intact & exists
        if broke.any():
            for b in np.flatnonzero(broke).tolist():
                tr = chain_rules.rupture_time(k, self.derived.dt, self.S_prev[b], S[b],
                                              self.setup.S_r_yade)
                if not np.isfinite(self.rupture_t[b]):
                    self.rupture_t[b] = tr
                self.volumes_at_rupture[b] = last_volume[b]
                self.event(k, tr, "rupture", b, x)
            self.intact[broke] = False
        if formed.any():
            if not self.reform:
                raise RuntimeError(f"YADE's capillary law formed bridges "
                                   f"{np.flatnonzero(formed) + 1} that had broken")
            self.intact[formed] = True
            self.n_reformed += int(formed.sum())
            self.event(k, t, "reform", np.flatnonzero(formed), x)
        self.front(k, t, np.where(self.intact, f, 0.0), x)
        contact = S <= 0
        if k:
            self.event(k, t, "contact_start", np.flatnonzero(contact & ~self.contact), x)
            self.event(k, t, "contact_end", np.flatnonzero(~contact & self.contact), x)
        self.contact = contact
        self.S_prev = S.copy()
        v = self.snapshot(k, t, x)
        finished = not np.max(S, initial=-np.inf, where=self.intact) > 0
        self.end_check(k, t, x, S, self.intact, finished, v)

    def result(self):
        return super().result(self.intact)


# --- the run --------------------------------------------------------------------------------

def notes(params, setup, contact, monitor):
    s = setup
    ruptured = np.isfinite(monitor.volumes_at_rupture)
    vr = monitor.volumes_at_rupture[ruptured]
    out = [
        "yade-capillarity: YADE's Law2_ScGeom_CapillaryPhys_Capillarity at a fixed suction on "
        "Hertz-Mindlin (Ip2_FrictMat_FrictMat_MindlinCapillaryPhys, "
        "Law2_ScGeom_MindlinPhys_Mindlin(neverErase=True), frictionAngle 0); capillary files "
        f"of exact Young-Laplace bridges for theta = {params.theta_deg:g} deg written by "
        f"contact-laws/capillary_files.py (generator {s.to_dict()['generator']})",
        f"pressure-controlled: suction {s.suction:.6g} Pa (u* = {s.u_star:.6g}), the one that "
        f"gives the paper's volume V = {params.volume:g} m^3 at S0 = {s.S0:.6g} m (YADE's volume "
        f"at t = 0: {s.V0:.6g} m^3); the volumes then follow the gaps",
        f"bridges break at the stability limit at this suction, S = {s.S_r_suction:.6g} m = "
        f"{s.alpha_suction:.6g} S0 (where YADE's files end: {s.S_r_yade:.6g} m), not at "
        f"Willett's S_r = {monitor.derived.S_r:.6g} m, which sets S0 = S_r/alpha; the exact "
        f"volume there is {s.V_rupture:.6g} m^3"
        + (f"; YADE's last volumes of the {int(ruptured.sum())} broken bridges: "
           f"{vr.min():.6g} .. {vr.max():.6g} m^3" if vr.size else ""),
        "bridges at t = 0 by createDistantMeniscii (first step only); the cut bridge has "
        "isBroken" + ("; broken bridges re-form when their spheres touch (YADE's law, "
                      "--reform-bridges), at the table's volume at contact" if params.reform_bridges
                      else "; so has every broken bridge (YADE's law would re-form it at contact)"),
        f"contact damping: YADE's Hertz-Mindlin, betan = {contact.betan:.6g} (restitution "
        f"{contact.e:.4f} at every speed, the project's viscoelastic Hertz at v_match = "
        f"{contact.v_match:.4g} m/s); aabbEnlargeFactor = interactionDetectionFactor = "
        f"{contact.factor:.6g}",
        "front_velocity_linear: the linear theory with the exact slope dF/dS of the "
        f"suction-controlled curve at S0 ({s.F_prime:.6g} N/m)",
    ]
    if params.noise > 0:
        out.append("with --noise the initial gaps differ, and so do the initial volumes (the "
                   "suction is one for all)")
    return out


def extra(params, derived, setup, contact, monitor):
    vol = monitor.volumes_at_rupture
    block = dict(setup.to_dict(),
                 capillary_pressure_Pa=setup.suction, surface_tension=params.gamma,
                 volumes_t0=[float(v) for v in monitor.volume_t0] if monitor.volume_t0 is not None
                 else None,
                 volumes_at_rupture=[[int(b) + 1, float(vol[b])] for b in
                                     np.flatnonzero(np.isfinite(vol))],
                 guarded=monitor.n_guarded,
                 files={name: hashlib.sha256(text.encode()).hexdigest()
                        for name, text in setup.files.items()})
    v_star = front_linear.spreading_speed(setup.F_prime, derived.mass, derived.spacing)
    return {"capillary": "young-laplace-suction", "rupture": "suction-limit",
            "front_velocity_linear": v_star, "yade_capillarity": block,
            "mindlin": contact.to_dict()}


def start(params, derived, output, out, prepared=None):
    """chain.py's start() for --contact yade-capillarity: build, run, write."""
    setup = suction_chain.setup(params)
    contact = mindlin_contact(params, derived)
    print(command.header(derived, f"YADE capillary law at suction {setup.suction:.6g} Pa "
                                  f"(u* = {setup.u_star:.6g}), bridges break at "
                                  f"{setup.alpha_suction:.6g} S0"), flush=True)
    writer = rundir.RunWriter(out, output.snapshot_format)
    files_dir = writer.tmp / FILES_DIR
    try:
        write_files(files_dir, setup)
        law = make_law(files_dir, setup, params.gamma)
    finally:
        shutil.rmtree(files_dir, ignore_errors=True)
    build_scene(params, derived, parameters.initial_positions(params, derived), law, contact,
                output.vtk_every, writer.vtk_dir / "chain-" if output.vtk_every else None)
    versions = provenance.versions(yade=yade.config.version)
    draw = command.drawer(output)
    monitor = CapillarityMonitor(params, derived, setup, law, writer,
                                 snapshot_every=output.snapshot_every)
    if scene.want_gui():
        monitor.keep_thread_state = False

    def finalize(m):
        return outcome.finalize(writer, params, derived, ENGINE, m.result(), versions, draw,
                                notes=notes(params, setup, contact, m),
                                extra=extra(params, derived, setup, contact, m))

    return scene.run(monitor, writer, scene.finisher(writer, out, finalize, outcome.describe))

