"""The chain on LIGGGHTS (yade-scripts/liggghts_chain.py, docs/liggghts.md).

Two spheres in LIGGGHTS 3.8.0: washino/capillary/viscous is the project's
Rabinovich force with r_eff = R/2, breaks at Lian's distance and re-forms
without contact; its angle is theta_i theta_j / 2; easo/capillary/viscous is
Soulie's force and stays broken. A short chain of each model converts into a
complete run directory that extract.py reads back; bad input, a missing or
failing LIGGGHTS and a LIGGGHTS that hangs give one line and no run directory.
"""
import dataclasses
import json
import math
import os

import numpy as np
import pytest

import capillary
from model import parameters, rundir
from conftest import PY, ROOT, run_cmd
from consistency import assert_consistent_summary

pytestmark = pytest.mark.skipif(not os.access("/usr/bin/liggghts", os.X_OK),
                                reason="Debian's liggghts is not installed (/usr/bin/liggghts)")

import liggghts_chain as lc  # noqa: E402

SCRIPT = ROOT / "yade-scripts" / "liggghts_chain.py"


def liggghts_chain(*args, timeout=300):
    return run_cmd([PY, str(SCRIPT), *map(str, args)], timeout)


def setup_of(model, *args):
    params, output, m = lc.parse(["--liggghts-model", model, *map(str, args)])
    return params, lc.prepare(params, parameters.derive(params), output, m)


# --- two spheres ----------------------------------------------------------------------------

def test_washino_is_rabinovich_with_half_the_radius_and_breaks_at_lian():
    p, s = setup_of("washino")
    theta = math.radians(p.theta_deg)
    S_r = float(capillary.rupture_distance(p.volume, p.radius, theta, "lian"))
    gaps = [2e-9, 5e-8, 2e-7, 4e-7, S_r * (1 - 1e-7), S_r * (1 + 1e-7), 0.9 * S_r]
    F = lc.probe(p, s, gaps)
    expected = capillary.rabinovich_force(np.array(gaps), p.volume, p.radius / 2, theta, p.gamma)
    np.testing.assert_allclose(F[:5], expected[:5], rtol=1e-9)
    assert F[5] == 0.0                                     # broken beyond Lian's distance
    assert F[6] == pytest.approx(expected[6], rel=1e-9)    # back within it: re-formed, no contact
    # not the project's convention (YADE's: the sphere radius)
    assert abs(F[2] / capillary.rabinovich_force(2e-7, p.volume, p.radius, theta, p.gamma) - 1) > 0.1


def test_liggghts_3_8_uses_half_the_product_of_the_angles():
    p, s = setup_of("washino")
    assert math.degrees(s.theta_eff) == pytest.approx(27.5, rel=1e-12)
    assert s.theta_entered_deg == pytest.approx(56.136, abs=1e-3)
    # entering 27.5 deg as the documentation says: LIGGGHTS uses 0.5 (27.5 pi/180)^2 = 6.6 deg
    eff = 0.5 * math.radians(27.5) ** 2
    assert math.degrees(eff) == pytest.approx(6.6, abs=0.01)
    naive = dataclasses.replace(s, theta_entered_deg=27.5, theta_eff=eff)
    S_r = float(capillary.rupture_distance(p.volume, p.radius, eff, "lian"))
    F = lc.probe(p, naive, [2e-7, S_r * (1 - 1e-7), S_r * (1 + 1e-7)])
    assert F[0] == pytest.approx(
        capillary.rabinovich_force(2e-7, p.volume, p.radius / 2, eff, p.gamma), rel=1e-9)
    assert F[1] > 0.0 and F[2] == 0.0


def test_easo_is_soulie_and_stays_broken_until_contact():
    p, s = setup_of("easo")
    theta = math.radians(p.theta_deg)
    assert s.bridge_volume == pytest.approx(p.volume, rel=1e-6)  # content stored as %e
    S_r = s.S_r / lc.CM
    assert S_r == pytest.approx(capillary.rupture_distance(p.volume, p.radius, theta, "lian"),
                                rel=1e-6)
    gaps = [2e-9, 2e-7, 4e-7, S_r * (1 - 1e-7), S_r * (1 + 1e-7), 0.5 * S_r]
    F = lc.probe(p, s, gaps)
    law = lc.soulie_force(np.array(gaps), p.volume, p.radius, theta, p.gamma)
    np.testing.assert_allclose(F[:4], law[:4], rtol=1e-6)
    assert F[4] == 0.0 and F[5] == 0.0  # an easo bridge forms again only at contact


