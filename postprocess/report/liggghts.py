"""Section 3c of the report: the chain on LIGGGHTS 3.8.0, next to the paper's model.

Real LIGGGHTS runs (yade-scripts/liggghts_chain.py, docs/liggghts.md): the
engines "liggghts" (cohesion washino/capillary/viscous) and "liggghts-easo"
(easo/capillary/viscous), `--end settled`, as the sweeps report-liggghts and
report-liggghts-easo; the paper's model on the fast engine as
report-liggghts-paper. Per alpha: ruptures and re-formations, the fragments
during the cascade (at the last rupture, reconstructed from events.csv with
run_history.bridge_states / intact_at), at the paper's stop and at the end,
and the front velocity. Every number of the text is a cell of data/liggghts.csv
(one row per run) or a value of data/liggghts-numbers.csv (with its source on
data/liggghts.csv).
"""
import math
import shutil
from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd

from model import fragments
from .. import run_history
from model import rundir

from .claims import Q
from .document import Figure, Items, Paragraph, Section, Table
from .native import intact_count
from .yade_laws import complete_runs, fmt, numbers_table

BINARY = "/usr/bin/liggghts"
FULL = {"n": 32, "alphas": (1.15, 1.2, 1.25, 1.5, 2.0, 2.5, 3.0)}
TINY = {"n": 12, "alphas": (1.5, 2.0)}
US = 1e6
REF_ALPHA = 1.5     # F0 and v* are quoted at this alpha
FILE, NUMBERS = "liggghts", "liggghts-numbers"
# (model, engine, sweep, fixed, label)
MODELS = (("washino", "liggghts", "report-liggghts", {"end": "settled"},
           "LIGGGHTS washino/capillary/viscous"),
          ("easo", "liggghts-easo", "report-liggghts-easo", {"end": "settled"},
           "LIGGGHTS easo/capillary/viscous"),
          ("paper", "fast", "report-liggghts-paper", {}, "paper's model (fast engine)"))
LABEL = {m: label for m, _, _, _, label in MODELS}
# numbers in the text that are not data: the version, references, formulas and the
# constants quoted from LIGGGHTS's documentation and source
LITERALS = ("LIGGGHTS 3.8.0", "3.8.0", "Bagheri 2024", "Rabinovich et al. 2005",
            "Soulié et al. 2006", "eq. A11", "r_eff = R/2", "θ_i·θ_j/2", "(θ_i + θ_j)/2",
            "0.05 (V_i + V_j)", "volBond1000 < 1e-14", "1e-17 m³", "7 digits", "δ^(1/4)",
            "ξ^(1/2)", "SPEC §6", "SPEC §7", "figure 1b", "S = 0", "F_c(0)",
            "Σ ½ V_i (1 − √(1 − R_j²/(R_i + R_j)²))")
# columns the numbers' sources use, present even when a model has no run
COLUMNS = ("model", "alpha_requested", "run", "n_ruptures", "n_bridges_broken", "n_reformed",
           "n_fragments", "t_end_us", "F0_N", "S_r_m", "same_cascade_as_paper",
           "front_excess_over_paper_pct", "restitution", "restitution_matched_at_m_s",
           "surface_liquid_content", "bridge_volume_rel_error", "events_agree_with_summary",
           "t0_max_interior_net_force_N", "rupture_sequence_velocity", "front_velocity_linear",
           "contact_angle_entered_deg", "contact_angle_effective_deg",
           "contact_angle_if_entered_as_is_deg", "theta_deg", "bridge_over_sphere_liquid",
           "lb_volume_fraction", "young", "volume")


def grid(ctx):
    return TINY if ctx.tiny else FULL


def available():
    return Path(BINARY).is_file() or shutil.which("liggghts") is not None


def lengths(x):
    return " ".join(map(str, x)) if x else ""


