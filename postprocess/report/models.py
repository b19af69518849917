"""Section 2 of the report: the capillary law, the rupture distance, re-forming bridges.

F(S) of every law against the exact Young-Laplace bridge, the outcomes under
each law and variant, and which conclusions survive a change of law (tests on
traced numbers, words by ROBUSTNESS_RULE). docs/report.md.
"""
import math
from dataclasses import dataclass

import matplotlib.pyplot as plt
import matplotlib.ticker
import numpy as np

import capillary
from model import parameters
from . import claims as rc
from .claims import Q, Test
from .document import Figure, Items, Section, Table

# the variants that are not a law of the registry (a law's colour is its record's)
VARIANT_COLORS = {"bagheri-ylr": "0.5", "lian": "tab:purple", "reform": "tab:brown",
                  "reform-2n": "tab:pink", "bagheri-2n": "tab:gray"}
LINESTYLES = {"bagheri-ylr": "--", "reform": "--", "lian": "-."}
MARKERS = {"bagheri": "o", "bagheri-ylr": "s", "reform": "^", "lian": "v", "young-laplace": "D"}
NM, NN = 1e9, 1e9
ROBUSTNESS_RULE = ("a conclusion is robust if its test passes under every law and variant; "
                   "not robust if it passes under some and fails under others; "
                   "it is not reproduced if it passes under none (the paper's law included)")


@dataclass
class Variant:
    """One model variant: rows `query` of a study's table."""
    key: str
    label: str
    study: str
    query: str
    file: str = ""


def closed_form_laws():
    """{name: label} of the registered closed-form laws (the models study's laws)."""
    return {entry.name: entry.label for entry in capillary.LAWS if not entry.tabulated}


def colour(key):
    """The colour of a law (its registry record) or of a variant; KeyError for neither."""
    if key in capillary.names():
        return capillary.law(key).colour
    return VARIANT_COLORS[key]


# --- F(S) curves -------------------------------------------------------------------------------

def paper_material():
    """(V m^3, R m, theta rad, gamma N/m) of the paper (parameters.ChainParams defaults)."""
    p = parameters.ChainParams()
    return p.volume, p.radius, math.radians(p.theta_deg), p.gamma


def rupture_distances():
    """{model: S_r (m)}: Willett 2000 eq. 15, Lian 1993, and the exact Young-Laplace fold."""
    import young_laplace
    V, R, th, _ = paper_material()
    return {"young-laplace": float(young_laplace.rupture_distance(V, R, th)),
            "willett": float(capillary.rupture_distance(V, R, th, "willett")),
            "lian": float(capillary.rupture_distance(V, R, th, "lian"))}


def force_curves(points=300):
    """Forces (N) of every law and of the exact solution on a gap grid (m).

    Returns {"S": grid 0..S_r(Willett), "exact_S": grid 0..S_r(exact), "exact": F_YL,
    law: F on S, f"{law}@exact": F on exact_S}.
    """
    import young_laplace
    V, R, th, g = paper_material()
    sr = rupture_distances()
    S = np.linspace(0.0, sr["willett"], points)
    Sx = np.linspace(0.0, sr["young-laplace"], points)
    out = {"S": S, "exact_S": Sx, "exact": young_laplace.force_curve(Sx, V, R, th, g)}
    for law in closed_form_laws():
        out[law] = capillary.force(S, law, V, R, th, g)
        out[f"{law}@exact"] = capillary.force(Sx, law, V, R, th, g)
    return out


