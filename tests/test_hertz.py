"""Viscoelastic Hertz contact against analytic results and YADE's kno."""
import math

import numpy as np
import pytest
from scipy.special import gamma as Gamma

import hertz
from model import parameters
from conftest import ROOT, yade_json

P = parameters.ChainParams()
RHO = hertz.stiffness(P.young, P.poisson, P.radius, P.radius)
M_EFF = 4 / 3 * math.pi * P.radius ** 3 * P.density / 2


def test_stiffness_by_hand():
    # 2 * 3.2e9 * sqrt(5e-7) / (3 * 0.91) = 1.657686...e6 (SPEC.md section 1: 1.6577e6)
    assert RHO == pytest.approx(2 * 3.2e9 * math.sqrt(5e-7) / 2.73, rel=1e-15)
    assert RHO == pytest.approx(1.6577e6, rel=1e-4)


def test_stiffness_equals_yade_mindlin_kno():
    kno = yade_json("capillary_oracle.py")["kno"]
    assert RHO == pytest.approx(kno, rel=1e-12)


def test_normal_force_values():
    xi = np.array([-1e-9, 0.0, 4e-9, 4e-9, 4e-9])
    xi_dot = np.array([5.0, 5.0, 0.0, 1.0, -100.0])
    f = hertz.normal_force(xi, xi_dot, RHO, 2.53e-9)
    assert f[0] == 0 and f[1] == 0
    assert f[2] == pytest.approx(-RHO * 4e-9 ** 1.5, rel=1e-14)
    assert f[3] == pytest.approx(-RHO * 4e-9 ** 1.5 - 1.5 * 2.53e-9 * RHO * math.sqrt(4e-9), rel=1e-14)
    # fast separation: the viscous term would pull, the clip keeps the force at 0
    assert f[4] == 0.0
    assert np.all(hertz.normal_force(np.linspace(0, 1e-8, 50), np.linspace(-10, 10, 50),
                                     RHO, 2.53e-9) <= 0)


def test_elastic_restitution_and_contact_time():
    """A = 0: e = 1, and the collision lasts Hertz's analytic contact time."""
    for v in (0.1, 1.0, 10.0):
        assert hertz.restitution(0.0, v, RHO, M_EFF) == pytest.approx(1.0, abs=1e-6)
        # t_c = 2 (2/5) B(2/5, 1/2) (5/4)^(2/5) (m^2 / (rho^2 v))^(1/5), B from Gamma functions
        coeff = 2 * 0.4 * Gamma(0.4) * Gamma(0.5) / Gamma(0.9) * 1.25 ** 0.4
        assert coeff == pytest.approx(3.2181, abs=1e-4)
        analytic = coeff * (M_EFF ** 2 / (RHO ** 2 * v)) ** 0.2
        a_tau = (M_EFF / RHO) ** 0.4 * v ** -0.2
        t_numeric = hertz._collide(0.0)[0] * a_tau
        assert t_numeric == pytest.approx(analytic, rel=5e-3)
        assert hertz.contact_time(v, RHO, M_EFF) == pytest.approx(analytic, rel=1e-12)
        # the same law in E*, R form: 2.87 (m^2 / (R E*^2 v))^(1/5), E* = E / (2 (1 - nu^2))
        e_star = P.young / (2 * (1 - P.poisson ** 2))
        assert t_numeric == pytest.approx(2.868 * (M_EFF ** 2 / (P.radius / 2 * e_star ** 2 * v))
                                          ** 0.2, rel=1e-3)


def test_restitution_falls_with_speed():
    e = [hertz.restitution(2.53e-9, v, RHO, M_EFF) for v in (0.01, 0.1, 1, 10, 100)]
    assert all(a > b for a, b in zip(e, e[1:]))
    assert 0 < e[-1] < e[0] < 1


def test_restitution_first_order_perturbation():
    """Weak damping: 1 - e = (3/2) A C1 (rho/m)^(2/5) v^(1/5), with
    C1 = 2 (5/4)^(3/5) (2/5) B(3/5, 3/2) = 1.15344 (energy lost on the elastic
    path; Ramirez, Poeschel, Brilliantov & Schwager, PRE 60, 4465, 1999)."""
    c1 = 2 * 1.25 ** 0.6 * 0.4 * Gamma(0.6) * Gamma(1.5) / Gamma(2.1)
    assert c1 == pytest.approx(1.15344, abs=1e-5)
    for v in (0.5, 2.0):
        A = 1e-4 / ((RHO / M_EFF) ** 0.4 * v ** 0.2)  # dimensionless damping 1e-4
        predicted = 1.5 * A * c1 * (RHO / M_EFF) ** 0.4 * v ** 0.2
        assert 1 - hertz.restitution(A, v, RHO, M_EFF) == pytest.approx(predicted, rel=1e-3)


@pytest.mark.parametrize("A, v", [(2.53e-9, 1.0), (1e-10, 3.0), (1e-8, 0.2)])
def test_dissipative_constant_inverts_restitution(A, v):
    e = hertz.restitution(A, v, RHO, M_EFF)
    assert hertz.dissipative_constant(e, v, RHO, M_EFF) == pytest.approx(A, rel=1e-8)


def test_paper_restitution_in_readme(capsys):
    """e(1 m/s) for the paper's A under our conventions, as the README states it.

    The paper says A = 2.53e-9 s gives e = 0.3 at 1 m/s; with the Hertz
    constant of SPEC.md section 5 it gives about 0.44 (we do not tune A).
    """
    e = hertz.restitution(2.53e-9, 1.0, RHO, M_EFF)
    a_03 = hertz.dissipative_constant(0.3, 1.0, RHO, M_EFF)
    print(f"e(1 m/s) = {e:.4f} for A = 2.53e-9 s; e = 0.3 needs A = {a_03:.4g} s")
    readme = (ROOT / "README.md").read_text()
    assert f"e(1 m/s) = {e:.3f}" in readme
    assert f"{a_03:.3g} s" in readme
    assert abs(e - 0.3) > 0.1
