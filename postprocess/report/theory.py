"""Section 2b of the report: the front velocity from first principles and in the long-chain limit.

The linear spreading speed v* (contact-laws/front_linear.py, docs/front-theory.md)
against the measured front velocity of chains of n = 32 ... 2048 (studies
front-ladder, front-long, front-dt, front-crossover; the analysis is
postprocess/front_study.py): pushed or pulled, the n → ∞ velocity, the finite-n
correction, threshold and time step, and what the long-chain limit says about the
paper's claim C4. The numbers of the two claims tables come from data/theory.csv
and data/theory-crossover.csv (written here from the run directories by
front_analysis.analyse) and go to claims.json as "long_chain".
"""
import math

from .. import front_analysis as fs
from .. import front_figures as ff

from . import claims as rc
from .claims import Claim, Q, Test
from .document import Figure, Items, Section, Table

CAPTIONS = {
    "theory_velocity_alpha":
        "Front velocity against α. Coloured: the paper's measure L/t_(n−1) (threshold "
        "ε = 1e-16, absolute positions as in YADE) for several chain lengths n; red stars: the "
        "n → ∞ velocity (local slope of the front over the second half of the longest chain, "
        "displacement positions) with its uncertainty; black: the linear spreading speed "
        "v*(α); α − 1 on a log scale. Right: zoom on α ≤ 1.3 with the fine scan (open "
        "diamonds); grey band: the pushed/pulled switch; red dotted: the paper's α = 1.12.",
    "theory_velocity_n":
        "Front velocity against chain length at fixed α, relative to v* (symmetric-log scale, "
        "linear within ±1 %): L/t_(n−1) at ε = 1e-16 and 1e-2 and the local slope, with "
        "absolute (solid) and displacement (dashed, open) positions; black: v*; dotted: "
        "v*(1 − 0.867/(n − 1)), the second-half slope of a pulled front relaxing by the "
        "universal 3/(2λ* t) law without any cutoff.",
    "theory_pushed_pulled":
        "Pushed/pulled map: local front speed over the second half of the chain, divided by "
        "v*, against α for every chain length (displacement positions). Filled markers: "
        "dimer chains (first fragment of 2 spheres); open: first fragment longer. Grey band: "
        "the switch from pushed to pulled; purple dashed: the last α with dimers. Right: zoom "
        "on the switch.",
    "theory_local_speed":
        "Local front speed (64-bridge windows, ε = 1e-2) along the longest chain, divided by "
        "v*, with absolute and with displacement positions; dotted: the pulled-front "
        "relaxation 1 − 3/(2λ* j) at site j; red dashed: positions x = 2^k m, where the "
        "floating-point spacing (ulp) of x doubles.",
}


def _f(x, fmt=".4g", unit=""):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    return f"{format(x, fmt)}{(' ' + unit) if unit else ''}"


def _pm(v, e, fmt=".4g"):
    return f"{_f(v, fmt)} ± {_f(e, '.2g')}" if math.isfinite(e) else _f(v, fmt)


def tables_of(ctx):
    """{study: (aggregate DataFrame, sweep directory)} of the four studies (run if missing)."""
    out = {}
    for name in fs.STUDIES:
        data = ctx.study(name)
        out[name] = (data.df, data.dir)
    return out


# --- tables ------------------------------------------------------------------------------------

def limit_rows(table):
    rows = []
    for _, r in table[table["grid"] == "main"].iterrows():
        rows.append([f"{r['alpha']:.4g}", _f(r["v_star"]),
                     _pm(r["v_inf"], r["v_inf_err"]), _f(r["ratio"], ".4f"),
                     f"**{r['regime']}**", _pm(r.get("v_inf_absolute", math.nan),
                                              r.get("v_inf_err_absolute", math.nan)),
                     _f(r.get("ratio_absolute", math.nan), ".4f"),
                     _f(r.get("v_Lt_n32_absolute", math.nan)),
                     _f(100 * r.get("finite_n_n32_absolute", math.nan), "+.1f"),
                     _f(r.get("edge_decay", math.nan), ".3g"),
                     _f(100 * r.get("dt_change", math.nan), "+.2g"),
                     f"{r['n_max']:.0f}"])
    return Table(["α", "v* (m/s)", "v∞, displacements (m/s)", "v∞/v*", "front",
                  "v∞, absolute positions (m/s)", "v∞/v* (absolute)",
                  f"paper's L/t_(n−1), n = {fs.PAPER_N}, ε = 1e-16 (m/s)",
                  "its excess over v∞ (%)", "leading-edge decay λ (1/site)",
                  "dt/2: change of v∞ (%)", "n_max"], rows,
                 "The front velocity in the long-chain limit, per α (data/theory.csv; v∞: "
                 f"{fs.METHOD}; λ* = {fs.LAMBDA:.4f} for the linear leading edge)")


