"""Capillary force of a pendular liquid bridge between two identical spheres.

All functions take SI quantities: S surface gap (m; S <= 0 means contact),
V bridge liquid volume (m^3), R sphere radius (m), theta contact angle (rad),
gamma surface tension (N/m). They broadcast like numpy and return the
attractive force in N (>= 0). Model: SPEC.md sections 3 and 4.

One record per law (`Law`, in the registry `LAWS`; its code is its index):
its coefficients (`prepare`), its force for S > 0 as plain arithmetic on
them, its slope dF/dS, its label and colour, whether numba compiles it and
whether its arithmetic is + - * / and sqrt only (then numpy and compiled code
round identically). Every consumer iterates the registry or asks `law(name)`,
which refuses an unknown law; `register` adds one. The numpy functions call a
law's force on arrays; the compiled engines build their dispatch on the law
code from the registry (`dispatch_source`).
"""
import math
import warnings
from dataclasses import dataclass
from typing import Callable

import numpy as np

import young_laplace  # module level: no function-level import (cascade_bridges.py)
from errors import ExtrapolationWarning, ParameterError

N_COEFFS = 6

# Fit domain of Bagheri et al. (2024): 1e-6 <= V/R^3 <= 0.1, 0 <= theta <= 50 deg.
BAGHERI_V_RANGE = (1e-6, 0.1)
BAGHERI_THETA_MAX = math.radians(50.0)
_DOMAIN_RTOL = 1e-9  # V/R^3 = 0.1 computed in floating point may be 0.1 + 1 ulp
_warned = set()


def _check_physical(V, R, theta, gamma=None):
    """Raise ParameterError for non-physical input (one line, names the argument)."""
    checks = [("V", V, "finite, > 0 m^3"), ("R", R, "finite, > 0 m")]
    for name, value, valid in checks:
        a = np.asarray(value, dtype=float)
        if not np.all(np.isfinite(a)) or np.any(a <= 0):
            raise ParameterError(name, f"got {value!r}", valid)
    with np.errstate(all="ignore"):
        v = np.asarray(V, dtype=float) / np.asarray(R, dtype=float) ** 3
    if not np.all(np.isfinite(v)) or np.any(v <= 0):
        raise ParameterError("V/R^3", "not a finite positive number", "finite, > 0")
    if gamma is not None:
        g = np.asarray(gamma, dtype=float)
        if not np.all(np.isfinite(g)) or np.any(g < 0):
            raise ParameterError("gamma", f"got {gamma!r}", "finite, >= 0 N/m")
    t = np.asarray(theta, dtype=float)
    if not np.all(np.isfinite(t)) or np.any(t < 0) or np.any(t >= math.pi / 2):
        raise ParameterError("theta", f"got {theta!r} rad", "0 <= theta < pi/2 rad")


def in_bagheri_domain(V, R, theta):
    """True where (V/R^3, theta) lies inside the fit domain of the Bagheri law."""
    v = np.asarray(V, dtype=float) / np.asarray(R, dtype=float) ** 3
    lo, hi = BAGHERI_V_RANGE
    return ((v >= lo * (1 - _DOMAIN_RTOL)) & (v <= hi * (1 + _DOMAIN_RTOL))
            & (np.asarray(theta) <= BAGHERI_THETA_MAX * (1 + _DOMAIN_RTOL)))


def check_bagheri_domain(V, R, theta):
    """Warn once per (V/R^3, theta) with ExtrapolationWarning outside the fit domain."""
    inside = in_bagheri_domain(V, R, theta)
    if np.all(inside):
        return True
    v = np.broadcast_to(np.asarray(V, float) / np.asarray(R, float) ** 3, inside.shape)
    t = np.broadcast_to(np.asarray(theta, float), inside.shape)
    for vi, ti in {(float(a), float(b)) for a, b in zip(v[~inside].ravel(), t[~inside].ravel())}:
        if (vi, ti) not in _warned:
            _warned.add((vi, ti))
            warnings.warn(
                f"Bagheri capillary law used outside its fit domain: V/R^3 = {vi:.4g}, "
                f"theta = {math.degrees(ti):.4g} deg (fitted for 1e-6 <= V/R^3 <= 0.1, "
                "0 <= theta <= 50 deg)", ExtrapolationWarning, stacklevel=3)
    return False