def history(run_dir, n, t_last):
    """(fragments during the cascade: at the last rupture, or just after the cut when no
    bridge broke, from events.csv; rupture events, bridges that broke, re-form events)."""
    ev = rundir.read_events(run_dir)
    rup = ev[ev["kind"] == "rupture"]
    states = run_history.bridge_states(ev, n)
    at = lengths(fragments.fragment_lengths(
        run_history.intact_at(states, t_last if len(rup) else 0.0)))
    return at, len(rup), int(rup["bridge"].nunique()), int((ev["kind"] == "reform").sum())


def run_row(model, engine, run_dir):
    """One row of data/liggghts.csv (without the comparison with the paper's model)."""
    s = rundir.read_summary(run_dir)
    p = s["params"]
    n = s["n"]
    ev = rundir.read_events(run_dir)
    rup = ev[ev["kind"] == "rupture"]
    t_last = float(rup["t_s"].max()) if len(rup) else math.nan
    during, n_rup, n_br, n_ref = history(run_dir, n, t_last)
    lg = s.get("liggghts", {})
    pe = s.get("paper_end") or {}
    theta = math.radians(p["theta_deg"])
    row = {"model": model, "label": LABEL[model], "engine": engine, "run": Path(run_dir).name,
           "n": n, "alpha_requested": p["alpha"], "alpha": s["alpha"],
           "capillary_applied": s.get("capillary", p["capillary"]), "rupture": p["rupture"],
           "end_rule": s.get("end_rule", p.get("end")), "ended_by": s["ended_by"],
           "young": p["young"], "volume": p["volume"], "theta_deg": p["theta_deg"],
           "radius": p["radius"], "S_r_m": s["S_r"], "F0_N": s["F0"],
           "n_ruptures": n_rup, "n_bridges_broken": n_br, "n_reformed": s["n_reformed"],
           "n_reform_events": n_ref, "t_last_rupture_us": t_last * US,
           "fragments_during_cascade": during, "n_fragments_during_cascade": len(during.split()),
           "fragments_at_paper_end": lengths(pe.get("fragment_lengths")),
           "t_paper_end_us": pe["t"] * US if "t" in pe else math.nan,
           "fragment_lengths": lengths(s["fragment_lengths"]), "n_fragments": s["n_fragments"],
           "t_end_us": s["t_end"] * US,
           "front_velocity_1e-16": s["front_velocity_by_eps"].get("1e-16", math.nan),
           "front_velocity_0.01": s["front_velocity_by_eps"].get("0.01", math.nan),
           "front_velocity_linear": s.get("front_velocity_linear", math.nan),
           "front_eps": " ".join(f"{e:g}" for e in p["front_eps"])}
    if lg:
        t0 = lg.get("t0_check", {})
        vi = lg["surface_liquid_content"] * 4 / 3 * math.pi * p["radius"] ** 3
        agree = (n_rup == lg.get("n_ruptures_total") and n_ref == s["n_reformed"]
                 and (during if n_rup else "")
                 == lengths(lg.get("fragment_lengths_at_last_rupture")))
        row.update({
            "rupture_sequence_velocity": lg.get("rupture_sequence_velocity") or math.nan,
            "restitution": lg["restitution"],
            "restitution_matched_at_m_s": lg["restitution_matched_at_m_s"],
            "contact_angle_entered_deg": lg["contact_angle_entered_deg"],
            "contact_angle_effective_deg": lg["contact_angle_effective_deg"],
            "contact_angle_if_entered_as_is_deg": math.degrees(theta * theta / 2),
            "surface_liquid_content": lg["surface_liquid_content"],
            "lb_volume_fraction": lg.get("lb_volume_fraction", math.nan),
            "bridge_volume_m3": lg["bridge_volume_m3"],
            "bridge_volume_rel_error": abs(lg["bridge_volume_m3"] / p["volume"] - 1),
            "bridge_over_sphere_liquid": lg["bridge_volume_m3"] / vi,
            "t0_max_interior_net_force_N": t0.get("max_abs_interior_net_force_N", math.nan),
            "events_agree_with_summary": int(agree)})
    return row