def fig_forces(ctx, curves, sr):
    """F(S) of every law and the exact solution; right: relative error against it."""
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(13, 4.8))
    ax.plot(curves["exact_S"] * NM, curves["exact"] * NN, color=colour("young-laplace"),
            lw=4, alpha=0.45, label="exact Young–Laplace")
    for law, label in closed_form_laws().items():
        ax.plot(curves["S"] * NM, curves[law] * NN, color=colour(law), label=label)
        err = 100 * (curves[f"{law}@exact"] / curves["exact"] - 1)
        ax2.plot(curves["exact_S"] * NM, err, color=colour(law), label=label)
    for key, ls, name in (("young-laplace", "-", "exact"), ("willett", "--", "Willett"),
                          ("lian", ":", "Lian")):
        ax.axvline(sr[key] * NM, color="0.35", ls=ls, lw=1, label=f"$S_r$ {name}")
    ax.set_xlabel("gap S (nm)")
    ax.set_ylabel("capillary force F (nN)")
    ax.set_title("F(S), V = 1e-19 m³, R = 1 µm, θ = 27.5°")
    ax.legend(fontsize=10, ncol=2)
    ax2.axhline(0, color="k", lw=0.8)
    ax2.set_xlabel("gap S (nm), up to the exact rupture distance")
    ax2.set_ylabel("relative error against exact (%)")
    ax2.set_title("error of each closed form")
    ax2.set_yscale("symlog", linthresh=5)
    ax2.set_yticks([-100, -50, -10, -5, 0, 5, 10, 50, 100])
    ax2.yaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:g}"))
    ax2.legend(fontsize=10)
    fig.tight_layout()
    return ctx.save(fig, "models_force_curves")


def force_table(curves, sr):
    """Rows: law, F(0), F at the exact S_r, max and RMS |relative error| on [0, S_r exact]."""
    rows = []
    exact = curves["exact"]
    rows.append(["exact Young–Laplace", f"{exact[0] * NN:.1f}", f"{exact[-1] * NN:.1f}", "0",
                 "0", "0", "— (no bridge beyond its S_r)"])
    for law, label in closed_form_laws().items():
        f = curves[f"{law}@exact"]
        rel = np.abs(f / exact - 1)
        away = curves["exact_S"] <= 0.9 * sr["young-laplace"]
        rows.append([label, f"{f[0] * NN:.1f}", f"{f[-1] * NN:.1f}", f"{100 * rel.max():.1f}",
                     f"{100 * rel[away].max():.1f}", f"{100 * math.sqrt(np.mean(rel ** 2)):.1f}",
                     f"{curves[law][-1] * NN:.1f}"])
    return Table(["law", "F(0) (nN)", f"F at S = {sr['young-laplace'] * NM:.1f} nm (nN)",
                  "max |error| (%)", "max |error| for S ≤ 0.9 S_r (%)", "RMS |error| (%)",
                  f"F at Willett's S_r = {sr['willett'] * NM:.1f} nm (nN)"], rows,
                 "Closed forms against the exact solution, S from 0 to the exact rupture distance")


def rupture_table(sr):
    ex = sr["young-laplace"]
    rows = []
    for key, label in (("young-laplace", "exact (fold of the Young–Laplace branch)"),
                       ("willett", "Willett 2000, eq. 15 (SPEC §3, default)"),
                       ("lian", "Lian 1993")):
        rows.append([label, f"{sr[key]:.4e}", f"{100 * (sr[key] / ex - 1):+.2f}",
                     f"{sr[key] / ex:.4f}"])
    return Table(["rupture distance", "S_r (m)", "vs exact (%)",
                  "α (relative to this S_r) at which S0 = exact S_r"], rows,
                 "Rupture distances at the paper's parameters")


# --- outcomes under each variant -----------------------------------------------------------------

def variants(ctx):
    """The variants compared, each with its data file (running the studies if needed)."""
    data = {s: ctx.study(s) for s in ("models", "young-laplace", "rupture", "reform")}
    n = int(data["models"].df["n"].max())
    vs = [Variant(k, f"{label}", "models", f"capillary == '{k}'") for k, label in closed_form_laws().items()]
    vs += [Variant("young-laplace", "exact Young–Laplace (exact S_r)", "young-laplace",
                   "capillary == 'young-laplace'"),
           Variant("bagheri-ylr", "Bagheri with the exact S_r", "young-laplace",
                   "capillary == 'bagheri'"),
           Variant("lian", "Bagheri, Lian's S_r", "rupture", "rupture == 'lian'"),
           Variant("reform", f"Bagheri, bridges re-form (n = {n})", "reform",
                   f"reform_bridges == True and n == {n}")]
    for v in vs:
        v.file = data[v.study].file
    return vs, n


def variant_rows(ctx, v):
    return ctx.read_data(v.file).query(v.query, engine="python").sort_values("alpha")


