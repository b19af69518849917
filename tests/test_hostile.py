"""Hostile input through the real command lines: the guarantees of README "Errors and guarantees".

Every case runs a command as a user would (subprocess, its own working
directory holding a canary file) and checks: the exit status, one line
`error: <option>: ...` (never a traceback), and that nothing was written or
removed outside the run directory.
"""
import json
import os
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from model import rundir
from conftest import PY, ROOT

FAST = [PY, str(ROOT / "fast_engine" / "fast_chain.py")]
YADE = ["yade", "-n", "-x", str(ROOT / "yade-scripts" / "chain.py")]
ENGINES = {"fast": FAST, "yade": YADE}
SWEEP = [PY, str(ROOT / "sweeps" / "sweep.py")]
EXTRACT = [PY, str(ROOT / "postprocess" / "extract.py")]


def snapshot_tree(path):
    """{relative path: bytes or None for a directory} of everything below `path`."""
    out = {}
    for p in sorted(Path(path).rglob("*")):
        out[str(p.relative_to(path))] = None if p.is_dir() else p.read_bytes()
    return out


@pytest.fixture
def home(tmp_path):
    """A working directory with a canary file and a canary directory."""
    (tmp_path / "canary.txt").write_text("keep me\n")
    (tmp_path / "keep").mkdir()
    (tmp_path / "keep" / "data.txt").write_text("mine\n")
    return tmp_path


def run(cmd, cwd, timeout=300, env=None, **kw):
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, **(env or {})}, stdin=subprocess.DEVNULL, **kw)


def error_line(proc, engine):
    """The one error line; for the fast engine and the tools it is all of stderr."""
    assert "Traceback" not in proc.stderr, proc.stderr[-3000:]
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    if engine != "yade":  # YADE prints its banner on stderr first
        assert all(ln.startswith("warning: ") for ln in lines[:-1]), proc.stderr
    assert lines and lines[-1].startswith("error: "), proc.stderr[-2000:]
    return lines[-1]


BAD_OPTIONS = [
    (["--alpha", "1e8"], "--alpha"),
    (["--alpha", "1e300"], "--alpha"),
    (["--alpha", "1e6"], "--alpha"),
    (["--alpha", "inf"], "--alpha"),
    (["--theta-deg", "89.9"], "--theta-deg"),
    (["--theta-deg", "89.9", "--allow-extrapolation"], "--theta-deg"),
    (["--young", "1e-300"], "--young"),
    (["--radius", "1e3", "--allow-extrapolation"], "--radius"),
    (["--radius", "5.6e102"], "--volume"),  # R^3 overflows: V/R^3 = 0, outside the fit
    (["--radius", "5.6e102", "--allow-extrapolation"], "--radius"),
    (["--density", "1e-300"], "--density"),
    (["--noise", "1"], "--noise"),
    (["--volume", "1e-3", "--allow-extrapolation"], "--volume"),
    (["--snapshot-every", "1" + "0" * 22], "--snapshot-every"),
    (["--vtk-every", "1" + "0" * 22], "--vtk-every"),
    (["--seed", str(2 ** 64)], "--seed"),
    (["--dt", "1e-16"], "--t-max"),
    (["--n", "1048576"], "--t-max"),
    (["--max-work", "0"], "--max-work"),
    (["--max-work", "nan"], "--max-work"),
]


@pytest.mark.parametrize("engine", ["fast", "yade"])
@pytest.mark.parametrize("args,option", BAD_OPTIONS, ids=[" ".join(a) for a, _ in BAD_OPTIONS])
def test_bad_option_one_line_nothing_written(engine, args, option, home):
    before = snapshot_tree(home)
    proc = run(ENGINES[engine] + ["--n", "8", *args, "--out", str(home / "out" / "run")], home)
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert error_line(proc, engine).startswith(f"error: {option}: ")
    assert snapshot_tree(home) == before


