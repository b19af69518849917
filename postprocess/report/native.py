"""Section 3 of the report: the chain in plain YADE (ViscElCapMat), next to the plugin.

The plain-YADE chains (yade-scripts/native_chain.py, YADE's own
Law2_ScGeom_ViscElCapPhys_Basic, Willett numeric, bridges re-forming) run as
the report's sweep report-native on the engine "yade-native"; they are
compared with the fast engine (bit-identical to the plugin) for the same law,
with and without re-forming bridges, and with the default Bagheri law (the
sweep report-native-ref). How the chain is set up: docs/native-chain.md.
"""
import shutil
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import layout
from model import parameters, picture
from .. import run_history
from model import rundir

from .document import Figure, Items, Paragraph, Section, Table

SCRIPT = layout.ROOT / "yade-scripts" / "native_chain.py"
FULL = {"n": 32, "alphas": (1.01, 1.05, 1.1, 1.15, 1.2, 1.25, 1.5, 2.0, 2.5, 3.0)}
TINY = {"n": 16, "alphas": (1.5,)}
US = 1e6
REFS = {("willett-numeric", "false"): "plugin, Willett numeric, no re-forming",
        ("willett-numeric", "true"): "plugin, Willett numeric, re-forming",
        ("bagheri", "false"): "plugin, Bagheri (project default)"}


def grid(ctx):
    return TINY if ctx.tiny else FULL


def native_runs(ctx):
    """Data of the sweep report-native (engine yade-native, which imposes re-forming
    bridges and the Willett numeric law), {alpha: run directory} of its complete runs
    and {alpha: reason} of its failed ones; with ctx.run_yade false nothing is run."""
    g = grid(ctx)
    data = ctx.sweep("report-native", {"alpha": [repr(a) for a in g["alphas"]],
                                       "n": [str(g["n"])]},
                     engine="yade-native", run=ctx.run_yade, strict=False)
    complete = set(data.df["run"]) if len(data.df) else set()
    runs, failed = {}, {}
    for spec in data.specs:
        name = Path(spec.out).name
        if name in data.failed:
            failed[spec.params.alpha] = data.failed[name]
        elif name in complete:
            runs[spec.params.alpha] = Path(spec.out)
    return runs, failed


def references(ctx):
    """Data of the fast-engine references at the native alphas (report-native-ref)."""
    g = grid(ctx)
    return ctx.sweep("report-native-ref",
                     {"capillary": ["willett-numeric", "bagheri"],
                      "reform_bridges": ["false", "true"],
                      "alpha": [repr(a) for a in g["alphas"]], "n": [str(g["n"])]})


def ref_row(df, law, reform, alpha):
    sel = df[(df["capillary"] == law) & (df["reform_bridges"].astype(str).str.lower() == reform)
             & np.isclose(df["alpha_requested"], alpha)]
    return sel.iloc[0] if len(sel) else None


def ruptures(summary):
    """{bridge: first rupture time (s)} of a run's summary."""
    return {int(b): float(t) for b, t in summary["ruptures"]}


def cascade_end(plugin):
    """End of the cascade (s): when the plugin's front (eps = 1e-2) reaches bridge n - 1."""
    t = plugin["front_time_by_eps"].get("0.01")
    return float(t) if t is not None else float(plugin["t_end"])


def cascade_match(native, plugin):
    """(same bridges rupture during the cascade, largest relative difference of their times,
    number of cascade ruptures of the plugin); the cascade ends with cascade_end(plugin)."""
    tc = cascade_end(plugin)
    rn = {b: t for b, t in ruptures(native).items() if t <= tc}
    rp = {b: t for b, t in ruptures(plugin).items() if t <= tc}
    common = set(rn) & set(rp)
    diff = max((abs(rn[b] - rp[b]) / rp[b] for b in common), default=0.0)
    return set(rn) == set(rp), diff, len(rp)


def intact_count(run_dir, n):
    """(t in s, number of intact bridges): the step function from t = 0 to the end."""
    times, states = run_history.bridge_states(rundir.read_events(run_dir), n)
    count = states.sum(axis=1)
    t_end = float(rundir.read_summary(run_dir)["t_end"])
    return (np.concatenate([[0.0], times[1:], [t_end]]),
            np.concatenate([count[:1], count[1:], count[-1:]]))


