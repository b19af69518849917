"""The outcome of a run and its summary.json (schema: rundir.SUMMARY_SCHEMA_VERSION).

Both engines fill a `RunResult`; `build_summary` turns it into the summary
dict, so the schema has one definition.
"""
import datetime
import math
from dataclasses import dataclass

import numpy as np

from . import fragments
import front_linear
import layout
from . import parameters
from . import rundir

# Fields that differ between two runs of the same inputs on the same code.
NONDETERMINISTIC_FIELDS = ("wall_time_s", "created", "versions", "files", "summary_sha256")
LONG_CHAIN = 64


@dataclass
class RunResult:
    """State of a finished run (0-based arrays; bridge k joins spheres k, k+1)."""
    steps: int
    t_end: float            # s
    ended_by: str           # "collapsed" (the paper's rule), "settled" or "time_limit"
    intact: np.ndarray      # (n-1,) bool
    x: np.ndarray           # (n,) m
    v: np.ndarray           # (n,) m/s
    rupture_t: np.ndarray   # (n-1,) s, first rupture time, NaN if never broken
    front_t: np.ndarray     # (n_eps, n-1) s, front arrival, NaN if never reached
    n_reformed: int
    wall_time_s: float
    paper_end_step: int = None  # first step at which the paper's end rule held (None: never)


@dataclass
class Finished:
    """What became of one RunSpec: its summary, or the error that stopped it (then it
    has no run directory)."""
    spec: object
    summary: dict = None
    error: str = None


def _paper_end(result, derived):
    """When the paper's end rule first held and the fragments then (None if never).
    With --end paper it is the end itself; with settled, what the paper would report
    (fragments None when bridges re-form: their states then are not recorded)."""
    k = result.paper_end_step
    if k is None:
        return None
    t = k * derived.dt
    out = {"step": int(k), "t": t, "fragment_lengths": None, "n_broken": None}
    if not result.n_reformed:
        ruptured = np.isfinite(result.rupture_t)
        cut = ~result.intact & ~ruptured
        broken = cut | (ruptured & (result.rupture_t <= t))
        out["fragment_lengths"] = fragments.fragment_lengths(~broken)
        out["n_broken"] = int(np.count_nonzero(broken))
    return out


def _finite_or_none(x):
    x = float(x)
    return x if math.isfinite(x) else None


def front_velocities(front_t_last, length, eps):
    """{eps string: L / t_{n-1}} (m/s; None if the front never reached bridge n-1)."""
    out = {}
    for e, t in zip(eps, front_t_last):
        out[f"{e:g}"] = length / t if math.isfinite(t) and t > 0 else None
    return out


