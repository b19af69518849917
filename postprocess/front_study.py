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

The n -> infinity velocity (METHOD): the local slope of the front position against
its arrival time over the second half of the chain (summary.json
front_velocity_slope, eps = SLOPE_EPS) at the largest n, with displacement
positions (no loss of sub-ulp motion); its uncertainty is the quadrature sum of
the fit's standard error and the change from n_max/2 to n_max. A cross-check
fits L/t_(n-1) = v (1 + h/(n - 1)) (h: the head start of the threshold, in
sites) to the n >= FIT_N_MIN chains.
"""
import argparse
import json
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # bootstrap: layout.py
import layout  # noqa: E402,F401  (puts the project's folders on sys.path)

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

import front_linear  # noqa: E402

PROG = "postprocess/front_study.py"
STUDIES = ("front-ladder", "front-long", "front-dt", "front-crossover")
MAIN = ("front-ladder", "front-long")    # the n ladder at the default dt
EPS = ("1e-16", "1e-12", "1e-08", "0.0001", "0.01")
SLOPE_EPS = "0.01"        # the local slope used for v_inf (the least threshold-bound)
PAPER_EPS = "1e-16"       # the paper's threshold
PAPER_N = 32              # the paper's chain (claims table, figure 4)
PUSHED_TOL = 2e-4         # pushed: v/v* - 1 > max(PUSHED_TOL, 3 sigma/v*) (REGIME_RULE)
SLOWER_TOL = 0.05         # 'slower': v/v* < 1 - max(SLOWER_TOL, 3 sigma/v*): no front is
LOW_SWITCH = (1.0, 2.0)   # alpha range of the pushed -> pulled switch near alpha = 1.19
HIGH_SWITCH = (2.0, 10.0)  # ... and of the pulled -> pushed one at large alpha
JUMP_RANGE = (1.15, 1.25)  # where the largest jump of v/v* between neighbouring alpha is sought
FIT_N_MIN = 128           # the L/t cross-check fits chains with n >= this
LAMBDA = front_linear.LAMBDA_STAR
# relative deficit of the second-half slope of a nonlinear pulled front at chain length n
# (Ebert & van Saarloos: X(t) = v* t - 3/(2 lambda*) ln t in sites, t in 1/w0):
# X(T) - X(T/2) over T/2 with T = (n - 1)/v* gives (3 ln 2 / lambda*) / (n - 1)
VS_SLOPE_COEFF = 3 * math.log(2) / LAMBDA
# Brunet-Derrida: a front whose leading edge is cut off at relative amplitude eps_c runs
# at v* (1 - BD_COEFF / ln^2 eps_c); BD_COEFF = pi^2 lambda* sigma''(lambda*)/(2 v*) in site
# units, = pi^2 lambda*^2 / 8 for this lattice (sigma = 2 w0 cosh(lambda/2), v* = w0 sinh)
BD_COEFF = math.pi ** 2 * LAMBDA ** 2 / 8
REGIME_RULE = (f"pushed if the n → ∞ velocity exceeds v* by more than 3 standard "
               f"uncertainties and by more than {PUSHED_TOL:g} v*; pulled otherwise (a pulled "
               "front runs at v* in exact arithmetic and slightly below it in floating point, "
               "see the cutoff below); 'slower' would flag a velocity more than "
               f"{100 * SLOWER_TOL:g} % below v*, which the theory excludes")
METHOD = ("v∞ is the local slope of the front position against its arrival time over the "
          f"second half of the longest chain (ε = {SLOPE_EPS}, displacement positions); its "
          "uncertainty is the quadrature sum of the slope's standard error and its change "
          "from n_max/2 to n_max")


def log(msg):
    print(f"front_study: {msg}", file=sys.stderr, flush=True)


# --- one row per run --------------------------------------------------------------------------

def _num(v):
    return math.nan if v is None else float(v)


def linear_speed(s):
    """v* (m/s) of a run: summary.json's front_velocity_linear, or the linear theory."""
    if s.get("front_velocity_linear") is not None:
        return float(s["front_velocity_linear"])
    import front_theory
    import parameters
    p = parameters.make(**{k: v for k, v in s["params"].items()})
    return front_theory.theory(p, parameters.derive(p)).v_star


