"""The run directory: its schema, how it is written, how it is read back.

A run directory holds

    summary.json       parameters, outcome, provenance (SUMMARY_SCHEMA_VERSION)
    events.csv         EVENT_COLUMNS, one row per event, in time order
    final.csv          FINAL_COLUMNS, one row per sphere at the end
    snapshots.csv.gz   SNAPSHOT_COLUMNS, every sphere every --snapshot-every steps
    vtk/               optional, ParaView files

It is written into a hidden temporary directory next to its final place and
renamed into place only when complete (files fsync'ed first), so a directory
with the final name is always whole. summary.json lists the SHA-256 of the
other files; `check_complete` verifies them, so truncation or corruption is
detected. Sphere and bridge indices are 1-based as in the paper: bridge i
joins spheres i and i+1.
"""
import gzip
import hashlib
import io
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import uuid
from pathlib import Path

import numpy as np

SUMMARY_SCHEMA_VERSION = 1
EVENT_COLUMNS = ("step", "t_s", "kind", "bridge", "eps", "x_left_m", "x_right_m")
EVENT_KINDS = ("cut", "rupture", "front", "contact_start", "contact_end", "reform")
FINAL_COLUMNS = ("sphere", "x_m", "v_m_s", "fragment")
SNAPSHOT_COLUMNS = ("step", "t_s", "sphere", "x_m", "v_m_s")
DATA_FILES = ("events.csv", "final.csv", "snapshots.csv.gz")
ROOT = Path(__file__).resolve().parents[1]
_git_version = None


def project_version():
    """`git describe --always --dirty --tags` of the project, or 'unknown'."""
    global _git_version
    if _git_version is None:
        try:
            _git_version = subprocess.run(
                ["git", "describe", "--always", "--dirty", "--tags"], cwd=ROOT,
                capture_output=True, text=True, timeout=10).stdout.strip() or "unknown"
        except (OSError, subprocess.SubprocessError):
            _git_version = "unknown"
    return _git_version


def versions(yade=None, **extra):
    """Provenance: project version, code hash, YADE version (None if YADE is not used), ..."""
    return {"project": project_version(), "code": code_hash(), "yade": yade,
            "python": sys.version.split()[0], "numpy": np.__version__, **extra}


# The sources that decide a run's numbers and files: a change to any of them makes
# every run new, so a sweep never reuses a result computed by other code.
CODE_SOURCES = ("contact-laws/*.py", "fast-engine/*.py", "yade-scripts/*.py",
                "postprocess/runio.py", "postprocess/summary.py", "postprocess/fragments.py")
_code_hash = None


def code_hash():
    """SHA-256 (16 hex digits) of CODE_SOURCES: the version of the code that computes runs."""
    global _code_hash
    if _code_hash is None:
        h = hashlib.sha256()
        for path in sorted(p for pattern in CODE_SOURCES for p in ROOT.glob(pattern)):
            h.update(str(path.relative_to(ROOT)).encode() + b"\0" + path.read_bytes() + b"\0")
        _code_hash = h.hexdigest()[:16]
    return _code_hash


