"""The main() of every chain entry point (yade-scripts/chain.py, native_chain.py,
fast_engine/fast_chain.py): parse, derive, check the run directory, run, exit status.

Exit status: 0 done, 1 the environment failed (e.g. the disk), 2 bad input
(one line `error: <option>: <what> (valid: ...)` on stderr, nothing
written), 3 numerical failure (no run directory), 128 + N interrupted by signal N (SIGINT, SIGTERM, SIGHUP).
"""
import os
import signal
import sys
import warnings
from pathlib import Path

from . import engines, options, outcome, parameters
from errors import ParameterError


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP: handled like Ctrl-C (the run is aborted, nothing written)."""

    def __init__(self, signum):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _terminate(signum, _frame):
    raise Terminated(signum)


def handle_signals():
    """Make SIGTERM and SIGHUP abort a run as SIGINT does (main thread only), and print
    warnings as one line `warning: <message>`."""
    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, _terminate)
    warnings.formatwarning = lambda message, *_args, **_kw: f"warning: {message}\n"


def interrupted(exc):
    """Print the interruption line; the exit status (128 + signal number)."""
    signum = getattr(exc, "signum", signal.SIGINT)
    print(f"interrupted ({signal.Signals(signum).name}): nothing written", file=sys.stderr,
          flush=True)
    return 128 + signum


def header(derived, more=""):
    """The first line every run prints: time step and effective alpha."""
    source = (f"auto: Hertz contact time / {parameters.DT_FRACTION}" if derived.dt_auto
              else "given")
    return (f"time step dt = {derived.dt:.6g} s ({source}), effective alpha = "
            f"{derived.alpha:.9g}" + (f", {more}" if more else ""))


def drawer(output):
    """picture.final_picture when --picture asks for final.png, else None (outcome.finalize's
    `draw`; matplotlib is loaded only then)."""
    if not output.picture:
        return None
    from .picture import final_picture
    return final_picture


def main(argv, prog, description, starts, prepare=None):
    """Run one chain from the command line `argv`; returns the exit status (or None
    when the run goes on in YADE's GUI).

    starts: {engine name: start} of the engines this command runs (model/engines.py;
    with several, their selector option picks one); start(params, derived, output,
    out, prepared) runs the chain and returns the exit status. prepare(params,
    derived, output, engine) -> anything the engine needs, may raise ParameterError.
    """
    handle_signals()
    try:
        os.getcwd()
    except OSError:
        print("error: working directory: it no longer exists (valid: run from an existing "
              "directory)", file=sys.stderr)
        return 2
    try:
        family = [engines.engine(name) for name in starts]
        params, output, engine = options.parse_args(argv, prog, description, family=family)
        start = starts[engine.name]
        derived = engine.derive(params)
        parameters.check_work(params, derived, output.max_work)
        out = Path(output.out) if output.out else outcome.default_out(params, engine.name)
        parameters.check_writable(out)
        prepared = prepare(params, derived, output, engine) if prepare is not None else None
    except ParameterError as exc:
        options.fail(exc)
        return 2
    except KeyboardInterrupt as exc:   # a signal while deriving (some engines take seconds)
        return interrupted(exc)
    try:
        return start(params, derived, output, out, prepared)
    except KeyboardInterrupt as exc:
        return interrupted(exc)
    except OSError as exc:
        print(f"error: --out: cannot write {out}: {exc.strerror or exc}; nothing written",
              file=sys.stderr)
        return 1
