"""An uncut chain in exact equilibrium: it must stay bit-for-bit at rest.

usage: yade -n -x chain_rest.py N ALPHA STEPS
"""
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
n, alpha, steps = int(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3])
p = parameters.make(n=n, alpha=alpha)
d = parameters.derive(p)
x0 = parameters.initial_positions(p, d)
scene.build_chain(p, d, x0)
engine = BridgeEngine(p, d, intact=np.ones(n - 1, bool))
scene.attach(engine)
O.run(steps, True)
x = np.array([b.state.pos[0] for b in O.bodies])
v = np.array([b.state.vel[0] for b in O.bodies])
emit({"steps": O.iter, "max_abs_dx": float(np.max(np.abs(x - x0))),
      "max_abs_v": float(np.max(np.abs(v))), "done": engine.done})
