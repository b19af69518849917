"""Section 5 of the report: how far the numbers can be trusted.

Convergence in dt, the front threshold and criterion, exact against naive
initial spacing, and initial noise (the longest chain the cut still decides,
by DECIDES_RULE). docs/report.md.
"""
import math

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from .. import run_history
from model import rundir

from . import claims as rc
from .document import Figure, Items, Section, Table

EPS = ("1e-16", "1e-12", "1e-08", "0.0001", "0.01")
NOISE_FRONT_EPS = 0.01
DECIDES_RULE = (
    "a noisy chain is decided by the cut if (a) its final fragment lengths equal those of the "
    "noise-free chain of the same n, and (b) no bridge ruptures (events.csv of the noisy run) "
    f"before the front of the cut, ε = {NOISE_FRONT_EPS:g}, has reached it in the noise-free "
    "chain (events.csv of the noise-free run; a bridge the front never reaches counts as "
    "reached at t = ∞). The noise-free front is used because in a noisy chain the front "
    "criterion itself fires wherever the noise has grown to ε. The longest n decided by the "
    "cut at an amplitude is the largest n such that every seed at that n and at every smaller "
    "n tested is decided by the cut")
FINE_NS = "4 6 8 10 12 14 20 24 28"
FINE_NS_TINY = "4 8"
US = 1e6


# --- convergence in dt ----------------------------------------------------------------------

def halving_ratio(v1, v2, v4):
    """(v(dt) - v(dt/2)) / (v(dt/2) - v(dt/4)): 2 for first order, 4 for second, 1 if each
    halving changes v by the same amount (no convergence yet); NaN if v(dt/2) = v(dt/4)."""
    d2 = v2 - v4
    return (v1 - v2) / d2 if d2 != 0 else math.nan


def convergence_rows(df, eps):
    """Per alpha: (alpha, fragments, same at all dt, v(dt), v(dt/2), v(dt/4), change per halving
    in %, ratio) at threshold eps."""
    col = f"front_velocity_eps_{eps}"
    out = []
    for a, g in df.groupby("alpha_requested"):
        g = g.sort_values("dt_divisor")
        if len(g) < 3:
            continue
        v1, v2, v4 = (float(x) for x in g[col].to_numpy()[:3])
        out.append({"alpha": a, "fragments": g["fragments"].iloc[0],
                    "same": bool(g["same_fragments_as_finest"].all()), "v": (v1, v2, v4),
                    "step1": 100 * (v2 / v1 - 1), "step2": 100 * (v4 / v2 - 1),
                    "ratio": halving_ratio(v1, v2, v4)})
    return out


def convergence(directory):
    """(Table, sentences) from convergence.csv, or (None, [reason])."""
    path = directory / "convergence.csv"
    if not path.is_file():
        return None, [f"**Not available**: no {path}; make it with `make crosscheck`."]
    df = pd.read_csv(path, float_precision="round_trip")
    r16, r8, r2 = (convergence_rows(df, e) for e in ("1e-16", "1e-08", "0.01"))
    rows = []
    for a, b, c in zip(r16, r8, r2):
        rows.append([f"{a['alpha']:g}", a["fragments"], "yes" if a["same"] else "no",
                     " / ".join(f"{v:.5g}" for v in a["v"]),
                     f"{a['step1']:+.2f} / {a['step2']:+.2f}", f"{a['ratio']:.2f}",
                     f"{b['step1']:+.3f} / {b['step2']:+.3f}",
                     f"{c['step1']:+.4f} / {c['step2']:+.4f}"])
    table = Table(["α", "fragments", "same at dt/2, dt/4", "front velocity ε = 1e-16 at dt / "
                   "dt/2 / dt/4 (m/s)", "ε = 1e-16: change per halving (%)",
                   "ratio of the two changes", "ε = 1e-8: change per halving (%)",
                   "ε = 1e-2: change per halving (%)"], rows,
                  f"Time-step convergence, n = {int(df['n'].iloc[0])} (default dt = Hertz "
                  "contact time / 50; a ratio of 2 means first-order convergence, 1 none yet)")
    return table, convergence_words(df, r16, r8, r2)


