"""postprocess/front_study.py: the long-chain analysis of the front velocity.

The analysis on synthetic input (the limit estimate and the head-start fit recover
known values, the pushed/pulled rule, the brackets of the switches, the
Brunet-Derrida inversion, the binade steps, the local speeds from an events
table), then the tiny study end to end (its command, its tables' columns and
its figures). No timed tests; the tiny study takes about half a minute.
"""
import math

import numpy as np
import pandas as pd
import pytest

from conftest import PY, ROOT, run_cmd

from postprocess import front_analysis as fs

SCRIPT = str(ROOT / "postprocess" / "front_study.py")


# --- the limit and the fits ---------------------------------------------------------------

def test_limit_estimate_is_the_largest_chain_with_the_last_step_as_uncertainty():
    ns = np.array([128, 256, 512, 1024, 2048])
    v_inf, a = 31.8, -40.0
    v = v_inf + a / ns
    se = np.full(ns.size, 1e-4)
    est, err, n_max = fs.limit_estimate(ns, v, se)
    assert n_max == 2048 and est == pytest.approx(v[-1])
    step = v[-1] - v[-2]
    assert err == pytest.approx(math.hypot(1e-4, step))
    assert abs(est - v_inf) <= err          # the known limit lies within the uncertainty
    # order and missing values do not matter
    est2, err2, _ = fs.limit_estimate(ns[::-1], np.r_[v[::-1][:-1], np.nan], se)
    assert (est2, err2) == (est, err)
    # one chain only: no step, no uncertainty
    assert math.isnan(fs.limit_estimate([64], [30.0], [0.1])[1])


def test_head_start_fit_recovers_a_known_limit_and_head_start():
    ns = np.array([32, 64, 128, 256, 512, 1024, 2048])
    for v_inf, h in ((31.85, 15.3), (26.31, 2.1), (40.0, -3.0)):
        v_lt = v_inf / (1 - h / (ns - 1))      # exactly the fitted form t/L = (1 - h/(n-1))/v
        got, se, h_got, pts = fs.fit_head_start(ns, v_lt, n_min=128)
        assert got == pytest.approx(v_inf, rel=1e-12)
        assert h_got == pytest.approx(h, rel=1e-10)
        assert pts == 5 and se < 1e-9
    # noise: the fit's standard error covers the truth
    rng = np.random.default_rng(1)
    v_lt = 31.85 / (1 - 15.3 / (ns - 1)) * (1 + 2e-4 * rng.standard_normal(ns.size))
    got, se, _, _ = fs.fit_head_start(ns, v_lt, n_min=64)
    assert abs(got - 31.85) < 4 * se
    assert math.isnan(fs.fit_head_start([2048], [31.0])[0])


def test_head_start_and_edge_decay_of_an_exponential_leading_edge():
    # a leading edge e^(-lambda j): eps thresholds sit ln(eps1/eps2)/lambda sites apart
    lam, v, n = fs.LAMBDA, 30.0, 1025
    eps = fs.EPS
    heads = [3.0 + math.log(1e-2 / float(e)) / lam for e in eps]
    v_lt = [v * (1 + h / (n - 1)) for h in heads]
    got = [fs.head_start(x, v, n) for x in v_lt]
    assert got == pytest.approx(heads, rel=1e-12)
    assert fs.edge_decay(eps, got) == pytest.approx(lam, rel=1e-12)
    assert math.isnan(fs.edge_decay(eps, [np.nan] * 4 + [1.0]))


def test_pulled_front_relaxation_and_brunet_derrida_cutoff():
    # second-half slope deficit 3 ln 2 /(lambda* (n - 1)): 0.867/(n - 1)
    assert fs.vs_slope_deficit(33) == pytest.approx(3 * math.log(2) / fs.LAMBDA / 32)
    assert fs.VS_SLOPE_COEFF == pytest.approx(0.8667, abs=1e-4)
    assert fs.BD_COEFF == pytest.approx(math.pi ** 2 * fs.LAMBDA ** 2 / 8)
    for eps_c in (1e-11, 1e-17, 1e-30):
        ratio = 1 - fs.BD_COEFF / math.log(eps_c) ** 2
        assert fs.bd_cutoff(ratio) == pytest.approx(eps_c, rel=1e-9)
    assert math.isnan(fs.bd_cutoff(1.01)) and math.isnan(fs.bd_cutoff(math.nan))
    # doubling the cutoff: |ln eps_c| shrinks by ln 2
    d = fs.BD_COEFF / 26.0 ** 2
    assert fs.bd_doubled(d) == pytest.approx(fs.BD_COEFF / (26.0 - math.log(2)) ** 2)
    assert fs.bd_doubled(d) > d and math.isnan(fs.bd_doubled(-0.01))


