"""The figures of the front-velocity study (postprocess/front_study.py): velocity against
alpha and n, pushed or pulled, the local speed along the chain (docs/front-theory.md).
"""
import math
from pathlib import Path

import numpy as np
import pandas as pd

from .front_analysis import (LAMBDA, MAIN, PAPER_EPS, SLOPE_EPS, combined_crossover,
                             vs_slope_deficit)

N_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "h")
N_COLORS = {32: "tab:blue", 64: "tab:cyan", 128: "tab:green", 256: "tab:olive",
            512: "tab:orange", 1024: "tab:red", 2048: "tab:purple", 4096: "k",
            16: "tab:gray"}


def _n_color(n):
    return N_COLORS.get(int(n), "0.4")


def vstar_curve(alphas=None, **params):
    """(alpha, v*) of the default chain (Bagheri law) on a dense alpha grid."""
    from postprocess import front_theory
    from model import parameters
    alphas = np.geomspace(1.005, 4.6, 120) if alphas is None else alphas
    out = []
    for a in alphas:
        p = parameters.make(alpha=float(a), **params)
        out.append(front_theory.theory(p, parameters.derive(p)).v_star)
    return np.asarray(alphas), np.asarray(out)


ALPHA_TICKS = (1.01, 1.02, 1.05, 1.1, 1.2, 1.5, 2, 3, 4.5)


def _alpha_axis(ax, ticks=ALPHA_TICKS, stretch=True):
    """alpha on the x axis; stretch: logarithmic in alpha - 1 (spreads alpha -> 1 out)."""
    from matplotlib.ticker import FixedLocator, NullFormatter, NullLocator
    if stretch:
        ax.set_xscale("function", functions=(lambda a: np.log(np.maximum(a - 1, 1e-6)),
                                             lambda u: 1 + np.exp(u)))
    ax.xaxis.set_major_locator(FixedLocator(ticks))
    ax.xaxis.set_major_formatter(lambda v, _: f"{v:g}")
    ax.xaxis.set_minor_locator(NullLocator())
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel(r"initial stretch α = $S_r/S_0$")


def _crossover_band(ax, alpha_c, err):
    if math.isfinite(alpha_c):
        ax.axvspan(alpha_c - max(err, 1e-3), alpha_c + max(err, 1e-3), color="0.75",
                   alpha=0.6, lw=0, label=f"pushed/pulled switch α_c = {alpha_c:.3f}")


def fig_velocity_alpha(runs, table, curve, alpha_c=math.nan, alpha_c_err=math.nan):
    """v_front against alpha: the paper's L/t_(n-1) (eps = 1e-16, absolute positions) for
    several n, the n -> infinity velocity and v*(alpha); right: zoom on the switch."""
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(13.5, 5.6))
    g = runs[runs["study"].isin(MAIN) & (runs["positions"] == "absolute")
             & (runs["dt_divisor"] == 1)]
    ns = sorted(g["n"].unique())
    show = [n for n in ns if n in (32, 128, 512, 2048)] or ns
    cr = runs[(runs["study"] == "front-crossover") & (runs["dt_divisor"] == 1)]
    t = table.dropna(subset=["v_inf"])
    main = t[t["grid"] == "main"]
    for k, ax in enumerate(axes):
        ax.plot(curve[0], curve[1], "-", color="k", lw=2.2, alpha=0.8,
                label="linear spreading speed v*(α)")
        for n in show:
            d = g[g["n"] == n].sort_values("alpha")
            ax.plot(d["alpha"], d[f"v_Lt_eps_{PAPER_EPS}"], "o-", color=_n_color(n), ms=4,
                    lw=1.2, label=f"paper's L/t_(n−1), ε = {PAPER_EPS}, n = {n}")
        ax.errorbar(main["alpha"], main["v_inf"], yerr=main["v_inf_err"], fmt="*",
                    color="crimson", ms=12, mec="k", mew=0.6, capsize=3, zorder=5,
                    label="n → ∞ (local slope, largest n, displacements)")
        if k == 1 and len(cr):
            big = cr[cr["n"] == cr["n"].max()].sort_values("alpha")
            ax.plot(big["alpha"], big[f"slope_eps_{SLOPE_EPS}"], "D", color="crimson",
                    mfc="none", ms=6, label=f"local slope, n = {int(cr['n'].max())}, "
                    "fine scan")
        _crossover_band(ax, alpha_c, alpha_c_err)
        ax.set_ylabel("front velocity (m/s)")
    _alpha_axis(axes[0])
    axes[0].set_xlim(1.008, 4.8)
    axes[0].set_title("front velocity against α (α − 1 on a log scale)")
    ax = axes[1]
    _alpha_axis(ax, ticks=(1.01, 1.05, 1.1, 1.15, 1.2, 1.25, 1.3), stretch=False)
    ax.set_xlim(1.0, 1.31)
    zoom = pd.concat([g.loc[g["alpha"] <= 1.31, f"v_Lt_eps_{PAPER_EPS}"],
                      t.loc[t["alpha"] <= 1.31, "v_inf"]]).dropna()
    if len(zoom):
        ax.set_ylim(0.95 * min(zoom.min(), 20.5), 1.03 * zoom.max())
    ax.set_title("zoom on α ≤ 1.3 (red dotted: the paper's minimum near 1.12)")
    ax.axvline(1.12, color="r", ls=":", lw=1.2)
    handles, labels = axes[1].get_legend_handles_labels()
    fig.tight_layout(rect=(0, 0.16, 1, 1))
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=10, frameon=False)
    return fig


