"""Tests of the Young-Laplace liquid-bridge ground truth (contact-laws/young_laplace.py).

Reference values come from outside the module: the V -> 0 limit 2 pi R gamma
cos(theta); the toroidal (Fisher) approximation and a second, independent
integration of the Young-Laplace ODE, both coded here; and published closed
forms: Willett et al., Langmuir 16, 9396 (2000), eq. 15 and the analytic
approximation; Lian, Thornton & Adams, J. Colloid Interface Sci. 161, 138
(1993); Bagheri, Roy & Poeschel, Comput. Part. Mech. 11, 2179 (2024), eq. 24
(as given in the project's SPEC.md, section 4).
"""
import math
import time

import numpy as np
import pytest
from scipy.integrate import quad, simpson, solve_ivp
from scipy.optimize import brentq

import young_laplace as yl

DEG = math.pi / 180
# the project's main case (SPEC.md section 1)
R0, V0, THETA0, GAMMA0 = 1e-6, 1e-19, 27.5 * DEG, 0.0728


def willett_eq15(V, R, theta):
    """Rupture distance of Willett et al. (2000), eq. 15, dimensional form (m)."""
    return (1 + theta / 2) * (V ** (1 / 3) + V ** (2 / 3) / (10 * R))


def lian_rupture(V, theta):
    """Rupture distance of Lian, Thornton & Adams (1993), (1 + theta/2) V^(1/3) (m)."""
    return (1 + theta / 2) * V ** (1 / 3)


def toroidal_contact(v, theta):
    """Toroidal approximation at contact (S = 0, R = 1): meridian a circle of
    radius rho, neck radius rn, gorge-method force F/gamma = pi rn (1 + rn/rho).
    The filling angle is solved from the volume, itself a quadrature of the
    circular profile. Returns (F / gamma, delta)."""
    def shape(delta):
        zc = 1 - math.cos(delta)
        rho = zc / math.cos(delta + theta)
        rn = math.sin(delta) - rho * (1 - math.sin(delta + theta))
        vrev = quad(lambda z: math.pi * (rn + rho - math.sqrt(rho * rho - z * z)) ** 2,
                    0, zc, epsabs=0, epsrel=1e-13)[0]
        vol = 2 * (vrev - math.pi * zc * zc * (3 - zc) / 3)
        return vol, math.pi * rn * (1 + rn / rho)

    delta = brentq(lambda d: shape(d)[0] - v, 1e-4, 1.0, xtol=1e-15)
    return shape(delta)[1], delta


def shoot_from_contact(b):
    """Integrate r'' = (1 + r'^2)/r - kappa (1 + r'^2)^(3/2) in z (R = 1) from the
    solution's contact line, as given by its filling angle, curvature and gap,
    down to the mid-plane. Returns (r(0), r'(0), V/R^3)."""
    R, theta, delta = b.R, b.theta, b.filling_angle
    k, s = b.curvature * R, b.S / R
    zc = 1 + s / 2 - math.cos(delta)

    def rhs(_, y):
        r, p, _vol = y
        q = 1 + p * p
        return [p, q / r - k * q ** 1.5, math.pi * r * r]

    sol = solve_ivp(rhs, (zc, 0.0), [math.sin(delta), 1 / math.tan(delta + theta), 0.0],
                    method="DOP853", rtol=1e-12, atol=1e-15)
    r0, p0, vol = sol.y[:, -1]
    a = 1 - math.cos(delta)
    return r0, p0, 2 * (-vol - math.pi * a * a * (3 - a) / 3)


CASES = [(1e-5, 0.0), (1e-3, 20 * DEG), (0.1, THETA0), (1e-2, 45 * DEG)]


