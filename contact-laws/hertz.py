"""Viscoelastic Hertz contact of two spheres (Brilliantov et al., PRE 53, 5382, 1996).

SPEC.md section 5. xi is the overlap (m, > 0 in contact), xi_dot its rate
(m/s, > 0 while approaching). The force follows the sign convention of the
bridges (positive pulls together), so the repulsive contact force is <= 0:

    F_n = min(0, -rho xi^(3/2) - (3/2) A rho sqrt(xi) xi_dot)

The min() clips the force so that it never pulls ("delayed recovery",
Schwager & Poeschel, PRE 78, 051304, 2008).
"""
import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq
from scipy.special import beta as beta_function

from errors import ParameterError

# Elastic Hertz impact: t_c = HERTZ_TIME_COEFF * (m_eff^2 / (rho^2 v))^(1/5), from
# energy conservation, t_c = 2 (x_max / v) * integral_0^1 du / sqrt(1 - u^(5/2)),
# x_max = (5 m v^2 / (4 rho))^(2/5). This is 3.218; the familiar 2.87 belongs to the
# form F = (4/3) E* sqrt(R) xi^(3/2) written with E* and R instead of rho.
HERTZ_TIME_COEFF = 2 * 0.4 * beta_function(0.4, 0.5) * 1.25 ** 0.4


def stiffness(E, nu, R1, R2):
    """Hertz constant rho (N m^-3/2) of two spheres of one material.

    rho = 2 E sqrt(R_eff) / (3 (1 - nu^2)), R_eff = R1 R2 / (R1 + R2); E in Pa,
    radii in m. Equals YADE's MindlinPhys.kno for two identical materials.
    """
    E, nu, R1, R2 = (np.asarray(a, dtype=float) for a in (E, nu, R1, R2))
    out = 2 * E * np.sqrt(R1 * R2 / (R1 + R2)) / (3 * (1 - nu * nu))
    return out[()] if out.ndim == 0 else out


def contact_kernel(xi, xi_dot, rho, damp):
    """Clipped viscoelastic Hertz force (N) for xi > 0; damp = (3/2) A rho.

    Written with sqrt only (xi^(3/2) = xi sqrt(xi)) so that numpy and the
    numba-compiled engine round identically.
    """
    root = np.sqrt(xi)
    return np.minimum(0.0, -(rho * xi * root) - damp * root * xi_dot)


def normal_force(xi, xi_dot, rho, A):
    """Clipped viscoelastic Hertz force (N), <= 0, and 0 where xi <= 0.

    xi overlap (m), xi_dot overlap rate (m/s), rho Hertz constant (N m^-3/2),
    A dissipative constant (s).
    """
    xi, xi_dot = np.broadcast_arrays(np.asarray(xi, float), np.asarray(xi_dot, float))
    inside = xi > 0
    out = np.where(inside, contact_kernel(np.where(inside, xi, 0.0), xi_dot, rho, 1.5 * A * rho), 0.0)
    return out[()] if out.ndim == 0 else out


def _time_unit(v, rho, m_eff):
    """Hertz time scale (s): in units of it and of v*tau the impact is parameter-free."""
    return (m_eff / rho) ** 0.4 * v ** -0.2


def _check(v, rho, m_eff):
    for name, value, unit in (("v", v, "m/s"), ("rho", rho, "N m^-3/2"), ("m_eff", m_eff, "kg")):
        if not (np.isfinite(value) and value > 0):
            raise ParameterError(name, f"got {value!r}", f"finite, > 0 {unit}")


def impact(accel, released, t_max=50.0):
    """A dimensionless two-body impact: x'' = accel(x, x'), x(0) = 0, x'(0) = 1, until
    released(t, x, x') falls through zero (the contact force has returned to zero).

    The one collision integrator of the project (DOP853, rtol 1e-12): every
    restitution coefficient (this module's, YADE's Hertz-Mindlin damping, the
    unclipped force) is the exit speed of such an impact. Returns (duration,
    exit velocity) in the units of the impact; RuntimeError if it lasts > t_max.
    """
    def rhs(_, y):
        return [y[1], accel(max(y[0], 0.0), y[1])]

    def end(t, y):
        return released(t, y[0], y[1])
    end.terminal, end.direction = True, -1
    sol = solve_ivp(rhs, (0.0, t_max), [0.0, 1.0], method="DOP853", events=end,
                    rtol=1e-12, atol=1e-14, first_step=1e-8)
    if not sol.t_events[0].size:
        raise RuntimeError(f"collision did not end within {t_max:g} Hertz time units")
    return sol.t_events[0][0], sol.y_events[0][0][1]