def _argmin_alpha(df, divisor, col="front_velocity_eps_1e-16"):
    g = df[df["dt_divisor"] == divisor]
    return float(g.loc[g[col].idxmin(), "alpha_requested"]) if len(g) else math.nan


def convergence_words(df, r16, r8, r2):
    same = sum(r["same"] for r in r16)
    ratios = [r["ratio"] for r in r16 if math.isfinite(r["ratio"])]
    steps = [abs(r["step2"]) for r in r16]
    w = [f"The fragments are the same at dt, dt/2 and dt/4 for {same} of {len(r16)} α."]
    if ratios and max(ratios) < 1.5:
        w.append(f"The front velocity at ε = 1e-16 is **not converged** at these steps: each "
                 f"halving of dt lowers it by about the same amount ({min(steps):.2f} … "
                 f"{max(steps):.2f} % for dt/2 → dt/4; ratio of successive changes "
                 f"{min(ratios):.2f} … {max(ratios):.2f}, where first order would give 2), as "
                 "for a quantity that grows like log(1/dt). That is consistent with ε = 1e-16 "
                 "detecting the first rounding-level trace of the perturbation, whose leading "
                 "edge in a discrete integrator depends on the step itself.")
    elif ratios:
        w.append(f"The front velocity at ε = 1e-16 converges: ratio of successive changes "
                 f"{min(ratios):.2f} … {max(ratios):.2f} (2 = first order).")
    m8 = max(max(abs(r["step1"]), abs(r["step2"])) for r in r8)
    m2 = max(max(abs(r["step1"]), abs(r["step2"])) for r in r2)
    w.append(f"At ε = 1e-8 a halving changes the front velocity by at most {m8:.3f} %, at "
             f"ε = 1e-2 by at most {m2:.4f} %: the front velocity at a threshold well above "
             "rounding is converged.")
    mins = {d: _argmin_alpha(df, d) for d in (1, 2, 4)}
    if all(math.isfinite(v) for v in mins.values()):
        same_min = len(set(mins.values())) == 1
        w.append(f"Among the {len(r16)} α of this table the ε = 1e-16 minimum is at α = "
                 + ", ".join(f"{v:g} (dt/{d})" if d > 1 else f"{v:g} (dt)"
                             for d, v in mins.items())
                 + (": the α of the minimum does not move with dt." if same_min else
                    ": it moves with dt."))
    return w


# --- front threshold and criterion ----------------------------------------------------------------

def eps_table(paper, n=rc.FRONT_N):
    """Per eps: the smallest front velocity, its alpha, and v at the smallest alpha (n = 32)."""
    d = paper[(paper["n"] == n) & (paper["alpha_requested"] <= 2)].sort_values("alpha")
    rows, info = [], []
    for e in EPS:
        col = f"front_velocity_eps_{e}"
        if col not in d or d[col].isna().all():
            continue
        k = d[col].idxmin()
        vlow = float(d[col].iloc[0])
        rows.append([e, f"{d.loc[k, col]:.4g}", f"{d.loc[k, 'alpha']:.3g}",
                     f"{vlow:.4g}", f"{vlow / d.loc[k, col]:.3g}",
                     f"{float(d[col].iloc[-1]):.4g}"])
        info.append((e, float(d.loc[k, "alpha"])))
    t = Table(["ε", "smallest front velocity (m/s)", "at α", f"v at α = {d['alpha'].iloc[0]:.3g} "
               "(m/s)", "ratio", f"v at α = {d['alpha'].iloc[-1]:.3g} (m/s)"], rows,
              f"Front velocity against the threshold ε, n = {n}, 1.01 ≤ α ≤ 2 (study paper)")
    return t, info


