"""Two spheres with YADE's capillary law loaded from a directory of capillary files.

    yade -n -x yadecap_two.py <files directory> <cases JSON>

cases: a list of {"r1", "r2", "gap", "pressure", "gamma"} (SI). For each case a
fresh scene: two fixed spheres on the x axis at the gap, Hertz-Mindlin with
capillarity (Ip2_FrictMat_FrictMat_MindlinCapillaryPhys,
Law2_ScGeom_MindlinPhys_Mindlin(neverErase=True)),
Law2_ScGeom_CapillaryPhys_Capillarity(capillaryPressure, createDistantMeniscii
for the first step). The law is constructed in the files' directory, the run
happens elsewhere (YADE reads the files when the law is made). Two steps: the
second with createDistantMeniscii off (the bridge must persist, the values
must not change). Emits fCap (N, along x on body 1), vMeniscus (m^3), Delta1,
Delta2 (deg), meniscus, for both steps.
"""
import inspect
import json
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(inspect.currentframe().f_code.co_filename).resolve().parent))
from _common import emit  # noqa: E402

from yade import utils  # noqa: E402
from yade.wrapper import (Bo1_Sphere_Aabb, ForceResetter, FrictMat, InsertionSortCollider,  # noqa: E402
                          InteractionLoop, Ig2_Sphere_Sphere_ScGeom,
                          Ip2_FrictMat_FrictMat_MindlinCapillaryPhys,
                          Law2_ScGeom_CapillaryPhys_Capillarity, Law2_ScGeom_MindlinPhys_Mindlin,
                          NewtonIntegrator, Omega)

O = Omega()
files, cases = Path(sys.argv[1]).resolve(), json.loads(sys.argv[2])
here = os.getcwd()
out = []
for case in cases:
    r1, r2, gap = case["r1"], case["r2"], case["gap"]
    O.reset()
    mat = O.materials.append(FrictMat(density=1050, young=3.2e9, poisson=0.3, frictionAngle=0))
    O.bodies.append(utils.sphere((0, 0, 0), r1, material=mat, fixed=True))
    O.bodies.append(utils.sphere((r1 + r2 + gap, 0, 0), r2, material=mat, fixed=True))
    f = 1.0 + 1.2 * max(gap, 0.0) / (2 * min(r1, r2))
    os.chdir(files)
    try:
        law = Law2_ScGeom_CapillaryPhys_Capillarity(capillaryPressure=case["pressure"],
                                                    surfaceTension=case["gamma"],
                                                    createDistantMeniscii=True)
    finally:
        os.chdir(here)
    O.engines = [ForceResetter(),
                 InsertionSortCollider([Bo1_Sphere_Aabb(aabbEnlargeFactor=f)]),
                 InteractionLoop([Ig2_Sphere_Sphere_ScGeom(interactionDetectionFactor=f)],
                                 [Ip2_FrictMat_FrictMat_MindlinCapillaryPhys()],
                                 [Law2_ScGeom_MindlinPhys_Mindlin(neverErase=True)]),
                 law, NewtonIntegrator(damping=0, gravity=(0, 0, 0))]
    O.dt = 1e-12
    steps = []
    for k in range(2):
        O.step()
        if k == 0:
            law.createDistantMeniscii = False
        if O.interactions.has(0, 1) and O.interactions[0, 1].isReal:
            p = O.interactions[0, 1].phys
            steps.append({"fCap": list(p.fCap), "vMeniscus": p.vMeniscus, "Delta1": p.Delta1,
                          "Delta2": p.Delta2, "meniscus": bool(p.meniscus),
                          "force_on_1": list(O.forces.f(0))})
        else:
            steps.append(None)
    out.append(steps)
emit(out)