def _collide(a):
    """Dimensionless impact x'' = -(x^(3/2) + 1.5 a sqrt(x) x'), x(0) = 0, x'(0) = 1.

    Returns (duration, exit velocity) at the moment the clipped force returns
    to zero (x + 1.5 a x' = 0); for a = 0 that is the moment x returns to 0.
    """
    return impact(lambda x, xd: -math.sqrt(x) * (x + 1.5 * a * xd),
                  lambda _t, x, xd: x + 1.5 * a * xd)


def restitution(A, v, rho, m_eff):
    """Coefficient of normal restitution at impact speed v (m/s).

    Integrates the two-body collision m_eff xi'' = F_n(xi, xi') with the
    clipped force of this module (A in s, rho in N m^-3/2, m_eff = m1 m2 /
    (m1 + m2) in kg) until the force returns to zero; e = -xi'(end) / v.
    """
    _check(v, rho, m_eff)
    if not (np.isfinite(A) and A >= 0):
        raise ParameterError("A", f"got {A!r}", "finite, >= 0 s")
    return -_collide(A / _time_unit(v, rho, m_eff))[1]


def dissipative_constant(e, v, rho, m_eff):
    """Dissipative constant A (s) that gives restitution e at impact speed v (m/s).

    The inverse of `restitution` (root of restitution(A) = e, which falls
    monotonically with A).
    """
    _check(v, rho, m_eff)
    if not (0 < e <= 1):
        raise ParameterError("e", f"got {e!r}", "0 < e <= 1")
    if e == 1:
        return 0.0
    tau = _time_unit(v, rho, m_eff)
    hi = 1.0
    while -_collide(hi)[1] > e:
        hi *= 4.0
        if hi > 1e6:
            raise ParameterError("e", f"restitution {e!r} is not reachable", "0 < e <= 1")
    return tau * brentq(lambda a: -_collide(a)[1] - e, 0.0, hi, xtol=1e-14, rtol=1e-13)


def contact_time(v, rho, m_eff):
    """Duration (s) of an elastic Hertz impact at relative speed v (m/s).

    t_c = 3.218 (m_eff^2 / (rho^2 v))^(1/5) (HERTZ_TIME_COEFF); SPEC.md
    section 10 quotes 2.87, the same law written with E* and R.
    """
    _check(v, rho, m_eff)
    return HERTZ_TIME_COEFF * (m_eff * m_eff / (rho * rho * v)) ** 0.2


# --- YADE's Hertz-Mindlin damping (Law2_ScGeom_MindlinPhys_Mindlin), for comparison -------

def mindlin_restitution(betan):
    """Restitution of YADE's Law2_ScGeom_MindlinPhys_Mindlin with damping ratio betan.

    Ip2_FrictMat_FrictMat_MindlinPhys(betan=b) makes the normal force
    max(0, kno xi^1.5 + c_n xi_dot) with c_n = 2 b sqrt(m_bar k_n) and the tangent
    stiffness k_n = 1.5 kno xi^(1/2), i.e. a damping ~ xi^(1/4). In Hertz units
    the impact is u'' = -max(0, u^1.5 + 2 sqrt(1.5) b u^(1/4) u') whatever the
    speed, mass or stiffness: the restitution depends on b only. Integrated
    until the clipped force vanishes (then the spheres fly apart freely).
    (Ip2's `en` sets betan by Thornton et al. 2013, eq. B6, to give about en.)
    """
    if not (math.isfinite(betan) and betan >= 0):
        raise ParameterError("betan", f"got {betan!r}", "finite, >= 0")
    if betan == 0:
        return 1.0
    c = 2.0 * math.sqrt(1.5) * betan
    # the clipped force vanishes during restitution once u^(5/4) + c u' = 0
    return float(-impact(lambda u, ud: -max(0.0, u ** 1.5 + c * u ** 0.25 * ud),
                         lambda _t, u, ud: max(u, 0.0) ** 1.25 + c * ud if ud < 0 else 1.0,
                         t_max=100.0)[1])


def mindlin_betan(e):
    """The betan to give Ip2_FrictMat_FrictMat_MindlinPhys for restitution e (0 < e <= 1)."""
    if not (0 < e <= 1):
        raise ParameterError("e", f"got {e!r}", "0 < e <= 1")
    if e >= 1:
        return 0.0
    hi = 1.0
    while mindlin_restitution(hi) > e:
        hi *= 2.0
        if hi > 1e6:
            raise ParameterError("e", f"restitution {e!r} is not reachable", "0 < e <= 1")
    return brentq(lambda b: mindlin_restitution(b) - e, 0.0, hi, xtol=1e-15, rtol=1e-13)
