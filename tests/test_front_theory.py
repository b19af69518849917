"""The linear front theory in runs: summary fields, the command line, a long chain against v*."""
import json

import numpy as np

import pytest

import front_linear
from model import parameters
from conftest import PY, ROOT, chain_yade, fast_chain, run_cmd

THEORY = [PY, str(ROOT / "postprocess" / "front_theory.py")]


def _theory(argv):
    from postprocess import front_theory
    from model import options
    p, _ = options.parse_args(argv, "t", "t", environ={})
    d = parameters.derive(p)
    return front_theory.theory(p, d)


def test_command_line_prints_the_spreading_speed():
    proc = run_cmd(THEORY + ["--alpha", "2"])
    assert proc.returncode == 0, proc.stderr
    v = _theory(["--alpha", "2"]).v_star
    assert f"linear spreading speed v* = {v:.6g} m/s" in proc.stdout
    assert "fastest mode: q = pi" in proc.stdout
    bad = run_cmd(THEORY + ["--alpha", "0.5"])
    assert bad.returncode == 2 and bad.stderr.startswith("error: --alpha: ")


@pytest.mark.parametrize("engine", ["fast", "yade"])
def test_summary_has_front_velocity_linear(engine, tmp_path):
    args = ["--n", "16", "--alpha", "1.5", "--capillary", "willett-numeric", "--out", tmp_path / "r"]
    proc = (fast_chain if engine == "fast" else chain_yade)(*args)
    assert proc.returncode == 0, proc.stderr[-2000:]
    s = json.loads((tmp_path / "r" / "summary.json").read_text())
    expected = _theory(["--n", "16", "--alpha", "1.5", "--capillary", "willett-numeric"]).v_star
    assert s["front_velocity_linear"] == expected
    assert f"linear theory v* = {expected:.5g} m/s" in proc.stdout
    assert set(s["front_velocity_slope"]) == set(s["front_velocity_by_eps"])


def test_long_chain_front_near_v_star(tmp_path):
    """n = 256, alpha = 2 (a pulled front): the local slope within 3 % of v*, L/t within 10 %."""
    proc = fast_chain("--n", "256", "--alpha", "2", "--out", tmp_path / "r")
    assert proc.returncode == 0, proc.stderr
    s = json.loads((tmp_path / "r" / "summary.json").read_text())
    v_star = s["front_velocity_linear"]
    for eps in ("1e-08", "0.0001", "0.01"):
        assert abs(s["front_velocity_slope"][eps] / v_star - 1) < 0.03, (eps, s["front_velocity_slope"])
    assert abs(s["front_velocity"] / v_star - 1) < 0.10


def test_slope_fit_on_a_known_front():
    """A front moving at exactly 3 sites per unit time gives slope 3 d with zero error."""
    import numpy as np
    from model.outcome import front_slopes
    nb, d = 20, 2.5e-6
    t = np.arange(nb) / 3.0
    slopes, errors = front_slopes(np.vstack([t, np.full(nb, np.nan)]), d, [1e-8, 1e-2])
    assert slopes["1e-08"] == pytest.approx(3 * d, rel=1e-12) and errors["1e-08"] < 1e-12 * d
    assert slopes["0.01"] is None


def test_speed_coefficient_is_sinh_half_lambda():
    assert front_linear.SPEED_COEFF == pytest.approx(
        float(np.sinh(front_linear.LAMBDA_STAR / 2)), rel=1e-14)





def _summary(tmp_path, name, *args):
    proc = fast_chain("--n", "48", "--alpha", "2", *args, "--out", tmp_path / name)
    assert proc.returncode == 0, proc.stderr
    return json.loads((tmp_path / name / "summary.json").read_text())


def test_displacements_keep_sub_ulp_motion_and_converge_in_dt(tmp_path):
    """--positions displacements: same cascade; every eps converges in dt, and the
    smallest-eps front (lost below half an ulp with absolute positions) arrives earlier."""
    dt = "1.85e-10"
    absolute = _summary(tmp_path, "a", "--dt", dt)
    rel = _summary(tmp_path, "d", "--dt", dt, "--positions", "displacements")
    rel_half = _summary(tmp_path, "dh", "--dt", repr(float(dt) / 2), "--positions", "displacements")
    abs_half = _summary(tmp_path, "ah", "--dt", repr(float(dt) / 2))
    assert rel["fragment_lengths"] == absolute["fragment_lengths"]
    for e in ("1e-16", "1e-12", "1e-08", "0.0001", "0.01"):
        change = abs(rel_half["front_velocity_by_eps"][e] / rel["front_velocity_by_eps"][e] - 1)
        assert change < 1e-3, (e, change)
    assert abs(abs_half["front_velocity_by_eps"]["1e-16"]
               / absolute["front_velocity_by_eps"]["1e-16"] - 1) > 2e-3  # absolute does not
    assert rel["front_time_by_eps"]["1e-16"] < absolute["front_time_by_eps"]["1e-16"]
    assert rel["front_velocity_by_eps"]["0.01"] == pytest.approx(
        absolute["front_velocity_by_eps"]["0.01"], rel=1e-3)


def test_displacements_uncut_chain_stays_at_rest(tmp_path):
    """With no cut the uniform state is exact in displacements too: nothing moves at all."""
    from fast_engine import batch
    p = parameters.make(n=20, alpha=1.5, positions="displacements", t_max=1e-7)
    chains, state = batch.pack([parameters.RunSpec("fast", p, parameters.OutputOptions())])
    state.intact[:] = True
    from fast_engine import kernel
    kernel.advance(chains, state, batch.buffers(chains), 500)
    assert not state.x.any() and not state.v.any() and state.step[0] == 500
