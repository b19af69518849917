"""Shared test setup: import paths and helpers that run YADE and the commands."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # bootstrap: layout.py
import layout  # noqa: E402,F401  (puts the project's folders on sys.path)

ROOT = layout.ROOT

PY = "/usr/bin/python3"
CHECKS = ROOT / "tests" / "yade_checks"
RESULT_MARK = "RESULT-JSON:"


def run_cmd(args, timeout=600, env=None, cwd=ROOT):
    """Run a command, return CompletedProcess (text)."""
    return subprocess.run(args, capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, **(env or {})}, cwd=cwd)


def yade_json(script, *args, timeout=600):
    """Run tests/yade_checks/<script> in batch YADE; return the JSON it prints."""
    proc = run_cmd(["yade", "-n", "-x", str(CHECKS / script), *map(str, args)], timeout)
    for line in proc.stdout.splitlines():
        if line.startswith(RESULT_MARK):
            return json.loads(line[len(RESULT_MARK):])
    raise AssertionError(f"{script} printed no result (exit {proc.returncode}):\n"
                         f"{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")


def chain_yade(*args, timeout=600):
    return run_cmd(["yade", "-n", "-x", str(ROOT / "yade-scripts" / "chain.py"), *map(str, args)],
                   timeout)


def fast_chain(*args, timeout=600):
    return run_cmd([PY, str(ROOT / "fast_engine" / "fast_chain.py"), *map(str, args)], timeout)


@pytest.fixture(scope="session")
def root():
    return ROOT
