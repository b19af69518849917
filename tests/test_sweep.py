"""Sweeps: resume after kill -9 of make -j2, order-independent aggregates, corruption, tables."""
import os
import random
import signal
import subprocess
import time

import pandas as pd

from sweeps import grids
from model import rundir
from sweeps import aggregate, executors
from conftest import PY, ROOT, run_cmd

VOLATILE = ["wall_time_s"]  # legitimately differs between two runs of the same inputs


def _table(path):
    return pd.read_csv(path).drop(columns=VOLATILE)


def _make_sweep(name, root, results, alphas, ns, jobs=2):
    env = {"SWEEP_ROOT": str(root), "SWEEP_RESULTS": str(results)}
    return ["make", "-s", f"-j{jobs}", "sweep", f"SWEEP={name}", f"ALPHAS={alphas}",
            f"NS={ns}", "ARGS=--no-progress"], env


def test_expand_grid():
    assert grids.expand("1.01:1.05:0.02 2, 3 2") == ["1.01", "1.03", "1.05", "2", "3"]
    assert len(grids.expand(grids.PAPER_ALPHAS)) == 60
    assert grids.points({"a": [1, 2], "b": [3]}, {"c": 0}) == [{"c": 0, "a": 1, "b": 3},
                                                               {"c": 0, "a": 2, "b": 3}]