def crossover_rows(cross):
    rows = []
    for _, c in cross.iterrows():
        low = c["switch"] == "low"
        rows.append([c["switch"], str(int(c["n"])), str(int(c["alphas"])),
                     f"{c['regime_below']} up to {c['alpha_lo']:.4g}, {c['regime_above']} "
                     f"from {c['alpha_hi']:.4g}" + ("" if c["monotone"] else " (interleaved)"),
                     f"{c['alpha_c']:.4f} ± {c['alpha_c_err']:.4f}",
                     _f(c.get("dimer_alpha_max", math.nan)) if low else "—",
                     (f"{c['jump_ratio_lo']:.4f} → {c['jump_ratio_hi']:.4f} between "
                      f"{c['jump_alpha_lo']:.4g} and {c['jump_alpha_hi']:.4g}")
                     if low and math.isfinite(c.get("jump_ratio_lo", math.nan)) else "—"])
    return Table(["switch", "n", "α scanned", "regimes", "α_c (midpoint ± half-width)",
                  "last α with dimers", "largest jump of v/v* between neighbouring α"], rows,
                 "Where the front switches between pushed and pulled (displacement positions, "
                 "data/theory-crossover.csv)")


# --- claims: C4 in the long-chain limit, and the regimes -----------------------------------------

def claim_front_limit(file, alpha_min=None):
    """The tests of claim C4 on the n → ∞ velocity v_inf of data/theory.csv."""
    base = "alpha_requested <= 2"
    lo = rc.PAPER_FRONT_MINIMUM - 0.02
    qs = [Q("C4inf.vmin", "smallest n → ∞ front velocity, α ≤ 2", "m/s", ".4g", file=file,
            column="v_inf", agg="min", query=base),
          Q("C4inf.alpha_min", "α of the smallest n → ∞ velocity", "", ".4g", file=file,
            column="v_inf", agg="argmin", query=base, **{"return": "alpha"}),
          Q("C4inf.offset", f"distance of the α of the smallest n → ∞ velocity from the paper's "
            f"{rc.PAPER_FRONT_MINIMUM}",
            "", ".3g", derived="absdiff", of=["C4inf.alpha_min"],
            const=rc.PAPER_FRONT_MINIMUM),
          Q("C4inf.v_low", f"largest n → ∞ velocity for α ≤ {lo:.2f}", "m/s", ".4g",
            file=file, column="v_inf", agg="max", query=f"alpha_requested <= {lo:.2f}"),
          Q("C4inf.rise", f"rise below: largest n → ∞ velocity for α ≤ {lo:.2f} / smallest "
            "n → ∞ velocity", "", ".3g",
            derived="ratio", of=["C4inf.v_low", "C4inf.vmin"])]
    tests = [Test(f"minimum near {rc.PAPER_FRONT_MINIMUM}: |α_min − "
                  f"{rc.PAPER_FRONT_MINIMUM}| ≤ 0.03", "C4inf.offset", "<=", 0.03),
             Test("rises sharply below: v(α ≤ 1.10) / v_min ≥ 1.2", "C4inf.rise", ">=", 1.2)]
    if alpha_min is not None and math.isfinite(alpha_min):
        qs.append(Q("C4inf.falls", f"Spearman ρ(α, v∞) for α_min ≤ α ≤ 2 (α_min = "
                    f"{alpha_min:.6g})", "", ".3f", file=file, column="v_inf", agg="spearman",
                    x="alpha", query=f"alpha >= {alpha_min!r} and alpha_requested <= 2"))
        tests.insert(1, Test("falls from α = 2 down to the minimum: Spearman ρ(α, v) ≥ 0.9",
                             "C4inf.falls", ">=", 0.9))
    return Claim("C4inf", "C4 in the long-chain limit: the n → ∞ front velocity falls as α "
                 f"goes from 2 down to about {rc.PAPER_FRONT_MINIMUM} and rises sharply below",
                 qs, tests, figure="theory_velocity_alpha")


