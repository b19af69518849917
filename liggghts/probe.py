"""Two spheres in LIGGGHTS: the force at given gaps, and a collision (tests, docs).

`probe` (LIGGGHTS's own models) and `bagheri_probe` (the project's) put
sphere 1 at x = 0 (fixed), move sphere 2 to each gap in turn and evaluate
the forces with `run 0` (no time step), so a bridge's history carries from
one gap to the next. `collide` lets two free spheres meet head-on at a
relative speed and returns the restitution LIGGGHTS's normal model gives.
"""
import shutil
import tempfile
from pathlib import Path

import numpy as np

from .deck import BOX_RADII, bagheri_header, deck_header
from .laws import CM, DYN, TOUCH_OVERLAP
from .process import SETUP_TIMEOUT, Liggghts


def _run(lines, binary, work, ranks=1, timeout=SETUP_TIMEOUT):
    """Run a deck (list of lines) to its end in `work` (a temporary directory if None);
    returns (work, cleanup) — call cleanup() when its files have been read."""
    own = work is None
    work = Path(tempfile.mkdtemp(prefix="liggghts-probe-")) if own else Path(work)
    lg = Liggghts(work, binary, ranks)
    try:
        lg.send("\n".join(lines) + "\n", timeout, "probe")
    except BaseException:
        lg.close()
        if own:
            shutil.rmtree(work, ignore_errors=True)
        raise
    lg.close(finish=True)
    return work, (lambda: shutil.rmtree(work, ignore_errors=True)) if own else (lambda: None)


def probe(params, setup, gaps, binary, work=None):
    """Forces (N) LIGGGHTS's own model applies between two spheres at the gaps (m), in order.

    easo bridges are first made at contact. Returns the force on sphere 2 toward
    sphere 1 (0: no bridge)."""
    R = setup.R
    gaps = [float(g) * CM for g in gaps]
    lines = deck_header(setup, params, 2, -3 * R, 2 * R + max(gaps + [0.0]) + 3 * R)
    first = 2 * R - TOUCH_OVERLAP * CM if setup.model == "easo" else 2 * R + gaps[0]
    lines += ["create_atoms 1 single 0.0 0.0 0.0 units box",
              f"create_atoms 1 single {first!r} 0.0 0.0 units box",
              f"set atom * diameter {2 * R!r} density {setup.density!r}",
              "group one id 1", "fix frz one freeze", "fix integr all nve/sphere",
              "variable f equal fx[2]",
              "thermo_style custom step atoms", "thermo 1000000000"]
    if setup.model == "easo":
        lines.append("run 0")
    for g in gaps:
        lines += [f"set atom 2 x {2 * R + g!r}", "run 0", 'print "${f}" append forces.txt']
    work, cleanup = _run(lines, binary, work)
    try:
        values = np.array([float(v) for v in (work / "forces.txt").read_text().split()])
    finally:
        cleanup()
    return -values / DYN


def bagheri_probe(params, setup, gaps, binary=None, work=None, cut=False):
    """Forces (N) and bridge states of the project's cohesion model (with hertz/brilliantov)
    between two spheres, sphere 2 at each gap (m) in turn: [(force on sphere 2 toward
    sphere 1, bridgeState, bridgeForce of the pair's history)], exact doubles (dumped with
    %.17g). The first gap is that of the first force evaluation (pre-forming: the
    setup's preformGap); cut=True lists the pair in liquidBridgeCut."""
    R = params.radius
    gaps = [float(g) for g in gaps]
    lines = bagheri_header(setup, params, 2, -BOX_RADII * R,
                           2 * R + max(gaps + [0.0]) + BOX_RADII * R, cut=((1, 2),) if cut else ())
    lines += ["create_atoms 1 single 0.0 0.0 0.0 units box",
              f"create_atoms 1 single {2 * R + gaps[0]!r} 0.0 0.0 units box",
              f"set atom * diameter {2 * R!r}", f"set atom * mass {setup.derived.mass!r}",
              "group one id 1", "fix frz one freeze", "fix integr all nve/sphere",
              "compute pl all pair/gran/local id force history",
              "thermo_style custom step atoms", "thermo 1000000000"]
    for k, g in enumerate(gaps):
        lines += [f"set atom 2 x {2 * R + g!r}",
                  f"dump da all custom 1 a_{k}.txt id fx",
                  'dump_modify da format "%d %.17g" sort id',
                  f"dump dp all local 1 p_{k}.txt c_pl[1] c_pl[2] c_pl[7] c_pl[8]",
                  'dump_modify dp format "%.17g %.17g %.17g %.17g"',
                  "run 0", "undump da", "undump dp"]
    work, cleanup = _run(lines, binary or setup.binary, work)
    out = []
    try:
        for k in range(len(gaps)):
            atoms = (work / f"a_{k}.txt").read_text().splitlines()
            f2 = float(atoms[-1].split()[1])
            pairs = (work / f"p_{k}.txt").read_text().splitlines()[9:]
            if pairs:
                _, _, state, force = map(float, pairs[0].split())
            else:
                state, force = None, 0.0
            out.append((-f2, state, force))
    finally:
        cleanup()
    return out


def collide(params, setup, v, dt, steps, binary=None, work=None, dry=True):
    """Two free spheres meet head-on at relative speed v (m/s) on the project's normal
    model (cohesion off if dry, else cohesion bagheri with the pair cut); after `steps`
    steps of dt (s) returns the restitution -v_rel,after / v (RuntimeError if the spheres
    still touch then)."""
    R = params.radius
    gap = 2e-3 * R                                    # they meet after a few steps
    lines = bagheri_header(setup, params, 2, -BOX_RADII * R - 0.5 * v * dt * steps,
                           4 * R + BOX_RADII * R + 0.5 * v * dt * steps,
                           cut=() if dry else ((1, 2),))
    if dry:  # the normal model alone (a whitelisted combination)
        lines = [ln for ln in lines if not ln.startswith("pair_style")]
        lines.insert(lines.index("pair_coeff * *"),
                     "pair_style gran model hertz/brilliantov tangential no_history")
    lines = [ln for ln in lines if not ln.startswith("timestep")] + [f"timestep {dt!r}"]
    lines += ["create_atoms 1 single 0.0 0.0 0.0 units box",
              f"create_atoms 1 single {2 * R + gap!r} 0.0 0.0 units box",
              f"set atom * diameter {2 * R!r}", f"set atom * mass {setup.derived.mass!r}",
              f"set atom 1 vx {0.5 * v!r}", f"set atom 2 vx {-0.5 * v!r}",
              "fix integr all nve/sphere",
              "thermo_style custom step atoms", "thermo 1000000000",
              f"dump da all custom {int(steps)} ends.txt id x vx",   # steps 0 and `steps`
              'dump_modify da format "%d %.17g %.17g" sort id',
              f"run {int(steps)}"]
    work, cleanup = _run(lines, binary or setup.binary, work, timeout=600)
    try:
        text = (work / "ends.txt").read_text().splitlines()
    finally:
        cleanup()
    (x1, v1), (x2, v2) = [tuple(map(float, ln.split()[1:])) for ln in text[-2:]]
    if not (x2 - x1 > 2 * R and v2 - v1 > 0):
        raise RuntimeError("the collision did not end within the steps given")
    return (v2 - v1) / v
