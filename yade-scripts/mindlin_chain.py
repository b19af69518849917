"""The paper's chain on YADE's Hertz-Mindlin contact with this project's capillary
bridges (engine "yade-mindlin": `yade -n -x yade-scripts/chain.py --contact yade-mindlin`).

YADE's Ip2_FrictMat_FrictMat_MindlinPhys / Law2_ScGeom_MindlinPhys_Mindlin do the
contact, capillary_bridges.CapillaryBridges the bridges (pre-formed at step 0 for every
neighbour pair but the cut one); MindlinChainMonitor writes the chain's run directory
as chain.py does. YADE's damping (~ xi^(1/4)) has one restitution at every speed: it
is matched to the project's viscoelastic Hertz at v_ref (mindlin_contact).
"""
import dataclasses
import math
import time

import numpy as np
import yade

import capillary
import hertz
import scene
from capillary_bridges import CapillaryBridges, detection_factor
from model import command, outcome, parameters, provenance, rundir
from monitor import ChainMonitor, quiet, restore

O = yade.Omega()
ENGINE = "yade-mindlin"

@dataclasses.dataclass(frozen=True)
class MindlinContact:
    """How the chain's Hertz-Mindlin contact was set, and why."""
    betan: float           # Ip2_FrictMat_FrictMat_MindlinPhys.betan
    e: float               # restitution of YADE's law with it (any speed)
    v_match: float         # m/s, speed at which e equals the project's restitution
    e_project: float       # hertz.restitution(A, v_match, rho, m/2)
    e_project_1ms: float   # the project's restitution at 1 m/s
    factor: float          # aabbEnlargeFactor = interactionDetectionFactor

    def to_dict(self):
        return dataclasses.asdict(self)


def mindlin_contact(params, derived, v_match=None):
    """MindlinContact whose restitution equals hertz.restitution(A, v_match) (default
    derived.v_ref, the speed of one bridge's work turned into kinetic energy)."""
    v = float(derived.v_ref if v_match is None else v_match)
    e_target = float(hertz.restitution(params.dissipation, v, derived.rho, derived.m_eff))
    e_target = min(e_target, 1.0)
    betan = hertz.mindlin_betan(e_target)
    e_1 = float(hertz.restitution(params.dissipation, 1.0, derived.rho, derived.m_eff))
    factor = detection_factor(derived.S_r, params.radius)
    return MindlinContact(betan=betan, e=hertz.mindlin_restitution(betan), v_match=v,
                          e_project=e_target,
                          e_project_1ms=e_1, factor=factor)


def build_mindlin_chain(params, derived, x0, cut=(0,), contact=None, vtk_every=0,
                        vtk_prefix=None):
    """Reset YADE and build the paper's chain on YADE's Hertz-Mindlin contact.

    Spheres as scene.add_spheres (ends fixed, x the only free DOF, mass m) at
    x0 (m); engines ForceResetter, InsertionSortCollider(Bo1_Sphere_Aabb(f)),
    InteractionLoop(Ig2_Sphere_Sphere_ScGeom(f), Ip2_FrictMat_FrictMat_MindlinPhys(betan),
    Law2_ScGeom_MindlinPhys_Mindlin(neverErase=True)), the bridges' PyRunner, the
    monitor's PyRunner, NewtonIntegrator; bridges pre-formed at step 0 for every
    neighbour pair (gap < S_r) but the `cut` ones (0-based bridges). Returns
    (bridges, contact) with contact a MindlinContact (mindlin_contact by default).
    """
    from yade.wrapper import (Bo1_Sphere_Aabb, FrictMat, Ig2_Sphere_Sphere_ScGeom,
                              InsertionSortCollider, InteractionLoop,
                              Ip2_FrictMat_FrictMat_MindlinPhys,
                              Law2_ScGeom_MindlinPhys_Mindlin)
    contact = contact or mindlin_contact(params, derived)
    O.reset()
    mat = O.materials.append(FrictMat(density=params.density, young=params.young,
                                      poisson=params.poisson, frictionAngle=0.0))
    scene.add_spheres(params, derived, x0, mat)
    bridges = CapillaryBridges(
        law=params.capillary, rupture=params.rupture, volume=params.volume,
        theta=derived.theta, gamma=params.gamma, preform_gap=derived.S_r,
        exclude=[(b, b + 1) for b in cut], form_at_contact=False,
        reform=params.reform_bridges, allow_extrapolation=params.allow_extrapolation,
        label="capillaryBridges")  # the monitor keeps the thread state
    f = contact.factor
    loop = InteractionLoop([Ig2_Sphere_Sphere_ScGeom(interactionDetectionFactor=f)],
                           [Ip2_FrictMat_FrictMat_MindlinPhys(betan=contact.betan)],
                           [Law2_ScGeom_MindlinPhys_Mindlin(neverErase=True)],
                           label="interactions")
    scene.set_engines(derived, [InsertionSortCollider([Bo1_Sphere_Aabb(aabbEnlargeFactor=f)]),
                                loop, bridges.runner()],
                      vtk_every=vtk_every, vtk_prefix=vtk_prefix)
    return bridges, contact