def _out_cases(home):
    (home / "file.txt").write_text("x")
    (home / "link").symlink_to(home / "keep")
    return {".": ".", "..": "..", "/": "/", "repo": str(ROOT), "repo-model": str(ROOT / "model"),
            "other-content": str(home / "keep"), "file": str(home / "file.txt"),
            "symlink": str(home / "link"), "home-parent": str(Path.home().parent)}


@pytest.mark.parametrize("engine", ["fast", "yade"])
@pytest.mark.parametrize("case", [".", "..", "/", "repo", "repo-model", "other-content", "file",
                                  "symlink", "home-parent"])
def test_out_never_replaces_what_is_not_a_run(engine, case, home):
    out = _out_cases(home)[case]
    before = snapshot_tree(home)
    repo_before = sorted(p.name for p in ROOT.iterdir())
    proc = run(ENGINES[engine] + ["--n", "8", "--out", out], home)
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert error_line(proc, engine).startswith("error: --out: ")
    assert snapshot_tree(home) == before
    assert sorted(p.name for p in ROOT.iterdir()) == repo_before


def test_out_replaces_an_empty_directory_or_a_run(home):
    (home / "empty").mkdir()
    for target in ("empty", "new/deeper/run", "empty"):  # the last: a run replaced by a run
        proc = run(FAST + ["--n", "8", "--out", target], home)
        assert proc.returncode == 0, proc.stderr
        assert rundir.is_complete(home / target)
    assert (home / "canary.txt").read_text() == "keep me\n"
    assert not [p for p in home.iterdir() if p.name.startswith(".")]


