"""Linear front theory (contact-laws/front_linear.py) against independent values.

Oracles: the root of (l/2) tanh(l/2) = 1 at 40 digits (mpmath) or by a plain
bisection; the spreading speed as a direct numerical minimum of sigma(l)/l
and as the complex saddle point of the dispersion relation; complex-step and
five-point differences of the capillary laws, and sympy on the Bagheri fit
written from SPEC.md section 4 (not from capillary.py); eigenvalues of the
lattice matrix; and the linearized chain integrated with scipy's DOP853.
"""
import math
import warnings

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

import capillary as cap
import front_linear as fl
import young_laplace as yl
from errors import ExtrapolationWarning, ParameterError

R, V, GAMMA, DENSITY = 1e-6, 1e-19, 0.0728, 1050.0
THETA = math.radians(27.5)
MASS = 4.0 / 3.0 * math.pi * R ** 3 * DENSITY
S_R = cap.rupture_distance(V, R, THETA)
# every registered closed-form law (a new one is tested here with no edit)
ANALYTIC_LAWS = tuple(entry.name for entry in cap.LAWS if not entry.tabulated)
GAPS = np.array([0.01, 0.1, 0.3, 0.5, 0.7, 0.9, 0.99]) * S_R


@pytest.fixture(autouse=True)
def _quiet():
    # V/R^3 = 0.1 sits on the edge of the Bagheri fit's domain
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExtrapolationWarning)
        yield


def _lambda_reference():
    """Root of (l/2) tanh(l/2) = 1, independently of the module (float)."""
    try:
        import mpmath
    except ImportError:
        lo, hi = 1.0, 4.0
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if 0.5 * mid * math.tanh(0.5 * mid) < 1 else (lo, mid)
        return 0.5 * (lo + hi), math.sinh(0.25 * (lo + hi))
    mpmath.mp.dps = 40
    lam = mpmath.findroot(lambda x: x / 2 * mpmath.tanh(x / 2) - 1, 2.4)
    return float(lam), float(2 * mpmath.cosh(lam / 2) / lam)


def _five_point(f, x, h):
    return (f(x - 2 * h) - 8 * f(x - h) + 8 * f(x + h) - f(x + 2 * h)) / (12 * h)


# --- the selected decay rate and the speed constant -------------------------

def test_lambda_star_root_and_constant():
    lam = fl.LAMBDA_STAR
    assert abs(0.5 * lam * math.tanh(0.5 * lam) - 1) < 1e-12
    lam_ref, c_ref = _lambda_reference()
    assert lam == pytest.approx(lam_ref, abs=1e-12)
    assert fl.SPEED_COEFF == pytest.approx(c_ref, rel=1e-12)
    assert fl.SPEED_COEFF == pytest.approx(math.sinh(0.5 * lam_ref), rel=1e-12)
    assert fl.SPEED_COEFF == pytest.approx(1.5088795615383, abs=1e-12)


def test_constant_is_the_minimum_of_sigma_over_lambda():
    """v*/(w0 d) = min over l > 0 of sigma(pi + i l)/l, sigma(q) = 2 sin(q/2) continued."""
    def speed(lam):
        return (2 * np.sin((math.pi + 1j * lam) / 2)).real / lam
    res = minimize_scalar(speed, bounds=(0.5, 6.0), method="bounded",
                          options={"xatol": 1e-10})
    assert res.x == pytest.approx(fl.LAMBDA_STAR, abs=1e-6)
    assert res.fun == pytest.approx(fl.SPEED_COEFF, rel=1e-12)
    # without the (-1)^j factor (q = i l) there is no growth at all: sigma^2 < 0
    lam = np.linspace(0.1, 6, 50)
    assert np.all((2 * np.sin(1j * lam / 2)) ** 2 < 0)


def test_saddle_point_and_pinch():
    """d/dq [sigma(q) + i q v] = 0 at q* = pi + i l*, v = v*; Re sigma is largest at
    Re q = pi along Im q = l*; D = -sigma''/2 > 0 (a proper pinch, Gaussian spreading)."""
    q = math.pi + 1j * fl.LAMBDA_STAR
    v = fl.SPEED_COEFF
    dsigma = np.cos(q / 2)                     # d/dq of 2 sin(q/2)
    assert abs(dsigma + 1j * v) < 1e-12
    # marginal stability: the envelope is stationary in the frame moving at v*
    assert abs((2 * np.sin(q / 2) + 1j * q * v).real) < 1e-12
    p = np.linspace(-math.pi, math.pi, 2001)
    growth = (2 * np.sin((q + p) / 2)).real
    assert np.argmax(growth) == 1000 and np.all(growth[p != 0] < growth[1000])
    d = -(-0.5 * np.sin(q / 2)) / 2            # D = -sigma''/2, sigma'' = -sin(q/2)/2
    assert abs(d.imag) < 1e-12 and d.real > 0
    assert d.real == pytest.approx(math.cosh(fl.LAMBDA_STAR / 2) / 4, rel=1e-12)


