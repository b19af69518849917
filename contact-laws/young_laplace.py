"""Young-Laplace ground truth for a pendular liquid bridge between two identical spheres.

Static, axisymmetric, gravity-free bridge of liquid volume V (m^3) between two
rigid spheres of radius R (m) at surface-to-surface gap S >= 0 (m), contact
angle theta (rad, 0 <= theta < pi/2), surface tension gamma (N/m). SI units in
every public function; internally all lengths are divided by R.

Geometry and conventions (Lian, Thornton & Adams, J. Colloid Interface Sci.
161, 138 (1993); Willett, Adams, Johnson & Seville, Langmuir 16, 9396 (2000)):

* The bridge is symmetric about the mid-plane z = 0; the upper sphere has its
  centre at z = R + S/2. The meniscus is the surface of revolution r(z); it
  meets the sphere at the filling (half-filling) angle delta, measured at the
  sphere centre from the line of centres, with contact angle theta, so that
  dr/dz = cot(delta + theta) there.
* Curvature: kappa = 1/r1 + 1/r2 = 1/(r sqrt(1+r'^2)) - r''/(1+r'^2)^(3/2)
  (twice the mean curvature), positive for a convex surface such as a
  cylinder. Laplace pressure dp = p_liquid - p_gas = gamma * kappa; it is
  negative (suction) for the usual concave bridge.
* Force on each sphere, positive = attractive, by the gorge method
  F = 2 pi gamma r_neck - pi r_neck^2 dp, and equally at the contact line
  F = 2 pi gamma R sin(delta) sin(delta + theta) - pi (R sin(delta))^2 dp.
* V is the liquid volume: the volume of revolution under r(z) between the two
  contact planes minus the two spherical caps inside it.

Method. The Young-Laplace equation has the first integral (vertical force
balance on any horizontal cut)  r sin(phi) - kappa r^2 / 2 = F / (2 pi gamma),
phi being the angle between the profile and the r axis (phi = delta + theta at
the contact line, pi/2 at the neck). A bridge is therefore fixed by two
numbers, the filling angle delta and the neck ratio x = r_neck / (R sin delta);
kappa follows in closed form, and the height and volume of the meniscus are
single integrals over r, evaluated by Gauss-Legendre quadrature after a
substitution that removes the square-root singularity at the neck. For a
given volume the solutions form one branch. It is parametrised by x, which
falls monotonically along it, whereas delta does not (it has a minimum and,
near rupture, a maximum; cf. Willett et al. 2000). As x decreases from its
value at contact, S(x) rises from 0 to a maximum, the rupture distance (a
fold: no bridge exists beyond it), then falls again on the unstable side.
`bridge` returns the stable solution (neck larger than at the fold). The returned profile is then integrated
independently as an ODE (solve_ivp, DOP853) from the contact line to the
mid-plane; `volume`, `neck_radius`, `neck_slope` and `force` come from that
profile, so their agreement with V, with dr/dz = 0 and with
`force_contact_line` checks the solution.

Supported domain: bridges whose mid-plane is a neck, delta + theta < pi/2 on
the stable branch, i.e. V/R^3 up to about 1.1 at theta = 27.5 deg, 0.43 at
45 deg, 0.1 at 60 deg, 7e-3 at 75 deg. Bigger or more poorly wetting bridges
(convex, barrel shaped) raise ParameterError.
"""
import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar

from errors import NumericalError, ParameterError

__all__ = ["BridgeSolution", "NoBridgeSolution", "bridge", "force_curve", "force_slope",
           "rupture_distance"]


class NoBridgeSolution(ValueError):
    """No liquid bridge exists: the gap S is beyond the rupture distance."""


# Both substitutions below give integrands that are even and analytic in the
# quadrature variable on [-1, 1], so the positive half of a Gauss-Legendre
# rule integrates them on [0, 1] with spectral accuracy (~1e-14 here).
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(160)
_TAU, _W = _NODES[_NODES > 0], _WEIGHTS[_NODES > 0]

