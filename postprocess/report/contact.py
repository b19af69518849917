"""Section 6 of the report: the restitution coefficient of the paper's A (SPEC.md section 5).

e(v) of the viscoelastic Hertz collision (contact-laws/hertz.py) for the
paper's A = 2.53e-9 s, against the A that gives the paper's e = 0.3 at 1 m/s.
"""
import matplotlib.pyplot as plt
import numpy as np

import hertz
from model import parameters
from .document import Figure, Paragraph, Section, Table

PAPER_E, PAPER_V = 0.3, 1.0         # the paper: e = 0.3 at 1 m/s for A = 2.53e-9 s
V_RANGE = (0.01, 20.0)              # m/s


def restitution_unclipped(A, v, rho, m_eff):
    """e(v) of the same collision without the min(0, ·) clip of hertz.contact_kernel: the
    force F = −ρ ξ^(3/2) − (3/2) A ρ √ξ ξ' may pull, and the collision ends when ξ returns
    to 0 (not when the clipped force does); same dimensionless form as hertz._collide."""
    import math
    a = A / hertz._time_unit(v, rho, m_eff)
    return float(-hertz.impact(lambda x, xd: -math.sqrt(x) * (x + 1.5 * a * xd),
                               lambda t, x, _xd: x if t > 1e-6 else 1.0)[1])


def restitution_curve(A, rho, m_eff, points=40):
    """(v in m/s, e) on a log grid over V_RANGE."""
    v = np.geomspace(*V_RANGE, points)
    return v, np.array([hertz.restitution(A, x, rho, m_eff) for x in v])


def numbers():
    """The contact numbers at the defaults: A, rho, m_eff, e(1 m/s), A for e = 0.3, v_ref."""
    p = parameters.ChainParams()
    d = parameters.derive(p)
    A = p.dissipation
    return {"A": A, "rho": d.rho, "m_eff": d.m_eff,
            "e_paper_A": float(hertz.restitution(A, PAPER_V, d.rho, d.m_eff)),
            "e_unclipped": restitution_unclipped(A, PAPER_V, d.rho, d.m_eff),
            "A_for_0.3": float(hertz.dissipative_constant(PAPER_E, PAPER_V, d.rho, d.m_eff)),
            "v_ref": d.v_ref, "e_v_ref": float(hertz.restitution(A, d.v_ref, d.rho, d.m_eff)),
            "t_c_1": float(hertz.contact_time(PAPER_V, d.rho, d.m_eff))}


def fig_restitution(ctx, num):
    fig, ax = plt.subplots(figsize=(8.5, 5))
    for A, label, color in ((num["A"], f"A = {num['A']:.3g} s (paper, used)", "tab:blue"),
                            (num["A_for_0.3"], f"A = {num['A_for_0.3']:.3g} s (e = 0.3 at 1 m/s)",
                             "tab:orange")):
        v, e = restitution_curve(A, num["rho"], num["m_eff"])
        ax.semilogx(v, e, color=color, label=label)
    ax.plot([PAPER_V], [PAPER_E], "r*", ms=14, label="paper: e = 0.3 at 1 m/s")
    ax.plot([PAPER_V], [num["e_paper_A"]], "o", color="tab:blue", ms=8,
            label=f"ours at 1 m/s: e = {num['e_paper_A']:.3f}")
    ax.axvline(num["v_ref"], color="0.4", ls=":",
               label=f"typical impact speed v_ref = {num['v_ref']:.3g} m/s")
    ax.set_xlabel("impact speed v (m/s)")
    ax.set_ylabel("coefficient of restitution e")
    ax.set_ylim(0, 1)
    ax.set_title("Viscoelastic Hertz contact, two spheres of m = 4.4e-15 kg (m_eff = m/2)")
    ax.legend(fontsize=10, loc="lower left")
    fig.tight_layout()
    return ctx.save(fig, "contact_restitution")