RUPTURE_MODELS = ("willett", "lian", "young-laplace")


def rupture_distance(V, R, theta, model="willett"):
    """Rupture distance S_r (m), full surface gap at which a bridge breaks.

    model="willett": Willett et al., Langmuir 16, 9396 (2000), eq. 15, in
    dimensional form S_r = (1 + theta/2) (V^(1/3) + V^(2/3) / (10 R))
    (SPEC.md section 3; the same expression as YADE's ViscElCapPhys.sCrit).
    model="lian": Lian, Thornton & Adams, J. Colloid Interface Sci. 161, 138
    (1993), S_r = (1 + theta/2) V^(1/3). model="young-laplace": the largest gap
    with a stable Young-Laplace bridge (young_laplace.rupture_distance).
    """
    if model not in RUPTURE_MODELS:
        raise ParameterError("model", f"unknown rupture model {model!r}", ", ".join(RUPTURE_MODELS))
    _check_physical(V, R, theta)
    if model == "young-laplace":
        return young_laplace.rupture_distance(V, R, theta)
    V, R, theta = (np.asarray(a, dtype=float) for a in (V, R, theta))
    cube = np.cbrt(V)
    if model == "willett":
        out = (1 + 0.5 * theta) * (cube + cube * cube / (10 * R))
    else:
        out = (1 + 0.5 * theta) * cube
    return out[()] if out.ndim == 0 else out


def bagheri_coefficients(v, theta):
    """Dimensionless coefficients of Bagheri et al. (2024), eqs. 24-30.

    v = V/R^3, theta in rad. Returns (f0, a_s, b_s, c) with the contact force
    F_c(0) = f0 * gamma * R and the shape (1 + a_s s)/(1 + c b_s a_s s + c b_s s^2),
    s = S/S_r. Coefficients as in MercuryDPM's LiquidBridgeBagheriInteraction.
    """
    a = 0.4158 * v ** 0.2835 + 0.6474
    b = -0.2087 * v ** 0.3113 + 2.267
    f0 = 2 * math.pi * (1 - 0.3823 * v ** 0.2586) * (1 - a * np.sin(theta) ** b)
    a_s = -0.3319 * v ** 0.4974 + 0.6717 * v ** 0.1995
    b_s = 13.84 * v ** -0.3909 - 12.11 * v ** -0.3945
    lnv = np.log(v)
    c = ((-0.007815 * lnv * lnv - 0.2105 * lnv - 1.426) * theta ** 3
         + (-1.78 * v ** 0.8351 + 0.6669 * v ** -0.01391) * theta + 1)
    return f0, a_s, b_s, c


def willett_coefficients(v, theta):
    """f1..f4 of the full Willett et al. (2000) fit (their appendix), as in
    YADE's Law2_ScGeom_ViscElCapPhys_Basic::Willett_numeric_f. v = V/R^3."""
    t1, t2, lv = theta, theta * theta, np.log(v)
    f1 = ((-0.44507 + 0.050832 * t1 - 1.1466 * t2) + (-0.1119 - 0.000411 * t1 - 0.1490 * t2) * lv
          + (-0.012101 - 0.0036456 * t1 - 0.01255 * t2) * lv * lv
          + (-0.0005 - 0.0003505 * t1 - 0.00029076 * t2) * lv * lv * lv)
    f2 = ((1.9222 - 0.57473 * t1 - 1.2918 * t2) + (-0.0668 - 0.1201 * t1 - 0.22574 * t2) * lv
          + (-0.0013375 - 0.0068988 * t1 - 0.01137 * t2) * lv * lv)
    f3 = ((1.268 - 0.01396 * t1 - 0.23566 * t2) + (0.198 + 0.092 * t1 - 0.06418 * t2) * lv
          + (0.02232 + 0.02238 * t1 - 0.009853 * t2) * lv * lv
          + (0.0008585 + 0.001318 * t1 - 0.00053 * t2) * lv * lv * lv)
    f4 = ((-0.010703 + 0.073776 * t1 - 0.34742 * t2) + (0.03345 + 0.04543 * t1 - 0.09056 * t2) * lv
          + (0.0018574 + 0.004456 * t1 - 0.006257 * t2) * lv * lv)
    return f1, f2, f3, f4


