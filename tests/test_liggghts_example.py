"""A LIGGGHTS user's own deck on the project's models: liggghts/examples/in.wet_agglomerate.

It runs on 1 and 2 MPI ranks with the same bridge statistics (to the byte), the
impact breaks bridges, and its runner follows the run-directory rules (bad input
and a foreign --out refused before anything runs, nothing left on a signal).
"""
import json
import signal
import subprocess
import time

import pytest

from conftest import PY, ROOT, run_cmd

from liggghts import build  # noqa: E402

RUNNER = ROOT / "liggghts" / "examples" / "wet_agglomerate.py"
DECK = ROOT / "liggghts" / "examples" / "in.wet_agglomerate"


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    if build.binary() is None:
        proc = run_cmd([PY, str(ROOT / "liggghts" / "build.py"), "--quiet"], timeout=3600)
        assert proc.returncode == 0, proc.stderr[-2000:]
    base = tmp_path_factory.mktemp("agglomerate")
    outs = {}
    for ranks in (1, 2):
        out = base / f"r{ranks}"
        proc = run_cmd([PY, str(RUNNER), "--steps", "2000", "--ranks", str(ranks),
                        "--out", str(out)], timeout=300)
        assert proc.returncode == 0, proc.stderr[-3000:]
        outs[ranks] = out
    return outs


def test_one_and_two_ranks_give_the_same_bridge_statistics(runs):
    a = (runs[1] / "bridges.csv").read_bytes()
    assert a == (runs[2] / "bridges.csv").read_bytes()
    rows = [line.split(",") for line in a.decode().splitlines()[1:]]
    assert len(rows) == 21 and rows[0][0] == "0" and rows[-1][0] == "2000"
    first, last = rows[0], rows[-1]
    assert int(first[2]) > 1000 and first[4] == "1"            # one wet ball at t = 0
    assert int(last[2]) < int(first[2]) and int(last[4]) > 1    # the impact broke it


def test_summary_and_the_deck(runs):
    s1, s2 = (json.loads((runs[r] / "summary.json").read_text()) for r in (1, 2))
    assert (s1["ranks"], s2["ranks"]) == (1, 2) and s1["atoms"] == s2["atoms"] == 300
    assert s1["build_hash"] == build.inputs_hash() and build.inputs_hash() in s1["liggghts"]
    assert s1["first"] == s2["first"] and s1["last"] == s2["last"]
    text = DECK.read_text()
    for line in ("pair_style gran model hertz/brilliantov tangential history cohesion bagheri",
                 "property/global liquidBridgeVolume scalar", "property/global contactAngle",
                 "property/global dissipativeConstant", "units           si"):
        assert line in text, line
    assert sorted(p.name for p in runs[1].iterdir()) == ["bridges.csv", "summary.json"]


@pytest.mark.parametrize("args, option", [(["--steps", "0"], "--steps"),
                                          (["--ranks", "x"], "--ranks"),
                                          (["--bogus"], "command line")])
def test_bad_input(tmp_path, args, option):
    proc = run_cmd([PY, str(RUNNER), *args, "--out", str(tmp_path / "out")])
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {option}:") and "(valid: " in lines[0]
    assert list(tmp_path.iterdir()) == []


def test_a_foreign_directory_is_never_replaced(tmp_path):
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "thesis.tex").write_text("mine\n")
    proc = run_cmd([PY, str(RUNNER), "--steps", "100", "--out", str(tmp_path / "out")])
    assert proc.returncode == 2 and proc.stderr.startswith("error: --out: ")
    assert [p.name for p in (tmp_path / "out").iterdir()] == ["thesis.tex"]
    assert list(tmp_path.iterdir()) == [tmp_path / "out"]


def test_sigterm_leaves_nothing(runs, tmp_path):
    proc = subprocess.Popen([PY, str(RUNNER), "--steps", "2000000", "--out",
                             str(tmp_path / "out")], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while not any(tmp_path.glob(".out.tmp-*/liggghts/pairs.*.txt")):
        assert time.monotonic() < deadline and proc.poll() is None
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert list(tmp_path.iterdir()) == []
