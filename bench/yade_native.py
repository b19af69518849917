"""Benchmark run of the same chain with YADE's own C++ capillary law, no Python in the loop.

    yade -n -x bench/yade_native.py --n 32 --alpha 2 --steps 15000

The reference for the plugin's per-step cost: n spheres of the plugin scene
(same radius, density, mass, time step, blocked DOFs, fixed ends) with
ViscElCapMat (CapillarType="Willett_numeric", same V, gamma, theta) and the
usual engine list ForceResetter, InsertionSortCollider, InteractionLoop
(Ig2_Sphere_Sphere_ScGeom, Ip2_ViscElCapMat_ViscElCapMat_ViscElCapPhys,
Law2_ScGeom_ViscElCapPhys_Basic), NewtonIntegrator.

YADE only creates a liquid bridge when two spheres touch, so the chain is
built in contact (gap -1e-5 R), one step creates the n-1 bridges, then the
spheres are put at the chain spacing 2R + S0 (S0 = S_r/alpha < YADE's
sCrit, so no bridge breaks) with zero velocity. The chain is not cut: all
n-1 bridges stay present for the whole timed run, which is checked at the
end (`bridges` in the result). Prints `RESULT-JSON:{...}`.
"""
import argparse
import inspect
import json
import sys
import time
from pathlib import Path

HERE = Path(inspect.currentframe().f_code.co_filename).resolve().parent
sys.path.insert(0, str(HERE.parent))  # bootstrap: layout.py
import layout  # noqa: E402,F401  (puts the project's folders on sys.path)

import yade  # noqa: E402
from yade import utils  # noqa: E402
from yade.wrapper import (Bo1_Sphere_Aabb, ForceResetter, InsertionSortCollider,  # noqa: E402
                          InteractionLoop, Ig2_Sphere_Sphere_ScGeom,
                          Ip2_ViscElCapMat_ViscElCapMat_ViscElCapPhys,
                          Law2_ScGeom_ViscElCapPhys_Basic, NewtonIntegrator, ViscElCapMat)

from model import parameters  # noqa: E402
from bench.rss import peak_rss_kb  # noqa: E402

O = yade.Omega()


def build(p, d):
    """The chain with all n-1 YADE capillary bridges, at rest at the plugin's spacing."""
    O.reset()
    mat = O.materials.append(ViscElCapMat(density=p.density, Vb=p.volume, gamma=p.gamma,
                                          theta=p.theta_deg, Capillar=True,
                                          CapillarType="Willett_numeric", tc=d.t_contact,
                                          en=0.5, et=0.5, frictionAngle=0.0))
    touching = 2 * p.radius * (1 - 1e-5)
    last = p.n - 1
    for i in range(p.n):
        b = utils.sphere((i * touching, 0, 0), p.radius, material=mat, fixed=i in (0, last))
        b.state.blockedDOFs = "xyzXYZ" if i in (0, last) else "yzXYZ"
        b.state.mass = d.mass
        O.bodies.append(b)
    O.engines = [ForceResetter(),
                 InsertionSortCollider([Bo1_Sphere_Aabb()], verletDist=p.radius),
                 InteractionLoop([Ig2_Sphere_Sphere_ScGeom()],
                                 [Ip2_ViscElCapMat_ViscElCapMat_ViscElCapPhys()],
                                 [Law2_ScGeom_ViscElCapPhys_Basic()]),
                 NewtonIntegrator(damping=0.0, gravity=(0, 0, 0))]
    O.dt = d.dt
    O.step()  # creates the bridges (the spheres touch)
    for i, b in enumerate(O.bodies):
        b.state.pos = (i * d.spacing, 0, 0)
        b.state.vel = (0, 0, 0)
    O.step()
    return bridges()


def bridges():
    """Number of live capillary bridges."""
    return sum(1 for i in O.interactions if i.isReal and i.phys.liqBridgeActive)


def main(argv):
    ap = argparse.ArgumentParser(prog="yade -n -x bench/yade_native.py",
                                 description=__doc__.split("\n\n")[1])
    ap.add_argument("--n", type=int, default=32, help="spheres in the chain")
    ap.add_argument("--alpha", type=float, default=2.0, help="S_r / S0 (sets the spacing)")
    ap.add_argument("--steps", type=int, default=15000, help="timed steps")
    args = ap.parse_args(argv)
    p = parameters.make(n=args.n, alpha=args.alpha)
    d = parameters.derive(p)
    before = build(p, d)
    t0, c0 = time.perf_counter(), time.process_time()
    O.run(args.steps, True)
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    after = bridges()
    if before != p.n - 1 or after != p.n - 1:
        raise SystemExit(f"expected {p.n - 1} bridges, had {before} before and {after} after")
    s_crit = O.interactions[1, 2].phys.sCrit
    print("RESULT-JSON:" + json.dumps({
        "engine": "yade-native", "n": p.n, "alpha": args.alpha, "steps": args.steps,
        "seconds": seconds, "us_per_step": seconds / args.steps * 1e6,
        "cpu_seconds": cpu, "cpu_us_per_step": cpu / args.steps * 1e6,
        "bridges": after, "S0": d.S0, "sCrit": s_crit,
        "peak_rss_kb": peak_rss_kb()}), flush=True)


main(sys.argv[1:])