def table_rows(runs):
    """data/liggghts.csv as a DataFrame from {model: {alpha: run directory}}."""
    paper = {a: run_row("paper", "fast", d) for a, d in runs.get("paper", {}).items()}
    rows = []
    for model, engine, _, _, _ in MODELS:
        for a, d in sorted(runs.get(model, {}).items()):
            r = paper[a] if model == "paper" else run_row(model, engine, d)
            ref = paper.get(a)
            if ref is not None:
                dv = 100 * (r["front_velocity_1e-16"] / ref["front_velocity_1e-16"] - 1)
                r.update({"same_cascade_as_paper": int(r["fragments_during_cascade"]
                                                       == ref["fragments_during_cascade"]),
                          "front_excess_over_paper_pct": dv,
                          "paper_S_r_m": ref["S_r_m"], "paper_F0_N": ref["F0_N"]})
            rows.append(r)
    df = pd.DataFrame(rows)
    for col in COLUMNS:
        if col not in df:
            df[col] = math.nan
    if len(df):
        order = {m: k for k, (m, *_) in enumerate(MODELS)}
        df = df.sort_values(["alpha_requested", "model"], key=lambda c: c.map(order)
                            if c.name == "model" else c, kind="stable").reset_index(drop=True)
    return df


def quantities(file, ref_alpha):
    """The numbers of the text, with their sources on data/liggghts.csv; F0 and v* at
    alpha = ref_alpha."""
    lig = "model != 'paper'"
    at = f"alpha_requested == {ref_alpha!r}"
    out = []
    for m in ("washino", "easo", "paper"):
        sel = f"model == '{m}'"
        out += [Q(f"LG.{m}.runs", f"{m}: chains", "", ".0f", file=file, column="run",
                  agg="count", query=sel),
                Q(f"LG.{m}.broke", f"{m}: chains with ruptures", "", ".0f", file=file,
                  column="run", agg="count", query=f"{sel} and n_ruptures > 0"),
                Q(f"LG.{m}.F0", f"{m}: F0 at α = {ref_alpha:g}", "N", ".4g", file=file,
                  column="F0_N", agg="max", query=f"{sel} and {at}"),
                Q(f"LG.{m}.S_r", f"{m}: rupture distance", "m", ".4g", file=file,
                  column="S_r_m", agg="max", query=sel)]
        if m == "paper":
            continue
        out += [Q(f"LG.{m}.same", f"{m}: chains whose fragments at the last rupture are the "
                  "paper's", "", ".0f", file=file, column="run", agg="count",
                  query=f"{sel} and same_cascade_as_paper == 1"),
                Q(f"LG.{m}.twice", f"{m}: chains in which a bridge broke twice or more", "",
                  ".0f", file=file, column="run", agg="count",
                  query=f"{sel} and n_ruptures > n_bridges_broken"),
                Q(f"LG.{m}.dv_min", f"{m}: smallest front velocity excess over the paper's "
                  "model", "%", "+.2g", file=file, column="front_excess_over_paper_pct",
                  agg="min", query=sel),
                Q(f"LG.{m}.dv_max", f"{m}: largest front velocity excess over the paper's "
                  "model", "%", "+.2g", file=file, column="front_excess_over_paper_pct",
                  agg="max", query=sel),
                Q(f"LG.{m}.e", f"{m}: restitution of LIGGGHTS's Hertz contact", "", ".4f",
                  file=file, column="restitution", agg="max", query=sel),
                Q(f"LG.{m}.v", f"{m}: the speed it is matched at", "m/s", ".4g", file=file,
                  column="restitution_matched_at_m_s", agg="max", query=sel),
                Q(f"LG.{m}.content", f"{m}: surfaceLiquidContentInitial entered (a fraction)",
                  "", ".7g", file=file, column="surface_liquid_content", agg="max", query=sel),
                Q(f"LG.{m}.dV", f"{m}: largest relative error of the bridge volume", "",
                  ".1g", file=file, column="bridge_volume_rel_error", agg="max", query=sel)]
    out += [Q("LG.lig.runs", "LIGGGHTS chains", "", ".0f", file=file, column="run",
              agg="count", query=lig),
            Q("LG.lig.broke", "LIGGGHTS chains with ruptures", "", ".0f", file=file,
              column="run", agg="count", query=f"{lig} and n_ruptures > 0"),
            Q("LG.lig.whole", "LIGGGHTS chains with ruptures that end in at most two fragments",
              "", ".0f", file=file, column="run", agg="count",
              query=f"{lig} and n_ruptures > 0 and n_fragments <= 2"),
            Q("LG.lig.healed", "LIGGGHTS chains in which every rupture was followed by a "
              "re-formation", "", ".0f", file=file, column="run", agg="count",
              query=f"{lig} and n_ruptures > 0 and n_reformed == n_ruptures"),
            Q("LG.lig.t_end_min", "earliest end of a LIGGGHTS chain with ruptures", "µs", ".3g",
              file=file, column="t_end_us", agg="min", query=f"{lig} and n_ruptures > 0"),
            Q("LG.lig.t_end_max", "latest end of a LIGGGHTS chain with ruptures", "µs", ".3g",
              file=file, column="t_end_us", agg="max", query=f"{lig} and n_ruptures > 0"),
            Q("LG.lig.agree", "LIGGGHTS chains whose events.csv reconstruction agrees with the "
              "summary (ruptures, re-formations, fragments at the last rupture)", "", ".0f",
              file=file, column="run", agg="count",
              query=f"{lig} and events_agree_with_summary == 1"),
            Q("LG.lig.f_t0", "largest net force on an interior sphere at t = 0", "N", ".2g",
              file=file, column="t0_max_interior_net_force_N", agg="max", query=lig),
            Q("LG.lig.seq_min", "slowest rupture sequence", "m/s", ".3g", file=file,
              column="rupture_sequence_velocity", agg="min", query=lig),
            Q("LG.lig.seq_max", "fastest rupture sequence", "m/s", ".3g", file=file,
              column="rupture_sequence_velocity", agg="max", query=lig),
            Q("LG.washino.vstar", f"v* of washino's law at α = {ref_alpha:g}", "m/s", ".3g",
              file=file, column="front_velocity_linear", agg="max",
              query=f"model == 'washino' and {at}"),
            Q("LG.angle_entered", "contactAngle entered", "°", ".5g", file=file,
              column="contact_angle_entered_deg", agg="max", query=lig),
            Q("LG.angle_effective", "the angle LIGGGHTS uses", "°", ".4g", file=file,
              column="contact_angle_effective_deg", agg="max", query=lig),
            Q("LG.angle_as_is", "the angle LIGGGHTS would use with θ entered as it is", "°",
              ".2g", file=file, column="contact_angle_if_entered_as_is_deg", agg="max",
              query=lig),
            Q("LG.theta", "contact angle θ", "°", ".4g", file=file, column="theta_deg",
              agg="max", query=lig),
            Q("LG.easo_ratio", "easo: bridge volume / liquid of one sphere", "", ".3f", file=file,
              column="bridge_over_sphere_liquid", agg="max", query="model == 'easo'"),
            Q("LG.lbvf", "washino: lbVolumeFraction", "", ".4g", file=file,
              column="lb_volume_fraction", agg="max", query="model == 'washino'"),
            Q("LG.young", "E", "Pa", ".2g", file=file, column="young", agg="max", query=lig),
            Q("LG.volume", "bridge volume V", "m³", ".2g", file=file, column="volume",
              agg="max", query=lig)]
    return out


