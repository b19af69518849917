"""Cascade crack in a chain of beads, in YADE.

    yade -n -x yade-scripts/chain.py [options]     # batch: run to the end, write, exit
    yade yade-scripts/chain.py [options]           # GUI: watch the chain move
    yade-batch table yade-scripts/chain.py         # one run per row of a parameter table

n spheres on the x axis joined by liquid bridges, the ends fixed, bridge 1
cut at t = 0; the fragmentation cascade is simulated until every intact
bridge has collapsed (SPEC.md). Forces come from contact-laws/ through the
plugin engine in bridge_engine.py. Exit status: 0 done, 2 bad input
(one line on stderr, nothing written), 3 numerical failure (no summary).
"""
import builtins
import inspect
import os
import sys
from pathlib import Path

# YADE exec()s this file in its own globals, where __file__ is YADE's launcher
ROOT = Path(inspect.currentframe().f_code.co_filename).resolve().parents[1]
for sub in ("contact-laws", "postprocess", "yade-scripts"):
    if str(ROOT / sub) not in sys.path:
        sys.path.insert(0, str(ROOT / sub))

import yade  # noqa: E402
import yade.config  # noqa: E402
import yade.runtime  # noqa: E402
from yade import utils  # noqa: E402
from yade.wrapper import (ForceResetter, FrictMat, NewtonIntegrator, PyRunner,  # noqa: E402
                          VTKRecorder)

import parameters  # noqa: E402
import runio  # noqa: E402
import summary as outcome  # noqa: E402
from bridge_engine import BridgeEngine  # noqa: E402
from errors import NumericalError, ParameterError  # noqa: E402

O = yade.Omega()
ENGINE = "yade"
ENGINE_SLOT = "_bridge_engine"  # the name PyRunner evaluates
PROG = "yade -n -x yade-scripts/chain.py"
DESCRIPTION = __doc__.split("\n\n")[2].replace("\n", " ")


def build_scene(params, derived, x0, vtk_every=0, vtk_prefix=None):
    """Reset YADE and build the chain: spheres, masses, engines, time step.

    Returns the PyRunner slot; the caller puts the BridgeEngine in it.
    """
    O.reset()
    mat = O.materials.append(FrictMat(density=params.density, young=params.young,
                                      poisson=params.poisson, frictionAngle=0.0))
    last = params.n - 1
    for i, x in enumerate(x0):
        body = utils.sphere((float(x), 0.0, 0.0), params.radius, material=mat,
                            fixed=i in (0, last))
        body.state.blockedDOFs = "xyzXYZ" if i in (0, last) else "yzXYZ"
        body.state.mass = derived.mass  # the fast engine uses the same number
        O.bodies.append(body)
    O.dt = derived.dt
    engines = [ForceResetter(),
               PyRunner(command=ENGINE_SLOT + ".step()", iterPeriod=1, initRun=True,
                        label="bridges"),
               NewtonIntegrator(damping=0.0, gravity=(0, 0, 0))]
    if vtk_every:
        engines.append(VTKRecorder(iterPeriod=vtk_every, fileName=str(vtk_prefix),
                                   recorders=["spheres", "velocity"]))
    O.engines = engines


def attach(engine):
    """Make `engine` the one PyRunner calls (PyRunner evaluates a name)."""
    setattr(builtins, ENGINE_SLOT, engine)


def want_gui():
    """Show the GUI? Not with -n, and not under yade-batch (no -n, but no display either)."""
    return not yade.runtime.opts.nogui and yade.runtime.hasDisplay and \
        "YADE_BATCH" not in os.environ


def finisher(writer, out, finalize):
    """The end of a run: finalize(engine) writes it and returns the summary, printed here.

    Any failure (a numerical guard, an exception kept by the engine) aborts
    the writer and marks the engine failed; nothing unwinds into YADE's loop.
    """
    def finish(engine):
        try:
            print(outcome.describe(finalize(engine), out), flush=True)
        except Exception as exc:  # in YADE's loop: report, never unwind into C++
            writer.abort()
            kind = "numerical" if isinstance(exc, NumericalError) else type(exc).__name__
            print(f"error: {kind}: {exc}; nothing written", file=sys.stderr, flush=True)
            engine.failed = True
    return finish


def run_to_end(engine, writer, finish):
    """Run YADE until `engine` (in the PyRunner slot) has ended; the exit status.

    With the GUI it returns None at once: the run finishes, and `finish`
    writes, in YADE's loop while the user watches.
    """
    engine.failed = False
    attach(engine)
    if want_gui():
        from yade import qt
        engine.on_finish = finish
        qt.View()
        O.run()
        return None
    try:
        O.run()
        O.wait()
    except KeyboardInterrupt:
        writer.abort()
        print("interrupted: nothing written", file=sys.stderr)
        return 130
    if not engine.done:
        writer.abort()
        print("error: run stopped before the end; nothing written", file=sys.stderr)
        return 3
    finish(engine)
    return 3 if engine.failed else 0


def main(argv):
    try:
        params, output = parameters.parse_args(argv, PROG, DESCRIPTION)
        derived = parameters.derive(params)
        out = Path(output.out) if output.out else outcome.default_out(params, ENGINE)
        parameters.check_writable(out)
    except ParameterError as exc:
        parameters.fail(exc)
        return 2
    dt_source = (f"auto: Hertz contact time / {parameters.DT_FRACTION}" if derived.dt_auto
                 else "given")
    print(f"time step dt = {derived.dt:.6g} s ({dt_source}), "
          f"effective alpha = {derived.alpha:.9g}", flush=True)
    writer = runio.RunWriter(out)
    build_scene(params, derived, parameters.initial_positions(params, derived),
                output.vtk_every, writer.vtk_dir / "chain-" if output.vtk_every else None)
    versions = runio.versions(yade=yade.config.version)
    finish = finisher(writer, out, lambda engine: outcome.finalize(
        writer, params, derived, ENGINE, engine.result(), versions, output.picture))
    engine = BridgeEngine(params, derived, writer, snapshot_every=output.snapshot_every)
    return run_to_end(engine, writer, finish)


if __name__ == "__main__":
    status = main(sys.argv[1:])
    if status is not None:
        sys.exit(status)
