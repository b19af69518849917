"""Cross-check of the two engines, and convergence in the time step.

    /usr/bin/python3 postprocess/crosscheck.py [--alphas LIST] [--n N] [--jobs J]

Runs (through the sweep machinery, so only what is missing) the chain on the
YADE plugin and on the fast engine for every alpha, and on the fast engine
with dt, dt/2 and dt/4, then writes

    results/crosscheck.csv    per alpha: both engines' fragments, broken counts,
                              largest relative differences of front velocities
                              (every eps) and rupture times, identical bytes?
    results/convergence.csv   per alpha and dt: fragments, unchanged?, front
                              velocity per eps and its change against dt/4
"""
import argparse
import filecmp
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # bootstrap: layout.py
import layout  # noqa: E402,F401  (puts the project's folders on sys.path)

import pandas as pd  # noqa: E402

from sweeps import grids  # noqa: E402
from model import options, parameters, rundir  # noqa: E402
from sweeps import executors  # noqa: E402
from errors import ParameterError  # noqa: E402

DT_FACTORS = (1, 2, 4)
ENGINES_SWEEP, DT_SWEEP = "crosscheck-engines", "crosscheck-dt"


def _rel(a, b):
    if a is None or b is None:
        return math.nan
    return abs(a - b) / abs(b)


def engine_rows(points_by_engine):
    """One row per alpha comparing the YADE and fast runs of the same inputs."""
    rows = []
    for py, pf in zip(points_by_engine["yade"], points_by_engine["fast"]):
        y, f = rundir.check_complete(py.out), rundir.check_complete(pf.out)
        ty, tf = dict(map(tuple, y["ruptures"])), dict(map(tuple, f["ruptures"]))
        rows.append({
            "n": y["n"], "alpha_requested": y["alpha_requested"], "alpha": y["alpha"],
            "fragments_yade": " ".join(map(str, y["fragment_lengths"])),
            "fragments_fast": " ".join(map(str, f["fragment_lengths"])),
            "same_fragments": y["fragment_lengths"] == f["fragment_lengths"],
            "n_broken_yade": y["n_broken"], "n_broken_fast": f["n_broken"],
            "front_velocity_yade": y["front_velocity"], "front_velocity_fast": f["front_velocity"],
            "max_rel_diff_front_velocity": max(_rel(f["front_velocity_by_eps"][e], v)
                                               for e, v in y["front_velocity_by_eps"].items()),
            "same_ruptured_bridges": ty.keys() == tf.keys(),
            "max_rel_diff_rupture_time": max((_rel(tf.get(b), t) for b, t in ty.items()),
                                             default=0.0),
            "identical_files": all(filecmp.cmp(Path(py.out) / n, Path(pf.out) / n, shallow=False)
                                   for n in rundir.DATA_FILES),
            "steps": y["steps"], "wall_s_yade": y["wall_time_s"], "wall_s_fast": f["wall_time_s"],
            "speedup": y["wall_time_s"] / f["wall_time_s"],
        })
    return pd.DataFrame(rows)


def convergence_rows(points):
    """One row per alpha and dt, compared with the finest dt of the same alpha."""
    runs = [rundir.check_complete(p.out) for p in points]
    rows = []
    for s in runs:
        finest = min((r for r in runs if r["alpha_requested"] == s["alpha_requested"]),
                     key=lambda r: r["dt"])
        coarsest = max(r["dt"] for r in runs if r["alpha_requested"] == s["alpha_requested"])
        row = {"n": s["n"], "alpha_requested": s["alpha_requested"], "dt": s["dt"],
               "dt_divisor": round(coarsest / s["dt"]),
               "fragments": " ".join(map(str, s["fragment_lengths"])),
               "same_fragments_as_finest": s["fragment_lengths"] == finest["fragment_lengths"],
               "n_broken": s["n_broken"], "steps": s["steps"]}
        for e, v in s["front_velocity_by_eps"].items():
            row[f"front_velocity_eps_{e}"] = v
            row[f"rel_change_eps_{e}"] = _rel(v, finest["front_velocity_by_eps"][e])
        rows.append(row)
    return pd.DataFrame(rows).sort_values(["alpha_requested", "dt"], ascending=[True, False])


def main(argv):
    ap = argparse.ArgumentParser(prog="postprocess/crosscheck.py",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--alphas", default=grids.CROSSCHECK_ALPHAS, help="alpha values (a list)")
    ap.add_argument("--n", default="32", help="number of spheres")
    ap.add_argument("--jobs", type=int, default=2, help="parallel workers")
    ap.add_argument("--results", default=str(layout.RESULTS),
                    help="directory for crosscheck.csv and convergence.csv")
    args = ap.parse_args(argv)
    try:
        axes = {"alpha": grids.expand(args.alphas, "--alphas"), "n": [args.n]}
        by_engine = {e: grids.build_points(ENGINES_SWEEP, e, axes, {}) for e in ("yade", "fast")}
        dt0 = parameters.derive(by_engine["fast"][0].params).dt
        conv = []
        for factor in DT_FACTORS:
            conv += grids.build_points(DT_SWEEP, "fast", axes, {"dt": repr(dt0 / factor)})
    except ParameterError as exc:
        options.fail(exc)
        return 2
    for name, pts in ((ENGINES_SWEEP, by_engine["yade"] + by_engine["fast"]), (DT_SWEEP, conv)):
        rep = executors.run_sweep(name, pts, jobs=args.jobs)
        print(executors.report_line(rep))
        if rep["failed"]:
            return 1
    table, ctable = engine_rows(by_engine), convergence_rows(conv)
    Path(args.results).mkdir(parents=True, exist_ok=True)
    rundir.atomic_write_text(Path(args.results) / "crosscheck.csv", table.to_csv(index=False))
    rundir.atomic_write_text(Path(args.results) / "convergence.csv", ctable.to_csv(index=False))
    print(table[["alpha_requested", "fragments_yade", "same_fragments",
                 "max_rel_diff_front_velocity", "max_rel_diff_rupture_time",
                 "identical_files", "speedup"]].to_string(index=False))
    print(f"dt convergence: fragments unchanged in {int(ctable.same_fragments_as_finest.sum())}"
          f" of {len(ctable)} runs; largest front-velocity change against dt/4: "
          f"{ctable.filter(like='rel_change').max().max():.3g}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