def fig_outcomes(ctx, vs, stem, title, eps=rc.FRONT_EPS_DEFAULT):
    """Broken fraction, first fragment length and front velocity against alpha per variant."""
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    col = f"front_velocity_eps_{eps}"
    for v in vs:
        d = variant_rows(ctx, v)
        kw = dict(color=colour(v.key), marker=MARKERS.get(v.key, "o"), ms=4,
                  label=v.label, ls=LINESTYLES.get(v.key, "-"),
                  lw=3.0 if v.key == "bagheri" else 1.4, alpha=0.6 if v.key == "bagheri" else 1)
        axes[0].plot(d["alpha"], d["broken_fraction"], **kw)
        axes[1].plot(d["alpha"], d["first_fragment_length"], **kw)
        axes[2].plot(d["alpha"], d[col], **kw)
    axes[0].set_ylabel("broken fraction")
    axes[1].set_ylabel("first fragment length $L_1$ (spheres)")
    axes[1].set_yscale("log")
    from matplotlib.ticker import FixedLocator, NullFormatter, ScalarFormatter
    axes[1].yaxis.set_major_locator(FixedLocator([2, 4, 8, 16, 32, 64, 128, 256]))
    axes[1].yaxis.set_major_formatter(ScalarFormatter())
    axes[1].yaxis.set_minor_formatter(NullFormatter())
    axes[2].set_ylabel(f"front velocity $L/t_{{n-1}}$ (m/s), ε = {eps}")
    for ax in axes:
        ax.set_xlabel(r"α = $S_r/S_0$ (each variant's own $S_r$)")
        ax.axvline(rc.PAPER_FRONT_MINIMUM, color="r", ls=":", lw=1)
    fig.suptitle(title, y=1.0)
    fig.tight_layout()
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 0.0),
               ncol=min(4, len(labels)), fontsize=10, frameon=False)
    return ctx.save(fig, stem)


# --- robustness of the conclusions -------------------------------------------------------------

def conclusions(v, n):
    """The paper's conclusions as tests on the numbers of one variant (chain length n)."""
    a, f, q = rc.PAPER_DIMER_ALPHA, v.file, v.query
    eps = rc.FRONT_EPS_DEFAULT
    col = f"front_velocity_eps_{eps}"
    p = f"R.{v.key}."
    lo = rc.PAPER_FRONT_MINIMUM - 0.02
    qs = [Q(p + "nondimer", f"runs with α ≤ {a} and first fragment ≠ 2", "", ".0f", file=f,
            column="first_fragment_length", agg="count",
            query=f"{q} and alpha_requested <= {a} and first_fragment_length != 2"),
          Q(p + "dimer_end", "smallest α without dimers", "", ".3g", file=f, column="alpha",
            agg="min", query=f"{q} and first_fragment_length != 2"),
          Q(p + "alpha_lo", "smallest α of the variant", "", ".3g", file=f, column="alpha",
            agg="min", query=q),
          Q(p + "r2", "R² of ln L1 against α (L1 ≤ (n − 1)/2)", "", ".3f", file=f,
            column="first_fragment_length", agg="expfit_r2", x="alpha",
            query=f"{q} and first_fragment_length <= 0.5 * (n - 1)"),
          Q(p + "rho", "Spearman ρ(α, broken fraction)", "", ".3f", file=f,
            column="broken_fraction", agg="spearman", x="alpha", query=q),
          Q(p + "vmin", "smallest front velocity (α ≤ 2)", "m/s", ".4g", file=f, column=col,
            agg="min", query=f"{q} and alpha_requested <= 2"),
          Q(p + "alpha_min", "α of the smallest front velocity (α ≤ 2)", "", ".3g", file=f,
            column=col, agg="argmin",
            query=f"{q} and alpha_requested <= 2", **{"return": "alpha"}),
          Q(p + "offset", f"|α_min − {rc.PAPER_FRONT_MINIMUM}|", "", ".3g", derived="absdiff",
            of=[p + "alpha_min"], const=rc.PAPER_FRONT_MINIMUM),
          Q(p + "v_low", f"largest front velocity for α ≤ {lo:.2f}", "m/s", ".4g", file=f,
            column=col, agg="max", query=f"{q} and alpha_requested <= {lo:.2f}"),
          Q(p + "rise", "that / the smallest", "", ".3g", derived="ratio",
            of=[p + "v_low", p + "vmin"])]
    tests = [Test(f"dimers for α ≤ {a}", p + "nondimer", "==", 0),
             Test("L1 grows nearly exponentially (R² ≥ 0.95)", p + "r2", ">=", 0.95),
             Test("broken fraction falls (ρ ≤ −0.9)", p + "rho", "<=", -0.9),
             Test(f"front velocity minimum within 0.03 of {rc.PAPER_FRONT_MINIMUM}",
                  p + "offset", "<=", 0.03),
             Test("front velocity rises sharply below (ratio ≥ 1.2)", p + "rise", ">=", 1.2)]
    return rc.Claim(f"R.{v.key}", f"{v.label}, n = {n}", qs, tests)


