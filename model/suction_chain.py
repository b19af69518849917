"""The paper's chain on a suction-controlled capillary law (YADE's, engine "yade-capillarity").

YADE's Law2_ScGeom_CapillaryPhys_Capillarity holds the suction (capillary
pressure) fixed: a bridge's volume follows the suction and the gap, and the
bridge breaks at the stability limit at that suction, where the capillary
files end. The paper's bridges hold a volume V instead. This module chooses
the suction that gives the paper's volume at the initial gap S0 (the
project's exact volume-controlled Young-Laplace bridge of volume V at S0,
young_laplace.bridge, has that Laplace pressure), writes the run's capillary
files around it (capillary_files.py), and derives the run's quantities from
the force curve YADE applies at that suction (parameters.derive with that
table): F0, the contact force, the work of rupture, the time step.

The initial gaps and alpha stay the paper's (S0 = S_r / alpha, S_r Willett's),
so that the chains compare at the same geometry; `Setup` records where the
bridges actually break (S_r_suction) and what alpha means then
(S_r_suction / S0). A suction >= 0 is needed (YADE's law and files hold no
other): the bridge of volume V at S0 must be concave, which it is for
alpha >= alpha_min (`min_alpha`); smaller alphas are refused.
"""
import dataclasses
import functools
import math

import numpy as np

import capillary_files as cf
import suction_bridge as sb
import young_laplace
from errors import ParameterError

from . import parameters

CAPILLARY = "young-laplace"   # what the files hold: the only --capillary this engine runs
RUPTURE = "willett"           # alpha's reference: the paper's initial gaps
GEOMETRY_LAW = "willett-analytic"  # a closed-form law valid everywhere: derives the geometry
# the run's M(r=1): the gap nodes YADE interpolates the chain's force between
RUN_GRID = cf.Grid(distances=401, suctions=6, u_max=100.0, limit_rows=False)
# the other ratios, which no pair of the chain uses (YADE loads all ten files)
OTHER_GRID = cf.Grid(distances=5, suctions=3, u_max=10.0, limit_rows=False)


@dataclasses.dataclass(frozen=True)
class Setup:
    """The suction of a chain and the curve YADE applies at it (SI unless starred).

    u_star: suction R/gamma; suction: Pa (the law's capillaryPressure); S0: m;
    V0: m^3, the volume YADE's files give at S0 (the paper's V); S_r_suction: m, the
    stability limit at this suction (the exact fold), where bridges break;
    S_r_yade: m, the gap node just beyond it where YADE's table ends; V_rupture:
    m^3, the volume of the bridge at the stability limit; alpha_suction: S_r_suction
    / S0; F_prime: N/m, dF/dS of the exact curve at S0; table: (2, N) gap (m) /
    force (N) of YADE's piecewise-linear force at this suction, exactly (the nodes
    of M(r=1) up to S_r_yade, where it is 0); files: {name: text} of the run's ten
    capillary files; grid: the Grid of M(r=1).
    """
    u_star: float
    suction: float
    S0: float
    V0: float
    S_r_suction: float
    S_r_yade: float
    V_rupture: float
    alpha_suction: float
    F_prime: float
    table: np.ndarray = dataclasses.field(repr=False, compare=False)
    files: dict = dataclasses.field(repr=False, compare=False)
    grid: cf.Grid = None

    def to_dict(self):
        return {"u_star": self.u_star, "suction_Pa": self.suction, "S0": self.S0,
                "V0": self.V0, "S_r_suction": self.S_r_suction, "S_r_yade": self.S_r_yade,
                "V_rupture": self.V_rupture, "alpha_suction": self.alpha_suction,
                "F_prime_at_S0": self.F_prime, "table_nodes": int(self.table.shape[1]),
                "grid_r1": dataclasses.asdict(self.grid),
                "generator": cf.generator_version()}


def geometry(params):
    """Derived quantities of the chain's geometry (S_r, spacing, S0, alpha, masses):
    those of parameters.derive, which do not depend on the law."""
    return parameters.derive(dataclasses.replace(params, capillary=GEOMETRY_LAW))


def laplace_suction(S, V, R, theta, gamma):
    """The suction (Pa, > 0 for a concave bridge) of the volume-controlled bridge of
    volume V at gap S (young_laplace.bridge); None beyond its rupture distance."""
    try:
        return -young_laplace.bridge(S, V, R, theta, gamma).laplace_pressure
    except young_laplace.NoBridgeSolution:
        return None