def test_two_writers_one_out(home):
    """Two runs racing for one --out: each exits 0 or with one line, the result is one whole run."""
    procs = [subprocess.Popen(FAST + ["--n", "40", "--alpha", a, "--out", "race"], cwd=home,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for a in ("1.5", "2")]
    results = [(p.wait(timeout=300), p.stderr.read()) for p in procs]
    assert any(rc == 0 for rc, _ in results), results
    for rc, err in results:
        assert rc == 0 or (rc == 1 and len(err.strip().splitlines()) == 1), (rc, err)
    summary = rundir.check_complete(home / "race")
    assert summary["alpha_requested"] in (1.5, 2.0)
    assert not [p for p in home.iterdir() if p.name.startswith(".")]


def test_deleted_working_directory(tmp_path):
    gone = tmp_path / "gone"
    gone.mkdir()
    sh = f"cd {gone} && rmdir {gone} && exec {' '.join(FAST)} --n 8"
    res = subprocess.run(["bash", "-c", sh], capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and res.stderr.startswith("error: working directory: "), res.stderr


def test_batch_table_not_utf8(home):
    table = home / "t.table"
    table.write_bytes(b"n alpha\n16 1.\xff5\n")
    before = snapshot_tree(home)
    proc = run(FAST + ["--out", "x"], home, env={"YADE_BATCH": f"{table}:2"})
    assert proc.returncode == 2 and error_line(proc, "fast").startswith("error: table: ")
    assert snapshot_tree(home) == before


# --- damaged data ---------------------------------------------------------------------------

@pytest.fixture(scope="module")
def good_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("good")
    proc = run(FAST + ["--n", "12", "--alpha", "1.5", "--out", "run"], d)
    assert proc.returncode == 0, proc.stderr
    return d / "run"


def _damaged(good_run, tmp_path, how):
    d = tmp_path / "run"
    shutil.copytree(good_run, d)
    how(d)
    return d


DAMAGE = {
    "events-header-only": lambda d: (d / "events.csv").write_text(
        (d / "events.csv").read_text().splitlines()[0] + "\n"),
    "events-truncated": lambda d: (d / "events.csv").write_bytes(
        (d / "events.csv").read_bytes()[:200]),
    "snapshots-truncated": lambda d: (d / "snapshots.npy").write_bytes(
        (d / "snapshots.npy").read_bytes()[:300]),
    "summary-not-json": lambda d: (d / "summary.json").write_text("{not json"),
    "summary-not-utf8": lambda d: (d / "summary.json").write_bytes(b"\xff\xfe"),
    "summary-tampered": lambda d: (d / "summary.json").write_text(json.dumps(dict(
        json.loads((d / "summary.json").read_text()), n_broken=999))),
    "final-missing": lambda d: (d / "final.csv").unlink(),
}


@pytest.mark.parametrize("damage", sorted(DAMAGE))
def test_extract_refuses_damaged_run(good_run, tmp_path, damage):
    d = _damaged(good_run, tmp_path, DAMAGE[damage])
    assert not rundir.is_complete(d)
    proc = run(EXTRACT + [str(d)], tmp_path)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert error_line(proc, "extract").startswith("error: RUN_DIR: ")


def test_extract_good_run_and_bad_csv(good_run, tmp_path):
    proc = run(EXTRACT + [str(good_run)], tmp_path)
    assert proc.returncode == 0 and len(json.loads(proc.stdout)["fragment_lengths"]) >= 1
    (tmp_path / "adir").mkdir()
    for csv in ("adir", "/proc/none/x.csv"):
        proc = run(EXTRACT + [str(good_run), "--csv", csv], tmp_path)
        assert proc.returncode == 2 and error_line(proc, "extract").startswith("error: --csv: ")


def test_tampered_summary_is_redone_by_a_sweep(tmp_path):
    args = SWEEP + ["run", "tamper", "--alphas", "1.5 2", "--ns", "10", "--root", "runs",
                    "--results", "res", "--no-progress"]
    assert run(args, tmp_path).returncode == 0
    victim = sorted((tmp_path / "runs" / "tamper").glob("fast-*"))[0]
    s = json.loads((victim / "summary.json").read_text())
    s["n_broken"] = 999
    (victim / "summary.json").write_text(json.dumps(s))
    proc = run(args, tmp_path)
    assert proc.returncode == 0 and "1 run, 1 skipped" in proc.stdout, proc.stdout
    import pandas as pd
    assert 999 not in pd.read_csv(tmp_path / "res" / "tamper.csv")["n_broken"].tolist()
    assert rundir.is_complete(victim)


# --- sweeps and committed tables ------------------------------------------------------------

SWEEP_BAD = [
    (["run", "paper", "--alphas", "1.5", "--ns", "8"], "sweep name"),
    (["run", "crosscheck", "--alphas", "1.5", "--ns", "8"], "sweep name"),
    (["table", "convergence", "--alphas", "1.5", "--ns", "8"], "sweep name"),
    (["aggregate"], "sweep name"),
    (["aggregate", "crosscheck"], "sweep name"),
    (["run", "..", "--ns", "8"], "sweep name"),
    (["run", "a/b", "--ns", "8"], "sweep name"),
    (["run", ".hidden", "--ns", "8"], "sweep name"),
    (["run", "x", "--alphas", "1.1:inf:0.1"], "--alphas"),
    (["run", "x", "--alphas", "1.1:1.5:1e-9"], "--alphas"),
    (["run", "x", "--alphas", "1.1:nan:0.1"], "--alphas"),
    (["run", "x", "--ns", "8", "--jobs", "0"], "--jobs"),
    (["run", "x", "--ns", "8", "--jobs", "many"], "--jobs"),
    (["run", "x", "--ns", "8", "--alphas", "1.5", "--results", "/proc/none"], "--results"),
    (["table", "x", "--ns", "8", "--alphas", "1.5", "--table", "/proc/none/t"], "--table"),
    (["run", "x", "--ns", "8", "--alphas", "1.5", "--noise", "1"], "--noise"),
    (["run", "x", "--executor", "dask", "--ns", "8", "--alphas", "1.5"], "--scheduler"),
]


@pytest.mark.parametrize("args,option", SWEEP_BAD, ids=[" ".join(a) for a, _ in SWEEP_BAD])
def test_sweep_bad_input(args, option, home):
    before = snapshot_tree(home)
    committed = {p.name: p.read_bytes() for p in (ROOT / "results").glob("*.csv")}
    proc = run(SWEEP + args + ["--root", "runs", "--no-progress"], home,
               env={"DASK_SCHEDULER": ""})
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert error_line(proc, "sweep").startswith(f"error: {option}: ")
    assert snapshot_tree(home) == before
    assert {p.name: p.read_bytes() for p in (ROOT / "results").glob("*.csv")} == committed


def test_unnamed_sweep_gets_its_own_table_and_duplicates_merge(home):
    proc = run(SWEEP + ["run", "--alphas", "1.5 1.50", "--ns", "8 08", "--root", "runs",
                        "--results", "res", "--no-progress"], home)
    assert proc.returncode == 0, proc.stderr
    (table,) = (home / "res").glob("sweep-*.csv")
    assert "1 points: 1 run" in proc.stdout
    name = table.stem
    again = run(SWEEP + ["aggregate", name, "--root", "runs", "--results", "res"], home)
    assert again.returncode == 0 and "1 runs" in again.stdout


# --- signals, orphans, a full disk ----------------------------------------------------------

@pytest.mark.parametrize("engine,sig", [("fast", signal.SIGTERM), ("fast", signal.SIGHUP),
                                        ("yade", signal.SIGTERM), ("fast", signal.SIGINT)])
def test_signal_aborts_and_leaves_nothing(engine, sig, home):
    n = "3000" if engine == "fast" else "400"
    proc = subprocess.Popen(ENGINES[engine] + ["--n", n, "--alpha", "2", "--snapshot-every",
                                               "10", "--out", "run"], cwd=home,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not [p for p in home.iterdir() if p.name.startswith(".run.tmp")]:
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.1)
    time.sleep(1.0)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + sig, err[-2000:]
    assert "interrupted" in err and "Traceback" not in err
    assert sorted(p.name for p in home.iterdir()) == ["canary.txt", "keep"]


def test_pool_workers_die_with_the_sweep(home):
    proc = subprocess.Popen(SWEEP + ["run", "orphans", "--alphas", "1.5 2 2.5 3", "--ns", "1500",
                                     "--jobs", "2", "--root", "runs", "--results", "res",
                                     "--no-progress"], cwd=home, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    children, deadline = [], time.monotonic() + 120
    while len(children) < 2 and time.monotonic() < deadline:
        time.sleep(0.2)
        children = Path(f"/proc/{proc.pid}/task/{proc.pid}/children").read_text().split()
    assert len(children) >= 2, "the pool did not start"
    time.sleep(2.0)
    proc.kill()
    proc.wait()
    deadline = time.monotonic() + 60
    alive = children
    while alive and time.monotonic() < deadline:
        alive = [c for c in children if rundir.pid_alive(int(c))]
        time.sleep(0.2)
    assert not alive, f"orphans left: {alive}"


def _mount_tmpfs(path, size="200k"):
    path.mkdir()
    if os.geteuid() != 0 or not shutil.which("mount"):
        pytest.skip("mounting a small tmpfs needs root")
    res = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)],
                         capture_output=True, text=True)
    if res.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {res.stderr.strip()}")


