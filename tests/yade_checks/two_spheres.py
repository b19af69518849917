"""Two spheres in YADE with the plugin engine: pull-apart, collision, energy.

usage: yade -n -x two_spheres.py pull|collide|energy [options]
"""
import dataclasses
import inspect
import sys
from pathlib import Path

sys.path.insert(0, str(Path(inspect.currentframe().f_code.co_filename).resolve().parent))
from _common import emit  # noqa: E402

import numpy as np  # noqa: E402
from yade.wrapper import Omega  # noqa: E402

import scene  # noqa: E402
from model import parameters  # noqa: E402
from bridge_engine import BridgeEngine  # noqa: E402

O = Omega()
mode = sys.argv[1]


class FreeFlight(BridgeEngine):
    """Never ends on collapse: the tests stop the run themselves."""

    def collapsed(self, S):
        return False


def make_scene(params, x0, intact, free=()):
    p = dataclasses.replace(params, n=len(x0))
    d = parameters.derive(p)
    scene.build_chain(p, d, np.asarray(x0, float))
    for i in free:
        O.bodies[i].state.blockedDOFs = "yzXYZ"
    engine = FreeFlight(p, d, intact=intact)
    scene.attach(engine)
    return p, d, engine


if mode == "pull":
    # sphere 2 moves away at constant speed (kinematic); force read at every step
    p, d, engine = make_scene(parameters.ChainParams(dt=1e-10), [0.0, 2e-6 - 1e-8], [True])
    speed = 1.0
    O.bodies[1].state.vel = (speed, 0, 0)
    gaps, forces = [], []
    for _ in range(8000):
        gaps.append(O.bodies[1].state.pos[0] - O.bodies[0].state.pos[0] - 2 * p.radius)
        O.step()
        forces.append(-O.forces.f(1)[0])
    emit({"gap": gaps, "force": forces, "S_r": d.S_r, "rupture_t": engine.rupture_t[0],
          "gap0": gaps[0], "speed": speed, "dt": d.dt, "contact_force": d.contact_force})
elif mode == "collide":
    v_imp, A, dt_fraction = float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
    t_c = parameters.derive(parameters.ChainParams()).t_contact
    p, d, engine = make_scene(parameters.ChainParams(dissipation=A, dt=t_c / dt_fraction),
                         [0.0, 2e-6 + 1e-9], [False], free=(0, 1))
    O.bodies[0].state.vel = (v_imp / 2, 0, 0)
    O.bodies[1].state.vel = (-v_imp / 2, 0, 0)
    touched = False
    for _ in range(200000):
        O.step()
        gap = O.bodies[1].state.pos[0] - O.bodies[0].state.pos[0] - 2 * p.radius
        touched = touched or gap < 0
        if touched and gap > 1e-9:
            break
    rel = O.bodies[1].state.vel[0] - O.bodies[0].state.vel[0]
    emit({"e": rel / v_imp, "rho": d.rho, "m_eff": d.m_eff, "dt": d.dt})
elif mode == "energy":
    n, dt = int(sys.argv[2]), float(sys.argv[3])
    p0 = parameters.ChainParams(n=n, alpha=1.5, dissipation=0.0, dt=dt)
    d0 = parameters.derive(p0)
    intact = np.ones(n - 1, bool)
    intact[0] = False
    p, d, engine = make_scene(p0, parameters.initial_positions(p0, d0), intact)
    xs, vs = [], []
    for _ in range(int(sys.argv[4])):
        xs.append([b.state.pos[0] for b in O.bodies])
        vs.append([b.state.vel[0] for b in O.bodies])
        O.step()
    emit({"x": xs, "v": vs, "mass": d.mass, "radius": p.radius, "S_r": d.S_r,
          "ruptured": int(np.isfinite(engine.rupture_t[1:]).sum())})