@functools.lru_cache(maxsize=32)
def min_alpha(V, R, theta, gamma, S_r):
    """The smallest alpha = S_r / S0 at which the bridge of volume V at S0 has a
    suction >= 0 (Laplace pressure <= 0): a bridge YADE's law can hold."""
    from scipy.optimize import brentq
    S_fold = young_laplace.rupture_distance(V, R, theta)
    hi = S_fold * (1 - 1e-9)
    f = lambda S: -young_laplace.bridge(S, V, R, theta, gamma).laplace_pressure  # noqa: E731
    if f(hi) >= 0:
        return S_r / hi
    lo = hi
    while f(lo) < 0:
        lo *= 0.5
        if lo < 1e-6 * S_fold:
            return math.inf
    return S_r / brentq(f, lo, hi, xtol=1e-15 * S_fold, rtol=1e-13)


def _refuse_alpha(params, g, why):
    a_min = min_alpha(params.volume, params.radius, g.theta, params.gamma, g.S_r)
    raise ParameterError(
        "--alpha", f"{params.alpha!r}: {why}; YADE's capillary law needs a suction > 0, i.e. "
        f"a concave bridge of the volume at S0 (Laplace pressure < 0)",
        f"alpha > {a_min:.6g} for V = {params.volume:g} m^3, R = {params.radius:g} m, "
        f"theta = {params.theta_deg:g} deg" if math.isfinite(a_min) else
        "none: this volume is never concave")


@functools.lru_cache(maxsize=16)
def setup(params):
    """The Setup of a chain (ChainParams, validated); ParameterError if YADE's law cannot
    hold the paper's bridge at S0 (a suction <= 0) or the files cannot be made."""
    if params.capillary != CAPILLARY or params.rupture != RUPTURE:
        raise ParameterError("--capillary", f"{params.capillary} with --rupture "
                             f"{params.rupture}", f"--capillary {CAPILLARY} --rupture {RUPTURE}")
    g = geometry(params)
    R, V, theta, gamma = params.radius, params.volume, g.theta, params.gamma
    suction = laplace_suction(g.S0, V, R, theta, gamma)
    if suction is None:
        _refuse_alpha(params, g, f"S0 = {g.S0:.6g} m is beyond the largest gap a bridge of this "
                      f"volume spans ({young_laplace.rupture_distance(V, R, theta):.6g} m)")
    if not suction > 0:
        _refuse_alpha(params, g, f"the bridge of V = {V:g} m^3 at S0 = {g.S0:.6g} m has a "
                      f"Laplace pressure of {-suction:.6g} Pa >= 0")
    u = suction * R / gamma
    d_fold, D_fold, V_fold = sb.fold(1.0, theta, u)
    grid = dataclasses.replace(RUN_GRID, sharp_suctions=(u,), extra_distances=(g.S0 / R,),
                               u_max=max(RUN_GRID.u_max, 4.0 * u))
    tables = {}
    for ratio in cf.RATIOS:
        tables[ratio] = cf.build_table(ratio, theta, grid if ratio == "1" else OTHER_GRID)
    t1 = tables["1"]
    gaps, forces = cf.force_curve(t1, u)
    end = cf.rupture_gap(t1, u)
    table = np.vstack([gaps * R, forces * 2.0 * math.pi * gamma * R])
    V0 = float(cf.interpolate_table(t1, g.S0 / R, u)[0] * R ** 3)
    # the exact curve's slope at S0, by a central difference of the exact solver
    h = 1e-4 * g.S0 / R
    Fp = sb.stable(1.0, theta, u, np.array([g.S0 / R - h, g.S0 / R + h])).F
    F_prime = float((Fp[1] - Fp[0]) / (2 * h) * 2.0 * math.pi * gamma)
    return Setup(u_star=u, suction=suction, S0=g.S0, V0=V0, S_r_suction=D_fold * R,
                 S_r_yade=float(end) * R, V_rupture=V_fold * R ** 3,
                 alpha_suction=D_fold * R / g.S0, F_prime=F_prime, table=table,
                 files={cf.file_name(r): cf.render(t) for r, t in tables.items()}, grid=grid)


def derive(params):
    """parameters.derive with the force curve YADE applies at the chain's suction."""
    return parameters.derive(params, table=setup(params).table)