def eps_words(t, info):
    """Where the minimum lies for each eps and how much lower larger thresholds make v."""
    alphas = sorted({a for _, a in info})
    if not t.rows:
        return "No front velocities for n = 32."
    v = [float(r[1]) for r in t.rows]
    return (f"The minimum of the front velocity lies at α = {', '.join(f'{a:.3g}' for a in alphas)}"
            f" depending on ε; the paper's ε = 1e-16 is at the level of rounding (double "
            f"precision resolves relative changes of 1.1e-16), and larger thresholds give minimum "
            f"front velocities up to {100 * (1 - min(v) / max(v)):.0f} % lower.")


def fig_criterion(ctx, crit):
    """Front velocity against alpha, two-sided vs paper-literal, smallest and largest eps."""
    fig, ax = plt.subplots(figsize=(8.5, 5))
    styles = {"two-sided": "-", "paper-literal": "--"}
    colors = {"1e-16": "tab:blue", "0.01": "tab:orange"}
    marks = {("paper-literal", "1e-16"): dict(marker="s", ms=8, mfc="none", mew=1.5),
             ("paper-literal", "0.01"): dict(marker="o", ms=3.5)}
    for (crit_name, g) in crit.groupby("front_criterion"):
        g = g.sort_values("alpha")
        for e, c in colors.items():
            col = f"front_velocity_eps_{e}"
            ax.plot(g["alpha"], g[col], styles.get(crit_name, ":"), color=c,
                    label=f"{crit_name}, ε = {e}",
                    **marks.get((crit_name, e), dict(marker="o", ms=3.5)))
            miss = g[g[col].isna()]
            if crit_name == "paper-literal" and len(miss):
                ax.plot(miss["alpha"], np.zeros(len(miss)),
                        "x", color=c, ms=7, clip_on=False)
    ax.set_xlabel(r"α = $S_r/S_0$")
    ax.set_ylabel("front velocity $L/t_{n-1}$ (m/s)")
    ax.set_ylim(bottom=0)
    ax.set_title(f"Front criterion, n = {int(crit['n'].iloc[0])}: × on the axis = the "
                 "paper-literal front never reaches bridge n − 1", fontsize=11)
    ax.legend(fontsize=10)
    fig.tight_layout()
    return ctx.save(fig, "numerics_front_criterion")


def criterion_words(crit):
    lit = crit[crit["front_criterion"] == "paper-literal"]
    two = crit[crit["front_criterion"] == "two-sided"]
    out = []
    for e in ("1e-16", "0.01"):
        col = f"front_velocity_eps_{e}"
        miss = lit[lit[col].isna()]
        j = lit.merge(two, on=["n", "alpha_requested"], suffixes=("_l", "_t"))
        j = j[j[f"{col}_l"].notna() & j[f"{col}_t"].notna()]
        ratio = (j[f"{col}_l"] / j[f"{col}_t"]) if len(j) else pd.Series(dtype=float)
        out.append(f"ε = {e}: with the paper's literal criterion |F/F0| − 1 > ε the front never "
                   f"reaches bridge n − 1 in {len(miss)} of {len(lit)} chains (as expected if that "
                   "bridge, next to the fixed end, is first stretched: its force falls, which a "
                   "criterion that only sees a growing force cannot detect); where both are "
                   "defined, the literal front velocity is "
                   + (f"{ratio.min():.3g} … {ratio.max():.3g} times the two-sided one."
                      if len(ratio) else "never defined together with the two-sided one."))
    return out


# --- exact equilibrium ---------------------------------------------------------------------------

def equilibrium_table(eq):
    rows = []
    for n, g in eq.groupby("n"):
        j = g[g["naive_spacing"].astype(str) == "True"].merge(
            g[g["naive_spacing"].astype(str) == "False"], on="alpha_requested",
            suffixes=("_naive", "_exact"))
        same = int((j["fragment_lengths_naive"] == j["fragment_lengths_exact"]).sum())
        diff_alphas = j.loc[j["fragment_lengths_naive"] != j["fragment_lengths_exact"],
                            "alpha_requested"]
        cells = [str(n), f"{same} of {len(j)}",
                 ", ".join(f"{a:g}" for a in diff_alphas) or "—"]
        for e in ("1e-16", "1e-08", "0.01"):
            c = f"front_velocity_eps_{e}"
            rel = (j[f"{c}_naive"] / j[f"{c}_exact"] - 1).abs().max()
            cells.append(f"{100 * rel:.3g}")
        rows.append(cells)
    return Table(["n", "same fragments", "α where they differ", "max |Δv|/v ε = 1e-16 (%)",
                  "ε = 1e-8 (%)", "ε = 1e-2 (%)"], rows,
                 "Naive positions (i − 1)(2R + S0) against the exact 24-bit spacing (study "
                 "equilibrium)")


