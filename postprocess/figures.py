"""Every figure of the paper (SPEC.md section 8) from the results of a sweep on disk.

    /usr/bin/python3 postprocess/figures.py [--sweep paper] [--results results/paper.csv]
        [--runs runs/sweeps/paper] [--out figures] [--only fig2,fig4] ...

Figures (PNG and PDF, in --out):
  fig1b  final configurations, n = 32, one row per alpha (final.csv of the runs)
  fig2   first fragment length against alpha, all n, log scale, exponential fit
  fig3   broken fraction against alpha, all n
  fig4   front velocity L / t_{n-1} against alpha, n = 32, one curve per front eps
  fig5   n = 32 at one common instant for alpha = 2, 1.1, 1.01, front marked
  movie  the motion of one chain (n = 32, alpha = 1.5): GIF, and MP4 if ffmpeg exists
plus fig2_fit.json (the fit parameters) and captions.md (what every figure shows).

Everything comes from the results table and the run directories, without
simulating, except fig5 and the movie, which need snapshots denser than a
sweep keeps: their chains are rerun with the inputs of the sweep's runs
(verified by the parameter hash) through the sweep runner, as the sweep
`figures-dense` next to the sweep's directory; complete runs are reused.
A table lacking some alpha or n gives the figures that can be made and a note
naming what is missing; the exit status is 1 when no figure could be made
(or a figure failed with an error).
"""
import argparse
import json
import math
import sys
import time
import traceback
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for sub in ("contact-laws", "postprocess", "fast-engine", "sweeps"):
    if str(ROOT / sub) not in sys.path:
        sys.path.insert(0, str(ROOT / sub))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

import figures_run  # noqa: E402
import fragments  # noqa: E402
import grids  # noqa: E402
import runio  # noqa: E402

FIGURES = ("fig1b", "fig2", "fig3", "fig4", "fig5", "movie")
DENSE_SWEEP = "figures-dense"
DENSE_EVERY = 10          # snapshot every 10 steps (about 2 ns) for fig5 and the movie
DEFAULT_N = 32
MOVIE_ALPHA = 1.5
PAPER_FRONT_MINIMUM = 1.12   # alpha below which the paper sees the front speed up
UM, US = 1e6, 1e6

STYLE = {
    "font.size": 11, "axes.labelsize": 12, "axes.titlesize": 12, "legend.fontsize": 10,
    "xtick.labelsize": 10.5, "ytick.labelsize": 10.5, "figure.titlesize": 12,
    "savefig.dpi": 150, "figure.dpi": 100, "axes.grid": True, "grid.alpha": 0.3,
    "lines.linewidth": 1.4, "lines.markersize": 5,
}
plt.rcParams.update(STYLE)
N_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "<", ">", "h")
REQUIRED = ("run", "n", "alpha_requested", "alpha", "first_fragment_length",
            "broken_fraction", "radius")


class Missing(Exception):
    """A figure that cannot be made from the results at hand: the message says why."""


def note(msg):
    print(msg, flush=True)


# --- output, written atomically -------------------------------------------------------------



def save(fig, out, stem):
    """fig as out/stem.png and out/stem.pdf (atomically); closes fig; returns the paths."""
    paths = []
    # no creation date in the files: the same results give the same bytes
    meta = {"png": {"Software": None}, "pdf": {"CreationDate": None, "Producer": None}}
    for ext in ("png", "pdf"):
        paths.append(runio.atomic_write(Path(out) / f"{stem}.{ext}",
                                  lambda tmp: fig.savefig(tmp, format=ext, bbox_inches="tight",
                                                          metadata=meta[ext])))
    plt.close(fig)
    return paths


def n_style(ns):
    """{n: (colour, marker)}, the same n always drawn alike within a figure set."""
    cmap = plt.get_cmap("tab10")
    return {n: (cmap(i % 10), N_MARKERS[i % len(N_MARKERS)]) for i, n in enumerate(sorted(ns))}


def alpha_label(a):
    return f"α = {a:g}"


# --- the results table ----------------------------------------------------------------------