@pytest.mark.parametrize("engine", ["fast", "yade"])
def test_full_disk_one_line_and_no_leftovers(engine, tmp_path):
    disk = tmp_path / "disk"
    _mount_tmpfs(disk)
    try:
        proc = run(ENGINES[engine] + ["--n", "64", "--alpha", "2", "--snapshot-every", "1",
                                      "--out", str(disk / "run")], tmp_path)
        assert proc.returncode == 1, proc.stdout[-1000:] + proc.stderr[-2000:]
        assert error_line(proc, engine).startswith("error: --out: cannot write ")
        assert list(disk.iterdir()) == []
    finally:
        subprocess.run(["umount", "-l", str(disk)], capture_output=True)


# --- the whole option space -----------------------------------------------------------------

OPTION_VALUES = {
    "--n": st.one_of(st.integers(-3, 40).map(str), st.sampled_from(["1e3", "abc", "", "9" * 30])),
    "--alpha": st.one_of(st.floats(0.5, 20).map(repr), st.sampled_from(["nan", "-inf", "1",
                                                                        "1e300", "0x10"])),
    "--radius": st.sampled_from(["1e-6", "2e-6", "5e-7", "0", "-1e-6", "1e3", "nan"]),
    "--density": st.sampled_from(["1050", "2500", "1e-300", "1e300", "0"]),
    "--young": st.sampled_from(["3.2e9", "1e7", "1e-300", "inf"]),
    "--poisson": st.sampled_from(["0.3", "0.49", "-0.99", "0.5", "-1"]),
    "--theta-deg": st.one_of(st.floats(-10, 100).map(repr), st.just("nan")),
    "--gamma": st.sampled_from(["0.0728", "0.02", "0", "-1"]),
    "--volume": st.sampled_from(["1e-19", "1e-20", "1e-18", "1e-25", "1e-3", "0"]),
    "--dissipation": st.sampled_from(["2.53e-9", "0", "1e-6", "-1"]),
    "--capillary": st.sampled_from(["bagheri", "willett-numeric", "willett-analytic",
                                    "rabinovich", "magic"]),
    "--rupture": st.sampled_from(["willett", "lian", "bogus"]),
    "--front-eps": st.sampled_from(["1e-16", "1e-2,1e-8", "0", "2", ""]),
    "--front-criterion": st.sampled_from(["two-sided", "paper-literal", "x"]),
    "--dt": st.sampled_from(["auto", "1e-10", "1e-8", "1e-14", "0", "-1"]),
    "--t-max": st.sampled_from(["2e-4", "1e-7", "1e-6", "0", "inf"]),
    "--noise": st.sampled_from(["0", "1e-15", "1e-9", "1", "-1"]),
    "--seed": st.sampled_from(["0", "7", "-1", "x"]),
    "--snapshot-every": st.sampled_from(["1", "200", "0", "1" + "0" * 22]),
    "--allow-extrapolation": st.just(None),
    "--reform-bridges": st.just(None),
    "--naive-spacing": st.just(None),
}


