"""Linear theory of the fragmentation front: instability of the uniform chain.

SI units throughout. Chain of spheres of mass m (kg) at centre distance d (m),
every bridge at gap S0 (m) with force F_c(S0) (N, > 0 pulls together). With
S_i = x_{i+1} - x_i - 2R and the force on sphere i equal to F_i - F_{i-1},

    m d2(dx_i)/dt2 = F'(S0) (dx_{i+1} - 2 dx_i + dx_{i-1}),   F' = dF_c/dS < 0,

an anti-diffusive lattice. Modes dx_j ~ exp(sigma t + i q j) grow at
sigma(q) = 2 w0 |sin(q/2)|, w0 = sqrt(|F'|/m); the fastest is q = pi
(neighbours move oppositely, the dimer mode), sigma_max = 2 w0. A localized
perturbation spreads at the linear spreading speed (van Saarloos, Phys. Rep.
386, 29 (2003))

    v* = C w0 d,   C = 2 cosh(lambda*/2) / lambda* = sinh(lambda*/2),
    (lambda*/2) tanh(lambda*/2) = 1,

with the leading edge dx_j ~ (-1)^j exp(-lambda* j). Derivation and checks:
docs/front-theory.md.
"""
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

import capillary
from errors import NumericalError, ParameterError

__all__ = ["LAMBDA_STAR", "SPEED_COEFF", "LinearTheory", "force_slope", "growth_rate",
           "fastest_mode", "spreading_speed", "chain_linear_theory", "cut_chain_arrivals"]


def _lambda_equation(lam):
    return 0.5 * lam * math.tanh(0.5 * lam) - 1.0


# decay rate (per site) of the selected leading edge: (lambda/2) tanh(lambda/2) = 1
LAMBDA_STAR = brentq(_lambda_equation, 1.0, 4.0, xtol=1e-15, rtol=4 * np.finfo(float).eps,
                     maxiter=200)
# v* / (w0 d): the minimum over lambda > 0 of 2 cosh(lambda/2) / lambda
SPEED_COEFF = 2.0 * math.cosh(0.5 * LAMBDA_STAR) / LAMBDA_STAR

def force_slope(S, law, V, R, theta, gamma, table=None):
    """F'(S) = dF_c/dS (N/m) of capillary law `law` at gaps S > 0 (m).

    law: a registered name (capillary.LAWS); V (m^3), R (m), theta (rad), gamma
    (N/m) as in capillary.py. The law's own slope (capillary.Law.slope): closed-form
    derivatives of the closed-form laws, valid for any S > 0 (rupture is the
    caller's business); for young-laplace that of young_laplace.force_curve by
    checked finite differences (young_laplace.force_slope; `table` is accepted
    for a uniform signature), NaN beyond the Young-Laplace rupture distance.
    An unknown law is a ParameterError.
    """
    capillary._check_physical(V, R, theta, gamma)
    entry = capillary.law(law)
    S = np.asarray(S, dtype=float)
    if not np.all(np.isfinite(S)) or np.any(S <= 0):
        raise ParameterError("S", "has entries <= 0 or non-finite (the capillary force is "
                             "frozen at contact: no slope there)", "finite, > 0 m")
    if law == "bagheri":
        capillary.check_bagheri_domain(V, R, theta)
    if entry.tabulated and table is None:
        c = np.zeros(capillary.N_COEFFS)
    else:
        _, c, _, table = capillary.prepare(law, V, R, theta, gamma, table)
    out = np.asarray(entry.slope(S, c, table, V, R, theta, gamma), dtype=float)
    return out[()] if out.ndim == 0 else out


def _omega0(F_prime, mass):
    """w0 = sqrt(|F'|/m) (1/s); ParameterError unless F' < 0 and m > 0."""
    if not (math.isfinite(F_prime) and F_prime < 0):
        raise ParameterError("F_prime", f"got {F_prime!r} N/m: the uniform chain is unstable "
                             "only where the force falls with the gap", "finite, < 0 N/m")
    if not (math.isfinite(mass) and mass > 0):
        raise ParameterError("mass", f"got {mass!r}", "finite, > 0 kg")
    return math.sqrt(-F_prime / mass)


def growth_rate(q, F_prime, mass):
    """sigma(q) = 2 w0 |sin(q/2)| (1/s) of the mode dx_j ~ exp(sigma t + i q j), q real (rad)."""
    return 2.0 * _omega0(F_prime, mass) * np.abs(np.sin(0.5 * np.asarray(q, dtype=float)))


def fastest_mode(F_prime, mass):
    """(q, sigma_max) = (pi, 2 w0): wavenumber (rad per site) and growth rate (1/s)."""
    return math.pi, 2.0 * _omega0(F_prime, mass)


def spreading_speed(F_prime, mass, spacing):
    """Linear spreading speed v* = SPEED_COEFF * w0 * d (m/s), d = spacing (m)."""
    if not (math.isfinite(spacing) and spacing > 0):
        raise ParameterError("spacing", f"got {spacing!r}", "finite, > 0 m")
    return SPEED_COEFF * _omega0(F_prime, mass) * spacing