class Results:
    """The aggregated table of a sweep (one row per run) and its run directories."""

    def __init__(self, df, runs_dir):
        self.df = df
        self.runs = Path(runs_dir)

    @classmethod
    def load(cls, path, runs_dir):
        path = Path(path)
        if not path.is_file():
            raise Missing(f"no results table {path} (make it with: /usr/bin/python3 "
                          "sweeps/sweep.py aggregate NAME)")
        try:
            df = pd.read_csv(path)
        except pd.errors.EmptyDataError:
            df = pd.DataFrame()
        if df.empty:
            raise Missing(f"results table {path} has no runs")
        lacking = [c for c in REQUIRED if c not in df]
        if lacking:
            raise Missing(f"results table {path} lacks the columns {', '.join(lacking)}")
        df = df.copy()
        df["n"] = df["n"].astype(int)
        dup = df.duplicated(["n", "alpha_requested"], keep="first")
        if dup.any():
            inputs = [c for c in ("theta_deg", "volume", "capillary", "rupture", "dt",
                                  "front_criterion", "noise", "seed", "reform_bridges",
                                  "engine") if c in df and df[c].nunique() > 1]
            note(f"note: {int(dup.sum())} runs repeat an (n, alpha) of the table"
                 + (f" (they differ in {', '.join(inputs)})" if inputs else "")
                 + "; the first of each is used")
            df = df[~dup]
        df = df.sort_values(["n", "alpha_requested"], kind="stable").reset_index(drop=True)
        not_collapsed = df[df.get("ended_by", pd.Series("collapsed", index=df.index))
                           != "collapsed"]
        if len(not_collapsed):
            note(f"note: {len(not_collapsed)} runs stopped at the time limit, not collapsed: "
                 + ", ".join(not_collapsed["run"].astype(str)[:8]))
        return cls(df, runs_dir)

    @property
    def ns(self):
        return sorted(self.df["n"].unique().tolist())

    def row(self, n, alpha):
        sel = self.df[(self.df["n"] == n)
                      & np.isclose(self.df["alpha_requested"], alpha, rtol=0, atol=1e-9)]
        return None if sel.empty else sel.iloc[0]

    def run_dir(self, row):
        return self.runs / str(row["run"])

    def for_n(self, n):
        return self.df[self.df["n"] == n]


def _need_rows(res, n, alphas, what):
    """[(alpha, row)] of the wanted alphas that the table has; notes the others."""
    have, lack = [], []
    for a in alphas:
        row = res.row(n, a)
        (lack if row is None else have).append(a if row is None else (a, row))
    if not have:
        raise Missing(f"{what}: the results have no run with n = {n} and alpha in "
                      f"{{{', '.join(f'{a:g}' for a in alphas)}}}")
    if lack:
        note(f"{what}: no run with n = {n} for alpha = {', '.join(f'{a:g}' for a in lack)}: "
             "left out")
    return have


# --- the exponential fit of figure 2 --------------------------------------------------------

FIT_MODEL = "L1 = a * exp(b * alpha)"
FIT_METHOD = ("linear least squares of ln L1 against alpha (equal weights); 1-sigma "
              "uncertainties from the residual scatter (standard errors)")
FIT_MAX_FRACTION = 0.5


def fit_selection(max_fraction):
    return (f"runs whose first fragment spans at most {max_fraction:g} of the chain, "
            f"L1 <= {max_fraction:g} (n - 1), to stay clear of the cap L1 = n - 1 and of the "
            "fixed far end")


def fit_exponential(alpha, length):
    """Fit L = a exp(b alpha) by least squares on ln L.

    Returns {a, a_err, b, b_err, ln_a, ln_a_err, cov_ln_a_b, n_points, rms_ln,
    alpha_min, alpha_max}; a_err = a * ln_a_err. Needs >= 3 points with >= 2
    distinct alphas and L > 0 (ValueError otherwise).
    """
    x = np.asarray(alpha, dtype=float)
    y = np.asarray(length, dtype=float)
    if x.shape != y.shape or x.ndim != 1:
        raise ValueError("alpha and length must be 1-d arrays of the same length")
    if len(x) < 3 or np.unique(x).size < 2:
        raise ValueError(f"an exponential fit needs >= 3 points at >= 2 alphas, got {len(x)}")
    if not np.all(np.isfinite(x)) or not np.all(np.isfinite(y)) or np.any(y <= 0):
        raise ValueError("lengths must be finite and > 0")
    ly = np.log(y)
    A = np.column_stack([np.ones_like(x), x])
    coef, *_ = np.linalg.lstsq(A, ly, rcond=None)
    resid = ly - A @ coef
    dof = len(x) - 2
    s2 = float(resid @ resid) / dof if dof > 0 else 0.0
    cov = s2 * np.linalg.inv(A.T @ A)
    ln_a, b = (float(c) for c in coef)
    ln_a_err, b_err = (float(math.sqrt(max(v, 0.0))) for v in np.diag(cov))
    a = math.exp(ln_a)
    return {"a": a, "a_err": a * ln_a_err, "b": b, "b_err": b_err, "ln_a": ln_a,
            "ln_a_err": ln_a_err, "cov_ln_a_b": float(cov[0, 1]), "n_points": int(len(x)),
            "rms_ln": float(math.sqrt(np.mean(resid ** 2))),
            "alpha_min": float(x.min()), "alpha_max": float(x.max())}


def _pm(value, err):
    """value ± err with the error to 2 significant digits."""
    if not err or not math.isfinite(err):
        return f"{value:.4g}"
    digits = max(0, 1 - int(math.floor(math.log10(abs(err)))))
    return f"{value:.{digits}f} ± {err:.{digits}f}"


