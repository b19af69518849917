"""A user's own YADE script, as a user writes it (copied into a folder of decoys by
tests/test_cascade_bridges.py): yade -n -x user_scene.py REPOSITORY OUT_DIR

Its folder holds a module for every top-level name the project has (scene.py,
errors.py, model.py, ...; each sets DECOY to its name). The script imports one
of them, then the engine through cascade_bridges, then all of them, and runs
two wet spheres and a small wet bed in a facet box with ParaView output.
Prints RESULT-JSON: what each name resolved to, sys.path, the bridge force.
"""
import inspect
import json
import sys
from pathlib import Path

HERE = Path(inspect.currentframe().f_code.co_filename).resolve().parent
sys.path.insert(0, str(HERE))          # the user's folder (YADE does not add it)
import scene                           # noqa: E402  the user's own, imported first

REPO, OUT = sys.argv[1], Path(sys.argv[2])
NAMES = json.loads((HERE / "decoy_names.json").read_text())
path_before = list(sys.path)
sys.path.append(REPO)
from cascade_bridges import CapillaryBridges, SceneRecorder, bridge_history  # noqa: E402
import importlib  # noqa: E402

import yade  # noqa: E402
from yade import geom, utils  # noqa: E402
from yade.wrapper import (Bo1_Facet_Aabb, Bo1_Sphere_Aabb, ForceResetter, FrictMat,  # noqa: E402
                          Ig2_Facet_Sphere_ScGeom, Ig2_Sphere_Sphere_ScGeom,
                          InsertionSortCollider, InteractionLoop,
                          Ip2_FrictMat_FrictMat_MindlinPhys, Law2_ScGeom_MindlinPhys_Mindlin,
                          NewtonIntegrator)

O = yade.Omega()
seen = {}
for name in NAMES:
    mod = importlib.import_module(name)
    seen[name] = getattr(mod, "DECOY", getattr(mod, "__file__", "?"))
seen["scene (first import)"] = scene.DECOY
R, V, GAP, THETA, GAMMA = 1e-3, 1e-11, 2e-5, 30.0, 0.072


def engines(bridges, f, recorder=None, gravity=(0, 0, 0)):
    return [ForceResetter(),
            InsertionSortCollider([Bo1_Sphere_Aabb(aabbEnlargeFactor=f), Bo1_Facet_Aabb()]),
            InteractionLoop([Ig2_Sphere_Sphere_ScGeom(interactionDetectionFactor=f),
                             Ig2_Facet_Sphere_ScGeom()],
                            [Ip2_FrictMat_FrictMat_MindlinPhys(en=0.5)],
                            [Law2_ScGeom_MindlinPhys_Mindlin(neverErase=True)]),
            bridges.runner()] + ([recorder.runner()] if recorder else []) + \
        [NewtonIntegrator(gravity=gravity)]


# 1. two fixed spheres at a gap: the bridge force
mat = O.materials.append(FrictMat(young=5e7, poisson=0.3, density=2500, frictionAngle=0.3))
for x in (0.0, 2 * R + GAP):
    O.bodies.append(utils.sphere((x, 0, 0), R, material=mat, fixed=True))
bridges = CapillaryBridges(law="bagheri", rupture="willett", volume=V, theta_deg=THETA,
                           gamma=GAMMA, preform_gap=2 * GAP)
O.engines = engines(bridges, bridges.detection_factor(R))
O.dt = 1e-7
O.run(3, True)
bridges.check()
id1, id2, gap, force = bridges.pair_forces()
two = {"gap": gap.tolist(), "force": force.tolist(), "R": R, "V": V, "theta_deg": THETA,
       "gamma": GAMMA, "fx0": O.forces.f(0)[0]}

# 2. a wet bed in a facet box, recorded for ParaView
O.reset()
mat = O.materials.append(FrictMat(young=5e7, poisson=0.3, density=2500, frictionAngle=0.3))
O.bodies.append(geom.facetBox((0, 0, 0.004), (0.004, 0.004, 0.004), wallMask=31, material=mat))
r = 0.5e-3
ids = []
for i in range(3):
    for j in range(3):
        for k in range(2):
            ids.append(O.bodies.append(utils.sphere(
                (-0.00104 + 1.04e-3 * i, -0.00104 + 1.04e-3 * j, 0.0006 + 1.04e-3 * k), r,
                material=mat)))
bed = CapillaryBridges(law="bagheri", rupture="willett", volume=1e-12, theta_deg=20,
                       gamma=0.072, preform_gap=0.2 * r)
recorder = SceneRecorder(bed, every=20, vtk=str(OUT / "vtk"))
O.engines = engines(bed, bed.detection_factor(r), recorder, gravity=(0, 0, -9.81))
O.dt = 2e-6
O.run(60, True)
bed.check()
recorder.check()
stats = recorder.statistics()
history = bridge_history(recorder.events())
pairs, g, f, vol = recorder.bridges_now()
print("RESULT-JSON:" + json.dumps({
    "seen": seen, "path_before": path_before, "path_after": list(sys.path),
    "modules_left": sorted(m for m in NAMES if m in sys.modules
                           and not hasattr(sys.modules[m], "DECOY")),
    "two": two, "spheres": len(ids), "bridges_now": int(len(pairs)),
    "stats_bridges": stats["bridges"].tolist(), "stats_steps": stats["step"].tolist(),
    "history_bridges": history["bridges"].tolist(), "facets": sum(
        1 for b in O.bodies if type(b.shape).__name__ == "Facet"),
    "force_now": f.tolist(), "gap_now": g.tolist(), "pairs_now": pairs.tolist(),
    "clusters": recorder.clusters().tolist()}), flush=True)
