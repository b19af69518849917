"""What a LIGGGHTS run's summary.json records beyond the common schema: the notes on
what differs from the paper's model and the "liggghts" block (deck, build, checks).

`stock_*` for LIGGGHTS's own models, `bagheri_*` for the project's.
"""
import math

from errors import ParameterError

from .deck import pair_style
from .laws import CAPILLARY_OF, CM, COHESION, LAWS, TOUCH_OVERLAP

LIGGGHTS = "/usr/bin/liggghts"


def stock_notes(params, setup, conv, info):
    s, d = setup, setup.derived
    force0 = conv.t0.get("max_abs_interior_net_force_N")
    model = s.model
    notes = [
        f"LIGGGHTS {info.get('version') or '3.8.0'}: pair gran model hertz, cohesion "
        f"{COHESION[model]}, cgs units, converted from its per-step dumps (positions, "
        "velocities, and the pairs and forces of compute pair/gran/local); not the paper's "
        "model, differences below",
        ("capillary force: Rabinovich et al. 2005 with r_eff = R/2 (washino), not Bagheri "
         f"2024; F0 = {d.F0:.5g} N at S0" if model == "washino" else
         "capillary force: Soulie et al. 2006 (easo), not Bagheri 2024; "
         f"F0 = {d.F0:.5g} N at S0"),
        f"bridges form and break at Lian's distance S_r = (1 + theta/2) V^(1/3) = "
        f"{d.S_r:.6g} m (alpha is relative to it), not Willett's",
        ("no lasting rupture: a washino bridge exists whenever the gap is below S_r, so a "
         "broken bridge re-forms as soon as its spheres come back within S_r, without "
         "contact" if model == "washino" else
         "no lasting rupture: an easo bridge re-forms whenever its spheres touch again"),
        f"contact angle: LIGGGHTS 3.8.0 uses theta_i theta_j / 2 (radians) where its "
        f"documentation says the mean; contactAngle {s.theta_entered_deg:.6g} deg is entered "
        f"so that the angle in use is {math.degrees(s.theta_eff):.6g} deg",
        f"contact: LIGGGHTS's Hertz (stiffness rho as the project's), damping proportional to "
        f"delta^(1/4) v_n (restitution {s.restitution:.4f} at every speed: the project's "
        f"A = {params.dissipation:g} s gives it at v_ref = {d.v_ref:.4g} m/s only), "
        "limitForce on; the capillary force stays on in contact"
        + (" (Rabinovich eq. A11, growing with the overlap)" if model == "washino" else
           " (Soulie's contact value)"),
        ("cut bridge 1: sphere 1 is excluded from every pair interaction (neigh_modify "
         "exclude), a cohesionless Hertz plane at x_1 + R stands in for its surface"
         if model == "washino" else
         "bridges made by touch-then-separate: spheres 2..n touching (overlap "
         f"{TOUCH_OVERLAP:g} m), one run 0, then moved to the equilibrium positions; sphere 1 "
         "was never touched, so bridge 1 is cut"),
        f"t = 0: max interior net force {force0!r} N (exact equilibrium "
        f"{'holds' if force0 == 0 else 'does not hold'}), bridge force rel. error vs the law "
        f"{conv.t0.get('max_rel_bridge_force_error'):.2g}",
        ("end rule settled (this engine's, not the energy rule of the others): every bridge "
         "LIGGGHTS has is in contact and no broken bridge is closing (centre-of-mass velocities "
         "of the fragments on either side), so the set of bridges cannot change any more"
         if conv.settle else
         "end rule collapsed (the paper's): every bridge LIGGGHTS has is in contact; LIGGGHTS "
         "would re-form bridges later (--end settled runs on until it cannot)"),
        "velocities are LIGGGHTS's velocity-Verlet v(t_k), not YADE's v(t_k - dt/2); front "
        "from the total pair force LIGGGHTS applies (capillary + contact)",
    ]
    if conv.fragments_last_rupture is not None:
        notes.append(f"{conv.n_ruptures} ruptures and {conv.n_reformed} re-formations in all; "
                     f"at the last rupture (t = {conv.t_last_rupture:.4g} s) the fragments were "
                     + " ".join(map(str, conv.fragments_last_rupture))
                     + "; fragments and broken fraction are those of the final state")
    return notes


def linear_front_velocity(params, setup):
    """v* (m/s) of the linear front theory (contact-laws/front_linear.py) for the law
    LIGGGHTS applies: its slope F'(S0) by a central difference (None if unavailable)."""
    try:
        import front_linear
    except ImportError:
        return None
    d, s = setup.derived, setup
    law = LAWS[s.model]
    h = 1e-4 * d.S0
    f = [float(law(d.S0 + k * h, s.bridge_volume, params.radius, s.theta_eff, params.gamma))
         for k in (-2, -1, 1, 2)]
    slope = (f[0] - 8 * f[1] + 8 * f[2] - f[3]) / (12 * h)
    try:
        return float(front_linear.spreading_speed(slope, d.mass, d.spacing))
    except (ParameterError, AttributeError, TypeError):
        return None


