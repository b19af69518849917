"""The long-chain analysis of the front velocity: pushed or pulled, the n -> infinity
velocity, finite n, the threshold's head start, the time step (docs/front-theory.md).

Tables of runs in, tables out; postprocess/front_study.py runs the studies and
writes them, postprocess/front_figures.py draws them.

The n -> infinity velocity (METHOD): the local slope of the front position against
its arrival time over the second half of the chain (summary.json
front_velocity_slope, eps = SLOPE_EPS) at the largest n, with displacement
positions (no loss of sub-ulp motion); its uncertainty is the quadrature sum of
the fit's standard error and the change from n_max/2 to n_max. A cross-check
fits L/t_(n-1) = v (1 + h/(n - 1)) (h: the head start of the threshold, in
sites) to the n >= FIT_N_MIN chains.
"""
import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

import front_linear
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
    from postprocess import front_theory
    from model import parameters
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