_PROFILE_POINTS = 2001


def _meniscus(delta, x, theta):
    """Dimensionless bridge (R = 1) from filling angle delta and neck ratio x.

    Returns (s, v, kappa, f, area): gap S/R, volume V/R^3, curvature kappa*R,
    force F/(gamma R), meniscus area A/R^2. Valid for 0 < x < 1 and
    0 < delta, delta + theta <= pi/2 (the mid-plane is then a neck).
    """
    rc, uc = math.sin(delta), math.sin(delta + theta)
    rm = x * rc
    # equal first integrals at the contact line and at the neck fix kappa
    k = 2.0 * (uc - x) / (rc * (1.0 - x) * (1.0 + x))
    c = rm * (1.0 - 0.5 * k * rm)
    # 1 - u = (r - rm)(1 - k (r + rm)/2)/r with u = sin(phi) = c/r + k r/2;
    # for k > 0 the second root ro = 2/k - rm (an unduloid bulge) can come
    # close to the contact line, and r = rm + (ro - rm) sin^2(psi) then
    # removes both square-root singularities
    ro = 2.0 / k - rm if k > 0 else math.inf
    if ro - rm < 4.0 * (rc - rm):
        span = ro - rm
        psic = math.asin(min(1.0, math.sqrt((rc - rm) / span)))
        r = rm + span * np.sin(psic * _TAU) ** 2
        u = c / r + 0.5 * k * r
        dz = 2.0 * psic * u * np.sqrt(2.0 * r / k / (1.0 + u))
    else:
        r = rm + (rc - rm) * _TAU ** 2
        u = c / r + 0.5 * k * r
        g = (1.0 - 0.5 * k * (r + rm)) / r
        dz = 2.0 * u * math.sqrt(rc - rm) / np.sqrt(g * (1.0 + u))
    height = _W @ dz
    vol_rev = math.pi * (_W @ (r * r * dz))
    area = 4.0 * math.pi * (_W @ (r * dz / u))
    a = 2.0 * math.sin(0.5 * delta) ** 2  # cap height 1 - cos(delta), no cancellation
    cap = math.pi * a * a * (3.0 - a) / 3.0
    return 2.0 * (height - a), 2.0 * (vol_rev - cap), k, 2.0 * math.pi * c, area


