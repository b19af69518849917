"""Every figure of the paper (SPEC.md section 8) from the results of a sweep on disk.

    /usr/bin/python3 postprocess/figures.py [--sweep paper] [--results results/paper.csv]
        [--runs runs/sweeps/paper] [--out figures] [--only fig2,fig4] ...

Writes, in --out, fig1b ... fig5 (PNG and PDF), the movie (GIF, and MP4 if
ffmpeg exists), fig2_fit.json and captions.md; the figures themselves are
paper_figures.py, the fit fits.py. Only fig5 and the movie simulate (dense
reruns, the sweep figures-dense). Exit status 1 when no figure could be made
or one failed with an error.
"""
import argparse
import json
import sys
import time
import traceback
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # bootstrap: layout.py
import layout  # noqa: E402,F401  (puts the project's folders on sys.path)

from postprocess import fits  # noqa: E402
from sweeps import grids  # noqa: E402
from postprocess import paper_figures as pf  # noqa: E402
from model import rundir  # noqa: E402


def _floats(text):
    return tuple(float(v) for v in grids.expand(text))


def build_parser():
    ap = argparse.ArgumentParser(
        prog="postprocess/figures.py",
        description="Make every figure of the paper (SPEC.md section 8) from a sweep's "
                    "results table and run directories: PNG and PDF files in --out.",
        epilog="Only fig5 and the movie simulate: they rerun their chains with dense "
               f"snapshots as the sweep '{pf.DENSE_SWEEP}' (fast engine, identical inputs), "
               "reusing complete reruns. Exit status 1 if no figure could be made.")
    ap.add_argument("--sweep", default="paper",
                    help="sweep name; sets the defaults of --results (results/NAME.csv) and "
                         "--runs (runs/sweeps/NAME) (default: paper)")
    ap.add_argument("--results", type=Path, default=None,
                    help="aggregated results table of the sweep (CSV, one row per run)")
    ap.add_argument("--runs", type=Path, default=None,
                    help="directory holding the sweep's run directories (the 'run' column)")
    ap.add_argument("--out", type=Path, default=layout.ROOT / "figures",
                    help="output directory for the figures (default: figures/ of the project)")
    ap.add_argument("--only", default=",".join(pf.FIGURES),
                    help=f"comma-separated subset of {', '.join(pf.FIGURES)} (default: all)")
    ap.add_argument("--n", type=int, default=pf.DEFAULT_N,
                    help="chain length of fig1b, fig4, fig5 and the movie (default: 32)")
    ap.add_argument("--ns", default=None,
                    help="chain lengths shown in fig2 and fig3 (a list; default: all in the table)")
    ap.add_argument("--fit-max-fraction", type=float, default=fits.FIT_MAX_FRACTION,
                    help="fig2 fits the runs with L1 <= FRACTION (n - 1) (and always L1 < n - 1, "
                         "the cap) (default: %(default)s)")
    ap.add_argument("--fig1b-alphas", default=" ".join(f"{a:g}" for a in grids.FIG1B_ALPHAS),
                    help="alphas of fig1b, top to bottom (default: %(default)s)")
    ap.add_argument("--fig5-alphas", default=" ".join(f"{a:g}" for a in grids.FIG5_ALPHAS),
                    help="alphas of fig5, top to bottom (default: %(default)s)")
    ap.add_argument("--fig5-time-us", type=float, default=None,
                    help="instant of fig5 in µs (default: the snapshot when the front of the "
                         "slowest chain reaches its middle bridge)")
    ap.add_argument("--front-eps", type=float, default=None,
                    help="front threshold ε used for the front marks of fig5 and the movie "
                         "(default: the smallest ε of the run)")
    ap.add_argument("--movie-alpha", type=float, default=pf.MOVIE_ALPHA,
                    help="alpha of the movie's chain (default: %(default)s)")
    ap.add_argument("--movie-frames", type=int, default=200,
                    help="number of movie frames spread over the whole run (default: %(default)s)")
    ap.add_argument("--movie-fps", type=int, default=20, help="movie frames per second")
    ap.add_argument("--no-mp4", action="store_true", help="write the GIF only, no MP4")
    ap.add_argument("--dense-root", type=Path, default=None,
                    help=f"where the sweep '{pf.DENSE_SWEEP}' of dense-snapshot reruns lives "
                         "(default: the parent directory of --runs)")
    ap.add_argument("--dense-every", type=int, default=pf.DENSE_EVERY,
                    help="snapshot interval (steps) of the dense reruns (default: %(default)s)")
    return ap


