"""CapillaryBridges (yade-scripts/capillary_bridges.py): capillary bridges in any YADE scene.

Two spheres in 3D (tests/yade_checks/bridges_two.py): the force equals every
law to 1e-12 along the line of centres and vanishes from the first step past
S_r; unequal radii use R_eff = 2 r1 r2 / (r1 + r2); no bridge without
contact (unless pre-formed), no re-forming unless asked, broken pairs stay
broken when YADE re-creates their interaction; YADE's Hertz-Mindlin
restitution as the engine's model predicts. The chain on Hertz-Mindlin
(tests/yade_checks/bridges_chain.py) against the exact plugin's twin, the
fast engine (bit-identical to yade-scripts/chain.py): same fragments at
alpha = 1.05, 1.5, 2, and the reason for what differs. The handlers see
what events.csv records. The 3D example runs.
"""
import concurrent.futures
import json
import math

import numpy as np
import pytest

import capillary
from model import rundir
from conftest import ROOT, fast_chain, run_cmd, yade_json

THETA, V, GAMMA = math.radians(27.5), 1e-19, 0.0728
ALPHAS = (1.05, 1.5, 2.0)


@pytest.fixture(scope="module")
def two():
    return yade_json("bridges_two.py", timeout=300)


def _arrays(case):
    S = np.array(case["gap"])
    f1, f0, n = (np.array(case[k]) for k in ("f1", "f0", "normal"))
    return S, f0, f1, n


# --- force and rupture -----------------------------------------------------------------------

def _check_pull(case):
    S, f0, f1, n = _arrays(case)
    expected = np.array(case["expected"])
    alive = S <= case["S_r"]
    assert alive.sum() > 500 and (~alive).sum() > 10
    F = np.linalg.norm(f1, axis=1)
    # the magnitude is the law's, to 1e-12 relative, at every gap up to S_r
    assert np.max(np.abs(F[alive] / expected[alive] - 1.0)) < 1e-12
    # along the line of centres, attractive, equal and opposite
    perp = np.linalg.norm(np.cross(f1[alive], n[alive]), axis=1) / F[alive]
    assert np.max(perp) < 1e-12
    assert np.all(np.einsum("ij,ij->i", f1[alive], n[alive]) < 0)
    assert np.array_equal(f0, -f1)
    # breaks at the first step with S > S_r, never pulls again
    first = int(np.argmax(~alive))
    assert np.all(~alive[first:]) and np.all(F[first:] == 0.0)
    assert case["S_r"] == pytest.approx(case["S_r_law"], rel=1e-15)
    ruptures = [e for e in case["events"] if e["kind"] == "ruptured"]
    assert len(ruptures) == 1 and ruptures[0]["step"] == first
    # the rupture time is interpolated in the step: the moment S crossed S_r (S linear in t)
    t_cross = (case["S_r"] - S[0]) / case["speed"]
    assert ruptures[0]["time"] == pytest.approx(t_cross, rel=1e-9)
    assert (first - 1) * case["dt"] <= ruptures[0]["time"] <= first * case["dt"]
    formed = [e for e in case["events"] if e["kind"] == "formed"]
    assert len(formed) == 1 and formed[0]["preformed"] and formed[0]["step"] == 0


@pytest.mark.parametrize("index", range(7))
def test_force_equals_the_law_in_3d_and_breaks_at_S_r(two, index):
    case = two["pull"][index]
    _check_pull(case)


def test_every_law_and_rupture_model_is_covered(two):
    covered = {(c["law"], c["rupture"]) for c in two["pull"]}
    assert {law for law, _ in covered} == set(capillary.names())
    assert {r for _, r in covered} == {"willett", "lian", "young-laplace"}


def test_young_laplace_table_follows_the_exact_bridge(two):
    case = next(c for c in two["pull"] if c["law"] == "young-laplace" and
                c["rupture"] == "young-laplace")
    S, _, f1, _ = _arrays(case)
    F = np.linalg.norm(f1, axis=1)
    probe = np.array(case["yl_direct"]["gap"])
    exact = np.array(case["yl_direct"]["force"])
    got = np.interp(np.sort(probe), S, F)
    assert np.max(np.abs(got / exact - 1.0)) < 1e-4