# --- a short chain --------------------------------------------------------------------------

@pytest.fixture(scope="module", params=["washino", "easo"])
def chain(request, tmp_path_factory):
    out = tmp_path_factory.mktemp(request.param) / "run"
    proc = liggghts_chain("--n", 10, "--alpha", 1.5, "--liggghts-model", request.param,
                          "--snapshot-every", 100, "--out", out)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return request.param, out, proc


def test_chain_run_directory_is_complete_and_consistent(chain):
    model, out, _ = chain
    s = rundir.check_complete(out)
    assert s["engine"] == lc.ENGINE_OF[model]
    assert s["capillary"] == lc.CAPILLARY_OF[model] and s["rupture"] == "lian"
    assert s["reform_bridges"] is True
    assert_consistent_summary(s)
    assert s["ended_by"] == "collapsed"
    lg = s["liggghts"]
    assert lg["model"] == model and lg["version"].endswith("3.8.0")
    assert lc.COHESION[model] in lg["deck"] and "units cgs" in lg["deck"]
    # exact equilibrium at t = 0: only sphere 2 (next to the cut) feels a force
    t0 = lg["t0_check"]
    assert t0["max_abs_interior_net_force_N"] == 0.0 and t0["n_bridges"] == s["n"] - 2
    assert t0["sphere2_net_force_N"] == t0["bridge_force_N"] == pytest.approx(s["F0"], rel=1e-12)
    assert t0["max_rel_bridge_force_error"] < 1e-12
    assert any("differ" in n or "not the paper" in n for n in s["notes"])


def test_chain_extract_agrees_with_the_summary(chain):
    _, out, _ = chain
    s = rundir.check_complete(out)
    proc = run_cmd([PY, str(ROOT / "postprocess" / "extract.py"), str(out)])
    assert proc.returncode == 0, proc.stderr
    e = json.loads(proc.stdout)
    for key in ("fragment_lengths", "n_broken", "broken_fraction", "first_fragment_length",
                "ruptures", "front_time_by_eps"):
        assert e[key] == s[key], key
    assert e["fragments_match_final_csv"]
    assert e["length"] == s["length"]
    assert e["front_velocity_by_eps"] == s["front_velocity_by_eps"]


def test_chain_events_and_snapshots(chain):
    _, out, _ = chain
    s = rundir.check_complete(out)
    ev = rundir.read_events(out)
    assert (ev.kind.iloc[0], ev.bridge.iloc[0], ev.step.iloc[0]) == ("cut", 1, 0)
    assert set(ev.kind) <= set(rundir.EVENT_KINDS)
    assert np.all(np.diff(ev.step) >= 0) and np.all(np.diff(ev.t_s) >= 0)
    assert (ev.kind == "rupture").sum() == s["liggghts"]["n_ruptures_total"]
    assert (ev.kind == "reform").sum() == s["n_reformed"] == s["liggghts"]["n_reformed"]
    rup = ev[ev.kind == "rupture"]
    assert np.all((rup.t_s > (rup.step - 1) * s["dt"]) & (rup.t_s <= rup.step * s["dt"]))
    steps, _, x, _ = rundir.read_snapshot_arrays(out)
    assert steps[0] == 0 and x[0].tolist() == [i * s["spacing"] for i in range(s["n"])]  # exact
    assert int(steps[-1]) == s["steps"]


# --- refused input and failures -------------------------------------------------------------