def first_fragment_fit(df, max_fraction=FIT_MAX_FRACTION):
    """The fit of figure 2: (fit dict, mask of the fitted rows of df).

    Fitted: the rows with L1 <= max_fraction (n - 1) and L1 < n - 1, all n together;
    the dict also holds a fit per n and, for comparison, the fit on every run
    with L1 < n - 1 ("uncapped").
    """
    L = df["first_fragment_length"].to_numpy(float)
    n = df["n"].to_numpy()
    alpha = df["alpha"].to_numpy(float)
    fitted = (L <= max_fraction * (n - 1)) & (L < n - 1)
    out = {"model": FIT_MODEL, "method": FIT_METHOD, "selection": fit_selection(max_fraction),
           "max_fraction": max_fraction}
    try:
        out.update(fit_exponential(alpha[fitted], L[fitted]))
    except ValueError as exc:
        raise Missing(f"fig2: no exponential fit: {exc}") from None
    per_n = {}
    for k in sorted(set(n[fitted].tolist())):
        sel = fitted & (n == k)
        try:
            per_n[str(k)] = fit_exponential(alpha[sel], L[sel])
        except ValueError:
            pass
    out["per_n"] = per_n
    uncapped = L < n - 1
    try:
        out["uncapped"] = dict(fit_exponential(alpha[uncapped], L[uncapped]),
                               selection="every run with L1 < n - 1")
    except ValueError:
        out["uncapped"] = None
    out["ns"] = sorted(int(k) for k in set(n.tolist()))
    # n-independence: at how many alphas with fitted runs of several n do they all agree
    shared = pd.DataFrame({"a": df["alpha_requested"].to_numpy()[fitted], "L": L[fitted]})
    groups = [g["L"] for _, g in shared.groupby("a") if len(g) > 1]
    out["alphas_with_several_n"] = len(groups)
    out["alphas_where_all_n_agree"] = int(sum(g.nunique() == 1 for g in groups))
    # is the growth exponential over the whole range? the slope b below and above the
    # median alpha of the fitted runs
    split = float(np.median(np.unique(alpha[fitted])))
    halves = {}
    for key, sel in (("low", fitted & (alpha <= split)), ("high", fitted & (alpha > split))):
        try:
            halves[key] = fit_exponential(alpha[sel], L[sel])
        except ValueError:
            halves[key] = None
    out["split_alpha"] = split
    out["halves"] = halves
    out["excluded"] = [[int(k), float(a), int(v)] for k, a, v in
                       zip(n[~fitted], df["alpha_requested"].to_numpy()[~fitted], L[~fitted])]
    return out, fitted


# --- figures from the table -----------------------------------------------------------------

def _bottom_axis_only(axes):
    """Rows of chain strips: the x axis (in µm) on the last row only."""
    for ax in axes[:-1]:
        ax.spines["bottom"].set_visible(False)
        ax.tick_params(axis="x", length=0)
    axes[-1].set_xlabel("x (µm)")


def eps_label(eps):
    k = math.log10(eps)
    return f"ε = $10^{{{int(round(k))}}}$" if abs(k - round(k)) < 1e-9 else f"ε = {eps:g}"


def fig1b(res, out, n, alphas):
    """Final configurations of n-sphere chains, one row per alpha, to scale."""
    have = []
    for a, row in _need_rows(res, n, alphas, "fig1b"):
        d = res.run_dir(row)
        try:
            final = runio.read_final(d)
        except (OSError, pd.errors.ParserError) as exc:
            note(f"fig1b: alpha = {a:g}: cannot read {d}/final.csv ({exc}): left out")
            continue
        have.append((a, row, final))
    if not have:
        raise Missing(f"fig1b: none of the runs' final.csv could be read (runs in {res.runs})")
    R = float(have[0][1]["radius"])
    x_max = max(f["x_m"].max() for _, _, f in have)
    fig, axes = plt.subplots(len(have), 1, figsize=(11, 0.55 * len(have) + 1.3), sharex=True,
                             squeeze=False)
    for ax, (a, row, final) in zip(axes[:, 0], have):
        radius = float(row["radius"])
        figures_run.draw_chain(ax, final["x_m"].to_numpy(), final["fragment"].to_numpy(), radius)
        nfrag = int(final["fragment"].max())
        figures_run.chain_axes(ax, (-2.5 * R * UM, x_max * UM + 2.5 * R * UM),
                               (-1.7 * radius * UM, 1.7 * radius * UM))
        ax.set_ylabel(alpha_label(a), rotation=0, ha="right", va="center", fontsize=12)
        ax.text(1.01, 0.5, f"{nfrag} fragments", transform=ax.transAxes, ha="left",
                va="center", fontsize=11)
    _bottom_axis_only(axes[:, 0])
    fig.suptitle(f"Final configurations, n = {n} (spheres to scale, one colour per fragment; "
                 "× = fixed end spheres)", y=0.995)
    fig.tight_layout(h_pad=0.2)
    return save(fig, out, "fig1b_final_configurations")


