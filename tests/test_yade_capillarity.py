"""YADE's own capillary law with this project's capillary files (issue 28).

The bridges of the files (contact-laws/suction_bridge.py) against independent
values: the project's volume-controlled Young-Laplace solver (another
parametrisation, young_laplace.py), the closed-form catenoid at zero suction,
the rupture distances YADE's generator publishes (writesCapFile.m, theta = 0),
and YADE's own solver (solveLiqBridge.py, installed with yade). The files: the
format as YADE reads it, reproducible bytes, the interpolation emulator against
hand values and against YADE itself (two spheres loaded from the files). The
engine yade-capillarity on a short chain, the options it refuses, the sweep
registry; the command line and the Makefile target with hostile input.
"""
import json
import math
import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

import capillary_files as cf
import suction_bridge as sb
import young_laplace as yl
from conftest import PY, ROOT, yade_json
from errors import ParameterError

DEG = math.pi / 180
R, V, THETA, GAMMA = 1e-6, 1e-19, 27.5 * DEG, 0.0728
SMALL = cf.Grid(distances=11, suctions=12)
CLI = [PY, str(ROOT / "model" / "yade_capillary_files.py")]
CHAIN = ["yade", "-n", "-x", str(ROOT / "yade-scripts" / "chain.py"), "--contact",
         "yade-capillarity"]
HAVE_YADE = subprocess.run(["which", "yade"], capture_output=True).returncode == 0


def need_yade():
    if not HAVE_YADE:
        pytest.skip("yade is not installed")


# --- the bridges --------------------------------------------------------------------------

@pytest.mark.parametrize("S_over_R, v, theta_deg", [(0.2, 0.1, 27.5), (0.1, 0.05, 10.0),
                                                     (0.05, 0.01, 40.0), (0.0, 0.1, 27.5)])
def test_stable_bridge_is_the_volume_controlled_one(S_over_R, v, theta_deg):
    """At the suction of young_laplace's bridge of volume v at gap S, the stable bridge
    at S has that volume, force and filling angle (two methods, two parametrisations)."""
    th = theta_deg * DEG
    b = yl.bridge(S_over_R * R, v * R ** 3, R, th, GAMMA)
    u = -b.laplace_pressure * R / GAMMA
    assert u > 0
    s = sb.stable(1.0, th, u, np.array([S_over_R]))
    assert s.valid[0]
    assert s.V[0] == pytest.approx(v, rel=1e-12)
    assert s.F[0] * 2 * math.pi * GAMMA * R == pytest.approx(b.force_contact_line, rel=1e-12)
    assert s.delta1[0] == pytest.approx(b.filling_angle, rel=1e-12)
    assert s.area[0] * R ** 2 == pytest.approx(b.area, rel=1e-10)


@pytest.mark.parametrize("theta_deg", [0.0, 27.5, 50.0])
def test_zero_suction_is_the_catenoid(theta_deg):
    """u* = 0, r = 1: the profile is the catenary rho = c cosh(z/c), c = F* (by hand)."""
    th = theta_deg * DEG
    d = np.array([10.0, 20.0, 35.0]) * DEG
    d = d[d + th < math.pi / 2]
    b = sb.bridges(1.0, th, 0.0, d)
    for k, delta in enumerate(d):
        c = math.sin(delta) * math.sin(delta + th)          # neck radius = F*
        h = c * math.acosh(math.sin(delta) / c)             # half height of the meniscus
        cap = math.pi * (1 - math.cos(delta)) ** 2 * (2 + math.cos(delta)) / 3
        vol = math.pi * c * c * (h + 0.5 * c * math.sinh(2 * h / c)) - 2 * cap
        assert b.F[k] == pytest.approx(c, rel=1e-14)
        assert b.D[k] == pytest.approx(2 * h - 2 * (1 - math.cos(delta)), rel=1e-11, abs=1e-14)
        assert b.V[k] == pytest.approx(vol, rel=1e-11)
        assert b.neck[k] == pytest.approx(c, rel=1e-14)


