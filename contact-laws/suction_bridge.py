"""Pendular liquid bridges between two unequal spheres at a given suction (Young-Laplace).

The suction-controlled counterpart of young_laplace.py (which holds the
volume of a bridge between identical spheres fixed): the parametrisation of
YADE's capillary law (Scholtes et al. 2009; Duriez & Wan 2017), in which
every length is divided by the larger radius R2:

* r = R2/R1 >= 1 the radius ratio (the smaller sphere has radius 1/r);
* u* = (p_gas - p_liquid) R2 / gamma >= 0 the dimensionless suction;
* delta1, delta2 the filling (half-filling) angles on the smaller and the
  larger sphere, theta the contact angle (rad here, degrees in YADE's files);
* D* = D / R2 the surface gap, V* = V / R2^3 the liquid volume,
  F* = F / (2 pi gamma R2) the attractive force.

Method. The vertical force balance on any cut of the meniscus (the first
integral of the Young-Laplace equation) is rho sin(psi) + u* rho^2 / 2 = F*,
psi the angle between the profile and the radial direction. At the contact
line on the smaller sphere, rho = sin(delta1)/r and psi = delta1 + theta fix
F*; the same balance on the larger sphere gives delta2 in closed form. With
the angle beta of the profile to the axis (dr/dz = tan beta), the balance
gives rho(beta) = 2 F* / (cos beta + sqrt(cos^2 beta + 2 u* F*)) explicitly,
and the height, volume, area and the integrals of n n over the meniscus are
integrals in beta over [delta1 + theta - pi/2, pi/2 - theta - delta2] of
smooth functions (no square-root singularity at the neck, which is beta = 0),
done by Gauss-Legendre quadrature. For u* >= 0 the profile is convex
(r'' > 0), so beta increases monotonically from one contact line to the
other and the bridge is fixed by (r, theta, u*, delta1) alone.

Stability (suction control). At fixed (r, theta, u*) the gap D*(delta1)
rises to a maximum, the rupture distance at this suction, and falls again;
the bridges with the larger filling angles (the larger volumes) are the
stable ones (Duriez et al. 2017: V >= V at the largest gap). `stable` returns
those; `folds` locates the maximum. Supported: 1 <= r, 0 <= theta < pi/2,
u* >= 0, delta2 + theta <= pi/2 on the larger sphere, and on the smaller one
any delta1 for which the profile still widens from it to the other
(delta1 + delta2 + 2 theta < pi): for large r at small gaps and low suctions
the liquid wraps the smaller sphere beyond delta1 + theta = pi/2 (there is no
neck then; YADE's own generator, solveLaplace_uc, stops at delta1 + theta = 90
deg and leaves those bridges out).
"""
import math

import numpy as np

from errors import ParameterError

__all__ = ["bridges", "fold", "folds", "stable", "rupture_suctions", "delta1_max", "Bridge"]

QUADRATURE_NODES = 32     # Gauss-Legendre nodes on each side of the neck (error < 1e-11)
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(QUADRATURE_NODES)
_LOG_HALF_PI = math.log(0.5 * math.pi)
_FOLD_XTOL = 1e-12        # relative: the filling angle of a fold
_BISECT_STEPS = 14        # halvings of a filling-angle bracket before the secant steps
_SECANT_STEPS = 12        # secant steps after them (converge in ~4)
_TOP_MARGIN = 1e-9        # relative: the end of the stable branch searched
_FD_STEP = 1e-3           # relative step of the five-point slope of the gap in delta1
_FOLD_STEPS = 60          # at most, Newton (or bisection) steps of a fold
_ROOT_STEPS = 20          # secant steps of a rupture suction (converges in ~3)
FOLD_GRID = 128           # filling angles searched for the fold (geometric) ...
_FOLD_GRID_MIN = 1e-6     # ... from this fraction of the largest one
_TOP_GRID = 256           # filling angles searched for the end of the supported bridges


class Bridge(dict):
    """Dimensionless bridges as arrays (a dict with attribute access): D, V, F, delta1,
    delta2 (rad), nn11, nn33, area (all divided by powers of R2), u (u*), neck (rho of
    the neck, or of the narrower contact line when beta does not pass 0), valid."""
    __getattr__ = dict.__getitem__


