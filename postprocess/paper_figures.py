"""The paper's figures (SPEC.md section 8) from a sweep's results table and run directories.

fig1b ... fig4 come from the table and the runs' files; fig5 and the movie need
dense snapshots, so their chains are rerun (same inputs, checked by the
parameter hash) as the sweep DENSE_SWEEP; `draw(name, ...)` makes any of
them. The figure style is STYLE (use_style()). Details: docs/report.md.
"""
import dataclasses
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

import layout  # noqa: E402  (the checkout, for paths shown relative to it)
from . import fits  # noqa: E402
from model import fragments  # noqa: E402
from sweeps import grids  # noqa: E402
from . import movie as movie_file  # noqa: E402
from model import picture  # noqa: E402
from . import run_history  # noqa: E402
from model import rundir  # noqa: E402

FIGURES = ("fig1b", "fig2", "fig3", "fig4", "fig5", "movie")
STEMS = {"fig1b": "fig1b_final_configurations", "fig2": "fig2_first_fragment_length",
         "fig3": "fig3_broken_fraction", "fig4": "fig4_front_velocity",
         "fig5": "fig5_front_snapshots"}
DENSE_SWEEP = "figures-dense"
DENSE_EVERY = 10          # snapshot every 10 steps (about 2 ns) for fig5 and the movie
DEFAULT_N = 32
MOVIE_ALPHA = 1.5
PAPER_FRONT_MINIMUM = 1.12   # alpha below which the paper sees the front speed up
UM, US = 1e6, 1e6

# the one figure style of the project's figures and report (fonts >= 10 pt)
STYLE = {
    "font.size": 11, "axes.labelsize": 12, "axes.titlesize": 12, "legend.fontsize": 10,
    "xtick.labelsize": 10.5, "ytick.labelsize": 10.5, "figure.titlesize": 12,
    "savefig.dpi": 150, "figure.dpi": 100, "axes.grid": True, "grid.alpha": 0.3,
    "lines.linewidth": 1.4, "lines.markersize": 5,
}
N_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "<", ">", "h")
REQUIRED = ("run", "n", "alpha_requested", "alpha", "first_fragment_length",
            "broken_fraction", "radius")


def use_style():
    """Apply STYLE to matplotlib (every figure drawn afterwards)."""
    plt.rcParams.update(STYLE)


@dataclasses.dataclass
class Settings:
    """What the figures are drawn with (the options of postprocess/figures.py)."""
    n: int = DEFAULT_N                   # chain length of fig1b, fig4, fig5, movie
    ns: list = None                      # chain lengths of fig2, fig3 (None: all)
    fit_max_fraction: float = fits.FIT_MAX_FRACTION
    fig1b_alphas: tuple = grids.FIG1B_ALPHAS
    fig5_alphas: tuple = grids.FIG5_ALPHAS
    fig5_time_us: float = None
    front_eps: float = None              # front marks of fig5, movie (None: smallest)
    movie_alpha: float = MOVIE_ALPHA
    movie_frames: int = 200
    movie_fps: int = 20
    mp4: bool = True
    dense_root: Path = None              # home of the sweep DENSE_SWEEP
    dense_every: int = DENSE_EVERY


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
        paths.append(rundir.atomic_write(
            Path(out) / f"{stem}.{ext}",
            lambda tmp: fig.savefig(tmp, format=ext, bbox_inches="tight", metadata=meta[ext])))
    plt.close(fig)
    return paths


def n_style(ns):
    """{n: (colour, marker)}, the same n always drawn alike within a figure set."""
    cmap = plt.get_cmap("tab10")
    return {n: (cmap(i % 10), N_MARKERS[i % len(N_MARKERS)]) for i, n in enumerate(sorted(ns))}


def alpha_label(a):
    return f"α = {a:g}"


def eps_label(eps):
    k = math.log10(eps)
    return f"ε = $10^{{{int(round(k))}}}$" if abs(k - round(k)) < 1e-9 else f"ε = {eps:g}"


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


# --- figures from the table -----------------------------------------------------------------

def _bottom_axis_only(axes):
    """Rows of chain strips: the x axis (in µm) on the last row only."""
    for ax in axes[:-1]:
        ax.spines["bottom"].set_visible(False)
        ax.tick_params(axis="x", length=0)
    axes[-1].set_xlabel("x (µm)")


