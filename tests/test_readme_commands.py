"""Every command of the README, run on a clone of the repository with small arguments:
each succeeds and the tracked tree stays clean (`git status --porcelain` empty).

The commands are the lines of the README's code blocks that start with a program
(make, yade, yade-batch, /usr/bin/python3); VARIANTS maps each one, as written, to
the tiny commands that stand for it (a README command without a variant fails the
first test, so a new command gets one). `make paper` and `make figures` exist to
rewrite committed files (results/paper.csv, figures/): those may change (their bytes
are not reproducible: wall_time_s, version, the movie's encoding), nothing else. The
fast subset runs by default; all of them: the test marked slow (several minutes: numba compiles the kernels anew in
the clone, whose cache is its own).
"""
import os
import re
import select
import shlex
import signal
import subprocess
import time

import pytest

from conftest import ROOT
from model import engines as engine_records

PROGRAMS = ("make", "yade", "yade-batch", "/usr/bin/python3")
GUI_DONE = b"gui: run written to"
TINY = {"N": "5", "ALPHA": "2"}


def readme_commands(text):
    """The command lines of the README's code blocks (indented or fenced without a
    language), comments stripped, in order, each once."""
    out, fenced, lang = [], False, ""
    for line in text.splitlines():
        if line.startswith("```"):
            fenced, lang = (not fenced), line[3:].strip()
            continue
        if fenced and lang not in ("", "sh", "bash"):
            continue
        if not (fenced or line.startswith("    ")):
            continue
        command = re.sub(r"\s+#.*$", "", line.strip())
        command = re.sub(r"\s+", " ", command)
        if command.split(" ")[0] in PROGRAMS and command not in out:
            out.append(command)
    return out


def step(*argv, gui=False, timeout=600, then_printed=False, fast=False, writes=()):
    """One tiny command. then_printed: also run the command it prints on its last line
    (make batch-table prints the yade-batch command); gui: run under Xvfb on a pty and
    leave YADE's prompt once the run is written; fast: part of the default run; writes:
    the committed files the command exists to rewrite (README, "Committed tables are
    written only by their targets"): they may change, nothing else may."""
    return {"argv": list(argv), "gui": gui, "timeout": timeout, "then_printed": then_printed,
            "fast": fast, "writes": tuple(writes)}


ENGINES = tuple(engine_records.ENGINES)  # every engine of the registry
VARIANTS = {
    "make run": [step("make", "run", "ARGS=--n 5 --alpha 2")],
    # the whole suite inside itself: make's dry run checks the recipe (CI runs the real one)
    "make test": [step("make", "-n", "test", fast=True)],
    "yade -n -x yade-scripts/chain.py --alpha 1.5 --n 32": [
        step("yade", "-n", "-x", "yade-scripts/chain.py", "--alpha", "2", "--n", "5")],
    "yade yade-scripts/chain.py --alpha 1.5 --n 32": [
        step("yade", "yade-scripts/chain.py", "--alpha", "2", "--n", "5", "--gui-speed", "0",
             gui=True)],
    "/usr/bin/python3 fast_engine/fast_chain.py --alpha 1.5 --n 32": [
        step("/usr/bin/python3", "fast_engine/fast_chain.py", "--alpha", "2", "--n", "5")],
    "/usr/bin/python3 liggghts/liggghts_chain.py --liggghts-model bagheri --alpha 1.5 --n 32": [
        step("/usr/bin/python3", "liggghts/liggghts_chain.py", "--liggghts-model", "bagheri",
             "--alpha", "2", "--n", "5")],
    "/usr/bin/python3 liggghts/liggghts_chain.py --alpha 1.5 --n 32": [
        step("/usr/bin/python3", "liggghts/liggghts_chain.py", "--alpha", "2", "--n", "5")],
    "make chain ENGINE=yade|yade-mindlin|yade-capillarity|fast|yade-native|liggghts|"
    "liggghts-easo|liggghts-bagheri N=32 ALPHA=1.5 OUT=runs/x ARGS=\"--theta-deg 20\"": [
        # yade-capillarity holds the paper's bridge only for alpha > 2.04 (its record says why)
        step("make", "chain", f"ENGINE={e}", "N=5",
             "ALPHA=3" if e == "yade-capillarity" else "ALPHA=2", "OUT=runs/x",
             "ARGS=--theta-deg 20") for e in ENGINES],
    "make liggghts-bagheri": [step("make", "liggghts-bagheri", fast=True)],
    "yade -n -x yade-scripts/chain.py --contact yade-capillarity --n 32 --alpha 3": [
        step("yade", "-n", "-x", "yade-scripts/chain.py", "--contact", "yade-capillarity",
             "--n", "5", "--alpha", "3")],
    "make capillarity-bench": [step("make", "capillarity-bench",
                                    "ARGS=--ns 100 --reps 1 --steps-per-n 20000")],
    "yade -n -x yade-scripts/chain.py --contact yade-mindlin --n 32 --alpha 1.5": [
        step("yade", "-n", "-x", "yade-scripts/chain.py", "--contact", "yade-mindlin",
             "--n", "5", "--alpha", "2")],
    "make bridges-example": [step("make", "bridges-example", "ARGS=--steps 200")],
    "make bridges-bench": [step("make", "bridges-bench", "ARGS=--ns 100 --reps 1 "
                                "--steps-per-n 20000")],
    "make sweep": [step("make", "sweep", "ALPHAS=2 3", "NS=5")],
    "make -j2 sweep SWEEP=theta ALPHAS=\"1.05 1.1:1.5:0.1 2\" NS=\"32 64\" "
    "GRID=\"theta_deg=10,20,30\"": [
        step("make", "-j2", "sweep", "SWEEP=theta", "ALPHAS=1.5 2", "NS=5",
             "GRID=theta_deg=10,20")],
    "make sweep SWEEP=slow ENGINE=yade ALPHAS=\"1.5 2\" NS=32 "
    "ARGS=\"--capillary willett-numeric\"": [
        step("make", "sweep", "SWEEP=slow", "ENGINE=yade", "ALPHAS=2", "NS=5",
             "ARGS=--capillary willett-numeric")],
    "make aggregate SWEEP=theta": [step("make", "aggregate", "SWEEP=theta")],
    "make batch-table SWEEP=theta ALPHAS=… NS=…": [
        step("make", "batch-table", "SWEEP=theta", "ALPHAS=2", "NS=5", then_printed=True)],
    "make theory": [step("make", "theory", "ARGS=--tiny")],
    "/usr/bin/python3 postprocess/front_theory.py --alpha 2": [
        step("/usr/bin/python3", "postprocess/front_theory.py", "--alpha", "2", fast=True)],
    "make paper": [step("make", "paper", timeout=3600, writes=("results/paper.csv",
                                                                "figures/"))],
    "make figures": [step("make", "figures", timeout=1800, writes=("figures/",))],
    "make report": [step("make", "report", "ARGS=--tiny")],
    "make report-check": [step("make", "report-check")],
}
# commands of the fast subset that need what an earlier (slow) one made: none
FAST_EXTRA = [step("make", "help", fast=True),
              step("make", "batch-table", "SWEEP=quick", "ALPHAS=2", "NS=5", fast=True)]