@pytest.mark.parametrize("args, option", [
    (["--liggghts-model", "hooke"], "--liggghts-model"),
    (["--liggghts-model"], "--liggghts-model"),
    (["--capillary", "bagheri"], "--capillary"),
    (["--rupture", "willett"], "--rupture"),
    (["--vtk-every", "10"], "--vtk-every"),
    (["--dt", "1e-8"], "--dt"),
    (["--n", "2"], "--n"),
])
def test_bad_input_exits_2_with_one_line(tmp_path, args, option):
    out = tmp_path / "run"
    proc = liggghts_chain(*args, "--out", out)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {option}:"), proc.stderr
    assert "(valid: " in lines[0]
    assert not out.exists() and list(tmp_path.iterdir()) == []


def _with_binary(binary, tmp_path, *patch):
    code = "\n".join(["import sys", "sys.path.insert(0, 'yade-scripts')",
                      "import liggghts_chain as lc", f"lc.LIGGGHTS = {str(binary)!r}", *patch,
                      f"sys.exit(lc.main(['--n', '5', '--out', {str(tmp_path / 'run')!r}]))"])
    return run_cmd([PY, "-c", code], timeout=120)


def test_missing_liggghts_exits_1(tmp_path):
    proc = _with_binary(tmp_path / "no-liggghts", tmp_path)
    assert proc.returncode == 1
    assert proc.stderr.strip().splitlines() == [
        f"error: liggghts: {tmp_path / 'no-liggghts'} is not installed (valid: Debian's "
        "liggghts, apt-get install liggghts)"]


@pytest.mark.parametrize("script, patch, what", [
    ("exit 7", [], "LIGGGHTS exited with status 7"),
    ("exec sleep 60", ["lc.SETUP_TIMEOUT = 0.5"], "no answer from LIGGGHTS within 0.5 s"),
])
def test_failing_liggghts_exits_3_and_writes_nothing(tmp_path, script, patch, what):
    fake = tmp_path / "fake-liggghts"
    fake.write_text(f"#!/bin/sh\n{script}\n")
    fake.chmod(0o755)
    proc = _with_binary(fake, tmp_path, *patch)
    assert proc.returncode == 3
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: liggghts: setup: ")
    assert what in lines[0] and lines[0].endswith("; nothing written")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fake-liggghts"]


@pytest.mark.parametrize("model", ["washino", "easo"])
def test_uncut_chain_stays_bit_for_bit_at_rest(tmp_path, model):
    p, s = setup_of(model, "--n", 12)
    lg = lc.Liggghts(tmp_path)
    try:
        lg.send(lc.chain_deck(s, p, cut=False), 60, "setup")
        lg.send(lc.chunk_commands(0, 3000, forces=True), 120, "run")
        steps, x, vx, fx = lc.read_atoms(tmp_path / "a_0.txt", p.n)
        pairs = lc.read_pairs(tmp_path / "p_0.txt")
    finally:
        lg.close()
    assert steps[-1] == 3000
    assert np.all(x == np.array(s.x)) and np.all(vx == 0.0) and np.all(fx[:, 1:-1] == 0.0)
    exists, F, _ = lc.bridge_table(*pairs[1:], p.n)
    assert exists.all() and np.all(F == F[0, 0]) and F[0, 0] > 0  # every bridge, one force


def test_chunks_do_not_change_the_run(tmp_path):
    """LIGGGHTS runs in chunks (pre no after the first): where they end changes nothing."""
    outs = []
    for lines in (10 ** 7, 1600):  # one chunk; 200 steps a chunk
        out = tmp_path / f"run{lines}"
        code = "\n".join(["import sys", "sys.path.insert(0, 'yade-scripts')",
                          "import liggghts_chain as lc", f"lc.LINES_PER_CHUNK = {lines}",
                          f"sys.exit(lc.main(['--n', '8', '--end', 'settled', '--out', "
                          f"{str(out)!r}]))"])
        proc = run_cmd([PY, "-c", code], timeout=120)
        assert proc.returncode == 0, proc.stderr[-2000:]
        outs.append(out)
    chunks = [rundir.check_complete(o)["liggghts"]["chunks"] for o in outs]
    assert chunks[0] == 1 and chunks[1] > 5
    for name in rundir.DATA_FILES:
        assert (outs[0] / name).read_bytes() == (outs[1] / name).read_bytes(), name