def run_row(study, run, s):
    """One row of the run table from a summary.json dict."""
    p = s["params"]
    row = {"study": study, "run": run, "n": int(s["n"]),
           "alpha_requested": float(s["alpha_requested"]), "alpha": float(s["alpha"]),
           "positions": p.get("positions", "absolute"), "dt": float(s["dt"]),
           "dt_divisor": int(round(float(s["t_contact"]) / 50 / float(s["dt"]))),
           "spacing": float(s["spacing"]), "ended_by": s["ended_by"],
           "first_fragment_length": int(s["first_fragment_length"]),
           "broken_fraction": float(s["broken_fraction"]), "v_star": linear_speed(s)}
    slopes = s.get("front_velocity_slope", {})
    errors = s.get("front_velocity_slope_error", {})
    for e in EPS:
        row[f"v_Lt_eps_{e}"] = _num(s["front_velocity_by_eps"].get(e))
        row[f"slope_eps_{e}"] = _num(slopes.get(e))
        row[f"slope_err_eps_{e}"] = _num(errors.get(e))
    row["ratio"] = row[f"slope_eps_{SLOPE_EPS}"] / row["v_star"]
    row["ratio_err"] = row[f"slope_err_eps_{SLOPE_EPS}"] / row["v_star"]
    row["regime"] = classify(row["ratio"], row["ratio_err"])
    row["dimer"] = row["first_fragment_length"] == 2
    return row


def read_runs(tables):
    """The run table from {study: (aggregate DataFrame, sweep directory)}: one row per run,
    read from each run's summary.json (the aggregate need not have the slope columns)."""
    rows = []
    for study, (df, sweep_dir) in tables.items():
        for run in df["run"] if len(df) else []:
            s = json.loads((Path(sweep_dir) / str(run) / "summary.json").read_text())
            rows.append(run_row(study, str(run), s))
    out = pd.DataFrame(rows)
    if len(out):
        out = out.sort_values(["study", "positions", "alpha_requested", "n", "dt_divisor"],
                              kind="stable").reset_index(drop=True)
    return out


# --- analysis ---------------------------------------------------------------------------------

def classify(ratio, err=0.0, tol=PUSHED_TOL, slower=SLOWER_TOL):
    """'pushed', 'pulled' or 'slower' from v/v* and its standard uncertainty (REGIME_RULE);
    'none' if there is no velocity."""
    if ratio is None or not math.isfinite(ratio):
        return "none"
    sigma3 = 3 * (err if err is not None and math.isfinite(err) else 0.0)
    if ratio - 1 > max(tol, sigma3):
        return "pushed"
    if 1 - ratio > max(slower, sigma3):
        return "slower"
    return "pulled"


def vs_slope_deficit(n):
    """Relative deficit of a pulled front's second-half slope at chain length n predicted by
    the universal 3/(2 lambda* t) relaxation (no cutoff)."""
    return VS_SLOPE_COEFF / (n - 1)


def bd_cutoff(ratio):
    """The leading-edge cutoff eps_c that the Brunet-Derrida law v = v* (1 - BD_COEFF/ln^2
    eps_c) needs for a pulled front running at v/v* = ratio < 1 (NaN otherwise)."""
    if not math.isfinite(ratio) or ratio >= 1:
        return math.nan
    return math.exp(-math.sqrt(BD_COEFF / (1 - ratio)))