def test_zero_suction_fold_is_the_catenoids_largest_gap():
    """r = 1, theta = 0, u* = 0: the largest gap of the catenoid bridges, maximised by hand."""
    from scipy.optimize import minimize_scalar

    def gap(d):
        c = math.sin(d) ** 2
        return 2 * c * math.acosh(math.sin(d) / c) - 2 * (1 - math.cos(d))
    best = minimize_scalar(lambda d: -gap(d), bounds=(0.2, 1.4), method="bounded",
                           options={"xatol": 1e-12})
    d, D, _ = sb.fold(1.0, 0.0, 0.0)
    assert D == pytest.approx(gap(best.x), rel=1e-13) and d == pytest.approx(best.x, rel=1e-6)


def test_rupture_distances_published_by_yade():
    """writesCapFile.m (YADE's generator) quotes the largest gaps at zero suction, theta = 0,
    from its delta1 grid and finite differences: 0.3995 ... 0.1615 for r = 1 ... 5."""
    published = {1: 0.3995, 1.1: 0.3808, 1.25: 0.3567, 1.5: 0.3241, 1.75: 0.2983, 2: 0.2772,
                 3: 0.2199, 4: 0.1852, 5: 0.1615}
    for r, D in published.items():
        assert sb.fold(float(r), 0.0, 0.0)[1] == pytest.approx(D, abs=6e-4), r


def test_fold_is_the_largest_gap_and_falls_with_suction():
    u = np.array([0.0, 0.1, 1.0, 10.0, 1000.0])
    d, D, _ = sb.folds(1.0, THETA, u)
    assert np.all(np.diff(D) < 0)
    for k in range(u.size):
        around = sb.bridges(1.0, THETA, u[k], d[k] * np.array([0.9, 0.99, 1.01, 1.1])).D
        assert np.all(around < D[k])


def test_against_yades_own_solver():
    """YADE's solveLiqBridge.py (Lian's finite differences, step deltaZ) at bridges of three
    ratios and angles, zero to high suction, and one wrapping the smaller sphere beyond
    delta1 + theta = 90 deg: the first integral (F*) and delta2 agree to rounding, the
    quadratures to the oracle's own discretisation (~1e-5 .. 1e-3 at deltaZ = 1e-5)."""
    from postprocess import capillary_oracle
    if not capillary_oracle.ORACLE.is_file():
        pytest.skip(f"{capillary_oracle.ORACLE} is not installed (Debian's yade has it)")
    solve = capillary_oracle.load()
    rows = capillary_oracle.compare(solve, capillary_oracle.CASES, 1e-5)
    assert len(rows) == 7
    for row in rows:
        d = row["diff"]
        assert abs(d["F"]) < 1e-12 and abs(d["delta2"]) < 1e-9, row
        for q in ("D", "V", "nn11", "nn33"):
            assert abs(d[q]) < 4e-3, (q, row)
    # the oracle converges towards these values as its step shrinks (here on the gap)
    fine = capillary_oracle.compare(solve, capillary_oracle.CASES[:3], 2e-6)
    for a, b in zip(rows[:3], fine):
        assert abs(b["diff"]["D"]) < abs(a["diff"]["D"])


# --- the files ----------------------------------------------------------------------------

@pytest.fixture(scope="module")
def small_set(tmp_path_factory):
    """The ten files on a small grid, written into a directory."""
    d = tmp_path_factory.mktemp("capfiles") / "set"
    d.mkdir()
    tables = cf.build_set(THETA, SMALL)
    for t in tables:
        (d / cf.file_name(t.ratio)).write_text(cf.render(t))
    return d, tables


def test_file_format(small_set):
    d, tables = small_set
    assert [t.ratio for t in tables] == list(cf.RATIOS)
    for t in tables:
        text = (d / cf.file_name(t.ratio)).read_text()
        lines = text.splitlines()
        assert lines[0] == t.ratio and int(lines[1]) == len(t.blocks)
        back = cf.parse(text)
        assert back.ratio == t.ratio and len(back.blocks) == len(t.blocks)
        for (Da, ra), (Db, rb) in zip(t.blocks, back.blocks):
            assert Da == Db and np.array_equal(ra, rb)        # the text round-trips exactly
            assert np.all(ra[:, 0] == Da) and np.all(np.diff(ra[:, 1]) > 0)
            assert np.all(ra[:, 2] > 0) and np.all(ra[:, 3] > 0)
        assert t.blocks[0][0] == 0.0 and len(t.blocks[-1][1]) == 1   # ends at the u* = 0 fold
        assert t.blocks[-1][0] == pytest.approx(sb.fold(t.r, THETA, 0.0)[1], rel=1e-12)
    assert cf.render(cf.build_table("1.5", THETA, SMALL)) == cf.render(tables[3])


