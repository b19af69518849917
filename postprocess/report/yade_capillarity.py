"""Rows of section 4 (the chain on YADE's own laws): YADE's capillary law with this project's files.

The chain on Scholtes's Law2_ScGeom_CapillaryPhys_Capillarity (engine
yade-capillarity, capillary files written by contact-laws/capillary_files.py,
the suction that gives the paper's volume at S0: model/suction_chain.py)
against the paper's Bagheri/Willett chain (the fast engine) at the figure-1b
alphas: fragments, broken fraction, front velocity, the suction, where the
bridges break and their volumes then. An alpha at which the paper's bridge at
S0 needs a suction <= 0 is not run: the row gives the engine's refusal. A
figure draws the force and the volume against the gap of both laws at the
paper's volume. Every number of the text is a cell of data/yade-capillarity.csv
or a value of data/yade-capillarity-numbers.csv (with its source).
"""
import math

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

import capillary
import suction_bridge as sb
import young_laplace
from errors import ParameterError
from model import engines, parameters, rundir, suction_chain

from .claims import Q
from .document import Figure, Paragraph, Table
from .yade_laws import complete_runs, fmt, numbers_table

FULL = {"n": 32, "alphas": (1.15, 1.2, 1.25, 1.5, 2.0, 2.5, 3.0)}
TINY = {"n": 16, "alphas": (2.0, 3.0)}
EPS = "1e-16"
ENGINE, EXACT = "yade-capillarity", "fast"
SWEEP, SWEEP_EXACT = "report-yade-laws-capillarity", "report-yade-laws-capillarity-exact"
FILE, CURVES, NUMBERS = "yade-capillarity", "yade-capillarity-curves", "yade-capillarity-numbers"
FILES = (FILE, CURVES, NUMBERS)
NANO = 1e9
LITERALS = ("Law2_ScGeom_CapillaryPhys_Capillarity", "figure-1b", "M(r=1)", "M(r=10)",
            "V/R³ = 0.1", "θ = 27.5°", "section 4")


def grid(ctx):
    return TINY if ctx.tiny else FULL


def params_at(alpha, n):
    """The ChainParams of the yade-capillarity chain at alpha (what its sweep runs)."""
    p, _ = parameters.from_mapping({"alpha": repr(alpha), "n": str(n)}, engines.engine(ENGINE))
    return p


def refusal(alpha, n):
    """The engine's one-line refusal at alpha (its ParameterError), or None if it runs."""
    try:
        suction_chain.setup(params_at(alpha, n))
    except ParameterError as exc:
        return str(exc)
    return None


def _summary_row(run_dir):
    s = rundir.read_summary(run_dir)
    return s, {"run": run_dir.name, "fragment_lengths": " ".join(map(str, s["fragment_lengths"])),
               "n_fragments": s["n_fragments"], "first_fragment_length": s["first_fragment_length"],
               "broken_fraction": s["broken_fraction"], "n_broken": s["n_broken"],
               "front_eps": float(EPS),
               "front_velocity": s["front_velocity_by_eps"].get(EPS, math.nan),
               "front_velocity_linear": s["front_velocity_linear"], "ended_by": s["ended_by"],
               "S0_over_R": s["S0"] / s["params"]["radius"], "alpha": s["alpha"]}


def alpha_min():
    """The smallest alpha YADE's law can run the paper's default bridge at."""
    p = parameters.ChainParams()
    return suction_chain.min_alpha(p.volume, p.radius, math.radians(p.theta_deg), p.gamma,
                                   parameters.derive(p).S_r)


def table_rows(runs, exact, refused, n):
    """data/yade-capillarity.csv: per alpha a row of each chain ('yade-capillarity' and
    'bagheri-willett'); a refused alpha has status 'refused' and the reason; alpha_min:
    below it the paper's bridge at S0 needs a suction <= 0."""
    out = []
    a_min = alpha_min()
    for a in sorted(set(runs) | set(refused) | set(exact)):
        if a in runs:
            s, row = _summary_row(runs[a])
            y = s["yade_capillarity"]
            R = s["params"]["radius"]
            vols = [v for _, v in y["volumes_at_rupture"]]
            row.update({"status": "run", "reason": "", "suction_Pa": y["suction_Pa"],
                        "u_star": y["u_star"], "alpha_suction": y["alpha_suction"],
                        "S_r_suction_over_R": y["S_r_suction"] / R, "V0_m3": y["V0"],
                        "V_rupture_exact_m3": y["V_rupture"],
                        "V_rupture_yade_min_m3": min(vols) if vols else math.nan,
                        "V_rupture_yade_max_m3": max(vols) if vols else math.nan,
                        "V_rupture_over_V0": y["V_rupture"] / y["V0"]})
        else:
            row = {"run": "", "status": "refused" if a in refused else "missing",
                   "reason": refused.get(a, "no complete run")}
        out.append({"chain": ENGINE, "alpha_requested": a, "n": n, "alpha_min": a_min, **row})
        if a in exact:
            out.append({"chain": "bagheri-willett", "alpha_requested": a, "n": n, "status": "run",
                        "reason": "", "compared": int(a in runs), **_summary_row(exact[a])[1]})
    return pd.DataFrame(out)