# --- dispersion relation ----------------------------------------------------

def test_growth_rate_equals_eigenvalues_of_ring():
    n, fp, m = 64, -0.37, 4.4e-15
    lap = -2 * np.eye(n) + np.eye(n, k=1) + np.eye(n, k=-1)
    lap[0, -1] = lap[-1, 0] = 1
    sig2 = np.sort(np.linalg.eigvalsh(fp / m * lap))
    q = 2 * math.pi * np.arange(n) / n
    expect = np.sort(fl.growth_rate(q, fp, m) ** 2)
    assert np.allclose(sig2, expect, rtol=1e-10, atol=1e-10 * expect.max())


def test_fastest_mode_is_the_dimer_mode():
    fp, m = -0.37, 4.4e-15
    q, smax = fl.fastest_mode(fp, m)
    assert q == math.pi and smax == pytest.approx(2 * math.sqrt(-fp / m), rel=1e-15)
    # fixed-end chain: the fastest eigenvector alternates in sign (neighbours move apart)
    n = 40
    lap = -2 * np.eye(n) + np.eye(n, k=1) + np.eye(n, k=-1)
    w, vec = np.linalg.eigh(fp / m * lap)
    top = vec[:, np.argmax(w)]
    assert np.all(np.sign(top[1:]) == -np.sign(top[:-1]))
    assert math.sqrt(w.max()) == pytest.approx(smax, rel=5e-3)
    assert math.sqrt(w.max()) < smax


def test_refuses_stable_or_bad_input():
    with pytest.raises(ParameterError):
        fl.spreading_speed(0.1, MASS, 2.3e-6)
    with pytest.raises(ParameterError):
        fl.fastest_mode(-0.1, -1.0)
    with pytest.raises(ParameterError):
        fl.force_slope(0.0, "bagheri", V, R, THETA, GAMMA)
    with pytest.raises(ParameterError):
        fl.force_slope(1e-7, "no-such-law", V, R, THETA, GAMMA)


# --- F'(S) of every capillary law ---------------------------------------------

@pytest.mark.parametrize("law", ANALYTIC_LAWS)
def test_slope_equals_complex_step(law):
    """Complex step of the coded law: exact to rounding, no cancellation."""
    code, c, _, tab = cap.prepare(law, V, R, THETA, GAMMA)
    h = 1e-30 * GAPS
    cs = cap.separated_kernel(GAPS + 1j * h, code, c, tab).imag / h
    assert np.max(np.abs(fl.force_slope(GAPS, law, V, R, THETA, GAMMA) / cs - 1)) < 1e-12


@pytest.mark.parametrize("law", ANALYTIC_LAWS)
def test_slope_equals_finite_difference_of_public_force(law):
    fd = _five_point(lambda s: cap.force(s, law, V, R, THETA, GAMMA), GAPS, 1e-3 * GAPS)
    ours = fl.force_slope(GAPS, law, V, R, THETA, GAMMA)
    assert np.max(np.abs(ours / fd - 1)) < 1e-6
    # scalar in, scalar out
    assert fl.force_slope(float(GAPS[2]), law, V, R, THETA, GAMMA) == ours[2]


def test_bagheri_slope_equals_sympy_of_spec_formula():
    sp = pytest.importorskip("sympy")
    S = sp.Symbol("S")
    v, th = sp.Float(V / R ** 3, 30), sp.Float(THETA, 30)
    a = 0.4158 * v ** 0.2835 + 0.6474
    b = -0.2087 * v ** 0.3113 + 2.267
    f0 = GAMMA * R * 2 * sp.pi * (1 - 0.3823 * v ** 0.2586) * (1 - a * sp.sin(th) ** b)
    a_s = -0.3319 * v ** 0.4974 + 0.6717 * v ** 0.1995
    b_s = 13.84 * v ** -0.3909 - 12.11 * v ** -0.3945
    c = ((-0.007815 * sp.log(v) ** 2 - 0.2105 * sp.log(v) - 1.426) * th ** 3
         + (-1.78 * v ** 0.8351 + 0.6669 * v ** -0.01391) * th + 1)
    s_r = (1 + th / 2) * (sp.Float(V, 30) ** sp.Rational(1, 3)
                          + sp.Float(V, 30) ** sp.Rational(2, 3) / (10 * R))
    s = S / s_r
    dF = sp.diff(f0 * (1 + a_s * s) / (1 + c * b_s * a_s * s + c * b_s * s ** 2), S)
    ref = np.array([float(dF.subs(S, g).evalf(30)) for g in GAPS])
    ours = fl.force_slope(GAPS, "bagheri", V, R, THETA, GAMMA)
    assert np.max(np.abs(ours / ref - 1)) < 1e-9