def _check(r, theta, ustar):
    for name, value, valid, ok in (
            ("r", r, "finite, >= 1 (R2/R1)", lambda x: x >= 1),
            ("theta", theta, "0 <= theta < pi/2 rad", lambda x: 0 <= x < 0.5 * math.pi),
            ("u*", ustar, "finite, >= 0 (suction R2/gamma)", lambda x: x >= 0)):
        a = np.asarray(value, dtype=float)
        if not (np.all(np.isfinite(a)) and np.all(ok(a))):
            raise ParameterError(name, f"got {value!r}", valid)


def _delta2(a, theta, ustar, F):
    """Filling angle on the larger sphere (radius 1) with the force F* of the bridge.

    sin d sin(d + theta) + u* sin^2(d) / 2 = F* is A cos(2d) - B sin(2d) = A - F* with
    A = cos(theta)/2 + u*/4, B = sin(theta)/2; two Newton steps polish the closed form."""
    A = 0.5 * math.cos(theta) + 0.25 * ustar
    B = 0.5 * math.sin(theta)
    C = np.hypot(A, B)
    with np.errstate(invalid="ignore", divide="ignore"):
        d = 0.5 * (np.arccos(np.clip((A - F) / C, -1.0, 1.0)) - np.arctan2(B, A))
        for _ in range(2):
            s = np.sin(d)
            g = s * np.sin(d + theta) + 0.5 * ustar * s * s - F
            d = d - g / (np.sin(2 * d + theta) + 0.5 * ustar * np.sin(2 * d))
    return d


def _ends(r, theta, ustar, delta1):
    """(d1, u, F*, d2, valid) broadcast: the contact lines of the bridges."""
    d1, u = np.broadcast_arrays(np.asarray(delta1, dtype=float), np.asarray(ustar, dtype=float))
    rho1 = np.sin(d1) / r
    F = rho1 * np.sin(d1 + theta) + 0.5 * u * rho1 * rho1
    d2 = d1.copy() if r == 1 else _delta2(1.0 / r, theta, u, F)
    b1 = d1 + theta - 0.5 * math.pi
    b2 = 0.5 * math.pi - theta - d2
    # the profile turns from beta1 to beta2 through the neck (beta = 0) unless beta1 > 0:
    # then it widens all the way (the liquid wraps the smaller sphere beyond delta1 +
    # theta = pi/2, as for large r at small gaps and low suctions)
    valid = (d1 > 0) & (b1 < 0.5 * math.pi) & (d2 > 0) & (b2 >= 0) & (b2 > b1) & \
        np.isfinite(d2)
    return d1, u, F, d2, valid


def _profile(theta, u, F, d1, d2, valid):
    """Quadrature of the profile: (weights, c = cos beta, |sin beta|, rho, w), each of
    shape (..., 2, N). Split at the neck (beta = 0); on each side t = ln(pi/2 -+ beta)
    gathers the nodes towards the contact line, where cos(beta) can be small (a
    catenoid-like end): the integrands are then smooth in t."""
    phi1 = np.where(valid, d1 + theta, 0.5)          # pi/2 + beta1
    phi2 = np.where(valid, d2 + theta, 0.5)          # pi/2 - beta2
    Fn = np.where(valid, F, 0.1)[..., None, None]
    # [ln phi1, ln pi/2] on the side of the smaller sphere (empty if beta1 > 0), and
    # [ln phi2, ln min(pi/2, pi/2 - beta1)] on the other
    lo = np.stack([np.log(np.minimum(phi1, 0.5 * math.pi)), np.log(phi2)], axis=-1)
    hi = np.stack([np.full(phi1.shape, _LOG_HALF_PI),
                   np.log(np.minimum(0.5 * math.pi, math.pi - phi1))], axis=-1)
    half = 0.5 * (hi - lo)
    phi = np.exp(0.5 * (hi + lo)[..., None] + half[..., None] * _NODES)
    c = np.sin(phi)
    w = np.sqrt(c * c + 2.0 * u[..., None, None] * Fn)
    rho = 2.0 * Fn / (w + c)
    wt = half[..., None] * _WEIGHTS * phi              # d(beta) = phi dt
    return wt, c, phi, rho, w


def _caps(r, d1, d2):
    """(cap heights h1 = (1 - cos d1)/r... as 1 - cos, h2), without cancellation."""
    return 2.0 * np.sin(0.5 * d1) ** 2, 2.0 * np.sin(0.5 * d2) ** 2