def fig_velocity_n(runs, alphas=(1.05, 1.2, 2.0, 4.5)):
    """v_front against n at fixed alpha, relative to v* (symmetric-log scale): L/t_(n-1) at
    two thresholds and the local slope, both position modes, with the pulled-front
    relaxation law."""
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FixedLocator, NullFormatter
    g = runs[runs["study"].isin(MAIN) & (runs["dt_divisor"] == 1)]
    have = [a for a in alphas if a in set(g["alpha_requested"])]
    if not have:
        have = sorted(g["alpha_requested"].unique())[:4]
    cols = 2 if len(have) > 1 else 1
    rows_ = math.ceil(len(have) / cols)
    fig, axes = plt.subplots(rows_, cols, figsize=(6.6 * cols, 4.4 * rows_), squeeze=False)
    styles = [  # (column, positions, label, style)
        (f"v_Lt_eps_{PAPER_EPS}", "absolute", f"paper's L/t_(n−1), ε = {PAPER_EPS}, absolute",
         dict(color="tab:blue", marker="o", ls="-")),
        (f"v_Lt_eps_{PAPER_EPS}", "displacements",
         f"L/t_(n−1), ε = {PAPER_EPS}, displacements",
         dict(color="tab:blue", marker="o", ls="--", mfc="none")),
        (f"v_Lt_eps_{SLOPE_EPS}", "displacements", f"L/t_(n−1), ε = {SLOPE_EPS}, displacements",
         dict(color="tab:green", marker="s", ls="--", mfc="none")),
        (f"slope_eps_{SLOPE_EPS}", "absolute", f"local slope, ε = {SLOPE_EPS}, absolute",
         dict(color="tab:red", marker="^", ls="-")),
        (f"slope_eps_{SLOPE_EPS}", "displacements",
         f"local slope, ε = {SLOPE_EPS}, displacements",
         dict(color="tab:red", marker="v", ls="--", mfc="none")),
    ]
    for ax, a in zip(axes.flat, have):
        d = g[g["alpha_requested"] == a]
        vstar = float(d["v_star"].iloc[0])
        for col, mode, label, st in styles:
            dm = d[d["positions"] == mode].sort_values("n")
            if len(dm):
                ax.plot(dm["n"], 100 * (dm[col] / vstar - 1), label=label, ms=5, lw=1.3, **st)
        ns = np.asarray(sorted(d["n"].unique()), float)
        ax.axhline(0, color="k", lw=2, alpha=0.7, label="v* (linear spreading speed)")
        if len(ns):
            nn = np.geomspace(ns.min(), ns.max(), 60)
            ax.plot(nn, -100 * vs_slope_deficit(nn), ":", color="k", lw=1.6,
                    label="slope of a pulled front without cutoff: v*(1 − 0.867/(n − 1))")
        ax.set_yscale("symlog", linthresh=1, linscale=1.2)
        ax.yaxis.set_major_locator(FixedLocator([-2, -1, -0.5, 0, 0.5, 1, 2, 5, 10, 20, 50, 100]))
        ax.yaxis.set_major_formatter(lambda v, _: f"{v:g}")
        ax.yaxis.set_minor_formatter(NullFormatter())
        ax.set_xscale("log", base=2)
        ax.xaxis.set_major_locator(FixedLocator(ns))
        ax.xaxis.set_major_formatter(lambda v, _: f"{v:g}")
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("chain length n (spheres)")
        ax.set_ylabel("front velocity / v* − 1 (%)")
        reg = d.loc[(d["positions"] == "displacements") & (d["n"] == d["n"].max()), "regime"]
        ax.set_title(f"α = {a:g}: v* = {vstar:.4g} m/s, "
                     f"{reg.iloc[0] if len(reg) else '?'} front")
    for ax in list(axes.flat)[len(have):]:
        ax.set_visible(False)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.tight_layout(rect=(0, 0.13 if rows_ > 1 else 0.24, 1, 1))
    fig.legend(handles, labels, loc="lower center", ncol=2, fontsize=10, frameon=False)
    return fig


