"""postprocess/figures.py (paper_figures, fits): every figure from a tiny sweep, missing data,
the exponential fit."""
import json
import os
import shutil

import numpy as np
import pandas as pd
import pytest

from conftest import PY, ROOT, run_cmd

from postprocess import fits, paper_figures, run_history
from model import rundir
from sweeps import aggregate, executors, grids

TINY_ALPHAS = ["1.01", "1.1", "1.15", "1.2", "1.25", "1.5", "2", "2.5", "3"]
TINY_NS = ["16", "32"]
SCRIPT = str(ROOT / "postprocess" / "figures.py")
STEMS = ("fig1b_final_configurations", "fig2_first_fragment_length", "fig3_broken_fraction",
         "fig4_front_velocity", "fig5_front_snapshots")


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """A tiny fast-engine sweep 'ci' (n = 16, 32 and the alphas the figures need) in tmp."""
    root = tmp_path_factory.mktemp("sweep")
    pts = grids.build_points("ci", "fast", {"alpha": TINY_ALPHAS, "n": TINY_NS}, {}, root=root)
    rep = executors.run_sweep("ci", pts, progress=False, root=root)
    assert not rep["failed"], rep["failed"]
    df = aggregate.rebuild("ci", root=root, results=root)
    assert len(df) == len(TINY_ALPHAS) * len(TINY_NS)
    return root


def figures_cmd(*args):
    return run_cmd([PY, SCRIPT, *map(str, args)], timeout=300)


def test_every_figure_from_tiny_sweep(tiny):
    out = tiny / "figs"
    proc = figures_cmd("--results", tiny / "ci.csv", "--runs", tiny / "ci", "--out", out,
                       "--movie-frames", 12, "--movie-fps", 5)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "6 made" in proc.stdout, proc.stdout
    import matplotlib.image as mpimg
    for stem in STEMS:
        png, pdf = out / f"{stem}.png", out / f"{stem}.pdf"
        img = mpimg.imread(png)
        assert img.ndim == 3 and img.shape[0] >= 250 and img.shape[1] >= 600, (stem, img.shape)
        assert img[..., :3].std() > 0.05, f"{stem}.png looks blank"
        assert pdf.stat().st_size > 5000 and pdf.read_bytes()[:5] == b"%PDF-"
    from PIL import Image
    with Image.open(out / "movie_n32_a1.5.gif") as gif:
        assert gif.n_frames > 5 and gif.size[0] >= 600
    if shutil.which("ffmpeg") or os.path.exists("/usr/bin/ffmpeg"):
        assert (out / "movie_n32_a1.5.mp4").stat().st_size > 1000
    fit = json.loads((out / "fig2_fit.json").read_text())
    assert fit["n_points"] >= 3 and fit["b"] > 0 and fit["a_err"] > 0
    assert "fig5_front_snapshots" in (out / "captions.md").read_text()
    # no temporary files left, dense reruns went through the sweep runner next to the sweep
    assert not [p for p in out.iterdir() if p.name.startswith(".")]
    dense = sorted((tiny / paper_figures.DENSE_SWEEP).iterdir())
    assert len(dense) == 4 and all(rundir.is_complete(d) for d in dense)
    # a second run reuses the dense reruns (nothing simulated) and is idempotent
    again = figures_cmd("--results", tiny / "ci.csv", "--runs", tiny / "ci", "--out", out,
                        "--only", "fig5")
    assert again.returncode == 0 and "figures-dense" not in again.stdout, again.stdout


