"""The chain built only from YADE's own laws (yade-scripts/native_chain.py).

t = 0 (exact equilibrium with YADE's ViscElCapMat bridges, the bridge force
equal to the project's copy of YADE's Willett_numeric formula), one short
native run that writes a complete, self-consistent run directory, one run
that hits --t-max, and refused input.
"""
import math

import numpy as np
import pytest

import capillary as cap
from model import fragments, rundir
from conftest import ROOT, run_cmd, yade_json

SCRIPT = ROOT / "yade-scripts" / "native_chain.py"


def native(*args, timeout=600):
    return run_cmd(["yade", "-n", "-x", str(SCRIPT), *map(str, args)], timeout)


# --- t = 0 ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def t0():
    return yade_json("native_t0.py", 16, 1.5, "willett-numeric", 300)


def test_t0_interior_net_force_is_exactly_zero(t0):
    f = np.array(t0["uncut"]["net_force"])
    assert np.all(f[1:-1] == 0.0)
    assert t0["uncut"]["monitor_t0"]["max_abs_interior_net_force_N"] == 0.0
    # with bridge 1 cut, only sphere 2 feels a force: the pull of bridge 2
    g = np.array(t0["cut"]["net_force"])
    assert np.all(g[2:-1] == 0.0) and g[0] == 0.0
    assert g[1] == t0["uncut"]["bridges"]["2"]["force"] > 0


def test_t0_every_bridge_exists_with_the_willett_numeric_force(t0):
    p = t0["params"]
    n = p["n"]
    bridges = t0["uncut"]["bridges"]
    assert sorted(map(int, bridges)) == list(range(1, n))
    assert sorted(map(int, t0["cut"]["bridges"])) == list(range(2, n))
    expected = cap.willett_numeric_force(t0["S0"], p["volume"], p["radius"], p["theta"],
                                         p["gamma"])
    for b in bridges.values():
        assert b["liqBridgeCreated"]
        assert b["penetrationDepth"] == -t0["S0"]  # exactly the project's S0
        assert b["force"] == pytest.approx(expected, rel=1e-9, abs=0)
        assert b["sCrit"] == pytest.approx(t0["S_r"], rel=1e-12)  # YADE's eq. 15 is S_r


def test_t0_uncut_chain_stays_bit_for_bit_at_rest(t0):
    assert t0["uncut"]["steps"] == 300
    assert t0["uncut"]["max_abs_dx"] == 0.0 and t0["uncut"]["max_abs_v"] == 0.0


# --- a short native run --------------------------------------------------------------------

N, ALPHA = 14, 1.5


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("native") / "run"
    proc = native("--n", N, "--alpha", ALPHA, "--t-max", 2e-5, "--snapshot-every", 100,
                  "--out", out)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return out, proc


def test_run_directory_is_complete(run):
    out, proc = run
    s = rundir.check_complete(out)
    assert s["engine"] == "yade-native"
    assert s["capillary"] == "willett-numeric"  # the default of this script
    assert s["reform_bridges"] is True            # YADE always re-forms bridges
    assert f"output: {out}" in proc.stdout and "yade-native engine" in proc.stdout
    final = rundir.read_final(out)
    assert len(final) == N and list(final.sphere) == list(range(1, N + 1))
    snaps = rundir.read_snapshots(out)
    assert snaps.step.max() == s["steps"] and snaps.sphere.nunique() == N


