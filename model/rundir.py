"""The run directory: its schema, how it is written, how it is read back.

A run directory holds

    summary.json       parameters, outcome, provenance (SUMMARY_SCHEMA_VERSION)
    events.csv         EVENT_COLUMNS, one row per event, in time order
    final.csv          FINAL_COLUMNS, one row per sphere at the end
    snapshots.npy      every sphere every --snapshot-every steps: NumPy .npy, one record
                       per snapshot (SNAPSHOT_DTYPE: step, t_s, x_m[n], v_m_s[n]);
                       or snapshots.csv.gz (--snapshot-format csv), SNAPSHOT_COLUMNS rows
    vtk/               optional, ParaView files

It is written into a hidden temporary directory next to its final place and
renamed into place only when complete (files fsync'ed first), so a directory
with the final name is always whole. summary.json lists the SHA-256 of the
other files; `check_complete` verifies them, so truncation or corruption is
detected. Sphere and bridge indices are 1-based as in the paper: bridge i
joins spheres i and i+1.
"""
import errno
import functools
import hashlib
import itertools
import json
import os
import re
import shutil
import socket
import struct
import tempfile
import threading
import uuid
import zlib
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

import layout
from . import chain_rules, provenance

SUMMARY_SCHEMA_VERSION = 3   # 2: summary_sha256 covers summary.json; 3: snapshots.npy
EVENT_COLUMNS = ("step", "t_s", "kind", "bridge", "eps", "x_left_m", "x_right_m")
EVENT_KINDS = chain_rules.EVENT_KINDS
FINAL_COLUMNS = ("sphere", "x_m", "v_m_s", "fragment")
SNAPSHOT_COLUMNS = ("step", "t_s", "sphere", "x_m", "v_m_s")
# --snapshot-format -> the snapshot file (binary .npy by default: no text to format)
SNAPSHOT_FILES = {"npy": "snapshots.npy", "csv": "snapshots.csv.gz"}
SNAPSHOT_FORMATS = tuple(SNAPSHOT_FILES)
DEFAULT_SNAPSHOT_FORMAT = "npy"
# what a run directory may hold: a directory holding anything else is never replaced
RUN_ENTRIES = frozenset(("events.csv", "final.csv", *SNAPSHOT_FILES.values(), "summary.json",
                         "final.png", "vtk"))


def data_files(snapshot_format=DEFAULT_SNAPSHOT_FORMAT):
    """The data files of a run directory whose snapshots have this format."""
    return ("events.csv", "final.csv", SNAPSHOT_FILES[snapshot_format])


DATA_FILES = data_files()  # with the default snapshot format


def snapshot_dtype(n):
    """The record of one snapshot of n spheres in snapshots.npy (little-endian)."""
    return np.dtype([("step", "<i8"), ("t_s", "<f8"), ("x_m", "<f8", (n,)),
                     ("v_m_s", "<f8", (n,))])