def comparison_table(df):
    rows = []
    for _, r in df.iterrows():
        lig = r["model"] != "paper"
        during = r["fragments_during_cascade"] + ("" if r["n_ruptures"] else " (cut only)")
        pe = r["fragments_at_paper_end"] if isinstance(r["fragments_at_paper_end"], str) else ""
        rows.append([
            f"{r['alpha_requested']:g}", r["label"],
            f"{r['n_ruptures']:.0f} ({r['n_bridges_broken']:.0f})",
            f"{r['n_reformed']:.0f} / {r['n_reform_events']:.0f}" if lig else "–",
            fmt(r["t_last_rupture_us"], ".4g"), during,
            f"{'same' if pe == r['fragments_during_cascade'] else pe} "
            f"({fmt(r['t_paper_end_us'], '.3g')})",
            f"{r['fragment_lengths']} ({fmt(r['t_end_us'], '.3g')}, {r['ended_by']})",
            f"{fmt(r['front_velocity_1e-16'], '.3g')} / {fmt(r['front_velocity_0.01'], '.3g')}",
            fmt(r.get("rupture_sequence_velocity", math.nan), ".3g") if lig else "–"])
    return Table(["α", "model", "ruptures (bridges that broke)", "re-formed: summary / events",
                  "last rupture (µs)", "fragments during the cascade: at the last rupture (from events.csv)",
                  "at the paper's stop (µs)", "at the end (µs, how)",
                  "front velocity ε = 1e-16 / 1e-2 (m/s)", "rupture sequence (m/s)"], rows,
                 "LIGGGHTS 3.8.0 next to the paper's model (data/liggghts.csv; α relative to "
                 "each model's own rupture distance)")


