"""The sweep runner on a real Dask cluster: a scheduler and two workers on 127.0.0.1.

The processes are started the way docs/cluster.md tells a user to start them
(the `dask` command of python3-distributed, `--nthreads 1`, no PYTHONPATH: the
client makes its code importable on the workers); every wait is bounded and the
processes are killed (whole process groups) when a test ends, however it ends. As a second line of
defence the scheduler stops itself when idle and the workers when the
scheduler is gone (--idle-timeout, --death-timeout).

- a distributed sweep writes the same results as a local one (aggregate CSV
  and the data files' checksums), and both executors resume each other's runs;
- a run directory corrupted after the fact is redone by a distributed resume;
- a task that keeps raising is retried, then reported, without stopping the rest;
- a worker SIGKILLed in the middle of a task loses no finished run: its task is
  rescheduled on the other worker, the results are identical, the directories
  it was writing are never counted and the next sweep removes them;
- with allowed-failures = 0 the same kill gives its task up: reported as
  KilledWorker (runs it had finished count as done), and a local resume
  redoes exactly those runs.
"""
import dataclasses
import json
import os
import shutil
import signal
import subprocess
import threading
import time
from pathlib import Path

import pandas as pd
import pytest

from model import rundir
from sweeps import aggregate, executors, grids

ROOT = Path(__file__).resolve().parents[1]
PY = "/usr/bin/python3"
DASK = shutil.which("dask", path="/usr/bin:/usr/local/bin") or "/usr/bin/dask"
# provenance and timing, not results: they may differ between two sweeps of the same points
NOT_RESULTS = ("wall_time_s", "version")
START_TIMEOUT = 60

pytestmark = pytest.mark.skipif(not Path(DASK).exists(), reason="python3-distributed not installed")