def curves(alphas, n, points=400):
    """data/yade-capillarity-curves.csv: force (nN) and volume against S/R at the paper's
    volume: Bagheri (V fixed, to Willett's S_r), the exact volume-controlled Young-Laplace
    bridge, and YADE's law at the suction of each alpha it runs (its curve through V at
    S0: YADE's force exactly, the exact volume)."""
    p = parameters.ChainParams()
    R, V, th, g = p.radius, p.volume, math.radians(p.theta_deg), p.gamma
    S_w = capillary.rupture_distance(V, R, th, "willett")
    S = np.linspace(0.0, S_w, points)
    rows = [{"law": "bagheri", "alpha": math.nan, "S_over_R": s / R, "F_nN": f * NANO,
             "V_m3": V} for s, f in zip(S, capillary.force(S, "bagheri", V, R, th, g))]
    F_yl = young_laplace.force_curve(S, V, R, th, g)
    rows += [{"law": "young-laplace", "alpha": math.nan, "S_over_R": s / R, "F_nN": f * NANO,
              "V_m3": V} for s, f in zip(S, F_yl) if np.isfinite(f)]
    for a in alphas:
        if refusal(a, n) is not None:
            continue
        st = suction_chain.setup(params_at(a, n))
        gap, force = st.table
        keep = force > 0          # up to the stability limit (YADE's end node has F = 0)
        vol = sb.stable(1.0, th, st.u_star, np.minimum(gap[keep], st.S_r_suction) / R).V * R ** 3
        rows += [{"law": "yade-capillarity", "alpha": a, "S_over_R": x / R, "F_nN": f * NANO,
                  "V_m3": v} for x, f, v in zip(gap[keep], force[keep], vol)]
    return pd.DataFrame(rows)


def figure(ctx, cv, df):
    """Force and volume against the gap, both laws at the paper's volume."""
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11.2, 4.3))
    p = parameters.ChainParams()
    S_w = capillary.rupture_distance(p.volume, p.radius, math.radians(p.theta_deg), "willett")
    for law, color, label in (("bagheri", "k", "Bagheri 2024 (V fixed)"),
                              ("young-laplace", "0.55", "exact Young–Laplace (V fixed)")):
        c = cv[cv["law"] == law]
        ax.plot(c["S_over_R"], c["F_nN"], color=color, lw=1.6 if law == "bagheri" else 2.6,
                ls="-" if law == "bagheri" else ":", label=label)
        bx.plot(c["S_over_R"], c["V_m3"] * 1e19, color=color, lw=1.6, ls="-" if law ==
                "bagheri" else ":")
    colors = ("tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange")
    y = cv[cv["law"] == "yade-capillarity"]
    for color, (a, c) in zip(colors, y.groupby("alpha", sort=True)):
        row = df[(df["chain"] == ENGINE) & (df["alpha_requested"] == a)].iloc[0]
        lab = (f"YADE's law, suction {row['suction_Pa'] / 1e3:.3g} kPa (α = {a:g})")
        ax.plot(c["S_over_R"], c["F_nN"], color=color, lw=1.8, label=lab)
        end = c.iloc[-1]
        ax.plot([end["S_over_R"]] * 2, [end["F_nN"], 0.0], color=color, lw=1.0, ls=":")
        bx.plot(c["S_over_R"], c["V_m3"] * 1e19, color=color, lw=1.8)
        for axis, ycol, scale in ((ax, "F_nN", 1.0), (bx, "V_m3", 1e19)):
            first, last = c.iloc[(c["S_over_R"] - row["S0_over_R"]).abs().argmin()], c.iloc[-1]
            axis.plot([first["S_over_R"]], [first[ycol] * scale], "o", color=color, ms=5)
            axis.plot([last["S_over_R"]], [last[ycol] * scale], "x", color=color, ms=8, mew=2)
    for axis in (ax, bx):
        axis.axvline(S_w / p.radius, color="k", lw=0.8, ls="--")
        axis.set_xlabel("gap S / R")
        axis.set_xlim(0, 1.05 * S_w / p.radius)
    ax.set_ylabel("capillary force F (nN)")
    ax.set_ylim(bottom=0)
    ax.text(S_w / p.radius, 0.03 * ax.get_ylim()[1], "Willett's S_r ", rotation=90,
            va="bottom", ha="right", fontsize=9)
    bx.set_ylabel("bridge volume V (10⁻¹⁹ m³)")
    bx.set_ylim(bottom=0)
    ax.legend(fontsize=8.5, loc="upper right")
    bx.set_title("o: S0 of the chain (V = the paper's), x: where the bridge breaks",
                 fontsize=9.5)
    fig.tight_layout()
    return ctx.save(fig, "yade_capillarity_curves")