def fig_intact(ctx, runs, n, alphas):
    """Intact bridges against time, both LIGGGHTS models and the paper's model."""
    want = [a for a in alphas if all(a in runs.get(m, {}) for m, *_ in MODELS)][:2]
    if not want:
        return None
    fig, axes = plt.subplots(1, len(want), figsize=(5.6 * len(want), 4.2), squeeze=False)
    for ax, a in zip(axes[0], want):
        for (m, *_), color, ls in zip(MODELS, ("tab:red", "tab:blue", "k"), ("-", "-", "--")):
            t, c = intact_count(runs[m][a], n)
            ax.step(t * US, c, where="post", color=color, ls=ls, label=LABEL[m])
        ax.set_xlabel("time t (µs)")
        ax.set_ylabel("bridges")
        ax.set_title(f"n = {n}, α = {a:g}")
        ax.set_ylim(bottom=0)
    axes[0][0].legend(fontsize=9.5, loc="lower right")
    fig.tight_layout()
    return ctx.save(fig, "liggghts_bridges")


def alpha_list(df, query):
    sel = df.query(query, engine="python") if len(df) else df
    return ", ".join(f"{a:g}" for a in sel["alpha_requested"]) or "none"


def between(lo, hi):
    """'a … b', or 'a' when both texts are the same."""
    return lo.text() if lo.text() == hi.text() else f"{lo.text()} … {hi.text()}"


def finding_items(df, q, ref):
    t = {k: v.text() for k, v in q.items()}
    same = {m: alpha_list(df, f"model == '{m}' and same_cascade_as_paper == 1")
            for m in ("washino", "easo")}
    none = {m: alpha_list(df, f"model == '{m}' and n_ruptures == 0")
            for m in ("washino", "easo", "paper")}
    out = [f"**During the cascade** the fragments at the last rupture are the paper model's in "
           f"{t['LG.easo.same']} of {t['LG.easo.runs']} easo chains (α = {same['easo']}) and "
           f"{t['LG.washino.same']} of {t['LG.washino.runs']} washino chains (α = "
           f"{same['washino']}). easo's bridges form at contact and break at S_r, like the "
           "paper's, until spheres touch again; washino's bridge re-forms as soon as its "
           "spheres are within S_r again, without contact, so broken bridges heal during the "
           f"cascade (a bridge broke twice or more in {t['LG.washino.twice']} of "
           f"{t['LG.washino.runs']} washino chains, {t['LG.easo.twice']} of {t['LG.easo.runs']} "
           "easo chains). No bridge but the cut one breaks at α = "
           f"{none['washino']} (washino), {none['easo']} (easo), {none['paper']} (the paper's "
           "model)."]
    if q["LG.lig.broke"].value > 0:
        whole = q["LG.lig.whole"].value == q["LG.lig.broke"].value
        out.append(
            ("**Neither keeps its fragments**: " if whole else "**At the end**: ")
            + f"of the {t['LG.lig.broke']} LIGGGHTS chains with ruptures, {t['LG.lig.healed']} "
            f"re-formed a bridge for every rupture and {t['LG.lig.whole']} end in at most two "
            "fragments (sphere 1 and the rest), at "
            f"{between(q['LG.lig.t_end_min'], q['LG.lig.t_end_max'])}."
            + (" The paper's final fragments (its figure 1b) cannot come from LIGGGHTS's final "
               "states." if whole else ""))
    words = (f"**Front velocity** (ε = 1e-16) against the paper's model: washino "
             f"{between(q['LG.washino.dv_min'], q['LG.washino.dv_max'])}, easo "
             f"{between(q['LG.easo.dv_min'], q['LG.easo.dv_max'])}.")
    if math.isfinite(q["LG.lig.seq_min"].value):
        words += (" The ruptures run down the chain at "
                  f"{between(q['LG.lig.seq_min'], q['LG.lig.seq_max'])}")
        if math.isfinite(q["LG.washino.vstar"].value):
            words += (f" (the linear theory v* of washino's law at α = {ref:g}: "
                      f"{t['LG.washino.vstar']})")
        words += "."
    out.append(words)
    out.append(f"The reconstruction from events.csv (run_history.bridge_states / intact_at) "
               f"agrees with the summaries in {t['LG.lig.agree']} of {t['LG.lig.runs']} "
               "LIGGGHTS chains (ruptures, re-formations, fragments at the last rupture).")
    return out