def bd_doubled(deficit):
    """The Brunet-Derrida deficit 1 - v/v* after the cutoff eps_c doubles, from the deficit
    before (NaN unless 0 < deficit): with |ln eps_c| = sqrt(BD_COEFF/deficit), the new one is
    BD_COEFF/(|ln eps_c| - ln 2)^2."""
    if not math.isfinite(deficit) or deficit <= 0:
        return math.nan
    return BD_COEFF / (math.sqrt(BD_COEFF / deficit) - math.log(2)) ** 2


def limit_estimate(ns, slopes, errors):
    """(v_inf, its uncertainty, n_max) from the local slopes at chain lengths ns (METHOD):
    the slope at the largest n; uncertainty sqrt(se^2 + (v(n_max) - v(previous n))^2)."""
    d = pd.DataFrame({"n": ns, "v": slopes, "e": errors}).dropna(subset=["v"])
    d = d.sort_values("n")
    if d.empty:
        return math.nan, math.nan, math.nan
    last = d.iloc[-1]
    se = float(last["e"]) if math.isfinite(last["e"]) else 0.0
    step = float(last["v"] - d.iloc[-2]["v"]) if len(d) >= 2 else math.nan
    err = math.hypot(se, step) if math.isfinite(step) else math.nan
    return float(last["v"]), err, int(last["n"])


def fit_head_start(ns, v, n_min=FIT_N_MIN):
    """Least squares of 1/v_Lt = (1 - h/(n - 1))/v_inf ... i.e. L/t_(n-1) = v_inf (1 + h/(n-1))
    to first order, fitted as t_(n-1)/L = (1/v_inf) - (h/v_inf)/(n - 1) over n >= n_min.

    Returns (v_inf, its standard error, h in sites, points); NaN with fewer than 2 points
    (standard error NaN with exactly 2)."""
    d = pd.DataFrame({"n": ns, "v": v}).dropna()
    d = d[d["n"] >= n_min]
    if len(d) < 2 or d["n"].nunique() < 2:
        return math.nan, math.nan, math.nan, len(d)
    x = 1.0 / (d["n"].to_numpy(float) - 1)
    y = 1.0 / d["v"].to_numpy(float)
    A = np.vstack([np.ones_like(x), x]).T
    coef, res, *_ = np.linalg.lstsq(A, y, rcond=None)
    c0, c1 = coef
    v_inf = 1.0 / c0
    se = math.nan
    if len(d) > 2:
        resid = y - A @ coef
        cov = np.linalg.inv(A.T @ A) * float(resid @ resid) / (len(d) - 2)
        se = math.sqrt(cov[0, 0]) / c0 ** 2
    return float(v_inf), se, float(-c1 / c0), len(d)


def head_start(v_lt, v_local, n):
    """The threshold's head start in sites: L/t_(n-1) = v (1 + h/(n - 1)) solved for h."""
    return (n - 1) * (v_lt / v_local - 1)


def edge_decay(eps_list, heads):
    """Decay rate lambda (per site) of the leading edge from the head starts h_eps of the
    thresholds: h grows by ln(eps1/eps2)/lambda (NaN with < 2 finite points)."""
    x = -np.log(np.asarray([float(e) for e in eps_list]))
    h = np.asarray(heads, float)
    ok = np.isfinite(h)
    if ok.sum() < 2:
        return math.nan
    slope = np.polyfit(x[ok], h[ok], 1)[0]
    return 1.0 / slope if slope > 0 else math.nan


def _group(runs, study, positions, alpha=None):
    g = runs[(runs["study"].isin(study)) & (runs["positions"] == positions)]
    if alpha is not None:
        g = g[g["alpha_requested"] == alpha]
    return g