def front_slopes(front_t, spacing, eps):
    """The front's local velocity per eps: the least-squares slope (m/s) of the front
    position (bridge k's centre, (k + 1/2) d from sphere 1) against its arrival time
    over the second half of the chain, and its standard error; None with < 3 points."""
    nb = front_t.shape[1]
    k = np.arange(nb // 2, nb)
    x = (k + 0.5) * spacing
    slopes, errors = {}, {}
    for e, times in zip(eps, front_t[:, nb // 2:]):
        ok = np.isfinite(times)
        v = err = None
        if np.count_nonzero(ok) >= 3 and np.ptp(times[ok]) > 0:
            t, xs = times[ok], x[ok]
            tc = t - t.mean()
            v = float(np.dot(tc, xs - xs.mean()) / np.dot(tc, tc))
            resid = xs - xs.mean() - v * tc
            dof = max(len(t) - 2, 1)
            err = float(math.sqrt(np.dot(resid, resid) / dof / np.dot(tc, tc)))
        slopes[f"{e:g}"], errors[f"{e:g}"] = v, err
    return slopes, errors


def build_summary(params, derived, engine, result, versions, params_hash, notes=(), extra=None):
    """The summary.json dict of a run; `notes` are added to its notes, `extra` to its fields."""
    eps = list(params.front_eps)
    by_eps = front_velocities(result.front_t[:, -1], derived.length, eps)
    slopes, slope_errors = front_slopes(result.front_t, derived.spacing, eps)
    linear = front_linear.chain_linear_theory(derived.S0, derived.spacing, derived.mass,
                                              params.capillary, params.volume, params.radius,
                                              derived.theta, params.gamma, derived.table)
    order = np.argsort(result.rupture_t, kind="stable")
    ruptures = [[int(k) + 1, float(result.rupture_t[k])] for k in order
                if math.isfinite(result.rupture_t[k])]
    auto_notes = []
    if params.reform_bridges:
        auto_notes.append("bridges re-form when their spheres touch (--reform-bridges)")
    if derived.extrapolated:
        auto_notes.append("Bagheri law extrapolated outside its fit domain")
    if params.noise > 0:
        auto_notes.append(f"random initial displacements of amplitude {params.noise:g} m, "
                     f"seed {params.seed}")
    if params.naive_spacing:
        auto_notes.append("naive spacing (--naive-spacing): no exact initial equilibrium, every "
                     "sphere feels a rounding-error force at t = 0")
    if params.n > LONG_CHAIN:
        auto_notes.append(f"long chain (n > {LONG_CHAIN}): the uniform chain is an unstable "
                     "equilibrium, any noise may break it before the front arrives "
                     "(SPEC.md section 10)")
    if params.end == "settled":
        auto_notes.append("--end settled: run on after the paper's stop (every intact bridge "
                          "collapsed) until no bridge can break any more: mechanical energy "
                          f"< {parameters.SETTLED_MARGIN:g} x the work W to break one bridge, less "
                          "(n-1) times the least energy a collapsed bridge holds")
    if result.ended_by == "time_limit":
        auto_notes.append(f"stopped at the time limit t_max = {params.t_max:g} s before the "
                     "chain had collapsed")
    return {
        "schema_version": rundir.SUMMARY_SCHEMA_VERSION,
        "engine": engine,
        "params_hash": params_hash,
        "n": params.n,
        "alpha": derived.alpha,
        "alpha_requested": params.alpha,
        "S0": derived.S0,
        "S_r": derived.S_r,
        "spacing": derived.spacing,
        "length": derived.length,
        "F0": derived.F0,
        "contact_force": derived.contact_force,
        "dt": derived.dt,
        "dt_auto": derived.dt_auto,
        "t_contact": derived.t_contact,
        "v_ref": derived.v_ref,
        "steps": int(result.steps),
        "t_end": float(result.t_end),
        "ended_by": result.ended_by,
        "n_broken": int(np.count_nonzero(~result.intact)),
        "broken_fraction": fragments.broken_fraction(result.intact),
        "fragment_lengths": fragments.fragment_lengths(result.intact),
        "n_fragments": len(fragments.fragment_lengths(result.intact)),
        "first_fragment_length": fragments.first_fragment_length(result.intact),
        "front_velocity": by_eps[f"{eps[0]:g}"],
        "front_eps_default": eps[0],
        "front_criterion": params.front_criterion,
        "front_velocity_by_eps": by_eps,
        "front_time_by_eps": {f"{e:g}": _finite_or_none(t)
                              for e, t in zip(eps, result.front_t[:, -1])},
        "front_velocity_slope": slopes,
        "front_velocity_slope_error": slope_errors,
        "front_velocity_linear": linear.v_star,
        "ruptures": ruptures,
        "end_rule": params.end,
        "paper_end": _paper_end(result, derived),
        "n_reformed": int(result.n_reformed),
        "capillary": params.capillary,
        "rupture": params.rupture,
        "reform_bridges": params.reform_bridges,
        "extrapolated": derived.extrapolated,
        "notes": auto_notes + list(notes),
        "wall_time_s": float(result.wall_time_s),
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "versions": versions,
        "params": params.to_dict(),
        **(extra or {}),
    }


def deterministic_part(summary):
    """The summary without the fields that legitimately change from run to run."""
    return {k: v for k, v in summary.items() if k not in NONDETERMINISTIC_FIELDS}


def default_out(params, engine):
    """Default run directory: runs/<engine>-n<N>-a<alpha>-<hash of all inputs>."""
    return layout.RUNS / rundir.run_name(params.to_dict(), engine)


def finalize(writer, params, derived, engine, result, versions, draw=None, notes=(),
             extra=None):
    """Write final.csv, summary.json (and final.png), commit the run directory.

    draw: None, or callable(summary, x, fragment, path) that draws final.png
    (picture.final_picture; the entry point passes it for --picture). Returns
    the summary dict (`notes` and `extra` as in build_summary).
    """
    summary = build_summary(params, derived, engine, result, versions,
                            rundir.params_hash(params.to_dict(), engine), notes, extra)
    frag = fragments.fragment_ids(result.intact)
    if draw is not None:
        draw(summary, result.x, frag, writer.tmp / "final.png")
    writer.commit(summary, result.x, result.v, frag)
    return summary


def _slope_text(s):
    """'; local slope ... ' for the largest eps that has one (the least threshold-bound)."""
    for e in sorted(s["front_velocity_slope"], key=float, reverse=True):
        v = s["front_velocity_slope"][e]
        if v is not None:
            return f"; local slope {v:.5g} ± {s['front_velocity_slope_error'][e]:.2g} m/s (eps = {e})"
    return ""


def describe(s, out_dir=None):
    """A short human summary of a run (several lines)."""
    v = s["front_velocity"]
    lines = [
        f"chain n = {s['n']}, alpha = {s['alpha']:.6g} (requested {s['alpha_requested']:g}), "
        f"{s['capillary']} law, {s['rupture']} rupture, {s['engine']} engine",
        f"ended: {s['ended_by']} at t = {s['t_end']:.4g} s after {s['steps']} steps "
        f"(dt = {s['dt']:.4g} s{', auto' if s['dt_auto'] else ''})",
        f"fragments ({s['n_fragments']}): " + " ".join(map(str, s["fragment_lengths"])),
        f"broken fraction: {s['broken_fraction']:.4g} ({s['n_broken']} of {s['n'] - 1} bridges);"
        f" first fragment: {s['first_fragment_length']} spheres",
        "front velocity: " + (f"{v:.5g} m/s" if v is not None else "not reached")
        + f" (eps = {s['front_eps_default']:g}, {s['front_criterion']}); linear theory "
        f"v* = {s['front_velocity_linear']:.5g} m/s" + _slope_text(s),
        f"wall time: {s['wall_time_s']:.3g} s",
    ]
    lines += [f"note: {n}" for n in s["notes"]]
    if out_dir is not None:
        lines.append(f"output: {out_dir}")
    return "\n".join(lines)