def fig_pushed_pulled(runs, cross, alpha_c=math.nan, alpha_c_err=math.nan):
    """The pushed/pulled map: v/v* (local slope, displacements) against alpha for every n,
    filled markers for dimer chains (first fragment 2); right: zoom on the switch."""
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    fig, axes = plt.subplots(1, 3, figsize=(18, 5.4), gridspec_kw={"width_ratios": [1.2, 1, 1]})
    g = runs[(runs["positions"] == "displacements") & (runs["dt_divisor"] == 1)]
    ns = sorted(g["n"].unique())
    low = cross[cross["switch"] == "low"] if len(cross) else cross
    for k, ax in enumerate(axes):
        ax.axhline(1, color="k", lw=1.4)
        for n in ns:
            d = g[g["n"] == n].sort_values("alpha")
            if k == 0:
                ax.plot(d["alpha"], d["ratio"], "-", color=_n_color(n), lw=1, alpha=0.8)
            dim, non = d[d["dimer"]], d[~d["dimer"]]
            mk = N_MARKERS[ns.index(n) % len(N_MARKERS)]
            ms = 8.5 - 0.6 * ns.index(n)
            ax.plot(dim["alpha"], dim["ratio"], mk, color=_n_color(n), ms=ms,
                    label=f"n = {n}")
            ax.plot(non["alpha"], non["ratio"], mk, color=_n_color(n), ms=ms, mfc="white")
        _crossover_band(ax, alpha_c, alpha_c_err)
        ax.set_ylabel(f"local front speed / v*  (ε = {SLOPE_EPS}, second half)")
    ax = axes[0]
    _alpha_axis(ax)
    ax.set_xlim(1.008, 4.8)
    ax.set_title("pushed (v > v*) and pulled (v = v*) fronts")
    ax.text(0.03, 0.45, "pushed:\nruptures drive\nthe front", transform=ax.transAxes,
            fontsize=11, color="0.25")
    ax.text(0.55, 0.1, "pulled: v = v*", transform=ax.transAxes, fontsize=11, color="0.25")
    ax = axes[1]
    zoom = g[(g["alpha"] >= 1.14) & (g["alpha"] <= 1.26)]
    _alpha_axis(ax, ticks=(1.15, 1.17, 1.19, 1.21, 1.23, 1.25), stretch=False)
    ax.set_xlim(1.14, 1.26)
    if len(zoom):
        ax.set_ylim(min(0.98, zoom["ratio"].min() - 0.005), zoom["ratio"].max() + 0.01)
    if len(low) and low["dimer_alpha_max"].notna().any():
        r = low.sort_values(["alphas", "n"]).iloc[-1]
        ax.axvline(r["dimer_alpha_max"], color="tab:purple", ls="--", lw=1.2,
                   label=f"last dimers, n = {int(r['n'])} (α = {r['dimer_alpha_max']:.4g})")
    ax.set_title("zoom on the pushed → pulled switch")
    ax = axes[2]
    far = g[g["alpha"] >= 3.4]
    _alpha_axis(ax, ticks=(3.5, 4, 4.25, 4.5), stretch=False)
    ax.set_xlim(3.4, 4.56)
    if len(far):
        ax.set_ylim(min(0.98, far["ratio"].min() - 0.003), max(1.015, far["ratio"].max() + 0.003))
    ax.set_title("large α (×: only the cut bridge breaks, the chain collapses)")
    hc, he, _ = combined_crossover(cross, "high")
    if math.isfinite(hc):
        ax.axvspan(hc - he, hc + he, color="tab:blue", alpha=0.15, lw=0,
                   label=f"pulled → pushed switch α = {hc:.3f}")
    for n in ns:
        whole = far[(far["n"] == n) & (far["first_fragment_length"] == n - 1)]
        ax.plot(whole["alpha"], whole["ratio"], "x", color="k", ms=5, zorder=6)
    h, lab = axes[1].get_legend_handles_labels()
    h2, lab2 = axes[2].get_legend_handles_labels()
    h += [x for x, y in zip(h2, lab2) if y.startswith("pulled →")]
    lab += [y for y in lab2 if y.startswith("pulled →")]
    h += [Line2D([], [], marker="o", ls="", color="0.3", ms=6),
          Line2D([], [], marker="o", ls="", color="0.3", mfc="white", ms=6)]
    lab += ["filled: first fragment 2 (dimers)", "open: first fragment > 2"]
    fig.tight_layout(rect=(0, 0.15, 1, 1))
    fig.legend(h, lab, loc="lower center", ncol=4, fontsize=10, frameon=False)
    return fig