def test_unequal_radii_use_the_harmonic_effective_radius(two):
    for case in (two["unequal"], two["unequal_willett"]):
        _check_pull(case)
        r1, r2 = case["r1"], case["r2"]
        assert case["R_eff"] == pytest.approx(2 * r1 * r2 / (r1 + r2), rel=1e-15)
        S, _, f1, _ = _arrays(case)
        alive = (S > 0) & (S <= case["S_r"])
        F = np.linalg.norm(f1, axis=1)[alive]
        for R in (r1, r2, (r1 + r2) / 2, r1 * r2 / (r1 + r2)):   # the other conventions differ
            other = capillary.force(S[alive], case["law"], V, R, THETA, GAMMA)
            assert np.max(np.abs(F / other - 1.0)) > 1e-2
        assert case["S_r"] == pytest.approx(
            capillary.rupture_distance(V, case["R_eff"], THETA), rel=1e-15)


# --- formation, re-formation, broken pairs -------------------------------------------------

def _capillary_steps(case):
    """Steps where sphere 1 felt a force while the spheres did not touch (capillary only)."""
    S, _, f1, _ = _arrays(case)
    F = np.linalg.norm(f1, axis=1)
    return np.flatnonzero((F > 0) & (S > 0))


def test_no_bridge_between_spheres_that_never_touched(two):
    case = two["approach"]
    S = np.array(case["gap"])
    first = int(np.argmax(S <= 0))                   # the first step in contact
    assert S[0] > 0.4 * case["S_r"] and np.all(S[:first] > 0) and first > 100
    assert np.all(case["real"][:first])             # YADE had the interaction all along
    pulls = _capillary_steps(case)
    assert pulls.size and pulls.min() > first        # no force before the first contact
    never = two["never"]                             # form_at_contact=False, no pre-forming
    assert [e for e in never["events"] if e["kind"] in ("formed", "ruptured")] == []
    assert _capillary_steps(never).size == 0
    assert never["final_state"] is None and never["stats"]["formed"] == 0


def test_formed_at_contact_and_never_re_formed_unless_asked(two):
    case = two["approach"]
    marks = case["marks"]
    formed = [e for e in case["events"] if e["kind"] == "formed"]
    ruptured = [e for e in case["events"] if e["kind"] == "ruptured"]
    assert len(formed) == 1 and not formed[0]["reformed"] and not formed[0]["preformed"]
    assert formed[0]["gap"] <= 0 and formed[0]["step"] <= marks["first_contact"]
    assert len(ruptured) == 1 and ruptured[0]["gap"] > case["S_r"]
    assert marks["second_contact"] > ruptured[0]["step"]
    pulls = _capillary_steps(case)
    assert pulls.max() < ruptured[0]["step"]         # nothing after the rupture, contact or not
    assert case["final_state"] == "broken"
    again = two["approach_reform"]
    formed = [e for e in again["events"] if e["kind"] == "formed"]
    assert [e["reformed"] for e in formed] == [False, True]
    assert formed[1]["gap"] <= 0 and formed[1]["step"] <= again["marks"]["second_contact"]
    assert again["stats"]["reformed"] == 1 and again["stats"]["ruptured"] == 2
    assert _capillary_steps(again).max() > again["marks"]["second_contact"]


def test_broken_pairs_stay_broken_when_the_collider_re_creates_them(two):
    case = two["approach"]
    marks = case["marks"]
    real = np.array(case["real"])
    # beyond the detection distance the engine erased the interaction ...
    assert case["stats"]["erased"] >= 1
    assert not np.all(real[marks["far"] - 50:marks["far"]])
    # ... YADE re-created it when the spheres came back within reach, and it stays broken
    assert marks["wait_real"] and marks["wait_state"] == "broken"
    assert case["stats"]["rebuilds"] >= 2
    S, _, f1, _ = _arrays(case)
    wait = slice(marks["back"], marks["back"] + 50)
    assert np.all(S[wait] > 0) and np.all(np.linalg.norm(f1[wait], axis=1) == 0)
    near = two["approach_near"]                      # not erased: still broken
    assert near["marks"]["wait_state"] == "broken" and _capillary_steps(near).max() < \
        near["marks"]["far"]


