"""Two spheres pulled apart with YADE's own capillary laws (ViscElCapMat).

For each CapillarType the second sphere starts in contact (YADE creates the
bridge at contact) and moves away at constant speed; at every step we record
the gap the law saw and the force YADE applied. Also YADE's sCrit, and the
Hertz-Mindlin kno of two identical FrictMat spheres.
"""
import inspect
import sys
from pathlib import Path

sys.path.insert(0, str(Path(inspect.currentframe().f_code.co_filename).resolve().parent))
from _common import emit  # noqa: E402

from yade import utils  # noqa: E402
from yade.wrapper import (Bo1_Sphere_Aabb, ForceResetter, FrictMat, InsertionSortCollider,  # noqa: E402
                          InteractionLoop, Ig2_Sphere_Sphere_ScGeom, Ip2_FrictMat_FrictMat_MindlinPhys,
                          Ip2_ViscElCapMat_ViscElCapMat_ViscElCapPhys, Law2_ScGeom_MindlinPhys_Mindlin,
                          Law2_ScGeom_ViscElCapPhys_Basic, NewtonIntegrator, Omega, ViscElCapMat)

O = Omega()
R, V, THETA_DEG, GAMMA = 1e-6, 1e-19, 27.5, 0.0728
out = {}
for law in ("Willett_numeric", "Willett_analytic", "Rabinovich"):
    O.reset()
    mat = O.materials.append(ViscElCapMat(density=1050, Vb=V, gamma=GAMMA, theta=THETA_DEG,
                                          Capillar=True, CapillarType=law, tc=1e-8, en=0.5,
                                          et=0.5, frictionAngle=0))
    a = O.bodies.append(utils.sphere((0, 0, 0), R, material=mat, fixed=True))
    b = O.bodies.append(utils.sphere((2 * R * 0.99999, 0, 0), R, material=mat, fixed=True))
    O.bodies[b].state.vel = (1.0, 0, 0)
    O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb()], verletDist=R),
                 InteractionLoop([Ig2_Sphere_Sphere_ScGeom()],
                                 [Ip2_ViscElCapMat_ViscElCapMat_ViscElCapPhys()],
                                 [Law2_ScGeom_ViscElCapPhys_Basic()]),
                 NewtonIntegrator(damping=0, gravity=(0, 0, 0))]
    O.dt = 5e-10
    gaps, forces, s_crit = [], [], None
    for _ in range(1400):
        gap = O.bodies[b].state.pos[0] - O.bodies[a].state.pos[0] - 2 * R
        O.step()
        f = O.forces.f(b)[0]
        if O.interactions.has(a, b) and O.interactions[a, b].isReal:
            s_crit = O.interactions[a, b].phys.sCrit
        if gap > 0 and f != 0:
            gaps.append(gap)
            forces.append(-f)  # attraction pulls b towards -x
    out[law] = {"gap": gaps, "force": forces, "sCrit": s_crit}

O.reset()
mat = O.materials.append(FrictMat(density=1050, young=3.2e9, poisson=0.3, frictionAngle=0))
O.bodies.append(utils.sphere((0, 0, 0), R, material=mat))
O.bodies.append(utils.sphere((2 * R * 0.999, 0, 0), R, material=mat))
O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb()]),
             InteractionLoop([Ig2_Sphere_Sphere_ScGeom()], [Ip2_FrictMat_FrictMat_MindlinPhys()],
                             [Law2_ScGeom_MindlinPhys_Mindlin()]),
             NewtonIntegrator(damping=0, gravity=(0, 0, 0))]
O.dt = 1e-12
O.step()
out["kno"] = O.interactions[0, 1].phys.kno
out["params"] = {"R": R, "V": V, "theta_deg": THETA_DEG, "gamma": GAMMA}
emit(out)
