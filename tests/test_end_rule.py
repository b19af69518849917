"""--end settled: run on after the paper's stop until no bridge can break any more."""
import json

import numpy as np
import pytest

import chain_energy
import hertz
from model import parameters, rundir
from conftest import chain_yade, fast_chain


def _run(tmp_path, name, *args, runner=fast_chain):
    proc = runner("--n", "32", *args, "--out", tmp_path / name)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads((tmp_path / name / "summary.json").read_text())


def test_paper_stop_not_final_at_alpha_3(tmp_path):
    """n = 32, alpha = 3: the paper's stop leaves [1, 31]; one more bridge breaks after it,
    in both engines, bit for bit."""
    paper = _run(tmp_path, "paper", "--alpha", "3")
    settled = _run(tmp_path, "fast", "--alpha", "3", "--end", "settled")
    yade = _run(tmp_path, "yade", "--alpha", "3", "--end", "settled", runner=chain_yade)
    assert paper["ended_by"] == "collapsed" and paper["fragment_lengths"] == [1, 31]
    assert settled["ended_by"] == "settled" and settled["n_broken"] == paper["n_broken"] + 1
    assert settled["paper_end"]["fragment_lengths"] == paper["fragment_lengths"]
    assert settled["paper_end"]["step"] == paper["steps"]
    for name in rundir.DATA_FILES:
        assert (tmp_path / "fast" / name).read_bytes() == (tmp_path / "yade" / name).read_bytes()


def test_paper_stop_final_at_alpha_1_5(tmp_path):
    paper = _run(tmp_path, "paper", "--alpha", "1.5")
    settled = _run(tmp_path, "settled", "--alpha", "1.5", "--end", "settled")
    assert settled["fragment_lengths"] == paper["fragment_lengths"]
    assert settled["steps"] > paper["steps"]


def test_energy_by_hand():
    """Three spheres: kinetic + U(S) of an intact separated bridge + F_c(0) S and Hertz
    energy of a compressed one, against values computed here independently."""
    p = parameters.make(n=3, alpha=1.5)
    d = parameters.derive(p)
    S = np.array([0.5 * d.S_r, -2e-9])
    v = np.array([0.0, 0.3, 0.0])
    e = chain_energy.mechanical_energy(S, v, np.array([True, True]), d.mass, d.rho,
                                       d.contact_force, d.potential, d.S_r)
    grid = np.linspace(0, 0.5 * d.S_r, 20001)
    import capillary
    f = capillary.force(grid, p.capillary, p.volume, p.radius, d.theta, p.gamma)
    u_half = float(np.trapz(f, grid))
    expected = 0.5 * d.mass * 0.09 + u_half - d.contact_force * 2e-9 + 0.4 * d.rho * 2e-9 ** 2.5
    assert e == pytest.approx(expected, rel=1e-6)


def test_least_collapsed_energy():
    """u_min is the minimum over the overlap of -F_c(0) xi + (2/5) rho xi^(5/2)."""
    d = parameters.derive(parameters.make(n=3, alpha=1.5))
    xi = np.linspace(0, 1e-8, 200001)
    numeric = np.min(-d.contact_force * xi + 0.4 * d.rho * xi ** 2.5)
    assert d.u_min == pytest.approx(numeric, rel=1e-6)
    # Hertz force is the derivative of the elastic energy used
    x0 = 3e-9
    h = 1e-13
    de = (0.4 * d.rho * (x0 + h) ** 2.5 - 0.4 * d.rho * (x0 - h) ** 2.5) / (2 * h)
    # (the kernel returns the push as a negative pull, SPEC.md section 6)
    assert de == pytest.approx(-float(hertz.contact_kernel(x0, 0.0, d.rho, 0.0)), rel=1e-6)


def test_yade_refuses_displacements(tmp_path):
    proc = chain_yade("--positions", "displacements", "--out", tmp_path / "x")
    assert proc.returncode == 2 and proc.stderr.strip().splitlines()[-1].startswith(
        "error: --positions: ")
    assert not (tmp_path / "x").exists()