def test_make_j2_sweep_killed_then_resumed(tmp_path):
    """kill -9 a `make -j2 sweep` midway (twice), rerun: the same rows as an uninterrupted
    sweep, nothing duplicated, no half-written run taken as finished."""
    alphas, ns = "1.05 1.2 1.5 2 2.5 3", "64 128 256"
    cmd, env = _make_sweep("kill", tmp_path / "runs", tmp_path / "res", alphas, ns)
    full_env = {**os.environ, **env}
    rng = random.Random(1)
    for _ in range(2):
        proc = subprocess.Popen(cmd, cwd=ROOT, env=full_env, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL, start_new_session=True)
        time.sleep(rng.uniform(2.0, 5.0))
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
        killed = tmp_path / "runs" / "kill"
        for d in (killed.iterdir() if killed.exists() else ()):  # on a busy machine the
            if not d.name.startswith("."):                         # kill may come first
                assert rundir.is_complete(d), d  # a final name is always a whole run
    proc = run_cmd(cmd, env=env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "sweep kill: 18 points:" in proc.stdout and "0 failed" in proc.stdout
    assert not [d for d in (tmp_path / "runs" / "kill").iterdir() if d.name.startswith(".")]
    clean_cmd, clean_env = _make_sweep("kill", tmp_path / "clean", tmp_path / "cres", alphas, ns)
    assert run_cmd(clean_cmd, env=clean_env).returncode == 0
    resumed, clean = _table(tmp_path / "res" / "kill.csv"), _table(tmp_path / "cres" / "kill.csv")
    assert len(resumed) == 18 and not resumed.run.duplicated().any()
    pd.testing.assert_frame_equal(resumed, clean)


def test_aggregate_independent_of_finishing_order(tmp_path):
    axes = {"alpha": ["1.1", "1.6", "2.4"], "n": ["12", "20"]}
    forward = grids.build_points("order", "fast", axes, {}, root=tmp_path / "a")
    backward = grids.build_points("order", "fast", axes, {}, root=tmp_path / "b")[::-1]
    executors.run_sweep("order", forward, jobs=2, progress=False, root=tmp_path / "a")
    for p in backward:  # one at a time, the other way round
        executors.run_sweep("order", [p], jobs=1, progress=False, root=tmp_path / "b")
    a = aggregate.rebuild("order", root=tmp_path / "a", results=tmp_path / "ra")
    b = aggregate.rebuild("order", root=tmp_path / "b", results=tmp_path / "rb")
    pd.testing.assert_frame_equal(a.drop(columns=VOLATILE), b.drop(columns=VOLATILE))
    assert a.run.tolist() == sorted(a.run.tolist(), key=lambda r: (int(r.split("-")[1][1:]),
                                                                  float(r.split("-")[2][1:])))


def test_corrupted_run_is_redone_never_aggregated(tmp_path):
    pts = grids.build_points("corrupt", "fast", {"alpha": ["1.5", "2"], "n": ["10"]}, {},
                             root=tmp_path)
    executors.run_sweep("corrupt", pts, progress=False, root=tmp_path)
    victim = pts[0].out
    with open(f"{victim}/events.csv", "a") as f:
        f.write("garbage\n")
    assert len(aggregate.rebuild("corrupt", root=tmp_path, results=tmp_path)) == 1
    rep = executors.run_sweep("corrupt", pts, progress=False, root=tmp_path)
    assert (rep["done"], rep["skipped"]) == (1, 1)
    assert len(aggregate.rebuild("corrupt", root=tmp_path, results=tmp_path)) == 2


def test_cli_summary_line_and_rerun(tmp_path):
    args = [PY, str(ROOT / "sweeps" / "sweep.py"), "run", "cli", "--alphas", "1.3 2",
            "--ns", "10", "--root", str(tmp_path), "--results", str(tmp_path), "--theta-deg", "20"]
    first = run_cmd(args)
    assert first.returncode == 0, first.stderr
    assert "sweep cli: 2 points: 2 run, 0 skipped (complete), 0 failed" in first.stdout
    second = run_cmd(args + ["--no-progress"])
    assert "2 points: 0 run, 2 skipped (complete)" in second.stdout
    df = pd.read_csv(tmp_path / "cli.csv")
    assert (df.theta_deg == 20).all() and len(df) == 2


def test_yade_batch_table_from_grid(tmp_path):
    """The same grid as a yade-batch table; yade-batch runs it into the sweep layout."""
    table = tmp_path / "grid.table"
    proc = run_cmd([PY, str(ROOT / "sweeps" / "sweep.py"), "table", "tb", "--engine", "yade",
                    "--alphas", "2 3", "--ns", "5", "--root", str(tmp_path), "--table", str(table)])
    assert proc.returncode == 0, proc.stderr
    batch = run_cmd(["yade-batch", "--job-threads=1", "-j", "2", "--log", f"{tmp_path}/@.log",
                     str(table), str(ROOT / "yade-scripts" / "chain.py")], timeout=300, cwd=tmp_path)
    assert batch.returncode == 0, batch.stdout[-2000:]
    pts = grids.build_points("tb", "yade", {"alpha": ["2", "3"], "n": ["5"]}, {}, root=tmp_path)
    assert all(rundir.is_complete(p.out) for p in pts)  # exactly the sweep's run directories
    rep = executors.run_sweep("tb", pts, progress=False, root=tmp_path)
    assert rep["skipped"] == 2 and rep["done"] == 0


def test_batch_table_defaults_to_yade_and_makes_its_log_folder(tmp_path):
    """`make batch-table` prints a yade-batch command that can run: rows of the yade
    engine (the script it names), a log folder that exists; engines no table can run
    are refused."""
    import shlex
    proc = run_cmd([PY, str(ROOT / "sweeps" / "sweep.py"), "table", "tbl", "--alphas", "2",
                    "--ns", "5", "--root", str(tmp_path / "runs"), "--results",
                    str(tmp_path / "results")])
    assert proc.returncode == 0, proc.stderr
    command = shlex.split(proc.stdout.splitlines()[-1])
    assert command[0] == "yade-batch" and command[-1] == str(ROOT / "yade-scripts" / "chain.py")
    from pathlib import Path
    assert Path(command[command.index("--log") + 1]).parent.is_dir()
    rows = (tmp_path / "results" / "tbl.table").read_text().splitlines()[1:]
    assert len(rows) == 1 and rows[0].startswith("yade-n5-a2-")
    for engine in ("fast", "yade-mindlin", "liggghts"):
        bad = run_cmd([PY, str(ROOT / "sweeps" / "sweep.py"), "table", "t2", "--engine", engine,
                       "--alphas", "2", "--ns", "5", "--root", str(tmp_path / "r2")])
        assert bad.returncode == 2 and bad.stderr.startswith("error: --engine:"), bad.stderr
        assert "valid: yade, yade-native" in bad.stderr