# --- the Hertz-Mindlin contact and the input errors ----------------------------------------

def test_yade_mindlin_restitution_is_the_models_at_every_speed(two):
    runs = two["collide"]
    for r in runs:
        assert r["e_yade"] == pytest.approx(r["e_model"], rel=5e-3)
        assert r["e_model"] == pytest.approx(r["e_target"], rel=1e-9)
    with_betan = [r for r in runs if not r["use_en"]]
    assert with_betan[0]["betan_yade"] == with_betan[0]["betan"]
    # YADE's own en -> betan (Thornton 2013) gives nearly the same damping
    with_en = [r for r in runs if r["use_en"]]
    assert with_en[0]["betan_yade"] == pytest.approx(with_en[0]["betan"], rel=2e-3)


def test_bad_input_is_a_one_line_parameter_error(two):
    errors = two["errors"]
    for name in ("law", "rupture", "theta", "volume", "gamma", "domain", "kind"):
        message = errors[name]
        assert message and "\n" not in message and "(valid: " in message, name
    assert errors["theta"].startswith("theta:") and "theta_deg" in errors["theta"]
    assert "allow_extrapolation" in errors["domain"]
    assert errors["extrapolation_warnings"] and "fit domain" in errors["extrapolation_warnings"][0]
    # neverErase=False would erase every separated bridge: refused in the loop, run paused
    assert "neverErase" in errors["never_erase"]["error"] and errors["never_erase"]["iter"] <= 1


# --- the chain on Hertz-Mindlin against the exact plugin -------------------------------------

@pytest.fixture(scope="module")
def chains(tmp_path_factory):
    base = tmp_path_factory.mktemp("bridges-chain")

    def mindlin(alpha):
        out = base / f"mindlin-{alpha:g}"
        res = yade_json("bridges_chain.py", "--n", 32, "--alpha", alpha, "--out", out,
                        timeout=300)
        return alpha, "mindlin", out, res

    def exact(alpha):
        out = base / f"fast-{alpha:g}"
        proc = fast_chain("--n", 32, "--alpha", alpha, "--out", out, timeout=300)
        assert proc.returncode == 0, proc.stderr[-2000:]
        return alpha, "exact", out, None

    jobs = [(mindlin, a) for a in ALPHAS] + [(exact, a) for a in ALPHAS]
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        done = list(pool.map(lambda job: job[0](job[1]), jobs))
    out = {}
    for alpha, kind, path, res in done:
        out.setdefault(alpha, {})[kind] = (path, res)
    return out


@pytest.mark.parametrize("alpha", ALPHAS)
def test_chain_on_hertz_mindlin_gives_the_exact_plugins_fragments(chains, alpha):
    (m_dir, m_res), (e_dir, _) = chains[alpha]["mindlin"], chains[alpha]["exact"]
    assert m_res["status"] == 0
    m, e = rundir.check_complete(m_dir), rundir.check_complete(e_dir)
    assert m["engine"] == "yade-mindlin" and m["ended_by"] == "collapsed"
    assert m["fragment_lengths"] == e["fragment_lengths"]
    assert m["first_fragment_length"] == e["first_fragment_length"]
    assert [b for b, _ in sorted(m["ruptures"])] == [b for b, _ in sorted(e["ruptures"])]
    assert m["front_velocity"] == pytest.approx(e["front_velocity"], rel=1e-3)
    # the one modelling difference: YADE's damping ~ xi^(1/4) has one restitution at every
    # speed, matched to the project's at v_ref
    info = m["mindlin"]
    assert info["e"] == pytest.approx(info["e_project"], rel=1e-9)
    assert info["v_match"] == pytest.approx(m["v_ref"], rel=1e-12)


