"""The YADE-native chain (yade-scripts/native_chain.py) at t = 0.

usage: yade -n -x native_t0.py N ALPHA LAW STEPS

Builds the native scene twice with YADE's own ViscElCapMat bridges:
  uncut: all n - 1 bridges; after step 0 (YADE's own forces) the net force on
         every interior sphere, every bridge force, YADE's sCrit, and after
         STEPS steps the largest displacement and speed (exact equilibrium:
         both must be 0.0);
  cut:   bridge 1 erased as in a run; the net forces at step 0.
"""
import inspect
import sys
from pathlib import Path

sys.path.insert(0, str(Path(inspect.currentframe().f_code.co_filename).resolve().parent))
from _common import emit  # noqa: E402

import numpy as np  # noqa: E402
from yade.wrapper import Omega  # noqa: E402

import scene  # noqa: E402
import native_chain  # noqa: E402
from model import parameters  # noqa: E402

O = Omega()
n, alpha, law, steps = int(sys.argv[1]), float(sys.argv[2]), sys.argv[3], int(sys.argv[4])
p, _ = native_chain.parse(["--n", str(n), "--alpha", str(alpha), "--capillary", law], environ={})
d = parameters.derive(p)
c = native_chain.contact_parameters(p, d)
x0 = parameters.initial_positions(p, d)
out = {"S0": d.S0, "S_r": d.S_r, "params": {"n": n, "alpha": alpha, "law": law,
                                              "volume": p.volume, "radius": p.radius,
                                              "theta": d.theta, "gamma": p.gamma}}

for label, cut in (("uncut", ()), ("cut", (0,))):
    native_chain.build_scene(p, d, x0, c, cut=cut)
    monitor = native_chain.NativeMonitor(p, d, c, writer=None, cut=cut)
    scene.attach(monitor)
    O.run(1, True)  # step 0: YADE computes the forces at x0, the monitor checks them
    forces = [O.forces.f(i, True)[0] for i in range(n)]
    bridges = {}
    for i in range(n - 1):
        if O.interactions.has(i, i + 1, True):
            I = O.interactions[i, i + 1]
            bridges[i + 1] = {"force": abs(I.phys.normalForce[0]),
                              "penetrationDepth": I.geom.penetrationDepth,
                              "sCrit": I.phys.sCrit, "liqBridgeCreated": I.phys.liqBridgeCreated}
    res = {"net_force": forces, "bridges": bridges, "monitor_t0": monitor.t0}
    if label == "uncut":
        O.run(steps - 1, True)
        x = np.array([b.state.pos[0] for b in O.bodies])
        v = np.array([b.state.vel[0] for b in O.bodies])
        res.update(steps=O.iter, max_abs_dx=float(np.max(np.abs(x - x0))),
                   max_abs_v=float(np.max(np.abs(v))))
    out[label] = res
emit(out)