class _Branch:
    """Stable solution branch at fixed (v, theta), dimensionless, R = 1."""

    def __init__(self, v, theta):
        self.v, self.theta = v, theta
        # delta + theta = pi/2 is still evaluable (the contact line sits on a bulge)
        self.dmax = 0.5 * math.pi - theta
        self.x0, self.d0 = self._contact_solution()
        self._walk_to_fold()

    def _delta_at(self, x, guess):
        """Filling angle with volume v at neck ratio x, continued from `guess`."""
        def f(d):
            return _meniscus(d, x, self.theta)[1] - self.v
        lo, hi = guess * 0.99, min(guess * 1.01, self.dmax)
        flo, fhi = f(lo), f(hi)
        for _ in range(200):
            if flo > 0:
                hi, fhi, lo = lo, flo, lo * 0.9
                flo = f(lo)
            elif fhi < 0:
                if hi >= self.dmax:
                    return None
                lo, flo, hi = hi, fhi, min(hi * 1.1, self.dmax)
                fhi = f(hi)
            else:
                return brentq(f, lo, hi, xtol=1e-300, rtol=4 * np.finfo(float).eps)
        return None

    def _contact_solution(self):
        """(x0, delta0) at S = 0: nested 1-D roots, S in x then V in delta."""
        theta = self.theta

        def x_contact(d):
            # s > 0 for a vanishing neck (the meniscus then closes on the axis
            # outside the sphere) and s -> -2(1 - cos delta) as x -> 1
            return brentq(lambda x: _meniscus(d, x, theta)[0], 1e-6, 1.0 - 1e-12,
                          xtol=1e-300, rtol=4 * np.finfo(float).eps)

        def excess(d):
            return _meniscus(d, x_contact(d), theta)[1] - self.v

        # at delta + theta = pi/2 itself the x -> 1 limit is a cylinder of finite
        # height, not a vanishing meniscus, so stay just below it
        d_hi = self.dmax * (1.0 - 1e-6)
        if excess(d_hi) < 0:
            raise ParameterError(
                "V", f"V/R^3 = {self.v:.4g} at theta = {math.degrees(theta):.4g} deg "
                "gives a convex bridge (no neck) at contact, not supported",
                "delta + theta < pi/2 at contact")
        # toroidal estimate at contact, V/R^3 ~ (pi/2) delta^4, to start the bracket
        lo = min(0.5 * (2.0 * self.v / math.pi) ** 0.25, 0.5 * self.dmax)
        while excess(lo) > 0:
            lo *= 0.5
        d0 = brentq(excess, lo, d_hi, xtol=1e-300, rtol=4 * np.finfo(float).eps)
        return x_contact(d0), d0

    def _walk_to_fold(self):
        """Follow the branch from S = 0 towards smaller necks to the fold in S."""
        xs, ds, ss = [self.x0], [self.d0], [0.0]
        step = self.x0 / 64.0
        while True:
            x = xs[-1] - step
            if x <= 0:
                raise ArithmeticError("liquid bridge branch has no fold in S")
            guess = ds[-1] if len(ds) < 2 else 2 * ds[-1] - ds[-2]
            d = self._delta_at(x, min(max(guess, 0.5 * ds[-1]), self.dmax))
            if d is None:
                raise ParameterError(
                    "V", f"V/R^3 = {self.v:.4g} at theta = {math.degrees(self.theta):.4g} deg "
                    "gives a convex bridge (no neck) before rupture, not supported",
                    "delta + theta < pi/2 on the stable branch")
            s = _meniscus(d, x, self.theta)[0]
            xs.append(x), ds.append(d), ss.append(s)
            if s < ss[-2]:
                break
        # tabulated (x, delta) along the branch seed every later root search
        self._xs, self._ds = np.array(xs[::-1]), np.array(ds[::-1])
        a, b = xs[-1], xs[max(len(xs) - 3, 0)]
        res = minimize_scalar(lambda x: -self.s_at(x), bounds=(a, b), method="bounded",
                              options={"xatol": 1e-12})
        self.x_fold = res.x
        self.d_fold = self.delta_at(res.x)
        self.s_max = _meniscus(self.d_fold, self.x_fold, self.theta)[0]

    def delta_at(self, x):
        d = self._delta_at(x, float(np.interp(x, self._xs, self._ds)))
        if d is None:
            raise ArithmeticError(f"lost the liquid bridge branch at x = {x}")
        return d

    def s_at(self, x):
        return _meniscus(self.delta_at(x), x, self.theta)[0]

    def solve(self, s):
        """(delta, x) of the stable bridge at gap s, 0 <= s <= s_max."""
        # s_at reproduces s_max at x_fold exactly, but only about 0 at x0
        if s >= self.s_max:
            return self.d_fold, self.x_fold
        if self.s_at(self.x0) >= s:
            return self.d0, self.x0
        x = brentq(lambda x: self.s_at(x) - s, self.x_fold, self.x0,
                   xtol=1e-15, rtol=4 * np.finfo(float).eps)
        return self.delta_at(x), x

    def newton(self, s, delta, x):
        """(delta, x) at gap s by 2-D Newton from a nearby solution, or None.

        About ten times cheaper than `solve`; refused near the fold, where the
        Jacobian becomes singular, and whenever it would leave the stable branch.
        """
        if s > 0.98 * self.s_max:
            return None
        for _ in range(8):
            s0, v0 = _meniscus(delta, x, self.theta)[:2]
            hd, hx = 1e-7 * delta, -1e-7 * x  # step towards smaller x keeps x < 1
            sd, vd = _meniscus(delta + hd, x, self.theta)[:2]
            sx, vx = _meniscus(delta, x + hx, self.theta)[:2]
            jac = np.array([[(sd - s0) / hd, (sx - s0) / hx], [(vd - v0) / hd, (vx - v0) / hx]])
            dd, dx = np.linalg.solve(jac, [s0 - s, v0 - self.v])
            delta, x = delta - dd, x - dx
            if not (self.x_fold < x < self.x0 and 0 < delta < self.dmax):
                return None
            if abs(dd) < 1e-13 * delta and abs(dx) < 1e-13 * x:
                # a root far from the tabulated branch belongs to another family
                near = abs(delta / np.interp(x, self._xs, self._ds) - 1) < 0.05
                return (delta, x) if near else None
        return None


