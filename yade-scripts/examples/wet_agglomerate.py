"""A wet agglomerate dropped on a plane: capillary bridges in a 3D YADE scene.

    yade -n -x yade-scripts/examples/wet_agglomerate.py [--steps N] [--out DIR] [options]
    yade yade-scripts/examples/wet_agglomerate.py          # watch it in YADE's GUI

About 300 glass-like beads (radius 0.45-0.5 mm, polydisperse) on a
hexagonal packing cut to a ball, every neighbour pair closer than
--preform-gap joined by a water bridge at t = 0 (volume 0.01 R_eff^3, so every
bridge has its own volume; Bagheri et al. 2024 force, Willett rupture), YADE's
Hertz-Mindlin contact (friction, restitution --restitution at every speed),
gravity. The ball starts just above a plane, falling at --speed; the impact
breaks bridges near the ground, the ball flattens and splits into
liquid-bonded fragments; spheres that touch form new bridges (formed at
contact). What no chain script can do: 3D, polydisperse, per-bridge volumes,
bridges forming and breaking anywhere, a wall.

Writes into --out (default runs/wet-agglomerate):
  events.csv     kind, step, t_s, id1, id2, gap_m, volume_m3, x1_m..z2_m: every
                 formed / ruptured / contact_start / contact_end event (an
                 engine handler writes it)
  bridges.csv    every --stats-every steps: step, t_s, bridges, contacts, formed,
                 ruptured, reformed, fragments, largest_fragment, mean_bridges_per_sphere,
                 z_centre_m, wall_ms (engine's own time per step)
  snapshots.npz  positions, radii and fragment ids at --frames instants (for the picture)
  summary.json   parameters, the engine's counters, the final fragment sizes
  vtk/           with --vtk-every N: ParaView files (spheres.pvd, bridges.pvd;
                 yade-scripts/scene_record.py)
Draw docs/bridges-example.png with
    /usr/bin/python3 yade-scripts/examples/plot_wet_agglomerate.py runs/wet-agglomerate
"""
import argparse
import csv
import inspect
import json
import math
import sys
import time
from pathlib import Path

# YADE exec()s this file in its own globals, where __file__ is YADE's launcher
HERE = Path(inspect.currentframe().f_code.co_filename).resolve().parent
sys.path.insert(0, str(HERE.parents[1]))  # bootstrap: layout.py
import layout  # noqa: E402,F401  (puts the project's folders on sys.path)

import numpy as np  # noqa: E402
import yade  # noqa: E402
import yade.runtime  # noqa: E402
from yade import pack, utils  # noqa: E402
from yade.wrapper import (Bo1_Sphere_Aabb, Bo1_Wall_Aabb, ForceResetter,  # noqa: E402
                          FrictMat, Ig2_Sphere_Sphere_ScGeom, Ig2_Wall_Sphere_ScGeom,
                          InsertionSortCollider, InteractionLoop,
                          Ip2_FrictMat_FrictMat_MindlinPhys, Law2_ScGeom_MindlinPhys_Mindlin,
                          NewtonIntegrator, PyRunner)

import hertz  # noqa: E402
from capillary_bridges import CapillaryBridges, effective_radius  # noqa: E402
from model.clusters import body_clusters  # noqa: E402
from scene_record import SceneRecorder  # noqa: E402
from hertz import mindlin_betan  # noqa: E402
from errors import ParameterError  # noqa: E402

O = yade.Omega()
EVENT_COLUMNS = ("kind", "step", "t_s", "id1", "id2", "gap_m", "volume_m3",
                 "x1_m", "y1_m", "z1_m", "x2_m", "y2_m", "z2_m")
STATS_COLUMNS = ("step", "t_s", "bridges", "contacts", "formed", "ruptured", "reformed",
                 "fragments", "largest_fragment", "mean_bridges_per_sphere", "z_centre_m",
                 "wall_ms")


