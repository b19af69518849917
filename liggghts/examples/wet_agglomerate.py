"""Run the LIGGGHTS deck in.wet_agglomerate (a wet agglomerate dropped on a plane, on the
project's LIGGGHTS models) and turn its pair dumps into bridge statistics.

    /usr/bin/python3 liggghts/examples/wet_agglomerate.py [--ranks N] [--steps N] [--out DIR]

The deck is a LIGGGHTS user's own input (it runs as it is: liggghts -in
in.wet_agglomerate); this script runs it with the project's build
(make liggghts-bagheri) on N MPI ranks, then writes into --out (default
runs/liggghts-wet-agglomerate, atomically: a hidden temporary directory
renamed into place when complete):

  bridges.csv   every dump (100 steps): step, t_s, bridges (intact), ruptured_in_contact
                (pairs in contact whose bridge broke), fragments, largest_fragment
                (clusters of spheres joined by intact bridges)
  summary.json  the deck, steps, ranks, atoms, the build, the first and last statistics

Exit status: 0 done, 1 the build is missing or LIGGGHTS failed, 2 bad input
(one line, nothing written), 128 + N on signal N (nothing written).
"""
import argparse
import csv
import io
import json
import re
import shutil
import signal
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # bootstrap: layout.py
import layout  # noqa: E402

import numpy as np  # noqa: E402

from model import rundir  # noqa: E402

from liggghts import build  # noqa: E402
from liggghts.process import Liggghts, LiggghtsError  # noqa: E402

HERE = Path(__file__).resolve().parent
DECK = HERE / "in.wet_agglomerate"
NAME = "liggghts-wet-agglomerate"
DT = 3e-7          # the deck's time step (s): `variable dt index 3e-7`
EVERY = 100        # the deck's dump interval
COLUMNS = ("step", "t_s", "bridges", "ruptured_in_contact", "fragments", "largest_fragment")
RUN_TIMEOUT = 3600.0


class Stop(KeyboardInterrupt):
    def __init__(self, signum):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _stop(signum, _frame):
    raise Stop(signum)


def fail(option, what, valid):
    print(f"error: {option}: {what} (valid: {valid})", file=sys.stderr)
    return 2


def clusters(n, pairs):
    """(number of clusters, largest) of n atoms (ids 1..n) joined by the id pairs."""
    parent = np.arange(n + 1)

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i
    for a, b in pairs:
        ra, rb = root(a), root(b)
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    roots = np.array([root(i) for i in range(1, n + 1)])
    sizes = np.bincount(roots)
    sizes = sizes[sizes > 0]
    return int(sizes.size), int(sizes.max())


def statistics(work, natoms):
    """The rows of bridges.csv from the pairs.<step>.txt dumps in `work`."""
    rows = []
    files = sorted(work.glob("pairs.*.txt"), key=lambda p: int(p.name.split(".")[1]))
    for path in files:
        lines = path.read_text().splitlines()
        step = int(lines[1])
        data = np.array([[float(v) for v in ln.split()] for ln in lines[9:]]).reshape(-1, 4)
        intact = data[data[:, 2] == 1.0]
        frag, largest = clusters(natoms, intact[:, :2].astype(int).tolist())
        rows.append({"step": step, "t_s": step * DT, "bridges": len(intact),
                     "ruptured_in_contact": int(np.count_nonzero(data[:, 2] == 2.0)),
                     "fragments": frag, "largest_fragment": largest})
    return rows


