"""Cost per step of the capillary engine (yade-scripts/capillary_bridges.py) vs YADE's native law.

    yade -n -x bench/bridges_bench.py [--ns 100 1000 4000] [--steps-per-n 400000] [--reps 3]

The same scenes for every variant: N spheres of the project's defaults (R = 1 um,
E = 3.2 GPa, V = 1e-19 m^3, theta = 27.5 deg, gamma = 0.0728 N/m) on a
hexagonal close packing cut to a ball, every neighbour pair overlapping by
1e-4 R at t = 0, no gravity: every neighbour pair touches at the first step,
so both conventions create a bridge there (YADE's and the engine's "formed at
contact"). Scene "touching": the ball then vibrates in contact with all its
bridges intact (a wet agglomerate at rest: YADE's law switches the capillary
force off in contact, the engine keeps F_c(0)). Scene "stretched": after that
first step every centre is moved away from the ball's centre so that every
neighbour gap is S_r/2, at rest: every bridge is separated and pulls (both
laws evaluate Willett's closed form for every bridge; the surface then
contracts). Variants, timed with O.run(K, True) after 20 warm-up steps:

  native    ViscElCapMat(Capillar=True, CapillarType="Willett_numeric") +
            Law2_ScGeom_ViscElCapPhys_Basic: YADE's own C++ capillary law
  engine    FrictMat + Ip2_FrictMat_FrictMat_MindlinPhys + Law2_ScGeom_MindlinPhys_Mindlin
            (neverErase=True) + CapillaryBridges(law="willett-numeric") in a PyRunner
  mindlin   the engine's scene without the PyRunner (what the Python engine adds is
            engine - mindlin; the engine also times its own step(): "own")

Repetitions are interleaved (native, engine, mindlin, native, ...) and the
medians reported; wall and CPU (process) time. K = steps_per_n / N (at least
50). Prints `RESULT-JSON:{...}` like the other bench scripts.
"""
import argparse
import inspect
import json
import statistics
import sys
import time
from pathlib import Path

HERE = Path(inspect.currentframe().f_code.co_filename).resolve().parent
sys.path.insert(0, str(HERE.parent))  # bootstrap: layout.py
import layout  # noqa: E402,F401  (puts the project's folders on sys.path)

import numpy as np  # noqa: E402
import yade  # noqa: E402
from yade import pack, utils  # noqa: E402
from yade.wrapper import (Bo1_Sphere_Aabb, ForceResetter, FrictMat,  # noqa: E402
                          Ig2_Sphere_Sphere_ScGeom, InsertionSortCollider, InteractionLoop,
                          Ip2_FrictMat_FrictMat_MindlinPhys,
                          Ip2_ViscElCapMat_ViscElCapMat_ViscElCapPhys,
                          Law2_ScGeom_MindlinPhys_Mindlin, Law2_ScGeom_ViscElCapPhys_Basic,
                          NewtonIntegrator, ViscElCapMat)

from model import parameters  # noqa: E402
from capillary_bridges import CapillaryBridges  # noqa: E402

O = yade.Omega()
OVERLAP = 1e-4   # of R, at t = 0
WARMUP = 20


def ball(n, R):
    """Centres of the n spheres of a hexagonal packing (overlap OVERLAP R) closest to its centre."""
    side = 2.2 * R * (n * 1.0) ** (1 / 3) + 6 * R
    sp = pack.regularHexa(pack.inAlignedBox((0, 0, 0), (side, side, side)), radius=R,
                          gap=-OVERLAP * R)
    c = np.array([s.state.pos for s in sp])
    mid = c.mean(axis=0)
    order = np.argsort(np.linalg.norm(c - mid, axis=1), kind="stable")
    return c[order[:n]]


def build(variant, centres, p, d, scene="touching"):
    O.reset()
    R = p.radius
    if variant == "native":
        mat = ViscElCapMat(density=p.density, Capillar=True, CapillarType="Willett_numeric",
                           Vb=p.volume, gamma=p.gamma, theta=p.theta_deg, tc=d.t_contact,
                           en=0.5, et=1.0, frictionAngle=0.0)
        loop = InteractionLoop([Ig2_Sphere_Sphere_ScGeom()],
                               [Ip2_ViscElCapMat_ViscElCapMat_ViscElCapPhys()],
                               [Law2_ScGeom_ViscElCapPhys_Basic()])
        middle = [loop]
        bridges = None
    else:
        mat = FrictMat(density=p.density, young=p.young, poisson=p.poisson, frictionAngle=0.0)
        loop = InteractionLoop([Ig2_Sphere_Sphere_ScGeom()],
                               [Ip2_FrictMat_FrictMat_MindlinPhys(en=0.5)],
                               [Law2_ScGeom_MindlinPhys_Mindlin(neverErase=True)])
        bridges = CapillaryBridges(law="willett-numeric", rupture="willett", volume=p.volume,
                                   theta=d.theta, gamma=p.gamma, keep_thread_state=True)
        middle = [loop] + ([bridges.runner()] if variant == "engine" else [])
    mat = O.materials.append(mat)
    for c in centres:
        b = utils.sphere(tuple(c), R, material=mat)
        b.state.mass = d.mass
        O.bodies.append(b)
    O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb()]), *middle,
                 NewtonIntegrator(damping=0.0, gravity=(0, 0, 0))]
    O.dt = d.dt
    O.step()                            # every neighbour pair touches: bridges form
    if scene == "stretched":
        mid = centres.mean(axis=0)
        scale = (2 * R + d.S_r / 2) / (2 * R * (1 - OVERLAP))
        for b, c in zip(O.bodies, centres):
            b.state.pos = tuple(mid + (c - mid) * scale)
            b.state.vel = (0.0, 0.0, 0.0)
    return bridges