def ahead_of_front(run_dir, fronts, n):
    """(t, max |x - x0|, max |v|) over the interior spheres ahead of the given front.

    fronts: front events (one eps) of the reference run; at time t the front is at
    the last bridge b reached; spheres b + 2 ... n - 1 (1-based) are ahead.
    """
    snaps = rundir.read_snapshots(run_dir).sort_values(["step", "sphere"])
    times = snaps["t_s"].to_numpy()[::n]
    x = snaps["x_m"].to_numpy().reshape(-1, n)
    v = snaps["v_m_s"].to_numpy().reshape(-1, n)
    ft = fronts.sort_values("t_s")
    out_t, dx, vv = [], [], []
    for k, t in enumerate(times):
        reached = ft.loc[ft["t_s"] <= t, "bridge"]
        b = int(reached.max()) if len(reached) else 0
        first = b + 2  # 1-based first sphere ahead
        if first > n - 1:
            break
        sl = slice(first - 1, n - 1)
        out_t.append(t)
        dx.append(float(np.max(np.abs(x[k, sl] - x[0, sl]))))
        vv.append(float(np.max(np.abs(v[k, sl]))))
    return np.asarray(out_t), np.asarray(dx), np.asarray(vv)


def dense_equilibrium(ctx, eq):
    """Dense reruns (exact and naive) at the largest n and alpha = 2 of the study."""
    n = int(eq["n"].max())
    alpha = "2"
    return ctx.sweep("report-equilibrium-dense", {"naive_spacing": ["false", "true"]},
                     {"n": str(n), "alpha": alpha, "snapshot_every": "100"}), n, alpha


def front_delay(naive_dir, exact_dir, eps):
    """(bridge, t_naive - t_exact in s) of the front arrivals at threshold eps."""
    a = front_times(naive_dir, eps)
    b = front_times(exact_dir, eps)
    common = sorted(set(a) & set(b))
    return np.asarray(common), np.asarray([a[k] - b[k] for k in common])