@dataclass(frozen=True)
class LinearTheory:
    """Linear front theory of one uniform chain (SI).

    F_prime: dF_c/dS at S0 (N/m); omega0: sqrt(|F'|/m) (1/s); sigma_max:
    growth rate of the dimer mode q = pi, 2 omega0 (1/s); lambda_star: decay
    per site of the leading edge (dimensionless); v_star: linear spreading
    speed (m/s); growth_time: 1/sigma_max (s).
    """
    F_prime: float
    omega0: float
    sigma_max: float
    lambda_star: float
    v_star: float
    growth_time: float


def chain_linear_theory(S0, spacing, mass, law, V, R, theta, gamma, table=None):
    """LinearTheory of the chain with gap S0 (m), centre distance `spacing` (m),
    sphere mass `mass` (kg) and capillary law `law` (arguments of force_slope)."""
    F_prime = float(force_slope(float(S0), law, V, R, theta, gamma, table))
    w0 = _omega0(F_prime, mass)
    _, sigma = fastest_mode(F_prime, mass)
    return LinearTheory(F_prime=F_prime, omega0=w0, sigma_max=sigma, lambda_star=LAMBDA_STAR,
                        v_star=spreading_speed(F_prime, mass, spacing), growth_time=1.0 / sigma)


def cut_chain_arrivals(n, eps, tau_max=None, dtau=0.02):
    """Front arrival times of the LINEARIZED cut chain, in units of 1/w0.

    Spheres 1..n, 1 and n fixed, bridge 1 cut at t = 0 (sphere 2 then feels
    the constant force F_c(S0)); bridge i (i = 2..n-1) is reached when
    |F_i/F_i(0) - 1| > eps (SPEC.md section 7). In u = dx |F'|/F_c(S0) and
    tau = w0 t the linear problem is parameter-free:
    u_2'' = 1 + u_2 - u_3, u_i'' = -(u_{i+1} - 2 u_i + u_{i-1}), u_n = 0, and
    |F_i/F_i(0) - 1| = |u_{i+1} - u_i|. With y_i = (-1)^i u_i it becomes
    y'' = M y + e_2, M >= 0 elementwise, solved by the series
    y(tau) = sum_k tau^(2k+2)/(2k+2)! M^k e_2 of non-negative terms (no
    cancellation, so eps = 1e-16 is resolved). Returns an array of n - 2
    arrival times tau_i for bridges 2..n-1 (NaN if not reached by tau_max).
    The linear prediction of the measured front velocity is
    (n - 1) d w0 / tau_{n-1}.
    """
    n = int(n)
    if n < 3:
        raise ParameterError("n", f"got {n}", ">= 3 spheres")
    if not (1e-100 < eps < 1):
        raise ParameterError("eps", f"got {eps!r}", "1e-100 < eps < 1")
    if tau_max is None:
        tau_max = (n + 10) / SPEED_COEFF + 10
    # every entry of y is below cosh(2 tau)/4, which overflows beyond tau ~ 356
    if not (0 < tau_max <= 355):
        raise ParameterError("tau_max", f"got {tau_max!r} (n = {n})",
                             "0 < tau_max <= 355, i.e. n up to about 510")
    # geometric grid at early times, where y_i ~ tau^(2i-2) is a power law
    taus = np.concatenate([np.geomspace(1e-10, 1.0, 400)[:-1],
                           np.arange(1.0, tau_max + dtau, dtau)])
    m = n - 2  # moving spheres 2..n-1 -> rows 0..m-1
    y = np.zeros((m, taus.size))
    term = np.zeros((m, taus.size))
    term[0] = taus ** 2 / 2.0
    t2 = taus * taus
    k = 0
    with np.errstate(over="ignore", invalid="ignore"):
        while True:  # terms grow while k < ~tau, then fall; all are >= 0
            y += term
            if not np.all(np.isfinite(y[:, -1])):   # the largest tau overflows first
                raise NumericalError(f"linear cut chain overflows before tau = "
                                     f"{tau_max:.4g}")
            if np.all(term <= 1e-17 * y):
                break
            k += 1
            nxt = 2.0 * term
            nxt[0] -= term[0]          # sphere 2 has no left bridge: M[2,2] = 1
            nxt[1:] += term[:-1]
            nxt[:-1] += term[1:]
            term = nxt * (t2 / ((2 * k + 1) * (2 * k + 2)))
    # relative force change of bridge i = y_i + y_{i+1} (y_n = 0)
    rel = y.copy()
    rel[:-1] += y[1:]
    with np.errstate(divide="ignore"):
        logr = np.log(rel)
    target = math.log(eps)
    logt = np.log(taus)
    out = np.full(m, np.nan)
    for i in range(m):
        j = int(np.searchsorted(logr[i], target))  # logr is increasing in tau
        if j == 0 or j >= taus.size:
            continue
        # cubic in (log tau, log rel) through four neighbouring grid points
        lo = min(max(j - 2, 0), taus.size - 4)
        x0 = logt[j - 1]
        c = np.polyfit(logt[lo:lo + 4] - x0, logr[i, lo:lo + 4] - target, 3)
        out[i] = math.exp(x0 + brentq(lambda x: np.polyval(c, x), 0.0, logt[j] - x0,
                                      xtol=1e-15))
    return out