def alpha_row(runs, a, grid, studies):
    """One row of the per-alpha table (see limit_table)."""
    row = {"alpha_requested": a, "grid": grid}
    for mode, suffix in (("displacements", ""), ("absolute", "_absolute")):
        g = _group(runs, studies, mode, a)
        g = g[g["dt_divisor"] == 1].sort_values("n")
        if g.empty:
            for k in ("v_inf", "v_inf_err", "ratio", "regime", "n_max"):
                row[k + suffix] = math.nan if k != "regime" else "none"
            continue
        v, err, n_max = limit_estimate(g["n"], g[f"slope_eps_{SLOPE_EPS}"],
                                       g[f"slope_err_eps_{SLOPE_EPS}"])
        vstar = float(g["v_star"].iloc[-1])
        row.update({"alpha": float(g["alpha"].iloc[-1]), "v_star": vstar})
        ratio = v / vstar
        row[f"v_inf{suffix}"], row[f"v_inf_err{suffix}"] = v, err
        row[f"ratio{suffix}"] = ratio
        row[f"regime{suffix}"] = classify(ratio, err / vstar if math.isfinite(err) else 0.0)
        row[f"n_max{suffix}"] = n_max
        last = g[g["n"] == n_max].iloc[0]
        if mode == "displacements":
            vf, vf_err, h, pts = fit_head_start(g["n"], g[f"v_Lt_eps_{SLOPE_EPS}"])
            row.update({"v_Lt_fit": vf, "v_Lt_fit_err": vf_err, "v_Lt_fit_points": pts})
            heads = [head_start(float(last[f"v_Lt_eps_{e}"]), v, n_max) for e in EPS]
            for e, h_e in zip(EPS, heads):
                row[f"head_start_eps_{e}"] = h_e
            row["edge_decay"] = edge_decay(EPS, heads)
            row["first_fragment_length"] = int(last["first_fragment_length"])
            row["broken_fraction"] = float(last["broken_fraction"])
            row["vs_deficit"] = vs_slope_deficit(n_max)
        row[f"deficit{suffix}"] = 1 - ratio
        row[f"bd_cutoff{suffix}"] = bd_cutoff(ratio) if row[f"regime{suffix}"] == "pulled" \
            else math.nan
        # the paper's measure at the paper's n, and at the largest n
        small = g[g["n"] == PAPER_N]
        col = f"v_Lt_eps_{PAPER_EPS}"
        row[f"v_Lt_n{PAPER_N}{suffix}"] = float(small[col].iloc[0]) if len(small) else math.nan
        row[f"v_Lt_nmax{suffix}"] = float(last[col])
        row[f"finite_n_n{PAPER_N}{suffix}"] = row[f"v_Lt_n{PAPER_N}{suffix}"] / v - 1
        row[f"dt_change{suffix}"] = dt_change(runs, a, mode, n_max)
        # absolute positions lose v dt < ulp(x)/2: halving dt doubles the cutoff
        row[f"dt_change_bd{suffix}"] = ((1 - bd_doubled(1 - ratio)) / ratio - 1
                                        if mode == "absolute" and row[f"regime{suffix}"] ==
                                        "pulled" else math.nan)
        row[f"dt_change_Lt{suffix}"] = dt_change(runs, a, mode, n_max, f"v_Lt_eps_{PAPER_EPS}")
    return row


def dt_change(runs, a, mode, n, column=None):
    """Relative change of `column` (default: the slope at SLOPE_EPS) of the chain
    (alpha a, n, mode) when dt is halved; NaN if the dt/2 run is missing."""
    column = column or f"slope_eps_{SLOPE_EPS}"
    g = runs[(runs["alpha_requested"] == a) & (runs["positions"] == mode) & (runs["n"] == n)]
    v1 = g.loc[g["dt_divisor"] == 1, column]
    v2 = g.loc[g["dt_divisor"] == 2, column]
    if v1.empty or v2.empty:
        return math.nan
    return float(v2.iloc[0] / v1.iloc[0] - 1)


