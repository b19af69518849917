"""The results table of a sweep (results/NAME.csv) and its yade-batch table."""
import dataclasses
from pathlib import Path

import layout
from model import parameters, rundir
from .grids import RUNS_ROOT


SUMMARY_COLUMNS = ("alpha", "S0", "S_r", "dt", "steps", "t_end", "ended_by", "n_broken",
                   "broken_fraction", "n_fragments", "first_fragment_length", "front_velocity",
                   "front_velocity_linear", "n_reformed", "extrapolated", "wall_time_s",
                   "schema_version")


def summary_row(run_dir, s):
    """One aggregate row: every input and the summary figures of a run."""
    row = {"run": Path(run_dir).name, "engine": s["engine"], "params_hash": s["params_hash"]}
    for k, v in s["params"].items():
        row[k if k != "alpha" else "alpha_requested"] = (
            " ".join(f"{e:g}" for e in v) if k == "front_eps" else v)
    for k in SUMMARY_COLUMNS:
        row[k] = s.get(k)
    row["fragment_lengths"] = " ".join(map(str, s["fragment_lengths"]))
    for e, v in s["front_velocity_by_eps"].items():
        row[f"front_velocity_eps_{e}"] = v
    for e, t in s["front_time_by_eps"].items():
        row[f"front_time_eps_{e}"] = t
    for e, v in s["front_velocity_slope"].items():
        row[f"front_velocity_slope_eps_{e}"] = v
        row[f"front_velocity_slope_error_eps_{e}"] = s["front_velocity_slope_error"][e]
    row["version"] = s["versions"]["project"]
    return row


def rebuild(name, root=RUNS_ROOT, results=layout.RESULTS, points=None, names=None):
    """Rebuild results/NAME.csv from the complete run directories of a sweep.

    With `points` (or `names`, a set of run directory names), only those run
    directories (a sweep directory may also hold runs of an earlier grid or
    code version); without, every complete run in it. Rows are sorted by their inputs, so the file does not depend on the
    order in which runs finished. Returns the DataFrame.
    """
    import pandas as pd
    rows = []
    sweep_dir = Path(root) / name
    wanted = names if points is None else {Path(p.out).name for p in points}
    for d in sorted(sweep_dir.iterdir()) if sweep_dir.is_dir() else []:
        if d.name.startswith(".") or not d.is_dir() or (wanted is not None and d.name not in wanted):
            continue
        try:
            rows.append(summary_row(d, rundir.check_complete(d)))
        except rundir.IncompleteRun:
            continue
    df = pd.DataFrame(rows)
    if len(df):
        keys = [c for c in ("engine", "capillary", "rupture", "front_criterion", "reform_bridges",
                            "positions", "end", "n", "alpha_requested", "dt", "noise", "seed", "theta_deg", "volume")
                if c in df]
        df = df.sort_values(keys + ["run"], kind="stable").reset_index(drop=True)
    Path(results).mkdir(parents=True, exist_ok=True)
    rundir.atomic_write_text(Path(results) / f"{name}.csv", df.to_csv(index=False))
    return df


def write_batch_table(points, path):
    """A yade-batch table of the points (description = run directory name)."""
    names = [f.name for f in dataclasses.fields(parameters.ChainParams)]
    lines = ["description " + " ".join(names) + " out snapshot_every"]
    for p in points:
        d = p.params.to_dict()
        cells = [Path(p.out).name] + [",".join(repr(e) for e in d[k]) if k == "front_eps"
                                      else ("auto" if d[k] is None else str(d[k])) for k in names]
        lines.append(" ".join(cells + [p.out, str(p.output.snapshot_every)]))
    rundir.atomic_write_text(path, "\n".join(lines) + "\n")
