"""Cascade crack in a chain of beads, on the fast (numba) engine.

    /usr/bin/python3 fast_engine/fast_chain.py [options]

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

from model import command, outcome, parameters  # noqa: E402

ENGINE = "fast"
PROG = "fast_engine/fast_chain.py"


def start(params, derived, output, out, _prepared=None):
    """Compile or load the kernel, run the chain, write it; the exit status."""
    from fast_engine import batch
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
    return command.main(argv, PROG, __doc__.split("\n\n")[2], {ENGINE: start})


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
