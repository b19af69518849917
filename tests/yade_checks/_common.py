"""Helpers for the scripts YADE runs on behalf of the tests.

A check script starts with
    import inspect, sys; from pathlib import Path
    sys.path.insert(0, str(Path(inspect.currentframe().f_code.co_filename).resolve().parent))
    from _common import emit
(YADE exec()s scripts, so their own __file__ is not theirs.)
"""
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # bootstrap: layout.py
import layout  # noqa: E402,F401  (puts the project's folders on sys.path)


def emit(obj):
    """Print the result for conftest.yade_json."""
    print("RESULT-JSON:" + json.dumps(obj), flush=True)