def quantities(file, curves_file):
    sel, ex = "chain == 'yade-capillarity' and status == 'run'", "chain == 'bagheri-willett'"
    return [
        Q("YC.runs", "chains on YADE's capillary law", "", ".0f", file=file, column="run",
          agg="count", query=sel),
        Q("YC.a_min", "the smallest alpha at which YADE's law holds the paper's bridge at S0",
          "", ".4g", file=file, column="alpha_min", agg="max",
          query="chain == 'yade-capillarity'"),
        Q("YC.refused", "alphas refused (no suction > 0 gives the paper's bridge at S0)", "",
          ".0f", file=file, column="alpha_requested", agg="count",
          query="chain == 'yade-capillarity' and status == 'refused'"),
        Q("YC.a_susp_min", "smallest S_r,suction / S0 of the chains run", "", ".3g", file=file,
          column="alpha_suction", agg="min", query=sel),
        Q("YC.a_susp_max", "largest S_r,suction / S0 of the chains run", "", ".3g", file=file,
          column="alpha_suction", agg="max", query=sel),
        Q("YC.vr_min", "smallest V at the limit / V (exact)", "", ".3g", file=file,
          column="V_rupture_over_V0", agg="min", query=sel),
        Q("YC.vr_max", "largest V at the limit / V (exact)", "", ".3g", file=file,
          column="V_rupture_over_V0", agg="max", query=sel),
        Q("YC.S_max", "largest stability limit S_r,suction / R of the chains run", "", ".4g",
          file=file, column="S_r_suction_over_R", agg="max", query=sel),
        Q("YC.bf_y", "largest broken fraction on YADE's law", "", ".3g", file=file,
          column="broken_fraction", agg="max", query=sel),
        Q("YC.bf_x_max", "largest broken fraction of the Bagheri/Willett chain at the alphas "
          "run on YADE's law", "", ".3g", file=file, column="broken_fraction", agg="max",
          query=f"{ex} and compared == 1"),
        Q("YC.F0_bag", "Bagheri's force at contact", "nN", ".4g", file=curves_file,
          column="F_nN", agg="max", query="law == 'bagheri'"),
        Q("YC.F0_yade", "largest force of YADE's law at contact among the chains run", "nN",
          ".4g", file=curves_file, column="F_nN", agg="max", query="law == 'yade-capillarity'"),
    ]


def dimers(df):
    """Every chain run on YADE's law ends in fragments of at most two spheres."""
    sel = df[(df["chain"] == ENGINE) & (df["status"] == "run")]
    return bool(len(sel)) and all(max(map(int, f.split())) <= 2 for f in sel["fragment_lengths"])


def comparison_table(df, alphas):
    def cell(chain, a, col, spec=None):
        sel = df[(df["chain"] == chain) & (df["alpha_requested"] == a)]
        if not len(sel) or sel.iloc[0]["status"] != "run":
            return "–" if chain != ENGINE or not len(sel) else "refused"
        v = sel.iloc[0][col]
        return str(v) if spec is None else fmt(float(v), spec)
    head = ["", *[f"α = {a:g}" for a in alphas]]
    rows = [["fragments, YADE's capillary law"] + [cell(ENGINE, a, "fragment_lengths")
                                                   for a in alphas],
            ["fragments, Bagheri/Willett"] + [cell("bagheri-willett", a, "fragment_lengths")
                                              for a in alphas],
            ["broken fraction, YADE's law"] + [cell(ENGINE, a, "broken_fraction", ".3g")
                                               for a in alphas],
            ["broken fraction, Bagheri/Willett"] + [cell("bagheri-willett", a, "broken_fraction",
                                                         ".3g") for a in alphas],
            [f"front velocity (m/s, ε = {EPS}), YADE's law"] + [
                cell(ENGINE, a, "front_velocity", ".4g") for a in alphas],
            [f"front velocity (m/s, ε = {EPS}), Bagheri/Willett"] + [
                cell("bagheri-willett", a, "front_velocity", ".4g") for a in alphas],
            ["suction (Pa) giving V at S0"] + [cell(ENGINE, a, "suction_Pa", ".4g")
                                               for a in alphas],
            ["where bridges break, S/S0 (YADE's law)"] + [cell(ENGINE, a, "alpha_suction", ".4g")
                                                          for a in alphas],
            ["volume there (exact), V/V0"] + [cell(ENGINE, a, "V_rupture_over_V0", ".3g")
                                              for a in alphas]]
    return Table(head, rows, "YADE's capillary law (this project's files, fixed suction) and "
                 "the paper's Bagheri/Willett chain: data/yade-capillarity.csv (refused: the "
                 "paper's bridge at S0 needs a suction ≤ 0)")