def chain_event_writer(writer, n, intact=None, rupture_t=None, counts=None):
    """A bridges.on("*", ...) handler that writes the chain's events.csv rows.

    writer: rundir.RunWriter (its event(step, t, kind, bridge, eps, x_left,
    x_right)); n spheres with body ids 0..n-1, bridge b + 1 (1-based) joining
    b and b + 1. The engine's kinds become the run directory's: ruptured ->
    rupture (interpolated time), formed -> reform (pre-formed bridges are the
    initial state, not events), contact_start, contact_end. Other pairs are
    ignored. intact, rupture_t (0-based bridge arrays) and counts (a dict)
    are updated if given.
    """
    def handler(ev):
        b = ev.id1
        if ev.id2 != b + 1 or ev.id2 >= n:
            return
        if ev.kind == "ruptured":
            kind = "rupture"
            if intact is not None:
                intact[b] = False
            if rupture_t is not None and not math.isfinite(rupture_t[b]):
                rupture_t[b] = ev.time
        elif ev.kind == "formed":
            if ev.preformed:
                return
            kind = "reform"
            if intact is not None:
                intact[b] = True
            if counts is not None:
                counts["reformed"] = counts.get("reformed", 0) + 1
        else:
            kind = ev.kind
        if writer is not None:
            writer.event(ev.step, ev.time, kind, b + 1, None, ev.pos1[0], ev.pos2[0])
    return handler


class MindlinChainMonitor(ChainMonitor):
    """The chain's events, front and end on CapillaryBridges + Hertz-Mindlin.

    As monitor.ChainMonitor (params, derived, writer, snapshot_every,
    on_finish, cut) plus `bridges`, the chain's CapillaryBridges: its events
    reach events.csv through chain_event_writer; the front uses the capillary
    force the engine applied; the run ends as chain.py's (ChainMonitor.end_check:
    the paper's rule or --end settled, or t_max).
    """

    def __init__(self, params, derived, bridges, writer=None, snapshot_every=200,
                 on_finish=None, cut=(0,)):
        super().__init__(params, derived, writer, snapshot_every, on_finish, cut)
        self.bridges = bridges
        self.intact = np.ones(params.n - 1, dtype=bool)
        self.intact[list(self.cut)] = False
        self.counts = {}
        bridges.on("*", chain_event_writer(writer, params.n, self.intact, self.rupture_t,
                                           self.counts))

    def chain_forces(self):
        """Capillary force (N) of every bridge as the engine applied it this step."""
        id1, id2, force = self.bridges.id1, self.bridges.id2, self.bridges.force
        f = np.zeros(self.n - 1)
        if force.size == id1.size and id1.size:
            sel = (id2 == id1 + 1) & (id2 < self.n)
            f[id1[sel]] = force[sel]
        return f

    def capillary_forces(self, S):
        """The law's force (N) at gaps S (m), intact or not, frozen at contact (as
        BridgeEngine.capillary_forces: the GUI draws with it)."""
        d = self.derived
        S = np.asarray(S, float)
        state = quiet()
        try:
            f = capillary.separated_kernel(np.where(S > 0, S, 1.0), d.law, d.coeffs, d.table)
        finally:
            restore(state)
        return np.where(S > 0, f, d.contact_force)

    def _step(self):
        self.bridges.check()
        state = self.gaps_now()
        if state is None:
            return
        k, t, x, S = state
        if k == 0:
            self.started = time.perf_counter()
            self.event(0, 0.0, "cut", np.array(self.cut, dtype=int), x)
            self.F0 = np.where(self.intact, self.chain_forces(), self.capillary_forces(S))
        self.n_reformed = self.counts.get("reformed", 0)
        self.front(k, t, self.chain_forces(), x)
        self.snapshot(k, t, x)
        finished = not np.max(S, initial=-math.inf, where=self.intact) > 0
        self.end_check(k, t, x, S, self.intact, finished)

    def result(self):
        return super().result(self.intact)