def params_hash(params_dict, engine):
    """Stable 12-hex-digit hash of all inputs of a run and of the code that computes it."""
    text = json.dumps({"engine": engine, "params": params_dict, "code": provenance.code_hash()},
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


def pid_alive(pid):
    """Is process `pid` running here? A zombie (killed, not yet reaped) is not."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return True
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def clean_leftovers(directory):
    """Remove the temporary directories (temp_name) in `directory` whose writer, a
    process on this host, has died; returns how many."""
    removed = 0
    host = socket.gethostname()
    try:
        entries = list(Path(directory).iterdir())
    except OSError:
        return 0
    for entry in entries:
        parsed = parse_temp_name(entry.name)
        if parsed and parsed[1] == host and not pid_alive(parsed[2]):
            shutil.rmtree(entry, ignore_errors=True)
            removed += 1
    return removed


def is_run_directory(path):
    """True if `path` is a directory holding a run (summary.json) and nothing else
    than a run directory holds: the only kind of directory a run may replace."""
    path = Path(path)
    try:
        names = {e.name for e in path.iterdir()}
    except OSError:
        return False
    return "summary.json" in names and names <= RUN_ENTRIES


def target_problem(path, replaceable=None, kind="run directory"):
    """Why a run may not be written to `path` (a string), or None if it may.

    A run may create a new directory, fill an empty one, or replace a run
    directory; never the working directory, this project's tree, a parent
    of either, the filesystem root, a non-directory, or a directory with
    other content. Other writers of whole directories pass their own
    `replaceable(path)` test (default is_run_directory) and `kind`.
    """
    replaceable = is_run_directory if replaceable is None else replaceable
    try:
        target = Path(os.path.abspath(path))
        cwd = Path.cwd().resolve()
    except OSError as exc:
        return f"cannot resolve {path}: {exc.strerror or exc}"
    real = target.resolve()
    if real == Path("/"):
        return f"{path} is the filesystem root: a {kind} is never that"
    for place in (cwd, layout.ROOT, Path.home().resolve()):
        if real == place or real in place.parents:
            return (f"{path} is {'' if real == place else 'a parent of '}{place}: "
                    f"a {kind} is never that")
    if real.exists() or target.is_symlink():
        if not real.is_dir():
            return f"{path} exists and is not a directory"
        if target.is_symlink():
            return f"{path} is a symbolic link"
        try:
            empty = not any(real.iterdir())
        except OSError as exc:
            return f"cannot read {path}: {exc.strerror or exc}"
        if not empty and not replaceable(real):
            return (f"{path} holds files that are not a run's (only a run directory is "
                    "replaced)" if kind == "run directory" else
                    f"{path} holds other files (only a {kind} is replaced)")
    return creatable_problem(real.parent)


def creatable_problem(directory):
    """Why `directory` could not be created or written into (None if it can): probed
    by making and removing a temporary directory in its nearest existing ancestor."""
    place = Path(os.path.abspath(directory))
    while not place.exists():
        place = place.parent
    if not place.is_dir():
        return f"{place} is not a directory"
    try:
        probe = tempfile.mkdtemp(prefix=".write-probe-", dir=place)
        os.rmdir(probe)
    except OSError as exc:
        return f"cannot write in {place}: {exc.strerror or exc}"
    return None


def summary_digest(summary):
    """SHA-256 of a summary dict without its own summary_sha256 field (canonical JSON)."""
    body = {k: v for k, v in summary.items() if k != "summary_sha256"}
    return hashlib.sha256(json.dumps(body, sort_keys=True, allow_nan=False).encode()).hexdigest()


@functools.lru_cache(maxsize=64)
def _sphere_numbers(n):
    return tuple(str(i) for i in range(1, n + 1))


def _fmt(x):
    return "" if x is None else repr(float(x))


def _reprs(values):
    """[repr(float(a)) for a in values], computed in C: repr of the whole list, split.
    No float's repr holds ", " (digits, '.', 'e', sign, 'inf', 'nan')."""
    text = repr(np.asarray(values, float).ravel().tolist())[1:-1]
    return text.split(", ") if text else []


def _fsync_path(path):
    """fsync a file or a directory by its path."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


_fsync_dir = _fsync_path

_POOL = {}
_POOL_LOCK = threading.Lock()


def _pool():
    """This process's threads for fsync (one pool per pid: a pool from before a fork has
    no threads in the child). fsync drops the GIL, so a file's fsync runs while the
    next file is written, and fsyncs that wait together share the journal commit
    they wait for: a commit waits about as long as for one fsync, not for five
    (more so on a busy machine, where each wait costs a wake-up)."""
    with _POOL_LOCK:
        pool = _POOL.get(os.getpid())
        if pool is None:
            _POOL.clear()
            pool = _POOL[os.getpid()] = ThreadPoolExecutor(4, thread_name_prefix="rundir")
        return pool


def _wait(futures):
    """Wait for all `futures`, then raise the first one's exception if any failed."""
    errors = [f.exception() for f in futures]
    for exc in errors:
        if exc is not None:
            raise exc


# gzip.GzipFile(filename="", mode="wb", compresslevel=1, mtime=0)'s header: no file name,
# mtime 0 (same inputs, same bytes), XFL 4 (fastest level), OS 255 (unknown)
_GZIP_LEVEL = 1
_GZIP_HEADER = b"\x1f\x8b\x08\x00\x00\x00\x00\x00\x04\xff"