def fig_intact(ctx, native, refs, n):
    """Intact bridges against time, native YADE vs the plugin, for up to three alphas."""
    want = [a for a in (1.1, 1.5, 2.0, 1.2) if a in native][:3] or list(native)[:3]
    fig, axes = plt.subplots(1, len(want), figsize=(5.2 * len(want), 4.2), squeeze=False)
    for ax, a in zip(axes[0], want):
        t, c = intact_count(native[a], n)
        ax.step(t * US, c, where="post", color="tab:red", lw=2, label="plain YADE (ViscElCapMat)")
        for (law, reform), label, color, ls in (
                (("willett-numeric", "false"), REFS[("willett-numeric", "false")], "k", "-"),
                (("willett-numeric", "true"), REFS[("willett-numeric", "true")], "tab:blue", "--")):
            row = ref_row(refs.df, law, reform, a)
            if row is None:
                continue
            t2, c2 = intact_count(refs.run_dir(row["run"]), n)
            ax.step(t2 * US, c2, where="post", color=color, ls=ls, label=label)
        ax.set_xlabel("time t (µs)")
        ax.set_ylabel("intact bridges")
        ax.set_title(f"n = {n}, α = {a:g}")
        ax.set_ylim(bottom=0)
    axes[0][0].legend(fontsize=10, loc="lower right")
    fig.tight_layout()
    return ctx.save(fig, "native_intact_bridges")


def fig_final(ctx, native, refs, n, alpha):
    """Final configurations at one alpha: plugin without / with re-forming, plain YADE."""
    rows = []
    for (law, reform) in (("willett-numeric", "false"), ("willett-numeric", "true")):
        row = ref_row(refs.df, law, reform, alpha)
        if row is not None:
            rows.append((REFS[(law, reform)], refs.run_dir(row["run"])))
    rows.append(("plain YADE (ViscElCapMat)", native[alpha]))
    fig, axes = plt.subplots(len(rows), 1, figsize=(11, 0.75 * len(rows) + 1.2), sharex=True,
                             squeeze=False)
    R = parameters.ChainParams().radius
    for ax, (label, d) in zip(axes[:, 0], rows):
        final = rundir.read_final(d)
        picture.draw_chain(ax, final["x_m"].to_numpy(), final["fragment"].to_numpy(), R)
        ax.set_ylim(-1.7 * R * US, 1.7 * R * US)
        ax.set_xlim(final["x_m"].min() * US - 2.5, final["x_m"].max() * US + 2.5)
        ax.set_aspect("equal")
        ax.set_yticks([])
        ax.grid(False)
        ax.set_title(f"{label}: {int(final['fragment'].max())} fragments", fontsize=10.5,
                     loc="left")
    axes[-1, 0].set_xlabel("x (µm)")
    fig.suptitle(f"Final configurations, n = {n}, α = {alpha:g} (one colour per fragment)",
                 y=1.0)
    fig.tight_layout()
    return ctx.save(fig, "native_final_configurations")