def test_run_summary_is_self_consistent(run):
    out, _ = run
    s = rundir.check_complete(out)
    lengths = s["fragment_lengths"]
    assert sum(lengths) == N and min(lengths) >= 1
    assert len(lengths) == s["n_fragments"] == s["n_broken"] + 1
    assert s["broken_fraction"] == s["n_broken"] / (N - 1)
    assert s["first_fragment_length"] == lengths[1]
    final = rundir.read_final(out)
    intact = np.diff(final.fragment.to_numpy()) == 0
    assert fragments.fragment_lengths(intact) == lengths
    assert s["ended_by"] == "settled"  # 2e-5 s is plenty
    assert s["t_end"] == s["steps"] * s["dt"] <= 2e-5
    native = s["native"]
    assert native["t0_check"]["max_abs_interior_net_force_N"] == 0.0
    assert native["t0_check"]["max_rel_bridge_force_error"] <= 1e-9
    assert native["energy_end"] < 0.5 * native["rupture_work_W"] < native["energy_max"]
    assert native["t_no_rupture_possible"] <= s["t_end"]
    assert sum(native["fragment_lengths_when_no_rupture_possible"]) == N
    assert any("YADE-native chain" in note for note in s["notes"])
    assert any("end rule" in note for note in s["notes"])
    v = s["front_velocity"]
    t_last = s["front_time_by_eps"][f"{s['front_eps_default']:g}"]
    assert v is not None and math.isclose(v, s["length"] / t_last, rel_tol=1e-15)


def test_run_events_match_summary(run):
    out, _ = run
    s = rundir.check_complete(out)
    ev = rundir.read_events(out)
    assert set(ev.kind) <= set(rundir.EVENT_KINDS)
    assert ev.kind.iloc[0] == "cut" and ev.bridge.iloc[0] == 1
    ruptures = ev[ev.kind == "rupture"]
    reforms = ev[ev.kind == "reform"]
    assert len(reforms) == s["n_reformed"]
    assert len(ruptures) == s["native"]["n_ruptures_total"]
    # every bridge alternates: present (all but the cut one at t = 0), ruptured, re-formed, ...
    assert s["n_broken"] == 1 + len(ruptures) - len(reforms)
    first = ruptures.groupby("bridge").t_s.min()
    assert [[int(b), float(t)] for b, t in sorted(first.items(), key=lambda kv: kv[1])] == \
        s["ruptures"]
    # a rupture happens within the step YADE erased the bridge, at S = sCrit
    gap = ruptures.x_right_m - ruptures.x_left_m - 2e-6
    assert np.all(gap >= s["native"]["sCrit"])
    front = ev[(ev.kind == "front") & (ev.eps == s["front_eps_default"])]
    assert sorted(front.bridge) == list(range(1, N))


def test_time_limit_is_reported(tmp_path):
    out = tmp_path / "short"
    proc = native("--n", 8, "--alpha", 2, "--capillary", "rabinovich", "--t-max", 1e-7,
                  "--out", out)
    assert proc.returncode == 0, proc.stderr[-3000:]
    s = rundir.check_complete(out)
    assert s["ended_by"] == "time_limit" and s["capillary"] == "rabinovich"
    assert s["native"]["capillar_type"] == "Rabinovich"
    assert any("time limit" in note for note in s["notes"])
    assert "ended: time_limit" in proc.stdout


# --- refused input -------------------------------------------------------------------------

@pytest.mark.parametrize("args, flag", [
    (["--capillary", "bagheri"], "--capillary"),
    (["--capillary", "young-laplace"], "--capillary"),
    (["--rupture", "lian"], "--rupture"),
    (["--alpha", "0.9"], "--alpha"),
])
def test_bad_input_one_line_exit_2_nothing_written(tmp_path, args, flag):
    out = tmp_path / "never"
    proc = native("--n", 8, *args, "--out", out, timeout=120)
    assert proc.returncode == 2
    errors = [line for line in proc.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and errors[0].startswith(f"error: {flag}:")
    assert "(valid: " in errors[0]
    assert not out.exists() and not list(tmp_path.iterdir())


def test_bagheri_message_names_the_yade_laws(tmp_path):
    proc = native("--capillary", "bagheri", "--out", tmp_path / "x", timeout=120)
    line = [ln for ln in proc.stderr.splitlines() if ln.startswith("error:")][0]
    assert "willett-numeric" in line and "rabinovich" in line and "bagheri" in line