# --- classification and the switches -------------------------------------------------------------

def test_classify():
    assert fs.classify(1.86, 1e-4) == "pushed"
    assert fs.classify(1.0086, 1e-6) == "pushed"          # weakly pushed, well resolved
    assert fs.classify(1.0086, 0.004) == "pulled"         # within 3 sigma of v*
    assert fs.classify(1.0001, 0.0) == "pulled"           # below the tolerance
    assert fs.classify(0.988, 1e-4) == "pulled"           # a cutoff-limited pulled front
    assert fs.classify(0.90, 1e-4) == "slower"
    assert fs.classify(math.nan) == "none" and fs.classify(None) == "none"


def test_bracket():
    a = [1.15, 1.17, 1.19, 1.21, 1.3]
    assert fs.bracket(a, ["pushed", "pushed", "pulled", "pulled", "pulled"]) == (1.17, 1.19, True)
    # interleaved: the bracket spans the mixed region
    lo, hi, mono = fs.bracket(a, ["pushed", "pulled", "pushed", "pulled", "pulled"])
    assert (lo, hi, mono) == (1.15, 1.21, False)
    none = fs.bracket(a, ["pulled"] * 5)
    assert none[2] is False and math.isnan(none[0])
    # the other direction (pulled below, pushed above)
    assert fs.bracket([3, 3.5, 4, 4.5], ["pulled", "pulled", "pushed", "pushed"],
                      below="pulled", above="pushed") == (3.5, 4, True)


def _runs(rows):
    base = {"study": "front-crossover", "positions": "displacements", "dt_divisor": 1,
            "v_star": 1.0}
    return pd.DataFrame([{**base, **r} for r in rows])


def test_crossover_table_and_combined_estimate():
    rows = []
    for n in (256, 1024):
        for a, ratio, ff in ((1.15, 1.12, 2), (1.18, 1.09, 4), (1.184, 1.084, 4),
                             (1.186, 1.02, 4), (1.196, 1.0008, 4), (1.2, 0.999, 4),
                             (1.5, 0.995, 6), (3.0, 0.995, 58), (4.0, 1.0086, 1023)):
            rows.append({"n": n, "alpha_requested": a, "alpha": a, "ratio": ratio,
                         "regime": fs.classify(ratio, 1e-5), "dimer": ff == 2,
                         "first_fragment_length": ff})
    cross = fs.crossover_table(_runs(rows))
    low = cross[cross["switch"] == "low"]
    assert set(low["n"]) == {256, 1024}
    r = low.iloc[0]
    assert (r["alpha_lo"], r["alpha_hi"], bool(r["monotone"])) == (1.196, 1.2, True)
    assert r["dimer_alpha_max"] == 1.15 and r["nondimer_alpha_min"] == 1.18
    assert (r["jump_alpha_lo"], r["jump_alpha_hi"]) == (1.184, 1.186)
    assert (r["jump_ratio_lo"], r["jump_ratio_hi"]) == (1.084, 1.02)
    high = cross[cross["switch"] == "high"].iloc[0]
    assert (high["alpha_lo"], high["alpha_hi"]) == (3.0, 4.0)
    ac, err, ns = fs.combined_crossover(cross, "low")
    assert ac == pytest.approx(1.198) and err == pytest.approx(0.002) and ns == [256, 1024]
    # brackets that do not overlap: their union
    rows2 = [dict(r, alpha=r["alpha"] + (0.01 if r["n"] == 1024 else 0)) for r in rows]
    cross2 = fs.crossover_table(_runs(rows2))
    ac2, err2, _ = fs.combined_crossover(cross2, "low")
    assert ac2 - err2 == pytest.approx(1.196) and ac2 + err2 == pytest.approx(1.21)
    assert math.isnan(fs.combined_crossover(pd.DataFrame(), "low")[0])


# --- local speeds and the binades of the position ----------------------------------------------

