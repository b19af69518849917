"""chain.summary / .events / .final of gui.Session before the run has ended (no window):
a Session on a tiny chain that has not run; RESULT-JSON with what the user would see."""
import inspect
import sys
from pathlib import Path

sys.path.insert(0, str(Path(inspect.currentframe().f_code.co_filename).resolve().parent))
from _common import emit  # noqa: E402

from types import SimpleNamespace  # noqa: E402

import numpy as np  # noqa: E402

import gui  # noqa: E402
from model import parameters  # noqa: E402

params = parameters.from_mapping({"n": 5, "alpha": 2})[0]
derived = parameters.derive(params)
engine = SimpleNamespace(eps=np.array(params.front_eps), done=False, steps=0,
                         reached=np.zeros((len(params.front_eps), 4), bool))
chain = gui.Session(engine, params, derived, "/nonexistent/run", lambda m: None, None)
out = {"repr": repr(chain.summary), "bool": bool(chain.summary), "events": str(chain.events)}
for what, use in (("summary", lambda: chain.summary["n_fragments"]),
                  ("events", lambda: chain.events.columns), ("final", lambda: len(chain.final))):
    try:
        use()
        out[what + "_error"] = None
    except RuntimeError as exc:
        out[what + "_error"] = str(exc)
chain.summary = {"n_fragments": 3}
out["after"] = chain.summary["n_fragments"]
chain.ended = True
out["failed"] = repr(chain.final)
emit(out)