def fig2(res, out, ns=None, max_fraction=FIT_MAX_FRACTION):
    """First fragment length against alpha, log y, with the exponential fit."""
    df = res.df if ns is None else res.df[res.df["n"].isin(ns)]
    if df.empty:
        raise Missing(f"fig2: no runs with n in {ns}")
    fit, fitted = first_fragment_fit(df, max_fraction)
    style = n_style(df["n"].unique())
    sizes = {k: 10 - 1.3 * i for i, k in enumerate(sorted(style))}  # overlaps stay visible
    fig, ax = plt.subplots(figsize=(10.5, 5.4))
    for n, sub in df.groupby("n"):
        c, m = style[n]
        ms = max(3.5, sizes[n])
        mask = fitted[df["n"].to_numpy() == n]
        ax.plot(sub["alpha"], sub["first_fragment_length"], "-", color=c, lw=0.8, alpha=0.5)
        ax.plot(sub["alpha"][mask], sub["first_fragment_length"][mask], m, color=c, mec="k",
                mew=0.3, ms=ms, label=f"n = {n}", ls="none")
        if (~mask).any():
            ax.plot(sub["alpha"][~mask], sub["first_fragment_length"][~mask], m, mfc="none",
                    mec=c, mew=1.2, ms=ms, ls="none")
    aa = np.linspace(fit["alpha_min"], fit["alpha_max"], 200)
    ax.plot(aa, fit["a"] * np.exp(fit["b"] * aa), "k--", lw=1.6,
            label=f"fit $L_1 = a\\,e^{{b\\alpha}}$ ({fit['n_points']} filled points):\n"
                  f"a = {_pm(fit['a'], fit['a_err'])}, b = {_pm(fit['b'], fit['b_err'])}")
    ax.plot([], [], "o", mfc="none", mec="0.3", ls="none",
            label=f"open: $L_1 > {max_fraction:g}\\,(n-1)$, not fitted")
    ax.set_yscale("log")
    ax.set_xlabel(r"α = $S_r/S_0$")
    ax.set_ylabel("first fragment length $L_1$ (spheres)")
    ax.set_title("First fragment length against α")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.tight_layout()
    return save(fig, out, "fig2_first_fragment_length"), fit


def fig3(res, out, ns=None):
    """Broken fraction against alpha, one curve per n."""
    df = res.df if ns is None else res.df[res.df["n"].isin(ns)]
    if df.empty:
        raise Missing(f"fig3: no runs with n in {ns}")
    style = n_style(df["n"].unique())
    fig, ax = plt.subplots(figsize=(7.5, 5.0))
    ax.axhline(0.5, color="0.5", ls=":", lw=1.2, label="1/2 (all dimers)")
    for n, sub in df.groupby("n"):
        c, m = style[n]
        ax.plot(sub["alpha"], sub["broken_fraction"], "-", marker=m, color=c, ms=4.5,
                label=f"n = {n}")
    ax.set_xlabel(r"α = $S_r/S_0$")
    ax.set_ylabel("broken fraction (broken bridges / (n − 1))")
    ax.set_ylim(0, max(0.6, float(df["broken_fraction"].max()) * 1.05))
    ax.set_title("Fraction of broken bridges against α")
    ax.legend(loc="upper right")
    fig.tight_layout()
    return save(fig, out, "fig3_broken_fraction")


def _eps_columns(df):
    cols = [c for c in df.columns if c.startswith("front_velocity_eps_")]
    return sorted(cols, key=lambda c: float(c[len("front_velocity_eps_"):]))


def fig4(res, out, n):
    """Front velocity L / t_{n-1} against alpha for n, one curve per front eps."""
    sub = res.for_n(n)
    cols = [c for c in _eps_columns(res.df) if sub[c].notna().any()] if len(sub) else []
    if sub.empty:
        raise Missing(f"fig4: the results have no run with n = {n}")
    if not cols:
        raise Missing(f"fig4: no front_velocity_eps_* values for n = {n}")
    cmap = plt.get_cmap("viridis")
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8), gridspec_kw={"width_ratios": [1.5, 1]})
    zoom = sub["alpha"] <= 1.35
    for k, c in enumerate(cols):
        eps = float(c[len("front_velocity_eps_"):])
        color = cmap(k / max(1, len(cols) - 1) * 0.9)
        for ax, part in ((axes[0], sub), (axes[1], sub[zoom])):
            ax.plot(part["alpha"], part[c], "-o", color=color, ms=3.5,
                    label=eps_label(eps) + (" (default)" if k == 0 else ""))
    for ax in axes:
        ax.axvline(PAPER_FRONT_MINIMUM, color="r", ls=":", lw=1.2,
                   label=f"α = {PAPER_FRONT_MINIMUM} (paper's minimum)")
        ax.set_xlabel(r"α = $S_r/S_0$")
    for ax in axes:
        ax.set_ylabel("front velocity $L/t_{n-1}$ (m/s)")
    crit = ", ".join(sorted(set(sub["front_criterion"].astype(str)))) \
        if "front_criterion" in sub else "?"
    axes[0].set_title(f"Front velocity, n = {n} ({crit} front criterion)")
    axes[1].set_title("zoom: α ≤ 1.35")
    if not zoom.any():
        axes[1].text(0.5, 0.5, "no runs with α ≤ 1.35", ha="center", transform=axes[1].transAxes)
    axes[0].legend(loc="lower right", ncol=2)
    fig.tight_layout()
    return save(fig, out, "fig4_front_velocity")