def mindlin_notes(contact, bridges):
    c = contact
    return [
        "yade-mindlin: YADE's Hertz-Mindlin contact (Ip2_FrictMat_FrictMat_MindlinPhys, "
        "Law2_ScGeom_MindlinPhys_Mindlin(neverErase=True), frictionAngle 0) with the "
        "project's capillary bridges as a vectorized Python engine "
        "(yade-scripts/capillary_bridges.py); kno equals the project's rho",
        f"contact damping: YADE's Hertz-Mindlin damping ~ xi^(1/4), betan = {c.betan:.6g}: "
        "restitution "
        f"{c.e:.4f} at every speed, matched to the project's viscoelastic Hertz at "
        f"v_match = {c.v_match:.4g} m/s (derived.v_ref); the project's is {c.e_project_1ms:.4f} "
        "at 1 m/s; against a fixed end sphere YADE uses the moving sphere's mass",
        f"bridges pre-formed at step 0 for every neighbour pair but the cut one; "
        f"aabbEnlargeFactor = interactionDetectionFactor = {c.factor:.6g}; "
        f"{bridges.n_ruptured} ruptures, {bridges.n_reformed} re-formed",
    ]


def start_chain(params, derived, output, out, prepared=None, watch=None):
    """chain.py's start() for --contact yade-mindlin: build, run, write; the exit status.

    prepared: what command.main's `prepare` hook returned; a dict
    {"handlers": [(kind, fn), ...]} adds event handlers (the tests record the
    events with it), anything else is ignored. watch: as scene.run's (GUI; default
    YADE's plain 3D view: gui.watch draws bridges as interactions of its own, which this
    scene, whose interactions are YADE's, cannot have)."""
    import yade.config
    contact = mindlin_contact(params, derived)
    print(command.header(derived, f"YADE Hertz-Mindlin betan = {contact.betan:.6g} (restitution "
                                  f"{contact.e:.4g} at every speed)"), flush=True)
    writer = rundir.RunWriter(out, output.snapshot_format)
    bridges, contact = build_mindlin_chain(
        params, derived, parameters.initial_positions(params, derived), contact=contact,
        vtk_every=output.vtk_every,
        vtk_prefix=writer.vtk_dir / "chain-" if output.vtk_every else None)
    versions = provenance.versions(yade=yade.config.version)
    draw = command.drawer(output)

    def finalize(monitor):
        bridges.check()
        return outcome.finalize(writer, params, derived, ENGINE, monitor.result(), versions, draw,
                                notes=mindlin_notes(contact, bridges),
                                extra={"mindlin": {**contact.to_dict(), **bridges.stats()}})

    monitor = MindlinChainMonitor(params, derived, bridges, writer,
                                  snapshot_every=output.snapshot_every)
    if scene.want_gui():   # pausing and resuming in the GUI with a kept thread state crashes
        monitor.keep_thread_state = False
    for kind, fn in (prepared.get("handlers", ()) if isinstance(prepared, dict) else ()):
        bridges.on(kind, fn)
    return scene.run(monitor, writer, scene.finisher(writer, out, finalize, outcome.describe),
                     watch=watch)