def claim_regimes(file, cross_file, n_cross):
    """Pushed below the switch, pulled (at v*) above it, switch at the dimer onset."""
    sw = f"switch == 'low' and n == {n_cross}"
    qs = [Q("LT.pushed_low", "α ≤ 1.15 whose front is not pushed", "", ".0f", file=file,
            column="regime", agg="count",
            query="alpha_requested <= 1.15 and regime != 'pushed'"),
          Q("LT.ratio_max_low", "largest v∞/v* (α ≤ 1.15)", "", ".4g", file=file,
            column="ratio", agg="max", query="alpha_requested <= 1.15"),
          Q("LT.pulled_min", "smallest v∞/v* of the pulled fronts", "", ".4f", file=file,
            column="ratio", agg="min", query="regime == 'pulled'"),
          Q("LT.pulled_max", "largest v∞/v* of the pulled fronts", "", ".4f", file=file,
            column="ratio", agg="max", query="regime == 'pulled'"),
          Q("LT.alpha_c", f"α_c of the pushed → pulled switch, n = {n_cross}", "", ".4f",
            file=cross_file, column="alpha_c", agg="first", query=sw),
          Q("LT.alpha_c_err", f"half-width of the interval of α_c, n = {n_cross}", "", ".2g",
            file=cross_file, column="alpha_c_err", agg="first", query=sw),
          Q("LT.dimer_end", f"last α with dimers (first fragment 2), n = {n_cross}", "", ".4g",
            file=cross_file, column="dimer_alpha_max", agg="first", query=sw),
          Q("LT.switch_vs_dimers", "distance of the switch from the last dimer α", "", ".3g",
            derived="difference", of=["LT.alpha_c", "LT.dimer_end"])]
    tests = [Test("every front with α ≤ 1.15 is pushed", "LT.pushed_low", "==", 0),
             Test("pulled fronts run at v* within 1 %: smallest v∞/v* ≥ 0.99",
                  "LT.pulled_min", ">=", 0.99),
             Test("pulled fronts run at v* within 1 %: largest v∞/v* ≤ 1.01",
                  "LT.pulled_max", "<=", 1.01),
             Test("the switch coincides with the end of the dimer regime (within 0.01 in α)",
                  "LT.switch_vs_dimers", "<=", 0.01)]
    return Claim("LT", "the front is pushed in the dimer regime and pulled (at the linear "
                 "spreading speed v*) above it, the switch coinciding with the end of the "
                 "dimer regime (docs/front-theory.md §5)", qs, tests,
                 figure="theory_pushed_pulled")


def claims_rows(claims):
    rows = []
    for c in claims:
        nums = "\n".join(f"{q.label}: **{q.text()}** [{q.id}]" for q in c.quantities)
        tests = "\n".join(f"{t.mark()} {t.text} [{t.number} {t.op} {t.threshold:g}]"
                          for t in c.tests)
        rows.append([f"**{c.id}** {c.claim}", nums, tests, f"**{c.verdict}**"])
    return Table(["claim", "numbers [id]", "tests (✓ pass, ✗ fail)", "verdict"], rows,
                 f"Long-chain claims (claims.json: long_chain; verdict rule: {rc.VERDICT_RULE})")


def c4_side_by_side(c4_32, c4inf):
    """C4 at the paper's n = 32 (section 1) next to its n → ∞ version."""
    v32, vinf = c4_32.values, c4inf.values
    pairs = [("α of the smallest front velocity (α ≤ 2)", "C4.alpha_min", "C4inf.alpha_min",
              ".4g"),
             ("smallest front velocity (m/s)", "C4.vmin", "C4inf.vmin", ".4g"),
             ("rise: v(α ≤ 1.10) / v_min", "C4.rise", "C4inf.rise", ".3g"),
             ("falls from α = 2 to the minimum: Spearman ρ", "C4.falls", "C4inf.falls", ".3f")]
    rows = [[lab, _f(v32.get(a, math.nan), fmt), _f(vinf.get(b, math.nan), fmt)]
            for lab, a, b, fmt in pairs]
    rows.append(["verdict", f"**{c4_32.verdict}**", f"**{c4inf.verdict}**"])
    return Table(["C4 (front-velocity minimum near α ≈ 1.12, sharp rise below)",
                  f"n = {rc.FRONT_N}, L/t_(n−1), ε = {rc.FRONT_EPS_DEFAULT} (section 1)",
                  "n → ∞ (v∞, data/theory.csv)"], rows,
                 "Claim C4 at the paper's chain length and in the long-chain limit (same tests)")