def build(ctx):
    sec = Section("contact", "6. Contact: the restitution coefficient of the paper's A")
    num = numbers()
    agree = abs(num["e_paper_A"] - PAPER_E) <= 0.01
    sec.p("SPEC §5: the paper states that A = 2.53e-9 s gives e = 0.3 at 1 m/s. With the Hertz "
          "constant ρ = 2E√R_eff/(3(1 − ν²)) (R_eff = R/2), the clipped Brilliantov force and "
          "m_eff = m/2 (contact-laws/hertz.py), integrating the collision "
          + ("confirms it." if agree else "gives another value; we keep the paper's A (SPEC) "
             "and report the difference."))
    sec.add(Figure(fig_restitution(ctx, num),
                   "e(v) for the paper's A (used in every run) and for the A that would give "
                   "e = 0.3 at 1 m/s; red star: the paper's statement; dotted: the impact speed "
                   "if one bridge's work became kinetic energy (derive().v_ref)."))
    sec.add(Table(["quantity", "value"], [
        ["A (paper, used)", f"{num['A']:.4g} s"],
        ["ρ (Hertz constant)", f"{num['rho']:.5g} N m^-3/2"],
        ["m_eff", f"{num['m_eff']:.4g} kg"],
        ["e(1 m/s) with the paper's A, clipped force (used)",
         f"{num['e_paper_A']:.3f} (paper: {PAPER_E})"],
        ["e(1 m/s) with the paper's A, unclipped force (may pull; ends when ξ = 0)",
         f"{num['e_unclipped']:.3f}"],
        ["A that gives e(1 m/s) = 0.3", f"{num['A_for_0.3']:.3g} s"],
        [f"e(v_ref = {num['v_ref']:.3g} m/s) with the paper's A", f"{num['e_v_ref']:.3f}"],
        ["elastic Hertz contact time at 1 m/s", f"{num['t_c_1']:.3g} s"]],
        "Restitution at the paper's parameters"))
    alt = alternatives(num)
    sec.add(Table(["convention", "ρ (N m^-3/2)", "m_eff (kg)", "e(1 m/s), A = 2.53e-9 s"],
                  [[k, f"{r:.4g}", f"{m:.3g}", f"{e:.3f}"] for k, r, m, e in alt],
                  "The same A under other conventions someone might have used"))
    closest = min(alt, key=lambda row: abs(row[3] - PAPER_E))
    ctx.summary.append(f"Contact (section 6): the paper's A = {num['A']:.3g} s gives "
                       f"e(1 m/s) = {num['e_paper_A']:.3f}, not {PAPER_E}; {PAPER_E} would need "
                       f"A = {num['A_for_0.3']:.3g} s.")
    sec.p(f"So the paper's A gives e = {num['e_paper_A']:.3f}, not {PAPER_E}, at 1 m/s under "
          f"the conventions of SPEC §5; {PAPER_E} would need A = {num['A_for_0.3']:.3g} s "
          f"({num['A_for_0.3'] / num['A']:.3g} times larger). None of the alternative "
          f"conventions in the table gives {PAPER_E} either (closest: {closest[0]}, "
          f"e = {closest[3]:.3f}). The model keeps A as published.")
    sec.add(*outcome_blocks(ctx, num))
    sec.claims["dissipation"] = [c for cs in ctx.facts["dissipation"].values() for c in cs]
    ctx.facts["contact"] = num
    return sec


def outcome_blocks(ctx, num):
    """Claims C1–C4 at n = 32 for the paper's A (study paper) and for the A of e = 0.3
    (sweep report-dissipation, the same α grid)."""
    from sweeps import grids
    from sweeps import studies

    from . import claims as rc
    paper = ctx.study("paper")
    n = rc.FRONT_N
    a03 = f"{num['A_for_0.3']:.3g}"
    alphas = studies.TINY_ALPHAS if ctx.tiny else grids.PAPER_ALPHAS
    other = ctx.sweep("report-dissipation", {"alpha": grids.expand(alphas), "n": [str(n)]},
                      {"dissipation": a03})
    mine = paper.df[paper.df["n"] == n]
    mine = mine[mine["alpha_requested"].round(9).isin(other.df["alpha_requested"].round(9))]
    files = {f"{num['A']:.3g} s (paper)": (ctx.write_data("paper_n32", mine), mine),
             f"{a03} s (e = 0.3)": (other.file, other.df)}
    sets = {}
    for label, (file, df) in files.items():
        stem = file.split("/")[-1][:-4]
        per = ctx.write_data(f"{stem}_per_alpha", rc.per_alpha_table(df))
        sets[label] = rc.check_claims(file, ctx.out, [n], per)
        for c in sets[label]:
            c.id = f"{c.id}[A={label.split()[0]}]"
    rows = []
    labels = list(sets)
    for k in range(4):
        cs = [sets[lab][k] for lab in labels]
        rows.append([cs[0].id.split("[")[0], *[f"**{c.verdict}**" for c in cs]])
    keys = (("C1.end_min", "first α without dimers"), ("C2.b", "b of L1 = a·exp(b α)"),
            ("C3.bf_last", "smallest broken fraction"), ("C4.vmin", "smallest front velocity"),
            ("C4.alpha_min", "α of the smallest front velocity"))
    for qid, what in keys:
        cid = int(qid[1]) - 1
        rows.append([f"{what} [{qid}]", *[sets[lab][cid].quantity(qid).text()
                                         for lab in labels]])
    ctx.facts["dissipation"] = sets
    return [Paragraph(f"**Outcomes at the A of e = 0.3.** The paper's claims C1–C4 at n = {n} on "
                      f"the same α grid, with the paper's A (rows of the study paper) and with "
                      f"A = {a03} s (sweep report-dissipation; data/report-dissipation.csv); the "
                      "claims and tests are those of section 1, evaluated on n = 32 only."),
            Table(["claim / number", *[f"A = {lab}" for lab in labels]], rows,
                  "Verdicts and key numbers at n = 32 under the two dissipation constants "
                  "(in claims.json as \"dissipation\")"),
            ]


def alternatives(num):
    """[(convention, rho, m_eff, e(1 m/s))] for the paper's A under other conventions."""
    p = parameters.ChainParams()
    d = parameters.derive(p)
    rho_R = 2 * p.young * np.sqrt(p.radius) / (3 * (1 - p.poisson ** 2))
    rows = [("SPEC §5: ρ with √R_eff, R_eff = R/2; m_eff = m/2", d.rho, d.m_eff),
            ("ρ with √R instead of √R_eff", rho_R, d.m_eff),
            ("m_eff = m (one sphere against a wall)", d.rho, d.mass),
            ("both", rho_R, d.mass),
            ("the paper's ρ = 2ER/(3(1 − ν²)) taken literally in SI", 
             2 * p.young * p.radius / (3 * (1 - p.poisson ** 2)), d.m_eff)]
    return [(k, r, m, float(hertz.restitution(num["A"], PAPER_V, r, m))) for k, r, m in rows]
