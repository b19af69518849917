"""The fast output paths of a run directory change no byte, no value (issue #19, target 5).

* RunWriter.events / RunWriter.snapshots (a kernel chunk at a time, each column in
  one repr) write the bytes of RunWriter.event / RunWriter.snapshot row by row (the
  YADE plugin's calls), on random values and on the specials (-0.0, inf, nan, 5e-324,
  1e16, integers, None eps);
* batch._flush hands a many-chain, many-chunk batch to the writers exactly as the
  former row-by-row _flush did (the same events.csv text and snapshot text per chain);
* rundir._Stream compresses in fixed blocks: however the text is cut into writes,
  the gzip file has the same bytes (so the plugin's row-by-row run and the fast
  engine's chunked run stay byte-identical), a header without time stamp or name,
  the text back exactly, and the SHA-256 it reports;
* a committed run directory reads back with pandas (rundir.read_*) to exactly the
  numbers written, passes check_complete, and carries the SHA-256 of the files on disk;
* a failing fsync (in the writer's threads) fails the commit with the OSError and
  leaves nothing (no run directory, no temporary one).
No timings here (CI machines are shared).
"""
import gzip
import hashlib
import io
import os
import random

import numpy as np
import pytest

from fast_engine import batch, kernel
from model import parameters, rundir

SPECIALS = np.array([0.0, -0.0, 1e16, 1e22, 1.5e-5, 1e-7, 5e-324, 123456789012345678.0,
                     np.inf, -np.inf, np.nan, 2.0 ** 60, 0.1, 1 / 3, 1e-4, 9.999999999999999e15])


class _Capture:
    """What RunWriter.event(s) / snapshot(s) write, as text (the CSV snapshot format)."""

    snapshot_format = "csv"

    def __init__(self):
        self._events = io.StringIO()
        self._snap = io.StringIO()


def _floats(rng, n, specials_every=3, trial=0):
    x = rng.normal(size=n) * 10.0 ** rng.integers(-30, 30, n)
    if trial % specials_every == 0:
        x = np.where(rng.random(n) < 0.5, rng.choice(SPECIALS, n), x)
    if trial % 5 == 0:
        x = np.round(x)
    return x


def test_events_column_wise_are_the_row_by_row_bytes():
    rng = np.random.default_rng(11)
    eps_list = [1e-16, 1e-8, 0.01, 0.5]
    for trial in range(300):
        m = int(rng.integers(0, 60))
        step = rng.integers(0, 10 ** 9, m)
        t, xl, xr = (_floats(rng, m, trial=trial + k) for k in range(3))
        kind = [rundir.EVENT_KINDS[k] for k in rng.integers(0, len(rundir.EVENT_KINDS), m)]
        bridge = rng.integers(1, 5000, m)
        eps = [None if e < 0 else eps_list[e] for e in rng.integers(-1, len(eps_list), m)]
        rows, bulk = _Capture(), _Capture()
        for r in range(m):
            rundir.RunWriter.event(rows, int(step[r]), t[r], kind[r], int(bridge[r]), eps[r],
                                   xl[r], xr[r])
        rundir.RunWriter.events(bulk, step, t, kind, bridge, eps, xl, xr)
        assert bulk._events.getvalue() == rows._events.getvalue()


def test_snapshots_column_wise_are_the_row_by_row_bytes():
    rng = np.random.default_rng(12)
    for trial in range(300):
        k, n = int(rng.integers(0, 12)), int(rng.integers(1, 40))
        steps = np.sort(rng.integers(0, 10 ** 9, k))
        t = steps * 1.8511e-10
        x = _floats(rng, k * n, trial=trial).reshape(k, n)
        v = _floats(rng, k * n, trial=trial + 1).reshape(k, n)
        rows, bulk = _Capture(), _Capture()
        for j in range(k):
            rundir.RunWriter.snapshot(rows, int(steps[j]), t[j], x[j], v[j])
        rundir.RunWriter.snapshots(bulk, steps, t, x, v)
        assert bulk._snap.getvalue() == rows._snap.getvalue()


def _old_flush(writers, sizes, eps, buf, n_ev, n_snap):
    """batch._flush as it was: one event() / snapshot() call per row."""
    for r in range(n_ev):
        c, k, kind, bridge, e = (int(a) for a in buf.ev_i[r])
        rundir.RunWriter.event(writers[c], k, buf.ev_f[r, 0], rundir.EVENT_KINDS[kind],
                               bridge + 1, eps[e] if e >= 0 else None, buf.ev_f[r, 1],
                               buf.ev_f[r, 2])
    for r in range(n_snap):
        c, k, row = (int(a) for a in buf.snap_i[r])
        rundir.RunWriter.snapshot(writers[c], k, buf.snap_f[r], buf.snap_x[row:row + sizes[c]],
                                  buf.snap_v[row:row + sizes[c]])


class _BulkCapture(_Capture):
    events = rundir.RunWriter.events
    snapshots = rundir.RunWriter.snapshots


