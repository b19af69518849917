"""The YADE plugin: two-sphere physics in YADE, the chain, its outputs and its CLI."""
import json
import math

import numpy as np
import pytest
from scipy.integrate import quad

import capillary as cap
import hertz
from model import rundir
from conftest import chain_yade, run_cmd, yade_json, ROOT
from consistency import assert_consistent_summary

THETA = math.radians(27.5)


@pytest.fixture(scope="module")
def pull():
    return yade_json("two_spheres.py", "pull")


def test_pull_apart_force_is_bagheri(pull):
    gap, force = np.array(pull["gap"]), np.array(pull["force"])
    s_r = pull["S_r"]
    bridged = (gap > 0) & (gap <= s_r)
    assert bridged.sum() > 5000
    expected = cap.bagheri_force(gap[bridged], 1e-19, 1e-6, THETA, 0.0728)
    assert np.max(np.abs(force[bridged] / expected - 1)) < 1e-12
    # beyond S_r the bridge is gone and stays gone
    assert np.all(force[gap > s_r] == 0)


def test_pull_apart_ruptures_exactly_at_s_r(pull):
    gap, force = np.array(pull["gap"]), np.array(pull["force"])
    s_r = pull["S_r"]
    last = np.flatnonzero(force != 0)[-1]
    assert gap[last] <= s_r < gap[last + 1]
    # constant speed: the interpolated rupture time is the exact crossing time
    t_cross = (s_r - pull["gap0"]) / pull["speed"]
    assert pull["rupture_t"] == pytest.approx(t_cross, rel=1e-9)


@pytest.mark.parametrize("v, A, fraction, tol", [
    (1.0, 2.53e-9, 100, 5e-3), (3.0, 2.53e-9, 100, 5e-3), (9.0, 2.53e-9, 100, 5e-3),
    (1.0, 0.0, 100, 1e-4), (3.0, 2.53e-9, 50, 1e-2), (9.0, 2.53e-9, 50, 1e-2)])
def test_collision_restitution_matches_hertz(v, A, fraction, tol):
    """A two-sphere collision in YADE gives hertz.restitution: within 0.5 % at
    dt = t_c/100, within 1 % at the default t_c/50 (the damping force sees the
    leapfrog velocity of half a step before, an O(dt) error; measured 0.3-0.6 %)."""
    out = yade_json("two_spheres.py", "collide", v, A, fraction)
    expected = hertz.restitution(A, v, out["rho"], out["m_eff"])
    assert out["e"] == pytest.approx(expected, rel=tol)


def test_energy_conserved_without_dissipation():
    """A = 0, no rupture, before the first contact: kinetic + capillary potential
    energy (U(S) = integral of F_c from 0 to S) constant to 1e-6 of the kinetic energy."""
    out = yade_json("two_spheres.py", "energy", 8, 5e-11, 3000)
    x, v = np.array(out["x"]), np.array(out["v"])
    S = x[:, 1:] - x[:, :-1] - 2 * out["radius"]
    assert out["ruptured"] == 0 and S[:, 1:].min() > 0
    f = lambda s: cap.bagheri_force(s, 1e-19, 1e-6, THETA, 0.0728)
    idx = np.arange(0, len(x) - 1, 50)
    v_mid = (v[idx] + v[idx + 1]) / 2  # leapfrog: v at integer steps
    kinetic = 0.5 * out["mass"] * (v_mid ** 2).sum(axis=1)
    potential = np.array([sum(quad(f, 0, s, epsabs=0, epsrel=1e-13)[0] for s in row)
                          for row in S[idx, 1:]])
    energy = kinetic + potential
    assert kinetic.max() > 1e-14
    assert np.max(np.abs(energy - energy[0])) / kinetic.max() < 1e-6


def test_uncut_chain_stays_at_rest():
    out = yade_json("chain_rest.py", 32, 1.5, 10000)
    assert out["steps"] == 10000
    assert out["max_abs_dx"] == 0.0 and out["max_abs_v"] == 0.0


@pytest.fixture(scope="module")
def run_16_105(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "dimers"
    proc = chain_yade("--n", 16, "--alpha", 1.05, "--out", out, "--picture")
    assert proc.returncode == 0, proc.stderr
    return out, proc


def test_low_alpha_gives_dimers(run_16_105):
    out, proc = run_16_105
    s = json.loads((out / "summary.json").read_text())
    assert s["ended_by"] == "collapsed"
    inner = s["fragment_lengths"][1:-1]
    assert inner and all(length == 2 for length in inner), s["fragment_lengths"]
    assert s["fragment_lengths"][0] == 1
    assert "fragments" in proc.stdout and "front velocity" in proc.stdout


def test_run_directory_schema(run_16_105):
    out, _ = run_16_105
    s = rundir.check_complete(out)
    assert_consistent_summary(s)
    for key in ("n", "alpha", "alpha_requested", "S0", "S_r", "dt", "steps", "t_end", "ended_by",
                "n_broken", "broken_fraction", "fragment_lengths", "first_fragment_length",
                "front_velocity", "front_velocity_by_eps", "wall_time_s", "engine", "versions",
                "params"):
        assert key in s
    assert s["engine"] == "yade" and s["versions"]["yade"] == "2023.02a"
    assert set(s["front_velocity_by_eps"]) == {"1e-16", "1e-12", "1e-08", "0.0001", "0.01"}
    events = rundir.read_events(out)
    assert tuple(events.columns) == rundir.EVENT_COLUMNS
    assert set(events.kind) <= set(rundir.EVENT_KINDS)
    assert (events.kind == "rupture").sum() == s["n_broken"] - 1
    assert events.t_s.is_monotonic_increasing or (events.groupby("step").t_s.min().diff().dropna() >= 0).all()
    final = rundir.read_final(out)
    assert tuple(final.columns) == rundir.FINAL_COLUMNS and len(final) == 16
    assert np.bincount(final.fragment)[1:].tolist() == s["fragment_lengths"]
    snaps = rundir.read_snapshots(out)
    assert tuple(snaps.columns) == rundir.SNAPSHOT_COLUMNS
    assert snaps.step.max() == s["steps"] and snaps.step.min() == 0
    assert (out / "final.png").stat().st_size > 10000


def test_alpha_2_finishes_quickly(tmp_path):
    proc = chain_yade("--n", 32, "--alpha", 2, "--out", tmp_path / "r")
    assert proc.returncode == 0, proc.stderr
    s = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert_consistent_summary(s)
    assert s["wall_time_s"] < 30


def test_vtk_output(tmp_path):
    proc = chain_yade("--n", 5, "--alpha", 2, "--vtk-every", 500, "--out", tmp_path / "r")
    assert proc.returncode == 0, proc.stderr
    files = sorted((tmp_path / "r" / "vtk").glob("chain-spheres-*.vtp"))  # test_paraview.py
    assert len(files) >= 2 and files[0].stat().st_size > 500


def test_yade_batch_table(tmp_path):
    """yade-batch runs one chain per table row; our reader parses the table as data."""
    table = tmp_path / "chains.table"
    table.write_text(f"description n alpha out\nb1 5 2.0 {tmp_path}/b1\nb2 6 3.0 {tmp_path}/b2\n")
    proc = run_cmd(["yade-batch", "--job-threads=1", "-j", "2", "--log", f"{tmp_path}/@.log",
                    str(table), str(ROOT / "yade-scripts" / "chain.py")], timeout=300,
                   cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    for name, n in (("b1", 5), ("b2", 6)):
        s = rundir.check_complete(tmp_path / name)
        assert s["n"] == n