def _gaps(r, theta, ustar, delta1):
    """D* of the bridges (NaN where invalid): the cheap part of `bridges`."""
    d1, u, F, d2, valid = _ends(r, theta, ustar, delta1)
    wt, c, _, rho, w = _profile(theta, u, F, d1, d2, valid)
    h1, h2 = _caps(r, d1, d2)
    D = np.sum(wt * rho * c / w, axis=(-2, -1)) - h1 / r - h2
    return np.where(valid, D, np.nan)


def bridges(r, theta, ustar, delta1):
    """The bridges at suction u* with filling angles delta1 (rad) on the smaller sphere
    (arrays, broadcast together), r = R2/R1, contact angle theta (rad). Returns a
    Bridge of arrays; `valid` is False where no bridge of the supported kind exists
    (then the other entries are NaN)."""
    _check(r, theta, ustar)
    d1, u, F, d2, valid = _ends(r, theta, ustar, delta1)
    wt, c, phi, rho, w = _profile(theta, u, F, d1, d2, valid)
    r2w = rho * rho / w
    sb = np.cos(phi)                                   # |sin(beta)|
    height = np.sum(wt * rho * c / w, axis=(-2, -1))
    vol_rev = math.pi * np.sum(wt * r2w * rho * c, axis=(-2, -1))
    area = 2.0 * math.pi * np.sum(wt * r2w, axis=(-2, -1))
    nn11 = math.pi * np.sum(wt * r2w * c * c, axis=(-2, -1))
    nn33 = 2.0 * math.pi * np.sum(wt * r2w * sb * sb, axis=(-2, -1))
    h1, h2 = _caps(r, d1, d2)
    a = 1.0 / r
    caps = math.pi / 3.0 * (a ** 3 * h1 * h1 * (3.0 - h1) + h2 * h2 * (3.0 - h2))
    Fv = np.where(valid, F, 0.1)
    neck = 2.0 * Fv / (1.0 + np.sqrt(1.0 + 2.0 * u * Fv))
    nan = np.where(valid, 1.0, np.nan)
    return Bridge(D=(height - a * h1 - h2) * nan, V=(vol_rev - caps) * nan, F=F * nan,
                  delta1=d1 * nan, delta2=d2 * nan, nn11=nn11 * nan, nn33=nn33 * nan,
                  area=area * nan, neck=neck * nan, u=u.copy(), valid=valid)


def delta1_max(r, theta, ustar):
    """The largest supported filling angle on the smaller sphere (rad; array like u*):
    the profile's angle to the axis must rise from one contact line to the other,
    delta1 + delta2 + 2 theta < pi (for r = 1: delta1 + theta < pi/2), with
    delta2 + theta <= pi/2 on the larger sphere."""
    _check(r, theta, ustar)
    top = 0.5 * math.pi - theta
    if r == 1:
        return np.full(np.shape(ustar), top)[()]
    u, back = np.unique(np.asarray(ustar, dtype=float), return_inverse=True)

    def room(d):     # > 0 while the bridge is of the supported kind
        rho1 = np.sin(d) / r
        F = rho1 * np.sin(d + theta) + 0.5 * u[:, None] * rho1 * rho1
        d2 = _delta2(1.0 / r, theta, u[:, None], F)
        ok = np.isfinite(d2) & (d2 + theta <= 0.5 * math.pi)
        return np.where(ok, math.pi - 2.0 * theta - d - d2, -1.0)
    grid = (math.pi - theta) * np.arange(1, _TOP_GRID + 1) / (_TOP_GRID + 1)
    g = room(np.broadcast_to(grid, (u.size, grid.size)))
    k = np.argmax(g <= 0, axis=1)          # the first angle beyond the supported kind
    k = np.where(np.any(g <= 0, axis=1), k, grid.size)
    lo = np.where(k > 0, grid[np.maximum(k - 1, 0)], 0.0)
    hi = np.where(k < grid.size, grid[np.minimum(k, grid.size - 1)], math.pi - theta)
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        ok = room(mid[:, None])[:, 0] > 0
        lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
    return lo[back].reshape(np.shape(ustar))[()]


def _derivatives(r, theta, ustar, d):
    """(dD*/d(delta1), d2D*/d(delta1)^2) by five-point central differences, with a
    step _FD_STEP times the filling angle."""
    h = _FD_STEP * d
    f = [_gaps(r, theta, ustar, d + k * h) for k in (-2, -1, 0, 1, 2)]
    d1 = (f[0] - 8.0 * f[1] + 8.0 * f[3] - f[4]) / (12.0 * h)
    d2 = (-f[0] + 16.0 * f[1] - 30.0 * f[2] + 16.0 * f[3] - f[4]) / (12.0 * h * h)
    return d1, d2