# --- figures that need dense snapshots ------------------------------------------------------

def dense_runs(res, n, alphas, dense_root, every, what):
    """{alpha: run directory} of reruns with snapshots every `every` steps.

    Each rerun has exactly the inputs (summary.json params) of the sweep's run,
    checked by the parameter hash, and goes through the sweep runner as the
    sweep DENSE_SWEEP under dense_root; complete reruns are reused.
    """
    import sweep  # noqa: E402  (imported late: it pulls in the engines)
    todo = {}
    for a, row in _need_rows(res, n, alphas, what):
        src = res.run_dir(row)
        try:
            s = runio.read_summary(src)
        except runio.IncompleteRun as exc:
            note(f"{what}: alpha = {a:g}: {exc}: left out")
            continue
        fixed = {k: v for k, v in s["params"].items() if v is not None}
        fixed["snapshot_every"] = every
        (pt,) = sweep.build_points(DENSE_SWEEP, "fast", {}, fixed, root=dense_root)
        differ = _input_differences(pt.params, s["params"])
        if differ:
            note(f"{what}: alpha = {a:g}: the rerun's inputs would differ from {src.name} "
                 f"({differ}): left out")
            continue
        if Path(pt.out).name.rsplit("-", 1)[-1] != s["params_hash"]:
            note(f"{what}: alpha = {a:g}: note: same inputs as {src.name}, but the parameter "
                 "set has new fields (at their defaults) since that run, so the rerun has "
                 f"another hash: {Path(pt.out).name}")
        todo[a] = (pt, s)
    if not todo:
        raise Missing(f"{what}: no run to redo with dense snapshots")
    rep = sweep.run_sweep(DENSE_SWEEP, [pt for pt, _ in todo.values()], progress=False,
                          root=dense_root)
    if rep["done"]:
        note(f"{what}: " + sweep.report_line(rep).splitlines()[0])
    failed = {Path(r["out"]).name: r["reason"] for r in rep["failed"]}
    out = {}
    for a, (pt, s) in todo.items():
        d = Path(pt.out)
        if d.name in failed or not runio.is_complete(d, verify=False):
            note(f"{what}: alpha = {a:g}: the dense rerun failed ({failed.get(d.name, '?')}): "
                 "left out")
            continue
        s2 = runio.read_summary(d)
        if (s2["steps"], s2["fragment_lengths"]) != (s["steps"], s["fragment_lengths"]):
            note(f"{what}: warning: alpha = {a:g}: the dense rerun {d.name} differs from the "
                 f"sweep's run ({s2['steps']} vs {s['steps']} steps, fragments "
                 f"{s2['fragment_lengths']} vs {s['fragment_lengths']})")
        out[a] = d
    if not out:
        raise Missing(f"{what}: no dense rerun available")
    return out


def _input_differences(params, source):
    """'' if ChainParams `params` are the inputs recorded in `source` (summary params),
    fields added to ChainParams since then counting as equal at their defaults."""
    import parameters
    defaults = parameters.ChainParams().to_dict()
    have = params.to_dict()
    out = []
    for k, v in have.items():
        want = source[k] if k in source else defaults[k]
        if k == "front_eps":
            same = sorted(map(float, v)) == sorted(map(float, want))
        else:
            same = v == want
        if not same:
            out.append(f"{k}: {v!r} vs {want!r}")
    out += [f"{k}: unknown to this version" for k in source if k not in have]
    return "; ".join(out)


class Chain:
    """One run directory read for pictures at any instant."""

    def __init__(self, run_dir, eps=None):
        self.dir = Path(run_dir)
        self.summary = runio.read_summary(run_dir)
        self.n = int(self.summary["n"])
        self.radius = float(self.summary["params"]["radius"])
        self.alpha = float(self.summary["alpha"])
        events = runio.read_events(run_dir)
        self.bridges = figures_run.bridge_states(events, self.n)
        self.fronts, self.eps = figures_run.front_events(events, eps)
        if self.fronts.empty:
            raise Missing(f"{self.dir.name}: no front events for ε = {eps}")
        self.snaps = figures_run.snapshot_table(runio.read_snapshots(run_dir))
        self.final = runio.read_final(run_dir)

    def front_time(self, bridge):
        """First arrival of the front at `bridge` (s), inf if never."""
        t = self.fronts.loc[self.fronts["bridge"] == bridge, "t_s"]
        return float(t.min()) if len(t) else math.inf


