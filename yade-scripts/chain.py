"""Cascade crack in a chain of beads, in YADE.

    yade -n -x yade-scripts/chain.py [options]     # batch: run to the end, write, exit
    yade yade-scripts/chain.py [options]           # GUI: watch the chain move
    yade-batch table yade-scripts/chain.py         # one run per row of a parameter table

n spheres on the x axis joined by liquid bridges, the ends fixed, bridge 1
cut at t = 0; the fragmentation cascade is simulated until every intact
bridge has collapsed (SPEC.md). Forces come from contact-laws/ through the
plugin engine in bridge_engine.py (--contact yade-mindlin: YADE's own
Hertz-Mindlin contact with capillary_bridges.py, engine "yade-mindlin",
mindlin_chain.py; --contact yade-capillarity: YADE's own capillary law with this
project's capillary files, engine "yade-capillarity", capillarity_chain.py).
Exit status: 0 done, 1 output failed, 2 bad input (one line on stderr,
nothing written), 3 numerical failure.
"""
import inspect
import sys
from pathlib import Path

# YADE exec()s this file in its own globals, where __file__ is YADE's launcher
HERE = Path(inspect.currentframe().f_code.co_filename).resolve().parent
sys.path.insert(0, str(HERE.parent))  # bootstrap: layout.py
import layout  # noqa: E402,F401  (puts the project's folders on sys.path)

import yade.config  # noqa: E402

from model import command  # noqa: E402
import gui  # noqa: E402
from model import outcome, parameters, provenance, rundir  # noqa: E402
import scene  # noqa: E402
import capillarity_chain  # noqa: E402
import mindlin_chain  # noqa: E402
from bridge_engine import BridgeEngine  # noqa: E402

ENGINE = "yade"
PROG = "yade -n -x yade-scripts/chain.py"
DESCRIPTION = __doc__.split("\n\n")[2].replace("\n", " ")


def start(params, derived, output, out, _prepared=None):
    """Build the scene, attach the plugin engine and run it; the exit status."""
    print(command.header(derived), flush=True)
    writer = rundir.RunWriter(out, output.snapshot_format)
    scene.build_chain(params, derived, parameters.initial_positions(params, derived),
                      output.vtk_every, writer.vtk_dir / "chain-" if output.vtk_every else None)
    versions = provenance.versions(yade=yade.config.version)
    draw = command.drawer(output)
    finish = scene.finisher(writer, out, lambda engine: outcome.finalize(
        writer, params, derived, ENGINE, engine.result(), versions, draw), outcome.describe)
    engine = BridgeEngine(params, derived, writer, snapshot_every=output.snapshot_every)
    return scene.run(engine, writer, finish, watch=lambda monitor, done: gui.watch(
        monitor, params, derived, out, done, output.gui_speed))


def main(argv):
    """--contact picks the engine (model/engines.py): hertz, the plugin (default),
    yade-mindlin, YADE's Hertz-Mindlin with this project's capillary bridges, or
    yade-capillarity, YADE's own capillary law with this project's capillary files."""
    return command.main(argv, PROG, DESCRIPTION, {ENGINE: start,
                                                  mindlin_chain.ENGINE: mindlin_chain.start_chain,
                                                  capillarity_chain.ENGINE:
                                                  capillarity_chain.start})


if __name__ == "__main__":
    status = main(sys.argv[1:])
    if status is not None:
        sys.exit(status)