# --- the laws, each as coefficients, a force for S > 0 and a slope dF/dS --------------------
# force(S, c, table) and slope(S, c, table, V, R, theta, gamma) work on scalars (numba
# compiles `force`) and on numpy arrays; c holds the N_COEFFS per-run coefficients.

def _bagheri_prepare(V, R, theta, gamma, _table):
    f0, a_s, b_s, cc = bagheri_coefficients(V / R ** 3, theta)
    c = np.zeros(N_COEFFS)
    c[:5] = f0 * gamma * R, rupture_distance(V, R, theta), a_s, cc * b_s * a_s, cc * b_s
    return c, c[0]


def _bagheri_force(S, c, table):
    # c = F_c(0), S_r, a_s, c*b_s*a_s, c*b_s   (Bagheri et al. 2024, eq. 27)
    s = S / c[1]
    return c[0] * (1.0 + c[2] * s) / (1.0 + c[3] * s + c[4] * s * s)


def _bagheri_slope(S, c, table, V, R, theta, gamma):
    # F = F0 (1 + a s) / (1 + B s + C s^2), s = S/S_r; c = F0, S_r, a, B, C
    s = S / c[1]
    den = 1.0 + c[3] * s + c[4] * s * s
    num = c[2] * den - (1.0 + c[2] * s) * (c[3] + 2.0 * c[4] * s)
    return c[0] / c[1] * num / (den * den)


def _willett_numeric_prepare(V, R, theta, gamma, _table):
    f1, f2, f3, f4 = willett_coefficients(V / R ** 3, theta)
    if not (f4 < 0 or (f4 == 0 and f3 > 0)):
        raise ParameterError("V", "Willett fit has no finite contact limit here",
                             "the fit's domain, V/R^3 <= 0.1")
    c = np.array([2 * math.pi * R * gamma, math.sqrt(V / R), f1, f2, f3, f4])
    return c, c[0] * math.exp(f1)


def _willett_numeric_force(S, c, table):
    # c = 2 pi R gamma, sqrt(V/R), f1, f2, f3, f4; Willett 2000 appendix
    ls = np.log((S / 2.0) / c[1])
    return c[0] * np.exp(c[2] - c[3] * np.exp(c[4] * ls + c[5] * ls * ls))


def _willett_numeric_slope(S, c, table, V, R, theta, gamma):
    # F = c0 exp(f1 - f2 exp(f3 l + f4 l^2)), l = ln(S / (2 sqrt(V/R)))
    ls = np.log((S / 2.0) / c[1])
    inner = c[3] * np.exp(c[4] * ls + c[5] * ls * ls)
    return -_willett_numeric_force(S, c, table) * inner * (c[4] + 2 * c[5] * ls) / S


def _willett_analytic_prepare(V, R, theta, gamma, _table):
    c = np.zeros(N_COEFFS)
    c[:2] = 2 * math.pi * R * gamma * math.cos(theta), math.sqrt(V / R)
    return c, c[0]


def _willett_analytic_force(S, c, table):
    # c = 2 pi R gamma cos(theta), sqrt(V/R); Willett 2000 eqs. 12-13
    sp = (S / 2.0) / c[1]
    return c[0] / (1.0 + 2.1 * sp + 10.0 * sp * sp)


def _willett_analytic_slope(S, c, table, V, R, theta, gamma):
    # F = c0 / (1 + 2.1 s + 10 s^2), s = S / (2 sqrt(V/R))
    sp = (S / 2.0) / c[1]
    den = 1.0 + 2.1 * sp + 10.0 * sp * sp
    return -c[0] * (2.1 + 20.0 * sp) / (2.0 * c[1] * den * den)


def _rabinovich_prepare(V, R, theta, gamma, _table):
    c = np.zeros(N_COEFFS)
    c[:4] = 2 * math.pi * R * gamma, 2 * V / (math.pi * R), R, theta
    # S -> 0+: dsp -> sqrt(V / (2 pi R)) so S/(2 dsp) -> 0, and the filling
    # angle tends to (2V / (pi R^3))^(1/4), not to 0 as YADE's S == 0 branch has it
    fill0 = (2 * V / (math.pi * R ** 3)) ** 0.25
    return c, c[0] * (math.cos(theta) + math.sin(fill0) * math.sin(theta + fill0))


