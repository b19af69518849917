"""Two spheres in YADE with CapillaryBridges on Hertz-Mindlin: force, rupture, formation.

usage: yade -n -x bridges_two.py

Every case is a pair of spheres in 3D; sphere 0 fixed, sphere 1 driven
kinematically (all DOFs blocked, velocity set) along a random direction, so
the engine's force can be read with O.forces.f after each step and compared
with the law at the gap of that step. Prints one RESULT-JSON with a block per
case.
"""
import inspect
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(inspect.currentframe().f_code.co_filename).resolve().parent))
from _common import emit  # noqa: E402

import numpy as np  # noqa: E402
from yade import utils  # noqa: E402
from yade.wrapper import (Bo1_Sphere_Aabb, ForceResetter, FrictMat,  # noqa: E402
                          Ig2_Sphere_Sphere_ScGeom, InsertionSortCollider, InteractionLoop,
                          Ip2_FrictMat_FrictMat_MindlinPhys, Law2_ScGeom_MindlinPhys_Mindlin,
                          NewtonIntegrator, Omega)

import capillary  # noqa: E402
import young_laplace  # noqa: E402
from capillary_bridges import CapillaryBridges, effective_radius  # noqa: E402
from hertz import mindlin_betan, mindlin_restitution  # noqa: E402
from errors import ParameterError  # noqa: E402

O = Omega()
V, THETA, GAMMA = 1e-19, math.radians(27.5), 0.0728
DT = 5e-10
rng = np.random.default_rng(20240515)


def direction():
    n = rng.normal(size=3)
    return n / np.linalg.norm(n)


def scene(bridges, r1, r2, gap0, n, factor=None, never_erase=True, free=False, ip2=None):
    """Reset; sphere 0 at a random point, sphere 1 at gap0 along n; returns nothing."""
    O.reset()
    O.materials.append(FrictMat(young=3.2e9, poisson=0.3, density=1050, frictionAngle=0.0))
    f = factor if factor is not None else bridges.detection_factor(min(r1, r2))
    c0 = rng.uniform(-5e-6, 5e-6, 3)
    O.bodies.append(utils.sphere(tuple(c0), r1, fixed=not free))
    O.bodies.append(utils.sphere(tuple(c0 + n * (r1 + r2 + gap0)), r2, fixed=not free))
    for b in O.bodies:
        b.state.blockedDOFs = "XYZ" if free else "xyzXYZ"
    ip2 = ip2 or Ip2_FrictMat_FrictMat_MindlinPhys()
    O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb(aabbEnlargeFactor=f)]),
                 InteractionLoop([Ig2_Sphere_Sphere_ScGeom(interactionDetectionFactor=f)], [ip2],
                                 [Law2_ScGeom_MindlinPhys_Mindlin(neverErase=never_erase)]),
                 bridges.runner(), NewtonIntegrator(gravity=(0, 0, 0), damping=0.0)]
    O.dt = DT
    return f


def state():
    p0, p1 = (np.array(O.bodies[i].state.pos) for i in (0, 1))
    return p0, p1


def record(bridges, steps, r1, r2, control=None):
    """Per step: gap and unit vector before the step, forces on both spheres after it."""
    gaps, normals, f0, f1, real = [], [], [], [], []
    for k in range(steps):
        p0, p1 = state()
        d = p1 - p0
        gaps.append(float(np.linalg.norm(d) - r1 - r2))
        normals.append((d / np.linalg.norm(d)).tolist())
        if control is not None:
            control(k, gaps[-1])
        O.step()
        f0.append(list(O.forces.f(0)))
        f1.append(list(O.forces.f(1)))
        real.append(bool(O.interactions.has(0, 1, True)))
        if bridges.error is not None:
            break
    return {"gap": gaps, "normal": normals, "f0": f0, "f1": f1, "real": real}