def limit_table(runs):
    """One row per alpha (the main grid, then the crossover scan's other alpha): v*, v_inf
    (METHOD) with its uncertainty and regime for both position modes, the L/t fit, the head
    start of every eps in sites, the leading-edge decay rate, the finite-n correction of
    the paper's measure, the dt check, and the Brunet-Derrida cutoff of pulled fronts."""
    rows = []
    main = sorted(runs.loc[runs["study"].isin(MAIN), "alpha_requested"].unique())
    for a in main:
        rows.append(alpha_row(runs, a, "main", MAIN + ("front-dt",)))
    extra = sorted(set(runs.loc[runs["study"] == "front-crossover", "alpha_requested"])
                   - set(main))
    for a in extra:
        rows.append(alpha_row(runs, a, "crossover", ("front-crossover",)))
    df = pd.DataFrame(rows)
    if len(df):
        df = df.sort_values("alpha_requested", kind="stable").reset_index(drop=True)
    return df


def bracket(alphas, regimes, below="pushed", above="pulled"):
    """(lo, hi, monotone) around the switch from regime `below` to regime `above` along
    increasing alpha: lo the largest `below` alpha under the first `above` one, hi the
    smallest `above` alpha over the last `below` one; monotone if every `below` alpha lies
    under every `above` one (then lo, hi are neighbours of the scan). (NaN, NaN, False)
    without both regimes."""
    d = sorted((a, r) for a, r in zip(alphas, regimes) if r in (below, above))
    first = [a for a, r in d if r == below]
    second = [a for a, r in d if r == above]
    if not first or not second:
        return math.nan, math.nan, False
    if max(first) < min(second):
        return max(first), min(second), True
    under = [a for a in first if a < min(second)]
    over = [a for a in second if a > max(first)]
    lo = max(under) if under else min(second)
    hi = min(over) if over else max(first)
    return lo, hi, False


SWITCHES = {"low": (LOW_SWITCH, "pushed", "pulled"), "high": (HIGH_SWITCH, "pulled", "pushed")}


def crossover_table(runs, mode="displacements"):
    """Per switch (low: pushed -> pulled near alpha = 1.19; high: pulled -> pushed at large
    alpha) and chain length with both regimes (default dt, `mode`): the bracket lo ... hi,
    alpha_c (its midpoint) and half-width; for the low switch also the last alpha with
    dimers (first fragment 2) and the first without above it, and the largest jump of v/v*
    between neighbouring alpha of the scan within JUMP_RANGE (where, from, to)."""
    rows = []
    g = runs[(runs["positions"] == mode) & (runs["dt_divisor"] == 1)]
    for switch, ((a_lo, a_hi), below, above) in SWITCHES.items():
        gs = g[(g["alpha_requested"] >= a_lo) & (g["alpha_requested"] <= a_hi)]
        for n, gn in gs.groupby("n"):
            lo, hi, mono = bracket(gn["alpha"], gn["regime"], below, above)
            if not math.isfinite(lo):
                continue
            gn = gn.sort_values("alpha")
            row = {"switch": switch, "n": int(n), "positions": mode,
                   "alphas": int(gn["alpha"].nunique()), "regime_below": below,
                   "regime_above": above, "alpha_lo": lo, "alpha_hi": hi, "monotone": mono,
                   "alpha_c": 0.5 * (lo + hi), "alpha_c_err": 0.5 * (hi - lo)}
            if switch == "low":
                dimer = gn.loc[gn["dimer"], "alpha"]
                top = dimer.max() if len(dimer) else -math.inf
                nondimer = gn.loc[~gn["dimer"] & (gn["alpha"] > top), "alpha"]
                near = gn[(gn["alpha_requested"] >= JUMP_RANGE[0])
                          & (gn["alpha_requested"] <= JUMP_RANGE[1])]
                r = near["ratio"].to_numpy(float)
                jump = {}
                if len(r) > 1:
                    k = int(np.nanargmax(np.abs(np.diff(r))))
                    jump = {"jump_alpha_lo": float(near["alpha"].iloc[k]),
                            "jump_alpha_hi": float(near["alpha"].iloc[k + 1]),
                            "jump_ratio_lo": float(r[k]), "jump_ratio_hi": float(r[k + 1])}
                row.update({"dimer_alpha_max": float(top) if len(dimer) else math.nan,
                            "nondimer_alpha_min": float(nondimer.min()) if len(nondimer)
                            else math.nan, "jump_alpha_lo": math.nan,
                            "jump_alpha_hi": math.nan, "jump_ratio_lo": math.nan,
                            "jump_ratio_hi": math.nan, **jump})
            rows.append(row)
    return pd.DataFrame(rows)