def main(argv=None):
    args = build_parser().parse_args(argv)
    t_start = time.perf_counter()
    results = args.results or layout.RESULTS / f"{args.sweep}.csv"
    runs = args.runs or layout.RUNS / "sweeps" / args.sweep
    only = [s.strip() for s in args.only.split(",") if s.strip()]
    unknown = [s for s in only if s not in pf.FIGURES]
    if unknown:
        print(f"error: --only: unknown figure {', '.join(unknown)} "
              f"(valid: {', '.join(pf.FIGURES)})", file=sys.stderr)
        return 2
    settings = pf.Settings(
        n=args.n, ns=[int(v) for v in grids.expand(args.ns)] if args.ns else None,
        fit_max_fraction=args.fit_max_fraction, fig1b_alphas=_floats(args.fig1b_alphas),
        fig5_alphas=_floats(args.fig5_alphas), fig5_time_us=args.fig5_time_us,
        front_eps=args.front_eps, movie_alpha=args.movie_alpha, movie_frames=args.movie_frames,
        movie_fps=args.movie_fps, mp4=not args.no_mp4, dense_root=args.dense_root,
        dense_every=args.dense_every)
    try:
        res = pf.Results.load(results, runs)
    except pf.Missing as exc:
        print(f"error: {exc}; no figure made", file=sys.stderr)
        return 1
    pf.use_style()
    pf.note(f"results: {results}: {len(res.df)} runs, n = {', '.join(map(str, res.ns))}; "
            f"runs in {runs}; figures to {args.out}")
    args.out.mkdir(parents=True, exist_ok=True)
    made, skipped, failed, fit, instant = {}, [], [], None, None
    for name in only:
        t0 = time.perf_counter()
        try:
            paths, info = pf.draw(name, res, args.out, settings)
        except pf.Missing as exc:
            pf.note(f"{name}: skipped: {exc}")
            skipped.append(name)
            continue
        except Exception:  # a bug, not missing data: report it, make the rest, exit 1
            traceback.print_exc()
            pf.note(f"{name}: FAILED with an error (see above)")
            failed.append(name)
            continue
        if name == "fig2":
            fit = info
            paths = paths + [rundir.atomic_write_text(args.out / "fig2_fit.json",
                                                      json.dumps(fit, indent=2) + "\n")]
            pf.note(f"fig2: fit {fits.FIT_MODEL} on {fit['n_points']} runs with L1 <= "
                    f"{fit['max_fraction']:g} (n - 1): "
                    f"a = {fits.pm(fit['a'], fit['a_err'])}, b = {fits.pm(fit['b'], fit['b_err'])}")
        if name == "fig5":
            instant = info
            pf.note(f"fig5: t = {instant['t_s'] * pf.US:.4f} µs ({instant['why']})")
        made[name] = paths
        pf.note(f"{name}: {', '.join(p.name for p in paths)} ({time.perf_counter() - t0:.1f} s)")
    if made:
        rundir.atomic_write_text(args.out / "captions.md", pf.merge_captions(
            args.out / "captions.md", pf.captions(made, fit, instant, results, settings)))
    pf.note(f"figures: {len(made)} made ({', '.join(made) or 'none'}), {len(skipped)} skipped"
            + (f" ({', '.join(skipped)})" if skipped else "")
            + (f", {len(failed)} FAILED ({', '.join(failed)})" if failed else "")
            + f"; {time.perf_counter() - t_start:.1f} s")
    return 0 if made and not failed else 1


if __name__ == "__main__":
    sys.exit(main())
