"""Cascade crack in a chain of beads, on the fast (numba) engine.

    /usr/bin/python3 fast-engine/fast_chain.py [options]

The same model, options and run directory as yade-scripts/chain.py
(engine "fast" in summary.json), integrated by a compiled loop instead of
YADE. Exit status: 0 done, 1 output failed, 2 bad input (one line on
stderr, nothing written), 3 numerical failure (no run directory).
"""
import dataclasses
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # bootstrap: layout.py
import layout  # noqa: E402,F401  (puts the project's folders on sys.path)

import command  # noqa: E402
import outcome  # noqa: E402
import parameters  # noqa: E402
from errors import ParameterError  # noqa: E402

ENGINE = "fast"
PROG = "fast-engine/fast_chain.py"


def refuse_vtk(_params, _derived, output):
    if output.vtk_every:
        raise ParameterError("--vtk-every", "the fast engine writes no VTK files",
                             "0 (use the yade engine for ParaView output)")


def start(params, derived, output, out, _prepared=None):
    """Compile or load the kernel, run the chain, write it; the exit status."""
    import batch
    compile_s = batch.warm_up()
    print(command.header(derived, f"kernel ready in {compile_s:.2f} s"), flush=True)
    t0 = time.perf_counter()
    draw = command.drawer(output)
    spec = parameters.RunSpec(ENGINE, params, dataclasses.replace(output, out=str(out)))
    (done,) = batch.run_batch([spec], draw=draw)
    if done.error:
        print(f"error: numerical: {done.error}; nothing written", file=sys.stderr)
        return 3
    print(outcome.describe(done.summary, out))
    print(f"(total {time.perf_counter() - t0:.3g} s including output)")
    return 0


def main(argv):
    return command.main(argv, PROG, __doc__.split("\n\n")[2], ENGINE, start, prepare=refuse_vtk)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