@lru_cache(maxsize=128)
def _branch(v, theta):
    return _Branch(v, theta)


def _check(name, value, valid, ok):
    """The scalar `value` as a float, or ParameterError (one line) if not ok."""
    try:
        x = float(value) if np.ndim(value) == 0 and not isinstance(value, (str, bytes)) else math.nan
    except (TypeError, ValueError):
        x = math.nan
    if not (math.isfinite(x) and ok(x)):
        raise ParameterError(name, f"got {value!r}", valid)
    return x


def _check_material(V, R, theta):
    V = _check("V", V, "finite, > 0 m^3", lambda a: a > 0)
    R = _check("R", R, "finite, > 0 m", lambda a: a > 0)
    theta = _check("theta", theta, "0 <= theta < pi/2 rad", lambda a: 0 <= a < 0.5 * math.pi)
    return V, R, theta


def _check_gap(S):
    return _check("S", S, "finite, >= 0 m", lambda a: a >= 0)


def _stable(S, V, R, theta):
    """Branch and (delta, x) of the stable bridge; raises NoBridgeSolution past rupture."""
    br = _branch(V / R ** 3, theta)
    s = S / R
    if s > br.s_max:
        raise NoBridgeSolution(
            f"no liquid bridge at S = {S:.6g} m: beyond the rupture distance "
            f"{br.s_max * R:.6g} m (V = {V:.4g} m^3, R = {R:.4g} m, theta = {theta:.4g} rad)")
    return br, br.solve(s)


@dataclass(frozen=True)
class BridgeSolution:
    """Stable Young-Laplace bridge, SI units (see the module docstring).

    force: attractive force on each sphere (N), gorge method at the mid-plane
        with the neck radius of the integrated profile.
    force_contact_line: the same force from the contact-line balance (N).
    neck_radius: r at the mid-plane from the integrated profile (m).
    neck_slope: dr/dz of the integrated profile at the mid-plane; 0 for an
        exact solution, kept as a residual.
    filling_angle: half-filling angle delta on each sphere (rad).
    curvature: kappa = 1/r1 + 1/r2 (1/m), positive where convex.
    laplace_pressure: dp = p_liquid - p_gas = gamma * kappa (Pa).
    area: liquid-gas area of the whole meniscus (m^2).
    volume: liquid volume recomputed from the integrated profile (m^3).
    z_contact: height of the contact line above the mid-plane (m).
    rupture_distance: the largest gap at which this volume forms a bridge (m).
    z, r: half profile from the mid-plane (z = 0) to the contact line
        (z = z_contact), sampled uniformly in arc length (m).
    """
    S: float
    V: float
    R: float
    theta: float
    gamma: float
    force: float
    force_contact_line: float
    neck_radius: float
    neck_slope: float
    filling_angle: float
    curvature: float
    laplace_pressure: float
    area: float
    volume: float
    z_contact: float
    rupture_distance: float
    z: np.ndarray = field(repr=False, compare=False)
    r: np.ndarray = field(repr=False, compare=False)

    def full_profile(self):
        """(z, r) of the whole meniscus, from the lower to the upper contact line (m)."""
        return np.concatenate([-self.z[:0:-1], self.z]), np.concatenate([self.r[:0:-1], self.r])