# --- words ---------------------------------------------------------------------------------------

def pushed_spread(runs, n_min=64):
    """Largest relative spread of v/v* over the chain lengths n >= n_min among the pushed
    fronts of the main grid (displacements), and the alpha where it is largest."""
    g = runs[runs["study"].isin(fs.MAIN) & (runs["positions"] == "displacements")
             & (runs["dt_divisor"] == 1) & (runs["n"] >= n_min)]
    worst, where = math.nan, math.nan
    for a, ga in g.groupby("alpha_requested"):
        if (ga["regime"] != "pushed").any() or len(ga) < 2:
            continue
        spread = float(ga["ratio"].max() / ga["ratio"].min() - 1)
        if not math.isfinite(worst) or spread > worst:
            worst, where = spread, a
    return worst, where


def regime_words(table, runs, crossover):
    main = table[table["grid"] == "main"].sort_values("alpha")
    low = main[(main["regime"] == "pushed") & (main["alpha"] < fs.LOW_SWITCH[1])]
    pulled = main[main["regime"] == "pulled"]
    high = main[(main["regime"] == "pushed") & (main["alpha"] > fs.HIGH_SWITCH[0])]
    ac, ae, ns = crossover["low"]
    hc, he, hns = crossover["high"]
    out = []
    if len(low):
        spread, where = pushed_spread(runs)
        rel = ("" if not math.isfinite(spread) else
               f" Their v/v* is the same for every n ≥ 64 to {100 * spread:.2g} % (largest at "
               f"α = {where:g}): a pushed front relaxes exponentially fast.")
        out.append(
            f"**Pushed below α_c = {ac:.4f} ± {ae:.4f}** (n = {', '.join(map(str, ns))}): "
            f"on the main grid v∞/v* falls from {low['ratio'].max():.3f} at α = "
            f"{low['alpha'].min():.3g} to {low['ratio'].min():.3f} at α = "
            f"{low['alpha'].max():.3g}. The ruptures inside the front drive it; v* does not "
            "predict its speed." + rel)
    if len(pulled):
        out.append(
            f"**Pulled above it**: v∞/v* = {pulled['ratio'].min():.4f} … "
            f"{pulled['ratio'].max():.4f} for α = {pulled['alpha'].min():.3g} … "
            f"{pulled['alpha'].max():.3g}: the front runs at the linear spreading speed (up to "
            "the small floating-point deficit below), and its velocity falls with decreasing α "
            "because v*(α) does (|F′(S0)| decreases as S0 approaches S_r).")
    if len(high) and math.isfinite(hc):
        whole = bool((high["first_fragment_length"] == high["n_max"] - 1).all())
        what = ("only the cut bridge breaks and the chain collapses into contact as one "
                "fragment; " if whole else "")
        out.append(
            f"**Pushed again at large α** (switch at α = {hc:.3g} ± {he:.2g}, n = "
            f"{', '.join(map(str, hns))}): {what}the front runs "
            f"{100 * (high['ratio'].min() - 1):.2g} … {100 * (high['ratio'].max() - 1):.2g} % "
            "faster than v*, identically with absolute and displacement positions (a pushed "
            "front does not feel the cutoff of its leading edge), with a steep leading edge "
            f"(λ = {high['edge_decay'].min():.3g} per site against λ* = {fs.LAMBDA:.4g}).")
    return out