def test_local_speeds_from_events(tmp_path):
    import json
    d, v = 2.5e-6, 25.0
    bridges = np.arange(1, 201)
    t = (bridges - 0.5) * d / v + 1e-7
    ev = pd.DataFrame({"step": 0, "t_s": t, "kind": "front", "bridge": bridges, "eps": 0.01,
                       "x_left_m": 0.0, "x_right_m": 0.0})
    other = ev.assign(eps=1e-16, t_s=t * 0.5)
    pd.concat([ev, other]).to_csv(tmp_path / "events.csv", index=False)
    (tmp_path / "summary.json").write_text(json.dumps({"spacing": d}))
    sp = fs.local_speeds(tmp_path, eps="0.01", window=50)
    assert len(sp) == 4
    assert np.allclose(sp["v"], v, rtol=1e-9)
    assert sp["bridge"].iloc[0] == pytest.approx(25.5)


def test_binade_steps_predicts_the_brunet_derrida_step():
    # local speeds whose deficit follows BD with an ulp doubling per binade of x
    ln0 = 26.0
    x = np.geomspace(1.1e-4, 3.9e-3, 400)
    k = np.floor(np.log2(x))
    ln_eps = ln0 - (k - k.min()) * math.log(2)
    v = 1 - fs.BD_COEFF / ln_eps ** 2
    st = fs.binade_steps(pd.DataFrame({"x_m": x, "v": v}), 1.0)
    assert len(st) >= 4
    assert np.allclose(st["deficit"].iloc[1:], st["predicted_deficit"].iloc[1:], rtol=1e-9)
    assert st["deficit"].is_monotonic_increasing


# --- the tiny study end to end -----------------------------------------------------------------

@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    base = tmp_path_factory.mktemp("front-study")
    proc = run_cmd([PY, SCRIPT, "--tiny", "--jobs", "1", "--root", str(base / "runs"),
                    "--results", str(base / "results"), "--figures", str(base / "figures")],
                   timeout=900)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-5000:]
    return base, proc


def test_tiny_study_tables(tiny):
    base, proc = tiny
    table = pd.read_csv(base / "results" / "theory-tiny.csv")
    runs = pd.read_csv(base / "results" / "theory-tiny-runs.csv")
    for col in ("alpha_requested", "alpha", "v_star", "v_inf", "v_inf_err", "ratio", "regime",
                "n_max", "v_inf_absolute", "ratio_absolute", "v_Lt_fit", "edge_decay",
                "head_start_eps_1e-16", "v_Lt_n32_absolute", "finite_n_n32_absolute",
                "dt_change", "dt_change_absolute", "vs_deficit", "grid"):
        assert col in table.columns, col
    assert set(table["regime"]) <= {"pushed", "pulled", "slower", "none"}
    main = table[table["grid"] == "main"]
    assert sorted(main["alpha_requested"]) == [1.05, 2.0]
    assert (main["n_max"] == 64).all()
    # pushed at alpha = 1.05, far above v*; alpha = 2 within a few per cent of v*
    r = main.set_index("alpha_requested")
    assert r.loc[1.05, "regime"] == "pushed" and r.loc[1.05, "ratio"] > 1.2
    assert abs(r.loc[2.0, "ratio"] - 1) < 0.05
    assert math.isfinite(r.loc[2.0, "dt_change"])
    assert set(runs["study"]) == set(fs.STUDIES)
    for e in fs.EPS:
        assert f"v_Lt_eps_{e}" in runs and f"slope_eps_{e}" in runs
    assert (runs["v_star"] > 0).all()
    assert set(runs["dt_divisor"]) == {1, 2}
    assert "switch" in pd.read_csv(base / "results" / "theory-tiny-crossover.csv").columns
    assert "alpha_c" in proc.stdout


def test_tiny_study_figures(tiny):
    base, _ = tiny
    for stem in ("theory_velocity_alpha", "theory_velocity_n", "theory_pushed_pulled",
                 "theory_local_speed"):
        f = base / "figures" / f"{stem}.png"
        assert f.is_file() and f.read_bytes().startswith(b"\x89PNG") and f.stat().st_size > 10000


def test_tiny_study_resumes_without_running(tiny):
    """A second run finds every run directory complete: nothing is rerun, same table."""
    base, _ = tiny
    before = {f: f.stat().st_mtime_ns for f in (base / "runs").glob("*/*/summary.json")}
    table = (base / "results" / "theory-tiny.csv").read_text()
    proc = run_cmd([PY, SCRIPT, "--tiny", "--jobs", "1", "--root", str(base / "runs"),
                    "--results", str(base / "results"), "--figures", str(base / "figures2")],
                   timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    after = {f: f.stat().st_mtime_ns for f in (base / "runs").glob("*/*/summary.json")}
    assert before and after == before
    assert (base / "results" / "theory-tiny.csv").read_text() == table