def _profile(s, delta, k, theta):
    """Integrate the Young-Laplace ODE in arc length from the upper contact line
    down to the mid-plane. Returns (z, r, volume, neck r, neck dr/dz), R = 1."""
    zc = 1.0 + 0.5 * s - math.cos(delta)
    rc = math.sin(delta)

    def rhs(_, y):
        r, z, phi, _vol = y
        sp = math.sin(phi)
        return [-math.cos(phi), -sp, sp / r - k, math.pi * r * r * sp]

    def midplane(_, y):
        return y[1]
    midplane.terminal, midplane.direction = True, -1
    sol = solve_ivp(rhs, (0.0, 10.0 * (zc + rc) + 1.0), [rc, zc, delta + theta, 0.0],
                    method="DOP853", rtol=1e-12, atol=1e-15, events=midplane,
                    dense_output=True)
    if sol.status != 1:
        raise ArithmeticError("profile integration did not reach the mid-plane")
    r_n, _, phi_n, vol_rev = sol.y_events[0][0]
    sigma = np.linspace(0.0, sol.t_events[0][0], _PROFILE_POINTS)
    r, z = sol.sol(sigma)[:2]
    z[-1] = 0.0
    a = 2.0 * math.sin(0.5 * delta) ** 2
    volume = 2.0 * (vol_rev - math.pi * a * a * (3.0 - a) / 3.0)
    return z[::-1], r[::-1], volume, r_n, math.cos(phi_n) / math.sin(phi_n)


def bridge(S, V, R, theta, gamma):
    """Stable Young-Laplace liquid bridge between two identical spheres.

    S: surface gap (m, >= 0); V: liquid volume (m^3); R: sphere radius (m);
    theta: contact angle (rad, [0, pi/2)); gamma: surface tension (N/m).
    Returns a BridgeSolution (SI). Raises NoBridgeSolution for S beyond
    `rupture_distance(V, R, theta)` and ParameterError (a ValueError) for
    non-physical input.
    """
    S = _check_gap(S)
    V, R, theta = _check_material(V, R, theta)
    gamma = _check("gamma", gamma, "finite, >= 0 N/m", lambda a: a >= 0)
    br, (delta, x) = _stable(S, V, R, theta)
    s, _, k, f, area = _meniscus(delta, x, theta)
    z, r, vol, r_n, slope = _profile(S / R, delta, k, theta)
    dp = gamma * k / R
    rn = r_n * R
    return BridgeSolution(
        S=S, V=V, R=R, theta=theta, gamma=gamma,
        force=2 * math.pi * gamma * rn - math.pi * rn * rn * dp,
        force_contact_line=gamma * R * f,
        neck_radius=rn, neck_slope=slope, filling_angle=delta,
        curvature=k / R, laplace_pressure=dp, area=area * R * R, volume=vol * R ** 3,
        z_contact=(1.0 + 0.5 * S / R - math.cos(delta)) * R,
        rupture_distance=br.s_max * R, z=z * R, r=r * R)