@pytest.mark.parametrize("chunk, buffer_rows", [(997, None), (20000, None), (301, (600, 90))])
def test_flush_equals_the_row_by_row_flush(chunk, buffer_rows):
    """A batch of chains of different n, eps list and snapshot periods, through small
    chunks (and tiny buffers: the kernel returns early), flushed both ways."""
    cases = [dict(n=9, alpha=1.1, reform_bridges=True), dict(n=17, alpha=2.0),
             dict(n=5, alpha=3.0), dict(n=24, alpha=1.3, end="settled"),
             dict(n=12, alpha=2.0, positions="displacements", noise=1e-10, seed=2)]
    specs = [parameters.RunSpec("fast", parameters.make(front_eps=(1e-16, 1e-8, 1e-3), **c),
                                parameters.OutputOptions(snapshot_every=every))
             for c, every in zip(cases, (7, 50, 1, 33, 200))]
    chains, state = batch.pack(specs)
    buf = (batch.buffers(chains, *buffer_rows) if buffer_rows
           else batch.buffers(chains, chunk_steps=chunk))
    sizes = np.diff(chains.s_off)
    old = [_Capture() for _ in specs]
    new = [_BulkCapture() for _ in specs]
    while np.any(state.status == kernel.RUNNING):
        n_ev, n_snap, _ = kernel.advance(chains, state, buf, chunk)
        _old_flush(old, sizes, chains.eps, buf, n_ev, n_snap)
        batch._flush(new, sizes, chains.eps, buf, n_ev, n_snap)
    for a, b in zip(old, new):
        assert b._events.getvalue() == a._events.getvalue()
        assert b._snap.getvalue() == a._snap.getvalue()
    assert any(w._events.getvalue().count("\n") > 20 for w in old)


def _write_cut(path, text, rng, gz=True):
    stream = rundir._Stream(path, gz=gz)
    i = 0
    while i < len(text):
        k = int(rng.choice([1, 7, 100, 3000, 65535, 65536, 65537, 200000, 10 ** 7]))
        stream.write(text[i:i + k])
        i += k
    stream.close()
    stream.wait()
    return stream.digest()


@pytest.mark.parametrize("gz", [True, False])
def test_stream_bytes_do_not_depend_on_how_the_text_is_cut(tmp_path, gz):
    rng = np.random.default_rng(5)
    rows = [f"{k},{t!r},{i},{x!r},{v!r}\n" for k, t, i, x, v in zip(
        rng.integers(0, 10 ** 6, 9000), rng.random(9000), range(9000), rng.normal(size=9000),
        rng.normal(size=9000) * 1e-3)]
    text = "step,t_s,sphere,x_m,v_m_s\n" + "".join(rows)  # several blocks, not a whole number
    assert len(text) > 5 * rundir._Stream.BLOCK and len(text) % rundir._Stream.BLOCK
    files = set()
    for trial in range(6):
        path = tmp_path / f"s{trial}"
        digest = _write_cut(path, text, random.Random(trial), gz)
        data = path.read_bytes()
        assert digest == hashlib.sha256(data).hexdigest()
        assert (gzip.decompress(data) if gz else data).decode() == text
        files.add(data)
    assert len(files) == 1
    if gz:  # gzip.GzipFile(filename="", mtime=0, compresslevel=1)'s header: no time, no name
        head = files.pop()[:10]
        assert head == b"\x1f\x8b\x08\x00" + b"\x00" * 4 + b"\x04\xff"
        for text_ in ("", "a", "step\n"):
            _write_cut(tmp_path / "small", text_, random.Random(0))
            assert gzip.decompress((tmp_path / "small").read_bytes()).decode() == text_


