"""Cost per step of YADE's capillary law (with this project's files) vs the CapillaryBridges engine.

    yade -n -x bench/capillarity_bench.py [--ns 1000 4000] [--steps-per-n 200000] [--reps 3]
                                          [--files DIR]

One scene for every variant: N spheres of the project's defaults (R = 1 um,
E = 3.2 GPa, V = 1e-19 m^3 at the gap S0 of the paper's chain at alpha = 3,
theta = 27.5 deg, gamma = 0.0728 N/m) on a hexagonal close packing cut to a
ball (bench/bridges_bench.py's), every neighbour pair at the gap S0 at t = 0,
at rest, no gravity: every neighbour pair has a separated bridge that pulls.
Both capillary variants sit on YADE's Hertz-Mindlin
(Law2_ScGeom_MindlinPhys_Mindlin(neverErase=True)):

  yade-capillarity  Ip2_FrictMat_FrictMat_MindlinCapillaryPhys +
                    Law2_ScGeom_CapillaryPhys_Capillarity at the suction that gives V at
                    S0 (model/suction_chain.py), createDistantMeniscii for the first step;
                    volume-free, pressure-controlled, C++
  bridges           Ip2_FrictMat_FrictMat_MindlinPhys + CapillaryBridges(law="bagheri",
                    volume=V, preform_gap=1.1 S0) in a PyRunner: volume-controlled, Python
  mindlin           Hertz-Mindlin alone (the cost both add to)

Repetitions are interleaved (A B C A B C ...), medians of wall and CPU (process)
time per step over K = steps_per_n / N timed steps after 10 warm-up steps; the
load average (os.getloadavg) at the start and end of each N. The capillary
files are those of a chain run (the files YADE reads in yade-capillarity: ~400
gap blocks); --files adds other sets (e.g. make yade-capillary-files: ~300
blocks; a coarse one), each timed as one more variant, interleaved with the
others: YADE's law scans a file's gap blocks linearly for every interaction.
Prints `RESULT-JSON:{...}`.
"""
import argparse
import inspect
import json
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(inspect.currentframe().f_code.co_filename).resolve().parent
sys.path.insert(0, str(HERE.parent))  # bootstrap: layout.py
import layout  # noqa: E402,F401  (puts the project's folders on sys.path)

import yade  # noqa: E402
from yade import utils  # noqa: E402
from yade.wrapper import (Bo1_Sphere_Aabb, ForceResetter, FrictMat,  # noqa: E402
                          Ig2_Sphere_Sphere_ScGeom, InsertionSortCollider, InteractionLoop,
                          Ip2_FrictMat_FrictMat_MindlinCapillaryPhys,
                          Ip2_FrictMat_FrictMat_MindlinPhys,
                          Law2_ScGeom_CapillaryPhys_Capillarity,
                          Law2_ScGeom_MindlinPhys_Mindlin, NewtonIntegrator)

from bench.bridges_bench import OVERLAP, ball  # noqa: E402
from capillary_bridges import CapillaryBridges  # noqa: E402
from model import parameters, suction_chain  # noqa: E402

O = yade.Omega()
WARMUP = 10


def build(variant, centres, p, d, setup, files):
    """Reset YADE and build `variant` on the spheres at `centres` (touching, overlap
    OVERLAP R), then move them apart so that neighbours are at the gap S0."""
    O.reset()
    R, S0 = p.radius, setup.S0
    f = 1.0 + 1.2 * S0 / (2 * R)
    yade_law = variant.startswith("yade-capillarity")
    if yade_law:
        ip2 = Ip2_FrictMat_FrictMat_MindlinCapillaryPhys(en=0.5)
    else:
        ip2 = Ip2_FrictMat_FrictMat_MindlinPhys(en=0.5)
    loop = InteractionLoop([Ig2_Sphere_Sphere_ScGeom(interactionDetectionFactor=f)], [ip2],
                           [Law2_ScGeom_MindlinPhys_Mindlin(neverErase=True)])
    middle, extra = [loop], None
    if yade_law:
        here = os.getcwd()
        os.chdir(files[variant])
        try:
            extra = Law2_ScGeom_CapillaryPhys_Capillarity(
                capillaryPressure=setup.suction, surfaceTension=p.gamma,
                createDistantMeniscii=True)
        finally:
            os.chdir(here)
        middle.append(extra)
    elif variant == "bridges":
        extra = CapillaryBridges(law="bagheri", rupture="willett", volume=p.volume,
                                 theta=d.theta, gamma=p.gamma, preform_gap=1.1 * S0,
                                 keep_thread_state=True)
        middle.append(extra.runner())
    mat = O.materials.append(FrictMat(density=p.density, young=p.young, poisson=p.poisson,
                                      frictionAngle=0.0))
    mid = centres.mean(axis=0)
    scale = (2 * R + S0) / (2 * R * (1 - OVERLAP))
    for c in centres:
        b = utils.sphere(tuple(mid + (c - mid) * scale), R, material=mat)
        b.state.mass = d.mass
        O.bodies.append(b)
    O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb(aabbEnlargeFactor=f)]),
                 *middle, NewtonIntegrator(damping=0.0, gravity=(0, 0, 0))]
    O.dt = d.dt
    O.step()
    if yade_law:
        extra.createDistantMeniscii = False
    return extra


def bridges_now(variant, extra):
    if variant.startswith("yade-capillarity"):
        return sum(1 for i in O.interactions if i.isReal and i.phys.meniscus)
    if variant == "bridges":
        extra.check()
        return int(extra.stats()["bridges"])
    return 0