def switch_words(cross):
    """The structure of the low switch at the chain length of the finest scan."""
    low = cross[cross["switch"] == "low"] if len(cross) else cross
    if low.empty:
        return []
    r = low.sort_values(["alphas", "n"]).iloc[-1]
    out = []
    if math.isfinite(r.get("jump_ratio_lo", math.nan)):
        out.append(f"At n = {int(r['n'])} ({int(r['alphas'])} α) v/v* drops from "
                   f"{r['jump_ratio_lo']:.4f} to {r['jump_ratio_hi']:.4f} between α = "
                   f"{r['jump_alpha_lo']:.4g} and {r['jump_alpha_hi']:.4g} (the largest step "
                   "of the scan: a jump between two pushed branches), and reaches v* between "
                   f"α = {r['alpha_lo']:.4g} and {r['alpha_hi']:.4g}.")
    if math.isfinite(r.get("dimer_alpha_max", math.nan)):
        out.append(f"The dimer regime (first fragment 2) ends at α = {r['dimer_alpha_max']:.4g} "
                   f"(first fragment > 2 from {r['nondimer_alpha_min']:.4g}), "
                   f"{r['alpha_c'] - r['dimer_alpha_max']:.3g} below α_c.")
    return [" ".join(out)] if out else []


def finite_n_words(table):
    main = table[(table["grid"] == "main")].dropna(subset=["finite_n_n32_absolute"])
    if main.empty:
        return []
    pulled = main[main["regime"] == "pulled"]
    w = [f"**Finite n.** The paper's L/t_(n−1) at n = {fs.PAPER_N} and ε = 1e-16 exceeds v∞ "
         f"by {100 * main['finite_n_n32_absolute'].min():+.0f} … "
         f"{100 * main['finite_n_n32_absolute'].max():+.0f} %: the threshold is crossed "
         "ahead of the front (its head start h_ε, in sites, is divided by n − 1), so "
         "L/t_(n−1) ≈ v∞ (1 + h_ε/(n − 1)); the head start falls with ε by ln(10)/λ per "
         "decade, with λ the decay rate of the leading edge."]
    if len(pulled):
        w.append(f"For the pulled fronts the head starts give λ = "
                 f"{pulled['edge_decay'].min():.3g} … {pulled['edge_decay'].max():.3g} per "
                 f"site, close to the linear λ* = {fs.LAMBDA:.4g}; pushed fronts have steeper "
                 "edges (λ up to "
                 f"{main['edge_decay'].max():.3g}). The local slope converges much faster "
                 "than L/t_(n−1); the universal relaxation of a pulled front, v* − 3/(2λ* t), "
                 f"would leave a deficit of only {100 * pulled['vs_deficit'].max():.3g} % at "
                 f"n = {int(pulled['n_max'].max())}.")
    return w


def cutoff_words(table, steps):
    pulled = table[(table["grid"] == "main") & (table["regime"] == "pulled")]
    if pulled.empty or "ratio_absolute" not in pulled:
        return []
    d_abs = 1 - pulled["ratio_absolute"]
    d_dis = 1 - pulled["ratio"]
    w = (f"**Why pulled fronts run slightly below v\\*.** With absolute positions (as in YADE) "
         f"they run {100 * d_abs.min():.2g} … {100 * d_abs.max():.2g} % below v*, with "
         f"displacements {100 * d_dis.min():.2g} … {100 * d_dis.max():.2g} %; pushed fronts "
         "are the same in both. A pulled front lives on its exponentially small leading edge, "
         "and floating point cuts that edge off: with absolute positions at the ulp of x "
         "(an increment v·dt below half an ulp is lost), with displacements at the ulp of "
         "the gap S0. The Brunet–Derrida law v = v*(1 − π²λ*²/(8 ln² ε_c)) needs effective "
         f"cutoffs ε_c ≈ {_f(pulled['bd_cutoff_absolute'].median(), '.1g')} (absolute) and "
         f"{_f(pulled['bd_cutoff'].median(), '.1g')} (displacements).")
    if steps is not None and len(steps) >= 2:
        s = steps.dropna(subset=["predicted_deficit"])
        if len(s):
            w += (" The absolute-position front slows down in steps where the ulp of x "
                  "doubles (x = 2^k m): deficits "
                  + ", ".join(f"{100 * x:.3f} %" for x in steps["deficit"])
                  + " in successive binades, against "
                  + ", ".join(f"{100 * x:.3f} %" for x in s["predicted_deficit"])
                  + " predicted by that law from the binade before (ε_c doubling).")
    return [w + " The deficit is numerical: in exact arithmetic the pulled front runs at v*."]


