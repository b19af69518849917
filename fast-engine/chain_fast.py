"""Cascade crack in a chain of beads, on the fast (numba) engine.

    /usr/bin/python3 fast-engine/chain_fast.py [options]

The same model, options and run directory as yade-scripts/chain.py
(engine "fast" in summary.json), integrated by a compiled loop instead of
YADE. Exit status: 0 done, 2 bad input (one line on stderr, nothing
written), 3 numerical failure (no summary).
"""
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for sub in ("contact-laws", "postprocess", "fast-engine"):
    if str(ROOT / sub) not in sys.path:
        sys.path.insert(0, str(ROOT / sub))

import parameters  # noqa: E402
import summary as outcome  # noqa: E402
from errors import ParameterError  # noqa: E402

ENGINE = "fast"
PROG = "fast-engine/chain_fast.py"


def main(argv):
    try:
        params, output = parameters.parse_args(argv, PROG, __doc__.split("\n\n")[2])
        derived = parameters.derive(params)
        out = Path(output.out) if output.out else outcome.default_out(params, ENGINE)
        parameters.check_writable(out)
        if output.vtk_every:
            raise ParameterError("--vtk-every", "the fast engine writes no VTK files",
                                 "0 (use the yade engine for ParaView output)")
    except ParameterError as exc:
        parameters.fail(exc)
        return 2
    import fastbatch
    compile_s = fastbatch.warm_up()
    print(f"time step dt = {derived.dt:.6g} s, effective alpha = {derived.alpha:.9g}, "
          f"kernel ready in {compile_s:.2f} s", flush=True)
    t0 = time.perf_counter()
    try:
        (result,) = fastbatch.run_batch([fastbatch.Job(params, derived, output, out)])
    except KeyboardInterrupt:
        print("interrupted: nothing written", file=sys.stderr)
        return 130
    if result.error:
        print(f"error: numerical: {result.error}; nothing written", file=sys.stderr)
        return 3
    print(outcome.describe(result.summary, out))
    print(f"(total {time.perf_counter() - t0:.3g} s including output)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
