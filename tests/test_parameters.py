"""Defaults, derived values, exact equilibrium spacing and validation."""
import math

import numpy as np
import pytest

import capillary
from model import batch_table, options
from model import parameters as P
from errors import ParameterError


def test_spec_derived_values():
    """SPEC.md section 1: m = 4.398e-15 kg, v = 0.1, S_r = 6.0226e-7 m, rho = 1.6577e6."""
    p = P.ChainParams()
    d = P.derive(p)
    assert d.mass == pytest.approx(4.398e-15, rel=1e-4)
    assert p.volume / p.radius ** 3 == pytest.approx(0.1, rel=1e-12)
    assert d.S_r == pytest.approx(6.0226e-7, rel=1e-4)
    assert d.rho == pytest.approx(1.6577e6, rel=1e-4)
    assert d.theta == pytest.approx(27.5 * math.pi / 180, rel=1e-15)
    assert d.m_eff == d.mass / 2


@pytest.mark.parametrize("alpha", [1.01, 1.1, 1.5, 2.0, 3.0, 4.5])
@pytest.mark.parametrize("n", [3, 32, 256, 1024])
def test_exact_spacing(alpha, n):
    """Every centre (i-1) d and every difference is exact: all gaps bit-identical."""
    p = P.make(n=n, alpha=alpha)
    d = P.derive(p)
    x = P.initial_positions(p, d)
    gaps = x[1:] - x[:-1] - 2 * p.radius
    assert np.all(gaps == gaps[0]) and gaps[0] == d.S0
    assert np.all(x[1:] - x[:-1] == d.spacing)
    mant, _ = math.frexp(d.spacing)
    assert (mant * 2 ** P.SPACING_BITS).is_integer()
    # rounding moves alpha by at most ~ 2^-24 relative of d
    assert abs(d.alpha / alpha - 1) < 2 ** -24 * d.spacing / d.S0 * 2
    assert d.alpha == d.S_r / d.S0


def test_naive_positions_are_not_exact():
    """Why the rounding is needed: (i-1)*(2R + S0) with an arbitrary S0 gives unequal gaps."""
    p = P.ChainParams(n=32)
    d_naive = 2 * p.radius + 6.022636379016056e-07 / 1.5
    x = np.arange(32) * d_naive
    gaps = x[1:] - x[:-1] - 2 * p.radius
    assert len(set(gaps.tolist())) > 1


def test_default_dt_and_limit():
    d = P.derive(P.ChainParams())
    assert d.dt == pytest.approx(d.t_contact / 50)
    assert d.dt_limit == pytest.approx(d.t_contact / 10)
    assert 5e-9 < d.t_contact < 2e-8  # SPEC.md section 10: about 1e-8 s
    with pytest.raises(ParameterError) as err:
        P.derive(P.make(dt=2 * d.dt_limit))
    assert err.value.param == "--dt" and "stability limit" in str(err.value)
    assert P.derive(P.make(dt=d.dt_limit)).dt == d.dt_limit


def test_noise_is_seeded():
    a = P.initial_positions(P.make(noise=1e-12, seed=3), P.derive(P.make()))
    b = P.initial_positions(P.make(noise=1e-12, seed=3), P.derive(P.make()))
    c = P.initial_positions(P.make(noise=1e-12, seed=4), P.derive(P.make()))
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert a[0] == 0 and a[-1] == 31 * P.derive(P.make()).spacing


BAD = [
    ({"n": "2"}, "--n"), ({"n": "abc"}, "--n"), ({"n": "3.5"}, "--n"),
    ({"alpha": "1"}, "--alpha"), ({"alpha": "0.5"}, "--alpha"), ({"alpha": "nan"}, "--alpha"),
    ({"radius": "-1e-6"}, "--radius"), ({"radius": "0"}, "--radius"),
    ({"density": "inf"}, "--density"), ({"young": "x"}, "--young"),
    ({"poisson": "0.5"}, "--poisson"), ({"theta_deg": "90"}, "--theta-deg"),
    ({"theta_deg": "-1"}, "--theta-deg"), ({"gamma": "0"}, "--gamma"),
    ({"volume": "-1e-19"}, "--volume"), ({"volume": "1e-17"}, "--volume"),
    ({"dissipation": "-1"}, "--dissipation"), ({"capillary": "magic"}, "--capillary"),
    ({"rupture": "x"}, "--rupture"), ({"front_criterion": "x"}, "--front-criterion"),
    ({"front_eps": "0"}, "--front-eps"), ({"front_eps": "1e-3,2"}, "--front-eps"),
    ({"dt": "-1"}, "--dt"), ({"t_max": "0"}, "--t-max"), ({"seed": "-1"}, "--seed"),
    ({"noise": "-1e-9"}, "--noise"), ({"bogus": "1"}, "bogus"),
    ({"theta_deg": "60"}, "--theta-deg"),  # Bagheri fit domain: theta <= 50 deg
]


@pytest.mark.parametrize("values, param", BAD)
def test_bad_values(values, param):
    with pytest.raises(ParameterError) as err:
        P.from_mapping(values)
    assert err.value.param == param
    msg = str(err.value)
    assert "\n" not in msg and "(valid: " in msg


def test_extrapolation_allowed_with_flag():
    with pytest.warns(Warning):
        capillary._warned.clear()
        p, _ = P.from_mapping({"volume": "3e-19", "allow_extrapolation": "true"})
    assert P.derive(p).extrapolated
    # so far outside the fit that its force turns negative: refused, not run
    with pytest.warns(Warning):
        p, _ = P.from_mapping({"volume": "1e-17", "allow_extrapolation": "true"})
    with pytest.raises(ParameterError, match="F0 = -"):
        P.derive(p)


def test_command_line_and_table(tmp_path):
    table = tmp_path / "t.table"
    table.write_text("# sweep\nn alpha! theta_deg description\n16 1.1 20 first  # one\n"
                     "\n= 2.0 = second\n")
    rows = batch_table.read_table(table)
    assert rows == {3: {"n": "16", "alpha": "1.1", "theta_deg": "20", "description": "first"},
                    5: {"n": "16", "alpha": "2.0", "theta_deg": "20", "description": "second"}}
    p, o = options.parse_args(["--alpha", "3"], "x", "y", environ={"YADE_BATCH": f"{table}:5"})
    assert (p.n, p.alpha, p.theta_deg) == (16, 3.0, 20.0)  # command line beats the table
    with pytest.raises(ParameterError):
        options.parse_args([], "x", "y", environ={"YADE_BATCH": f"{table}:4"})


def test_table_values_are_data_not_code(tmp_path):
    """YADE's readParamsFromTable eval()s cells; ours must refuse code."""
    victim = tmp_path / "victim"
    victim.write_text("still here")
    table = tmp_path / "t.table"
    table.write_text(f"n alpha\n__import__('os').remove('{victim}') 1.5\n")
    with pytest.raises(ParameterError) as err:
        options.parse_args([], "x", "y", environ={"YADE_BATCH": f"{table}:2"})
    assert err.value.param == "--n"
    assert victim.exists()


def test_unwritable_output(tmp_path):
    (tmp_path / "file").write_text("x")
    for bad in (tmp_path / "file", tmp_path / "file" / "run", tmp_path / "file" / "a" / "b"):
        with pytest.raises(ParameterError) as err:
            P.check_writable(bad)
        assert err.value.param == "--out"
    P.check_writable(tmp_path / "new" / "run")  # creatable: fine
    assert not (tmp_path / "new").exists()      # and checking wrote nothing