def folds(r, theta, ustar, bracket=None):
    """(delta1, D*, V*) arrays (shaped like u*) of the bridges at the largest gap at each
    suction: the stability limit of suction control. The gap is unimodal in delta1:
    the maximum of a grid of FOLD_GRID angles (or the given bracket (lo, hi) of
    filling angles, arrays like u*) is refined by bisection on the sign of the slope."""
    u = np.atleast_1d(np.asarray(ustar, dtype=float))
    top = np.asarray(delta1_max(r, theta, u)) * (1.0 - _TOP_MARGIN)
    if bracket is None:
        # geometric: at high suction the fold is at a filling angle of a fraction of a degree
        grid = top[:, None] * np.geomspace(_FOLD_GRID_MIN, 1.0, FOLD_GRID)
        D = _gaps(r, theta, u[:, None], grid)
        k = np.nanargmax(np.where(np.isfinite(D), D, -np.inf), axis=1)
        if np.any(k == 0):
            raise ArithmeticError("a fold below the smallest filling angle searched")
        rows = np.arange(u.size)
        lo = grid[rows, np.maximum(k - 1, 0)]
        hi = grid[rows, np.minimum(k + 1, FOLD_GRID - 1)]
        at_end = k == FOLD_GRID - 1
    else:
        lo, hi = (np.atleast_1d(np.asarray(x, dtype=float)).ravel() for x in bracket)
        lo, hi = np.maximum(lo, 0.0), np.minimum(hi, top)
        at_end = np.zeros(u.shape, dtype=bool)
    # Newton on the slope, kept inside the bracket (bisection where it would leave it);
    # the slope's rounding noise (~1e-13 rad in the root) sets the tolerance
    d = 0.5 * (lo + hi)
    act = np.flatnonzero(~at_end)
    for _ in range(_FOLD_STEPS):
        x, la, ha = d[act], lo[act], hi[act]
        g, g2 = _derivatives(r, theta, u[act], x)
        rising = g > 0
        la, ha = np.where(rising, x, la), np.where(rising, ha, x)
        with np.errstate(invalid="ignore", divide="ignore"):
            new = x - g / g2
        new = np.where((g2 < 0) & (new > la) & (new < ha), new, 0.5 * (la + ha))
        d[act], lo[act], hi[act] = new, la, ha
        act = act[np.abs(new - x) > _FOLD_XTOL * new]
        if not act.size:
            break
    d = np.where(at_end, top, d)
    b = bridges(r, theta, u, d)
    shape = np.shape(ustar)
    return d.reshape(shape)[()], b.D.reshape(shape)[()], b.V.reshape(shape)[()]


def fold(r, theta, ustar):
    """(delta1, D*, V*) of the bridge at the largest gap at the scalar suction u*."""
    d, D, V = folds(r, theta, np.array([float(ustar)]))
    return float(d[0]), float(D[0]), float(V[0])