def parse(argv):
    ap = argparse.ArgumentParser(prog="yade -n -x yade-scripts/examples/wet_agglomerate.py",
                                 description=__doc__.split("\n\n")[1].replace("\n", " "))
    ap.add_argument("--steps", type=int, default=20000, help="time steps to run (default 20000)")
    ap.add_argument("--out", default=str(layout.RUNS / "wet-agglomerate"), help="output folder")
    ap.add_argument("--radius", type=float, default=5e-4, help="largest sphere radius, m")
    ap.add_argument("--ball-radius", type=float, default=8.5,
                    help="agglomerate radius in sphere radii (8.5: about 300 spheres)")
    ap.add_argument("--speed", type=float, default=1.0, help="falling speed at t = 0, m/s")
    ap.add_argument("--young", type=float, default=5e7, help="Young's modulus, Pa")
    ap.add_argument("--restitution", type=float, default=0.5, help="normal restitution")
    ap.add_argument("--volume-ratio", type=float, default=0.01,
                    help="bridge volume / R_eff^3 (Bagheri's fit: 1e-6 ... 0.1)")
    ap.add_argument("--theta-deg", type=float, default=20.0, help="contact angle, degrees")
    ap.add_argument("--preform-gap", type=float, default=0.2,
                    help="bridge every pair closer than this many radii at t = 0")
    ap.add_argument("--reform", action="store_true", help="re-form broken bridges at contact")
    ap.add_argument("--seed", type=int, default=1, help="seed of the radii")
    ap.add_argument("--stats-every", type=int, default=200, help="bridges.csv period, steps")
    ap.add_argument("--frames", type=int, default=8, help="snapshots for the picture")
    ap.add_argument("--vtk-every", type=int, default=0,
                    help="ParaView files (OUT/vtk: spheres.pvd, bridges.pvd) every N steps "
                         "(0: none)")
    args = ap.parse_args(argv)
    if args.vtk_every < 0:
        raise ParameterError("--vtk-every", f"got {args.vtk_every}", "integer >= 0")
    for name in ("steps", "stats_every", "frames"):
        if getattr(args, name) < 1:
            raise ParameterError("--" + name.replace("_", "-"), f"got {getattr(args, name)}",
                                 "integer >= 1")
    for name in ("radius", "ball_radius", "young", "volume_ratio"):
        if not (math.isfinite(getattr(args, name)) and getattr(args, name) > 0):
            raise ParameterError("--" + name.replace("_", "-"), f"got {getattr(args, name)}",
                                 "finite, > 0")
    if not 0 < args.restitution <= 1:
        raise ParameterError("--restitution", f"got {args.restitution}", "0 < e <= 1")
    return args


def build(args, out):
    """The scene; returns (bridges, sphere ids, dt, detection factor)."""
    O.reset()
    r = args.radius
    rng = np.random.default_rng(args.seed)
    centre = (0.0, 0.0, (args.ball_radius + 1.2) * r)
    sp = pack.regularHexa(pack.inSphere(centre, args.ball_radius * r), radius=r, gap=0.01 * r)
    density, poisson, friction = 2500.0, 0.3, 0.3
    mat = O.materials.append(FrictMat(young=args.young, poisson=poisson, density=density,
                                      frictionAngle=math.atan(friction)))
    O.bodies.append(utils.wall((0, 0, 0), axis=2, sense=1, material=mat))
    ids = []
    for s in sp:
        b = utils.sphere(tuple(s.state.pos), r * rng.uniform(0.9, 1.0), material=mat)
        b.state.vel = (0.0, 0.0, -args.speed)
        ids.append(O.bodies.append(b))
    theta = math.radians(args.theta_deg)

    def volume(id1, id2, r1, r2):          # every bridge its own volume
        return args.volume_ratio * float(effective_radius(r1, r2)) ** 3

    bridges = CapillaryBridges(law="bagheri", rupture="willett", volume=volume, theta=theta,
                               gamma=0.072, preform_gap=args.preform_gap * r,
                               reform=args.reform, keep_thread_state=True, label="bridges")
    r_min = 0.9 * r
    f = bridges.detection_factor(r_min, volume=args.volume_ratio * r_min ** 3)
    # the time step: the Hertz contact time of two of the smallest spheres at 4x --speed
    m = density * 4.0 / 3.0 * math.pi * r_min ** 3
    kno = float(hertz.stiffness(args.young, poisson, r_min, r_min))
    dt = float(hertz.contact_time(4 * max(args.speed, 0.1), kno, m / 2)) / 50
    vtk = []
    if args.vtk_every:   # ParaView frames, recorded after the bridge forces of the step
        vtk = [SceneRecorder(bridges, every=args.vtk_every, vtk=out / "vtk", spheres=ids,
                             events=None).runner()]
    O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(aabbEnlargeFactor=f), Bo1_Wall_Aabb()]),
        InteractionLoop([Ig2_Sphere_Sphere_ScGeom(interactionDetectionFactor=f),
                         Ig2_Wall_Sphere_ScGeom()],
                        [Ip2_FrictMat_FrictMat_MindlinPhys(betan=mindlin_betan(args.restitution))],
                        [Law2_ScGeom_MindlinPhys_Mindlin(neverErase=True)]),
        bridges.runner(),
        *vtk,
        PyRunner(command="_agglomerate_monitor.step()", iterPeriod=1, initRun=True,
                 label="agglomerateMonitor"),
        NewtonIntegrator(gravity=(0, 0, -9.81), damping=0.0),
    ]
    O.dt = dt
    return bridges, np.array(ids), dt, f