class Cluster:
    """A dask scheduler and `workers` dask workers on 127.0.0.1, as subprocesses."""

    def __init__(self, tmp, workers=2, allowed_failures=3):
        self.tmp = Path(tmp)
        self.tmp.mkdir(parents=True, exist_ok=True)
        self.n = workers
        self.procs = {}  # name -> Popen; each is the leader of its own process group
        # bare workers as a cluster user starts them: no PYTHONPATH, another directory
        self.env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
        self.env["DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES"] = str(allowed_failures)
        self.address = None
        self.workers = {}  # worker name -> address

    def _spawn(self, name, args):
        log = open(self.tmp / f"{name}.log", "wb")
        self.procs[name] = subprocess.Popen([PY, DASK, *args], cwd=self.tmp, env=self.env,
                                            stdout=log, stderr=subprocess.STDOUT,
                                            start_new_session=True)
        log.close()

    def logs(self):
        return "\n".join(f"--- {name}.log\n" + (self.tmp / f"{name}.log").read_text()[-3000:]
                         for name in self.procs)

    def _check_alive(self):
        for name, p in self.procs.items():
            if p.poll() is not None:
                raise RuntimeError(f"{name} exited with {p.returncode}\n{self.logs()}")

    def start(self):
        sched_file = self.tmp / "scheduler.json"
        self._spawn("scheduler", ["scheduler", "--host", "127.0.0.1", "--port", "0",
                                  "--no-dashboard", "--dashboard-address", "127.0.0.1:0",
                                  "--scheduler-file", str(sched_file), "--idle-timeout", "180"])
        deadline = time.monotonic() + START_TIMEOUT
        while True:
            self._check_alive()
            try:
                self.address = json.loads(sched_file.read_text())["address"]
                break
            except (OSError, ValueError, KeyError):
                pass
            if time.monotonic() > deadline:
                raise RuntimeError(f"no scheduler file after {START_TIMEOUT} s\n{self.logs()}")
            time.sleep(0.1)
        for i in range(self.n):
            self._spawn(f"w{i}", ["worker", self.address, "--name", f"w{i}", "--nthreads", "1",
                                  "--host", "127.0.0.1", "--no-dashboard",
                                  "--dashboard-address", "127.0.0.1:0",
                                  "--local-directory", str(self.tmp / f"w{i}"),
                                  "--death-timeout", "30"])
        from distributed import Client
        with Client(self.address, timeout="30s", set_as_default=False) as client:
            while len(client.scheduler_info()["workers"]) < self.n:
                self._check_alive()
                if time.monotonic() > deadline:
                    raise RuntimeError(f"workers did not connect in {START_TIMEOUT} s\n"
                                       f"{self.logs()}")
                time.sleep(0.1)
            self.workers = {w["name"]: a for a, w in client.scheduler_info()["workers"].items()}
        return self

    def kill(self, name, sig=signal.SIGKILL):
        """Kill a process and its children (a worker's nanny and worker process)."""
        p = self.procs[name]
        try:
            os.killpg(p.pid, sig)
        except ProcessLookupError:
            pass
        p.wait(timeout=15)

    def stop(self):
        for name, p in reversed(list(self.procs.items())):
            if p.poll() is None:
                try:
                    os.killpg(p.pid, signal.SIGTERM)
                    p.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    os.killpg(p.pid, signal.SIGKILL)
                    p.wait(timeout=10)
                except ProcessLookupError:
                    pass
            try:  # anything left in the group (e.g. a worker whose nanny died first)
                os.killpg(p.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass

    def __enter__(self):
        try:
            return self.start()
        except BaseException:
            self.stop()
            raise

    def __exit__(self, *exc):
        self.stop()
        return False


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    with Cluster(tmp_path_factory.mktemp("dask-cluster")) as c:
        yield c


def results_table(csv_path):
    """The aggregate CSV as text cells, without the columns that are not results."""
    df = pd.read_csv(csv_path, dtype=str, keep_default_na=False)
    assert len(df), f"{csv_path} is empty"
    return df.drop(columns=[c for c in NOT_RESULTS if c in df])


def data_checksums(sweep_dir):
    """{run name: the SHA-256 of its data files}, from every complete run directory."""
    return {d.name: rundir.check_complete(d)["files"]
            for d in sorted(Path(sweep_dir).iterdir()) if not d.name.startswith(".")}


def sweep_on(name, root, axes, executor, scheduler=None):
    points = grids.build_points(name, "fast", axes, {}, root=root)
    rep = executors.run_sweep(name, points, executor=executor, scheduler=scheduler, progress=False,
                          root=root)
    return points, rep


def assert_same_results(name, root_a, root_b, tmp):
    df_a = aggregate.rebuild(name, root=root_a, results=tmp / "results-a")
    df_b = aggregate.rebuild(name, root=root_b, results=tmp / "results-b")
    assert len(df_a) == len(df_b)
    a = results_table(tmp / "results-a" / f"{name}.csv")
    b = results_table(tmp / "results-b" / f"{name}.csv")
    assert list(a.columns) == list(b.columns)
    pd.testing.assert_frame_equal(a, b)
    assert data_checksums(Path(root_a) / name) == data_checksums(Path(root_b) / name)


EQ_AXES = {"alpha": ["1.05", "1.1", "1.2", "1.3", "1.5", "2", "3", "4"], "n": ["16", "32"]}


def test_dask_sweep_matches_local_and_resumes(cluster, tmp_path):
    name = "eq"
    points, local = sweep_on(name, tmp_path / "local", EQ_AXES, "local")
    assert local["done"] == 16 and not local["failed"]

    _, rep = sweep_on(name, tmp_path / "dask", EQ_AXES, "dask", cluster.address)
    line = executors.report_line(rep)
    print(line)
    assert rep["done"] == 16 and rep["skipped"] == 0 and not rep["failed"], line
    # what ran where: both workers got runs, and the summary says how many each
    assert sum(rep["placement"].values()) == 16
    assert set(rep["placement"]) == set(cluster.workers.values()), line
    for addr, count in rep["placement"].items():
        assert f"{addr} on " in line and f": {count} run" in line
    assert f"dask {cluster.address}, 2 workers" in line and not rep["lost_workers"]
    assert_same_results(name, tmp_path / "local", tmp_path / "dask", tmp_path)

    # interchangeable: each executor sees the other's runs as complete
    for root, executor in ((tmp_path / "dask", "local"), (tmp_path / "local", "dask")):
        _, again = sweep_on(name, root, EQ_AXES, executor, cluster.address)
        assert (again["skipped"], again["done"], again["failed"]) == (16, 0, []), executor

    # a run directory damaged after the fact is not complete: a distributed resume redoes it
    damaged = tmp_path / "dask" / name / Path(points[3].out).name
    (damaged / "events.csv").write_text("step\n")
    _, redo = sweep_on(name, tmp_path / "dask", EQ_AXES, "dask", cluster.address)
    assert (redo["skipped"], redo["done"], redo["failed"]) == (15, 1, []), executors.report_line(redo)
    assert_same_results(name, tmp_path / "local", tmp_path / "dask", tmp_path)


def test_failing_task_is_retried_then_reported(cluster, tmp_path):
    good = grids.build_points("fail", "fast", {"alpha": ["1.5", "2"], "n": ["16"]}, {},
                              root=tmp_path)
    blocker = tmp_path / "a-file"
    blocker.write_text("not a directory\n")
    bad = dataclasses.replace(good[1], output=dataclasses.replace(
        good[1].output, out=str(blocker / Path(good[1].out).name)))
    rep = executors.run_sweep("fail", [good[0], bad], executor="dask", scheduler=cluster.address,
                          progress=False, root=tmp_path)
    line = executors.report_line(rep)
    assert rep["done"] == 1 and len(rep["failed"]) == 1, line
    reason = rep["failed"][0]["reason"]
    assert f"tried {executors.DASK_RETRIES + 1} times" in reason and "Error" in reason, reason
    assert f"failed: {Path(bad.out).name}: " in line
    assert rundir.is_complete(good[0].out) and sum(rep["placement"].values()) == 1


KILL_AXES = {"alpha": ["1.05", "1.1", "1.2", "1.3", "1.5", "1.75", "2", "2.5", "3", "3.5",
                       "4", "4.5"], "n": ["128"]}


class Killer(threading.Thread):
    """Watches the sweep directory; SIGKILLs the worker that is writing a run as soon
    as at least one run is complete and not all are; remembers what it was writing."""

    def __init__(self, cluster, sweep_dir, total, timeout=60):
        super().__init__(daemon=True)
        self.cluster, self.dir, self.total, self.timeout = cluster, Path(sweep_dir), total, timeout
        self.victim = None        # worker name
        self.writing = []         # its temporary run directories at the time of the kill
        self.complete_at_kill = None
        self.stop = threading.Event()

    def _scan(self):
        done, writing = 0, {}
        for entry in self.dir.iterdir() if self.dir.is_dir() else []:
            parsed = rundir.parse_temp_name(entry.name)
            if parsed and parsed[0] == "tmp":
                try:
                    writing.setdefault(os.getpgid(parsed[2]), []).append(entry)
                except ProcessLookupError:
                    pass
            elif not entry.name.startswith("."):
                done += 1
        return done, writing

    def run(self):
        groups = {p.pid: name for name, p in self.cluster.procs.items() if name != "scheduler"}
        deadline = time.monotonic() + self.timeout
        while not self.stop.is_set() and time.monotonic() < deadline:
            done, writing = self._scan()
            if done >= self.total:
                return  # too late: the sweep finished without us
            busy = [g for g in writing if g in groups]
            if done >= 1 and busy:
                self.victim, self.complete_at_kill = groups[busy[0]], done
                self.cluster.kill(self.victim)
                self.writing = writing[busy[0]]
                return
            time.sleep(0.005)


@pytest.fixture(scope="module")
def kill_reference(tmp_path_factory):
    """The KILL_AXES sweep run by the local executor: the results to reproduce."""
    root = tmp_path_factory.mktemp("kill-local")
    points, rep = sweep_on("kill", root, KILL_AXES, "local")
    assert rep["done"] == len(points) == 12 and not rep["failed"], executors.report_line(rep)
    return root


def sweep_killing_a_worker(cluster, root, name="kill"):
    """Run the KILL_AXES sweep on `cluster`, SIGKILLing a worker mid-task."""
    killer = Killer(cluster, Path(root) / name, 12)
    killer.start()
    try:
        points, rep = sweep_on(name, root, KILL_AXES, "dask", cluster.address)
    finally:
        killer.stop.set()
        killer.join(timeout=20)
    line = executors.report_line(rep)
    print(line)
    assert killer.victim, f"no worker was killed mid-task: {line}\n{cluster.logs()}"
    assert 1 <= killer.complete_at_kill < len(points)
    victim = cluster.workers[killer.victim]
    assert rep["lost_workers"] == [victim], line
    assert f"1 lost during the sweep ({victim}" in line
    assert killer.writing, "the killed worker had no run directory in progress"
    # a later writer in the same directory may already have removed them (RunWriter
    # cleans dead writers' leftovers); the next sweep removes the rest
    left = [d for d in killer.writing if d.exists()]
    # what the dead worker was writing never got its final name (even if it was killed
    # between writing summary.json and the rename), so no sweep or aggregate counts it
    pid = {rundir.parse_temp_name(d.name)[2] for d in killer.writing}
    assert len(pid) == 1 and all(d.name.startswith(".") for d in left)
    return points, rep, victim, left


def test_worker_killed_mid_sweep_loses_nothing(tmp_path, kill_reference):
    name, root = "kill", tmp_path / "dask"
    with Cluster(tmp_path / "cluster") as cluster:
        points, rep, victim, left = sweep_killing_a_worker(cluster, root)
        survivor = next(a for a in cluster.workers.values() if a != victim)
        line = executors.report_line(rep)
        # its task was rescheduled: the sweep completed on the surviving worker
        assert rep["done"] == len(points) and not rep["failed"], f"{line}\n{cluster.logs()}"
        assert rep["placement"][survivor] >= 1 and sum(rep["placement"].values()) == len(points)
        assert set(rep["placement"]) <= {victim, survivor}

    # identical results to the local sweep; the dead worker's directories are not counted
    assert_same_results(name, kill_reference, root, tmp_path)
    # ... and the next sweep removes them (nothing left to run: it needs no cluster at all)
    _, again = sweep_on(name, root, KILL_AXES, "dask", "tcp://127.0.0.1:9")
    assert (again["skipped"], again["done"], again["cleaned"]) == (len(points), 0, len(left))
    assert not [d for d in (root / name).iterdir() if d.name.startswith(".")]


def test_task_whose_workers_die_is_reported_and_resumed(tmp_path, kill_reference):
    """allowed-failures = 0: a task is given up the first time its worker dies."""
    name, root = "kill", tmp_path / "dask"
    with Cluster(tmp_path / "cluster", allowed_failures=0) as cluster:
        points, rep, victim, left = sweep_killing_a_worker(cluster, root)
    line = executors.report_line(rep)
    # a run of the task that its worker finished before dying counts as done, not failed
    assert rep["failed"] and rep["done"] + len(rep["failed"]) == len(points), line
    complete = [p for p in points if rundir.is_complete(p.out)]
    assert len(complete) == rep["done"], line
    for r in rep["failed"]:
        assert r["reason"].startswith("KilledWorker: the workers running it died 1 times"), line
        assert victim in r["reason"] and f"failed: {Path(r['out']).name}: KilledWorker" in line
    # the local executor resumes the distributed sweep: only the given-up runs are redone
    _, again = sweep_on(name, root, KILL_AXES, "local")
    assert (again["skipped"], again["done"], again["cleaned"]) == (
        rep["done"], len(rep["failed"]), len(left)), executors.report_line(again)
    assert_same_results(name, kill_reference, root, tmp_path)