def force_curve(S, V, R, theta, gamma):
    """Attractive force (N) of the stable bridge at each gap in the array S (m).

    NaN where S exceeds the rupture distance. Uses the contact-line force of
    the closed-form solution (no profile integration); the solution branch of
    (V, R, theta) is computed once and cached, and the gaps are solved in
    increasing order, each by Newton's method from the previous solution, so
    100 gaps take a few hundredths of a second.
    """
    V, R, theta = _check_material(V, R, theta)
    gamma = _check("gamma", gamma, "finite, >= 0 N/m", lambda a: a >= 0)
    S = np.asarray(S, dtype=float)
    if not np.all(np.isfinite(S)) or np.any(S < 0):
        raise ParameterError("S", "has negative or non-finite entries", "finite, >= 0 m")
    br = _branch(V / R ** 3, theta)
    out = np.full(S.size, np.nan)
    flat = S.ravel() / R
    prev = None
    # in increasing gap, each solution is the Newton guess for the next one
    for i in np.argsort(flat, kind="stable"):
        s = flat[i]
        if s > br.s_max:
            break
        sol = br.newton(s, *prev) if prev is not None else None
        prev = sol if sol is not None else br.solve(s)
        out[i] = gamma * R * _meniscus(*prev, theta)[3]
    out = out.reshape(S.shape)
    return out[()] if out.ndim == 0 else out


def rupture_distance(V, R, theta):
    """Rupture distance (m): the largest gap S at which a bridge of volume V
    exists between spheres of radius R with contact angle theta (rad).

    The fold of the solution branch S(x), located by bounded Brent
    maximisation; exact for this static model (gamma plays no role).
    """
    V, R, theta = _check_material(V, R, theta)
    return _branch(V / R ** 3, theta).s_max * R


# finite differences of the Young-Laplace force: step and the accepted
# disagreement of two Richardson estimates
_FD_STEP = 1e-3    # relative to the rupture distance
_FD_RTOL = 1e-7


def _richardson(f, S, h):
    """Central difference of f at S with steps h, h/2, Richardson-extrapolated (error h^4)."""
    v = f(np.concatenate([S + h, S - h, S + h / 2, S - h / 2])).reshape(4, -1)
    return (4 * (v[2] - v[3]) / h - (v[0] - v[1]) / (2 * h)) / 3


def _forward(f, S, h):
    """Five-point forward difference of f at S with step h (error h^4)."""
    v = f(np.concatenate([S + k * h for k in range(5)])).reshape(5, -1)
    return (-25 * v[0] + 48 * v[1] - 36 * v[2] + 16 * v[3] - 3 * v[4]) / (12 * h)


def force_slope(S, V, R, theta, gamma):
    """dF/dS (N/m) of young_laplace.force_curve by checked finite differences.

    Step h = 1e-3 S_r. Central, Richardson-extrapolated differences; within
    2h of S = 0 (force_curve has no S < 0) five-point forward ones. Each
    estimate must agree with the same one at step h/4 to _FD_RTOL, else the
    step is divided by 4 again (near the fold, where dF/dS diverges like
    (S_r - S)^(-1/2)), at most 6 times (then NumericalError).
    """
    S = np.asarray(S, dtype=float)
    S_fold = float(rupture_distance(V, R, theta))
    out = np.full(S.shape, np.nan)

    def f(x):
        return force_curve(x, V, R, theta, gamma)

    h0 = _FD_STEP * S_fold
    near0 = S < 2 * h0
    todo = np.flatnonzero(~near0 & (S < S_fold))
    h = np.minimum(h0, 0.25 * (S_fold - S))
    for _ in range(7):
        if not todo.size:
            break
        s, hh = S[todo], h[todo]
        coarse, fine = _richardson(f, s, hh), _richardson(f, s, hh / 4)
        good = np.abs(coarse - fine) <= _FD_RTOL * np.abs(fine)
        out[todo[good]] = fine[good]
        todo = todo[~good]
        h[todo] /= 4
    first = np.flatnonzero(near0)
    if first.size:
        s = S[first]
        coarse, fine = _forward(f, s, 0.5 * h0), _forward(f, s, 0.125 * h0)
        good = np.abs(coarse - fine) <= _FD_RTOL * np.abs(fine)
        out[first[good]] = fine[good]
        todo = np.concatenate([todo, first[~good]])
    if todo.size:
        raise NumericalError(f"Young-Laplace slope at S = {S[todo[0]]:.6g} m did not converge "
                             f"(S_r = {S_fold:.6g} m)")
    return out
