"""CPU-time stamps for bench/stage_profile.py: stamp(label) closes the previous stage.

stamp(None) closes the last stage of a call. Times are thread CPU time
(time.thread_time_ns), accumulated per label in nanoseconds.
"""
from time import thread_time_ns

_totals = {}
_state = [None, 0]  # open label, its start


def stamp(label):
    now = thread_time_ns()
    open_label = _state[0]
    if open_label is not None:
        _totals[open_label] = _totals.get(open_label, 0) + now - _state[1]
    _state[0] = label
    _state[1] = thread_time_ns() if label is not None else 0


def totals():
    """{label: nanoseconds} in the order the labels were first seen."""
    return dict(_totals)