def combined_crossover(cross, switch="low", n_min=256):
    """(alpha_c, uncertainty, [n used]) of a switch over the chain lengths n >= n_min (all
    of them if none is that long): the intersection of their brackets if it is not empty,
    else their union."""
    if cross.empty:
        return math.nan, math.nan, []
    c = cross[cross["switch"] == switch].dropna(subset=["alpha_c"])
    if c.empty:
        return math.nan, math.nan, []
    long = c[c["n"] >= n_min]
    c = long if len(long) else c
    lo, hi = c["alpha_lo"].max(), c["alpha_hi"].min()
    if lo > hi:
        lo, hi = c["alpha_lo"].min(), c["alpha_hi"].max()
    return 0.5 * (lo + hi), 0.5 * (hi - lo), sorted(int(n) for n in c["n"])


def local_speeds(run_dir, eps=SLOPE_EPS, window=64):
    """Local front speed along a chain from its events.csv: least-squares slopes of the
    front position (bridge centres, (k + 1/2) d) against arrival time in consecutive windows
    of `window` bridges. Returns a DataFrame: x_m (window centre), bridge, t_s, v."""
    s = json.loads((Path(run_dir) / "summary.json").read_text())
    ev = pd.read_csv(Path(run_dir) / "events.csv")
    fr = ev[(ev["kind"] == "front") & np.isclose(ev["eps"].astype(float), float(eps),
                                                  rtol=1e-9, atol=0)]
    fr = fr.groupby("bridge")["t_s"].min().sort_index()
    b = fr.index.to_numpy(float)
    t = fr.to_numpy(float)
    x = (b - 0.5) * s["spacing"]   # bridges are numbered from 1: bridge k at (k - 1/2) d
    rows = []
    for lo in range(0, len(b) - window + 1, window):
        sl = slice(lo, lo + window)
        if np.ptp(t[sl]) <= 0:
            continue
        v = np.polyfit(t[sl], x[sl], 1)[0]
        rows.append({"bridge": float(b[sl].mean()), "x_m": float(x[sl].mean()),
                     "t_s": float(t[sl].mean()), "v": float(v)})
    return pd.DataFrame(rows)


def binade_steps(speeds, v_star):
    """Mean local speed/v* within each binade [2^k, 2^(k+1)) m of the position (the ulp of
    an absolute position doubles from one to the next), with the Brunet-Derrida
    prediction of each step from the one before: DataFrame k, x_lo, x_hi, windows, ratio,
    deficit, predicted_deficit."""
    if speeds.empty:
        return pd.DataFrame()
    k = np.floor(np.log2(speeds["x_m"].to_numpy())).astype(int)
    rows = []
    for kk in sorted(set(k)):
        sel = speeds[k == kk]
        if len(sel) < 2:
            continue
        r = float(sel["v"].mean() / v_star)
        rows.append({"k": int(kk), "x_lo": 2.0 ** kk, "x_hi": 2.0 ** (kk + 1),
                     "windows": len(sel), "ratio": r, "deficit": 1 - r})
    out = pd.DataFrame(rows)
    if len(out):
        out["predicted_deficit"] = [math.nan] + [bd_doubled(d) for d in out["deficit"][:-1]]
    return out


# --- figures ---------------------------------------------------------------------------------