def fig_equilibrium(ctx, dense, n, alpha):
    """Left: speed of the spheres ahead of the front; right: front arrival time differences."""
    df = dense.df
    exact = df[df["naive_spacing"].astype(str) == "False"].iloc[0]
    naive = df[df["naive_spacing"].astype(str) == "True"].iloc[0]
    fronts, _ = run_history.front_events(rundir.read_events(dense.run_dir(exact["run"])), 1e-16)
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.6))
    facts = {}
    ax = axes[0]
    for row, label, color, zero_at in ((exact, "exact spacing", "tab:blue", 1e-30),
                                       (naive, "naive spacing", "tab:red", 3e-30)):
        t, dx, vv = ahead_of_front(dense.run_dir(row["run"]), fronts, n)
        facts[label] = (t, dx, vv)
        pos = vv > 0
        ax.semilogy(t[pos] * US, vv[pos], ".-", color=color, ms=3, lw=1, label=label)
        if (~pos).any():
            tz = t[~pos][::max(1, int((~pos).sum()) // 40)]
            ax.plot(tz * US, np.full(tz.size, zero_at), "|", color=color, ms=7,
                    label=f"{label}: exactly 0")
    ax.set_ylabel("largest |v| ahead of the front (m/s)")
    ax.set_xlabel("time t (µs)")
    ax.set_ylim(bottom=3e-31)
    ax.set_title("spheres ahead of the exact chain's ε = 1e-16 front", fontsize=11)
    ax.legend(fontsize=10)
    ax = axes[1]
    facts["delay"] = {}
    for e, color in (("1e-16", "tab:purple"), ("1e-08", "tab:green"), ("0.01", "tab:orange")):
        b, d = front_delay(dense.run_dir(naive["run"]), dense.run_dir(exact["run"]), float(e))
        facts["delay"][e] = (b, d)
        ax.plot(b, d * 1e9, ".-", color=color, ms=3, lw=1, label=f"ε = {e}")
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xlabel("bridge i")
    ax.set_ylabel("front arrival: naive − exact (ns)")
    ax.set_title("when the front reaches each bridge", fontsize=11)
    ax.legend(fontsize=10)
    fig.suptitle(f"Naive against exact initial spacing, n = {n}, α = {alpha}", y=1.0)
    fig.tight_layout()
    return ctx.save(fig, "numerics_equilibrium_ahead"), facts


def equilibrium_words(facts):
    """Sentences generated from the dense exact/naive reruns."""
    ex, nv = facts["exact spacing"], facts["naive spacing"]
    words = []
    if np.all(ex[1] == 0) and np.all(ex[2] == 0):
        words.append("Exact spacing: every sphere ahead of the front is exactly at rest (position "
                     "and velocity bit-for-bit at their initial values) in every snapshot.")
    else:
        words.append(f"Exact spacing: the spheres ahead of the front move by up to "
                     f"{ex[1].max():.3g} m, speeds up to {ex[2].max():.3g} m/s.")
    moved = "have not moved at all (x bit-for-bit unchanged)" if np.all(nv[1] == 0) else \
        f"have moved by up to {nv[1].max():.3g} m"
    words.append(f"Naive spacing: the rounding-error forces give the spheres ahead of the front "
                 f"speeds up to {nv[2].max():.3g} m/s, but they {moved}: each step's "
                 "displacement v·dt is far below the floating-point spacing of x (about "
                 f"{np.spacing(1e-5):.1g} m at x = 10 µm), so the rounding motion is invisible "
                 "in the positions and forces until the front arrives and adds to it.")
    d = facts["delay"]
    parts = [f"ε = {e}: up to {np.max(np.abs(v)) * 1e9:.3g} ns" for e, (b, v) in d.items()
             if len(v)]
    if parts:
        words.append("Front arrival times, naive minus exact: " + "; ".join(parts) + ".")
    return words


# --- noise -----------------------------------------------------------------------------------

def rupture_times(run_dir):
    ev = rundir.read_events(run_dir)
    r = ev[ev["kind"] == "rupture"]
    return list(zip(r["bridge"].astype(int), r["t_s"].astype(float)))


def front_times(run_dir, eps=NOISE_FRONT_EPS):
    ev = rundir.read_events(run_dir)
    fr = ev[(ev["kind"] == "front") & np.isclose(ev["eps"].astype(float), eps, rtol=1e-9, atol=0.0)]
    return fr.groupby("bridge")["t_s"].min().to_dict()


def decide(noisy, noisy_dir, ref, ref_dir):
    """(decided by the cut, same fragments, number of ruptures before the noise-free front)."""
    same = str(noisy["fragment_lengths"]) == str(ref["fragment_lengths"])
    front = front_times(ref_dir)
    early = sum(t < front.get(b, math.inf) for b, t in rupture_times(noisy_dir))
    return same and early == 0, same, early


def noise_decisions(sets):
    """One row per noisy run: noise, seed, n, decided, same, early (all grids in `sets`)."""
    rows = []
    for noisy, free in sets:
        refs = {int(r["n"]): r for _, r in free.df.iterrows()}
        for _, r in noisy.df.iterrows():
            ref = refs.get(int(r["n"]))
            if ref is None:
                continue
            dec, same, early = decide(r, noisy.run_dir(r["run"]), ref, free.run_dir(ref["run"]))
            rows.append({"noise": float(r["noise"]), "seed": int(r["seed"]), "n": int(r["n"]),
                         "decided_by_cut": dec, "same_fragments": same,
                         "ruptures_before_front": early})
    return pd.DataFrame(rows)


def longest_decided(dec):
    """{noise: (longest n decided by the cut or None, smallest n tested)}."""
    out = {}
    for a, g in dec.groupby("noise"):
        ok = g.groupby("n")["decided_by_cut"].all().sort_index()
        longest = None
        for n, good in ok.items():
            if not good:
                break
            longest = n
        out[a] = (longest, int(ok.index.min()), int(ok.index.max()))
    return out


def noise_sets(ctx):
    """[(noisy Data, noise-free Data)] of the studies and of the finer grid, and alpha."""
    noisy, free = ctx.study("noise"), ctx.study("noise-free")
    amps = [f"{a:g}" for a in sorted(noisy.df["noise"].unique())]
    seeds = [str(s) for s in sorted(noisy.df["seed"].unique())]
    ns = (FINE_NS_TINY if ctx.tiny else FINE_NS).split()
    alpha = f"{noisy.df['alpha_requested'].iloc[0]:g}"
    fine = ctx.sweep("report-noise-fine", {"noise": amps, "seed": seeds, "n": ns},
                     {"alpha": alpha})
    fine_ref = ctx.sweep("report-noise-fine-ref", {"n": ns}, {"alpha": alpha})
    return [(noisy, free), (fine, fine_ref)], alpha


def fig_noise(ctx, dec, alpha):
    fig, ax = plt.subplots(figsize=(8.5, 5))
    frac = dec.groupby(["noise", "n"])["decided_by_cut"].mean().reset_index()
    cmap = plt.get_cmap("viridis")
    amps = sorted(frac["noise"].unique())
    for k, a in enumerate(amps):
        g = frac[frac["noise"] == a].sort_values("n")
        ax.plot(g["n"], g["decided_by_cut"], "-o", color=cmap(k / max(1, len(amps) - 1) * 0.9),
                label=f"noise amplitude {a:g} m")
    ax.set_xscale("log", base=2)
    from matplotlib.ticker import FixedLocator, NullFormatter, ScalarFormatter
    ns = sorted(int(n) for n in dec["n"].unique())
    powers = [n for n in ns if n & (n - 1) == 0]
    ax.xaxis.set_major_locator(FixedLocator(powers or ns))
    ax.xaxis.set_minor_locator(FixedLocator(ns))
    ax.xaxis.set_major_formatter(ScalarFormatter())
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("chain length n (spheres)")
    ax.set_ylabel("fraction of seeds decided by the cut")
    ax.set_ylim(-0.05, 1.05)
    ax.set_title(f"Uniform random initial displacements, α = {alpha}")
    ax.legend(fontsize=10)
    fig.tight_layout()
    return ctx.save(fig, "numerics_noise")


def noise_table(dec, longest):
    rows = []
    for a, (n_ok, n_min, n_max) in sorted(longest.items()):
        g = dec[dec["noise"] == a]
        first_bad = g[~g["decided_by_cut"]]["n"].min()
        rows.append([f"{a:g}", str(n_ok) if n_ok else f"< {n_min} (smallest n tested)",
                     "—" if pd.isna(first_bad) else str(int(first_bad)),
                     f"{int((~g['same_fragments']).sum())} of {len(g)}",
                     f"{int((g['ruptures_before_front'] > 0).sum())} of {len(g)}"])
    return Table(["noise amplitude (m)", "longest n decided by the cut",
                  "smallest n where noise decided a seed", "runs with other fragments",
                  "runs with a rupture before the front"], rows,
                 "When noise, not the cut, decides the outcome")


def noise_words(longest, alpha):
    """The answer in one sentence, generated from longest_decided()."""
    from model import parameters
    d = parameters.derive(parameters.make(alpha=float(alpha)))
    parts = []
    for a, (n_ok, n_min, _) in sorted(longest.items()):
        what = f"n = {n_ok}" if n_ok else f"none of the chains tested (n ≥ {n_min})"
        parts.append(f"A = {a:g} m ({a / d.S0:.1g} S0): {what}")
    n_max = max(m for _, _, m in longest.values())
    a_min = min(longest)
    n_ok = longest[a_min][0] or 0
    tail = (f" Even the smallest amplitude, {a_min:g} m, decides chains longer than n = {n_ok}: "
            "the paper's longer chains (n up to 256) are only meaningful from an initial state "
            "exact to better than that, which is what the exact 24-bit spacing provides."
            if n_ok < 256 else "")
    return (f"Longest chain whose outcome the cut still decides, at α = {alpha}: "
            + "; ".join(parts) + f" (n up to {n_max} tested). Beyond that the initial noise, "
            "growing in the unstable uniform chain while the front travels, changes the "
            "fragments." + tail)


def build(ctx):
    sec = Section("numerics", "Appendix B. Numerics")
    sec.p("**Convergence in the time step** (results/convergence.csv, the fast engine at dt, "
          "dt/2, dt/4).")
    table, words = convergence(ctx.crosscheck)
    if table:
        sec.add(table)
    for w in words:
        sec.p(w)
    ctx.summary += [f"Time step (appendix B): {w.split('), ')[0]})." for w in words
                    if "not converged" in w]

    sec.p("**Front threshold ε.** The front arrives at bridge i when |F_i/F_i(0) − 1| > ε "
          "(SPEC §7); fig4 in section 1 shows the front velocity for every ε.")
    t, info = eps_table(ctx.study("paper").df)
    sec.add(t)
    sec.p(eps_words(t, info))

    crit = ctx.study("criterion").df
    sec.p("**Front criterion**: the two-sided |F/F0 − 1| > ε (SPEC §7, default) against the "
          "paper's literal |F/F0| − 1 > ε (study criterion).")
    sec.add(Figure(fig_criterion(ctx, crit), "Front velocity against α with the two criteria, "
                   "for ε = 1e-16 and 1e-2; crosses on the α axis: chains in which the literal "
                   "criterion never sees the front at bridge n − 1 (no front velocity)."))
    sec.add(Items(criterion_words(crit)))

    eq = ctx.study("equilibrium").df
    sec.p("**Exact initial equilibrium** (SPEC §2): the default spacing is rounded to 24 "
          "significant bits so that every interior sphere feels exactly zero force before the "
          "cut; --naive-spacing places the spheres at (i − 1)(2R + S0) instead.")
    sec.add(equilibrium_table(eq))
    dense, n, alpha = dense_equilibrium(ctx, eq)
    path, facts = fig_equilibrium(ctx, dense, n, alpha)
    sec.add(Figure(path, "Left: largest speed of the interior spheres ahead of the front "
                   "(the ε = 1e-16 front of the exact chain), exact against naive spacing, from "
                   "snapshots every 100 steps (zeros drawn at the bottom). Right: difference of "
                   "the front arrival times, naive minus exact, per bridge and threshold."))
    sec.add(Items(equilibrium_words(facts)))

    sec.p("**Random initial noise** (studies noise and noise-free, and the finer chain lengths "
          "of the report's sweeps report-noise-fine / -ref): every interior sphere displaced "
          "by a uniform random amount in [−A, A], five seeds per amplitude. Rule: "
          + DECIDES_RULE + ".")
    if "noise" in ctx.facts:        # computed by section 1 for claim C5
        sets, alpha, dec = ctx.facts["noise"]
    else:
        sets, alpha = noise_sets(ctx)
        dec = noise_decisions(sets)
    longest = longest_decided(dec)
    sec.add(noise_table(dec, longest))
    words = noise_words(longest, alpha)
    sec.p(words)
    ctx.summary.append("Noise (appendix B): " + words.split(" Beyond that")[0])
    sec.add(Figure(fig_noise(ctx, dec, alpha), "Fraction of the seeds whose outcome is still "
                   "decided by the cut (rule above) against chain length, per noise amplitude."))
    return sec
