"""The front velocity in the long-chain limit: pushed or pulled, finite n, threshold, time step.

    /usr/bin/python3 postprocess/front_study.py [--jobs 2] [--tiny] [--root DIR]
        [--results DIR] [--figures DIR]

Runs what is missing of the studies front-ladder, front-long, front-dt and
front-crossover (sweeps/studies.py: n = 32 ... 2048, ten alpha, both position
modes, dt/2 at n = 2048, a fine alpha scan across the pushed/pulled switch;
resumable), then writes

    results/theory-runs.csv   one row per run: inputs, v*, L/t_(n-1) and the local
                              slope for every threshold eps, pushed/pulled
    results/theory.csv        one row per alpha: v*, the measured n -> infinity front
                              velocity with its uncertainty, pushed/pulled, the
                              finite-n correction, the time-step check
    figures/theory_velocity_alpha.png, theory_velocity_n.png, theory_pushed_pulled.png,
    figures/theory_local_speed.png

and prints the table and the crossover. Method and findings: docs/front-theory.md,
section 8. With --tiny the CI grids run instead, and the files are named
theory-tiny*.csv (and the figures go to RESULTS/theory-tiny-figures/).
The analysis is postprocess/front_analysis.py, the figures postprocess/front_figures.py.
"""
import argparse
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # bootstrap: layout.py
import layout  # noqa: E402,F401  (puts the project's folders on sys.path)

from postprocess.front_analysis import STUDIES, analyse, log, profiles_of  # noqa: E402
from postprocess.front_figures import draw_all, saver, vstar_curve  # noqa: E402

PROG = "postprocess/front_study.py"


def ensure_all(tiny=False, jobs=2, root=None, results=None, progress=False):
    """{study: (aggregate DataFrame, sweep directory)} after running what is missing."""
    from sweeps import grids
    from sweeps import studies
    root = Path(root or grids.RUNS_ROOT)
    out = {}
    for name in STUDIES:
        t0 = time.perf_counter()
        df = studies.ensure(name, tiny=tiny, jobs=jobs, progress=progress, root=root,
                            results=results or layout.RESULTS)
        out[name] = (df, root / (f"{name}-tiny" if tiny else name))
        log(f"study {name}: {len(df)} runs ({time.perf_counter() - t0:.1f} s)")
    return out


def summary_lines(table, cross, crossover):
    """The printed findings."""
    lines = [f"{'alpha':>6} {'v*':>7} {'v_inf (disp.)':>15} {'v/v*':>7} {'regime':>7} "
             f"{'v_inf (abs.)':>15} {'L/t n=32':>9} {'fin. n':>7} {'dt/2':>9} {'n_max':>5}"]
    for _, r in table.iterrows():
        lines.append(f"{r['alpha_requested']:6.3f} {r['v_star']:7.3f} "
                     f"{r['v_inf']:7.3f} ± {r['v_inf_err']:5.3f} {r['ratio']:7.4f} "
                     f"{r['regime']:>7} {r.get('v_inf_absolute', math.nan):7.3f} ± "
                     f"{r.get('v_inf_err_absolute', math.nan):5.3f} "
                     f"{r.get('v_Lt_n32_absolute', math.nan):9.3f} "
                     f"{r.get('finite_n_n32_absolute', math.nan):+7.3f} "
                     f"{r.get('dt_change', math.nan):+9.2e} {r['n_max']:5.0f}")
    for _, c in cross.iterrows():
        line = (f"{c['switch']} switch, n = {c['n']}: {c['regime_below']} up to alpha = "
                f"{c['alpha_lo']:.4g}, {c['regime_above']} from {c['alpha_hi']:.4g} "
                f"(monotone: {c['monotone']})")
        if c["switch"] == "low" and math.isfinite(c["jump_ratio_lo"]):
            line += (f"; dimers up to {c['dimer_alpha_max']:.4g}; largest jump of v/v* "
                     f"{c['jump_ratio_lo']:.4f} -> {c['jump_ratio_hi']:.4f} between "
                     f"{c['jump_alpha_lo']:.4g} and {c['jump_alpha_hi']:.4g}")
        lines.append(line)
    for k, (ac, ae, ns) in crossover.items():
        lines.append(f"{k} switch: alpha_c = {ac:.4f} ± {ae:.4f} (n = {ns})")
    return lines


def write_outputs(runs, table, cross, results, stem):
    from model import rundir
    results = Path(results)
    results.mkdir(parents=True, exist_ok=True)
    rundir.atomic_write_text(results / f"{stem}-runs.csv", runs.to_csv(index=False))
    rundir.atomic_write_text(results / f"{stem}-crossover.csv", cross.to_csv(index=False))
    rundir.atomic_write_text(results / f"{stem}.csv", table.to_csv(index=False))


def main(argv):
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0])
    ap.add_argument("--jobs", type=int, default=2, help="parallel workers (default: 2)")
    ap.add_argument("--tiny", action="store_true", help="the CI grids (a few small chains)")
    ap.add_argument("--root", type=Path, default=None,
                    help="home of the sweeps' run directories (default: runs/sweeps)")
    ap.add_argument("--results", type=Path, default=layout.RESULTS,
                    help="directory for theory.csv, theory-runs.csv, theory-crossover.csv "
                         "and the studies' tables (default: results/)")
    ap.add_argument("--figures", type=Path, default=None,
                    help="directory for the theory_*.png figures (default: figures/; with "
                         "--tiny RESULTS/theory-tiny-figures)")
    ap.add_argument("--progress", action="store_true", help="progress bars of the sweeps")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    import matplotlib
    matplotlib.use("Agg")
    from postprocess import paper_figures
    paper_figures.use_style()
    tables = ensure_all(args.tiny, args.jobs, args.root, args.results, args.progress)
    t_runs = time.perf_counter() - t0
    runs, table, cross, crossover = analyse(tables)
    stem = "theory-tiny" if args.tiny else "theory"
    write_outputs(runs, table, cross, args.results, stem)
    figures = args.figures or (args.results / "theory-tiny-figures" if args.tiny
                               else layout.ROOT / "figures")
    profiles, vstars = profiles_of(runs, tables)
    made = draw_all(runs, table, cross, crossover, profiles, vstars, vstar_curve(),
                    saver(figures))
    print("\n".join(summary_lines(table, cross, crossover)))
    print(f"wrote {args.results / stem}.csv, {stem}-runs.csv, {stem}-crossover.csv and "
          f"{len(made)} figures in {figures}; runs {t_runs:.0f} s, total "
          f"{time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