def test_young_laplace_slope_equals_finite_difference_of_force_curve():
    s_f = yl.rupture_distance(V, R, THETA)
    gaps = np.array([0.05, 0.3, 0.6, 0.9, 0.98]) * s_f
    h = 3e-4 * s_f
    fd = _five_point(lambda s: yl.force_curve(s, V, R, THETA, GAMMA), gaps, h)
    ours = fl.force_slope(gaps, "young-laplace", V, R, THETA, GAMMA)
    assert np.max(np.abs(ours / fd - 1)) < 1e-6
    # within 2h of contact (one-sided differences inside the module)
    tiny = np.array([1e-6, 1e-4]) * s_f
    fd0 = _five_point(lambda s: yl.force_curve(s, V, R, THETA, GAMMA), tiny + 2.1e-5 * s_f,
                      1e-5 * s_f)
    assert np.allclose(fl.force_slope(tiny, "young-laplace", V, R, THETA, GAMMA), fd0,
                       rtol=2e-3)
    # the table is not what is differentiated: a coarse table changes nothing
    table = np.vstack([np.linspace(0, s_f, 5), yl.force_curve(np.linspace(0, s_f, 5), V, R,
                                                             THETA, GAMMA)])
    assert np.array_equal(fl.force_slope(gaps, "young-laplace", V, R, THETA, GAMMA, table),
                          ours)
    assert np.isnan(fl.force_slope(1.01 * s_f, "young-laplace", V, R, THETA, GAMMA))


def test_young_laplace_slope_diverges_at_the_fold_like_inverse_sqrt():
    s_f = yl.rupture_distance(V, R, THETA)
    d = np.array([1e-3, 1e-5]) * s_f
    k = fl.force_slope(s_f - d, "young-laplace", V, R, THETA, GAMMA)
    assert k[1] / k[0] == pytest.approx(10.0, rel=0.02)


@pytest.mark.parametrize("law", cap.names())
def test_force_falls_with_gap_everywhere_before_rupture(law):
    s_r = yl.rupture_distance(V, R, THETA) if cap.law(law).tabulated else S_R
    gaps = np.linspace(0, s_r, 41)[1:-1]
    assert np.all(fl.force_slope(gaps, law, V, R, THETA, GAMMA) < 0)


# --- the linearized chain integrated with scipy ---------------------------------

def _arrivals(sol_t, u, level):
    """First time |u_j| > level for each row of u, by linear interpolation of
    log|u| in log t (exact for the power laws u ~ t^k of early times)."""
    with np.errstate(divide="ignore"):
        logu, logt = np.log(np.abs(u)), np.log(sol_t)
    out = np.full(u.shape[0], np.nan)
    target = math.log(level)
    for j, row in enumerate(logu):
        k = int(np.argmax(row > target))
        if row[k] > target and k > 0 and np.isfinite(row[k - 1]):
            out[j] = math.exp(logt[k - 1] + (target - row[k - 1]) / (row[k] - row[k - 1])
                              * (logt[k] - logt[k - 1]))
    return out


@pytest.fixture(scope="module")
def lattice():
    """u_j'' = -(u_{j+1} - 2 u_j + u_{j-1}) (w0 = 1, d = 1), sites 1..400, fixed
    u_0 = u_401 = 0, u_1(0) = 1. Ahead of the front u is tiny but exactly
    propagated (relative errors only); the arrival times below do not change,
    to 1e-10, with rtol = 1e-12 or atol = 1e-250."""
    n = 400

    def rhs(_, y):
        u = y[:n]
        lap = -2 * u
        lap[1:] += u[:-1]
        lap[:-1] += u[1:]
        return np.concatenate([y[n:], -lap])

    y0 = np.zeros(2 * n)
    y0[0] = 1.0
    t = np.arange(0.05, 222.0, 0.05)
    sol = solve_ivp(rhs, (0, t[-1]), y0, method="DOP853", rtol=1e-10, atol=1e-150,
                    first_step=1e-3, t_eval=t)
    assert sol.success
    return sol.t, sol.y[:n]