def test_rows_are_exact_bridges_and_blocks_end_at_the_limit(small_set):
    t = small_set[1][0]
    D, rows = t.blocks[4]
    exact = sb.stable(1.0, THETA, rows[:-1, 1], D)
    assert np.allclose(exact.V, rows[:-1, 2], rtol=1e-12)
    assert np.allclose(exact.F, rows[:-1, 3], rtol=1e-12)
    # the last row: the largest suction with a bridge at this gap (the fold is at D)
    assert sb.fold(1.0, THETA, rows[-1, 1])[1] == pytest.approx(D, rel=1e-10)


def test_interpolation_by_hand():
    """YADE's rules on a hand-made table: linear in D between blocks and in u* within a
    block, extrapolated below a block's first row, 0 above its last row, 0 beyond the last
    block, 0 at u* = 0; between files, linear in r."""
    def block(D, ps, scale):
        return (D, np.array([[D, p, scale * (1 + p), scale * (2 + p), 10, 11, 1, 2]
                             for p in ps], float))
    t1 = cf.Table("1", [block(0.0, [0.0, 1.0, 2.0], 1.0), block(0.5, [0.0, 1.0], 0.5),
                        block(1.0, [0.0], 0.1)])
    t2 = cf.Table("2", [block(0.0, [0.0, 1.0, 2.0], 2.0), block(0.5, [0.0, 1.0], 1.0),
                        block(1.0, [0.0], 0.2)])
    at = lambda D, P: cf.interpolate_table(t1, D, P)  # noqa: E731
    assert at(0.0, 1.5)[0] == pytest.approx(2.5)                  # V = 1 + P in block 0
    assert at(0.25, 0.5)[0] == pytest.approx(0.5 * 1.5 + 0.5 * 0.75)
    assert at(0.25, 1.5)[0] == pytest.approx(0.5 * 2.5)           # block 2 has no 1.5: 0
    assert at(0.5, 1.0)[1] == pytest.approx(0.5 * 3.0)            # exactly the last row
    assert at(0.5, 1.2)[0] == 0.0                                 # above the last row
    assert at(0.75, 0.5)[0] == pytest.approx(0.5 * 0.75 + 0.5 * 0.0)  # 1-row block gives 0
    assert at(1.5, 0.5)[0] == 0.0                                 # beyond the last block
    assert cf.interpolate([t1, t2], 1.0, 1.0, 0.0, 0.0)[0] == 0.0  # u* = 0: no bridge
    both = cf.interpolate([t1, t2], 1.0, 1.5, 0.0, 1.0)
    assert both[0] == pytest.approx(0.5 * 2.0 + 0.5 * 4.0)        # r = 1.5: halfway
    assert cf.rupture_gap(t1, 0.5) == 1.0 and cf.rupture_gap(t1, 1.5) == 0.5


def test_interpolation_error_is_measured():
    t = cf.build_table("1", THETA, cf.Grid(distances=21, suctions=30))
    e = cf.interpolation_error(t, THETA, samples=200)
    assert e["sampled"] == 200 and e["compared"] > 150
    assert 1e-5 < e["rms_rel_err_F"] < 0.05 and e["max_rel_err_F"] >= e["max_rel_err_F_away"]
    assert 0 < e["min_rel_late_end"] <= e["max_rel_late_end"]