def count(variant):
    if variant == "native":
        return sum(1 for i in O.interactions if i.isReal and i.phys.liqBridgeCreated)
    return O.interactions.countReal()


def time_variant(variant, centres, p, d, steps, scene):
    bridges = build(variant, centres, p, d, scene)
    O.run(WARMUP, True)
    before = count(variant)
    own0 = bridges.wall_time if bridges is not None else 0.0
    t0, c0 = time.perf_counter(), time.process_time()
    O.run(steps, True)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    out = {"variant": variant, "scene": scene, "n": len(centres), "steps": steps,
           "us_per_step": wall / steps * 1e6, "cpu_us_per_step": cpu / steps * 1e6,
           "interactions_before": before, "interactions_after": count(variant)}
    if bridges is not None and variant == "engine":
        bridges.check()
        st = bridges.stats()
        out["own_us_per_step"] = (bridges.wall_time - own0) / steps * 1e6
        out["bridges"] = st["bridges"]
        out["rebuilds"] = st["rebuilds"]
        out["ruptured"] = st["ruptured"]
    return out


def main(argv):
    ap = argparse.ArgumentParser(prog="yade -n -x bench/bridges_bench.py",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--ns", type=int, nargs="+", default=[100, 1000, 4000])
    ap.add_argument("--steps-per-n", type=float, default=400000,
                    help="timed steps = this / N (at least 50)")
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--scenes", nargs="+", default=["stretched", "touching"],
                    choices=["stretched", "touching"])
    args = ap.parse_args(argv)
    p = parameters.ChainParams()
    d = parameters.derive(p)
    results = {"engine": "bridges-bench", "overlap_R": OVERLAP, "reps": args.reps, "scenes": {}}
    for scene, n in ((sc, n) for sc in args.scenes for n in args.ns):
        centres = ball(n, p.radius)
        steps = max(50, int(args.steps_per_n / n))
        runs = {v: [] for v in ("native", "engine", "mindlin")}
        for _ in range(args.reps):
            for v in runs:
                runs[v].append(time_variant(v, centres, p, d, steps, scene))
        med = {v: {k: statistics.median(r[k] for r in rs) for k in rs[0]
                   if isinstance(rs[0][k], (int, float))} for v, rs in runs.items()}
        nat, eng, mind = med["native"], med["engine"], med["mindlin"]
        inter = eng["interactions_before"]
        row = {"scene": scene, "n": n, "steps": steps, "interactions": inter,
               "native_bridges": nat["interactions_before"],
               "native_us": nat["us_per_step"], "engine_us": eng["us_per_step"],
               "mindlin_us": mind["us_per_step"], "engine_own_us": eng["own_us_per_step"],
               "native_cpu_us": nat["cpu_us_per_step"], "engine_cpu_us": eng["cpu_us_per_step"],
               "ratio_engine_native": eng["us_per_step"] / nat["us_per_step"],
               "ratio_engine_native_cpu": eng["cpu_us_per_step"] / nat["cpu_us_per_step"],
               "python_us_per_interaction": (eng["us_per_step"] - mind["us_per_step"]) / inter,
               "own_us_per_interaction": eng["own_us_per_step"] / inter,
               "native_us_per_interaction": nat["us_per_step"] / max(nat["interactions_before"],
                                                                    1),
               "bridges_end": eng["bridges"], "rebuilds": eng["rebuilds"],
               "ruptured": eng["ruptured"], "runs": runs}
        results["scenes"].setdefault(scene, {})[str(n)] = row
        print(f"{scene:9s} N = {n:5d}: {inter} interactions; native {row['native_us']:.1f} "
              f"us/step, engine {row['engine_us']:.1f} (Mindlin alone {row['mindlin_us']:.1f}, "
              f"engine's own step {row['engine_own_us']:.1f}); ratio "
              f"{row['ratio_engine_native']:.2f} (CPU {row['ratio_engine_native_cpu']:.2f}); "
              f"{row['python_us_per_interaction']:.3f} us per interaction", file=sys.stderr,
              flush=True)
    print("RESULT-JSON:" + json.dumps(results), flush=True)


if __name__ == "__main__":   # yade -x runs it as __main__; capillarity_bench imports ball()
    main(sys.argv[1:])
