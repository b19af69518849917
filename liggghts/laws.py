"""LIGGGHTS 3.8.0's own liquid-bridge models as it evaluates them, and the numbers of a
chain deck on them (cgs units): washino/capillary/viscous and easo/capillary/viscous.

What LIGGGHTS does differs from its documentation in several places (docs/liggghts.md,
"Documentation and source discrepancies"); the functions here follow the source, as
measured by the two-sphere tests.
"""
import dataclasses
import math

import numpy as np

import capillary
import hertz
from errors import ParameterError
from model import parameters

MODELS = ("washino", "easo")
COHESION = {"washino": "washino/capillary/viscous", "easo": "easo/capillary/viscous"}
CAPILLARY_OF = {"washino": "rabinovich", "easo": "soulie"}  # the law LIGGGHTS applies

# cgs: the unit system in which LIGGGHTS's own models handle these micro-spheres (SI fails,
# docs/liggghts.md)
CM, DYN, BARYE, DYN_PER_CM, G_PER_CM3, CM3 = 100.0, 1e5, 10.0, 1000.0, 1e-3, 1e6
# LIGGGHTS writes 1000 (4/3) pi r^3 as this literal (cohesion_model_*_capillary_viscous.h)
LIGGGHTS_4000_3 = 1333.333333
TOUCH_OVERLAP = 1e-9          # m, overlap of the easo touch-then-separate start
WASHINO_LB_FRACTION = 0.5     # lbVolumeFraction: V_bond = 0.5 (V_i + V_j) = V_i


def effective_angle(theta_entered_deg):
    """The angle (rad) LIGGGHTS 3.8.0 uses for two spheres of one type entered at
    theta_entered_deg: 0.5 theta_i theta_j (radians), not the documented mean."""
    t = theta_entered_deg * math.pi / 180.0
    return 0.5 * t * t


def entered_angle_deg(theta):
    """The contactAngle (degrees) to enter so that LIGGGHTS 3.8.0 uses theta (rad)."""
    return math.degrees(math.sqrt(2.0 * theta))


def soulie_force(S, V, R, theta, gamma):
    """Capillary force (N) of LIGGGHTS's easo/capillary/viscous (Soulie et al. 2006, eqs.
    13-14) for two spheres of radius R, bridge volume V, angle theta (rad); S <= 0: the
    contact value LIGGGHTS applies (no gap dependence)."""
    S = np.asarray(S, dtype=float)
    vs = V / R ** 3
    a = -1.1 * vs ** -0.53
    b = (-0.148 * math.log(vs) - 0.96) * theta * theta - 0.0082 * math.log(vs) + 0.48
    c = 0.0018 * math.log(vs) + 0.078
    out = math.pi * gamma * R * (np.exp(a * np.maximum(S, 0.0) / R + b) + c)
    return out[()] if out.ndim == 0 else out


def washino_force(S, V, R, theta, gamma):
    """Capillary force (N) of LIGGGHTS's washino/capillary/viscous: Rabinovich 2005 with
    r_eff = R/2 (capillary.rabinovich_force); S <= 0: LIGGGHTS's contact branch
    2 pi r_eff gamma cos(theta) (1 - S sqrt(pi r_eff / (2 V))) (Rabinovich eq. A11)."""
    S = np.asarray(S, dtype=float)
    r_eff = 0.5 * R
    sep = S > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        f_sep = capillary.force(np.where(sep, S, 1.0), "rabinovich", V, r_eff, theta, gamma)
    f_con = 2 * math.pi * r_eff * gamma * math.cos(theta) * (
        1 - S * math.sqrt(math.pi * r_eff / (2 * V)))
    out = np.where(sep, f_sep, f_con)
    return out[()] if out.ndim == 0 else out


LAWS = {"washino": washino_force, "easo": soulie_force}



@dataclasses.dataclass(frozen=True)
class Setup:
    """A LIGGGHTS chain: the model, the numbers of its deck (cgs) and the derived values of
    the law LIGGGHTS applies (SI, in `derived`)."""
    model: str
    derived: object              # parameters.Derived with LIGGGHTS's law and rupture distance
    R: float                     # cm
    x: tuple                     # cm, initial centres
    theta_entered_deg: float
    theta_eff: float             # rad, what LIGGGHTS uses
    liquid_content: float        # surfaceLiquidContentInitial as LIGGGHTS stores it (fraction)
    lb_fraction: float           # lbVolumeFraction (washino)
    bond1000: float              # LIGGGHTS's volBond1000 (1000 V_bond in cm^3)
    bridge_volume: float         # m^3, V_bond
    S_r: float                   # cm, LIGGGHTS's distMax
    max_separation_ratio: float
    restitution: float
    young: float                 # dyn/cm^2
    density: float               # g/cm^3
    gamma: float                 # dyn/cm
    dt: float                    # s
    k_max: int                   # the step at which t >= t_max
    exact: bool                  # positions exact multiples of the spacing, in m and cm


def _vol1000(R, content):
    """LIGGGHTS's volLi1000 = 1333.333333 pi r^3 content, in its order of operations."""
    return LIGGGHTS_4000_3 * math.pi * R * R * R * content