def _rabinovich_force(S, c, table):
    # c = 2 pi R gamma, 2V/(pi R), R, theta; Rabinovich 2005 eqs. 19, 20, A3, where
    # S (sqrt(1 + 2V/(pi R S^2)) - 1) is written as 2V/(pi R) / (sqrt(S^2 + 2V/(pi R)) + S)
    # so that it neither cancels at large S nor overflows at tiny S
    u = c[1] / (np.sqrt(S * S + c[1]) + S)
    fill = np.sqrt(u / c[2])
    return c[0] * np.cos(c[3]) / (1.0 + S / u) + c[0] * np.sin(fill) * np.sin(c[3] + fill)


def _rabinovich_slope(S, c, table, V, R, theta, gamma):
    # F = c0 cos(t) / (1 + S/u) + c0 sin(f) sin(t + f), with r = sqrt(S^2 + c1),
    # u = c1 / (r + S), f = sqrt(u / R); then du/dS = -u/r and df/dS = -f / (2 r)
    r = np.sqrt(S * S + c[1])
    u = c[1] / (r + S)
    fill = np.sqrt(u / c[2])
    g = 1.0 + S / u
    return (-c[0] * np.cos(c[3]) * (r + S) / (u * r * g * g)
            - c[0] * np.sin(c[3] + 2.0 * fill) * fill / (2.0 * r))


def _tabulated_prepare(V, R, theta, gamma, table):
    table = np.ascontiguousarray(table, dtype=float)
    if table.ndim != 2 or table.shape[0] != 2 or table.shape[1] < 2 or table[0, 0] != 0:
        raise ParameterError("table", "not a (2, N) gap/force table starting at S = 0",
                             "shape (2, N >= 2), table[0, 0] == 0")
    return np.zeros(N_COEFFS), float(table[1, 0])


def _tabulated_force(S, c, table):
    # table[0] = gap grid (m, ascending, from 0), table[1] = forces (N);
    # piecewise-linear interpolation, constant beyond the last grid point
    grid, values = table[0], table[1]
    j = np.minimum(np.searchsorted(grid, S, side="right") - 1, grid.size - 2)
    w = np.minimum((S - grid[j]) / (grid[j + 1] - grid[j]), 1.0)
    return values[j] * (1.0 - w) + values[j + 1] * w


def _young_laplace_curve(S, V, R, theta, gamma):
    return young_laplace.force_curve(S, V, R, theta, gamma)


def _young_laplace_slope(S, c, table, V, R, theta, gamma):
    # the slope of the exact force curve, not of its piecewise-linear table
    S = np.asarray(S, dtype=float)
    out = young_laplace.force_slope(np.atleast_1d(S), V, R, theta, gamma).reshape(S.shape)
    return out[()] if out.ndim == 0 else out


@dataclass(frozen=True)
class Law:
    """One capillary law: everything a consumer needs, in one record.

    name: the value of --capillary; label: its name and source (figures, report);
    colour: its matplotlib colour in every figure; prepare(V, R, theta, gamma,
    table) -> (coefficients, contact force F_c(0) in N); force(S, c, table) -> N,
    the force of an intact bridge at S > 0 (plain arithmetic: numba compiles it);
    slope(S, c, table, V, R, theta, gamma) -> dF/dS in N/m at S > 0; bitwise: only
    + - * / and sqrt, so numpy and compiled code give the same bits; compiles:
    numba compiles `force` (the fast engine can run the law); curve: for a law
    that interpolates a gap/force table (`table`), curve(S, V, R, theta, gamma)
    gives the forces (N) the table samples.
    """
    name: str
    label: str
    colour: str
    prepare: Callable
    force: Callable
    slope: Callable
    bitwise: bool
    compiles: bool = True
    curve: Callable = None

    @property
    def tabulated(self):
        return self.curve is not None


