"""Capillary laws and rupture distances against independent values.

Oracles: YADE's own C++ laws (a two-sphere pull-apart run in YADE), the
reference forces published in YADE's checkCapillaryModels.py, and values of
the Bagheri fit evaluated by hand at 40 digits (decimal arithmetic, see the
derivations next to the literals).
"""
import math
import warnings

import numpy as np
import pytest

import capillary as cap
from conftest import yade_json
from errors import ExtrapolationWarning, ParameterError

R, V, GAMMA = 1e-6, 1e-19, 0.0728
THETA = math.radians(27.5)


@pytest.fixture(scope="module")
def yade_oracle():
    return yade_json("capillary_oracle.py")


@pytest.mark.parametrize("law, ours", [
    ("Willett_numeric", cap.willett_numeric_force),
    ("Willett_analytic", cap.willett_analytic_force),
    ("Rabinovich", cap.rabinovich_force),
])
def test_equals_yade_viscelcapmat(yade_oracle, law, ours):
    """Our numpy law equals YADE's C++ law to 1e-9 at every gap of a pull-apart."""
    data = yade_oracle[law]
    gap, f_yade = np.array(data["gap"]), np.array(data["force"])
    assert gap.size > 500 and gap.max() > 0.9 * cap.rupture_distance(V, R, THETA)
    f_ours = ours(gap, V, R, THETA, GAMMA)
    assert np.max(np.abs(f_ours / f_yade - 1)) < 1e-9


def test_rupture_distance_equals_yade_scrit(yade_oracle):
    for law in ("Willett_numeric", "Willett_analytic", "Rabinovich"):
        assert cap.rupture_distance(V, R, THETA) == pytest.approx(yade_oracle[law]["sCrit"],
                                                                  rel=1e-12)
    # YADE stops the bridge at sCrit: the last gap with a force is just below it
    gaps = yade_oracle["Willett_numeric"]["gap"]
    s_r = cap.rupture_distance(V, R, THETA)
    assert max(gaps) < s_r and max(gaps) > s_r - 1e-9


def _yade_reference_gap(r_a, r_b):
    """Gap at which checkCapillaryModels.py reads its force (YADE scripts/checks-and-tests).

    The sphere starts at (r_a + r_b) * 0.99999 and moves at 0.001 m/s with
    dt = 0.001 * tc, tc = 0.001; O.run(250) evaluates the last force on the
    positions after 249 moves (NewtonIntegrator: pos += vel * dt).
    """
    z, dt = (r_a + r_b) * 0.99999, 0.001 * 0.001
    for _ in range(249):
        z += 0.001 * dt
    return z - (r_a + r_b)


@pytest.mark.parametrize("ours, r_b, gamma, vb, f_ref", [
    (cap.willett_numeric_force, 35.0e-6, 27.0e-3, 2.0e-19, 2.07328148666e-07),
    (cap.willett_analytic_force, 32.5e-6, 24.0e-3, 12.0e-19, 6.78192074e-07),
    (cap.rabinovich_force, 27.5e-6, 28.0e-3, 36.0e-19, 1.58617796928e-06),
])
def test_yade_published_reference_forces(ours, r_b, gamma, vb, f_ref):
    """The three reference forces of YADE's checkCapillaryModels.py (tolerance 1e-4 there)."""
    r_a = 19.0e-6
    r_eff = 2 * r_a * r_b / (r_a + r_b)  # YADE's ViscElCapPhys.R for unequal spheres
    f = ours(_yade_reference_gap(r_a, r_b), vb, r_eff, math.radians(10.0), gamma)
    assert f == pytest.approx(f_ref, rel=1e-4)