class Monitor:
    """Statistics, snapshots and the end of the run (a PyRunner after the bridges)."""

    def __init__(self, args, bridges, ids, out):
        self.args, self.bridges, self.ids, self.out = args, bridges, ids, out
        self.stats = open(out / "bridges.csv", "w", newline="")
        self.stats_csv = csv.writer(self.stats)
        self.stats_csv.writerow(STATS_COLUMNS)
        self.frames_at = set(np.linspace(0, args.steps - 1, args.frames).round().astype(int))
        self.frames = []
        self.last_wall = 0.0
        self.done = False

    def fragment_ids(self):
        """Liquid-bonded fragment of every sphere (model/clusters.py)."""
        return body_clusters(self.ids, self.bridges.bridged_pairs())

    def step(self):
        k = O.iter
        try:
            self.bridges.check()
            if k % self.args.stats_every == 0 or k == self.args.steps - 1:
                st = self.bridges.stats()
                frag = self.fragment_ids()
                sizes = np.bincount(frag)
                z = np.mean([O.bodies[int(i)].state.pos[2] for i in self.ids])
                wall = st["wall_time_s"]
                per = (wall - self.last_wall) / max(k - getattr(self, "k_last", 0), 1) * 1e3
                self.last_wall, self.k_last = wall, k
                self.stats_csv.writerow([k, O.time, st["bridges"], st["contacts"], st["formed"],
                                         st["ruptured"], st["reformed"], sizes.size,
                                         int(sizes.max()), 2 * st["bridges"] / self.ids.size, z,
                                         per])
            if k in self.frames_at:
                pos = np.array([O.bodies[int(i)].state.pos for i in self.ids])
                self.frames.append((k, O.time, pos, self.fragment_ids()))
            if k >= self.args.steps - 1:
                self.done = True
                O.pause()
        except Exception as exc:  # never unwind into YADE's loop
            self.error = exc
            self.done = True
            O.pause()


def main(argv):
    try:
        args = parse(argv)
    except ParameterError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    try:
        bridges, ids, dt, factor = build(args, out)
    except ParameterError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    events = open(out / "events.csv", "w", newline="")
    writer = csv.writer(events)
    writer.writerow(EVENT_COLUMNS)

    def log(ev):   # one handler for every kind: the event log
        writer.writerow([ev.kind, ev.step, repr(ev.time), ev.id1, ev.id2, repr(ev.gap),
                         "" if ev.volume is None else repr(ev.volume), *map(repr, ev.pos1),
                         *map(repr, ev.pos2)])
    bridges.on("*", log)
    monitor = Monitor(args, bridges, ids, out)
    import builtins
    builtins._agglomerate_monitor = monitor
    print(f"{ids.size} spheres, dt = {dt:.4g} s, detection factor {factor:.4f}, "
          f"{args.steps} steps", flush=True)
    t0 = time.perf_counter()
    if not yade.runtime.opts.nogui and yade.runtime.hasDisplay:
        from yade import qt
        qt.View()
        O.run()
        return None
    O.run()
    O.wait()
    wall = time.perf_counter() - t0
    events.close()
    monitor.stats.close()
    error = getattr(monitor, "error", None) or bridges.error
    if error is not None:
        print(f"error: {type(error).__name__}: {error}", file=sys.stderr)
        return 3
    frag = monitor.fragment_ids()
    sizes = sorted(np.bincount(frag).tolist(), reverse=True)
    k, t, pos, fr = zip(*monitor.frames)
    np.savez_compressed(out / "snapshots.npz", step=np.array(k), t=np.array(t),
                        pos=np.array(pos), fragment=np.array(fr),
                        radius=np.array([O.bodies[int(i)].shape.radius for i in ids]))
    st = bridges.stats()
    summary = {"spheres": int(ids.size), "steps": O.iter, "dt": dt, "t_end": O.time,
               "wall_time_s": wall, "us_per_step": wall / max(O.iter, 1) * 1e6,
               "engine_us_per_step": st["wall_time_s"] / max(O.iter, 1) * 1e6,
               "detection_factor": factor, "fragment_sizes": sizes, "fragments": len(sizes),
               "bridges": st, "params": vars(args)}
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(f"after {O.iter} steps (t = {O.time:.4g} s, {wall:.1f} s wall, "
          f"{summary['us_per_step']:.0f} us/step): {st['bridges']} bridges; "
          f"{st['preformed']} pre-formed, {st['formed'] - st['preformed']} formed at contact, "
          f"{st['ruptured']} ruptured; {len(sizes)} fragments, largest {sizes[0]} spheres",
          flush=True)
    print(f"output: {out}")
    return 0


status = main(sys.argv[1:])
if status is not None:
    sys.exit(status)
