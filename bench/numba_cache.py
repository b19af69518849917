"""Where bench's compiled kernels are cached: bench/__pycache__/numba-<hash of their sources>.

numba's on-disk cache is checked against the file that defines a function
only, not against the functions it calls (a cached kernel would keep an old
force law after contact-laws/ changes). fast_engine/kernel.py therefore
keys its cache directory by a hash of the law sources and itself; bench does
the same for everything it compiles (the laws, kernel.py and its own
reference.py), so a change of any of them means a new directory, and bench
never writes into fast_engine/__pycache__.

`configure()` must run before kernel is imported (kernel keeps an
NUMBA_CACHE_DIR that is already set). An NUMBA_CACHE_DIR set by the caller
(e.g. an empty directory for a cold-compile measurement) is left alone.
"""
import hashlib
import os
import sys
from pathlib import Path

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent
SOURCES = (ROOT / "contact-laws" / "capillary.py", ROOT / "contact-laws" / "hertz.py",
           ROOT / "fast_engine" / "kernel.py", BENCH / "reference.py")


def cache_dir():
    h = hashlib.sha256()
    for p in SOURCES:
        h.update(p.read_bytes())
    return BENCH / "__pycache__" / f"numba-{h.hexdigest()[:16]}"


def configure():
    """Set NUMBA_CACHE_DIR (and numba's config, if numba is loaded) unless already set."""
    if not os.environ.get("NUMBA_CACHE_DIR"):
        os.environ["NUMBA_CACHE_DIR"] = str(cache_dir())
    if "numba" in sys.modules:
        sys.modules["numba"].config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"]
    return os.environ["NUMBA_CACHE_DIR"]
