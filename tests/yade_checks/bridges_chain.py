"""The chain on YADE's Hertz-Mindlin + CapillaryBridges (engine "yade-mindlin").

usage: yade -n -x bridges_chain.py [chain options, --out DIR required]

Runs mindlin_chain.start_chain through command.main, as chain.py does
for --contact yade-mindlin, with one more handler that records every event
the engine emits; prints the exit status and the recorded events.
"""
import inspect
import sys
from pathlib import Path

sys.path.insert(0, str(Path(inspect.currentframe().f_code.co_filename).resolve().parent))
from _common import emit  # noqa: E402

import mindlin_chain  # noqa: E402
from model import command  # noqa: E402

seen = []


def record(ev):
    seen.append({"kind": ev.kind, "step": ev.step, "time": ev.time, "id1": ev.id1,
                 "id2": ev.id2, "x1": ev.pos1[0], "x2": ev.pos2[0], "gap": ev.gap,
                 "preformed": ev.preformed, "reformed": ev.reformed})


status = command.main(sys.argv[1:], "bridges_chain.py", "yade-mindlin chain (test)",
                      {mindlin_chain.ENGINE: mindlin_chain.start_chain},
                      prepare=lambda *_: {"handlers": [("*", record)]})
emit({"status": status, "events": seen})
