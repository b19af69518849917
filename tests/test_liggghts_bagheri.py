"""The paper's model inside LIGGGHTS: cohesion bagheri and hertz/brilliantov (liggghts/models/).

Two spheres: the force LIGGGHTS applies is the law of contact-laws/ (every
law of the header, to 1e-12), the bridge breaks at S_r and stays broken, is
cut, formed at contact or re-formed as its settings say, and the restitution
of hertz/brilliantov is hertz.restitution at three speeds. The chain: the
fragments, rupture and front times of the fast engine (bit-identical to the
YADE plugin) for a subset of the figure-1b alphas and both end rules (the
full matrix: make liggghts-agreement), the same run on 2 MPI ranks, the
uncut chain at rest. Hostile input and signals: one line, nothing written,
nothing left running.
"""
import dataclasses
import json
import math
import os
import signal
import subprocess
import time

import numpy as np
import pytest

import capillary
import hertz
from conftest import PY, ROOT, run_cmd
from model import engines, parameters, rundir

from liggghts import agreement, bagheri, build, deck, dumps, probe  # noqa: E402
from liggghts import liggghts_chain as lc  # noqa: E402
from liggghts.process import Liggghts  # noqa: E402

SCRIPT = ROOT / "liggghts" / "liggghts_chain.py"
FAST = ROOT / "fast_engine" / "fast_chain.py"
LAW_FUNCTIONS = {"bagheri": capillary.bagheri_force,
                 "willett-analytic": capillary.willett_analytic_force,
                 "rabinovich": capillary.rabinovich_force}
# a subset (make liggghts-agreement: the 28 of figure 1b), and re-formed bridges
AGREEMENT = [(1.15, "paper", ()), (1.5, "settled", ()), (1.2, "paper", ("--reform-bridges",))]


@pytest.fixture(scope="session")
def binary():
    """The project's LIGGGHTS build (built here if make deps has not: seconds with ccache)."""
    exe = build.binary()
    if exe is None:
        proc = run_cmd([PY, str(ROOT / "liggghts" / "build.py"), "--quiet"], timeout=3600)
        assert proc.returncode == 0, proc.stderr[-2000:]
        exe = build.binary()
    assert exe is not None
    return exe


def chain(*args, timeout=300, env=None):
    return run_cmd([PY, str(SCRIPT), "--liggghts-model", "bagheri", *map(str, args)], timeout,
                   env=env)


def setup_of(*args, ranks=1):
    params, output, model, r = lc.parse(["--liggghts-model", "bagheri", *map(str, args)])
    return params, lc.prepare(params, parameters.derive(params), output, model, ranks)


# --- two spheres ----------------------------------------------------------------------------

@pytest.mark.parametrize("law", list(LAW_FUNCTIONS))
def test_two_spheres_force_is_the_law_and_the_rupture_lasts(binary, law):
    p, s = setup_of("--capillary", law)
    theta = math.radians(p.theta_deg)
    S_r = s.derived.S_r
    assert S_r == capillary.rupture_distance(p.volume, p.radius, theta, "willett")
    gaps = [0.5 * S_r, 2e-9, 5e-8, 2e-7, 4e-7, S_r * (1 - 1e-9), S_r * (1 + 1e-9), 0.5 * S_r,
            -2e-9]
    got = probe.bagheri_probe(p, s, gaps, binary)
    # the gap LIGGGHTS sees: sphere 2 at x = 2R + g, S = r - 2R
    seen = np.array([(2 * p.radius + g) - 2 * p.radius for g in gaps[:6]])
    expected = LAW_FUNCTIONS[law](seen, p.volume, p.radius, theta, p.gamma)
    force = np.array([g[0] for g in got[:6]])
    np.testing.assert_allclose(force, expected, rtol=1e-12, atol=0)
    np.testing.assert_array_equal(force, expected)  # in fact to the bit: the same arithmetic
    # the history holds the capillary force applied and the state intact
    assert [g[1] for g in got[:6]] == [1.0] * 6
    np.testing.assert_allclose([g[2] for g in got[:6]], expected, rtol=1e-12, atol=0)
    # beyond S_r: broken, and it stays broken when the spheres come back, even in contact
    assert got[6] == (0.0, None, 0.0) and got[7] == (0.0, None, 0.0)
    xi = 2e-9
    f, state, fcap = got[8]
    assert state == 2.0 and fcap == 0.0
    assert f == pytest.approx(float(hertz.normal_force(xi, 0.0, s.derived.rho, p.dissipation)),
                              rel=1e-12)