def pull(law, rupture, r1=1e-6, r2=1e-6, speed=1.0):
    """Bridge pre-formed at gap 5e-8 m, sphere 1 pulled away at `speed` until past S_r."""
    bridges = CapillaryBridges(law=law, rupture=rupture, volume=V, theta=THETA, gamma=GAMMA,
                               preform_gap=1e-7)
    events = []
    bridges.on("*", events.append)
    n = direction()
    scene(bridges, r1, r2, 5e-8, n)
    O.bodies[1].state.vel = tuple(n * speed)
    R = float(effective_radius(r1, r2))
    s_r = bridges.rupture_distance(r1, r2)
    steps = int((s_r - 5e-8) / (speed * DT)) + 40
    out = record(bridges, steps, r1, r2)
    bridges.check()
    S = np.array(out["gap"])
    table = None
    if law == "young-laplace":
        grid = np.linspace(0.0, s_r, 2001)
        table = np.vstack([grid, young_laplace.force_curve(grid, V, R, THETA, GAMMA)])
    expected = capillary.force(S, law, V, R, THETA, GAMMA, table)
    if rupture == "young-laplace":
        s_r_law = young_laplace.rupture_distance(V, R, THETA)
    else:
        s_r_law = capillary.rupture_distance(V, R, THETA, rupture)
    out.update(law=law, rupture=rupture, r1=r1, r2=r2, R_eff=R, S_r=s_r, S_r_law=float(s_r_law),
               expected=expected.tolist(), speed=speed, dt=DT,
               events=[{"kind": e.kind, "step": e.step, "time": e.time, "gap": e.gap,
                        "preformed": e.preformed} for e in events],
               stats=bridges.stats())
    if law == "young-laplace":
        probe = S[(S > 0) & (S < s_r)][::50]
        out["yl_direct"] = {"gap": probe.tolist(), "force": young_laplace.force_curve(
            np.sort(probe), V, R, THETA, GAMMA).tolist()}
    return out


def approach(reform, form_at_contact=True, far=True):
    """Sphere 1 approaches from 0.5 S_r (inside YADE's detection distance, no bridge),
    touches, is pulled away past S_r (and, if far, beyond the detection distance, so the
    engine erases the interaction), comes back to 0.5 S_r (YADE re-creates the
    interaction), waits, touches again, and leaves once more."""
    bridges = CapillaryBridges(law="bagheri", rupture="willett", volume=V, theta=THETA,
                               gamma=GAMMA, form_at_contact=form_at_contact, reform=reform)
    events = []
    bridges.on("*", events.append)
    n = direction()
    R = 1e-6
    s_r = bridges.rupture_distance(R)
    f = scene(bridges, R, R, 0.5 * s_r, n)
    detect = (f - 1) * 2 * R
    v = 2.0
    phase = {"p": 0, "wait": 0}
    marks = {}

    def control(k, gap):
        p = phase["p"]
        if p == 0:                       # approach to contact
            vel = -v
            if gap < -2e-9:
                phase["p"], vel = 1, v
                marks["first_contact"] = k
        elif p == 1:                     # away beyond rupture (and beyond detection)
            vel = v
            if gap > (1.5 * detect if far else 0.5 * (s_r + detect)):
                phase["p"], vel = 2, -v
                marks["far"] = k
        elif p == 2:                     # back to 0.5 S_r, no contact
            vel = -v
            if gap < 0.5 * s_r:
                phase["p"], vel = 3, 0.0
                marks["back"] = k
        elif p == 3:                     # wait there: the interaction is real again
            vel = 0.0
            phase["wait"] += 1
            if phase["wait"] > 50:
                phase["p"], vel = 4, -v
                marks["wait_real"] = bool(O.interactions.has(0, 1, True))
                marks["wait_state"] = bridges.state(0, 1)
        elif p == 4:                     # touch again
            vel = -v
            if gap < -2e-9:
                phase["p"], vel = 5, v
                marks["second_contact"] = k
        else:                            # and leave
            vel = v
        O.bodies[1].state.vel = tuple(n * vel)

    out = record(bridges, 4000, R, R, control)
    bridges.check()
    out.update(reform=reform, form_at_contact=form_at_contact, S_r=s_r, detect=detect,
               marks=marks, events=[{"kind": e.kind, "step": e.step, "gap": e.gap,
                                     "reformed": e.reformed, "preformed": e.preformed}
                                    for e in events],
               stats=bridges.stats(), final_state=bridges.state(0, 1))
    return out