def needs_items(q, ref):
    t = {k: v.text() for k, v in q.items()}
    return [
        "**A lasting rupture.** A broken bridge must stay broken; washino re-forms it whenever "
        "the gap is below S_r, easo at every contact, and neither can be told not to. This is "
        "the change that matters most: without it the fragments re-assemble.",
        f"**The paper's capillary law and rupture distance.** LIGGGHTS has Rabinovich et al. "
        f"2005 with r_eff = R/2 (washino, F0 = {t['LG.washino.F0']} at α = {ref:g}) and Soulié "
        f"et al. 2006 (easo, F0 = {t['LG.easo.F0']}), not Bagheri 2024 (F0 = "
        f"{t['LG.paper.F0']}), and "
        f"forms and breaks bridges at Lian's distance ({t['LG.washino.S_r']}), not Willett's "
        f"({t['LG.paper.S_r']}); α is relative to each.",
        "**F_c(0) in contact.** The paper keeps the capillary force at its S = 0 value in "
        "contact (SPEC §6); washino applies Rabinovich's eq. A11, which grows with the overlap "
        "and jumps at contact (easo: its S = 0 value).",
        f"**Brilliantov's viscoelastic damping.** LIGGGHTS's Hertz damping is ∝ δ^(1/4)·v_n, one "
        f"restitution at every speed (the project's, ∝ ξ^(1/2), depends on it); the deck "
        f"matches it at one speed: e = {t['LG.washino.e']} at {t['LG.washino.v']} (washino), "
        f"{t['LG.easo.e']} at {t['LG.easo.v']} (easo).",
        "**Cutting one bridge at t = 0.** washino has no way to remove one bridge: sphere 1 is "
        "excluded from every pair and a cohesionless plane stands in for its surface; easo "
        "needs the spheres created touching, one `run 0` and then moved apart."]


def discrepancy_items(q):
    t = {k: v.text() for k, v in q.items()}
    return [
        f"**Contact angle**: LIGGGHTS 3.8.0 uses θ_i·θ_j/2 (radians) where its documentation "
        f"says the mean (θ_i + θ_j)/2: θ = {t['LG.theta']} entered as it is would act as "
        f"{t['LG.angle_as_is']}; the deck enters {t['LG.angle_entered']} so that "
        f"{t['LG.angle_effective']} acts.",
        f"**Liquid content**: `surfaceLiquidContentInitial` is a fraction of the sphere's "
        f"volume, not a percent as documented, and is stored with 7 digits (washino "
        f"{t['LG.washino.content']}, lbVolumeFraction {t['LG.lbvf']} absorbs the rest: bridge "
        f"volume exact to {t['LG.washino.dV']}).",
        f"**easo's bridge volume** is Σ ½ V_i (1 − √(1 − R_j²/(R_i + R_j)²)) = "
        f"{t['LG.easo_ratio']} V_i, not the documented 0.05 (V_i + V_j) (bridge volume exact "
        f"to {t['LG.easo.dV']}).",
        f"**Units**: a bridge below 1e-17 m³ silently gets no force (the hard-coded "
        f"volBond1000 < 1e-14 of the source), and E = {t['LG.young']} is refused without "
        f"`hard_particles yes`: the deck is in cgs units (V = {t['LG.volume']})."]