def _argv(choice):
    argv = []
    for k, v in choice.items():
        argv += [k] if v is None else [k, v]
    return argv


def _property(engine, choice, tmp, max_work):
    home = Path(tmp)
    (home / "canary.txt").write_text("keep")
    proc = run(ENGINES[engine] + _argv(choice) + ["--max-work", str(max_work), "--out", "run"],
               home, timeout=600)
    names = sorted(p.name for p in home.iterdir())
    if proc.returncode == 0:
        assert names == ["canary.txt", "run"], (names, proc.stderr[-2000:])
        rundir.check_complete(home / "run")
    else:
        assert proc.returncode in (2, 3), (proc.returncode, proc.stderr[-3000:])
        error_line(proc, engine)
        assert names == ["canary.txt"], names
    shutil.rmtree(home)


@settings(max_examples=30, deadline=None, suppress_health_check=list(HealthCheck))
@given(choice=st.fixed_dictionaries({}, optional=OPTION_VALUES))
def test_fast_option_space(choice, tmp_path_factory):
    _property("fast", choice, tmp_path_factory.mktemp("prop"), 2e7)


@settings(max_examples=8, deadline=None, suppress_health_check=list(HealthCheck))
@given(choice=st.fixed_dictionaries({}, optional=OPTION_VALUES))
def test_yade_option_space(choice, tmp_path_factory):
    _property("yade", choice, tmp_path_factory.mktemp("prop"), 3e5)