@pytest.mark.parametrize("fmt", rundir.SNAPSHOT_FORMATS)
def test_committed_directory_reads_back_exactly(tmp_path, fmt):
    """Values through the bulk writers, committed, read back: the same bits, either
    snapshot format."""
    rng = np.random.default_rng(3)
    n, k, m = 13, 9, 40
    steps = np.arange(k) * 37
    t = steps * 1.8511e-10
    x = _floats(rng, k * n, trial=0).reshape(k, n)
    v = _floats(rng, k * n, trial=1).reshape(k, n)
    ev = dict(step=np.sort(rng.integers(0, 400, m)), t=_floats(rng, m, trial=3),
              kind=[rundir.EVENT_KINDS[i] for i in rng.integers(0, 6, m)],
              bridge=rng.integers(1, n, m),
              eps=[None if i % 3 else 10.0 ** -i for i in range(m)],
              x_left=_floats(rng, m, trial=6), x_right=_floats(rng, m, trial=7))
    fragment = np.arange(n) // 4 + 1
    with rundir.RunWriter(tmp_path / "run", fmt) as w:
        w.events(ev["step"], ev["t"], ev["kind"], ev["bridge"], ev["eps"], ev["x_left"],
                 ev["x_right"])
        w.snapshots(steps[:4], t[:4], x[:4], v[:4])
        for j in range(4, k):  # the plugin's calls, after the fast engine's: one file
            w.snapshot(int(steps[j]), t[j], x[j], v[j])
        w.commit({"schema_version": rundir.SUMMARY_SCHEMA_VERSION}, x[-1], v[-1], fragment)
    out = tmp_path / "run"
    summary = rundir.check_complete(out)
    assert sorted(os.listdir(out)) == sorted(rundir.data_files(fmt) + ("summary.json",))
    for name in rundir.data_files(fmt):
        assert summary["files"][name] == hashlib.sha256((out / name).read_bytes()).hexdigest()

    def same(a, b):
        a, b = np.asarray(a, float), np.asarray(b, float)
        return a.shape == b.shape and np.array_equal(a.view(np.int64), b.view(np.int64))

    snaps = rundir.read_snapshots(out)
    assert tuple(snaps.columns) == rundir.SNAPSHOT_COLUMNS
    assert (snaps.step.to_numpy() == np.repeat(steps, n)).all()
    assert (snaps.sphere.to_numpy() == np.tile(np.arange(1, n + 1), k)).all()
    assert same(snaps.t_s, np.repeat(t, n))
    assert same(snaps.x_m, x.ravel()) and same(snaps.v_m_s, v.ravel())
    events = rundir.read_events(out)
    assert tuple(events.columns) == rundir.EVENT_COLUMNS and len(events) == m
    assert (events.step.to_numpy() == ev["step"]).all() and list(events.kind) == ev["kind"]
    assert (events.bridge.to_numpy() == ev["bridge"]).all()
    assert same(events.t_s, ev["t"]) and same(events.x_left_m, ev["x_left"])
    assert same(events.x_right_m, ev["x_right"])
    assert same(events.eps, [np.nan if e is None else e for e in ev["eps"]])
    final = rundir.read_final(out)
    assert same(final.x_m, x[-1]) and same(final.v_m_s, v[-1])
    assert (final.fragment.to_numpy() == fragment).all()


def test_failing_fsync_fails_the_commit_and_leaves_nothing(tmp_path, monkeypatch):
    real = os.fsync
    calls = []

    def fsync(fd):
        calls.append(fd)
        if len(calls) == 3:
            raise OSError(5, "Input/output error")
        return real(fd)

    monkeypatch.setattr(rundir.os, "fsync", fsync)
    with pytest.raises(OSError, match="Input/output error"):
        with rundir.RunWriter(tmp_path / "run") as w:
            w.snapshots([0], [0.0], [[1.0, 2.0]], [[0.0, 0.0]])
            w.events([0], [0.0], ["cut"], [1], [None], [1.0], [2.0])
            w.commit({"schema_version": rundir.SUMMARY_SCHEMA_VERSION}, [1.0, 2.0], [0.0, 0.0],
                     [1, 1])
    assert len(calls) >= 3
    assert list(tmp_path.iterdir()) == []


def test_buffers_fit_the_run():
    """Sized to one chunk of the batch (not 2**19 rows for every run), within the old caps."""
    p = parameters.make(n=32, alpha=2.0)
    chains, _ = batch.pack([parameters.RunSpec("fast", p, parameters.OutputOptions())])
    buf = batch.buffers(chains)
    assert buf.snap_x.size == 32 * (batch.CHUNK_STEPS // 200 + 4) and buf.snap_i.shape[0] < 200
    assert buf.ev_i.shape[0] <= 1 << 16
    big = [parameters.RunSpec("fast", parameters.make(n=4000, alpha=2.0),
                              parameters.OutputOptions(snapshot_every=1))] * 3
    chains, _ = batch.pack(big)
    assert batch.buffers(chains).snap_x.size == batch.SNAP_ROWS


def test_npy_snapshots_same_bytes_however_written_and_numpy_reads_them(tmp_path):
    """snapshots.npy: one call for all, one per snapshot, or chunks: the same bytes; numpy's
    own reader gives back every bit; the header's record count is the file's."""
    rng = np.random.default_rng(7)
    k, n = 23, 11
    steps, t = np.arange(k) * 200, np.arange(k) * 3.7e-8
    x, v = _floats(rng, k * n, trial=0).reshape(k, n), _floats(rng, k * n, trial=3).reshape(k, n)
    ways = {"all": [slice(0, k)], "each": [slice(j, j + 1) for j in range(k)],
            "chunks": [slice(0, 5), slice(5, 6), slice(6, k)]}
    got = {}
    for name, parts in ways.items():
        with rundir.RunWriter(tmp_path / name) as w:
            for s in parts:
                if s.stop - s.start == 1:
                    w.snapshot(int(steps[s][0]), t[s][0], x[s][0], v[s][0])
                else:
                    w.snapshots(steps[s], t[s], x[s], v[s])
            w.commit({"schema_version": rundir.SUMMARY_SCHEMA_VERSION}, x[-1], v[-1],
                     np.ones(n, int))
        got[name] = (tmp_path / name / "snapshots.npy").read_bytes()
    assert got["all"] == got["each"] == got["chunks"]
    rec = np.load(tmp_path / "all" / "snapshots.npy")
    assert rec.shape == (k,) and rec.dtype == rundir.snapshot_dtype(n)
    assert np.array_equal(rec["step"], steps)
    for field, want in (("t_s", t), ("x_m", x), ("v_m_s", v)):
        assert np.array_equal(rec[field].view(np.int64), np.asarray(want, float).view(np.int64))