def test_contact_value_is_frozen_and_adds_the_hertz_force(binary):
    p, s = setup_of()
    theta = math.radians(p.theta_deg)
    fc0 = capillary.contact_force("bagheri", p.volume, p.radius, theta, p.gamma)
    got = probe.bagheri_probe(p, s, [0.5 * s.derived.S_r, 0.0, -1e-9, -5e-9], binary)
    assert got[1][0] == pytest.approx(fc0, rel=1e-12) and got[1][1] == 1.0
    for (f, state, fcap), xi in zip(got[2:], (1e-9, 5e-9)):
        assert state == 1.0 and fcap == pytest.approx(fc0, rel=1e-12)
        hz = float(hertz.normal_force(xi, 0.0, s.derived.rho, p.dissipation))
        assert f == pytest.approx(fc0 + hz, rel=1e-12)


def test_lian_rupture_distance(binary):
    p, s = setup_of("--rupture", "lian")
    S_r = float(capillary.rupture_distance(p.volume, p.radius, math.radians(p.theta_deg), "lian"))
    assert s.derived.S_r == S_r and "ruptureLian" in s.settings
    got = probe.bagheri_probe(p, s, [0.5 * S_r, S_r * (1 - 1e-9), S_r * (1 + 1e-9)], binary)
    assert got[1][1] == 1.0 and got[1][0] > 0 and got[2] == (0.0, None, 0.0)


def test_reform_cut_and_formation_at_contact(binary):
    p, s = setup_of("--reform-bridges")
    S_r = s.derived.S_r
    fc0 = s.derived.contact_force
    # re-formed at contact after a rupture, then the law again when apart
    got = probe.bagheri_probe(p, s, [0.5 * S_r, 1.01 * S_r, 0.5 * S_r, -1e-9, 0.5 * S_r], binary)
    assert got[1][1] is None and got[2] == (0.0, None, 0.0)
    assert got[3][1] == 1.0 and got[3][2] == pytest.approx(fc0, rel=1e-12)
    assert got[4][1] == 1.0 and got[4][0] == pytest.approx(
        float(capillary.bagheri_force(0.5 * S_r, p.volume, p.radius, s.derived.theta, p.gamma)),
        rel=1e-12)
    # cut at t = 0 (liquidBridgeCut): no bridge apart; with reformBridges off none in contact
    p, s = setup_of()
    got = probe.bagheri_probe(p, s, [0.5 * S_r, -1e-9, 0.5 * S_r], binary, cut=True)
    assert got[0] == (0.0, None, 0.0) and got[1][1] == 3.0 and got[1][2] == 0.0
    assert got[2] == (0.0, None, 0.0)
    # beyond preformGap at the first evaluation: no bridge until contact, then one
    far = dataclasses.replace(s, settings=bagheri.settings_of(p, 0.1 * S_r)[:-2]
                              + ("formAtContact", "on"))
    got = probe.bagheri_probe(p, far, [0.5 * S_r, 0.3 * S_r, -1e-9, 0.5 * S_r], binary)
    assert got[0] == got[1] == (0.0, None, 0.0)
    assert got[2][1] == 1.0 and got[3][1] == 1.0 and got[3][0] > 0


@pytest.mark.parametrize("v", [0.3, 1.0, 5.0])
def test_restitution_is_hertz_restitution(binary, v):
    """The restitution LIGGGHTS's hertz/brilliantov gives converges to hertz.restitution
    as dt -> 0. Velocity Verlet evaluates the dashpot with the half-step velocity: the
    error is first order in dt (measured: 1.5e-5 at t_c/5000, 3.7e-6 at t_c/20000), so
    the two runs extrapolate (Richardson) to dt = 0."""
    p, s = setup_of()
    d = s.derived
    expected = float(hertz.restitution(p.dissipation, v, d.rho, d.m_eff))
    t_c = float(hertz.contact_time(v, d.rho, d.m_eff))
    e = {}
    for k in (5000, 20000):
        dt = t_c / k
        e[k] = probe.collide(p, s, v, dt, int(2.2 * t_c / dt), binary)
    ratio = (e[5000] - expected) / (e[20000] - expected)
    assert 3.6 < ratio < 4.4, ratio                  # first order in dt
    assert abs(e[20000] - expected) < 1e-5
    extrapolated = (4 * e[20000] - e[5000]) / 3
    assert abs(extrapolated - expected) < 1e-6, (extrapolated, expected)


# --- the chain ------------------------------------------------------------------------------

@pytest.fixture(scope="module", params=AGREEMENT,
                ids=lambda c: f"alpha{c[0]:g}-{c[1]}{'-reform' if c[2] else ''}")