def comparison_rows(native, refs):
    """Per alpha: native vs references; also the numbers the text is generated from."""
    rows, facts = [], []
    for a, d in sorted(native.items()):
        s = rundir.read_summary(d)
        wn = ref_row(refs.df, "willett-numeric", "false", a)
        wr = ref_row(refs.df, "willett-numeric", "true", a)
        bg = ref_row(refs.df, "bagheri", "false", a)
        plugin = rundir.read_summary(refs.run_dir(wn["run"])) if wn is not None else None
        same_set, tdiff, ncasc = cascade_match(s, plugin) if plugin else (None, float("nan"), 0)
        frag = " ".join(map(str, s["fragment_lengths"]))
        vel = s["front_velocity"]
        vwn = wn["front_velocity"] if wn is not None else float("nan")
        facts.append({"alpha": a, "native_frag": frag, "same_set": same_set, "tdiff": tdiff,
                      "wn_frag": wn["fragment_lengths"] if wn is not None else None,
                      "wr_frag": wr["fragment_lengths"] if wr is not None else None,
                      "n_reformed": s["n_reformed"], "n_ruptures": s.get("native", {}).get(
                          "n_ruptures_total"), "v": vel, "v_wn": vwn,
                      "ended_by": s["ended_by"], "summary": s})
        rows.append([f"{a:g}", frag, f"{s.get('native', {}).get('n_ruptures_total', '?')} / "
                     f"{s['n_reformed']}", s["ended_by"],
                     wn["fragment_lengths"] if wn is not None else "—",
                     wr["fragment_lengths"] if wr is not None else "—",
                     bg["fragment_lengths"] if bg is not None else "—",
                     ("yes" if same_set else "no") + f" ({ncasc}), {tdiff:.2g}",
                     f"{vel:.4g} / {vwn:.4g}" if vel is not None else "—"])
    header = ["α", "plain YADE: final fragments", "YADE: ruptures / re-formed", "YADE ended by",
              REFS[("willett-numeric", "false")], REFS[("willett-numeric", "true")],
              REFS[("bagheri", "false")],
              "during the cascade: same ruptures as the plugin (Willett numeric)? (how many), "
              "largest rel. diff. of their times", "front velocity (m/s, ε = 1e-16): YADE / plugin"]
    return Table(header, rows, "Plain YADE next to the plugin (fast engine, bit-identical to "
                 "it) for the same capillary law"), facts


def findings(facts):
    """Sentences generated from the comparison numbers."""
    if not facts:
        return []
    k = len(facts)
    same_casc = sum(bool(f["same_set"]) for f in facts)
    tmax = max(f["tdiff"] for f in facts)
    diff_final = sum(f["native_frag"] != f["wn_frag"] for f in facts)
    diff_reform = sum(f["native_frag"] != f["wr_frag"] for f in facts)
    n = facts[0]["summary"]["n"]
    merged = sum(f["native_frag"] == f"1 {n - 1}" for f in facts)
    two = sum(len(f["native_frag"].split()) <= 2 for f in facts)
    cut_reformed = sum(f["native_frag"].split()[0] != "1" for f in facts)
    reformed = sum(f["n_reformed"] > 0 for f in facts)
    vrel = max(abs(f["v"] / f["v_wn"] - 1) for f in facts if f["v"] and f["v_wn"])
    out = [f"During the cascade (until the plugin's ε = 1e-2 front reaches bridge n − 1) plain "
           f"YADE breaks the same bridges as the plugin with the same law in {same_casc} of {k} "
           f"chains (largest relative difference of the rupture times {tmax:.2g}); its front "
           f"velocity differs from the plugin's by at most {100 * vrel:.2g} %.",
           f"The final state is another matter: bridges re-formed in {reformed} of {k} YADE "
           f"chains, and the final fragments differ from the plugin's (no re-forming, the "
           f"paper's model) in {diff_final} of {k} chains, from the plugin's with re-forming in "
           f"{diff_reform} of {k}. {two} of {k} YADE chains end in at most two fragments; in "
           f"{merged} of them everything but sphere 1 is one fragment again, and in "
           f"{cut_reformed} even the cut bridge 1 has re-formed (sphere 1 no longer alone)."]
    return out


def verdict_words(facts):
    """The conclusion of the comparison, generated from the numbers."""
    if not facts:
        return []
    k = len(facts)
    same = sum(bool(f["same_set"]) for f in facts)
    differ = sum(f["native_frag"] != f["wn_frag"] for f in facts)
    if same == k and differ:
        return [f"So the cascade itself (which bridges break, and when) is the same in plain YADE "
                f"as in the plugin for all {k} chains. What a "
                f"YADE user would report at the end, the fragments, differs in {differ} of {k} "
                "chains, because of (1)-(3) above: no capillary force in contact, re-forming "
                "bridges, a linear contact."]
    if same == k:
        return [f"The cascade and the final fragments agree with the plugin in all {k} chains."]
    other = ", ".join(f"{f['alpha']:g}" for f in facts if not f["same_set"])
    return [f"So the cascade itself (which bridges break, and when) is the same in plain YADE as "
            f"in the plugin in {same} of {k} chains (it differs at α = {other}); the final "
            f"fragments differ in {differ} of {k}, because of (1)-(3) above: no capillary force in "
            "contact, re-forming bridges, a linear contact."]


