"""One record per capillary law: a law added to the registry reaches every consumer, or is
refused by it with a one-line error; an unknown law is an error everywhere, never a
fallback to another law. The dummy law (tests/dummy_law.py) is not the project's."""
import math
import warnings

import numpy as np
import pytest
from scipy.integrate import quad

import capillary
import dummy_law
import front_linear
from conftest import yade_json
from errors import ExtrapolationWarning, ParameterError
from model import engines, options, parameters

V, R, THETA, GAMMA = 1e-19, 1e-6, math.radians(27.5), 0.0728


@pytest.fixture
def registered():
    """The dummy law in the registry for one test, removed afterwards."""
    before = list(capillary.LAWS)
    code = dummy_law.register()
    yield code
    capillary.LAWS[:] = before


def test_the_registry_is_the_list_of_laws():
    assert capillary.names() == tuple(entry.name for entry in capillary.LAWS)
    for i, entry in enumerate(capillary.LAWS):
        assert capillary.code(entry.name) == i and capillary.law(i) is entry
        assert capillary.law(entry.name) is entry
    with pytest.raises(ParameterError):
        capillary.register(capillary.LAWS[0])  # a name is registered once


def test_force_and_slope_come_from_the_record(registered):
    S = np.linspace(1e-9, 5e-7, 50)
    want = dummy_law.expected_force(S, V, R, THETA, GAMMA)
    assert np.allclose(capillary.force(S, dummy_law.NAME, V, R, THETA, GAMMA), want, rtol=1e-14)
    assert capillary.contact_force(dummy_law.NAME, V, R, THETA, GAMMA) == pytest.approx(
        dummy_law.contact(V, R, THETA, GAMMA), rel=1e-15)
    h = 1e-4 * S
    fd = (dummy_law.expected_force(S + h, V, R, THETA, GAMMA)
          - dummy_law.expected_force(S - h, V, R, THETA, GAMMA)) / (2 * h)
    slope = front_linear.force_slope(S, dummy_law.NAME, V, R, THETA, GAMMA)
    assert np.allclose(slope, fd, rtol=1e-6)


def test_the_model_runs_it(registered):
    p = parameters.make(capillary=dummy_law.NAME, alpha=1.5)
    d = parameters.derive(p)
    assert d.law == registered
    assert d.F0 == pytest.approx(float(dummy_law.expected_force(d.S0, V, R, THETA, GAMMA)),
                                 rel=1e-14)
    work = quad(lambda s: float(dummy_law.expected_force(s, V, R, THETA, GAMMA)), 0, d.S_r)[0]
    assert d.work == pytest.approx(work, rel=1e-6)
    theory = front_linear.chain_linear_theory(d.S0, d.spacing, d.mass, dummy_law.NAME, V, R,
                                              THETA, GAMMA)
    c0, ell = dummy_law.contact(V, R, THETA, GAMMA), dummy_law.length(V, R)
    slope = -c0 / (ell * (1 + d.S0 / ell) ** 2)
    assert theory.v_star == pytest.approx(front_linear.SPEED_COEFF * math.sqrt(-slope / d.mass)
                                          * d.spacing, rel=1e-12)


def test_the_command_line_lists_it(registered):
    text = options.build_parser("x", "y").format_help()
    assert dummy_law.NAME in "".join(text.split())  # argparse may wrap at the hyphen
    params, _ = options.parse_args(["--capillary", dummy_law.NAME], "x", "y", environ={})
    assert params.capillary == dummy_law.NAME


def test_the_report_and_the_studies_see_it(registered):
    from postprocess.report import models
    from sweeps import studies
    assert models.closed_form_laws()[dummy_law.NAME] == "a hyperbolic test law"
    assert models.colour(dummy_law.NAME) == "tab:olive"
    assert dummy_law.NAME in studies.STUDIES["models"].grid()["capillary"]
    assert dummy_law.NAME in studies.STUDIES["models"].grid(tiny=True)["capillary"]


def test_engines_run_it_or_refuse_it(registered):
    """The YADE plugin runs any law; the fast engine only laws its kernel compiled; YADE's
    own ViscElCapMat only its three. A refusal names --capillary."""
    from sweeps import grids
    p = parameters.make(capillary=dummy_law.NAME)
    engines.engine("yade").check(p)
    for name in ("fast", "yade-native"):
        with pytest.raises(ParameterError) as err:
            engines.engine(name).check(p)
        assert err.value.param == "--capillary"
        with pytest.raises(ParameterError):
            grids.build_points("dummy", name, {"capillary": [dummy_law.NAME]}, {})


def test_the_plugin_step_takes_numpy_for_a_law_the_kernel_has_not(registered):
    import bridge_step
    assert not bridge_step.compiles(registered)
    assert bridge_step.compiles(capillary.BAGHERI)


def test_an_unknown_law_is_an_error_everywhere():
    from postprocess.report import models
    for call in (lambda: capillary.law("no-such-law"), lambda: capillary.law(len(capillary.LAWS)),
                 lambda: capillary.force(1e-8, "no-such-law", V, R, THETA, GAMMA),
                 lambda: front_linear.force_slope(1e-8, "no-such-law", V, R, THETA, GAMMA),
                 lambda: parameters.make(capillary="no-such-law")):
        with pytest.raises(ParameterError):
            call()
    with pytest.raises(KeyError):
        models.colour("no-such-law")


def test_compiled_dispatch_has_no_fallback():
    """An unknown code gives NaN in compiled code, never another law's force."""
    src = capillary.dispatch_source((0, 1))
    ns = {"math": math, "_force_0": lambda S, c, t: 1.0, "_force_1": lambda S, c, t: 2.0}
    exec(src, ns)
    assert ns["separated_kernel"](1.0, 1, None, None) == 2.0
    assert math.isnan(ns["separated_kernel"](1.0, 7, None, None))


def test_yade_runs_a_registered_law():
    """In YADE: the plugin's chain and the capillary engine with the dummy law give its force."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExtrapolationWarning)
        res = yade_json("dummy_law.py")
    assert res["status"] == 0, res
    assert res["summary_F0"] == pytest.approx(res["expected_F0"], rel=1e-14)
    assert res["summary_capillary"] == dummy_law.NAME
    for got, want in res["two_spheres"]:
        assert got == pytest.approx(want, rel=1e-12)