def params_hash(params_dict, engine):
    """Stable 12-hex-digit hash of all inputs of a run and of the code that computes it."""
    text = json.dumps({"engine": engine, "params": params_dict, "code": code_hash()},
                      sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def run_name(params_dict, engine):
    """Directory name of a run: readable parameters plus the hash of all of them."""
    return (f"{engine}-n{params_dict['n']}-a{params_dict['alpha']:.6g}-"
            f"{params_hash(params_dict, engine)}")


def temp_name(final_name, kind="tmp"):
    """Hidden sibling name for a directory being written: host and pid in it, so a
    sweep can tell a crashed writer's leftovers from a live one's."""
    return f".{final_name}.{kind}-{socket.gethostname()}-{os.getpid()}-{uuid.uuid4().hex[:8]}"


def parse_temp_name(name):
    """(kind, host, pid) of a temp_name(), or None for any other name."""
    m = re.fullmatch(r"\.(.+)\.(tmp|old)-(.+)-(\d+)-[0-9a-f]{8}", name)
    return (m.group(2), m.group(3), int(m.group(4))) if m else None


def _fmt(x):
    return "" if x is None else repr(float(x))


def _fsync_dir(path):
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def atomic_write(path, write):
    """Create `path` atomically: write(tmp) fills a temporary sibling (same suffix, so
    writers that go by it still work), which is fsync'ed and renamed onto `path`."""
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.tmp-{os.getpid()}-{uuid.uuid4().hex[:8]}{path.suffix}")
    try:
        write(tmp)
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    _fsync_dir(path.parent)
    return path


def atomic_write_text(path, text):
    """Write a text file atomically (atomic_write)."""
    return atomic_write(path, lambda tmp: Path(tmp).write_text(text))


def _sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


class RunWriter:
    """Writes one run directory atomically; use as a context manager.

    Events and snapshots stream to disk as they happen (memory stays O(n)).
    `commit(summary, x, v, fragment)` writes final.csv and summary.json and
    renames the directory into place; leaving the block without commit (an
    error, Ctrl-C) removes the temporary directory.
    """

    def __init__(self, out_dir):
        self.out = Path(out_dir).resolve()
        self.out.parent.mkdir(parents=True, exist_ok=True)
        self.tmp = self.out.parent / temp_name(self.out.name)
        self.tmp.mkdir()
        self._events = open(self.tmp / "events.csv", "w")
        self._events.write(",".join(EVENT_COLUMNS) + "\n")
        raw = open(self.tmp / "snapshots.csv.gz", "wb")
        # mtime=0 and no file name in the gzip header: same inputs, same bytes; level 1
        # compresses 4x faster than 6 for a 30 % larger file (writing cost as much as computing)
        self._snap_raw = raw
        self._snap = io.TextIOWrapper(gzip.GzipFile(filename="", mode="wb", fileobj=raw,
                                                    compresslevel=1, mtime=0))
        self._snap.write(",".join(SNAPSHOT_COLUMNS) + "\n")
        self.committed = False

    @property
    def vtk_dir(self):
        d = self.tmp / "vtk"
        d.mkdir(exist_ok=True)
        return d

    def event(self, step, t, kind, bridge, eps, x_left, x_right):
        self._events.write(f"{step},{_fmt(t)},{kind},{bridge},{_fmt(eps)},"
                           f"{_fmt(x_left)},{_fmt(x_right)}\n")

    def snapshot(self, step, t, x, v):
        head = f"{step},{_fmt(t)},"
        self._snap.write("".join(f"{head}{i},{a!r},{b!r}\n" for i, (a, b)
                                 in enumerate(zip(np.asarray(x, float).tolist(),
                                                  np.asarray(v, float).tolist()), start=1)))

    def _close_streams(self):
        for f in (self._events, self._snap):
            if not f.closed:
                f.close()
        if not self._snap_raw.closed:
            self._snap_raw.close()

    def commit(self, summary, x, v, fragment):
        """Write final.csv and summary.json, fsync everything, rename into place."""
        self._close_streams()
        with open(self.tmp / "final.csv", "w") as f:
            f.write(",".join(FINAL_COLUMNS) + "\n")
            for i, (a, b, c) in enumerate(zip(x, v, fragment), start=1):
                f.write(f"{i},{_fmt(a)},{_fmt(b)},{int(c)}\n")
        for name in DATA_FILES:
            with open(self.tmp / name, "rb+") as f:
                os.fsync(f.fileno())
        summary = dict(summary, files={name: _sha256(self.tmp / name) for name in DATA_FILES})
        with open(self.tmp / "summary.json", "w") as f:
            f.write(json.dumps(summary, indent=2, allow_nan=False) + "\n")
            f.flush()
            os.fsync(f.fileno())
        _fsync_dir(self.tmp)
        old = None
        if self.out.exists():
            old = self.out.parent / temp_name(self.out.name, "old")
            os.rename(self.out, old)
        os.rename(self.tmp, self.out)
        _fsync_dir(self.out.parent)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        self.committed = True
        return self.out

    def abort(self):
        self._close_streams()
        shutil.rmtree(self.tmp, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if not self.committed:
            self.abort()
        return False


# --- reading ------------------------------------------------------------------------------

class IncompleteRun(Exception):
    """A directory that is not a complete, intact run directory."""


def read_summary(run_dir):
    """summary.json of a run directory as a dict (IncompleteRun if missing or unreadable)."""
    path = Path(run_dir) / "summary.json"
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise IncompleteRun(f"{run_dir}: no readable summary.json ({exc})") from None


def check_complete(run_dir, verify=True):
    """Return the summary of a complete run directory, else raise IncompleteRun.

    Complete means: summary.json parses, and (verify=True) every data file it
    lists exists with the recorded SHA-256.
    """
    summary = read_summary(run_dir)
    files = summary.get("files")
    if not isinstance(files, dict):
        raise IncompleteRun(f"{run_dir}: summary.json lists no files")
    if verify:
        for name, digest in files.items():
            path = Path(run_dir) / name
            if not path.is_file() or _sha256(path) != digest:
                raise IncompleteRun(f"{run_dir}: {name} is missing or corrupted")
    return summary


def is_complete(run_dir, verify=True):
    try:
        check_complete(run_dir, verify)
        return True
    except IncompleteRun:
        return False


def read_events(run_dir):
    """events.csv as a pandas DataFrame."""
    import pandas as pd
    return pd.read_csv(Path(run_dir) / "events.csv", dtype={"kind": str}, float_precision="round_trip")


def read_final(run_dir):
    import pandas as pd
    return pd.read_csv(Path(run_dir) / "final.csv", float_precision="round_trip")


def read_snapshots(run_dir):
    import pandas as pd
    return pd.read_csv(Path(run_dir) / "snapshots.csv.gz", float_precision="round_trip")