def fig1b(res, out, n, alphas):
    """Final configurations of n-sphere chains, one row per alpha, to scale."""
    have = []
    for a, row in _need_rows(res, n, alphas, "fig1b"):
        d = res.run_dir(row)
        try:
            final = rundir.read_final(d)
        except (OSError, pd.errors.ParserError) as exc:
            note(f"fig1b: alpha = {a:g}: cannot read {d}/final.csv ({exc}): left out")
            continue
        have.append((a, row, final))
    if not have:
        raise Missing(f"fig1b: none of the runs' final.csv could be read (runs in {res.runs})")
    R = float(have[0][1]["radius"])
    x_max = max(f["x_m"].max() for _, _, f in have)
    # panel (a), as the paper's: the initial chain of the first alpha, bridge 1 cut
    a0, row0, _ = have[0]
    start = rundir.read_summary(res.run_dir(row0))
    x0 = np.arange(start["n"]) * start["spacing"]
    intact0 = np.ones(start["n"] - 1, dtype=bool)
    intact0[0] = False
    fig, axes = plt.subplots(len(have) + 1, 1, figsize=(11, 0.55 * (len(have) + 1) + 1.6),
                             sharex=True, squeeze=False)
    rows = [(axes[0, 0], f"(a) t = 0\n{alpha_label(a0)}", x0, fragments.fragment_ids(intact0),
             float(row0["radius"]), intact0, "bridge 1 cut")]
    for k, (ax, (a, row, final)) in enumerate(zip(axes[1:, 0], have)):
        nfrag = int(final["fragment"].max())
        rows.append((ax, ("(b) " if k == 0 else "") + alpha_label(a), final["x_m"].to_numpy(), final["fragment"].to_numpy(),
                     float(row["radius"]), None, f"{nfrag} fragments"))
    for ax, label, x, frag, radius, bridges, text in rows:
        if bridges is not None:
            picture.draw_bridges(ax, x, bridges, radius)
        picture.draw_chain(ax, x, frag, radius)
        picture.chain_axes(ax, (-2.5 * R * UM, x_max * UM + 2.5 * R * UM),
                           (-1.7 * radius * UM, 1.7 * radius * UM))
        ax.set_ylabel(label, rotation=0, ha="right", va="center", fontsize=12)
        ax.text(1.01, 0.5, text, transform=ax.transAxes, ha="left", va="center", fontsize=11)
    _bottom_axis_only(axes[:, 0])
    fig.suptitle(f"(a) the initial chain, (b) final configurations (the paper's end rule), n = {n} "
                 "(spheres to scale, one colour per fragment; × = fixed end spheres; blue: "
                 "bridges)", y=0.995, fontsize=11)
    fig.tight_layout(h_pad=0.2)
    return save(fig, out, "fig1b_final_configurations")


def fig2(res, out, ns=None, max_fraction=fits.FIT_MAX_FRACTION):
    """First fragment length against alpha, log y, with the exponential fit."""
    df = res.df if ns is None else res.df[res.df["n"].isin(ns)]
    if df.empty:
        raise Missing(f"fig2: no runs with n in {ns}")
    try:
        fit, fitted = fits.first_fragment_fit(df, max_fraction)
    except ValueError as exc:
        raise Missing(f"fig2: {exc}") from None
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
                  f"a = {fits.pm(fit['a'], fit['a_err'])}, b = {fits.pm(fit['b'], fit['b_err'])}")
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
    from sweeps import executors  # noqa: E402  (imported late: it pulls in the engines)
    todo = {}
    for a, row in _need_rows(res, n, alphas, what):
        src = res.run_dir(row)
        try:
            s = rundir.read_summary(src)
        except rundir.IncompleteRun as exc:
            note(f"{what}: alpha = {a:g}: {exc}: left out")
            continue
        fixed = {k: v for k, v in s["params"].items() if v is not None}
        fixed["snapshot_every"] = every
        (pt,) = grids.build_points(DENSE_SWEEP, "fast", {}, fixed, root=dense_root)
        differ = input_differences(pt.params, s["params"])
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
    rep = executors.run_sweep(DENSE_SWEEP, [pt for pt, _ in todo.values()], progress=False,
                          root=dense_root)
    if rep["done"]:
        note(f"{what}: " + executors.report_line(rep).splitlines()[0])
    failed = {Path(r["out"]).name: r["reason"] for r in rep["failed"]}
    out = {}
    for a, (pt, s) in todo.items():
        d = Path(pt.out)
        if d.name in failed or not rundir.is_complete(d, verify=False):
            note(f"{what}: alpha = {a:g}: the dense rerun failed ({failed.get(d.name, '?')}): "
                 "left out")
            continue
        s2 = rundir.read_summary(d)
        if (s2["steps"], s2["fragment_lengths"]) != (s["steps"], s["fragment_lengths"]):
            note(f"{what}: warning: alpha = {a:g}: the dense rerun {d.name} differs from the "
                 f"sweep's run ({s2['steps']} vs {s['steps']} steps, fragments "
                 f"{s2['fragment_lengths']} vs {s['fragment_lengths']})")
        out[a] = d
    if not out:
        raise Missing(f"{what}: no dense rerun available")
    return out