class _Stream:
    """A text file of a run being written: its bytes, gzip'ed if `gz` (the header of
    gzip.GzipFile(filename="", mtime=0, compresslevel=1)), and their SHA-256.

    deflate's output depends on how its input is cut, so the text is compressed
    in blocks of exactly BLOCK bytes (the last one shorter), whatever the sizes
    of the writes: the same text gives the same bytes, written row by row (the
    YADE plugin) or a chunk at a time (the fast engine). The bytes are hashed as
    they are written (no second read). close() ends the file and hands its
    fsync and close to a worker thread (_pool) while the caller goes on; wait()
    returns once that is done and raises its OSError.
    """

    BLOCK = 1 << 16

    def __init__(self, path, gz=False):
        self._raw = open(path, "wb")
        self._sha = hashlib.sha256()
        self._text, self._chars, self._rest, self._job = [], 0, b"", None
        self.closed = False
        self._z = None
        if gz:  # level 1 compresses 4x faster than 6 for a 30 % larger file
            self._z = zlib.compressobj(_GZIP_LEVEL, zlib.DEFLATED, -zlib.MAX_WBITS,
                                       zlib.DEF_MEM_LEVEL, 0)
            self._crc = self._size = 0
            self._put(_GZIP_HEADER)

    def write(self, text):
        self._text.append(text)
        self._chars += len(text)
        if self._chars >= self.BLOCK:
            self._send(False)

    def _send(self, last):
        data = self._rest + "".join(self._text).encode()
        self._text, self._chars = [], 0
        cut = len(data) if last else len(data) - len(data) % self.BLOCK
        data, self._rest = data[:cut], data[cut:]
        if self._z is not None:
            self._crc = zlib.crc32(data, self._crc)
            self._size += len(data)
            view = memoryview(data)
            data = b"".join([self._z.compress(view[i:i + self.BLOCK])
                             for i in range(0, len(view), self.BLOCK)])
            if last:
                data += self._z.flush() + struct.pack("<LL", self._crc, self._size & 0xFFFFFFFF)
        self._put(data)

    def _put(self, data):
        self._raw.write(data)
        self._sha.update(data)

    def _sync(self):
        self._raw.flush()
        os.fsync(self._raw.fileno())
        self._raw.close()

    def close(self):
        """Write the rest and end the file; its fsync and close run in a worker."""
        if not self.closed:
            self.closed = True
            self._send(True)
            self._job = _pool().submit(self._sync)

    def digest(self):
        """SHA-256 (hex) of the whole file (once closed)."""
        return self._sha.hexdigest()

    def wait(self):
        """Once closed: wait for the fsync, raise its OSError if it failed."""
        if self._job is not None:
            self._job.result()

    def abort(self):
        """Stop: wait for a fsync under way, close the file; never raises."""
        self.closed = True
        try:
            self.wait()
        except Exception:  # e.g. a full disk: the file goes anyway
            pass
        try:
            self._raw.close()
        except Exception:
            pass