def stock_info(params, setup, conv, info):
    s = setup
    return {
        "version": info.get("version"), "binary": info.get("binary", LIGGGHTS), "model": s.model,
        "capillary_law": CAPILLARY_OF[s.model], "pair_style": pair_style(s.model),
        "units": "cgs", "deck": info["deck"],
        "contact_angle_entered_deg": s.theta_entered_deg,
        "contact_angle_effective_deg": math.degrees(s.theta_eff),
        "surface_liquid_content": s.liquid_content, "lb_volume_fraction": s.lb_fraction,
        "bridge_volume_m3": s.bridge_volume, "rupture_distance_m": s.S_r / CM,
        "max_separation_distance_ratio": s.max_separation_ratio,
        "restitution": s.restitution, "restitution_matched_at_m_s": s.derived.v_ref,
        "exact_positions": s.exact, "t0_check": conv.t0,
        "n_ruptures_total": conv.n_ruptures, "n_reformed": conv.n_reformed,
        "n_contact_events": conv.n_contact_events,
        "t_last_rupture": conv.t_last_rupture,
        "fragment_lengths_at_last_rupture": conv.fragments_last_rupture,
        "n_fragments_at_last_rupture": (None if conv.fragments_last_rupture is None
                                        else len(conv.fragments_last_rupture)),
        "rupture_sequence_velocity": conv.rupture_sequence_velocity(),
        "paper_end_step": conv.paper_end_step,
        "fragment_lengths_at_paper_end": conv.fragments_paper_end,
        "front_velocity_linear": linear_front_velocity(params, setup),
        "non_neighbour_pairs": conv.other_pairs,
        "chunks": info["chunks"], "chunk_steps": info["chunk_steps"],
        "liggghts_wall_s": info["wall_s"],
    }


def stock_summary_extra(params, setup, conv, info):
    """summary.json fields of this engine: the "liggghts" block, and the fields whose
    generic value would be the project's law's, not LIGGGHTS's."""
    block = stock_info(params, setup, conv, info)
    extra = {"capillary": CAPILLARY_OF[setup.model], "liggghts": block}
    if block["front_velocity_linear"] is not None:
        extra["front_velocity_linear"] = block["front_velocity_linear"]
    if conv.paper_end_step is not None:  # the states are known here, re-formed or not
        k = conv.paper_end_step
        extra["paper_end"] = {"step": k, "t": k * setup.dt,
                              "fragment_lengths": conv.fragments_paper_end,
                              "n_broken": len(conv.fragments_paper_end) - 1}
    return extra


# --- the project's models -------------------------------------------------------------------

def bagheri_notes(params, setup, conv, info):
    """The notes of a run on the project's models: what ran and where it differs from the
    YADE plugin (the arithmetic of the integrator, nothing of the model)."""
    force0 = conv.t0.get("max_abs_interior_net_force_N")
    law = {"bagheri": "Bagheri et al. 2024", "willett-analytic": "Willett 2000 (analytic)",
           "rabinovich": "Rabinovich et al. 2005"}[params.capillary]
    rupture = {"willett": "Willett's", "lian": "Lian's"}[params.rupture]
    notes = [
        f"LIGGGHTS {info.get('version') or '3.8.0'} with this project's contact models "
        f"(build {setup.build_hash}): normal hertz/brilliantov, cohesion bagheri; the paper's "
        f"model inside LIGGGHTS, SI units, converted from its per-step dumps",
        f"capillary force {law} on R_eff = 2 r1 r2/(r1 + r2) (= R), frozen at F(0) in contact; "
        f"bridges pre-formed at the first force evaluation (preformGap = S_r), rupture at "
        f"{rupture} distance S_r = {setup.derived.S_r:.6g} m, "
        + ("re-formed at contact (reformBridges on)" if params.reform_bridges else
           "lasting (reformBridges off)"),
        "cut bridge 1: liquidBridgeCut 1 2 (the pair starts cut; its spheres still meet by Hertz)",
        "velocity Verlet (fix nve/sphere): forces at the positions and half-step velocities of "
        "YADE's leapfrog, the two half kicks rounded apart (docs/liggghts.md); snapshots and "
        "final.csv hold v(t_k), YADE's v(t_k - dt/2); the --end settled energy uses "
        "v(t_k) - (dt/2) f/m",
        f"t = 0: max interior net force {force0!r} N (exact equilibrium "
        f"{'holds' if force0 == 0 else 'does not hold'}), bridge force rel. error vs "
        f"contact-laws {conv.t0.get('max_rel_bridge_force_error'):.2g}",
    ]
    if setup.ranks > 1:
        notes.append(f"{setup.ranks} MPI ranks (mpirun -np {setup.ranks}, processors "
                     f"{setup.ranks} 1 1, newton off)")
    return notes


def bagheri_info(params, setup, conv, info, manifest=None):
    """The "liggghts" block of a run on the project's models."""
    from .bagheri import MODEL, PAIR_STYLE
    return {
        "version": info.get("version"), "banner": info.get("banner"),
        "binary": setup.binary, "build_hash": setup.build_hash,
        "build": None if manifest is None else {k: manifest.get(k) for k in
                                                ("hash", "tools", "whitelist", "cxx_flags",
                                                 "fixes", "built")},
        "model": MODEL, "pair_style": " ".join([PAIR_STYLE, *setup.settings]),
        "units": "si", "deck": info["deck"], "ranks": setup.ranks,
        "t0_check": conv.t0, "n_ruptures_total": conv.n_ruptures,
        "n_reformed": conv.n_reformed, "bridge_states_seen": sorted(conv.states_seen),
        "non_neighbour_pairs": conv.other_pairs,
        "chunks": info["chunks"], "chunk_steps": info["chunk_steps"],
        "liggghts_wall_s": info["wall_s"],
    }