def input_differences(params, source):
    """'' if ChainParams `params` are the inputs recorded in `source` (summary params),
    fields added to ChainParams since then counting as equal at their defaults."""
    from model import parameters  # noqa: E402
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
        self.summary = rundir.read_summary(run_dir)
        self.n = int(self.summary["n"])
        self.radius = float(self.summary["params"]["radius"])
        self.alpha = float(self.summary["alpha"])
        events = rundir.read_events(run_dir)
        self.bridges = run_history.bridge_states(events, self.n)
        self.fronts, self.eps = run_history.front_events(events, eps)
        if self.fronts.empty:
            raise Missing(f"{self.dir.name}: no front events for ε = {eps}")
        # the front at a threshold well above rounding, next to the smallest one
        self.fronts_coarse, self.eps_coarse = run_history.front_events(events, COARSE_EPS)
        self.snaps = run_history.snapshot_table(rundir.read_snapshots(run_dir))
        self.final = rundir.read_final(run_dir)

    def front_time(self, bridge):
        """First arrival of the front at `bridge` (s), inf if never."""
        t = self.fronts.loc[self.fronts["bridge"] == bridge, "t_s"]
        return float(t.min()) if len(t) else math.inf


COARSE_EPS = 1e-2   # fig5's second front: a threshold far above rounding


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
        x = run_history.positions_at(c.snaps, t)
        intact = run_history.intact_at(c.bridges, t)
        picture.draw_bridges(ax, x, intact, c.radius)
        picture.draw_chain(ax, x, fragments.fragment_ids(intact), c.radius)
        coarse = run_history.front_at(c.fronts_coarse, t) if len(c.fronts_coarse) else None
        if coarse is not None:
            xc = float(coarse["x_per"]) * UM
            ax.annotate("", xy=(xc, 1.15 * c.radius * UM), xytext=(xc, 3.6 * c.radius * UM),
                        arrowprops=dict(color="darkorange", width=2.2, headwidth=8,
                                        headlength=7), annotation_clip=False)
        fr = run_history.front_at(c.fronts, t)
        if fr is not None:
            xp = float(fr["x_per"]) * UM
            ax.annotate("", xy=(xp, 1.15 * c.radius * UM), xytext=(xp, 3.6 * c.radius * UM),
                        arrowprops=dict(color="red", width=2.2, headwidth=8, headlength=7),
                        annotation_clip=False)
            label = f"front at bridge {int(fr['bridge'])}, x = {xp:.1f} µm"
            info[a] = {"bridge": int(fr["bridge"]), "x_per_um": xp}
        else:
            label = "no front yet"
        picture.chain_axes(ax, (-2.5 * R * UM, x_max * UM + 2.5 * R * UM),
                           (-1.6 * R * UM, 3.8 * R * UM))
        ax.set_ylabel(alpha_label(a), rotation=0, ha="right", va="center", fontsize=12)
        nb = int(np.count_nonzero(~intact))
        ax.text(1.01, 0.5, f"{label}\n{nb} bridge{'s' if nb != 1 else ''} broken",
                transform=ax.transAxes, ha="left", va="center", fontsize=10.5)
    _bottom_axis_only(axes[:, 0])
    eps_used = next(iter(chains.values())).eps
    fig.suptitle(f"n = {n}, all at t = {t * US:.3f} µs: {why}\n"
                 f"red arrows: front at ε = {eps_used:g} (the rounding-level leading edge); orange: "
                 f"ε = {COARSE_EPS:g}; colours: fragments at that instant; blue bars: intact "
                 "bridges", fontsize=11.5, y=1.0)
    fig.tight_layout(h_pad=0.1)
    return save(fig, out, "fig5_front_snapshots"), {"t_s": t, "why": why, "eps": eps_used,
                                                    "fronts": info}


def movie(res, out, n, alpha, dense_root, every, frames, fps, eps=None, mp4=True):
    """The motion of one chain (movie.py) from its dense rerun."""
    runs = dense_runs(res, n, [alpha], dense_root, every, "movie")
    return movie_file.make_movie(Chain(runs[alpha], eps), out, f"movie_n{n}_a{alpha:g}",
                                 frames=frames, fps=fps, mp4=mp4)