def run(out, ranks, steps):
    exe = build.binary()
    if exe is None:
        print(f"error: liggghts: the project's LIGGGHTS build {build.inputs_hash()} is not "
              "built (valid: make liggghts-bagheri)", file=sys.stderr)
        return 1
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.parent / rundir.temp_name(out.name)
    tmp.mkdir()
    try:
        work = tmp / "liggghts"
        work.mkdir()
        shutil.copyfile(DECK, work / DECK.name)
        t0 = time.perf_counter()
        lg = Liggghts(work, exe, ranks)
        done = False
        try:
            lg.send(f"variable steps index {steps}\ninclude {DECK.name}\n", RUN_TIMEOUT, "run")
            banner = lg.banner()
            done = True
        finally:
            lg.close(finish=done)  # killed (with its MPI ranks) unless it has finished
        log = (work / "log.liggghts").read_text(errors="replace")
        m = re.search(r"Created (\d+) atoms", log)
        if not m or "not located in any whitelist" in log:
            raise LiggghtsError("the deck did not create atoms on the whitelisted models")
        natoms = int(m.group(1))
        rows = statistics(work, natoms)
        text = io.StringIO()
        w = csv.DictWriter(text, COLUMNS, lineterminator="\n")
        w.writeheader()
        w.writerows({k: repr(v) if isinstance(v, float) else v for k, v in r.items()}
                    for r in rows)
        (tmp / "bridges.csv").write_text(text.getvalue())
        summary = {"example": "wet_agglomerate", "deck": DECK.read_text(), "steps": steps,
                   "ranks": ranks, "atoms": natoms, "dt": DT, "build_hash": build.inputs_hash(),
                   "liggghts": banner, "first": rows[0] if rows else None,
                   "last": rows[-1] if rows else None,
                   "wall_time_s": time.perf_counter() - t0}
        (tmp / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
        shutil.rmtree(work)
        if out.exists():  # a previous output of this script (checked before): replaced
            shutil.rmtree(out)
        tmp.rename(out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    last = rows[-1] if rows else {}
    print(f"{natoms} spheres, {steps} steps on {ranks} rank{'s' if ranks > 1 else ''}: bridges "
          f"{rows[0]['bridges'] if rows else 0} -> {last.get('bridges', 0)}, fragments "
          f"{last.get('fragments', 0)} (largest {last.get('largest_fragment', 0)})\noutput: {out}")
    return 0


def main(argv=None):
    for stream in (sys.stdout, sys.stderr):
        stream.reconfigure(errors="replace")
    ap = argparse.ArgumentParser(prog="/usr/bin/python3 liggghts/examples/wet_agglomerate.py",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--ranks", default="1", help="MPI ranks (mpirun -np N; default 1)")
    ap.add_argument("--steps", default="15000", help="time steps of 3e-7 s (default 15000)")
    ap.add_argument("--out", default=str(layout.RUNS / NAME), help="output directory")
    ap.error = lambda message: sys.exit(fail("command line", message, "see --help"))
    args = ap.parse_args(argv)
    for name in ("ranks", "steps"):
        try:
            value = int(getattr(args, name))
            if value < 1 or (name == "ranks" and value > 64):
                raise ValueError
        except ValueError:
            return fail(f"--{name}", f"{getattr(args, name)!r}",
                        "1 to 64" if name == "ranks" else "a positive integer")
        setattr(args, name, value)
    out = Path(args.out).resolve()
    if out.exists():
        entries = {p.name for p in out.iterdir()} if out.is_dir() else None
        ours = entries is not None and entries <= {"bridges.csv", "summary.json"} and (
            not entries or _is_ours(out / "summary.json"))
        if not ours:
            return fail("--out", f"{out} exists and is not an output of this script",
                        "a new or empty directory, or an earlier output of this example")
    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, _stop)
    try:
        return run(out, args.ranks, args.steps)
    except LiggghtsError as exc:
        print(f"error: liggghts: {exc}; nothing written", file=sys.stderr)
        return 1
    except KeyboardInterrupt as exc:
        signum = getattr(exc, "signum", signal.SIGINT)
        print(f"interrupted ({signal.Signals(signum).name}): nothing written", file=sys.stderr)
        return 128 + signum


def _is_ours(path):
    try:
        return json.loads(path.read_text()).get("example") == "wet_agglomerate"
    except (OSError, ValueError, AttributeError):
        return False


if __name__ == "__main__":
    sys.exit(main())
