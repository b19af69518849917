"""A capillary law registered at run time, in YADE: the plugin's chain and the capillary
engine for any scene both use it (tests/test_law_registry.py).

usage: yade -n -x dummy_law.py
"""
import inspect
import math
import runpy
import sys
import tempfile
from pathlib import Path

HERE = Path(inspect.currentframe().f_code.co_filename).resolve().parent
sys.path.insert(0, str(HERE))
from _common import emit  # noqa: E402

sys.path.insert(0, str(HERE.parent))  # tests/: the dummy law
import dummy_law  # noqa: E402

from yade import utils  # noqa: E402
from yade.wrapper import (Bo1_Sphere_Aabb, ForceResetter, FrictMat,  # noqa: E402
                          Ig2_Sphere_Sphere_ScGeom, InsertionSortCollider, InteractionLoop,
                          Ip2_FrictMat_FrictMat_MindlinPhys, Law2_ScGeom_MindlinPhys_Mindlin,
                          NewtonIntegrator, Omega)

from capillary_bridges import CapillaryBridges  # noqa: E402
from model import parameters, rundir  # noqa: E402

O = Omega()
dummy_law.register()
out = Path(tempfile.mkdtemp(prefix="dummy-law-")) / "run"
chain = runpy.run_path(str(HERE.parents[1] / "yade-scripts" / "chain.py"), run_name="chain")
status = chain["main"](["--capillary", dummy_law.NAME, "--n", "6", "--alpha", "1.5",
                        "--out", str(out)])
summary = rundir.read_summary(out) if status == 0 else {}
p = parameters.make(capillary=dummy_law.NAME, n=6, alpha=1.5)
d = parameters.derive(p)
expected_F0 = float(dummy_law.expected_force(d.S0, p.volume, p.radius, d.theta, p.gamma))

# two spheres at three gaps: the capillary engine's force on sphere 1 after one step
R, V, theta, gamma = 1e-6, 1e-19, math.radians(27.5), 0.0728
pairs = []
for gap in (5e-9, 1e-7, 3e-7):
    O.reset()
    O.materials.append(FrictMat(young=3.2e9, poisson=0.3, density=1050, frictionAngle=0.0))
    bridges = CapillaryBridges(law=dummy_law.NAME, volume=V, theta=theta, gamma=gamma,
                               preform_gap=4e-7)
    f = bridges.detection_factor(R)
    for x in (0.0, 2 * R + gap):
        O.bodies.append(utils.sphere((x, 0, 0), R, fixed=True))
    O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb(aabbEnlargeFactor=f)]),
                 InteractionLoop([Ig2_Sphere_Sphere_ScGeom(interactionDetectionFactor=f)],
                                 [Ip2_FrictMat_FrictMat_MindlinPhys()],
                                 [Law2_ScGeom_MindlinPhys_Mindlin(neverErase=True)]),
                 bridges.runner(), NewtonIntegrator(gravity=(0, 0, 0), damping=0.0)]
    O.dt = 1e-10
    O.step()
    pairs.append((-O.forces.f(1)[0], float(dummy_law.expected_force(gap, V, R, theta, gamma))))
emit({"status": status, "summary_F0": summary.get("F0"), "expected_F0": expected_F0,
      "summary_capillary": summary.get("params", {}).get("capillary"), "two_spheres": pairs})