def pair(request, binary, tmp_path_factory):
    alpha, end, more = request.param
    base = tmp_path_factory.mktemp(f"a{alpha:g}{end}")
    args = ["--n", 32, "--alpha", alpha, "--end", end, *more]
    lig = chain(*args, "--out", base / "lig")
    assert lig.returncode == 0, lig.stderr[-3000:]
    fast = run_cmd([PY, str(FAST), *map(str, args), "--out", str(base / "fast")])
    assert fast.returncode == 0, fast.stderr[-3000:]
    return base / "lig", base / "fast", lig


def test_chain_agrees_with_the_plugin(pair):
    lig, fast, _ = pair
    r = agreement.compare(lig, fast)
    assert r["same_fragments"], r["fragments"]
    assert r["same_ruptures"] and r["max_rel_rupture_time_diff"] < 1e-6, r
    assert r["front_times_equal"] == r["n_front_times"] >= 31, r   # every front time, equal
    assert r["max_rel_front_time_diff"] == 0.0 and r["same_end"] and r["agree"], r
    a, b = rundir.read_summary(lig), rundir.read_summary(fast)
    assert a["ended_by"] == b["ended_by"] and a["paper_end"]["step"] == b["paper_end"]["step"]
    assert a["paper_end"]["fragment_lengths"] == b["paper_end"]["fragment_lengths"]
    assert a["n_reformed"] == b["n_reformed"] and a["steps"] == b["steps"]
    for key in ("S_r", "F0", "contact_force", "dt", "alpha", "spacing"):
        assert a[key] == b[key], key


def test_chain_summary_records_what_ran(pair, binary):
    lig, _, proc = pair
    s = rundir.check_complete(lig)
    assert s["engine"] == "liggghts-bagheri"
    reform = s["params"]["reform_bridges"]          # as asked, and as it ran:
    assert (s["capillary"], s["rupture"]) == ("bagheri", "willett")
    assert s["reform_bridges"] is bool(reform)
    lg = s["liggghts"]
    assert lg["model"] == "bagheri" and lg["build_hash"] == build.inputs_hash()
    assert s["versions"]["liggghts_build"] == build.inputs_hash()
    assert build.inputs_hash() in lg["banner"] and lg["binary"] == str(binary)
    assert "cohesion bagheri" in lg["pair_style"]
    assert f"reformBridges {'on' if reform else 'off'}" in lg["pair_style"]
    assert "hertz/brilliantov" in lg["deck"] and "units si" in lg["deck"]
    t0 = lg["t0_check"]
    assert t0["max_abs_interior_net_force_N"] == 0.0 and t0["n_bridges"] == 30
    assert t0["max_rel_bridge_force_error"] < 1e-12 and t0["cut_state"] is None
    # 0: a broken pair whose history LIGGGHTS dropped (apart beyond its neighbour distance)
    assert 1 in lg["bridge_states_seen"] and set(lg["bridge_states_seen"]) <= {0, 1, 2, 3}
    proc = run_cmd([PY, str(ROOT / "postprocess" / "extract.py"), str(lig)])
    assert proc.returncode == 0, proc.stderr
    e = json.loads(proc.stdout)
    for key in ("fragment_lengths", "n_broken", "ruptures", "front_time_by_eps"):
        assert e[key] == s[key], key


def test_two_mpi_ranks_give_the_same_run(binary, tmp_path):
    outs = []
    for ranks in (1, 2):
        out = tmp_path / f"r{ranks}"
        # to just after the first rupture (0.68 us): MPI steps are slow on a busy machine
        proc = chain("--n", 12, "--alpha", 1.5, "--t-max", 8e-7, "--liggghts-ranks", ranks,
                     "--out", out)
        assert proc.returncode == 0, proc.stderr[-3000:]
        outs.append(out)
    a, b = (rundir.check_complete(o) for o in outs)
    assert b["liggghts"]["ranks"] == 2 and "processors 2 1 1" in b["liggghts"]["deck"]
    assert a["ended_by"] == "time_limit" and len(a["ruptures"]) == 1
    assert a["fragment_lengths"] == b["fragment_lengths"] and a["ruptures"] == b["ruptures"]
    assert a["front_time_by_eps"] == b["front_time_by_eps"]
    for name in rundir.DATA_FILES:  # newton off: the same sums, the same bits
        assert (outs[0] / name).read_bytes() == (outs[1] / name).read_bytes(), name