def setup_items(summary):
    """What native_chain.py did, in its own words (the summary notes)."""
    items = list(summary.get("notes", []))
    nat = summary.get("native", {})
    t0 = nat.get("t0_check", {})
    if t0:
        items.append(f"t = 0 check (YADE's forces at the equilibrium positions): largest net "
                     f"force on an interior sphere {t0.get('max_abs_interior_net_force_N')!r} N "
                     f"(bridge force {t0.get('bridge_force_N')!r} N, relative error against the "
                     f"project's formula {t0.get('max_rel_bridge_force_error')!r})")
    return items


def build(ctx):
    sec = Section("native", "3. Plain YADE, configured")
    sec.p("What a YADE user gets without this project: the same chain built only from YADE's "
          "own laws, `ViscElCapMat` with `Law2_ScGeom_ViscElCapPhys_Basic` and "
          "CapillarType Willett_numeric (yade-scripts/native_chain.py). YADE's law switches "
          "the capillary force off in contact, creates a bridge only when two spheres touch "
          "and re-forms it at every later contact, so the initial bridges (all at S0 > 0) need "
          "care; how the script did it is quoted below from its run summaries.")
    if not SCRIPT.is_file():
        sec.p(f"**Not available**: {SCRIPT.relative_to(layout.ROOT)} does not exist in this "
              "checkout, so this section has no results. Nothing here is estimated.")
        return sec
    if not shutil.which("yade"):
        sec.p("**Not available**: no `yade` executable on PATH; this section has no results.")
        return sec
    native, failed = native_runs(ctx)
    if not native and not ctx.run_yade:
        sec.p("**Not run** (--no-yade) and no earlier runs on disk.")
        return sec
    if failed:
        sec.add(Paragraph("**Failed runs** of native_chain.py (left out): "
                          + "; ".join(f"α = {a:g}: {m}" for a, m in failed.items())))
    if not native:
        sec.p("**No complete plain-YADE run**: the section has no results.")
        return sec
    refs = references(ctx)
    g = grid(ctx)
    first = rundir.read_summary(next(iter(native.values())))
    sec.p(f"Setup of the plain-YADE chain (YADE {first['versions'].get('yade')}), from the "
          "notes native_chain.py writes into every summary:")
    sec.add(Items(setup_items(first)))
    table, facts = comparison_rows(native, refs)
    sec.add(table)
    for text in findings(facts):
        sec.p(text)
    sec.add(Figure(fig_intact(ctx, native, refs, g["n"]),
                   "Intact bridges against time: plain YADE (red), the plugin with the same "
                   "Willett-numeric law without re-forming bridges (black, the paper's model "
                   "with another law) and with re-forming (blue dashed). Downward steps are "
                   "ruptures, upward steps re-formed bridges."))
    a_fin = 1.5 if 1.5 in native else sorted(native)[len(native) // 2]
    sec.add(Figure(fig_final(ctx, native, refs, g["n"], a_fin),
                   f"Final configurations at α = {a_fin:g}: the plugin without and with "
                   "re-forming bridges, and plain YADE."))
    sec.p("**Why plain YADE differs.** (1) In contact YADE applies no capillary force, while "
          "the paper keeps F_c(0) in contact (SPEC §6): a pair that collapses is not held "
          "together, it bounces in the well between the capillary pull outside and the "
          "spring inside, and fragments drift into each other. (2) YADE re-forms a bridge "
          "whenever two spheres touch, so colliding fragments merge again; this cannot be "
          "switched off. (3) The contact is a linear spring-dashpot with one restitution "
          "coefficient en for every speed (set here to the Hertz value at the typical impact "
          "speed), not the viscoelastic Hertz force. (4) SPEC §7's end rule (every intact "
          "bridge collapsed) is never met for long, so the script stops by an energy bound "
          "instead.")
    for text in verdict_words(facts):
        sec.p(text)
        ctx.summary.append("Plain YADE (section 3): "
                           + text.replace("So the cascade", "the cascade"))
    return sec
