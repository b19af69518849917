"""liggghts/build.py: the cached build of LIGGGHTS with the project's models.

Idempotent (seconds when nothing changed), the hash covers what the binary is
made from, the machine's apt sources give the private deb-src entry, the fixes
refuse a source they do not match, the unpacking refuses a tarball that leaves
its tree, a failing step is one line, bad options exit 2.
"""
import io
import json
import tarfile
import time

import pytest

from conftest import PY, ROOT, run_cmd

from liggghts import build

BUILD = ROOT / "liggghts" / "build.py"


def test_nothing_changed_takes_seconds_and_prints_the_binary():
    t0 = time.monotonic()
    proc = run_cmd([PY, str(BUILD)], timeout=3600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip() == str(build.binary())
    t1 = time.monotonic()
    again = run_cmd([PY, str(BUILD)], timeout=60)
    assert again.returncode == 0 and again.stdout == proc.stdout
    assert time.monotonic() - t1 < 5 and "up to date" in again.stderr
    info = json.loads((build.binary().parent.parent / "manifest.json").read_text())
    assert info["hash"] == build.inputs_hash() and info["tarball_sha256"] == build.TARBALL_SHA256
    assert set(info["models"]) == {"cohesion_model_bagheri.h", "normal_model_hertz_brilliantov.h"}
    assert info["whitelist"] == list(build.WHITELIST)
    assert t1 - t0 < 3600


def test_the_build_is_outside_the_checkout_and_keyed_by_its_inputs(tmp_path, monkeypatch):
    assert ROOT not in build.binary().parents
    assert build.cache_root({"CASCADE_CACHE": str(tmp_path)}) == tmp_path
    assert build.cache_root({"XDG_CACHE_HOME": str(tmp_path)}) == tmp_path / "cascade-chain"
    h = build.inputs_hash()
    models = tmp_path / "models"
    models.mkdir()
    for path in build.model_headers():
        (models / path.name).write_bytes(path.read_bytes())
    monkeypatch.setattr(build, "MODELS", models)
    assert build.inputs_hash() == h
    (models / "cohesion_model_bagheri.h").write_text("// edited\n")
    assert build.inputs_hash() != h   # an edited header is a new build
    assert build.binary(tmp_path / "empty") is None


def test_check_exits_1_when_not_built(tmp_path):
    proc = run_cmd([PY, str(BUILD), "--check", "--cache", str(tmp_path / "c")])
    assert proc.returncode == 1 and proc.stdout == "" and "make liggghts-bagheri" in proc.stderr
    assert not (tmp_path / "c").exists()


@pytest.mark.parametrize("jobs", ["0", "-2", "two"])
def test_bad_jobs_exit_2(tmp_path, jobs):
    proc = run_cmd([PY, str(BUILD), "--jobs", jobs, "--cache", str(tmp_path / "c")])
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        f"error: --jobs: {jobs!r} is not a positive integer (valid: 1, 2, ...)"]
    assert not (tmp_path / "c").exists()


def test_deb_src_entry_from_the_machines_sources(tmp_path):
    etc = tmp_path / "apt"
    (etc / "sources.list.d").mkdir(parents=True)
    (etc / "sources.list").write_text(
        "# comment\ndeb [signed-by=/k.gpg] http://mirror.example/debian bookworm main contrib\n")
    (etc / "sources.list.d" / "debian.sources").write_text(
        "Types: deb\nURIs: http://deb.example/debian\nSuites: bookworm bookworm-updates\n"
        "Components: main\nSigned-By: /usr/share/keyrings/debian-archive-keyring.gpg\n\n"
        "Types: deb\nURIs: http://security.example\nSuites: bookworm-security\nComponents: main\n")
    entries = build.system_sources(etc)
    assert entries[0] == (["http://mirror.example/debian"], ["bookworm"], ["main", "contrib"],
                          "/k.gpg")
    stanza = build.deb_src_entry("bookworm", entries)
    assert stanza.splitlines() == ["Types: deb-src", "URIs: http://mirror.example/debian",
                                   "Suites: bookworm", "Components: main", "Signed-By: /k.gpg"]
    assert build.deb_src_entry("trixie", entries) is None
    # the machine's own sources give one (read, never written)
    assert build.deb_src_entry(build.os_codename(), build.system_sources()) is not None


def test_a_fix_that_does_not_match_is_an_error(tmp_path):
    for name, old, _, _ in build.FIXES:
        (tmp_path / name).write_text(old + "\n")
    for name in build.REMOVE:
        (tmp_path / name).write_text("")
    build.apply_fixes(tmp_path)                      # the pristine texts: fixed
    assert not (tmp_path / build.REMOVE[0]).exists()
    with pytest.raises(build.BuildError) as err:     # fixed already: no longer found
        build.apply_fixes(tmp_path)
    assert err.value.step == "fixes" and "found 0 times" in err.value.what


def test_unpacking_refuses_a_tarball_that_leaves_its_tree(tmp_path):
    bad = tmp_path / "bad.tar"
    with tarfile.open(bad, "w") as tar:
        data = b"x"
        info = tarfile.TarInfo(f"{build.TOP}/../../evil.txt")
        info.size = len(data)
        tar.addfile(info, io.BytesIO(data))
    with pytest.raises(build.BuildError) as err:
        build.unpack(bad, tmp_path / "out")
    assert err.value.step == "unpack"
    assert not (tmp_path / "evil.txt").exists() and not (tmp_path.parent / "evil.txt").exists()


def test_a_failing_step_is_one_line_with_its_log(tmp_path):
    log = build.Log(tmp_path / "log.txt")
    with pytest.raises(build.BuildError) as err:
        build.run(["sh", "-c", "echo compiling; echo 'x.cpp:1: error: broken' >&2; exit 3"],
                  "make", log, tmp_path, None)
    log.close()
    assert err.value.step == "make"
    assert "exited with status 3" in err.value.what and "x.cpp:1: error: broken" in err.value.what
    assert "\n" not in str(err.value)