# Bagheri et al. 2024 evaluated by hand with 40-digit decimal arithmetic.
# Case A, the paper: v = V/R^3 = 0.1, theta = 27.5 deg, R = 1e-6 m, gamma = 0.0728 N/m:
#   a = 0.4158 v^0.2835 + 0.6474 = 0.8638634046596838
#   b = -0.2087 v^0.3113 + 2.267 = 2.165088674774788
#   f0 = 2 pi (1 - 0.3823 v^0.2586)(1 - a sin(theta)^b) = 4.154925289018850
#   a_s = 0.3187160407844072, b_s = 4.007506293776015, c = 1.096956601196180
#   S_r = (1 + theta/2)(V^(1/3) + V^(2/3)/(10 R)) = 6.022636379016058e-7 m
#   F(s) = f0 gamma R (1 + a_s s) / (1 + c b_s a_s s + c b_s s^2)
# Case B: v = 0.01, theta = 10 deg, R = 2e-5 m, gamma = 0.025 N/m:
#   a = 0.7600897680540213, b = 2.217235178681557, f0 = 5.466072268952429,
#   a_s = 0.2344352397223566, b_s = 9.242684926343196, c = 1.114148400883786,
#   S_r = 4.785822046105456e-6 m
HAND = [
    # (v, theta_deg, R, gamma, s = S/S_r, S_r, F)
    (0.1, 27.5, 1e-6, 0.0728, 0.0, 6.022636379016058e-7, 3.024785610405723e-07),
    (0.1, 27.5, 1e-6, 0.0728, 0.25, 6.022636379016058e-7, 2.009687514254857e-07),
    (0.1, 27.5, 1e-6, 0.0728, 0.5, 6.022636379016058e-7, 1.252627619807389e-07),
    (0.1, 27.5, 1e-6, 0.0728, 1.0, 6.022636379016058e-7, 5.868386148747672e-08),
    (0.01, 10.0, 2e-5, 0.025, 0.0, 4.785822046105456e-6, 2.733036134476215e-06),
    (0.01, 10.0, 2e-5, 0.025, 0.25, 4.785822046105456e-6, 1.287507577997250e-06),
    (0.01, 10.0, 2e-5, 0.025, 0.5, 4.785822046105456e-6, 6.385847136044842e-07),
    (0.01, 10.0, 2e-5, 0.025, 1.0, 4.785822046105456e-6, 2.460463595816920e-07),
]


@pytest.mark.parametrize("v, theta_deg, r, gamma, s, s_r, f_hand", HAND)
def test_bagheri_hand_values(v, theta_deg, r, gamma, s, s_r, f_hand):
    theta = math.radians(theta_deg)
    assert cap.rupture_distance(v * r ** 3, r, theta) == pytest.approx(s_r, rel=1e-14)
    assert cap.bagheri_force(s * s_r, v * r ** 3, r, theta, gamma) == pytest.approx(f_hand,
                                                                                   rel=1e-12)


def test_rupture_lian_by_hand():
    # Lian 1993: (1 + theta/2) V^(1/3) = (1 + 0.2399827721) * 4.641588833612779e-7
    assert cap.rupture_distance(V, R, THETA, "lian") == pytest.approx(5.755489e-7, rel=1e-6)


DOMAIN = [(v, th) for v in np.logspace(-6, -1, 11) for th in np.radians([0, 10, 20, 27.5, 40, 50])]


@pytest.mark.parametrize("v, theta", DOMAIN)
def test_bagheri_shape(v, theta):
    """Continuous at S = 0, positive, strictly decreasing on [0, S_r]."""
    vol = v * R ** 3
    s_r = cap.rupture_distance(vol, R, theta)
    S = np.linspace(0, s_r, 2001)
    f = cap.bagheri_force(S, vol, R, theta, GAMMA)
    assert np.all(f > 0)
    assert np.all(np.diff(f) < 0)
    assert cap.bagheri_force(-1e-9, vol, R, theta, GAMMA) == f[0]
    assert cap.bagheri_force(1e-12 * s_r, vol, R, theta, GAMMA) == pytest.approx(f[0], rel=1e-10)
    # never above the zero-volume limit 2 pi R gamma cos(theta) ... plus the filling term
    assert f[0] <= 2 * math.pi * R * GAMMA


def _max_bagheri_willett_difference(v_min, s_max):
    worst = 0.0
    for v in np.logspace(math.log10(v_min), -1, 13):
        for theta in np.radians([0, 5, 10, 15, 20]):
            vol = v * R ** 3
            S = np.linspace(0, s_max * cap.rupture_distance(vol, R, theta), 101)
            ratio = (cap.bagheri_force(S, vol, R, theta, GAMMA)
                     / cap.willett_numeric_force(S, vol, R, theta, GAMMA))
            worst = max(worst, float(np.max(np.abs(ratio - 1))))
    return worst