def test_partial_table_makes_what_it_can(tiny, tmp_path):
    df = pd.read_csv(tiny / "ci.csv")
    df = df[(df["n"] == 16) | ((df["n"] == 32) & (df["alpha_requested"] != 1.2))]
    df.to_csv(tmp_path / "partial.csv", index=False)
    proc = figures_cmd("--results", tmp_path / "partial.csv", "--runs", tiny / "ci",
                       "--out", tmp_path / "f", "--only", "fig1b,fig2,fig3,fig4")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "alpha = 1.2" in proc.stdout and "left out" in proc.stdout
    for stem in STEMS[:4]:
        assert (tmp_path / "f" / f"{stem}.png").stat().st_size > 0
    # n = 16 only: fig1b and fig4 (n = 32) are impossible, so nothing is made: exit 1
    df[df["n"] == 16].to_csv(tmp_path / "n16.csv", index=False)
    proc = figures_cmd("--results", tmp_path / "n16.csv", "--runs", tiny / "ci",
                       "--out", tmp_path / "g", "--only", "fig1b,fig4")
    assert proc.returncode == 1
    assert "fig1b: skipped" in proc.stdout and "n = 32" in proc.stdout
    proc = figures_cmd("--results", tmp_path / "absent.csv", "--out", tmp_path / "h")
    assert proc.returncode == 1 and "no results table" in proc.stderr


def test_fit_recovers_known_parameters():
    rng = np.random.default_rng(1)
    alpha = np.repeat(np.linspace(1.0, 3.5, 26), 3)
    a, b = 0.4, 1.7
    exact = fits.fit_exponential(alpha, a * np.exp(b * alpha))
    assert exact["a"] == pytest.approx(a, rel=1e-10) and exact["b"] == pytest.approx(b, rel=1e-10)
    noisy_L = a * np.exp(b * alpha) * np.exp(rng.normal(0, 0.05, alpha.size))
    fit = fits.fit_exponential(alpha, noisy_L)
    assert abs(fit["b"] - b) < 3 * fit["b_err"] and abs(fit["a"] - a) < 3 * fit["a_err"]
    assert fit["b"] == pytest.approx(b, rel=0.02) and fit["a"] == pytest.approx(a, rel=0.05)
    assert 0.003 < fit["b_err"] < 0.03  # the uncertainty is of the size the noise implies
    with pytest.raises(ValueError):
        fits.fit_exponential([1.0, 2.0], [2.0, 4.0])


def test_fit_selection_excludes_capped_runs():
    df = pd.DataFrame({"n": [16] * 4 + [32] * 4, "alpha_requested": [1.0, 1.5, 2.0, 2.5] * 2,
                       "first_fragment_length": [2, 6, 15, 15, 2, 6, 18, 31]})
    df["alpha"] = df["alpha_requested"]
    fit, fitted = fits.first_fragment_fit(df)
    assert fitted.tolist() == [True, True, False, False, True, True, False, False]
    assert fit["n_points"] == 4 and fit["uncapped"]["n_points"] == 5


def test_state_at_an_instant():
    ev = pd.DataFrame({"step": [0, 0, 5, 9, 12], "t_s": [0.0, 0.0, 1.0, 2.0, 3.0],
                       "kind": ["cut", "front", "front", "rupture", "front"],
                       "bridge": [1, 1, 2, 3, 3], "eps": [np.nan, 1e-16, 1e-16, np.nan, 1e-16],
                       "x_left_m": [0, 0, 2.0, 4.0, 4.2], "x_right_m": [2, 2, 4.0, 6.0, 6.0]})
    bridges = run_history.bridge_states(ev, 5)
    assert run_history.intact_at(bridges, 1.5).tolist() == [False, True, True, True]
    assert run_history.intact_at(bridges, 2.0).tolist() == [False, True, False, True]
    fronts, eps = run_history.front_events(ev)
    assert eps == 1e-16
    assert run_history.front_at(fronts, 2.9)["x_per"] == 3.0
    assert run_history.front_at(fronts, 3.0)["x_per"] == pytest.approx(5.1)
    table = (np.array([0.0, 1.0]), np.array([[0.0, 2.0], [1.0, 4.0]]))
    assert run_history.positions_at(table, 0.25).tolist() == [0.25, 2.5]


def test_dense_rerun_inputs_must_match():
    from model import parameters
    p = parameters.ChainParams(n=32, alpha=1.5)
    recorded = p.to_dict()
    assert paper_figures.input_differences(p, recorded) == ""
    older = {k: v for k, v in recorded.items() if k != "noise"}  # a field added since: default
    assert paper_figures.input_differences(p, older) == ""
    assert "theta_deg" in paper_figures.input_differences(p, dict(recorded, theta_deg=20.0))