def time_variant(variant, centres, p, d, setup, files, steps):
    extra = build(variant, centres, p, d, setup, files)
    O.run(WARMUP, True)
    before = bridges_now(variant, extra)
    t0, c0 = time.perf_counter(), time.process_time()
    O.run(steps, True)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return {"variant": variant, "n": len(centres), "steps": steps,
            "us_per_step": wall / steps * 1e6, "cpu_us_per_step": cpu / steps * 1e6,
            "interactions": O.interactions.countReal(), "bridges_before": before,
            "bridges_after": bridges_now(variant, extra)}


def main(argv):
    ap = argparse.ArgumentParser(prog="yade -n -x bench/capillarity_bench.py",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--ns", type=int, nargs="+", default=[1000, 4000], help="sphere counts")
    ap.add_argument("--steps-per-n", type=float, default=200000,
                    help="timed steps = this / N (at least 20)")
    ap.add_argument("--reps", type=int, default=3, help="interleaved repetitions")
    ap.add_argument("--files", nargs="+", default=[], metavar="DIR",
                    help="more directories of capillary files for theta = 27.5 deg, each a "
                    "variant (the files of a chain run are always one)")
    args = ap.parse_args(argv)
    p = parameters.make(alpha=3.0, capillary=suction_chain.CAPILLARY)
    d = suction_chain.derive(p)
    setup = suction_chain.setup(p)
    tmp = Path(tempfile.mkdtemp(prefix="capillarity-bench-"))
    for name, text in setup.files.items():
        (tmp / name).write_text(text)
    files = {"yade-capillarity": tmp}
    for k, extra_dir in enumerate(args.files):
        files[f"yade-capillarity-{k + 1}"] = Path(extra_dir).resolve()
    blocks = {v: int((Path(f) / "M(r=1)").read_text().split("\n", 2)[1]) for v, f in files.items()}
    variants = tuple(files) + ("bridges", "mindlin")
    source = {v: (str(f) if v != "yade-capillarity" else "a chain run's (model/suction_chain.py)")
              for v, f in files.items()}
    results = {"engine": "capillarity-bench", "files": source, "gap_blocks": blocks,
               "S0": setup.S0,
               "suction_Pa": setup.suction, "reps": args.reps, "sizes": {}}
    try:
        for n in args.ns:
            centres = ball(n, p.radius)
            steps = max(20, int(args.steps_per_n / n))
            load0 = os.getloadavg()
            runs = {v: [] for v in variants}
            for _ in range(args.reps):
                for v in variants:
                    runs[v].append(time_variant(v, centres, p, d, setup, files, steps))
            load1 = os.getloadavg()
            med = {v: {k: statistics.median(r[k] for r in rs) for k in rs[0]
                       if isinstance(rs[0][k], (int, float))} for v, rs in runs.items()}
            y, b, m = med["yade-capillarity"], med["bridges"], med["mindlin"]
            row = {"n": n, "steps": steps, "load_start": load0, "load_end": load1,
                   "bridges": y["bridges_before"], "engine_bridges": b["bridges_before"],
                   "yade_capillarity_us": y["us_per_step"], "bridges_us": b["us_per_step"],
                   "mindlin_us": m["us_per_step"],
                   "yade_capillarity_cpu_us": y["cpu_us_per_step"],
                   "bridges_cpu_us": b["cpu_us_per_step"], "mindlin_cpu_us": m["cpu_us_per_step"],
                   "ratio_bridges_over_yade": b["us_per_step"] / y["us_per_step"],
                   "ratio_bridges_over_yade_cpu": b["cpu_us_per_step"] / y["cpu_us_per_step"],
                   "added_yade_us": y["us_per_step"] - m["us_per_step"],
                   "added_bridges_us": b["us_per_step"] - m["us_per_step"],
                   "file_sets": {v: {"gap_blocks": blocks[v], "us": med[v]["us_per_step"],
                                     "cpu_us": med[v]["cpu_us_per_step"],
                                     "ratio_bridges_over_it": b["us_per_step"] / med[v]["us_per_step"],
                                     "ratio_bridges_over_it_cpu":
                                         b["cpu_us_per_step"] / med[v]["cpu_us_per_step"]}
                                 for v in files},
                   "runs": runs}
            results["sizes"][str(n)] = row
            print(f"N = {n:5d}: {row['bridges']} bridges (engine: {row['engine_bridges']}); "
                  f"yade-capillarity {row['yade_capillarity_us']:.1f} us/step, CapillaryBridges "
                  f"{row['bridges_us']:.1f}, Mindlin alone {row['mindlin_us']:.1f}; ratio "
                  f"{row['ratio_bridges_over_yade']:.2f} (CPU "
                  f"{row['ratio_bridges_over_yade_cpu']:.2f}); load {load0[0]:.2f} -> "
                  f"{load1[0]:.2f}", file=sys.stderr, flush=True)
            for v, fs in row["file_sets"].items():
                print(f"    {v} ({fs['gap_blocks']} gap blocks): {fs['us']:.1f} us/step (CPU "
                      f"{fs['cpu_us']:.1f}); CapillaryBridges / it {fs['ratio_bridges_over_it']:.2f}"
                      f" (CPU {fs['ratio_bridges_over_it_cpu']:.2f})", file=sys.stderr, flush=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print("RESULT-JSON:" + json.dumps(results), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