def test_uncut_chain_stays_bit_for_bit_at_rest(binary, tmp_path):
    p, s = setup_of("--n", 12)
    lg = Liggghts(tmp_path, binary)
    try:
        lg.send(deck.bagheri_chain_deck(s, p, cut=False), 60, "setup")
        lg.send(deck.bagheri_chunk_commands(0, 3000), 120, "run")
        steps, x, vx, fx, lost = dumps.read_atoms(tmp_path / "a_0.txt", p.n)
        _, counts, table = dumps.read_pairs(tmp_path / "p_0.txt", 5)
    finally:
        lg.close()
    assert lost is None and steps[-1] == 3000
    assert np.all(x == np.array(s.x)) and np.all(vx == 0.0) and np.all(fx[:, 1:-1] == 0.0)
    assert np.all(counts == p.n - 1) and np.all(table[:, 3] == 1.0)
    assert np.all(table[:, 4] == table[0, 4]) and table[0, 4] == s.derived.F0


# --- hostile --------------------------------------------------------------------------------

@pytest.mark.parametrize("args, option", [
    (["--capillary", "willett-numeric"], "--capillary"),
    (["--capillary", "young-laplace"], "--capillary"),
    (["--rupture", "young-laplace"], "--rupture"),
    (["--positions", "displacements"], "--positions"),
    (["--vtk-every", "10"], "--vtk-every"),
    (["--poisson", "-0.2"], "--poisson"),
    (["--liggghts-ranks", "0"], "--liggghts-ranks"),
    (["--liggghts-ranks", "two"], "--liggghts-ranks"),
    (["--liggghts-ranks"], "--liggghts-ranks"),
    (["--liggghts-ranks", "40", "--n", "32"], "--liggghts-ranks"),
    (["--liggghts-model", "bagheri2"], "--liggghts-model"),
])
def test_bad_input_exits_2_with_one_line(tmp_path, args, option):
    out = tmp_path / "run"
    proc = run_cmd([PY, str(SCRIPT), "--liggghts-model", "bagheri", *args, "--out", str(out)])
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {option}:"), proc.stderr
    assert "(valid: " in lines[0] and "Traceback" not in proc.stderr
    assert list(tmp_path.iterdir()) == []


def test_ranks_need_the_projects_models(tmp_path):
    proc = run_cmd([PY, str(SCRIPT), "--liggghts-model", "easo", "--liggghts-ranks", "2",
                    "--out", str(tmp_path / "run")])
    assert proc.returncode == 2 and proc.stderr.startswith("error: --liggghts-ranks: ")
    assert list(tmp_path.iterdir()) == []


def test_missing_build_exits_1_and_writes_nothing(tmp_path):
    env = {"CASCADE_CACHE": str(tmp_path / "empty-cache")}
    proc = chain("--n", 5, "--out", tmp_path / "run", env=env)
    assert proc.returncode == 1
    assert proc.stderr.strip().splitlines() == [
        f"error: liggghts: the project's LIGGGHTS build {build.inputs_hash()} is not built "
        "(valid: make liggghts-bagheri)"]
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_ascii_terminal(binary, tmp_path):
    proc = chain("--n", 8, "--alpha", 1.5, "--t-max", 2e-7, "--out", tmp_path / "run",
                 env={"PYTHONIOENCODING": "ascii", "LC_ALL": "C"})
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert " ? " in proc.stdout  # the "±" of the front's slope, replaced
    rundir.check_complete(tmp_path / "run")


def test_lost_atoms_are_the_numerical_guard(binary, tmp_path):
    """A sphere that leaves LIGGGHTS's box (here pushed out sideways by the deck) is lost
    atoms, which LIGGGHTS reports at the end of a chunk: the run stops as every engine
    stops on its numerical guard (exit 3), not as a truncated dump."""
    out = tmp_path / "run"
    code = "\n".join([
        "import sys", "import layout", "from liggghts import liggghts_chain as lc, deck",
        "orig = deck.bagheri_chain_deck",
        "deck.bagheri_chain_deck = lambda s, p, cut=True: orig(s, p, cut) + "
        "'velocity mobile set NULL 50.0 NULL units box\\n'",
        f"sys.exit(lc.main(['--liggghts-model', 'bagheri', '--n', '8', '--out', {str(out)!r}]))"])
    proc = run_cmd([PY, "-c", code], timeout=120)
    assert proc.returncode == 3, proc.stderr[-2000:]
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: numerical: step "), lines
    assert "lost" in lines[0] and "truncated" not in lines[0]
    assert lines[0].endswith("; nothing written")
    assert list(tmp_path.iterdir()) == []