# The registry, in code order. An entry here is all a new law needs.
LAWS = [
    Law("bagheri", "Bagheri 2024 (paper's law)", "k", _bagheri_prepare, _bagheri_force,
        _bagheri_slope, bitwise=True),
    Law("willett-numeric", "Willett 2000, full fit", "tab:blue", _willett_numeric_prepare,
        _willett_numeric_force, _willett_numeric_slope, bitwise=False),
    Law("willett-analytic", "Willett 2000, analytic", "tab:orange", _willett_analytic_prepare,
        _willett_analytic_force, _willett_analytic_slope, bitwise=True),
    Law("rabinovich", "Rabinovich 2005", "tab:red", _rabinovich_prepare, _rabinovich_force,
        _rabinovich_slope, bitwise=False),
    Law("young-laplace", "Young-Laplace, exact (tabulated)", "tab:green", _tabulated_prepare,
        _tabulated_force, _young_laplace_slope, bitwise=True, curve=_young_laplace_curve),
]


def names():
    """The names of every registered law, in code order."""
    return tuple(entry.name for entry in LAWS)


def code(name):
    """The code (registry index) of law `name`; ParameterError if there is none."""
    for i, entry in enumerate(LAWS):
        if entry.name == name:
            return i
    raise ParameterError("law", f"unknown capillary law {name!r}", ", ".join(names()))


def law(key):
    """The Law record of a name or a code; ParameterError for an unknown one."""
    if isinstance(key, str):
        return LAWS[code(key)]
    if isinstance(key, (int, np.integer)) and 0 <= key < len(LAWS):
        return LAWS[key]
    raise ParameterError("law", f"unknown capillary law code {key!r}", ", ".join(names()))


def register(entry):
    """Add a Law to the registry; returns its code. Its name must be new."""
    if not isinstance(entry, Law):
        raise ParameterError("law", f"not a capillary.Law: {entry!r}", "a capillary.Law record")
    if entry.name in names():
        raise ParameterError("law", f"{entry.name!r} is registered already", "a new name")
    LAWS.append(entry)
    return len(LAWS) - 1


BAGHERI, WILLETT_NUMERIC, WILLETT_ANALYTIC, RABINOVICH, TABULATED = map(
    code, ("bagheri", "willett-numeric", "willett-analytic", "rabinovich", "young-laplace"))


def separated_kernel(S, law, c, table):
    """Force (N) of an intact bridge at gap S > 0 for law code `law` (numpy).

    `c` holds the per-run coefficients from `prepare`, `table` the force table
    of a tabulated law (ignored otherwise). S must be > 0: contact (S <= 0)
    is handled by the caller with `prepare`'s contact value.
    """
    return LAWS[law].force(S, c, table)


def table(law, V, R, theta, gamma, S_max, points):
    """(2, points) gap/force table of a tabulated law on 0..S_max (m), None for a law
    without one; ParameterError if the law has no finite force up to S_max."""
    entry = LAWS[code(law)]
    if not entry.tabulated:
        return None
    S = np.linspace(0.0, S_max, points)
    out = np.vstack([S, entry.curve(S, V, R, theta, gamma)])
    if not np.all(np.isfinite(out[1])):
        raise ParameterError("rupture", f"S_r = {S_max:.5g} m is beyond the largest gap at which "
                             f"the {law} bridge exists", "a rupture distance inside it")
    return out


def dispatch_source(codes):
    """Python source of `separated_kernel(S, law, c, table)` as an if-chain over the law
    codes `codes`, calling `_force_<code>(S, c, table)` (globals the caller provides,
    e.g. numba-compiled Law.force); an unlisted code gives NaN, never another law."""
    lines = ["def separated_kernel(S, law, c, table):"]
    for i in codes:
        lines += [f"    if law == {int(i)}:", f"        return _force_{int(i)}(S, c, table)"]
    return "\n".join(lines + ["    return S * math.nan", ""])