def test_yade_reads_the_files_two_spheres(small_set):
    """Two spheres in YADE with Law2_ScGeom_CapillaryPhys_Capillarity loaded from the files:
    fCap and vMeniscus are the emulator's (YADE's interpolation, to rounding), the exact
    bridges' at table nodes, and a bridge beyond the table's end is erased."""
    need_yade()
    d, tables = small_set
    t1 = tables[0]
    gaps = t1.gaps()
    rows = t1.blocks[3][1]
    node = [(gaps[3], rows[5, 1]), (gaps[3], rows[-1, 1]), (0.0, rows[7, 1])]
    off = [(0.5 * (gaps[3] + gaps[4]), math.sqrt(rows[5, 1] * rows[6, 1])), (0.123, 0.8)]
    cases = [{"r1": R, "r2": R, "gap": D * R, "pressure": P * GAMMA / R, "gamma": GAMMA}
             for D, P in node + off]
    cases.append({"r1": R, "r2": 1.3 * R, "gap": 0.05 * 1.3 * R,
                  "pressure": 1.7 * GAMMA / (1.3 * R), "gamma": GAMMA})
    cases.append({"r1": R, "r2": R, "gap": (gaps[-1] + 1e-3) * R, "pressure": GAMMA / R,
                  "gamma": GAMMA})
    out = yade_json("yadecap_two.py", d, json.dumps(cases), timeout=300)
    assert len(out) == len(cases)
    for k, (case, steps) in enumerate(zip(cases, out)):
        R2 = max(case["r1"], case["r2"])
        D, P = case["gap"] / R2, case["pressure"] * R2 / GAMMA
        if k == len(cases) - 1:    # beyond the table: erased, then (re-detected) no bridge
            assert steps[0] is None
            assert steps[1] is None or (not steps[1]["meniscus"] and
                                        steps[1]["vMeniscus"] == 0 and steps[1]["fCap"][0] == 0)
            continue
        first, second = steps
        assert first["meniscus"] and second["meniscus"]  # it persists without createDistant..
        F, vol = -first["fCap"][0], first["vMeniscus"]
        em = cf.interpolate(tables, case["r1"], case["r2"], D, P)
        assert F == pytest.approx(em[1] * 2 * math.pi * GAMMA * R2, rel=1e-12)
        assert vol == pytest.approx(em[0] * R2 ** 3, rel=1e-12)
        assert first["force_on_1"][0] == pytest.approx(F, rel=1e-15)   # attraction along +x
        assert second["vMeniscus"] == pytest.approx(vol, rel=1e-13)
        if k < len(node):
            ex = sb.stable(1.0, THETA, P, D)
            assert F == pytest.approx(ex.F[0] * 2 * math.pi * GAMMA * R, rel=1e-12)
            assert vol == pytest.approx(ex.V[0] * R ** 3, rel=1e-12)
            assert first["Delta1"] == pytest.approx(math.degrees(ex.delta1[0]), rel=1e-12)


# --- the command line and the Makefile target -----------------------------------------------

def snapshot(path):
    return {str(p.relative_to(path)): (None if p.is_dir() else p.read_bytes())
            for p in sorted(Path(path).rglob("*"))}


@pytest.fixture
def home(tmp_path):
    (tmp_path / "canary.txt").write_text("keep me\n")
    return tmp_path


def cli(args, cwd, env=None, timeout=300):
    return subprocess.run(CLI + args, cwd=cwd, capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, **(env or {})}, stdin=subprocess.DEVNULL)


def one_error(proc, option):
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"error: {option}: ") and "(valid: " in \
        lines[0], proc.stderr
    return lines[0]


@pytest.mark.parametrize("theta", ["", "abc", "90", "-1", "nan", "inf", "1e400",
                                   "27.5; touch pwned", "$(touch pwned)", "`touch pwned`",
                                   "89.5"])
def test_cli_refuses_bad_theta(home, theta):
    before = snapshot(home)
    env = {"THETA": theta, "DIR": str(home / "out")}
    proc = cli(["--from-environment"], home, env, timeout=60)
    one_error(proc, "THETA")
    assert snapshot(home) == before


@pytest.mark.parametrize("target, why", [("/", "filesystem root"), (".", "is "),
                                         ("canary.txt", "not a directory"),
                                         ("occupied", "holds other files")])
def test_cli_refuses_bad_dir(home, target, why):
    (home / "occupied").mkdir()
    (home / "occupied" / "mine.txt").write_text("mine\n")
    before = snapshot(home)
    proc = cli(["--theta-deg", "20", "--out", target], home, timeout=60)
    assert why in one_error(proc, "--out")
    assert snapshot(home) == before


def test_cli_writes_atomic_reproducible_files_with_a_hostile_name(home):
    name = 'x$(touch pwned)`touch pwned2`"; touch pwned3'
    args = ["--theta-deg", "27.5", "--distances", "5", "--suctions", "4", "--samples", "20"]
    proc = cli(args + ["--out", name], home)
    assert proc.returncode == 0, proc.stderr
    out = home / name
    assert sorted(p.name for p in out.iterdir()) == sorted(
        [cf.file_name(r) for r in cf.RATIOS] + ["README.txt"])
    assert not any((home / p).exists() for p in ("pwned", "pwned2", "pwned3"))
    readme = (out / "README.txt").read_text()
    assert "theta = 27.5 deg" in readme and cf.generator_version() in readme
    for r in cf.RATIOS:
        text = (out / cf.file_name(r)).read_text()
        assert __import__("hashlib").sha256(text.encode()).hexdigest() in readme
        cf.parse(text)
    first = snapshot(out)
    again = cli(args + ["--out", name], home)       # a capillary directory is replaced ...
    assert again.returncode == 0
    assert snapshot(out) == first                    # ... by the same bytes (same inputs)
    assert not [p for p in home.iterdir() if p.name.startswith(".")]   # no temp left