def _ours(work_marker):
    """PIDs of processes whose command line or cwd mentions work_marker."""
    found = []
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            cmd = open(f"/proc/{pid}/cmdline", "rb").read().decode(errors="replace")
            cwd = os.readlink(f"/proc/{pid}/cwd")
        except OSError:
            continue
        if work_marker in cmd or work_marker in cwd:
            found.append(int(pid))
    return found


@pytest.mark.parametrize("sig, ranks", [(signal.SIGINT, 1), (signal.SIGTERM, 2),
                                        (signal.SIGHUP, 1)])
def test_signal_leaves_no_temp_dir_and_no_process(binary, tmp_path, sig, ranks):
    out = tmp_path / "run"
    before = _scratch()
    proc = subprocess.Popen([PY, str(SCRIPT), "--liggghts-model", "bagheri", "--n", "64",
                             "--alpha", "1.5", "--end", "settled", "--liggghts-ranks", str(ranks),
                             "--t-max", "1e-3", "--max-work", "1e12", "--out", str(out)],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:  # until LIGGGHTS runs in the temporary directory
        if _ours(str(tmp_path)) and any(tmp_path.glob(".run.tmp-*/liggghts/a_*.txt")):
            break
        time.sleep(0.05)
    else:
        proc.kill()
        pytest.fail("LIGGGHTS did not start")
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 128 + sig, err
    assert err.strip().splitlines()[-1].startswith("interrupted")
    time.sleep(0.5)
    assert _ours(str(tmp_path)) == []
    assert list(tmp_path.iterdir()) == []
    # no MPI session directory, no shared-memory file left: they live in the run's scratch
    # (other tests may run LIGGGHTS meanwhile: only this run's own scratch is looked for)
    new = _scratch() - before
    assert not [p for p in new if f"cascade-mpi-{proc.pid}-" in p or "cascade-mpi-" not in p]
    assert not [p for p in os.listdir("/tmp") if p.startswith(f"cascade-mpi-{proc.pid}-")]


def _scratch():
    """What an MPI run could leave behind: our scratch directories in /tmp, OpenMPI's
    session directories and shared-memory segments."""
    found = {f"/tmp/{p}" for p in os.listdir("/tmp") if p.startswith("cascade-mpi-")}
    for base in (f for f in os.listdir("/tmp") if f.startswith("ompi.")):
        try:
            found |= {f"/tmp/{base}/{p}" for p in os.listdir(f"/tmp/{base}") if p.startswith("pid.")}
        except OSError:
            pass
    if os.path.isdir("/dev/shm"):
        found |= {f"/dev/shm/{p}" for p in os.listdir("/dev/shm") if p.startswith("vader_segment")}
    return found


def test_the_engine_record_is_what_the_header_has():
    """model/engines.py refuses what the models lack; bagheri.py maps the rest to settings."""
    record = engines.engine("liggghts-bagheri")
    assert tuple(record.values("capillary")) == tuple(bagheri.LAW_SETTINGS)
    assert tuple(record.values("rupture")) == tuple(bagheri.RUPTURE_SETTINGS)
    header = (ROOT / "liggghts" / "models" / "cohesion_model_bagheri.h").read_text()
    for setting in ("willettAnalytic", "rabinovich", "ruptureLian", "preformGap",
                    "reformBridges", "formAtContact", "extrapolate"):
        assert f'"{setting}"' in header, setting


def test_kill_9_leaves_no_liggghts_running(binary, tmp_path):
    """kill -9 of the Python process: LIGGGHTS (mpirun and its ranks) die with it
    (PR_SET_PDEATHSIG), and the next LIGGGHTS run removes the dead run's MPI scratch."""
    out = tmp_path / "run"
    proc = subprocess.Popen([PY, str(SCRIPT), "--liggghts-model", "bagheri", "--n", "64",
                             "--end", "settled", "--liggghts-ranks", "2", "--t-max", "1e-3",
                             "--max-work", "1e12", "--out", str(out)], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while not any(tmp_path.glob(".run.tmp-*/liggghts/a_*.txt")):
        assert time.monotonic() < deadline and proc.poll() is None
        time.sleep(0.05)
    proc.kill()
    proc.wait()
    deadline = time.monotonic() + 10
    while _ours(str(tmp_path)) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert _ours(str(tmp_path)) == []
    scratch = f"/tmp/cascade-mpi-{proc.pid}-"
    probe.bagheri_probe(*setup_of(), [1e-7], binary)  # any LIGGGHTS run cleans up
    assert not [p for p in os.listdir("/tmp") if f"/tmp/{p}".startswith(scratch)]