def stable(r, theta, ustar, D, fold_at=None):
    """The stable bridges at gaps D* and suctions u* (arrays, broadcast together; the
    result is flat): a Bridge of arrays, invalid (NaN) where D* is beyond the fold or
    below the smallest gap of the supported stable branch. fold_at: folds(r, theta, u*)
    if known (arrays broadcast like u*).

    The stable branch runs from the fold to delta1_max with D* decreasing; each gap
    is found by a few bisections in delta1, then secant steps inside the bracket."""
    u, D = np.broadcast_arrays(np.asarray(ustar, dtype=float), np.asarray(D, dtype=float))
    shape = u.shape
    u, D = u.ravel(), D.ravel()
    if fold_at is None:
        d_fold, D_fold = (np.atleast_1d(x) for x in folds(r, theta, u)[:2])
    else:
        d_fold, D_fold = (np.broadcast_to(np.asarray(x, float), shape).ravel()
                          for x in fold_at[:2])
    # at delta1_max itself the meniscus can shrink to nothing (r = 1: both ends at beta = 0)
    top = np.asarray(delta1_max(r, theta, u)) * (1.0 - _TOP_MARGIN)
    d = np.full(u.shape, np.nan)
    ok = np.isfinite(D) & (D <= D_fold)
    sel = np.flatnonzero(ok)
    uu, DD, lo, hi = u[sel], D[sel], d_fold[sel].copy(), top[sel].copy()
    inside = DD >= _gaps(r, theta, uu, hi)
    sel, uu, DD, lo, hi = sel[inside], uu[inside], DD[inside], lo[inside], hi[inside]
    ok[:] = False
    ok[sel] = True
    for _ in range(_BISECT_STEPS):      # D(lo) >= target >= D(hi)
        mid = 0.5 * (lo + hi)
        above = _gaps(r, theta, uu, mid) >= DD
        lo, hi = np.where(above, mid, lo), np.where(above, hi, mid)
    x0, x1 = lo.copy(), hi.copy()
    f0, f1 = _gaps(r, theta, uu, x0) - DD, _gaps(r, theta, uu, x1) - DD
    act = np.arange(uu.size)            # the entries still iterating
    for _ in range(_SECANT_STEPS):
        a0, a1, g0, g1 = x0[act], x1[act], f0[act], f1[act]
        with np.errstate(invalid="ignore", divide="ignore"):
            x2 = np.where(g1 != g0, a1 - g1 * (a1 - a0) / (g1 - g0), a1)
        la, ha = lo[act], hi[act]
        x2 = np.where((x2 >= la) & (x2 <= ha), x2, 0.5 * (la + ha))
        f2 = _gaps(r, theta, uu[act], x2) - DD[act]
        lo[act], hi[act] = np.where(f2 >= 0, x2, la), np.where(f2 >= 0, ha, x2)
        x0[act], f0[act], x1[act], f1[act] = a1, g1, x2, f2
        act = act[(np.abs(x2 - a1) > 4e-16 * x2) & (f2 != 0)]
        if not act.size:
            break
    d[sel] = np.where(DD >= D_fold[sel], d_fold[sel], x1)
    out = bridges(r, theta, u, np.where(ok, d, 0.5 * top))
    for k in list(out):
        if k == "valid":
            out[k] = ok & out[k]
        elif k != "u":
            out[k] = np.where(ok, out[k], np.nan)
    return out


def rupture_suctions(r, theta, D, u_grid, fold_grid):
    """(u*, delta1) of the bridges whose stability limit is at each gap D* (array): the
    largest suction at which a bridge exists there, and its filling angle. u_grid
    (ascending) and fold_grid = folds(r, theta, u_grid) tabulate the fold, whose gap
    falls as the suction rises; NaN where D* is outside the fold gaps of the grid.
    Monotone cubic inverse interpolation of the table, then secant steps on the fold."""
    from scipy.interpolate import PchipInterpolator
    D = np.atleast_1d(np.asarray(D, dtype=float))
    u_grid = np.asarray(u_grid, float)
    dg, Dg = (np.asarray(x, float) for x in fold_grid[:2])
    if np.any(np.diff(Dg) >= 0) or np.any(np.diff(dg) > 0):
        raise ArithmeticError("the fold gap does not fall monotonically with the suction")
    inside = (D <= Dg[0]) & (D >= Dg[-1])
    Dc = np.clip(D, Dg[-1], Dg[0])
    u_of = PchipInterpolator(Dg[::-1], u_grid[::-1])
    j = np.clip(np.searchsorted(-Dg, -Dc, side="right") - 1, 0, u_grid.size - 2)
    u_lo, u_hi = u_grid[j], u_grid[j + 1]
    # the filling angles of the folds at both ends of a grid cell bracket those inside
    d_lo, d_hi = dg[j + 1] - 1e-9, dg[j] + 1e-9

    def gap_error(u):
        return folds(r, theta, u, bracket=(d_lo, d_hi))[1] - Dc

    u0 = np.clip(u_of(Dc), u_lo, u_hi)
    f0 = gap_error(u0)
    u1 = np.clip(u0 - f0 * u_of.derivative()(Dc), u_lo, u_hi)
    for _step in range(_ROOT_STEPS):
        f1 = gap_error(u1)
        done = (np.abs(f1) <= 2e-16 * np.maximum(Dc, 1e-3)) | (u1 == u0) | (f1 == f0)
        if np.all(done | ~inside):
            break
        with np.errstate(invalid="ignore", divide="ignore"):
            u2 = np.where(done, u1, u1 - f1 * (u1 - u0) / (f1 - f0))
        u0, f0, u1 = u1, f1, np.clip(u2, u_lo, u_hi)
    d = folds(r, theta, u1, bracket=(d_lo, d_hi))[0]
    return np.where(inside, u1, np.nan), np.where(inside, d, np.nan)