class _NpyStream:
    """snapshots.npy being written: NumPy's .npy format version 1.0 of a 1-d array of
    snapshot_dtype(n) records, appended as they come (memory stays O(n)).

    The header holds the record count, written at the start with a fixed width and
    set when the file is closed; the file is then fsync'ed and hashed (one
    sequential read, from the page cache) in a worker thread (_pool) while the
    caller goes on. Same records, same bytes, however they were cut into writes.
    """

    COUNT_WIDTH = 20  # digits of the record count in the header

    def __init__(self, path):
        self.path = path
        self._raw = open(path, "wb")
        self._dtype = None
        self._count = 0
        self._digest = None
        self._job = None
        self.closed = False

    def _header(self):
        d = self._dtype
        descr = repr(np.lib.format.dtype_to_descr(d))
        text = (f"{{'descr': {descr}, 'fortran_order': False, "
                f"'shape': ({self._count:>{self.COUNT_WIDTH}d},), }}")
        # magic, version 1.0, header length; the header padded to a multiple of 64 bytes
        pad = 64 - (10 + len(text) + 1) % 64
        text = text + " " * (pad % 64) + "\n"
        return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(text)) + text.encode("latin1")

    def write(self, steps, t, x, v):
        """Records (steps[j], t[j], x[j], v[j]); x, v of shape (records, n)."""
        x = np.asarray(x, float)
        if self._dtype is None:
            self._dtype = snapshot_dtype(x.shape[1])
            self._raw.write(self._header())
        rec = np.empty(len(x), self._dtype)
        rec["step"], rec["t_s"], rec["x_m"], rec["v_m_s"] = steps, t, x, v
        self._raw.write(rec.tobytes())
        self._count += len(rec)

    def _finish(self):
        self._raw.flush()
        os.fsync(self._raw.fileno())
        self._raw.close()
        self._digest = _sha256(self.path)

    def close(self):
        """Set the record count; fsync, close and hash in a worker."""
        if not self.closed:
            self.closed = True
            if self._dtype is not None:
                self._raw.seek(0)
                self._raw.write(self._header())
            self._job = _pool().submit(self._finish)

    def digest(self):
        """SHA-256 (hex) of the whole file (waits for the worker)."""
        self.wait()
        return self._digest

    def wait(self):
        """Once closed: wait for the fsync and the hash, raise their OSError."""
        if self._job is not None:
            self._job.result()

    def abort(self):
        """Stop: wait for a worker under way, close the file; never raises."""
        self.closed = True
        try:
            self.wait()
        except Exception:
            pass
        try:
            self._raw.close()
        except Exception:
            pass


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

    Events and snapshots stream to disk as they happen (memory stays O(n)),
    through _Stream (hashed as written; the gzip in fixed blocks, so the bytes do
    not depend on how the rows came: row by row, event/snapshot, or a kernel
    chunk at a time, events/snapshots).
    `commit(summary, x, v, fragment)` writes final.csv and summary.json and
    renames the directory into place; leaving the block without commit (an
    error, Ctrl-C) removes the temporary directory. Creating a writer removes
    the temporary directories of dead writers next to it.
    """

    def __init__(self, out_dir, snapshot_format=DEFAULT_SNAPSHOT_FORMAT):
        if snapshot_format not in SNAPSHOT_FILES:
            raise ValueError(f"snapshot format {snapshot_format!r} (valid: "
                             f"{', '.join(SNAPSHOT_FILES)})")
        self.out = Path(out_dir).resolve()
        self.snapshot_format = snapshot_format
        self.committed = False
        self._events = self._snap = None
        self.out.parent.mkdir(parents=True, exist_ok=True)
        clean_leftovers(self.out.parent)
        self.tmp = self.out.parent / temp_name(self.out.name)
        self.tmp.mkdir()
        try:
            self._open()
        except BaseException:
            self.abort()
            raise

    def _open(self):
        self._events = _Stream(self.tmp / "events.csv")
        self._events.write(",".join(EVENT_COLUMNS) + "\n")
        name = SNAPSHOT_FILES[self.snapshot_format]
        if self.snapshot_format == "npy":
            self._snap = _NpyStream(self.tmp / name)
        else:
            self._snap = _Stream(self.tmp / name, gz=True)
            self._snap.write(",".join(SNAPSHOT_COLUMNS) + "\n")

    @property
    def vtk_dir(self):
        d = self.tmp / "vtk"
        d.mkdir(exist_ok=True)
        return d

    def event(self, step, t, kind, bridge, eps, x_left, x_right):
        self._events.write(f"{step},{_fmt(t)},{kind},{bridge},{_fmt(eps)},"
                           f"{_fmt(x_left)},{_fmt(x_right)}\n")

    def events(self, step, t, kind, bridge, eps, x_left, x_right):
        """Many events at once, in order: the bytes of event() row by row. Columns of
        one length: step, bridge ints; t, x_left, x_right floats; kind names; eps
        floats or None. Each float column in one repr (_reprs)."""
        step = np.asarray(step, np.int64).tolist()
        if not step:
            return
        memo = {}
        eps = [memo[e] if e in memo else memo.setdefault(e, _fmt(e)) for e in eps]
        self._events.write("\n".join(map(",".join, zip(
            map(str, step), _reprs(t), kind, map(str, np.asarray(bridge, np.int64).tolist()),
            eps, _reprs(x_left), _reprs(x_right)))) + "\n")

    def snapshot(self, step, t, x, v):
        """One snapshot: x, v of every sphere at step, t. In the CSV format rows
        `step,t,sphere,x,v` with numbers as repr (shortest round trip): repr of a list of
        floats is the repr of each, computed in C: one call per array."""
        if self.snapshot_format == "npy":
            self._snap.write([step], [t], np.asarray(x, float)[None, :],
                             np.asarray(v, float)[None, :])
            return
        head = f"{step},{_fmt(t)},"
        xs = repr(np.asarray(x, float).tolist())[1:-1].split(", ")
        vs = repr(np.asarray(v, float).tolist())[1:-1].split(", ")
        self._snap.write(head + ("\n" + head).join(map(",".join, zip(_sphere_numbers(len(xs)),
                                                                        xs, vs))) + "\n")

    def snapshots(self, steps, t, x, v):
        """Many snapshots of one chain at once: the bytes of snapshot(steps[j], t[j],
        x[j], v[j]) for every j; x, v of shape (len(steps), n). Each array in one
        repr (_reprs)."""
        x, v = np.asarray(x, float), np.asarray(v, float)
        if x.size == 0:
            return
        if self.snapshot_format == "npy":
            self._snap.write(np.asarray(steps, np.int64), np.asarray(t, float), x, v)
            return
        n = x.shape[1]
        heads = [f"{k},{s}," for k, s in zip(np.asarray(steps, np.int64).tolist(), _reprs(t))]
        cells = [f"{i}," for i in _sphere_numbers(n)] * len(heads)
        rows = map("".join, zip((h for h in heads for _ in range(n)), cells, _reprs(x),
                                 itertools.repeat(","), _reprs(v)))
        self._snap.write("\n".join(rows) + "\n")

    def commit(self, summary, x, v, fragment):
        """Write final.csv and summary.json, fsync everything, rename into place.

        Every file and the directory are fsync'ed before the rename, the parent
        after it; the fsyncs run in threads (_pool), each as soon as its file is
        written, so they overlap the writing of the next file and one another."""
        for stream in (self._events, self._snap):
            stream.close()
        syncs = []
        try:
            x, v = _reprs(x), _reprs(v)
            final = (",".join(FINAL_COLUMNS) + "\n" + "".join(
                f"{i},{a},{b},{int(c)}\n"
                for i, a, b, c in zip(_sphere_numbers(len(x)), x, v, fragment))).encode()
            with open(self.tmp / "final.csv", "wb") as f:
                f.write(final)
            syncs.append(_pool().submit(_fsync_path, self.tmp / "final.csv"))
            digests = {"events.csv": self._events.digest(),
                       "final.csv": hashlib.sha256(final).hexdigest(),
                       SNAPSHOT_FILES[self.snapshot_format]: self._snap.digest()}
            summary = dict(summary, files={name: digests[name]
                                           for name in data_files(self.snapshot_format)})
            summary["summary_sha256"] = summary_digest(summary)
            with open(self.tmp / "summary.json", "w") as f:
                f.write(json.dumps(summary, indent=2, allow_nan=False) + "\n")
            picture = [self.tmp / "final.png"] if (self.tmp / "final.png").is_file() else []
            syncs += [_pool().submit(_fsync_path, path)
                      for path in (self.tmp / "summary.json", *picture, self.tmp)]
        finally:
            _wait(syncs + [f._job for f in (self._events, self._snap) if f._job is not None])
        self._move_into_place()
        self.committed = True
        return self.out

    def _move_into_place(self, tries=5):
        """Rename the temporary directory onto `out`. An empty directory or a run
        directory there is moved aside first and removed after; anything else is
        left alone (OSError). A concurrent writer's run that lands in between is
        moved aside the same way: the last writer wins, each directory whole."""
        for _ in range(tries):
            old = None
            if self.out.exists() or self.out.is_symlink():
                if self.out.is_symlink() or not self.out.is_dir() or not (
                        is_run_directory(self.out) or not any(self.out.iterdir())):
                    raise FileExistsError(errno.EEXIST, "exists and is not a run directory",
                                          str(self.out))
                old = self.out.parent / temp_name(self.out.name, "old")
                try:
                    os.rename(self.out, old)
                except FileNotFoundError:  # another writer moved it first
                    old = None
            try:
                os.rename(self.tmp, self.out)
            except OSError as exc:
                if exc.errno not in (errno.EEXIST, errno.ENOTEMPTY):  # someone was faster
                    raise
                continue
            finally:
                if old is not None:
                    shutil.rmtree(old, ignore_errors=True)
            _fsync_dir(self.out.parent)
            return
        raise FileExistsError(errno.EEXIST, "another writer keeps replacing it", str(self.out))

    def abort(self):
        """Stop the streams and remove the temporary directory; never raises."""
        for stream in (self._events, self._snap):
            if stream is not None:
                stream.abort()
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
    except (OSError, ValueError) as exc:  # ValueError: not JSON, or not UTF-8
        raise IncompleteRun(f"{run_dir}: no readable summary.json ({exc})") from None


def check_complete(run_dir, verify=True):
    """Return the summary of a complete run directory, else raise IncompleteRun.

    Complete means: summary.json parses, has this schema version and its own
    SHA-256 (summary_sha256) matches, and (verify=True) every data file
    exists with the recorded SHA-256.
    """
    summary = read_summary(run_dir)
    if not isinstance(summary, dict):
        raise IncompleteRun(f"{run_dir}: summary.json is not an object")
    if summary.get("schema_version") != SUMMARY_SCHEMA_VERSION:
        raise IncompleteRun(f"{run_dir}: summary.json has schema "
                            f"{summary.get('schema_version')!r}, not {SUMMARY_SCHEMA_VERSION}")
    if summary.get("summary_sha256") != summary_digest(summary):
        raise IncompleteRun(f"{run_dir}: summary.json was modified after the run (its "
                            "summary_sha256 does not match)")
    if verify:
        check_files(run_dir, summary)
    elif not isinstance(summary.get("files"), dict):
        raise IncompleteRun(f"{run_dir}: summary.json does not list the data files")
    return summary


def check_files(run_dir, summary):
    """IncompleteRun unless every data file exists with the SHA-256 `summary` records."""
    files = summary.get("files")
    if not isinstance(files, dict) or not any(set(files) == set(data_files(f))
                                              for f in SNAPSHOT_FORMATS):
        raise IncompleteRun(f"{run_dir}: summary.json does not list the data files")
    for name, digest in files.items():
        path = Path(run_dir) / name
        if not path.is_file() or _sha256(path) != digest:
            raise IncompleteRun(f"{run_dir}: {name} is missing or corrupted")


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


def snapshot_file(run_dir):
    """The snapshot file of a run directory (snapshots.npy or snapshots.csv.gz)."""
    for name in SNAPSHOT_FILES.values():
        path = Path(run_dir) / name
        if path.is_file():
            return path
    raise IncompleteRun(f"{run_dir}: no snapshot file ({', '.join(SNAPSHOT_FILES.values())})")


def read_snapshot_arrays(run_dir):
    """(steps, t_s, x_m, v_m_s) of every snapshot: arrays of shape (S,), (S,), (S, n),
    (S, n), from either snapshot format (ValueError for a damaged file)."""
    path = snapshot_file(run_dir)
    if path.suffix == ".npy":
        rec = np.load(path, allow_pickle=False)
        if rec.dtype.names != ("step", "t_s", "x_m", "v_m_s") or rec.ndim != 1:
            raise ValueError(f"{path}: not a snapshot file (fields {rec.dtype.names})")
        return rec["step"], rec["t_s"], rec["x_m"].reshape(len(rec), -1), \
            rec["v_m_s"].reshape(len(rec), -1)
    import pandas as pd
    df = pd.read_csv(path, float_precision="round_trip").sort_values(["step", "sphere"],
                                                                      kind="stable")
    n = int(df["sphere"].max()) if len(df) else 0
    if n == 0 or len(df) != df["step"].nunique() * n:
        raise ValueError(f"{path}: not every snapshot has {n} spheres")
    return (df["step"].to_numpy()[::n], df["t_s"].to_numpy()[::n],
            df["x_m"].to_numpy().reshape(-1, n), df["v_m_s"].to_numpy().reshape(-1, n))


def read_snapshots(run_dir):
    """Every snapshot as a pandas DataFrame of SNAPSHOT_COLUMNS (one row per sphere and
    snapshot, spheres 1-based), from either snapshot format."""
    import pandas as pd
    path = snapshot_file(run_dir)
    if path.suffix != ".npy":
        return pd.read_csv(path, float_precision="round_trip")
    steps, t, x, v = read_snapshot_arrays(run_dir)
    s, n = x.shape
    return pd.DataFrame({"step": np.repeat(steps, n), "t_s": np.repeat(t, n),
                         "sphere": np.tile(np.arange(1, n + 1), s), "x_m": x.ravel(),
                         "v_m_s": v.ravel()})