def bridge_liquid(model, V_cm3, R):
    """(liquid content, lbVolumeFraction, volBond1000): the per-sphere liquid whose bridge
    LIGGGHTS makes V_cm3 (cm^3) big.

    The content is a fraction of the sphere volume (the documentation says percent) and
    LIGGGHTS stores it through sprintf("%e"), 7 digits: it is rounded here the same way.
    washino: V_bond = lbVolumeFraction (V_i + V_j) (modifyLbVolume on), and the fraction
    absorbs the rounding; easo: V_bond = sum of 0.5 V_i (1 - sqrt(1 - R_j^2/(R_i + R_j)^2)),
    a fixed geometry, so V_bond is V_cm3 to 7 digits.
    """
    if model == "washino":
        f = WASHINO_LB_FRACTION
        content = float("%e" % (V_cm3 * 1000.0 / (2.0 * f * _vol1000(R, 1.0))))
        vl = _vol1000(R, content)
        f = V_cm3 * 1000.0 / (vl + vl)
        return content, f, (vl + vl) * f
    share = 1.0 - math.sqrt(1.0 - R * R / ((R + R) * (R + R)))
    content = float("%e" % (V_cm3 * 1000.0 / (2.0 * 0.5 * share * _vol1000(R, 1.0))))
    a = 0.5 * _vol1000(R, content) * share
    return content, None, a + a


def prepare(params, derived, output, model):
    """The Setup of a run (ParameterError for input LIGGGHTS cannot run)."""
    if params.poisson < 0:
        raise ParameterError("--poisson", f"{params.poisson!r}: LIGGGHTS requires "
                             "0 <= poissonsRatio <= 0.5", "0 <= nu < 0.5")
    R = params.radius * CM
    theta_in = entered_angle_deg(derived.theta)
    theta_eff = effective_angle(theta_in)
    content, lb, bond1000 = bridge_liquid(model, params.volume * CM3, R)
    if not bond1000 >= 1e-14:  # hard-coded in both models: smaller bridges pull with 0
        raise ParameterError("--volume", f"{params.volume!r} m^3: LIGGGHTS ignores bridges "
                             "below 1e-17 cm^3 (volBond1000 < 1e-14, hard-coded)",
                             "V >= 1e-23 m^3")
    s_r = (1.0 + 0.5 * theta_eff) * math.cbrt(bond1000) * 0.1  # LIGGGHTS's distMax (cm)
    V = bond1000 / 1000.0 / CM3
    law = LAWS[model]
    S_r = s_r / CM
    grid = np.linspace(0.0, S_r, 4001)
    forces = law(np.maximum(grid, S_r * 1e-12), V, params.radius, theta_eff, params.gamma)
    work = float(np.trapz(forces, grid))
    F0 = float(law(derived.S0, V, params.radius, theta_eff, params.gamma))
    f_contact = float(law(0.0, V, params.radius, theta_eff, params.gamma))
    v_ref = math.sqrt(2.0 * work / derived.m_eff)
    t_c = float(hertz.contact_time(v_ref, derived.rho, derived.m_eff))
    dt = t_c / parameters.DT_FRACTION if params.dt is None else params.dt
    dt_limit = t_c / parameters.DT_LIMIT_FRACTION
    if not dt <= dt_limit:
        raise ParameterError("--dt", f"{dt!r} s is above the stability limit",
                             f"0 < dt <= {dt_limit:.4g} s (Hertz contact time / "
                             f"{parameters.DT_LIMIT_FRACTION} for LIGGGHTS's {model} bridge)")
    if not 0 < derived.S0 < S_r:
        raise ParameterError("--alpha", f"S0 = {derived.S0!r} m is not below LIGGGHTS's "
                             f"rupture distance {S_r!r} m", "alpha > 1")
    if not all(map(math.isfinite, (work, F0, f_contact, t_c))) or not F0 > 0:
        raise ParameterError("--volume", f"LIGGGHTS's {model} law is not finite here "
                             f"(F0 = {F0!r} N)", "physical V, R and theta")
    try:
        e = (1.0 if params.dissipation == 0 else
             float(hertz.restitution(params.dissipation, v_ref, derived.rho, derived.m_eff)))
    except RuntimeError:  # the collision never ends: overdamped
        raise ParameterError("--dissipation", f"{params.dissipation!r} s: no restitution at "
                             f"{v_ref:.4g} m/s (overdamped)", "a smaller A") from None
    if not e > 0.05:
        raise ParameterError("--dissipation", f"{params.dissipation!r} s: restitution {e:.4g} "
                             f"at {v_ref:.4g} m/s", "a smaller A: LIGGGHTS requires "
                             "0.05 < coefficientRestitution <= 1")
    d = dataclasses.replace(derived, S_r=S_r, alpha=S_r / derived.S0, F0=F0,
                            contact_force=f_contact, work=work, v_ref=v_ref, t_contact=t_c,
                            dt=dt, dt_limit=dt_limit)
    parameters.check_work(params, d, output.max_work)
    x_m = parameters.initial_positions(params, derived)
    x = tuple(float(v) * CM for v in x_m)
    exact = all(a / CM == b for a, b in zip(x, x_m.tolist()))
    return Setup(model=model, derived=d, R=R, x=x, theta_entered_deg=theta_in,
                 theta_eff=theta_eff, liquid_content=content, lb_fraction=lb,
                 bond1000=bond1000, bridge_volume=V, S_r=s_r,
                 max_separation_ratio=1.0 + s_r / R, restitution=min(e, 1.0),
                 young=params.young * BARYE, density=params.density * G_PER_CM3,
                 gamma=params.gamma * DYN_PER_CM, dt=dt, k_max=time_limit_step(params.t_max, dt),
                 exact=exact)


def time_limit_step(t_max, dt):
    """The first step k with k dt >= t_max (the engines' time-limit test), at least 1."""
    k = max(1, math.ceil(t_max / dt))
    while (k - 1) * dt >= t_max and k > 1:
        k -= 1
    while k * dt < t_max:
        k += 1
    return k