def robustness(ctx, vs, n):
    """The conclusions evaluated for every variant: [Claim] (one per variant)."""
    return [conclusions(v, n).evaluate(ctx.out) for v in vs]


CONCLUSION_NUMBER = ("nondimer", "r2", "rho", "offset", "rise")
CONCLUSION_SHOW = ("dimer_end", "r2", "rho", "alpha_min", "rise")


def robustness_table(results, vs):
    """Rows: conclusions; columns: variants; cell: ✓/✗ and the number tested."""
    header = ["conclusion (test)"] + [v.label for v in vs]
    rows = []
    for k, show in enumerate(CONCLUSION_SHOW):
        name = results[0].tests[k].text
        row = [name]
        for r, v in zip(results, vs):
            t = r.tests[k]
            qv = r.quantity(f"R.{v.key}.{show}")
            extra = {"dimer_end": "dimers end at α = ", "alpha_min": "α_min = "}.get(show, "")
            text = f"{extra}{qv.text()}"
            if show == "dimer_end" and qv.value is not None and r.values.get(
                    f"R.{v.key}.alpha_lo") == qv.value:
                text = "no dimers at any α"
            row.append("n/a" if t.passed is None else f"{t.mark()} {text}")
        rows.append(row)
    return Table(header, rows, "The paper's conclusions under each law and variant "
                 "(✓ test passes, ✗ fails; the number shown is the one tested or, for the "
                 "dimers and the minimum, where they lie)")


def _num_range(results, vs, show):
    vals = [(r.quantity(f"R.{v.key}.{show}").value, v.label) for r, v in zip(results, vs)]
    vals = [(x, lab) for x, lab in vals if x is not None and math.isfinite(x)]
    if not vals:
        return None
    return min(vals), max(vals)


FAIL_TEXT = {"nondimer": "{:.0f} runs at α ≤ 1.15 without dimers", "r2": "R² = {:.3f}",
             "rho": "ρ = {:.3f}", "offset": "α_min {:.3g} away", "rise": "ratio {:.3g}"}


def _fail_text(r, v, k):
    """The tested number of conclusion k for variant v, in words ('no number' if n/a)."""
    key = CONCLUSION_NUMBER[k]
    x = r.values.get(f"R.{v.key}.{key}")
    if x is None or not math.isfinite(x):
        return "no number: " + {"r2": "no run with L1 ≤ (n − 1)/2 to fit",
                                "rho": "broken fraction constant"}.get(key, "n/a")
    return FAIL_TEXT[key].format(x)


def robustness_words(results, vs):
    """Sentences generated from the tests by ROBUSTNESS_RULE (one per conclusion)."""
    words = []
    for k, show in enumerate(CONCLUSION_SHOW):
        name = results[0].tests[k].text
        ok = [v.label for r, v in zip(results, vs) if r.tests[k].passed]
        bad = [f"{v.label} ({_fail_text(r, v, k)})"
               for r, v in zip(results, vs) if not r.tests[k].passed]
        if not bad:
            s = f"**Robust**: “{name}” holds under all {len(vs)} laws and variants."
        elif not ok:
            s = (f"**Not reproduced**: “{name}” holds under none of the {len(vs)} laws and "
                 "variants, the paper's own law included.")
        elif len(ok) >= len(bad):
            s = (f"**Not robust**: “{name}” holds under {len(ok)} of {len(vs)} laws and "
                 f"variants, all but {', '.join(bad)}.")
        else:
            s = (f"**Not robust**: “{name}” holds only under {', '.join(ok)}; it fails under "
                 f"the other {len(bad)}: {', '.join(bad)}.")
        use = [(r, v) for r, v in zip(results, vs)
               if show != "dimer_end" or r.values.get(f"R.{v.key}.dimer_end")
               != r.values.get(f"R.{v.key}.alpha_lo")]
        rng = _num_range([r for r, _ in use], [v for _, v in use], show)
        if rng and show in ("dimer_end", "alpha_min"):
            (lo, llo), (hi, lhi) = rng
            what = "the dimer regime ends" if show == "dimer_end" else "the minimum lies"
            s += f" Across the variants {what} between α = {lo:.3g} ({llo}) and {hi:.3g} ({lhi})"
            none = [v.label for r, v in zip(results, vs) if (r, v) not in use]
            s += f"; {', '.join(none)}: no dimers at any α." if none else "."
        words.append(s)
    return words