def test_contact_force_tends_to_2piRgamma_cos_theta_as_volume_vanishes():
    # the deficit 1 - F/(2 pi R gamma cos theta) vanishes slowly, about like
    # V^(1/4): 0.4 % at V/R^3 = 1e-8, 1.1-1.4 % at 1e-6
    R, gamma = 1e-6, 0.07
    for theta in (0.0, THETA0):
        limit = 2 * math.pi * R * gamma * math.cos(theta)
        ratios = [yl.bridge(0.0, v * R ** 3, R, theta, gamma).force / limit
                  for v in (1e-8, 1e-6, 1e-4, 1e-2, 0.1)]
        assert 0.995 < ratios[0] < 1.0
        assert 0.985 < ratios[1] < 1.0
        assert all(a > b for a, b in zip(ratios, ratios[1:])), ratios


def test_contact_force_matches_toroidal_approximation_at_small_volume():
    # at contact the meridian tends to a circle as V -> 0, so the toroidal
    # approximation becomes exact; its error falls roughly like V^(1/4)
    devs = []
    for v in (1e-8, 1e-6, 1e-4):
        for theta in (0.0, THETA0):
            f_tor, d_tor = toroidal_contact(v, theta)
            b = yl.bridge(0.0, v, 1.0, theta, 1.0)
            devs.append(abs(f_tor / b.force - 1))
            assert b.filling_angle == pytest.approx(d_tor, rel=1e-3)
    assert max(devs[:2]) < 0.0015 and max(devs[2:4]) < 0.004 and max(devs[4:]) < 0.012
    assert max(devs[:2]) < min(devs[2:4]) and max(devs[2:4]) < min(devs[4:])


@pytest.mark.parametrize("v,theta", CASES)
def test_volume_from_returned_profile(v, theta):
    R = 2e-6
    V = v * R ** 3
    rup = yl.rupture_distance(V, R, theta)
    for S in (0.0, 0.5 * rup, 0.99 * rup):
        b = yl.bridge(S, V, R, theta, 0.05)
        z, r = b.z, b.r
        assert z[0] == 0 and z[-1] == pytest.approx(b.z_contact, rel=1e-12)
        cap = z[-1] - S / 2  # the sphere's lowest point is at z = S/2
        vol = 2 * (simpson(math.pi * r * r, x=z) - math.pi * cap * cap * (3 * R - cap) / 3)
        assert vol == pytest.approx(V, rel=1e-8)
        assert b.volume == pytest.approx(V, rel=1e-8)
        # contact line on the sphere surface
        assert math.hypot(r[-1], z[-1] - (R + S / 2)) == pytest.approx(R, rel=1e-10)
        # area as a sum of conical frusta (second order in the spacing)
        frusta = np.sum(math.pi * (r[1:] + r[:-1]) * np.hypot(np.diff(r), np.diff(z)))
        assert 2 * frusta == pytest.approx(b.area, rel=1e-6)
        zf, rf = b.full_profile()
        assert np.all(np.diff(zf) > 0) and zf[0] == -z[-1] and rf[0] == r[-1]


@pytest.mark.parametrize("v,theta", CASES)
def test_independent_young_laplace_integration(v, theta):
    rup = yl.rupture_distance(v, 1.0, theta)
    for S in np.linspace(0, 0.999 * rup, 5):
        b = yl.bridge(S, v, 1.0, theta, 1.0)
        r0, p0, vol = shoot_from_contact(b)
        assert abs(p0) < 1e-7          # symmetric: a neck exactly at the mid-plane
        assert r0 == pytest.approx(b.neck_radius, rel=1e-8)
        assert vol == pytest.approx(v, rel=1e-8)


@pytest.mark.parametrize("v,theta", CASES + [(V0 / R0 ** 3, 0.0), (1e-4, 45 * DEG)])
def test_force_at_neck_equals_force_at_contact_line(v, theta):
    R, gamma = R0, GAMMA0
    V = v * R ** 3
    rup = yl.rupture_distance(V, R, theta)
    S = np.linspace(0, 0.99 * rup, 12)
    curve = yl.force_curve(S, V, R, theta, gamma)
    for Si, Fi in zip(S, curve):
        b = yl.bridge(Si, V, R, theta, gamma)
        assert b.force == pytest.approx(b.force_contact_line, rel=1e-8)
        assert abs(b.neck_slope) < 1e-8
        assert Fi == pytest.approx(b.force, rel=1e-8)
        # the same force, written out from the returned fields
        dp = gamma * b.curvature
        assert b.laplace_pressure == pytest.approx(dp, rel=1e-14)
        rc = R * math.sin(b.filling_angle)
        f_cl = 2 * math.pi * gamma * rc * math.sin(b.filling_angle + theta) - math.pi * rc * rc * dp
        assert f_cl == pytest.approx(b.force, rel=1e-8)