N_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "h")
N_COLORS = {32: "tab:blue", 64: "tab:cyan", 128: "tab:green", 256: "tab:olive",
            512: "tab:orange", 1024: "tab:red", 2048: "tab:purple", 4096: "k",
            16: "tab:gray"}


def _n_color(n):
    return N_COLORS.get(int(n), "0.4")


def vstar_curve(alphas=None, **params):
    """(alpha, v*) of the default chain (Bagheri law) on a dense alpha grid."""
    import front_theory
    import parameters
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


# --- the whole study ----------------------------------------------------------------------------

def ensure_all(tiny=False, jobs=2, root=None, results=None, progress=False):
    """{study: (aggregate DataFrame, sweep directory)} after running what is missing."""
    import grids
    import studies
    root = Path(root or grids.RUNS_ROOT)
    out = {}
    for name in STUDIES:
        t0 = time.perf_counter()
        df = studies.ensure(name, tiny=tiny, jobs=jobs, progress=progress, root=root,
                            results=results or layout.RESULTS)
        out[name] = (df, root / (f"{name}-tiny" if tiny else name))
        log(f"study {name}: {len(df)} runs ({time.perf_counter() - t0:.1f} s)")
    return out


def analyse(tables):
    """(runs, per-alpha table, crossover table, {switch: (alpha_c, err, ns)})."""
    runs = read_runs(tables)
    table = limit_table(runs)
    cross = crossover_table(runs)
    return runs, table, cross, {k: combined_crossover(cross, k) for k in SWITCHES}


def profiles_of(runs, tables, alphas=(2.0, 1.2)):
    """{(alpha, positions): local_speeds} of the longest default-dt chains at `alphas`
    (those present), and {alpha: v*}."""
    g = runs[runs["study"].isin(MAIN) & (runs["dt_divisor"] == 1)]
    have = [a for a in alphas if a in set(g["alpha_requested"])] or \
        sorted(g["alpha_requested"].unique())[-1:]
    prof, vstars = {}, {}
    for a in have:
        ga = g[g["alpha_requested"] == a]
        n = ga["n"].max()
        for _, r in ga[ga["n"] == n].iterrows():
            window = max(8, min(64, int(n) // 16))
            prof[(a, r["positions"])] = local_speeds(tables[r["study"]][1] / r["run"],
                                                     window=window)
            vstars[a] = float(r["v_star"])
    return prof, vstars


def draw_all(runs, table, cross, crossover, profiles, vstars, curve, save):
    """Every figure, handed to save(fig, stem); returns {stem: what save returned}."""
    ac, ae, _ = crossover["low"]
    figs = {"theory_velocity_alpha": lambda: fig_velocity_alpha(runs, table, curve, ac, ae),
            "theory_velocity_n": lambda: fig_velocity_n(runs),
            "theory_pushed_pulled": lambda: fig_pushed_pulled(runs, cross, ac, ae),
            "theory_local_speed": lambda: fig_local_speed(profiles, vstars)}
    return {stem: save(make(), stem) for stem, make in figs.items()}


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
    import rundir
    results = Path(results)
    results.mkdir(parents=True, exist_ok=True)
    rundir.atomic_write_text(results / f"{stem}-runs.csv", runs.to_csv(index=False))
    rundir.atomic_write_text(results / f"{stem}-crossover.csv", cross.to_csv(index=False))
    rundir.atomic_write_text(results / f"{stem}.csv", table.to_csv(index=False))


def saver(directory):
    """save(fig, stem) writing directory/stem.png atomically (fixed metadata)."""
    import matplotlib.pyplot as plt
    import rundir
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)

    def save(fig, stem):
        try:
            return rundir.atomic_write(directory / f"{stem}.png", lambda tmp: fig.savefig(
                tmp, format="png", dpi=120, bbox_inches="tight", metadata={"Software": None}))
        finally:
            plt.close(fig)
    return save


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
    import paper_figures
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