@pytest.mark.parametrize("alpha", ALPHAS)
def test_chain_is_bit_identical_to_the_exact_plugin_until_the_first_contact(chains, alpha):
    """Before any contact both compute the same forces with the same floating-point
    operations (F along +-x exactly, net F_j - F_(j-1)); after it the damping laws differ,
    which shifts later rupture times (never the fragments here)."""
    (m_dir, _), (e_dir, _) = chains[alpha]["mindlin"], chains[alpha]["exact"]
    em, ee = rundir.read_events(m_dir), rundir.read_events(e_dir)
    first = int(ee[ee.kind == "contact_start"].step.min())
    assert int(em[em.kind == "contact_start"].step.min()) == first
    sm, se = rundir.read_snapshots(m_dir), rundir.read_snapshots(e_dir)
    before_m, before_e = sm[sm.step < first], se[se.step < first]
    assert len(before_m) > 0 and len(before_m) == len(before_e)
    assert np.array_equal(before_m[["x_m", "v_m_s"]].to_numpy(),
                          before_e[["x_m", "v_m_s"]].to_numpy())
    exact = rundir.read_summary(e_dir)
    rm, re_ = dict(rundir.read_summary(m_dir)["ruptures"]), dict(exact["ruptures"])
    for b, t in re_.items():
        if t < first * exact["dt"]:
            assert rm[b] == pytest.approx(t, rel=1e-12)


def test_handler_calls_match_the_events_log(chains):
    m_dir, res = chains[1.5]["mindlin"]
    log = rundir.read_events(m_dir)
    rows = log[log.kind.isin(["rupture", "reform", "contact_start", "contact_end"])]
    kinds = {"ruptured": "rupture", "formed": "reform"}
    seen = [(kinds.get(e["kind"], e["kind"]), e["step"], e["id1"] + 1, e["x1"], e["x2"])
            for e in res["events"] if e["id2"] == e["id1"] + 1 and not e["preformed"]]
    logged = list(zip(rows.kind, rows.step, rows.bridge, rows.x_left_m, rows.x_right_m))
    assert seen == logged and len(seen) > 10
    ruptures = [e for e in res["events"] if e["kind"] == "ruptured"]
    summary = rundir.read_summary(m_dir)
    assert sorted((e["id1"] + 1, e["time"]) for e in ruptures) == sorted(
        tuple(r) for r in summary["ruptures"])
    preformed = [e for e in res["events"] if e["preformed"]]
    assert len(preformed) == 30                      # every bridge but the cut one, at step 0
    assert {e["step"] for e in preformed} == {0}


# --- the 3D example --------------------------------------------------------------------------

def test_wet_agglomerate_example_runs_a_few_hundred_steps(tmp_path):
    out = tmp_path / "agglomerate"
    proc = run_cmd(["yade", "-n", "-x", str(ROOT / "yade-scripts" / "examples" /
                                            "wet_agglomerate.py"), "--steps", "300",
                    "--stats-every", "50", "--out", str(out)], timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["spheres"] >= 200 and summary["steps"] == 300
    st = summary["bridges"]
    assert st["preformed"] > summary["spheres"]      # a 3D packing: several bridges per sphere
    import pandas as pd
    events = pd.read_csv(out / "events.csv")
    counts = events.kind.value_counts()
    assert counts.get("formed", 0) == st["formed"]
    assert counts.get("ruptured", 0) == st["ruptured"]
    assert counts.get("contact_start", 0) + counts.get("contact_end", 0) == st["contact_events"]
    stats = pd.read_csv(out / "bridges.csv")
    assert list(stats.step[:2]) == [0, 50] and stats.bridges.iloc[0] == st["preformed"]
    # every bridge joins two distinct spheres, each with its own volume 0.01 R_eff^3
    formed = events[events.kind == "formed"]
    assert (formed.id1 < formed.id2).all() and formed.volume_m3.nunique() > 10
    snap = np.load(out / "snapshots.npz")
    assert snap["pos"].shape[1:] == (summary["spheres"], 3)
