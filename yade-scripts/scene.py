"""Building a chain in YADE and running it to its end: shared by every YADE script.

The plugin chain (chain.py), the plain-YADE chain (native_chain.py), the
tests and the benchmarks build their scenes from these pieces, so the
spheres, masses, fixed ends, time step and engine order are the same
everywhere: O.engines = [ForceResetter, <middle engines>, PyRunner(monitor),
(ChainRecorder: ParaView files), NewtonIntegrator].
"""
import builtins
import os
import sys
from pathlib import Path

import yade
import yade.runtime
from yade import utils
from yade.wrapper import ForceResetter, NewtonIntegrator, PyRunner

from model import command
from scene_record import ChainRecorder
from errors import NumericalError, ParameterError

O = yade.Omega()
MONITOR_SLOT = "_chain_monitor"  # the builtins name PyRunner evaluates


def require_absolute_positions(params, _derived=None, _output=None):
    """ParameterError for --positions displacements: YADE integrates absolute positions."""
    if params.positions != "absolute":
        raise ParameterError("--positions", f"{params.positions}: YADE integrates absolute "
                             "positions", "absolute (displacements: fast engine)")


def add_spheres(params, derived, positions, material):
    """Spheres of radius R at (x, 0, 0) for x in `positions`, mass m; the ends fixed,
    the others free along x only."""
    last = len(positions) - 1
    for i, x in enumerate(positions):
        body = utils.sphere((float(x), 0.0, 0.0), params.radius, material=material,
                            fixed=i in (0, last))
        body.state.blockedDOFs = "xyzXYZ" if i in (0, last) else "yzXYZ"
        body.state.mass = derived.mass  # the fast engine uses the same number
        O.bodies.append(body)


def set_engines(derived, middle=(), label="monitor", vtk_every=0, vtk_prefix=None):
    """O.dt and O.engines: ForceResetter, `middle`, the monitor's PyRunner (labelled
    `label`), the ParaView recorder if asked (vtk_every steps, files vtk_prefix*: spheres
    with fragment ids, intact bridges with force, gap, volume; scene_record.ChainRecorder)
    and NewtonIntegrator without damping or gravity."""
    O.dt = derived.dt
    engines = [ForceResetter(), *middle,
               PyRunner(command=MONITOR_SLOT + ".step()", iterPeriod=1, initRun=True,
                        label=label)]
    if vtk_every:
        prefix = Path(vtk_prefix)
        engines.append(ChainRecorder(prefix.parent, prefix.name, vtk_every,
                                     lambda: getattr(builtins, MONITOR_SLOT)).runner())
    O.engines = engines + [NewtonIntegrator(damping=0.0, gravity=(0, 0, 0))]


def build_chain(params, derived, x0, vtk_every=0, vtk_prefix=None):
    """Reset YADE and build the plugin's chain at positions x0 (m); the caller
    attaches the BridgeEngine (no YADE contact law: the plugin computes the forces)."""
    from yade.wrapper import FrictMat
    O.reset()
    mat = O.materials.append(FrictMat(density=params.density, young=params.young,
                                      poisson=params.poisson, frictionAngle=0.0))
    add_spheres(params, derived, x0, mat)
    set_engines(derived, label="bridges", vtk_every=vtk_every, vtk_prefix=vtk_prefix)


def attach(monitor):
    """Make `monitor` the one the PyRunner calls (PyRunner evaluates a name)."""
    setattr(builtins, MONITOR_SLOT, monitor)


def want_gui():
    """Show the GUI? Not with -n, and not under yade-batch (no -n, but no display either)."""
    return (not yade.runtime.opts.nogui and yade.runtime.hasDisplay
            and "YADE_BATCH" not in os.environ)


def finisher(writer, out, finalize, describe):
    """The end of a run: finalize(monitor) writes it and returns the summary, which
    describe(summary, out) turns into the printed text.

    Any failure (a numerical guard, an exception kept by the monitor, a full
    disk) aborts the writer and sets monitor.failed to the exit status (3
    numerical, 1 otherwise); nothing unwinds into YADE's loop.
    """
    def finish(monitor):
        try:
            summary = finalize(monitor)
        except Exception as exc:  # in YADE's loop: report, never unwind into C++
            writer.abort()
            if isinstance(exc, NumericalError):
                what, monitor.failed = f"numerical: {exc}", 3
            elif isinstance(exc, OSError):
                what, monitor.failed = f"--out: cannot write {out}: {exc.strerror or exc}", 1
            else:
                what, monitor.failed = f"{type(exc).__name__}: {exc}", 1
            print(f"error: {what}; nothing written", file=sys.stderr, flush=True)
            return None
        print(describe(summary, out), flush=True)
        return summary
    return finish


def _plain_view(monitor, finish):
    from yade import qt
    monitor.on_finish = finish
    qt.View()
    O.run()


def run(monitor, writer, finish, watch=None):
    """Run YADE until `monitor` (attached here) has ended; returns the exit status.

    With the GUI it returns None at once: watch(monitor, finish) (default:
    a plain 3D view) opens the views and starts the run, which finishes, and
    `finish` writes, in YADE's loop while the user watches.
    """
    monitor.failed = 0
    attach(monitor)
    if want_gui():
        (watch or _plain_view)(monitor, finish)
        return None
    try:
        O.run()
        O.wait()
    except KeyboardInterrupt as exc:  # SIGINT, and SIGTERM/SIGHUP (command.handle_signals)
        O.pause()
        writer.abort()
        return command.interrupted(exc)
    if not monitor.done:
        writer.abort()
        print("error: run stopped before the end; nothing written", file=sys.stderr)
        return 3
    finish(monitor)
    return monitor.failed
