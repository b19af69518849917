"""Checks every summary.json must pass, whatever engine wrote it."""
import math


def assert_consistent_summary(s):
    """Fragments, broken fraction and first fragment agree with each other."""
    n = s["n"]
    lengths = s["fragment_lengths"]
    assert sum(lengths) == n
    assert all(length >= 1 for length in lengths)
    assert lengths[0] == 1  # sphere 1 is alone from t = 0
    assert len(lengths) == s["n_fragments"] == s["n_broken"] + 1
    assert s["broken_fraction"] == s["n_broken"] / (n - 1)
    assert s["first_fragment_length"] == lengths[1]
    if s["n_reformed"] == 0:  # the cut bridge is broken but did not rupture
        assert len(s["ruptures"]) == s["n_broken"] - 1
    assert s["alpha"] == s["S_r"] / s["S0"]
    assert s["length"] == (n - 1) * s["spacing"]
    v = s["front_velocity"]
    if s["ended_by"] == "collapsed":
        assert v is not None and v > 0
        t_last = s["front_time_by_eps"][f"{s['front_eps_default']:g}"]
        assert math.isclose(v, s["length"] / t_last, rel_tol=1e-15)
        assert t_last <= s["t_end"]
    assert s["ended_by"] in ("collapsed", "time_limit")