def test_linear_lattice_front_speed_approaches_v_star(lattice):
    t, u = lattice
    sites = np.arange(1, u.shape[0] + 1)
    mid = (sites >= 100) & (sites <= 300)
    lam, vstar = _lambda_reference()
    for level in (1e-12, 1e-6, 1.0, 1e6, 1e12):
        arr = _arrivals(t, u, level)
        assert np.all(np.isfinite(arr[mid]))
        speed = np.polyfit(arr[mid], sites[mid], 1)[0]
        assert speed == pytest.approx(vstar, rel=2e-3), level
    # the approach from below: v(tau) = v* - 1/(2 l* tau) for the linear problem
    arr = _arrivals(t, u, 1.0)
    for a, b in ((40, 80), (150, 200), (250, 300)):
        w = (sites >= a) & (sites <= b)
        v = np.polyfit(arr[w], sites[w], 1)[0]
        assert v < vstar
        assert (vstar - v) * 2 * lam * arr[w].mean() == pytest.approx(1.0, abs=0.03)
    # a threshold only shifts the front: by ln(ratio)/l* sites, ln(ratio)/(l* v*) in time
    shift = _arrivals(t, u, 1.0)[299] - _arrivals(t, u, 1e-12)[299]
    assert shift == pytest.approx(math.log(1e12) / (lam * vstar), rel=0.015)


def test_cut_chain_arrivals_equal_integrated_linear_cut_chain():
    """The series of cut_chain_arrivals against DOP853 on the same linear ODE."""
    n = 40
    m = n - 2

    def rhs(_, y):
        u = y[:m]                      # spheres 2..n-1; sphere n is fixed (u = 0)
        acc = np.empty(m)
        acc[0] = 1.0 + u[0] - u[1]     # bridge 1 cut: sphere 2 feels only bridge 2
        acc[1:-1] = -(u[2:] - 2 * u[1:-1] + u[:-2])
        acc[-1] = -(0.0 - 2 * u[-1] + u[-2])
        return np.concatenate([y[m:], acc])

    t = np.concatenate([np.geomspace(1e-9, 1.0, 2000)[:-1], np.arange(1.0, 40.0, 0.002)])
    sol = solve_ivp(rhs, (0, t[-1]), np.zeros(2 * m), method="DOP853", rtol=1e-12,
                    atol=1e-200, first_step=1e-10, t_eval=t)
    u = np.vstack([sol.y[:m], np.zeros(t.size)])
    rel = np.abs(u[1:] - u[:-1])        # |F_i/F_i(0) - 1| of bridges 2..n-1
    for eps in (1e-16, 1e-8, 1e-2):
        ours = fl.cut_chain_arrivals(n, eps)
        ref = _arrivals(sol.t, rel, eps)
        assert np.allclose(ours, ref, rtol=2e-6, atol=0), eps


# --- SI: the default chain ---------------------------------------------------

def test_default_chain_in_si_units():
    S0 = S_R / 2.0                      # alpha = 2, spacing not rounded
    d = 2 * R + S0
    th = fl.chain_linear_theory(S0, d, MASS, "bagheri", V, R, THETA, GAMMA)
    fd = _five_point(lambda s: cap.bagheri_force(s, V, R, THETA, GAMMA), S0, 1e-3 * S0)
    w0 = math.sqrt(-fd / MASS)
    lam, c = _lambda_reference()
    assert th.F_prime == pytest.approx(fd, rel=1e-6) and th.F_prime < 0
    assert th.omega0 == pytest.approx(w0, rel=1e-6)
    assert th.sigma_max == pytest.approx(2 * w0, rel=1e-6)
    assert th.growth_time == pytest.approx(1 / (2 * w0), rel=1e-6)
    assert th.lambda_star == pytest.approx(lam, abs=1e-12)
    assert th.v_star == pytest.approx(c * w0 * d, rel=1e-6)
    # tens of m/s, like the measured nonlinear fronts (33-77 m/s at alpha = 2)
    assert math.isfinite(th.v_star) and 20.0 < th.v_star < 50.0
    assert th.v_star == pytest.approx(32.0, abs=0.1)
    with pytest.raises(Exception):
        th.v_star = 0.0                 # frozen