MODE_LABEL = {"absolute": "absolute positions", "displacements": "displacement positions"}


def fig_local_speed(profiles, vstars):
    """Local front speed / v* along the longest chains, absolute against displacement
    positions, with the pulled-front relaxation law and the binades of the position.
    profiles: {(alpha, positions): local_speeds DataFrame}; vstars: {alpha: v*}."""
    import matplotlib.pyplot as plt
    alphas = sorted({a for a, _ in profiles})
    fig, axes = plt.subplots(1, len(alphas), figsize=(6.8 * len(alphas), 4.9), squeeze=False)
    for ax, a in zip(axes.flat, alphas):
        vstar = vstars[a]
        mine = {m: p for (aa, m), p in profiles.items() if aa == a and len(p)}
        for mode, color in (("absolute", "tab:red"), ("displacements", "tab:blue")):
            d = mine.get(mode)
            if d is not None:
                ax.plot(d["x_m"] * 1e3, d["v"] / vstar, ".-", color=color, ms=5, lw=1.1,
                        label=MODE_LABEL[mode])
        if mine:
            d0 = next(iter(mine.values()))
            x = np.concatenate([p["x_m"].to_numpy() for p in mine.values()])
            spacing = float(d0["x_m"].iloc[0] / (d0["bridge"].iloc[0] - 0.5))
            xx = np.linspace(x.min(), x.max(), 200)
            ax.plot(xx * 1e3, 1 - 3 / (2 * LAMBDA * (xx / spacing)), ":", color="k", lw=1.6,
                    label="1 − 3/(2λ* j): pulled-front relaxation at site j")
            first = True
            for k in range(int(np.floor(np.log2(x.min()))) + 1,
                           int(np.floor(np.log2(x.max()))) + 1):
                ax.axvline(2.0 ** k * 1e3, color="tab:red", ls="--", lw=0.9, alpha=0.6,
                           label="x = 2^k m: the ulp of x doubles" if first else None)
                first = False
            vals = np.concatenate([p["v"].to_numpy() / vstar for p in mine.values()])
            inner = vals[len(vals) // 20:]
            ax.set_ylim(min(inner.min(), 0.985) - 0.003, max(inner.max(), 1.0) + 0.004)
        ax.axhline(1, color="k", lw=1.3)
        ax.set_xlabel("front position x (mm)")
        ax.set_ylabel(f"local front speed / v*  (ε = {SLOPE_EPS})")
        ax.set_title(f"α = {a:g}, v* = {vstar:.4g} m/s")
        ax.legend(fontsize=9.5, loc="lower right")
    fig.tight_layout()
    return fig


def draw_all(runs, table, cross, crossover, profiles, vstars, curve, save):
    """Every figure, handed to save(fig, stem); returns {stem: what save returned}."""
    ac, ae, _ = crossover["low"]
    figs = {"theory_velocity_alpha": lambda: fig_velocity_alpha(runs, table, curve, ac, ae),
            "theory_velocity_n": lambda: fig_velocity_n(runs),
            "theory_pushed_pulled": lambda: fig_pushed_pulled(runs, cross, ac, ae),
            "theory_local_speed": lambda: fig_local_speed(profiles, vstars)}
    return {stem: save(make(), stem) for stem, make in figs.items()}


def saver(directory):
    """save(fig, stem) writing directory/stem.png atomically (fixed metadata)."""
    import matplotlib.pyplot as plt
    from model import rundir
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)

    def save(fig, stem):
        try:
            return rundir.atomic_write(directory / f"{stem}.png", lambda tmp: fig.savefig(
                tmp, format="png", dpi=120, bbox_inches="tight", metadata={"Software": None}))
        finally:
            plt.close(fig)
    return save