def test_force_curve_order_and_shape_do_not_matter():
    rup = yl.rupture_distance(V0, R0, THETA0)
    S = np.linspace(0, 1.01 * rup, 40)
    ref = yl.force_curve(S, V0, R0, THETA0, GAMMA0)
    perm = np.random.default_rng(0).permutation(40)
    shuffled = yl.force_curve(S[perm].reshape(5, 8), V0, R0, THETA0, GAMMA0)
    assert shuffled.shape == (5, 8)
    np.testing.assert_allclose(shuffled.ravel(), ref[perm], rtol=1e-10)
    assert np.isnan(ref[-1]) and np.all(np.isfinite(ref[:-1]))
    assert yl.force_curve(0.5 * rup, V0, R0, THETA0, GAMMA0) == pytest.approx(
        yl.bridge(0.5 * rup, V0, R0, THETA0, GAMMA0).force, rel=1e-10)


def test_laplace_pressure_sign_convention():
    # concave bridge at contact: suction, pressure adds to the attraction
    b = yl.bridge(0.0, 1e-3, 1.0, 0.0, 1.0)
    assert b.laplace_pressure < 0 and b.force > 2 * math.pi * b.neck_radius


def test_rupture_distance_vs_willett_eq15():
    for v in (1e-4, 1e-3, 1e-2):
        # theta = 0: eq. 15 is within 1 %
        assert yl.rupture_distance(v, 1.0, 0.0) == pytest.approx(willett_eq15(v, 1.0, 0.0), rel=0.01)
        for theta in (10 * DEG, 20 * DEG, THETA0):
            # the linear factor (1 + theta/2) overestimates by up to 3.8 % near 10 deg
            assert yl.rupture_distance(v, 1.0, theta) == pytest.approx(
                willett_eq15(v, 1.0, theta), rel=0.04)
    # the project's case: eq. 15 gives 6.0226e-7 m (SPEC.md section 1)
    assert willett_eq15(V0, R0, THETA0) == pytest.approx(6.0226e-7, rel=1e-4)
    assert yl.rupture_distance(V0, R0, THETA0) == pytest.approx(6.0226e-7, rel=0.01)


def test_rupture_distance_vs_lian():
    for v in (1e-4, 1e-3, 1e-2, 0.1):
        for theta in (0.0, 20 * DEG, THETA0):
            assert yl.rupture_distance(v, 1.0, theta) == pytest.approx(lian_rupture(v, theta), rel=0.06)
        assert yl.rupture_distance(v, 1.0, 45 * DEG) == pytest.approx(lian_rupture(v, 45 * DEG), rel=0.10)


def test_rupture_distance_is_scale_free_and_gamma_free():
    rup = yl.rupture_distance(V0, R0, THETA0)
    assert yl.rupture_distance(V0 * 8e9, R0 * 2e3, THETA0) == pytest.approx(rup * 2e3, rel=1e-10)
    b1 = yl.bridge(0.3 * rup, V0, R0, THETA0, 0.01)
    b2 = yl.bridge(0.3 * rup, V0, R0, THETA0, 0.07)
    assert b2.force == pytest.approx(7 * b1.force, rel=1e-10)
    assert b1.filling_angle == pytest.approx(b2.filling_angle, rel=1e-12)


