"""A chain on the exact Young-Laplace force (--capillary young-laplace)."""
import json
import math

import pytest

from model import parameters as P
import young_laplace as yl
from conftest import fast_chain, chain_yade
from consistency import assert_consistent_summary


def test_table_interpolates_the_exact_force():
    """The per-run table (2001 points up to S_r) reproduces the exact solution at S0."""
    p = P.make(capillary="young-laplace", rupture="young-laplace", alpha=1.37)
    d = P.derive(p)
    exact = yl.bridge(d.S0, p.volume, p.radius, d.theta, p.gamma).force
    assert d.F0 == pytest.approx(exact, rel=1e-5)
    assert d.contact_force == pytest.approx(yl.bridge(0.0, p.volume, p.radius, d.theta,
                                                      p.gamma).force, rel=1e-12)
    assert d.S_r == pytest.approx(yl.rupture_distance(p.volume, p.radius, d.theta), rel=1e-12)


def test_willett_rupture_beyond_exact_is_refused():
    with pytest.raises(P.ParameterError) as err:
        P.derive(P.make(capillary="young-laplace", rupture="willett"))
    assert err.value.param == "--rupture"


@pytest.mark.parametrize("run", [fast_chain, chain_yade], ids=["fast", "yade"])
def test_chain_runs_on_exact_force(run, tmp_path):
    proc = run("--n", 12, "--alpha", 1.5, "--capillary", "young-laplace",
               "--rupture", "young-laplace", "--out", tmp_path / "r")
    assert proc.returncode == 0, proc.stderr
    s = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert_consistent_summary(s)
    assert s["capillary"] == "young-laplace" and s["ended_by"] == "collapsed"
    assert math.isclose(s["S_r"], 5.9839e-7, rel_tol=1e-4)