def choose_instant(chains, t_us=None):
    """The common instant of fig5 (s) and why: the snapshot time closest to when the front
    of the slowest chain (latest arrival at bridge n-1) reaches the middle bridge."""
    if t_us is not None:
        return t_us / US, "chosen with --fig5-time-us"
    slow_a, slow = max(chains.items(), key=lambda kv: (kv[1].front_time(kv[1].n - 1),
                                                       kv[1].summary["t_end"]))
    mid = (slow.n - 1 + 1) // 2
    t_mid = slow.front_time(mid)
    if not math.isfinite(t_mid):
        t_mid = 0.5 * float(slow.summary["t_end"])
    times = slow.snaps[0]
    t = float(times[np.argmin(np.abs(times - t_mid))])
    return t, f"the front of the slowest chain (α = {slow_a:g}) is at bridge {mid} of {slow.n - 1}"


def fig5(res, out, n, alphas, dense_root, every, eps=None, t_us=None):
    """n-sphere chains for several alpha at one common instant, the front marked."""
    runs = dense_runs(res, n, alphas, dense_root, every, "fig5")
    chains = {a: Chain(d, eps) for a, d in runs.items()}
    t, why = choose_instant(chains, t_us)
    R = max(c.radius for c in chains.values())
    x_max = max(float(c.snaps[1][0].max()) for c in chains.values())
    fig, axes = plt.subplots(len(chains), 1, figsize=(11, 1.05 * len(chains) + 1.2),
                             sharex=True, squeeze=False)
    info = {}
    for ax, (a, c) in zip(axes[:, 0], chains.items()):
        x = figures_run.positions_at(c.snaps, t)
        intact = figures_run.intact_at(c.bridges, t)
        figures_run.draw_bridges(ax, x, intact, c.radius)
        figures_run.draw_chain(ax, x, fragments.fragment_ids(intact), c.radius)
        fr = figures_run.front_at(c.fronts, t)
        if fr is not None:
            xp = float(fr["x_per"]) * UM
            ax.annotate("", xy=(xp, 1.15 * c.radius * UM), xytext=(xp, 3.6 * c.radius * UM),
                        arrowprops=dict(color="red", width=2.2, headwidth=8, headlength=7),
                        annotation_clip=False)
            label = f"front at bridge {int(fr['bridge'])}, x = {xp:.1f} µm"
            info[a] = {"bridge": int(fr["bridge"]), "x_per_um": xp}
        else:
            label = "no front yet"
        figures_run.chain_axes(ax, (-2.5 * R * UM, x_max * UM + 2.5 * R * UM),
                               (-1.6 * R * UM, 3.8 * R * UM))
        ax.set_ylabel(alpha_label(a), rotation=0, ha="right", va="center", fontsize=12)
        nb = int(np.count_nonzero(~intact))
        ax.text(1.01, 0.5, f"{label}\n{nb} bridge{'s' if nb != 1 else ''} broken",
                transform=ax.transAxes, ha="left", va="center", fontsize=10.5)
    _bottom_axis_only(axes[:, 0])
    eps_used = next(iter(chains.values())).eps
    fig.suptitle(f"n = {n}, all at t = {t * US:.3f} µs: {why}\n"
                 f"red arrows: front position (ε = {eps_used:g}); colours: fragments at that "
                 "instant; blue bars: intact bridges", fontsize=11.5, y=1.0)
    fig.tight_layout(h_pad=0.1)
    return save(fig, out, "fig5_front_snapshots"), {"t_s": t, "why": why, "eps": eps_used,
                                                    "fronts": info}


def movie(res, out, n, alpha, dense_root, every, frames, fps, eps=None, mp4=True):
    import movie as movie_mod
    runs = dense_runs(res, n, [alpha], dense_root, every, "movie")
    d = runs[alpha]
    return movie_mod.make_movie(Chain(d, eps), out, f"movie_n{n}_a{alpha:g}", frames=frames,
                                fps=fps, mp4=mp4)


# --- captions -------------------------------------------------------------------------------

def merge_captions(path, new_text):
    """captions.md: the paragraphs of new_text replace those of the same figure in path,
    the paragraphs of figures not remade this time are kept."""
    def paragraphs(text):
        out = {}
        for par in text.split("\n\n"):
            par = par.strip()
            if par.startswith("**") and "**" in par[2:]:
                out[par[2:par.index("**", 2)]] = par
        return out
    old = paragraphs(Path(path).read_text()) if Path(path).is_file() else {}
    new = paragraphs(new_text)
    merged = {**old, **new}
    order = [s for s in (*STEMS_IN_ORDER, *sorted(merged)) if s in merged]
    head = new_text.split("\n\n", 1)[0]
    return "\n\n".join([head] + [merged[s] for s in dict.fromkeys(order)]) + "\n"


STEMS_IN_ORDER = ("fig1b_final_configurations", "fig2_first_fragment_length",
                  "fig3_broken_fraction", "fig4_front_velocity", "fig5_front_snapshots")