def build(ctx):
    sec = Section("liggghts", "5. The chain on LIGGGHTS 3.8.0")
    g = grid(ctx)
    sec.p(f"The same chain (n = {g['n']}, α = {', '.join(f'{a:g}' for a in g['alphas'])}) run "
          "by Debian's LIGGGHTS 3.8.0 with its own liquid-bridge models "
          "(yade-scripts/liggghts_chain.py, docs/liggghts.md): `pair_style gran model hertz` "
          "with `cohesion washino/capillary/viscous` (Rabinovich's law) or "
          "`easo/capillary/viscous` (Soulié's), Lian's rupture distance, bridges that re-form "
          "(LIGGGHTS's behaviour), `--end settled` (run on until the set of bridges cannot "
          "change any more), converted into this project's run directory; next to the paper's "
          "model on the fast engine. Every number below is a cell of data/liggghts.csv or a row "
          "of data/liggghts-numbers.csv (with its source).")
    if not available():
        sec.p(f"**Not available**: {BINARY} is not installed; this section has no results.")
        return sec
    axes = {"alpha": [repr(a) for a in g["alphas"]], "n": [str(g["n"])]}
    runs, failed = {}, []
    for model, engine, name, fixed, label in MODELS:
        _, runs[model], bad = complete_runs(ctx, name, engine, axes, fixed)
        failed += [f"{label}, α = {a:g}: {m}" for a, m in bad.items()]
    if failed:
        sec.add(Paragraph("**Left out**: " + "; ".join(failed)))
    df = table_rows(runs)
    file = ctx.write_data(FILE, df)
    if not len(df) or not (runs.get("washino") or runs.get("easo")):
        sec.p("**No complete LIGGGHTS run**: the section has no results.")
        return sec
    ref = REF_ALPHA if REF_ALPHA in g["alphas"] else g["alphas"][0]
    q = numbers_table(ctx, NUMBERS, quantities(file, ref))
    t = {k: v.text() for k, v in q.items()}
    sec.p(f"The deck keeps the project's exact-equilibrium positions: at t = 0 the largest net "
          f"force on an interior sphere is {t['LG.lig.f_t0']}, so only the cut starts the "
          "cascade. Ruptures count every rupture (in brackets the bridges that broke at least "
          "once); the fragments during the cascade are those at the last rupture; the paper's "
          "stop is the first time every bridge is in contact (SPEC §7).")
    sec.add(comparison_table(df))
    fig = fig_intact(ctx, runs, g["n"], [1.5, 1.15, 1.25, 2.0] + list(g["alphas"]))
    if fig is not None:
        sec.add(Figure(fig, "Bridges that exist against time: LIGGGHTS washino (red), easo "
                       "(blue) and the paper's model (black dashed). Downward steps are "
                       "ruptures, upward steps re-formed bridges."))
    sec.add(Items(finding_items(df, q, ref)))
    sec.p("**What LIGGGHTS would need to reproduce the paper** (each is a change of its C++ "
          "source, not of the input deck):")
    sec.add(Items(needs_items(q, ref)))
    sec.p("**Documentation against source (confirmed by these runs)**:")
    sec.add(Items(discrepancy_items(q)))
    ctx.summary.append(
        f"LIGGGHTS 3.8.0 (section 5): easo breaks the paper model's bridges during the cascade "
        f"in {t['LG.easo.same']} of {t['LG.easo.runs']} chains, washino in "
        f"{t['LG.washino.same']} of {t['LG.washino.runs']}; of the {t['LG.lig.broke']} "
        f"LIGGGHTS chains with ruptures {t['LG.lig.healed']} re-formed a bridge for every "
        f"rupture and {t['LG.lig.whole']} end as one piece (sphere 1 apart).")
    return sec