def draw(name, res, out, s):
    """Figure `name` (one of FIGURES) of the Results `res` into `out` with the Settings `s`.

    Returns (paths, info): info is the fit of fig2, the instant of fig5, else None.
    Missing if the results do not allow the figure.
    """
    dense_root = s.dense_root or res.runs.parent
    if name == "fig1b":
        return fig1b(res, out, s.n, s.fig1b_alphas), None
    if name == "fig2":
        return fig2(res, out, s.ns, s.fit_max_fraction)
    if name == "fig3":
        return fig3(res, out, s.ns), None
    if name == "fig4":
        return fig4(res, out, s.n), None
    if name == "fig5":
        return fig5(res, out, s.n, s.fig5_alphas, dense_root, s.dense_every, s.front_eps,
                    s.fig5_time_us)
    if name == "movie":
        return movie(res, out, s.n, s.movie_alpha, dense_root, s.dense_every, s.movie_frames,
                     s.movie_fps, s.front_eps, mp4=s.mp4), None
    raise ValueError(f"unknown figure {name!r} (valid: {', '.join(FIGURES)})")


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
    order = [s for s in (*STEMS.values(), *sorted(merged)) if s in merged]
    head = new_text.split("\n\n", 1)[0]
    return "\n\n".join([head] + [merged[s] for s in dict.fromkeys(order)]) + "\n"


def _halves_text(fit):
    lo, hi = fit["halves"].get("low"), fit["halves"].get("high")
    if not lo or not hi:
        return ""
    text = (f" Fitted separately, b = {fits.pm(lo['b'], lo['b_err'])} for "
            f"α ≤ {fit['split_alpha']:g} and b = {fits.pm(hi['b'], hi['b_err'])} above")
    gap = hi["b"] - lo["b"]
    if abs(gap) > 2 * math.hypot(lo["b_err"], hi["b_err"]):
        text += (": L1 grows " + ("more slowly" if gap < 0 else "faster")
                 + " than one exponential at large α, which is why the per-n fits (each n "
                   "reaching a different α range) differ")
    return text + "."


def captions(made, fit, instant, results, s):
    """captions.md for the figures `made` from the table `results` with the Settings `s`."""
    try:   # relative to the checkout: the same captions.md from every clone
        shown = Path(results).resolve().relative_to(layout.ROOT)
    except ValueError:
        shown = results
    lines = [f"# Figures of the sweep results {shown}", ""]
    if "fig1b" in made:
        lines += ["**fig1b_final_configurations**: final configurations for n = "
                  f"{s.n}, one row per α, spheres to scale and coloured by fragment.", ""]
    if fit:
        lines += ["**fig2_first_fragment_length**: first fragment length L1 (spheres, log "
                  f"scale) against α for n = {', '.join(map(str, fit['ns']))}. Fit "
                  f"{fit['model']} ({fit['method']}) on {fit['n_points']} runs, "
                  f"{fit['selection']}; α in [{fit['alpha_min']:g}, {fit['alpha_max']:g}]: "
                  f"a = {fits.pm(fit['a'], fit['a_err'])}, "
                  f"b = {fits.pm(fit['b'], fit['b_err'])}, "
                  f"rms of ln L1 residuals {fit['rms_ln']:.3f}."
                  + (f" For comparison, on every run with L1 < n - 1 "
                     f"({fit['uncapped']['n_points']} runs): "
                     f"a = {fits.pm(fit['uncapped']['a'], fit['uncapped']['a_err'])}, "
                     f"b = {fits.pm(fit['uncapped']['b'], fit['uncapped']['b_err'])}."
                     if fit.get("uncapped") else "")
                  + " Per n: "
                  + "; ".join(f"n = {k}: a = {fits.pm(v['a'], v['a_err'])}, "
                              f"b = {fits.pm(v['b'], v['b_err'])} ({v['n_points']} runs)"
                              for k, v in fit["per_n"].items())
                  + f". Where several n have fitted runs at the same α, L1 is the same for "
                  f"all of them at {fit['alphas_where_all_n_agree']} of "
                  f"{fit['alphas_with_several_n']} such α." + _halves_text(fit), ""]
    if "fig3" in made:
        lines += ["**fig3_broken_fraction**: broken bridges / (n − 1) against α, one curve "
                  "per n; dotted line 1/2 (all dimers).", ""]
    if "fig4" in made:
        lines += [f"**fig4_front_velocity**: L/t_(n−1) against α for n = {s.n}, one "
                  "curve per front threshold ε (two-sided criterion, SPEC §7); right: zoom "
                  "on α ≤ 1.35.", ""]
    if instant:
        lines += [f"**fig5_front_snapshots**: n = {s.n} at t = {instant['t_s'] * US:.4f} µs "
                  f"({instant['why']}); red arrows mark x_per of the latest front event "
                  f"(ε = {instant['eps']:g}) at or before t: "
                  + "; ".join(f"α = {a:g}: bridge {v['bridge']}, x = {v['x_per_um']:.1f} µm"
                              for a, v in instant["fronts"].items()) + ".", ""]
    if "movie" in made:
        lines += [f"**movie_n{s.n}_a{s.movie_alpha:g}**: the motion of the chain, "
                  "spheres coloured by the fragment they end in, intact bridges in blue, "
                  "front (red arrow), time in µs.", ""]
    return "\n".join(lines)