def dt_words(table):
    t = table.dropna(subset=["dt_change"])
    if t.empty:
        return []
    parts = [f"α = {r['alpha']:.3g}: {100 * r['dt_change']:+.3g} % (displacements), "
             f"{100 * r.get('dt_change_absolute', math.nan):+.3g} % (absolute)"
             for _, r in t.iterrows()]
    return [f"**Time step.** Halving dt at n = {int(t['n_max'].max())} changes v∞ by "
            + "; ".join(parts) + ". With absolute positions a smaller step loses more of "
            "the leading edge (each increment v·dt is smaller against the ulp of x), so the "
            "pulled velocity falls slightly; with displacements v∞ is converged."]


def eps_words(runs):
    g = runs[runs["study"].isin(fs.MAIN) & (runs["dt_divisor"] == 1)]
    if g.empty:
        return []
    n = int(g["n"].max())
    same = {}
    for mode in ("absolute", "displacements"):
        d = g[(g["positions"] == mode) & (g["n"] == n)]
        same[mode] = int((d["v_Lt_eps_1e-16"] == d["v_Lt_eps_1e-12"]).sum()), len(d)
    return [f"**Threshold ε.** At n = {n}, L/t_(n−1) at ε = 1e-16 equals the one at 1e-12 "
            f"exactly in {same['absolute'][0]} of {same['absolute'][1]} chains with absolute "
            f"positions (1e-16 is not resolved: it behaves like ε ≈ 1e-12), and in "
            f"{same['displacements'][0]} of {same['displacements'][1]} with displacements, "
            "where every threshold is resolved. Whatever ε, its effect on L/t_(n−1) falls "
            "like 1/n (the head start); the local slope does not depend on ε."]


def limits_words(table):
    far = table[(table["alpha"] >= 4.25) & (table["regime"] != "pushed")]
    tail = (f" (and, at α = {far['alpha'].min():.3g} … {far['alpha'].max():.3g}, collapse "
            f"fronts at {far['ratio'].min():.3f} … {far['ratio'].max():.3f} v*, partly below "
            "the cutoff-limited pulled speed)" if len(far) else "")
    return ["**What the linear theory does not explain**: the speed of the pushed fronts "
            "(set by the ruptures inside the front), the discontinuous drop of v/v* inside "
            "the pushed branch just below α_c (two fragmentation patterns: about half of the "
            "bridges broken below it, fewer above), the weakly pushed collapse fronts at "
            f"large α{tail}, and the small deficit of the pulled fronts, which is the "
            "floating-point cutoff of the leading edge, not physics."]


def c4_words(c4_32, c4inf, crossover, table):
    ac, ae, _ = crossover["low"]
    v = c4inf.values
    main = table[table["grid"] == "main"]
    col = f"finite_n_n{fs.PAPER_N}_absolute"
    below = main.loc[(main["regime"] == "pushed") & (main["alpha"] < ac), col]
    above = main.loc[(main["regime"] == "pulled"), col]
    head = ""
    if len(below) and len(above):
        head = (f" At n = {rc.FRONT_N} the threshold's head start adds "
                f"{100 * above.min():+.0f} … {100 * above.max():+.0f} % to the pulled fronts "
                f"above the switch but only {100 * below.min():+.0f} … {100 * below.max():+.0f} "
                "% to the pushed ones below it, which flattens the rise below the switch: "
                f"×{_f(c4_32.values.get('C4.rise'), '.3g')} at n = {rc.FRONT_N} against "
                f"×{_f(v.get('C4inf.rise'), '.3g')} for n → ∞.")
    return [f"**What it means for C4.** In the long-chain limit the minimum of the front "
            f"velocity sits at α = {_f(v.get('C4inf.alpha_min'), '.4g')} "
            f"(v∞ = {_f(v.get('C4inf.vmin'), '.4g')} m/s), at the pushed/pulled switch "
            f"α_c = {ac:.4f} ± {ae:.4f}, not near 1.12: above it v = v*(α) falls with "
            "decreasing α, below it the ruptures push the front, which jumps up and then rises "
            "steadily. The paper's 'minimum near 1.12 and sharp rise below' is this "
            "pulled-to-pushed transition." + head + f" Verdict for C4: **{c4_32.verdict}** at "
            f"n = {rc.FRONT_N}, **{c4inf.verdict}** for n → ∞."]


# --- the section ---------------------------------------------------------------------------------