def _halves_text(fit):
    lo, hi = fit["halves"].get("low"), fit["halves"].get("high")
    if not lo or not hi:
        return ""
    text = (f" Fitted separately, b = {_pm(lo['b'], lo['b_err'])} for α ≤ {fit['split_alpha']:g}"
            f" and b = {_pm(hi['b'], hi['b_err'])} above")
    gap = hi["b"] - lo["b"]
    if abs(gap) > 2 * math.hypot(lo["b_err"], hi["b_err"]):
        text += (": L1 grows " + ("more slowly" if gap < 0 else "faster")
                 + " than one exponential at large α, which is why the per-n fits (each n "
                   "reaching a different α range) differ")
    return text + "."


def captions(made, fit, instant, args):
    lines = [f"# Figures of the sweep results {args.results}", ""]
    if "fig1b" in made:
        lines += ["**fig1b_final_configurations**: final configurations for n = "
                  f"{args.n}, one row per α, spheres to scale and coloured by fragment.", ""]
    if fit:
        lines += ["**fig2_first_fragment_length**: first fragment length L1 (spheres, log "
                  f"scale) against α for n = {', '.join(map(str, fit['ns']))}. Fit "
                  f"{fit['model']} ({fit['method']}) on {fit['n_points']} runs, "
                  f"{fit['selection']}; α in [{fit['alpha_min']:g}, {fit['alpha_max']:g}]: "
                  f"a = {_pm(fit['a'], fit['a_err'])}, b = {_pm(fit['b'], fit['b_err'])}, "
                  f"rms of ln L1 residuals {fit['rms_ln']:.3f}."
                  + (f" For comparison, on every run with L1 < n - 1 ({fit['uncapped']['n_points']}"
                     f" runs): a = {_pm(fit['uncapped']['a'], fit['uncapped']['a_err'])}, "
                     f"b = {_pm(fit['uncapped']['b'], fit['uncapped']['b_err'])}."
                     if fit.get("uncapped") else "")
                  + " Per n: "
                  + "; ".join(f"n = {k}: a = {_pm(v['a'], v['a_err'])}, "
                              f"b = {_pm(v['b'], v['b_err'])} ({v['n_points']} runs)"
                              for k, v in fit["per_n"].items())
                  + f". Where several n have fitted runs at the same α, L1 is the same for "
                  f"all of them at {fit['alphas_where_all_n_agree']} of "
                  f"{fit['alphas_with_several_n']} such α." + _halves_text(fit), ""]
    if "fig3" in made:
        lines += ["**fig3_broken_fraction**: broken bridges / (n − 1) against α, one curve "
                  "per n; dotted line 1/2 (all dimers).", ""]
    if "fig4" in made:
        lines += [f"**fig4_front_velocity**: L/t_(n−1) against α for n = {args.n}, one "
                  "curve per front threshold ε (two-sided criterion, SPEC §7); right: zoom "
                  "on α ≤ 1.35.", ""]
    if instant:
        lines += [f"**fig5_front_snapshots**: n = {args.n} at t = {instant['t_s'] * US:.4f} µs "
                  f"({instant['why']}); red arrows mark x_per of the latest front event "
                  f"(ε = {instant['eps']:g}) at or before t: "
                  + "; ".join(f"α = {a:g}: bridge {v['bridge']}, x = {v['x_per_um']:.1f} µm"
                              for a, v in instant["fronts"].items()) + ".", ""]
    if "movie" in made:
        lines += [f"**movie_n{args.n}_a{args.movie_alpha:g}**: the motion of the chain, "
                  "spheres coloured by the fragment they end in, intact bridges in blue, "
                  "front (red arrow), time in µs.", ""]
    return "\n".join(lines)


# --- command line ---------------------------------------------------------------------------

def _floats(text):
    return [float(v) for v in grids.expand(text)]