def test_bagheri_agrees_with_willett_where_both_hold():
    """Two independent fits of Young-Laplace solutions, theta <= 20 deg.

    Measured: at most 3.1 % for 1e-3 <= V/R^3 <= 0.1 and S <= 0.8 S_r, 8.1 %
    up to S_r. Below V/R^3 ~ 1e-4 they part ways because Willett's fit leaves
    its range (next test).
    """
    assert _max_bagheri_willett_difference(1e-3, 0.8) < 0.035
    assert _max_bagheri_willett_difference(1e-3, 1.0) < 0.09


def test_willett_fit_unphysical_at_tiny_volume():
    """At V/R^3 = 1e-6, theta = 0 Willett's F(0) exceeds the V -> 0 bound 2 pi R gamma;
    Bagheri's stays just below it (0.989). This is why the two differ there."""
    vol = 1e-6 * R ** 3
    bound = 2 * math.pi * R * GAMMA
    assert cap.willett_numeric_force(0.0, vol, R, 0.0, GAMMA) > 1.1 * bound
    assert 0.98 * bound < cap.bagheri_force(0.0, vol, R, 0.0, GAMMA) < bound


def test_contact_values_are_limits():
    for law in ("bagheri", "willett-numeric", "willett-analytic", "rabinovich"):
        f_c = cap.contact_force(law, V, R, THETA, GAMMA)
        assert cap.force(1e-15, law, V, R, THETA, GAMMA) == pytest.approx(f_c, rel=1e-6)
        assert cap.force(-1e-8, law, V, R, THETA, GAMMA) == f_c


def test_tabulated_law_interpolates():
    S = np.linspace(0, 1e-6, 11)
    table = np.vstack([S, 1e-7 * (1 - S / 2e-6)])
    assert cap.force(0.55e-6, "young-laplace", V, R, THETA, GAMMA, table) == pytest.approx(
        1e-7 * (1 - 0.55 / 2), rel=1e-12)
    assert cap.force(-1.0, "young-laplace", V, R, THETA, GAMMA, table) == 1e-7
    assert cap.force(2e-6, "young-laplace", V, R, THETA, GAMMA, table) == pytest.approx(0.5e-7)


def test_broadcasting():
    S = np.linspace(0, 5e-7, 6)[:, None]
    th = np.radians([10, 20, 30])[None, :]
    f = cap.bagheri_force(S, V, R, th, GAMMA)
    assert f.shape == (6, 3)
    assert f[2, 1] == cap.bagheri_force(S[2, 0], V, R, th[0, 1], GAMMA)
    assert np.ndim(cap.bagheri_force(1e-7, V, R, THETA, GAMMA)) == 0


def test_domain_warning_once():
    cap._warned.clear()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        cap.bagheri_force(1e-8, 0.5 * R ** 3, R, THETA, GAMMA)
        cap.bagheri_force(2e-8, 0.5 * R ** 3, R, THETA, GAMMA)
        cap.bagheri_force(1e-8, V, R, math.radians(55), GAMMA)
        cap.bagheri_force(1e-8, V, R, THETA, GAMMA)  # inside: no warning
    kinds = [w.category for w in caught]
    assert kinds == [ExtrapolationWarning, ExtrapolationWarning]
    assert "V/R^3 = 0.5" in str(caught[0].message)


@pytest.mark.parametrize("args, name", [
    ((1e-8, -1e-19, R, THETA, GAMMA), "V"),
    ((1e-8, float("nan"), R, THETA, GAMMA), "V"),
    ((1e-8, V, 0.0, THETA, GAMMA), "R"),
    ((1e-8, V, float("inf"), THETA, GAMMA), "R"),
    ((1e-8, V, R, THETA, -0.07), "gamma"),
    ((1e-8, V, R, math.pi / 2, GAMMA), "theta"),
    ((1e-8, V, R, -0.1, GAMMA), "theta"),
])
def test_non_physical_input(args, name):
    for f in (cap.bagheri_force, cap.willett_numeric_force, cap.rabinovich_force):
        with pytest.raises(ParameterError) as err:
            f(*args)
        assert err.value.param == name
        assert "\n" not in str(err.value) and "valid" in str(err.value)