def test_cli_interrupted_writes_nothing(home):
    (home / "out").mkdir()
    before = snapshot(home)
    proc = subprocess.Popen(CLI + ["--theta-deg", "30", "--out", "out"], cwd=home,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(3)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM and "nothing written" in err
    assert snapshot(home) == before


def test_make_target_passes_variables_as_data(home):
    """make yade-capillary-files: THETA and DIR reach the program as data (no shell, no
    make expansion); a bad THETA is refused before anything is written."""
    before = snapshot(home)
    for theta, dirname in (("abc", "x$(shell touch pwned)"), ('20"; touch pwned; "', "y"),
                           ("$(shell touch pwned)", "z`touch pwned`")):
        proc = subprocess.run(["make", "-s", "-C", str(ROOT), "yade-capillary-files",
                               f"THETA={theta}", f"DIR={home / dirname}"], capture_output=True,
                              text=True, timeout=120, cwd=home)
        assert proc.returncode != 0
        assert any(ln.startswith("error: THETA: ") for ln in proc.stderr.splitlines()), \
            proc.stderr
        assert not (home / "pwned").exists() and not (ROOT / "pwned").exists()
    assert snapshot(home) == before
    # the values arrive unchanged: a directory named with '$' is that directory
    proc = subprocess.run(["make", "-s", "-C", str(ROOT), "yade-capillary-files",
                           "THETA=95", f"DIR={home}/a$(shell touch pwned)b"],
                          capture_output=True, text=True, timeout=120, cwd=home)
    assert "error: THETA: got '95'" in proc.stderr and not (ROOT / "pwned").exists()


# --- the engine ---------------------------------------------------------------------------

def chain(args, cwd, timeout=300):
    return subprocess.run(CHAIN + [str(a) for a in args], cwd=cwd, capture_output=True,
                          text=True, timeout=timeout, stdin=subprocess.DEVNULL)


def test_chain_on_yades_capillary_law(tmp_path):
    need_yade()
    out = tmp_path / "run"
    proc = chain(["--n", "8", "--alpha", "3", "--out", out, "--snapshot-every", "50"], tmp_path)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    from model import rundir
    assert rundir.is_complete(out)
    s = rundir.read_summary(out)
    assert s["engine"] == "yade-capillarity" and s["capillary"] == "young-laplace-suction"
    assert s["rupture"] == "suction-limit" and s["params"]["capillary"] == "young-laplace"
    y = s["yade_capillarity"]
    # the suction: the one of young_laplace's bridge of the paper's volume at S0
    b = yl.bridge(s["S0"], V, R, THETA, GAMMA)
    assert y["suction_Pa"] == pytest.approx(-b.laplace_pressure, rel=1e-12)
    assert y["volumes_t0"][0] == 0.0                      # the cut bridge has none
    assert np.allclose(y["volumes_t0"][1:], V, rtol=1e-9)  # YADE's volumes at t = 0
    assert y["S_r_suction"] == pytest.approx(sb.fold(1.0, THETA, y["u_star"])[1] * R, rel=1e-12)
    assert 1 < y["alpha_suction"] < s["alpha"]
    assert y["S_r_yade"] == pytest.approx(y["S_r_suction"], rel=1e-8)
    ev = rundir.read_events(out)
    assert ev.iloc[0]["kind"] == "cut" and ev.iloc[0]["bridge"] == 1
    rup = ev[ev["kind"] == "rupture"]
    assert len(rup) == len(y["volumes_at_rupture"]) == s["n_broken"] - 1 >= 1
    gap = rup["x_right_m"] - rup["x_left_m"] - 2 * R          # the step's gap: beyond the end
    assert (gap >= y["S_r_yade"] * (1 - 1e-12)).all()
    assert all(y["V_rupture"] * 0.9 < v < V for _, v in y["volumes_at_rupture"])
    assert s["F0"] > 0 and s["n_reformed"] == 0 and not (ev["kind"] == "reform").any()
    # spheres of broken bridges touched, and YADE's law formed no bridge there (isBroken)
    assert (ev["kind"] == "contact_start").any() and y["guarded"] >= 1
    assert s["ended_by"] == "collapsed"


@pytest.mark.parametrize("args, option", [
    (["--capillary", "bagheri"], "--capillary"), (["--rupture", "lian"], "--rupture"),
    (["--alpha", "1.5"], "--alpha"), (["--allow-extrapolation"], "--allow-extrapolation"),
    (["--positions", "displacements"], "--positions")])
def test_chain_refuses_what_it_cannot_honour(tmp_path, args, option):
    need_yade()
    proc = chain(["--n", "8", "--out", tmp_path / "run"] + args, tmp_path, timeout=120)
    assert proc.returncode == 2, proc.stdout[-1000:] + proc.stderr[-1000:]
    assert "Traceback" not in proc.stderr
    last = [ln for ln in proc.stderr.splitlines() if ln.strip()][-1]
    assert last.startswith(f"error: {option}: ") and "(valid: " in last, last
    assert not (tmp_path / "run").exists()
    if option == "--alpha":
        assert "alpha > 2.037" in last


@pytest.mark.parametrize("reform", [True, False])
def test_chain_broken_bridges_touching(tmp_path, reform):
    """n = 8, alpha = 3, --end settled: the spheres of broken bridge 7 touch again. YADE's
    law re-forms the bridge with --reform-bridges; without it the bridge stays broken
    (isBroken), though its spheres touch."""
    need_yade()
    from model import rundir
    out = tmp_path / "run"
    proc = chain(["--n", "8", "--alpha", "3", "--out", out, "--end", "settled",
                  "--t-max", "3e-6"] + (["--reform-bridges"] if reform else []), tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    s = rundir.read_summary(out)
    ev = rundir.read_events(out)
    broken = set(ev[ev["kind"].isin(["cut", "rupture"])]["bridge"])
    touched = set(ev[ev["kind"] == "contact_start"]["bridge"]) & broken
    assert touched, "no broken bridge's spheres touched: the test cannot tell"
    reformed = set(ev[ev["kind"] == "reform"]["bridge"])
    assert s["n_reformed"] == (ev["kind"] == "reform").sum()
    if reform:
        assert s["reform_bridges"] and reformed and reformed <= touched
        assert any("re-form when their spheres touch" in n for n in s["notes"])
    else:
        assert not reformed and s["n_reformed"] == 0
        assert s["yade_capillarity"]["guarded"] >= 2   # the cut one, and a re-made one


def test_engine_record_and_sweeps():
    """The engine's record (model/engines.py): young-laplace by default, its derived
    quantities (the suction's force curve), and a sweep point it cannot run refused."""
    from model import engines, parameters, suction_chain
    from sweeps import grids
    e = engines.engine("yade-capillarity")
    p, _ = parameters.from_mapping({"alpha": "3.0"}, e)
    assert p.capillary == "young-laplace" and p.rupture == "willett"
    d = e.derive(p)
    st = suction_chain.setup(p)
    assert d.F0 == pytest.approx(float(np.interp(st.S0, *st.table)), rel=1e-12)
    assert d.contact_force == st.table[1, 0] and d.S_r == pytest.approx(6.0226e-7, rel=1e-4)
    specs = grids.build_points("t-yadecap", "yade-capillarity", {"alpha": ["3.0"]}, {"n": "8"},
                               root="/nonexistent-root")
    assert len(specs) == 1 and specs[0].params.capillary == "young-laplace"
    with pytest.raises(ParameterError, match="--alpha"):
        grids.build_points("t-yadecap", "yade-capillarity", {"alpha": ["1.5"]}, {"n": "8"},
                           root="/nonexistent-root")
    with pytest.raises(ParameterError, match="--capillary"):   # never silently replaced
        grids.build_points("t-yadecap", "yade-capillarity", {"alpha": ["3.0"]},
                           {"n": "8", "capillary": "bagheri"}, root="/nonexistent-root")


# --- the report's rows ------------------------------------------------------------------------

def test_report_rows(tmp_path):
    """report/yade_capillarity.py on its tiny grid (n = 16; alpha = 2 refused, 3 run): the
    CSV rows from the run directories, the refusal the engine gives, the table cells, the
    figure, every number of the text traced to the CSVs, the curves by hand."""
    need_yade()
    from model import rundir
    from postprocess import paper_figures
    from postprocess.report import document
    from postprocess.report import yade_capillarity as yc
    from postprocess.report.context import Context
    from test_report_sections import untraced_numbers
    paper_figures.use_style()
    ctx = Context(tmp_path / "report", tmp_path / "runs", tmp_path / "results",
                  ROOT / "results", tiny=True, jobs=1)
    blocks, q = yc.blocks(ctx)
    df = pd_read(ctx.out / "data" / "yade-capillarity.csv")
    y = df[df["chain"] == "yade-capillarity"].set_index("alpha_requested")
    x = df[df["chain"] == "bagheri-willett"].set_index("alpha_requested")
    assert list(y.index) == [2.0, 3.0] and list(x.index) == [2.0, 3.0]
    assert y.loc[2.0, "status"] == "refused" and y.loc[3.0, "status"] == "run"
    proc = chain(["--n", "16", "--alpha", "2", "--out", tmp_path / "r"], tmp_path, timeout=120)
    assert proc.stderr.strip().splitlines()[-1] == "error: " + y.loc[2.0, "reason"]
    run = ctx.root / "report-yade-laws-capillarity-tiny" / y.loc[3.0, "run"]
    s = rundir.read_summary(run)
    assert y.loc[3.0, "fragment_lengths"] == " ".join(map(str, s["fragment_lengths"]))
    assert y.loc[3.0, "suction_Pa"] == s["yade_capillarity"]["suction_Pa"]
    assert y.loc[3.0, "alpha_suction"] == pytest.approx(
        s["yade_capillarity"]["S_r_suction"] / s["S0"], rel=1e-12)
    assert x.loc[3.0, "compared"] == 1 and x.loc[2.0, "compared"] == 0
    table = [b for b in blocks if isinstance(b, document.Table)][0]
    assert table.rows[0][1:] == ["refused", y.loc[3.0, "fragment_lengths"]]
    assert table.rows[1][1:] == [x.loc[2.0, "fragment_lengths"], x.loc[3.0, "fragment_lengths"]]
    fig = [b for b in blocks if isinstance(b, document.Figure)][0]
    assert Path(fig.path).stat().st_size > 20000
    sec = document.Section("t", "t")
    sec.add(*blocks)
    files = [ctx.out / "data" / f"{f}.csv" for f in yc.FILES]
    assert not untraced_numbers(sec, yc.LITERALS, files)
    assert q["YC.a_min"].value == pytest.approx(2.03747, rel=1e-5)
    cv = pd_read(ctx.out / "data" / "yade-capillarity-curves.csv")
    bag = cv[cv["law"] == "bagheri"]
    import capillary
    assert np.allclose(bag["F_nN"], 1e9 * capillary.force(bag["S_over_R"].to_numpy() * R,
                                                          "bagheri", V, R, THETA, GAMMA))
    ours = cv[cv["law"] == "yade-capillarity"]
    k = int(np.argmin(np.abs(ours["S_over_R"] - y.loc[3.0, "S0_over_R"])))
    assert ours["V_m3"].iloc[k] == pytest.approx(V, rel=1e-9)       # through V at S0
    assert ours["S_over_R"].max() == pytest.approx(y.loc[3.0, "S_r_suction_over_R"], rel=1e-9)


def pd_read(path):
    import pandas as pd
    return pd.read_csv(path, float_precision="round_trip")


def test_chain_sigterm_leaves_nothing(tmp_path):
    """SIGTERM during a run: exit 128 + 15, no run directory, no temporary directory (the
    capillary files were in the run's temporary directory), the rest untouched."""
    need_yade()
    (tmp_path / "canary.txt").write_text("keep me\n")
    before = snapshot(tmp_path)
    proc = subprocess.Popen(CHAIN + ["--n", "48", "--alpha", "3", "--snapshot-every", "1",
                                     "--out", str(tmp_path / "run")], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    for line in proc.stdout:               # the run has started (its header is printed)
        if line.startswith("time step dt"):
            break
    time.sleep(1)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signal.SIGTERM, err[-2000:]
    assert "interrupted (SIGTERM): nothing written" in err
    assert snapshot(tmp_path) == before