def cascade_summary(ctx, results, vs):
    """Which conclusions hold across the variants that have a cascade at all."""
    dead = [v for v in vs if int(variant_rows(ctx, v)["n_broken"].max()) <= 1]
    live = [(r, v) for r, v in zip(results, vs) if v not in dead]
    names = [t.text for t in results[0].tests]
    robust = [names[k] for k in range(len(names)) if all(r.tests[k].passed for r, _ in live)]
    never = [names[k] for k in range(len(names)) if not any(r.tests[k].passed for r, _ in live)]
    mixed = [x for x in names if x not in robust and x not in never]
    head = ""
    if dead:
        failed_all = all(not t.passed for r, v in zip(results, vs) if v in dead for t in r.tests)
        head = (f"Under {', '.join(v.label for v in dead)} no bridge but the cut one breaks at "
                "any α: there is no cascade"
                + (" and every test fails. " if failed_all else ". "))
    q = lambda xs: ", ".join(f"“{x}”" for x in xs) or "none"  # noqa: E731
    among = f"Across the other {len(live)} variants" if dead else f"Across all {len(live)} variants"
    return (f"**In short.** {head}{among} the robust conclusions "
            f"are {q(robust)}; law-dependent: {q(mixed)}; failing its test under every law: "
            f"{q(never)} (a statistic outside its threshold at one n, not a refutation). "
            "(At one n the exponential test only sees L1 ≤ (n − 1)/2, a few plateaus of the "
            "step-like growth; claim C2 in section 1 tests it on all n.)")


def velocity_spread(results, vs):
    """Sentence on how much the front velocity itself depends on the law."""
    rng = _num_range(results, vs, "vmin")
    hi = _num_range(results, vs, "v_low")
    if not rng or not hi:
        return ""
    (a, la), (b, lb) = rng
    (c, lc), (d, ld) = hi
    return (f"The front velocities themselves depend on the law: the minimum ranges from "
            f"{a:.3g} m/s ({la}) to {b:.3g} m/s ({lb}), the value at small α from {c:.3g} m/s "
            f"({lc}) to {d:.3g} m/s ({ld}).")


# --- the section ---------------------------------------------------------------------------------

