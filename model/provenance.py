"""Provenance of a run: the project's version, a hash of the code that computes runs,
and the versions of the tools it ran on."""
import hashlib
import subprocess
import sys

import numpy as np

import layout

_cache = {}


def project_version():
    """`git describe --always --dirty --tags` of the project, or 'unknown'."""
    if "project" not in _cache:
        try:
            _cache["project"] = subprocess.run(
                ["git", "describe", "--always", "--dirty", "--tags"], cwd=layout.ROOT,
                capture_output=True, text=True, timeout=10).stdout.strip() or "unknown"
        except (OSError, subprocess.SubprocessError):
            _cache["project"] = "unknown"
    return _cache["project"]


def code_hash():
    """SHA-256 (16 hex digits) of every .py and .h file (the LIGGGHTS model headers) in
    layout.RUN_CODE: the version of the
    code that computes runs. A change to any of them makes every run new, so a sweep
    never reuses a result computed by other code."""
    if "code" not in _cache:
        h = hashlib.sha256()
        paths = sorted(p for folder in layout.RUN_CODE for pattern in ("*.py", "*.h")
                       for p in (layout.ROOT / folder).rglob(pattern)
                       if "__pycache__" not in p.parts)
        for path in paths:
            h.update(str(path.relative_to(layout.ROOT)).encode() + b"\0" + path.read_bytes() + b"\0")
        _cache["code"] = h.hexdigest()[:16]
    return _cache["code"]


def versions(yade=None, **extra):
    """Project version, code hash, YADE version (None if YADE is not used), Python, numpy, ..."""
    return {"project": project_version(), "code": code_hash(), "yade": yade,
            "python": sys.version.split()[0], "numpy": np.__version__, **extra}