def build(ctx):
    """Section 2b; its claims go to claims.json as "long_chain"."""
    sec = Section("theory", "7. Front velocity: theory and the long-chain limit")
    tables = tables_of(ctx)
    runs, table, cross, crossover = fs.analyse(tables)
    files = {k: ctx.write_data(k, df) for k, df in
             (("theory-runs", runs), ("theory", table), ("theory-crossover", cross))}
    profiles, vstars = fs.profiles_of(runs, tables)
    curve = ff.vstar_curve(alphas=None if not ctx.tiny else [1.01, 1.05, 1.2, 1.5, 2, 3])
    figs = ff.draw_all(runs, table, cross, crossover, profiles, vstars, curve, ctx.save)
    n_all = sorted(int(n) for n in runs["n"].unique())
    sec.p("The uniform chain is an unstable equilibrium: linearized about it, every mode "
          "grows, fastest the staggered q = π mode that makes dimers. The cut spreads into it "
          "as a front. Linear theory gives the spreading speed v* = sinh(λ*/2) ω0 d = "
          f"{front_coeff():.4f} ω0 d, with λ* = {fs.LAMBDA:.4f}, ω0 = √(|F′(S0)|/m) and "
          "d = 2R + S0 (docs/front-theory.md). If the nonlinearity behind the leading edge "
          "only saturates the growth the front is **pulled** and runs at v*; if it adds to it "
          "(here: ruptures, or collapse into contact) the front is **pushed** and runs faster.")
    sec.p(f"Runs: studies front-ladder, front-long, front-dt and front-crossover ({len(runs)} "
          f"chains, fast engine, n = {', '.join(map(str, n_all))}), each with the positions "
          "integrated as absolute coordinates (as YADE and the paper) and as displacements "
          "from the lattice sites (`--positions displacements`: no motion lost below the ulp "
          f"of x). Method: {fs.METHOD}. Rule: {fs.REGIME_RULE}.")
    sec.add(Figure(figs["theory_velocity_alpha"], CAPTIONS["theory_velocity_alpha"]),
            limit_rows(table))
    sec.add(Items(regime_words(table, runs, crossover) + switch_words(cross)))
    sec.add(Figure(figs["theory_pushed_pulled"], CAPTIONS["theory_pushed_pulled"]),
            crossover_rows(cross))
    sec.add(Figure(figs["theory_velocity_n"], CAPTIONS["theory_velocity_n"]))
    steps = None
    if (2.0, "absolute") in profiles:
        steps = fs.binade_steps(profiles[(2.0, "absolute")], vstars[2.0])
    sec.add(Items(finite_n_words(table) + eps_words(runs) + cutoff_words(table, steps)
                  + dt_words(table)))
    sec.add(Figure(figs["theory_local_speed"], CAPTIONS["theory_local_speed"]))

    paper = ctx.study("paper")
    c4 = rc.claim_front(paper.file).evaluate(ctx.out)
    c4 = rc.claim_front(paper.file, alpha_min=c4.values.get("C4.alpha_min")).evaluate(ctx.out)
    first = claim_front_limit(files["theory"]).evaluate(ctx.out)
    c4inf = claim_front_limit(files["theory"],
                              alpha_min=first.values.get("C4inf.alpha_min")).evaluate(ctx.out)
    n_cross = crossover_n(cross)
    regimes = claim_regimes(files["theory"], files["theory-crossover"], n_cross).evaluate(ctx.out)
    sec.claims["long_chain"] = [c4inf, regimes]
    sec.add(c4_side_by_side(c4, c4inf))
    sec.add(Items(c4_words(c4, c4inf, crossover, table) + limits_words(table)))
    sec.add(claims_rows([c4inf, regimes]))
    ac, ae, _ = crossover["low"]
    ctx.summary.append(
        f"Front velocity (section 7): pushed for α < {ac:.3f} ± {ae:.3f}, pulled (at the "
        f"linear speed v*) above; C4 in the long-chain limit **{c4inf.verdict}** "
        f"(minimum at α = {_f(c4inf.values.get('C4inf.alpha_min'), '.4g')}); regimes "
        f"**{regimes.verdict}**.")
    return sec


def crossover_n(cross):
    """The chain length of the low switch scanned at most alpha (the largest such n)."""
    low = cross[cross["switch"] == "low"] if len(cross) else cross
    if low.empty:
        return 0
    return int(low.sort_values(["alphas", "n"]).iloc[-1]["n"])


def front_coeff():
    import front_linear
    return front_linear.SPEED_COEFF