def test_every_readme_command_has_a_tiny_variant():
    commands = readme_commands((ROOT / "README.md").read_text())
    assert "make run" in commands and "make report" in commands   # the parser finds them
    assert [c for c in commands if c not in VARIANTS] == [], "README commands without a variant"
    assert [c for c in VARIANTS if c not in commands] == [], "variants of no README command"


def test_the_parser_skips_prose_output_and_python():
    text = ("Run\n\n    make run     # comment\n    not a command\n\n```\nmake  help\n"
            "time step dt = 1\n```\n\n```python\nmake = 1\n```\n")
    assert readme_commands(text) == ["make run", "make help"]


def _clone(tmp_path):
    repo = tmp_path / "repo"
    subprocess.run(["git", "clone", "-q", str(ROOT), str(repo)], check=True)
    return repo


def _env(repo):
    env = {k: v for k, v in os.environ.items() if not k.startswith(("MAKE", "MFLAGS"))}
    env.pop("NUMBA_CACHE_DIR", None)      # the clone's own cache, as a user's checkout
    env.pop("PYTEST_XDIST_WORKER", None)
    return env


def _run_gui(argv, repo, env, timeout):
    """YADE's GUI under Xvfb with a terminal (a pty); leave its prompt once the run is
    written. Returns (exit status, output)."""
    import pty
    master, slave = pty.openpty()
    proc = subprocess.Popen(["xvfb-run", "-a", *argv], stdin=slave, stdout=slave, stderr=slave,
                            cwd=repo, env=env, start_new_session=True)
    os.close(slave)
    out, sent, deadline = b"", False, time.monotonic() + timeout
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            ready, _, _ = select.select([master], [], [], 0.5)
            if ready:
                try:
                    out += os.read(master, 65536)
                except OSError:
                    break
            if GUI_DONE in out and not sent:
                time.sleep(1.0)
                os.write(master, b"exit()\n")
                sent = True
        proc.wait(30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        os.close(master)
    return proc.returncode, out.decode(errors="replace")


def _run(spec, repo):
    env = _env(repo)
    if spec["gui"]:
        status, output = _run_gui(spec["argv"], repo, env, spec["timeout"])
        assert GUI_DONE.decode() in output, output[-3000:]
        assert status == 0, output[-3000:]
        return
    proc = subprocess.run(spec["argv"], cwd=repo, env=env, capture_output=True, text=True,
                          timeout=spec["timeout"], stdin=subprocess.DEVNULL)
    assert proc.returncode == 0, f"{spec['argv']}:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    if spec["then_printed"]:
        printed = shlex.split(proc.stdout.strip().splitlines()[-1])
        assert printed[0] == "yade-batch", proc.stdout
        batch = subprocess.run(printed, cwd=repo, env=env, capture_output=True, text=True,
                               timeout=spec["timeout"], stdin=subprocess.DEVNULL)
        assert batch.returncode == 0, batch.stdout[-3000:] + batch.stderr[-3000:]


def _status(repo, writes=()):
    """`git status --porcelain` without the files `writes` allows (which are restored)."""
    lines = subprocess.run(["git", "status", "--porcelain"], cwd=repo, capture_output=True,
                           text=True, check=True).stdout.splitlines()
    allowed = [ln for ln in lines if ln.startswith(" M ") and ln[3:].startswith(writes)] \
        if writes else []
    if allowed:
        subprocess.run(["git", "checkout", "--", *[ln[3:] for ln in allowed]], cwd=repo,
                       check=True)
    return "\n".join(ln for ln in lines if ln not in allowed)


def test_the_fast_readme_commands_leave_the_tree_clean(tmp_path):
    repo = _clone(tmp_path)
    for spec in [s for specs in VARIANTS.values() for s in specs if s["fast"]] + FAST_EXTRA:
        _run(spec, repo)
        assert _status(repo) == "", spec["argv"]


@pytest.mark.slow
@pytest.mark.yade
def test_every_readme_command_runs_and_leaves_the_tree_clean(tmp_path):
    repo = _clone(tmp_path)
    for command in readme_commands((ROOT / "README.md").read_text()):
        for spec in VARIANTS[command]:
            _run(spec, repo)
            assert _status(repo, spec["writes"]) == "", \
                f"{command} ({spec['argv']}) changed the tree"