def blocks(ctx):
    """The blocks this part adds to section 4 (after YADE's other laws)."""
    g = grid(ctx)
    n, alphas = g["n"], g["alphas"]
    refused = {a: refusal(a, n) for a in alphas}
    refused = {a: why for a, why in refused.items() if why is not None}
    runnable = [a for a in alphas if a not in refused]
    out = []
    runs, exact, failed = {}, {}, []
    axes_all = {"alpha": [repr(a) for a in alphas], "n": [str(n)]}
    _, exact, bad = complete_runs(ctx, SWEEP_EXACT, EXACT, axes_all)
    failed += [f"Bagheri/Willett, α = {a:g}: {m}" for a, m in bad.items()]
    if runnable:
        axes = {"alpha": [repr(a) for a in runnable], "n": [str(n)]}
        _, runs, bad = complete_runs(ctx, SWEEP, ENGINE, axes, run=ctx.run_yade)
        failed += [f"YADE's capillary law, α = {a:g}: {m}" for a, m in bad.items()]
    df = table_rows(runs, exact, refused, n)
    file = ctx.write_data(FILE, df)
    cv = curves(runnable, n)
    curves_file = ctx.write_data(CURVES, cv)
    q = numbers_table(ctx, NUMBERS, quantities(file, curves_file))
    t = {k: v.text() for k, v in q.items()}
    out.append(Paragraph(
        "**YADE's own capillary law** (`Law2_ScGeom_CapillaryPhys_Capillarity`, Scholtès, on "
        "Hertz–Mindlin; engine yade-capillarity, `chain.py --contact yade-capillarity`) with "
        "capillary files M(r=1) … M(r=10) that this project writes from exact Young–Laplace "
        "bridges (`make yade-capillary-files THETA=…`). The law holds the suction, not the "
        "volume: each chain runs at the suction whose bridge at S0 = S_r/α has the paper's "
        "volume, and its bridges drain as they stretch and break at the stability limit at "
        "that suction. For the paper's bridge (V/R³ = 0.1, θ = 27.5°) that needs "
        f"α > {t['YC.a_min']}: below, the bridge at S0 has a Laplace pressure ≥ 0, which YADE's "
        f"law and files do not hold ({t['YC.refused']} of the figure-1b α are refused by the "
        "engine, with that reason)."))
    if failed:
        out.append(Paragraph("**Left out**: " + "; ".join(failed)))
    if not runs:
        out.append(Paragraph("**No complete run on YADE's capillary law**."))
        return out, q
    out.append(comparison_table(df, alphas))
    out.append(Figure(figure(ctx, cv, df), "Force and volume against the gap at the paper's "
                      "volume: Bagheri (black) and the exact Young–Laplace bridge (grey dots) "
                      "hold V; YADE's law holds the suction of each chain (colours), its force "
                      "as YADE interpolates its files, the volume it then has (exact). Dashed: "
                      "Willett's S_r."))
    out.append(Paragraph(
        f"Where the bridges break: at {t['YC.a_susp_min']} … {t['YC.a_susp_max']} S0 (at most "
        f"S = {t['YC.S_max']} R), far before Willett's S_r = α S0, so α on YADE's law means "
        "much less stretch: the chains behave like the paper's chains near α = 1"
        + (" and end in dimers" if dimers(df) else "")
        + f" (broken fraction up to {t['YC.bf_y']}, against at most {t['YC.bf_x_max']} "
        "for Bagheri/Willett at the same α). At the limit a bridge holds "
        f"{t['YC.vr_min']} … {t['YC.vr_max']} of its initial volume (the liquid goes back "
        "to the reservoir that sets the suction); YADE's last volumes before the rupture are "
        "in data/yade-capillarity.csv. Compressed, the bridges grow beyond the paper's "
        "volume; at contact YADE's force is up to "
        f"{t['YC.F0_yade']} (Bagheri: {t['YC.F0_bag']})."))
    ctx.summary.append(
        f"YADE's capillary law, section 4: {t['YC.runs']} figure-1b chains run, "
        f"{t['YC.refused']} refused (the paper's bridge needs a suction ≤ 0 there); its "
        f"bridges break at {t['YC.a_susp_min']} … {t['YC.a_susp_max']} S0"
        + (", so the chains end in dimers." if dimers(df) else "."))
    return out, q