def build_parser():
    ap = argparse.ArgumentParser(
        prog="postprocess/figures.py",
        description="Make every figure of the paper (SPEC.md section 8) from a sweep's "
                    "results table and run directories: PNG and PDF files in --out.",
        epilog="Only fig5 and the movie simulate: they rerun their chains with dense "
               f"snapshots as the sweep '{DENSE_SWEEP}' (fast engine, identical inputs), "
               "reusing complete reruns. Exit status 1 if no figure could be made.")
    ap.add_argument("--sweep", default="paper",
                    help="sweep name; sets the defaults of --results (results/NAME.csv) and "
                         "--runs (runs/sweeps/NAME) (default: paper)")
    ap.add_argument("--results", type=Path, default=None,
                    help="aggregated results table of the sweep (CSV, one row per run)")
    ap.add_argument("--runs", type=Path, default=None,
                    help="directory holding the sweep's run directories (the 'run' column)")
    ap.add_argument("--out", type=Path, default=ROOT / "figures",
                    help="output directory for the figures (default: figures/ of the project)")
    ap.add_argument("--only", default=",".join(FIGURES),
                    help=f"comma-separated subset of {', '.join(FIGURES)} (default: all)")
    ap.add_argument("--n", type=int, default=DEFAULT_N,
                    help="chain length of fig1b, fig4, fig5 and the movie (default: 32)")
    ap.add_argument("--ns", default=None,
                    help="chain lengths shown in fig2 and fig3 (a list; default: all in the table)")
    ap.add_argument("--fit-max-fraction", type=float, default=FIT_MAX_FRACTION,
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
    ap.add_argument("--movie-alpha", type=float, default=MOVIE_ALPHA,
                    help="alpha of the movie's chain (default: %(default)s)")
    ap.add_argument("--movie-frames", type=int, default=200,
                    help="number of movie frames spread over the whole run (default: %(default)s)")
    ap.add_argument("--movie-fps", type=int, default=20, help="movie frames per second")
    ap.add_argument("--no-mp4", action="store_true", help="write the GIF only, no MP4")
    ap.add_argument("--dense-root", type=Path, default=None,
                    help=f"where the sweep '{DENSE_SWEEP}' of dense-snapshot reruns lives "
                         "(default: the parent directory of --runs)")
    ap.add_argument("--dense-every", type=int, default=DENSE_EVERY,
                    help="snapshot interval (steps) of the dense reruns (default: %(default)s)")
    return ap


def main(argv=None):
    args = build_parser().parse_args(argv)
    t_start = time.perf_counter()
    if args.results is None:
        args.results = ROOT / "results" / f"{args.sweep}.csv"
    if args.runs is None:
        args.runs = ROOT / "runs" / "sweeps" / args.sweep
    dense_root = args.dense_root or args.runs.parent
    only = [s.strip() for s in args.only.split(",") if s.strip()]
    unknown = [s for s in only if s not in FIGURES]
    if unknown:
        print(f"error: --only: unknown figure {', '.join(unknown)} (valid: {', '.join(FIGURES)})",
              file=sys.stderr)
        return 2
    ns = [int(v) for v in grids.expand(args.ns)] if args.ns else None
    try:
        res = Results.load(args.results, args.runs)
    except Missing as exc:
        print(f"error: {exc}; no figure made", file=sys.stderr)
        return 1
    note(f"results: {args.results}: {len(res.df)} runs, n = {', '.join(map(str, res.ns))}; "
         f"runs in {args.runs}; figures to {args.out}")
    args.out.mkdir(parents=True, exist_ok=True)
    jobs = {
        "fig1b": lambda: fig1b(res, args.out, args.n, _floats(args.fig1b_alphas)),
        "fig2": lambda: fig2(res, args.out, ns, args.fit_max_fraction),
        "fig3": lambda: fig3(res, args.out, ns),
        "fig4": lambda: fig4(res, args.out, args.n),
        "fig5": lambda: fig5(res, args.out, args.n, _floats(args.fig5_alphas), dense_root,
                             args.dense_every, args.front_eps, args.fig5_time_us),
        "movie": lambda: movie(res, args.out, args.n, args.movie_alpha, dense_root,
                               args.dense_every, args.movie_frames, args.movie_fps,
                               args.front_eps, mp4=not args.no_mp4),
    }
    made, skipped, failed, fit, instant = {}, [], [], None, None
    for name in only:
        t0 = time.perf_counter()
        try:
            result = jobs[name]()
        except Missing as exc:
            note(f"{name}: skipped: {exc}")
            skipped.append(name)
            continue
        except Exception:  # a bug, not missing data: report it, make the rest, exit 1
            traceback.print_exc()
            note(f"{name}: FAILED with an error (see above)")
            failed.append(name)
            continue
        if name == "fig2":
            result, fit = result
            runio.atomic_write(args.out / "fig2_fit.json",
                         lambda tmp: tmp.write_text(json.dumps(fit, indent=2) + "\n"))
            result = result + [args.out / "fig2_fit.json"]
            note(f"fig2: fit {FIT_MODEL} on {fit['n_points']} runs with L1 <= "
                 f"{fit['max_fraction']:g} (n - 1): "
                 f"a = {_pm(fit['a'], fit['a_err'])}, b = {_pm(fit['b'], fit['b_err'])}")
        if name == "fig5":
            result, instant = result
            note(f"fig5: t = {instant['t_s'] * US:.4f} µs ({instant['why']})")
        made[name] = result
        note(f"{name}: {', '.join(p.name for p in result)} ({time.perf_counter() - t0:.1f} s)")
    if made:
        runio.atomic_write_text(args.out / "captions.md", merge_captions(
            args.out / "captions.md", captions(made, fit, instant, args)))
    total = time.perf_counter() - t_start
    note(f"figures: {len(made)} made ({', '.join(made) or 'none'}), {len(skipped)} skipped"
         + (f" ({', '.join(skipped)})" if skipped else "")
         + (f", {len(failed)} FAILED ({', '.join(failed)})" if failed else "")
         + f"; {total:.1f} s")
    return 0 if made and not failed else 1


if __name__ == "__main__":
    sys.exit(main())