def build(ctx):
    """Section 2; the robustness results go to claims.json as "robustness"."""
    sec = Section("models", "2. Capillary model comparison")
    sr = rupture_distances()
    curves = force_curves()
    sec.p("All laws at the paper's parameters (V = 1e-19 m³, R = 1 µm, θ = 27.5°, "
          "γ = 0.0728 N/m, so V/R³ = 0.1, the edge of the Bagheri fit's domain). The exact "
          "force is the stable Young–Laplace bridge (contact-laws/young_laplace.py: gorge "
          "force of the exact meniscus); its rupture distance is the fold of the solution "
          "branch, beyond which no bridge exists.")
    sec.add(Figure(fig_forces(ctx, curves, sr),
                   "Left: capillary force against gap for the four closed forms and the exact "
                   "solution, vertical lines at the three rupture distances. Right: relative "
                   "error of each closed form against the exact force (symmetric-log scale, "
                   "linear within ±5 %)."),
            force_table(curves, sr), rupture_table(sr))
    exact = sr["young-laplace"]
    sec.p(f"The exact rupture distance is {exact:.4e} m; Willett's formula (the default) "
          f"gives {sr['willett']:.4e} m ({100 * (sr['willett'] / exact - 1):+.2f} %) and "
          f"Lian's {sr['lian']:.4e} m ({100 * (sr['lian'] / exact - 1):+.2f} %). With "
          f"Willett's S_r, a chain at α < {sr['willett'] / exact:.4f} would start with bridges "
          "longer than any exact bridge; the paper's smallest α = 1.01 is "
          + ("just clear of that. " if 1.01 > sr["willett"] / exact else "NOT clear of that. ")
          + "Between the exact and Willett's S_r the closed forms still give a force although "
          "no bridge exists.")
    vs, n = variants(ctx)
    laws = [v for v in vs if v.study in ("models", "young-laplace")]
    other = [v for v in vs if v.key in ("bagheri", "lian", "reform")]
    sec.add(Figure(fig_outcomes(ctx, laws, "models_outcomes_laws",
                                f"Outcomes under each capillary law, n = {n} (Willett's S_r "
                                "unless said otherwise)"),
                   "Broken fraction, first fragment length and front velocity (ε = 1e-16, "
                   "two-sided criterion) against α for each capillary law. 'Exact "
                   "Young–Laplace' uses the exact force table and the exact rupture distance; "
                   "'Bagheri with the exact S_r' is the paper's law with the same rupture "
                   "distance, so the two isolate the force law. Red dotted: α = 1.12."),
            Figure(fig_outcomes(ctx, other, "models_outcomes_rupture_reform",
                                f"Rupture distance and re-forming bridges, n = {n}"),
                   "The paper's law with Willett's (default) or Lian's rupture distance, and "
                   "with bridges re-forming when two spheres touch again (off by default)."))
    results = robustness(ctx, vs, n)
    sec.claims["robustness"] = results
    sec.p("**Which conclusions survive a change of law.** Each conclusion of the paper is "
          f"tested at n = {n} for every law and variant with the same thresholds as in "
          f"section 1 (n-independence cannot be tested at one n). Rule: {ROBUSTNESS_RULE}. "
          "The sentences below are generated from the table by that rule.")
    sec.add(robustness_table(results, vs), Items(robustness_words(results, vs)))
    short = cascade_summary(ctx, results, vs)
    sec.p(short)
    ctx.summary.append("Capillary law (section 2): " + short.replace("**In short.** ", ""))
    spread = velocity_spread(results, vs)
    if spread:
        sec.p(spread)
    sec.p(reform_words(ctx))
    return sec


def reform_words(ctx):
    """What re-forming bridges changes, in numbers from the reform study."""
    df = ctx.study("reform").df
    on = df[df["reform_bridges"].astype(str) == "True"]
    off = df[df["reform_bridges"].astype(str) == "False"]
    j = on.merge(off, on=["n", "alpha_requested"], suffixes=("_on", "_off"))
    if j.empty:
        return "No reform study rows."
    changed = j[j["fragment_lengths_on"] != j["fragment_lengths_off"]]
    col = f"front_velocity_eps_{rc.FRONT_EPS_DEFAULT}"
    dv = (j[f"{col}_on"] - j[f"{col}_off"]).abs().max()
    reformed = int(on["n_reformed"].sum())
    alphas = ", ".join(f"{a:g}" for a in sorted(changed["alpha_requested"].unique()))
    fewer = bool((changed["n_broken_on"] <= changed["n_broken_off"]).all())
    longer = bool((changed["first_fragment_length_on"]
                   >= changed["first_fragment_length_off"]).all())
    how = ("; where they differ, re-forming only merges fragments: "
           + ("never more broken bridges" if fewer else "but some runs have MORE broken bridges")
           + (", never a shorter first fragment" if longer else ", some a shorter first fragment")
           if len(changed) else "")
    ns = ", ".join(map(str, sorted(j["n"].unique())))
    front = ("The front velocity is identical in every run: the front reaches bridge n − 1 "
             "before a re-formed bridge can act on it." if dv == 0 else
             f"The front velocity changes by at most {dv:.3g} m/s.")
    return (f"**Re-forming bridges** (reform study, n = {ns}): {reformed} bridges re-formed in "
            f"{int((on['n_reformed'] > 0).sum())} of {len(on)} runs; the final fragments differ "
            f"from the default in {len(changed)} of {len(j)} runs (α = {alphas or 'none'}){how}. "
            + front)