def test_willett_analytic_approximation_at_small_separation():
    # Willett et al. (2000): F = 2 pi R gamma cos(theta) / (1 + 2.1 s + 10 s^2),
    # s = (S/2) sqrt(R/V), a small-volume form: its error shrinks with V
    def analytic(S, v):
        sh = S / 2 / math.sqrt(v)
        return 2 * math.pi / (1 + 2.1 * sh + 10 * sh * sh)

    for v, tol in ((1e-3, 0.08), (1e-5, 0.03)):
        rup = yl.rupture_distance(v, 1.0, 0.0)
        S = np.array([0.01, 0.05, 0.1, 0.2]) * rup
        F = yl.force_curve(S, v, 1.0, 0.0, 1.0)
        for Si, Fi in zip(S, F):
            assert Fi == pytest.approx(analytic(Si, v), rel=tol)


def test_contact_force_vs_bagheri_fit():
    # Bagheri et al. (2024) eq. 24, a fit to Young-Laplace solutions for
    # 1e-6 <= V/R^3 <= 0.1 and theta <= 50 deg
    def bagheri(v, theta):
        a = 0.4158 * v ** 0.2835 + 0.6474
        b = -0.2087 * v ** 0.3113 + 2.267
        return 2 * math.pi * (1 - 0.3823 * v ** 0.2586) * (1 - a * math.sin(theta) ** b)

    for v in (1e-5, 1e-3, 1e-2, 0.1):
        for theta in (0.0, 20 * DEG, THETA0, 45 * DEG):
            assert yl.bridge(0.0, v, 1.0, theta, 1.0).force == pytest.approx(bagheri(v, theta), rel=0.01)


@pytest.mark.parametrize("v", [1e-4, 1e-3, 1e-2, 0.1])
@pytest.mark.parametrize("theta", [0.0, 20 * DEG, THETA0, 45 * DEG])
def test_robust_from_contact_to_rupture(v, theta):
    R, gamma = R0, GAMMA0
    V = v * R ** 3
    rup = yl.rupture_distance(V, R, theta)
    S = np.linspace(0, 0.999 * rup, 8)
    F = [yl.bridge(Si, V, R, theta, gamma).force for Si in S]
    assert all(math.isfinite(f) and f > 0 for f in F)
    assert all(a > b for a, b in zip(F, F[1:]))
    assert yl.bridge(rup, V, R, theta, gamma).force > 0
    with pytest.raises(yl.NoBridgeSolution, match=r"S = .* rupture distance"):
        yl.bridge(rup * 1.0001, V, R, theta, gamma)
    curve = yl.force_curve(np.array([0.5 * rup, 1.0001 * rup]), V, R, theta, gamma)
    assert curve[0] > 0 and np.isnan(curve[1])


def test_paper_force_curve_is_fast():
    if hasattr(yl._branch, "cache_clear"):
        yl._branch.cache_clear()
    t0 = time.perf_counter()
    rup = yl.rupture_distance(V0, R0, THETA0)
    F = yl.force_curve(np.linspace(0, rup, 100), V0, R0, THETA0, GAMMA0)
    assert time.perf_counter() - t0 < 30
    assert np.all(np.isfinite(F)) and np.all(F > 0) and np.all(np.diff(F) < 0)


@pytest.mark.parametrize("kwargs,name", [
    (dict(S=-1e-9), "S"), (dict(S=math.nan), "S"), (dict(V=0.0), "V"), (dict(V=-1e-19), "V"),
    (dict(V=math.inf), "V"), (dict(R=0.0), "R"), (dict(gamma=-0.1), "gamma"),
    (dict(gamma=math.nan), "gamma"), (dict(theta=-0.1), "theta"), (dict(theta=math.pi / 2), "theta"),
])
def test_invalid_input(kwargs, name):
    args = dict(S=1e-7, V=V0, R=R0, theta=THETA0, gamma=GAMMA0)
    args.update(kwargs)
    with pytest.raises(ValueError) as err:
        yl.bridge(**args)
    msg = str(err.value)
    assert msg.startswith(name + ":") and "valid" in msg and "\n" not in msg
    assert not isinstance(err.value, yl.NoBridgeSolution)


def test_unsupported_convex_bridge_is_refused():
    with pytest.raises(ValueError, match="convex"):
        yl.rupture_distance(0.1, 1.0, 75 * DEG)