def collide(v_imp, e_target, use_en=False):
    """Two free spheres colliding at v_imp under YADE's Mindlin with betan =
    mindlin_betan(e) (or en = e: YADE's own Thornton 2013 calibration)."""
    betan = mindlin_betan(e_target)
    bridges = CapillaryBridges(law="bagheri", form_at_contact=False)
    n = direction()
    R = 1e-6
    ip2 = (Ip2_FrictMat_FrictMat_MindlinPhys(en=e_target) if use_en
           else Ip2_FrictMat_FrictMat_MindlinPhys(betan=betan))
    scene(bridges, R, R, 1e-9, n, factor=1.0, free=True, ip2=ip2)
    m = O.bodies[0].state.mass
    # the contact time at v_imp is ~3.2 (m_eff^2 / (kno^2 v))^(1/5): 1/200 of it per step
    kno = 2 * 3.2e9 * math.sqrt(R / 2) / (3 * (1 - 0.09))
    O.dt = 3.2 * ((m / 2) ** 2 / (kno ** 2 * v_imp)) ** 0.2 / 400
    O.bodies[0].state.vel = tuple(n * v_imp / 2)
    O.bodies[1].state.vel = tuple(-n * v_imp / 2)
    touched = False
    yade_betan = None
    for _ in range(100000):
        O.step()
        if yade_betan is None and O.interactions.has(0, 1, True):
            yade_betan = float(O.interactions[0, 1].phys.betan)
        p0, p1 = state()
        gap = np.linalg.norm(p1 - p0) - 2 * R
        touched = touched or gap < 0
        if touched and gap > 1e-9:
            break
    rel = np.dot(np.array(O.bodies[1].state.vel) - np.array(O.bodies[0].state.vel), n)
    return {"v": v_imp, "use_en": use_en, "betan": betan, "betan_yade": yade_betan,
            "e_model": mindlin_restitution(betan), "e_target": e_target,
            "e_yade": float(rel / v_imp)}


def errors():
    """One-line ParameterErrors, and an error inside the loop kept, not unwound."""
    out = {}
    for name, kw in (("law", {"law": "kelvin"}), ("rupture", {"rupture": "x"}),
                     ("theta", {"theta": 27.5}), ("volume", {"volume": -1.0}),
                     ("gamma", {"gamma": float("nan")}),
                     ("domain", {"volume": 1e-18, "radius": 1e-6}),
                     ("kind", None)):
        try:
            if kw is None:
                CapillaryBridges().on("explosion", print)
            else:
                CapillaryBridges(**kw)
            out[name] = None
        except ParameterError as exc:
            out[name] = str(exc)
    # extrapolation allowed: a warning, no error
    import warnings
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        CapillaryBridges(volume=1e-18, radius=1e-6, allow_extrapolation=True)
    out["extrapolation_warnings"] = [str(w.message) for w in caught]
    # neverErase=False: refused at the first step, the run paused, nothing unwound
    bridges = CapillaryBridges(preform_gap=1e-7)
    scene(bridges, 1e-6, 1e-6, 5e-8, direction(), never_erase=False)
    O.run(10, True)
    out["never_erase"] = {"error": str(bridges.error), "iter": O.iter}
    return out


result = {"pull": [pull(law, rupture) for law, rupture in (
    ("bagheri", "willett"), ("willett-numeric", "willett"), ("willett-analytic", "willett"),
    ("rabinovich", "willett"), ("young-laplace", "young-laplace"), ("bagheri", "lian"),
    ("young-laplace", "lian"))]}
result["unequal"] = pull("bagheri", "willett", r1=1e-6, r2=2.5e-6)
result["unequal_willett"] = pull("willett-numeric", "willett", r1=2e-6, r2=0.8e-6)
result["approach"] = approach(reform=False)
result["approach_reform"] = approach(reform=True)
result["approach_near"] = approach(reform=False, far=False)
result["never"] = approach(reform=False, form_at_contact=False)
e_ref = 0.3153
result["collide"] = [collide(v, e_ref, use_en) for v in (1.0, 8.9) for use_en in (False, True)]
result["errors"] = errors()
emit(result)
