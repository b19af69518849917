"""The fast engine: compiled laws equal the numpy laws, and it reproduces the YADE plugin."""
import json
import math

import numpy as np
import pytest

import capillary as cap
from fast_engine import batch, kernel
import hertz
from model import parameters, rundir
from conftest import fast_chain, chain_yade
from consistency import assert_consistent_summary
from model.outcome import deterministic_part

V, R, GAMMA = 1e-19, 1e-6, 0.0728


@pytest.mark.parametrize("law", cap.names())
@pytest.mark.parametrize("theta_deg", [0.0, 27.5, 45.0])
def test_compiled_capillary_equals_numpy(law, theta_deg):
    theta = math.radians(theta_deg)
    table = None
    if cap.law(law).tabulated:  # any table exercises the interpolation code
        grid = np.linspace(0, 6e-7, 301)
        table = np.vstack([grid, 3e-7 / (1 + (grid / 2e-7) ** 2)])
    code, c, _, tab = cap.prepare(law, V, R, theta, GAMMA, table)
    S = np.concatenate([np.geomspace(1e-13, 6e-7, 400), np.linspace(1e-9, 6.5e-7, 400)])
    numpy_values = cap.separated_kernel(S, code, c, tab)
    compiled = np.array([kernel.cap_force(s, code, c, tab) for s in S])
    assert np.all(np.isfinite(compiled))
    assert np.max(np.abs(compiled / numpy_values - 1)) <= 1e-12


def test_compiled_hertz_equals_numpy():
    rho, damp = 1.6577e6, 1.5 * 2.53e-9 * 1.6577e6
    xi = np.geomspace(1e-14, 1e-7, 300)
    xi_dot = np.linspace(-20, 20, 300)
    numpy_values = hertz.contact_kernel(xi, xi_dot, rho, damp)
    compiled = np.array([kernel.contact_force(a, b, rho, damp) for a, b in zip(xi, xi_dot)])
    scale = np.maximum(np.abs(numpy_values), 1e-30)
    assert np.max(np.abs(compiled - numpy_values) / scale) <= 1e-12


CROSS = [(12, 1.05), (12, 1.5), (10, 2.5)]


@pytest.fixture(scope="module", params=CROSS, ids=lambda c: f"n{c[0]}-a{c[1]}")
def both_engines(request, tmp_path_factory):
    n, alpha = request.param
    base = tmp_path_factory.mktemp(f"cross-n{n}-a{alpha}")
    args = ("--n", n, "--alpha", alpha, "--snapshot-every", 50)
    for engine, run in (("yade", chain_yade), ("fast", fast_chain)):
        proc = run(*args, "--out", base / engine)
        assert proc.returncode == 0, proc.stderr
    return base


def test_engines_agree(both_engines):
    """Same fragments and broken counts; front velocity and rupture times within 1 %."""
    y = rundir.check_complete(both_engines / "yade")
    f = rundir.check_complete(both_engines / "fast")
    for s in (y, f):
        assert_consistent_summary(s)
    assert (y["engine"], f["engine"]) == ("yade", "fast")
    assert y["fragment_lengths"] == f["fragment_lengths"]
    assert y["n_broken"] == f["n_broken"]
    for eps, vy in y["front_velocity_by_eps"].items():
        assert f["front_velocity_by_eps"][eps] == pytest.approx(vy, rel=1e-2)
    ty = dict((b, t) for b, t in y["ruptures"])
    tf = dict((b, t) for b, t in f["ruptures"])
    assert ty.keys() == tf.keys()
    for b in ty:
        assert tf[b] == pytest.approx(ty[b], rel=1e-2)


def test_engines_are_bit_identical(both_engines):
    """Stronger than required: same arithmetic in the same order, so the same bits."""
    y = rundir.check_complete(both_engines / "yade")
    f = rundir.check_complete(both_engines / "fast")
    skip = {"engine", "params_hash"}
    assert ({k: v for k, v in deterministic_part(y).items() if k not in skip}
            == {k: v for k, v in deterministic_part(f).items() if k not in skip})
    for name in rundir.DATA_FILES:
        assert (both_engines / "yade" / name).read_bytes() == (both_engines / "fast" / name).read_bytes()


def test_batch_equals_single_runs(tmp_path):
    """One compiled call over many chains gives each chain's single-run result."""
    specs = []
    for n, alpha in [(8, 1.1), (14, 2.0), (6, 3.0), (20, 1.3)]:
        p = parameters.make(n=n, alpha=alpha)
        specs.append(parameters.RunSpec("fast", p, parameters.OutputOptions(
            out=str(tmp_path / f"batch-{n}"))))
    together = batch.run_batch(specs, chunk_steps=777)
    for spec, res in zip(specs, together):
        single = batch.run_batch([parameters.RunSpec("fast", spec.params, parameters.OutputOptions(
            out=str(tmp_path / f"single-{spec.params.n}")))])[0]
        assert deterministic_part(res.summary) == deterministic_part(single.summary)
        for name in rundir.DATA_FILES:
            assert ((tmp_path / f"batch-{spec.params.n}" / name).read_bytes()
                    == (tmp_path / f"single-{spec.params.n}" / name).read_bytes())


def test_time_limit_is_reported(tmp_path):
    proc = fast_chain("--n", 16, "--alpha", 2, "--t-max", 2e-7, "--out", tmp_path / "r")
    assert proc.returncode == 0, proc.stderr
    s = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert s["ended_by"] == "time_limit" and s["t_end"] >= 2e-7
    assert any("time limit" in note for note in s["notes"])
    assert "time_limit" in proc.stdout