def prepare(law, V, R, theta, gamma, table=None):
    """Per-run coefficients of a law: returns (code, c, contact_force, table).

    law: a registered name. The contact force is the S -> 0+ limit of the law,
    used frozen for every S <= 0 (SPEC.md section 6). For a tabulated law
    ("young-laplace"), `table` is a (2, N) array: gaps (m, ascending, first 0)
    and forces (N). Inputs so extreme that the arithmetic fails (overflow, a
    domain error) raise ParameterError, as does a non-finite coefficient.
    """
    entry = LAWS[code(law)]
    try:
        c, f_contact = entry.prepare(V, R, theta, gamma, table)
    except ParameterError:
        raise
    except (ArithmeticError, ValueError) as exc:
        raise ParameterError("V/R^3", f"the {law} law cannot be evaluated for V = {V!r} m^3, "
                             f"R = {R!r} m, theta = {theta!r} rad ({exc})",
                             "physical V, R and theta") from None
    c = np.asarray(c, dtype=float)
    if not (c.shape == (N_COEFFS,) and np.all(np.isfinite(c)) and math.isfinite(f_contact)):
        raise ParameterError("V/R^3", f"the {law} law has non-finite coefficients for "
                             f"V = {V!r} m^3, R = {R!r} m, theta = {theta!r} rad",
                             "physical V, R and theta")
    table = (np.ascontiguousarray(table, dtype=float) if entry.tabulated else np.zeros((2, 2)))
    return code(law), c, float(f_contact), table


def force(S, law, V, R, theta, gamma, table=None):
    """Force (N) of law `law` at gap S (m) with the contact value for S <= 0."""
    code_, c, f_contact, tab = prepare(law, V, R, theta, gamma, table)
    S = np.asarray(S, dtype=float)
    sep = S > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(sep, separated_kernel(np.where(sep, S, 1.0), code_, c, tab), f_contact)
    return out[()] if out.ndim == 0 else out


def _force_public(law, S, V, R, theta, gamma):
    """Validate, then evaluate `force`; material parameters may be arrays."""
    _check_physical(V, R, theta, gamma)
    if law == "bagheri":
        check_bagheri_domain(V, R, theta)
    V, R, theta, gamma = (np.asarray(a, dtype=float) for a in (V, R, theta, gamma))
    if V.ndim == R.ndim == theta.ndim == gamma.ndim == 0:
        return force(S, law, float(V), float(R), float(theta), float(gamma))
    # per-element material parameters: evaluate each distinct combination once
    S, V, R, theta, gamma = np.broadcast_arrays(np.asarray(S, float), V, R, theta, gamma)
    out = np.empty(S.shape)
    for idx in np.ndindex(S.shape):
        out[idx] = force(S[idx], law, V[idx], R[idx], theta[idx], gamma[idx])
    return out


def bagheri_force(S, V, R, theta, gamma):
    """Capillary force (N) of Bagheri, Roy & Poeschel, Comput. Part. Mech. 11,
    2179 (2024), eqs. 24-30 (SPEC.md section 4); contact value for S <= 0.

    Warns once (ExtrapolationWarning) outside 1e-6 <= V/R^3 <= 0.1,
    0 <= theta <= 50 deg. The fit is evaluated as written for S > S_r too;
    rupture is the caller's decision.
    """
    return _force_public("bagheri", S, V, R, theta, gamma)


def willett_numeric_force(S, V, R, theta, gamma):
    """Capillary force (N) of the full Willett et al. (2000) closed form, as
    YADE's ViscElCapMat computes it with CapillarType='Willett_numeric';
    for S <= 0 its S -> 0+ limit 2 pi R gamma exp(f1)."""
    return _force_public("willett-numeric", S, V, R, theta, gamma)


def willett_analytic_force(S, V, R, theta, gamma):
    """Capillary force (N) 2 pi R gamma cos(theta) / (1 + 2.1 s + 10 s^2),
    s = (S/2) sqrt(R/V): Willett et al. (2000) eqs. 12-13, YADE's
    CapillarType='Willett_analytic'."""
    return _force_public("willett-analytic", S, V, R, theta, gamma)


def rabinovich_force(S, V, R, theta, gamma):
    """Capillary force (N) of Rabinovich et al., Langmuir 21, 10992 (2005),
    eqs. 19, 20 and A3, as YADE's CapillarType='Rabinovich' computes it for
    S > 0. For S <= 0 the S -> 0+ limit; YADE's own S == 0 branch sets the
    filling angle to 0 and is discontinuous there."""
    return _force_public("rabinovich", S, V, R, theta, gamma)


def contact_force(law, V, R, theta, gamma, table=None):
    """Contact value F_c(0) (N) of a law: the force frozen for S <= 0."""
    return prepare(law, V, R, theta, gamma, table)[2]
